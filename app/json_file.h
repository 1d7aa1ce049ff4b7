/* json_file.h — reading the JSON files rtrt writes (traces, tile costs,
 * scaling curves) back through cJSON, with errors that name the file's line
 * or the field: every number checked before it is used. */
#ifndef RTRT_JSON_FILE_H
#define RTRT_JSON_FILE_H

#include <stddef.h>

#include <cjson/cJSON.h>

/* Larger files are refused before reading: the parsed tree takes about ten
 * times the text. */
#define JSON_FILE_MAX_BYTES ((size_t)256 << 20)

/* NULL on failure, with a one-line message in err. Only regular files and
 * pipes (a device such as /dev/zero never ends). */
cJSON *json_file_load(const char *path, char *err, int err_size);

/* The number v, called `what` in messages ("costs_ns[3]"): present, a
 * number, finite, in [lo, hi] and, when integer is set, a whole number.
 * 0, or -1 with "what: why" in err. */
int json_number_in(const cJSON *v, const char *what, double lo, double hi, int integer, double *out, char *err,
                   int err_size);
/* The same for obj's member key. */
int json_member_in(const cJSON *obj, const char *key, double lo, double hi, int integer, double *out, char *err,
                   int err_size);
/* An array of 1 .. max_count such numbers into a new array (free it). */
int json_numbers_in(const cJSON *array, const char *what, double lo, double hi, int integer, size_t max_count,
                    double **out, size_t *count, char *err, int err_size);
/* Refuses a file marked "job_timing": false (written by rtrt bench
 * --no-job-timing: its times are all zero). A file without the mark is
 * older than it and is read as timed. */
int json_check_job_timing(const cJSON *j, char *err, int err_size);

#endif

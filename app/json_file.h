/* json_file.h — reading a whole JSON file through cJSON, with errors that
 * name the file and the line. */
#ifndef RTRT_JSON_FILE_H
#define RTRT_JSON_FILE_H

#include <cjson/cJSON.h>

/* NULL on failure, with a one-line message in err. */
cJSON *json_file_load(const char *path, char *err, int err_size);
/* Numbers of a JSON array into a new double array; -1 if not all numbers. */
int json_numbers(const cJSON *array, double **out, int *count);

#endif

/* json_file.c — whole-file JSON loading with file:line errors, and checked
 * reads of the numbers in it. */
#include "json_file.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

cJSON *json_file_load(const char *path, char *err, int err_size)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, (size_t)err_size, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st)) {
        snprintf(err, (size_t)err_size, "%s: %s", path, strerror(errno));
        fclose(f);
        return NULL;
    }
    if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode)) {
        snprintf(err, (size_t)err_size, "%s: %s", path, S_ISDIR(st.st_mode) ? "is a directory" : "not a regular file");
        fclose(f);
        return NULL;
    }
    if (S_ISREG(st.st_mode) && (uintmax_t)st.st_size > JSON_FILE_MAX_BYTES) {
        snprintf(err, (size_t)err_size, "%s: larger than %zu MiB", path, JSON_FILE_MAX_BYTES >> 20);
        fclose(f);
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    int too_large = 0;
    for (size_t got; buf && (got = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += got;
        if (n == cap) {
            if (cap >= JSON_FILE_MAX_BYTES) {
                too_large = 1; /* a pipe that goes on */
                break;
            }
            char *b = realloc(buf, 2 * cap + 1);
            if (!b) break;
            buf = b;
            cap *= 2;
        }
    }
    int read_error = ferror(f);
    fclose(f);
    if (!buf || too_large || read_error || n == cap) {
        snprintf(err, (size_t)err_size, "%s: %s", path,
                 too_large ? "larger than the limit for a JSON file" : read_error ? "read error" : "out of memory");
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    if (strlen(buf) != n) {
        snprintf(err, (size_t)err_size, "%s: a NUL byte in a JSON file", path);
        free(buf);
        return NULL;
    }
    const char *end = NULL;
    cJSON *j = cJSON_ParseWithOpts(buf, &end, 1);
    if (!j) {
        const char *at = end ? end : buf;
        int line = 1;
        for (const char *c = buf; c < at && *c; c++) line += *c == '\n';
        snprintf(err, (size_t)err_size, "%s:%d: invalid JSON", path, line);
    }
    free(buf);
    return j;
}

int json_number_in(const cJSON *v, const char *what, double lo, double hi, int integer, double *out, char *err,
                   int err_size)
{
    const char *kind = integer ? "an integer" : "a number";
    if (!v) {
        snprintf(err, (size_t)err_size, "%s is missing (%s from %.15g to %.15g)", what, kind, lo, hi);
        return -1;
    }
    if (!cJSON_IsNumber(v)) {
        snprintf(err, (size_t)err_size, "%s must be %s from %.15g to %.15g", what, kind, lo, hi);
        return -1;
    }
    /* cJSON reads 1e999 as inf: finiteness is checked like the range */
    double x = v->valuedouble;
    if (!isfinite(x) || x < lo || x > hi || (integer && x != floor(x))) {
        snprintf(err, (size_t)err_size, "%s must be %s from %.15g to %.15g (got %.17g)", what, kind, lo, hi, x);
        return -1;
    }
    *out = x;
    return 0;
}

int json_member_in(const cJSON *obj, const char *key, double lo, double hi, int integer, double *out, char *err,
                   int err_size)
{
    return json_number_in(cJSON_GetObjectItemCaseSensitive(obj, key), key, lo, hi, integer, out, err, err_size);
}

int json_numbers_in(const cJSON *array, const char *what, double lo, double hi, int integer, size_t max_count,
                    double **out, size_t *count, char *err, int err_size)
{
    *out = NULL;
    *count = 0;
    if (!cJSON_IsArray(array)) {
        snprintf(err, (size_t)err_size, "%s %s", what, array ? "must be an array of numbers" : "is missing");
        return -1;
    }
    size_t n = 0;
    for (const cJSON *e = array->child; e; e = e->next) n++;
    if (n < 1 || n > max_count) {
        snprintf(err, (size_t)err_size, "%s has %zu entries (1 to %zu expected)", what, n, max_count);
        return -1;
    }
    double *v = malloc(sizeof *v * n);
    if (!v) {
        snprintf(err, (size_t)err_size, "%s: out of memory", what);
        return -1;
    }
    size_t i = 0;
    for (const cJSON *e = array->child; e; e = e->next, i++) {
        char name[160];
        snprintf(name, sizeof name, "%s[%zu]", what, i);
        if (json_number_in(e, name, lo, hi, integer, &v[i], err, err_size)) {
            free(v);
            return -1;
        }
    }
    *out = v;
    *count = n;
    return 0;
}

int json_check_job_timing(const cJSON *j, char *err, int err_size)
{
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(j, "job_timing");
    if (!t || cJSON_IsTrue(t)) return 0;
    snprintf(err, (size_t)err_size, cJSON_IsFalse(t) ? "written with --no-job-timing: it holds no measured times"
                                                     : "job_timing must be true or false");
    return -1;
}

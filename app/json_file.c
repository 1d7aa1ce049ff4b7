/* json_file.c — whole-file JSON loading with file:line errors. */
#include "json_file.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

cJSON *json_file_load(const char *path, char *err, int err_size)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, (size_t)err_size, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    for (size_t got; buf && (got = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += got;
        if (n == cap) {
            char *b = cap > ((size_t)1 << 31) ? NULL : realloc(buf, 2 * cap + 1);
            if (!b) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = b;
            cap *= 2;
        }
    }
    fclose(f);
    if (!buf) {
        snprintf(err, (size_t)err_size, "%s: too large or out of memory", path);
        return NULL;
    }
    buf[n] = '\0';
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

int json_numbers(const cJSON *array, double **out, int *count)
{
    if (!cJSON_IsArray(array)) return -1;
    int n = cJSON_GetArraySize(array);
    double *v = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    if (!v) return -1;
    int i = 0;
    for (const cJSON *e = array->child; e; e = e->next, i++) {
        if (!cJSON_IsNumber(e)) {
            free(v);
            return -1;
        }
        v[i] = e->valuedouble;
    }
    *out = v;
    *count = n;
    return 0;
}

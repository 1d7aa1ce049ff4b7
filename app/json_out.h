/* json_out.h — every JSON document rtrt prints or writes: a cJSON tree
 * (cJSON escapes the strings, so a scene path with a quote, a backslash or
 * a newline still gives valid JSON), printed in rtrt's one-line layout
 * `{"key": value, "key": [1, 2]}`, which scripts and tests grep.
 *
 * Numbers that are not finite (a rate over a zero time) print as `null`,
 * as cJSON prints them: JSON has no inf or NaN, and a reader sees at once
 * that the figure could not be computed. */
#ifndef RTRT_JSON_OUT_H
#define RTRT_JSON_OUT_H

#include <stdint.h>
#include <stdio.h>

#include <cjson/cJSON.h>

enum {
    /* arrays as [1,2,3]: the written files (trace, tile costs), where the
     * arrays are long; stdout keeps [1, 2, 3] */
    JSON_OUT_TIGHT = 1,
    /* the top-level object of a document: its first member is "version":
     * rtrt_version(). json_out_print sets it; a document written in pieces
     * passes it to the json_out_members call that opens it. */
    JSON_OUT_DOCUMENT = 2
};

/* Leaves. Each returns NULL when out of memory (json_put then fails). */
cJSON *json_str(const char *s);              /* a path is any bytes: invalid UTF-8 becomes U+FFFD */
cJSON *json_u64(uint64_t v);                 /* exact at any size (a double is not past 2^53) */
cJSON *json_fixed(double x, int decimals);   /* the value printf's %.Nf shows */
cJSON *json_sig(double x, int digits);       /* the value printf's %.Ng shows */

/* Adds item under key; 0, or -1 (item freed) when item is NULL or the
 * addition fails. Callers OR the results and check once. */
int json_put(cJSON *obj, const char *key, cJSON *item);
int json_push(cJSON *array, cJSON *item);

/* The whole document (an object gets "version" first), then a newline; 0,
 * or -1 on a write error or no memory. */
int json_out_print(FILE *f, const cJSON *j, unsigned flags);
/* An object's members without the braces, `"a": 1, "b": 2`: a document
 * written in pieces (a trace, frame by frame) keeps one piece in memory. */
int json_out_members(FILE *f, const cJSON *obj, unsigned flags);
/* One value, no newline. */
int json_out_value(FILE *f, const cJSON *j, unsigned flags);

#endif

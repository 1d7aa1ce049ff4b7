/* text.h — small string helpers shared by the library and the tool. */
#ifndef RTRT_TEXT_H
#define RTRT_TEXT_H

#include <string.h>
#include <strings.h>

#include "rtrt.h"

/* Whether s ends with suffix, ignoring ASCII case (file extensions). */
static inline int text_has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

/* A name table of an X-macro enum: names[k] for 0 <= k < n, else NULL. */
static inline const char *text_name_of(const char *const *names, int n, int k)
{
    return k >= 0 && k < n ? names[k] : NULL;
}

/* The index of name in names[0..n-1] (exact, case-sensitive), or -1; NULL matches nothing. */
static inline int text_index_of(const char *const *names, int n, const char *name)
{
    for (int k = 0; name && k < n; k++)
        if (strcmp(name, names[k]) == 0) return k;
    return -1;
}

/* Defines the name and parse functions of an X-macro enum of the public
 * header (rtrt_accel_name / rtrt_accel_parse, ...) over its name table. */
#define TEXT_ENUM_NAMES(type, count, names, name_fn, parse_fn)             \
    const char *name_fn(type v) { return text_name_of(names, count, (int)v); } \
    rtrt_status parse_fn(const char *name, type *out)                      \
    {                                                                      \
        int k = text_index_of(names, count, name);                         \
        if (k < 0) return RTRT_ERR_INVALID_ARGUMENT;                       \
        *out = (type)k;                                                    \
        return RTRT_OK;                                                    \
    }

#endif

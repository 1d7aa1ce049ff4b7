/* text.h — small string helpers shared by the library and the tool. */
#ifndef RTRT_TEXT_H
#define RTRT_TEXT_H

#include <string.h>
#include <strings.h>

/* Whether s ends with suffix, ignoring ASCII case (file extensions). */
static inline int text_has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

#endif

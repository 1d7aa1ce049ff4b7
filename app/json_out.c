/* json_out.c — cJSON trees printed in rtrt's one-line layout. cJSON prints
 * every leaf (escaping strings, `null` for non-finite numbers); only the
 * separators are ours, because cJSON's own layouts are either `{"a":1}`
 * (which the scripts' `"key": value` greps miss) or tabs and newlines. */
#include "json_out.h"

#include "rtrt.h"

#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Length of the well-formed UTF-8 sequence at s (RFC 3629: no overlong
 * forms, no surrogates, nothing past U+10FFFF), or 0. */
static size_t utf8_len(const unsigned char *s)
{
    unsigned c = s[0];
    if (c < 0x80) return 1;
    size_t n = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    if (!n) return 0;
    for (size_t i = 1; i < n; i++)
        if ((s[i] & 0xc0) != 0x80) return 0;
    if (c == 0xe0 && s[1] < 0xa0) return 0; /* overlong */
    if (c == 0xed && s[1] > 0x9f) return 0; /* surrogates */
    if (c == 0xf0 && s[1] < 0x90) return 0; /* overlong */
    if (c == 0xf4 && s[1] > 0x8f) return 0; /* past U+10FFFF */
    return n;
}

cJSON *json_str(const char *s)
{
    /* JSON text is UTF-8, and cJSON copies bytes as they are: a file name
     * in another encoding would make the whole document unreadable */
    const unsigned char *u = (const unsigned char *)s;
    size_t bad = 0;
    for (size_t i = 0, n; u[i]; i += n ? n : 1) {
        n = utf8_len(u + i);
        bad += !n;
    }
    if (!bad) return cJSON_CreateString(s);
    size_t cap = strlen(s) + 2 * bad + 1; /* each bad byte: 1 -> 3 bytes */
    char *t = malloc(cap), *o = t;
    if (!t) return NULL;
    for (size_t i = 0, n; u[i]; i += n ? n : 1) {
        n = utf8_len(u + i);
        if (n) {
            memcpy(o, s + i, n);
            o += n;
        } else {
            memcpy(o, "\xef\xbf\xbd", 3); /* U+FFFD REPLACEMENT CHARACTER */
            o += 3;
        }
    }
    *o = '\0';
    cJSON *j = cJSON_CreateString(t);
    free(t);
    return j;
}

cJSON *json_u64(uint64_t v)
{
    /* cJSON keeps numbers as doubles: nanosecond clocks and byte counts
     * pass 2^53, so they go in as the exact digits */
    char buf[32];
    snprintf(buf, sizeof buf, "%" PRIu64, v);
    return cJSON_CreateRaw(buf);
}

/* The decimal text printf would show, read back: cJSON then prints the
 * shortest form of that value (12.5, not 12.500000000000002). */
static cJSON *rounded(double x, const char *fmt, int n)
{
    if (!isfinite(x) || fabs(x) > 1e300) return cJSON_CreateNumber(x);
    char buf[400];
    snprintf(buf, sizeof buf, fmt, n, x);
    return cJSON_CreateNumber(strtod(buf, NULL));
}

cJSON *json_fixed(double x, int decimals) { return rounded(x, "%.*f", decimals); }
cJSON *json_sig(double x, int digits) { return rounded(x, "%.*g", digits); }

int json_put(cJSON *obj, const char *key, cJSON *item)
{
    if (!item) return -1;
    if (!obj || !cJSON_AddItemToObject(obj, key, item)) {
        cJSON_Delete(item);
        return -1;
    }
    return 0;
}

int json_push(cJSON *array, cJSON *item)
{
    if (!item) return -1;
    if (!array || !cJSON_AddItemToArray(array, item)) {
        cJSON_Delete(item);
        return -1;
    }
    return 0;
}

static int put_string(FILE *f, const char *s)
{
    cJSON *tmp = json_str(s);
    char *txt = tmp ? cJSON_PrintUnformatted(tmp) : NULL;
    int rc = txt && fputs(txt, f) >= 0 ? 0 : -1;
    free(txt);
    cJSON_Delete(tmp);
    return rc;
}

/* Every document rtrt prints or writes opens with the version that wrote
 * it, so a reader (a script, rtrt plot) can tell which rtrt made a file. */
static int put_version(FILE *f)
{
    return put_string(f, "version") || fputs(": ", f) < 0 || put_string(f, rtrt_version()) ? -1 : 0;
}

int json_out_members(FILE *f, const cJSON *obj, unsigned flags)
{
    int rc = 0;
    if (flags & JSON_OUT_DOCUMENT) {
        flags &= ~(unsigned)JSON_OUT_DOCUMENT; /* the top level only */
        if (put_version(f) || (obj->child && fputs(", ", f) < 0)) return -1;
    }
    for (const cJSON *m = obj->child; m && !rc; m = m->next) {
        if (m != obj->child && fputs(", ", f) < 0) return -1;
        rc = put_string(f, m->string ? m->string : "");
        if (!rc) rc = fputs(": ", f) < 0 ? -1 : json_out_value(f, m, flags);
    }
    return rc;
}

int json_out_value(FILE *f, const cJSON *j, unsigned flags)
{
    if (!cJSON_IsObject(j)) flags &= ~(unsigned)JSON_OUT_DOCUMENT;
    if (cJSON_IsObject(j)) {
        if (fputc('{', f) == EOF || json_out_members(f, j, flags)) return -1;
        return fputc('}', f) == EOF ? -1 : 0;
    }
    if (cJSON_IsArray(j)) {
        if (fputc('[', f) == EOF) return -1;
        flags &= ~(unsigned)JSON_OUT_DOCUMENT;
        for (const cJSON *e = j->child; e; e = e->next) {
            if (e != j->child && fputs(flags & JSON_OUT_TIGHT ? "," : ", ", f) < 0) return -1;
            if (json_out_value(f, e, flags)) return -1;
        }
        return fputc(']', f) == EOF ? -1 : 0;
    }
    if (cJSON_IsString(j)) return put_string(f, j->valuestring);
    if (cJSON_IsRaw(j)) return fputs(j->valuestring, f) < 0 ? -1 : 0;
    /* numbers, booleans, null: short, printed into a buffer by cJSON */
    char buf[64];
    if (!cJSON_PrintPreallocated((cJSON *)j, buf, sizeof buf, 0)) return -1;
    return fputs(buf, f) < 0 ? -1 : 0;
}

int json_out_print(FILE *f, const cJSON *j, unsigned flags)
{
    if (!j || json_out_value(f, j, flags | JSON_OUT_DOCUMENT) || fputc('\n', f) == EOF) return -1;
    return 0;
}

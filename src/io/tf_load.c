/* tf_load.c — ParaView colour-map JSON as a transfer function.
 *
 * ParaView writes presets (File > Save preset, and its own
 * ColorMaps.json) as a JSON array of objects, or one object:
 *   {"Name": "...", "ColorSpace": "Diverging", "RGBPoints": [x, r, g, b, ...],
 *    "Points": [x, opacity, midpoint, sharpness, ...], ...}
 * RGBPoints gives the colour, Points (optional) the opacity; rtrt reads the
 * first preset of an array. Between points rtrt interpolates linearly in
 * RGB whatever the ColorSpace says, and reads opacity points as linear
 * (midpoint 0.5, sharpness 0, ParaView's defaults; other values are
 * accepted and read as those). Other keys (Name, NanColor, Creator, ...) are
 * ignored, as ParaView ignores what it does not know. Every error names the
 * file and the key. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/memory.h"
#include "../core/open_regular.h"
#include "../par/context.h"
#include "rtrt.h"

#define TF_FILE_MAX (16u << 20) /* a preset file is small; a bigger one is refused before it is read */

/* The file's bytes, NUL-terminated (mem_free them). */
static rtrt_status read_all(rtrt_context *ctx, const char *path, char **out)
{
    *out = NULL;
    const char *why = "";
    unsigned long long size = 0;
    int fd = io_open_regular(path, &why, &size);
    if (fd < 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open: %s", path, why);
    if (size > TF_FILE_MAX) {
        close(fd);
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: larger than %u MB: not a colour map", path, TF_FILE_MAX >> 20);
    }
    char *buf = mem_malloc((size_t)size + 1);
    if (!buf) {
        close(fd);
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    size_t n = 0;
    while (n < size) {
        ssize_t got = read(fd, buf + n, (size_t)size - n);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) break;
        n += (size_t)got;
    }
    close(fd);
    if (n != size) {
        mem_free(buf);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: read error", path);
    }
    buf[n] = '\0';
    *out = buf;
    return RTRT_OK;
}

/* The line of offset `at` in text (1-based). */
static int line_of(const char *text, const char *at)
{
    int line = 1;
    for (const char *p = text; p < at && *p; p++) line += *p == '\n';
    return line;
}

/* An array of numbers under key, a multiple of `group` long; copied as floats. */
static rtrt_status points(rtrt_context *ctx, const char *path, const cJSON *preset, const char *key, int group,
                          int required, float **out, int *count)
{
    *out = NULL;
    *count = 0;
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(preset, key);
    if (!a) return required ? ctx_fail(ctx, RTRT_ERR_PARSE, "%s: %s: missing (the colour points)", path, key) : RTRT_OK;
    int n = cJSON_IsArray(a) ? cJSON_GetArraySize(a) : -1;
    if (n < group || n % group || n / group > RTRT_MAX_TF_POINTS)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: %s: expected an array of numbers in groups of %d (1 to %d groups)", path,
                        key, group, RTRT_MAX_TF_POINTS);
    float *p = mem_malloc(sizeof(float) * (size_t)n);
    if (!p) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    int i = 0;
    for (const cJSON *e = a->child; e; e = e->next, i++) {
        double x = cJSON_IsNumber(e) ? e->valuedouble : NAN;
        if (!isfinite(x) || fabs(x) > 3.4e38) {
            mem_free(p);
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: %s: item %d is not a finite number", path, key, i);
        }
        p[i] = (float)x;
    }
    *out = p;
    *count = n / group;
    return RTRT_OK;
}

rtrt_status rtrt_transfer_function_load(rtrt_context *ctx, const char *path, rtrt_transfer_function **out)
{
    *out = NULL;
    char *text;
    rtrt_status st = read_all(ctx, path, &text);
    if (st) return st;
    cJSON *root = cJSON_Parse(text);
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s:%d: not valid JSON", path, at ? line_of(text, at) : 1);
        mem_free(text);
        return st;
    }
    mem_free(text);
    const cJSON *preset = root;
    if (cJSON_IsArray(root)) preset = cJSON_GetArrayItem(root, 0);
    float *rgb = NULL, *op = NULL, *op2 = NULL;
    int nrgb = 0, nop = 0;
    if (!cJSON_IsObject(preset)) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: expected a ParaView colour map: an object with RGBPoints (or an array of them)",
                      path);
    } else if (!(st = points(ctx, path, preset, "RGBPoints", 4, 1, &rgb, &nrgb)) &&
               !(st = points(ctx, path, preset, "Points", 4, 0, &op, &nop))) {
        /* (x, opacity, midpoint, sharpness) -> (x, opacity) */
        if (op) {
            op2 = mem_malloc(sizeof(float) * 2 * (size_t)nop);
            if (!op2) st = ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
            for (int i = 0; op2 && i < nop; i++) op2[2 * i] = op[4 * i], op2[2 * i + 1] = op[4 * i + 1];
        }
        if (!st) {
            rtrt_tf_desc d = {rgb, nrgb, op2, op2 ? nop : 0, 0.0f};
            st = rtrt_transfer_function_create(ctx, &d, out);
            if (st) {
                /* the library's message, with the file in front */
                char msg[512];
                snprintf(msg, sizeof msg, "%s", rtrt_context_last_error(ctx));
                const char *key = strncmp(msg, "opacity", 7) == 0 ? "Points" : "RGBPoints";
                st = ctx_fail(ctx, st == RTRT_ERR_OUT_OF_MEMORY ? st : RTRT_ERR_PARSE, "%s: %s: %s", path, key, msg);
            }
        }
    }
    mem_free(rgb);
    mem_free(op);
    mem_free(op2);
    cJSON_Delete(root);
    return st;
}

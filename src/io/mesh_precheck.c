/* mesh_precheck.c — what a mesh file must pass before assimp sees it: a
 * regular file, and formats that declare their element counts up front
 * (OFF, PLY) must not claim more elements than their size can hold: assimp
 * allocates (and zeroes) the claimed counts before it reads a single
 * element (invalid/OutOfMemory.off of assimp's test models claims
 * 353535235358 vertices in 309 bytes, which wraps to 1.35e9: 16 GB zeroed,
 * then walked, minutes). */
#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../par/context.h"
#include "../core/memory.h"
#include "../core/text.h"
#include "mesh_precheck.h"

/* Parses a decimal count; saturates instead of wrapping (assimp's parser
 * wraps at 2^32, so a huge claim could become any number). */
static uint64_t parse_count(const char **p)
{
    uint64_t v = 0;
    while (isdigit((unsigned char)**p)) {
        v = v > (UINT64_MAX - 9) / 10 ? UINT64_MAX : v * 10 + (uint64_t)(**p - '0');
        (*p)++;
    }
    return v;
}

static void skip_blank_and_comments(const char **p, const char *end)
{
    for (;;) {
        while (*p < end && isspace((unsigned char)**p)) (*p)++;
        if (*p < end && **p == '#') {
            while (*p < end && **p != '\n') (*p)++;
            continue;
        }
        return;
    }
}

/* OFF: "[ST][C][N][4][n]OFF [dim] vertices faces edges"; the keyword may be
 * left out (then only a file called .off is one). A vertex line holds at
 * least its coordinates and a separator each ("0 0 0\n"), a face line at
 * least two bytes. */
static rtrt_status check_off(rtrt_context *ctx, const char *path, const char *head, size_t n, uint64_t size, int named_off)
{
    const char *p = head, *end = head + n;
    skip_blank_and_comments(&p, end);
    const char *kw = p;
    while (p < end && *p && strchr("STCN4n", *p) && p - kw < 6) p++;
    int has_dim = 0;
    for (const char *q = kw; q < p; q++) has_dim |= *q == 'n';
    if (end - p >= 3 && memcmp(p, "OFF", 3) == 0) {
        p += 3;
    } else {
        if (!named_off) return RTRT_OK;
        p = kw;
        has_dim = 0;
    }
    uint64_t dims = 3;
    skip_blank_and_comments(&p, end);
    if (has_dim) {
        dims = parse_count(&p);
        skip_blank_and_comments(&p, end);
    }
    if (!isdigit((unsigned char)*p)) return RTRT_OK; /* assimp will say what is wrong */
    uint64_t nv = parse_count(&p);
    skip_blank_and_comments(&p, end);
    uint64_t nf = isdigit((unsigned char)*p) ? parse_count(&p) : 0;
    if (dims < 1 || dims > 3) dims = 3;
    if (nv > UINT32_MAX || nv > size / (2 * dims) + 1)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the OFF header claims %llu vertices; %llu bytes cannot hold them", path,
                        (unsigned long long)nv, (unsigned long long)size);
    if (nf > UINT32_MAX || nf > size / 2 + 1)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the OFF header claims %llu faces; %llu bytes cannot hold them", path,
                        (unsigned long long)nf, (unsigned long long)size);
    return RTRT_OK;
}

/* Bytes one value of a PLY scalar type takes in a binary file; 0 if unknown. */
static unsigned ply_type_bytes(const char *t, size_t len)
{
    static const struct {
        const char *name;
        unsigned bytes;
    } types[] = {{"char", 1},  {"int8", 1},   {"uchar", 1},   {"uint8", 1},  {"short", 2}, {"int16", 2},
                 {"ushort", 2}, {"uint16", 2}, {"int", 4},     {"int32", 4},  {"uint", 4},  {"uint32", 4},
                 {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
        if (strlen(types[i].name) == len && memcmp(types[i].name, t, len) == 0) return types[i].bytes;
    return 0;
}

static int starts_word(const char *line, size_t len, const char *word)
{
    size_t n = strlen(word);
    return len >= n && memcmp(line, word, n) == 0 && (len == n || isspace((unsigned char)line[n]));
}

/* PLY: the header must end in an end_header line (assimp's parser loops
 * forever on a header that never ends, "end_header2" included); every
 * "element NAME COUNT" needs COUNT times the
 * least bytes one element can take: in ASCII two a value (a digit and a
 * separator), in binary the sizes of its scalar properties (a list at least
 * its count). */
static rtrt_status check_ply(rtrt_context *ctx, const char *path, const char *head, size_t n, uint64_t size)
{
    const char *p = head, *end = head + n;
    int binary = 0, line_no = 0, ended = 0;
    uint64_t need = 0, count = 0, per = 0;
    const char *elem = "";
    int elem_len = 0;
    while (p < end) {
        const char *line = p;
        while (p < end && *p != '\n') p++;
        size_t len = (size_t)(p - line);
        if (p < end) p++;
        line_no++;
        while (len > 0 && isspace((unsigned char)line[len - 1])) len--;
        if (line_no == 1 || len == 0) continue; /* "ply", checked by the caller */
        /* a header is text: assimp's PLY parser corrupts its heap on an
         * element line holding binary bytes (found by fuzzing) */
        for (size_t i = 0; i < len; i++)
            if (!isprint((unsigned char)line[i]) && line[i] != '\t' && line[i] != '\r')
                return ctx_fail(ctx, RTRT_ERR_PARSE, "%s:%d: the PLY header holds a byte that is not text (0x%02x)", path,
                                line_no, (unsigned char)line[i]);
        /* other lines are free text to assimp (Blender writes some) */
        ended = starts_word(line, len, "end_header");
        if (len >= 6 && memcmp(line, "format", 6) == 0) binary = !memmem(line, len, "ascii", 5);
        int is_elem = len > 8 && memcmp(line, "element ", 8) == 0;
        int is_end = ended;
        if (is_elem || is_end) {
            /* close the previous element: an element needs at least one byte */
            if (count && (per == 0 ? count : count > UINT64_MAX / per ? UINT64_MAX : count * per) > size)
                return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the PLY header claims %llu %.*s elements; %llu bytes cannot hold them",
                                path, (unsigned long long)count, elem_len, elem, (unsigned long long)size);
            uint64_t add = per == 0 ? count : count > UINT64_MAX / per ? UINT64_MAX : count * per;
            need = need > UINT64_MAX - add ? UINT64_MAX : need + add;
            count = per = 0;
        }
        if (is_end) break;
        if (is_elem) {
            const char *q = line + 8, *le = line + len;
            while (q < le && *q == ' ') q++;
            elem = q;
            while (q < le && *q != ' ') q++;
            elem_len = (int)(q - elem);
            while (q < le && *q == ' ') q++;
            count = parse_count(&q);
            if (count > UINT32_MAX)
                return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the PLY header claims %llu %.*s elements, more than a 32-bit count",
                                path, (unsigned long long)count, elem_len, elem);
        } else if (len > 9 && memcmp(line, "property ", 9) == 0) {
            const char *t = line + 9, *le = line + len;
            int list = le - t > 5 && memcmp(t, "list ", 5) == 0;
            if (list) t += 5;
            const char *te = t;
            while (te < le && *te != ' ') te++;
            unsigned b = ply_type_bytes(t, (size_t)(te - t));
            per += binary ? (b ? b : 1) : 2;
        }
    }
    if (!ended)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the PLY header has no end_header line%s", path,
                        (uint64_t)n < size ? " in its first 64 KB" : "");
    if (need > size)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the PLY header claims %llu bytes of elements; the file has %llu", path,
                        (unsigned long long)need, (unsigned long long)size);
    return RTRT_OK;
}

rtrt_status mesh_precheck(rtrt_context *ctx, const char *path)
{
    struct stat sb;
    if (stat(path, &sb) != 0 || access(path, R_OK) != 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open mesh file", path);
    if (!S_ISREG(sb.st_mode)) return ctx_fail(ctx, RTRT_ERR_IO, "%s: not a regular file", path);
    if (sb.st_size == 0) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: cannot read mesh: the file is empty", path);
    FILE *f = fopen(path, "rb");
    if (!f) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open mesh file", path);
    /* headers fit in a few KB; a PLY header must end within this much */
    static const size_t head_cap = 65536;
    char *head = mem_malloc(head_cap + 1);
    if (!head) {
        fclose(f);
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    size_t n = fread(head, 1, head_cap, f);
    fclose(f);
    head[n] = '\0';
    rtrt_status st = RTRT_OK;
    uint64_t size = (uint64_t)sb.st_size;
    /* assimp takes the magic in any case and with anything after it ("pLy",
     * "ply\x01": fuzz_mesh found both looping in its parser) */
    if (n >= 4 && strncasecmp(head, "ply", 3) == 0)
        st = check_ply(ctx, path, head, n, size);
    else
        st = check_off(ctx, path, head, n, size, text_has_suffix(path, ".off"));
    mem_free(head);
    return st;
}

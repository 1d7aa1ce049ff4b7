/* mesh_fast.c — plain OBJ and PLY files read without assimp.
 *
 * assimp costs a whole-process start-up of its own (a C++ library of every
 * format) and, on a 200 KB OBJ, tens of milliseconds of buffers; the 1M
 * triangle PLY goes through three copies. Most meshes rtrt meets are one
 * object of v/vn/vt/f lines, or a PLY of positions, normals, UVs and faces:
 * those are read here in one pass, strictly (a malformed line is an error
 * naming file:line), and everything else is declined, untouched, for
 * assimp (materials, groups, other PLY elements or properties, vertex
 * colours, the other OBJ statements).
 *
 * The result must be the triangles assimp gives (test_mesh_fast compares
 * the two on every test mesh and on broken inputs), so numbers in text are
 * parsed exactly as assimp's fast_atoreal_move does (integer part, then up
 * to 15 fraction digits times a table power of ten, in float arithmetic):
 * not correctly rounded, but the same bits, so images stay identical. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <stdatomic.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/memory.h"
#include "../core/text.h"
#include "../par/context.h"
#include "../par/parallel_for.h"
#include "mesh_fast.h"

int mesh_fast_disabled;

/* assimp's default materials for a file without one, as rtrt's
 * convert_material makes them (test_mesh_fast holds them to it): OBJ's
 * diffuse 0.6 grey (ObjFileImporter), PLY's white with a white highlight
 * and no exponent, so rtrt's default one (PlyLoader) */
static const rtrt_material obj_default_material = {RTRT_MATERIAL_DIFFUSE, {0.6f, 0.6f, 0.6f}, {0, 0, 0}, RTRT_DEFAULT_SHININESS};
static const rtrt_material ply_default_material = {RTRT_MATERIAL_PHONG, {1, 1, 1}, {1, 1, 1}, RTRT_DEFAULT_SHININESS};

/* ---- numbers, as assimp reads them ---- */

static const double atof_table[16] = {0.0,   0.1,   0.01,  0.001,  0.0001,  1e-5,  1e-6,  1e-7,
                                      1e-8,  1e-9,  1e-10, 1e-11,  1e-12,   1e-13, 1e-14, 1e-15};

/* assimp's strtoul10_64: digits; with max, at most *max of them count (the
 * rest are skipped) and *max says how many did. -1 on no digit or overflow. */
static int parse_u64(const char **pp, uint64_t *out, unsigned *max)
{
    const char *p = *pp;
    if (*p < '0' || *p > '9') return -1;
    uint64_t v = 0;
    unsigned cur = 0;
    while (*p >= '0' && *p <= '9') {
        uint64_t nv = v * 10 + (uint64_t)(*p - '0');
        if (nv < v) return -1;
        v = nv;
        p++;
        cur++;
        if (max && *max == cur) {
            while (*p >= '0' && *p <= '9') p++;
            break;
        }
    }
    if (max) *max = cur;
    *pp = p;
    *out = v;
    return 0;
}

/* One real number the way assimp's fast_atoreal_move<REAL> reads it (in
 * REAL's arithmetic: float for OBJ and PLY float properties, double for
 * PLY double ones); -1 when it is not one. nan and inf(inity) are read as
 * assimp reads them: mesh_load.c then says which vertex is not finite. */
#define DEFINE_PARSE_REAL(NAME, REAL, POW)                                                 \
    static int NAME(const char **pp, REAL *out)                                             \
    {                                                                                       \
        const char *p = *pp;                                                                \
        int inv = *p == '-';                                                                \
        if (inv || *p == '+') p++;                                                          \
        /* the names only where a letter starts them: two calls a number were \
         * a tenth of reading a plain OBJ */                                                \
        if ((*p | 0x20) == 'n' && strncasecmp(p, "nan", 3) == 0) {                          \
            *out = NAN;                                                                     \
            *pp = p + 3;                                                                    \
            return 0;                                                                       \
        }                                                                                   \
        if ((*p | 0x20) == 'i' && strncasecmp(p, "inf", 3) == 0) {                          \
            *out = inv ? -INFINITY : INFINITY;                                              \
            p += 3;                                                                         \
            if (strncasecmp(p, "inity", 5) == 0) p += 5;                                    \
            *pp = p;                                                                        \
            return 0;                                                                       \
        }                                                                                   \
        if (!(*p >= '0' && *p <= '9') && !(*p == '.' && p[1] >= '0' && p[1] <= '9')) return -1; \
        REAL f = 0;                                                                         \
        uint64_t u;                                                                         \
        if (*p != '.') {                                                                    \
            if (parse_u64(&p, &u, NULL)) return -1;                                         \
            f = (REAL)u;                                                                    \
        }                                                                                   \
        if (*p == '.' && p[1] >= '0' && p[1] <= '9') {                                      \
            p++;                                                                            \
            unsigned diff = 15;                                                             \
            if (parse_u64(&p, &u, &diff)) return -1;                                        \
            double pl = (double)u * atof_table[diff];                                       \
            f += (REAL)pl;                                                                  \
        } else if (*p == '.') {                                                             \
            p++;                                                                            \
        }                                                                                   \
        if (*p == 'e' || *p == 'E') {                                                       \
            p++;                                                                            \
            int einv = *p == '-';                                                           \
            if (einv || *p == '+') p++;                                                     \
            if (parse_u64(&p, &u, NULL)) return -1;                                         \
            REAL e = (REAL)u;                                                               \
            if (einv) e = -e;                                                               \
            f *= POW((REAL)10.0, e);                                                        \
        }                                                                                   \
        if (inv) f = -f;                                                                    \
        *pp = p;                                                                            \
        *out = f;                                                                           \
        return 0;                                                                           \
    }
DEFINE_PARSE_REAL(parse_real, float, powf)
DEFINE_PARSE_REAL(parse_real_d, double, pow)

static int parse_long(const char **pp, long long *out)
{
    const char *p = *pp;
    int neg = *p == '-';
    if (neg || *p == '+') p++;
    uint64_t u;
    if (parse_u64(&p, &u, NULL) || u > (uint64_t)INT64_MAX) return -1;
    *out = neg ? -(long long)u : (long long)u;
    *pp = p;
    return 0;
}

/* ---- the reader's state ---- */

typedef struct reader {
    rtrt_context *ctx;
    const char *path;
    char *text; /* the file, NUL-terminated */
    size_t size;
    size_t mapped; /* text is the file's pages mapped (these bytes), not a copy */
    size_t line;
} reader;

static rtrt_status bad(reader *R, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static rtrt_status bad(reader *R, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return ctx_fail(R->ctx, RTRT_ERR_PARSE, "%s:%zu: %s", R->path, R->line, msg);
}

static rtrt_status oom(reader *R) { return ctx_fail(R->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory"); }

/* A growable array of floats or unsigneds. */
typedef struct fbuf {
    float *v;
    size_t n, cap;
} fbuf;
typedef struct ubuf {
    unsigned *v;
    size_t n, cap;
} ubuf;

static int grow(void **v, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap) return 0;
    size_t c = *cap ? *cap : 256;
    while (c < need) c *= 2;
    void *p = mem_realloc(*v, c * elem);
    if (!p) return -1;
    *v = p;
    *cap = c;
    return 0;
}

static int is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
static const char *skip_blank(const char *p)
{
    while (is_blank(*p)) p++;
    return p;
}

/* ---- the mesh, as assimp's ---- */

static rtrt_status alloc_mesh(reader *R, mesh_fast *out, size_t nv, size_t nf, size_t ncorners, int with_n, int with_uv)
{
    struct aiMesh *m = &out->mesh;
    if (nv > UINT32_MAX || nf > UINT32_MAX || ncorners > UINT32_MAX) return bad(R, "more elements than rtrt reads");
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON;
    m->mNumVertices = (unsigned)nv;
    m->mNumFaces = (unsigned)nf;
    m->mVertices = mem_malloc((nv + 1) * sizeof *m->mVertices);
    m->mNormals = with_n ? mem_malloc((nv + 1) * sizeof *m->mNormals) : NULL;
    m->mTextureCoords[0] = with_uv ? mem_malloc((nv + 1) * sizeof *m->mTextureCoords[0]) : NULL;
    m->mNumUVComponents[0] = with_uv ? 2 : 0;
    m->mFaces = mem_malloc((nf + 1) * sizeof *m->mFaces);
    out->corner_pool = mem_malloc((ncorners + 1) * sizeof *out->corner_pool);
    if (!m->mVertices || (with_n && !m->mNormals) || (with_uv && !m->mTextureCoords[0]) || !m->mFaces ||
        !out->corner_pool)
        return oom(R);
    return RTRT_OK;
}

void mesh_fast_free(mesh_fast *m)
{
    mem_free(m->mesh.mVertices);
    mem_free(m->mesh.mNormals);
    mem_free(m->mesh.mTextureCoords[0]);
    mem_free(m->mesh.mFaces);
    mem_free(m->corner_pool);
    memset(m, 0, sizeof *m);
}

/* ---- OBJ ---- */

/* A face corner: v, v/t, v//n or v/t/n (1-based, or negative: counted back
 * from the last one read). form: bit 0 a texture index, bit 1 a normal. */
typedef struct corner {
    long long v, t, n;
} corner;

static int parse_corner(const char **pp, corner *c, int *form)
{
    const char *p = *pp;
    c->t = c->n = 0;
    *form = 0;
    if (parse_long(&p, &c->v)) return -1;
    if (*p == '/') {
        p++;
        if (*p != '/') {
            if (parse_long(&p, &c->t)) return -1;
            *form |= 1;
        }
        if (*p == '/') {
            p++;
            if (parse_long(&p, &c->n)) return -1;
            *form |= 2;
        }
    }
    if (*p && !is_blank(*p) && *p != '\n') return -1;
    *pp = p;
    return 0;
}

/* An index of a corner, 0-based, checked against what has been read so far. */
static int resolve(long long i, size_t count, unsigned *out)
{
    long long r = i > 0 ? i - 1 : (long long)count + i;
    if (i == 0 || r < 0 || r >= (long long)count) return -1;
    *out = (unsigned)r;
    return 0;
}

/* n floats of a v/vn/vt line; min..max of them (vt: 2 or 3). Returns the
 * count read, -1 on a malformed number, -2 on a count out of range, -3 on
 * what assimp reads its own way (a comment after the numbers, a number
 * starting with its point: assimp drops such a vertex). */
static int parse_floats(const char **pp, float *v, int min, int max)
{
    const char *p = *pp;
    int n = 0;
    for (;;) {
        p = skip_blank(p);
        if (!*p || *p == '\n') break;
        if (*p == '#' || *p == '.' || ((*p == '-' || *p == '+') && p[1] == '.')) return -3;
        if (n == max) return -2;
        if (parse_real(&p, &v[n])) return -1;
        if (*p && !is_blank(*p) && *p != '\n') return -1;
        n++;
    }
    *pp = p;
    return n < min ? -2 : n;
}

static rtrt_status read_obj(reader *R, mesh_fast *out, int *taken)
{
    fbuf pos = {0}, nrm = {0}, uv = {0};
    /* corners as (v, t, n) triples, resolved; faces as corner counts */
    ubuf corners = {0}, faces = {0};
    int form = -1; /* every corner of the file has the same form (assimp's per-mesh arrays need it) */
    rtrt_status st = RTRT_OK;
    *taken = 1;
    const char *p = R->text;
    R->line = 0;
    while (!st && *p) {
        R->line++;
        const char *eol = strchr(p, '\n');
        const char *next = eol ? eol + 1 : p + strlen(p);
        p = skip_blank(p);
        if (*p == '#' || *p == '\n' || !*p) {
            p = next;
            continue;
        }
        const char *kw = p;
        while (*p && !is_blank(*p) && *p != '\n') p++;
        size_t kl = (size_t)(p - kw);
        float v[6];
        int n;
        if (kl == 1 && kw[0] == 'v') {
            n = parse_floats(&p, v, 1, 6);
            /* 4 (homogeneous) or 6 (with a colour) are assimp's */
            if (n == -3 || n == 4 || n == 6) {
                *taken = 0;
                break;
            }
            if (n != 3) {
                st = bad(R, "a vertex is three numbers");
                break;
            }
            if (grow((void **)&pos.v, &pos.cap, pos.n + 3, sizeof(float))) st = oom(R);
            if (!st) memcpy(pos.v + pos.n, v, 3 * sizeof(float)), pos.n += 3;
        } else if (kl == 2 && kw[0] == 'v' && (kw[1] == 'n' || kw[1] == 't')) {
            int is_n = kw[1] == 'n';
            if ((n = parse_floats(&p, v, is_n ? 3 : 2, 3)) == -3) {
                *taken = 0;
                break;
            }
            if (n < 0) {
                st = bad(R, is_n ? "a normal is three numbers" : "a texture coordinate is two or three numbers");
                break;
            }
            fbuf *b = is_n ? &nrm : &uv;
            int k = is_n ? 3 : 2;
            if (grow((void **)&b->v, &b->cap, b->n + (size_t)k, sizeof(float))) st = oom(R);
            if (!st) memcpy(b->v + b->n, v, (size_t)k * sizeof(float)), b->n += (size_t)k;
        } else if (kl == 1 && kw[0] == 'f') {
            unsigned count = 0;
            for (;;) {
                p = skip_blank(p);
                if (!*p || *p == '\n') break;
                if (*p == '#') {
                    *taken = 0; /* assimp refuses a comment after a face */
                    break;
                }
                corner c;
                int f;
                if (parse_corner(&p, &c, &f)) {
                    st = bad(R, "a face corner is v, v/t, v//n or v/t/n (integers)");
                    break;
                }
                if (form >= 0 && f != form) {
                    *taken = 0; /* mixed forms: assimp's */
                    break;
                }
                form = f;
                unsigned r[3] = {0, 0, 0};
                if (resolve(c.v, pos.n / 3, &r[0]) || ((f & 1) && resolve(c.t, uv.n / 2, &r[1])) ||
                    ((f & 2) && resolve(c.n, nrm.n / 3, &r[2]))) {
                    st = bad(R, "a face names a vertex, texture coordinate or normal that is not defined before it");
                    break;
                }
                if (grow((void **)&corners.v, &corners.cap, corners.n + 3, sizeof(unsigned))) {
                    st = oom(R);
                    break;
                }
                memcpy(corners.v + corners.n, r, sizeof r);
                corners.n += 3;
                count++;
            }
            if (st || !*taken) break;
            if (count < 3) {
                *taken = 0; /* points and lines: assimp's */
                break;
            }
            if (grow((void **)&faces.v, &faces.cap, faces.n + 1, sizeof(unsigned))) st = oom(R);
            if (!st) faces.v[faces.n++] = count;
        } else if (kl == 1 && kw[0] == 's') {
            /* smoothing groups: assimp does not use them either */
        } else {
            *taken = 0; /* mtllib, usemtl, o, g, l, curves ...: assimp's */
            break;
        }
        p = next;
    }
    /* vt or vn lines the faces never use: assimp still makes arrays of them */
    if (!st && *taken && ((uv.n && !(form & 1)) || (nrm.n && !(form & 2)))) *taken = 0;
    if (!st && *taken) {
        int with_uv = form >= 0 && (form & 1), with_n = form >= 0 && (form & 2);
        size_t nc = corners.n / 3;
        /* assimp's OBJ meshes have one vertex per face corner */
        st = alloc_mesh(R, out, nc, faces.n, nc, with_n, with_uv);
        struct aiMesh *m = &out->mesh;
        for (size_t k = 0; !st && k < nc; k++) {
            const unsigned *r = corners.v + 3 * k;
            m->mVertices[k] = (struct aiVector3D){pos.v[3 * r[0]], pos.v[3 * r[0] + 1], pos.v[3 * r[0] + 2]};
            if (with_n) m->mNormals[k] = (struct aiVector3D){nrm.v[3 * r[2]], nrm.v[3 * r[2] + 1], nrm.v[3 * r[2] + 2]};
            if (with_uv) m->mTextureCoords[0][k] = (struct aiVector3D){uv.v[2 * r[1]], uv.v[2 * r[1] + 1], 0};
            out->corner_pool[k] = (unsigned)k;
        }
        for (size_t f = 0, k = 0; !st && f < faces.n; k += faces.v[f], f++)
            m->mFaces[f] = (struct aiFace){faces.v[f], out->corner_pool + k};
    }
    mem_free(pos.v);
    mem_free(nrm.v);
    mem_free(uv.v);
    mem_free(corners.v);
    mem_free(faces.v);
    return st;
}

/* ---- PLY ---- */

typedef enum ply_type { PLY_NONE, PLY_I8, PLY_U8, PLY_I16, PLY_U16, PLY_I32, PLY_U32, PLY_F32, PLY_F64 } ply_type;

static ply_type ply_type_of(const char *s, size_t n)
{
    static const struct {
        const char *name;
        ply_type t;
    } names[] = {{"char", PLY_I8},    {"int8", PLY_I8},    {"uchar", PLY_U8},   {"uint8", PLY_U8},   {"short", PLY_I16},
                 {"int16", PLY_I16},  {"ushort", PLY_U16}, {"uint16", PLY_U16}, {"int", PLY_I32},    {"int32", PLY_I32},
                 {"uint", PLY_U32},   {"uint32", PLY_U32}, {"float", PLY_F32},  {"float32", PLY_F32}, {"double", PLY_F64},
                 {"float64", PLY_F64}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strlen(names[i].name) == n && memcmp(names[i].name, s, n) == 0) return names[i].t;
    return PLY_NONE;
}

static size_t ply_size(ply_type t)
{
    static const size_t sz[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};
    return sz[t];
}

/* What a vertex property is for rtrt. */
enum { VP_X, VP_Y, VP_Z, VP_NX, VP_NY, VP_NZ, VP_U, VP_V, VP_COUNT };

static int vertex_role(const char *s, size_t n)
{
    static const struct {
        const char *name;
        int role;
    } names[] = {{"x", VP_X},         {"y", VP_Y},         {"z", VP_Z},         {"nx", VP_NX},
                 {"ny", VP_NY},       {"nz", VP_NZ},       {"u", VP_U},         {"v", VP_V},
                 {"s", VP_U},         {"t", VP_V},         {"texture_u", VP_U}, {"texture_v", VP_V},
                 {"texture_s", VP_U}, {"texture_t", VP_V}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strlen(names[i].name) == n && memcmp(names[i].name, s, n) == 0) return names[i].role;
    return -1;
}

enum { PLY_MAX_VPROPS = 16 };

typedef struct ply_header {
    int format; /* 0 ascii, 1 binary little-endian, 2 binary big-endian */
    uint64_t nv, nf;
    int nprops;
    ply_type ptype[PLY_MAX_VPROPS];
    int prole[PLY_MAX_VPROPS];
    int have[VP_COUNT];
    ply_type count_type, index_type;
    const char *body;
} ply_header;

/* The next word of a header line, into w/wl; 0 at the line's end. */
static int header_word(const char **pp, const char **w, size_t *wl)
{
    const char *p = skip_blank(*pp);
    *w = p;
    while (*p && !is_blank(*p) && *p != '\n') p++;
    *wl = (size_t)(p - *w);
    *pp = p;
    return *wl > 0;
}

static int word_is(const char *w, size_t wl, const char *s) { return wl == strlen(s) && memcmp(w, s, wl) == 0; }

/* The header: "ply", a format, one vertex element of scalar properties
 * rtrt knows, one face element of one list, end_header. 0: read into h;
 * 1: declined (assimp's); an error otherwise. */
static rtrt_status read_ply_header(reader *R, ply_header *h, int *taken)
{
    const char *p = R->text;
    int element = 0; /* 0 none yet, 1 vertex, 2 face */
    int saw_format = 0, face_props = 0;
    *taken = 0;
    R->line = 0;
    memset(h, 0, sizeof *h);
    for (;;) {
        R->line++;
        const char *eol = strchr(p, '\n');
        if (!eol) return RTRT_OK; /* no end_header: assimp's message */
        const char *w;
        size_t wl;
        const char *q = p;
        if (!header_word(&q, &w, &wl)) return RTRT_OK;
        if (R->line == 1) {
            if (!word_is(w, wl, "ply")) return RTRT_OK;
        } else if (word_is(w, wl, "format")) {
            header_word(&q, &w, &wl);
            if (word_is(w, wl, "ascii"))
                h->format = 0;
            else if (word_is(w, wl, "binary_little_endian"))
                h->format = 1;
            else if (word_is(w, wl, "binary_big_endian"))
                h->format = 2;
            else
                return RTRT_OK;
            saw_format = 1;
        } else if (word_is(w, wl, "comment") || word_is(w, wl, "obj_info")) {
        } else if (word_is(w, wl, "element")) {
            header_word(&q, &w, &wl);
            int which = word_is(w, wl, "vertex") ? 1 : word_is(w, wl, "face") ? 2 : 0;
            if (which != element + 1) return RTRT_OK; /* other elements, or another order: assimp's */
            element = which;
            const char *w2;
            size_t wl2;
            header_word(&q, &w2, &wl2);
            const char *c = w2;
            uint64_t n;
            if (parse_u64(&c, &n, NULL) || c != w2 + wl2) return RTRT_OK;
            if (which == 1)
                h->nv = n;
            else
                h->nf = n;
        } else if (word_is(w, wl, "property")) {
            header_word(&q, &w, &wl);
            if (element == 1) {
                ply_type t = ply_type_of(w, wl);
                if (t == PLY_NONE || h->nprops == PLY_MAX_VPROPS) return RTRT_OK;
                header_word(&q, &w, &wl);
                int role = vertex_role(w, wl);
                if (role < 0 || h->have[role]) return RTRT_OK; /* colours and the like: assimp's */
                h->have[role] = 1;
                h->ptype[h->nprops] = t;
                h->prole[h->nprops++] = role;
            } else if (element == 2) {
                if (!word_is(w, wl, "list") || face_props++) return RTRT_OK;
                header_word(&q, &w, &wl);
                h->count_type = ply_type_of(w, wl);
                header_word(&q, &w, &wl);
                h->index_type = ply_type_of(w, wl);
                header_word(&q, &w, &wl);
                if (h->count_type == PLY_NONE || h->count_type >= PLY_F32 || h->index_type == PLY_NONE ||
                    h->index_type >= PLY_F32 || !(word_is(w, wl, "vertex_indices") || word_is(w, wl, "vertex_index")))
                    return RTRT_OK;
            } else {
                return RTRT_OK;
            }
        } else if (word_is(w, wl, "end_header")) {
            h->body = eol + 1;
            break;
        } else {
            return RTRT_OK;
        }
        p = eol + 1;
    }
    /* positions whole, normals whole or none, UVs whole or none, and faces */
    if (!saw_format || element != 2 || !face_props || !(h->have[VP_X] && h->have[VP_Y] && h->have[VP_Z]) ||
        h->have[VP_NX] + h->have[VP_NY] + h->have[VP_NZ] == 1 || h->have[VP_NX] + h->have[VP_NY] + h->have[VP_NZ] == 2 ||
        h->have[VP_U] != h->have[VP_V])
        return RTRT_OK;
    *taken = 1;
    return RTRT_OK;
}

/* One binary scalar as a double (ints exactly). */
static double binary_value(const unsigned char *b, ply_type t, int big)
{
    unsigned char x[8];
    size_t n = ply_size(t);
    for (size_t i = 0; i < n; i++) x[i] = big ? b[n - 1 - i] : b[i];
    switch (t) {
    case PLY_I8: return (int8_t)x[0];
    case PLY_U8: return x[0];
    case PLY_I16: { int16_t v; memcpy(&v, x, 2); return v; }
    case PLY_U16: { uint16_t v; memcpy(&v, x, 2); return v; }
    case PLY_I32: { int32_t v; memcpy(&v, x, 4); return v; }
    case PLY_U32: { uint32_t v; memcpy(&v, x, 4); return v; }
    case PLY_F32: { float v; memcpy(&v, x, 4); return v; }
    case PLY_F64: { double v; memcpy(&v, x, 8); return v; }
    default: return 0;
    }
}

/* One ASCII value: floats as assimp reads them, integers exactly; *line
 * counts the line ends passed. */
static int ascii_value(const char **pp, ply_type t, double *out, size_t *line)
{
    const char *p = *pp;
    while (is_blank(*p) || *p == '\n') *line += *p++ == '\n';
    if (t == PLY_F64) {
        if (parse_real_d(&p, out)) return -1;
    } else if (t == PLY_F32) {
        float f;
        if (parse_real(&p, &f)) return -1;
        *out = f;
    } else {
        long long v;
        if (parse_long(&p, &v)) return -1;
        *out = (double)v;
    }
    if (*p && !is_blank(*p) && *p != '\n') return -1;
    *pp = p;
    return 0;
}

/* The body of a binary little-endian PLY in chunks on every worker, where
 * each element's place is known: float vertices always, faces when every
 * one is a triangle of 32-bit indices. The values are the serial loops'. */
#define BODY_CHUNK (1u << 16)

typedef struct body_job {
    const ply_header *h;
    struct aiMesh *m;
    unsigned *pool;
    const unsigned char *at; /* the first vertex or face */
    size_t vstride;
    atomic_int irregular; /* a face that is not a triangle of vertices in range */
} body_job;

static void vertices_task(void *arg, uint32_t c, int worker)
{
    (void)worker;
    body_job *j = arg;
    const ply_header *h = j->h;
    struct aiMesh *m = j->m;
    uint64_t e = (uint64_t)(c + 1) * BODY_CHUNK < h->nv ? (uint64_t)(c + 1) * BODY_CHUNK : h->nv;
    for (uint64_t v = (uint64_t)c * BODY_CHUNK; v < e; v++) {
        const unsigned char *b = j->at + v * j->vstride;
        float val[VP_COUNT] = {0};
        for (int i = 0; i < h->nprops; i++) memcpy(&val[h->prole[i]], b + 4 * i, 4);
        m->mVertices[v] = (struct aiVector3D){val[VP_X], val[VP_Y], val[VP_Z]};
        if (m->mNormals) m->mNormals[v] = (struct aiVector3D){val[VP_NX], val[VP_NY], val[VP_NZ]};
        if (m->mTextureCoords[0]) m->mTextureCoords[0][v] = (struct aiVector3D){val[VP_U], val[VP_V], 0};
    }
}

static void faces_task(void *arg, uint32_t c, int worker)
{
    (void)worker;
    body_job *j = arg;
    const ply_header *h = j->h;
    int u32 = h->index_type == PLY_U32;
    uint64_t e = (uint64_t)(c + 1) * BODY_CHUNK < h->nf ? (uint64_t)(c + 1) * BODY_CHUNK : h->nf;
    for (uint64_t f = (uint64_t)c * BODY_CHUNK; f < e; f++) {
        const unsigned char *b = j->at + 13 * f;
        uint32_t c3[3];
        memcpy(c3, b + 1, sizeof c3);
        int ok = b[0] == 3;
        for (int k = 0; k < 3; k++) ok &= (u32 || c3[k] < 0x80000000u) && (uint64_t)c3[k] < h->nv;
        if (!ok) {
            atomic_store_explicit(&j->irregular, 1, memory_order_relaxed);
            return;
        }
        unsigned *p = j->pool + 3 * f;
        p[0] = c3[0], p[1] = c3[1], p[2] = c3[2];
        j->m->mFaces[f] = (struct aiFace){3, p};
    }
}

/* 0, or -1 out of memory. */
static int body_parallel(const reader *R, uint64_t n, parallel_item_fn fn, body_job *j)
{
    return parallel_for(R->ctx ? R->ctx->pool : NULL, (uint32_t)((n + BODY_CHUNK - 1) / BODY_CHUNK), fn, j);
}

static rtrt_status read_ply(reader *R, mesh_fast *out, int *taken)
{
    ply_header h;
    rtrt_status st = read_ply_header(R, &h, taken);
    if (st || !*taken) return st;
    int big = h.format == 2, ascii = h.format == 0;
    R->line++; /* the body's first line: R->line counts the line ends passed from here */
    const unsigned char *b = (const unsigned char *)h.body, *end = (const unsigned char *)R->text + R->size;
    const char *p = h.body;
    size_t vstride = 0;
    for (int i = 0; i < h.nprops; i++) vstride += ply_size(h.ptype[i]);
    if (h.nv > UINT32_MAX || h.nf > UINT32_MAX) return bad(R, "more elements than rtrt reads");
    /* corners are counted while reading; faces of three are the rule, so
     * that is what is allocated first */
    st = alloc_mesh(R, out, h.nv, h.nf, 3 * h.nf, h.have[VP_NX], h.have[VP_U]);
    struct aiMesh *m = &out->mesh;
    size_t pool_cap = 3 * h.nf + 1, pool_n = 0;
    /* The common binary layout (little-endian floats, faces of a uchar
     * count and 32-bit indices) is read straight: the same values the
     * general path's double round trip gives (floats and 32-bit integers
     * are exact in a double), a tenth of the work on the 1M knot. */
    int all_f32 = !ascii && !big && (size_t)(end - b) >= vstride * h.nv;
    for (int i = 0; i < h.nprops; i++) all_f32 &= h.ptype[i] == PLY_F32;
    body_job bj = {&h, m, out->corner_pool, b, vstride, 0};
    if (!st && all_f32) {
        st = body_parallel(R, h.nv, vertices_task, &bj) ? oom(R) : RTRT_OK;
        b += vstride * h.nv;
    }
    for (uint64_t v = 0; !st && !all_f32 && v < h.nv; v++) {
        float val[VP_COUNT] = {0};
        for (int i = 0; i < h.nprops; i++) {
            double d;
            if (ascii) {
                if (ascii_value(&p, h.ptype[i], &d, &R->line)) {
                    st = bad(R, "vertex %llu: property %d is not a number", (unsigned long long)v, i);
                    break;
                }
            } else {
                if ((size_t)(end - b) < vstride) {
                    st = ctx_fail(R->ctx, RTRT_ERR_PARSE, "%s: the file ends in vertex %llu of %llu", R->path,
                                  (unsigned long long)v, (unsigned long long)h.nv);
                    break;
                }
                d = binary_value(b, h.ptype[i], big);
                b += ply_size(h.ptype[i]);
            }
            val[h.prole[i]] = (float)d;
        }
        if (st) break;
        m->mVertices[v] = (struct aiVector3D){val[VP_X], val[VP_Y], val[VP_Z]};
        if (m->mNormals) m->mNormals[v] = (struct aiVector3D){val[VP_NX], val[VP_NY], val[VP_NZ]};
        if (m->mTextureCoords[0]) m->mTextureCoords[0][v] = (struct aiVector3D){val[VP_U], val[VP_V], 0};
    }
    size_t csz = ply_size(h.count_type), isz = ply_size(h.index_type);
    int tri32 = !ascii && !big && h.count_type == PLY_U8 && (h.index_type == PLY_I32 || h.index_type == PLY_U32);
    uint64_t first_face = 0;
    if (!st && tri32 && h.nf && (size_t)(end - b) / 13 >= h.nf && 3 * h.nf < pool_cap) {
        /* every face a triangle, as most files are: then face f is at 13 f
         * and its chunk can be read on any worker; if one is not (or names
         * a vertex out of range), the loop below reads them all again */
        bj.at = b;
        if (body_parallel(R, h.nf, faces_task, &bj)) {
            st = oom(R);
        } else if (!atomic_load(&bj.irregular)) {
            pool_n = 3 * h.nf;
            b += 13 * h.nf;
            first_face = h.nf; /* all read: the loop below has nothing left */
        }
    }
    for (uint64_t f = first_face; !st && f < h.nf; f++) {
        if (tri32 && (size_t)(end - b) >= 13 && b[0] == 3 && pool_n + 3 < pool_cap) {
            /* a triangle whose corners are in range; anything else takes
             * the general path below, which says what is wrong */
            uint32_t c3[3];
            memcpy(c3, b + 1, sizeof c3);
            int ok = 1;
            for (int k = 0; k < 3; k++)
                ok &= (h.index_type == PLY_U32 || c3[k] < 0x80000000u) && (uint64_t)c3[k] < h.nv;
            if (ok) {
                unsigned *c = out->corner_pool + pool_n;
                c[0] = c3[0], c[1] = c3[1], c[2] = c3[2];
                m->mFaces[f] = (struct aiFace){3, c};
                pool_n += 3;
                b += 13;
                continue;
            }
        }
        double dn;
        if (ascii ? ascii_value(&p, h.count_type, &dn, &R->line) : (size_t)(end - b) < csz) {
            st = ascii ? bad(R, "face %llu of %llu: no corner count", (unsigned long long)f, (unsigned long long)h.nf)
                       : ctx_fail(R->ctx, RTRT_ERR_PARSE, "%s: the file ends in face %llu of %llu", R->path,
                                  (unsigned long long)f, (unsigned long long)h.nf);
            break;
        }
        if (!ascii) dn = binary_value(b, h.count_type, big), b += csz;
        /* a corner takes isz bytes in binary, two at least in text: a count
         * the rest of the file cannot hold is refused before anything grows */
        size_t left = ascii ? (size_t)(R->text + R->size - p) / 2 : (size_t)(end - b) / isz;
        if (dn < 0 || dn > (double)left) {
            const char *why = dn < 0 ? "a negative corner count" : "more corners than the rest of the file holds";
            st = ascii ? bad(R, "face %llu: %s", (unsigned long long)f, why)
                       : ctx_fail(R->ctx, RTRT_ERR_PARSE, "%s: face %llu: %s", R->path, (unsigned long long)f, why);
            break;
        }
        size_t n = (size_t)dn;
        if (n < 3) {
            /* points and lines: assimp's (nothing was given to the scene yet) */
            *taken = 0;
            break;
        }
        if (pool_n + n >= pool_cap) {
            /* faces of more corners than three: the pool grows, and the
             * faces already read follow it */
            size_t cap = pool_cap;
            while (pool_n + n >= cap) cap *= 2;
            unsigned *np = mem_realloc(out->corner_pool, cap * sizeof *np);
            if (!np) {
                st = oom(R);
                break;
            }
            for (uint64_t g = 0; g < f; g++) m->mFaces[g].mIndices = np + (m->mFaces[g].mIndices - out->corner_pool);
            out->corner_pool = np;
            pool_cap = cap;
        }
        unsigned *c = out->corner_pool + pool_n;
        for (size_t k = 0; k < n; k++) {
            double d;
            if (ascii) {
                if (ascii_value(&p, h.index_type, &d, &R->line)) {
                    st = bad(R, "face %llu: corner %zu is not an integer", (unsigned long long)f, k);
                    break;
                }
            } else {
                d = binary_value(b, h.index_type, big);
                b += isz;
            }
            if (d < 0 || d >= (double)h.nv) {
                st = ascii ? bad(R, "face %llu names vertex %.0f of %llu", (unsigned long long)f, d,
                                 (unsigned long long)h.nv)
                           : ctx_fail(R->ctx, RTRT_ERR_PARSE, "%s: face %llu names vertex %.0f of %llu", R->path,
                                      (unsigned long long)f, d, (unsigned long long)h.nv);
                break;
            }
            c[k] = (unsigned)d;
        }
        m->mFaces[f] = (struct aiFace){(unsigned)n, c};
        pool_n += n;
    }
    return st;
}

/* ---- the file ---- */

/* A large file is read in pieces on every worker (pread at each piece's
 * offset): on this VM reading the 1M knot's 26 MB into fresh memory was a
 * third of its load, the kernel's copy and the zeroing of the buffer's
 * pages, which the workers now share. Pieces of 2 MiB, a huge page each
 * (the buffer is asked for them), so no two workers fault in one page. */
#define READ_PIECE ((size_t)2 << 20)
#define PARALLEL_READ_MIN ((size_t)8 << 20)

typedef struct read_job {
    int fd;
    char *buf;
    size_t size;
    atomic_int failed;
} read_job;

static void read_piece(void *arg, uint32_t i, int worker)
{
    (void)worker;
    read_job *j = arg;
    size_t at = (size_t)i * READ_PIECE, left = j->size - at < READ_PIECE ? j->size - at : READ_PIECE;
    while (left) {
        ssize_t got = pread(j->fd, j->buf + at, left, (off_t)at);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) { /* an error, or the file shrank: the serial read says which */
            atomic_store(&j->failed, 1);
            return;
        }
        at += (size_t)got;
        left -= (size_t)got;
    }
}

/* The first size bytes of f into buf on every worker; 0, or -1 (nothing
 * assumed read: the caller reads serially from the start). */
static int read_parallel(const reader *R, FILE *f, char *buf, size_t size)
{
    struct pool *p = R->ctx ? R->ctx->pool : NULL;
    if (!p || size < PARALLEL_READ_MIN) return -1;
    read_job j = {fileno(f), buf, size, 0};
    if (parallel_for(p, (uint32_t)((size + READ_PIECE - 1) / READ_PIECE), read_piece, &j) || atomic_load(&j.failed))
        return -1;
    return fseeko(f, (off_t)size, SEEK_SET) ? -1 : 0;
}

/* A large file is mapped, not read: the parsers only read it, and the page
 * cache's pages mapped in one call (MAP_POPULATE) cost neither the copy into
 * a buffer nor that buffer's zeroed pages. On the 1M knot the 26 MB copy
 * and its faults were a ninth of the whole process's CPU time, and the
 * buffer another 26 MB of peak memory. The NUL after the text is the
 * zeroed rest of the last page, which mmap guarantees; a file that ends on
 * a page boundary has no such byte and is read. As with the raw volumes
 * (volume_load.c), a file cut short by another process while it is read
 * would end the process (SIGBUS), which a read would have reported. 0, or
 * -1: read it. */
#ifndef MAP_POPULATE
#define MAP_POPULATE 0 /* not Linux: the pages fault in as the parsers reach them */
#endif

/* From a few pages up: a 340 KB OBJ (4,096 triangles) read into a fresh
 * buffer spent 2-3 ms in the kernel's copy and the buffer's faults. */
#define MAP_MIN ((size_t)64 << 10)

static int map_whole(reader *R, FILE *f, const struct stat *sb)
{
    long page = sysconf(_SC_PAGESIZE);
    if (page <= 0 || (uint64_t)sb->st_size < MAP_MIN || (uint64_t)sb->st_size >= SIZE_MAX / 2 ||
        (uint64_t)sb->st_size % (uint64_t)page == 0)
        return -1;
    size_t len = (size_t)sb->st_size;
    void *map = mmap(NULL, len, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fileno(f), 0);
    if (map == MAP_FAILED) return -1;
    R->text = map;
    R->size = len;
    R->mapped = len;
    return 0;
}

static void text_free(reader *R)
{
    if (R->mapped)
        munmap(R->text, R->mapped);
    else
        mem_free(R->text);
    R->text = NULL;
    R->mapped = 0;
}

static int read_whole(reader *R)
{
    FILE *f = fopen(R->path, "rb");
    if (!f) return -1;
    struct stat ms;
    if (fstat(fileno(f), &ms) == 0 && S_ISREG(ms.st_mode) && map_whole(R, f, &ms) == 0) {
        fclose(f);
        return 0;
    }
    char *buf = NULL;
    size_t n = 0, cap = 0;
    /* the size first (a regular file: mesh_precheck said so), so the file
     * is read in one piece with no copy as the buffer grows; the loop then
     * meets the end at once (or reads what the file grew by meanwhile) */
    struct stat sb;
    if (fstat(fileno(f), &sb) == 0 && sb.st_size > 0 && (uint64_t)sb.st_size < SIZE_MAX / 2 &&
        grow((void **)&buf, &cap, (size_t)sb.st_size + 2, 1)) {
        fclose(f);
        return -2;
    }
    if (buf && read_parallel(R, f, buf, (size_t)sb.st_size) == 0) n = (size_t)sb.st_size;
    for (;;) {
        if (cap - n < 2 && grow((void **)&buf, &cap, n + 65536 + 1, 1)) {
            mem_free(buf);
            fclose(f);
            return -2;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (got == 0) break;
    }
    int err = ferror(f);
    fclose(f);
    if (err) {
        mem_free(buf);
        return -1;
    }
    buf[n] = '\0';
    R->text = buf;
    R->size = n;
    return 0;
}

rtrt_status mesh_fast_read(rtrt_context *ctx, const char *path, mesh_fast *out, int *taken)
{
    memset(out, 0, sizeof *out);
    *taken = 0;
    int obj = text_has_suffix(path, ".obj"), ply = text_has_suffix(path, ".ply");
    if (mesh_fast_disabled || (!obj && !ply)) return RTRT_OK;
    reader R = {ctx, path, NULL, 0, 0, 0};
    int rc = read_whole(&R);
    /* a file that cannot be read: assimp says so, in its words */
    if (rc == -1) return RTRT_OK;
    if (rc == -2) return oom(&R);
    /* a NUL inside a text file: the line parser would stop at it */
    if (obj && memchr(R.text, '\0', R.size)) {
        text_free(&R);
        return RTRT_OK;
    }
    rtrt_status st = obj ? read_obj(&R, out, taken) : read_ply(&R, out, taken);
    text_free(&R);
    if (st || !*taken) {
        mesh_fast_free(out);
        if (st) *taken = 1;
        return st;
    }
    out->material = obj ? obj_default_material : ply_default_material;
    return RTRT_OK;
}

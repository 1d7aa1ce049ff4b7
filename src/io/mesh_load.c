/* mesh_load.c — meshes from files through assimp's C API.
 *
 * Models from the wild are often broken, so nothing here trusts the file:
 * - before assimp sees it, the file must be a regular file, and formats that
 *   declare their element counts up front (OFF, PLY) must not claim more
 *   elements than their size can hold: assimp allocates (and zeroes) the
 *   claimed counts before it reads a single element (invalid/OutOfMemory.off
 *   of assimp's test models claims 353535235358 vertices in 309 bytes, which
 *   wraps to 1.35e9: 16 GB zeroed, then walked, minutes);
 * - assimp's validation step is the only one asked for; a file it refuses
 *   for what rtrt never reads (a light without a node) is read again without
 *   it, and every index and array rtrt follows is checked here either way;
 * - the node hierarchy is walked here, transforms composed by us, instead of
 *   assimp's PreTransformVertices step, which asserts (aborts) on some files;
 * - polygons are triangulated and missing normals generated here too, in
 *   bounded time (assimp's steps for them are quadratic on hostile files);
 * - the triangles a file brings over all its node instances are counted
 *   before anything is copied and capped at RTRT_MESH_MAX_TRIANGLES;
 * - a texture the model names that cannot be used is left out with a
 *   warning (or, strict, is an error). */
#include <assimp/cimport.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/memory.h"
#include "../scene/scene.h"

/* ---- counts claimed by a file's header, checked against its size ---- */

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

static int has_suffix_ci(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

/* A regular file whose header's counts fit its size. */
static rtrt_status mesh_precheck(rtrt_context *ctx, const char *path)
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
        st = check_off(ctx, path, head, n, size, has_suffix_ci(path, ".off"));
    mem_free(head);
    return st;
}

/* ---- transforms ---- */

/* Row-major 4x4 as assimp stores it (a1..a4 the first row), acting on
 * column vectors. */
typedef struct mat4 {
    double m[4][4];
} mat4;

static mat4 mat4_from_ai(const struct aiMatrix4x4 *a)
{
    mat4 r = {{{a->a1, a->a2, a->a3, a->a4}, {a->b1, a->b2, a->b3, a->b4}, {a->c1, a->c2, a->c3, a->c4},
               {a->d1, a->d2, a->d3, a->d4}}};
    return r;
}

static mat4 mat4_mul(const mat4 *a, const mat4 *b)
{
    mat4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a->m[i][k] * b->m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

/* The normal matrix: the inverse transpose of the linear part, as its
 * cofactor matrix times the sign of the determinant (the same direction as
 * the inverse transpose, and defined for a singular matrix too). Normals are
 * renormalised by the scene. */
static void normal_matrix(const mat4 *a, double n[3][3])
{
    const double(*m)[4] = a->m;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            n[i][j] = m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1];
        }
    double det = m[0][0] * n[0][0] + m[0][1] * n[0][1] + m[0][2] * n[0][2];
    if (det < 0)
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) n[i][j] = -n[i][j];
}

/* ---- warnings and textures ---- */

/* At most this many warning lines a model; the rest are counted in one more. */
enum { MESH_MAX_WARNINGS = 8 };

typedef struct mesh_loader {
    rtrt_scene *s;
    const char *path;
    rtrt_mesh_load_desc d;
    /* warnings wait until the file is read: a refused file says one line */
    int warnings, warnings_dropped;
    char pending[MESH_MAX_WARNINGS][1024];
    /* texture names already resolved for this model: one texture each, one
     * warning each; hashed, as a file may hold any number of materials */
    struct tex_seen {
        char *name;
        uint32_t id; /* 0: unusable */
    } *seen;
    size_t seen_count, seen_cap;
    uint32_t *slots; /* open addressing: index + 1 into seen, 0 = empty */
    size_t slot_cap; /* a power of two, at least twice seen_count */
} mesh_loader;

static uint64_t name_hash(const char *s)
{
    uint64_t h = 1469598103934665603ull; /* FNV-1a */
    for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

/* The slot holding name, or the empty slot where it would go. */
static uint32_t *seen_slot(const mesh_loader *L, const char *name)
{
    size_t mask = L->slot_cap - 1, i = (size_t)name_hash(name) & mask;
    while (L->slots[i] && strcmp(L->seen[L->slots[i] - 1].name, name) != 0) i = (i + 1) & mask;
    return &L->slots[i];
}

static void warn_line(mesh_loader *L, const char *msg)
{
    if (L->d.warn)
        L->d.warn(L->d.warn_user, msg);
    else
        fprintf(stderr, "rtrt: warning: %s\n", msg);
}

static void mesh_warn(mesh_loader *L, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void mesh_warn(mesh_loader *L, const char *fmt, ...)
{
    if (L->warnings >= MESH_MAX_WARNINGS) {
        L->warnings_dropped++;
        return;
    }
    char *msg = L->pending[L->warnings++];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof L->pending[0], fmt, ap);
    va_end(ap);
    msg[strcspn(msg, "\r\n")] = '\0';
}

static int is_readable_file(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 && S_ISREG(sb.st_mode) && access(p, R_OK) == 0;
}

/* Where a texture the model names lies: as written (relative to the model's
 * folder unless absolute), then with Windows separators as '/', then its
 * base name beside the model, which is where models from other machines
 * (absolute Windows paths) keep their textures once copied. */
static int find_texture(const char *model, const char *name, char *out, size_t cap)
{
    const char *slash = strrchr(model, '/');
    int dir_len = slash ? (int)(slash - model) : 0;
    char fixed[4096];
    snprintf(fixed, sizeof fixed, "%s", name);
    for (char *c = fixed; *c; c++)
        if (*c == '\\') *c = '/';
    const char *base = strrchr(fixed, '/') ? strrchr(fixed, '/') + 1 : fixed;
    const char *tries[3] = {name, fixed, base};
    for (int i = 0; i < 3; i++) {
        const char *t = tries[i];
        if (!*t || (i > 0 && strcmp(t, tries[i - 1]) == 0)) continue;
        int n = t[0] == '/' || !slash ? snprintf(out, cap, "%s", t) : snprintf(out, cap, "%.*s/%s", dir_len, model, t);
        if (n > 0 && (size_t)n < cap && is_readable_file(out)) return 1;
    }
    return 0;
}

/* The texture id for a name the model gives (0: none usable); a failure is
 * an error in strict mode and otherwise a warning, once per name. */
static rtrt_status material_texture(mesh_loader *L, const char *name, uint32_t *id)
{
    *id = 0;
    if (L->slot_cap) {
        uint32_t *slot = seen_slot(L, name);
        if (*slot) {
            *id = L->seen[*slot - 1].id;
            return RTRT_OK;
        }
    }
    char full[8192], why[1200];
    why[0] = '\0';
    if (name[0] == '*') {
        snprintf(why, sizeof why, "texture %s is embedded in the file, which rtrt does not read", name);
    } else if (!find_texture(L->path, name, full, sizeof full)) {
        snprintf(why, sizeof why, "texture file %s not found", name);
    } else {
        rtrt_texture_desc td = {RTRT_TEXTURE_IMAGE, full, 0, {0, 0, 0}, {0, 0, 0}, 0};
        rtrt_status st = rtrt_scene_add_texture(L->s, &td, id);
        if (st == RTRT_ERR_OUT_OF_MEMORY) return st;
        if (st) {
            *id = 0;
            snprintf(why, sizeof why, "texture %s: %s", name, rtrt_context_last_error(L->s->ctx));
        }
    }
    if (*why) {
        if (L->d.strict) return ctx_fail(L->s->ctx, RTRT_ERR_IO, "%s: %s", L->path, why);
        mesh_warn(L, "%s: %s; rendering without it", L->path, why);
    }
    if (L->seen_count == L->seen_cap) {
        size_t cap = L->seen_cap ? 2 * L->seen_cap : 16;
        void *p = mem_realloc(L->seen, cap * sizeof *L->seen);
        uint32_t *slots = mem_calloc(2 * cap, sizeof *slots);
        if (!p || !slots) {
            if (p) L->seen = p;
            mem_free(slots);
            return ctx_fail(L->s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        }
        L->seen = p;
        L->seen_cap = cap;
        mem_free(L->slots);
        L->slots = slots;
        L->slot_cap = 2 * cap;
        for (size_t i = 0; i < L->seen_count; i++) *seen_slot(L, L->seen[i].name) = (uint32_t)i + 1;
    }
    char *copy = mem_strdup(name);
    if (!copy) return ctx_fail(L->s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    L->seen[L->seen_count++] = (struct tex_seen){copy, *id};
    *seen_slot(L, copy) = (uint32_t)L->seen_count;
    return RTRT_OK;
}

/* An assimp material as an rtrt one: diffuse colour, and a Phong highlight
 * when the file gives a specular colour; colours that are not finite, or out
 * of any sane range, fall back to the defaults. */
static rtrt_status convert_material(mesh_loader *L, const struct aiMaterial *m, rtrt_material *out)
{
    struct aiColor4D kd = {0.7f, 0.7f, 0.7f, 1.0f}, ks = {0, 0, 0, 1};
    aiGetMaterialColor(m, AI_MATKEY_COLOR_DIFFUSE, &kd);
    aiGetMaterialColor(m, AI_MATKEY_COLOR_SPECULAR, &ks);
    if (!(kd.r >= 0 && kd.r <= 1e3f && kd.g >= 0 && kd.g <= 1e3f && kd.b >= 0 && kd.b <= 1e3f))
        kd = (struct aiColor4D){0.7f, 0.7f, 0.7f, 1.0f};
    if (!(ks.r >= 0 && ks.r <= 1e3f && ks.g >= 0 && ks.g <= 1e3f && ks.b >= 0 && ks.b <= 1e3f))
        ks = (struct aiColor4D){0, 0, 0, 1};
    float shininess = 32.0f;
    unsigned int one = 1;
    aiGetMaterialFloatArray(m, AI_MATKEY_SHININESS, &shininess, &one);
    if (!(shininess > 0.0f) || shininess > 10000.0f) shininess = 32.0f;
    int phong = ks.r + ks.g + ks.b > 0.0f;
    *out = (rtrt_material){phong ? RTRT_MATERIAL_PHONG : RTRT_MATERIAL_DIFFUSE, {kd.r, kd.g, kd.b}, {ks.r, ks.g, ks.b},
                           shininess};
    /* a diffuse texture map (MTL map_Kd, glTF baseColor) becomes an image
     * texture, found relative to the mesh file */
    struct aiString tp;
    if (aiGetMaterialTexture(m, aiTextureType_DIFFUSE, 0, &tp, NULL, NULL, NULL, NULL, NULL, NULL) == AI_SUCCESS &&
        tp.length > 0 && tp.length < sizeof tp.data) {
        uint32_t id;
        rtrt_status st = material_texture(L, tp.data, &id);
        if (st) return st;
        if (id) {
            out->texture = id;
            out->color = (rtrt_vec3){1, 1, 1}; /* the map is the colour */
        }
    }
    return RTRT_OK;
}

/* ---- the node walk ---- */

/* One mesh instance: a mesh under a node, with the node's world transform. */
typedef struct instance {
    unsigned mesh;
    mat4 xf;
} instance;

typedef struct walk_item {
    const struct aiNode *node;
    mat4 xf;
} walk_item;

/* Nodes visited at most: far more than any real model, and a bound on a
 * broken (cyclic) hierarchy. */
enum { MESH_MAX_NODES = 1 << 22 };

/* Collects every (mesh, world transform) pair under the root, depth first
 * with an explicit stack (no recursion for a file to exhaust). */
static rtrt_status collect_instances(mesh_loader *L, const struct aiScene *sc, const mat4 *top, instance **out,
                                     size_t *count)
{
    size_t cap = 16, n = 0, sp = 0, scap = 16, visited = 0;
    instance *inst = mem_malloc(cap * sizeof *inst);
    walk_item *stack = mem_malloc(scap * sizeof *stack);
    rtrt_status st = RTRT_OK;
    if (!inst || !stack) st = ctx_fail(L->s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    if (!st && sc->mRootNode) stack[sp++] = (walk_item){sc->mRootNode, *top};
    while (!st && sp > 0) {
        walk_item it = stack[--sp];
        if (++visited > MESH_MAX_NODES) {
            st = ctx_fail(L->s->ctx, RTRT_ERR_PARSE, "%s: more than %d nodes (or a cyclic hierarchy)", L->path,
                          MESH_MAX_NODES);
            break;
        }
        mat4 local = mat4_from_ai(&it.node->mTransformation);
        mat4 world = mat4_mul(&it.xf, &local);
        for (unsigned i = 0; it.node->mMeshes && i < it.node->mNumMeshes && !st; i++) {
            unsigned mi = it.node->mMeshes[i];
            if (mi >= sc->mNumMeshes) {
                st = ctx_fail(L->s->ctx, RTRT_ERR_PARSE, "%s: node %s names mesh %u of %u", L->path,
                              it.node->mName.data, mi, sc->mNumMeshes);
                break;
            }
            if (n == cap) {
                void *p = mem_realloc(inst, 2 * cap * sizeof *inst);
                if (!p) {
                    st = ctx_fail(L->s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
                    break;
                }
                inst = p;
                cap *= 2;
            }
            inst[n++] = (instance){mi, world};
        }
        for (unsigned c = it.node->mChildren ? it.node->mNumChildren : 0; c-- > 0 && !st;) {
            if (!it.node->mChildren[c]) continue;
            if (sp == scap) {
                void *p = mem_realloc(stack, 2 * scap * sizeof *stack);
                if (!p) {
                    st = ctx_fail(L->s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
                    break;
                }
                stack = p;
                scap *= 2;
            }
            stack[sp++] = (walk_item){it.node->mChildren[c], world};
        }
    }
    mem_free(stack);
    if (st) {
        mem_free(inst);
        return st;
    }
    *out = inst;
    *count = n;
    return RTRT_OK;
}

/* Triangles of a mesh: a face of n >= 3 corners gives n - 2 (a fan; after
 * assimp's triangulation every such face is a triangle), points and lines
 * none. */
static size_t mesh_triangles(const struct aiMesh *me)
{
    size_t nt = 0;
    if (!me->mFaces || !me->mVertices) return 0;
    for (unsigned f = 0; f < me->mNumFaces; f++)
        if (me->mFaces[f].mNumIndices >= 3 && me->mFaces[f].mIndices) nt += me->mFaces[f].mNumIndices - 2;
    return nt;
}

/* ---- polygons and normals ----
 * Done here rather than by assimp's Triangulate and GenSmoothNormals steps:
 * both are quadratic on inputs a small file can hold. Ear clipping one
 * 32000-corner star polygon (900 KB of OBJ) took assimp 50 s, and smoothing
 * with an angle limit compares every vertex with every other at the same
 * position (60000 triangles on two points: minutes). Here both are bounded:
 * ears are clipped from polygons of up to EAR_MAX corners (larger ones are
 * fans), and smoothing looks across at most SMOOTH_MAX_GROUP corners at one
 * position (a larger pile is shaded flat). */
enum { EAR_MAX = 32, SMOOTH_MAX_GROUP = 64 };

/* Writes the n - 2 triangles of polygon c[0..n) (vertex indices into pos,
 * already checked) to out, in the polygon's winding. */
static size_t triangulate(const float *pos, const unsigned *c, unsigned n, uint32_t *out)
{
    size_t k = 0;
    unsigned rem[EAR_MAX];
    unsigned m = 0;
    double px[EAR_MAX], py[EAR_MAX], sign = 0;
    if (n > 3 && n <= EAR_MAX) {
        /* Newell's normal: its largest axis is the plane to project on, and
         * its sign there the polygon's orientation in that plane */
        double N[3] = {0, 0, 0};
        for (unsigned i = 0; i < n; i++) {
            const float *a = pos + 3 * (size_t)c[i], *b = pos + 3 * (size_t)c[(i + 1) % n];
            N[0] += ((double)a[1] - b[1]) * ((double)a[2] + b[2]);
            N[1] += ((double)a[2] - b[2]) * ((double)a[0] + b[0]);
            N[2] += ((double)a[0] - b[0]) * ((double)a[1] + b[1]);
        }
        int ax = fabs(N[0]) >= fabs(N[1]) && fabs(N[0]) >= fabs(N[2]) ? 0 : fabs(N[1]) >= fabs(N[2]) ? 1 : 2;
        int u = (ax + 1) % 3, v = (ax + 2) % 3;
        sign = N[ax] > 0 ? 1 : N[ax] < 0 ? -1 : 0;
        for (unsigned i = 0; i < n; i++) {
            px[i] = pos[3 * (size_t)c[i] + u];
            py[i] = pos[3 * (size_t)c[i] + v];
            rem[i] = i;
        }
        m = sign != 0 ? n : 0;
    }
    /* clip ears: a convex corner whose triangle holds no other corner */
    while (m > 3) {
        unsigned j = 0;
        for (; j < m; j++) {
            unsigned ia = rem[(j + m - 1) % m], ib = rem[j], ic = rem[(j + 1) % m];
            double cr = (px[ib] - px[ia]) * (py[ic] - py[ia]) - (py[ib] - py[ia]) * (px[ic] - px[ia]);
            if (cr * sign <= 0) continue;
            int inside = 0;
            for (unsigned q = 0; q < m && !inside; q++) {
                unsigned iq = rem[q];
                if (iq == ia || iq == ib || iq == ic) continue;
                double d1 = (px[ib] - px[ia]) * (py[iq] - py[ia]) - (py[ib] - py[ia]) * (px[iq] - px[ia]);
                double d2 = (px[ic] - px[ib]) * (py[iq] - py[ib]) - (py[ic] - py[ib]) * (px[iq] - px[ib]);
                double d3 = (px[ia] - px[ic]) * (py[iq] - py[ic]) - (py[ia] - py[ic]) * (px[iq] - px[ic]);
                inside = d1 * sign >= 0 && d2 * sign >= 0 && d3 * sign >= 0;
            }
            if (inside) continue;
            out[k++] = c[ia], out[k++] = c[ib], out[k++] = c[ic];
            memmove(rem + j, rem + j + 1, (m - j - 1) * sizeof *rem);
            m--;
            break;
        }
        if (j == m) break; /* no ear (a self-crossing polygon): the rest as a fan */
    }
    if (m == 0) {
        for (unsigned i = 2; i < n; i++) out[k++] = c[0], out[k++] = c[i - 1], out[k++] = c[i];
    } else {
        for (unsigned i = 2; i < m; i++) out[k++] = c[rem[0]], out[k++] = c[rem[i - 1]], out[k++] = c[rem[i]];
    }
    return k;
}

typedef struct corner_key {
    float p[3];
    uint32_t corner;
} corner_key;

static int corner_cmp(const void *a, const void *b)
{
    const corner_key *x = a, *y = b;
    for (int i = 0; i < 3; i++)
        if (x->p[i] != y->p[i]) return x->p[i] < y->p[i] ? -1 : 1;
    return x->corner < y->corner ? -1 : x->corner > y->corner;
}

/* Smooth normals for triangles given corner by corner (cpos: 9 floats a
 * triangle): a corner's normal is the mean of the face normals at its
 * position that lie within 80 degrees of its own face's, so a cube keeps
 * its faces and a sphere stays round. */
static int smooth_normals(const float *cpos, size_t nt, float *cnrm)
{
    size_t nc = 3 * nt;
    float *fn = mem_malloc(nt * 3 * sizeof(float) + 1);
    corner_key *keys = mem_malloc(nc * sizeof *keys + 1);
    if (!fn || !keys) {
        mem_free(fn);
        mem_free(keys);
        return -1;
    }
    for (size_t t = 0; t < nt; t++) {
        const float *a = cpos + 9 * t, *b = a + 3, *c = a + 6;
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int i = 0; i < 3; i++) fn[3 * t + i] = len > 0 && isfinite(len) ? (float)(n[i] / len) : 0.0f;
    }
    for (size_t c = 0; c < nc; c++) {
        memcpy(keys[c].p, cpos + 3 * c, sizeof keys[c].p);
        keys[c].corner = (uint32_t)c;
    }
    qsort(keys, nc, sizeof *keys, corner_cmp);
    const float cos_limit = 0.17364818f; /* cos 80 degrees */
    for (size_t g0 = 0, g1; g0 < nc; g0 = g1) {
        for (g1 = g0 + 1; g1 < nc && memcmp(keys[g1].p, keys[g0].p, sizeof keys[g0].p) == 0; g1++) {
        }
        for (size_t i = g0; i < g1; i++) {
            uint32_t c = keys[i].corner;
            const float *f = fn + 3 * (c / 3);
            double sum[3] = {f[0], f[1], f[2]};
            if (g1 - g0 <= SMOOTH_MAX_GROUP) {
                sum[0] = sum[1] = sum[2] = 0;
                for (size_t j = g0; j < g1; j++) {
                    const float *h = fn + 3 * (keys[j].corner / 3);
                    if (f[0] * h[0] + f[1] * h[1] + f[2] * h[2] >= cos_limit)
                        sum[0] += h[0], sum[1] += h[1], sum[2] += h[2];
                }
            }
            double len = sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
            /* a degenerate triangle (never hit) gets any unit normal */
            for (int k = 0; k < 3; k++) cnrm[3 * c + k] = len > 0 ? (float)(sum[k] / len) : (k == 2 ? 1.0f : 0.0f);
        }
    }
    mem_free(fn);
    mem_free(keys);
    return 0;
}

/* One instance into the scene: vertices through the world transform,
 * normals through its normal matrix, or generated from the transformed
 * triangles where the file has none. */
static rtrt_status add_instance(mesh_loader *L, const struct aiMesh *me, unsigned mi, const mat4 *xf, uint32_t mat,
                                size_t nt)
{
    rtrt_scene *s = L->s;
    /* how messages name the mesh: its index, and its name if it has one */
    char name[128];
    if (me->mName.length)
        snprintf(name, sizeof name, "%u (%.100s)", mi, me->mName.data);
    else
        snprintf(name, sizeof name, "%u", mi);
    size_t nv = me->mNumVertices;
    if (nv == 0 || !me->mVertices) return RTRT_OK;
    int with_n = me->mNormals != NULL, with_uv = me->mTextureCoords[0] != NULL;
    float *pos = mem_malloc(nv * 3 * sizeof(float)), *nrm = with_n ? mem_malloc(nv * 3 * sizeof(float)) : NULL;
    float *uv = with_uv ? mem_malloc(nv * 2 * sizeof(float)) : NULL;
    uint32_t *idx = mem_malloc(nt * 3 * sizeof(uint32_t) + 1);
    rtrt_status st = RTRT_OK;
    if (!pos || !idx || (with_n && !nrm) || (with_uv && !uv)) st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    double nm[3][3];
    normal_matrix(xf, nm);
    const double(*m)[4] = xf->m;
    for (size_t v = 0; !st && v < nv; v++) {
        double p[3] = {me->mVertices[v].x, me->mVertices[v].y, me->mVertices[v].z};
        for (int r = 0; r < 3; r++) {
            double q = m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3];
            /* a vertex beyond float range would become inf in the scene */
            if (!(fabs(q) <= 1e30)) {
                st = ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: mesh %s: vertex %zu is not finite (or beyond float range)",
                              L->path, name, v);
                break;
            }
            pos[3 * v + r] = (float)q;
        }
        if (nrm) {
            double n[3] = {me->mNormals[v].x, me->mNormals[v].y, me->mNormals[v].z}, len2 = 0;
            for (int r = 0; r < 3; r++) {
                double q = nm[r][0] * n[0] + nm[r][1] * n[1] + nm[r][2] * n[2];
                nrm[3 * v + r] = (float)q;
                len2 += q * q;
            }
            /* a broken normal anywhere: this instance shades by face normals */
            if (!(len2 > 1e-30 && len2 < 1e60)) {
                mem_free(nrm);
                nrm = NULL;
            }
        }
        if (uv) {
            float a = me->mTextureCoords[0][v].x, b = me->mTextureCoords[0][v].y;
            uv[2 * v] = isfinite(a) ? a : 0.0f;
            uv[2 * v + 1] = isfinite(b) ? b : 0.0f;
        }
    }
    size_t k = 0;
    for (unsigned f = 0; !st && f < me->mNumFaces; f++) {
        const struct aiFace *fc = &me->mFaces[f];
        if (fc->mNumIndices < 3 || !fc->mIndices) continue;
        for (unsigned c = 0; c < fc->mNumIndices; c++)
            if (fc->mIndices[c] >= nv) {
                st = ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: mesh %s: face %u names vertex %u of %zu", L->path,
                              name, f, fc->mIndices[c], nv);
                break;
            }
        if (!st) k += triangulate(pos, fc->mIndices, fc->mNumIndices, idx + k);
    }
    if (!st && !with_n) {
        /* generated normals differ per corner: the triangles go in corner by
         * corner, each corner its own vertex */
        float *cpos = mem_malloc(nt * 9 * sizeof(float)), *cnrm = mem_malloc(nt * 9 * sizeof(float));
        float *cuv = uv ? mem_malloc(nt * 6 * sizeof(float)) : NULL;
        uint32_t *cidx = mem_malloc(nt * 3 * sizeof(uint32_t));
        if (!cpos || !cnrm || !cidx || (uv && !cuv)) {
            st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        } else {
            for (size_t c = 0; c < 3 * nt; c++) {
                memcpy(cpos + 3 * c, pos + 3 * (size_t)idx[c], 3 * sizeof(float));
                if (cuv) memcpy(cuv + 2 * c, uv + 2 * (size_t)idx[c], 2 * sizeof(float));
                cidx[c] = (uint32_t)c;
            }
            if (smooth_normals(cpos, nt, cnrm)) st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        }
        if (!st) {
            mem_free(pos);
            mem_free(uv);
            mem_free(idx);
            pos = cpos, nrm = cnrm, uv = cuv, idx = cidx, nv = 3 * nt;
        } else {
            mem_free(cpos);
            mem_free(cnrm);
            mem_free(cuv);
            mem_free(cidx);
        }
    }
    if (!st && nt && (st = rtrt_scene_add_mesh(s, pos, nrm, uv, nv, idx, nt, mat)) != RTRT_OK &&
        st != RTRT_ERR_OUT_OF_MEMORY) {
        /* the scene's message does not know the file */
        char why[1024];
        snprintf(why, sizeof why, "%s", rtrt_context_last_error(s->ctx));
        st = ctx_fail(s->ctx, st, "%s: mesh %s: %s", L->path, name, why);
    }
    mem_free(pos);
    mem_free(nrm);
    mem_free(uv);
    mem_free(idx);
    return st;
}

static void release_loader(mesh_loader *L)
{
    for (size_t i = 0; i < L->seen_count; i++) mem_free(L->seen[i].name);
    mem_free(L->seen);
    mem_free(L->slots);
}

rtrt_status rtrt_scene_load_mesh(rtrt_scene *s, const char *path, const rtrt_mesh_load_desc *desc)
{
    static const mesh_loader zero;
    mesh_loader L = zero;
    L.s = s;
    L.path = path;
    if (desc) L.d = *desc;
    if (!path) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "no mesh file named");
    if (L.d.override_material && L.d.material >= s->materials_count)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "material %u does not exist", L.d.material);
    rtrt_status st = mesh_precheck(s->ctx, path);
    if (st) return st;
    /* validation first (assimp runs it before the other steps): a file with
     * out-of-range indices is refused instead of read out of bounds */
    const struct aiScene *sc = aiImportFile(path, aiProcess_ValidateDataStructure);
    /* assimp's message may end in a newline; one line is enough */
    char why[256];
    int raw = 0;
    snprintf(why, sizeof why, "%s", sc ? "" : aiGetErrorString());
    why[strcspn(why, "\r\n")] = '\0';
    if (!sc && strncmp(why, "Validation failed", 17) == 0 && !L.d.strict) {
        /* validation also refuses what rtrt never reads (a light without a
         * node, an empty mesh beside good ones). With no assimp step after
         * it to trust the data, the file's own data is safe to read: every
         * index and array is checked here. */
        sc = aiImportFile(path, 0);
        raw = sc != NULL;
    }
    if (!sc) return ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: cannot read mesh: %s", path, *why ? why : "unknown error");
    if (!sc->mMeshes || !sc->mMaterials) {
        aiReleaseImport(sc);
        return ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: the file holds no triangles", path);
    }
    /* the caller's transform above the file's root */
    mat4 top = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    if (L.d.transform)
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) top.m[r][c] = L.d.transform[4 * r + c];
    instance *inst = NULL;
    size_t ninst = 0;
    st = collect_instances(&L, sc, &top, &inst, &ninst);
    /* count before copying anything: instancing multiplies triangles */
    size_t triangles = 0, *tri_of = NULL;
    if (!st && !(tri_of = mem_calloc(sc->mNumMeshes + 1, sizeof *tri_of)))
        st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    for (unsigned i = 0; !st && i < sc->mNumMeshes; i++) tri_of[i] = sc->mMeshes[i] ? mesh_triangles(sc->mMeshes[i]) : 0;
    for (size_t i = 0; !st && i < ninst; i++) {
        triangles += tri_of[inst[i].mesh];
        if (triangles > RTRT_MESH_MAX_TRIANGLES)
            st = ctx_fail(s->ctx, RTRT_ERR_UNSUPPORTED, "%s: more than %u triangles (over all node instances), rtrt's limit",
                          path, RTRT_MESH_MAX_TRIANGLES);
    }
    if (!st && triangles == 0) st = ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: the file holds no triangles", path);
    uint32_t *mats = NULL;
    if (!st && !(mats = mem_calloc(sc->mNumMaterials + 1, sizeof *mats)))
        st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    for (unsigned i = 0; !st && i < sc->mNumMaterials && !L.d.override_material; i++) {
        rtrt_material m = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.7f}, {0, 0, 0}, 0};
        if (sc->mMaterials[i]) st = convert_material(&L, sc->mMaterials[i], &m);
        if (!st) st = rtrt_scene_add_material(s, &m, &mats[i]);
    }
    uint32_t fallback = 0;
    if (!st && !L.d.override_material && sc->mNumMaterials == 0) {
        rtrt_material dm = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.7f}, {0, 0, 0}, 0};
        st = rtrt_scene_add_material(s, &dm, &fallback);
    }
    for (size_t i = 0; !st && i < ninst; i++) {
        const struct aiMesh *me = sc->mMeshes[inst[i].mesh];
        size_t nt = tri_of[inst[i].mesh];
        if (!nt) continue;
        uint32_t mat = L.d.override_material                   ? L.d.material
                       : me->mMaterialIndex < sc->mNumMaterials ? mats[me->mMaterialIndex]
                       : sc->mNumMaterials                      ? mats[0]
                                                                : fallback;
        st = add_instance(&L, me, inst[i].mesh, &inst[i].xf, mat, nt);
    }
    if (!st && raw) {
        const char *detail = why + 17;
        while (*detail == ':' || *detail == ' ') detail++;
        mesh_warn(&L, "%s: assimp's validation refused it (%s); read with rtrt's own checks", path, detail);
    }
    for (int i = 0; !st && i < L.warnings; i++) warn_line(&L, L.pending[i]);
    if (!st && L.warnings_dropped) {
        char msg[1200];
        snprintf(msg, sizeof msg, "%s: %d more texture warnings", path, L.warnings_dropped);
        warn_line(&L, msg);
    }
    mem_free(mats);
    mem_free(tri_of);
    mem_free(inst);
    release_loader(&L);
    aiReleaseImport(sc);
    return st;
}

rtrt_status rtrt_scene_add_mesh_file(rtrt_scene *s, const char *path, const float *xf, uint32_t mat_override)
{
    rtrt_mesh_load_desc d = {xf, mat_override != UINT32_MAX, mat_override == UINT32_MAX ? 0 : mat_override, 0, NULL, NULL};
    return rtrt_scene_load_mesh(s, path, &d);
}

int rtrt_mesh_format_supported(const char *path)
{
    const char *dot = strrchr(path, '.');
    return dot && aiIsExtensionSupported(dot) == AI_TRUE;
}

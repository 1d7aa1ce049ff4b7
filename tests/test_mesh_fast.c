/* test_mesh_fast.c — the OBJ/PLY reader without assimp (src/io/mesh_fast.c)
 * against assimp, the reference: every file is loaded twice, once through
 * the fast reader and once through assimp (mesh_fast_disabled), and the
 * scenes must hold the same triangles, bit for bit: the same order,
 * positions, normals, UVs and materials. A broken file must be refused by
 * the fast reader with its file (and line, for OBJ) named, or declined and
 * then read by assimp exactly as before.
 *
 *   same     the trefoil and
 *            OBJ/PLY variants: v/vt/vn forms, negative indices, polygons,
 *            ascii, binary little- and big-endian, doubles, UVs
 *   hostile  broken files: the fast reader refuses each with a file:line
 *            message, or declines it (assimp then gives what it gave before)
 *   declined files it must leave to assimp (materials, groups, colours)
 *   knot     the 1M-triangle knot of scenes/large-mesh.json
 *   normals  generated smooth normals: grouped by hashing the positions
 *            against the sort they replaced, bit for bit; a flat grid's
 *            normals are its plane's, a cube's corners keep their faces' */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/io/mesh_fast.h"
#include "../src/io/mesh_polygon.h"
#include "../src/par/context.h"
#include "../src/scene/scene.h"
#include "check.h"

#ifndef RTRT_SOURCE_DIR
#define RTRT_SOURCE_DIR "."
#endif

static void write_bytes(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) {
        perror(path);
        exit(1);
    }
    fwrite(data, 1, n, f);
    fclose(f);
}

static void write_text(const char *path, const char *text) { write_bytes(path, text, strlen(text)); }

typedef struct loaded {
    rtrt_context *ctx;
    rtrt_scene *s;
    rtrt_status st;
    char error[1024];
} loaded;

static loaded load(const char *path, int fast)
{
    loaded l = {0};
    /* the fast reader on two workers (a large file is read in pieces on each) */
    rtrt_context_desc cd = {fast ? 2 : 1, 0, NULL, NULL};
    rtrt_context_create(&cd, &l.ctx);
    rtrt_scene_create(l.ctx, &l.s);
    mesh_fast_disabled = !fast;
    l.st = rtrt_scene_add_mesh_file(l.s, path, NULL, UINT32_MAX);
    mesh_fast_disabled = 0;
    snprintf(l.error, sizeof l.error, "%s", l.st ? rtrt_context_last_error(l.ctx) : "");
    return l;
}

static void unload(loaded *l)
{
    rtrt_scene_destroy(l->s);
    rtrt_context_destroy(l->ctx);
}

/* The two scenes hold the same triangles, shading and materials. */
static int same_scene(const char *what, const rtrt_scene *a, const rtrt_scene *b)
{
    int ok = a->triangles_count == b->triangles_count && a->tri_shading_count == b->tri_shading_count &&
             a->normals_count == b->normals_count && a->uvs_count == b->uvs_count &&
             a->materials_count == b->materials_count;
    CHECK(ok, "%s: counts differ: triangles %u/%u normals %u/%u uvs %u/%u materials %u/%u", what, a->triangles_count,
          b->triangles_count, a->normals_count, b->normals_count, a->uvs_count, b->uvs_count, a->materials_count,
          b->materials_count);
    if (!ok) return 0;
    CHECK(a->triangles_count > 0, "%s: no triangles", what);
    int tri = memcmp(a->triangles, b->triangles, a->triangles_count * sizeof *a->triangles) == 0;
    CHECK(tri, "%s: triangle positions differ", what);
    for (uint32_t i = 0; tri == 0 && i < a->triangles_count; i++)
        if (memcmp(&a->triangles[i], &b->triangles[i], sizeof a->triangles[i])) {
            fprintf(stderr, "  first at %u: %.9g %.9g %.9g / %.9g %.9g %.9g\n", i, a->triangles[i].v0.x,
                    a->triangles[i].v0.y, a->triangles[i].v0.z, b->triangles[i].v0.x, b->triangles[i].v0.y,
                    b->triangles[i].v0.z);
            break;
        }
    int sh = memcmp(a->tri_shading, b->tri_shading, a->tri_shading_count * sizeof *a->tri_shading) == 0;
    CHECK(sh, "%s: shading records differ", what);
    CHECK(a->normals_count == 0 || memcmp(a->normals, b->normals, a->normals_count * sizeof *a->normals) == 0,
          "%s: normals differ", what);
    CHECK(a->uvs_count == 0 || memcmp(a->uvs, b->uvs, a->uvs_count * sizeof *a->uvs) == 0, "%s: UVs differ", what);
    for (uint32_t i = 0; i < a->materials_count; i++) {
        const rtrt_material *x = &a->materials[i], *y = &b->materials[i];
        CHECK(x->kind == y->kind && x->color.x == y->color.x && x->color.y == y->color.y && x->color.z == y->color.z &&
                  x->specular.x == y->specular.x && x->shininess == y->shininess && x->texture == y->texture,
              "%s: material %u: %d %g,%g,%g %g,%g,%g %g / %d %g,%g,%g %g,%g,%g %g", what, i, x->kind, x->color.x, x->color.y, x->color.z, x->specular.x, x->specular.y, x->specular.z,
              x->shininess, y->kind, y->color.x, y->color.y, y->color.z, y->specular.x, y->specular.y, y->specular.z, y->shininess);
    }
    return 1;
}

/* Loads path both ways; the scenes must agree (or both refuse it). */
static void compare(const char *path)
{
    loaded f = load(path, 1), a = load(path, 0);
    CHECK(f.st == RTRT_OK, "%s: fast reader: %s", path, f.error);
    CHECK(a.st == RTRT_OK, "%s: assimp: %s", path, a.error);
    if (!f.st && !a.st) same_scene(path, f.s, a.s);
    unload(&f);
    unload(&a);
}

static void put_f32(unsigned char **p, float v, int big)
{
    unsigned char b[4];
    memcpy(b, &v, 4);
    for (int i = 0; i < 4; i++) *(*p)++ = big ? b[3 - i] : b[i];
}
static void put_u32(unsigned char **p, uint32_t v, int big)
{
    for (int i = 0; i < 4; i++) *(*p)++ = (unsigned char)(big ? v >> (8 * (3 - i)) : v >> (8 * i));
}

/* A binary PLY: a quad and a triangle, positions, normals and UVs. */
static void write_binary_ply(const char *path, int big)
{
    char head[512];
    snprintf(head, sizeof head,
             "ply\nformat %s 1.0\ncomment made by test_mesh_fast\nelement vertex 5\nproperty float x\n"
             "property float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
             "property float s\nproperty float t\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n",
             big ? "binary_big_endian" : "binary_little_endian");
    unsigned char body[1024], *p = body;
    float v[5][8] = {{0, 0, 0, 0, 0, 1, 0, 0},        {2, 0, 0, 0, 0, 1, 1, 0},       {2, 3, 0, 0, 0, 1, 1, 1},
                     {0, 3, 0, 0.6f, 0, 0.8f, 0, 1}, {1, 1.5f, 2.25f, 0, 1, 0, 0.5f, 0.5f}};
    for (int i = 0; i < 5; i++)
        for (int k = 0; k < 8; k++) put_f32(&p, v[i][k], big);
    *p++ = 4;
    for (uint32_t k = 0; k < 4; k++) put_u32(&p, k, big);
    *p++ = 3;
    put_u32(&p, 1, big), put_u32(&p, 4, big), put_u32(&p, 2, big);
    FILE *f = fopen(path, "wb");
    fputs(head, f);
    fwrite(body, 1, (size_t)(p - body), f);
    fclose(f);
}

/* A binary PLY over PARALLEL_READ_MIN (8 MiB: read in pieces on every
 * worker): a grid of 2 x 230,000 triangles with int indices (the fast
 * path's layout), a quad in the middle (the general path takes that face
 * and the fast one goes on after it). */
static void write_large_ply(const char *path, size_t comment)
{
    enum { W = 480, H = 480 };
    FILE *f = fopen(path, "wb");
    fprintf(f, "ply\nformat binary_little_endian 1.0\n");
    if (comment >= 10) { /* a line of exactly comment bytes */
        fputs("comment ", f);
        for (size_t i = 0; i < comment - 9; i++) fputc('x', f);
        fputc('\n', f);
    }
    fprintf(f, "element vertex %d\nproperty float x\nproperty float y\n"
               "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face %d\n"
               "property list uchar int vertex_indices\nend_header\n",
            (W + 1) * (H + 1), 2 * W * H - 1);
    unsigned char buf[64], *p;
    for (int y = 0; y <= H; y++)
        for (int x = 0; x <= W; x++) {
            p = buf;
            float fx = (float)x / W, fy = (float)y / H, z = 0.1f * sinf(9.0f * fx) * cosf(7.0f * fy);
            float v[6] = {fx, fy, z, -0.9f * cosf(9.0f * fx) * cosf(7.0f * fy), 0.7f * sinf(9.0f * fx) * sinf(7.0f * fy), 1};
            for (int k = 0; k < 6; k++) put_f32(&p, v[k], 0);
            fwrite(buf, 1, (size_t)(p - buf), f);
        }
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint32_t a = (uint32_t)(y * (W + 1) + x), b = a + 1, c = a + W + 1, d = c + 1;
            p = buf;
            if (y == H / 2 && x == W / 2) {
                *p++ = 4;
                put_u32(&p, a, 0), put_u32(&p, b, 0), put_u32(&p, d, 0), put_u32(&p, c, 0);
            } else {
                *p++ = 3;
                put_u32(&p, a, 0), put_u32(&p, b, 0), put_u32(&p, d, 0);
                *p++ = 3;
                put_u32(&p, a, 0), put_u32(&p, d, 0), put_u32(&p, c, 0);
            }
            fwrite(buf, 1, (size_t)(p - buf), f);
        }
    fclose(f);
}

static void test_large(void)
{
    mkdir("mesh_fast_case", 0755);
    write_large_ply("mesh_fast_case/large.ply", 0);
    struct stat sb;
    CHECK(stat("mesh_fast_case/large.ply", &sb) == 0 && sb.st_size > (8 << 20), "large.ply: %lld bytes, not over 8 MiB",
          (long long)sb.st_size);
    /* a large file is mapped, and the byte after its text is the zeroed
     * rest of its last page: one that ends on a page boundary has none and
     * is read instead. The same grid, its header padded by a comment to end
     * there, is read (and equal to assimp's) as well. */
    long page = sysconf(_SC_PAGESIZE);
    size_t pad = (size_t)(page - sb.st_size % page);
    if (pad < 10) pad += (size_t)page;
    write_large_ply("mesh_fast_case/large-paged.ply", pad);
    struct stat pb;
    CHECK(stat("mesh_fast_case/large-paged.ply", &pb) == 0 && pb.st_size % page == 0,
          "large-paged.ply: %lld bytes, not a multiple of the page %ld", (long long)pb.st_size, page);
    compare("mesh_fast_case/large-paged.ply");
    /* the fast reader takes it (a piece read wrong would most likely send
     * it to assimp, and compare would not see that) */
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0, NULL, NULL}, &ctx);
    mesh_fast m;
    int taken = 0;
    rtrt_status st = mesh_fast_read(ctx, "mesh_fast_case/large.ply", &m, &taken);
    CHECK(st == RTRT_OK && taken && m.mesh.mNumVertices == 481 * 481 && m.mesh.mNumFaces == 2 * 480 * 480 - 1,
          "large.ply: status %d, taken %d, %u vertices, %u faces", (int)st, taken, m.mesh.mNumVertices,
          m.mesh.mNumFaces);
    if (!st && taken) mesh_fast_free(&m);
    rtrt_context_destroy(ctx);
    compare("mesh_fast_case/large.ply");
}

/* n random numbers in text, of every length assimp's parser treats apart:
 * integer parts up to 6 digits, fractions up to 19 (it keeps 15), with and
 * without exponents (a fixed LCG: the same file every run). */
static void random_number(char *out, size_t cap, uint64_t *state)
{
    *state = *state * 6364136223846793005ull + 1442695040888963407ull;
    uint64_t r = *state >> 11;
    int ilen = (int)(r % 7), flen = (int)((r >> 3) % 20), ex = (int)((r >> 8) % 4);
    long long ip = (long long)((r >> 12) % 1000000ull);
    for (int k = 6; k > ilen; k--) ip /= 10;
    char frac[32];
    for (int k = 0; k < flen; k++) frac[k] = (char)('0' + (((r >> (k % 40)) * 7 + (uint64_t)k) % 10));
    frac[flen] = '\0';
    snprintf(out, cap, "%s%lld%s%s", (r >> 50) & 1 ? "-" : "", ip, flen ? "." : "", frac);
    if (ex == 1) snprintf(out + strlen(out), cap - strlen(out), "e%s%d", (r >> 52) & 1 ? "-" : "", (int)((r >> 54) % 8));
}

/* A soup of 128 triangles of random numbers as OBJ, and as ASCII PLY with
 * float and with double properties. */
static void write_random_meshes(void)
{
    uint64_t state = 12345;
    char num[64], *obj = malloc(1 << 20), *plyf = malloc(1 << 20), *plyd = malloc(1 << 20);
    size_t no = 0, nf = 0, nd = 0;
    const char *head = "ply\nformat ascii 1.0\nelement vertex 384\nproperty %s x\nproperty %s y\nproperty %s z\n"
                       "element face 128\nproperty list uchar int vertex_indices\nend_header\n";
    nf += (size_t)sprintf(plyf + nf, head, "float", "float", "float");
    nd += (size_t)sprintf(plyd + nd, head, "double", "double", "double");
    for (int v = 0; v < 384; v++) {
        no += (size_t)sprintf(obj + no, "v");
        for (int k = 0; k < 3; k++) {
            random_number(num, sizeof num, &state);
            no += (size_t)sprintf(obj + no, " %s", num);
            nf += (size_t)sprintf(plyf + nf, "%s%s", k ? " " : "", num);
            nd += (size_t)sprintf(plyd + nd, "%s%s", k ? " " : "", num);
        }
        no += (size_t)sprintf(obj + no, "\n");
        nf += (size_t)sprintf(plyf + nf, "\n");
        nd += (size_t)sprintf(plyd + nd, "\n");
    }
    for (int t = 0; t < 128; t++) {
        no += (size_t)sprintf(obj + no, "f %d %d %d\n", 3 * t + 1, 3 * t + 2, 3 * t + 3);
        nf += (size_t)sprintf(plyf + nf, "3 %d %d %d\n", 3 * t, 3 * t + 1, 3 * t + 2);
        nd += (size_t)sprintf(plyd + nd, "3 %d %d %d\n", 3 * t, 3 * t + 1, 3 * t + 2);
    }
    write_bytes("mesh_fast_case/random.obj", obj, no);
    write_bytes("mesh_fast_case/random_f.ply", plyf, nf);
    write_bytes("mesh_fast_case/random_d.ply", plyd, nd);
    free(obj);
    free(plyf);
    free(plyd);
}

static void test_same(void)
{
    mkdir("mesh_fast_case", 0755);
    compare(RTRT_SOURCE_DIR "/scenes/meshes/trefoil.obj");
    /* numbers of every shape assimp's parser meets: signs, exponents, long
     * fractions, a leading dot, more than 15 fraction digits */
    write_text("mesh_fast_case/numbers.obj",
               "# numbers\nv 0 0 0\nv 1.5 -0.25 +3\nv 0.5 1e2 -2.5E-3\nv 0.1234567890123456789 123456.789 -7.\n"
               "v 3.14159265358979 2.718281828 1.41421356237\nv 1e-7 -1e+3 0.000001\n"
               "f 1 2 3\nf 4 5 6\nf 1 3 5\n");
    compare("mesh_fast_case/numbers.obj");
    write_random_meshes();
    compare("mesh_fast_case/random.obj");
    compare("mesh_fast_case/random_f.ply");
    compare("mesh_fast_case/random_d.ply");
    /* every corner form, negative indices, a quad and a pentagon, CRLF,
     * tabs, smoothing groups, comments after the numbers */
    write_text("mesh_fast_case/forms_vtn.obj",
               "v 0 0 0\r\nv 2 0 0\r\nv 2 3 0\r\nv 0 3 0\r\nv 1 4 0\r\n"
               "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvt 0 1 0\r\nvt 0.5 1\r\n"
               "vn 0 0 1\r\nvn 0 0.6 0.8\r\ns 1\r\n"
               "f 1/1/1 2/2/1 3/3/2 4/4/2\r\nf\t-5/-5/-2  -3/-3/-1 -1/-1/-1\r\n"
               "s off\r\nf 1/1/1 2/2/1 3/3/1 5/5/2 4/4/2\r\n");
    compare("mesh_fast_case/forms_vtn.obj");
    write_text("mesh_fast_case/forms_vn.obj", "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 1\nvn 0 0 1\nvn 1 0 0\n"
                                              "f 1//1 2//1 3//2\nf 1//2 3//2 4//1\n");
    compare("mesh_fast_case/forms_vn.obj");
    write_text("mesh_fast_case/forms_vt.obj", "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 1\nvt 0 0\nvt 1 0\nvt 1 1\n"
                                              "f 1/1 2/2 3/3\nf 1/1 3/3 4/2\n");
    compare("mesh_fast_case/forms_vt.obj");
    /* no normals: rtrt generates them, from the same corners */
    write_text("mesh_fast_case/forms_v.obj", "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 1\nv 1 1 2\n"
                                             "f 1 2 3 4\nf 2 5 3\nf 1 5 2\n");
    compare("mesh_fast_case/forms_v.obj");
    /* PLY: ascii with a polygon, ints for positions, doubles; binary both ways */
    write_text("mesh_fast_case/ascii.ply",
               "ply\nformat ascii 1.0\nelement vertex 5\nproperty double x\nproperty double y\nproperty int z\n"
               "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
               "0 0 0\n2.5 0 0\n2.5 3.125 0\n0 3 1\n12.718281828459045 -3.14159265358979e-1 -3\n4 0 1 2 3\n3 1 4 2\n");
    compare("mesh_fast_case/ascii.ply");
    write_text("mesh_fast_case/ascii_n.ply",
               "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
               "property float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\n"
               "element face 2\nproperty list uchar uint vertex_index\nend_header\n"
               "0 0 0 0 0 1 0 0\n2 0 0 0 0 1 1 0\n2 3 0 0 0.6 0.8 1 1\n0 3 0 0 0 1 0 1\n3 0 1 2\n3 0 2 3\n");
    compare("mesh_fast_case/ascii_n.ply");
    write_binary_ply("mesh_fast_case/le.ply", 0);
    compare("mesh_fast_case/le.ply");
    write_binary_ply("mesh_fast_case/be.ply", 1);
    compare("mesh_fast_case/be.ply");
}

/* The 1M knot of scenes/large-mesh.json (binary PLY with normals), which
 * the build makes: 4 s, 15 under ASan, so a case of its own (label slow). */
static void test_knot(void)
{
    FILE *knot = fopen(RTRT_SOURCE_DIR "/scenes/meshes/knot-1m.ply", "rb");
    CHECK(knot != NULL, "scenes/meshes/knot-1m.ply: not built (python3 scripts/trefoil_mesh.py)");
    if (!knot) return;
    fclose(knot);
    compare(RTRT_SOURCE_DIR "/scenes/meshes/knot-1m.ply");
}

/* The fast reader refuses path with a message naming it (and "path:line"
 * when line > 0). (assimp is not asked: on some of these it allocates
 * without bound, 32 GB for the overflowing index.) */
static void refused(const char *path, int line)
{
    loaded f = load(path, 1);
    char want[512];
    if (line > 0)
        snprintf(want, sizeof want, "%s:%d:", path, line);
    else
        snprintf(want, sizeof want, "%s", path);
    CHECK(f.st != RTRT_OK, "%s: the fast reader took a broken file", path);
    CHECK(strstr(f.error, want) != NULL, "%s: message '%s' does not name %s", path, f.error, want);
    unload(&f);
}

static void test_hostile(void)
{
    mkdir("mesh_fast_case", 0755);
    struct {
        const char *name, *text;
        int line;
    } bad[] = {
        {"h1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4},           /* a vertex not defined */
        {"h2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4},           /* index 0 */
        {"h3.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", 4},          /* negative beyond the start */
        {"h4.obj", "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", 2},           /* not a number */
        {"h5.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", 2},             /* two numbers */
        {"h6.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3a\n", 4},          /* junk in a corner */
        {"h7.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/9 2/9 3/9\n", 4},     /* a texture index not defined */
        {"h8.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0\nf 1 2 3\n", 4},   /* a short normal */
        {"h9.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 99999999999999999999999 2 3\n", 4}, /* overflow */
        {"h10.obj", "v 1e 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 1},         /* an exponent without digits */
        {"h11.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3", 0},            /* fine, no final newline: below */
    };
    for (size_t i = 0; i + 1 < sizeof bad / sizeof bad[0]; i++) {
        char path[256];
        snprintf(path, sizeof path, "mesh_fast_case/%s", bad[i].name);
        write_text(path, bad[i].text);
        refused(path, bad[i].line);
    }
    /* not finite: both paths refuse it, naming the vertex (mesh_load.c's check) */
    write_text("mesh_fast_case/h12.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    refused("mesh_fast_case/h12.obj", 0);
    write_text("mesh_fast_case/h13.obj", "v 0 0 0\nv 1 -Infinity 0\nv 0 1 0\nf 1 2 3\n");
    refused("mesh_fast_case/h13.obj", 0);
    write_text("mesh_fast_case/h11.obj", bad[10].text);
    compare("mesh_fast_case/h11.obj");
    /* PLY: truncated binary, an index out of range, a negative count, ascii junk */
    write_binary_ply("mesh_fast_case/hp.ply", 0);
    FILE *f = fopen("mesh_fast_case/hp.ply", "rb");
    unsigned char buf[4096];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    write_bytes("mesh_fast_case/hp1.ply", buf, n - 7);
    refused("mesh_fast_case/hp1.ply", 0);
    buf[n - 5] = 200; /* the triangle's second corner: vertex 200 */
    write_bytes("mesh_fast_case/hp2.ply", buf, n);
    refused("mesh_fast_case/hp2.ply", 0);
    write_text("mesh_fast_case/hp3.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list char int vertex_indices\n"
                                         "end_header\n0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n");
    refused("mesh_fast_case/hp3.ply", 13);
    write_text("mesh_fast_case/hp4.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                         "end_header\n0 0 0\n1 zz 0\n0 1 0\n3 0 1 2\n");
    refused("mesh_fast_case/hp4.ply", 11);
    /* a corner count the file cannot hold: refused before anything grows */
    write_text("mesh_fast_case/hp5.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list uint int vertex_indices\n"
                                         "end_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");
    refused("mesh_fast_case/hp5.ply", 13);
    write_text("mesh_fast_case/hp6.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                         "end_header\n0 0 0\n1 0 0\n0 1 0\n\n3 0 1 7\n");
    refused("mesh_fast_case/hp6.ply", 14);
}

/* Files the fast reader must leave to assimp: the result is assimp's. */
static void test_declined(void)
{
    mkdir("mesh_fast_case", 0755);
    const char *files[][2] = {
        {"d1.obj", "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n"},
        {"d2.obj", "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ng b\nf 3 2 1\n"},
        {"d3.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n"},
        {"d4.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1 2 3\n"},
        {"d6.obj", "v 0 0 0\nv .5 1 0\nv 0 1 0\nf 1 2 3\n"},
        {"d7.obj", "v 0 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 # a comment\n"},
        {"d5.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "property uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                   "0 0 0 9\n1 0 0 9\n0 1 0 9\n3 0 1 2\n"},
    };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[256];
        snprintf(path, sizeof path, "mesh_fast_case/%s", files[i][0]);
        write_text(path, files[i][1]);
        /* the fast reader declines it: mesh_fast_read reports nothing taken */
        rtrt_context_desc cd = {1, 0, NULL, NULL};
        rtrt_context *ctx;
        rtrt_context_create(&cd, &ctx);
        mesh_fast m;
        int taken = 1;
        rtrt_status st = mesh_fast_read(ctx, path, &m, &taken);
        CHECK(st == RTRT_OK && taken == 0, "%s: not declined (status %d, taken %d)", path, st, taken);
        if (taken) mesh_fast_free(&m);
        rtrt_context_destroy(ctx);
        loaded f = load(path, 1), a = load(path, 0);
        CHECK(f.st == a.st, "%s: %d / %d", path, f.st, a.st);
        if (!f.st && !a.st) same_scene(path, f.s, a.s);
        unload(&f);
        unload(&a);
    }
}

/* Corner positions of triangles (9 floats each) into c; returns the count. */
static size_t add_tri(float *c, size_t nt, const float a[3], const float b[3], const float d[3])
{
    memcpy(c + 9 * nt, a, 12);
    memcpy(c + 9 * nt + 3, b, 12);
    memcpy(c + 9 * nt + 6, d, 12);
    return nt + 1;
}

static void test_normals(void)
{
    enum { G = 24, MAX_T = 2 * G * G + 12 + 80 + 1 };
    float *pos = calloc(9 * (size_t)MAX_T, sizeof(float)), *h = calloc(9 * (size_t)MAX_T, sizeof(float)),
          *q = calloc(9 * (size_t)MAX_T, sizeof(float));
    CHECK(pos && h && q, "out of memory");
    if (!pos || !h || !q) return;
    /* a bumpy grid (shared vertices, uneven sums), a cube (80 degrees keeps
     * its faces), a fan of 80 triangles on one point (over the group cap of
     * 64: shaded flat) and a degenerate triangle */
    size_t nt = 0;
    for (int y = 0; y < G; y++)
        for (int x = 0; x < G; x++) {
            float v[4][3];
            for (int k = 0; k < 4; k++) {
                int vx = x + (k & 1), vy = y + (k >> 1);
                v[k][0] = (float)vx * 0.37f;
                v[k][1] = (float)vy * 0.41f;
                v[k][2] = 0.3f * sinf(0.7f * (float)vx) * cosf(0.5f * (float)vy);
            }
            nt = add_tri(pos, nt, v[0], v[1], v[3]);
            nt = add_tri(pos, nt, v[0], v[3], v[2]);
        }
    size_t cube0 = nt;
    static const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
    for (int f = 0; f < 6; f++) {
        float v[4][3];
        for (int k = 0; k < 4; k++)
            for (int a = 0; a < 3; a++) v[k][a] = (float)((quads[f][k] >> a) & 1) + 20.0f;
        nt = add_tri(pos, nt, v[0], v[1], v[2]);
        nt = add_tri(pos, nt, v[0], v[2], v[3]);
    }
    for (int k = 0; k < 80; k++) {
        float c[3] = {40, 40, 40}, a[3] = {40 + cosf(0.07f * k), 40 + sinf(0.07f * k), 40.5f},
              b[3] = {40 + cosf(0.07f * k + 0.05f), 40 + sinf(0.07f * k + 0.05f), 40.25f};
        nt = add_tri(pos, nt, c, a, b);
    }
    float d[3] = {50, 50, 50};
    nt = add_tri(pos, nt, d, d, d);
    CHECK(mesh_smooth_normals(pos, nt, h) == 0 && mesh_smooth_normals_sorted(pos, nt, q) == 0, "out of memory");
    CHECK(memcmp(h, q, 9 * nt * sizeof(float)) == 0, "hashed and sorted smooth normals differ");
    /* a grid corner's normal is a unit vector facing +z, the cube's the face's own */
    for (size_t c = 0; c < 3 * cube0; c++) {
        const float *n = h + 3 * c;
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        CHECK(fabsf(len - 1.0f) < 1e-5f && n[2] > 0.5f, "grid corner %zu: normal %g %g %g", c, n[0], n[1], n[2]);
    }
    for (size_t c = 3 * cube0; c < 3 * (cube0 + 12); c++) {
        const float *n = h + 3 * c;
        int axis = fabsf(n[0]) > 0.5f ? 0 : fabsf(n[1]) > 0.5f ? 1 : 2;
        CHECK(fabsf(fabsf(n[axis]) - 1.0f) < 1e-6f && n[(axis + 1) % 3] == 0.0f && n[(axis + 2) % 3] == 0.0f,
              "cube corner %zu: normal %g %g %g is not its face's", c, n[0], n[1], n[2]);
    }
    /* -0 among the coordinates: the sort decides, the same as before */
    for (size_t i = 0; i < 9 * nt; i++) q[i] = pos[i] == 0.0f ? -0.0f : pos[i];
    CHECK(mesh_smooth_normals(q, nt, h) == 0, "out of memory");
    float *r = calloc(9 * (size_t)MAX_T, sizeof(float));
    CHECK(r && mesh_smooth_normals_sorted(q, nt, r) == 0 && memcmp(h, r, 9 * nt * sizeof(float)) == 0,
          "with -0: not the sort's normals");
    free(r);
    free(pos);
    free(h);
    free(q);
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {{"same", test_same}, {"hostile", test_hostile}, {"declined", test_declined},
                                      {"large", test_large}, {"normals", test_normals},
                                      {"knot", test_knot}};
    return test_main(cases, (int)(sizeof cases / sizeof cases[0]), argc, argv);
}

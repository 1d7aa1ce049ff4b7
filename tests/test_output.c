/* test_output.c — the outputs beyond 8-bit sRGB, read back by other
 * readers than rtrt's: OpenEXR files through OpenEXR's own C reader
 * (OpenEXRCore), against the renderer's linear float buffer and its AOVs,
 * and 16-bit PNGs through libpng, against the 8-bit PNG; and the context's
 * progress callback as the volume loaders call it.
 * Usage: test_output CASE [RTRT] (the cli_* cases run the rtrt tool). */
#include <math.h>
#include <png.h>
#include <unistd.h>

#include "check.h"
#include "rtrt.h"

#ifdef RTRT_TEST_HAVE_OPENEXR
#include <openexr.h>
#endif

static const char *rtrt_tool; /* argv[2] */
static char dir[64];          /* a temporary folder of this run */

static void make_dir(void)
{
    snprintf(dir, sizeof dir, "/tmp/rtrt-test-output-XXXXXX");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        exit(1);
    }
}

static void remove_dir(void)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
}

/* Runs the tool with args (in dir); its exit status. */
static int run_rtrt(const char *args)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' render %s >/dev/null", dir, rtrt_tool, args);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* sRGB of linear c at 8 bits, from the curve (the renderer uses a 4097-entry table of it). */
/* (the EXR cases' helpers: unused in a build without OpenEXR) */
__attribute__((unused)) static int srgb8(float c)
{
    c = c > 0 ? (c < 1 ? c : 1) : 0;
    float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
    return (int)(s * 255.0f + 0.5f);
}

/* What a half can hold of x: its relative step is 2^-11, below 2^-14 (subnormal) its step 2^-24. */
__attribute__((unused)) static int half_close(float x, float y) { return fabsf(x - y) <= fabsf(x) * (1.0f / 2048) + (1.0f / 16777216); }

/* ---- PNG and PFM readers ---- */

/* 8- or 16-bit RGBA as it is stored (16 bits: the big-endian samples made host values). */
static uint16_t *read_png_raw(const char *path, int *w, int *h, int *depth)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    uint16_t *out = NULL;
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        fclose(f);
        free(out);
        return NULL;
    }
    png_init_io(png, f);
    png_read_png(png, info, PNG_TRANSFORM_IDENTITY, NULL);
    *w = (int)png_get_image_width(png, info);
    *h = (int)png_get_image_height(png, info);
    *depth = png_get_bit_depth(png, info);
    int rgba = png_get_color_type(png, info) == PNG_COLOR_TYPE_RGBA;
    png_bytepp rows = png_get_rows(png, info);
    out = rgba ? malloc(sizeof(uint16_t) * 4 * (size_t)*w * *h) : NULL;
    for (int y = 0; out && y < *h; y++)
        for (int x = 0; x < 4 * *w; x++)
            out[(size_t)y * 4 * *w + x] = *depth == 16 ? (uint16_t)(rows[y][2 * x] << 8 | rows[y][2 * x + 1])
                                                       : rows[y][x];
    png_destroy_read_struct(&png, &info, NULL);
    fclose(f);
    return out;
}

/* A PFM as rtrt writes it (little-endian, rows bottom to top) into row-major top-down floats. */
__attribute__((unused)) static float *read_pfm(const char *path, int channels, int w, int h)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char magic[3] = {0};
    int pw, ph;
    float scale;
    float *px = NULL;
    if (fscanf(f, "%2s %d %d %f", magic, &pw, &ph, &scale) == 4 && fgetc(f) == '\n' && pw == w && ph == h &&
        strcmp(magic, channels == 3 ? "PF" : "Pf") == 0) {
        px = malloc(sizeof(float) * channels * (size_t)w * h);
        for (int y = h - 1; px && y >= 0; y--)
            if (fread(px + (size_t)channels * w * y, sizeof(float), (size_t)channels * w, f) != (size_t)channels * w) {
                free(px);
                px = NULL;
            }
    }
    fclose(f);
    return px;
}

#ifdef RTRT_TEST_HAVE_OPENEXR
/* ---- an EXR through OpenEXR's own reader ---- */

#define EXR_MAX_CH 16
typedef struct exr_image {
    int w, h, n;
    char name[EXR_MAX_CH][32];
    int type[EXR_MAX_CH]; /* EXR_PIXEL_HALF / FLOAT as stored */
    float *plane[EXR_MAX_CH];
} exr_image;

static void exr_image_free(exr_image *im)
{
    for (int i = 0; i < im->n; i++) free(im->plane[i]);
    memset(im, 0, sizeof *im);
}

static const float *exr_plane(const exr_image *im, const char *name, int *type)
{
    for (int i = 0; i < im->n; i++)
        if (strcmp(im->name[i], name) == 0) {
            if (type) *type = im->type[i];
            return im->plane[i];
        }
    return NULL;
}

/* Every channel decoded to float planes; 0 on success. */
static int exr_read(const char *path, exr_image *im)
{
    memset(im, 0, sizeof *im);
    exr_context_t f;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    if (exr_start_read(&f, path, &init)) return -1;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *cl;
    int32_t lines = 0, rv = exr_get_data_window(f, 0, &dw) || exr_get_channels(f, 0, &cl) ||
                            exr_get_scanlines_per_chunk(f, 0, &lines);
    if (!rv) {
        im->w = dw.max.x - dw.min.x + 1;
        im->h = dw.max.y - dw.min.y + 1;
        im->n = cl->num_channels < EXR_MAX_CH ? cl->num_channels : EXR_MAX_CH;
        for (int i = 0; i < im->n; i++) {
            snprintf(im->name[i], sizeof im->name[i], "%s", cl->entries[i].name.str);
            im->type[i] = cl->entries[i].pixel_type;
            im->plane[i] = calloc((size_t)im->w * im->h, sizeof(float));
        }
    }
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int started = 0;
    for (int y = 0; !rv && y < im->h; y += lines) {
        exr_chunk_info_t ci;
        rv = exr_read_scanline_chunk_info(f, 0, dw.min.y + y, &ci);
        if (!rv) rv = started ? exr_decoding_update(f, 0, &ci, &dec) : exr_decoding_initialize(f, 0, &ci, &dec);
        for (int c = 0; !rv && c < dec.channel_count; c++) {
            const float *p = exr_plane(im, dec.channels[c].channel_name, NULL);
            dec.channels[c].decode_to_ptr = (uint8_t *)(p + (size_t)y * im->w);
            dec.channels[c].user_pixel_stride = sizeof(float);
            dec.channels[c].user_line_stride = (int32_t)sizeof(float) * im->w;
            dec.channels[c].user_data_type = EXR_PIXEL_FLOAT;
            dec.channels[c].user_bytes_per_element = sizeof(float);
        }
        if (!rv && !started) rv = exr_decoding_choose_default_routines(f, 0, &dec);
        started = 1;
        if (!rv) rv = exr_decoding_run(f, 0, &dec);
    }
    if (started) exr_decoding_destroy(f, &dec);
    exr_finish(&f);
    if (rv) exr_image_free(im);
    return rv ? -1 : 0;
}

/* The library path: the renderer's linear float buffer and AOVs into an EXR
 * (half, then float), and OpenEXR's reader gives them back. */
static void test_exr_library(void)
{
    CHECK(rtrt_exr_available(), "this build has OpenEXR");
    make_dir();
    rtrt_context *ctx;
    rtrt_scene *scene;
    rtrt_renderer *r;
    const int w = 96, h = 64;
    rtrt_context_create(&(rtrt_context_desc){.threads = 2}, &ctx);
    rtrt_scene_create_default(ctx, &scene);
    rtrt_renderer_create(ctx, scene, w, h, &r);
    rtrt_frame_desc fd = {.camera = {{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, 55}, .spp = 3,
                          .aovs = RTRT_AOV_DEPTH | RTRT_AOV_NORMAL};
    size_t n = (size_t)w * h;
    float *lin = malloc(16 * n), *depth = malloc(4 * n), *normal = malloc(12 * n);
    uint8_t *rgba8 = malloc(4 * n);
    /* no linear read while a frame is in flight: the sums are being written */
    CHECK(rtrt_renderer_submit(r, &fd) == RTRT_OK, "submit");
    CHECK(rtrt_renderer_read_linear(r, lin) == RTRT_ERR_INVALID_ARGUMENT, "read_linear refuses a frame in flight");
    CHECK(rtrt_renderer_finish(r) == RTRT_OK, "finish");
    CHECK(rtrt_renderer_read_linear(r, lin) == RTRT_OK, "read_linear: %s", rtrt_context_last_error(ctx));
    rtrt_renderer_read_rgba(r, rgba8);
    CHECK(rtrt_renderer_read_aov(r, RTRT_AOV_DEPTH, depth) == RTRT_OK, "depth");
    CHECK(rtrt_renderer_read_aov(r, RTRT_AOV_NORMAL, normal) == RTRT_OK, "normal");
    /* the linear values are the ones the 8-bit image encodes (within the table's step) */
    int off = 0, distinct = 0, hits = 0;
    for (size_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) off += abs(srgb8(lin[4 * i + c]) - rgba8[4 * i + c]) > 1;
        off += lin[4 * i + 3] != 1.0f;
        distinct += i > 0 && lin[4 * i] != lin[4 * i - 4];
        hits += isfinite(depth[i]) && depth[i] > 0;
    }
    CHECK(off == 0, "%d linear values do not encode to the 8-bit image", off);
    CHECK(distinct > (int)n / 4 && hits > (int)n / 2, "a real image: %d distinct neighbours, %d hits", distinct, hits);
    for (int fl = 0; fl < 2; fl++) {
        char path[128];
        snprintf(path, sizeof path, "%s/lib-%s.exr", dir, fl ? "float" : "half");
        rtrt_exr_desc d = {w, h, lin, depth, normal, fl};
        CHECK(rtrt_image_write_exr(ctx, path, &d) == RTRT_OK, "write %s: %s", path, rtrt_context_last_error(ctx));
        exr_image im;
        CHECK(exr_read(path, &im) == 0, "OpenEXR reads %s back", path);
        CHECK(im.w == w && im.h == h && im.n == 8, "%s: %dx%d, %d channels", path, im.w, im.h, im.n);
        static const char *const rgba[] = {"R", "G", "B", "A"}, *const nxyz[] = {"normal.X", "normal.Y", "normal.Z"};
        int want = fl ? EXR_PIXEL_FLOAT : EXR_PIXEL_HALF, type = -1, bad = 0;
        for (int c = 0; c < 4; c++) {
            const float *p = exr_plane(&im, rgba[c], &type);
            CHECK(p && type == want, "%s: channel %s of type %d", path, rgba[c], type);
            for (size_t i = 0; p && i < n; i++) bad += fl ? p[i] != lin[4 * i + c] : !half_close(lin[4 * i + c], p[i]);
        }
        CHECK(bad == 0, "%s: %d RGBA values differ from the linear buffer beyond %s", path, bad, fl ? "none" : "half");
        const float *z = exr_plane(&im, "depth.Z", &type);
        CHECK(z && type == EXR_PIXEL_FLOAT, "%s: depth.Z is float (%d)", path, type);
        bad = 0;
        for (size_t i = 0; z && i < n; i++) bad += !(z[i] == depth[i]); /* +inf == +inf on a miss */
        CHECK(bad == 0, "%s: %d depth values differ", path, bad);
        bad = 0;
        for (int c = 0; c < 3; c++) {
            const float *p = exr_plane(&im, nxyz[c], &type);
            CHECK(p && type == want, "%s: %s", path, nxyz[c]);
            for (size_t i = 0; p && i < n; i++) bad += fl ? p[i] != normal[3 * i + c] : !half_close(normal[3 * i + c], p[i]);
        }
        CHECK(bad == 0, "%s: %d normal values differ", path, bad);
        exr_image_free(&im);
    }
    /* no layers asked, none written; a failed write leaves no file */
    char path[160];
    snprintf(path, sizeof path, "%s/plain.exr", dir);
    CHECK(rtrt_image_write_exr(ctx, path, &(rtrt_exr_desc){w, h, lin}) == RTRT_OK, "plain EXR");
    exr_image im;
    CHECK(exr_read(path, &im) == 0 && im.n == 4, "plain EXR: RGBA only (%d channels)", im.n);
    exr_image_free(&im);
    snprintf(path, sizeof path, "%s/no/such/dir/x.exr", dir);
    CHECK(rtrt_image_write_exr(ctx, path, &(rtrt_exr_desc){w, h, lin}) == RTRT_ERR_IO, "unwritable path fails");
    CHECK(strstr(rtrt_context_last_error(ctx), "x.exr") != NULL, "message names the file: %s", rtrt_context_last_error(ctx));
    CHECK(rtrt_image_write_exr(ctx, path, &(rtrt_exr_desc){0, h, lin}) == RTRT_ERR_INVALID_ARGUMENT, "empty size");
    free(lin), free(depth), free(normal), free(rgba8);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(scene);
    rtrt_context_destroy(ctx);
    remove_dir();
}

/* The tool: -o a.exr --aov depth,normal holds the depth of --aov depth's PFM
 * exactly, and its colour is the 8-bit PNG's before rounding. */
static void test_exr_cli(void)
{
    make_dir();
    const int w = 80, h = 60;
    const char *common = "--size 80x60 --threads 2 --spp 2 --aov depth,normal";
    char args[256];
    snprintf(args, sizeof args, "%s -o a.exr", common);
    CHECK(run_rtrt(args) == 0, "render -o a.exr");
    snprintf(args, sizeof args, "%s -o a.png", common);
    CHECK(run_rtrt(args) == 0, "render -o a.png");
    char path[160];
    snprintf(path, sizeof path, "%s/a-depth.pfm", dir);
    float *depth = read_pfm(path, 1, w, h);
    snprintf(path, sizeof path, "%s/a-normal.pfm", dir);
    float *normal = read_pfm(path, 3, w, h);
    snprintf(path, sizeof path, "%s/a.png", dir);
    int pw = 0, ph = 0, bits = 0;
    uint16_t *png = read_png_raw(path, &pw, &ph, &bits);
    exr_image im;
    snprintf(path, sizeof path, "%s/a.exr", dir);
    int ok = exr_read(path, &im) == 0;
    CHECK(ok && depth && normal && png && pw == w && bits == 8, "the files read back");
    snprintf(path, sizeof path, "%s/a-depth.pfm", dir);
    if (ok && depth && normal && png) {
        const float *z = exr_plane(&im, "depth.Z", NULL), *rgb[3] = {exr_plane(&im, "R", NULL), exr_plane(&im, "G", NULL),
                                                                    exr_plane(&im, "B", NULL)};
        const float *nx = exr_plane(&im, "normal.X", NULL);
        CHECK(z && rgb[0] && rgb[1] && rgb[2] && nx, "channels R G B depth.Z normal.X");
        int bad_z = 0, bad_c = 0, bad_n = 0, hits = 0;
        for (int i = 0; z && nx && rgb[2] && i < w * h; i++) {
            bad_z += !(z[i] == depth[i]);
            hits += isfinite(depth[i]);
            bad_n += !half_close(normal[3 * i], nx[i]);
            /* half rounding can move an 8-bit level by one */
            for (int c = 0; c < 3; c++) bad_c += abs(srgb8(rgb[c][i]) - png[4 * i + c]) > 2;
        }
        CHECK(bad_z == 0 && hits > w * h / 2, "EXR depth.Z equals --aov depth: %d differ, %d hits", bad_z, hits);
        CHECK(bad_n == 0, "EXR normal.X equals --aov normal within half: %d differ", bad_n);
        CHECK(bad_c == 0, "EXR colour through sRGB is the PNG's: %d channels differ by more than 2", bad_c);
    }
    if (ok) exr_image_free(&im);
    /* and the option checks: --exr-float only for .exr, -o - takes no AOVs */
    CHECK(run_rtrt("--size 8x8 -o b.png --exr-float 2>/dev/null") == 2, "--exr-float with .png is refused");
    snprintf(args, sizeof args, "--size 8x8 --threads 1 -o f.exr --exr-float");
    CHECK(run_rtrt(args) == 0, "--exr-float");
    snprintf(path, sizeof path, "%s/f.exr", dir);
    ok = exr_read(path, &im) == 0;
    int type = -1;
    CHECK(ok && exr_plane(&im, "R", &type) && type == EXR_PIXEL_FLOAT, "--exr-float writes float RGBA (%d)", type);
    if (ok) exr_image_free(&im);
    free(depth), free(normal), free(png);
    remove_dir();
}
#else
static void test_exr_library(void) { printf("skipped: built without OpenEXR\n"); exit(77); }
static void test_exr_cli(void) { test_exr_library(); }
#endif

/* --bit-depth 16: a 16-bit RGBA PNG whose top byte is the 8-bit PNG's within 1. */
static void test_png16(void)
{
    make_dir();
    CHECK(run_rtrt("--size 96x64 --threads 2 --spp 2 -o a8.png") == 0, "8-bit");
    CHECK(run_rtrt("--size 96x64 --threads 2 --spp 2 -o a16.png --bit-depth 16") == 0, "16-bit");
    CHECK(run_rtrt("--size 8x8 -o a.ppm --bit-depth 16 2>/dev/null") == 2, "--bit-depth 16 with .ppm is refused");
    char path[160];
    int w8 = 0, h8 = 0, d8 = 0, w16 = 0, h16 = 0, d16 = 0;
    snprintf(path, sizeof path, "%s/a8.png", dir);
    uint16_t *p8 = read_png_raw(path, &w8, &h8, &d8);
    snprintf(path, sizeof path, "%s/a16.png", dir);
    uint16_t *p16 = read_png_raw(path, &w16, &h16, &d16);
    CHECK(p8 && p16 && d8 == 8 && d16 == 16 && w16 == 96 && h16 == 64 && w8 == w16 && h8 == h16,
          "depths %d and %d, sizes %dx%d and %dx%d", d8, d16, w8, h8, w16, h16);
    int off = 0, low_bits = 0, alpha = 0;
    for (int i = 0; p8 && p16 && i < 4 * w8 * h8; i++) {
        if (i % 4 == 3) {
            alpha += p16[i] != 65535;
            continue;
        }
        off += abs((p16[i] >> 8) - p8[i]) > 1;
        low_bits += (p16[i] & 0xff) != 0; /* not an 8-bit image widened */
    }
    CHECK(off == 0, "%d channels' top 8 bits differ from the 8-bit PNG by more than 1", off);
    CHECK(alpha == 0, "alpha 65535");
    CHECK(low_bits > w8 * h8, "the low byte carries data (%d channels nonzero)", low_bits);
    free(p8), free(p16);
    remove_dir();
}

/* ---- the context's progress callback, as volume loads call it ---- */

typedef struct calls {
    int n, bad_order, bad_what;
    double first, last;
    const char *want;
} calls;

static void record(void *user, const char *what, double done)
{
    calls *c = user;
    if (c->n == 0) c->first = done;
    c->bad_order += done < c->last || done < 0 || done > 1;
    c->bad_what += strcmp(what, c->want) != 0;
    c->last = done;
    c->n++;
}

/* 0 first, never backwards, exactly 1 last, a few hundred calls at most;
 * the file is named; a context without a callback loads the same. */
static void check_calls(const calls *c, const char *what)
{
    CHECK(c->n >= 3 && c->n <= 300, "%s: %d progress calls", what, c->n);
    CHECK(c->first == 0 && c->last == 1 && c->bad_order == 0, "%s: first %g, last %g, %d out of order", what, c->first,
          c->last, c->bad_order);
    CHECK(c->bad_what == 0, "%s: %d calls named another job", what, c->bad_what);
}

static void test_load_progress(void)
{
    make_dir();
    char path[128];
    snprintf(path, sizeof path, "%s/v.raw", dir);
    const int nx = 40, ny = 30, nz = 150;
    FILE *f = fopen(path, "wb");
    for (int i = 0; f && i < nx * ny * nz; i++) fputc(i * 7 % 251, f);
    if (f) fclose(f);
    calls c = {.want = path, .last = 0};
    rtrt_context *ctx, *plain;
    rtrt_context_create(&(rtrt_context_desc){.threads = 1, .progress = record, .progress_user = &c}, &ctx);
    rtrt_context_create(&(rtrt_context_desc){.threads = 1}, &plain);
    rtrt_volume_desc d = {{nx, ny, nz}, RTRT_VOXEL_U8};
    rtrt_volume *v = NULL, *w = NULL;
    CHECK(rtrt_volume_load_raw(ctx, path, &d, &v) == RTRT_OK, "raw: %s", rtrt_context_last_error(ctx));
    check_calls(&c, "raw (mapped)");
    CHECK(rtrt_volume_load_raw(plain, path, &d, &w) == RTRT_OK, "raw without a callback");
    float lo1, hi1, lo2, hi2;
    rtrt_volume_info(v, NULL, &lo1, &hi1, NULL);
    rtrt_volume_info(w, NULL, &lo2, &hi2, NULL);
    CHECK(lo1 == lo2 && hi1 == hi2 && hi1 == 250, "the same volume either way (range %g..%g)", lo1, hi1);
    rtrt_volume_destroy(v);
    rtrt_volume_destroy(w);
    /* a failed load ends its job too (at 1), so a bar is never left drawn */
    c = (calls){.want = path};
    d.dims[2] = nz + 1;
    CHECK(rtrt_volume_load_raw(ctx, path, &d, &v) != RTRT_OK, "short file refused");
    CHECK(c.n == 0 || c.last == 1, "a refused load: %d calls, last %g", c.n, c.last);
#ifdef RTRT_CH2_FILE
    /* gzip-streamed NIfTI: counting pass, then slices */
    if (access(RTRT_CH2_FILE, R_OK) == 0) {
        c = (calls){.want = RTRT_CH2_FILE};
        CHECK(rtrt_volume_load(ctx, RTRT_CH2_FILE, 0, &v) == RTRT_OK, "ch2: %s", rtrt_context_last_error(ctx));
        check_calls(&c, "ch2.nii.gz (gzip stream)");
        rtrt_volume_destroy(v);
    } else {
        printf("(ch2.nii.gz not installed: the gzip case is not run)\n");
    }
#endif
    rtrt_context_destroy(ctx);
    rtrt_context_destroy(plain);
    remove_dir();
}

int main(int argc, char **argv)
{
    static char tool[4096];
    /* the cases run it from their own folder */
    rtrt_tool = argc > 2 && realpath(argv[2], tool) ? tool : "rtrt";
    static const test_case cases[] = {{"exr_library", test_exr_library}, {"exr_cli", test_exr_cli}, {"png16", test_png16},
                                      {"load_progress", test_load_progress}};
    return test_main(cases, (int)(sizeof cases / sizeof cases[0]), argc > 1 ? 2 : argc, argv);
}

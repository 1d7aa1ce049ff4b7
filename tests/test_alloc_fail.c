/* test_alloc_fail.c — allocation-failure injection: for N = 1, 2, ... the
 * N-th of rtrt's own allocations (and every later one) fails while a scene
 * or a volume is loaded, committed and rendered, until a run needs fewer
 * than N. Every run must end with an error status and a message, or with
 * success; never a crash. Run under AddressSanitizer, the leak check at exit
 * covers every failed run. (Allocations inside libraries — assimp, teem,
 * libpng — are not counted: only the memory.h layer is hooked.) */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "../src/core/memory.h"
#include "check.h"
#include "rtrt.h"

typedef rtrt_status (*build_fn)(rtrt_context *ctx, rtrt_scene **s, rtrt_volume **v);

static rtrt_status build_room(rtrt_context *ctx, rtrt_scene **s, rtrt_volume **v)
{
    (void)v;
    return rtrt_scene_create_default(ctx, s);
}

static rtrt_status build_file(rtrt_context *ctx, rtrt_scene **s, rtrt_volume **v)
{
    (void)v;
    rtrt_scene_settings set;
    return rtrt_scene_load(ctx, RTRT_SOURCE_DIR "/scenes/still-life.json", s, &set);
}

/* A 24^3 ball of value 100 in a field of 0: a real isosurface. */
static rtrt_status build_volume(rtrt_context *ctx, rtrt_scene **s, rtrt_volume **v)
{
    enum { N = 24 };
    static uint8_t vox[N * N * N];
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                float dx = x - 11.5f, dy = y - 11.5f, dz = z - 11.5f;
                vox[(z * N + y) * N + x] = (uint8_t)(sqrtf(dx * dx + dy * dy + dz * dz) < 8.0f ? 100 : 0);
            }
    rtrt_volume_desc d = {{N, N, N}, RTRT_VOXEL_U8, {0.1f, 0.1f, 0.1f}};
    rtrt_status st = rtrt_volume_create(ctx, &d, vox, v);
    if (st) return st;
    if ((st = rtrt_scene_create(ctx, s))) return st;
    rtrt_volume_style style = {RTRT_VOLUME_ISOSURFACE, 1, {50.0f}, {{0.8f, 0.7f, 0.6f}}};
    uint32_t id;
    if ((st = rtrt_scene_add_volume(*s, *v, (rtrt_vec3){-1.2f, -1.2f, -1.2f}, &style, &id))) return st;
    return rtrt_scene_add_light(*s, &(rtrt_light){RTRT_LIGHT_POINT, {3, 4, 5}, {0}, {1, 1, 1}});
}

/* The NIfTI head from mricron-data cut to a block round its middle: its
 * own header (sform and all) with the block's dimensions, its voxels,
 * gzipped as the package ships it, so the same gzip-streamed NIfTI path at
 * a hundredth of the voxels (the whole head made the 72 runs 11 s). The
 * block's edges are not multiples of the 4-voxel bricks, as the head's are
 * not. Plain malloc here: only rtrt's own allocations are counted. */
enum { CUT_X = 45, CUT_Y = 51, CUT_Z = 47 };
static char ch2_cut[] = "/tmp/rtrt-alloc-XXXXXX.nii.gz";

static void make_ch2_cut(void)
{
    gzFile in = gzopen(RTRT_CH2_FILE, "rb");
    CHECK(in != NULL, "cannot open %s (mricron-data)", RTRT_CH2_FILE);
    unsigned char h[352];
    CHECK(gzread(in, h, sizeof h) == (int)sizeof h, "%s: short header", RTRT_CH2_FILE);
    int16_t dim[8], datatype;
    float vox_offset, srow[3][4];
    memcpy(dim, h + 40, sizeof dim);
    memcpy(&datatype, h + 70, sizeof datatype);
    memcpy(&vox_offset, h + 108, sizeof vox_offset);
    memcpy(srow, h + 280, sizeof srow);
    CHECK(dim[0] == 3 && datatype == 2 && vox_offset == 352.0f && dim[1] > CUT_X && dim[2] > CUT_Y && dim[3] > CUT_Z,
          "%s: not the 3-D u8 head this test expects", RTRT_CH2_FILE);
    size_t nx = (size_t)dim[1], ny = (size_t)dim[2], nz = (size_t)dim[3];
    uint8_t *all = malloc(nx * ny * nz), *cut = malloc((size_t)CUT_X * CUT_Y * CUT_Z);
    CHECK(all && cut, "memory for the head");
    CHECK(gzread(in, all, (unsigned)(nx * ny * nz)) == (int)(nx * ny * nz), "%s: short data", RTRT_CH2_FILE);
    gzclose(in);
    size_t x0 = (nx - CUT_X) / 2, y0 = (ny - CUT_Y) / 2, z0 = (nz - CUT_Z) / 2;
    for (size_t z = 0; z < CUT_Z; z++)
        for (size_t y = 0; y < CUT_Y; y++)
            memcpy(cut + (z * CUT_Y + y) * CUT_X, all + ((z0 + z) * ny + y0 + y) * nx + x0, CUT_X);
    dim[1] = CUT_X, dim[2] = CUT_Y, dim[3] = CUT_Z;
    memcpy(h + 40, dim, sizeof dim);
    /* the block where it was in the head: its first voxel's world position */
    for (int r = 0; r < 3; r++) srow[r][3] += srow[r][0] * (float)x0 + srow[r][1] * (float)y0 + srow[r][2] * (float)z0;
    memcpy(h + 280, srow, sizeof srow);
    int fd = mkstemps(ch2_cut, 7);
    CHECK(fd >= 0, "temp file for the cut head");
    gzFile out = gzdopen(fd, "wb");
    CHECK(out != NULL, "gzdopen");
    CHECK(gzwrite(out, h, sizeof h) == (int)sizeof h && gzwrite(out, cut, CUT_X * CUT_Y * CUT_Z) == CUT_X * CUT_Y * CUT_Z,
          "writing %s", ch2_cut);
    CHECK(gzclose(out) == Z_OK, "closing %s", ch2_cut);
    free(all);
    free(cut);
}

static rtrt_status build_volume_file(rtrt_context *ctx, rtrt_scene **s, rtrt_volume **v)
{
    rtrt_status st = rtrt_volume_load(ctx, ch2_cut, 0, v);
    if (st) return st;
    if ((st = rtrt_scene_create(ctx, s))) return st;
    rtrt_volume_style style = {RTRT_VOLUME_ISOSURFACE, 1, {60.5f}, {{0.9f, 0.8f, 0.7f}}};
    uint32_t id;
    if ((st = rtrt_scene_add_volume(*s, *v, (rtrt_vec3){-1, -1, -1}, &style, &id))) return st;
    return rtrt_scene_add_light(*s, &(rtrt_light){RTRT_LIGHT_POINT, {3, 4, 5}, {0}, {1, 1, 1}});
}

/* One whole run: context, scene, commit, renderer, two frames, PNG. */
static rtrt_status run_once(build_fn build, const char *png, char *msg, size_t msz)
{
    rtrt_context *ctx = NULL;
    rtrt_scene *s = NULL;
    rtrt_volume *v = NULL;
    rtrt_renderer *r = NULL;
    uint8_t *rgba = NULL;
    msg[0] = 0;
    rtrt_status st = rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    if (st) {
        snprintf(msg, msz, "context: %s", rtrt_status_string(st)); /* no context to carry more */
        return st;
    }
    rtrt_camera cam = {{0.3f, 1.5f, 5.0f}, {0, 0.5f, 0}, {0, 1, 0}, 50.0f};
    rtrt_frame_desc f = {cam, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 2, 0, RTRT_AOV_DEPTH, 0};
    if ((st = build(ctx, &s, &v))) goto done;
    if ((st = rtrt_scene_commit(s))) goto done;
    if ((st = rtrt_renderer_create(ctx, s, 40, 30, &r))) goto done;
    if ((st = rtrt_render_frame(r, &f))) goto done;
    f.accumulate = 1;
    if ((st = rtrt_render_frame(r, &f))) goto done;
    rgba = mem_malloc(4 * 40 * 30);
    if (!rgba) {
        st = RTRT_ERR_OUT_OF_MEMORY;
        snprintf(msg, msz, "test buffer");
        goto done;
    }
    rtrt_renderer_read_rgba(r, rgba);
    st = rtrt_image_write(ctx, png, rgba, 40, 30);
done:
    if (st && !msg[0]) snprintf(msg, msz, "%s", rtrt_context_last_error(ctx));
    mem_free(rgba);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_volume_destroy(v);
    rtrt_context_destroy(ctx);
    return st;
}

static void inject(build_fn build, const char *what)
{
    char png[] = "/tmp/rtrt-alloc-XXXXXX.png";
    int fd = mkstemps(png, 4);
    CHECK(fd >= 0, "temp file");
    close(fd);
    char msg[1100];
    mem_debug_fail_from(-1); /* count only */
    CHECK(run_once(build, png, msg, sizeof msg) == RTRT_OK, "%s without injection: %s", what, msg);
    long total = mem_debug_count();
    CHECK(total > 10, "%s: only %ld allocations counted: is the hook wired?", what, total);
    int failed = 0;
    long n;
    for (n = 1; n <= total + 1; n++) {
        mem_debug_fail_from(n);
        rtrt_status st = run_once(build, png, msg, sizeof msg);
        long made = mem_debug_count();
        if (made < n) {
            /* no allocation failed in this run: it must have succeeded */
            CHECK(st == RTRT_OK, "%s N=%ld: failed with nothing injected: %s", what, n, msg);
            break;
        }
        failed++;
        CHECK(st != RTRT_OK, "%s N=%ld of %ld: allocation failed but the run reported success", what, n, total);
        CHECK(msg[0] != 0, "%s N=%ld: failure with no message", what, n);
        if (st == RTRT_OK) break;
    }
    mem_debug_fail_from(0);
    CHECK(failed >= total, "%s: %d failing runs for %ld allocations", what, failed, total);
    printf("%s: %ld allocations, %d injected failures, each a clean error\n", what, total, failed);
    unlink(png);
}

/* mem_alloc_aligned zeroes through calloc's fresh pages: every block,
 * small and past the mmap threshold, is aligned and reads as zeros, also
 * after a freed block of the same size was dirtied (glibc reuses it); a
 * renderer never rendered reads back all zeros; overflow and the failure
 * hook give NULL. */
static void aligned(void)
{
    static const size_t sizes[] = {1, 3, 64, 4000, 200000, (size_t)9 << 20};
    static const size_t aligns[] = {8, 64, 128, 4096};
    for (int round = 0; round < 2; round++)
        for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
            for (size_t j = 0; j < sizeof aligns / sizeof aligns[0]; j++) {
                unsigned char *p = mem_alloc_aligned(sizes[i], 1, aligns[j]);
                CHECK(p != NULL, "%zu bytes aligned to %zu: NULL", sizes[i], aligns[j]);
                CHECK(((uintptr_t)p & (aligns[j] - 1)) == 0, "%p is not aligned to %zu", (void *)p, aligns[j]);
                size_t nonzero = 0;
                for (size_t k = 0; k < sizes[i]; k++) nonzero += p[k] != 0;
                CHECK(nonzero == 0, "round %d: %zu of %zu bytes (align %zu) not zero", round, nonzero, sizes[i], aligns[j]);
                memset(p, 0xa5, sizes[i]); /* dirty it: the next round may get the same memory */
                mem_free_aligned(p);
            }
    mem_free_aligned(NULL);
    CHECK(mem_alloc_aligned(SIZE_MAX / 2, 4, 64) == NULL, "an overflowing size was allocated");
    mem_debug_fail_from(1);
    void *q = mem_alloc_aligned(16, 16, 64);
    mem_debug_fail_from(0);
    CHECK(q == NULL, "the failure hook did not fail mem_alloc_aligned");

    enum { W = 77, H = 45 };
    rtrt_context *ctx = NULL;
    rtrt_scene *s = NULL;
    rtrt_renderer *r = NULL;
    CHECK(rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx) == RTRT_OK, "context");
    CHECK(rtrt_scene_create_default(ctx, &s) == RTRT_OK && rtrt_scene_commit(s) == RTRT_OK, "room");
    CHECK(rtrt_renderer_create(ctx, s, W, H, &r) == RTRT_OK, "renderer: %s", rtrt_context_last_error(ctx));
    static uint8_t img[W * H * 4];
    memset(img, 0x5a, sizeof img);
    rtrt_renderer_read_rgba(r, img);
    size_t nonzero = 0;
    for (size_t k = 0; k < sizeof img; k++) nonzero += img[k] != 0;
    CHECK(nonzero == 0, "a renderer never rendered reads %zu non-zero bytes", nonzero);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
    printf("aligned blocks of %zu sizes x %zu alignments zeroed twice; unrendered %dx%d reads zeros\n",
           sizeof sizes / sizeof sizes[0], sizeof aligns / sizeof aligns[0], W, H);
}

static void room(void) { inject(build_room, "default room"); }
static void scene_file(void) { inject(build_file, "still-life scene file"); }
static void volume(void) { inject(build_volume, "volume"); }
static void volume_file(void)
{
    make_ch2_cut();
    inject(build_volume_file, "NIfTI volume file");
    unlink(ch2_cut);
}

TEST_MAIN({"aligned", aligned}, {"room", room}, {"scene_file", scene_file}, {"volume", volume}, {"volume_file", volume_file})

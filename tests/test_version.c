/* test_version.c — the version and the growth rule of rtrt.h: the header's
 * version is the library's; rtrt_context_create records the caller's header
 * version and refuses a newer one; descriptors are read through CTX_DESC
 * (the caller's part copied, the rest zero = default). */
#include <stddef.h>
#include <stdio.h>

#include "check.h"
#include "rtrt.h"
#include "../src/par/context.h"

static void test_header_versions(void)
{
    char s[32];
    snprintf(s, sizeof s, "%d.%d.%d", RTRT_VERSION_MAJOR, RTRT_VERSION_MINOR, RTRT_VERSION_PATCH);
    CHECK(strcmp(s, RTRT_VERSION_STRING) == 0, "RTRT_VERSION_STRING %s, parts %s", RTRT_VERSION_STRING, s);
    CHECK(strcmp(rtrt_version(), RTRT_VERSION_STRING) == 0, "library %s, header %s", rtrt_version(), RTRT_VERSION_STRING);
    CHECK(rtrt_version_number() == RTRT_VERSION_NUMBER, "%d", rtrt_version_number());
    CHECK(RTRT_VERSION_NUMBER == RTRT_VERSION_MAJOR * 10000 + RTRT_VERSION_MINOR * 100 + RTRT_VERSION_PATCH, "number");

    rtrt_context *ctx = (rtrt_context *)1;
    /* a header newer than the library, or older than the first versioned one */
    CHECK(rtrt_context_create_versioned(RTRT_VERSION_NUMBER + 1, NULL, &ctx) == RTRT_ERR_UNSUPPORTED && !ctx, "newer");
    ctx = (rtrt_context *)1;
    CHECK(rtrt_context_create_versioned(599, NULL, &ctx) == RTRT_ERR_UNSUPPORTED && !ctx, "older than 0.6.0");
    /* the macro passes this header's version; the function of the same name the library's */
    CHECK(rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx) == RTRT_OK, "create");
    CHECK(rtrt_context_header_version(ctx) == RTRT_VERSION_NUMBER, "%d", rtrt_context_header_version(ctx));
    CHECK(rtrt_context_threads(ctx) == 1, "threads %d", rtrt_context_threads(ctx));
    rtrt_context_destroy(ctx);
    rtrt_status (*fn)(const rtrt_context_desc *, rtrt_context **) = rtrt_context_create;
    CHECK(fn(NULL, &ctx) == RTRT_OK && rtrt_context_header_version(ctx) == RTRT_VERSION_NUMBER, "function");
    rtrt_context_destroy(ctx);
    CHECK(rtrt_context_create_versioned(600, &(rtrt_context_desc){2, 0}, &ctx) == RTRT_OK, "0.6.0 caller");
    CHECK(rtrt_context_header_version(ctx) == 600 && rtrt_context_threads(ctx) == 2, "0.6.0 caller's fields");
    rtrt_context_destroy(ctx);
}

static void test_desc_read(void)
{
    rtrt_context *ctx;
    CHECK(rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx) == RTRT_OK, "create");
    /* NULL: every field zero (default) */
    rtrt_frame_desc f;
    memset(&f, 0xab, sizeof f);
    const rtrt_frame_desc *none = NULL;
    rtrt_frame_desc *got = CTX_DESC(ctx, CTX_DESC_FRAME, none, f);
    rtrt_frame_desc zero;
    memset(&zero, 0, sizeof zero);
    CHECK(got == &f && memcmp(&f, &zero, sizeof f) == 0, "NULL gives zeros");
    /* a caller of this header: every field copied */
    rtrt_volume_desc vd = {{3, 4, 5}, RTRT_VOXEL_U16, {1, 2, 3}, 1, 1, 7}, v;
    CTX_DESC(ctx, CTX_DESC_VOLUME, &vd, v);
    CHECK(memcmp(&v, &vd, sizeof v) == 0, "copied");
    /* a zero-initialised descriptor renders (zero means default) */
    rtrt_scene *s;
    rtrt_renderer *r;
    CHECK(rtrt_scene_create_default(ctx, &s) == RTRT_OK && rtrt_renderer_create(ctx, s, 16, 8, &r) == RTRT_OK, "room");
    rtrt_frame_desc fd = {0};
    fd.camera = (rtrt_camera){{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, 55.0f};
    CHECK(rtrt_render_frame(r, &fd) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    uint8_t px[16 * 8 * 4];
    rtrt_renderer_read_rgba(r, px);
    int lit = 0;
    for (int i = 0; i < 16 * 8; i++) lit += px[4 * i] + px[4 * i + 1] + px[4 * i + 2] > 30 && px[4 * i + 3] == 255;
    CHECK(lit > 64, "%d of 128 pixels lit", lit);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    /* a descriptor that grew: 0.7.0 appended rtrt_dist_desc.accumulation;
     * a 0.6.0 caller's struct ends before it, so it reads as zero */
    rtrt_dist_desc dd = {RTRT_DIST_QUEUE_FLAT, 5, RTRT_DIST_BARRIER_RMA, 1, 1}, dn, d6;
    CTX_DESC(ctx, CTX_DESC_DIST, &dd, dn);
    CHECK(memcmp(&dn, &dd, sizeof dd) == 0, "this header's dist desc copied whole");
    rtrt_context *old;
    CHECK(rtrt_context_create_versioned(600, NULL, &old) == RTRT_OK, "0.6.0 caller");
    CTX_DESC(old, CTX_DESC_DIST, &dd, d6);
    CHECK(d6.queue == dd.queue && d6.batch == 5 && d6.barrier == dd.barrier && d6.gather_jobs == 1 && d6.accumulation == 0,
          "0.6.0 dist desc: %d %d %d %d %d", (int)d6.queue, d6.batch, (int)d6.barrier, d6.gather_jobs, d6.accumulation);
    rtrt_frame_desc f6;
    CTX_DESC(old, CTX_DESC_FRAME, &fd, f6);
    CHECK(memcmp(&f6, &fd, sizeof fd) == 0, "unchanged descriptors are read whole for 0.6.0 callers");
    rtrt_context_destroy(old);
    rtrt_context_destroy(ctx);
}

/* 0.8.0 added the MIP step beside rtrt_volume_style
 * (rtrt_scene_set_volume_mip_step), not in it: the style is returned by
 * value (rtrt_volume_style_default), so its layout is the ABI of
 * librtrt.so.0 and must stay as 0.7.0 had it. */
static void test_value_structs(void)
{
    CHECK(RTRT_VERSION_NUMBER >= 800, "the MIP step setter came with 0.8.0 (%d)", RTRT_VERSION_NUMBER);
    if (sizeof(void *) == 8) {
        CHECK(sizeof(rtrt_volume_style) == 184, "rtrt_volume_style is %zu bytes (0.7.0: 184)", sizeof(rtrt_volume_style));
        CHECK(offsetof(rtrt_volume_style, time) == 176, "rtrt_volume_style.time at %zu (0.7.0: 176)",
              offsetof(rtrt_volume_style, time));
        CHECK(offsetof(rtrt_volume_style, tf) == 128, "rtrt_volume_style.tf at %zu (0.7.0: 128)",
              offsetof(rtrt_volume_style, tf));
    }
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {{"header_versions", test_header_versions}, {"desc_read", test_desc_read},
                                       {"value_structs", test_value_structs}};
    return test_main(cases, 3, argc, argv);
}

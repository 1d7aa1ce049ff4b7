/* test_dvr.c — direct volume rendering, slices, colour maps and the
 * orthographic camera against analytic answers: Beer-Lambert through a
 * constant slab (any step), compositing with geometry inside the volume,
 * early termination within one level, empty-space skipping identical to
 * none, the same image on any thread count and schedule, slices showing the
 * trilinear value at the pixel's point, parallel orthographic rays, and the
 * messages for bad transfer functions. */
#include <unistd.h>

#include "../src/render/camera.h"
#include "../src/render/srgb.h"
#include "../src/scene/scene.h"
#include "../src/volume/volume_dvr.h"
#include "check.h"

typedef struct fixture {
    rtrt_context *ctx;
    rtrt_volume *vol;
    rtrt_scene *scene;
    rtrt_transfer_function *tf;
    uint32_t id;
} fixture;

static fixture make(int threads, const rtrt_volume_desc *d, const void *voxels)
{
    fixture f = {0};
    CHECK(rtrt_context_create(&(rtrt_context_desc){threads, 0}, &f.ctx) == RTRT_OK, "context");
    CHECK(rtrt_volume_create(f.ctx, d, voxels, &f.vol) == RTRT_OK, "volume: %s", rtrt_context_last_error(f.ctx));
    CHECK(rtrt_scene_create(f.ctx, &f.scene) == RTRT_OK, "scene");
    rtrt_scene_set_background(f.scene, (rtrt_vec3){0, 0, 0}); /* so "lit" means something was drawn */
    return f;
}

static void place(fixture *f, const rtrt_volume_style *st)
{
    CHECK(rtrt_scene_add_volume(f->scene, f->vol, (rtrt_vec3){0, 0, 0}, st, &f->id) == RTRT_OK, "add volume: %s",
          rtrt_context_last_error(f->ctx));
}

static void release(fixture *f)
{
    rtrt_scene_destroy(f->scene);
    rtrt_volume_destroy(f->vol);
    rtrt_transfer_function_destroy(f->tf);
    rtrt_context_destroy(f->ctx);
}

/* One frame of f's scene (committed) into a new buffer. */
static uint8_t *render(fixture *f, const rtrt_camera *cam, int w, int h, rtrt_schedule sched)
{
    rtrt_renderer *r = NULL;
    CHECK(rtrt_renderer_create(f->ctx, f->scene, w, h, &r) == RTRT_OK, "renderer");
    rtrt_frame_desc fd = {*cam, sched, 0, 0, 1, 0, 0, 0, 0};
    CHECK(rtrt_render_frame(r, &fd) == RTRT_OK, "render: %s", rtrt_context_last_error(f->ctx));
    uint8_t *px = malloc(4 * (size_t)w * h);
    rtrt_renderer_read_rgba(r, px);
    rtrt_renderer_destroy(r);
    return px;
}

static rtrt_volume_style dvr_style(const rtrt_transfer_function *tf)
{
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_DVR;
    st.tf = tf;
    return st;
}

/* ---- Beer-Lambert ---- */

/* A constant medium: value 5 everywhere, opacity a per unit length; a ray
 * along z through the whole volume crosses L = (nz - 1) * sz. */
static void test_beer_lambert(void)
{
    enum { NX = 6, NY = 6, NZ = 41 };
    static float vox[NX * NY * NZ];
    for (int i = 0; i < NX * NY * NZ; i++) vox[i] = 5.0f;
    const float a = 0.06f, sz = 0.5f;
    rtrt_volume_desc d = {{NX, NY, NZ}, RTRT_VOXEL_F32, {1, 1, sz}, 0, 0, 0};
    fixture f = make(2, &d, vox);
    float rgb[] = {0, 0, 0, 0, 10, 0, 0, 0}, op[] = {0, a, 10, a};
    rtrt_tf_desc td = {rgb, 2, op, 2, 1.0f};
    CHECK(rtrt_transfer_function_create(f.ctx, &td, &f.tf) == RTRT_OK, "tf");
    rtrt_volume_style st = dvr_style(f.tf);
    st.dvr_flat = 1;
    st.no_early_termination = 1;
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit");
    const volume_instance *vi = &f.scene->volumes[0];
    double L = (NZ - 1) * sz, T = pow(1.0 - a, L);
    /* steps that divide L and steps that do not: the same transmittance */
    const float steps[] = {0.25f, 0.37f, 1.3f, 7.0f, 0.0f};
    double worst = 0;
    for (int k = 0; k < 5; k++) {
        st.step = steps[k];
        ray r = ray_make(v3(2.3f, 3.1f, -5.0f), v3(0, 0, 1), 0.0f, INFINITY);
        dvr_result m;
        volume_dvr_march(vi, &st, &r, 5.0f, INFINITY, &m);
        double err = fabs((1.0 - m.a) - T);
        worst = err > worst ? err : worst;
        CHECK(err < 2e-5, "step %g: transmittance %.7f, Beer-Lambert %.7f", steps[k], 1.0 - m.a, T);
        CHECK(m.c.x == 0.0f && !m.terminated, "a black medium adds no colour, and the march ran to the end");
    }
    printf("  constant slab, L = %g, T = %.6f: worst |T - exp(-mu L)| over 5 steps %.2e\n", L, T, worst);
    /* an oblique ray: L is the chord */
    vec3 dir = v3_norm(v3(0.05f, 0.03f, 1.0f));
    ray r = ray_make(v3_madd(v3(2.5f, 2.5f, 10.0f), dir, -20.0f), dir, 0.0f, INFINITY);
    float o[3], dv[3], t0, t1;
    CHECK(volume_ray_voxel_span(vi, &st, &r, o, dv, &t0, &t1), "the oblique ray meets the volume");
    dvr_result m;
    st.step = 0.3f;
    volume_dvr_march(vi, &st, &r, t0, INFINITY, &m);
    CHECK(fabs((1.0 - m.a) - pow(1.0 - a, t1 - t0)) < 2e-5, "oblique: %.7f against %.7f", 1.0 - m.a,
          pow(1.0 - a, t1 - t0));

    /* through the renderer: a white background behind (an orthographic view
     * along -z), and an emissive wall inside the volume at z = 12 in front
     * of the right half, where the march must stop */
    rtrt_scene_destroy(f.scene);
    rtrt_scene_create(f.ctx, &f.scene);
    uint32_t white;
    rtrt_material em = {RTRT_MATERIAL_EMISSIVE, {1, 1, 1}, {0, 0, 0}, 0};
    rtrt_scene_add_material(f.scene, &em, &white);
    rtrt_scene_add_quad(f.scene, (rtrt_vec3){2.5f, -1, 12}, (rtrt_vec3){10, 0, 0}, (rtrt_vec3){0, 10, 0}, white);
    st.step = 0.0f;
    place(&f, &st);
    rtrt_scene_set_background(f.scene, (rtrt_vec3){1, 1, 1});
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit");
    srgb_init();
    rtrt_camera cam = {{2.5f, 2.5f, 40}, {2.5f, 2.5f, 0}, {0, 1, 0}, 40, 1, 5.0f};
    uint8_t *px = render(&f, &cam, 20, 20, (rtrt_schedule){0});
    /* pixel (4, 10) sees the whole slab, (15, 10) the wall at z = 12 */
    int whole = to_srgb((float)T), part = to_srgb((float)pow(1.0 - a, L - 12.0));
    CHECK(abs(px[4 * (10 * 20 + 4)] - whole) <= 1, "whole slab: pixel %d, expected %d", px[4 * (10 * 20 + 4)], whole);
    CHECK(abs(px[4 * (10 * 20 + 15)] - part) <= 1, "up to the wall: pixel %d, expected %d", px[4 * (10 * 20 + 15)], part);
    CHECK(part < whole - 20 || part > whole + 20, "the two cases differ (%d, %d)", part, whole);
    free(px);
    release(&f);
}

/* ---- the MRI: termination, skipping, threads ---- */

static fixture mri_fixture(int threads)
{
    enum { N = 256 * 256 * 109 };
    uint8_t *vox = malloc(N);
    FILE *fp = fopen(RTRT_MRI_FILE, "rb");
    CHECK(fp && fread(vox, 1, N, fp) == N, "cannot read %s", RTRT_MRI_FILE);
    if (fp) fclose(fp);
    rtrt_volume_desc d = {{256, 256, 109}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    fixture f = make(threads, &d, vox);
    free(vox);
    CHECK(rtrt_transfer_function_preset(f.ctx, "mr-default", 0, 0, &f.tf) == RTRT_OK, "preset");
    return f;
}

static rtrt_camera mri_camera(void)
{
    return rtrt_camera_frame_bounds_from((rtrt_vec3){0, 0, 0}, (rtrt_vec3){255, 255, 108}, 40,
                                         (rtrt_vec3){-0.55f, -0.25f, 0.8f}, (rtrt_vec3){0, -1, 0});
}

static uint8_t *mri_frame(fixture *f, const rtrt_volume_style *st, int side, rtrt_schedule sched)
{
    CHECK(rtrt_scene_set_volume_style(f->scene, f->id, st) == RTRT_OK, "style");
    rtrt_camera cam = mri_camera();
    return render(f, &cam, side, side, sched);
}

static int lit_pixels(const uint8_t *px, int n)
{
    int lit = 0;
    for (int i = 0; i < n; i++) lit += px[4 * i] + px[4 * i + 1] + px[4 * i + 2] > 60;
    return lit;
}

static void test_early_termination(void)
{
    enum { S = 128 };
    fixture f = mri_fixture(2);
    rtrt_volume_style st = dvr_style(f.tf);
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    uint8_t *fast = mri_frame(&f, &st, S, (rtrt_schedule){0});
    st.no_early_termination = 1;
    uint8_t *full = mri_frame(&f, &st, S, (rtrt_schedule){0});
    int worst = 0, differ = 0;
    for (int i = 0; i < 4 * S * S; i++) {
        int dd = abs(fast[i] - full[i]);
        worst = dd > worst ? dd : worst;
        differ += dd != 0;
    }
    int lit = lit_pixels(full, S * S);
    CHECK(lit > S * S / 12, "the head covers a good part of the image (%d of %d pixels lit)", lit, S * S);
    CHECK(worst <= 1, "early termination changed a channel by %d levels (at most 1 allowed)", worst);
    printf("  %d lit pixels; early termination: worst %d level, %d channels differ by one\n", lit, worst, differ);
    free(fast);
    free(full);
    release(&f);
}

static void test_skipping(void)
{
    enum { S = 128 };
    fixture f = mri_fixture(2);
    rtrt_volume_style st = dvr_style(f.tf);
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    const float shifts[] = {0.0f, 35.0f};
    for (int k = 0; k < 2; k++) {
        st.tf_shift = shifts[k];
        st.no_macrocells = 0;
        uint8_t *skip = mri_frame(&f, &st, S, (rtrt_schedule){0});
        st.no_macrocells = 1;
        uint8_t *all = mri_frame(&f, &st, S, (rtrt_schedule){0});
        int differ = 0;
        for (int i = 0; i < 4 * S * S; i++) differ += skip[i] != all[i];
        CHECK(differ == 0, "tf shift %g: skipping changed %d channels", shifts[k], differ);
        CHECK(lit_pixels(all, S * S) > S * S / 10, "tf shift %g: an image (%d lit)", shifts[k], lit_pixels(all, S * S));
        free(skip);
        free(all);
    }
    /* the transfer function's range maxima, against a scan of its table */
    unsigned seed = 7;
    for (int i = 0; i < 2000; i++) {
        float a = (float)test_rand(&seed) * 300.0f - 20.0f, b = a + (float)test_rand(&seed) * 80.0f;
        float m = 0.0f;
        for (int j = 0; j < TF_BINS; j++) {
            float x = f.tf->lo + (f.tf->hi - f.tf->lo) * (float)j / (TF_BINS - 1);
            if (x >= a && x <= b && f.tf->mrgb[j][0] > m) m = f.tf->mrgb[j][0];
        }
        CHECK(tf_max_mu(f.tf, a, b) >= m, "range max over [%g, %g] is %g, a bin there holds %g", a, b,
              tf_max_mu(f.tf, a, b), m);
    }
    CHECK(tf_max_mu(f.tf, 0.0f, 18.0f) == 0.0f, "mr-default is transparent below 20");
    release(&f);
}

static void test_threads(void)
{
    enum { S = 96 };
    uint8_t *ref = NULL;
    const int threads[] = {1, 2, 2, 2};
    const rtrt_schedule sched[] = {{RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_STATIC, 0},
                                   {RTRT_SCHEDULE_FIXED, 3}};
    for (int k = 0; k < 4; k++) {
        fixture f = mri_fixture(threads[k]);
        rtrt_volume_style st = dvr_style(f.tf);
        st.tf_shift = 10.0f;
        place(&f, &st);
        rtrt_scene_commit(f.scene);
        uint8_t *px = mri_frame(&f, &st, S, sched[k]);
        if (!ref) {
            ref = px;
            CHECK(lit_pixels(ref, S * S) > S * S / 10, "an image");
        } else {
            CHECK(memcmp(ref, px, 4 * S * S) == 0, "case %d (%d threads, schedule %d) differs from 1 thread", k,
                  threads[k], (int)sched[k].kind);
            free(px);
        }
        release(&f);
    }
    free(ref);
}

/* ---- the gradient volume ----
 * 8-bit volumes are shaded from DVR's gradient volume (int16 differences
 * kept per voxel), wider types from the 32 voxels around each cell: the same
 * values stored as u8 and u16 (and i8 and i16) must give the same image bit
 * for bit, on 2 threads (which build the gradient volume together), with
 * the faces' one-sided differences in view. */
static uint8_t *gradient_frame(rtrt_voxel_type type, const void *vox, int lo, int hi)
{
    enum { NX = 23, NY = 19, NZ = 17, S = 80 };
    rtrt_volume_desc d = {{NX, NY, NZ}, type, {1, 1.5f, 0.75f}, 0, 0, 0};
    fixture f = make(2, &d, vox);
    CHECK(rtrt_transfer_function_preset(f.ctx, "ramp", (float)lo, (float)hi, &f.tf) == RTRT_OK, "ramp");
    rtrt_volume_style st = dvr_style(f.tf);
    st.step = 0.3f;
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    rtrt_vec3 blo, bhi;
    rtrt_scene_volume_bounds(f.scene, f.id, &blo, &bhi);
    rtrt_camera cam = rtrt_camera_frame_bounds_from(blo, bhi, 40, (rtrt_vec3){-0.5f, -0.3f, 0.8f}, (rtrt_vec3){0, 1, 0});
    uint8_t *px = render(&f, &cam, S, S, (rtrt_schedule){0});
    release(&f);
    return px;
}

static void test_gradients(void)
{
    enum { NX = 23, NY = 19, NZ = 17, N = NX * NY * NZ, S = 80 };
    uint8_t *u8 = malloc(N);
    uint16_t *u16 = malloc(2 * N);
    int8_t *i8 = malloc(N);
    int16_t *i16 = malloc(2 * N);
    for (int z = 0, i = 0; z < NZ; z++)
        for (int y = 0; y < NY; y++)
            for (int x = 0; x < NX; x++, i++) {
                /* a smooth blob with ripples: every gradient direction, full range */
                double r = sqrt((x - 11.0) * (x - 11.0) + (y - 8.0) * (y - 8.0) + (z - 9.0) * (z - 9.0));
                double val = 255.0 * exp(-r * r / 60.0) * (0.75 + 0.25 * sin(0.9 * x + 0.5 * y * z));
                int q = (int)val;
                q = q < 0 ? 0 : q > 255 ? 255 : q;
                u8[i] = (uint8_t)q, u16[i] = (uint16_t)q;
                i8[i] = (int8_t)(q - 128), i16[i] = (int16_t)(q - 128);
            }
    const struct {
        rtrt_voxel_type kept, wide;
        const void *a, *b;
        int lo, hi;
    } pairs[] = {{RTRT_VOXEL_U8, RTRT_VOXEL_U16, u8, u16, 0, 255}, {RTRT_VOXEL_I8, RTRT_VOXEL_I16, i8, i16, -128, 127}};
    for (int k = 0; k < 2; k++) {
        uint8_t *a = gradient_frame(pairs[k].kept, pairs[k].a, pairs[k].lo, pairs[k].hi);
        uint8_t *b = gradient_frame(pairs[k].wide, pairs[k].b, pairs[k].lo, pairs[k].hi);
        int differ = 0;
        for (int i = 0; i < 4 * S * S; i++) differ += a[i] != b[i];
        int lit = lit_pixels(a, S * S);
        CHECK(lit > S * S / 8, "pair %d: an image (%d lit pixels)", k, lit);
        CHECK(differ == 0, "pair %d: the gradient volume changed %d channels against the 32-voxel gradients", k, differ);
        printf("  %s against %s: %d lit pixels, identical\n", k ? "i8" : "u8", k ? "i16" : "u16", lit);
        free(a);
        free(b);
    }
    free(u8), free(u16), free(i8), free(i16);
}

/* ---- the 8-wide march ----
 * volume_dvr8.c marches 8 samples at a time with AVX2 where the CPU has it
 * (8-bit volumes); it must give the scalar march's image bit for bit:
 * shaded and flat, shifted transfer function, VTK's early stop, no
 * skipping, an odd step. Where the CPU has no AVX2 both sides are scalar. */
static void test_simd(void)
{
    enum { S = 96 };
    fixture f = mri_fixture(2);
    rtrt_volume_style st = dvr_style(f.tf);
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    int wide = volume_dvr_set_simd(1);
    for (int k = 0; k < 6; k++) {
        st = dvr_style(f.tf);
        if (k == 1) st.tf_shift = 35.0f;
        if (k == 2) st.dvr_flat = 1;
        if (k == 3) st.early_stop = 0.99222f;
        if (k == 4) st.no_macrocells = 1, st.tf_shift = -12.0f;
        if (k == 5) st.step = 0.37f;
        volume_dvr_set_simd(1);
        uint8_t *a = mri_frame(&f, &st, S, (rtrt_schedule){0});
        volume_dvr_set_simd(0);
        uint8_t *b = mri_frame(&f, &st, S, (rtrt_schedule){0});
        int differ = 0;
        for (int i = 0; i < 4 * S * S; i++) differ += a[i] != b[i];
        CHECK(lit_pixels(b, S * S) > S * S / 12, "case %d: an image (%d lit)", k, lit_pixels(b, S * S));
        CHECK(differ == 0, "case %d: the 8-wide march changed %d channels against the scalar one", k, differ);
        free(a);
        free(b);
    }
    volume_dvr_set_simd(1);
    release(&f);
    /* an oblique, anisotropic placement (the gradient's full chain rule) and
     * scaled values (true = 2 stored - 10) */
    f = mri_fixture(2);
    const double c = cos(0.5), sn = sin(0.5);
    const double xf[16] = {c, -sn * 1.5, 0, 0, sn, c * 1.5, 0, 0, 0, 0, 0.8, 0, 0, 0, 0, 1};
    CHECK(rtrt_volume_set_transform(f.ctx, f.vol, xf, RTRT_WORLD_UNKNOWN) == RTRT_OK, "transform: %s",
          rtrt_context_last_error(f.ctx));
    CHECK(rtrt_volume_set_value_scale(f.ctx, f.vol, 2.0f, -10.0f) == RTRT_OK, "value scale");
    st = dvr_style(f.tf);
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    rtrt_vec3 blo, bhi;
    rtrt_scene_volume_bounds(f.scene, f.id, &blo, &bhi);
    rtrt_camera cam = rtrt_camera_frame_bounds_from(blo, bhi, 40, (rtrt_vec3){-0.55f, -0.25f, 0.8f}, (rtrt_vec3){0, -1, 0});
    volume_dvr_set_simd(1);
    uint8_t *a = render(&f, &cam, S, S, (rtrt_schedule){0});
    volume_dvr_set_simd(0);
    uint8_t *b = render(&f, &cam, S, S, (rtrt_schedule){0});
    volume_dvr_set_simd(1);
    int differ = 0;
    for (int i = 0; i < 4 * S * S; i++) differ += a[i] != b[i];
    CHECK(lit_pixels(b, S * S) > S * S / 20, "oblique: an image (%d lit)", lit_pixels(b, S * S));
    CHECK(differ == 0, "oblique: the 8-wide march changed %d channels against the scalar one", differ);
    free(a);
    free(b);
    release(&f);
    printf("  8-wide march %s: 7 cases identical to the scalar march\n", wide ? "(AVX2)" : "not on this CPU");
}

/* ---- a packet's march from the entry it was found at ----
 * volume_dvr_march_packet takes each ray's entry and end from the hit
 * (volume_dvr_intersect's h.t, and at most its h.u) and so does not test
 * the volume's box again; volume_dvr_march does. Both must give the same
 * bits: random rays from all sides, ends at the exit and short of it, for
 * an axis-aligned volume with a clip box, a non-unit spacing, and an
 * oblique, anisotropic placement with a clip box. */
static void test_entry(void)
{
    enum { N = 256 * 256 * 109, PLACES = 3, PACKETS = 40 };
    uint8_t *vox = malloc(N);
    FILE *fp = fopen(RTRT_MRI_FILE, "rb");
    CHECK(fp && fread(vox, 1, N, fp) == N, "cannot read %s", RTRT_MRI_FILE);
    if (fp) fclose(fp);
    unsigned seed = 5;
    int rays = 0, marched = 0;
    for (int p = 0; p < PLACES; p++) {
        rtrt_volume_desc d = {{256, 256, 109}, RTRT_VOXEL_U8, {1, p == 1 ? 1.3f : 1.0f, p == 1 ? 0.7f : 1.0f}, 0, 0, 0};
        fixture f = make(1, &d, vox);
        CHECK(rtrt_transfer_function_preset(f.ctx, "mr-default", 0, 0, &f.tf) == RTRT_OK, "preset");
        if (p == 2) {
            const double c = cos(0.5), sn = sin(0.5);
            const double xf[16] = {c, -sn * 1.5, 0, 0, sn, c * 1.5, 0, 0, 0, 0, 0.8, 0, 0, 0, 0, 1};
            CHECK(rtrt_volume_set_transform(f.ctx, f.vol, xf, RTRT_WORLD_UNKNOWN) == RTRT_OK, "transform");
        }
        rtrt_volume_style st = dvr_style(f.tf);
        place(&f, &st);
        CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
        rtrt_vec3 lo, hi;
        rtrt_scene_volume_bounds(f.scene, f.id, &lo, &hi);
        if (p != 1) { /* a clip box inside the bounds */
            st.clip_enabled = 1;
            st.clip_lo = (rtrt_vec3){lo.x + 0.2f * (hi.x - lo.x), lo.y + 0.1f * (hi.y - lo.y), lo.z};
            st.clip_hi = (rtrt_vec3){hi.x, hi.y - 0.15f * (hi.y - lo.y), lo.z + 0.7f * (hi.z - lo.z)};
        }
        const volume_instance *vi = &f.scene->volumes[0];
        vec3 mid = v3((lo.x + hi.x) / 2, (lo.y + hi.y) / 2, (lo.z + hi.z) / 2);
        float span = fmaxf(hi.x - lo.x, fmaxf(hi.y - lo.y, hi.z - lo.z));
        for (int k = 0; k < PACKETS; k++) {
            /* 16 neighbouring rays from a random eye towards the middle */
            vec3 dir0 = v3_norm(v3((float)test_rand(&seed) - 0.5f, (float)test_rand(&seed) - 0.5f, (float)test_rand(&seed) - 0.5f));
            vec3 eye = v3_madd(mid, dir0, 1.5f * span);
            ray r[DVR_PACKET];
            float t_in[DVR_PACKET], t_end[DVR_PACKET];
            unsigned lanes = 0;
            for (int l = 0; l < DVR_PACKET; l++) {
                vec3 aim = v3_add(mid, v3(span * 0.4f * ((float)test_rand(&seed) - 0.5f), span * 0.4f * ((float)test_rand(&seed) - 0.5f),
                                          span * 0.4f * ((float)test_rand(&seed) - 0.5f)));
                r[l] = ray_make(eye, v3_norm(v3_sub(aim, eye)), 0.0f, INFINITY);
                hit h;
                ray q = r[l];
                rays++;
                if (!volume_dvr_intersect(vi, &st, &q, &h, 0)) continue;
                t_in[l] = h.t;
                t_end[l] = l & 1 ? h.t + 0.4f * (h.u - h.t) : h.u; /* geometry inside the volume stops odd lanes */
                lanes |= 1u << l;
            }
            if (!lanes) continue;
            dvr_result pk[DVR_PACKET];
            volume_dvr_march_packet(vi, &st, r, t_in, t_end, lanes, pk);
            for (unsigned todo = lanes; todo; todo &= todo - 1) {
                int l = __builtin_ctz(todo);
                dvr_result one;
                volume_dvr_march(vi, &st, &r[l], t_in[l], t_end[l], &one);
                marched += one.a > 0.0f;
                CHECK(memcmp(&one.c, &pk[l].c, sizeof one.c) == 0 && memcmp(&one.a, &pk[l].a, sizeof one.a) == 0 &&
                          memcmp(&one.t_half, &pk[l].t_half, sizeof one.t_half) == 0 && one.terminated == pk[l].terminated,
                      "placement %d, packet %d, lane %d: packet (%.9g %.9g %.9g a %.9g) against one ray (%.9g %.9g %.9g a %.9g)",
                      p, k, l, pk[l].c.x, pk[l].c.y, pk[l].c.z, pk[l].a, one.c.x, one.c.y, one.c.z, one.a);
            }
        }
        release(&f);
    }
    free(vox);
    CHECK(marched > rays / 8, "the rays reached something (%d of %d)", marched, rays);
    printf("  %d rays in 3 placements, %d composited something: packets from the entry equal single marches\n", rays, marched);
}

/* ---- rays side by side, and the distance map ----
 * Tiles with a DVR volume march 4x4 pixel blocks together, a lane a ray
 * (volume_dvr_march_rays16 on AVX-512, else each 4x2 half through
 * volume_dvr_march_rays8), and jump over empty space by the distance map
 * (cubes of empty level-0 blocks). A sparse volume (a thin shell and a few
 * isolated bright voxels in a large empty box: long jumps, rays whose
 * neighbours stop much earlier or never start) twice in one scene, the
 * second one shifted so that a block's rays enter different volumes, at
 * an image size with partial blocks on two edges: the image must be the
 * same bits with skipping and without, and through the scalar march. */
/* The sparse scene of test_packets: a thin shell and a few isolated bright
 * voxels in a 72^3 box, placed twice (*id2: the second, shifted). */
static fixture sparse_fixture(rtrt_volume_style *st, uint32_t *id2)
{
    enum { N = 72 };
    uint8_t *vox = calloc(N * N * N, 1);
    unsigned seed = 11;
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                double r = sqrt((x - 30.0) * (x - 30.0) + (y - 36.0) * (y - 36.0) + (z - 40.0) * (z - 40.0));
                if (fabs(r - 18.0) < 1.5) vox[x + N * (y + N * z)] = (uint8_t)(120 + 100 * sin(0.3 * x + 0.2 * z));
            }
    for (int i = 0; i < 40; i++) { /* specks far from the shell */
        int x = (int)(test_rand(&seed) * N), y = (int)(test_rand(&seed) * N), z = (int)(test_rand(&seed) * N);
        vox[x + N * (y + N * z)] = 255;
    }
    rtrt_volume_desc d = {{N, N, N}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    fixture f = make(2, &d, vox);
    free(vox);
    CHECK(rtrt_transfer_function_preset(f.ctx, "ramp", 0, 255, &f.tf) == RTRT_OK, "ramp");
    *st = dvr_style(f.tf);
    place(&f, st);
    CHECK(rtrt_scene_add_volume(f.scene, f.vol, (rtrt_vec3){50, 8, -30}, st, id2) == RTRT_OK, "second volume");
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    return f;
}

/* test_packets' two views of the sparse scene: perspective, and
 * orthographic along z (rays parallel to two of the axes: 1 / d infinite there). */
static void sparse_cameras(rtrt_camera cams[2])
{
    cams[0] = rtrt_camera_frame_bounds_from((rtrt_vec3){0, 0, -30}, (rtrt_vec3){121, 79, 71}, 40,
                                            (rtrt_vec3){-0.4f, -0.3f, 0.85f}, (rtrt_vec3){0, 1, 0});
    cams[1] = rtrt_camera_view((rtrt_vec3){0, 0, -30}, (rtrt_vec3){121, 79, 71}, 40, RTRT_VIEW_AXIAL, 0, 1);
}

static void test_packets(void)
{
    enum { W = 75, H = 53 };
    rtrt_volume_style st;
    uint32_t id2;
    fixture f = sparse_fixture(&st, &id2);
    rtrt_camera cams[2];
    sparse_cameras(cams);
    for (int v = 0; v < 2; v++) {
        uint8_t *img[3];
        for (int k = 0; k < 3; k++) {
            st.no_macrocells = k == 1;
            CHECK(rtrt_scene_set_volume_style(f.scene, f.id, &st) == RTRT_OK, "style");
            CHECK(rtrt_scene_set_volume_style(f.scene, id2, &st) == RTRT_OK, "style");
            volume_dvr_set_simd(k != 2);
            img[k] = render(&f, &cams[v], W, H, (rtrt_schedule){0});
        }
        volume_dvr_set_simd(1);
        int lit = lit_pixels(img[0], W * H);
        CHECK(lit > W * H / 25, "view %d: an image (%d lit pixels)", v, lit);
        for (int k = 1; k < 3; k++) {
            int differ = 0;
            for (int i = 0; i < 4 * W * H; i++) differ += img[0][i] != img[k][i];
            CHECK(differ == 0, "view %d: %s changed %d channels", v, k == 1 ? "no skipping" : "the scalar march", differ);
        }
        printf("  two sparse volumes at %dx%d, %s: %d lit pixels, identical without skipping and through the scalar march\n",
               W, H, v ? "orthographic along z" : "perspective", lit);
        for (int k = 0; k < 3; k++) free(img[k]);
    }
    release(&f);
}

/* ---- 16 rays side by side (AVX-512) ----
 * Where the CPU has AVX-512 F and DQ, 4x4 pixel blocks march in one
 * 16-lane march (volume_dvr16.c); it must give the bits of the two 8-wide
 * halves and of the scalar march: the MRI shaded and flat, shifted, with
 * VTK's stop, without skipping (the per-lane skip rule), an odd step, at an
 * image size with partial blocks on two edges; then the sparse scene of
 * test_packets in both views. Without AVX-512 the case is skipped (77),
 * saying so: there is nothing to compare. */
static void test_wide16(void)
{
    if (!volume_dvr_set_wide16(1)) {
        printf("skipped: no 16-wide DVR march on this CPU or build (AVX-512 F and DQ)\n");
        exit(77);
    }
    enum { W = 98, H = 83 };
    int cases = 0;
    fixture f = mri_fixture(2);
    rtrt_volume_style st = dvr_style(f.tf);
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    rtrt_camera cam = mri_camera();
    for (int k = 0; k < 6; k++, cases++) {
        st = dvr_style(f.tf);
        if (k == 1) st.tf_shift = 35.0f;
        if (k == 2) st.dvr_flat = 1;
        if (k == 3) st.early_stop = 0.99222f;
        if (k == 4) st.no_macrocells = 1, st.tf_shift = -12.0f;
        if (k == 5) st.step = 0.37f;
        CHECK(rtrt_scene_set_volume_style(f.scene, f.id, &st) == RTRT_OK, "style");
        uint8_t *img[3];
        for (int w = 0; w < 3; w++) { /* 16-wide, two 8-wide halves, scalar */
            volume_dvr_set_wide16(w == 0);
            volume_dvr_set_simd(w < 2);
            img[w] = render(&f, &cam, W, H, (rtrt_schedule){0});
        }
        volume_dvr_set_wide16(1), volume_dvr_set_simd(1);
        CHECK(lit_pixels(img[0], W * H) > W * H / 12, "case %d: an image (%d lit)", k, lit_pixels(img[0], W * H));
        for (int w = 1; w < 3; w++) {
            int differ = 0;
            for (int i = 0; i < 4 * W * H; i++) differ += img[0][i] != img[w][i];
            CHECK(differ == 0, "case %d: the 16-wide march changed %d channels against %s", k, differ,
                  w == 1 ? "the 8-wide one" : "the scalar one");
        }
        for (int w = 0; w < 3; w++) free(img[w]);
    }
    release(&f);
    uint32_t id2;
    f = sparse_fixture(&st, &id2);
    rtrt_camera cams[2];
    sparse_cameras(cams);
    for (int v = 0; v < 2; v++, cases++) {
        uint8_t *img[2];
        for (int w = 0; w < 2; w++) {
            volume_dvr_set_wide16(w == 0);
            img[w] = render(&f, &cams[v], 75, 53, (rtrt_schedule){0});
        }
        volume_dvr_set_wide16(1);
        int differ = 0;
        for (int i = 0; i < 4 * 75 * 53; i++) differ += img[0][i] != img[1][i];
        CHECK(lit_pixels(img[0], 75 * 53) > 75 * 53 / 25, "sparse view %d: an image", v);
        CHECK(differ == 0, "sparse view %d: the 16-wide march changed %d channels against the 8-wide one", v, differ);
        for (int w = 0; w < 2; w++) free(img[w]);
    }
    release(&f);
    printf("  16-wide march (AVX-512): %d cases identical to the 8-wide and scalar marches\n", cases);
}

/* ---- slices ---- */

static void test_slice(void)
{
    enum { NX = 20, NY = 17, NZ = 15, S = 48 };
    static float vox[NX * NY * NZ];
    unsigned seed = 3;
    for (int i = 0; i < NX * NY * NZ; i++) vox[i] = (float)test_rand(&seed) * 100.0f;
    rtrt_volume_desc d = {{NX, NY, NZ}, RTRT_VOXEL_F32, {1, 1.5f, 0.75f}, 0, 0, 0};
    fixture f = make(2, &d, vox);
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_SLICE;
    vec3 n = v3_norm(v3(0.3f, 0.5f, 0.8f));
    st.slice_normal = (rtrt_vec3){n.x, n.y, n.z};
    st.slice_offset = v3_dot(n, v3(9.5f, 12.0f, 5.0f));
    st.window_lo = 0.0f;
    st.window_hi = 100.0f;
    place(&f, &st);
    CHECK(rtrt_scene_commit(f.scene) == RTRT_OK, "commit: %s", rtrt_context_last_error(f.ctx));
    srgb_init();
    rtrt_camera cam = {{9.5f, 12.0f, 40.0f}, {9.5f, 12.0f, 5.0f}, {0, 1, 0}, 40, 1, 30.0f};
    uint8_t *px = render(&f, &cam, S, S, (rtrt_schedule){0});
    camera_basis cb;
    CHECK(camera_setup(&cam, S, S, &cb) == 0, "camera");
    trace_ctx tc = {f.scene, &f.scene->volumes[0].style, 0};
    int checked = 0, worst = 0;
    double worst_v = 0;
    for (int y = 0; y < S; y += 3)
        for (int x = 0; x < S; x += 3) {
            vec3 o = camera_origin(&cb, x + 0.5f, y + 0.5f), dir = camera_dir(&cb, x + 0.5f, y + 0.5f);
            /* the pixel's point on the plane, computed here */
            float t = (st.slice_offset - v3_dot(n, o)) / v3_dot(n, dir);
            vec3 p = v3_madd(o, dir, t);
            rtrt_vec3 q = {p.x / 1.0f, p.y / 1.5f, p.z / 0.75f};
            if (!(q.x >= 0 && q.x <= NX - 1 && q.y >= 0 && q.y <= NY - 1 && q.z >= 0 && q.z <= NZ - 1)) {
                CHECK(px[4 * (y * S + x)] == 0, "pixel %d,%d outside the volume shows the black background", x, y);
                continue;
            }
            float expect = rtrt_volume_sample(f.vol, q);
            ray r = ray_make(o, dir, 0.0f, INFINITY);
            hit h;
            CHECK(scene_intersect(&tc, &r, &h) && h.sub == VOLUME_HIT_SLICE, "pixel %d,%d: the slice is hit", x, y);
            double dv = fabs(h.u - expect);
            worst_v = dv > worst_v ? dv : worst_v;
            CHECK(dv < 1e-3, "pixel %d,%d: slice value %g, trilinear there %g", x, y, h.u, expect);
            int want = to_srgb(expect / 100.0f), got = px[4 * (y * S + x)];
            worst = abs(got - want) > worst ? abs(got - want) : worst;
            CHECK(abs(got - want) <= 1, "pixel %d,%d shows %d, the value %g gives %d", x, y, got, expect, want);
            checked++;
        }
    CHECK(checked > 50, "enough pixels on the slice (%d)", checked);
    printf("  oblique slice: %d pixels, value within %.2e of the trilinear evaluation, colour within %d level\n",
           checked, worst_v, worst);
    free(px);
    /* a colour map: the largest value of a MIP shows viridis' top colour */
    st.mode = RTRT_VOLUME_MIP;
    st.colormap = RTRT_COLORMAP_VIRIDIS;
    st.window_hi = 50.0f; /* everything above is the top of the map */
    CHECK(rtrt_scene_set_volume_style(f.scene, 0, &st) == RTRT_OK, "mip style");
    px = render(&f, &cam, S, S, (rtrt_schedule){0});
    float top[3];
    rtrt_colormap_eval(RTRT_COLORMAP_VIRIDIS, 1.0f, top);
    int c = 4 * (S / 2 * S + S / 2);
    for (int k = 0; k < 3; k++)
        CHECK(abs(px[c + k] - (int)(top[k] * 255 + 0.5f)) <= 2, "MIP centre channel %d: %d, viridis top %d", k, px[c + k],
              (int)(top[k] * 255 + 0.5f));
    free(px);
    release(&f);
}

static void test_colormaps(void)
{
    float c[3];
    rtrt_colormap_eval(RTRT_COLORMAP_VIRIDIS, 0.0f, c);
    CHECK(fabsf(c[0] - 0.267004f) < 1e-3f && fabsf(c[1] - 0.004874f) < 1e-3f && fabsf(c[2] - 0.329415f) < 1e-3f,
          "viridis(0) %g %g %g", c[0], c[1], c[2]);
    rtrt_colormap_eval(RTRT_COLORMAP_INFERNO, 1.0f, c);
    CHECK(fabsf(c[0] - 0.988362f) < 1e-3f && fabsf(c[1] - 0.998364f) < 1e-3f && fabsf(c[2] - 0.644924f) < 1e-3f,
          "inferno(1) %g %g %g", c[0], c[1], c[2]);
    /* Moreland's cool to warm: its end points and its grey middle, (221, 221, 221) */
    const float ends[3][4] = {{0, 59, 76, 192}, {1, 180, 4, 38}, {0.5f, 221, 221, 221}};
    for (int e = 0; e < 3; e++) {
        rtrt_colormap_eval(RTRT_COLORMAP_COOLWARM, ends[e][0], c);
        for (int k = 0; k < 3; k++)
            CHECK(fabsf(c[k] * 255 - ends[e][k + 1]) < 3.0f, "coolwarm(%g) channel %d: %g, expected %g", ends[e][0], k,
                  c[k] * 255, ends[e][k + 1]);
    }
    rtrt_colormap m;
    CHECK(rtrt_colormap_parse("inferno", &m) == RTRT_OK && m == RTRT_COLORMAP_INFERNO, "parse");
    CHECK(rtrt_colormap_parse("jet", &m) != RTRT_OK, "an unknown map is refused");
    CHECK(strcmp(rtrt_colormap_name(RTRT_COLORMAP_COOLWARM), "coolwarm") == 0, "name");
}

/* ---- the orthographic camera ---- */

static void test_ortho(void)
{
    enum { W = 40, H = 30 };
    rtrt_camera cam = {{1, 2, 10}, {1, 2, 0}, {0, 1, 0}, 40, 1, 6.0f};
    camera_basis cb;
    CHECK(camera_setup(&cam, W, H, &cb) == 0, "ortho camera");
    vec3 d0 = camera_dir(&cb, 0.5f, 0.5f);
    for (int y = 0; y < H; y += 7)
        for (int x = 0; x < W; x += 5) {
            vec3 d = camera_dir(&cb, x + 0.5f, y + 0.5f);
            CHECK(d.x == d0.x && d.y == d0.y && d.z == d0.z, "pixel %d,%d: not parallel", x, y);
            vec3 o = camera_origin(&cb, x + 0.5f, y + 0.5f);
            /* on the plane through the eye, 6 / 30 world units a pixel */
            CHECK(fabsf(o.z - 10.0f) < 1e-5f, "origin off the eye's plane");
            CHECK(fabsf(o.y - (2.0f + 3.0f - (y + 0.5f) * 0.2f)) < 1e-4f, "pixel %d,%d: origin y %g", x, y, o.y);
            CHECK(fabsf(o.x - (1.0f - 4.0f + (x + 0.5f) * 0.2f)) < 1e-4f, "pixel %d,%d: origin x %g", x, y, o.x);
        }
    CHECK(d0.x == 0 && d0.y == 0 && d0.z == -1, "along the view");
    /* height 0: the perspective view's height at the look point */
    cam.ortho_height = 0;
    CHECK(camera_setup(&cam, W, H, &cb) == 0 && fabsf(v3_len(cb.up) - 10.0f * tanf(20 * 3.14159265f / 180)) < 1e-4f,
          "default height");
    /* a sphere looks as big from any distance */
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    int area[2][2];
    for (int pass = 0; pass < 2; pass++)
        for (int ortho = 0; ortho < 2; ortho++) {
            rtrt_scene *s;
            rtrt_scene_create(ctx, &s);
            uint32_t mat;
            rtrt_material em = {RTRT_MATERIAL_EMISSIVE, {1, 1, 1}, {0, 0, 0}, 0};
            rtrt_scene_add_material(s, &em, &mat);
            rtrt_scene_add_sphere(s, (rtrt_vec3){0, 0, 0}, 1.0f, mat);
            rtrt_scene_set_background(s, (rtrt_vec3){0, 0, 0});
            rtrt_scene_commit(s);
            rtrt_camera c = {{0, 0, pass ? 20.0f : 5.0f}, {0, 0, 0}, {0, 1, 0}, 40, ortho, 4.0f};
            rtrt_renderer *r;
            rtrt_renderer_create(ctx, s, 64, 64, &r);
            rtrt_frame_desc fd = {c};
            CHECK(rtrt_render_frame(r, &fd) == RTRT_OK, "render");
            uint8_t px[64 * 64 * 4];
            rtrt_renderer_read_rgba(r, px);
            area[ortho][pass] = lit_pixels(px, 64 * 64);
            rtrt_renderer_destroy(r);
            rtrt_scene_destroy(s);
        }
    rtrt_context_destroy(ctx);
    /* pi r^2 / (4 / 64)^2 pixels = 804 */
    CHECK(area[1][0] == area[1][1] && abs(area[1][0] - 804) < 40, "ortho: %d and %d pixels (expected 804 both)",
          area[1][0], area[1][1]);
    CHECK(area[0][0] > 2 * area[0][1], "perspective: nearer is larger (%d, %d)", area[0][0], area[0][1]);
}

/* ---- transfer functions from files and presets ---- */

static rtrt_status load_text(rtrt_context *ctx, const char *text, rtrt_transfer_function **tf)
{
    char path[] = "/tmp/rtrt-tf-XXXXXX.json";
    int fd = mkstemps(path, 5);
    CHECK(fd >= 0, "temporary file");
    CHECK(write(fd, text, strlen(text)) == (ssize_t)strlen(text), "write");
    close(fd);
    rtrt_status st = rtrt_transfer_function_load(ctx, path, tf);
    const char *msg = rtrt_context_last_error(ctx);
    if (st) CHECK(strstr(msg, path) != NULL, "the message names the file: %s", msg);
    unlink(path);
    return st;
}

static void test_tf_files(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    rtrt_transfer_function *tf = NULL;
    /* ParaView's format: an array of presets; RGBPoints x,r,g,b; Points x,o,mid,sharp */
    CHECK(load_text(ctx,
                    "[{\"ColorSpace\": \"Diverging\", \"Name\": \"test\", \"NanColor\": [1, 1, 0],\n"
                    "  \"RGBPoints\": [0, 0, 0, 0, 100, 1, 0.5, 0.25],\n"
                    "  \"Points\": [10, 0, 0.5, 0, 60, 0.8, 0.5, 0]}]",
                    &tf) == RTRT_OK,
          "a ParaView preset loads: %s", rtrt_context_last_error(ctx));
    if (tf) {
        float c[4];
        rtrt_transfer_function_eval(tf, 50.0f, c);
        CHECK(fabsf(c[0] - 0.5f) < 2e-3f && fabsf(c[1] - 0.25f) < 2e-3f && fabsf(c[3] - 0.64f) < 2e-3f,
              "value 50: %g %g %g, opacity %g (expected 0.5 0.25 0.125, 0.64)", c[0], c[1], c[2], c[3]);
        rtrt_transfer_function_eval(tf, 5.0f, c);
        CHECK(c[3] == 0.0f, "transparent below 10 (%g)", c[3]);
        rtrt_transfer_function_destroy(tf);
        tf = NULL;
    }
    /* one object, no Points: opacity ramps over the colours */
    CHECK(load_text(ctx, "{\"RGBPoints\": [-1000, 0, 0, 0, 1000, 1, 1, 1]}", &tf) == RTRT_OK, "one preset object");
    if (tf) {
        float c[4];
        rtrt_transfer_function_eval(tf, 0.0f, c);
        CHECK(fabsf(c[3] - 0.5f) < 2e-3f, "default opacity ramp: %g at the middle", c[3]);
        rtrt_transfer_function_destroy(tf);
        tf = NULL;
    }
    struct {
        const char *text, *want;
    } bad[] = {
        {"[{\"RGBPoints\": [0, 0, 0, 0,\n 1, 1, 1]", ":2:"},            /* not JSON, line 2 */
        {"{\"Name\": \"x\"}", "RGBPoints"},                             /* no colours */
        {"{\"RGBPoints\": [0, 0, 0, 0, 1, 1, 1]}", "RGBPoints"},        /* 7 numbers */
        {"{\"RGBPoints\": [0, 0, 0, \"a\"]}", "RGBPoints"},             /* a string */
        {"{\"RGBPoints\": [5, 0, 0, 0, 1, 1, 1, 1]}", "decrease"},      /* values going down */
        {"{\"RGBPoints\": [0, 0, 0, 0, 1, 2, 1, 1]}", "outside [0, 1]"}, /* colour 2 */
        {"{\"RGBPoints\": [0, 0, 0, 0], \"Points\": [0, 1.5, 0.5, 0]}", "Points"},
        {"[3]", "RGBPoints"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECK(load_text(ctx, bad[i].text, &tf) != RTRT_OK && !tf, "bad file %zu was accepted", i);
        CHECK(strstr(rtrt_context_last_error(ctx), bad[i].want) != NULL, "bad file %zu: '%s' does not say '%s'", i,
              rtrt_context_last_error(ctx), bad[i].want);
    }
    CHECK(rtrt_transfer_function_load(ctx, "/tmp", &tf) == RTRT_ERR_IO, "a directory is refused");
    CHECK(rtrt_transfer_function_load(ctx, "/nonexistent/tf.json", &tf) == RTRT_ERR_IO, "a missing file is refused");
    /* presets */
    CHECK(rtrt_transfer_function_preset(ctx, "ct-bone", 0, 0, &tf) == RTRT_OK, "ct-bone");
    if (tf) {
        float c[4];
        rtrt_transfer_function_eval(tf, -500.0f, c);
        CHECK(c[3] == 0.0f, "ct-bone: air and fat are transparent");
        rtrt_transfer_function_eval(tf, 641.385f, c);
        CHECK(fabsf(c[3] - 0.715686f) < 0.01f, "ct-bone at 641 HU: opacity %g", c[3]);
        rtrt_transfer_function_destroy(tf);
        tf = NULL;
    }
    CHECK(rtrt_transfer_function_preset(ctx, "bone", 0, 0, &tf) == RTRT_ERR_INVALID_ARGUMENT, "unknown preset");
    CHECK(strstr(rtrt_context_last_error(ctx), "ct-bone, ct-muscle, mr-default, ramp") != NULL,
          "the message lists the presets: %s", rtrt_context_last_error(ctx));
    CHECK(rtrt_transfer_function_preset(ctx, "ramp", 5, 5, &tf) == RTRT_ERR_INVALID_ARGUMENT, "ramp needs lo < hi");
    /* a style without a transfer function is refused */
    rtrt_volume *v;
    uint8_t vox[8] = {0};
    rtrt_volume_desc d = {{2, 2, 2}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    rtrt_volume_create(ctx, &d, vox, &v);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_DVR;
    uint32_t id;
    CHECK(rtrt_scene_add_volume(s, v, (rtrt_vec3){0, 0, 0}, &st, &id) == RTRT_ERR_INVALID_ARGUMENT &&
              strstr(rtrt_context_last_error(ctx), "transfer function"),
          "DVR without a transfer function: %s", rtrt_context_last_error(ctx));
    st.mode = RTRT_VOLUME_SLICE;
    st.window_hi = 1;
    CHECK(rtrt_scene_add_volume(s, v, (rtrt_vec3){0, 0, 0}, &st, &id) == RTRT_ERR_INVALID_ARGUMENT,
          "a slice needs a plane normal");
    rtrt_scene_destroy(s);
    rtrt_volume_destroy(v);
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"beer_lambert", test_beer_lambert}, {"early_termination", test_early_termination},
          {"skipping", test_skipping}, {"threads", test_threads}, {"gradients", test_gradients}, {"simd", test_simd}, {"packets", test_packets}, {"entry", test_entry}, {"wide16", test_wide16}, {"slice", test_slice}, {"colormaps", test_colormaps},
          {"ortho", test_ortho}, {"tf_files", test_tf_files})

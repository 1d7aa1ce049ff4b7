/* test_volume.c — isosurfaces and MIP against analytic answers and brute
 * force: a sampled sphere, a linear ramp, macrocells against every cell,
 * bricked against linear storage, clipping, the real MRI. */
#include "../src/render/camera.h"
#include "../src/render/framebuffer.h"
#include "../src/render/frame_state.h"
#include "../src/render/tile_cull.h"
#include "../src/volume/cell.h"
#include "../src/volume/volume.h"
#include "../src/volume/volume_cellmask.h"
#include "../src/volume/volume_trace.h"
#include "../src/scene/scene.h"
#include "check.h"

typedef struct vol_scene {
    rtrt_context *ctx;
    rtrt_volume *vol;
    rtrt_scene *scene;
} vol_scene;

static vol_scene make_scene(const rtrt_volume_desc *d, const void *voxels, const rtrt_volume_style *style)
{
    vol_scene vs = {0};
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &vs.ctx);
    CHECK(rtrt_volume_create(vs.ctx, d, voxels, &vs.vol) == RTRT_OK, "create: %s", rtrt_context_last_error(vs.ctx));
    rtrt_scene_create(vs.ctx, &vs.scene);
    uint32_t id;
    CHECK(rtrt_scene_add_volume(vs.scene, vs.vol, (rtrt_vec3){0, 0, 0}, style, &id) == RTRT_OK, "add volume");
    rtrt_scene_commit(vs.scene);
    return vs;
}

static void free_scene(vol_scene *vs)
{
    rtrt_scene_destroy(vs->scene);
    rtrt_volume_destroy(vs->vol);
    rtrt_context_destroy(vs->ctx);
}

/* The cell masks trace() and iso_rays_differ hand the walk while cm_use
 * (test_cellmask), else none. */
static volume_cellmask *cm_test;
static int cm_use;

static int trace(const vol_scene *vs, const rtrt_volume_style *st, vec3 o, vec3 d, hit *h)
{
    trace_ctx tc = {vs->scene, st, 0};
    if (cm_use) tc.cellmasks = &cm_test;
    ray r = ray_make(o, v3_norm(d), 0.0f, INFINITY);
    return scene_intersect(&tc, &r, h);
}

static rtrt_volume_style iso_style(int n, const float *iso)
{
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.iso_count = n;
    for (int i = 0; i < n; i++) {
        st.iso[i] = iso[i];
        st.iso_opacity[i] = 1.0f;
    }
    return st;
}

static vec3 rand_dir(unsigned *s)
{
    for (;;) {
        vec3 v = v3((float)test_rand(s) * 2 - 1, (float)test_rand(s) * 2 - 1, (float)test_rand(s) * 2 - 1);
        float l = v3_len(v);
        if (l > 0.1f && l <= 1.0f) return v3_scale(v, 1.0f / l);
    }
}

/* Signed distance to a sphere, sampled in world space with the given spacing. */
static void sphere_case(const float spacing[3], double pos_tol, double angle_tol_deg)
{
    enum { N = 48 };
    float *f = malloc(sizeof(float) * N * N * N);
    vec3 c = v3(23.3f * spacing[0], 24.1f * spacing[1], 22.7f * spacing[2]);
    float R = 15.5f * fminf(spacing[0], fminf(spacing[1], spacing[2]));
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++)
                f[(z * N + y) * N + x] = v3_len(v3_sub(v3(x * spacing[0], y * spacing[1], z * spacing[2]), c));
    rtrt_volume_desc d = {{N, N, N}, RTRT_VOXEL_F32, {spacing[0], spacing[1], spacing[2]}, 0, 0, 0};
    rtrt_volume_style st = iso_style(1, &R);
    vol_scene vs = make_scene(&d, f, &st);
    unsigned seed = 4;
    double worst_pos = 0, worst_angle = 0;
    int hits = 0, misses = 0;
    for (int i = 0; i < 4000; i++) {
        vec3 dir = rand_dir(&seed);
        vec3 target = v3_add(c, v3_scale(rand_dir(&seed), R * 0.8f * (float)test_rand(&seed)));
        vec3 o = v3_madd(target, dir, -3.0f * R);
        hit h;
        if (!trace(&vs, &st, o, v3_sub(target, o), &h)) {
            misses++;
            continue;
        }
        hits++;
        vec3 p = v3_madd(o, v3_norm(v3_sub(target, o)), h.t);
        double err = fabs(v3_len(v3_sub(p, c)) - R);
        /* in voxel units of the finest axis */
        err /= fminf(spacing[0], fminf(spacing[1], spacing[2]));
        worst_pos = err > worst_pos ? err : worst_pos;
        vec3 n = v3_norm(v3_sub(p, c));
        double ang = acos(fmin(1.0, fabs(v3_dot(n, h.n)))) * 180.0 / 3.14159265358979;
        worst_angle = ang > worst_angle ? ang : worst_angle;
    }
    CHECK(misses == 0, "%d rays aimed inside the sphere missed it", misses);
    CHECK(worst_pos < pos_tol, "hit off the analytic sphere by %.4f voxel (tolerance %.3f)", worst_pos, pos_tol);
    CHECK(worst_angle < angle_tol_deg, "normal off by %.2f degrees (tolerance %.1f)", worst_angle, angle_tol_deg);
    printf("  sphere, spacing %g,%g,%g: %d hits, worst %.4f voxel, %.2f deg\n", spacing[0], spacing[1], spacing[2],
           hits, worst_pos, worst_angle);
    free_scene(&vs);
    free(f);
}

static void test_sphere(void)
{
    /* trilinear interpolation of a distance field bulges by about h^2 / (8R) */
    sphere_case((float[]){1, 1, 1}, 0.02, 3.0);
    sphere_case((float[]){1, 1, 1.5f}, 0.03, 4.0);
}

static void test_ramp(void)
{
    enum { NX = 20, NY = 17, NZ = 15 };
    float *f = malloc(sizeof(float) * NX * NY * NZ);
    for (int z = 0; z < NZ; z++)
        for (int y = 0; y < NY; y++)
            for (int x = 0; x < NX; x++) f[(z * NY + y) * NX + x] = 0.7f * x + 0.2f * y + 0.1f * z;
    rtrt_volume_desc d = {{NX, NY, NZ}, RTRT_VOXEL_F32, {1, 1, 1}, 0, 0, 0};
    float iso = 7.3f;
    rtrt_volume_style st = iso_style(1, &iso);
    vol_scene vs = make_scene(&d, f, &st);
    vec3 g = v3_norm(v3(0.7f, 0.2f, 0.1f));
    unsigned seed = 9;
    double worst = 0, worst_n = 0;
    int hits = 0;
    for (int i = 0; i < 3000; i++) {
        vec3 o = v3(-5.0f, (float)test_rand(&seed) * NY, (float)test_rand(&seed) * NZ);
        vec3 target = v3((float)test_rand(&seed) * NX, (float)test_rand(&seed) * NY, (float)test_rand(&seed) * NZ);
        hit h;
        if (!trace(&vs, &st, o, v3_sub(target, o), &h)) continue;
        hits++;
        vec3 p = v3_madd(o, v3_norm(v3_sub(target, o)), h.t);
        double e = fabs(0.7 * p.x + 0.2 * p.y + 0.1 * p.z - iso);
        worst = e > worst ? e : worst;
        double en = v3_len(v3_sub(h.n, v3_dot(h.n, g) > 0 ? g : v3_neg(g)));
        worst_n = en > worst_n ? en : worst_n;
    }
    CHECK(hits > 1500, "only %d hits", hits);
    CHECK(worst < 2e-4, "ramp: plane missed by %g (float tolerance 2e-4)", worst);
    CHECK(worst_n < 1e-4, "ramp: normal off by %g", worst_n);
    free_scene(&vs);
    free(f);
}

/* The segment of ray (o, d) inside cell (x, y, z) before tmax, and the
 * cubic of the interpolant along it; 0 if the ray misses the cell. */
static int cell_segment(const rtrt_volume *v, vec3 o, vec3 d, int x, int y, int z, float tmax, float *t0, float *t1,
                        double k[4])
{
    float lo[3] = {(float)x, (float)y, (float)z}, hi[3] = {x + 1.0f, y + 1.0f, z + 1.0f};
    ray r = ray_make(o, d, 0.0f, tmax);
    if (!ray_box(&r, lo, hi, t0, t1)) return 0;
    *t1 /= 1.0000004f; /* undo the slab test's conservative widening */
    float c[8];
    volume_cell_corners(v, x, y, z, c);
    double a[3] = {o.x + d.x * (double)*t0 - x, o.y + d.y * (double)*t0 - y, o.z + d.z * (double)*t0 - z};
    double b[3] = {d.x, d.y, d.z};
    cell_cubic(c, a, b, k);
    return 1;
}

/* Exhaustive: every cell the ray's box test passes, the cubic solved in each. */
static int brute_first(const rtrt_volume *v, const rtrt_volume_style *st, vec3 o, vec3 d, float *t, int *which)
{
    float best = INFINITY;
    int found = 0;
    for (int z = 0; z < v->dims[2] - 1; z++)
        for (int y = 0; y < v->dims[1] - 1; y++)
            for (int x = 0; x < v->dims[0] - 1; x++) {
                float t0, t1;
                double k[4];
                if (!cell_segment(v, o, d, x, y, z, best, &t0, &t1, k)) continue;
                for (int i = 0; i < st->iso_count; i++) {
                    double s = cell_first_root(k, st->iso[i], 0.0, (double)t1 - t0);
                    if (s >= 0 && t0 + s < best) {
                        best = (float)(t0 + s);
                        *which = i;
                        found = 1;
                    }
                }
            }
    *t = best;
    return found;
}

static void smooth_field(uint16_t *f, int nx, int ny, int nz)
{
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++)
                f[(z * ny + y) * nx + x] = (uint16_t)(30000 + 12000 * sin(x * 0.31 + 0.5) * cos(y * 0.23) +
                                                      9000 * sin(z * 0.41 + y * 0.07) + 3000 * cos(x * 0.9 * z * 0.05));
}

static void test_macrocells(void)
{
    enum { NX = 37, NY = 29, NZ = 23 };
    uint16_t *f = malloc(sizeof(uint16_t) * NX * NY * NZ);
    smooth_field(f, NX, NY, NZ);
    rtrt_volume_desc d = {{NX, NY, NZ}, RTRT_VOXEL_U16, {1, 1, 1}, 0, 0, 0};
    float isos[2] = {41000.5f, 22000.5f};
    rtrt_volume_style st = iso_style(2, isos);
    vol_scene vs = make_scene(&d, f, &st);
    rtrt_volume_style brute = st;
    brute.no_macrocells = 1;
    unsigned seed = 31;
    int mism_cells = 0, mism_brute = 0, hits = 0;
    for (int i = 0; i < 1500; i++) {
        st.iso[0] = brute.iso[0] = 15000.5f + 30000.0f * (float)test_rand(&seed); /* a new isovalue every ray */
        vec3 o = v3_add(v3(NX / 2.0f, NY / 2.0f, NZ / 2.0f), v3_scale(rand_dir(&seed), 45.0f));
        vec3 target = v3((float)test_rand(&seed) * NX, (float)test_rand(&seed) * NY, (float)test_rand(&seed) * NZ);
        vec3 dir = v3_norm(v3_sub(target, o));
        hit a, b;
        int fa = trace(&vs, &st, o, dir, &a), fb = trace(&vs, &brute, o, dir, &b);
        float tb;
        int wb = -1;
        int fc = brute_first(vs.vol, &st, o, dir, &tb, &wb);
        hits += fa;
        if (fa != fb || (fa && (fabsf(a.t - b.t) > 1e-4f * (1 + a.t) || a.sub != b.sub))) mism_cells++;
        if (fa != fc || (fa && (fabsf(a.t - tb) > 1e-3f || a.sub != wb))) mism_brute++;
    }
    CHECK(hits > 300, "only %d hits", hits);
    CHECK(mism_cells == 0, "macrocells vs every-cell DDA: %d of 1500 rays differ", mism_cells);
    CHECK(mism_brute == 0, "macrocells vs exhaustive cells: %d of 1500 rays differ", mism_brute);
    free_scene(&vs);
    free(f);
}

/* The shared MRI loaded into a context of its own, no scene yet; vs.ctx
 * is NULL (and the failure checked) if it cannot be loaded. */
static vol_scene mri_load(void)
{
    vol_scene vs = {0};
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &vs.ctx);
    rtrt_volume_desc d = {{256, 256, 109}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    if (rtrt_volume_load_raw(vs.ctx, RTRT_MRI_FILE, &d, &vs.vol) != RTRT_OK) {
        CHECK(0, "cannot load the shared MRI: %s", rtrt_context_last_error(vs.ctx));
        rtrt_context_destroy(vs.ctx);
        vs.ctx = NULL;
    }
    return vs;
}

/* The shared MRI in a scene of its own, styled st; vs.scene is NULL (and
 * the failure checked) if it cannot be loaded. */
static vol_scene mri_scene(const rtrt_volume_style *st)
{
    vol_scene vs = mri_load();
    if (!vs.ctx) return vs;
    rtrt_scene_create(vs.ctx, &vs.scene);
    uint32_t id;
    rtrt_scene_add_volume(vs.scene, vs.vol, (rtrt_vec3){0, 0, 0}, st, &id);
    rtrt_scene_commit(vs.scene);
    return vs;
}

static void test_mri(void)
{
    const float isos[3] = {20.5f, 50.5f, 90.5f};
    rtrt_volume_style st = iso_style(1, isos);
    vol_scene vs = mri_scene(&st);
    if (!vs.scene) return;
    unsigned seed = 8;
    for (int k = 0; k < 3; k++) {
        st.iso[0] = isos[k];
        rtrt_volume_style brute = st;
        brute.no_macrocells = 1;
        int mism = 0, hits = 0;
        for (int i = 0; i < 1000; i++) {
            vec3 o = v3_add(v3(128, 128, 54), v3_scale(rand_dir(&seed), 250.0f));
            vec3 target = v3(60 + 136 * (float)test_rand(&seed), 60 + 136 * (float)test_rand(&seed),
                             20 + 70 * (float)test_rand(&seed));
            hit a, b;
            int fa = trace(&vs, &st, o, v3_sub(target, o), &a), fb = trace(&vs, &brute, o, v3_sub(target, o), &b);
            hits += fa;
            if (fa != fb || (fa && fabsf(a.t - b.t) > 1e-4f * a.t)) {
                mism++;
                printf("  iso %.1f ray %d: macro %d t=%.6f, cells %d t=%.6f\n", isos[k], i, fa, fa ? a.t : 0, fb, fb ? b.t : 0);
            }
        }
        CHECK(mism == 0, "MRI iso %.1f: %d of 1000 rays differ between macrocells and every cell", isos[k], mism);
        CHECK(hits > 200, "MRI iso %.1f: only %d hits", isos[k], hits);
    }
    free_scene(&vs);
}

static void test_mip(void)
{
    enum { NX = 21, NY = 18, NZ = 16 };
    uint16_t *f = malloc(sizeof(uint16_t) * NX * NY * NZ);
    smooth_field(f, NX, NY, NZ);
    rtrt_volume_desc d = {{NX, NY, NZ}, RTRT_VOXEL_U16, {1, 1, 1}, 0, 0, 0};
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_MIP;
    st.window_lo = 0;
    st.window_hi = 65535;
    vol_scene vs = make_scene(&d, f, &st);
    rtrt_volume_style nomc = st;
    nomc.no_macrocells = 1;
    /* a narrow window: the bound starts at window_lo and stops at window_hi,
     * which must not change any displayed (clamped) value */
    rtrt_volume_style win = st;
    win.window_lo = 34000;
    win.window_hi = 38000;
    unsigned seed = 17;
    int bad_exact = 0, bad_sampled = 0, bad_window = 0, hits = 0;
    for (int i = 0; i < 800; i++) {
        vec3 o = v3_add(v3(NX / 2.0f, NY / 2.0f, NZ / 2.0f), v3_scale(rand_dir(&seed), 30.0f));
        vec3 target = v3((float)test_rand(&seed) * NX, (float)test_rand(&seed) * NY, (float)test_rand(&seed) * NZ);
        vec3 dir = v3_norm(v3_sub(target, o));
        hit a, b;
        if (!trace(&vs, &st, o, dir, &a)) continue;
        hits++;
        CHECK(trace(&vs, &nomc, o, dir, &b), "every-cell MIP missed");
        /* exhaustive exact maximum over every cell the ray crosses */
        double best = -INFINITY, sampled = -INFINITY;
        for (int z = 0; z < NZ - 1; z++)
            for (int y = 0; y < NY - 1; y++)
                for (int x = 0; x < NX - 1; x++) {
                    float t0, t1;
                    double k[4], at;
                    if (!cell_segment(vs.vol, o, dir, x, y, z, INFINITY, &t0, &t1, k)) continue;
                    double m = cell_max(k, 0, (double)t1 - t0, &at);
                    best = m > best ? m : best;
                    for (int j = 0; j <= 8; j++) {
                        double sv = cell_cubic_eval(k, ((double)t1 - t0) * j / 8.0);
                        sampled = sv > sampled ? sv : sampled;
                    }
                }
        if (fabs(a.u - best) > 1e-6 * fabs(best) || fabs(b.u - best) > 1e-6 * fabs(best)) bad_exact++;
        hit wh;
        if (trace(&vs, &win, o, dir, &wh)) {
            double g = (wh.u - 34000.0) / 4000.0, ge = (best - 34000.0) / 4000.0;
            g = g < 0 ? 0 : g > 1 ? 1 : g;
            ge = ge < 0 ? 0 : ge > 1 ? 1 : ge;
            if (fabs(g - ge) > 1e-5) bad_window++;
        } else {
            bad_window++;
        }
        if (sampled > a.u * (1 + 1e-6)) { /* float precision of the result */
            bad_sampled++;
            if (bad_sampled < 4) printf("  mip: value %.4f exact %.4f sampled %.4f\n", a.u, best, sampled);
        }
    }
    CHECK(hits > 400, "only %d MIP rays hit", hits);
    CHECK(bad_exact == 0, "MIP differs from the exhaustive maximum by more than 1e-6 (relative) on %d rays", bad_exact);
    CHECK(bad_sampled == 0, "a sample along the ray beat the MIP value on %d rays", bad_sampled);
    CHECK(bad_window == 0, "windowed MIP shows a different grey from the exhaustive maximum on %d rays", bad_window);
    free_scene(&vs);
    free(f);
}

static void test_bricking_and_clip(void)
{
    enum { NX = 30, NY = 26, NZ = 19 };
    uint16_t *f = malloc(sizeof(uint16_t) * NX * NY * NZ);
    smooth_field(f, NX, NY, NZ);
    float iso = 33000.5f;
    rtrt_volume_style st = iso_style(1, &iso);
    rtrt_volume_desc d = {{NX, NY, NZ}, RTRT_VOXEL_U16, {1, 1, 1}, 0, 0, 0};
    vol_scene a = make_scene(&d, f, &st);
    d.no_bricking = 1;
    vol_scene b = make_scene(&d, f, &st);
    CHECK(a.vol->bricked && !b.vol->bricked, "storage modes");
    for (int z = 0; z < NZ; z += 5)
        for (int y = 0; y < NY; y += 3)
            for (int x = 0; x < NX; x += 2)
                CHECK(volume_voxel(a.vol, x, y, z) == f[(z * NY + y) * NX + x] &&
                          volume_voxel(b.vol, x, y, z) == f[(z * NY + y) * NX + x],
                      "voxel %d,%d,%d", x, y, z);
    rtrt_volume_style clip = st;
    clip.clip_enabled = 1;
    clip.clip_lo = (rtrt_vec3){5, 4, 3};
    clip.clip_hi = (rtrt_vec3){20, 18, 12};
    unsigned seed = 23;
    int differ = 0, outside = 0, hits = 0;
    for (int i = 0; i < 2000; i++) {
        vec3 o = v3_add(v3(15, 13, 9), v3_scale(rand_dir(&seed), 40.0f));
        vec3 dir = v3_norm(v3_sub(v3((float)test_rand(&seed) * NX, (float)test_rand(&seed) * NY, (float)test_rand(&seed) * NZ), o));
        hit ha, hb, hc;
        int fa = trace(&a, &st, o, dir, &ha), fb = trace(&b, &st, o, dir, &hb);
        if (fa != fb || (fa && (ha.t != hb.t))) differ++;
        if (trace(&a, &clip, o, dir, &hc)) {
            hits++;
            vec3 p = v3_madd(o, dir, hc.t);
            if (p.x < 5 - 1e-3f || p.x > 20 + 1e-3f || p.y < 4 - 1e-3f || p.y > 18 + 1e-3f || p.z < 3 - 1e-3f ||
                p.z > 12 + 1e-3f)
                outside++;
        }
    }
    CHECK(differ == 0, "bricked and linear storage disagree on %d rays", differ);
    CHECK(hits > 100 && outside == 0, "clip: %d of %d hits outside the keep box", outside, hits);
    free_scene(&a);
    free_scene(&b);
    free(f);
}

static void test_render_volume(void)
{
    /* the MRI renders identically on 1 and 3 threads; an isovalue change is a
     * new image, and changing back restores the first exactly */
    uint8_t *img[4] = {0};
    for (int k = 0; k < 4; k++) {
        rtrt_context *ctx;
        rtrt_context_create(&(rtrt_context_desc){k == 0 ? 1 : 3, 0}, &ctx);
        rtrt_volume_desc d = {{256, 256, 109}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
        rtrt_volume *v;
        if (rtrt_volume_load_raw(ctx, RTRT_MRI_FILE, &d, &v)) {
            CHECK(0, "load: %s", rtrt_context_last_error(ctx));
            rtrt_context_destroy(ctx);
            return;
        }
        float iso = 50.5f;
        rtrt_volume_style st = iso_style(1, &iso);
        rtrt_scene *s;
        rtrt_scene_create(ctx, &s);
        uint32_t id;
        rtrt_scene_add_volume(s, v, (rtrt_vec3){0, 0, 0}, &st, &id);
        rtrt_light l = {RTRT_LIGHT_DIRECTIONAL, {0, 0, 0}, {-0.3f, 0.5f, -1.0f}, {0.8f, 0.8f, 0.8f}};
        rtrt_scene_add_light(s, &l);
        rtrt_scene_commit(s);
        rtrt_renderer *r;
        rtrt_renderer_create(ctx, s, 64, 64, &r);
        rtrt_frame_desc f = {{{128, 128, 400}, {128, 128, 54}, {0, -1, 0}, 45}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
        if (k >= 2) {
            st.iso[0] = 90.5f;
            rtrt_scene_set_volume_style(s, id, &st);
            rtrt_render_frame(r, &f);
            st.iso[0] = k == 3 ? 50.5f : 90.5f;
            rtrt_scene_set_volume_style(s, id, &st);
        }
        rtrt_render_frame(r, &f);
        img[k] = malloc(64 * 64 * 4);
        rtrt_renderer_read_rgba(r, img[k]);
        rtrt_renderer_destroy(r);
        rtrt_scene_destroy(s);
        rtrt_volume_destroy(v);
        rtrt_context_destroy(ctx);
    }
    int lit = 0;
    for (int i = 0; i < 64 * 64; i++) lit += img[0][4 * i] > 40;
    CHECK(lit > 400, "only %d bright pixels: the head is missing", lit);
    CHECK(memcmp(img[0], img[1], 64 * 64 * 4) == 0, "1 and 3 threads differ");
    CHECK(memcmp(img[0], img[2], 64 * 64 * 4) != 0, "isovalue 90.5 gave the same image as 50.5");
    CHECK(memcmp(img[0], img[3], 64 * 64 * 4) == 0, "returning to isovalue 50.5 changed the image");
    for (int k = 0; k < 4; k++) free(img[k]);
}

/* A volume among other objects: it casts shadows on the floor, shows in a
 * mirror sphere, and receives the shadow of a sphere above it. */
static void test_in_scene(void)
{
    enum { N = 32, W = 96, H = 72 };
    float *f = malloc(sizeof(float) * N * N * N);
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) f[(z * N + y) * N + x] = v3_len(v3(x - 15.5f, y - 15.5f, z - 15.5f));
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_volume_desc d = {{N, N, N}, RTRT_VOXEL_F32, {0.05f, 0.05f, 0.05f}, 0, 0, 0};
    rtrt_volume *v;
    rtrt_volume_create(ctx, &d, f, &v);
    uint8_t *img[3];
    rtrt_scene *scenes[3];
    float iso = 12.5f; /* a ball of radius 0.625 in world units */
    rtrt_volume_style st = iso_style(1, &iso);
    rtrt_camera cam = {{0, 1.6f, 4.5f}, {0, 0.7f, 0}, {0, 1, 0}, 45};
    for (int k = 0; k < 3; k++) {
        /* 0: no volume; 1: volume; 2: volume with an occluder above it */
        rtrt_scene *s;
        rtrt_scene_create(ctx, &s);
        uint32_t diffuse, mirror;
        rtrt_material md = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.7f}, {0, 0, 0}, 0};
        rtrt_material mm = {RTRT_MATERIAL_METAL, {0, 0, 0}, {0.9f, 0.9f, 0.9f}, 0};
        rtrt_scene_add_material(s, &md, &diffuse);
        rtrt_scene_add_material(s, &mm, &mirror);
        rtrt_scene_add_plane(s, (rtrt_vec3){0, 0, 0}, (rtrt_vec3){0, 1, 0}, diffuse);
        rtrt_scene_add_sphere(s, (rtrt_vec3){1.5f, 0.5f, 0.3f}, 0.5f, mirror);
        uint32_t id;
        if (k > 0) rtrt_scene_add_volume(s, v, (rtrt_vec3){-0.775f, 0.2f, -0.775f}, &st, &id);
        if (k == 2) rtrt_scene_add_sphere(s, (rtrt_vec3){0, 2.0f, 0.15f}, 0.4f, diffuse);
        rtrt_light l = {RTRT_LIGHT_POINT, {0.0f, 5.0f, 0.3f}, {0, 0, 0}, {0.9f, 0.9f, 0.9f}};
        rtrt_scene_add_light(s, &l);
        rtrt_scene_commit(s);
        rtrt_renderer *r;
        rtrt_renderer_create(ctx, s, W, H, &r);
        rtrt_frame_desc fd = {cam, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
        rtrt_render_frame(r, &fd);
        img[k] = malloc(4 * W * H);
        rtrt_renderer_read_rgba(r, img[k]);
        rtrt_renderer_destroy(r);
        scenes[k] = s;
    }
    /* classify each pixel by what its primary ray hits in scene 1 */
    camera_basis cb;
    camera_setup(&cam, W, H, &cb);
    trace_ctx t0 = {scenes[0], NULL, 0}, t1 = {scenes[1], &scenes[1]->volumes[0].style, 0};
    int shadowed = 0, darker = 0, mirror_px = 0, mirror_changed = 0, ball_px = 0, ball_darker = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            vec3 dir = camera_dir(&cb, x + 0.5f, y + 0.5f);
            ray r = ray_make(cb.eye, dir, 0, INFINITY);
            hit h;
            if (!scene_intersect(&t1, &r, &h)) continue;
            int i = 4 * (y * W + x);
            uint32_t type = PRIM_TYPE(h.prim);
            vec3 p = v3_madd(cb.eye, dir, h.t);
            if (type == PRIM_PLANE) {
                vec3 L = v3_sub(v3(0, 5, 0.3f), p);
                float dist = v3_len(L);
                ray sr = ray_make(v3_madd(p, v3(0, 1, 0), 1e-3f), v3_scale(L, 1 / dist), 0, dist - 2e-3f);
                if (scene_occluded(&t1, &sr, NULL) && !scene_occluded(&t0, &sr, NULL)) {
                    shadowed++;
                    darker += img[1][i] + 20 < img[0][i];
                }
            } else if (type == PRIM_SPHERE) {
                mirror_px++;
                mirror_changed += abs(img[1][i] - img[0][i]) + abs(img[1][i + 1] - img[0][i + 1]) > 6;
            } else if (type == PRIM_VOLUME) {
                ball_px++;
                ball_darker += img[2][i] + 10 < img[1][i];
            }
        }
    CHECK(shadowed > 20 && darker == shadowed, "volume shadow: %d of %d floor pixels in its shadow are darker", darker,
          shadowed);
    CHECK(mirror_px > 50 && mirror_changed > 10, "mirror: %d of %d pixels show the volume", mirror_changed, mirror_px);
    CHECK(ball_px > 100 && ball_darker > 10, "occluder: %d of %d volume pixels darkened", ball_darker, ball_px);
    for (int k = 0; k < 3; k++) {
        rtrt_scene_destroy(scenes[k]);
        free(img[k]);
    }
    rtrt_volume_destroy(v);
    rtrt_context_destroy(ctx);
    free(f);
}

/* Non-finite f32 voxels (NaN, +inf, -inf: "no data" in processed scans) are
 * passed over: the value range is that of the finite voxels, and where they
 * lie away from the surface the isosurface is hit exactly where it is hit
 * in the same volume without them. */
static void test_non_finite(void)
{
    enum { N = 28 };
    float *clean = malloc(sizeof(float) * N * N * N), *holes = malloc(sizeof(float) * N * N * N);
    unsigned seed = 5;
    int nonfinite = 0;
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                size_t i = ((size_t)z * N + y) * N + x;
                float dx = x - 13.5f, dy = y - 13.5f, dz = z - 13.5f, r = sqrtf(dx * dx + dy * dy + dz * dz);
                clean[i] = holes[i] = r < 7.0f ? 100.0f : 0.0f;
                double k = test_rand(&seed);
                if (r > 10.0f && k < 0.15) {
                    holes[i] = k < 0.05 ? NAN : k < 0.10 ? INFINITY : -INFINITY;
                    nonfinite++;
                }
            }
    rtrt_volume_desc d = {{N, N, N}, RTRT_VOXEL_F32, {1, 1, 1}, 0, 0, 0};
    float iso = 50.0f;
    rtrt_volume_style st = iso_style(1, &iso);
    vol_scene a = make_scene(&d, clean, &st), b = make_scene(&d, holes, &st);
    float mn, mx;
    rtrt_volume_info(b.vol, NULL, &mn, &mx, NULL);
    CHECK(mn == 0.0f && mx == 100.0f, "range with %d non-finite voxels: %g..%g, expected 0..100", nonfinite, mn, mx);
    int hits = 0, differ = 0;
    for (int i = 0; i < 400; i++) {
        vec3 o = v3_add(v3(13.5f, 13.5f, 13.5f), v3_scale(rand_dir(&seed), 40.0f));
        vec3 target = v3(13.5f + 3.0f * ((float)test_rand(&seed) - 0.5f), 13.5f, 13.5f);
        hit ha, hb;
        int ga = trace(&a, &st, o, v3_sub(target, o), &ha), gb = trace(&b, &st, o, v3_sub(target, o), &hb);
        hits += ga;
        differ += ga != gb || (ga && ha.t != hb.t);
    }
    CHECK(hits == 400, "only %d of 400 rays at the ball hit it", hits);
    CHECK(differ == 0, "%d of 400 rays hit differently with non-finite voxels away from the surface", differ);
    free_scene(&a);
    free_scene(&b);
    free(clean);
    free(holes);
}

/* MIP's culling (a first pass that bounds the ray's maximum from below,
 * cells culled below it and by their segment's box) against the plain
 * macrocell walk: the same value at the same place, bit for bit. (test_mip
 * holds both to the exhaustive maximum.) */
static int mip_compare(const vol_scene *vs, const rtrt_volume_style *st, vec3 o, vec3 dir, hit *out)
{
    volume_instance vi = {vs->vol, v3(0, 0, 0), volume_world_box(vs->vol, v3(0, 0, 0)), *st};
    ray r = ray_make(o, v3_norm(dir), 0.0f, INFINITY), r2 = r;
    hit a, b;
    int fa = trace(vs, st, o, dir, &a), fb = volume_mip_reference(&vi, st, &r2, &b);
    (void)r;
    if (out) *out = a;
    int bad = fa != fb || (fa && (a.u != b.u || a.t != b.t));
    if (bad) printf("  mip: culled %d %.9g at %.9g, plain walk %d %.9g at %.9g\n", fa, a.u, a.t, fb, b.u, b.t);
    return bad;
}

static uint32_t hash3(int x, int y, int z)
{
    uint32_t h = (uint32_t)x * 73856093u ^ (uint32_t)y * 19349663u ^ (uint32_t)z * 83492791u;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    return h ^ (h >> 15);
}

static void test_mip_culling(void)
{
    /* a hot spot behind a cold slab, in noise: the slab must not hide it */
    enum { N = 40 };
    uint16_t *f = malloc(sizeof(uint16_t) * N * N * N);
    float *g = malloc(sizeof(float) * N * N * N);
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                double r2 = (x - 20.3) * (x - 20.3) + (y - 19.6) * (y - 19.6) + (z - 30.2) * (z - 30.2);
                double val = hash3(x, y, z) % 31;                  /* noise 0..30 */
                if (z >= 8 && z <= 14) val = 400 + hash3(x, y, z) % 17; /* the slab */
                val += 3000.0 * exp(-r2 / 6.0);
                size_t i = ((size_t)z * N + y) * N + x;
                f[i] = (uint16_t)(val > 65535 ? 65535 : val);
                g[i] = hash3(x, y, z) % 97 == 0 && (z < 6 || z > 36) ? NAN : (float)val; /* no-data holes */
            }
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_MIP;
    for (int kind = 0; kind < 2; kind++) {
        rtrt_volume_desc d = {{N, N, N}, kind ? RTRT_VOXEL_F32 : RTRT_VOXEL_U16, {1, 1, 1}, 0, 0, 0};
        st.window_lo = 0;
        st.window_hi = 65535;
        vol_scene vs = make_scene(&d, kind ? (const void *)g : (const void *)f, &st);
        unsigned seed = 23;
        int differ = 0, hot = 0, hot_rays = 0, slab = 0, slab_rays = 0;
        for (int i = 0; i < 3000; i++) {
            /* in front of the slab, looking through it, at the hot spot or anywhere */
            vec3 o = v3(40 * (float)test_rand(&seed), 40 * (float)test_rand(&seed), -30.0f);
            int at_spot = i % 3 == 0;
            vec3 target = at_spot ? v3(20.3f, 19.6f, 30.2f)
                                  : v3(39 * (float)test_rand(&seed), 39 * (float)test_rand(&seed), 39 * (float)test_rand(&seed));
            if (i % 5 == 4) o = v3_add(v3(20, 20, 20), v3_scale(rand_dir(&seed), 60.0f)); /* and from anywhere */
            rtrt_volume_style w = st;
            if (i % 4 == 1) w.window_lo = 350, w.window_hi = 1200; /* stops at the first value over 1200 */
            if (i % 4 == 2) w.window_lo = 20, w.window_hi = 420;
            hit h;
            differ += mip_compare(&vs, &w, o, v3_sub(target, o), &h);
            if (at_spot && i % 4 == 0 && i % 5 != 4) {
                hot_rays++;
                hot += h.u > 2000.0f;
            }
            if (!at_spot && i % 4 == 0 && i % 5 != 4 && o.z < 0) {
                /* rays that cross the whole slab but stay far from the spot */
                vec3 dir = v3_norm(v3_sub(target, o));
                float t = (20.3f - o.z) / dir.z;
                vec3 q = v3_add(o, v3_scale(dir, t));
                if (fabsf(q.x - 20.3f) > 8 && fabsf(q.y - 19.6f) > 8 && target.z > 15 && q.x > 1 && q.x < 38 &&
                    q.y > 1 && q.y < 38) {
                    slab_rays++;
                    slab += h.u >= 400.0f && h.u <= 416.0f;
                }
            }
        }
        CHECK(differ == 0, "%s: culled MIP differs from the plain walk on %d of 3000 rays", kind ? "f32+NaN" : "u16", differ);
        CHECK(hot_rays > 100 && hot == hot_rays, "%s: the hot spot behind the slab shows on %d of %d rays",
              kind ? "f32+NaN" : "u16", hot, hot_rays);
        CHECK(slab_rays > 20 && slab == slab_rays, "%s: the slab's value on %d of %d rays", kind ? "f32+NaN" : "u16",
              slab, slab_rays);
        free_scene(&vs);
    }
    free(f);
    free(g);

    /* the MRI, full value window and a narrow one, rays from every side */
    st.window_lo = 0;
    st.window_hi = 255;
    vol_scene vs = mri_scene(&st);
    if (!vs.scene) return;
    unsigned seed = 31;
    int differ = 0;
    for (int i = 0; i < 4000; i++) {
        vec3 o = v3_add(v3(128, 128, 54), v3_scale(rand_dir(&seed), 250.0f));
        vec3 target = v3(256 * (float)test_rand(&seed), 256 * (float)test_rand(&seed), 109 * (float)test_rand(&seed));
        rtrt_volume_style w = st;
        if (i & 1) w.window_lo = 12.75f, w.window_hi = 200;
        differ += mip_compare(&vs, &w, o, v3_sub(target, o), NULL);
    }
    CHECK(differ == 0, "MRI: culled MIP differs from the plain walk on %d of 4000 rays", differ);
    free_scene(&vs);
}

/* Sampled MIP (rtrt_scene_set_volume_mip_step): per ray, the culled walk equals sampling the
 * whole ray (bit for bit), never exceeds the exact maximum (beyond rounding),
 * and its error in grey levels (window to 0..255) is reported and shrinks
 * with the step. *mean and *mx come back for steps 1, 0.5, 0.25. */
static int mip_step_stats(const vol_scene *vs, const rtrt_volume_style *st, vec3 centre, float radius, vec3 extent,
                          int rays, const char *name, double mean[3], double mx[3])
{
    static const float steps[3] = {1.0f, 0.5f, 0.25f};
    double sum[3] = {0, 0, 0};
    int over = 0, differ = 0, n = 0;
    double grey = 255.0 / ((double)st->window_hi - st->window_lo);
    unsigned seed = 77;
    for (int k = 0; k < 3; k++) mx[k] = 0;
    for (int i = 0; i < rays; i++) {
        vec3 o = v3_add(centre, v3_scale(rand_dir(&seed), radius));
        vec3 target = v3(extent.x * (float)test_rand(&seed), extent.y * (float)test_rand(&seed),
                         extent.z * (float)test_rand(&seed));
        hit e;
        if (!trace(vs, st, o, v3_sub(target, o), &e)) continue;
        n++;
        for (int k = 0; k < 3; k++) {
            volume_instance vi = {vs->vol, v3(0, 0, 0), volume_world_box(vs->vol, v3(0, 0, 0)), *st, steps[k]};
            ray r = ray_make(o, v3_norm(v3_sub(target, o)), 0.0f, INFINITY);
            hit a, b;
            rtrt_scene_set_volume_mip_step(vs->scene, 0, steps[k]);
            int fa = trace(vs, st, o, v3_sub(target, o), &a), fb = volume_mip_reference(&vi, st, &r, &b);
            rtrt_scene_set_volume_mip_step(vs->scene, 0, 0.0f);
            if (fa != fb || !fa || a.u != b.u || a.t != b.t) {
                if (differ++ < 3)
                    printf("  %s step %g: culled %d %.9g at %.9g, whole ray %d %.9g at %.9g\n", name, steps[k], fa, a.u,
                           a.t, fb, b.u, b.t);
                continue;
            }
            /* rounding: the samples' positions in float, a few ulps of the range */
            if (a.u > e.u + 1e-4f * (st->window_hi - st->window_lo)) {
                if (over++ < 3) printf("  %s step %g: sampled %.9g above exact %.9g\n", name, steps[k], a.u, e.u);
            }
            double err = ((double)e.u - a.u) * grey;
            if (err < 0) err = 0;
            sum[k] += err;
            mx[k] = err > mx[k] ? err : mx[k];
        }
    }
    for (int k = 0; k < 3; k++) mean[k] = n ? sum[k] / n : 0;
    printf("  %s, %d rays: sampled MIP error in grey levels: step 1 mean %.3f max %.2f; 0.5 mean %.3f max %.2f; "
           "0.25 mean %.3f max %.2f\n",
           name, n, mean[0], mx[0], mean[1], mx[1], mean[2], mx[2]);
    CHECK(differ == 0, "%s: sampled MIP's culled walk differs from sampling the whole ray on %d rays", name, differ);
    CHECK(over == 0, "%s: sampled MIP above the exact one on %d rays", name, over);
    return n;
}

/* The MRI's MIP image (grey, 8-bit) at mip_step on `threads` threads. */
static uint8_t *mip_image(int threads, float step, int size)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){threads, 0}, &ctx);
    rtrt_volume_desc d = {{256, 256, 109}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    rtrt_volume *v;
    if (rtrt_volume_load_raw(ctx, RTRT_MRI_FILE, &d, &v)) {
        CHECK(0, "load: %s", rtrt_context_last_error(ctx));
        rtrt_context_destroy(ctx);
        return NULL;
    }
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_MIP;
    st.window_lo = 0;
    st.window_hi = 255;
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t id;
    CHECK(rtrt_scene_add_volume(s, v, (rtrt_vec3){0, 0, 0}, &st, &id) == RTRT_OK, "add: %s", rtrt_context_last_error(ctx));
    CHECK(rtrt_scene_set_volume_mip_step(s, id, step) == RTRT_OK, "mip step: %s", rtrt_context_last_error(ctx));
    rtrt_scene_commit(s);
    rtrt_renderer *r;
    rtrt_renderer_create(ctx, s, size, size, &r);
    rtrt_frame_desc f = {{{300, 90, 250}, {128, 128, 54}, {0, 0, 1}, 40}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
    rtrt_render_frame(r, &f);
    uint8_t *img = malloc((size_t)size * size * 4);
    rtrt_renderer_read_rgba(r, img);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_volume_destroy(v);
    rtrt_context_destroy(ctx);
    return img;
}

static void test_mip_step(void)
{
    double mean[3], mx[3];
    {
        /* the setter: range, NaN, unknown id, read back */
        rtrt_volume_style s0;
        memset(&s0, 0, sizeof s0);
        s0.mode = RTRT_VOLUME_MIP;
        s0.window_hi = 1;
        rtrt_volume_desc d1 = {{2, 2, 2}, RTRT_VOXEL_F32, {1, 1, 1}, 0, 0, 0};
        float vox[8] = {0, 1, 0, 1, 0, 1, 0, 1};
        vol_scene t = make_scene(&d1, vox, &s0);
        float got = -1;
        CHECK(rtrt_scene_get_volume_mip_step(t.scene, 0, &got) == RTRT_OK && got == 0.0f, "default mip step %g", got);
        CHECK(rtrt_scene_set_volume_mip_step(t.scene, 0, 0.5f) == RTRT_OK, "0.5 refused");
        CHECK(rtrt_scene_get_volume_mip_step(t.scene, 0, &got) == RTRT_OK && got == 0.5f, "read back %g", got);
        CHECK(rtrt_scene_set_volume_mip_step(t.scene, 0, 0.001f) == RTRT_ERR_INVALID_ARGUMENT, "0.001 accepted");
        CHECK(rtrt_scene_set_volume_mip_step(t.scene, 0, -1.0f) == RTRT_ERR_INVALID_ARGUMENT, "-1 accepted");
        CHECK(rtrt_scene_set_volume_mip_step(t.scene, 0, NAN) == RTRT_ERR_INVALID_ARGUMENT, "NaN accepted");
        CHECK(rtrt_scene_set_volume_mip_step(t.scene, 1, 1.0f) == RTRT_ERR_INVALID_ARGUMENT, "volume 1 accepted");
        CHECK(rtrt_scene_get_volume_mip_step(t.scene, 0, &got) == RTRT_OK && got == 0.5f, "a refused step changed it");
        free_scene(&t);
    }
    /* analytic: two Gaussian peaks (narrow and wide) on a ramp, f32 */
    enum { N = 48 };
    float *g = malloc(sizeof(float) * N * N * N);
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                double a = (x - 17.3) * (x - 17.3) + (y - 25.6) * (y - 25.6) + (z - 20.2) * (z - 20.2);
                double b = (x - 31.7) * (x - 31.7) + (y - 20.1) * (y - 20.1) + (z - 29.4) * (z - 29.4);
                g[((size_t)z * N + y) * N + x] = (float)(1000.0 * exp(-a / 3.0) + 600.0 * exp(-b / 40.0) + 4.0 * z);
            }
    rtrt_volume_desc d = {{N, N, N}, RTRT_VOXEL_F32, {1, 1, 1}, 0, 0, 0};
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_MIP;
    st.window_lo = 0;
    st.window_hi = 1200;
    vol_scene vs = make_scene(&d, g, &st);
    int n = mip_step_stats(&vs, &st, v3(24, 24, 24), 70.0f, v3(47, 47, 47), 1500, "analytic", mean, mx);
    CHECK(n > 1000, "analytic: only %d of 1500 rays met the volume", n);
    CHECK(mean[1] < mean[0] && mean[2] < mean[1], "analytic: the mean error does not shrink with the step (%g %g %g)",
          mean[0], mean[1], mean[2]);
    CHECK(mean[0] > 0.0, "analytic: step 1 is exact on every ray: the samples are not where they should be");
    /* measured: step 1 mean 0.17 max 15.7, 0.5 mean 0.07 max 5.1 (bounds with room for other compilers' rounding) */
    CHECK(mean[0] < 0.4 && mx[0] < 25.0 && mean[1] < 0.15 && mx[1] < 9.0,
          "analytic: error over its bound (step 1 mean %g max %g, 0.5 mean %g max %g)", mean[0], mx[0], mean[1], mx[1]);
    free_scene(&vs);
    free(g);

    /* the MRI, full window */
    st.window_lo = 0;
    st.window_hi = 255;
    vs = mri_scene(&st);
    if (!vs.scene) return;
    n = mip_step_stats(&vs, &st, v3(128, 128, 54), 250.0f, v3(256, 256, 109), 1500, "MRI", mean, mx);
    CHECK(n > 1000, "MRI: only %d of 1500 rays met the volume", n);
    CHECK(mean[1] < mean[0] && mean[2] < mean[1], "MRI: the mean error does not shrink with the step (%g %g %g)", mean[0],
          mean[1], mean[2]);
    /* measured: step 1 mean 1.51 max 28.3, 0.5 mean 0.72 max 15.0 */
    CHECK(mean[0] < 2.2 && mx[0] < 40.0 && mean[1] < 1.0 && mx[1] < 22.0,
          "MRI: error over its bound (step 1 mean %g max %g, 0.5 mean %g max %g)", mean[0], mx[0], mean[1], mx[1]);
    free_scene(&vs);

    /* images: every pixel at most the exact one (+1 level of 8-bit
     * rounding), and the same on 1 and 3 threads */
    enum { S = 96 };
    uint8_t *exact = mip_image(2, 0.0f, S), *one = mip_image(1, 0.5f, S), *three = mip_image(3, 0.5f, S);
    if (exact && one && three) {
        int above = 0, lit = 0;
        for (int i = 0; i < S * S; i++) {
            above += one[4 * i] > exact[4 * i] + 1;
            lit += exact[4 * i] > 60;
        }
        CHECK(lit > 1000, "only %d bright pixels in the exact MIP: the head is missing", lit);
        CHECK(above == 0, "%d pixels of the sampled MIP brighter than the exact one", above);
        CHECK(memcmp(one, three, (size_t)S * S * 4) == 0, "sampled MIP: 1 and 3 threads differ");
    }
    free(exact);
    free(one);
    free(three);
}

/* The isosurface walk's AVX2 build (volume_iso_avx2.c, picked at run time)
 * against the baseline build of the same code: every hit, occlusion and
 * pixel the same bit for bit on the MRI, for one and several isovalues,
 * a partly transparent surface (its shadows skip it), a clip box, the walk
 * over every cell, and rays along the axes and from inside. Where the CPU
 * (or compiler) has no AVX2 both sides are the baseline and it still
 * checks the images are real. */
static uint8_t *iso_frame(rtrt_context *ctx, rtrt_volume *v, const rtrt_volume_style *st, int size)
{
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t id;
    rtrt_scene_add_volume(s, v, (rtrt_vec3){0, 0, 0}, st, &id);
    rtrt_light l = {RTRT_LIGHT_DIRECTIONAL, {0, 0, 0}, {-0.3f, 0.5f, -1.0f}, {0.8f, 0.8f, 0.8f}};
    rtrt_scene_add_light(s, &l);
    rtrt_scene_commit(s);
    rtrt_renderer *r;
    rtrt_renderer_create(ctx, s, size, size, &r);
    rtrt_frame_desc f = {{{300, -120, 330}, {128, 128, 54}, {0, 0, 1}, 40}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
    rtrt_render_frame(r, &f);
    uint8_t *img = malloc((size_t)size * size * 4);
    rtrt_renderer_read_rgba(r, img);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    return img;
}

/* Rays through vs with set(1) and set(0): how many of 1500 differ in hit,
 * occlusion, distance, isovalue or normal, bit for bit. ortho: parallel
 * rays (an orthographic view) rather than rays from points. */
static int iso_rays_differ(const vol_scene *vs, const rtrt_volume_style *st, unsigned seed, int ortho,
                           void (*set)(int on), int *hits, int *occl)
{
    int differ = 0;
    *hits = *occl = 0;
    vec3 odir = v3_norm(v3(-0.61f, 0.77f, -0.19f));
    for (int i = 0; i < 1500; i++) {
        vec3 o, dir;
        if (ortho) { /* a plane of origins behind the volume's middle, one direction */
            vec3 u = v3_norm(v3_cross(odir, v3(0, 0, 1))), w = v3_cross(odir, u);
            o = v3_add(v3_sub(v3(128, 128, 54), v3_scale(odir, 250.0f)),
                       v3_add(v3_scale(u, 180 * ((float)test_rand(&seed) - 0.5f)), v3_scale(w, 110 * ((float)test_rand(&seed) - 0.5f))));
            dir = odir;
        } else if (i % 5 == 4) { /* along an axis, from inside the volume or out */
            o = v3(20 + 216 * (float)test_rand(&seed), 20 + 216 * (float)test_rand(&seed), 10 + 89 * (float)test_rand(&seed));
            float sg = i % 2 ? 1.0f : -1.0f;
            dir = (i / 5) % 3 == 0 ? v3(sg, 0, 0) : (i / 5) % 3 == 1 ? v3(0, sg, 0) : v3(0, 0, sg);
        } else {
            o = v3_add(v3(128, 128, 54), v3_scale(rand_dir(&seed), i % 5 == 3 ? 30.0f : 250.0f));
            vec3 target = v3(40 + 176 * (float)test_rand(&seed), 40 + 176 * (float)test_rand(&seed),
                             15 + 80 * (float)test_rand(&seed));
            dir = v3_norm(v3_sub(target, o));
        }
        hit a, b;
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        set(1);
        int fa = trace(vs, st, o, dir, &a);
        trace_ctx tc = {vs->scene, st, 0};
        if (cm_use) tc.cellmasks = &cm_test;
        ray sr = ray_make(o, dir, 0.0f, 300.0f);
        int oa = scene_occluded(&tc, &sr, NULL);
        set(0);
        tc.cellmasks = cm_use ? &cm_test : NULL; /* set may have turned the masks off */
        int fb = trace(vs, st, o, dir, &b);
        int ob = scene_occluded(&tc, &sr, NULL);
        set(1);
        *hits += fa;
        *occl += oa;
        if (fa != fb || oa != ob ||
            (fa && (memcmp(&a.t, &b.t, sizeof a.t) || a.sub != b.sub || memcmp(&a.n, &b.n, sizeof a.n))))
            differ++;
    }
    return differ;
}

/* The MRI's styles both isosurface A/B tests run: one and several
 * isovalues, a partly transparent surface (its shadows skip it), a clip
 * box, the walk over every cell, isovalues between voxel values. */
enum { ISO_AB_CASES = 6 };
static rtrt_volume_style iso_ab_style(int k)
{
    static const float isos[3] = {20.5f, 50.5f, 90.5f};
    rtrt_volume_style st = iso_style(1, isos + 1);
    if (k == 1) st = iso_style(3, isos);
    if (k == 2) st = iso_style(2, (const float[]){40.0f, 90.0f}), st.iso_opacity[0] = 0.4f;
    if (k == 3) {
        st = iso_style(1, (const float[]){33.0f});
        st.clip_enabled = 1;
        st.clip_lo = (rtrt_vec3){61, 0, 7};
        st.clip_hi = (rtrt_vec3){255, 181, 108};
    }
    if (k == 4) st.no_macrocells = 1;
    if (k == 5) st = iso_style(2, (const float[]){77.25f, 130.0f});
    return st;
}

/* Case k's frame with set(1) against set(0), byte for byte. */
static void iso_ab_frame(vol_scene *vs, const rtrt_volume_style *st, int k, void (*set)(int on), const char *what)
{
    enum { S = 80 };
    set(1);
    uint8_t *a = iso_frame(vs->ctx, vs->vol, st, S);
    set(0);
    uint8_t *b = iso_frame(vs->ctx, vs->vol, st, S);
    set(1);
    int lit = 0;
    for (int i = 0; i < S * S; i++) lit += b[4 * i] > 60;
    CHECK(lit > S * S / 20, "case %d: only %d lit pixels", k, lit);
    CHECK(memcmp(a, b, (size_t)S * S * 4) == 0, "case %d: the image differs between %s", k, what);
    free(a);
    free(b);
}

/* Every case's rays (from points and parallel) and a frame with set(1)
 * against set(0). */
static void iso_ab(vol_scene *vs, void (*set)(int on), const char *what)
{
    for (int k = 0; k < ISO_AB_CASES; k++) {
        rtrt_volume_style st = iso_ab_style(k);
        rtrt_scene_set_volume_style(vs->scene, 0, &st);
        rtrt_scene_commit(vs->scene);
        for (int ortho = 0; ortho < 2; ortho++) {
            int hits, occl, differ = iso_rays_differ(vs, &st, 40 + k + 10 * ortho, ortho, set, &hits, &occl);
            CHECK(differ == 0, "case %d%s: %d of 1500 rays differ between %s", k, ortho ? " (parallel rays)" : "",
                  differ, what);
            CHECK(hits > 300 && occl > 300, "case %d: only %d hits, %d occluded", k, hits, occl);
        }
        iso_ab_frame(vs, &st, k, set, what);
    }
}

/* Every case's frame only, with set(1) against set(0). */
static void iso_ab_frames(vol_scene *vs, void (*set)(int on), const char *what)
{
    for (int k = 0; k < ISO_AB_CASES; k++) {
        rtrt_volume_style st = iso_ab_style(k);
        iso_ab_frame(vs, &st, k, set, what);
    }
}

static void iso_simd_set(int on) { volume_iso_set_simd(on); }

static void test_iso_simd(void)
{
    rtrt_volume_style st = iso_ab_style(0);
    vol_scene vs = mri_scene(&st);
    if (!vs.scene) return;
    int wide = volume_iso_set_simd(1);
    printf("  AVX2 walk %s\n", wide ? "on this CPU" : "not here: both sides baseline");
    iso_ab(&vs, iso_simd_set, "the AVX2 and baseline walks");
    volume_iso_set_simd(1);
    free_scene(&vs);
}

/* ---- the 8-wide sampled MIP ----
 * volume_mip8.c marches the sampled MIP 8 samples at a time with AVX2 where
 * the CPU has it; it must give the scalar march's value and place bit for
 * bit on every ray: each voxel type it gathers (u8, i8, u16, i16, f32; f64
 * takes the scalar march), bricked and x-fastest storage, a negative value
 * scale (MIP on negated values), a clip box, steps 1, 0.37 and 2.5, and a
 * 32^3 u8 volume whose last voxel is the last byte of its storage (the
 * gathers near it must hand over to the scalar lanes); then the MRI's
 * sampled image byte for byte. Where the CPU has no AVX2 both sides are
 * scalar (and it says so). */
static int mip_simd_rays(const vol_scene *vs, rtrt_volume_style st, int n, vec3 c, float radius, int nx, const char *name)
{
    static const float steps[3] = {1.0f, 0.37f, 2.5f};
    unsigned seed = 91;
    int differ = 0, lit = 0, traced = 0;
    for (int i = 0; i < n; i++) {
        vec3 o = v3_add(c, v3_scale(rand_dir(&seed), radius));
        /* a fifth of the rays at the far corner, the rest anywhere inside */
        float u = i % 5 == 0 ? 0.9f + 0.1f * (float)test_rand(&seed) : (float)test_rand(&seed);
        float w = i % 5 == 0 ? 0.9f + 0.1f * (float)test_rand(&seed) : (float)test_rand(&seed);
        float z = i % 5 == 0 ? 0.9f + 0.1f * (float)test_rand(&seed) : (float)test_rand(&seed);
        vec3 target = v3((nx - 1) * u, (nx - 1) * w, (nx - 1) * z);
        for (int k = 0; k < 3; k++) {
            rtrt_scene_set_volume_mip_step(vs->scene, 0, steps[k]);
            hit a, b;
            volume_mip_set_simd(1);
            int fa = trace(vs, &st, o, v3_sub(target, o), &a);
            volume_mip_set_simd(0);
            int fb = trace(vs, &st, o, v3_sub(target, o), &b);
            volume_mip_set_simd(1);
            traced += fa;
            if (fa != fb || (fa && (a.u != b.u || a.t != b.t))) {
                if (differ++ < 3)
                    printf("  %s step %g: 8-wide %d %.9g at %.9g, scalar %d %.9g at %.9g\n", name, steps[k], fa, a.u,
                           a.t, fb, b.u, b.t);
            }
            lit += fa && a.u > st.window_lo + 0.25f * (st.window_hi - st.window_lo);
        }
    }
    rtrt_scene_set_volume_mip_step(vs->scene, 0, 0.0f);
    CHECK(traced > n, "%s: only %d of %d traces met the volume", name, traced, 3 * n);
    CHECK(lit > traced / 4, "%s: only %d of %d rays above a quarter of the window: no structure", name, lit, traced);
    CHECK(differ == 0, "%s: the 8-wide sampled MIP differs from the scalar one on %d of %d rays", name, differ, 3 * n);
    return differ;
}

static void test_mip_simd(void)
{
    enum { N = 37, M = 32 };
    static const rtrt_voxel_type types[5] = {RTRT_VOXEL_U8, RTRT_VOXEL_I8, RTRT_VOXEL_U16, RTRT_VOXEL_I16, RTRT_VOXEL_F32};
    static const char *names[5] = {"u8", "i8", "u16", "i16", "f32"};
    static const double scale[5] = {250, 250, 60000, 60000, 1000}, shift[5] = {0, -125, 0, -30000, -300};
    /* structure, not noise alone: a narrow and a wide peak on a ramp, and a
     * little noise (blocks of it are culled against the running max) */
    float *g = malloc(sizeof(float) * N * N * N);
    unsigned seed = 5;
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                double a = (x - 11.3) * (x - 11.3) + (y - 20.6) * (y - 20.6) + (z - 15.2) * (z - 15.2);
                double b = (x - 25.7) * (x - 25.7) + (y - 14.1) * (y - 14.1) + (z - 24.4) * (z - 24.4);
                double v = 0.5 * exp(-a / 3.0) + 0.4 * exp(-b / 150.0) + 0.004 * z + 0.05 * test_rand(&seed);
                g[((size_t)z * N + y) * N + x] = (float)(v > 1.0 ? 1.0 : v);
            }
    void *buf = malloc(sizeof(float) * N * N * N);
    int wide = volume_mip_set_simd(1), cases = 0;
    for (int t = 0; t < 5; t++)
        for (int brick = 0; brick < 2; brick++) {
            for (size_t i = 0; i < (size_t)N * N * N; i++) {
                double v = scale[t] * g[i] + shift[t];
                switch (types[t]) {
                case RTRT_VOXEL_U8: ((uint8_t *)buf)[i] = (uint8_t)lrint(v); break;
                case RTRT_VOXEL_I8: ((int8_t *)buf)[i] = (int8_t)lrint(v); break;
                case RTRT_VOXEL_U16: ((uint16_t *)buf)[i] = (uint16_t)lrint(v); break;
                case RTRT_VOXEL_I16: ((int16_t *)buf)[i] = (int16_t)lrint(v); break;
                default: ((float *)buf)[i] = (float)v; break;
                }
            }
            rtrt_volume_desc d = {{N, N, N}, types[t], {1, 1, 1}, 0, !brick, 0};
            rtrt_volume_style st;
            memset(&st, 0, sizeof st);
            st.mode = RTRT_VOLUME_MIP;
            st.window_lo = (float)shift[t];
            st.window_hi = (float)(shift[t] + scale[t]);
            if (t == 2 && brick) { /* and a clip box */
                st.clip_enabled = 1;
                st.clip_lo = (rtrt_vec3){3.5f, 2.25f, 5.0f};
                st.clip_hi = (rtrt_vec3){30.0f, 33.7f, 29.5f};
            }
            vol_scene vs = make_scene(&d, buf, &st);
            char name[32];
            snprintf(name, sizeof name, "%s %s%s", names[t], brick ? "bricked" : "x-fastest",
                     st.clip_enabled ? " clipped" : "");
            mip_simd_rays(&vs, st, 150, v3(18, 18, 18), 50.0f, N, name);
            cases++;
            if (t == 3 && brick) {
                /* true = -1.5 stored + 40: the MIP of the smallest stored values */
                CHECK(rtrt_volume_set_value_scale(vs.ctx, vs.vol, -1.5f, 40.0f) == RTRT_OK, "value scale");
                rtrt_scene_commit(vs.scene);
                st.window_lo = (float)(40.0 - 1.5 * (shift[t] + scale[t]));
                st.window_hi = (float)(40.0 - 1.5 * shift[t]);
                mip_simd_rays(&vs, st, 150, v3(18, 18, 18), 50.0f, N, "i16 bricked, negative scale");
                cases++;
            }
            free_scene(&vs);
        }
    /* 32^3 u8 in bricks: 32 KiB exactly, the last voxel its last byte */
    for (size_t i = 0; i < (size_t)M * M * M; i++) {
        size_t x = i % M, y = i / M % M, z = i / M / M;
        ((uint8_t *)buf)[i] = (uint8_t)lrint(250.0 * g[(z * N + y) * N + x]);
    }
    rtrt_volume_desc d = {{M, M, M}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_MIP;
    st.window_hi = 250;
    vol_scene vs = make_scene(&d, buf, &st);
    CHECK(vs.vol->data_bytes == (size_t)M * M * M, "the 32^3 volume takes %zu bytes", vs.vol->data_bytes);
    mip_simd_rays(&vs, st, 150, v3(16, 16, 16), 45.0f, M, "u8 32^3, storage's end");
    cases++;
    free_scene(&vs);
    free(buf);
    free(g);
    /* the MRI's image at step 1 */
    enum { S = 96 };
    volume_mip_set_simd(1);
    uint8_t *a = mip_image(2, 1.0f, S);
    volume_mip_set_simd(0);
    uint8_t *b = mip_image(2, 1.0f, S);
    volume_mip_set_simd(1);
    if (a && b) {
        int lit = 0;
        for (int i = 0; i < S * S; i++) lit += a[4 * i] > 60;
        CHECK(lit > 1000, "only %d bright pixels in the MRI's sampled MIP: the head is missing", lit);
        CHECK(memcmp(a, b, (size_t)S * S * 4) == 0, "the MRI's sampled MIP: the 8-wide and scalar images differ");
    }
    free(a);
    free(b);
    printf("  8-wide sampled MIP %s: %d volumes x 450 rays and the MRI's image identical to the scalar march\n",
           wide ? "(AVX2)" : "not on this CPU, both scalar", cases);
}


/* The exact MIP's 8-wide pass 2 (volume_mip8.c: the cell walk in a vector,
 * the cell bounds 8 at a time, the first pass's samples) must give the
 * plain walk's value and place bit for bit, and the scalar passes' too: on
 * each voxel type the gathers read, bricked and x-fastest, under a negative
 * value scale and a clip box, with the full window and one that stops
 * early, on random rays and on rays along cell edges and faces and through
 * cell corners (the walks' ties), and on a volume whose last voxel is its
 * storage's last byte. */
static int mip_exact_rays(const vol_scene *vs, const rtrt_volume_style *st0, int nx, int *lit, int *traced)
{
    unsigned seed = 77;
    int differ = 0;
    float c = 0.5f * (float)(nx - 1);
    for (int i = 0; i < 400; i++) {
        vec3 o, dir;
        int kind = i % 8;
        /* grid lines inside the box: on its outer faces the scene's box test
         * (not MIP) decides, with its own rule */
        float a = (float)(1 + (int)(test_rand(&seed) * (nx - 3))), b = (float)(1 + (int)(test_rand(&seed) * (nx - 3)));
        if (kind == 0) { /* along a cell edge: x and y on the grid */
            o = v3(a, b, -4.0f), dir = v3(0, 0, 1);
        } else if (kind == 1) { /* in a face: y on the grid */
            o = v3(a + 0.37f, -4.0f, b), dir = v3(0, 1, 0);
        } else if (kind == 2) { /* through cell corners */
            o = v3(a - 20.0f, -20.0f, -20.0f), dir = v3(1, 1, 1);
        } else if (kind == 3) { /* in a grid plane, slanted */
            o = v3(a, -5.0f, -5.0f), dir = v3(0, 1, 0.7f);
        } else { /* anywhere, from anywhere */
            o = v3_add(v3(c, c, c), v3_scale(rand_dir(&seed), 1.5f * (float)nx));
            vec3 target = v3((nx - 1) * (float)test_rand(&seed), (nx - 1) * (float)test_rand(&seed),
                             (nx - 1) * (float)test_rand(&seed));
            dir = v3_sub(target, o);
        }
        rtrt_volume_style st = *st0;
        if (i % 3 == 2) st.window_hi = st.window_lo + 0.6f * (st.window_hi - st.window_lo); /* stops early */
        hit h, g;
        volume_mip_set_simd(1);
        int bad = mip_compare(vs, &st, o, dir, &h);
        volume_mip_set_simd(0);
        int fs = trace(vs, &st, o, dir, &g);
        volume_mip_set_simd(1);
        int fa = trace(vs, &st, o, dir, &h);
        bad |= fa != fs || (fa && (h.u != g.u || h.t != g.t));
        if (bad && differ < 3)
            printf("  ray %d (kind %d): 8-wide %d %.9g at %.9g, scalar %d %.9g at %.9g\n", i, kind, fa, h.u, h.t, fs, g.u, g.t);
        differ += bad;
        *traced += fa;
        *lit += fa && h.u > st.window_lo + 0.3f * (st.window_hi - st.window_lo);
    }
    return differ;
}

static void test_mip_exact_simd(void)
{
    enum { N = 37, M = 32 };
    static const rtrt_voxel_type types[5] = {RTRT_VOXEL_U8, RTRT_VOXEL_I8, RTRT_VOXEL_U16, RTRT_VOXEL_I16, RTRT_VOXEL_F32};
    static const char *names[5] = {"u8", "i8", "u16", "i16", "f32"};
    static const double scale[5] = {250, 250, 60000, 60000, 1000}, shift[5] = {0, -125, 0, -30000, -300};
    /* peaks on a ramp in noise: the noise's blocks are culled, the peaks not */
    float *g = malloc(sizeof(float) * N * N * N);
    unsigned seed = 6;
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                double a = (x - 12.3) * (x - 12.3) + (y - 21.6) * (y - 21.6) + (z - 14.2) * (z - 14.2);
                double b = (x - 26.7) * (x - 26.7) + (y - 13.1) * (y - 13.1) + (z - 25.4) * (z - 25.4);
                double v = 0.5 * exp(-a / 4.0) + 0.35 * exp(-b / 120.0) + 0.004 * z + 0.15 * test_rand(&seed);
                g[((size_t)z * N + y) * N + x] = (float)(v > 1.0 ? 1.0 : v);
            }
    void *buf = malloc(sizeof(float) * N * N * N);
    int wide = volume_mip_set_simd(1), cases = 0, rays = 0;
    for (int t = 0; t < 5; t++)
        for (int brick = 0; brick < 2; brick++) {
            for (size_t i = 0; i < (size_t)N * N * N; i++) {
                double v = scale[t] * g[i] + shift[t];
                switch (types[t]) {
                case RTRT_VOXEL_U8: ((uint8_t *)buf)[i] = (uint8_t)lrint(v); break;
                case RTRT_VOXEL_I8: ((int8_t *)buf)[i] = (int8_t)lrint(v); break;
                case RTRT_VOXEL_U16: ((uint16_t *)buf)[i] = (uint16_t)lrint(v); break;
                case RTRT_VOXEL_I16: ((int16_t *)buf)[i] = (int16_t)lrint(v); break;
                default: ((float *)buf)[i] = (float)v; break;
                }
            }
            rtrt_volume_desc d = {{N, N, N}, types[t], {1, 1, 1}, 0, !brick, 0};
            rtrt_volume_style st;
            memset(&st, 0, sizeof st);
            st.mode = RTRT_VOLUME_MIP;
            st.window_lo = (float)shift[t];
            st.window_hi = (float)(shift[t] + scale[t]);
            if (t == 0 && !brick) { /* and a clip box */
                st.clip_enabled = 1;
                st.clip_lo = (rtrt_vec3){2.5f, 3.0f, 4.25f};
                st.clip_hi = (rtrt_vec3){31.0f, 30.5f, 33.0f};
            }
            vol_scene vs = make_scene(&d, buf, &st);
            int lit = 0, traced = 0, differ = mip_exact_rays(&vs, &st, N, &lit, &traced);
            CHECK(differ == 0, "%s %s: the 8-wide exact MIP differs from the plain walk or the scalar passes on %d rays",
                  names[t], brick ? "bricked" : "x-fastest", differ);
            CHECK(traced > 300 && lit > traced / 5, "%s: %d of %d rays lit: no structure", names[t], lit, traced);
            rays += traced, cases++;
            if (t == 3 && brick) {
                /* true = -1.5 stored + 40: the MIP of the smallest stored values */
                CHECK(rtrt_volume_set_value_scale(vs.ctx, vs.vol, -1.5f, 40.0f) == RTRT_OK, "value scale");
                rtrt_scene_commit(vs.scene);
                st.window_lo = (float)(40.0 - 1.5 * (shift[t] + scale[t]));
                st.window_hi = (float)(40.0 - 1.5 * shift[t]);
                lit = traced = 0;
                differ = mip_exact_rays(&vs, &st, N, &lit, &traced);
                CHECK(differ == 0, "i16 negative scale: the 8-wide exact MIP differs on %d rays", differ);
                CHECK(traced > 300 && lit > 0, "i16 negative scale: %d of %d rays lit", lit, traced);
                rays += traced, cases++;
            }
            free_scene(&vs);
        }
    /* 32^3 u8 in bricks: the last voxel is the storage's last byte */
    for (size_t i = 0; i < (size_t)M * M * M; i++) {
        size_t x = i % M, y = i / M % M, z = i / M / M;
        ((uint8_t *)buf)[i] = (uint8_t)lrint(250.0 * g[(z * N + y) * N + x]);
    }
    rtrt_volume_desc d = {{M, M, M}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_MIP;
    st.window_hi = 250;
    vol_scene vs = make_scene(&d, buf, &st);
    int lit = 0, traced = 0, differ = mip_exact_rays(&vs, &st, M, &lit, &traced);
    CHECK(differ == 0 && traced > 300, "u8 32^3: the 8-wide exact MIP differs on %d of %d rays", differ, traced);
    rays += traced, cases++;
    free_scene(&vs);
    free(buf);
    free(g);
    printf("  8-wide exact MIP %s: %d volumes, %d rays compared with the plain walk and the scalar passes\n",
           wide ? "(AVX2)" : "not on this CPU, both scalar", cases, rays);
}

/* ---- pixels culled from the macrocells (render/tile_cull.c) ----
 * A frame's pixels that tile_cull_build finds unable to hit take the miss
 * colour without a ray; that is only right if the single-ray walk finds no
 * hit for any ray of theirs. On the MRI, for isovalue cases (one, three,
 * a clip box, two; and two on the MRI placed obliquely with a negative
 * value scale: mri_scene_placed) and views from far off, from near a corner of the box
 * (grazing rays), from across the faces and from inside the volume:
 * each culled pixel's rays at its centre and four corners (any jitter lies
 * between) through scene_intersect find nothing; the culling must cull (a
 * test that culls nothing could not fail) and leave hits; each traced
 * pixel's five rays started at its block's cull.start (tile_kernel_render's
 * start) hit as from the eye, bit for bit, and most that hit start past
 * the eye; a map kept from the frame before (the same camera and styles)
 * equals a fresh build, and a new isovalue or camera rebuilds it; and a
 * frame with culling equals one without, byte for byte. */
static void tile_cull_on(int on) { tile_cull_set(on); }

/* The MRI placed obliquely (30 degrees about z and 20 about x round its
 * centre, voxels 1.1 x 0.9 x 1.3) with true value = -2 stored + 300: the
 * culling's voxel maps and stored isovalues against the walk's. */
static vol_scene mri_scene_placed(const rtrt_volume_style *st)
{
    vol_scene vs = mri_load();
    if (!vs.ctx) return vs;
    double cz = cos(30 * M_PI / 180), sz = sin(30 * M_PI / 180), cx = cos(20 * M_PI / 180), sx = sin(20 * M_PI / 180);
    double R[3][3] = {{cz, -sz * cx, sz * sx}, {sz, cz * cx, -cz * sx}, {0, sx, cx}}, sc[3] = {1.1, 0.9, 1.3};
    double c[3] = {128, 128, 54}, m[16] = {0};
    for (int i = 0; i < 3; i++) {
        m[4 * i + 3] = c[i];
        for (int j = 0; j < 3; j++) {
            m[4 * i + j] = R[i][j] * sc[j];
            m[4 * i + 3] -= R[i][j] * sc[j] * c[j];
        }
    }
    m[15] = 1;
    CHECK(rtrt_volume_set_transform(vs.ctx, vs.vol, m, RTRT_WORLD_RAS) == RTRT_OK, "%s",
          rtrt_context_last_error(vs.ctx));
    CHECK(rtrt_volume_set_value_scale(vs.ctx, vs.vol, -2.0f, 300.0f) == RTRT_OK, "%s",
          rtrt_context_last_error(vs.ctx));
    rtrt_scene_create(vs.ctx, &vs.scene);
    uint32_t id;
    rtrt_scene_add_volume(vs.scene, vs.vol, (rtrt_vec3){0, 0, 0}, st, &id);
    rtrt_scene_commit(vs.scene);
    return vs;
}

/* Frame f's cull map into kept (built on the map it holds, with pool or
 * not) and into a fresh frame state (on this thread): fresh is the caller's
 * to free. */
static void cull_pair(vol_scene *vs, const rtrt_frame_desc *f, int w, int h, frame_state *kept, struct pool *pool,
                      frame_state *fresh)
{
    CHECK(frame_state_init(fresh, 1) == 0, "frame state");
    CHECK(frame_state_build(kept, vs->ctx, vs->scene, f, w, h) == RTRT_OK &&
              frame_state_build(fresh, vs->ctx, vs->scene, f, w, h) == RTRT_OK,
          "build");
    tile_cull_build(kept, vs->scene, pool);
    tile_cull_build(fresh, vs->scene, NULL);
}

static void test_tile_cull(void)
{
    rtrt_volume_style st = iso_ab_style(0);
    vol_scene vs = mri_scene(&st);
    if (!vs.scene) return;
    vol_scene placed = mri_scene_placed(&st);
    if (!placed.scene) {
        free_scene(&vs);
        return;
    }
    enum { W = 83, H = 61 };
    static const rtrt_vec3 eyes[][2] = {
        {{300, -120, 330}, {128, 128, 54}}, {{-200, 140, 54}, {128, 128, 54}}, {{128, 100, 400}, {128, 128, 54}},
        {{128, -300, 30}, {128, 128, 54}},  {{600, 600, -200}, {128, 128, 54}}, {{262, -4, 112}, {250, 10, 100}},
        {{100, 120, 50}, {128, 128, 60}},   {{255.5f, 128, 54}, {0, 128, 54}}};
    static const float jit[5][2] = {{0.5f, 0.5f}, {0.0f, 0.0f}, {0.9999f, 0.0f}, {0.0f, 0.9999f}, {0.9999f, 0.9999f}};
    static const int cases[] = {0, 1, 3, 5, 6};
    int bad = 0, culled = 0, hits = 0, built = 0, views = 0, late = 0, started = 0;
    for (int ci = 0; ci < 5; ci++) {
        /* case 6: the placed MRI at true isovalues -2 * (50.5, 90.5) + 300 */
        vol_scene *sc = cases[ci] == 6 ? &placed : &vs;
        st = cases[ci] == 6 ? iso_style(2, (const float[]){199.0f, 119.0f}) : iso_ab_style(cases[ci]);
        rtrt_scene_set_volume_style(sc->scene, 0, &st);
        rtrt_scene_commit(sc->scene);
        for (size_t e = 0; e < sizeof eyes / sizeof eyes[0]; e++) {
            frame_state fs;
            CHECK(frame_state_init(&fs, 1) == 0, "frame state");
            rtrt_frame_desc f = {{eyes[e][0], eyes[e][1], {0, 0, 1}, 40}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
            CHECK(frame_state_build(&fs, sc->ctx, sc->scene, &f, W, H) == RTRT_OK, "build: %s",
                  rtrt_context_last_error(sc->ctx));
            tile_cull_build(&fs, sc->scene, NULL);
            views++;
            built += fs.cull.on;
            trace_ctx tc = {sc->scene, fs.styles, 0};
            int tiles_x = (W + TILE_W - 1) / TILE_W;
            for (int y = 0; y < H; y++)
                for (int x = 0; x < W; x++) {
                    int tile = (y / TILE_H) * tiles_x + x / TILE_W, b = (x % TILE_W) / TILE_CULL_BW;
                    int cut = fs.cull.on && !tile_cull_live(&fs, (uint32_t)tile, x % TILE_W, y % TILE_H);
                    culled += cut;
                    for (int j = 0; j < (cut ? 5 : 1); j++) {
                        float px = (float)x + jit[j][0], py = (float)y + jit[j][1];
                        ray r = ray_make(camera_origin(&fs.cam, px, py), camera_dir(&fs.cam, px, py), 0.0f, INFINITY);
                        hit h;
                        int found = scene_intersect(&tc, &r, &h);
                        if (cut && found && bad++ < 3)
                            printf("  case %d view %zu: culled pixel (%d, %d) + (%g, %g) hits at t %g\n", cases[ci], e, x,
                                   y, px - x, py - y, h.t);
                        hits += !cut && found;
                    }
                    /* a traced pixel's rays start at the block's cull.start: the same hits as from the eye */
                    for (int j = 0; fs.cull.on && !cut && j < 5; j++) {
                        float px = (float)x + jit[j][0], py = (float)y + jit[j][1], t0 = fs.cull.start[tile * TILE_CULL_BLOCKS + b];
                        ray r = ray_make(camera_origin(&fs.cam, px, py), camera_dir(&fs.cam, px, py), 0.0f, INFINITY);
                        ray q = ray_make(camera_origin(&fs.cam, px, py), camera_dir(&fs.cam, px, py), t0, INFINITY);
                        hit h, g;
                        memset(&h, 0, sizeof h);
                        memset(&g, 0, sizeof g);
                        int fr = scene_intersect(&tc, &r, &h), fq = scene_intersect(&tc, &q, &g);
                        started += t0 > 0.0f && fr;
                        if ((fr != fq || (fr && (memcmp(&h.t, &g.t, sizeof h.t) || memcmp(&h.n, &g.n, sizeof h.n)))) &&
                            late++ < 3)
                            printf("  case %d view %zu: pixel (%d, %d) + (%g, %g) from t %g: hit %d at %.9g, from 0: %d at %.9g\n",
                                   cases[ci], e, x, y, px - x, py - y, t0, fq, g.t, fr, h.t);
                    }
                }
            frame_state_free(&fs);
        }
    }
    printf("  %d of %d views culled, %d pixels culled (x5 rays), %d traced pixels hit, %d rays hit from their start\n",
           built, views, culled, hits, started);
    CHECK(bad == 0, "%d rays of culled pixels hit", bad);
    CHECK(late == 0, "%d rays started at their cull.start hit otherwise than from the eye", late);
    CHECK(started > 50000, "only %d rays that hit started past the eye", started);
    CHECK(built >= views - 5, "culling built in only %d of %d views", built, views);
    CHECK(culled > 20000 && hits > 20000, "culled %d, hits %d: the views must both cull and hit", culled, hits);
    /* a map kept from the frame before must be the one a fresh build makes:
     * the same view again (kept), then a new isovalue, then a new camera */
    int kept_bad = 0;
    st = iso_ab_style(0);
    rtrt_scene_set_volume_style(vs.scene, 0, &st);
    rtrt_scene_commit(vs.scene);
    frame_state kept;
    CHECK(frame_state_init(&kept, 1) == 0, "frame state");
    for (int step = 0; step < 4; step++) {
        rtrt_frame_desc f = {{eyes[step < 3 ? 0 : 2][0], eyes[0][1], {0, 0, 1}, 40}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
        if (step == 2) {
            st = iso_ab_style(1);
            rtrt_scene_set_volume_style(vs.scene, 0, &st);
            rtrt_scene_commit(vs.scene);
        }
        frame_state fresh;
        cull_pair(&vs, &f, W, H, &kept, step % 2 ? vs.ctx->pool : NULL, &fresh); /* the workers' map is the one thread's */
        size_t n = (size_t)((W + TILE_W - 1) / TILE_W) * ((H + TILE_H - 1) / TILE_H);
        kept_bad += kept.cull.on != fresh.cull.on || !fresh.cull.on || memcmp(kept.cull.bits, fresh.cull.bits, 2 * n * sizeof *kept.cull.bits) ||
                    memcmp(kept.cull.start, fresh.cull.start, n * TILE_CULL_BLOCKS * sizeof(float));
        frame_state_free(&fresh);
    }
    /* a moving isovalue: the map is built wider than the isovalue (a
     * superset of a fresh build's marks, starts no later), kept while the
     * isovalue stays inside, and made exact again once it stops */
    static const float drag[5] = {50.5f, 51.0f, 51.5f, 51.5f, 51.5f};
    int drag_bad = 0;
    for (int step = 0; step < 5; step++) {
        rtrt_frame_desc f = {{eyes[0][0], eyes[0][1], {0, 0, 1}, 40}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
        st = iso_style(1, &drag[step]);
        rtrt_scene_set_volume_style(vs.scene, 0, &st);
        rtrt_scene_commit(vs.scene);
        frame_state fresh;
        cull_pair(&vs, &f, W, H, &kept, step % 2 ? vs.ctx->pool : NULL, &fresh);
        size_t n = (size_t)((W + TILE_W - 1) / TILE_W) * ((H + TILE_H - 1) / TILE_H);
        int wide = kept.cull.wide, want_wide = step == 1 || step == 2, sub = kept.cull.on && fresh.cull.on;
        for (size_t k = 0; sub && k < 2 * n; k++) sub = (fresh.cull.bits[k] & ~kept.cull.bits[k]) == 0;
        for (size_t k = 0; sub && k < n * TILE_CULL_BLOCKS; k++) sub = kept.cull.start[k] <= fresh.cull.start[k];
        int equal = memcmp(kept.cull.bits, fresh.cull.bits, 2 * n * sizeof *kept.cull.bits) == 0 &&
                    memcmp(kept.cull.start, fresh.cull.start, n * TILE_CULL_BLOCKS * sizeof(float)) == 0;
        if (!sub || wide != want_wide || (!want_wide && !equal)) {
            drag_bad++;
            printf("  drag step %d (isovalue %g): superset %d, wide %d (want %d), equal %d\n", step, drag[step], sub, wide,
                   want_wide, equal);
        }
        frame_state_free(&fresh);
    }
    frame_state_free(&kept);
    CHECK(kept_bad == 0, "%d of 4 maps kept from the frame before differ from a fresh build", kept_bad);
    CHECK(drag_bad == 0, "%d of 5 maps of a moving isovalue are not a fresh build's superset (exact once it stops)", drag_bad);
    iso_ab_frames(&vs, tile_cull_on, "culled and unculled frames");
    free_scene(&placed);
    free_scene(&vs);
}

/* ---- isosurface cell masks (volume/volume_cellmask.c) ----
 * With masks the walk tests a cell's bit in its level-0 block's mask for
 * the frame's isovalues, not its corners' range; the same cells reach the
 * exact tests, so every ray must hit and be occluded bit for bit as
 * without: iso_ab's cases on the MRI in turn (one, three, translucent,
 * clipped, no macrocells, two isovalues: each change of isovalue starts a
 * new generation of the same masks, so a stale mask would show), rays and
 * whole frames; an isovalue moving by half a level (masks widened round
 * it, kept while it stays inside, exact again once it stops); then two
 * small volumes whose dims are no multiple of 4
 * (the blocks at the far faces): f32 with NaN and infinite voxels beside
 * the surface (the masks' exact corner order) and i16 below zero. The
 * masks must be used: blocks filled this generation are counted. */
static const rtrt_scene *cm_scene;
static void cellmask_on(int on)
{
    volume_cellmask_enable(on);
    if (on) volume_cellmask_prepare(&cm_test, &cm_scene->volumes[0], &cm_scene->volumes[0].style);
    cm_use = on;
}

/* cm_test as it is (prepared once a step, as a frame prepares it) */
static void cellmask_use(int on) { cm_use = on; }

static size_t cellmask_filled(void)
{
    size_t n = 0;
    for (size_t b = 0; cm_test && cm_test->gen && b < cm_test->blocks; b++) n += cm_test->e[b].gen == cm_test->gen;
    return n;
}

/* A ball of radius 6.3 (value 100 - 10 r) in an nx x ny x nz volume of
 * type t, with NaN and infinite voxels in a shell just outside it when
 * holes; rays at it with and without masks. */
static void cellmask_ball(rtrt_voxel_type t, int nx, int ny, int nz, int holes)
{
    size_t n = (size_t)nx * ny * nz;
    float *f = malloc(n * sizeof *f);
    int16_t *s = malloc(n * sizeof *s);
    unsigned seed = 17;
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                size_t i = ((size_t)z * ny + y) * nx + x;
                float dx = x - 0.5f * nx, dy = y - 0.4f * ny, dz = z - 0.55f * nz, r = sqrtf(dx * dx + dy * dy + dz * dz);
                f[i] = 100.0f - 10.0f * r;
                s[i] = (int16_t)lrintf(f[i] * 7.0f);
                double k = test_rand(&seed);
                if (holes && r > 7.5f && r < 9.0f && k < 0.3) f[i] = k < 0.1 ? NAN : k < 0.2 ? INFINITY : -INFINITY;
            }
    rtrt_volume_desc d = {{nx, ny, nz}, t, {1, 1, 1}, 0, 0, 0};
    float iso = t == RTRT_VOXEL_I16 ? 190.5f : 37.0f;
    rtrt_volume_style st = iso_style(1, &iso);
    vol_scene vs = make_scene(&d, t == RTRT_VOXEL_I16 ? (const void *)s : (const void *)f, &st);
    cm_scene = vs.scene;
    cellmask_on(1); /* a first isovalue: a jump, no masks yet */
    cellmask_on(1); /* the same again: exact masks */
    CHECK(cm_test != NULL && cm_test->iso_n == 1 && cm_test->gen == 1, "no masks for an isosurface style");
    int hits = 0, occl = 0, differ = 0;
    vec3 c = v3(0.5f * nx, 0.4f * ny, 0.55f * nz);
    for (int i = 0; i < 600; i++) {
        vec3 o = v3_add(c, v3_scale(rand_dir(&seed), i % 3 ? 40.0f : 3.0f));
        vec3 target = v3_add(c, v3(8 * ((float)test_rand(&seed) - 0.5f), 8 * ((float)test_rand(&seed) - 0.5f), 0));
        vec3 dir = v3_norm(v3_sub(target, o));
        hit a, b;
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        trace_ctx tc = {vs.scene, &st, 0};
        ray sr = ray_make(o, dir, 0.0f, 60.0f);
        cm_use = 1;
        tc.cellmasks = &cm_test;
        int fa = trace(&vs, &st, o, dir, &a), oa = scene_occluded(&tc, &sr, NULL);
        cm_use = 0;
        tc.cellmasks = NULL;
        int fb = trace(&vs, &st, o, dir, &b), ob = scene_occluded(&tc, &sr, NULL);
        hits += fa;
        occl += oa;
        differ += fa != fb || oa != ob || (fa && (memcmp(&a.t, &b.t, sizeof a.t) || memcmp(&a.n, &b.n, sizeof a.n)));
    }
    printf("  %s %dx%dx%d%s: %d hits, %d occluded, %zu blocks masked\n", t == RTRT_VOXEL_I16 ? "i16" : "f32", nx, ny, nz,
           holes ? " with NaN and inf" : "", hits, occl, cellmask_filled());
    CHECK(differ == 0, "%d of 600 rays differ with cell masks", differ);
    CHECK(hits > 300 && occl > 300 && cellmask_filled() > 8, "hits %d, occluded %d, %zu blocks masked", hits, occl,
          cellmask_filled());
    volume_cellmask_free(cm_test);
    cm_test = NULL;
    free_scene(&vs);
    free(f);
    free(s);
}

static void test_cellmask(void)
{
    rtrt_volume_style st = iso_ab_style(0);
    vol_scene vs = mri_scene(&st);
    if (!vs.scene) return;
    cm_scene = vs.scene;
    for (int k = 0; k < ISO_AB_CASES; k++) {
        st = iso_ab_style(k);
        rtrt_scene_set_volume_style(vs.scene, 0, &st);
        rtrt_scene_commit(vs.scene);
        uint32_t was = cm_test ? cm_test->gen : 0;
        /* case 4 walks every cell (no macrocells: no masks); the others each
         * jump to other isovalues: no masks for that frame, then, as they
         * stay, exact ones, a new generation, none of it filled yet */
        cellmask_on(1);
        if (k != 4) CHECK(cm_test && cm_test->iso_n == 0, "case %d: masks kept across a jump of the isovalues", k);
        cellmask_on(1);
        uint32_t gen = cm_test ? cm_test->gen : 0;
        if (k != 4) CHECK(gen == was + 1 && cellmask_filled() == 0 && !cm_test->wide,
                          "case %d: generation %u after %u, %zu blocks already filled", k, (unsigned)gen, (unsigned)was,
                          cellmask_filled());
        for (int ortho = 0; ortho < 2; ortho++) {
            int hits, occl, differ = iso_rays_differ(&vs, &st, 70 + k + 10 * ortho, ortho, cellmask_on, &hits, &occl);
            CHECK(differ == 0, "case %d%s: %d of 1500 rays differ with cell masks", k, ortho ? " (parallel rays)" : "",
                  differ);
            CHECK(hits > 300 && occl > 300, "case %d: only %d hits, %d occluded", k, hits, occl);
        }
        printf("  case %d: generation %u, %zu blocks masked\n", k, (unsigned)gen, cellmask_filled());
        if (k != 4) CHECK(cellmask_filled() > 200, "case %d: the rays filled only %zu masks", k, cellmask_filled());
        iso_ab_frame(&vs, &st, k, cellmask_on, "frames with and without cell masks");
    }
    /* a moving isovalue: masks widened round it (a new generation), kept
     * while it moves inside them (the same generation, rays still exact),
     * made exact again once it stays (a new one) */
    uint32_t g0 = 0;
    /* 51: a jump from two isovalues (no masks); 51.5: half a level on
     * (wide masks); 52: inside them (kept); 52 again: staying (exact) */
    static const float moving[4] = {51.0f, 51.5f, 52.0f, 52.0f};
    for (int k = 0; k < 4; k++) {
        st = iso_style(1, &moving[k]);
        rtrt_scene_set_volume_style(vs.scene, 0, &st);
        rtrt_scene_commit(vs.scene);
        cellmask_on(1);
        uint32_t gen = cm_test ? cm_test->gen : 0;
        int on = cm_test && cm_test->iso_n == 1, wide = on && cm_test->wide;
        if (k == 1) g0 = gen;
        int want_on = k > 0, want_gen = k < 3 ? (int)g0 : (int)g0 + 1, want_wide = k == 1 || k == 2;
        CHECK(on == want_on && (!on || ((int)gen == want_gen && wide == want_wide)),
              "moving isovalue step %d: masks %d (want %d), generation %u (want %d), wide %d (want %d)", k, on, want_on,
              (unsigned)gen, want_gen, wide, want_wide);
        int hits, occl, differ = iso_rays_differ(&vs, &st, 90 + k, 0, cellmask_use, &hits, &occl);
        CHECK(differ == 0 && hits > 300, "moving isovalue step %d: %d of 1500 rays differ with cell masks (%d hits)", k,
              differ, hits);
    }
    cm_use = 0;
    volume_cellmask_enable(1);
    volume_cellmask_free(cm_test);
    cm_test = NULL;
    free_scene(&vs);
    cellmask_ball(RTRT_VOXEL_F32, 23, 19, 17, 1);
    cellmask_ball(RTRT_VOXEL_I16, 21, 26, 15, 0);
}

TEST_MAIN({"sphere", test_sphere}, {"ramp", test_ramp}, {"macrocells", test_macrocells}, {"mri", test_mri},
          {"mip", test_mip}, {"mip_culling", test_mip_culling}, {"bricking_clip", test_bricking_and_clip}, {"render", test_render_volume},
          {"in_scene", test_in_scene}, {"non_finite", test_non_finite}, {"mip_step", test_mip_step}, {"iso_simd", test_iso_simd},
          {"mip_simd", test_mip_simd}, {"mip_exact_simd", test_mip_exact_simd}, {"tile_cull", test_tile_cull}, {"cellmask", test_cellmask})

/* test_medical.c — volumes as scans come: true values (a value scale under
 * isovalues, MIP windows and the value range), true orientation (a
 * voxel-to-world matrix: flipped, permuted and oblique placements), time
 * series (4-D NIfTI and NRRD), the wider voxel types, NIfTI-2, and DICOM
 * series (made by tests/make_dicom.py with pydicom). */
#include <math.h>
#include <nifti2_io.h>
#include <teem/nrrd.h>
#include <unistd.h>
#include <zlib.h>

static int text_has_suffix_(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && strcmp(s + n - m, suf) == 0;
}

#include "../src/volume/volume.h"
#include "check.h"

enum { NX = 20, NY = 16, NZ = 12, W = 72, H = 60 };

/* An asymmetric pair of blobs, 0..~220: a flip or a swap of axes shows. */
static double blob(double x, double y, double z)
{
    double a = exp(-(pow((x - 7.3) / 4.0, 2) + pow((y - 6.1) / 3.5, 2) + pow((z - 5.2) / 3.0, 2)));
    double b = exp(-(pow((x - 13.8) / 2.5, 2) + pow((y - 9.4) / 2.2, 2) + pow((z - 6.6) / 2.0, 2)));
    return 160 * a + 110 * b;
}

static int16_t *blob_i16(void)
{
    int16_t *d = malloc(sizeof *d * NX * NY * NZ);
    for (int z = 0; z < NZ; z++)
        for (int y = 0; y < NY; y++)
            for (int x = 0; x < NX; x++) d[(z * NY + y) * NX + x] = (int16_t)lround(blob(x, y, z));
    return d;
}

static rtrt_context *make_ctx(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    return ctx;
}

static rtrt_volume_style iso_style(const rtrt_volume *v, float iso)
{
    rtrt_volume_style st = rtrt_volume_style_default(v);
    st.mode = RTRT_VOLUME_ISOSURFACE;
    st.iso_count = 1;
    st.iso[0] = iso;
    return st;
}

static rtrt_volume_style mip_style(const rtrt_volume *v, float lo, float hi)
{
    rtrt_volume_style st = rtrt_volume_style_default(v);
    st.mode = RTRT_VOLUME_MIP;
    st.window_lo = lo;
    st.window_hi = hi;
    return st;
}

/* One image of v placed at origin in style st, seen by cam (with a light);
 * aovs: also the depth (and normal) images. */
static uint8_t *render(rtrt_context *ctx, const rtrt_volume *v, rtrt_vec3 origin, const rtrt_volume_style *st,
                       rtrt_camera cam, float *depth, float *normal)
{
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t id;
    CHECK(rtrt_scene_add_volume(s, v, origin, st, &id) == RTRT_OK, "add volume: %s", rtrt_context_last_error(ctx));
    rtrt_light l = {RTRT_LIGHT_DIRECTIONAL, {0, 0, 0}, {-0.3f, -0.5f, -1.0f}, {0.9f, 0.9f, 0.9f}};
    rtrt_scene_add_light(s, &l);
    rtrt_scene_commit(s);
    rtrt_renderer *r;
    rtrt_renderer_create(ctx, s, W, H, &r);
    rtrt_frame_desc f = {cam, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, (depth ? RTRT_AOV_DEPTH : 0) | (normal ? RTRT_AOV_NORMAL : 0), 0};
    CHECK(rtrt_render_frame(r, &f) == RTRT_OK, "render: %s", rtrt_context_last_error(ctx));
    uint8_t *img = malloc(W * H * 4);
    rtrt_renderer_read_rgba(r, img);
    if (depth) rtrt_renderer_read_aov(r, RTRT_AOV_DEPTH, depth);
    if (normal) rtrt_renderer_read_aov(r, RTRT_AOV_NORMAL, normal);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    return img;
}

/* Pixels that differ, and the largest channel difference. */
static int image_diff(const uint8_t *a, const uint8_t *b, int *maxd)
{
    int n = 0;
    *maxd = 0;
    for (int i = 0; i < W * H; i++) {
        int d = 0;
        for (int c = 0; c < 3; c++) {
            int e = abs((int)a[4 * i + c] - (int)b[4 * i + c]);
            d = e > d ? e : d;
        }
        n += d > 0;
        *maxd = d > *maxd ? d : *maxd;
    }
    return n;
}

/* Pixels brighter than the background: the image is not empty. */
static int lit_pixels(const uint8_t *img)
{
    int n = 0;
    for (int i = 0; i < W * H; i++) n += img[4 * i] > 90 || img[4 * i + 1] > 90;
    return n;
}

static const rtrt_camera cam_front = {{4.5f, -14.0f, 22.0f}, {4.75f, 5.6f, 5.5f}, {0, 1, 0}, 40};

/* A NIfTI-2 file written field by field (nifti2.h's header): the library's
 * own writer leaves the header out of a single .nii file of that version. */
static void write_nifti2(const char *path, int dt, const int64_t dims[8], const void *data, size_t bytes, double slope,
                         double inter, const double *sform)
{
    nifti_2_header h;
    memset(&h, 0, sizeof h);
    h.sizeof_hdr = 540;
    memcpy(h.magic, "n+2\0\r\n\032\n", 8);
    h.datatype = (int16_t)dt;
    int size = 0;
    nifti_datatype_sizes(dt, &size, NULL);
    h.bitpix = (int16_t)(8 * size);
    for (int i = 0; i < 8; i++) h.dim[i] = dims[i];
    for (int i = 0; i < 8; i++) h.pixdim[i] = 1.0;
    h.vox_offset = 544;
    h.scl_slope = slope;
    h.scl_inter = inter;
    if (sform) {
        h.sform_code = NIFTI_XFORM_SCANNER_ANAT;
        for (int j = 0; j < 4; j++) h.srow_x[j] = sform[j], h.srow_y[j] = sform[4 + j], h.srow_z[j] = sform[8 + j];
    }
    static const uint8_t ext[4] = {0};
    gzFile g = gzopen(path, text_has_suffix_(path, ".gz") ? "wb" : "wbT");
    gzwrite(g, &h, sizeof h);
    gzwrite(g, ext, 4);
    gzwrite(g, data, (unsigned)bytes);
    gzclose(g);
}

/* NIfTI-1 files through the NIfTI library; NIfTI-2 by hand (above). */
static void write_nifti(const char *path, int version, int dt, const int64_t dims[8], const void *data, size_t bytes,
                        double slope, double inter, const double *sform)
{
    if (version == 2) {
        write_nifti2(path, dt, dims, data, bytes, slope, inter, sform);
        return;
    }
    nifti_image *nim = nifti_make_new_nim(dims, dt, 0);
    nim->data = malloc(bytes);
    memcpy(nim->data, data, bytes);
    nim->scl_slope = slope;
    nim->scl_inter = inter;
    nim->dx = nim->pixdim[1] = 1;
    nim->dy = nim->pixdim[2] = 1;
    nim->dz = nim->pixdim[3] = 1;
    if (sform) {
        nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) nim->sto_xyz.m[i][j] = sform[4 * i + j];
    }
    nifti_set_filenames(nim, path, 0, 1);
    nifti_image_write(nim);
    nifti_image_free(nim);
}

/* True values: slope 2, intercept -1000 over stored 0..~220. The range is
 * reported in true values, and an isosurface at a true value (a MIP window
 * in true values) gives the image of the unscaled file at the stored one. */
static void test_scale(void)
{
    rtrt_context *ctx = make_ctx();
    int16_t *d = blob_i16();
    int64_t dims[8] = {3, NX, NY, NZ, 1, 1, 1, 1};
    size_t bytes = sizeof *d * NX * NY * NZ;
    write_nifti("scaled.nii", 1, DT_INT16, dims, d, bytes, 2.0, -1000.0, NULL);
    write_nifti("plain.nii", 1, DT_INT16, dims, d, bytes, 0.0, 0.0, NULL);
    rtrt_volume *vs = NULL, *vp = NULL;
    CHECK(rtrt_volume_load(ctx, "scaled.nii", 0, &vs) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    CHECK(rtrt_volume_load(ctx, "plain.nii", 0, &vp) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    if (!vs || !vp) goto done;
    int16_t smin = d[0], smax = d[0];
    for (int i = 0; i < NX * NY * NZ; i++) smin = d[i] < smin ? d[i] : smin, smax = d[i] > smax ? d[i] : smax;
    float lo, hi, slope, inter;
    rtrt_volume_info(vs, NULL, &lo, &hi, NULL);
    rtrt_volume_value_scale(vs, &slope, &inter);
    CHECK(slope == 2 && inter == -1000, "value scale %g, %g", slope, inter);
    CHECK(lo == 2 * smin - 1000 && hi == 2 * smax - 1000, "true range %g..%g, expected %d..%d", lo, hi, 2 * smin - 1000,
          2 * smax - 1000);
    CHECK(lo >= -1000 && hi <= -500 && hi > -800, "a -1000..-560 style range, got %g..%g", lo, hi);
    /* the stored voxels are untouched */
    CHECK(volume_voxel(vs, 7, 6, 5) == d[(5 * NY + 6) * NX + 7], "stored voxel changed");
    rtrt_volume_style a = iso_style(vs, 2 * 60.5f - 1000), b = iso_style(vp, 60.5f);
    uint8_t *ia = render(ctx, vs, (rtrt_vec3){0, 0, 0}, &a, cam_front, NULL, NULL);
    uint8_t *ib = render(ctx, vp, (rtrt_vec3){0, 0, 0}, &b, cam_front, NULL, NULL);
    CHECK(lit_pixels(ia) > 200, "the isosurface is missing (%d lit pixels)", lit_pixels(ia));
    CHECK(memcmp(ia, ib, W * H * 4) == 0, "isosurface at true -879 differs from the unscaled file at 60.5");
    free(ia), free(ib);
    a = mip_style(vs, 2 * 12.0f - 1000, 2 * 170.0f - 1000), b = mip_style(vp, 12.0f, 170.0f);
    ia = render(ctx, vs, (rtrt_vec3){0, 0, 0}, &a, cam_front, NULL, NULL);
    ib = render(ctx, vp, (rtrt_vec3){0, 0, 0}, &b, cam_front, NULL, NULL);
    CHECK(lit_pixels(ia) > 200, "the MIP is black (%d lit pixels)", lit_pixels(ia));
    CHECK(memcmp(ia, ib, W * H * 4) == 0, "MIP with a true-value window differs from the unscaled file's");
    free(ia), free(ib);
    /* the default style sits in true values too */
    rtrt_volume_style ds = rtrt_volume_style_default(vs);
    CHECK(ds.iso[0] > lo && ds.iso[0] < hi && ds.window_lo > lo && ds.window_hi == hi, "default style %g, %g..%g",
          ds.iso[0], ds.window_lo, ds.window_hi);
done:
    rtrt_volume_destroy(vs);
    rtrt_volume_destroy(vp);
    free(d);
    remove("scaled.nii");
    remove("plain.nii");
    rtrt_context_destroy(ctx);
}

/* A negative slope flips every comparison: true = -2 * stored + 40. Its
 * isosurface and MIP equal those of a file that stores the true values. */
static void test_negative_scale(void)
{
    rtrt_context *ctx = make_ctx();
    int16_t *d = blob_i16(), *t = malloc(sizeof *t * NX * NY * NZ);
    for (int i = 0; i < NX * NY * NZ; i++) t[i] = (int16_t)(-2 * d[i] + 40);
    rtrt_volume_desc desc = {{NX, NY, NZ}, RTRT_VOXEL_I16, {1, 1, 1}};
    rtrt_volume *vn, *vt;
    rtrt_volume_create(ctx, &desc, d, &vn);
    rtrt_volume_create(ctx, &desc, t, &vt);
    CHECK(rtrt_volume_set_value_scale(ctx, vn, -2, 40) == RTRT_OK, "set scale");
    CHECK(rtrt_volume_set_value_scale(ctx, vn, 0, 40) == RTRT_ERR_INVALID_ARGUMENT, "slope 0 refused");
    float lo, hi, lo2, hi2;
    rtrt_volume_info(vn, NULL, &lo, &hi, NULL);
    rtrt_volume_info(vt, NULL, &lo2, &hi2, NULL);
    CHECK(lo == lo2 && hi == hi2, "range %g..%g, the true file's %g..%g", lo, hi, lo2, hi2);
    /* the MIP of true values is the minimum of stored ones */
    rtrt_volume_style a = mip_style(vn, -300, 30), b = mip_style(vt, -300, 30);
    uint8_t *ia = render(ctx, vn, (rtrt_vec3){0, 0, 0}, &a, cam_front, NULL, NULL);
    uint8_t *ib = render(ctx, vt, (rtrt_vec3){0, 0, 0}, &b, cam_front, NULL, NULL);
    int maxd, n = image_diff(ia, ib, &maxd);
    CHECK(lit_pixels(ib) > 200, "the MIP is black");
    CHECK(n == 0, "negative-slope MIP: %d pixels differ (max %d)", n, maxd);
    free(ia), free(ib);
    a = iso_style(vn, -81), b = iso_style(vt, -81);
    float na[W * H * 3], nb[W * H * 3];
    ia = render(ctx, vn, (rtrt_vec3){0, 0, 0}, &a, cam_front, NULL, na);
    ib = render(ctx, vt, (rtrt_vec3){0, 0, 0}, &b, cam_front, NULL, nb);
    n = image_diff(ia, ib, &maxd);
    CHECK(lit_pixels(ib) > 200, "the isosurface is missing");
    CHECK(n == 0, "negative-slope isosurface: %d pixels differ (max %d)", n, maxd);
    CHECK(memcmp(na, nb, sizeof na) == 0, "negative-slope normals differ from the true file's");
    free(ia), free(ib);
    rtrt_volume_destroy(vn);
    rtrt_volume_destroy(vt);
    free(d), free(t);
    rtrt_context_destroy(ctx);
}

/* The same data stored flipped along x and with its axes permuted (file
 * order z, x, y), with the matrix that puts every voxel back where it was:
 * the image matches the axis-aligned one. Byte identity is not to be had:
 * the ray reaches voxel space through a matrix instead of a per-axis
 * division, and each cell's cubic is built from its corners in another
 * order, so hit points move in the last float bits; a pixel may then round
 * to the next 8-bit level. Bound: at most 1 % of pixels off, by at most 3
 * levels; the MIP value is order-independent up to rounding too. */
static void test_orient(void)
{
    rtrt_context *ctx = make_ctx();
    int16_t *d = blob_i16();
    /* B voxel (p, q, r) = A voxel (NX-1-q, r, p); dims NZ x NX x NY */
    int16_t *b = malloc(sizeof *b * NX * NY * NZ);
    for (int r = 0; r < NY; r++)
        for (int q = 0; q < NX; q++)
            for (int p = 0; p < NZ; p++) b[(r * NX + q) * NZ + p] = d[(p * NY + r) * NX + (NX - 1 - q)];
    const float sp[3] = {0.5f, 0.75f, 1.0f};
    rtrt_volume_desc da = {{NX, NY, NZ}, RTRT_VOXEL_I16, {sp[0], sp[1], sp[2]}}, db = {{NZ, NX, NY}, RTRT_VOXEL_I16};
    rtrt_volume *va, *vb;
    rtrt_volume_create(ctx, &da, d, &va);
    rtrt_volume_create(ctx, &db, b, &vb);
    rtrt_vec3 oa = {1.0f, 2.0f, -3.0f};
    /* world(B p,q,r) = oa + (sp0 (NX-1-q), sp1 r, sp2 p) */
    double m[16] = {0, -sp[0], 0, oa.x + sp[0] * (NX - 1), 0, 0, sp[1], oa.y, sp[2], 0, 0, oa.z, 0, 0, 0, 1};
    CHECK(rtrt_volume_set_transform(ctx, vb, m, RTRT_WORLD_RAS) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    char code[4];
    CHECK(strcmp(rtrt_volume_axes_code(vb, code), "SLA") == 0, "axes code %s, expected SLA", code);
    CHECK(strcmp(rtrt_volume_axes_code(va, code), "RAS") == 0, "axes code %s, expected RAS", code);
    double back[16];
    rtrt_volume_get_transform(vb, back);
    CHECK(memcmp(back, m, sizeof m) == 0, "the matrix does not read back");
    rtrt_vec3 ob = {(float)m[3], (float)m[7], (float)m[11]};
    rtrt_camera cam = {{oa.x + 4.0f, oa.y - 3.0f, oa.z + 14.0f}, {oa.x + 4.75f, oa.y + 5.6f, oa.z + 5.5f}, {0, 1, 0}, 40};
    /* the world boxes agree */
    rtrt_scene *s[2];
    rtrt_vec3 lo[2], hi[2];
    for (int k = 0; k < 2; k++) {
        rtrt_scene_create(ctx, &s[k]);
        rtrt_volume_style st = rtrt_volume_style_default(k ? vb : va);
        uint32_t id;
        rtrt_scene_add_volume(s[k], k ? vb : va, k ? ob : oa, &st, &id);
        rtrt_scene_commit(s[k]);
        rtrt_scene_bounds(s[k], &lo[k], &hi[k]);
        rtrt_scene_destroy(s[k]);
    }
    CHECK(fabsf(lo[0].x - lo[1].x) < 1e-4f && fabsf(hi[0].x - hi[1].x) < 1e-4f && fabsf(lo[0].y - lo[1].y) < 1e-4f &&
              fabsf(hi[0].z - hi[1].z) < 1e-4f,
          "world boxes %g,%g,%g..%g,%g,%g and %g,%g,%g..%g,%g,%g", lo[0].x, lo[0].y, lo[0].z, hi[0].x, hi[0].y, hi[0].z, lo[1].x,
          lo[1].y, lo[1].z, hi[1].x, hi[1].y, hi[1].z);
    float da_d[W * H], db_d[W * H];
    for (int mode = 0; mode < 3; mode++) {
        rtrt_volume_style sa = mode == 1 ? mip_style(va, 10, 170) : iso_style(va, 60.5f);
        if (mode == 2) sa.clip_enabled = 1, sa.clip_lo = (rtrt_vec3){oa.x + 3.1f, oa.y - 1, oa.z - 1}, sa.clip_hi = (rtrt_vec3){oa.x + 20, oa.y + 20, oa.z + 7.3f};
        rtrt_volume_style sb = sa;
        uint8_t *ia = render(ctx, va, oa, &sa, cam, da_d, NULL), *ib = render(ctx, vb, ob, &sb, cam, db_d, NULL);
        int maxd, n = image_diff(ia, ib, &maxd);
        if (getenv("MED_DUMP")) {
            char p[32];
            snprintf(p, sizeof p, "orient%d.png", mode);
            rtrt_image_write(ctx, p, ia, W, H);
        }
        CHECK(lit_pixels(ia) > 200, "mode %d: the image is empty", mode);
        printf("  mode %d: %d of %d pixels differ, by up to %d levels\n", mode, n, W * H, maxd);
        CHECK(n <= W * H / 100 && maxd <= 3, "mode %d: %d pixels differ, by up to %d levels", mode, n, maxd);
        if (mode != 1) {
            /* hit distances stay world distances */
            int far = 0;
            for (int i = 0; i < W * H; i++)
                if (isfinite(da_d[i]) != isfinite(db_d[i]) || (isfinite(da_d[i]) && fabsf(da_d[i] - db_d[i]) > 1e-3f * da_d[i])) far++;
            CHECK(far <= W * H / 100, "mode %d: %d depths differ", mode, far);
        }
        free(ia), free(ib);
    }
    rtrt_volume_destroy(va);
    rtrt_volume_destroy(vb);
    free(d), free(b);
    rtrt_context_destroy(ctx);
}

/* An oblique, anisotropic placement (rotated 30 degrees about z and 20
 * about x, voxels 0.4 x 0.7 x 0.55): a ball whose voxels hold their world
 * distance from a centre. The depth at the centre pixel is the world
 * distance to the sphere, and the normal there faces the eye. */
static void test_oblique(void)
{
    rtrt_context *ctx = make_ctx();
    enum { N = 28 };
    double cz = cos(30 * M_PI / 180), sz = sin(30 * M_PI / 180), cx = cos(20 * M_PI / 180), sx = sin(20 * M_PI / 180);
    double R[3][3] = {{cz, -sz * cx, sz * sx}, {sz, cz * cx, -cz * sx}, {0, sx, cx}}, sc[3] = {0.4, 0.7, 0.55};
    double m[16] = {0};
    double t[3] = {5, -2, 1};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) m[4 * i + j] = R[i][j] * sc[j];
        m[4 * i + 3] = t[i];
    }
    m[15] = 1;
    /* the centre: voxel (13.5, 13.5, 13.5) */
    double c[3];
    for (int i = 0; i < 3; i++) c[i] = t[i] + m[4 * i] * 13.5 + m[4 * i + 1] * 13.5 + m[4 * i + 2] * 13.5;
    float *f = malloc(sizeof *f * N * N * N);
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                double w[3], r2 = 0;
                for (int i = 0; i < 3; i++) {
                    w[i] = t[i] + m[4 * i] * x + m[4 * i + 1] * y + m[4 * i + 2] * z - c[i];
                    r2 += w[i] * w[i];
                }
                f[(z * N + y) * N + x] = (float)sqrt(r2);
            }
    rtrt_volume_desc desc = {{N, N, N}, RTRT_VOXEL_F32};
    rtrt_volume *v;
    rtrt_volume_create(ctx, &desc, f, &v);
    CHECK(rtrt_volume_set_transform(ctx, v, m, RTRT_WORLD_RAS) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    const double radius = 3.0;
    rtrt_volume_style st = iso_style(v, (float)radius);
    rtrt_vec3 eye = {(float)c[0] + 3, (float)c[1] - 4, (float)c[2] + 12};
    rtrt_camera cam = {eye, {(float)c[0], (float)c[1], (float)c[2]}, {0, 1, 0}, 20};
    float *depth = malloc(sizeof *depth * W * H), *normal = malloc(sizeof *normal * W * H * 3);
    uint8_t *img = render(ctx, v, (rtrt_vec3){(float)t[0], (float)t[1], (float)t[2]}, &st, cam, depth, normal);
    double dist = sqrt(3 * 3 + 4 * 4 + 12 * 12) - radius;
    /* the image's centre lies between four pixels: they straddle the axis */
    int i = (H / 2) * W + W / 2;
    CHECK(fabs(depth[i] - dist) < 0.03 * dist, "depth at the centre %g, the sphere is at %g", depth[i], dist);
    double dir[3] = {-3 / 13.0, 4 / 13.0, -12 / 13.0}, dot = 0;
    for (int k = 0; k < 3; k++) dot -= normal[3 * i + k] * dir[k];
    CHECK(dot > 0.98, "the normal at the centre points %g,%g,%g (dot with the eye direction %g)", normal[3 * i],
          normal[3 * i + 1], normal[3 * i + 2], dot);
    /* the world box holds the rotated corners */
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t id;
    rtrt_scene_add_volume(s, v, (rtrt_vec3){(float)t[0], (float)t[1], (float)t[2]}, &st, &id);
    rtrt_scene_commit(s);
    rtrt_vec3 lo, hi;
    rtrt_scene_bounds(s, &lo, &hi);
    for (int k = 0; k < 8; k++) {
        double p[3];
        for (int a = 0; a < 3; a++)
            p[a] = t[a] + m[4 * a] * ((k & 1) ? N - 1 : 0) + m[4 * a + 1] * ((k & 2) ? N - 1 : 0) + m[4 * a + 2] * ((k & 4) ? N - 1 : 0);
        CHECK(p[0] >= lo.x && p[0] <= hi.x && p[1] >= lo.y && p[1] <= hi.y && p[2] >= lo.z && p[2] <= hi.z, "corner %d outside the box", k);
    }
    rtrt_scene_destroy(s);
    double singular[16] = {1, 0, 0, 0, 2, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    CHECK(rtrt_volume_set_transform(ctx, v, singular, RTRT_WORLD_RAS) == RTRT_ERR_INVALID_ARGUMENT, "a singular matrix is refused");
    free(img), free(depth), free(normal), free(f);
    rtrt_volume_destroy(v);
    rtrt_context_destroy(ctx);
}

/* A NIfTI with a flipped sform (LAS: x runs right to left) shows the same
 * image as the data flipped in the file with a RAS sform: the file's own
 * matrix places it, through the loader. */
static void test_nifti_orient(void)
{
    rtrt_context *ctx = make_ctx();
    int16_t *d = blob_i16(), *fl = malloc(sizeof *fl * NX * NY * NZ);
    for (int z = 0; z < NZ; z++)
        for (int y = 0; y < NY; y++)
            for (int x = 0; x < NX; x++) fl[(z * NY + y) * NX + x] = d[(z * NY + y) * NX + (NX - 1 - x)];
    int64_t dims[8] = {3, NX, NY, NZ, 1, 1, 1, 1};
    double ras[16] = {1, 0, 0, -10, 0, 1, 0, -8, 0, 0, 1.5, -6, 0, 0, 0, 1};
    double las[16] = {-1, 0, 0, -10 + (NX - 1), 0, 1, 0, -8, 0, 0, 1.5, -6, 0, 0, 0, 1};
    write_nifti("ras.nii", 1, DT_INT16, dims, d, sizeof *d * NX * NY * NZ, 0, 0, ras);
    write_nifti("las.nii", 1, DT_INT16, dims, fl, sizeof *d * NX * NY * NZ, 0, 0, las);
    rtrt_volume *a = NULL, *b = NULL;
    CHECK(rtrt_volume_load(ctx, "ras.nii", 0, &a) == RTRT_OK && rtrt_volume_load(ctx, "las.nii", 0, &b) == RTRT_OK, "%s",
          rtrt_context_last_error(ctx));
    if (a && b) {
        char ca[4], cb[4];
        CHECK(strcmp(rtrt_volume_axes_code(a, ca), "RAS") == 0 && strcmp(rtrt_volume_axes_code(b, cb), "LAS") == 0, "axes %s, %s", ca, cb);
        double ma[16], mb[16];
        rtrt_volume_get_transform(a, ma);
        rtrt_volume_get_transform(b, mb);
        CHECK(ma[10] == 1.5 && mb[0] == -1 && mb[3] == -10 + (NX - 1), "matrices from the sform");
        rtrt_camera cam = {{-5, -20, 20}, {-0.5f, -2.4f, 2.25f}, {0, 0, 1}, 40};
        rtrt_volume_style st = iso_style(a, 60.5f);
        uint8_t *ia = render(ctx, a, (rtrt_vec3){(float)ma[3], (float)ma[7], (float)ma[11]}, &st, cam, NULL, NULL);
        uint8_t *ib = render(ctx, b, (rtrt_vec3){(float)mb[3], (float)mb[7], (float)mb[11]}, &st, cam, NULL, NULL);
        int maxd, n = image_diff(ia, ib, &maxd);
        CHECK(lit_pixels(ia) > 200, "empty image");
        CHECK(n <= W * H / 100 && maxd <= 3, "flipped file: %d pixels differ, by up to %d", n, maxd);
        free(ia), free(ib);
    }
    rtrt_volume_destroy(a);
    rtrt_volume_destroy(b);
    free(d), free(fl);
    remove("ras.nii");
    remove("las.nii");
    rtrt_context_destroy(ctx);
}

/* f64, i32 and u32 voxels, from memory, raw files, NIfTI-1 and NIfTI-2:
 * values beyond 16 bits and below zero read back exactly (as float). */
static void test_types(void)
{
    rtrt_context *ctx = make_ctx();
    enum { n = 6 * 5 * 4 };
    double f64[n];
    int32_t i32[n];
    uint32_t u32[n];
    for (int i = 0; i < n; i++) {
        f64[i] = (i * 37 % 101) * 0.25 - 7.5;
        i32[i] = (i * 7919 % 200003) - 100000; /* -100000..100002: exact in float */
        u32[i] = (uint32_t)(i * 104729u % 9000001u) + 3000000u;
    }
    const struct {
        rtrt_voxel_type t;
        int dt;
        const void *p;
        size_t es;
    } cases[] = {{RTRT_VOXEL_F64, DT_FLOAT64, f64, 8}, {RTRT_VOXEL_I32, DT_INT32, i32, 4}, {RTRT_VOXEL_U32, DT_UINT32, u32, 4}};
    for (size_t c = 0; c < 3; c++) {
        rtrt_voxel_type pt;
        CHECK(rtrt_voxel_type_parse(rtrt_voxel_type_name(cases[c].t), &pt) == RTRT_OK && pt == cases[c].t, "type name %s",
              rtrt_voxel_type_name(cases[c].t));
        CHECK(rtrt_voxel_type_size(cases[c].t) == cases[c].es, "size");
        FILE *f = fopen("types.raw", "wb");
        fwrite(cases[c].p, cases[c].es, n, f);
        fclose(f);
        int64_t dims[8] = {3, 6, 5, 4, 1, 1, 1, 1};
        write_nifti("types1.nii", 1, cases[c].dt, dims, cases[c].p, cases[c].es * n, 0, 0, NULL);
        write_nifti("types2.nii.gz", 2, cases[c].dt, dims, cases[c].p, cases[c].es * n, 0, 0, NULL);
        for (int src = 0; src < 4; src++) {
            rtrt_volume_desc d = {{6, 5, 4}, cases[c].t};
            rtrt_volume *v = NULL;
            rtrt_status st = src == 0   ? rtrt_volume_create(ctx, &d, cases[c].p, &v)
                             : src == 1 ? rtrt_volume_load_raw(ctx, "types.raw", &d, &v)
                             : src == 2 ? rtrt_volume_load(ctx, "types1.nii", 0, &v)
                                        : rtrt_volume_load(ctx, "types2.nii.gz", 0, &v);
            CHECK(st == RTRT_OK, "%s source %d: %s", rtrt_voxel_type_name(cases[c].t), src, rtrt_context_last_error(ctx));
            if (!v) continue;
            CHECK(v->type == cases[c].t, "%s source %d: loaded as %s", rtrt_voxel_type_name(cases[c].t), src, rtrt_voxel_type_name(v->type));
            int bad = 0;
            float mn = INFINITY, mx = -INFINITY;
            for (int i = 0; i < n; i++) {
                double e = cases[c].t == RTRT_VOXEL_F64 ? f64[i] : cases[c].t == RTRT_VOXEL_I32 ? (double)i32[i] : (double)u32[i];
                float got = volume_voxel(v, i % 6, i / 6 % 5, i / 30);
                bad += got != (float)e;
                mn = (float)e < mn ? (float)e : mn;
                mx = (float)e > mx ? (float)e : mx;
            }
            float lo, hi;
            rtrt_volume_info(v, NULL, &lo, &hi, NULL);
            CHECK(bad == 0 && lo == mn && hi == mx, "%s source %d: %d voxels differ, range %g..%g (expected %g..%g)",
                  rtrt_voxel_type_name(cases[c].t), src, bad, lo, hi, mn, mx);
            rtrt_volume_destroy(v);
        }
    }
    remove("types.raw");
    remove("types1.nii");
    remove("types2.nii.gz");
    rtrt_context_destroy(ctx);
}

/* 4-D NIfTI (plain and gzip) and NRRD: each step its own bricks and
 * macrocells; the style's time picks the one shown, and step k renders as
 * the 3-D file of step k does. */
static void test_series(void)
{
    rtrt_context *ctx = make_ctx();
    enum { T = 3 };
    int16_t *d = blob_i16(), *s4 = malloc(sizeof *s4 * NX * NY * NZ * T);
    size_t nvox = (size_t)NX * NY * NZ;
    for (int k = 0; k < T; k++)
        for (size_t i = 0; i < nvox; i++) s4[k * nvox + i] = (int16_t)(d[i] * (k + 2) / 2 - 30 * k); /* step k: its own range */
    int64_t dims4[8] = {4, NX, NY, NZ, T, 1, 1, 1}, dims3[8] = {3, NX, NY, NZ, 1, 1, 1, 1};
    write_nifti("series.nii", 1, DT_INT16, dims4, s4, sizeof *s4 * nvox * T, 0, 0, NULL);
    write_nifti("series.nii.gz", 2, DT_INT16, dims4, s4, sizeof *s4 * nvox * T, 0, 0, NULL);
    write_nifti("step1.nii", 1, DT_INT16, dims3, s4 + nvox, sizeof *s4 * nvox, 0, 0, NULL);
    Nrrd *nr = nrrdNew();
    nrrdWrap_va(nr, s4, nrrdTypeShort, 4, (size_t)NX, (size_t)NY, (size_t)NZ, (size_t)T);
    CHECK(nrrdSave("series.nrrd", nr, NULL) == 0, "teem could not write series.nrrd");
    nrrdNix(nr);
    const char *files[] = {"series.nii", "series.nii.gz", "series.nrrd"};
    rtrt_volume *one = NULL;
    CHECK(rtrt_volume_load(ctx, "step1.nii", 0, &one) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    for (int f = 0; f < 3 && one; f++) {
        rtrt_volume *v = NULL;
        uint64_t t0 = rtrt_now_ns();
        CHECK(rtrt_volume_load(ctx, files[f], 0, &v) == RTRT_OK, "%s: %s", files[f], rtrt_context_last_error(ctx));
        if (!v) continue;
        printf("  %s: %d steps loaded in %.2f ms\n", files[f], rtrt_volume_steps(v), (rtrt_now_ns() - t0) / 1e6);
        CHECK(rtrt_volume_steps(v) == T, "%s: %d steps", files[f], rtrt_volume_steps(v));
        int bad = 0;
        for (int k = 0; k < T; k++) {
            const rtrt_volume *s = volume_step(v, k);
            for (size_t i = 0; i < nvox; i++) bad += volume_voxel(s, (int)(i % NX), (int)(i / NX % NY), (int)(i / NX / NY)) != s4[k * nvox + i];
        }
        CHECK(bad == 0, "%s: %d voxels differ", files[f], bad);
        CHECK(volume_step(v, 99) == volume_step(v, T - 1) && volume_step(v, -1) == v, "%s: time clamps", files[f]);
        float lo, hi;
        rtrt_volume_info(v, NULL, &lo, &hi, NULL);
        CHECK(lo == volume_step(v, T - 1)->vmin && hi == volume_step(v, T - 1)->vmax, "%s: range %g..%g over the series", files[f], lo, hi);
        rtrt_volume_style st = iso_style(v, 80.5f);
        st.time = 1;
        rtrt_volume_style s1 = iso_style(one, 80.5f);
        uint8_t *ia = render(ctx, v, (rtrt_vec3){0, 0, 0}, &st, cam_front, NULL, NULL);
        uint8_t *ib = render(ctx, one, (rtrt_vec3){0, 0, 0}, &s1, cam_front, NULL, NULL);
        st.time = 0;
        uint8_t *ic = render(ctx, v, (rtrt_vec3){0, 0, 0}, &st, cam_front, NULL, NULL);
        CHECK(lit_pixels(ia) > 200 && memcmp(ia, ib, W * H * 4) == 0, "%s: step 1 differs from the 3-D file of step 1", files[f]);
        CHECK(memcmp(ia, ic, W * H * 4) != 0, "%s: steps 0 and 1 give one image", files[f]);
        free(ia), free(ib), free(ic);
        rtrt_volume_destroy(v);
    }
    rtrt_volume_destroy(one);
    free(d), free(s4);
    remove("series.nii");
    remove("series.nii.gz");
    remove("series.nrrd");
    remove("step1.nii");
    rtrt_context_destroy(ctx);
}

/* One-line errors for malformed NIfTI-2, 4-D and 5-D files. */
static void expect_error(rtrt_context *ctx, const char *path, rtrt_status want, const char *part)
{
    rtrt_volume *v = NULL;
    rtrt_status st = rtrt_volume_load(ctx, path, 0, &v);
    const char *msg = rtrt_context_last_error(ctx);
    CHECK(st == want && v == NULL && strstr(msg, path) && strstr(msg, part) && !strchr(msg, '\n'),
          "%s: status %s, message '%s' (wanted %s, '%s')", path, rtrt_status_string(st), msg, rtrt_status_string(want), part);
    rtrt_volume_destroy(v);
}

static void test_malformed(void)
{
    rtrt_context *ctx = make_ctx();
    int16_t *d = blob_i16();
    int64_t dims5[8] = {5, 4, 4, 4, 2, 2, 1, 1}, dims4[8] = {4, NX, NY, NZ, 2, 1, 1, 1};
    int16_t *big = calloc(2 * 2 * 64 + 2 * NX * NY * NZ, sizeof *big);
    write_nifti("five.nii", 1, DT_INT16, dims5, big, 2 * 2 * 64 * 2, 0, 0, NULL);
    expect_error(ctx, "five.nii", RTRT_ERR_UNSUPPORTED, "5-D");
    write_nifti("four.nii", 2, DT_INT16, dims4, big, sizeof *big * 2 * NX * NY * NZ, 0, 0, NULL);
    if (truncate("four.nii", 544 + sizeof *big * NX * NY * NZ + 10) != 0) CHECK(0, "truncate");
    expect_error(ctx, "four.nii", RTRT_ERR_PARSE, "2 time steps");
    /* a NIfTI-2 header with its magic broken, and one cut short */
    write_nifti("n2.nii", 2, DT_INT16, dims4, big, sizeof *big * 2 * NX * NY * NZ, 0, 0, NULL);
    FILE *f = fopen("n2.nii", "r+b");
    fseek(f, 4, SEEK_SET);
    fputs("x+2", f);
    fclose(f);
    expect_error(ctx, "n2.nii", RTRT_ERR_PARSE, "NIfTI-2");
    write_nifti("n2.nii", 2, DT_INT16, dims4, big, sizeof *big * 2 * NX * NY * NZ, 0, 0, NULL);
    if (truncate("n2.nii", 400) != 0) CHECK(0, "truncate");
    expect_error(ctx, "n2.nii", RTRT_ERR_PARSE, "too short");
    /* a NIfTI-2 dimension that does not fit: 2^40 voxels along x */
    write_nifti("n2.nii", 2, DT_INT16, dims4, big, sizeof *big * 2 * NX * NY * NZ, 0, 0, NULL);
    f = fopen("n2.nii", "r+b");
    int64_t huge = (int64_t)1 << 40;
    fseek(f, 16 + 8, SEEK_SET);
    fwrite(&huge, 8, 1, f);
    fclose(f);
    expect_error(ctx, "n2.nii", RTRT_ERR_PARSE, "2^48");
    /* 4-D NRRD whose first axis is not spatial (interleaved components) */
    FILE *nf = fopen("comp.nrrd", "wb");
    fprintf(nf, "NRRD0005\ntype: uchar\ndimension: 4\nspace: RAS\nsizes: 3 4 4 4\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\nencoding: raw\n\n");
    for (int i = 0; i < 192; i++) fputc(i, nf);
    fclose(nf);
    expect_error(ctx, "comp.nrrd", RTRT_ERR_UNSUPPORTED, "non-spatial");
    remove("five.nii"), remove("four.nii"), remove("n2.nii"), remove("comp.nrrd");
    free(big), free(d);
    rtrt_context_destroy(ctx);
}

/* DICOM: a series made by tests/make_dicom.py (pydicom) from a known
 * volume, in shuffled file order with Instance Numbers against the
 * position, rescaled (2, -1024), oblique and flipped. Voxel for voxel
 * against the volume it was made from; the matrix and scale from the tags;
 * the render equal, byte for byte, to the same stored voxels as a NRRD with
 * the equivalent LPS matrix (isovalue and window in stored units there). */
static void test_dicom(void)
{
    rtrt_context *ctx = make_ctx();
    const char *py = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "rm -rf dicom_case && %s %s/tests/make_dicom.py dicom_case", py, RTRT_SOURCE_DIR);
    int rc = system(cmd);
    CHECK(rc == 0, "%s failed (python3-pydicom and python3-numpy installed? scripts/deps.sh)", cmd);
    if (rc) {
        rtrt_context_destroy(ctx);
        return;
    }
    enum { DX = 14, DY = 12, DZ = 9 };
    int16_t expect[DX * DY * DZ];
    FILE *f = fopen("dicom_case/expected.raw", "rb");
    CHECK(f && fread(expect, sizeof expect, 1, f) == 1, "expected.raw");
    if (f) fclose(f);
    const char *inputs[] = {"dicom_case/series", "dicom_case/multi.dcm"};
    rtrt_volume *nrrd = NULL;
    CHECK(rtrt_volume_load(ctx, "dicom_case/same.nrrd", 0, &nrrd) == RTRT_OK, "%s", rtrt_context_last_error(ctx));
    for (int k = 0; k < 2 && nrrd; k++) {
        CHECK(rtrt_file_kind_of(inputs[k]) == RTRT_FILE_DICOM, "%s is not DICOM to rtrt_file_kind_of", inputs[k]);
        rtrt_volume *v = NULL;
        uint64_t t0 = rtrt_now_ns();
        CHECK(rtrt_volume_load(ctx, inputs[k], 0, &v) == RTRT_OK, "%s: %s", inputs[k], rtrt_context_last_error(ctx));
        if (!v) continue;
        printf("  %s: loaded in %.2f ms\n", inputs[k], (rtrt_now_ns() - t0) / 1e6);
        CHECK(v->dims[0] == DX && v->dims[1] == DY && v->dims[2] == DZ && v->type == RTRT_VOXEL_I16, "%s: %dx%dx%d %s", inputs[k],
              v->dims[0], v->dims[1], v->dims[2], rtrt_voxel_type_name(v->type));
        int bad = 0;
        for (int i = 0; i < DX * DY * DZ && v->dims[0] == DX; i++)
            bad += volume_voxel(v, i % DX, i / DX % DY, i / DX / DY) != expect[i];
        CHECK(bad == 0, "%s: %d voxels differ from the volume the series was made from", inputs[k], bad);
        float sl, in;
        rtrt_volume_value_scale(v, &sl, &in);
        CHECK(sl == 2 && in == -1024, "%s: rescale %g, %g", inputs[k], sl, in);
        double m[16], mn[16];
        CHECK(rtrt_volume_get_transform(v, m) == RTRT_WORLD_LPS, "%s: not LPS", inputs[k]);
        rtrt_volume_get_transform(nrrd, mn);
        CHECK(memcmp(m, mn, sizeof m) == 0, "%s: matrix [%g %g %g %g / %g %g %g %g / %g %g %g %g] differs from the NRRD's", inputs[k],
              m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11]);
        char code[4];
        CHECK(strcmp(rtrt_volume_axes_code(v, code), "PIR") == 0, "%s: axes %s", inputs[k], code);
        rtrt_vec3 o = {(float)m[3], (float)m[7], (float)m[11]};
        rtrt_camera cam = {{o.x + 4, o.y - 3, o.z + 14}, {o.x - 2, o.y + 5.5f, o.z - 1.5f}, {0, 1, 0}, 40};
        rtrt_volume_style a = iso_style(v, -676.5f), b = iso_style(nrrd, 173.75f);
        uint8_t *ia = render(ctx, v, o, &a, cam, NULL, NULL), *ib = render(ctx, nrrd, o, &b, cam, NULL, NULL);
        CHECK(lit_pixels(ia) > 100, "%s: the isosurface is missing (%d lit)", inputs[k], lit_pixels(ia));
        CHECK(memcmp(ia, ib, W * H * 4) == 0, "%s: isosurface differs from the NRRD's", inputs[k]);
        free(ia), free(ib);
        a = mip_style(v, -900, 600), b = mip_style(nrrd, 62, 812);
        ia = render(ctx, v, o, &a, cam, NULL, NULL), ib = render(ctx, nrrd, o, &b, cam, NULL, NULL);
        CHECK(lit_pixels(ia) > 100 && memcmp(ia, ib, W * H * 4) == 0, "%s: MIP differs from the NRRD's", inputs[k]);
        free(ia), free(ib);
        rtrt_volume_destroy(v);
    }
    rtrt_volume_destroy(nrrd);
    /* malformed series: one line each, naming the file */
    const struct {
        const char *path, *part;
        rtrt_status st;
    } bad[] = {{"dicom_case/bad/trunc", "s1.dcm: truncated", RTRT_ERR_PARSE},
               {"dicom_case/bad/dup", "same position", RTRT_ERR_PARSE},
               {"dicom_case/bad/size", "s1.dcm: 12x12 slice does not match", RTRT_ERR_PARSE},
               {"dicom_case/bad/junk.dcm", "not a DICOM image", RTRT_ERR_PARSE},
               {"dicom_case/bad", "no DICOM images", RTRT_ERR_PARSE},
               {"dicom_case/missing.dcm", "cannot open", RTRT_ERR_IO}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) expect_error(ctx, bad[i].path, bad[i].st, bad[i].part);
    if (system("rm -rf dicom_case") != 0) CHECK(0, "cleanup");
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"scale", test_scale}, {"negative_scale", test_negative_scale}, {"orient", test_orient}, {"oblique", test_oblique},
          {"nifti_orient", test_nifti_orient}, {"types", test_types}, {"series", test_series}, {"malformed", test_malformed},
          {"dicom", test_dicom})

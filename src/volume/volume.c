/* volume.c — voxel storage: bricking through per-axis offset tables.
 *
 * Address of voxel (x,y,z) = offset[0][x] + offset[1][y] + offset[2][z].
 * Bricked, the tables interleave brick and in-brick coordinates so a 4x4x4
 * block is contiguous (64 bytes for 8-bit data, one cache line); linear, they
 * are x, y*nx and z*nx*ny. The traversal code is the same for both. */
#include "volume.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <stdatomic.h>

#include "../core/cpu.h"
#include "../core/memory.h"
#include "../par/parallel_for.h"
#include "volume_dvr.h"

size_t rtrt_voxel_type_size(rtrt_voxel_type t)
{
    switch (t) {
    case RTRT_VOXEL_U8:
    case RTRT_VOXEL_I8: return 1;
    case RTRT_VOXEL_U16:
    case RTRT_VOXEL_I16: return 2;
    case RTRT_VOXEL_F32:
    case RTRT_VOXEL_I32:
    case RTRT_VOXEL_U32: return 4;
    case RTRT_VOXEL_F64: return 8;
    }
    return 0;
}

static const char *const type_names[] = {"u8", "i8", "u16", "i16", "f32", "f64", "i32", "u32"};
enum { TYPE_COUNT = sizeof type_names / sizeof type_names[0] };

const char *rtrt_voxel_type_name(rtrt_voxel_type t) { return (unsigned)t < TYPE_COUNT ? type_names[t] : NULL; }

rtrt_status rtrt_voxel_type_parse(const char *name, rtrt_voxel_type *t)
{
    if (strcmp(name, "double") == 0) {
        *t = RTRT_VOXEL_F64;
        return RTRT_OK;
    }
    for (int i = 0; i < TYPE_COUNT; i++)
        if (strcmp(name, type_names[i]) == 0) {
            *t = (rtrt_voxel_type)i;
            return RTRT_OK;
        }
    if (strcmp(name, "float") == 0) {
        *t = RTRT_VOXEL_F32;
        return RTRT_OK;
    }
    return RTRT_ERR_INVALID_ARGUMENT;
}

rtrt_status volume_alloc(rtrt_context *ctx, const rtrt_volume_desc *desc, rtrt_volume **out)
{
    *out = NULL;
    size_t es = rtrt_voxel_type_size(desc->type);
    if (es == 0) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown voxel type %d", (int)desc->type);
    for (int a = 0; a < 3; a++) {
        if (desc->dims[a] < RTRT_MIN_VOLUME_SIDE || desc->dims[a] > RTRT_MAX_VOLUME_SIDE)
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT,
                            "volume dimensions %dx%dx%d: each must be between %d and %d", desc->dims[0],
                            desc->dims[1], desc->dims[2], RTRT_MIN_VOLUME_SIDE, RTRT_MAX_VOLUME_SIDE);
        float sp = desc->spacing[a];
        if (!(sp >= 0.0f) || !isfinite(sp) || (sp != 0.0f && sp < 1e-12f))
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "voxel spacing must be positive and finite");
    }
    rtrt_volume *v = mem_calloc(1, sizeof *v);
    if (!v) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    memcpy(v->dims, desc->dims, sizeof v->dims);
    v->type = desc->type;
    v->spacing = v3(desc->spacing[0] > 0 ? desc->spacing[0] : 1.0f, desc->spacing[1] > 0 ? desc->spacing[1] : 1.0f,
                    desc->spacing[2] > 0 ? desc->spacing[2] : 1.0f);
    v->bricked = !desc->no_bricking;
    v->vscale = 1.0f;
    v->steps = 1;
    size_t pd[3], total = 1;
    for (int a = 0; a < 3; a++) {
        pd[a] = v->bricked ? ((size_t)desc->dims[a] + BRICK - 1) / BRICK * BRICK : (size_t)desc->dims[a];
        total = mem_mul(total, pd[a]);
    }
    size_t bytes = mem_mul(total, es);
    /* every voxel is stored right after, slice by slice (where a cancel can
     * land): untouched pages cost nothing until then */
    v->data = mem_alloc_pages(bytes);
    v->data_bytes = v->data ? bytes : 0;
    for (int a = 0; a < 3; a++) v->offset[a] = mem_malloc((size_t)desc->dims[a] * sizeof(size_t));
    if (!v->data || !v->offset[0] || !v->offset[1] || !v->offset[2]) {
        rtrt_volume_destroy(v);
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot allocate %zu bytes for a %dx%dx%d volume",
                        bytes, desc->dims[0], desc->dims[1], desc->dims[2]);
    }
    size_t bx = pd[0] / BRICK, by = pd[1] / BRICK;
    const size_t bvox = BRICK * BRICK * BRICK;
    for (int i = 0; i < v->dims[0]; i++)
        v->offset[0][i] = v->bricked ? (size_t)(i / BRICK) * bvox + (size_t)(i % BRICK) : (size_t)i;
    for (int i = 0; i < v->dims[1]; i++)
        v->offset[1][i] = v->bricked ? (size_t)(i / BRICK) * bvox * bx + (size_t)(i % BRICK) * BRICK
                                     : (size_t)i * pd[0];
    for (int i = 0; i < v->dims[2]; i++)
        v->offset[2][i] = v->bricked ? (size_t)(i / BRICK) * bvox * bx * by + (size_t)(i % BRICK) * BRICK * BRICK
                                     : (size_t)i * pd[0] * pd[1];
    *out = v;
    return RTRT_OK;
}

static inline uint16_t bswap16(uint16_t x) { return (uint16_t)((x >> 8) | (x << 8)); }

void volume_store_slice(rtrt_volume *v, int z, const void *src, int swap)
{
    const size_t *ox = v->offset[0], *oy = v->offset[1];
    size_t oz = v->offset[2][z];
    int nx = v->dims[0], ny = v->dims[1];
    switch (v->type) {
    case RTRT_VOXEL_U8:
    case RTRT_VOXEL_I8: {
        const uint8_t *s = src;
        uint8_t *d = v->data;
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) d[ox[x] + oy[y] + oz] = s[(size_t)y * nx + x];
        break;
    }
    case RTRT_VOXEL_U16:
    case RTRT_VOXEL_I16: {
        const uint8_t *s = src;
        uint16_t *d = v->data;
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                uint16_t w;
                memcpy(&w, s + 2 * ((size_t)y * nx + x), 2);
                d[ox[x] + oy[y] + oz] = swap ? bswap16(w) : w;
            }
        break;
    }
    case RTRT_VOXEL_F32: {
        const uint8_t *s = src;
        float *d = v->data;
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                uint32_t w;
                memcpy(&w, s + 4 * ((size_t)y * nx + x), 4);
                if (swap) w = __builtin_bswap32(w);
                float f;
                memcpy(&f, &w, 4);
                /* non-finite voxels are "no data": stored as NaN, which every
                 * range, isosurface and MIP comparison passes over (an inf
                 * would make the value range, and so the default isovalue
                 * and window, infinite) */
                d[ox[x] + oy[y] + oz] = isfinite(f) ? f : NAN;
            }
        break;
    }
    case RTRT_VOXEL_F64: {
        const uint8_t *s = src;
        double *d = v->data;
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                uint64_t w;
                memcpy(&w, s + 8 * ((size_t)y * nx + x), 8);
                if (swap) w = __builtin_bswap64(w);
                double f;
                memcpy(&f, &w, 8);
                /* as f32: no data is NaN; and a finite double past float's
                 * range would sample as inf */
                d[ox[x] + oy[y] + oz] = isfinite(f) && fabs(f) <= FLT_MAX ? f : NAN;
            }
        break;
    }
    case RTRT_VOXEL_I32:
    case RTRT_VOXEL_U32: {
        const uint8_t *s = src;
        uint32_t *d = v->data;
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                uint32_t w;
                memcpy(&w, s + 4 * ((size_t)y * nx + x), 4);
                d[ox[x] + oy[y] + oz] = swap ? __builtin_bswap32(w) : w;
            }
        break;
    }
    }
}

typedef struct store_task {
    const rtrt_context *ctx;
    rtrt_volume *v;
    const uint8_t *src; /* slice z0 */
    int z0;
    size_t slice_bytes;
    int swap;
} store_task;

static void store_item(void *arg, uint32_t k, int worker)
{
    (void)worker;
    store_task *t = arg;
    if (ctx_cancel_requested(t->ctx)) return; /* the caller reports it */
    volume_store_slice(t->v, t->z0 + (int)k, t->src + k * t->slice_bytes, t->swap);
}

rtrt_status volume_store_slices(rtrt_context *ctx, rtrt_volume *v, const void *src, int z0, int z1, int swap)
{
    /* loaders store a file in runs of slices: between runs is where a
     * long load of a big volume listens for rtrt_context_cancel */
    store_task t = {ctx, v, src, z0, (size_t)v->dims[0] * v->dims[1] * rtrt_voxel_type_size(v->type), swap};
    if (!ctx_cancel_requested(ctx) && z1 > z0 && parallel_for(ctx->pool, (uint32_t)(z1 - z0), store_item, &t))
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    /* each slice checks too, so a cancel lands within one slice's work */
    if (ctx_cancel_requested(ctx)) return ctx_fail(ctx, RTRT_ERR_CANCELLED, "loading the volume was cancelled");
    return RTRT_OK;
}

rtrt_status volume_store_all(rtrt_context *ctx, rtrt_volume *v, const void *src, int swap)
{
    return volume_store_slices(ctx, v, src, 0, v->dims[2], swap);
}

float volume_voxel(const rtrt_volume *v, int x, int y, int z)
{
    size_t o = v->offset[0][x] + v->offset[1][y] + v->offset[2][z];
    switch (v->type) {
#define VOXEL_CASE_(E, T) \
    case E: return (float)((const T *)v->data)[o];
        VOLUME_VOXEL_TYPES(VOXEL_CASE_)
#undef VOXEL_CASE_
    }
    return 0.0f;
}

aabb volume_world_box(const rtrt_volume *v, vec3 origin)
{
    vec3 ext = v3_mul(v3((float)(v->dims[0] - 1), (float)(v->dims[1] - 1), (float)(v->dims[2] - 1)), v->spacing);
    aabb b = {origin, v3_add(origin, ext)};
    return b;
}

/* Inverse of a 3x3 (row-major) in double; 0 when singular. */
static int inv3(const double m[3][3], double r[3][3])
{
    double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1], c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2],
           c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
    double id = 1.0 / det;
    r[0][0] = c00 * id;
    r[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id;
    r[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id;
    r[1][0] = c01 * id;
    r[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id;
    r[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id;
    r[2][0] = c02 * id;
    r[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id;
    r[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id;
    return 1;
}

void volume_instance_place(volume_instance *vi, const rtrt_volume *v, vec3 origin)
{
    vi->vol = v;
    vi->origin = origin;
    vi->oblique = v->has_xform;
    double m[3][3] = {{v->spacing.x, 0, 0}, {0, v->spacing.y, 0}, {0, 0, v->spacing.z}}, r[3][3];
    if (v->has_xform)
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) m[i][j] = v->xform[i][j];
    if (!inv3(m, r)) memset(r, 0, sizeof r); /* rtrt_volume_set_transform admits no singular matrix */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            vi->lin[i][j] = (float)m[i][j];
            vi->inv[i][j] = (float)r[i][j];
        }
    if (!vi->oblique) {
        vi->box = volume_world_box(v, origin);
        return;
    }
    /* the world box of the placed (oblique, flipped) voxel box: its 8 corners */
    aabb b = {v3(INFINITY, INFINITY, INFINITY), v3(-INFINITY, -INFINITY, -INFINITY)};
    for (int k = 0; k < 8; k++) {
        double c[3] = {(k & 1) ? v->dims[0] - 1 : 0, (k & 2) ? v->dims[1] - 1 : 0, (k & 4) ? v->dims[2] - 1 : 0};
        float w[3];
        for (int i = 0; i < 3; i++) w[i] = (float)(m[i][0] * c[0] + m[i][1] * c[1] + m[i][2] * c[2]);
        vec3 p = v3_add(origin, v3(w[0], w[1], w[2]));
        b.lo = v3_min(b.lo, p);
        b.hi = v3_max(b.hi, p);
    }
    /* float rounding of the corners must not cut the volume's faces */
    vec3 pad = v3_scale(v3_sub(b.hi, b.lo), 1e-6f);
    pad = v3_add(pad, v3(1e-6f, 1e-6f, 1e-6f));
    b.lo = v3_sub(b.lo, pad);
    b.hi = v3_add(b.hi, pad);
    vi->box = b;
}

rtrt_status volume_attach_steps(rtrt_context *ctx, rtrt_volume *v, rtrt_volume **more, int n)
{
    if (n <= 1) return RTRT_OK;
    v->series = mem_calloc((size_t)n, sizeof *v->series);
    if (!v->series) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    v->series[0] = v;
    for (int k = 1; k < n; k++) v->series[k] = more[k - 1];
    v->steps = n;
    return RTRT_OK;
}

void rtrt_volume_destroy(rtrt_volume *v)
{
    if (!v) return;
    if (v->series) {
        for (int k = 1; k < v->steps; k++) rtrt_volume_destroy(v->series[k]);
        mem_free(v->series);
    }
    volume_dvr_free(v);
    mem_free_pages(v->data, v->data_bytes);
    for (int a = 0; a < 3; a++) mem_free(v->offset[a]);
    for (int l = 0; l < MACRO_LEVELS; l++) mem_free(v->macro[l].minmax);
    mem_free(v);
}

void rtrt_volume_info(const rtrt_volume *v, rtrt_volume_desc *desc, float *mn, float *mx, size_t *bytes)
{
    if (desc) {
        memset(desc, 0, sizeof *desc);
        memcpy(desc->dims, v->dims, sizeof v->dims);
        desc->type = v->type;
        desc->spacing[0] = v->spacing.x;
        desc->spacing[1] = v->spacing.y;
        desc->spacing[2] = v->spacing.z;
        desc->no_bricking = !v->bricked;
    }
    if (desc) desc->steps = v->steps;
    float lo, hi;
    volume_true_range(v, &lo, &hi);
    if (mn) *mn = lo;
    if (mx) *mx = hi;
    if (bytes) {
        size_t b = 0;
        for (int k = 0; k < v->steps; k++) {
            const rtrt_volume *s = volume_step(v, k);
            b += sizeof *s + s->data_bytes;
            for (int a = 0; a < 3; a++) b += (size_t)s->dims[a] * sizeof(size_t);
            for (int l = 0; l < MACRO_LEVELS; l++)
                b += (size_t)s->macro[l].dims[0] * s->macro[l].dims[1] * s->macro[l].dims[2] * 2 * sizeof(float);
        }
        *bytes = b;
    }
}

void volume_true_range(const rtrt_volume *v, float *lo, float *hi)
{
    float smin = v->vmin, smax = v->vmax;
    for (int k = 1; k < v->steps; k++) {
        smin = v->series[k]->vmin < smin ? v->series[k]->vmin : smin;
        smax = v->series[k]->vmax > smax ? v->series[k]->vmax : smax;
    }
    if (v->vscale == 1.0f && v->voffset == 0.0f) {
        /* unscaled: exactly the stored range, as before scales existed */
        *lo = smin;
        *hi = smax;
        return;
    }
    float a = v->vscale * smin + v->voffset, b = v->vscale * smax + v->voffset;
    *lo = a < b ? a : b;
    *hi = a < b ? b : a;
}

rtrt_status rtrt_volume_set_value_scale(rtrt_context *ctx, rtrt_volume *v, float slope, float intercept)
{
    if (!(slope != 0.0f) || !isfinite(slope) || !isfinite(intercept))
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "value scale: slope %g must be finite and non-zero, intercept %g finite",
                        (double)slope, (double)intercept);
    v->vscale = slope;
    v->voffset = intercept;
    return RTRT_OK;
}

void rtrt_volume_value_scale(const rtrt_volume *v, float *slope, float *intercept)
{
    if (slope) *slope = v->vscale;
    if (intercept) *intercept = v->voffset;
}

rtrt_status rtrt_volume_set_transform(rtrt_context *ctx, rtrt_volume *v, const double m[16], rtrt_world_space space)
{
    double l[3][3], r[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) l[i][j] = m[4 * i + j];
    for (int k = 0; k < 12; k++)
        if (!isfinite(m[k])) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "voxel-to-world matrix is not finite");
    if (!inv3(l, r)) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "voxel-to-world matrix is singular");
    float sp[3];
    for (int j = 0; j < 3; j++) {
        sp[j] = (float)sqrt(l[0][j] * l[0][j] + l[1][j] * l[1][j] + l[2][j] * l[2][j]);
        if (!(sp[j] >= 1e-12f) || !isfinite(sp[j]))
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "voxel-to-world matrix: axis %d has length %g", j, (double)sp[j]);
    }
    int diag = l[0][1] == 0 && l[0][2] == 0 && l[1][0] == 0 && l[1][2] == 0 && l[2][0] == 0 && l[2][1] == 0 &&
               l[0][0] > 0 && l[1][1] > 0 && l[2][2] > 0;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 4; j++) v->xform[i][j] = m[4 * i + j];
        v->translation[i] = m[4 * i + 3];
    }
    /* a positive diagonal is a spacing: the axis-aligned path, bit for bit */
    v->has_xform = !diag;
    v->spacing = diag ? v3((float)l[0][0], (float)l[1][1], (float)l[2][2]) : v3(sp[0], sp[1], sp[2]);
    v->space = space;
    return RTRT_OK;
}

rtrt_world_space rtrt_volume_get_transform(const rtrt_volume *v, double m[16])
{
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double e = i == 3 ? (j == 3) : j == 3 ? v->translation[i]
                                         : v->has_xform ? v->xform[i][j]
                                         : i == j ? (double)(i == 0 ? v->spacing.x : i == 1 ? v->spacing.y : v->spacing.z)
                                                  : 0.0;
            m[4 * i + j] = e;
        }
    return v->space;
}

const char *rtrt_volume_axes_code(const rtrt_volume *v, char *buf)
{
    double m[16];
    rtrt_world_space space = rtrt_volume_get_transform(v, m);
    static const char pos[3] = {'R', 'A', 'S'}, neg[3] = {'L', 'P', 'I'};
    int used[3] = {0, 0, 0};
    for (int j = 0; j < 3; j++) {
        /* the column in RAS: an LPS world flips x and y */
        double c[3] = {m[j], m[4 + j], m[8 + j]};
        if (space == RTRT_WORLD_LPS) c[0] = -c[0], c[1] = -c[1];
        int best = -1;
        for (int i = 0; i < 3; i++)
            if (!used[i] && (best < 0 || fabs(c[i]) > fabs(c[best]))) best = i;
        used[best] = 1;
        buf[j] = c[best] >= 0 ? pos[best] : neg[best];
    }
    buf[3] = '\0';
    return buf;
}

int rtrt_volume_steps(const rtrt_volume *v) { return v->steps; }

rtrt_status rtrt_volume_set_spacing(rtrt_context *ctx, rtrt_volume *v, const float spacing[3])
{
    for (int a = 0; a < 3; a++)
        if (!(spacing[a] >= 1e-12f) || !isfinite(spacing[a]))
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "voxel spacing must be positive and finite");
    v->spacing = v3(spacing[0], spacing[1], spacing[2]);
    v->has_xform = 0; /* a spacing given by hand replaces the file's matrix */
    return RTRT_OK;
}

rtrt_volume_style rtrt_volume_style_default(const rtrt_volume *v)
{
    static const rtrt_vec3 palette[RTRT_MAX_ISOVALUES] = RTRT_DEFAULT_ISO_COLORS;
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_ISOSURFACE;
    st.iso_count = 1;
    float vmin, vmax;
    volume_true_range(v, &vmin, &vmax);
    st.iso[0] = floorf(vmin + 0.2f * (vmax - vmin)) + 0.5f;
    for (int i = 0; i < RTRT_MAX_ISOVALUES; i++) {
        st.iso_color[i] = palette[i];
        st.iso_opacity[i] = 1.0f;
    }
    st.window_lo = vmin + 0.05f * (vmax - vmin);
    st.window_hi = vmax > vmin ? vmax : vmin + 1.0f;
    return st;
}

int volume_avx512(void)
{
#ifdef RTRT_HAVE_AVX512
    static _Atomic int avx512 = -1;
    int has = atomic_load_explicit(&avx512, memory_order_relaxed);
    if (has < 0) atomic_store_explicit(&avx512, has = cpu_has_avx512(), memory_order_relaxed);
    return has;
#else
    return 0;
#endif
}

int volume_avx2(void)
{
#ifdef RTRT_HAVE_AVX2
    static _Atomic int avx2 = -1;
    int has = atomic_load_explicit(&avx2, memory_order_relaxed);
    if (has < 0) atomic_store_explicit(&avx2, has = cpu_has_avx2(), memory_order_relaxed);
    return has;
#else
    return 0;
#endif
}

/* volume.c — voxel storage: bricking through per-axis offset tables.
 *
 * Address of voxel (x,y,z) = offset[0][x] + offset[1][y] + offset[2][z].
 * Bricked, the tables interleave brick and in-brick coordinates so a 4x4x4
 * block is contiguous (64 bytes for 8-bit data, one cache line); linear, they
 * are x, y*nx and z*nx*ny. The traversal code is the same for both. */
#include "volume.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/memory.h"
#include "../par/parallel_for.h"

size_t rtrt_voxel_type_size(rtrt_voxel_type t)
{
    switch (t) {
    case RTRT_VOXEL_U8:
    case RTRT_VOXEL_I8: return 1;
    case RTRT_VOXEL_U16:
    case RTRT_VOXEL_I16: return 2;
    case RTRT_VOXEL_F32: return 4;
    }
    return 0;
}

static const char *const type_names[] = {"u8", "i8", "u16", "i16", "f32"};

const char *rtrt_voxel_type_name(rtrt_voxel_type t) { return (unsigned)t < 5 ? type_names[t] : NULL; }

rtrt_status rtrt_voxel_type_parse(const char *name, rtrt_voxel_type *t)
{
    for (int i = 0; i < 5; i++)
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
    case RTRT_VOXEL_U8: return ((const uint8_t *)v->data)[o];
    case RTRT_VOXEL_I8: return ((const int8_t *)v->data)[o];
    case RTRT_VOXEL_U16: return ((const uint16_t *)v->data)[o];
    case RTRT_VOXEL_I16: return ((const int16_t *)v->data)[o];
    case RTRT_VOXEL_F32: return ((const float *)v->data)[o];
    }
    return 0.0f;
}

aabb volume_world_box(const rtrt_volume *v, vec3 origin)
{
    vec3 ext = v3_mul(v3((float)(v->dims[0] - 1), (float)(v->dims[1] - 1), (float)(v->dims[2] - 1)), v->spacing);
    aabb b = {origin, v3_add(origin, ext)};
    return b;
}

void rtrt_volume_destroy(rtrt_volume *v)
{
    if (!v) return;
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
    if (mn) *mn = v->vmin;
    if (mx) *mx = v->vmax;
    if (bytes) {
        size_t b = sizeof *v + v->data_bytes;
        for (int a = 0; a < 3; a++) b += (size_t)v->dims[a] * sizeof(size_t);
        for (int l = 0; l < MACRO_LEVELS; l++)
            b += (size_t)v->macro[l].dims[0] * v->macro[l].dims[1] * v->macro[l].dims[2] * 2 * sizeof(float);
        *bytes = b;
    }
}

rtrt_status rtrt_volume_set_spacing(rtrt_context *ctx, rtrt_volume *v, const float spacing[3])
{
    for (int a = 0; a < 3; a++)
        if (!(spacing[a] >= 1e-12f) || !isfinite(spacing[a]))
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "voxel spacing must be positive and finite");
    v->spacing = v3(spacing[0], spacing[1], spacing[2]);
    return RTRT_OK;
}

rtrt_volume_style rtrt_volume_style_default(const rtrt_volume *v)
{
    static const rtrt_vec3 palette[RTRT_MAX_ISOVALUES] = RTRT_DEFAULT_ISO_COLORS;
    rtrt_volume_style st;
    memset(&st, 0, sizeof st);
    st.mode = RTRT_VOLUME_ISOSURFACE;
    st.iso_count = 1;
    st.iso[0] = floorf(v->vmin + 0.2f * (v->vmax - v->vmin)) + 0.5f;
    for (int i = 0; i < RTRT_MAX_ISOVALUES; i++) {
        st.iso_color[i] = palette[i];
        st.iso_opacity[i] = 1.0f;
    }
    st.window_lo = v->vmin + 0.05f * (v->vmax - v->vmin);
    st.window_hi = v->vmax > v->vmin ? v->vmax : v->vmin + 1.0f;
    return st;
}

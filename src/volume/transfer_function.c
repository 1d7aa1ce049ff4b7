/* transfer_function.c — transfer functions from control points and the
 * built-in presets: validation, the sampled table and its range maxima. */
#include "transfer_function.h"

#include <stdatomic.h>
#include <string.h>

#include "../core/memory.h"
#include "../par/context.h"

/* The opacity a table entry may reach: 1 exactly would be an infinite
 * extinction; this one lets 1e-6 through per unit length. */
#define TF_MAX_OPACITY (1.0f - 1e-6f)

static float srgb_to_linear(float c)
{
    return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f);
}

/* Piecewise-linear value at x of n points of `stride` floats (x first),
 * component k; the end points' values outside. */
static float piecewise(const float *p, int n, int stride, int k, float x)
{
    if (x <= p[0]) return p[k];
    for (int i = 1; i < n; i++) {
        const float *a = p + (size_t)(i - 1) * stride, *b = p + (size_t)i * stride;
        if (x <= b[0]) {
            float w = b[0] > a[0] ? (x - a[0]) / (b[0] - a[0]) : 1.0f;
            return a[k] + (b[k] - a[k]) * w;
        }
    }
    return p[(size_t)(n - 1) * stride + k];
}

static rtrt_status check_points(rtrt_context *ctx, const float *p, int n, int stride, const char *what)
{
    if (!p || n < 1 || n > RTRT_MAX_TF_POINTS)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: between 1 and %d points are needed (got %d)", what,
                        RTRT_MAX_TF_POINTS, p ? n : 0);
    for (int i = 0; i < n; i++) {
        const float *q = p + (size_t)i * stride;
        if (!isfinite(q[0])) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: point %d: value is not finite", what, i);
        if (i > 0 && q[0] < q[-stride])
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: point %d: values must not decrease (%g after %g)", what, i,
                            (double)q[0], (double)q[-stride]);
        for (int k = 1; k < stride; k++)
            if (!(q[k] >= 0.0f && q[k] <= 1.0f))
                return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: point %d: %g is outside [0, 1]", what, i, (double)q[k]);
    }
    return RTRT_OK;
}

rtrt_status rtrt_transfer_function_create(rtrt_context *ctx, const rtrt_tf_desc *desc, rtrt_transfer_function **out)
{
    *out = NULL;
    rtrt_status st = check_points(ctx, desc->rgb_points, desc->rgb_count, 4, "colour points");
    if (st) return st;
    if (desc->opacity_points && (st = check_points(ctx, desc->opacity_points, desc->opacity_count, 2, "opacity points")))
        return st;
    float unit = desc->unit_distance;
    if (!(unit >= 0.0f) || !isfinite(unit))
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "unit distance must be finite and >= 0 (0 = one voxel)");
    int per_voxel = unit == 0.0f;
    if (per_voxel) unit = 1.0f;
    rtrt_transfer_function *tf = mem_calloc(1, sizeof *tf);
    if (!tf) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for a transfer function");
    const float *c = desc->rgb_points;
    int nc = desc->rgb_count;
    float lo = c[0], hi = c[(size_t)(nc - 1) * 4];
    float ramp[4];
    const float *o = desc->opacity_points;
    int no = desc->opacity_count;
    if (!o) { /* ParaView's default: opacity rising linearly over the colours */
        ramp[0] = lo, ramp[1] = 0.0f, ramp[2] = hi, ramp[3] = 1.0f;
        o = ramp;
        no = 2;
    }
    lo = o[0] < lo ? o[0] : lo;
    hi = o[(size_t)(no - 1) * 2] > hi ? o[(size_t)(no - 1) * 2] : hi;
    if (!(hi > lo)) hi = lo + 1.0f;
    static _Atomic uint64_t serials;
    tf->serial = atomic_fetch_add(&serials, 1) + 1;
    tf->lo = lo;
    tf->hi = hi;
    tf->scale = (float)(TF_BINS - 1) / (hi - lo);
    tf->unit = unit;
    tf->per_voxel = per_voxel;
    for (int i = 0; i < TF_BINS; i++) {
        float x = lo + (hi - lo) * ((float)i / (float)(TF_BINS - 1));
        for (int k = 0; k < 3; k++) {
            tf->srgb[i][k] = piecewise(c, nc, 4, k + 1, x);
            tf->mrgb[i][k + 1] = srgb_to_linear(tf->srgb[i][k]);
        }
        float a = piecewise(o, no, 2, 1, x);
        tf->srgb[i][3] = a;
        a = a < TF_MAX_OPACITY ? a : TF_MAX_OPACITY;
        tf->mrgb[i][0] = a > 0.0f ? -log1pf(-a) / unit : 0.0f;
    }
    /* sparse table: level k holds maxima over 2^k bins */
    for (int k = 0; k < TF_LEVELS; k++) {
        tf->range_max[k] = mem_malloc(sizeof(float) * TF_BINS);
        if (!tf->range_max[k]) {
            rtrt_transfer_function_destroy(tf);
            return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for a transfer function");
        }
        for (int i = 0; i < TF_BINS; i++) {
            if (k == 0) {
                tf->range_max[0][i] = tf->mrgb[i][0];
                continue;
            }
            int j = i + (1 << (k - 1));
            float a = tf->range_max[k - 1][i], b = j < TF_BINS ? tf->range_max[k - 1][j] : 0.0f;
            tf->range_max[k][i] = a > b ? a : b;
        }
    }
    *out = tf;
    return RTRT_OK;
}

void rtrt_transfer_function_destroy(rtrt_transfer_function *tf)
{
    if (!tf) return;
    for (int k = 0; k < TF_LEVELS; k++) mem_free(tf->range_max[k]);
    mem_free(tf);
}

void rtrt_transfer_function_eval(const rtrt_transfer_function *tf, float v, float rgba[4])
{
    float x = tf_pos(tf, v);
    int i = (int)x;
    i = i < TF_BINS - 2 ? i : TF_BINS - 2;
    float f = x - (float)i;
    for (int k = 0; k < 4; k++) rgba[k] = tf->srgb[i][k] + (tf->srgb[i + 1][k] - tf->srgb[i][k]) * f;
}

void rtrt_transfer_function_range(const rtrt_transfer_function *tf, float *lo, float *hi)
{
    *lo = tf->lo;
    *hi = tf->hi;
}

/* ---- presets ----
 * ct-bone, ct-muscle and mr-default are 3D Slicer's volume-rendering presets
 * "CT-Bone", "CT-Muscle" and "MR-Default" (Slicer's presets.xml, the
 * values of VTK's vtkVolumeProperty there): Hounsfield units for CT, raw
 * scanner units for MR. ramp is relative: transparent over the bottom 10 %
 * of the range, then a warm grey rising to near white at 60 %, opacity rising
 * linearly to 0.5 at the top. */
typedef struct tf_preset {
    const char *name;
    int relative; /* values are fractions of [value_lo, value_hi] */
    int nc, no;
    float c[6][4];
    float o[6][2];
} tf_preset;

static const tf_preset presets[] = {
    {"ct-bone", 0, 4, 4,
     {{-3024, 0, 0, 0}, {-16.4458f, 0.729412f, 0.254902f, 0.301961f}, {641.385f, 0.905882f, 0.815686f, 0.552941f},
      {3071, 1, 1, 1}},
     {{-3024, 0}, {-16.4458f, 0}, {641.385f, 0.715686f}, {3071, 0.705882f}}},
    {"ct-muscle", 0, 5, 5,
     {{-3024, 0, 0, 0}, {-155.407f, 0.54902f, 0.25098f, 0.14902f}, {217.641f, 0.882353f, 0.603922f, 0.290196f},
      {419.736f, 1, 0.937033f, 0.954531f}, {3071, 0.827451f, 0.658824f, 1}},
     {{-3024, 0}, {-155.407f, 0}, {217.641f, 0.676471f}, {419.736f, 0.833333f}, {3071, 0.803922f}}},
    {"mr-default", 0, 6, 6,
     {{0, 0, 0, 0}, {20, 0.168627f, 0, 0}, {40, 0.403922f, 0.145098f, 0.0784314f}, {120, 0.780392f, 0.607843f, 0.380392f},
      {220, 0.847059f, 0.835294f, 0.788235f}, {1024, 1, 1, 1}},
     {{0, 0}, {20, 0}, {40, 0.15f}, {120, 0.3f}, {220, 0.375f}, {1024, 0.5f}}},
    {"ramp", 1, 3, 3, {{0, 0, 0, 0}, {0.1f, 0.3f, 0.22f, 0.18f}, {0.6f, 1, 0.97f, 0.92f}}, {{0, 0}, {0.1f, 0}, {1, 0.5f}}},
};

const char *rtrt_transfer_function_presets(void) { return "ct-bone, ct-muscle, mr-default, ramp"; }

rtrt_status rtrt_transfer_function_preset(rtrt_context *ctx, const char *name, float value_lo, float value_hi,
                                          rtrt_transfer_function **out)
{
    *out = NULL;
    for (size_t i = 0; i < sizeof presets / sizeof presets[0]; i++) {
        const tf_preset *p = &presets[i];
        if (strcmp(p->name, name) != 0) continue;
        float c[6][4], o[6][2];
        memcpy(c, p->c, sizeof c);
        memcpy(o, p->o, sizeof o);
        if (p->relative) {
            if (!(isfinite(value_lo) && isfinite(value_hi) && value_hi > value_lo))
                return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "preset %s needs a value range lo < hi", name);
            for (int k = 0; k < p->nc; k++) c[k][0] = value_lo + (value_hi - value_lo) * c[k][0];
            for (int k = 0; k < p->no; k++) o[k][0] = value_lo + (value_hi - value_lo) * o[k][0];
        }
        rtrt_tf_desc d = {&c[0][0], p->nc, &o[0][0], p->no, 0.0f};
        return rtrt_transfer_function_create(ctx, &d, out);
    }
    return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown transfer function preset '%s' (presets: %s)", name,
                    rtrt_transfer_function_presets());
}

/* transfer_function.h — the rtrt_transfer_function internals: the control
 * points sampled into a table of TF_BINS entries (linear-light colour and
 * extinction per world unit), and a sparse table of range maxima over the
 * extinction, so the ray marcher asks "is anything visible between values a
 * and b?" in O(1) for every macrocell it meets (empty-space skipping). The
 * table depends on the transfer function only, never on a volume, a step or
 * a shift, so it is built once when the function is made. */
#ifndef RTRT_TRANSFER_FUNCTION_H
#define RTRT_TRANSFER_FUNCTION_H

#include <math.h>

#include "rtrt.h"

#define TF_BINS 4096
#define TF_LEVELS 13 /* log2(TF_BINS) + 1: range maxima over 1, 2, 4, ... TF_BINS bins */

struct rtrt_transfer_function {
    float lo, hi;          /* the control points' value range: bin 0 at lo, bin TF_BINS-1 at hi */
    float scale;           /* (TF_BINS - 1) / (hi - lo) */
    float unit;            /* unit_distance, or 1 when it is one voxel step (per_voxel) */
    int per_voxel;         /* mu is per voxel step: the marcher divides by the volume's smallest spacing */
    float srgb[TF_BINS][4]; /* the piecewise-linear function itself: sRGB colour, opacity per unit */
    /* per bin: extinction per world unit, -ln(1 - opacity) / unit, then the
     * linear-light colour (what is composited): one 16-byte entry, so a
     * sample's lookup is two neighbouring entries, interpolated in 4 lanes */
    _Alignas(16) float mrgb[TF_BINS][4];
    float *range_max[TF_LEVELS]; /* range_max[k][i]: the largest mu over bins [i, i + 2^k) */
    /* unique to this function in the process (never reused, unlike its
     * address): what DVR's per-thread macrocell visibility maps are keyed by */
    uint64_t serial;
};

/* The table position of value v (fractional bin), clamped to [0, TF_BINS-1]. */
static inline float tf_pos(const rtrt_transfer_function *tf, float v)
{
    float x = (v - tf->lo) * tf->scale;
    x = x > 0.0f ? x : 0.0f; /* NaN lands on bin 0 */
    return x < (float)(TF_BINS - 1) ? x : (float)(TF_BINS - 1);
}

/* The largest extinction any value in [a, b] can get, with a bin of margin
 * on both sides (a value rounding a hair outside the range is still
 * covered). 0 means: nothing between a and b is visible. */
static inline float tf_max_mu(const rtrt_transfer_function *tf, float a, float b)
{
    int i0 = (int)tf_pos(tf, a) - 1, i1 = (int)tf_pos(tf, b) + 2;
    i0 = i0 > 0 ? i0 : 0;
    i1 = i1 < TF_BINS - 1 ? i1 : TF_BINS - 1;
    if (!(b >= a)) return INFINITY; /* NaN bounds: assume visible */
    unsigned n = (unsigned)(i1 - i0 + 1);
    int k = 31 - __builtin_clz(n);
    float m0 = tf->range_max[k][i0], m1 = tf->range_max[k][i1 + 1 - (1 << k)];
    return m0 > m1 ? m0 : m1;
}

#endif

/* iso_occupancy.h — the macrocells that can hold an isovalue of a set, as
 * bits: what the isosurface walk asks of every block it meets, answered
 * from a bit a block (14 kB for the engine CT's level 0) rather than its
 * range (900 kB of floats), and the empty level-0 blocks' distance to the
 * nearest that is not (macro_distances), from which the walk leaves a
 * cube of empty blocks in one jump (volume_trace.h: dda_jump). Built for an isovalue set the first time a thread walks
 * it (the engine CT's 115 k level-0 blocks: a fraction of a millisecond,
 * each thread its own, so no frame waits on another's build and nothing is
 * shared), kept for the last few sets, so an isovalue may change every
 * frame. A bit is the walk's own range test on the same floats, so the
 * walk enters the same blocks and finds the same hits. Internal to
 * src/volume/. */
#ifndef RTRT_ISO_OCCUPANCY_H
#define RTRT_ISO_OCCUPANCY_H

#include "volume.h"

typedef struct iso_occ {
    /* a bit a block (x fastest, as the ranges), level 0 then level 1 */
    uint32_t *l0, *l1;
    /* level 0's distance map (macro_distances); NULL: none (no jumps) */
    uint8_t *dist;
} iso_occ;

/* The calling thread's map of v (stored units) for isovalues iso[0..n-1],
 * built if need be; NULL when none can be kept (then the walk reads the
 * ranges, with the same answers). Valid until this thread's next call. */
const iso_occ *iso_occ_map(const rtrt_volume *v, const float *iso, int n);

static inline int iso_occ_bit(const uint32_t *bits, size_t id) { return (int)(bits[id >> 5] >> (id & 31) & 1u); }

#endif

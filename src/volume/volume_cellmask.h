/* volume_cellmask.h — for one set of isovalues, which cells of each
 * level-0 macrocell hold one of them: 64 bits a block (its 4x4x4 cells),
 * found the first time a ray enters the block and kept while the
 * isovalues stay (or move a little: then for intervals round them); none
 * for a frame whose isovalues jumped (issue 12).
 *
 * Why: in a block whose range holds an isovalue, most of the cells a ray
 * crosses do not (on the MRI 7 in 10); each of them cost the walk its 8
 * corners, their min and max and a compare. With the mask the walk tests a
 * bit and fetches corners only for the cells that pass: the same cells
 * reach iso_visit_cell's tests, so every hit keeps its bits.
 *
 * Why lazily, per block: a new isovalue then costs only the blocks rays
 * reach, not a pass over the volume. Why none after a jump: masks made for
 * one frame cost more to fill than they save (the 1 GiB phantom's sweep:
 * 10 ms a frame).
 * Why per frame slot (frame_state), not per volume: a slot's masks change
 * only while no worker renders it (the renderer prepares one slot while the
 * workers render the other), so the generation a worker reads is fixed for
 * its frame; the fill itself is a pure function of the block, so two
 * workers filling one block store the same bits. */
#ifndef RTRT_VOLUME_CELLMASK_H
#define RTRT_VOLUME_CELLMASK_H

#include <stdatomic.h>
#include <stdint.h>

#include "volume.h"

/* One level-0 block's mask: its bits are valid when gen is the mask's. */
typedef struct cellmask_entry {
    _Atomic uint64_t bits; /* bit x + 4 y + 16 z: cell (4 bx + x, 4 by + y, 4 bz + z) meets an isovalue's interval */
    _Atomic uint32_t gen;
    uint32_t pad_;
} cellmask_entry;

typedef struct volume_cellmask {
    const rtrt_volume *v;                 /* the volume (time step) the entries describe */
    int iso_n;                            /* 0: no masks for the frames to come */
    /* isovalue k's interval: a cell's bit is set where its corners' range
     * meets one (a superset of the cells that hold isovalue k, which
     * iso_visit_cell tests itself, so any isovalue inside its interval may
     * use the masks); [iso, iso] while the isovalues stay, widened to
     * +-1/64 of the value range while they move, so that a sweep refills
     * them every few frames rather than every frame. Stored units, as
     * vtrace_begin makes the isovalues for a first hit. */
    float lo[RTRT_MAX_ISOVALUES], hi[RTRT_MAX_ISOVALUES];
    float last[RTRT_MAX_ISOVALUES];       /* the isovalues of the last prepare */
    int last_n;                           /* their count (0: none yet) */
    int wide;                             /* lo < hi somewhere */
    uint32_t gen;                         /* >= 1 once prepared */
    size_t blocks;                        /* entries: the level-0 macrocells of v */
    cellmask_entry *e;
} volume_cellmask;

/* Makes *cm describe style st of vi for the frames to come: allocates it
 * on first use, and starts a new generation when the volume step changed,
 * an isovalue left its interval, or the isovalues stopped moving under
 * wide masks. Call only while no ray reads *cm. Leaves *cm NULL
 * (the walk then tests every cell's corners) for a style that is not an
 * isosurface, or without memory. */
void volume_cellmask_prepare(volume_cellmask **cm, const volume_instance *vi, const rtrt_volume_style *st);
void volume_cellmask_free(volume_cellmask *cm);
/* Tests: off, volume_cellmask_prepare frees *cm and leaves it NULL (every
 * cell's corners tested, as before the masks). */
void volume_cellmask_enable(int on);

/* Block b's bits for cm's isovalues: computed and published here the first
 * time in a generation (volume_cellmask.c), else read. */
uint64_t volume_cellmask_fill(const volume_cellmask *cm, size_t b);
static inline uint64_t volume_cellmask_bits(const volume_cellmask *cm, size_t b)
{
    const cellmask_entry *e = &cm->e[b];
    if (atomic_load_explicit(&e->gen, memory_order_acquire) == cm->gen)
        return atomic_load_explicit(&e->bits, memory_order_relaxed);
    return volume_cellmask_fill(cm, b);
}

#endif

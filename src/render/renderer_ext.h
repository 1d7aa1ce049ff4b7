/* renderer_ext.h — the seam for a driver outside the renderer (the MPI
 * ranks of src/dist/): it borrows one of the renderer's frame slots. begin
 * freezes the frame into the slot (frame state, a job list built for
 * `workers` workers in all, room for the job records) and hands back
 * where the tiles go; the driver renders, then end closes the slot with the
 * driver's figures, so rtrt_renderer_read_rgba, _stats and _progress see the
 * frame as if the renderer had rendered it. */
#ifndef RTRT_RENDERER_EXT_H
#define RTRT_RENDERER_EXT_H

#include "../par/jobqueue.h"
#include "frame_state.h"
#include "tile_kernel.h"

typedef struct renderer_ext_frame {
    const frame_state *state;
    tile_target target;       /* the slot's RGBA8 and the shared accumulation */
    const jobq *queue;        /* the frame's jobs (jobq_build for `workers`) */
    rtrt_job_record *records; /* queue->job_count of them, the driver's to fill */
} renderer_ext_frame;

rtrt_context *renderer_ext_context(rtrt_renderer *r);
const rtrt_scene *renderer_ext_scene(const rtrt_renderer *r);

/* Finishes any frame in flight, then prepares the next slot. */
rtrt_status renderer_ext_begin(rtrt_renderer *r, const rtrt_frame_desc *desc, int workers, renderer_ext_frame *out);

/* Closes the slot begin prepared. ok: a whole image (else the renderer
 * has no readable frame). busy/wait: `threads` entries (at most
 * RTRT_MAX_THREADS); jobs: job_count records copied into the slot. */
rtrt_status renderer_ext_end(rtrt_renderer *r, int ok, int threads, const uint64_t *busy, const uint64_t *wait,
                             uint64_t frame_ns, uint64_t rays, const rtrt_job_record *jobs, int job_count);

#endif

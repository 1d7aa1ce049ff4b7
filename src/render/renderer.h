/* renderer.h — the rtrt_renderer internals shared by the framed loop
 * (renderer.c) and frameless rendering (frameless.c). */
#ifndef RTRT_RENDERER_H
#define RTRT_RENDERER_H

#include <pthread.h>
#include <stdatomic.h>

#include "../par/jobqueue.h"
#include "../par/pool.h"
#include "camera.h"
#include "framebuffer.h"
#include "shade.h"

typedef struct worker_stats {
    _Alignas(64) uint64_t busy_ns;
    uint64_t rays;
    uint64_t start_ns, finish_ns;
    int cancelled; /* this worker stopped claiming on a cancel request */
} worker_stats;

typedef struct frame_slot {
    struct rtrt_renderer *r;
    rtrt_frame_desc desc;
    camera_basis cam;
    shade_settings shade;
    jobq queue;
    uint8_t *rgba; /* this slot's tile-major RGBA8 */
    uint32_t sample_base; /* samples accumulated before this frame */
    rtrt_volume_style *styles;
    worker_stats *ws;
    rtrt_job_record *records;
    uint32_t records_cap;
    uint64_t busy[RTRT_MAX_THREADS];
    uint64_t wait[RTRT_MAX_THREADS];
    uint64_t frame_ns, rays;
    int threads;
    int cancelled; /* some worker saw a cancel request and stopped claiming */
    int tainted;   /* launched on top of a cancelled frame: never a whole image (master only) */
    /* tiles rendered so far, for progress: workers add every 16 tiles and
     * at a job's end, so the counter costs about one atomic per job */
    _Alignas(64) atomic_uint tiles_done;
    char pad_[64 - sizeof(atomic_uint)];
} frame_slot;

struct rtrt_renderer {
    rtrt_context *ctx;
    const rtrt_scene *scene;
    framebuffer fb; /* accum and AOVs; RGBA8 lives per slot */
    uint8_t *slot_rgba[2];
    frame_slot slot[2];
    unsigned submitted;
    int in_flight;     /* slot being rendered, or -1 */
    int done;          /* slot of the last completed frame, or -1 */
    uint32_t samples;  /* samples in the accumulation buffer */
    struct frameless *fl; /* frameless rendering in progress, or NULL */
};


struct frameless;

/* sRGB encoding through a table (filled by srgb_init). */
extern uint8_t srgb_lut[4097];
void srgb_init(void);
static inline uint8_t to_srgb(float c)
{
    /* written so that NaN fails both comparisons and lands on 0 */
    c = c > 0.0f ? c : 0.0f;
    c = c < 1.0f ? c : 1.0f;
    return srgb_lut[(int)(c * 4096.0f + 0.5f)];
}

/* One pixel's colour for sample index `sample` (jittered unless 0). */
vec3 render_pixel(const camera_basis *cam, const shade_settings *ss, trace_ctx *tc, int x, int y, uint32_t sample,
                  shade_aov *aov);
void render_tile(frame_slot *fs, trace_ctx *tc, uint32_t tile);

#endif

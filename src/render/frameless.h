/* frameless.h — rendering with no frame barrier (RTRT.md §4), a driver over
 * the tile kernel's pixel: each worker loops over its own scattered pixels
 * until stopped, and the display reads whatever is there. The renderer
 * owns one while rtrt_frameless_start..stop runs; this module knows no
 * renderer. */
#ifndef RTRT_FRAMELESS_H
#define RTRT_FRAMELESS_H

#include "frame_state.h"

typedef struct frameless frameless;

/* Starts the workers of ctx's pool on `first` (copied), blending each new
 * pixel over the old by `blend` in [0, 1). */
rtrt_status frameless_start(rtrt_context *ctx, const rtrt_scene *scene, const frame_state *first, float blend,
                            frameless **out);
/* Publishes a camera and the scene's current background and volume styles;
 * returns the new version (the old one if the camera is degenerate). */
uint64_t frameless_update(frameless *fl, const rtrt_camera *camera);
uint64_t frameless_seen_ns(const frameless *fl, uint64_t version);
uint64_t frameless_pixels(const frameless *fl);
void frameless_passes(const frameless *fl, uint64_t *least, uint64_t *most);
void frameless_read_rgba(const frameless *fl, uint8_t *rgba);
/* Stops and joins the workers, then frees fl. */
void frameless_stop(frameless *fl);

#endif

/* shade_dvr.h — compositing a DVR volume with what is around it. */
#ifndef RTRT_SHADE_DVR_H
#define RTRT_SHADE_DVR_H

#include "shade.h"

#include "../volume/volume_dvr.h"

/* The colour along r where its closest hit h is a DVR volume's entry: the
 * closest thing behind the entry with the volume hidden (geometry,
 * isosurfaces, slices and other volumes inside or beyond it), the march
 * from the entry to that depth (or the exit), and the colour behind seen
 * through the march's transmittance, unless the march stopped early. The
 * volume stays hidden for every ray traced behind it (so a mirror behind a
 * DVR volume does not reflect that volume; past the 64 volumes
 * trace_ctx.hidden_volumes holds, what is behind starts at the exit). AOVs: depth where the opacity
 * first reaches 0.5 (normal facing the eye), else those of what is behind. */
vec3 shade_dvr(trace_ctx *tc, const shade_settings *ss, ray *r, const hit *h, int depth, float weight, int layers,
               shade_aov *aov);

/* Marches ahead, side by side, the DVR hits among the rays r (lanes in
 * `found` hit, h their closest hits) that enter the first such lane's
 * volume, into pre; returns those lanes. Set tc->dvr_pre = &pre[l] before
 * shading lane l's hit: shade_dvr then takes that march (the same bits as
 * its own) instead of marching. */
unsigned shade_dvr_prepare(trace_ctx *tc, const ray *r, const hit *h, unsigned found, dvr_result *pre);

#endif

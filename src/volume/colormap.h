/* colormap.h — the colour maps MIP and slices show values through: tables
 * of COLORMAP_N entries, sRGB and linear light, built once. */
#ifndef RTRT_COLORMAP_H
#define RTRT_COLORMAP_H

#include "rtrt.h"

#define COLORMAP_N 256

/* Linear-light colour of map at t in [0, 1] (clamped; NaN gives 0). Grey is
 * t itself, as MIP always showed it. */
void colormap_linear(rtrt_colormap map, float t, float rgb[3]);

#endif

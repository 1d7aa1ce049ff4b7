/* colormap.h — the colour maps MIP and slices show values through: tables
 * of COLORMAP_N entries, sRGB and linear light, built once. */
#ifndef RTRT_COLORMAP_H
#define RTRT_COLORMAP_H

#include <stdatomic.h>

#include "rtrt.h"

#define COLORMAP_N 256

extern float colormap_tables_linear[RTRT_COLORMAP_COUNT][COLORMAP_N][3];
extern atomic_int colormap_ready; /* the tables are built (release after the build) */
void colormap_build(void);

/* Linear-light colour of map at t in [0, 1] (clamped; NaN gives 0). Grey is
 * t itself, as MIP always showed it. Inline, with an acquire load in front
 * of the one-time build instead of a pthread_once call: slices and MIP call
 * it once a pixel. */
static inline void colormap_linear(rtrt_colormap map, float t, float rgb[3])
{
    t = t > 0.0f ? t : 0.0f;
    t = t < 1.0f ? t : 1.0f;
    if (map == RTRT_COLORMAP_GREY) { /* exactly t, as the grey MIP always was */
        rgb[0] = rgb[1] = rgb[2] = t;
        return;
    }
    if (!atomic_load_explicit(&colormap_ready, memory_order_acquire)) colormap_build();
    const float(*table)[3] = colormap_tables_linear[(unsigned)map < RTRT_COLORMAP_COUNT ? map : 0];
    float x = t * (float)(COLORMAP_N - 1);
    int i = (int)x;
    i = i < COLORMAP_N - 2 ? i : COLORMAP_N - 2;
    float f = x - (float)i;
    for (int k = 0; k < 3; k++) rgb[k] = table[i][k] + (table[i + 1][k] - table[i][k]) * f;
}

#endif

/* surface.h — the shading view of a hit: where, which way the surface
 * faces, and its material there. Every primitive and the volumes fill one;
 * the shader reads only this. */
#ifndef RTRT_SURFACE_H
#define RTRT_SURFACE_H

#include "../core/vec.h"
#include "rtrt.h"

typedef struct surface {
    vec3 p;
    vec3 n; /* unit shading normal, facing the incoming ray */
    rtrt_material m;
    float opacity;
    int emissive; /* MIP: m.color is the final colour */
    int inside;   /* the ray hit the back of the surface (leaving a closed object) */
} surface;

#endif

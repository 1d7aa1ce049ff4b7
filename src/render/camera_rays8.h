/* camera_rays8.h — the primary rays of eight image points at once for the
 * tile kernel's packets (camera_rays8.c, AVX2): each ray what
 * ray_make(cb->eye, camera_dir(cb, px[k], py[k]), 0, INFINITY) makes, bit
 * for bit. A pinhole camera only (not cb->ortho), and only on a CPU with
 * AVX2 (the caller traces packets, so the scene committed the 8-wide tree). */
#ifndef RTRT_CAMERA_RAYS8_H
#define RTRT_CAMERA_RAYS8_H

#include "../geom/ray.h"
#include "camera.h"

/* soa, where not NULL, gets the same rays axis by axis (the packet walk's input). */
void camera_rays8(const camera_basis *cb, const float px[8], const float py[8], ray r[8], ray8_soa *soa);

#endif

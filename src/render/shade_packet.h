/* shade_packet.h — the per-light work of a packet's eight primary hits done
 * together before each pixel is shaded (shade_packet.c, built with the AVX2
 * flags of scene_trace8.c): their surfaces, and toward every point light
 * the direction, the cosine and the shadow ray's answer, the rays made
 * eight at a time with the scalar code's operations in its order (so each
 * is ray_make's bit for bit) and their shadow answers from the shadow
 * packet (scene_occluded_packet). shade_trace_pre then shades each pixel
 * as shade_trace_hit would, reading these instead of computing them: the
 * same floats in the same order, so the same colour bit for bit. */
#ifndef RTRT_SHADE_PACKET_H
#define RTRT_SHADE_PACKET_H

#include "shade.h"

/* Fills pre[l] for the lanes in `found` (their hits h[l] of rays r[l], as
 * scene_intersect_packet left them) and returns the lanes filled. Only
 * where scene_packet_ok(tc) (so on CPUs with AVX2). */
unsigned shade_prepare_packet(trace_ctx *tc, const shade_settings *ss, const ray r[8], const hit h[8], unsigned found,
                              shade_pre pre[8]);

#endif

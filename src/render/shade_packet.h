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

/* Packets a tile holds (its 4x2 blocks). */
#define SHADE_TILE_PACKETS 16

/* Fills pre[p][l] for the lanes in found[p] of the tile's n packets (their
 * hits h[p][l] of rays r[p][l], as scene_intersect_packet left them). The
 * shadow rays of the whole tile toward one light are bounded together, and
 * where the bounds allow, one walk of the tree lists the leaves any of them
 * may reach (scene_leaf_list_build), which each packet then tests
 * (scene_occluded_list); else each packet walks the tree
 * (scene_occluded_packet). Only where scene_packet_ok(tc) (so on CPUs with
 * AVX2): without it, fills nothing and must not be called. */
void shade_prepare_tile(trace_ctx *tc, const shade_settings *ss, int n, const ray r[][8], const hit h[][8],
                        const unsigned found[], shade_pre pre[][8]);

#endif

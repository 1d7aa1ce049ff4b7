/* scene_packet.h — closest hits of eight rays at once through the 8-wide
 * BVH (scene_trace8_packet.c, built with the AVX2 flags of scene_trace8.c):
 * the primary rays of a 4x2 pixel block walk the tree together, one node
 * fetch, one stack entry and one visiting order for all of them, each lane
 * keeping its own interval and its own slab and triangle tests. The answer
 * of every lane is scene_intersect's bit for bit (distance, primitive,
 * barycentrics): a lane's box and triangle tests are the single ray's
 * arithmetic, a box is skipped for a lane only where the single ray's test
 * would skip it, and a lane that meets an exact tie between two primitives
 * (where the winner depends on the visiting order) is traced again alone.
 * Only for scenes of surfaces on the built-in 8-wide tree: volumes and the
 * Embree backend take the single-ray path (scene_packet_ok). */
#ifndef RTRT_SCENE_PACKET_H
#define RTRT_SCENE_PACKET_H

#include "scene.h"

#define SCENE_PACKET_W 8 /* rays a packet */

/* Whether tc's scene may be traced in packets: the 8-wide tree (so the CPU
 * has AVX2: commit checked it; this test itself must not need AVX), no
 * volumes (their hit depends on the frame's styles and hidden set), not the
 * Embree backend, and a tree with inner nodes. */
static inline int scene_packet_ok(const trace_ctx *tc)
{
    const rtrt_scene *s = tc->scene;
    return s->wide8 && !s->use_embree && s->volumes_count == 0 && s->tree.prim_count > 0 && s->tree8.root_count == 0;
}

/* The closest hits of the lanes in `active` (bit i: r[i], prepared by
 * ray_make): what scene_intersect(tc, &r[i], &h[i]) would return and leave
 * in r[i].tmax and h[i], for each lane, as a mask of the lanes that hit.
 * soa, where not NULL, holds the same rays axis by axis (ray8_soa: their
 * maker's vectors), else they are gathered from r.
 * Counts one ray a lane in tc->rays. Only where scene_packet_ok(tc). */
unsigned scene_intersect_packet(trace_ctx *tc, ray r[SCENE_PACKET_W], const ray8_soa *soa, hit h[SCENE_PACKET_W],
                                unsigned active);

/* The shadow rays of the lanes in `active` (bit i: r[i], prepared by
 * ray_make), as a mask of the lanes that scene_occluded(tc, &r[i], blocker)
 * finds blocked: one answer a lane, the same yes or no (any-hit answers do
 * not depend on the order primitives are tested in). blocker is the
 * lights' memo as there (tested for each lane first, set to a blocker
 * found). Counts one ray a lane. Only where scene_packet_ok(tc). */
unsigned scene_occluded_packet(trace_ctx *tc, const ray r[SCENE_PACKET_W], const ray8_soa *soa, unsigned active,
                               uint32_t *blocker);

/* Bounds of many rays axis by axis: origins in [olo, ohi], reciprocal
 * directions in [ilo, ihi] (each finite and of one sign, else ok is 0),
 * intervals within [tmin_lo, tmax_hi]. */
typedef struct scene_ray_bounds {
    float olo[3], ohi[3], ilo[3], ihi[3], tmin_lo, tmax_hi;
    int ok;
} scene_ray_bounds;

/* The bounds of the rays of lanes lanes[p] of soa[p], p < n (tmin_lo 0:
 * every ray must start at 0; ok 0 where a ray is not finite or starts
 * elsewhere, or an axis has both signs). */
void scene_bounds_of(const ray8_soa *soa, const unsigned *lanes, int n, scene_ray_bounds *b);

/* The leaves that some ray within a tile's bounds may reach, found by one
 * walk of the tree with the interval test: the shadow rays of a whole tile
 * toward one point light then test only these (scene_occluded_list), and
 * so do its primary rays (scene_intersect_list). */
#define SCENE_LIST_LEAVES 48 /* a multiple of 8: the boxes are tested eight at a time */
typedef struct scene_leaf_list {
    int n; /* leaves in the list; -1: more than SCENE_LIST_LEAVES, or bounds not ok (walk each packet instead) */
    uint32_t node[SCENE_LIST_LEAVES];
    uint8_t slot[SCENE_LIST_LEAVES];
    /* leaf k's box (its node's slot), axis by axis: lo x, y, z, hi x, y, z; a packet's rays
     * drop the leaves none of them can reach eight at a time before testing the rest lane by lane */
    float box[6][SCENE_LIST_LEAVES] __attribute__((aligned(32)));
} scene_leaf_list;

/* The leaves of tc's tree that a ray within b may reach. Only where scene_packet_ok(tc). */
void scene_leaf_list_build(const trace_ctx *tc, const scene_ray_bounds *b, scene_leaf_list *out);

/* scene_occluded_packet for rays within the bounds `list` was built for
 * (list->n >= 0): the same answers, each lane testing the listed leaves
 * its own slab test passes (any leaf its walk would reach is listed).
 * soa (required here) holds the rays axis by axis. */
unsigned scene_occluded_list(trace_ctx *tc, const scene_leaf_list *list, const ray r[SCENE_PACKET_W],
                             const ray8_soa *soa, unsigned active, uint32_t *blocker);

/* scene_intersect_packet for rays within the bounds `list` was built for
 * (list->n >= 0, soa required): the same answers, each lane testing the
 * listed leaves its own slab test passes at its current tmax (the leaf
 * that holds its nearest hit is listed and passes), ties retraced alone. */
unsigned scene_intersect_list(trace_ctx *tc, const scene_leaf_list *list, ray r[SCENE_PACKET_W], const ray8_soa *soa,
                              hit h[SCENE_PACKET_W], unsigned active);

#endif

/* scene_trace.h — the per-primitive tests both BVH traversals share: the
 * 4-wide SSE one (scene_trace.c) and the 8-wide AVX2 one (scene_trace8.c,
 * built with its own flags). Static inline, so each is compiled for the
 * instruction set of the file it lands in. */
#ifndef RTRT_SCENE_TRACE_H
#define RTRT_SCENE_TRACE_H

#include "../volume/volume.h"
#include "scene.h"

/* A shape's hit as the scene records it; shrinks r->tmax. */
static inline void record_hit(const prim_hit *ph, uint32_t ref, ray *r, hit *h)
{
    h->t = ph->t;
    h->u = ph->u;
    h->v = ph->v;
    h->prim = ref;
    h->sub = ph->part;
    r->tmax = ph->t;
}

/* The shapes kept beside the BVH (planes): every ray tests them all. */
static inline int unbounded_closest(const rtrt_scene *s, ray *r, hit *h)
{
    int found = 0;
#define UNBOUNDED_CLOSEST_(KIND, name, plural, shading, params)                \
    for (uint32_t i = 0; !KIND##_IN_BVH && i < s->plural##_count; i++) {      \
        prim_hit ph = {0};                                                    \
        if (name##_hit(&s->plural[i], r, &ph)) {                              \
            record_hit(&ph, PRIM_REF(PRIM_##KIND, i), r, h);                  \
            found = 1;                                                        \
        }                                                                     \
    }
    RTRT_SHAPE_LIST(UNBOUNDED_CLOSEST_, RTRT_SHAPE_NO_PARAMS_)
#undef UNBOUNDED_CLOSEST_
    return found;
}

/* Whether a shape kept beside the BVH (planes) blocks r. */
static inline int unbounded_occluded(const rtrt_scene *s, const ray *r)
{
#define UNBOUNDED_ANY_(KIND, name, plural, shading, params)               \
    for (uint32_t i = 0; !KIND##_IN_BVH && i < s->plural##_count; i++) { \
        prim_hit ph;                                                     \
        if (name##_hit(&s->plural[i], r, &ph)) return 1;                 \
    }
    RTRT_SHAPE_LIST(UNBOUNDED_ANY_, RTRT_SHAPE_NO_PARAMS_)
#undef UNBOUNDED_ANY_
    return 0;
}

/* Tests one primitive of the BVH; on a closer hit fills h and shrinks r->tmax. */
static inline int prim_closest(trace_ctx *tc, uint32_t ref, ray *r, hit *h)
{
    const rtrt_scene *s = tc->scene;
    uint32_t i = PRIM_INDEX(ref);
    prim_hit ph = {0};
    switch (PRIM_TYPE(ref)) {
#define CLOSEST_CASE_(KIND, name, plural, shading, params)                   \
    case PRIM_##KIND:                                                       \
        if (!KIND##_IN_BVH || !name##_hit(&s->plural[i], r, &ph)) return 0; \
        break;
        RTRT_SHAPE_LIST(CLOSEST_CASE_, RTRT_SHAPE_NO_PARAMS_)
#undef CLOSEST_CASE_
    case PRIM_VOLUME:
        if (scene_volume_hidden(tc, i)) return 0;
        return volume_intersect(&s->volumes[i], &tc->styles[i], scene_cellmask(tc, i), r, h, ref);
    default:
        return 0;
    }
    record_hit(&ph, ref, r, h);
    return 1;
}

/* Whether one primitive of the BVH blocks r (any opaque hit). */
static inline int prim_occludes(trace_ctx *tc, uint32_t ref, const ray *r)
{
    const rtrt_scene *s = tc->scene;
    uint32_t i = PRIM_INDEX(ref);
    prim_hit ph;
    switch (PRIM_TYPE(ref)) {
#define ANY_CASE_(KIND, name, plural, shading, params) \
    case PRIM_##KIND: return KIND##_IN_BVH && name##_hit(&s->plural[i], r, &ph);
        RTRT_SHAPE_LIST(ANY_CASE_, RTRT_SHAPE_NO_PARAMS_)
#undef ANY_CASE_
    case PRIM_VOLUME: return volume_occluded(&s->volumes[i], &tc->styles[i], scene_cellmask(tc, i), r);
    }
    return 0;
}

#if defined(__AVX2__)
/* The AVX2 files' (scene_trace8.c, scene_trace8_packet.c) any-hit test of a
 * leaf of triangles packed as one triangle8. */
/* Whether a packed leaf blocks r; the blocking triangle's ref + 1 into *by. */
static inline int pack8_occluded(const rtrt_scene *s, uint32_t pack, uint32_t count, const ray *r, uint32_t *by)
{
    const triangle8 *q = &s->tri8[pack];
    float t[8], u[8], v[8];
    int edge, mask = triangle8_intersect(q, (1 << count) - 1, r, t, u, v, &edge);
    if (mask) {
        *by = PRIM_REF(PRIM_TRIANGLE, q->index[__builtin_ctz((unsigned)mask)]) + 1;
        return 1;
    }
    while (edge) {
        int lane = __builtin_ctz((unsigned)edge);
        edge &= edge - 1;
        prim_hit ph;
        if (triangle_hit(&s->triangles[q->index[lane]], r, &ph)) {
            *by = PRIM_REF(PRIM_TRIANGLE, q->index[lane]) + 1;
            return 1;
        }
    }
    return 0;
}
#endif

/* The 8-wide AVX2 traversal (scene_trace8.c): what scene_intersect and
 * scene_occluded do past the planes and the Embree branch when s->wide8. */
int scene_intersect8(trace_ctx *tc, ray *r, hit *h);
int scene_occluded8(trace_ctx *tc, const ray *r, uint32_t *blocker);

#endif

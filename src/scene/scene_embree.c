/* scene_embree.c — an rtrt_scene in Embree (see scene_embree.h). */
#include "scene_embree.h"

#include "../accel/embree_scene.h"
#include "../volume/volume.h"

/* What a query carries to the user geometry: the frame's trace context (the
 * scene, the volume styles) and the hit being filled. */
typedef struct scene_query {
    trace_ctx *tc;
    hit *h;
} scene_query;

/* Per shape kind: bounds, closest hit (filling the query's hit as
 * scene_trace.c's record_hit does) and any hit, over the scene's array. */
#define EMBREE_SHAPE_FNS_(KIND, name, plural, shading, params)                                  \
    static aabb name##_eb_bounds(const void *user, uint32_t i)                                  \
    {                                                                                           \
        const rtrt_scene *s = user;                                                             \
        return name##_bounds(&s->plural[i]);                                                    \
    }                                                                                           \
    static int name##_eb_intersect(void *query, const void *user, uint32_t i, ray *r)           \
    {                                                                                           \
        const rtrt_scene *s = user;                                                             \
        scene_query *q = query;                                                                 \
        prim_hit ph = {0};                                                                      \
        if (!name##_hit(&s->plural[i], r, &ph)) return 0;                                       \
        q->h->t = ph.t;                                                                         \
        q->h->u = ph.u;                                                                         \
        q->h->v = ph.v;                                                                         \
        q->h->prim = PRIM_REF(PRIM_##KIND, i);                                                  \
        q->h->sub = ph.part;                                                                    \
        r->tmax = ph.t;                                                                         \
        return 1;                                                                               \
    }                                                                                           \
    static int name##_eb_occluded(void *query, const void *user, uint32_t i, const ray *r)      \
    {                                                                                           \
        const rtrt_scene *s = user;                                                             \
        (void)query;                                                                            \
        prim_hit ph;                                                                            \
        return name##_hit(&s->plural[i], r, &ph);                                               \
    }
RTRT_SHAPE_LIST(EMBREE_SHAPE_FNS_, RTRT_SHAPE_NO_PARAMS_)
#undef EMBREE_SHAPE_FNS_

/* Volumes: rtrt's own traversal with the frame's style of each. */
static aabb volume_eb_bounds(const void *user, uint32_t i)
{
    const rtrt_scene *s = user;
    return s->volumes[i].box;
}

static int volume_eb_intersect(void *query, const void *user, uint32_t i, ray *r)
{
    const rtrt_scene *s = user;
    scene_query *q = query;
    if (scene_volume_hidden(q->tc, i)) return 0;
    return volume_intersect(&s->volumes[i], &q->tc->styles[i], scene_cellmask(q->tc, i), r, q->h, PRIM_REF(PRIM_VOLUME, i));
}

static int volume_eb_occluded(void *query, const void *user, uint32_t i, const ray *r)
{
    const rtrt_scene *s = user;
    const scene_query *q = query;
    return volume_occluded(&s->volumes[i], &q->tc->styles[i], scene_cellmask(q->tc, i), r);
}

void scene_embree_free(rtrt_scene *s)
{
    embree_scene_destroy(s->embree);
    s->embree = NULL;
}

size_t scene_embree_bytes(const rtrt_scene *s) { return s->embree ? embree_scene_bytes(s->embree) : 0; }

rtrt_status scene_embree_build(rtrt_scene *s)
{
    if (s->embree) return RTRT_OK;
    embree_scene *es = embree_scene_create(s->ctx);
    if (!es) return RTRT_ERR_UNSUPPORTED;
    uint32_t id;
    int rc = 0;
    s->embree_triangles = UINT32_MAX;
    if (s->triangles_count) {
        rc = embree_scene_add_triangles(es, &s->triangles[0].v0.x, sizeof *s->triangles, s->triangles_count, &id);
        s->embree_triangles = id;
    }
    /* the other bounded kinds in list order, then the volumes */
#define EMBREE_ADD_USER_(KIND, name, plural, shading, params)                                          \
    if (!rc && PRIM_##KIND != PRIM_TRIANGLE && KIND##_IN_BVH && s->plural##_count)                    \
        rc = embree_scene_add_user(es, s->plural##_count, s, name##_eb_bounds, name##_eb_intersect,   \
                                   name##_eb_occluded, &id);
    RTRT_SHAPE_LIST(EMBREE_ADD_USER_, RTRT_SHAPE_NO_PARAMS_)
    EMBREE_ADD_USER_(VOLUME, volume, volumes, OWN, )
#undef EMBREE_ADD_USER_
    if (!rc) rc = embree_scene_commit(es);
    if (rc) {
        embree_scene_destroy(es);
        const char *why = s->ctx->error;
        if (!*why) ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "embree: cannot build the scene");
        return RTRT_ERR_OUT_OF_MEMORY;
    }
    s->embree = es;
    return RTRT_OK;
}

int scene_embree_intersect(trace_ctx *tc, ray *r, hit *h)
{
    const rtrt_scene *s = tc->scene;
    scene_query q = {tc, h};
    embree_hit eh;
    if (!embree_intersect(s->embree, &q, r, &eh)) return 0;
    if (eh.geom == s->embree_triangles) {
        /* Embree's own triangle test: its barycentrics are rtrt's (of v1, v2) */
        h->t = eh.t;
        h->u = eh.u;
        h->v = eh.v;
        h->prim = PRIM_REF(PRIM_TRIANGLE, eh.prim);
        h->sub = 0;
    }
    /* a user geometry's hit is in h already (its callback filled it last) */
    return 1;
}

int scene_embree_occluded(trace_ctx *tc, const ray *r)
{
    scene_query q = {tc, NULL};
    return embree_occluded(tc->scene->embree, &q, r);
}

/* scene_trace.c — the hot path: BVH traversal for closest and any hit (or,
 * one branch away, the Embree backend's: scene_embree.c), and turning a hit
 * into a shading surface. Allocates nothing. */
#include "../volume/volume.h"
#include "scene.h"
#include "scene_trace.h"
#ifdef RTRT_HAVE_EMBREE
#include "scene_embree.h"
#define USE_EMBREE(s) __builtin_expect((s)->use_embree, 0)
#endif

/* A leaf of triangle packs, closest hit: four at a time, the lanes taken
 * in leaf order against the shrinking interval, as the one-by-one loop
 * would (a lane's t, u, v are the scalar test's bit for bit). */
static inline int packs_closest(const rtrt_scene *s, uint32_t first, uint32_t count, ray *r, hit *h)
{
    int found = 0;
    for (const triangle4 *q = s->tri4 + first, *end = q + (count + 3) / 4; q < end; q++) {
        float t[4], u[4], v[4];
        int edge, mask = triangle4_intersect(q, r, t, u, v, &edge);
        if (!(mask | edge)) continue;
        for (uint32_t lane = 0; lane < q->count; lane++) {
            prim_hit ph = {0};
            uint32_t ref = PRIM_REF(PRIM_TRIANGLE, q->index[lane]);
            if (edge & (1 << lane)) {
                if (!triangle_hit(&s->triangles[q->index[lane]], r, &ph)) continue;
            } else if ((mask & (1 << lane)) && t[lane] < r->tmax) {
                ph.t = t[lane], ph.u = u[lane], ph.v = v[lane];
            } else {
                continue;
            }
            record_hit(&ph, ref, r, h);
            found = 1;
        }
    }
    return found;
}

static inline int packs_occluded(const rtrt_scene *s, uint32_t first, uint32_t count, const ray *r)
{
    for (const triangle4 *q = s->tri4 + first, *end = q + (count + 3) / 4; q < end; q++) {
        float t[4], u[4], v[4];
        int edge, mask = triangle4_intersect(q, r, t, u, v, &edge);
        if (mask) return 1;
        for (uint32_t lane = 0; edge && lane < q->count; lane++) {
            prim_hit ph;
            if ((edge & (1 << lane)) && triangle_hit(&s->triangles[q->index[lane]], r, &ph)) return 1;
        }
    }
    return 0;
}

/* A child waiting on the traversal stack: node index or first primitive,
 * primitive count (0: inner node), and where the ray enters its box. */
typedef struct bvh4_entry {
    uint32_t child;
    uint32_t count;
    float near;
} bvh4_entry;

/* Ray_box's far-side widening (see ray.h): an entry is still reachable
 * while it starts before the widened end of the shrunken interval, which is
 * what testing its box again would decide. */
#define BVH4_WIDEN 1.0000004f

/* Pushes the children of nd that r hits, the nearest last (popped first). */
static inline int bvh4_push(const bvh4_node *nd, const ray *r, bvh4_entry *stack, int sp)
{
    float near[4];
    int mask = bvh4_hit_children(nd, r, near);
    bvh4_entry e[4];
    int k = 0;
    for (int i = 0; i < 4; i++)
        if (mask & (1 << i)) e[k++] = (bvh4_entry){nd->child[i], nd->count[i], near[i]};
    /* insertion sort, farthest first: at most four */
    for (int i = 1; i < k; i++)
        for (int j = i; j > 0 && e[j].near > e[j - 1].near; j--) {
            bvh4_entry t = e[j];
            e[j] = e[j - 1];
            e[j - 1] = t;
        }
    for (int i = 0; i < k; i++) stack[sp++] = e[i];
    return sp;
}

/* Whether the tree holds nothing but volumes tc hides: then no walk can
 * find a hit. The DVR shader's two rays past a volume's entry (the probe
 * for the march's end and the ray behind) in a scene of that volume alone,
 * two of a DVR pixel's three walks, each down to the volume's leaf before
 * its hidden bit said no. */
static inline int only_hidden_volumes(const trace_ctx *tc)
{
    const rtrt_scene *s = tc->scene;
    uint32_t n = s->volumes_count;
    if (!tc->hidden_volumes || s->tree.prim_count != n || n > 64) return 0;
    uint64_t all = n == 64 ? ~(uint64_t)0 : ((uint64_t)1 << n) - 1;
    return (tc->hidden_volumes & all) == all;
}

int scene_intersect(trace_ctx *tc, ray *r, hit *h)
{
    const rtrt_scene *s = tc->scene;
    tc->rays++;
    int found = unbounded_closest(s, r, h);
#ifdef RTRT_HAVE_EMBREE
    if (USE_EMBREE(s)) return scene_embree_intersect(tc, r, h) | found;
#endif
    if (s->tree.prim_count == 0 || only_hidden_volumes(tc)) return found;
    if (s->wide8) return scene_intersect8(tc, r, h) | found;
    const bvh4 *t = &s->tree4;
    float t0, t1;
    if (!ray_box(r, t->lo, t->hi, &t0, &t1)) return found;
    const uint32_t *refs = s->leaf_refs;
    if (t->root_count) {
        for (uint32_t k = 0; k < t->root_count; k++) found |= prim_closest(tc, refs[t->root_first + k], r, h);
        return found;
    }
    bvh4_entry stack[BVH4_STACK];
    int sp = bvh4_push(&t->nodes[0], r, stack, 0);
    while (sp) {
        bvh4_entry e = stack[--sp];
        if (e.near > r->tmax * BVH4_WIDEN) continue; /* a closer hit was found since it was pushed */
        if (e.count & BVH4_PACKED) {
            found |= packs_closest(s, e.child, e.count & ~BVH4_PACKED, r, h);
        } else if (e.count) {
            for (uint32_t k = 0; k < e.count; k++) found |= prim_closest(tc, refs[e.child + k], r, h);
        } else {
            sp = bvh4_push(&t->nodes[e.child], r, stack, sp);
        }
    }
    return found;
}

int scene_occluded(trace_ctx *tc, const ray *r, uint32_t *blocker)
{
    const rtrt_scene *s = tc->scene;
    tc->rays++;
    if (unbounded_occluded(s, r)) return 1;
#ifdef RTRT_HAVE_EMBREE
    if (USE_EMBREE(s)) return scene_embree_occluded(tc, r);
#endif
    if (s->tree.prim_count == 0) return 0;
    if (s->wide8) {
        /* the last blocker first: one primitive test instead of a walk */
        if (blocker && *blocker && prim_occludes(tc, *blocker - 1, r)) return 1;
        return scene_occluded8(tc, r, blocker);
    }
    const bvh4 *t = &s->tree4;
    float t0, t1;
    if (!ray_box(r, t->lo, t->hi, &t0, &t1)) return 0;
    const uint32_t *refs = s->leaf_refs;
    if (t->root_count) {
        for (uint32_t k = 0; k < t->root_count; k++)
            if (prim_occludes(tc, refs[t->root_first + k], r)) return 1;
        return 0;
    }
    /* any hit ends it: no ordering, children go on the stack as they come */
    uint32_t stack[BVH4_STACK];
    int sp = 0;
    stack[sp++] = 0;
    while (sp) {
        const bvh4_node *nd = &t->nodes[stack[--sp]];
        float near[4];
        int mask = bvh4_hit_children(nd, r, near);
        for (int i = 0; i < 4; i++) {
            if (!(mask & (1 << i))) continue;
            if (nd->count[i] == 0) {
                stack[sp++] = nd->child[i];
                continue;
            }
            if (nd->count[i] & BVH4_PACKED) {
                if (packs_occluded(s, nd->child[i], nd->count[i] & ~BVH4_PACKED, r)) return 1;
                continue;
            }
            for (uint32_t k = 0; k < nd->count[i]; k++)
                if (prim_occludes(tc, refs[nd->child[i] + k], r)) return 1;
        }
    }
    return 0;
}

/* Texture coordinates of a hit: the mesh's UVs, the sphere's longitude and
 * latitude, the quad's own parameters, else a planar projection. */
static void surface_uv(const rtrt_scene *s, const hit *h, const surface *sf, float *u, float *v)
{
    uint32_t i = PRIM_INDEX(h->prim);
    switch (PRIM_TYPE(h->prim)) {
    case PRIM_TRIANGLE: {
        const triangle_shading *sh = &s->tri_shading[i];
        if (sh->uvs != UINT32_MAX) {
            const uv2 *t = s->uvs + sh->uvs;
            float w = 1.0f - h->u - h->v;
            *u = t[0].u * w + t[1].u * h->u + t[2].u * h->v;
            *v = t[0].v * w + t[1].v * h->u + t[2].v * h->v;
        } else {
            *u = h->u;
            *v = h->v;
        }
        return;
    }
    case PRIM_SPHERE: {
        vec3 n = sphere_normal(&s->spheres[i], sf->p);
        *u = 0.5f + atan2f(n.z, n.x) * (0.5f / 3.14159265f);
        *v = 0.5f + asinf(n.y < -1 ? -1 : n.y > 1 ? 1 : n.y) * (1.0f / 3.14159265f);
        return;
    }
    case PRIM_QUAD:
        *u = h->u;
        *v = h->v;
        return;
    default: {
        vec3 t, b;
        v3_basis(sf->n, &t, &b);
        *u = v3_dot(sf->p, t);
        *v = v3_dot(sf->p, b);
        return;
    }
    }
}

void surface_texture(const rtrt_scene *s, const hit *h, surface *sf)
{
    float u, v;
    surface_uv(s, h, sf, &u, &v);
    if (sf->m.texture) {
        vec3 c = texture_sample(&s->textures[sf->m.texture - 1], u, v, sf->p);
        sf->m.color = (rtrt_vec3){sf->m.color.x * c.x, sf->m.color.y * c.y, sf->m.color.z * c.z};
    }
    if (sf->m.bump) {
        /* the height field's gradient, by central differences, tilts the normal */
        const texture *t = &s->textures[sf->m.bump - 1];
        vec3 g;
        if (t->kind == RTRT_TEXTURE_IMAGE) {
            vec3 tu, tv;
            v3_basis(sf->n, &tu, &tv);
            float eu = 1.0f / (float)t->width, ev = 1.0f / (float)t->height;
            float du = (texture_height(t, u + eu, v, sf->p) - texture_height(t, u - eu, v, sf->p)) / (2 * eu);
            float dv = (texture_height(t, u, v + ev, sf->p) - texture_height(t, u, v - ev, sf->p)) / (2 * ev);
            g = v3_add(v3_scale(tu, du * 0.01f), v3_scale(tv, dv * 0.01f));
        } else {
            /* forward differences: four evaluations of a costly solid texture, not six */
            float e = 0.05f / t->scale;
            vec3 p = sf->p;
            float h0 = texture_height(t, 0, 0, p);
            g = v3(texture_height(t, 0, 0, v3_add(p, v3(e, 0, 0))) - h0, texture_height(t, 0, 0, v3_add(p, v3(0, e, 0))) - h0,
                   texture_height(t, 0, 0, v3_add(p, v3(0, 0, e))) - h0);
            g = v3_scale(g, 1.0f / (e * t->scale));
        }
        g = v3_madd(g, sf->n, -v3_dot(g, sf->n)); /* only the part along the surface tilts it */
        vec3 n = v3_norm(v3_madd(sf->n, g, -sf->m.bump_scale));
        if (v3_dot(n, n) > 0.5f) sf->n = n;
    }
}

/* A triangle's material and shading normal: the mesh's vertex normals
 * interpolated where it has them, else the face normal. */
static inline uint32_t mesh_surface(const rtrt_scene *s, uint32_t i, const hit *h, vec3 *n)
{
    const triangle_shading *sh = &s->tri_shading[i];
    if (sh->normals != UINT32_MAX) {
        const vec3 *vn = s->normals + sh->normals;
        *n = v3_norm(v3_add(v3_add(v3_scale(vn[0], 1.0f - h->u - h->v), v3_scale(vn[1], h->u)), v3_scale(vn[2], h->v)));
    } else {
        *n = triangle_normal(&s->triangles[i]);
    }
    return sh->mat;
}

void scene_surface(const trace_ctx *tc, const ray *r, const hit *h, surface *sf)
{
    const rtrt_scene *s = tc->scene;
    uint32_t i = PRIM_INDEX(h->prim);
    vec3 p = ray_at(r, h->t);
    vec3 n = v3(0, 1, 0);
    uint32_t mat = 0;
    sf->opacity = 1.0f;
    sf->emissive = 0;
    switch (PRIM_TYPE(h->prim)) {
#define SURFACE_OWN(name, plural) (n = name##_surface_normal(&s->plural[i], p, h), s->plural[i].mat)
#define SURFACE_MESH(name, plural) mesh_surface(s, i, h, &n)
#define SURFACE_CASE_(KIND, name, plural, shading, params) \
    case PRIM_##KIND: mat = SURFACE_##shading(name, plural); break;
        RTRT_SHAPE_LIST(SURFACE_CASE_, RTRT_SHAPE_NO_PARAMS_)
#undef SURFACE_CASE_
#undef SURFACE_MESH
#undef SURFACE_OWN
    case PRIM_VOLUME:
        volume_surface(&s->volumes[i], &tc->styles[i], h, sf);
        sf->p = p;
        sf->inside = v3_dot(sf->n, r->d) > 0.0f;
        if (sf->inside) sf->n = v3_neg(sf->n);
        return;
    }
    sf->inside = v3_dot(n, r->d) > 0.0f;
    if (sf->inside) n = v3_neg(n);
    sf->p = p;
    sf->n = n;
    sf->m = s->materials[mat];
    if (sf->m.texture || sf->m.bump) surface_texture(s, h, sf);
}

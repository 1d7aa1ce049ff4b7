/* scene.c — building a scene and committing it (the BVH build). */
#include "scene.h"

#include <emmintrin.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "../core/clock.h"
#include "../core/cpu.h"
#include "../core/memory.h"
#include "../core/text.h"
#include "../par/parallel_for.h"
#include "../volume/volume.h"
#ifdef RTRT_HAVE_EMBREE
#include "scene_embree.h"
#endif

/* Grows an array to hold one more element. 0 on success. */
static int grow(void **items, uint32_t *count, uint32_t *cap, size_t elem, uint32_t more)
{
    if ((uint64_t)*count + more > PRIM_MAX_INDEX) return -1;
    if (*count + more <= *cap) return 0;
    uint32_t c = *cap ? *cap : 16;
    while (c < *count + more) c = c > PRIM_MAX_INDEX / 2 ? PRIM_MAX_INDEX : c * 2;
    /* a first block through mem_malloc, which asks a large one for huge
     * pages (mem_realloc of NULL does not): a 1M-triangle mesh's arrays and
     * its triangle packs otherwise fault in 4 KiB at a time */
    void *p = *items ? mem_realloc(*items, (size_t)c * elem) : mem_malloc((size_t)c * elem);
    if (!p) return -1;
    *items = p;
    *cap = c;
    return 0;
}

#define SCENE_RESERVE_(s, name, more) \
    grow((void **)&(s)->name, &(s)->name##_count, &(s)->name##_cap, sizeof *(s)->name, (more))

int scene_reserve_owned(rtrt_scene *s)
{
    return SCENE_RESERVE_(s, owned_volumes, 1);
}

static vec3 from_api(rtrt_vec3 v) { return v3(v.x, v.y, v.z); }

static int finite3(rtrt_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

static rtrt_status scene_editable(rtrt_scene *s)
{
    if (s->committed)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "scene is committed; geometry cannot be added");
    return RTRT_OK;
}

static rtrt_status check_mat(rtrt_scene *s, uint32_t mat)
{
    rtrt_status st = scene_editable(s);
    if (st) return st;
    if (mat >= s->materials_count)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "material %u does not exist (%u defined)", mat,
                        s->materials_count);
    return RTRT_OK;
}

static rtrt_status no_memory(rtrt_scene *s) { return ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory"); }

rtrt_status rtrt_scene_create(rtrt_context *ctx, rtrt_scene **out)
{
    *out = NULL;
    rtrt_scene *s = mem_calloc(1, sizeof *s);
    if (!s) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    s->ctx = ctx;
    s->ambient = (rtrt_ambient)RTRT_DEFAULT_AMBIENT;
    s->background = v3(0.05f, 0.05f, 0.07f);
    s->bounds = aabb_empty();
    *out = s;
    return RTRT_OK;
}

void rtrt_scene_destroy(rtrt_scene *s)
{
    if (!s) return;
    mem_free(s->materials);
    mem_free(s->lights);
#define FREE_SHAPES_(KIND, name, plural, shading, params) mem_free(s->plural);
    RTRT_SHAPE_LIST(FREE_SHAPES_, RTRT_SHAPE_NO_PARAMS_)
#undef FREE_SHAPES_
    mem_free(s->tri_shading);
    mem_free(s->normals);
    mem_free(s->uvs);
    mem_free(s->volumes);
    for (uint32_t i = 0; i < s->owned_volumes_count; i++) rtrt_volume_destroy(s->owned_volumes[i]);
    for (uint32_t i = 0; i < s->textures_count; i++) texture_free(&s->textures[i]);
    mem_free(s->textures);
    texture_free(&s->env);
    texture_free(&s->env_ambient);
    mem_free(s->owned_volumes);
    scene_free_tfs(s);
    mem_free(s->leaf_refs);
    bvh_free(&s->tree);
    bvh4_free(&s->tree4);
    mem_free(s->tri4);
    bvh8_free(&s->tree8);
    mem_free(s->tri8);
#ifdef RTRT_HAVE_EMBREE
    scene_embree_free(s);
#endif
    mem_free(s);
}

rtrt_status rtrt_scene_add_material(rtrt_scene *s, const rtrt_material *m, uint32_t *id)
{
    if (m->kind > RTRT_MATERIAL_EMISSIVE || !finite3(m->color) || !finite3(m->specular) || !(m->shininess >= 0) ||
        !finite3(m->absorb) || !(m->ior == 0.0f || (m->ior >= 1.0f && m->ior <= 10.0f)) || m->absorb.x < 0 ||
        m->absorb.y < 0 || m->absorb.z < 0 || !(m->roughness >= 0.0f && m->roughness <= 1.0f) ||
        m->texture > s->textures_count || m->bump > s->textures_count || !isfinite(m->bump_scale))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "invalid material (ior must be in [1, 10], absorb >= 0)");
    if (SCENE_RESERVE_(s, materials, 1)) return no_memory(s);
    rtrt_material mm = *m;
    if (mm.shininess == 0.0f) mm.shininess = RTRT_DEFAULT_SHININESS;
    if (mm.ior == 0.0f) mm.ior = RTRT_DEFAULT_IOR;
    if (mm.bump_scale == 0.0f) mm.bump_scale = 1.0f;
    s->materials[s->materials_count] = mm;
    *id = s->materials_count++;
    return RTRT_OK;
}

/* Checks a light and fills its defaults into *out. */
static rtrt_status light_prepare(rtrt_scene *s, const rtrt_light *l, rtrt_light *out)
{
    int directed = l->kind == RTRT_LIGHT_DIRECTIONAL || l->kind == RTRT_LIGHT_SPOT;
    if (l->kind > RTRT_LIGHT_RECT || !finite3(l->position) || !finite3(l->color) ||
        (directed && v3_len(from_api(l->direction)) == 0.0f) ||
        (l->kind == RTRT_LIGHT_SPHERE && !(l->radius > 0.0f && isfinite(l->radius))) ||
        (l->kind == RTRT_LIGHT_RECT && !(v3_len(v3_cross(from_api(l->edge1), from_api(l->edge2))) > 0.0f)) ||
        l->samples < 0 || l->samples > RTRT_MAX_LIGHT_SAMPLES ||
        !(l->spot_angle >= 0.0f && l->spot_angle < 90.0f) || !(l->spot_soft >= 0.0f && l->spot_soft < 90.0f))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "invalid light (spot angles in [0, 90) degrees)");
    rtrt_light ll = *l;
    if (ll.kind == RTRT_LIGHT_SPOT) {
        if (ll.spot_angle == 0.0f) ll.spot_angle = RTRT_DEFAULT_SPOT_ANGLE;
        if (ll.spot_soft == 0.0f) ll.spot_soft = RTRT_DEFAULT_SPOT_SOFT;
    }
    if (ll.samples == 0) ll.samples = RTRT_DEFAULT_LIGHT_SAMPLES;
    if (directed) {
        vec3 d = v3_norm(from_api(l->direction));
        ll.direction = (rtrt_vec3){d.x, d.y, d.z};
    }
    *out = ll;
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_light(rtrt_scene *s, const rtrt_light *l)
{
    rtrt_light ll;
    rtrt_status st = light_prepare(s, l, &ll);
    if (st) return st;
    if (SCENE_RESERVE_(s, lights, 1)) return no_memory(s);
    s->lights[s->lights_count++] = ll;
    return RTRT_OK;
}

rtrt_status rtrt_scene_set_light(rtrt_scene *s, uint32_t index, const rtrt_light *l)
{
    if (index >= s->lights_count)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "light %u: the scene has %zu lights", index, (size_t)s->lights_count);
    rtrt_light ll;
    rtrt_status st = light_prepare(s, l, &ll);
    if (!st) s->lights[index] = ll;
    return st;
}

void rtrt_scene_set_ambient(rtrt_scene *s, const rtrt_ambient *a)
{
    s->ambient = *a;
    vec3 up = v3_norm(from_api(a->up));
    if (v3_len(up) == 0.0f) up = v3(0, 1, 0);
    s->ambient.up = (rtrt_vec3){up.x, up.y, up.z};
}

void rtrt_scene_set_background(rtrt_scene *s, rtrt_vec3 c) { s->background = from_api(c); }

rtrt_status rtrt_scene_add_sphere(rtrt_scene *s, rtrt_vec3 c, float r, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    if (!finite3(c) || !(r > 0.0f) || !isfinite(r))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "sphere radius must be positive and finite");
    if (SCENE_RESERVE_(s, spheres, 1)) return no_memory(s);
    s->spheres[s->spheres_count++] = (sphere){from_api(c), r, mat};
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_plane(rtrt_scene *s, rtrt_vec3 p, rtrt_vec3 n, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    vec3 nn = v3_norm(from_api(n));
    if (!finite3(p) || !(v3_len(nn) > 0.5f))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "plane normal must be non-zero");
    if (SCENE_RESERVE_(s, planes, 1)) return no_memory(s);
    s->planes[s->planes_count++] = (plane){nn, v3_dot(nn, from_api(p)), mat};
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_quad(rtrt_scene *s, rtrt_vec3 p, rtrt_vec3 e1, rtrt_vec3 e2, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    if (!finite3(p) || !finite3(e1) || !finite3(e2) || v3_len(v3_cross(from_api(e1), from_api(e2))) == 0.0f)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "quad edges must span an area");
    if (SCENE_RESERVE_(s, quads, 1)) return no_memory(s);
    s->quads[s->quads_count++] = quad_make(from_api(p), from_api(e1), from_api(e2), mat);
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_box(rtrt_scene *s, rtrt_vec3 lo, rtrt_vec3 hi, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    if (!finite3(lo) || !finite3(hi) || !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "box needs lo < hi on every axis");
    if (SCENE_RESERVE_(s, boxes, 1)) return no_memory(s);
    s->boxes[s->boxes_count++] = (box){{lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z}, mat};
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_disc(rtrt_scene *s, rtrt_vec3 c, rtrt_vec3 n, float r, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    vec3 nn = v3_norm(from_api(n));
    if (!finite3(c) || !(v3_len(nn) > 0.5f) || !(r > 0.0f) || !isfinite(r))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "disc needs a normal and a positive radius");
    if (SCENE_RESERVE_(s, discs, 1)) return no_memory(s);
    s->discs[s->discs_count++] = (disc){from_api(c), nn, r, mat};
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_cylinder(rtrt_scene *s, rtrt_vec3 base, rtrt_vec3 top, float r, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    vec3 axis = v3_sub(from_api(top), from_api(base));
    float h = v3_len(axis);
    if (!finite3(base) || !finite3(top) || !(h > 0.0f) || !(r > 0.0f) || !isfinite(r))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "cylinder needs distinct ends and a positive radius");
    if (SCENE_RESERVE_(s, cylinders, 1)) return no_memory(s);
    s->cylinders[s->cylinders_count++] = (cylinder){from_api(base), v3_scale(axis, 1.0f / h), h, r, mat};
    return RTRT_OK;
}

/* A mesh's triangles go into the scene's arrays in chunks on every worker:
 * each triangle has fixed places (three normals and three UVs each when
 * the mesh has them), so the arrays are the ones one loop would fill, and
 * a large mesh's first touch of them is shared. */
#define MESH_CHUNK (1u << 15)

typedef struct mesh_job {
    rtrt_scene *s;
    const float *pos, *nrm, *uvs;
    const uint32_t *idx;
    size_t nt;
    uint32_t mat, tri0, nrm0, uv0; /* where the mesh starts in each array */
} mesh_job;

static void mesh_task(void *arg, uint32_t c, int worker)
{
    (void)worker;
    const mesh_job *j = arg;
    rtrt_scene *s = j->s;
    const float *pos = j->pos, *nrm = j->nrm, *uvs = j->uvs;
    size_t end = (size_t)(c + 1) * MESH_CHUNK < j->nt ? (size_t)(c + 1) * MESH_CHUNK : j->nt;
    for (size_t t = (size_t)c * MESH_CHUNK; t < end; t++) {
        const uint32_t *k = j->idx + 3 * t;
        triangle tr = {v3(pos[3 * k[0]], pos[3 * k[0] + 1], pos[3 * k[0] + 2]),
                       v3(pos[3 * k[1]], pos[3 * k[1] + 1], pos[3 * k[1] + 2]),
                       v3(pos[3 * k[2]], pos[3 * k[2] + 1], pos[3 * k[2] + 2])};
        triangle_shading sh = {j->mat, UINT32_MAX, UINT32_MAX};
        if (uvs) {
            sh.uvs = j->uv0 + 3 * (uint32_t)t;
            for (int v = 0; v < 3; v++) s->uvs[sh.uvs + v] = (uv2){uvs[2 * k[v]], uvs[2 * k[v] + 1]};
        }
        if (nrm) {
            sh.normals = j->nrm0 + 3 * (uint32_t)t;
            for (int v = 0; v < 3; v++)
                s->normals[sh.normals + v] = v3_norm(v3(nrm[3 * k[v]], nrm[3 * k[v] + 1], nrm[3 * k[v] + 2]));
        }
        s->triangles[j->tri0 + t] = tr;
        s->tri_shading[j->tri0 + t] = sh;
    }
}

rtrt_status rtrt_scene_add_mesh(rtrt_scene *s, const float *pos, const float *nrm, const float *uvs, size_t nv,
                                const uint32_t *idx, size_t nt, uint32_t mat)
{
    rtrt_status st = check_mat(s, mat);
    if (st) return st;
    if (nt > PRIM_MAX_INDEX || nv > PRIM_MAX_INDEX)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "mesh too large (%zu triangles)", nt);
    for (size_t i = 0; i < 3 * nt; i++)
        if (idx[i] >= nv)
            return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT,
                            "mesh index %u at position %zu is out of range (%zu vertices)", idx[i], i, nv);
    for (size_t i = 0; i < 3 * nv; i++)
        if (!isfinite(pos[i])) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "mesh vertex %zu is not finite", i / 3);
    if (SCENE_RESERVE_(s, triangles, (uint32_t)nt) || SCENE_RESERVE_(s, tri_shading, (uint32_t)nt) ||
        (nrm && SCENE_RESERVE_(s, normals, (uint32_t)(3 * nt))) || (uvs && SCENE_RESERVE_(s, uvs, (uint32_t)(3 * nt))))
        return no_memory(s);
    mesh_job j = {s, pos, nrm, uvs, idx, nt, mat, s->triangles_count, s->normals_count, s->uvs_count};
    if (parallel_for(s->ctx->pool, (uint32_t)((nt + MESH_CHUNK - 1) / MESH_CHUNK), mesh_task, &j)) return no_memory(s);
    s->triangles_count += (uint32_t)nt;
    s->tri_shading_count += (uint32_t)nt;
    if (nrm) s->normals_count += (uint32_t)(3 * nt);
    if (uvs) s->uvs_count += (uint32_t)(3 * nt);
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_triangle(rtrt_scene *s, rtrt_vec3 v0, rtrt_vec3 v1, rtrt_vec3 v2, uint32_t mat)
{
    const float pos[9] = {v0.x, v0.y, v0.z, v1.x, v1.y, v1.z, v2.x, v2.y, v2.z};
    static const uint32_t idx[3] = {0, 1, 2};
    return rtrt_scene_add_mesh(s, pos, NULL, NULL, 3, idx, 1, mat);
}

rtrt_status rtrt_scene_add_shape(rtrt_scene *s, const rtrt_shape *sh, uint32_t mat)
{
    switch (sh->kind) {
#define SHAPE_ARG_(type, key) p->key,
#define ADD_CASE_(KIND, name, plural, shading, params) \
    case RTRT_SHAPE_##KIND: {                          \
        const rtrt_shape_##name *p = &sh->name;        \
        return rtrt_scene_add_##name(s, params mat);   \
    }
        RTRT_SHAPE_LIST(ADD_CASE_, SHAPE_ARG_)
#undef ADD_CASE_
#undef SHAPE_ARG_
    default: break;
    }
    return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown shape kind %d", (int)sh->kind);
}

const char *rtrt_shape_name(rtrt_shape_kind kind)
{
    static const char *const names[] = {
#define SHAPE_NAME_(KIND, name, plural, shading, params) #name,
        RTRT_SHAPE_LIST(SHAPE_NAME_, RTRT_SHAPE_NO_PARAMS_)
#undef SHAPE_NAME_
    };
    return (unsigned)kind < RTRT_SHAPE_COUNT ? names[kind] : NULL;
}

/* Checks a style and fills its defaults. */
static rtrt_status style_validate(rtrt_scene *s, const rtrt_volume_style *in, rtrt_volume_style *out)
{
    rtrt_volume_style st = *in;
    if (st.mode > RTRT_VOLUME_SLICE) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown volume mode");
    if (st.mode == RTRT_VOLUME_ISOSURFACE && (st.iso_count < 1 || st.iso_count > RTRT_MAX_ISOVALUES))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "between 1 and %d isovalues are needed",
                        RTRT_MAX_ISOVALUES);
    if (st.iso_count < 0 || st.iso_count > RTRT_MAX_ISOVALUES) st.iso_count = 0;
    for (int i = 0; i < st.iso_count; i++) {
        if (!isfinite(st.iso[i])) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "isovalue is not finite");
        if (!(st.iso_opacity[i] > 0.0f) || st.iso_opacity[i] > 1.0f) st.iso_opacity[i] = 1.0f;
    }
    if (st.mode == RTRT_VOLUME_MIP && !(st.window_hi > st.window_lo))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "MIP window needs lo < hi");
    if (st.clip_enabled && !(finite3(st.clip_lo) && finite3(st.clip_hi)))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "clip box is not finite");
    rtrt_status e = scene_dvr_style_check(s, &st);
    if (e) return e;
    *out = st;
    return RTRT_OK;
}

rtrt_status rtrt_scene_add_volume(rtrt_scene *s, const rtrt_volume *v, rtrt_vec3 origin,
                                  const rtrt_volume_style *style, uint32_t *id)
{
    rtrt_status st = scene_editable(s);
    if (st) return st;
    if (!finite3(origin)) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "volume origin is not finite");
    volume_instance vi;
    memset(&vi, 0, sizeof vi);
    volume_instance_place(&vi, v, from_api(origin));
    st = style_validate(s, style, &vi.style);
    if (st) return st;
    if (SCENE_RESERVE_(s, volumes, 1)) return no_memory(s);
    s->volumes[s->volumes_count] = vi;
    *id = s->volumes_count++;
    return RTRT_OK;
}

rtrt_status rtrt_scene_adopt_volume(rtrt_scene *s, rtrt_volume *v, rtrt_vec3 origin,
                                    const rtrt_volume_style *style, uint32_t *id)
{
    if (scene_reserve_owned(s)) return no_memory(s);
    rtrt_status st = rtrt_scene_add_volume(s, v, origin, style, id);
    if (st) return st;
    s->owned_volumes[s->owned_volumes_count++] = v;
    return RTRT_OK;
}

uint32_t rtrt_scene_volume_count(const rtrt_scene *s) { return s->volumes_count; }

rtrt_status rtrt_scene_get_volume(const rtrt_scene *s, uint32_t id, const rtrt_volume **volume,
                                  rtrt_volume_style *style)
{
    if (id >= s->volumes_count) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "volume %u does not exist", id);
    if (volume) *volume = s->volumes[id].vol;
    if (style) *style = s->volumes[id].style;
    return RTRT_OK;
}

rtrt_status rtrt_scene_set_volume_style(rtrt_scene *s, uint32_t id, const rtrt_volume_style *style)
{
    if (id >= s->volumes_count) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "volume %u does not exist", id);
    return style_validate(s, style, &s->volumes[id].style);
}

rtrt_status rtrt_scene_set_volume_mip_step(rtrt_scene *s, uint32_t id, float step)
{
    if (id >= s->volumes_count) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "volume %u does not exist", id);
    if (!(step == 0.0f || (step >= RTRT_MIN_MIP_STEP && step <= RTRT_MAX_MIP_STEP)))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "mip_step must be 0 (exact) or in [0.01, 1e6] voxels");
    s->volumes[id].mip_step = step;
    return RTRT_OK;
}

rtrt_status rtrt_scene_get_volume_mip_step(const rtrt_scene *s, uint32_t id, float *step)
{
    if (id >= s->volumes_count) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "volume %u does not exist", id);
    *step = s->volumes[id].mip_step;
    return RTRT_OK;
}

static aabb prim_bounds(const rtrt_scene *s, uint32_t ref)
{
    uint32_t i = PRIM_INDEX(ref);
    switch (PRIM_TYPE(ref)) {
#define BOUNDS_CASE_(KIND, name, plural, shading, params) \
    case PRIM_##KIND: return name##_bounds(&s->plural[i]);
        RTRT_SHAPE_LIST(BOUNDS_CASE_, RTRT_SHAPE_NO_PARAMS_)
#undef BOUNDS_CASE_
    case PRIM_VOLUME: return s->volumes[i].box;
    }
    return aabb_empty();
}

static int only_triangles(const rtrt_scene *s, uint32_t first, uint32_t count)
{
    int only = 1;
    for (uint32_t k = 0; k < count; k++) only &= PRIM_TYPE(s->leaf_refs[first + k]) == PRIM_TRIANGLE;
    return only;
}

/* Packing runs over chunks of wide nodes on every worker: a first pass
 * counts each chunk's packs, so the packs are allocated once (growing the
 * array pack by pack copied it again and again: a fifth of a 1M-triangle
 * load) and each chunk knows where its own start, in the order one loop
 * over the nodes gives them. */
#define PACK_CHUNK 2048u

/* Packs of wide-node chunk c: counted (fill 0) or written from pack `at` on. */
typedef uint32_t (*pack_chunk_fn)(rtrt_scene *s, uint32_t c, uint32_t at, int fill);

static uint32_t chunk_end(uint32_t c, uint32_t nodes)
{
    return (c + 1) * PACK_CHUNK < nodes ? (c + 1) * PACK_CHUNK : nodes;
}

/* Every 4-wide leaf made only of triangles into triangle4 packs, so traversal tests four at a time. */
static uint32_t pack4_chunk(rtrt_scene *s, uint32_t c, uint32_t at, int fill)
{
    uint32_t packs = 0;
    for (uint32_t n = c * PACK_CHUNK, e = chunk_end(c, s->tree4.node_count); n < e; n++) {
        bvh4_node *nd = &s->tree4.nodes[n];
        for (int i = 0; i < 4; i++) {
            uint32_t count = nd->count[i], first = nd->child[i];
            if (count == 0 || !only_triangles(s, first, count)) continue; /* an inner node, an empty slot, mixed */
            uint32_t leaf_packs = (count + 3) / 4;
            if (fill) {
                nd->child[i] = at + packs;
                nd->count[i] = (uint8_t)(count | BVH4_PACKED);
                for (uint32_t p = 0; p < leaf_packs; p++) {
                    triangle4 *q = &s->tri4[at + packs + p];
                    memset(q, 0, sizeof *q);
                    q->count = count - 4 * p < 4 ? count - 4 * p : 4;
                    for (uint32_t lane = 0; lane < 4; lane++) {
                        /* unused lanes repeat the first: real numbers, never reported */
                        uint32_t ref = s->leaf_refs[first + 4 * p + (lane < q->count ? lane : 0)];
                        triangle4_set(q, (int)lane, &s->triangles[PRIM_INDEX(ref)], PRIM_INDEX(ref));
                    }
                }
            }
            packs += leaf_packs;
        }
    }
    return packs;
}

/* Copies bytes (a multiple of 16) from src to dst with non-temporal
 * stores where dst is 16-byte aligned (malloc's blocks are); the task
 * that wrote them fences before its workers meet at the pool's barrier. */
_Static_assert(sizeof(triangle8) % 16 == 0, "a pack streams out in 16-byte stores");
static void stream_out(void *dst, const void *src, size_t bytes)
{
    if ((uintptr_t)dst % 16) {
        memcpy(dst, src, bytes);
        return;
    }
    float *d = dst;
    const float *f = src;
    for (size_t k = 0; k < bytes / sizeof(float); k += 4) _mm_stream_ps(d + k, _mm_loadu_ps(f + k));
}

/* Every 8-wide leaf made only of triangles into one triangle8 (unused lanes
 * repeat the first, real numbers never reported). */
static uint32_t pack8_chunk(rtrt_scene *s, uint32_t c, uint32_t at, int fill)
{
    uint32_t packs = 0;
    for (uint32_t n = c * PACK_CHUNK, e = chunk_end(c, s->tree8.node_count); n < e; n++) {
        bvh8_node *nd = &s->tree8.nodes[n];
        for (int i = 0; i < 8; i++) {
            uint32_t count = nd->count[i], first = nd->child[i];
            if (count == 0 || !only_triangles(s, first, count)) continue;
            if (fill) {
                nd->child[i] = at + packs;
                nd->count[i] = (uint8_t)(count | BVH8_PACKED);
                /* gathered here, then streamed out whole: the pack's lines
                 * are never read in before they are written (a 1M-triangle
                 * mesh has half a million packs, 167 MB) */
                triangle8 q;
                for (uint32_t lane = 0; lane < 8; lane++) {
                    uint32_t ref = s->leaf_refs[first + (lane < count ? lane : 0)];
                    triangle8_set(&q, (int)lane, &s->triangles[PRIM_INDEX(ref)], PRIM_INDEX(ref));
                }
                stream_out(&s->tri8[at + packs], &q, sizeof q);
            }
            packs++;
        }
    }
    return packs;
}

typedef struct pack_job {
    rtrt_scene *s;
    pack_chunk_fn fn;
    uint32_t *at; /* per chunk: its pack count, then where its packs start */
    int fill;
} pack_job;

static void pack_task(void *arg, uint32_t c, int worker)
{
    (void)worker;
    pack_job *j = arg;
    uint32_t packs = j->fn(j->s, c, j->fill ? j->at[c] : 0, j->fill);
    if (!j->fill) j->at[c] = packs;
    _mm_sfence(); /* the streamed packs are visible to every thread once the task is over */
}

/* Repacks the wide tree's triangle leaves (4- or 8-wide by s->wide8). 0, or -1 out of memory. */
static int pack_triangle_leaves(rtrt_scene *s)
{
    uint32_t nodes = s->wide8 ? s->tree8.node_count : s->tree4.node_count, chunks = (nodes + PACK_CHUNK - 1) / PACK_CHUNK;
    pack_job j = {s, s->wide8 ? pack8_chunk : pack4_chunk, mem_malloc((size_t)chunks * sizeof(uint32_t) + 1), 0};
    if (!j.at || parallel_for(s->ctx->pool, chunks, pack_task, &j)) {
        mem_free(j.at);
        return -1;
    }
    uint64_t total = 0;
    for (uint32_t c = 0; c < chunks; c++) {
        uint32_t packs = j.at[c];
        j.at[c] = (uint32_t)total + (s->wide8 ? s->tri8_count : s->tri4_count);
        total += packs;
    }
    int rc = total > PRIM_MAX_INDEX || (s->wide8 ? SCENE_RESERVE_(s, tri8, (uint32_t)total)
                                                 : SCENE_RESERVE_(s, tri4, (uint32_t)total));
    j.fill = 1;
    if (!rc) rc = parallel_for(s->ctx->pool, chunks, pack_task, &j);
    if (!rc && s->wide8) s->tri8_count += (uint32_t)total;
    if (!rc && !s->wide8) s->tri4_count += (uint32_t)total;
    mem_free(j.at);
    return rc;
}

/* bvh8_spread_fn: every bounded shape but triangles (whose leaves go into
 * one triangle8 test) may take an 8-wide node's spare slot alone. */
static int spread_shape(void *arg, uint32_t k, aabb *box)
{
    const rtrt_scene *s = arg;
    uint32_t ref = s->leaf_refs[k];
    if (PRIM_TYPE(ref) == PRIM_TRIANGLE) return 0;
    *box = prim_bounds(s, ref);
    return 1;
}

/* The 8-wide AVX2 traversal where the compiler built it and the CPU runs
 * it, unless RTRT_BVH_WIDTH=4 asks for the 4-wide SSE one (to test and
 * time both on one machine). */
static int want_wide8(void)
{
#ifdef RTRT_HAVE_AVX2
    const char *w = getenv("RTRT_BVH_WIDTH");
    return cpu_has_avx2() && !(w && strcmp(w, "4") == 0);
#else
    return 0;
#endif
}

/* Collapses s->tree into the wide tree traversal walks and packs its
 * triangle leaves. 0, or -1 out of memory (nothing wide left behind). */
static int build_wide(rtrt_scene *s)
{
    s->wide8 = want_wide8();
    int rc = (s->wide8 ? bvh8_collapse(&s->tree, spread_shape, s, &s->tree8) : bvh4_collapse(&s->tree, &s->tree4)) ||
             pack_triangle_leaves(s);
    if (rc) {
        bvh4_free(&s->tree4);
        mem_free(s->tri4);
        s->tri4 = NULL;
        s->tri4_count = s->tri4_cap = 0;
        bvh8_free(&s->tree8);
        mem_free(s->tri8);
        s->tri8 = NULL;
        s->tri8_count = s->tri8_cap = 0;
        s->wide8 = 0;
    }
    return rc;
}

typedef struct box_of {
    const rtrt_scene *s;
    const uint32_t *refs;
} box_of;

static aabb ref_box(void *arg, uint32_t i)
{
    const box_of *b = arg;
    return prim_bounds(b->s, b->refs[i]);
}

/* The binned-SAH BVH over every bounded primitive, in list order then the
 * volumes (the order fixes the tree); all gets their union (the root's box). */
static rtrt_status build_bvh(rtrt_scene *s, uint32_t n, aabb *all_out)
{
    uint32_t *refs = mem_malloc((size_t)n * sizeof *refs + 1);
    if (!refs) return no_memory(s);
    uint32_t k = 0;
    /* in list order, then the volumes: the order fixes the tree */
#define ADD_REFS_(KIND, name, plural, shading, params) \
    for (uint32_t i = 0; KIND##_IN_BVH && i < s->plural##_count; i++) refs[k++] = PRIM_REF(PRIM_##KIND, i);
    RTRT_SHAPE_LIST(ADD_REFS_, RTRT_SHAPE_NO_PARAMS_)
    ADD_REFS_(VOLUME, volume, volumes, OWN, )
#undef ADD_REFS_
    box_of bo = {s, refs};
    /* Only triangles: a leaf of up to eight is one triangle8 test (two
     * triangle4s), as cheap as a leaf of one, so the SAH counts a leaf's
     * blocks of eight (as Embree counts its blocks of four). On the 1M
     * knot the leaves grow from two triangles to 7.5: 280k binary nodes
     * instead of 1046k, 140k packs instead of 523k (310 -> 148 MB in the
     * scene), a build twice as fast and faster frames. Anything else in the tree is tested one by one, so a
     * mixed scene keeps the per-primitive count. */
    int block_log = n && s->triangles_count == n ? 3 : 0;
    if (bvh_build_blocked(&s->tree, n, ref_box, &bo, s->ctx->pool, block_log)) {
        mem_free(refs);
        return no_memory(s);
    }
    const bvh_node *root = &s->tree.nodes[0];
    aabb all = n ? (aabb){v3(root->lo[0], root->lo[1], root->lo[2]), v3(root->hi[0], root->hi[1], root->hi[2])}
                 : aabb_empty();
    s->leaf_refs = mem_malloc((size_t)n * sizeof *s->leaf_refs + 1);
    if (!s->leaf_refs) {
        mem_free(refs);
        bvh_free(&s->tree);
        return no_memory(s);
    }
    for (uint32_t i = 0; i < n; i++) s->leaf_refs[i] = refs[s->tree.prims[i]];
    mem_free(refs);
    /* traversal walks the 8- or 4-wide collapse, its triangle leaves in packs */
    if (s->tree.prim_count && build_wide(s)) {
        mem_free(s->leaf_refs);
        s->leaf_refs = NULL;
        bvh_free(&s->tree);
        return no_memory(s);
    }
    s->bvh_built = 1;
    *all_out = all;
    return RTRT_OK;
}

/* The union of every bounded primitive's box (what build_bvh finds on its way). */
static aabb bounded_union(const rtrt_scene *s)
{
    aabb all = aabb_empty();
#define UNION_(KIND, name, plural, shading, params) \
    for (uint32_t i = 0; KIND##_IN_BVH && i < s->plural##_count; i++) all = aabb_union(all, name##_bounds(&s->plural[i]));
    RTRT_SHAPE_LIST(UNION_, RTRT_SHAPE_NO_PARAMS_)
#undef UNION_
    for (uint32_t i = 0; i < s->volumes_count; i++) all = aabb_union(all, s->volumes[i].box);
    return all;
}

/* Primitives inside the acceleration structure: every bounded shape and the volumes. */
static uint64_t bounded_count(const rtrt_scene *s)
{
    uint64_t n64 = s->volumes_count;
#define COUNT_BOUNDED_(KIND, name, plural, shading, params) n64 += KIND##_IN_BVH ? s->plural##_count : 0;
    RTRT_SHAPE_LIST(COUNT_BOUNDED_, RTRT_SHAPE_NO_PARAMS_)
#undef COUNT_BOUNDED_
    return n64;
}

int rtrt_accel_available(rtrt_accel_kind kind)
{
#ifdef RTRT_HAVE_EMBREE
    return kind == RTRT_ACCEL_BVH || kind == RTRT_ACCEL_EMBREE;
#else
    return kind == RTRT_ACCEL_BVH;
#endif
}

static const char *const accel_names[] = {
#define ACCEL_NAME_(kind, name) name,
    RTRT_ACCEL_LIST(ACCEL_NAME_)
#undef ACCEL_NAME_
};

TEXT_ENUM_NAMES(rtrt_accel_kind, RTRT_ACCEL_COUNT, accel_names, rtrt_accel_name, rtrt_accel_parse)

rtrt_accel_kind rtrt_scene_accel(const rtrt_scene *s) { return s->accel; }

/* Builds the chosen backend's structure if it is not there yet; all (when
 * not NULL) gets the union of the bounded primitives' boxes. */
static rtrt_status build_accel_now(rtrt_scene *s, uint32_t n, aabb *all)
{
    if (s->accel == RTRT_ACCEL_BVH) {
        s->use_embree = 0;
        if (s->bvh_built) return RTRT_OK;
        aabb b;
        rtrt_status st = build_bvh(s, n, &b);
        if (!st && all) *all = b;
        return st;
    }
#ifdef RTRT_HAVE_EMBREE
    rtrt_status st = scene_embree_build(s);
    if (st) return st;
    if (all) *all = bounded_union(s);
    s->use_embree = 1;
    return RTRT_OK;
#else
    (void)bounded_union;
    return ctx_fail(s->ctx, RTRT_ERR_UNSUPPORTED, "the embree backend is not available (rtrt was built without Embree 3)");
#endif
}

/* CPU seconds of the whole process so far, every thread. */
static double process_cpu_seconds(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru)) return 0.0;
    return (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
}

/* build_accel_now, timed (a structure already there costs nothing and keeps its time). */
static rtrt_status build_accel(rtrt_scene *s, uint32_t n, aabb *all)
{
    int had = s->accel == RTRT_ACCEL_BVH ? s->bvh_built : s->embree != NULL;
    uint64_t t0 = clock_now_ns();
    double c0 = process_cpu_seconds();
    rtrt_status st = build_accel_now(s, n, all);
    if (!st && !had) {
        s->build_seconds = (double)(clock_now_ns() - t0) / 1e9;
        s->build_cpu_seconds = process_cpu_seconds() - c0;
    }
    return st;
}

double rtrt_scene_build_seconds(const rtrt_scene *s, double *cpu_seconds)
{
    if (cpu_seconds) *cpu_seconds = s->build_cpu_seconds;
    return s->build_seconds;
}

rtrt_status rtrt_scene_set_accel(rtrt_scene *s, rtrt_accel_kind kind)
{
    if (!rtrt_accel_name(kind))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown acceleration structure %d", (int)kind);
    if (!rtrt_accel_available(kind))
        return ctx_fail(s->ctx, RTRT_ERR_UNSUPPORTED,
                        "the %s backend is not available (rtrt was built without Embree 3; Debian: libembree-dev)",
                        rtrt_accel_name(kind));
    rtrt_accel_kind old = s->accel;
    s->accel = kind;
    if (!s->committed) return RTRT_OK;
    rtrt_status st = build_accel(s, (uint32_t)bounded_count(s), NULL);
    if (st) {
        s->accel = old;
        s->use_embree = old == RTRT_ACCEL_EMBREE && s->embree;
    }
    return st;
}

rtrt_status rtrt_scene_commit(rtrt_scene *s)
{
    if (s->committed) return RTRT_OK;
    if (s->materials_count == 0) {
        uint32_t id;
        rtrt_material m = RTRT_DEFAULT_MATERIAL;
        if (rtrt_scene_add_material(s, &m, &id)) return no_memory(s);
    }
    uint64_t n64 = bounded_count(s);
    if (n64 > PRIM_MAX_INDEX) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "too many primitives");
    uint32_t n = (uint32_t)n64;
    aabb all = aabb_empty();
    rtrt_status st = build_accel(s, n, &all);
    if (st) return st;
    s->bounds = all;
    float extent = n ? v3_max_comp(v3_sub(all.hi, all.lo)) : 1.0f;
    s->epsilon = fmaxf(1e-4f * (isfinite(extent) ? extent : 1.0f), 1e-6f);
    s->committed = 1;
    return RTRT_OK;
}

void rtrt_scene_bounds(const rtrt_scene *s, rtrt_vec3 *lo, rtrt_vec3 *hi)
{
    aabb b = s->bounds;
    if (!(b.lo.x <= b.hi.x)) b = (aabb){v3s(-1.0f), v3s(1.0f)};
    *lo = (rtrt_vec3){b.lo.x, b.lo.y, b.lo.z};
    *hi = (rtrt_vec3){b.hi.x, b.hi.y, b.hi.z};
}

size_t rtrt_scene_bytes(const rtrt_scene *s)
{
    size_t b = (size_t)s->tri_shading_count * sizeof *s->tri_shading + (size_t)s->normals_count * sizeof *s->normals +
               (size_t)s->materials_count * sizeof *s->materials + (size_t)s->tree4.node_count * sizeof(bvh4_node) +
               (size_t)s->tri4_count * sizeof(triangle4) + (size_t)s->tree8.node_count * sizeof(bvh8_node) +
               (size_t)s->tri8_count * sizeof(triangle8) + (size_t)s->tree.prim_count * sizeof(uint32_t);
#ifdef RTRT_HAVE_EMBREE
    if (s->use_embree) b += scene_embree_bytes(s);
#endif
#define SHAPE_BYTES_(KIND, name, plural, shading, params) b += (size_t)s->plural##_count * sizeof *s->plural;
    RTRT_SHAPE_LIST(SHAPE_BYTES_, RTRT_SHAPE_NO_PARAMS_)
#undef SHAPE_BYTES_
    for (uint32_t i = 0; i < s->volumes_count; i++) {
        size_t vb;
        rtrt_volume_info(s->volumes[i].vol, NULL, NULL, NULL, &vb);
        b += vb;
    }
    return b;
}

void rtrt_scene_count(const rtrt_scene *s, rtrt_scene_counts *c)
{
    memset(c, 0, sizeof *c);
#define SHAPE_COUNT_(KIND, name, plural, shading, params) c->plural = s->plural##_count;
    RTRT_SHAPE_LIST(SHAPE_COUNT_, RTRT_SHAPE_NO_PARAMS_)
#undef SHAPE_COUNT_
    c->volumes = s->volumes_count;
    c->materials = s->materials_count;
    c->lights = s->lights_count;
    for (uint32_t i = 0; i < s->tri_shading_count; i++) {
        c->with_normals += s->tri_shading[i].normals != UINT32_MAX;
        c->with_uvs += s->tri_shading[i].uvs != UINT32_MAX;
    }
}

rtrt_status rtrt_scene_add_texture(rtrt_scene *s, const rtrt_texture_desc *caller, uint32_t *id)
{
    rtrt_texture_desc td; /* the fields the caller's header has (rtrt.h: how the API grows) */
    const rtrt_texture_desc *d = CTX_DESC(s->ctx, CTX_DESC_TEXTURE, caller, td);
    if (d->kind > RTRT_TEXTURE_MARBLE || !finite3(d->a) || !finite3(d->b) || !(d->scale >= 0.0f) || !isfinite(d->scale))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "invalid texture");
    texture t;
    memset(&t, 0, sizeof t);
    if (d->kind == RTRT_TEXTURE_IMAGE) {
        const char *why = "unreadable";
        if (!d->path) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "an image texture needs a file");
        if (texture_load_image(&t, d->path, &why))
            return ctx_fail(s->ctx, RTRT_ERR_IO, "%s: cannot read texture: %s", d->path, why);
    }
    t.kind = d->kind;
    t.clamp = d->clamp;
    t.a = from_api(d->a);
    t.b = from_api(d->b);
    t.scale = d->scale > 0.0f ? d->scale : 1.0f;
    if (SCENE_RESERVE_(s, textures, 1)) {
        texture_free(&t);
        return no_memory(s);
    }
    s->textures[s->textures_count++] = t;
    *id = s->textures_count;
    return RTRT_OK;
}

rtrt_status rtrt_scene_set_environment(rtrt_scene *s, const char *path)
{
    texture t;
    const char *why = "unreadable";
    if (texture_load_image(&t, path, &why)) return ctx_fail(s->ctx, RTRT_ERR_IO, "%s: cannot read environment: %s", path, why);
    texture amb;
    /* a 32 x 16 box-filtered copy: ambient light by the normal, without speckle */
    if (texture_downsample(&t, 32, 16, &amb)) {
        texture_free(&t);
        return no_memory(s);
    }
    texture_free(&s->env);
    texture_free(&s->env_ambient);
    s->env = t;
    s->env_ambient = amb;
    return RTRT_OK;
}

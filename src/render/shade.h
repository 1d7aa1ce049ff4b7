/* shade.h — Whitted-style shading: two-hemisphere ambient, Lambert and
 * Phong per light with hard shadows, Schlick-Fresnel metal reflection,
 * compositing through semi-transparent isosurfaces. */
#ifndef RTRT_SHADE_H
#define RTRT_SHADE_H

#include "../scene/scene.h"

/* Per-frame shading state: a snapshot taken when the frame is submitted, so
 * nothing a user changes on the scene mid-frame is read by the workers. */
typedef struct shade_settings {
    int max_depth;
    int shadows;
    vec3 background; /* colour of rays that leave the scene (without an environment map) */
    rtrt_ambient ambient; /* the two-hemisphere ambient (without an environment map) */
} shade_settings;

/* The settings of a frame of scene s: its background and ambient as they are now. */
shade_settings shade_settings_for(const rtrt_scene *s, int max_depth, int shadows);

/* Branches whose weight falls below this are pruned (the seed's ~2 %). */
#define SHADE_MIN_WEIGHT 0.02f
/* Semi-transparent layers followed along one ray at most. */
#define SHADE_MAX_LAYERS 16

typedef struct shade_aov {
    float depth;
    vec3 normal;
} shade_aov;

/* Colour (linear RGB) seen along r. aov, if not NULL, receives the first hit. */
vec3 shade_trace(trace_ctx *tc, const shade_settings *ss, ray *r, int depth, float weight, int layers,
                 shade_aov *aov);

/* shade_trace past its closest-hit query: r's hit is *h (r->tmax already
 * h->t, as scene_intersect leaves it), NULL for a miss. The tile kernel
 * traces primary rays in packets (scene/scene_packet.h) and shades each
 * pixel's hit here, so a pixel's colour is shade_trace's bit for bit. */
vec3 shade_trace_hit(trace_ctx *tc, const shade_settings *ss, ray *r, const hit *h, int depth, float weight,
                     int layers, shade_aov *aov);

/* A primary hit's surface and its answers for the point lights among the
 * first SHADE_PRE_LIGHTS, found ahead with its packet's other hits
 * (shade_packet.h): bit i of `lights`: light i's answer is here; of `lit`:
 * it reaches the surface (n.L > 0, not shadowed), along L[i] at cosine
 * ndl[i]. A light whose bit is clear is computed in shade_local as usual. */
#define SHADE_PRE_LIGHTS 8
typedef struct shade_pre {
    surface sf;
    unsigned lights, lit;
    vec3 L[SHADE_PRE_LIGHTS];
    float ndl[SHADE_PRE_LIGHTS];
    /* local_ready: every light was answered here and `local` is shade_local's
     * whole result (the packet's eight computed side by side) */
    int local_ready;
    vec3 local;
} shade_pre;

/* Whether shade_trace_pre's colour for pre is pre->local itself: every
 * light answered ahead (local_ready) and nothing trace_from_hit adds to
 * shade_local's result (not emissive or glass, which never get local, not
 * polished or metal, which reflect, and opaque). The tile kernel then takes
 * the colour, and the first-hit AOVs (t and the normal), without the call. */
static inline int shade_pre_final(const shade_pre *pre)
{
    const surface *sf = &pre->sf;
    rtrt_material_kind k = sf->m.kind;
    return pre->local_ready && !sf->emissive && k != RTRT_MATERIAL_EMISSIVE && k != RTRT_MATERIAL_DIELECTRIC &&
           k != RTRT_MATERIAL_POLISHED && k != RTRT_MATERIAL_METAL && !(sf->opacity < 1.0f);
}

/* shade_trace_hit of a hit whose surface and light answers are in *pre
 * (h is not NULL): the same colour bit for bit, without recomputing them. */
vec3 shade_trace_pre(trace_ctx *tc, const shade_settings *ss, ray *r, const hit *h, const shade_pre *pre,
                     shade_aov *aov);

/* Eyelight (RTRT_SHADE_EYELIGHT): the primary ray alone, grey |cos| of the
 * angle between the hit's shading normal and the ray (unit length), black on
 * a miss: what Embree's viewer shows, for comparing ray rates. */
vec3 shade_eyelight(trace_ctx *tc, ray *r, shade_aov *aov);
/* shade_eyelight of a hit already found (NULL: a miss), as shade_trace_hit. */
vec3 shade_eyelight_hit(trace_ctx *tc, const ray *r, const hit *h, shade_aov *aov);

/* Schlick's approximation of Fresnel reflectance with reflectance r0 at normal incidence. */
static inline vec3 shade_schlick(vec3 r0, float cos_theta)
{
    float m = 1.0f - cos_theta;
    m = m < 0.0f ? 0.0f : m;
    float m5 = m * m * m * m * m;
    return v3_add(r0, v3_scale(v3_sub(v3s(1.0f), r0), m5));
}

/* A dielectric boundary seen from the side the ray comes from: cos_i is the
 * cosine to the normal facing the ray, eta = n(from) / n(to). Returns the
 * reflected fraction R (Schlick; 1 under total internal reflection); the
 * transmitted fraction is 1 - R, so the two always sum to one. *cos_t gets
 * the cosine of the refracted ray. */
float shade_dielectric_reflectance(float cos_i, float eta, float *cos_t);
/* The exact unpolarised Fresnel reflectance, for comparison in tests. */
float shade_fresnel_exact(float cos_i, float eta);

#endif

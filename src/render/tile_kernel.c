/* tile_kernel.c — primary rays of a pixel, and a tile of them into the
 * driver's buffers. */
#include "tile_kernel.h"

#include <emmintrin.h>
#include <math.h>
#include <string.h>

#include "../core/rng.h"
#include "../scene/scene_packet.h"
#include "camera_rays8.h"
#include "shade_dvr.h"
#include "shade_packet.h"
#include "tile_cull.h"
#include "srgb.h"
#include "tile_frustum.h"

/* One pixel's accumulated linear sum (lanes x, y, z; w ignored) times
 * inv_total, to 8-bit sRGB with alpha 255 in one 32-bit store. The same
 * float operations as to_srgb, four lanes at once: maxps(c, 0) is
 * "c > 0 ? c : 0" and minps(c, 1) is "c < 1 ? c : 1" (NaN lands on 0 as
 * there), then c * 4096 + 0.5 (two roundings, no FMA: SSE2 has none) and
 * truncation (cvttps2dq is C's float-to-int conversion); so every byte
 * equals to_srgb's. Slices spend a sixth of a frame in this conversion and
 * its three byte stores. */
static inline void store_srgb(uint8_t *out, __m128 acc, __m128 inv_total)
{
    __m128 c = _mm_mul_ps(acc, inv_total);
    c = _mm_min_ps(_mm_max_ps(c, _mm_setzero_ps()), _mm_set1_ps(1.0f));
    __m128i k = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(c, _mm_set1_ps(4096.0f)), _mm_set1_ps(0.5f)));
    uint32_t r = srgb_lut[_mm_cvtsi128_si32(k)];
    uint32_t g = srgb_lut[_mm_cvtsi128_si32(_mm_shuffle_epi32(k, 1))];
    uint32_t b = srgb_lut[_mm_cvtsi128_si32(_mm_shuffle_epi32(k, 2))];
    uint32_t word = r | g << 8 | b << 16 | 0xffu << 24; /* bytes r, g, b, a in memory (x86 is little-endian) */
    memcpy(out, &word, sizeof word);
}

tile_target tile_target_of(const framebuffer *fb, uint8_t *rgba)
{
    return (tile_target){fb->width, fb->height, fb->tiles_x, rgba, fb->accum, fb->depth, fb->normal};
}

/* The image point pixel (x, y) samples for sample index `sample`: its
 * middle for sample 0, else a jittered point. */
static inline void pixel_point(int x, int y, uint32_t sample, float *px, float *py)
{
    float jx = 0.5f, jy = 0.5f;
    if (sample > 0) {
        uint32_t h = rng_hash3((uint32_t)x, (uint32_t)y, sample);
        jx = rng_float(h);
        jy = rng_float(rng_hash(h));
    }
    *px = (float)x + jx;
    *py = (float)y + jy;
}

/* The camera's ray through image point (px, py). */
static inline ray point_ray(const frame_state *fs, float px, float py)
{
    vec3 d = camera_dir(&fs->cam, px, py);
    return ray_make(camera_origin(&fs->cam, px, py), d, 0.0f, INFINITY);
}

/* The primary ray of pixel (x, y) for sample index `sample`. */
static inline ray primary_ray(const frame_state *fs, int x, int y, uint32_t sample)
{
    float px, py;
    pixel_point(x, y, sample, &px, &py);
    return point_ray(fs, px, py);
}

/* The pixel's and sample's random stream: tc->rng = rng_hash3(seed) on its
 * first use (shade.c's next_float). */
static inline void seed_pixel(trace_ctx *tc, int x, int y, uint32_t sample)
{
    tc->rng_seed[0] = (uint32_t)x ^ 0x9e3779b9u;
    tc->rng_seed[1] = (uint32_t)y;
    tc->rng_seed[2] = sample * 0x85ebca6bu + 1u;
    tc->rng_pending = 1;
}

/* tile_kernel_pixel with the primary ray starting at tmin (tile_cull's
 * start for the pixel: nothing it could hit lies nearer). */
static vec3 pixel_from(const frame_state *fs, trace_ctx *tc, int x, int y, uint32_t sample, shade_aov *aov, float tmin)
{
    ray ray = primary_ray(fs, x, y, sample);
    ray.tmin = tmin;
    seed_pixel(tc, x, y, sample);
    if (__builtin_expect(fs->shade_mode == RTRT_SHADE_EYELIGHT, 0)) return shade_eyelight(tc, &ray, aov);
    return shade_trace(tc, &fs->shade, &ray, 0, 1.0f, 0, aov);
}

vec3 tile_kernel_pixel(const frame_state *fs, trace_ctx *tc, int x, int y, uint32_t sample, shade_aov *aov)
{
    return pixel_from(fs, tc, x, y, sample, aov, 0.0f); /* point_ray's own tmin */
}

static inline void store_aov(const tile_target *t, uint32_t idx, const shade_aov *aov)
{
    t->depth[idx] = aov->depth;
    t->normal[3 * idx] = aov->normal.x;
    t->normal[3 * idx + 1] = aov->normal.y;
    t->normal[3 * idx + 2] = aov->normal.z;
}

/* Packets of 4x2 pixels: a tile row pair holds TILE_W / 4 of them. */
#define PACKET_PW 4
#define PACKET_PH 2
_Static_assert(PACKET_PW * PACKET_PH == SCENE_PACKET_W, "a packet is one 4x2 pixel block");
_Static_assert(TILE_W % PACKET_PW == 0 && TILE_H % PACKET_PH == 0, "tiles are whole packets");

/* Whether a frame may skip the tiles tile_frustum_misses finds (and the
 * pixels tile_cull finds, tile_kernel.h): a pinhole camera, and a miss that
 * is one colour whatever the ray (no environment map) with nothing outside
 * the tree (no unbounded shapes). */
int tile_misses_skippable(const frame_state *fs, const rtrt_scene *s)
{
    if (fs->cam.ortho || (fs->shade_mode != RTRT_SHADE_EYELIGHT && s->env.rgb)) return 0;
#define TILE_UNBOUNDED_(KIND, name, plural, shading, params) \
    if (!KIND##_IN_BVH && s->plural##_count) return 0;
    RTRT_SHAPE_LIST(TILE_UNBOUNDED_, RTRT_SHAPE_NO_PARAMS_)
#undef TILE_UNBOUNDED_
    return 1;
}

/* A tile no ray of which can hit, straight into the buffers: each pixel's
 * samples of the miss colour (shade_trace_hit's and shade_eyelight_hit's
 * for no hit) summed in the same order, so the same sum for every pixel;
 * the same AOVs and count of rays; the accumulation and the sRGB bytes as
 * tile_kernel_render makes them, the bytes converted once for the tile
 * where a first sample makes them all the same. */
static void tile_missed(const frame_state *fs, trace_ctx *tc, const tile_target *t, uint32_t tile, int x0, int y0,
                        __m128 inv_v)
{
    vec3 c = fs->shade_mode == RTRT_SHADE_EYELIGHT ? v3s(0.0f) : fs->shade.background, sum = v3s(0.0f);
    for (int s = 0; s < fs->spp; s++) sum = v3_add(sum, c);
    int w = t->width - x0 < TILE_W ? t->width - x0 : TILE_W, h = t->height - y0 < TILE_H ? t->height - y0 : TILE_H;
    int want_aov = fs->aovs != 0 && fs->sample_base == 0;
    uint8_t word[4];
    store_srgb(word, _mm_setr_ps(sum.x, sum.y, sum.z, 0.0f), inv_v);
    if (fs->sample_base == 0 && !want_aov) {
        /* the common case as two fills: the sums (lane w 0: never read, rtrt_renderer_read_linear sets alpha) and the
         * bytes; a tile's pixels are consecutive, each row TILE_W of them */
        const __m128 a = _mm_setr_ps(sum.x, sum.y, sum.z, 0.0f);
        uint32_t w32;
        memcpy(&w32, word, 4);
        const __m128i b = _mm_set1_epi32((int)w32);
        for (int py = 0; py < h; py++) {
            uint32_t row = tile * TILE_PIXELS + (uint32_t)(py * TILE_W);
            float *acc = t->accum + 4 * (size_t)row;
            uint8_t *out = t->rgba + 4 * (size_t)row;
            int px = 0;
            for (; px + 4 <= w; px += 4) _mm_storeu_si128((__m128i *)(out + 4 * px), b);
            for (; px < w; px++) memcpy(out + 4 * px, word, 4);
            px = 0;
            for (; px + 4 <= w; px += 4) {
                _mm_store_ps(acc + 4 * px, a), _mm_store_ps(acc + 4 * px + 4, a);
                _mm_store_ps(acc + 4 * px + 8, a), _mm_store_ps(acc + 4 * px + 12, a);
            }
            for (; px < w; px++) _mm_store_ps(acc + 4 * px, a);
        }
        tc->rays += (uint64_t)(w * h) * (uint64_t)fs->spp;
        return;
    }
    for (int py = 0; py < h; py++)
        for (int px = 0; px < w; px++) {
            uint32_t idx = tile * TILE_PIXELS + (uint32_t)(py * TILE_W + px);
            if (want_aov) store_aov(t, idx, &(shade_aov){INFINITY, v3s(0.0f)});
            float *acc = t->accum + 4 * (size_t)idx;
            if (fs->sample_base == 0) {
                acc[0] = sum.x;
                acc[1] = sum.y;
                acc[2] = sum.z;
                memcpy(t->rgba + 4 * (size_t)idx, word, 4);
            } else {
                acc[0] += sum.x;
                acc[1] += sum.y;
                acc[2] += sum.z;
                store_srgb(t->rgba + 4 * (size_t)idx, _mm_setr_ps(acc[0], acc[1], acc[2], 0.0f), inv_v);
            }
        }
    tc->rays += (uint64_t)(w * h) * (uint64_t)fs->spp;
}

/* Every sample of the tile's pixels into sum (tile order), the primary rays
 * eight at a time through scene_intersect_packet and each pixel shaded from
 * its hit as tile_kernel_pixel shades it: per pixel the same samples in the
 * same order, the same hits, the same random stream, so the same sums.
 * With full shading the whole tile's hits are found first, then their
 * surfaces and point lights together (shade_prepare_tile: the tile's shadow
 * rays to a light share one walk of the tree), then the pixels shaded in
 * order; nothing there draws from a pixel's random stream. */
static void tile_packets(const frame_state *fs, trace_ctx *tc, const tile_target *t, uint32_t tile, int x0, int y0,
                         vec3 *sum, __m128 inv_v)
{
    /* one sample over a fresh accumulation: each pixel's sum (0 + c, as the loop below adds it) and
     * its bytes stored here as tile_kernel_render would store them, not kept for its loop */
    int direct = fs->spp == 1 && fs->sample_base == 0;
    int eyelight = fs->shade_mode == RTRT_SHADE_EYELIGHT;
    enum { NP = (TILE_W / PACKET_PW) * (TILE_H / PACKET_PH) };
    _Static_assert(NP == SHADE_TILE_PACKETS, "a tile is SHADE_TILE_PACKETS packets");
    ray r[NP][SCENE_PACKET_W];
    hit h[NP][SCENE_PACKET_W];
    unsigned active[NP], found[NP];
    shade_pre pre[NP][SCENE_PACKET_W];
    for (int s = 0; s < fs->spp; s++) {
        uint32_t sample = fs->sample_base + (uint32_t)s;
        int want_aov = fs->aovs != 0 && sample == 0;
        unsigned any = 0;
        ray8_soa soa[NP];
        /* a whole tile's pixel centres (no jitter) without the lane loop: x + 0.5 and y + 0.5 are exact */
        int centres = sample == 0 && x0 + TILE_W <= t->width && y0 + TILE_H <= t->height;
        for (int p = 0; p < NP; p++) {
            int bx = (p % (TILE_W / PACKET_PW)) * PACKET_PW, by = (p / (TILE_W / PACKET_PW)) * PACKET_PH;
            float ipx[SCENE_PACKET_W], ipy[SCENE_PACKET_W];
            found[p] = 0;
            if (centres && !fs->cam.ortho) {
                active[p] = (1u << SCENE_PACKET_W) - 1u;
                __m128 xs = _mm_add_ps(_mm_set1_ps((float)(x0 + bx)), _mm_setr_ps(0.5f, 1.5f, 2.5f, 3.5f));
                __m128 y = _mm_set1_ps((float)(y0 + by) + 0.5f);
                _Static_assert(PACKET_PW == 4 && PACKET_PH == 2, "two rows of four lanes");
                _mm_storeu_ps(ipx, xs), _mm_storeu_ps(ipx + 4, xs);
                _mm_storeu_ps(ipy, y), _mm_storeu_ps(ipy + 4, _mm_add_ps(y, _mm_set1_ps(1.0f)));
                camera_rays8(&fs->cam, ipx, ipy, r[p], &soa[p]);
                continue;
            }
            active[p] = 0;
            for (int l = 0; l < SCENE_PACKET_W; l++) {
                int x = x0 + bx + l % PACKET_PW, y = y0 + by + l / PACKET_PW;
                if (x < t->width && y < t->height) active[p] |= 1u << l;
                pixel_point(x, y, sample, &ipx[l], &ipy[l]); /* primary_ray's point */
            }
            if (!active[p]) continue;
            if (fs->cam.ortho) {
                for (unsigned todo = active[p]; todo; todo &= todo - 1) {
                    int l = __builtin_ctz(todo);
                    r[p][l] = point_ray(fs, ipx[l], ipy[l]);
                }
            } else {
                camera_rays8(&fs->cam, ipx, ipy, r[p], &soa[p]);
            }
        }
        /* the pinhole's rays of the tile: one walk of the tree lists the leaves any of them may reach */
        scene_leaf_list list;
        list.n = -1; /* not built (the rest is written by the build) */
        if (!fs->cam.ortho) {
            scene_ray_bounds b;
            scene_bounds_of(soa, active, NP, &b);
            scene_leaf_list_build(tc, &b, &list);
        }
        for (int p = 0; p < NP; p++) {
            if (!active[p]) continue;
            const ray8_soa *sp = fs->cam.ortho ? NULL : &soa[p];
            found[p] = list.n >= 0 ? scene_intersect_list(tc, &list, r[p], sp, h[p], active[p])
                                   : scene_intersect_packet(tc, r[p], sp, h[p], active[p]);
            any |= found[p];
        }
        int prepared = !eyelight && any;
        if (prepared) shade_prepare_tile(tc, &fs->shade, NP, (const ray(*)[8])r, (const hit(*)[8])h, found, pre);
        /* a miss without an environment map is the background (trace_from_hit's first branch) */
        int plain_miss = !eyelight && !tc->scene->env.rgb;
        for (int p = 0; p < NP; p++) {
            int bx = (p % (TILE_W / PACKET_PW)) * PACKET_PW, by = (p / (TILE_W / PACKET_PW)) * PACKET_PH;
            for (unsigned todo = active[p]; todo; todo &= todo - 1) {
                int l = __builtin_ctz(todo);
                int px = bx + l % PACKET_PW, py = by + l / PACKET_PW;
                uint32_t k = (uint32_t)(py * TILE_W + px);
                shade_aov aov;
                int hl = (found[p] >> l) & 1u;
                vec3 c;
                /* the pixel's colour where it needs no call: what the calls below return, and no random
                 * draws (the stream is seeded for the calls only) */
                if (hl ? prepared && shade_pre_final(&pre[p][l]) : plain_miss) {
                    c = hl ? pre[p][l].local : fs->shade.background;
                    if (want_aov) aov = hl ? (shade_aov){h[p][l].t, pre[p][l].sf.n} : (shade_aov){INFINITY, v3s(0.0f)};
                } else {
                    seed_pixel(tc, x0 + px, y0 + py, sample);
                    const hit *hp = hl ? &h[p][l] : NULL;
                    shade_aov *ap = want_aov ? &aov : NULL;
                    c = eyelight          ? shade_eyelight_hit(tc, &r[p][l], hp, ap)
                        : prepared && hl ? shade_trace_pre(tc, &fs->shade, &r[p][l], hp, &pre[p][l], ap)
                                         : shade_trace_hit(tc, &fs->shade, &r[p][l], hp, 0, 1.0f, 0, ap);
                }
                if (want_aov) store_aov(t, tile * TILE_PIXELS + k, &aov);
                if (direct) {
                    vec3 v = v3_add(v3s(0.0f), c); /* the sum's first add: -0 becomes +0 there too */
                    uint32_t idx = tile * TILE_PIXELS + k;
                    __m128 a = _mm_setr_ps(v.x, v.y, v.z, 0.0f);
                    _mm_store_ps(t->accum + 4 * (size_t)idx, a);
                    store_srgb(t->rgba + 4 * (size_t)idx, a, inv_v);
                } else {
                    sum[k] = v3_add(sum[k], c);
                }
            }
        }
    }
}

/* Whether a tile of tc's scene goes through tile_dvr_packets: a DVR volume in it. */
static int dvr_packets_ok(const frame_state *fs, const trace_ctx *tc)
{
    if (fs->shade_mode == RTRT_SHADE_EYELIGHT) return 0;
    for (uint32_t i = 0; i < tc->scene->volumes_count; i++)
        if (tc->styles[i].mode == RTRT_VOLUME_DVR) return 1;
    return 0;
}

/* The pixel blocks of tile_dvr_packets: DVR_PACKET rays, 4 wide. */
#define DVR_PW 4
#define DVR_PH (DVR_PACKET / DVR_PW)
_Static_assert(TILE_W % DVR_PW == 0 && TILE_H % DVR_PH == 0, "a tile is whole DVR blocks");

/* tile_packets for scenes with DVR volumes (which the packet traversal
 * does not take): the primary rays of a 4x4 block one by one, as
 * tile_kernel_pixel traces them, then the block's DVR hits marched side by
 * side (shade_dvr_prepare) and each pixel shaded from its hit as
 * tile_kernel_pixel shades it, taking its march from there: per pixel the
 * same rays, hits, marches and random stream, so the same sums. */
static void tile_dvr_packets(const frame_state *fs, trace_ctx *tc, const tile_target *t, uint32_t tile, int x0, int y0,
                             vec3 *sum)
{
    for (int s = 0; s < fs->spp; s++) {
        uint32_t sample = fs->sample_base + (uint32_t)s;
        int want_aov = fs->aovs != 0 && sample == 0;
        for (int by = 0; by < TILE_H; by += DVR_PH) {
            for (int bx = 0; bx < TILE_W; bx += DVR_PW) {
                ray r[DVR_PACKET];
                hit h[DVR_PACKET];
                unsigned active = 0, found = 0;
                float ipx[DVR_PACKET], ipy[DVR_PACKET];
                for (int l = 0; l < DVR_PACKET; l++) {
                    int x = x0 + bx + l % DVR_PW, y = y0 + by + l / DVR_PW;
                    if (x < t->width && y < t->height) active |= 1u << l;
                    pixel_point(x, y, sample, &ipx[l], &ipy[l]); /* primary_ray's point */
                }
                /* the pinhole's rays 8 at a time (primary_ray's bits) where the CPU has AVX2 */
                int rays8 = !fs->cam.ortho && tc->scene->wide8;
                for (int l = 0; rays8 && l < DVR_PACKET; l += 8) camera_rays8(&fs->cam, ipx + l, ipy + l, r + l, NULL);
                for (unsigned todo = active; todo; todo &= todo - 1) {
                    int l = __builtin_ctz(todo);
                    if (!rays8) r[l] = point_ray(fs, ipx[l], ipy[l]);
                    if (scene_intersect(tc, &r[l], &h[l])) found |= 1u << l;
                }
                dvr_result pre[DVR_PACKET];
                unsigned marched = found ? shade_dvr_prepare(tc, r, h, found, pre) : 0;
                for (unsigned todo = active; todo; todo &= todo - 1) {
                    int l = __builtin_ctz(todo);
                    int px = bx + l % DVR_PW, py = by + l / DVR_PW;
                    uint32_t k = (uint32_t)(py * TILE_W + px);
                    seed_pixel(tc, x0 + px, y0 + py, sample);
                    shade_aov aov;
                    tc->dvr_pre = (marched >> l) & 1u ? &pre[l] : NULL;
                    vec3 c = shade_trace_hit(tc, &fs->shade, &r[l], (found >> l) & 1u ? &h[l] : NULL, 0, 1.0f, 0,
                                             want_aov ? &aov : NULL);
                    tc->dvr_pre = NULL;
                    if (want_aov) store_aov(t, tile * TILE_PIXELS + k, &aov);
                    sum[k] = v3_add(sum[k], c);
                }
            }
        }
    }
}

/* The samples of one pixel, summed; the first-hit AOVs where sample 0 is among them. */
static vec3 pixel_samples(const frame_state *fs, trace_ctx *tc, const tile_target *t, int x, int y, uint32_t idx,
                          float tmin)
{
    vec3 sum = v3s(0.0f);
    for (int s = 0; s < fs->spp; s++) {
        uint32_t sample = fs->sample_base + (uint32_t)s;
        int want_aov = fs->aovs != 0 && sample == 0;
        shade_aov aov;
        vec3 c = pixel_from(fs, tc, x, y, sample, want_aov ? &aov : NULL, tmin);
        if (want_aov) store_aov(t, idx, &aov);
        sum = v3_add(sum, c);
    }
    return sum;
}

void tile_kernel_render(const frame_state *fs, trace_ctx *tc, const tile_target *t, uint32_t tile)
{
    int tx = (int)(tile % (uint32_t)t->tiles_x), ty = (int)(tile / (uint32_t)t->tiles_x);
    float inv_total = 1.0f / (float)(fs->sample_base + (uint32_t)fs->spp);
    __m128 inv_v = _mm_set1_ps(inv_total);
    vec3 sums[TILE_PIXELS];
    int packets = scene_packet_ok(tc) ? 1 : dvr_packets_ok(fs, tc) ? 2 : 0;
    if (packets == 1 && tile_misses_skippable(fs, tc->scene)) {
        int x0 = tx * TILE_W, y0 = ty * TILE_H;
        int x1 = x0 + TILE_W < t->width ? x0 + TILE_W : t->width, y1 = y0 + TILE_H < t->height ? y0 + TILE_H : t->height;
        if (tile_frustum_misses(&fs->cam, &tc->scene->tree8, x0, y0, x1, y1)) {
            tile_missed(fs, tc, t, tile, x0, y0, inv_v);
            return;
        }
    }
    if (packets == 1 && fs->spp == 1 && fs->sample_base == 0) { /* the pixels stored as they are shaded */
        tile_packets(fs, tc, t, tile, tx * TILE_W, ty * TILE_H, NULL, inv_v);
        return;
    }
    /* a scene of isosurface volumes: the tile's pixels whose rays can reach
     * no live macrocell (tile_cull_build) take the miss colour, the others'
     * primary rays start at their 4x4 block's cull.start */
    int culled_on = packets == 0 && fs->cull.on, culled = 0;
    if (culled_on) {
        /* the tile's pixels inside the image, two rows a word */
        int w = t->width - tx * TILE_W < TILE_W ? t->width - tx * TILE_W : TILE_W;
        int h = t->height - ty * TILE_H < TILE_H ? t->height - ty * TILE_H : TILE_H;
        uint64_t row = (1ull << w) - 1ull, in[2] = {0, 0}; /* w <= 32 */
        for (int y = 0; y < h; y++) in[y >> 1] |= row << (32 * (y & 1));
        uint64_t live0 = fs->cull.bits[2 * (size_t)tile] & in[0], live1 = fs->cull.bits[2 * (size_t)tile + 1] & in[1];
        if (!live0 && !live1) {
            tile_missed(fs, tc, t, tile, tx * TILE_W, ty * TILE_H, inv_v);
            return;
        }
        culled = live0 != in[0] || live1 != in[1]; /* some pixel takes the miss colour */
    }
    /* a culled pixel's samples: tile_missed's sum */
    vec3 miss = fs->shade_mode == RTRT_SHADE_EYELIGHT ? v3s(0.0f) : fs->shade.background, miss_sum = v3s(0.0f);
    if (culled)
        for (int s = 0; s < fs->spp; s++) miss_sum = v3_add(miss_sum, miss);
    if (packets) {
        for (int k = 0; k < TILE_PIXELS; k++) sums[k] = v3s(0.0f);
        if (packets == 1)
            tile_packets(fs, tc, t, tile, tx * TILE_W, ty * TILE_H, sums, inv_v);
        else
            tile_dvr_packets(fs, tc, t, tile, tx * TILE_W, ty * TILE_H, sums);
    }
    for (int py = 0; py < TILE_H; py++) {
        int y = ty * TILE_H + py;
        if (y >= t->height) break;
        for (int px = 0; px < TILE_W; px++) {
            int x = tx * TILE_W + px;
            if (x >= t->width) break;
            uint32_t idx = tile * TILE_PIXELS + (uint32_t)(py * TILE_W + px);
            vec3 sum;
            if (packets)
                sum = sums[py * TILE_W + px];
            else if (culled && !tile_cull_live(fs, tile, px, py)) {
                sum = miss_sum;
                if (fs->aovs != 0 && fs->sample_base == 0) store_aov(t, idx, &(shade_aov){INFINITY, v3s(0.0f)});
                tc->rays += (uint64_t)fs->spp;
            } else
                sum = pixel_samples(fs, tc, t, x, y, idx,
                                    culled_on ? fs->cull.start[tile * TILE_CULL_BLOCKS + (uint32_t)(px / TILE_CULL_BW)] : 0.0f);
            float *acc = t->accum + 4 * (size_t)idx;
            __m128 a;
            if (fs->sample_base == 0) {
                a = _mm_setr_ps(sum.x, sum.y, sum.z, 0.0f); /* from registers: no reload of the stores */
                _mm_store_ps(acc, a);                       /* lane w 0: never read (alpha is set on reading) */
            } else {
                acc[0] += sum.x;
                acc[1] += sum.y;
                acc[2] += sum.z;
                a = _mm_setr_ps(acc[0], acc[1], acc[2], 0.0f);
            }
            store_srgb(t->rgba + 4 * (size_t)idx, a, inv_v);
        }
    }
}

/* tile_cull.c — which pixels' primary rays can reach a live macrocell
 * (issue 12). A scene of isosurface volumes covers many more pixels with
 * its boxes than with its surfaces; the rays of the pixels beside the
 * surfaces walked the macrocells for nothing (on the MRI at 256x256 a fifth
 * of a frame's instructions). Once a frame, before the tiles: every level-0
 * block that holds an isovalue (volume_live_blocks), grown by a margin,
 * projected through the pinhole; each pixel whose square meets its
 * projection, grown by a twentieth of a pixel, is marked (a bit a pixel:
 * the pixels beside a surface the marks of whole 4x4 blocks grown by two
 * pixels let through were a fifth of the MRI's primary walks, most of them
 * misses). An unmarked pixel's rays, with any
 * jitter inside the pixel, pass no live block, so the walk finds no hit
 * (volume_cull.c says why) and tile_kernel_render gives it the miss
 * colour, as tile_missed does for a tile the scene's boxes miss; marked
 * pixels are traced as before, so every pixel keeps its bits.
 *
 * A box wholly in front of the eye projects inside the rectangle that
 * interval arithmetic on its camera coordinates gives (mark_block); all in
 * double, on the exact linear maps from voxel to camera coordinates. The
 * pixel margin (CULL_MARGIN) dwarfs the float rays' error, and the box
 * margin (1e-2 voxel + 1e-5 of the coordinates' size) the DDA's and the
 * voxel transform's rounding. Each 4x4 block of pixels also keeps the
 * nearest depth of the live blocks that mark it: its primary rays start
 * there (tile_kernel_render). */
#include "tile_cull.h"

#include <math.h>
#include <string.h>
#include <stdatomic.h>

#include "../core/memory.h"
#include "../par/parallel_for.h"
#include "../par/pool.h"
#include "tile_kernel.h"

typedef struct cull_proj {
    /* camera coordinates (a along fwd, b along right, c along up) of voxel p:
     * k0[j] + sum_a k[j][a] p[a] */
    double k0[3], k[3][3];
    double grow;                       /* voxels */
    int bs0;                           /* a level-0 block's edge in cells */
    double rad0[3];                    /* the camera coordinates' radii over such a block, grown */
    double sx_scale, sy_scale;         /* pixel x = (b / a + 1) sx_scale, y = (1 - c / a) sy_scale */
    int width, height, tiles_x;
    uint64_t *cull;
    float *cull_t;                     /* fs->cull.start */
} cull_proj;

/* The rays' rounding is ~1e-5 of a pixel (the image point in float, the
 * direction normalised in float); the margin is thousands of times that. */
#define CULL_MARGIN 0.05

/* The word of fs->cull.bits that holds pixel row y of tile column tx, and the
 * bits there of the rectangle rc's pixels on that row. */
static inline size_t cull_word(int tiles_x, int tx, int y)
{
    return 2 * ((size_t)(y / TILE_H) * (size_t)tiles_x + (size_t)tx) + (size_t)((y % TILE_H) >> 1);
}
static inline uint64_t cull_row_bits(const int rc[4], int tx, int y)
{
    int a = rc[0] - tx * TILE_W, b = rc[2] - tx * TILE_W;
    a = a < 0 ? 0 : a;
    b = b > TILE_W - 1 ? TILE_W - 1 : b;
    uint64_t m = ((2ull << b) - 1ull) & ~((1ull << a) - 1ull);
    return m << (32 * ((y % TILE_H) & 1));
}

/* The pixel rectangle [px0, px1] x [py0, py1] the rays through the voxel
 * box [lo, hi] (grown) can come from: 0; 1 where it cannot tell (the box
 * at or across the eye's plane, NaN); 2 when no pixel (behind the eye, or
 * outside the image). */
static int block_rect(const cull_proj *p, const int lo_i[3], const int hi_i[3], int rect[4], double *near)
{
    /* interval arithmetic over the grown box: its camera coordinates lie in
     * [A - ra, A + ra] x [B - rb, B + rb] x [C - rc, C + rc], and b / a and
     * c / a in the quotient intervals (wider than the box's own image: no
     * more pixels are culled than the exact projection would allow) */
    double m[3], h[3], ctr[3], rad[3];
    int full = 1; /* a level-0 block of full size: its radii are p->rad0 */
    for (int a = 0; a < 3; a++) {
        m[a] = 0.5 * (lo_i[a] + hi_i[a]);
        h[a] = 0.5 * (hi_i[a] - lo_i[a]) + p->grow;
        full &= hi_i[a] - lo_i[a] == p->bs0;
    }
    for (int j = 0; j < 3; j++) {
        const double *k = p->k[j];
        ctr[j] = p->k0[j] + k[0] * m[0] + k[1] * m[1] + k[2] * m[2];
        rad[j] = full ? p->rad0[j] : fabs(k[0]) * h[0] + fabs(k[1]) * h[1] + fabs(k[2]) * h[2];
    }
    double alo = ctr[0] - rad[0], ahi = ctr[0] + rad[0];
    if (ahi < 0.0) return 2;     /* wholly behind the eye: no ray goes there */
    if (!(alo > 0.0)) return 1;  /* at or across the eye's plane (or NaN): cannot tell */
    *near = alo;
    double ilo = 1.0 / alo, ihi = 1.0 / ahi; /* ilo >= ihi > 0 */
    double blo = ctr[1] - rad[1], bhi = ctr[1] + rad[1], clo = ctr[2] - rad[2], chi = ctr[2] + rad[2];
    double sxlo = blo * (blo >= 0.0 ? ihi : ilo), sxhi = bhi * (bhi >= 0.0 ? ilo : ihi);
    double sylo = clo * (clo >= 0.0 ? ihi : ilo), syhi = chi * (chi >= 0.0 ? ilo : ihi);
    double xmin = (sxlo + 1.0) * p->sx_scale, xmax = (sxhi + 1.0) * p->sx_scale;
    double ymin = (1.0 - syhi) * p->sy_scale, ymax = (1.0 - sylo) * p->sy_scale;
    if (!(xmin <= xmax && ymin <= ymax)) return 1; /* NaN */
    /* pixel px's rays have x in [px, px + 1]: it is marked when that meets
     * [xmin, xmax] grown by CULL_MARGIN pixels (rows likewise) */
    double x0 = ceil(xmin - CULL_MARGIN - 1.0), x1 = floor(xmax + CULL_MARGIN);
    double y0 = ceil(ymin - CULL_MARGIN - 1.0), y1 = floor(ymax + CULL_MARGIN);
    if (x1 < 0.0 || y1 < 0.0 || x0 > p->width - 1.0 || y0 > p->height - 1.0) return 2;
    rect[0] = x0 < 0.0 ? 0 : (int)x0, rect[1] = y0 < 0.0 ? 0 : (int)y0;
    rect[2] = x1 > p->width - 1.0 ? p->width - 1 : (int)x1;
    rect[3] = y1 > p->height - 1.0 ? p->height - 1 : (int)y1;
    return 0;
}

/* volume_live_blocks' visitor: a live level-0 block marks the cull blocks
 * its rectangle touches and lowers their start to its nearest depth; a top
 * block whose rectangle is marked all over already, with starts no later
 * than its own nearest depth, passes over its children (their boxes lie in
 * its box, so their rectangles in its rectangle and their depths behind
 * its: they could change nothing). */
static int mark_block(void *arg, int level, const int lo[3], const int hi[3])
{
    cull_proj *p = arg;
    int rc[4];
    double near = 0.0;
    int k = block_rect(p, lo, hi, rc, &near);
    if (k == 2) return level == 2 ? 2 : 0;
    if (k == 1) return level == 2 ? 0 : 1; /* a top block the eye is near: its children tell */
    int cx0 = rc[0] / TILE_CULL_BW, cx1 = rc[2] / TILE_CULL_BW, ty0 = rc[1] / TILE_H, ty1 = rc[3] / TILE_H;
    /* the start of a ray through the eye along the unit d: a point at depth
     * a along the unit fwd is reached at t = a / (d . fwd) >= a; shrunk by
     * far more than the rays' rounding (the box is grown by p->grow too) */
    float t = (float)(near * (1.0 - 1e-5));
    int tx0 = rc[0] / TILE_W, tx1 = rc[2] / TILE_W;
    if (level == 2) {
        for (int ty = ty0; ty <= ty1; ty++)
            for (int cx = cx0; cx <= cx1; cx++)
                if (p->cull_t[(size_t)ty * p->tiles_x * TILE_CULL_BLOCKS + (size_t)cx] > t) return 0;
        for (int y = rc[1]; y <= rc[3]; y++)
            for (int tx = tx0; tx <= tx1; tx++) {
                uint64_t want = cull_row_bits(rc, tx, y);
                if ((p->cull[cull_word(p->tiles_x, tx, y)] & want) != want) return 0;
            }
        return 2;
    }
    for (int y = rc[1]; y <= rc[3]; y++)
        for (int tx = tx0; tx <= tx1; tx++) p->cull[cull_word(p->tiles_x, tx, y)] |= cull_row_bits(rc, tx, y);
    for (int ty = ty0; ty <= ty1; ty++) {
        float *ts = p->cull_t + (size_t)ty * p->tiles_x * TILE_CULL_BLOCKS;
        for (int cx = cx0; cx <= cx1; cx++) ts[cx] = t < ts[cx] ? t : ts[cx];
    }
    return 0;
}

static _Atomic int cull_off; /* tests: tile_cull_set(0) traces every pixel */

/* What a frame's map depends on besides the volumes' voxels (which do not
 * change once made): the camera, the image size, and each volume's data,
 * placement and style. A frame whose key equals the last one's keeps the
 * map (a still camera on a still isovalue: a progressive or benchmark
 * frame, a paused viewer) rather than projecting every live block again
 * (on the MRI at 512^2 a twentieth of a frame's instructions, all of it
 * before the workers start). */
static size_t cull_key_len(const rtrt_scene *s)
{
    return sizeof(camera_basis) + 2 * sizeof(int) +
           s->volumes_count * (sizeof(const rtrt_volume *) + sizeof(vec3) + sizeof(rtrt_volume_style));
}

static void cull_key_fill(unsigned char *k, const frame_state *fs, const rtrt_scene *s)
{
    memcpy(k, &fs->cam, sizeof fs->cam);
    k += sizeof fs->cam;
    memcpy(k, &fs->width, sizeof fs->width);
    k += sizeof fs->width;
    memcpy(k, &fs->height, sizeof fs->height);
    k += sizeof fs->height;
    for (uint32_t i = 0; i < s->volumes_count; i++) {
        const volume_instance *vi = &s->volumes[i];
        memcpy(k, &vi->vol, sizeof vi->vol);
        k += sizeof vi->vol;
        memcpy(k, &vi->origin, sizeof vi->origin);
        k += sizeof vi->origin;
        /* the style but its isovalues, which cull.iso keeps as intervals */
        rtrt_volume_style st = fs->styles[i];
        memset(st.iso, 0, sizeof st.iso);
        memcpy(k, &st, sizeof st);
        k += sizeof st;
    }
}

void tile_cull_set(int on) { atomic_store(&cull_off, !on); }

/* One volume's top blocks, marked by the pool's workers, each into a map
 * of its own (worker 0 into the frame's): the maps only grow (bits set,
 * starts lowered), so their union is the map one thread makes, whatever
 * the order; a worker's own map only ever tells it to pass over children
 * that could add nothing to it. */
typedef struct cull_task {
    cull_proj *proj; /* one per worker */
    const volume_instance *vi;
    const rtrt_volume_style *st;
    float widen;         /* volume_live_blocks_top's */
    _Atomic int stopped; /* a block at or across the eye's plane: no map */
} cull_task;

static void cull_top(void *arg, uint32_t top, int worker)
{
    cull_task *t = arg;
    if (atomic_load_explicit(&t->stopped, memory_order_relaxed)) return;
    if (volume_live_blocks_top(t->vi, t->st, t->widen, top, mark_block, &t->proj[worker])) atomic_store(&t->stopped, 1);
}

/* Worker w's map (w >= 1) of n tiles in fs->cull.scratch: its bits, then
 * its starts. */
static size_t scratch_stride(size_t n) { return n * (2 * sizeof(uint64_t) + TILE_CULL_BLOCKS * sizeof(float)); }
static void scratch_map(const frame_state *fs, size_t n, int w, uint64_t **c, float **ct)
{
    *c = (uint64_t *)(void *)(fs->cull.scratch + (size_t)(w - 1) * scratch_stride(n));
    *ct = (float *)(void *)(*c + 2 * n);
}

/* The workers' maps (1..workers-1) of n tiles in fs->cull.scratch, cleared. */
static int scratch_maps(frame_state *fs, int workers, size_t n)
{
    size_t need = (size_t)(workers - 1) * scratch_stride(n);
    if (need > fs->cull.scratch_cap) {
        unsigned char *b = mem_realloc(fs->cull.scratch, need);
        if (!b) return -1;
        fs->cull.scratch = b;
        fs->cull.scratch_cap = need;
    }
    for (int w = 1; w < workers; w++) {
        uint64_t *c;
        float *ct;
        scratch_map(fs, n, w, &c, &ct);
        for (size_t i = 0; i < 2 * n; i++) c[i] = 0;
        for (size_t i = 0; i < n * TILE_CULL_BLOCKS; i++) ct[i] = INFINITY;
    }
    return 0;
}

void tile_cull_build(frame_state *fs, const rtrt_scene *s, struct pool *pool)
{
    _Static_assert(TILE_W == 32 && TILE_H == 4, "a tile's cull bits are two 64-bit words, two rows each");
    fs->cull.on = 0;
    if (atomic_load_explicit(&cull_off, memory_order_relaxed)) return;
    if (!tile_misses_skippable(fs, s) || s->volumes_count == 0 || s->use_embree) return;
#define TILE_CULL_ONLY_VOLUMES_(KIND, name, plural, shading, params) \
    if (s->plural##_count) return;
    RTRT_SHAPE_LIST(TILE_CULL_ONLY_VOLUMES_, RTRT_SHAPE_NO_PARAMS_)
#undef TILE_CULL_ONLY_VOLUMES_
    for (uint32_t i = 0; i < s->volumes_count; i++)
        if (i >= fs->volume_count || fs->styles[i].mode != RTRT_VOLUME_ISOSURFACE || fs->styles[i].no_macrocells)
            return;
    size_t klen = cull_key_len(s);
    if (2 * klen > fs->cull.key_cap) {
        unsigned char *k = mem_realloc(fs->cull.key, 2 * klen);
        if (!k) return;
        fs->cull.key = k;
        fs->cull.key_cap = 2 * klen;
        fs->cull.key_len = 0;
    }
    unsigned char *key = fs->cull.key + klen;
    memset(key, 0, klen);
    cull_key_fill(key, fs, s);
    /* the isovalues against the intervals the map was built for (per
     * volume and isovalue: lo, hi and the last isovalue, true units) */
    size_t niso = (size_t)s->volumes_count * RTRT_MAX_ISOVALUES, nf = 3 * niso + s->volumes_count;
    if (nf > fs->cull.iso_cap) {
        float *c = mem_realloc(fs->cull.iso, nf * sizeof *c);
        if (!c) return;
        fs->cull.iso = c;
        fs->cull.iso_cap = nf;
        fs->cull.key_len = 0;
    }
    float *ilo = fs->cull.iso, *ihi = ilo + niso, *ilast = ihi + niso, *widen = ilast + niso;
    int same = fs->cull.key_len == klen && memcmp(fs->cull.key, key, klen) == 0, inside = same, moved = !same;
    for (uint32_t i = 0; i < s->volumes_count; i++)
        for (int k = 0; k < fs->styles[i].iso_count && k < RTRT_MAX_ISOVALUES; k++) {
            size_t j = (size_t)i * RTRT_MAX_ISOVALUES + (size_t)k;
            float iso = fs->styles[i].iso[k];
            inside &= iso >= ilo[j] && iso <= ihi[j];
            moved |= memcmp(&iso, &ilast[j], sizeof iso) != 0;
        }
    if (inside && (moved || !fs->cull.wide)) {
        /* built for this camera and styles, with intervals that hold these
         * isovalues; once they stop, the map is made exact again */
        for (uint32_t i = 0; i < s->volumes_count; i++)
            for (int k = 0; k < fs->styles[i].iso_count && k < RTRT_MAX_ISOVALUES; k++)
                ilast[(size_t)i * RTRT_MAX_ISOVALUES + (size_t)k] = fs->styles[i].iso[k];
        fs->cull.on = 1;
        return;
    }
    /* per volume, how far the map reaches round each isovalue: while they
     * move a little (a sweep, a drag), 1/64 of the value range, so that
     * the next frames keep the map; else exactly the isovalues */
    fs->cull.wide = 0;
    for (uint32_t i = 0; i < s->volumes_count; i++) {
        float step = same ? 0.0f : INFINITY, vlo, vhi;
        for (int k = 0; same && k < fs->styles[i].iso_count && k < RTRT_MAX_ISOVALUES; k++)
            step = fmaxf(step, fabsf(fs->styles[i].iso[k] - ilast[(size_t)i * RTRT_MAX_ISOVALUES + (size_t)k]));
        volume_true_range(volume_step(s->volumes[i].vol, fs->styles[i].time), &vlo, &vhi);
        float delta = (vhi - vlo) / VOLUME_ISO_REACH;
        if (!(delta > 0.0f && delta < INFINITY)) delta = 0.0f;
        float w = moved && step > 0.0f && step < delta ? delta : 0.0f;
        widen[i] = w;
        fs->cull.wide |= w > 0.0f;
        for (int k = 0; k < RTRT_MAX_ISOVALUES; k++) {
            size_t j = (size_t)i * RTRT_MAX_ISOVALUES + (size_t)k;
            float iso = k < fs->styles[i].iso_count ? fs->styles[i].iso[k] : 0.0f;
            ilo[j] = iso - w;
            ihi[j] = iso + w;
            ilast[j] = iso;
        }
    }
    fs->cull.key_len = 0;
    int tiles_x = (fs->width + TILE_W - 1) / TILE_W, tiles_y = (fs->height + TILE_H - 1) / TILE_H;
    size_t n = (size_t)tiles_x * (size_t)tiles_y;
    if (n > fs->cull.cap) {
        uint64_t *c = mem_realloc(fs->cull.bits, 2 * n * sizeof *c);
        if (!c) return;
        fs->cull.bits = c;
        float *ct = mem_realloc(fs->cull.start, n * TILE_CULL_BLOCKS * sizeof *ct);
        if (!ct) return;
        fs->cull.start = ct;
        fs->cull.cap = n;
    }
    for (size_t i = 0; i < 2 * n; i++) fs->cull.bits[i] = 0;
    for (size_t i = 0; i < n * TILE_CULL_BLOCKS; i++) fs->cull.start[i] = INFINITY;
    const camera_basis *cb = &fs->cam;
    /* (a, b, c) of q - eye: (q - eye) . (r x u), . (u x f), . (f x r), over f . (r x u) */
    double rows[3][3], det;
    if (camera_basis_rows(cb, rows, &det)) return;
    cull_proj p;
    p.sx_scale = 0.5 / (double)cb->inv_w;
    p.sy_scale = 0.5 / (double)cb->inv_h;
    p.width = fs->width, p.height = fs->height, p.tiles_x = tiles_x;
    p.cull = fs->cull.bits;
    p.cull_t = fs->cull.start;
    const double eye[3] = {cb->eye.x, cb->eye.y, cb->eye.z};
    for (uint32_t i = 0; i < s->volumes_count; i++) {
        const volume_instance *vi = &s->volumes[i];
        /* world = origin + lin voxel */
        const double org[3] = {vi->origin.x, vi->origin.y, vi->origin.z};
        double mag = 0.0;
        for (int j = 0; j < 3; j++) {
            const double *w = rows[j];
            p.k0[j] = (w[0] * (org[0] - eye[0]) + w[1] * (org[1] - eye[1]) + w[2] * (org[2] - eye[2])) / det;
            for (int a = 0; a < 3; a++)
                p.k[j][a] = (w[0] * vi->lin[0][a] + w[1] * vi->lin[1][a] + w[2] * vi->lin[2][a]) / det;
        }
        for (int a = 0; a < 3; a++) {
            double e = vi->inv[a][0] * (eye[0] - org[0]) + vi->inv[a][1] * (eye[1] - org[1]) +
                       vi->inv[a][2] * (eye[2] - org[2]);
            mag = fmax(mag, fmax(fabs(e), (double)vi->vol->dims[a]));
        }
        p.grow = 1e-2 + 1e-5 * mag;
        if (!isfinite(p.grow)) return;
        p.bs0 = vi->vol->macro[0].cells_per_block;
        for (int j = 0; j < 3; j++) {
            double hh = 0.5 * p.bs0 + p.grow;
            p.rad0[j] = (fabs(p.k[j][0]) + fabs(p.k[j][1]) + fabs(p.k[j][2])) * hh;
        }
        /* the top blocks in parallel where the pool is free and there are
         * enough of them (the map was all of a frame's serial part) */
        int tops = volume_live_top_count(vi, &fs->styles[i]);
        if (tops < 0) return;
        int workers = pool && tops >= 16 ? pool->threads : 1;
        cull_proj *proj = workers > 1 && scratch_maps(fs, workers, n) == 0 ? mem_malloc((size_t)workers * sizeof *proj) : NULL;
        if (proj) {
            for (int w = 0; w < workers; w++) {
                proj[w] = p;
                if (w > 0) scratch_map(fs, n, w, &proj[w].cull, &proj[w].cull_t);
            }
            cull_task t = {proj, vi, &fs->styles[i], widen[i], 0};
            int bad = parallel_for(pool, (uint32_t)tops, cull_top, &t) || atomic_load(&t.stopped);
            for (int w = 1; w < workers && !bad; w++) {
                for (size_t k = 0; k < 2 * n; k++) fs->cull.bits[k] |= proj[w].cull[k];
                for (size_t k = 0; k < n * TILE_CULL_BLOCKS; k++)
                    fs->cull.start[k] = proj[w].cull_t[k] < fs->cull.start[k] ? proj[w].cull_t[k] : fs->cull.start[k];
            }
            mem_free(proj);
            if (bad) return;
        } else
            for (int top = 0; top < tops; top++)
                if (volume_live_blocks_top(vi, &fs->styles[i], widen[i], (uint32_t)top, mark_block, &p)) return;
    }
    fs->cull.on = 1;
    memmove(fs->cull.key, key, klen);
    fs->cull.key_len = klen;
}

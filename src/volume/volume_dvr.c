/* volume_dvr.c — direct volume rendering: an emission-absorption ray march.
 *
 * Samples every `step` along the ray (the middle of each step), trilinear
 * values, the transfer function's colour and extinction mu there; a step
 * of length s has opacity 1 - exp(-mu s) = 1 - (1 - a)^(s / unit), so a
 * constant medium lets exp(-mu L) through over any length L whatever the
 * step (Beer-Lambert, exactly), and a changed step changes only the
 * discretisation. Each visible sample is lit by a headlight through the
 * central-difference gradient at the voxels, trilinearly interpolated (as
 * VTK's ray casters shade), and composited front to back.
 *
 * Empty-space skipping: when a sample falls in a macrocell (level 0: 4^3
 * cells; then level 1) where the transfer function is transparent for every
 * value in the cell's [min, max] (tf_max_mu, the O(1) range maximum), the
 * march jumps to the first sample past the cell. Those samples would have
 * added exactly nothing, so the image is identical to marching every
 * sample (style.no_macrocells).
 *
 * Early termination: the march stops once no later sample can change the
 * 8-bit pixel by more than one level: when the light still let through,
 * rem = 1 - a, is below 1/4096 (then the pixel's linear value moves by less
 * than one step of the 4096-entry sRGB table, and neighbouring entries differ
 * by at most one level), or when 255 s'(c) (rem + 1/4096) < 1, with s' the
 * slope of the sRGB curve at the darkest channel c so far (bright pixels
 * stop sooner, dark ones later). This holds for one sample per pixel and
 * colours behind the volume no brighter than 1. */
#include "volume_dvr.h"

#include "volume_dvr_march.h"

#include <pthread.h>

#include <emmintrin.h>
#include <sched.h>
#include <string.h>

#include "../core/memory.h"
#include "cell.h"

/* The transfer function's largest opacity over a block's stored [min, max]
 * (mm), read in true values: a negative scale swaps the ends. */
static inline float tf_max_mu_true(const rtrt_transfer_function *tf, const float mm[2], float vs, float vo, float shift)
{
    float a = vs * mm[0] + vo - shift, b = vs * mm[1] + vo - shift;
    return a <= b ? tf_max_mu(tf, a, b) : tf_max_mu(tf, b, a);
}

float volume_value_at(const rtrt_volume *v, const float p[3])
{
    int c[3];
    float l[3];
    for (int a = 0; a < 3; a++) {
        float x = p[a];
        x = x > 0.0f ? x : 0.0f;
        x = x < (float)(v->dims[a] - 1) ? x : (float)(v->dims[a] - 1);
        int k = (int)x;
        k = k < v->dims[a] - 2 ? k : v->dims[a] - 2;
        c[a] = k;
        l[a] = x - (float)k;
    }
    float cv[8];
    volume_cell_corners(v, c[0], c[1], c[2], cv);
    /* cell_trilinear's arithmetic, inline (slices call this once a pixel) */
    float x00 = cv[0] + (cv[1] - cv[0]) * l[0], x10 = cv[2] + (cv[3] - cv[2]) * l[0];
    float x01 = cv[4] + (cv[5] - cv[4]) * l[0], x11 = cv[6] + (cv[7] - cv[6]) * l[0];
    float y0 = x00 + (x10 - x00) * l[1], y1 = x01 + (x11 - x01) * l[1];
    return y0 + (y1 - y0) * l[2];
}

float rtrt_volume_sample(const rtrt_volume *v, rtrt_vec3 q)
{
    float p[3] = {q.x, q.y, q.z};
    return v->vscale * volume_value_at(v, p) + v->voffset; /* a true value, as every value a user sees */
}

int volume_dvr_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref)
{
    float o[3], d[3], t0, t1;
    if (!st->tf || !volume_ray_voxel_span(vi, st, r, o, d, &t0, &t1)) return 0;
    if (!(t0 >= r->tmin && t0 < r->tmax)) return 0;
    h->t = t0;
    h->u = t1;
    h->v = 0.0f;
    h->prim = ref;
    h->sub = VOLUME_HIT_DVR;
    h->n = v3_neg(r->d);
    r->tmax = t0;
    return 1;
}

/* The central-difference gradients (per voxel step) at the 8 corners of
 * cell c, corner bit 0 = +x, bit 1 = +y, bit 2 = +z: the 32 voxels around
 * the cell's 2x2x2 (the corners' neighbours along each axis), clamped to
 * the volume (one-sided differences at its faces). */
#define GRAD_FETCH_(T)                                                                                  \
    do {                                                                                                \
        const T *dd = (const T *)v->data;                                                               \
        for (int k = 0; k < 2; k++)                                                                     \
            for (int j = 0; j < 2; j++) {                                                               \
                size_t yz = oy[j + 1] + oz[k + 1];                                                      \
                for (int i = 0; i < 4; i++) xr[k][j][i] = (float)dd[ox[i] + yz];                        \
                size_t xz = ox[j + 1] + oz[k + 1], xy = ox[j + 1] + oy[k + 1];                          \
                for (int i = 0; i < 2; i++) {                                                           \
                    yr[k][j][i] = (float)dd[xz + oy[3 * i]];                                            \
                    zr[k][j][i] = (float)dd[xy + oz[3 * i]];                                            \
                }                                                                                       \
            }                                                                                           \
    } while (0)

static void corner_gradients(const rtrt_volume *v, const int c[3], float g[8][3])
{
    size_t off[3][4];
    float inv[3][2]; /* 1 / the span of the difference at the low and high corner */
    for (int a = 0; a < 3; a++) {
        int idx[4];
        for (int i = 0; i < 4; i++) {
            int x = c[a] - 1 + i;
            idx[i] = x < 0 ? 0 : x > v->dims[a] - 1 ? v->dims[a] - 1 : x;
            off[a][i] = v->offset[a][idx[i]];
        }
        inv[a][0] = 1.0f / (float)(idx[2] - idx[0]);
        inv[a][1] = 1.0f / (float)(idx[3] - idx[1]);
    }
    const size_t *ox = off[0], *oy = off[1], *oz = off[2];
    /* xr[z][y][0..3]: the row along x through corner (y, z); yr[z][x][0..1]:
     * the voxels before and after the corners along y at (x, z), i.e. y = -1
     * and y = 2; zr[y][x][0..1] likewise along z */
    float xr[2][2][4], yr[2][2][2], zr[2][2][2];
    switch (v->type) {
    case RTRT_VOXEL_U8: GRAD_FETCH_(uint8_t); break;
    case RTRT_VOXEL_I8: GRAD_FETCH_(int8_t); break;
    case RTRT_VOXEL_U16: GRAD_FETCH_(uint16_t); break;
    case RTRT_VOXEL_I16: GRAD_FETCH_(int16_t); break;
    case RTRT_VOXEL_F32: GRAD_FETCH_(float); break;
    default: __builtin_unreachable();
    }
    for (int q = 0; q < 8; q++) {
        int i = q & 1, j = (q >> 1) & 1, k = (q >> 2) & 1;
        const float *row = xr[k][j];
        g[q][0] = (row[i + 2] - row[i]) * inv[0][i];
        /* along y at (x = i, z = k): the corner rows give y = 0, 1; yr gives y = -1, 2 */
        float ym = j ? xr[k][0][i + 1] : yr[k][i][0], yp = j ? yr[k][i][1] : xr[k][1][i + 1];
        g[q][1] = (yp - ym) * inv[1][j];
        float zm = k ? xr[0][j][i + 1] : zr[j][i][0], zp = k ? zr[j][i][1] : xr[1][j][i + 1];
        g[q][2] = (zp - zm) * inv[2][k];
    }
}

/* ---- the gradient volume ----
 * corner_gradients reads 32 voxels through 12 offset lookups for every
 * cell a shaded ray lights (1.5 M cells a 512^2 frame of the MRI). For
 * 8-bit volumes DVR keeps the same central differences per voxel instead,
 * as int16 (twice the gradient: an integer, |2g| <= 510, so g = G / 2 is
 * exactly the float corner_gradients computes and the image does not change
 * by one bit), and the voxel's own value as the fourth int16: 8 bytes a
 * voxel, in bricks of its own (DVR_G_* in volume_dvr_march.h): 4x4x4
 * voxels, each x-row of 4 followed by a copy of the next brick's first
 * voxel (so 10 bytes a voxel in all), so that a cell's two corners along x
 * are always one 16-byte read (the marches read a cell in 4 of them
 * instead of 8 of 8 bytes). It is built the first time a shaded march meets the volume,
 * by every rendering thread that arrives (z-slices claimed from a counter),
 * and kept until the volume is destroyed. Other voxel types (where the
 * differences are not small integers) keep corner_gradients, and so does
 * every volume past DVR_GRADIENT_BUDGET bytes of gradient volumes in the
 * process (a long time series shown step by step would otherwise keep one
 * per step: 43 MB each for the 256x256x109 MRI). */
#define DVR_GRADIENT_BUDGET ((size_t)1 << 30)
static _Atomic size_t grad_bytes_kept; /* over all volumes */
struct dvr_gradients {
    uint64_t serial; /* unique to this volume step in the process (the visibility maps' key) */
    int16_t *g;      /* 4 per voxel, voxel (x, y, z) at 4 * (off[0][x] + off[1][y] + off[2][z]); NULL: not kept */
    int32_t *off[3]; /* the records' offsets along each axis (DVR_G_* bricks) */
    int32_t stride[3]; /* a brick's step along each axis, in records */
    size_t bytes;
    _Atomic int next; /* the next z-slice to build */
    _Atomic int done; /* z-slices built */
};

#define GRAD_SLICE_(T)                                                                               \
    do {                                                                                             \
        const T *dd = (const T *)v->data;                                                            \
        for (int y = 0; y < v->dims[1]; y++) {                                                       \
            int ym = y > 0 ? y - 1 : 0, yp = y < v->dims[1] - 1 ? y + 1 : y;                          \
            for (int x = 0; x < v->dims[0]; x++) {                                                   \
                int xm = x > 0 ? x - 1 : 0, xp = x < v->dims[0] - 1 ? x + 1 : x;                      \
                size_t ox = v->offset[0][x], oy = v->offset[1][y], oz = v->offset[2][z];             \
                size_t at = (size_t)gox[x] + (size_t)goy[y] + (size_t)goz[z];                        \
                int16_t *out = g + 4 * at;                                                           \
                int d0 = (int)dd[v->offset[0][xp] + oy + oz] - (int)dd[v->offset[0][xm] + oy + oz];  \
                int d1 = (int)dd[ox + v->offset[1][yp] + oz] - (int)dd[ox + v->offset[1][ym] + oz];  \
                int d2 = (int)dd[ox + oy + v->offset[2][zp]] - (int)dd[ox + oy + v->offset[2][zm]];  \
                out[0] = (int16_t)(xp - xm == 2 ? d0 : 2 * d0);                                      \
                out[1] = (int16_t)(yp - ym == 2 ? d1 : 2 * d1);                                      \
                out[2] = (int16_t)(zp - zm == 2 ? d2 : 2 * d2);                                      \
                out[3] = (int16_t)dd[ox + oy + oz];                                                  \
                /* the copy after the previous brick's row */                                      \
                if (x % DVR_G_BRICK == 0 && x > 0) {                                                 \
                    int16_t *pad = g + 4 * (at - DVR_G_RECORDS + DVR_G_BRICK);                       \
                    for (int i = 0; i < 4; i++) pad[i] = out[i];                                     \
                }                                                                                    \
            }                                                                                        \
        }                                                                                            \
    } while (0)

__attribute__((noinline)) static void grad_slice(const rtrt_volume *v, const struct dvr_gradients *gs, int z)
{
    /* locals: the int16 stores could otherwise be the pointers' own bytes to the compiler */
    int16_t *restrict g = gs->g;
    const int32_t *gox = gs->off[0], *goy = gs->off[1], *goz = gs->off[2];
    int zm = z > 0 ? z - 1 : 0, zp = z < v->dims[2] - 1 ? z + 1 : z;
    if (v->type == RTRT_VOXEL_U8)
        GRAD_SLICE_(uint8_t);
    else
        GRAD_SLICE_(int8_t);
}

/* The gradient volume of v, built if need be (see above); NULL where v keeps none. */
static const struct dvr_gradients *dvr_gradients_of(const rtrt_volume *cv)
{
    if (cv->type != RTRT_VOXEL_U8 && cv->type != RTRT_VOXEL_I8) return NULL;
    rtrt_volume *v = (rtrt_volume *)cv; /* a cache: the voxels stay untouched */
    struct dvr_gradients *gs = atomic_load_explicit(&v->dvr_grad, memory_order_acquire);
    if (!gs) {
        struct dvr_gradients *mine = mem_calloc(1, sizeof *mine);
        if (!mine) return NULL;
        size_t nb[3], records = DVR_G_RECORDS;
        for (int a = 0; a < 3; a++) {
            nb[a] = ((size_t)v->dims[a] + DVR_G_BRICK - 1) / DVR_G_BRICK;
            records = mem_mul(records, nb[a]);
        }
        mine->bytes = mem_mul(records, 4 * sizeof(int16_t));
        static _Atomic uint64_t serials;
        mine->serial = atomic_fetch_add(&serials, 1) + 1;
        /* the offsets are int32 (the marches' lanes) */
        if (records <= (size_t)INT32_MAX &&
            atomic_fetch_add(&grad_bytes_kept, mine->bytes) + mine->bytes <= DVR_GRADIENT_BUDGET) {
            mine->g = mem_malloc(mine->bytes); /* advised huge pages; untouched, so a loser of the race frees cheaply */
            if (!mine->g) atomic_fetch_sub(&grad_bytes_kept, mine->bytes); /* none kept: corner_gradients */
        }
        const int32_t unit[3] = {1, DVR_G_ROW, DVR_G_ROW * DVR_G_BRICK};
        mine->stride[0] = DVR_G_RECORDS;
        mine->stride[1] = (int32_t)(DVR_G_RECORDS * nb[0]);
        mine->stride[2] = (int32_t)(DVR_G_RECORDS * nb[0] * nb[1]);
        for (int a = 0; a < 3 && mine->g; a++) {
            mine->off[a] = mem_malloc(sizeof(int32_t) * (size_t)v->dims[a]);
            if (!mine->off[a]) {
                for (int b = 0; b < a; b++) mem_free(mine->off[b]), mine->off[b] = NULL;
                mem_free(mine->g);
                mine->g = NULL;
                atomic_fetch_sub(&grad_bytes_kept, mine->bytes);
                break;
            }
            for (int i = 0; i < v->dims[a]; i++)
                mine->off[a][i] = (i / DVR_G_BRICK) * mine->stride[a] + (i % DVR_G_BRICK) * unit[a];
        }
        struct dvr_gradients *none = NULL;
        if (atomic_compare_exchange_strong(&v->dvr_grad, &none, mine)) {
            gs = mine;
        } else {
            if (mine->g) {
                mem_free(mine->g);
                atomic_fetch_sub(&grad_bytes_kept, mine->bytes);
            }
            for (int a = 0; a < 3; a++) mem_free(mine->off[a]);
            mem_free(mine);
            gs = none;
        }
    }
    if (!gs->g) return NULL; /* out of memory: corner_gradients */
    int nz = v->dims[2];
    if (atomic_load_explicit(&gs->done, memory_order_acquire) < nz) {
        for (int z; (z = atomic_fetch_add(&gs->next, 1)) < nz;) {
            grad_slice(v, gs, z);
            atomic_fetch_add_explicit(&gs->done, 1, memory_order_release);
        }
        while (atomic_load_explicit(&gs->done, memory_order_acquire) < nz) sched_yield(); /* others finish theirs */
    }
    return gs;
}

void volume_dvr_free(rtrt_volume *v)
{
    struct dvr_gradients *gs = atomic_load(&v->dvr_grad);
    if (!gs) return;
    if (gs->g) {
        mem_free(gs->g);
        atomic_fetch_sub(&grad_bytes_kept, gs->bytes);
    }
    for (int a = 0; a < 3; a++) mem_free(gs->off[a]);
    mem_free(gs);
    v->dvr_grad = NULL;
}

/* corner_gradients from the gradient volume: corner q at element offset
 * off[q], as 4 lanes (the 4th is the voxel's value: never read). One
 * 8-byte load and an SSE2 sign extension a corner. */
static inline void corner_gradients_kept(const int16_t *G, const size_t off[8], __m128 g[8])
{
    const __m128 half = _mm_set1_ps(0.5f);
    for (int q = 0; q < 8; q++) {
        __m128i h = _mm_loadl_epi64((const __m128i *)(const void *)(G + 4 * off[q]));
        __m128i w = _mm_srai_epi32(_mm_unpacklo_epi16(h, h), 16);
        g[q] = _mm_mul_ps(_mm_cvtepi32_ps(w), half);
    }
}

/* exp(x) for x <= 0, inline: libm's expf is a call, and a call in the
 * sample loop makes the compiler spill every live float around it. 2^y =
 * 2^n 2^f with n the nearest integer and |f| <= 1/2; 2^f by its Taylor
 * series to degree 6 (relative error below 2e-7). */
static inline float dvr_exp_neg(float x)
{
    float y = x * 1.44269504f;
    if (!(y > -125.0f)) return 0.0f;
    int n = (int)(y - 0.5f); /* y <= 0: truncation rounds up, so this is round-to-nearest */
    float f = (y - (float)n) * 0.69314718f; /* in [-ln2/2, ln2/2] */
    float p = 1.0f + f * (1.0f + f * (0.5f + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 + f * (1.0f / 720))))));
    union {
        int32_t i;
        float f;
    } two = {(n + 127) << 23};
    return p * two.f;
}

/* The early-termination bound, tabulated over the darkest channel m at
 * the lower edge of each of DONE_BINS bins (the sRGB slope falls with m, so
 * the lower edge is the cautious side): the largest rem with
 * 255 s'(m) (rem + 1/4096) < 1, or 0. */
float dvr_done_rem[DONE_BINS];
static pthread_once_t done_once = PTHREAD_ONCE_INIT;

static void done_init(void)
{
    for (int b = 0; b < DONE_BINS; b++) {
        double m = (double)b / DONE_BINS;
        double slope = m <= 0.0031308 ? 12.92 : 1.055 / 2.4 * pow(m, 1.0 / 2.4 - 1.0);
        double r = 1.0 / (255.0 * slope) - 1.0 / 4096.0;
        dvr_done_rem[b] = r > 0 ? (float)(r * 0.999) : 0.0f;
    }
}

/* Level-`l` macrocell of cell c: its index and [min, max]. */
static inline const float *block_of(const rtrt_volume *v, int l, const int c[3], int b[3], size_t *id)
{
    const macro_level *L = &v->macro[l];
    for (int a = 0; a < 3; a++) b[a] = c[a] >> L->shift;
    *id = (size_t)b[0] + (size_t)L->dims[0] * ((size_t)b[1] + (size_t)L->dims[1] * b[2]);
    return L->minmax + 2 * *id;
}

/* Where the ray leaves the box of block b of level l (voxel coordinates). */
static inline float block_exit(const rtrt_volume *v, int l, const int b[3], const float o[3], const float inv_d[3])
{
    float bs = (float)v->macro[l].cells_per_block, t = INFINITY;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(inv_d[a])) continue;
        float plane = inv_d[a] > 0.0f ? (float)(b[a] + 1) * bs : (float)b[a] * bs;
        float ta = (plane - o[a]) * inv_d[a];
        t = ta < t ? ta : t;
    }
    return t;
}

/* ---- macrocell visibility, per thread ----
 * Whether the transfer function shows anything in a macrocell's [min, max]
 * is asked each time a ray enters a block: two range-maximum reads in a
 * 200 kB table and the block's [min, max] in a 900 kB array (the MRI's
 * level 0), cache misses that were a third of the 8-wide march's time. Each
 * thread keeps the answers for the last VIS_SLOTS (volume step, transfer
 * function, shift) it marched as a bitmap, a bit a block of each level (14 kB
 * for the MRI's level 0: it stays in L1/L2), computed in full the first time
 * (about 120 k range maxima for the MRI, a millisecond): the same answers,
 * so the same image. Keys are serial numbers (never reused, unlike
 * addresses), the shift and the volume's value scale; the maps are freed
 * when the thread ends. */
#define VIS_SLOTS 2
#define VIS_MAX_BLOCKS ((size_t)1 << 27) /* 16 MB of bits; larger volumes ask every time */
typedef struct vis_slot {
    uint64_t vol, tf;
    float shift, vs, vo; /* vs, vo: the volume's value scale when the map was made */
    unsigned used;
    size_t cap;  /* 32-bit words */
    uint32_t *m; /* level 0's blocks, then level 1's (from word l1) */
    size_t dcap;
    uint8_t *dist; /* level 0's blocks: the distance map (vis_distances) */
} vis_slot;
static _Thread_local vis_slot vis_tls[VIS_SLOTS];
static _Thread_local unsigned vis_tick;
static pthread_key_t vis_key;
static int vis_key_ok;
static pthread_once_t vis_once = PTHREAD_ONCE_INIT;

static void vis_free(void *p)
{
    vis_slot *s = p;
    for (int i = 0; i < VIS_SLOTS; i++) {
        mem_free(s[i].m), s[i].m = NULL, s[i].cap = 0, s[i].vol = 0;
        mem_free(s[i].dist), s[i].dist = NULL, s[i].dcap = 0;
    }
}

static void vis_init(void) { vis_key_ok = pthread_key_create(&vis_key, vis_free) == 0; }

static size_t level_blocks(const rtrt_volume *v, int l)
{
    return (size_t)v->macro[l].dims[0] * (size_t)v->macro[l].dims[1] * (size_t)v->macro[l].dims[2];
}

/* The distance map of level 0 (dist, one byte a block): for an empty block
 * the Chebyshev distance, in blocks, to the nearest block the transfer
 * function shows, at most DVR_DIST_CAP (0 for a shown block). A block at
 * distance D is the centre of a cube of 2D - 1 blocks a side, all empty, so
 * a ray in it may jump to where it leaves that cube (dvr_skip_to): on the
 * MRI's air around the head most jumps were one 4-cell block, the level-1
 * blocks (32 cells) being rarely all empty there. The L-infinity distance is
 * separable: the 1-D distance along x, then along y and z the least of
 * max(|j|, the previous pass at j) over the offsets j below the cap. */
static void vis_distances(const rtrt_volume *v, const uint32_t *bits, uint8_t *dist)
{
    const int *n = v->macro[0].dims;
    const int cap = DVR_DIST_CAP;
    for (int z = 0; z < n[2]; z++)
        for (int y = 0; y < n[1]; y++) {
            size_t row = (size_t)n[0] * ((size_t)y + (size_t)n[1] * z);
            int run = cap;
            for (int x = 0; x < n[0]; x++) {
                size_t id = row + (size_t)x;
                run = bits[id >> 5] >> (id & 31) & 1 ? 0 : run < cap ? run + 1 : cap;
                dist[id] = (uint8_t)run;
            }
            run = cap;
            for (int x = n[0] - 1; x >= 0; x--) {
                size_t id = row + (size_t)x;
                run = dist[id] == 0 ? 0 : run < cap ? run + 1 : cap;
                if (run < dist[id]) dist[id] = (uint8_t)run;
            }
        }
    /* along y, then z: a line at a time through a copy of it */
    uint8_t *line = mem_malloc((size_t)(n[1] > n[2] ? n[1] : n[2]));
    if (!line) {
        memset(dist, 1, level_blocks(v, 0)); /* distance 1 for every empty block: one block a jump, still right */
        for (size_t id = 0; id < level_blocks(v, 0); id++)
            if (bits[id >> 5] >> (id & 31) & 1) dist[id] = 0;
        return;
    }
    for (int a = 1; a < 3; a++) {
        int len = n[a], other = n[a == 1 ? 2 : 1];
        size_t st = a == 1 ? (size_t)n[0] : (size_t)n[0] * (size_t)n[1], ost = a == 1 ? (size_t)n[0] * (size_t)n[1] : (size_t)n[0];
        for (int j = 0; j < other; j++)
            for (int x = 0; x < n[0]; x++) {
                uint8_t *p = dist + (size_t)x + ost * (size_t)j;
                for (int i = 0; i < len; i++) line[i] = p[st * (size_t)i];
                for (int i = 0; i < len; i++) {
                    int best = line[i];
                    for (int k = 1; k < best; k++) { /* offsets at or past best cannot improve it */
                        int lo = i - k >= 0 ? line[i - k] : cap, hi = i + k < len ? line[i + k] : cap;
                        int m = lo < hi ? lo : hi;
                        m = m > k ? m : k;
                        best = m < best ? m : best;
                    }
                    p[st * (size_t)i] = (uint8_t)best;
                }
            }
    }
    mem_free(line);
}

/* This thread's visibility bitmap of v (serial vol) under tf and shift
 * (and its distance map in *dist, or NULL); NULL when none can be kept. */
static const uint32_t *vis_map(const rtrt_volume *v, uint64_t vol, const rtrt_transfer_function *tf, float shift,
                               const uint8_t **dist)
{
    unsigned tick = ++vis_tick;
    vis_slot *s = &vis_tls[0];
    *dist = NULL;
    for (int i = 0; i < VIS_SLOTS; i++)
        if (vis_tls[i].vol == vol && vis_tls[i].tf == tf->serial && vis_tls[i].shift == shift &&
            vis_tls[i].vs == v->vscale && vis_tls[i].vo == v->voffset) {
            vis_tls[i].used = tick;
            *dist = vis_tls[i].dist;
            return vis_tls[i].m;
        } else if (vis_tls[i].used < s->used) {
            s = &vis_tls[i]; /* the least recently used */
        }
    size_t n0 = level_blocks(v, 0), n1 = level_blocks(v, 1);
    if (n0 + n1 > VIS_MAX_BLOCKS) return NULL;
    size_t w0 = n0 / 32 + 1, words = w0 + n1 / 32 + 1;
    pthread_once(&vis_once, vis_init);
    if (!vis_key_ok) return NULL;
    if (s->cap < words) {
        mem_free(s->m);
        s->m = mem_malloc(words * sizeof(uint32_t));
        s->cap = s->m ? words : 0;
        s->vol = 0;
        if (!s->m) return NULL;
        pthread_setspecific(vis_key, vis_tls); /* vis_free at the thread's end */
    }
    memset(s->m, 0, words * sizeof(uint32_t));
    for (int l = 0; l < MACRO_LEVELS; l++) {
        uint32_t *bits = s->m + (l ? w0 : 0);
        const float *mm = v->macro[l].minmax;
        for (size_t id = 0, nb = l ? n1 : n0; id < nb; id++)
            if (tf_max_mu_true(tf, mm + 2 * id, v->vscale, v->voffset, shift) != 0.0f) bits[id >> 5] |= 1u << (id & 31);
    }
    if (s->dcap < n0) {
        mem_free(s->dist);
        s->dist = mem_malloc(n0 + 4); /* + 4: the 8-wide jumps read a block's byte as the low byte of a 32-bit gather */
        s->dcap = s->dist ? n0 : 0;
    }
    if (s->dist) vis_distances(v, s->m, s->dist), memset(s->dist + n0, 0, 4);
    *dist = s->dist;
    s->vol = vol, s->tf = tf->serial, s->shift = shift, s->vs = v->vscale, s->vo = v->voffset, s->used = tick;
    return s->m;
}

/* Whether block `id` of level l holds something tf shows (from the bitmap where there is one). */
static inline int block_visible(const dvr_march *m, int l, size_t id, const float *mm)
{
    if (m->vis) {
        const uint32_t *bits = m->vis + (l ? level_blocks(m->v, 0) / 32 + 1 : 0);
        return bits[id >> 5] >> (id & 31) & 1;
    }
    return tf_max_mu_true(m->tf, mm, m->vs, m->vo, m->shift) != 0.0f;
}

int dvr_block_visible(const dvr_march *m, size_t id)
{
    return block_visible(m, 0, id, m->v->macro[0].minmax + 2 * id);
}

/* Sample k of m: its middle (returned), step length, cell and position in the cell. */
static inline float sample_at(const dvr_march *m, int k, int c[3], float l[3], float *len)
{
    float ta = m->t0 + (float)k * m->dt, tb = m->t0 + (float)(k + 1) * m->dt;
    tb = tb < m->t_stop ? tb : m->t_stop;
    float mid = 0.5f * (ta + tb);
    *len = tb - ta;
    for (int a = 0; a < 3; a++) {
        float p = m->o[a] + m->d[a] * mid;
        float x = p > 0.0f ? p : 0.0f;
        x = x < m->x_hi[a] ? x : m->x_hi[a];
        int ci = (int)x;
        ci = ci < m->c_hi[a] ? ci : m->c_hi[a];
        c[a] = ci;
        l[a] = x - (float)ci;
    }
    return mid;
}

/* Whether cell c is in the box [lo, hi) (cells). */
static inline int in_box(const int c[3], const int lo[3], const int hi[3])
{
    return c[0] >= lo[0] && c[0] < hi[0] && c[1] >= lo[1] && c[1] < hi[1] && c[2] >= lo[2] && c[2] < hi[2];
}

/* dvr_skip_to with the distance map: sample k is in cell c of the empty
 * level-0 block b (index id). The jump leaves the larger of two empty boxes
 * around the sample (the cube of the distance map, the level-1 block where
 * that is empty) and lands on the sample after the last one whose cell is
 * still in the box. That is found from the cells themselves, not from the
 * box's exit t: the samples' positions never decrease along an axis with k
 * (each rounding is monotone), so if the sample before the landing one is in
 * the box (a convex run of cells), so is every sample from k to it, and
 * only samples of empty blocks are ever skipped whatever the rounding at the
 * box's faces. */
static int skip_far(const dvr_march *m, int k, int c[3], int b[3], size_t id)
{
    const rtrt_volume *v = m->v;
    const int e0 = v->macro[0].cells_per_block, e1 = v->macro[1].cells_per_block, n = m->n;
    for (;;) {
        int half = (int)m->dist[id] - 1, lo[3], hi[3];
        for (int a = 0; a < 3; a++) lo[a] = (b[a] - half) * e0, hi[a] = (b[a] + half + 1) * e0; /* may reach past the volume */
        int b1[3];
        size_t id1;
        block_of(v, 1, c, b1, &id1);
        if (!block_visible(m, 1, id1, NULL)) {
            /* the level-1 block where it reaches further along the ray */
            int lo1[3], hi1[3];
            for (int a = 0; a < 3; a++) lo1[a] = b1[a] * e1, hi1[a] = (b1[a] + 1) * e1;
            float t_d = INFINITY, t_1 = INFINITY;
            for (int a = 0; a < 3; a++) {
                if (!isfinite(m->inv_d[a])) continue;
                int pos = m->inv_d[a] > 0.0f;
                float ta = ((float)(pos ? hi[a] : lo[a]) - m->o[a]) * m->inv_d[a];
                float t1 = ((float)(pos ? hi1[a] : lo1[a]) - m->o[a]) * m->inv_d[a];
                t_d = ta < t_d ? ta : t_d;
                t_1 = t1 < t_1 ? t1 : t_1;
            }
            if (t_1 > t_d)
                for (int a = 0; a < 3; a++) lo[a] = lo1[a], hi[a] = hi1[a];
        }
        float te = INFINITY;
        for (int a = 0; a < 3; a++) {
            if (!isfinite(m->inv_d[a])) continue;
            float ta = ((float)(m->inv_d[a] > 0.0f ? hi[a] : lo[a]) - m->o[a]) * m->inv_d[a];
            te = ta < te ? ta : te;
        }
        /* a guess at the first sample past the box, then the cells decide */
        float g = ceilf((te - m->t0) * m->inv_dt - 0.5f);
        int kn = g < (float)n ? (int)g : n;
        kn = kn > k + 1 ? kn : k + 1;
        float l[3], len;
        int cp[3];
        while (kn > k + 1) {
            sample_at(m, kn - 1, cp, l, &len);
            if (in_box(cp, lo, hi)) break;
            kn--;
        }
        if (kn >= n) return n;
        sample_at(m, kn, c, l, &len);
        if (in_box(c, lo, hi)) { /* the guess fell short: the next sample is in the box too */
            k = kn;
            continue;
        }
        block_of(v, 0, c, b, &id);
        if (block_visible(m, 0, id, NULL)) return kn;
        k = kn; /* another empty block: jump on from it */
    }
}

int dvr_skip_to(const dvr_march *m, int k, const int c_in[3], size_t *id)
{
    const rtrt_volume *v = m->v;
    const float t0 = m->t0, dt = m->dt, t_stop = m->t_stop;
    const int n = m->n;
    int c[3] = {c_in[0], c_in[1], c_in[2]};
    int b[3];
    const float *mm = block_of(v, 0, c, b, id);
    if (block_visible(m, 0, *id, mm)) return -1;
    if (m->dist) return skip_far(m, k, c, b, *id);
    for (;;) {
        /* empty: leave the largest empty block around the sample */
        int b1[3];
        size_t id1;
        const float *m1 = block_of(v, 1, c, b1, &id1);
        float te = !block_visible(m, 1, id1, m1) ? block_exit(v, 1, b1, m->o, m->inv_d) : block_exit(v, 0, b, m->o, m->inv_d);
        /* the first sample whose middle is at or past te; the guess is a
         * guess (the loops find the one sample whatever it is: the middles
         * never decrease with k) */
        int kn = (int)ceilf((te - t0) * m->inv_dt - 0.5f);
        kn = kn > k + 1 ? kn : k + 1;
        while (kn > k + 1 && 0.5f * ((t0 + (float)(kn - 1) * dt) + minf(t0 + (float)kn * dt, t_stop)) >= te) kn--;
        while (kn < n && 0.5f * ((t0 + (float)kn * dt) + minf(t0 + (float)(kn + 1) * dt, t_stop)) < te) kn++;
        if (kn >= n) return kn;
        /* the march would ask again at sample kn (its cell is in another
         * block than any visible one): ask here, for a run of empty blocks */
        float l[3], len;
        sample_at(m, kn, c, l, &len);
        size_t idn;
        mm = block_of(v, 0, c, b, &idn);
        if (block_visible(m, 0, idn, mm)) return kn;
        k = kn;
    }
}

/* Off: every march takes the scalar loop (tests hold the 8-wide one to it). */
static _Atomic int dvr_simd_off;

int volume_dvr_set_simd(int on)
{
    atomic_store(&dvr_simd_off, !on);
    return volume_avx2();
}

/* Off: packets march as two 8-wide halves where the 16-wide march could run. */
static _Atomic int dvr_wide16_off;

int volume_dvr_set_wide16(int on)
{
    atomic_store(&dvr_wide16_off, !on);
    return volume_avx512();
}

/* The scalar march: one sample at a time (every voxel type, every CPU). */
static void march_scalar(const dvr_march *m, dvr_result *out)
{
    const rtrt_volume *v = m->v;
    const volume_instance *vi = m->vi;
    const rtrt_transfer_function *tf = m->tf;
    const float vs = m->vs, vo = m->vo, shift = m->shift, stop_at = m->stop_at, mu_scale = m->mu_scale;
    const int n = m->n, skip = m->skip, early = m->early, shade = m->shade;
    const float inv_sp[3] = {m->inv_sp[0], m->inv_sp[1], m->inv_sp[2]};
    vec3 light = m->light;
    int cc[3] = {-1, -1, -1}, gc[3] = {-1, -1, -1};
    float corners[8] = {0};
    __m128 grads[8]; /* the corners' gradients, lanes x, y, z (and one unused) */
    for (int q = 0; q < 8; q++) grads[q] = _mm_setzero_ps();
    size_t last_block = (size_t)-1;
    const struct dvr_gradients *kept = NULL;
    int kept_checked = 0;
    vec3 C = v3s(0.0f);
    float A = 0.0f;
    for (int k = 0; k < n; k++) {
        int c[3];
        float l[3], len, mid = sample_at(m, k, c, l, &len);
        if (c[0] != cc[0] || c[1] != cc[1] || c[2] != cc[2]) {
            /* the macrocell is a function of the cell: asked only when the cell changes */
            if (skip) {
                int b[3];
                size_t id;
                block_of(v, 0, c, b, &id);
                if (id != last_block) {
                    int kn = dvr_skip_to(m, k, c, &id);
                    if (kn >= 0) {
                        k = kn - 1;
                        continue;
                    }
                    last_block = id;
                }
            }
            volume_cell_corners(v, c[0], c[1], c[2], corners);
            cc[0] = c[0], cc[1] = c[1], cc[2] = c[2];
        }
        float w[8];
        {
            float x0 = 1.0f - l[0], y0 = 1.0f - l[1], z0 = 1.0f - l[2];
            float a00 = x0 * y0, a10 = l[0] * y0, a01 = x0 * l[1], a11 = l[0] * l[1];
            w[0] = a00 * z0, w[1] = a10 * z0, w[2] = a01 * z0, w[3] = a11 * z0;
            w[4] = a00 * l[2], w[5] = a10 * l[2], w[6] = a01 * l[2], w[7] = a11 * l[2];
        }
        float val = 0.0f;
        for (int i = 0; i < 8; i++) val += w[i] * corners[i];
        if (val != val) continue; /* NaN: no data */
        /* the transfer function at val: mu and colour in 4 lanes (tf_mu's
         * position and arithmetic, lane by lane) */
        float x = tf_pos(tf, vs * val + vo - shift);
        int bin = (int)x;
        bin = bin < TF_BINS - 2 ? bin : TF_BINS - 2;
        __m128 e0 = _mm_load_ps(tf->mrgb[bin]), e1 = _mm_load_ps(tf->mrgb[bin + 1]);
        __m128 e = _mm_add_ps(e0, _mm_mul_ps(_mm_sub_ps(e1, e0), _mm_set1_ps(x - (float)bin)));
        float mrgb[4];
        _mm_storeu_ps(mrgb, e);
        float mu = mrgb[0];
        if (!(mu > 0.0f)) continue;
        float alpha = 1.0f - dvr_exp_neg(-mu * mu_scale * len);
        float rgb[3] = {mrgb[1], mrgb[2], mrgb[3]};
        if (shade) {
            if (c[0] != gc[0] || c[1] != gc[1] || c[2] != gc[2]) {
                if (!kept_checked) {
                    kept = dvr_gradients_of(v), kept_checked = 1;
                }
                if (kept) {
                    const int32_t *ox = kept->off[0], *oy = kept->off[1], *oz = kept->off[2];
                    size_t x0 = (size_t)ox[c[0]], x1 = (size_t)ox[c[0] + 1];
                    size_t y0 = (size_t)oy[c[1]], y1 = (size_t)oy[c[1] + 1];
                    size_t z0 = (size_t)oz[c[2]], z1 = (size_t)oz[c[2] + 1];
                    size_t off[8] = {x0 + y0 + z0, x1 + y0 + z0, x0 + y1 + z0, x1 + y1 + z0,
                                     x0 + y0 + z1, x1 + y0 + z1, x0 + y1 + z1, x1 + y1 + z1};
                    corner_gradients_kept(kept->g, off, grads);
                } else {
                    float gs[8][3];
                    corner_gradients(v, c, gs);
                    for (int q = 0; q < 8; q++) grads[q] = _mm_setr_ps(gs[q][0], gs[q][1], gs[q][2], 0.0f);
                }
                gc[0] = c[0], gc[1] = c[1], gc[2] = c[2];
            }
            /* the same sums, lane by lane, in the same order (so the same bits) */
            __m128 g4 = _mm_setzero_ps();
            for (int i = 0; i < 8; i++) g4 = _mm_add_ps(g4, _mm_mul_ps(_mm_set1_ps(w[i]), grads[i]));
            float g[4];
            _mm_storeu_ps(g, g4);
            /* chain rule to world space: voxel = inv (world - origin), so the
             * world gradient is inv^T g (for an axis-aligned volume inv is
             * 1 / spacing on the diagonal) */
            vec3 gw = vi->oblique ? v3(vi->inv[0][0] * g[0] + vi->inv[1][0] * g[1] + vi->inv[2][0] * g[2],
                                       vi->inv[0][1] * g[0] + vi->inv[1][1] * g[1] + vi->inv[2][1] * g[2],
                                       vi->inv[0][2] * g[0] + vi->inv[1][2] * g[1] + vi->inv[2][2] * g[2])
                                  : v3(g[0] * inv_sp[0], g[1] * inv_sp[1], g[2] * inv_sp[2]);
            float g2 = v3_dot(gw, gw), ndl = 0.0f;
            if (g2 > 1e-20f) ndl = fabsf(v3_dot(gw, light)) / sqrtf(g2);
            float s = ndl * ndl; /* ndl^32 by squaring */
            s *= s, s *= s, s *= s, s *= s;
            float kd = DVR_AMBIENT + DVR_DIFFUSE * ndl, ks = DVR_SPECULAR * s;
            for (int a = 0; a < 3; a++) {
                float x = rgb[a] * kd + ks;
                rgb[a] = x < 1.0f ? x : 1.0f;
            }
        }
        float wgt = (1.0f - A) * alpha;
        C = v3_add(C, v3(wgt * rgb[0], wgt * rgb[1], wgt * rgb[2]));
        A += wgt;
        if (A >= 0.5f && out->t_half == INFINITY) out->t_half = mid;
        if (early && (stop_at > 0.0f ? A >= stop_at : dvr_done(C, A))) {
            out->terminated = 1;
            break;
        }
    }
    out->c = C;
    out->a = A;
}

/* What the marches of one volume and style share (the ray's fields left
 * for march_ray); 0 without a transfer function. Computed once a packet:
 * per ray it was a fifth of a DVR frame's set-up (six divisions). */
static int march_common(const volume_instance *vi, const rtrt_volume_style *st, dvr_march *mp)
{
    const rtrt_transfer_function *tf = st->tf;
    const rtrt_volume *v = volume_step(vi->vol, st->time); /* a series shows the style's step */
    if (!tf) return 0;
    pthread_once(&done_once, done_init);
    dvr_march m;
    m.v = v, m.vi = vi, m.tf = tf;
    /* the transfer function speaks true values: true = vs * stored + vo
     * (1, 0 unless the file scales its voxels) */
    m.vs = v->vscale, m.vo = v->voffset, m.shift = st->tf_shift, m.stop_at = st->early_stop;
    float min_sp = minf(v->spacing.x, minf(v->spacing.y, v->spacing.z));
    m.dt = st->step > 0.0f ? st->step : 0.5f * min_sp;
    m.inv_dt = 1.0f / m.dt;
    m.mu_scale = tf->per_voxel ? 1.0f / min_sp : 1.0f; /* the table's mu per unit, as mu per world unit */
    float sp[3] = {v->spacing.x, v->spacing.y, v->spacing.z};
    for (int a = 0; a < 3; a++) {
        m.inv_sp[a] = 1.0f / sp[a];
        /* the clamps of every sample, out of the loop (the compiler cannot
         * hoist the loads through the stores to the corner arrays) */
        m.x_hi[a] = (float)(v->dims[a] - 1), m.c_hi[a] = v->dims[a] - 2;
    }
    m.skip = !st->no_macrocells, m.early = !st->no_early_termination, m.shade = !st->dvr_flat;
    m.vis = NULL;
    m.dist = NULL;
    *mp = m;
    return 1;
}

/* A march's result before any sample: nothing composited. */
static void result_clear(dvr_result *out)
{
    out->c = v3s(0.0f);
    out->a = 0.0f;
    out->t_half = INFINITY;
    out->terminated = 0;
}

/* One ray's march parameters in m (march_common's, filled for r; out
 * cleared); 0 where there is nothing to march. at_entry: t_begin is where
 * volume_dvr_intersect found r entering (its h.t) and t_end is at most the
 * exit it found (h.u). Then the span is known: testing the box again would
 * give t_begin (no entry plane lies past it) and an exit at or past t_end,
 * so only the ray's voxel-space line is computed (the box test was 6 % of
 * a DVR frame's instructions, done twice a ray). */
static int march_ray(const rtrt_volume_style *st, const ray *r, float t_begin, float t_end, int at_entry,
                     dvr_march *m, dvr_result *out)
{
    result_clear(out);
    float t0 = t_begin, t_stop = t_end;
    if (at_entry) {
        volume_ray_voxel_line(m->vi, r, m->o, m->d);
    } else {
        ray q = *r;
        q.tmin = t_begin;
        q.tmax = INFINITY;
        float t1;
        if (!volume_ray_voxel_span(m->vi, st, &q, m->o, m->d, &t0, &t1)) return 0;
        t_stop = t1 < t_end ? t1 : t_end;
    }
    if (!(t_stop > t0)) return 0;
    m->t0 = t0, m->t_stop = t_stop;
    double nd = ceil(((double)t_stop - t0) / m->dt);
    m->n = nd < (double)(1 << 24) ? (int)nd : 1 << 24;
    for (int a = 0; a < 3; a++) m->inv_d[a] = 1.0f / m->d[a];
    m->light = v3_neg(r->d); /* headlight; also the half vector */
    return m->n > 0;
}

/* The 8-wide form's voxel cache and visibility maps for v, where it may run
 * (8-bit types, AVX2, not switched off): 1 with *vx filled and m's maps set. */
static int wide_ready(dvr_march *m, dvr_voxels *vx)
{
    const rtrt_volume *v = m->v;
    if (!((v->type == RTRT_VOXEL_U8 || v->type == RTRT_VOXEL_I8) && volume_avx2() &&
          !atomic_load_explicit(&dvr_simd_off, memory_order_relaxed)))
        return 0;
    const struct dvr_gradients *gs = dvr_gradients_of(v);
    if (!gs) return 0;
    *vx = (dvr_voxels){gs->g, {gs->stride[0], gs->stride[1], gs->stride[2]}};
    if (m->skip) m->vis = vis_map(v, gs->serial, m->tf, m->shift, &m->dist);
    return 1;
}

void volume_dvr_march(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float t_begin, float t_end,
                      dvr_result *out)
{
    dvr_march m;
    if (!march_common(vi, st, &m)) {
        result_clear(out);
        return;
    }
    if (!march_ray(st, r, t_begin, t_end, 0, &m, out)) return;
    /* 8 samples at a time where the volume keeps its voxel cache (8-bit
     * types) and the CPU has AVX2: the same arithmetic, lane by lane */
    dvr_voxels vx;
    if (wide_ready(&m, &vx) && volume_dvr_march8(&m, &vx, out)) return;
    march_scalar(&m, out);
}

void volume_dvr_march_packet(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, const float *t_begin,
                             const float *t_end, unsigned lanes, dvr_result *out)
{
    dvr_march m[DVR_PACKET], base;
    unsigned live = 0;
    int ok = march_common(vi, st, &base);
    for (unsigned todo = lanes; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        if (!ok) {
            result_clear(&out[l]);
            continue;
        }
        m[l] = base;
        if (march_ray(st, &r[l], t_begin[l], t_end[l], 1, &m[l], &out[l])) live |= 1u << l;
    }
    if (!live) return;
    dvr_voxels vx;
    int first = __builtin_ctz(live);
    if (wide_ready(&m[first], &vx)) {
        for (unsigned todo = live; todo; todo &= todo - 1) {
            int l = __builtin_ctz(todo);
            m[l].vis = m[first].vis, m[l].dist = m[first].dist;
        }
        if (m[first].vis || !m[first].skip) {
            /* 16 rays a march (AVX-512) where the CPU has it, else each 8-ray half (a 4x2 block) by itself */
            if (!atomic_load_explicit(&dvr_wide16_off, memory_order_relaxed) && volume_avx512() &&
                volume_dvr_march_rays16(m, live, &vx, out))
                return;
            int done = 1;
            for (int h = 0; h < DVR_PACKET && done; h += 8) {
                unsigned half = (live >> h) & 0xffu;
                if (half) done = volume_dvr_march_rays8(m + h, half, &vx, out + h);
            }
            if (done) return; /* (done is all or nothing: both halves ask the same build) */
        }
        for (unsigned todo = live; todo; todo &= todo - 1) {
            int l = __builtin_ctz(todo);
            if (!volume_dvr_march8(&m[l], &vx, &out[l])) march_scalar(&m[l], &out[l]);
        }
        return;
    }
    for (unsigned todo = live; todo; todo &= todo - 1) march_scalar(&m[__builtin_ctz(todo)], &out[__builtin_ctz(todo)]);
}

/* texture.c — texture sampling. Solid textures need no UVs, so they work
 * on every primitive; image textures follow the UVs the surface provides. */
#include "texture.h"

#include <limits.h>
#include <math.h>
#include <stb/stb_image.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "../core/memory.h"
#include "../core/rng.h"
#include "../core/open_regular.h"
#include "../core/lazy_lib.h"

/* libstb is not linked but opened by its SONAME (CMake reads it) on the
 * first texture file: mapping and relocating its 500 KB cost every process
 * start its pages, and most scenes have no image textures. The names are
 * then macros for the slots. */
#ifndef RTRT_STB_SONAME
#define RTRT_STB_SONAME "libstb.so.0"
#endif
#define STB_API_LIST(X)                                                                                   \
    X(stbi_failure_reason) X(stbi_image_free) X(stbi_info_from_file) X(stbi_is_hdr_from_file)            \
    X(stbi_load_from_file) X(stbi_loadf_from_file)

static struct stb_api {
    STB_API_LIST(LAZY_LIB_SLOT)
} stb_fn;
static const char *const stb_names[] = {STB_API_LIST(LAZY_LIB_NAME)};
static lazy_lib stb_lib = LAZY_LIB(RTRT_STB_SONAME, stb_names, stb_fn);

#define stbi_failure_reason (*stb_fn.stbi_failure_reason)
#define stbi_image_free (*stb_fn.stbi_image_free)
#define stbi_info_from_file (*stb_fn.stbi_info_from_file)
#define stbi_is_hdr_from_file (*stb_fn.stbi_is_hdr_from_file)
#define stbi_load_from_file (*stb_fn.stbi_load_from_file)
#define stbi_loadf_from_file (*stb_fn.stbi_loadf_from_file)

static float srgb_to_linear(float c)
{
    return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f);
}

/* stb_image's reason for a failure, copied if it is a short line of
 * printable text: Debian's build sometimes leaves it empty, and fuzzing
 * found it pointing at bytes of the file ("\x1a\n\x82" from a PNG). */
static const char *stb_why(void)
{
    static _Thread_local char copy[64];
    const char *r = stbi_failure_reason();
    size_t n = 0;
    while (r && n < sizeof copy - 1 && r[n] >= 0x20 && r[n] < 0x7f) n++;
    if (!r || n == 0 || r[n] != '\0') return "corrupt or unsupported image";
    memcpy(copy, r, n + 1);
    return copy;
}

/* PNG data checked with zlib before stb_image sees it: stb's own inflate
 * grows its output without bound on some corrupt streams (fuzzing found a
 * 98-byte 3x2 PNG that made it allocate 2 GB), and it allocates what a
 * chunk's length field claims before reading it (1.1 GB for a 140-byte
 * file). Every chunk must fit in the file, and the IDAT stream must inflate
 * without error to no more than the rows the header's size needs. f is at
 * the start; 0 when fine, else *why. */
#define PNG_CHECK_BUF (1 << 15)

static int png_check(FILE *f, unsigned long long file_size, const char **why)
{
    unsigned char h[8];
    if (fread(h, 1, 8, f) != 8) return 0; /* not ours to judge: stb will refuse it */
    /* on the heap: as thread-local arrays these 64 KB were static TLS that
     * every thread of every process (and the loader at start) zeroed */
    unsigned char *buf = mem_malloc(2 * PNG_CHECK_BUF), *out = buf + PNG_CHECK_BUF;
    z_stream z;
    memset(&z, 0, sizeof z);
    if (!buf || inflateInit(&z) != Z_OK) {
        mem_free(buf);
        *why = "out of memory";
        return -1;
    }
    unsigned long long limit = 0;
    int done = 0, rc = 0;
    /* every chunk is walked, also past the end of the image data: stb
     * allocates each chunk's claimed length (fuzz_texture: an IDAT after
     * the stream's end claiming 905 MB in a 102-byte file) */
    while (!rc) {
        if (fread(h, 1, 8, f) != 8) break;
        unsigned long len = (unsigned long)h[0] << 24 | (unsigned long)h[1] << 16 | (unsigned long)h[2] << 8 | h[3];
        long pos = ftell(f);
        if (pos < 0 || (unsigned long long)pos + len + 4 > file_size) {
            rc = -1, *why = "PNG chunk longer than the file";
            break;
        }
        if (memcmp(h + 4, "IHDR", 4) == 0 && len == 13) {
            unsigned char d[13];
            if (fread(d, 1, 13, f) != 13) break;
            unsigned long long w = (unsigned long long)d[0] << 24 | d[1] << 16 | d[2] << 8 | d[3];
            unsigned long long ht = (unsigned long long)d[4] << 24 | d[5] << 16 | d[6] << 8 | d[7];
            int ch = d[9] == 2 ? 3 : d[9] == 4 ? 2 : d[9] == 6 ? 4 : 1;
            /* filter byte a row, bits rounded up; Adam7 adds at most a row a pass */
            limit = (ht + 7) * (1 + (w * (unsigned long long)ch * d[8] + 7) / 8) + 1024;
            len = 0;
        } else if (memcmp(h + 4, "IDAT", 4) == 0) {
            while (len && !rc && !done) {
                size_t n = fread(buf, 1, len < PNG_CHECK_BUF ? len : PNG_CHECK_BUF, f);
                if (n == 0) break;
                len -= (unsigned long)n;
                z.next_in = buf;
                z.avail_in = (uInt)n;
                while (z.avail_in && !rc) {
                    z.next_out = out;
                    z.avail_out = PNG_CHECK_BUF;
                    int zr = inflate(&z, Z_NO_FLUSH);
                    if (zr == Z_STREAM_END) {
                        done = 1;
                        break;
                    }
                    if (zr != Z_OK && zr != Z_BUF_ERROR) rc = -1, *why = "corrupt PNG image data";
                    if (z.total_out > limit) rc = -1, *why = "PNG image data larger than its size says";
                    if (zr == Z_BUF_ERROR && z.avail_out) break;
                }
            }
        } else if (memcmp(h + 4, "IEND", 4) == 0) {
            break;
        }
        if (len && fseek(f, (long)len, SEEK_CUR) != 0) break;
        if (fseek(f, 4, SEEK_CUR) != 0) break; /* CRC */
    }
    inflateEnd(&z);
    mem_free(buf);
    return rc;
}

/* The file must be a regular file, and its header's size within the caps
 * before a pixel is decoded: stb_image would allocate what a 60-byte header
 * claims (100000 x 100000), and a width of 0 divides by zero in lookups. */
static FILE *open_image(const char *path, const char **why)
{
    if (!lazy_lib_ready(&stb_lib)) {
        static _Thread_local char msg[384];
        snprintf(msg, sizeof msg, "image textures need stb_image (Debian libstb0), which cannot be loaded: %s", stb_lib.why);
        *why = msg;
        return NULL;
    }
    unsigned long long file_size = 0;
    int fd = io_open_regular(path, why, &file_size);
    if (fd < 0) return NULL;
    FILE *f = fdopen(fd, "rb");
    if (!f) {
        close(fd);
        *why = "out of memory";
        return NULL;
    }
    int w = 0, h = 0, n = 0;
    /* stb_image refuses a huge PNG header in stbi_info, but then tries every
     * other format and reports the last one's "unknown image type": read
     * the PNG's own size so the message says what is wrong */
    unsigned char sig[24];
    if (fread(sig, 1, sizeof sig, f) == sizeof sig && memcmp(sig, "\x89PNG\r\n\x1a\n", 8) == 0 &&
        memcmp(sig + 12, "IHDR", 4) == 0) {
        unsigned long pw = (unsigned long)sig[16] << 24 | (unsigned long)sig[17] << 16 | (unsigned long)sig[18] << 8 | sig[19];
        unsigned long ph = (unsigned long)sig[20] << 24 | (unsigned long)sig[21] << 16 | (unsigned long)sig[22] << 8 | sig[23];
        w = pw > INT_MAX ? INT_MAX : (int)pw;
        h = ph > INT_MAX ? INT_MAX : (int)ph;
    }
    rewind(f);
    if (w && h && png_check(f, file_size, why)) {
        fclose(f);
        return NULL;
    }
    rewind(f);
    if ((w == 0 && h == 0) && !stbi_info_from_file(f, &w, &h, &n)) {
        *why = stb_why();
        fclose(f);
        return NULL;
    }
    /* *why must outlive this call (the caller formats it at once) */
    static _Thread_local char msg[96];
    if (w < 1 || h < 1 || w > RTRT_MAX_TEXTURE_SIDE || h > RTRT_MAX_TEXTURE_SIDE ||
        (long long)w * h > TEXTURE_MAX_PIXELS) {
        snprintf(msg, sizeof msg, "image is %dx%d (each side 1..%d, at most %d pixels)", w, h, RTRT_MAX_TEXTURE_SIDE,
                 TEXTURE_MAX_PIXELS);
        *why = msg;
        fclose(f);
        return NULL;
    }
    /* stb_image fills what a truncated file lacks (a 34-byte TGA claiming
     * 8000x8000 decodes to 800 MB of floats): no format packs more than
     * about a thousand pixels a byte (deflate's limit), so a header that
     * claims more than TEXTURE_MAX_RATIO pixels a byte of file is refused */
    if ((unsigned long long)w * (unsigned long long)h > TEXTURE_MAX_RATIO * file_size + 4096) {
        snprintf(msg, sizeof msg, "image claims %dx%d pixels, more than its %llu bytes can hold", w, h, file_size);
        *why = msg;
        fclose(f);
        return NULL;
    }
    return f;
}

int texture_load_image(texture *t, const char *path, const char **why)
{
    memset(t, 0, sizeof *t);
    t->kind = RTRT_TEXTURE_IMAGE;
    int w = 0, h = 0, n;
    FILE *f = open_image(path, why);
    if (!f) return -1;
    if (stbi_is_hdr_from_file(f)) {
        float *px = stbi_loadf_from_file(f, &w, &h, &n, 3);
        fclose(f);
        if (!px) {
            *why = stb_why();
            return -1;
        }
        t->rgb = px; /* stb_image's allocation is plain malloc */
    } else {
        unsigned char *px = stbi_load_from_file(f, &w, &h, &n, 3);
        fclose(f);
        if (!px) {
            *why = stb_why();
            return -1;
        }
        t->rgb = mem_malloc(sizeof(float) * 3 * (size_t)w * h);
        if (!t->rgb) {
            stbi_image_free(px);
            *why = "out of memory";
            return -1;
        }
        float lut[256];
        for (int i = 0; i < 256; i++) lut[i] = srgb_to_linear(i / 255.0f);
        for (size_t i = 0; i < 3 * (size_t)w * h; i++) t->rgb[i] = lut[px[i]];
        stbi_image_free(px);
    }
    t->width = w;
    t->height = h;
    if (w < 1 || h < 1) { /* the header said otherwise; never index a 0-wide image */
        texture_free(t);
        *why = "image has no pixels";
        return -1;
    }
    return 0;
}

void texture_free(texture *t)
{
    mem_free(t->rgb);
    t->rgb = NULL;
}

static inline vec3 texel(const texture *t, int x, int y)
{
    if (t->clamp) {
        x = x < 0 ? 0 : x >= t->width ? t->width - 1 : x;
        y = y < 0 ? 0 : y >= t->height ? t->height - 1 : y;
    } else {
        x %= t->width;
        y %= t->height;
        if (x < 0) x += t->width;
        if (y < 0) y += t->height;
    }
    const float *p = t->rgb + 3 * ((size_t)y * t->width + x);
    return v3(p[0], p[1], p[2]);
}

/* A texture coordinate made safe to turn into an index: NaN and +-inf become
 * 0, and repeat wraps into [0, 1) (so u * width stays far inside int);
 * clamp limits to [0, 1] (texel clamps the neighbours). */
static inline float safe_coord(float u, int clamp)
{
    if (!isfinite(u)) return 0.0f;
    if (clamp) return u < 0.0f ? 0.0f : u > 1.0f ? 1.0f : u;
    u -= floorf(u);
    return u >= 0.0f && u < 1.0f ? u : 0.0f; /* u - floor(u) rounds to 1 for tiny negative u */
}

/* A world coordinate for the lattice of the solid textures: (int)floorf of a
 * value beyond int, or of NaN, is undefined; past 2^24 a float has no
 * fraction left, so the pattern has long stopped meaning anything there. */
static inline float safe_world(float x)
{
    const float lim = 16777216.0f;
    return x > -lim && x < lim ? x : x >= lim ? lim : x <= -lim ? -lim : 0.0f;
}

/* Bilinear at UV; v = 0 is the bottom row (the usual UV convention). */
static vec3 bilinear(const texture *t, float u, float v)
{
    u = safe_coord(u, t->clamp);
    v = safe_coord(v, t->clamp);
    float x = u * t->width - 0.5f, y = (1.0f - v) * t->height - 0.5f;
    float fx = floorf(x), fy = floorf(y);
    int x0 = (int)fx, y0 = (int)fy;
    float ax = x - fx, ay = y - fy;
    vec3 c00 = texel(t, x0, y0), c10 = texel(t, x0 + 1, y0), c01 = texel(t, x0, y0 + 1), c11 = texel(t, x0 + 1, y0 + 1);
    return v3_lerp(v3_lerp(c00, c10, ax), v3_lerp(c01, c11, ax), ay);
}

/* One hash a lattice point (primes spread the axes; the hash mixes them). */
static float lattice(int x, int y, int z)
{
    return rng_float(rng_hash((uint32_t)x * 73856093u ^ (uint32_t)y * 19349663u ^ (uint32_t)z * 83492791u));
}

float texture_noise(vec3 p)
{
    p = v3(safe_world(p.x), safe_world(p.y), safe_world(p.z));
    float fx = floorf(p.x), fy = floorf(p.y), fz = floorf(p.z);
    int x = (int)fx, y = (int)fy, z = (int)fz;
    float u = p.x - fx, v = p.y - fy, w = p.z - fz;
    u = u * u * (3 - 2 * u);
    v = v * v * (3 - 2 * v);
    w = w * w * (3 - 2 * w);
    float c[8];
    for (int i = 0; i < 8; i++) c[i] = lattice(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1));
    float x00 = c[0] + (c[1] - c[0]) * u, x10 = c[2] + (c[3] - c[2]) * u;
    float x01 = c[4] + (c[5] - c[4]) * u, x11 = c[6] + (c[7] - c[6]) * u;
    float y0 = x00 + (x10 - x00) * v, y1 = x01 + (x11 - x01) * v;
    return y0 + (y1 - y0) * w;
}

float texture_turbulence(vec3 p, int octaves)
{
    float sum = 0, amp = 0.5f, norm = 0;
    for (int i = 0; i < octaves; i++) {
        sum += amp * texture_noise(p);
        norm += amp;
        p = v3_scale(p, 2.0f);
        amp *= 0.5f;
    }
    return sum / norm;
}

vec3 texture_sample(const texture *t, float u, float v, vec3 p)
{
    vec3 q = v3_scale(p, t->scale);
    switch (t->kind) {
    case RTRT_TEXTURE_IMAGE: return bilinear(t, u, v);
    case RTRT_TEXTURE_CHECKER: {
        /* a small offset keeps the cells off exact integer planes like a floor at 0 */
        int k = (int)floorf(safe_world(q.x + 1e-4f)) + (int)floorf(safe_world(q.y + 1e-4f)) +
                (int)floorf(safe_world(q.z + 1e-4f));
        return (k & 1) ? t->b : t->a;
    }
    case RTRT_TEXTURE_NOISE: return v3_lerp(t->a, t->b, texture_turbulence(q, 5));
    case RTRT_TEXTURE_MARBLE: {
        float s = 0.5f + 0.5f * sinf(safe_world(q.x) * 3.14159265f + 8.0f * texture_turbulence(q, 5));
        return v3_lerp(t->a, t->b, s * s * s);
    }
    }
    return t->a;
}

vec3 texture_env(const texture *t, vec3 d)
{
    if (!isfinite(d.x) || !isfinite(d.y) || !isfinite(d.z)) d = v3(0, 1, 0);
    float u = 0.5f + atan2f(d.x, -d.z) * (0.5f / 3.14159265f);
    float v = 0.5f + asinf(d.y < -1 ? -1 : d.y > 1 ? 1 : d.y) * (1.0f / 3.14159265f);
    /* around in u, but never across a pole in v */
    float half = 0.5f / (float)t->height;
    v = v < half ? half : v > 1.0f - half ? 1.0f - half : v;
    return bilinear(t, u, v);
}

int texture_downsample(const texture *src, int w, int h, texture *dst)
{
    memset(dst, 0, sizeof *dst);
    dst->kind = RTRT_TEXTURE_IMAGE;
    dst->width = w;
    dst->height = h;
    dst->rgb = mem_calloc(3 * (size_t)w * h, sizeof(float));
    if (!dst->rgb) return -1;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int x0 = x * src->width / w, x1 = (x + 1) * src->width / w, y0 = y * src->height / h,
                y1 = (y + 1) * src->height / h;
            if (x1 <= x0) x1 = x0 + 1;
            if (y1 <= y0) y1 = y0 + 1;
            vec3 sum = v3s(0);
            for (int yy = y0; yy < y1; yy++)
                for (int xx = x0; xx < x1; xx++) sum = v3_add(sum, texel(src, xx, yy));
            sum = v3_scale(sum, 1.0f / (float)((x1 - x0) * (y1 - y0)));
            float *o = dst->rgb + 3 * ((size_t)y * w + x);
            o[0] = sum.x, o[1] = sum.y, o[2] = sum.z;
        }
    return 0;
}

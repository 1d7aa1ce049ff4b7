/* texture.h — image textures (stb_image; bilinear, repeat or clamp) and
 * solid procedural textures (checker, value-noise turbulence, marble). */
#ifndef RTRT_TEXTURE_H
#define RTRT_TEXTURE_H

#include "../core/vec.h"
#include "rtrt.h"

typedef struct texture {
    rtrt_texture_kind kind;
    int width, height;
    float *rgb; /* linear, row-major, top row first */
    int clamp;
    vec3 a, b;
    float scale;
} texture;

/* Image sizes refused before decoding: a side and the pixel count (3 floats
 * a pixel: 768 MB at the cap). */
#define TEXTURE_MAX_PIXELS (1 << 26)
/* Pixels a byte of file may decode to: deflate's limit is about 1032 bytes
 * a byte, so twice that is generous for every format stb_image reads. */
#define TEXTURE_MAX_RATIO 2048ull

/* Loads an image into linear RGB (sRGB decoded for 8-bit files). 0 on success;
 * otherwise *why says why (a regular file, sides 1..RTRT_MAX_TEXTURE_SIDE). */
int texture_load_image(texture *t, const char *path, const char **why);
void texture_free(texture *t);
/* Colour at UV (images) or at world point p (solid textures). */
vec3 texture_sample(const texture *t, float u, float v, vec3 p);
/* The scalar used as a height by bump mapping: the mean of the colour. */
static inline float texture_height(const texture *t, float u, float v, vec3 p)
{
    vec3 c = texture_sample(t, u, v, p);
    return (c.x + c.y + c.z) * (1.0f / 3.0f);
}
/* Smooth 3D value noise in [0, 1], and its turbulence (octaves summed). */
float texture_noise(vec3 p);
float texture_turbulence(vec3 p, int octaves);
/* An equirectangular lookup by unit direction (y up). */
vec3 texture_env(const texture *t, vec3 d);
/* A copy reduced to w x h by box filtering (for the ambient). */
int texture_downsample(const texture *src, int w, int h, texture *dst);

#endif

/* rng.h — stateless hashing random numbers: a sample depends only on
 * (pixel, sample index), never on the thread that draws it, so images are
 * identical for any thread count and schedule. */
#ifndef RTRT_RNG_H
#define RTRT_RNG_H

#include <stdint.h>

/* lowbias32 (Chris Wellons' hash prospector): cheap, well mixed. */
static inline uint32_t rng_hash(uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

static inline uint32_t rng_hash3(uint32_t a, uint32_t b, uint32_t c)
{
    return rng_hash(a ^ rng_hash(b ^ rng_hash(c)));
}

/* Uniform float in [0, 1) from the top 24 bits. */
static inline float rng_float(uint32_t h) { return (float)(h >> 8) * (1.0f / 16777216.0f); }

typedef struct rng {
    uint32_t state;
} rng;

static inline float rng_next(rng *r)
{
    r->state = rng_hash(r->state + 0x9e3779b9U);
    return rng_float(r->state);
}

#endif

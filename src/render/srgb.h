/* srgb.h — linear [0,1] to 8-bit sRGB through a 4097-entry table: the one
 * conversion every driver's output goes through; and to 16-bit sRGB. */
#ifndef RTRT_SRGB_H
#define RTRT_SRGB_H

#include <stdint.h>

extern uint8_t srgb_lut[4097];
/* Fills the table once (idempotent; call before any worker starts). */
void srgb_init(void);

static inline uint8_t to_srgb(float c)
{
    /* written so that NaN fails both comparisons and lands on 0 */
    c = c > 0.0f ? c : 0.0f;
    c = c < 1.0f ? c : 1.0f;
    return srgb_lut[(int)(c * 4096.0f + 0.5f)];
}

/* 16-bit sRGB, from the curve itself (no table): 16-bit PNG output. */
uint16_t to_srgb16(float c);

#endif

/* srgb.c — the sRGB transfer table, and the exact 16-bit curve. */
#include "srgb.h"

#include <math.h>

uint8_t srgb_lut[4097];

void srgb_init(void)
{
    if (srgb_lut[4096]) return;
    for (int i = 0; i <= 4096; i++) {
        float c = (float)i / 4096.0f;
        float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
        srgb_lut[i] = (uint8_t)(s * 255.0f + 0.5f);
    }
}

uint16_t to_srgb16(float c)
{
    c = c > 0.0f ? c : 0.0f; /* NaN lands on 0, as in to_srgb */
    c = c < 1.0f ? c : 1.0f;
    float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
    return (uint16_t)(s * 65535.0f + 0.5f);
}

/* srgb.c — the sRGB transfer table. */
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

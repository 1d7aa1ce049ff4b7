/* colormap.c — grey, viridis, inferno and coolwarm.
 *
 * viridis and inferno: 33 samples (every 1/32 of the way) of matplotlib's
 * 256-entry tables (_cm_listed.py, by Nathaniel Smith and Stefan van der
 * Walt, CC0), linearly interpolated: within 1.6/255 of the full tables.
 * coolwarm: Kenneth Moreland's diverging map ("Diverging Color Maps for
 * Scientific Visualization", ISVC 2009; ParaView's "Cool to Warm"),
 * generated here by his method: the end points (59, 76, 192) and (180, 4, 38)
 * interpolated in the Msh polar form of CIELAB through a white of M = 88.
 * Tables of COLORMAP_N entries (sRGB converted to linear light, so the
 * image shows the published colours) are built on first use. */
#include "colormap.h"

#include <math.h>
#include <pthread.h>
#include <string.h>

static const float viridis33[33][3] = {
    {0.2670f, 0.0049f, 0.3294f}, {0.2770f, 0.0502f, 0.3755f}, {0.2823f, 0.0946f, 0.4170f}, {0.2829f, 0.1354f, 0.4530f},
    {0.2789f, 0.1749f, 0.4830f}, {0.2708f, 0.2133f, 0.5066f}, {0.2593f, 0.2507f, 0.5244f}, {0.2454f, 0.2867f, 0.5370f},
    {0.2302f, 0.3213f, 0.5455f}, {0.2148f, 0.3545f, 0.5510f}, {0.2000f, 0.3864f, 0.5545f}, {0.1861f, 0.4173f, 0.5567f},
    {0.1733f, 0.4474f, 0.5579f}, {0.1613f, 0.4770f, 0.5581f}, {0.1497f, 0.5064f, 0.5573f}, {0.1384f, 0.5358f, 0.5551f},
    {0.1281f, 0.5651f, 0.5509f}, {0.1209f, 0.5945f, 0.5442f}, {0.1203f, 0.6238f, 0.5343f}, {0.1310f, 0.6529f, 0.5208f},
    {0.1554f, 0.6815f, 0.5032f}, {0.1930f, 0.7096f, 0.4812f}, {0.2415f, 0.7366f, 0.4545f}, {0.2986f, 0.7624f, 0.4230f},
    {0.3629f, 0.7867f, 0.3866f}, {0.4330f, 0.8091f, 0.3453f}, {0.5081f, 0.8292f, 0.2992f}, {0.5873f, 0.8470f, 0.2489f},
    {0.6694f, 0.8622f, 0.1954f}, {0.7529f, 0.8751f, 0.1427f}, {0.8359f, 0.8861f, 0.1025f}, {0.9166f, 0.8961f, 0.1008f},
    {0.9932f, 0.9062f, 0.1439f}};

static const float inferno33[33][3] = {
    {0.0015f, 0.0005f, 0.0139f}, {0.0139f, 0.0112f, 0.0716f}, {0.0420f, 0.0280f, 0.1406f}, {0.0815f, 0.0432f, 0.2144f},
    {0.1285f, 0.0473f, 0.2896f}, {0.1823f, 0.0405f, 0.3539f}, {0.2370f, 0.0366f, 0.3956f}, {0.2894f, 0.0453f, 0.4182f},
    {0.3399f, 0.0618f, 0.4292f}, {0.3897f, 0.0803f, 0.4331f}, {0.4393f, 0.0986f, 0.4317f}, {0.4889f, 0.1164f, 0.4259f},
    {0.5386f, 0.1339f, 0.4157f}, {0.5882f, 0.1516f, 0.4011f}, {0.6375f, 0.1704f, 0.3822f}, {0.6858f, 0.1910f, 0.3591f},
    {0.7328f, 0.2143f, 0.3321f}, {0.7776f, 0.2414f, 0.3016f}, {0.8195f, 0.2728f, 0.2685f}, {0.8578f, 0.3090f, 0.2333f},
    {0.8918f, 0.3500f, 0.1965f}, {0.9210f, 0.3954f, 0.1584f}, {0.9451f, 0.4448f, 0.1188f}, {0.9640f, 0.4974f, 0.0776f},
    {0.9774f, 0.5526f, 0.0380f}, {0.9855f, 0.6100f, 0.0245f}, {0.9879f, 0.6692f, 0.0596f}, {0.9847f, 0.7296f, 0.1222f},
    {0.9759f, 0.7909f, 0.1973f}, {0.9623f, 0.8522f, 0.2867f}, {0.9486f, 0.9109f, 0.3962f}, {0.9518f, 0.9608f, 0.5247f},
    {0.9884f, 0.9984f, 0.6449f}};

static float tables_srgb[RTRT_COLORMAP_COUNT][COLORMAP_N][3];
float colormap_tables_linear[RTRT_COLORMAP_COUNT][COLORMAP_N][3];
static pthread_once_t tables_once = PTHREAD_ONCE_INIT;
atomic_int colormap_ready;

static double to_linear(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }
static double to_srgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055; }

/* ---- Moreland's Msh space (CIELAB in polar form, D65 white) ---- */
static const double white[3] = {0.95047, 1.0, 1.08883};

static double lab_f(double t) { return t > 0.008856 ? cbrt(t) : 7.787 * t + 16.0 / 116.0; }
static double lab_finv(double t) { return t > 0.206893 ? t * t * t : (t - 16.0 / 116.0) / 7.787; }

static void srgb_to_msh(const double s[3], double msh[3])
{
    double r = to_linear(s[0]), g = to_linear(s[1]), b = to_linear(s[2]);
    double xyz[3] = {0.4124 * r + 0.3576 * g + 0.1805 * b, 0.2126 * r + 0.7152 * g + 0.0722 * b,
                     0.0193 * r + 0.1192 * g + 0.9505 * b};
    double fx = lab_f(xyz[0] / white[0]), fy = lab_f(xyz[1] / white[1]), fz = lab_f(xyz[2] / white[2]);
    double L = 116.0 * fy - 16.0, A = 500.0 * (fx - fy), B = 200.0 * (fy - fz);
    msh[0] = sqrt(L * L + A * A + B * B);
    msh[1] = msh[0] > 0.001 ? acos(L / msh[0]) : 0.0;
    msh[2] = msh[1] > 0.001 ? atan2(B, A) : 0.0;
}

static void msh_to_srgb(const double msh[3], double s[3])
{
    double L = msh[0] * cos(msh[1]), A = msh[0] * sin(msh[1]) * cos(msh[2]), B = msh[0] * sin(msh[1]) * sin(msh[2]);
    double fy = (L + 16.0) / 116.0, fx = fy + A / 500.0, fz = fy - B / 200.0;
    double x = white[0] * lab_finv(fx), y = white[1] * lab_finv(fy), z = white[2] * lab_finv(fz);
    double rgb[3] = {3.2406 * x - 1.5372 * y - 0.4986 * z, -0.9689 * x + 1.8758 * y + 0.0415 * z,
                     0.0557 * x - 0.2040 * y + 1.0570 * z};
    for (int k = 0; k < 3; k++) {
        double c = to_srgb(rgb[k] < 0 ? 0 : rgb[k]);
        s[k] = c < 0 ? 0 : c > 1 ? 1 : c;
    }
}

/* The hue of the unsaturated end, turned towards the saturated colour. */
static double adjust_hue(const double msh[3], double m_unsat)
{
    if (msh[0] >= m_unsat) return msh[2];
    double spin = msh[1] * sqrt(m_unsat * m_unsat - msh[0] * msh[0]) / (msh[0] * sin(msh[1]));
    return msh[2] > -0.3 * M_PI ? msh[2] + spin : msh[2] - spin;
}

static void diverging(const double c1[3], const double c2[3], double t, double out[3])
{
    double a[3], b[3];
    srgb_to_msh(c1, a);
    srgb_to_msh(c2, b);
    if (a[1] > 0.05 && b[1] > 0.05 && fabs(a[2] - b[2]) > M_PI / 3.0) {
        double mid = fmax(fmax(a[0], b[0]), 88.0);
        if (t < 0.5) {
            b[0] = mid, b[1] = 0.0, b[2] = 0.0;
            t *= 2.0;
        } else {
            a[0] = mid, a[1] = 0.0, a[2] = 0.0;
            t = 2.0 * t - 1.0;
        }
    }
    if (a[1] < 0.05 && b[1] > 0.05)
        a[2] = adjust_hue(b, a[0]);
    else if (b[1] < 0.05 && a[1] > 0.05)
        b[2] = adjust_hue(a, b[0]);
    double m[3];
    for (int k = 0; k < 3; k++) m[k] = (1.0 - t) * a[k] + t * b[k];
    msh_to_srgb(m, out);
}

static void build_tables(void)
{
    static const double cool[3] = {59 / 255.0, 76 / 255.0, 192 / 255.0}, warm[3] = {180 / 255.0, 4 / 255.0, 38 / 255.0};
    for (int i = 0; i < COLORMAP_N; i++) {
        double t = (double)i / (COLORMAP_N - 1);
        double x = t * 32.0;
        int j = x < 32.0 ? (int)x : 31;
        double f = x - j, s[3];
        for (int k = 0; k < 3; k++) {
            tables_srgb[RTRT_COLORMAP_GREY][i][k] = (float)to_srgb(t);
            tables_srgb[RTRT_COLORMAP_VIRIDIS][i][k] = (float)(viridis33[j][k] + (viridis33[j + 1][k] - viridis33[j][k]) * f);
            tables_srgb[RTRT_COLORMAP_INFERNO][i][k] = (float)(inferno33[j][k] + (inferno33[j + 1][k] - inferno33[j][k]) * f);
        }
        diverging(cool, warm, t, s);
        for (int k = 0; k < 3; k++) tables_srgb[RTRT_COLORMAP_COOLWARM][i][k] = (float)s[k];
        for (int m = 0; m < RTRT_COLORMAP_COUNT; m++)
            for (int k = 0; k < 3; k++) colormap_tables_linear[m][i][k] = (float)to_linear(tables_srgb[m][i][k]);
        for (int k = 0; k < 3; k++) colormap_tables_linear[RTRT_COLORMAP_GREY][i][k] = (float)t;
    }
    atomic_store_explicit(&colormap_ready, 1, memory_order_release);
}

void colormap_build(void) { pthread_once(&tables_once, build_tables); }

static void lookup(float table[][3], float t, float rgb[3])
{
    t = t > 0.0f ? t : 0.0f;
    t = t < 1.0f ? t : 1.0f;
    float x = t * (float)(COLORMAP_N - 1);
    int i = (int)x;
    i = i < COLORMAP_N - 2 ? i : COLORMAP_N - 2;
    float f = x - (float)i;
    for (int k = 0; k < 3; k++) rgb[k] = table[i][k] + (table[i + 1][k] - table[i][k]) * f;
}

void rtrt_colormap_eval(rtrt_colormap map, float t, float rgb[3])
{
    pthread_once(&tables_once, build_tables);
    lookup(tables_srgb[(unsigned)map < RTRT_COLORMAP_COUNT ? map : 0], t, rgb);
}

static const char *const names[] = {
#define COLORMAP_NAME_(kind, name) name,
    RTRT_COLORMAP_LIST(COLORMAP_NAME_)
#undef COLORMAP_NAME_
};

const char *rtrt_colormap_name(rtrt_colormap map) { return (unsigned)map < RTRT_COLORMAP_COUNT ? names[map] : NULL; }

rtrt_status rtrt_colormap_parse(const char *name, rtrt_colormap *out)
{
    for (int i = 0; i < RTRT_COLORMAP_COUNT; i++)
        if (name && strcmp(name, names[i]) == 0) {
            *out = (rtrt_colormap)i;
            return RTRT_OK;
        }
    if (name && strcmp(name, "gray") == 0) {
        *out = RTRT_COLORMAP_GREY;
        return RTRT_OK;
    }
    return RTRT_ERR_INVALID_ARGUMENT;
}

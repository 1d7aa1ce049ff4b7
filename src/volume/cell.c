/* cell.c — roots and maxima of the cubic along a ray in one cell.
 *
 * Following Marmitt et al. (2004), the interval is cut at the cubic's
 * extrema (roots of its derivative) so that f is monotone on each piece;
 * the first piece whose ends bracket the isovalue holds the first root,
 * which is then refined by Illinois regula falsi. A piece that ends at an
 * extremum touching the isovalue is a tangent (grazing) hit. */
#include "cell.h"

#include <math.h>

void cell_cubic(const float c[8], const double a[3], const double b[3], double coef[4])
{
    double k0 = 0, k1 = 0, k2 = 0, k3 = 0;
    /* unrolled, the corner's choices are constants: no branches, and the
     * products shared between terms are formed once (the same operations) */
#pragma GCC unroll 8
    for (int i = 0; i < 8; i++) {
        /* corner weight along each axis: (1 - x) for bit 0, x for bit 1 */
        int bx = i & 1, by = (i >> 1) & 1, bz = (i >> 2) & 1;
        double p = bx ? a[0] : 1.0 - a[0], q = bx ? b[0] : -b[0];
        double r = by ? a[1] : 1.0 - a[1], t = by ? b[1] : -b[1];
        double m = bz ? a[2] : 1.0 - a[2], n = bz ? b[2] : -b[2];
        double ci = c[i];
        k3 += ci * p * r * m;
        k2 += ci * (q * r * m + p * t * m + p * r * n);
        k1 += ci * (q * t * m + q * r * n + p * t * n);
        k0 += ci * q * t * n;
    }
    coef[0] = k0;
    coef[1] = k1;
    coef[2] = k2;
    coef[3] = k3;
}

/* Roots of the derivative 3 k0 s^2 + 2 k1 s + k2 strictly inside (s0, s1), sorted. */
static int extrema(const double k[4], double s0, double s1, double e[2])
{
    double A = 3.0 * k[0], B = 2.0 * k[1], C = k[2];
    int n = 0;
    double r[2];
    if (fabs(A) < 1e-300) {
        if (fabs(B) > 1e-300) r[n++] = -C / B;
    } else {
        double disc = B * B - 4.0 * A * C;
        if (disc >= 0.0) {
            double q = -0.5 * (B + copysign(sqrt(disc), B));
            r[n++] = q / A;
            if (q != 0.0) r[n++] = C / q;
        }
    }
    int m = 0;
    for (int i = 0; i < n; i++)
        if (r[i] > s0 && r[i] < s1) e[m++] = r[i];
    if (m == 2 && e[0] > e[1]) {
        double t = e[0];
        e[0] = e[1];
        e[1] = t;
    }
    return m;
}

static double refine(const double k[4], double iso, double a, double fa, double b, double fb)
{
    /* Illinois: regula falsi that halves the stale end's weight */
    int side = 0;
    for (int it = 0; it < 60 && b - a > 1e-12 * (1.0 + fabs(b)); it++) {
        double s = (a * fb - b * fa) / (fb - fa);
        if (!(s > a && s < b)) s = 0.5 * (a + b);
        double fs = cell_cubic_eval(k, s) - iso;
        if (fs == 0.0) return s;
        if ((fs < 0.0) == (fa < 0.0)) {
            a = s;
            fa = fs;
            if (side == -1) fb *= 0.5;
            side = -1;
        } else {
            b = s;
            fb = fs;
            if (side == 1) fa *= 0.5;
            side = 1;
        }
    }
    return fabs(fa) < fabs(fb) ? a : b;
}

double cell_first_root(const double k[4], double iso, double s0, double s1)
{
    double e[2];
    int ne = extrema(k, s0, s1, e);
    double pts[4] = {s0, 0, 0, 0};
    int np = 1;
    for (int i = 0; i < ne; i++) pts[np++] = e[i];
    pts[np++] = s1;
    /* a tangent touch counts when it comes within this of the isovalue */
    double tol = 1e-9 * (fabs(iso) + fabs(k[3]) + 1.0);
    double fa = cell_cubic_eval(k, s0) - iso;
    if (fa == 0.0) return s0;
    for (int i = 1; i < np; i++) {
        double fb = cell_cubic_eval(k, pts[i]) - iso;
        if (fb == 0.0) return pts[i];
        if ((fa < 0.0) != (fb < 0.0)) return refine(k, iso, pts[i - 1], fa, pts[i], fb);
        if (i < np - 1 && fabs(fb) <= tol) return pts[i];
        fa = fb;
    }
    return -1.0;
}

double cell_max(const double k[4], double s0, double s1, double *at)
{
    double e[2];
    int ne = extrema(k, s0, s1, e);
    double best = cell_cubic_eval(k, s0), where = s0;
    double f1 = cell_cubic_eval(k, s1);
    if (f1 > best) {
        best = f1;
        where = s1;
    }
    for (int i = 0; i < ne; i++) {
        double f = cell_cubic_eval(k, e[i]);
        if (f > best) {
            best = f;
            where = e[i];
        }
    }
    *at = where;
    return best;
}

float cell_trilinear(const float c[8], float u, float v, float w)
{
    float x00 = c[0] + (c[1] - c[0]) * u, x10 = c[2] + (c[3] - c[2]) * u;
    float x01 = c[4] + (c[5] - c[4]) * u, x11 = c[6] + (c[7] - c[6]) * u;
    float y0 = x00 + (x10 - x00) * v, y1 = x01 + (x11 - x01) * v;
    return y0 + (y1 - y0) * w;
}

void cell_gradient(const float c[8], float u, float v, float w, float g[3])
{
    float iu = 1.0f - u, iv = 1.0f - v, iw = 1.0f - w;
    g[0] = iv * iw * (c[1] - c[0]) + v * iw * (c[3] - c[2]) + iv * w * (c[5] - c[4]) + v * w * (c[7] - c[6]);
    g[1] = iu * iw * (c[2] - c[0]) + u * iw * (c[3] - c[1]) + iu * w * (c[6] - c[4]) + u * w * (c[7] - c[5]);
    g[2] = iu * iv * (c[4] - c[0]) + u * iv * (c[5] - c[1]) + iu * v * (c[6] - c[2]) + u * v * (c[7] - c[3]);
}

/* cell.h — exact ray/trilinear-cell math. Along a ray the trilinear
 * interpolant of a cell is a cubic in the ray parameter; isosurface hits are
 * its roots and the MIP value is its maximum. */
#ifndef RTRT_CELL_H
#define RTRT_CELL_H

#include <math.h>

/* Corners c[8] (bit 0 = +x, bit 1 = +y, bit 2 = +z); the ray enters at local
 * point a (cell coordinates in [0,1]^3) with direction b per unit of s.
 * coef receives f(s) = coef[0] s^3 + coef[1] s^2 + coef[2] s + coef[3]. */
void cell_cubic(const float c[8], const double a[3], const double b[3], double coef[4]);

static inline double cell_cubic_eval(const double k[4], double s) { return ((k[0] * s + k[1]) * s + k[2]) * s + k[3]; }

/* First s in [s0, s1] with f(s) = iso (including tangent touches), or -1. */
double cell_first_root(const double coef[4], double iso, double s0, double s1);
/* Maximum of f over [s0, s1]; *at receives where it is reached. */
double cell_max(const double coef[4], double s0, double s1, double *at);

/* The box's four z-edges: the interpolant at x in {lo, hi} (the 4 edges
 * along x first), then y in {lo, hi}, leaving y[q] = the values at
 * z = 0 and z = 1 of edge q; the extremes over the box lie at lo[2] and
 * hi[2] on these edges (cell_box_max, cell_box_range). */
static inline void cell_box_z_edges(const float c[8], const float lo[3], const float hi[3], float y[4][2])
{
    float x[2][4];
    for (int j = 0; j < 4; j++) {
        float d = c[2 * j + 1] - c[2 * j];
        x[0][j] = c[2 * j] + d * lo[0];
        x[1][j] = c[2 * j] + d * hi[0];
    }
    for (int p = 0; p < 2; p++)
        for (int z = 0; z < 2; z++) {
            float d = x[p][2 * z + 1] - x[p][2 * z];
            y[2 * p + 0][z] = x[p][2 * z] + d * lo[1];
            y[2 * p + 1][z] = x[p][2 * z] + d * hi[1];
        }
}

/* The interpolant's maximum over the axis-aligned box with corners p0 and
 * p1 (cell coordinates, may reach outside the cell): it bounds the values
 * along the segment p0-p1, since a multilinear function peaks at a corner
 * of any box. Float: exact up to rounding. */
static inline float cell_box_max(const float c[8], const float p0[3], const float p1[3])
{
    float lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        lo[k] = p0[k] < p1[k] ? p0[k] : p1[k];
        hi[k] = p0[k] < p1[k] ? p1[k] : p0[k];
    }
    float y[4][2];
    cell_box_z_edges(c, lo, hi, y);
    float best = -INFINITY;
    for (int q = 0; q < 4; q++) {
        float d = y[q][1] - y[q][0];
        float f0 = y[q][0] + d * lo[2], f1 = y[q][0] + d * hi[2];
        f0 = f0 > f1 ? f0 : f1;
        best = f0 > best ? f0 : best;
    }
    return best;
}

/* The interpolant's range [*lo, *hi] over the axis-aligned box with
 * corners p0 and p1 grown by grow on every side (cell coordinates, may
 * reach outside the cell): a multilinear function takes its extremes at
 * corners of any box, so every value along the segment p0-p1, and along
 * any segment within grow of it, lies in the range up to float rounding.
 * NaN corners give NaN bounds, which compare false. */
static inline void cell_box_range(const float c[8], const float p0[3], const float p1[3], float grow, float *lo_out,
                                  float *hi_out)
{
    float lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        lo[k] = (p0[k] < p1[k] ? p0[k] : p1[k]) - grow;
        hi[k] = (p0[k] < p1[k] ? p1[k] : p0[k]) + grow;
    }
    float y[4][2];
    cell_box_z_edges(c, lo, hi, y);
    float mn = INFINITY, mx = -INFINITY;
    for (int q = 0; q < 4; q++) {
        float d = y[q][1] - y[q][0];
        float f0 = y[q][0] + d * lo[2], f1 = y[q][0] + d * hi[2];
        float a = f0 < f1 ? f0 : f1, b = f0 < f1 ? f1 : f0;
        if (f0 != f0 || f1 != f1) a = b = NAN; /* keep a NaN visible to the caller */
        mn = a < mn || a != a ? a : mn;
        mx = b > mx || b != b ? b : mx;
    }
    *lo_out = mn;
    *hi_out = mx;
}

/* 1 when iso cannot be a root (nor a tangent touch) of cell_first_root on a
 * segment whose values cell_box_range put in [blo, bhi], in a cell whose
 * corners span [mn, mx]: the margin covers the float rounding of the bound
 * (far below 1e-4 of the corner magnitudes) and cell_first_root's tangent
 * tolerance 1e-9 (|iso| + |f(0)| + 1). NaN bounds exclude nothing. */
static inline int cell_iso_excluded(float blo, float bhi, float mn, float mx, float iso)
{
    float m = 1e-4f * (fabsf(mn) + fabsf(mx)) + 1e-8f * (fabsf(iso) + 1.0f);
    return iso < blo - m || iso > bhi + m;
}


float cell_trilinear(const float c[8], float u, float v, float w);
/* Gradient of the interpolant in cell coordinates at (u, v, w). */
void cell_gradient(const float c[8], float u, float v, float w, float g[3]);

#endif

/* test_cell.c — the cubic along a ray in one cell: roots against a
 * high-precision reference, tangent and grazing cases, maxima, gradients. */
#include <math.h>

#include "../src/volume/cell.h"
#include "check.h"

/* Trilinear interpolation in long double, straight from the corners. */
static long double tri_ld(const float c[8], long double u, long double v, long double w)
{
    long double r = 0;
    for (int i = 0; i < 8; i++)
        r += c[i] * ((i & 1) ? u : 1 - u) * ((i & 2) ? v : 1 - v) * ((i & 4) ? w : 1 - w);
    return r;
}

static void test_random_roots(void)
{
    unsigned seed = 12345;
    int checked = 0, wrong = 0, hits = 0;
    for (int n = 0; n < 3000; n++) {
        float c[8];
        for (int i = 0; i < 8; i++) c[i] = (float)test_rand(&seed);
        double iso = 0.2 + 0.6 * test_rand(&seed);
        double a[3], b[3];
        for (int k = 0; k < 3; k++) {
            a[k] = test_rand(&seed);
            b[k] = test_rand(&seed) * 2 - 1;
        }
        /* distance to the exit of the unit cube */
        double span = INFINITY;
        for (int k = 0; k < 3; k++) {
            double e = b[k] > 0 ? (1 - a[k]) / b[k] : b[k] < 0 ? -a[k] / b[k] : INFINITY;
            span = e < span ? e : span;
        }
        double coef[4];
        cell_cubic(c, a, b, coef);
        double s = cell_first_root(coef, iso, 0.0, span);
        /* reference: dense samples in long double, first sign change refined by bisection */
        enum { SAMPLES = 20000 };
        long double prev = tri_ld(c, a[0], a[1], a[2]) - iso, ref = -1;
        long double lo = 0;
        for (int i = 1; i <= SAMPLES && ref < 0; i++) {
            long double t = span * i / SAMPLES;
            long double f = tri_ld(c, a[0] + b[0] * t, a[1] + b[1] * t, a[2] + b[2] * t) - iso;
            if ((prev <= 0) != (f <= 0) || prev == 0) {
                long double x0 = lo, x1 = t, f0 = prev;
                for (int it = 0; it < 80; it++) {
                    long double m = 0.5L * (x0 + x1);
                    long double fm = tri_ld(c, a[0] + b[0] * m, a[1] + b[1] * m, a[2] + b[2] * m) - iso;
                    if ((fm <= 0) == (f0 <= 0)) {
                        x0 = m;
                        f0 = fm;
                    } else {
                        x1 = m;
                    }
                }
                ref = prev == 0 ? lo : 0.5L * (x0 + x1);
            }
            prev = f;
            lo = t;
        }
        checked++;
        if (ref >= 0) hits++;
        if (s >= 0) {
            long double fs = tri_ld(c, a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s) - iso;
            /* a root, and no earlier crossing than the one it reports */
            int is_root = fabsl(fs) < 1e-6L;
            int first = ref < 0 || s <= ref + 1e-6L;
            int agrees = ref < 0 || fabsl(s - ref) < 1e-6L || s < ref; /* earlier only if the sampling missed a pair */
            if (!is_root || !first || !agrees) wrong++;
        } else if (ref >= 0) {
            wrong++;
        }
    }
    CHECK(wrong == 0, "%d of %d random cells disagree with the reference (within 1e-6)", wrong, checked);
    CHECK(hits > 300, "only %d cells had a crossing: the test would prove little", hits);
}

static void test_special_cases(void)
{
    const double iso = 0.5;
    struct {
        const char *name;
        double k[4]; /* f(s) - iso as a cubic; iso is added below */
        double expect;
        double tol;
    } cases[] = {
        {"tangent touch (s-0.4)^2", {0, 1, -0.8, 0.16}, 0.4, 1e-6},
        {"grazing: two roots 1e-3 apart", {0, 1, -0.8, 0.16 - 1e-6}, 0.399, 1e-7},
        {"triple root (s-0.3)^3", {1, -0.9, 0.27, -0.027}, 0.3, 1e-5},
        {"root at the entry", {0, 0, 1, 0}, 0.0, 0},
        {"root at the exit", {0, 0, 1, -1}, 1.0, 1e-12},
        {"two roots (s-0.2)(s-0.7)", {0, 1, -0.9, 0.14}, 0.2, 1e-9},
        {"three roots, first inside", {1, -1.5, 0.71, -0.105}, 0.3, 1e-9},
        {"no root", {0, 1, 0, 1}, -1, 0},
        {"near miss by 1e-3", {0, 1, -0.8, 0.161}, -1, 0},
        {"root beyond the exit", {0, 0, 1, -1.5}, -1, 0},
        {"constant equal to iso", {0, 0, 0, 0}, 0.0, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double k[4] = {cases[i].k[0], cases[i].k[1], cases[i].k[2], cases[i].k[3] + iso};
        double s = cell_first_root(k, iso, 0.0, 1.0);
        int ok = cases[i].expect < 0 ? s < 0 : fabs(s - cases[i].expect) <= cases[i].tol;
        CHECK(ok, "%s: got %.12g, expected %.12g", cases[i].name, s, cases[i].expect);
    }
}

static void test_cubic_and_gradient(void)
{
    unsigned seed = 77;
    double worst_cubic = 0, worst_grad = 0, worst_max = 0;
    for (int n = 0; n < 500; n++) {
        float c[8];
        for (int i = 0; i < 8; i++) c[i] = (float)(test_rand(&seed) * 200 - 100);
        double a[3] = {test_rand(&seed), test_rand(&seed), test_rand(&seed)};
        double b[3] = {test_rand(&seed) - 0.5, test_rand(&seed) - 0.5, test_rand(&seed) - 0.5};
        double k[4];
        cell_cubic(c, a, b, k);
        double best = -INFINITY;
        for (int i = 0; i <= 1000; i++) {
            double s = 0.8 * i / 1000.0;
            double ref = (double)tri_ld(c, a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s);
            double err = fabs(cell_cubic_eval(k, s) - ref);
            worst_cubic = err > worst_cubic ? err : worst_cubic;
            best = ref > best ? ref : best;
        }
        double at, mx = cell_max(k, 0.0, 0.8, &at);
        /* the exact maximum is never below a sample, and the samples come close */
        double gap = mx - best;
        if (gap < -1e-9 || gap > 0.05) worst_max = fabs(gap) > worst_max ? fabs(gap) : worst_max;
        float u = (float)test_rand(&seed), v = (float)test_rand(&seed), w = (float)test_rand(&seed), g[3];
        cell_gradient(c, u, v, w, g);
        const float h = 1e-3f;
        float fd[3] = {(cell_trilinear(c, u + h, v, w) - cell_trilinear(c, u - h, v, w)) / (2 * h),
                       (cell_trilinear(c, u, v + h, w) - cell_trilinear(c, u, v - h, w)) / (2 * h),
                       (cell_trilinear(c, u, v, w + h) - cell_trilinear(c, u, v, w - h)) / (2 * h)};
        for (int i = 0; i < 3; i++) {
            double e = fabs(g[i] - fd[i]);
            worst_grad = e > worst_grad ? e : worst_grad;
        }
    }
    CHECK(worst_cubic < 1e-9, "cubic differs from trilinear by %g", worst_cubic);
    CHECK(worst_grad < 0.05, "gradient differs from finite differences by %g", worst_grad);
    CHECK(worst_max == 0, "cell_max off the sampled maximum by %g", worst_max);
}

/* cell_box_max bounds the cubic along any segment in (or a little outside)
 * the cell, is reached at a corner of the segment's box, and for a segment
 * that spans the whole cell diagonally equals the corners' max (up to
 * rounding). */
static void test_box_max(void)
{
    unsigned seed = 77;
    int below = 0, not_reached = 0, diag = 0, tighter = 0;
    for (int it = 0; it < 20000; it++) {
        float c[8];
        for (int i = 0; i < 8; i++) c[i] = (float)(test_rand(&seed) * 2000 - 1000);
        float p0[3], p1[3];
        double a[3], b[3];
        for (int k = 0; k < 3; k++) {
            p0[k] = (float)(test_rand(&seed) * 1.002 - 0.001);
            p1[k] = (float)(test_rand(&seed) * 1.002 - 0.001);
            a[k] = p0[k];
            b[k] = (double)p1[k] - p0[k];
        }
        float ub = cell_box_max(c, p0, p1);
        double k[4], at, m = cell_max((cell_cubic(c, a, b, k), k), 0.0, 1.0, &at);
        float cmax = c[0];
        for (int i = 1; i < 8; i++) cmax = c[i] > cmax ? c[i] : cmax;
        if (m > ub + 1e-3) below++;
        tighter += ub < cmax - 1.0f;
        /* the bound is the interpolant at one of the box's corners */
        float best = -INFINITY;
        for (int q = 0; q < 8; q++) {
            float u = (q & 1) ? fmaxf(p0[0], p1[0]) : fminf(p0[0], p1[0]);
            float v = (q & 2) ? fmaxf(p0[1], p1[1]) : fminf(p0[1], p1[1]);
            float w = (q & 4) ? fmaxf(p0[2], p1[2]) : fminf(p0[2], p1[2]);
            float f = cell_trilinear(c, u, v, w);
            best = f > best ? f : best;
        }
        if (fabsf(best - ub) > 1e-3f) not_reached++;
        float z[3] = {0, 0, 0}, o[3] = {1, 1, 1};
        if (fabsf(cell_box_max(c, z, o) - cmax) > 1e-3f || fabsf(cell_box_max(c, o, z) - cmax) > 1e-3f) diag++;
    }
    CHECK(below == 0, "the cubic's max exceeds the box bound on %d of 20000 segments", below);
    CHECK(not_reached == 0, "the box bound is not a box corner's value on %d segments", not_reached);
    CHECK(diag == 0, "the whole cell's box bound differs from the corners' max on %d cells", diag);
    CHECK(tighter > 10000, "the box bound beats the corners' max on only %d of 20000 segments", tighter);
}

/* The isosurface walk skips the cubic where cell_box_range and
 * cell_iso_excluded say the segment cannot reach the isovalue: on segments
 * made as the walk makes them (entry on a face, exit on another, positions
 * in double and the box from their float conversions), isovalues at corner
 * values, midpoints and the cubic's own maximum (tangent touches, and the
 * next float above it), no isovalue the bound excludes has a root. With
 * neither the margin nor the box's growth it fails. */
static void test_box_range(void)
{
    unsigned seed = 91;
    int roots = 0, excluded = 0, wrong = 0, tangents = 0;
    for (int it = 0; it < 40000; it++) {
        float c[8];
        int kind = it % 4;
        for (int i = 0; i < 8; i++) {
            double r = test_rand(&seed);
            c[i] = kind == 0   ? (float)(int)(r * 256)    /* u8-like */
                   : kind == 1 ? (float)(r * 2000 - 1000) /* signed floats */
                   : kind == 2 ? (float)(r * 1e-6)        /* tiny values */
                               : (float)(int)(r * 65536); /* u16-like */
        }
        float mn = c[0], mx = c[0];
        for (int i = 1; i < 8; i++) mn = c[i] < mn ? c[i] : mn, mx = c[i] > mx ? c[i] : mx;
        /* a segment through the cell: from a point on a random face along a
         * random direction to where it leaves the unit cube */
        double a[3], b[3];
        int face = (int)(test_rand(&seed) * 6);
        for (int k = 0; k < 3; k++) a[k] = test_rand(&seed), b[k] = test_rand(&seed) * 2 - 1;
        a[face / 2] = face & 1;
        b[face / 2] = (face & 1 ? -1 : 1) * (0.05 + fabs(b[face / 2]));
        double span = INFINITY;
        for (int k = 0; k < 3; k++) {
            double s = b[k] > 0 ? (1 - a[k]) / b[k] : b[k] < 0 ? -a[k] / b[k] : INFINITY;
            span = s < span ? s : span;
        }
        float p0[3], p1[3], blo, bhi;
        for (int k = 0; k < 3; k++) p0[k] = (float)a[k], p1[k] = (float)(a[k] + b[k] * span);
        cell_box_range(c, p0, p1, 1e-4f, &blo, &bhi);
        double coef[4], at;
        cell_cubic(c, a, b, coef);
        double top = cell_max(coef, 0.0, span, &at);
        float isos[5] = {c[it % 8], 0.5f * (c[0] + c[7]), mn + (mx - mn) * (float)test_rand(&seed), (float)top,
                         nextafterf((float)top, INFINITY)};
        for (int q = 0; q < 5; q++) {
            float iso = isos[q];
            if (!(iso >= mn && iso <= mx)) continue; /* the corner test comes first */
            double s = cell_first_root(coef, iso, 0.0, span);
            int ex = cell_iso_excluded(blo, bhi, mn, mx, iso);
            roots += s >= 0.0;
            tangents += s >= 0.0 && q >= 3;
            excluded += ex;
            if (s >= 0.0 && ex && ++wrong <= 3)
                printf("  cell %d iso %.9g: root at %.9g but the bound [%.9g, %.9g] excludes it\n", it, iso, s, blo,
                       bhi);
        }
    }
    float c[8] = {0, 1, 2, 3, NAN, 5, 6, 7}, p0[3] = {0, 0, 0}, p1[3] = {1, 1, 1}, blo, bhi;
    cell_box_range(c, p0, p1, 1e-4f, &blo, &bhi);
    int nan_ok = !cell_iso_excluded(blo, bhi, 0, 7, 100.0f) && !cell_iso_excluded(blo, bhi, 0, 7, -100.0f);
    printf("  %d roots, %d isovalues excluded by the bound, %d at the cubic's maximum\n", roots, excluded, tangents);
    CHECK(wrong == 0, "the box bound excludes an isovalue the cubic reaches on %d segments", wrong);
    CHECK(roots > 20000 && excluded > 10000 && tangents > 1000, "too few cases: %d roots, %d excluded, %d at the max",
          roots, excluded, tangents);
    CHECK(nan_ok, "a NaN corner must exclude nothing");
}

TEST_MAIN({"random_roots", test_random_roots}, {"special_cases", test_special_cases},
          {"cubic_and_gradient", test_cubic_and_gradient}, {"box_max", test_box_max}, {"box_range", test_box_range})

/* make_ct.c — writes a deterministic CT-like phantom as a raw unsigned
 * 16-bit little-endian volume (x fastest): a head of nested ellipsoid shells
 * in air. Skin and fat, a thin skull (its inner and outer tables about 3
 * voxels or more round a spongy layer), brain with ventricles, soft-tissue blobs
 * and small calcifications, a thin-walled tube (an airway) and a low noise
 * floor everywhere, air included. Values are CT numbers + 1024 (air about
 * 24, water 1024, soft tissue 1060..1100, bone up to about 2900).
 *
 * Usage: make_ct NX NY NZ OUT.raw [THREADS]
 * e.g.   make_ct 1024 1024 512 /tmp/ct.raw   (1 GiB)
 * Every row is a function of its coordinates alone: any thread count
 * writes the same bytes. Threads write their own z-slabs with pwrite. */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct ellipsoid {
    double c[3], r[3]; /* centre and radii, in units of the volume's half extent */
} ellipsoid;

/* the head: each ellipsoid is the outer surface of a layer */
enum { SKIN, FAT, SKULL_OUT, DIPLOE, SKULL_IN, BRAIN, NE };
static const ellipsoid head[NE] = {
    {{0.00, 0.00, 0.00}, {0.80, 0.92, 0.90}}, /* skin */
    {{0.00, 0.00, 0.00}, {0.78, 0.90, 0.88}}, /* under the skin: fat */
    {{0.00, 0.00, 0.02}, {0.74, 0.86, 0.84}}, /* outer table of the skull */
    {{0.00, 0.00, 0.02}, {0.728, 0.848, 0.828}}, /* diploe (spongy bone) */
    {{0.00, 0.00, 0.02}, {0.716, 0.836, 0.816}}, /* inner table */
    {{0.00, 0.00, 0.02}, {0.704, 0.824, 0.804}}, /* brain */
};
static const double layer_value[NE] = {1060, 930, 2700, 1500, 2700, 1075};

typedef struct blob {
    double c[3], r, value;
} blob;
static const blob blobs[] = {
    {{-0.12, 0.05, 0.10}, 0.10, 1030},  /* ventricles: fluid */
    {{0.12, 0.05, 0.10}, 0.10, 1030},
    {{0.00, -0.30, -0.10}, 0.16, 1110}, /* soft-tissue masses */
    {{0.35, 0.30, 0.25}, 0.08, 1140},
    {{-0.40, -0.20, -0.35}, 0.06, 1160},
    {{0.20, -0.45, 0.30}, 0.012, 2900}, /* calcifications */
    {{-0.25, 0.40, -0.20}, 0.010, 2900},
    {{0.05, 0.10, -0.45}, 0.015, 2900},
};
enum { NB = sizeof blobs / sizeof blobs[0] };

typedef struct job {
    int nx, ny, nz, fd, threads, id;
    int failed;
} job;

static uint32_t hash3(uint32_t x, uint32_t y, uint32_t z)
{
    uint32_t h = x * 0x9E3779B1u ^ (y + 0x7F4A7C15u) * 0x85EBCA77u ^ (z + 0x165667B1u) * 0xC2B2AE3Du;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    return h;
}

/* a soft step from 0 (outside) to 1 (inside) across about 1.5 voxels at the
 * surface q = 1 of an ellipsoid, where g is the voxel size in q */
static double inside(double q, double g)
{
    double s = (1.0 - q) / g;
    return s <= -1.0 ? 0.0 : s >= 1.0 ? 1.0 : 0.5 + 0.5 * s;
}

static void *work(void *arg)
{
    job *j = arg;
    int nx = j->nx, ny = j->ny, nz = j->nz;
    uint16_t *row = malloc(sizeof(uint16_t) * (size_t)nx * ny);
    if (!row) {
        j->failed = 1;
        return NULL;
    }
    /* coordinates in [-1, 1] along each axis: the head fills the box (in
     * voxels it is flatter along a shorter axis, as CT's thicker slices) */
    double h[3] = {0.5 * (nx - 1), 0.5 * (ny - 1), 0.5 * (nz - 1)};
    double hmin = fmin(h[0], fmin(h[1], h[2]));
    for (int z = j->id; z < nz; z += j->threads) {
        double pz = (z - h[2]) / h[2];
        for (int y = 0; y < ny; y++) {
            double py = (y - h[1]) / h[1];
            double ey[NE], gy[NE];
            for (int e = 0; e < NE; e++) {
                double dy = (py - head[e].c[1]) / head[e].r[1], dz = (pz - head[e].c[2]) / head[e].r[2];
                ey[e] = dy * dy + dz * dz;
                gy[e] = 2.0 / (hmin * fmin(head[e].r[0], fmin(head[e].r[1], head[e].r[2])));
            }
            /* the airway: a tube along z with a 2-voxel wall */
            double ty = (py + 0.55) * h[1];
            for (int x = 0; x < nx; x++) {
                double px = (x - h[0]) / h[0];
                double v = 24.0; /* air */
                for (int e = 0; e < NE; e++) {
                    double dx = (px - head[e].c[0]) / head[e].r[0];
                    double q = sqrt(dx * dx + ey[e]);
                    if (q > 1.0 + gy[e]) break; /* outside this layer: outside every inner one */
                    double w = inside(q, gy[e]);
                    v += (layer_value[e] - v) * w;
                }
                if (v > 1000.0) {
                    for (int b = 0; b < NB; b++) {
                        double dx = px - blobs[b].c[0], dy = py - blobs[b].c[1], dz = pz - blobs[b].c[2];
                        double d2 = dx * dx + dy * dy + dz * dz, r = blobs[b].r;
                        if (d2 < (r + 2.0 / hmin) * (r + 2.0 / hmin)) {
                            double w = inside(sqrt(d2) / r, 1.5 / (hmin * r));
                            v += (blobs[b].value - v) * w;
                        }
                    }
                }
                double tx = (px - 0.02) * h[0], tr = sqrt(tx * tx + ty * ty); /* voxels from the airway's axis */
                if (tr < 14.0 && pz < 0.3) v = tr < 12.0 ? 24.0 : 1700.0;
                /* noise: +-12, deterministic per voxel */
                v += (double)(hash3((uint32_t)x, (uint32_t)y, (uint32_t)z) % 25) - 12.0;
                row[(size_t)y * nx + x] = (uint16_t)(v < 0 ? 0 : v > 65535 ? 65535 : v + 0.5);
            }
        }
        size_t bytes = sizeof(uint16_t) * (size_t)nx * ny;
        off_t at = (off_t)bytes * z;
        const char *p = (const char *)row;
        for (size_t done = 0; done < bytes;) {
            ssize_t w = pwrite(j->fd, p + done, bytes - done, at + (off_t)done);
            if (w <= 0) {
                j->failed = 1;
                free(row);
                return NULL;
            }
            done += (size_t)w;
        }
    }
    free(row);
    return NULL;
}

int main(int argc, char **argv)
{
    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: make_ct NX NY NZ OUT.raw [THREADS]\n");
        return 2;
    }
    int nx = atoi(argv[1]), ny = atoi(argv[2]), nz = atoi(argv[3]);
    int threads = argc == 6 ? atoi(argv[5]) : (int)sysconf(_SC_NPROCESSORS_ONLN);
    if (nx < 8 || ny < 8 || nz < 8 || nx > 8192 || ny > 8192 || nz > 8192 || threads < 1 || threads > 256) {
        fprintf(stderr, "make_ct: sides 8..8192, threads 1..256\n");
        return 2;
    }
    int fd = open(argv[4], O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) {
        perror(argv[4]);
        return 1;
    }
    pthread_t tid[256];
    job jobs[256];
    for (int t = 0; t < threads; t++) {
        jobs[t] = (job){nx, ny, nz, fd, threads, t, 0};
        if (pthread_create(&tid[t], NULL, work, &jobs[t])) {
            fprintf(stderr, "make_ct: cannot start a thread\n");
            return 1;
        }
    }
    int failed = 0;
    for (int t = 0; t < threads; t++) {
        pthread_join(tid[t], NULL);
        failed |= jobs[t].failed;
    }
    if (close(fd) || failed) {
        fprintf(stderr, "make_ct: writing %s failed\n", argv[4]);
        return 1;
    }
    return 0;
}

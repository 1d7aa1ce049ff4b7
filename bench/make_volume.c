/* make_volume.c — writes a synthetic N^3 unsigned 8-bit raw volume (a smooth
 * field with many folds) for measuring what bricking buys on volumes that do
 * not fit in the caches. Usage: make_volume N OUT.raw */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: make_volume N OUT.raw\n");
        return 2;
    }
    int n = atoi(argv[1]);
    if (n < 2 || n > 2048) return 2;
    FILE *f = fopen(argv[2], "wb");
    if (!f) return 1;
    unsigned char *row = malloc((size_t)n);
    for (int z = 0; z < n; z++)
        for (int y = 0; y < n; y++) {
            for (int x = 0; x < n; x++) {
                double u = (double)x / n, v = (double)y / n, w = (double)z / n;
                double r = sqrt((u - 0.5) * (u - 0.5) + (v - 0.5) * (v - 0.5) + (w - 0.5) * (w - 0.5));
                double fld = 128 + 70 * sin(14 * u) * cos(11 * v) * sin(9 * w + 3 * u) - 160 * (r - 0.35);
                row[x] = (unsigned char)(fld < 0 ? 0 : fld > 255 ? 255 : fld);
            }
            fwrite(row, 1, (size_t)n, f);
        }
    free(row);
    return fclose(f) ? 1 : 0;
}

/* output.c — writing a finished frame: picks the writer by the output's
 * name and options, reads the renderer's 8-bit, 16-bit or linear float
 * image for it, and adds the AOVs (PFM files beside the image, or layers of
 * the EXR file). */
#include "output.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

/* The image read back for the writer, as whole 2 MiB pages where it is
 * large: on this machine's VM the first touch of each fresh 4 KiB page
 * cost ~12 us (a 512x512 image: 256 pages, ~3 ms of the render's serial
 * end), two huge pages next to nothing. *len: the mapping, 0 for malloc's. */
#define IMAGE_HUGE ((size_t)2 << 20)

static void *image_alloc(size_t bytes, size_t *len)
{
    *len = 0;
#ifdef MADV_HUGEPAGE
    if (bytes >= ((size_t)256 << 10) && bytes <= SIZE_MAX / 2) {
        size_t whole = (bytes + IMAGE_HUGE - 1) & ~(IMAGE_HUGE - 1);
        char *m = mmap(NULL, whole + IMAGE_HUGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (m != MAP_FAILED) {
            char *a = (char *)(((uintptr_t)m + IMAGE_HUGE - 1) & ~(uintptr_t)(IMAGE_HUGE - 1));
            if (a > m) munmap(m, (size_t)(a - m));
            if (m + whole + IMAGE_HUGE > a + whole) munmap(a + whole, (size_t)(m + whole + IMAGE_HUGE - (a + whole)));
            (void)madvise(a, whole, MADV_HUGEPAGE);
            *len = whole;
            return a;
        }
    }
#endif
    return malloc(bytes);
}

static void image_free(void *p, size_t len)
{
    if (len)
        munmap(p, len);
    else
        free(p);
}

int output_is_image(const char *path)
{
    return cli_has_suffix(path, ".png") || cli_has_suffix(path, ".ppm") || cli_has_suffix(path, ".exr");
}

int output_check(const cli_options *o, const char *path)
{
    int stdio = cli_is_stdio(path), exr = !stdio && cli_has_suffix(path, ".exr");
    int png = stdio ? o->format && strcmp(o->format, "png") == 0 : cli_has_suffix(path, ".png");
    const char *why = NULL;
    if (!stdio && !output_is_image(path))
        why = "must end in .png, .ppm or .exr (or be - for a PPM on standard output)";
    else if (o->format && !stdio)
        why = "takes its format from its name: --format is for -o - only";
    else if (stdio && o->aovs)
        why = "cannot carry --aov: it names its files after -o FILE (or use -o OUT.exr for layers); not with -o -";
    else if (o->bit_depth == 16 && !png)
        why = "is not a PNG: --bit-depth 16 writes 16-bit PNG only (-o OUT.png, or -o - --format png)";
    else if (o->exr_float && !exr)
        why = "is not an EXR: --exr-float is for -o OUT.exr";
    else if (exr && !rtrt_exr_available())
        why = "is an EXR, but this rtrt was built without OpenEXR (Debian: libopenexr-dev, then rebuild)";
    if (!why) return 0;
    cli_error(o, "output '%s' %s", path, why);
    return EXIT_USAGE;
}

/* OUT.png -> OUT-depth.pfm */
static void aov_path(const char *out, const char *what, char *buf, size_t size)
{
    const char *dot = strrchr(out, '.');
    const char *slash = strrchr(out, '/');
    int stem = dot && (!slash || dot > slash) ? (int)(dot - out) : (int)strlen(out);
    snprintf(buf, size, "%.*s-%s.pfm", stem, out, what);
}

static int lib_failed(const cli_options *o, cli_setup *s, const char *where)
{
    if (where)
        cli_error(o, "%s: %s", where, rtrt_context_last_error(s->ctx));
    else
        cli_error(o, "%s", rtrt_context_last_error(s->ctx));
    return EXIT_RUNTIME;
}

/* The AOVs belong to the first sample; later passes replaced the frame, so
 * that first pass is rendered again, once, for them (after the image was read). */
static int render_aovs(const cli_options *o, cli_setup *s, rtrt_renderer *r, const rtrt_frame_desc *f, int passes)
{
    if (!o->aovs || passes <= 1) return EXIT_OK;
    rtrt_frame_desc fa = *f;
    fa.accumulate = 0;
    fa.aovs = o->aovs;
    return rtrt_render_frame(r, &fa) ? lib_failed(o, s, NULL) : EXIT_OK;
}

/* AOV bit -> a new row-major float buffer of it (NULL: out of memory or refused, message printed). */
static float *read_aov(const cli_options *o, cli_setup *s, rtrt_renderer *r, int aov)
{
    int ch = aov == RTRT_AOV_DEPTH ? 1 : 3;
    float *px = malloc(sizeof(float) * (size_t)ch * o->width * o->height);
    if (!px) {
        cli_error(o, "out of memory");
        return NULL;
    }
    if (rtrt_renderer_read_aov(r, aov, px)) {
        lib_failed(o, s, NULL);
        free(px);
        return NULL;
    }
    return px;
}

static int write_pfm_aovs(const cli_options *o, cli_setup *s, rtrt_renderer *r, const rtrt_frame_desc *f, int passes,
                          const char *path)
{
    if (!o->aovs) return EXIT_OK;
    int rc = render_aovs(o, s, r, f, passes);
    for (int k = 0; k < 2 && rc == EXIT_OK; k++) {
        int aov = k == 0 ? RTRT_AOV_DEPTH : RTRT_AOV_NORMAL;
        if (!(o->aovs & aov)) continue;
        float *px = read_aov(o, s, r, aov);
        char name[4096];
        aov_path(path, k == 0 ? "depth" : "normal", name, sizeof name);
        if (!px || rtrt_image_write_pfm(s->ctx, name, px, o->width, o->height, k == 0 ? 1 : 3))
            rc = px ? lib_failed(o, s, NULL) : EXIT_RUNTIME;
        free(px);
    }
    return rc;
}

static int write_exr(const cli_options *o, cli_setup *s, rtrt_renderer *r, const rtrt_frame_desc *f, int passes,
                     const char *path)
{
    size_t n = (size_t)o->width * o->height;
    rtrt_exr_desc d = {o->width, o->height, NULL, NULL, NULL, o->exr_float};
    float *rgba = malloc(4 * sizeof(float) * n), *depth = NULL, *normal = NULL;
    int rc = EXIT_OK;
    if (!rgba) {
        cli_error(o, "out of memory");
        return EXIT_RUNTIME;
    }
    if (rtrt_renderer_read_linear(r, rgba)) rc = lib_failed(o, s, NULL);
    if (rc == EXIT_OK) rc = render_aovs(o, s, r, f, passes);
    if (rc == EXIT_OK && (o->aovs & RTRT_AOV_DEPTH) && !(depth = read_aov(o, s, r, RTRT_AOV_DEPTH))) rc = EXIT_RUNTIME;
    if (rc == EXIT_OK && (o->aovs & RTRT_AOV_NORMAL) && !(normal = read_aov(o, s, r, RTRT_AOV_NORMAL))) rc = EXIT_RUNTIME;
    d.rgba = rgba;
    d.depth = depth;
    d.normal = normal;
    if (rc == EXIT_OK && rtrt_image_write_exr(s->ctx, path, &d)) rc = lib_failed(o, s, NULL);
    free(rgba);
    free(depth);
    free(normal);
    return rc;
}

int output_write(const cli_options *o, cli_setup *s, rtrt_renderer *r, const rtrt_frame_desc *f, int passes,
                 const char *path)
{
    if (!cli_is_stdio(path) && cli_has_suffix(path, ".exr")) return write_exr(o, s, r, f, passes, path);
    size_t n = (size_t)o->width * o->height;
    int stdio = cli_is_stdio(path), rc = EXIT_OK;
    if (stdio) fflush(stdout);
    if (o->bit_depth == 16) {
        uint16_t *px = malloc(4 * sizeof(uint16_t) * n);
        if (!px) {
            cli_error(o, "out of memory");
            return EXIT_RUNTIME;
        }
        if (rtrt_renderer_read_rgba16(r, px) ||
            rtrt_image_write_png16(s->ctx, stdio ? NULL : path, STDOUT_FILENO, px, o->width, o->height))
            rc = lib_failed(o, s, stdio ? "standard output" : NULL);
        free(px);
    } else {
        size_t len;
        uint8_t *px = image_alloc(4 * n, &len);
        if (!px) {
            cli_error(o, "out of memory");
            return EXIT_RUNTIME;
        }
        rtrt_renderer_read_rgba(r, px);
        /* standard output: PPM unless --format png (a PPM is what a pipe into
         * another tool most often wants, and it has no compression to wait for) */
        if (stdio ? rtrt_image_write_fd(s->ctx, STDOUT_FILENO, o->format ? o->format : "ppm", px, o->width, o->height)
                  : rtrt_image_write(s->ctx, path, px, o->width, o->height))
            rc = lib_failed(o, s, stdio ? "standard output" : NULL);
        image_free(px, len);
    }
    if (rc == EXIT_OK && !stdio) rc = write_pfm_aovs(o, s, r, f, passes, path);
    return rc;
}

/* cmd_render.c — `rtrt render`: one image, with a progress line for long
 * renders and optional depth/normal AOVs; `-o -` writes the PNG to
 * standard output. */
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "interrupt.h"

/* OUT.png -> OUT-depth.pfm */
static void aov_path(const char *out, const char *what, char *buf, size_t size)
{
    const char *dot = strrchr(out, '.');
    const char *slash = strrchr(out, '/');
    int stem = dot && (!slash || dot > slash) ? (int)(dot - out) : (int)strlen(out);
    snprintf(buf, size, "%.*s-%s.pfm", stem, out, what);
}

/* One line for a failed frame; an interrupt is said as such. */
static int render_failed(const cli_options *o, rtrt_context *ctx)
{
    if (interrupt_signal()) {
        cli_error(o, "interrupted by signal %d; no output written", interrupt_signal());
        return interrupt_exit_code();
    }
    cli_error(o, "%s", rtrt_context_last_error(ctx));
    return EXIT_RUNTIME;
}

static int write_image(const cli_options *o, cli_setup *s, rtrt_renderer *r)
{
    uint8_t *rgba = malloc(4 * (size_t)o->width * o->height);
    if (!rgba) {
        cli_error(o, "out of memory");
        return EXIT_RUNTIME;
    }
    rtrt_renderer_read_rgba(r, rgba);
    int rc = EXIT_OK;
    if (cli_is_stdio(o->output)) {
        fflush(stdout);
        if (rtrt_image_write_fd(s->ctx, STDOUT_FILENO, "png", rgba, o->width, o->height)) {
            cli_error(o, "standard output: %s", rtrt_context_last_error(s->ctx));
            rc = EXIT_RUNTIME;
        }
    } else if (rtrt_image_write(s->ctx, o->output, rgba, o->width, o->height)) {
        cli_error(o, "%s", rtrt_context_last_error(s->ctx));
        rc = EXIT_RUNTIME;
    }
    free(rgba);
    return rc;
}

/* Renders `passes` frames of one sample each into r, with a progress line
 * on stderr for long renders; adds up the frame times and rays. */
static int render_passes(const cli_options *o, cli_setup *s, rtrt_renderer *r, int passes, rtrt_frame_desc *f,
                         uint64_t *frame_ns, uint64_t *rays)
{
    uint64_t t0 = rtrt_now_ns(), last_print = 0;
    int tty = isatty(2), printed = 0, rc = 0;
    for (int pass = 0; pass < passes && rc == 0; pass++) {
        /* one sample a pass: the same samples as --spp in one frame, and a
         * place to report progress */
        f->accumulate = pass > 0;
        f->aovs = pass == 0 ? o->aovs : 0;
        if (rtrt_renderer_submit(r, f)) {
            rc = render_failed(o, s->ctx);
            break;
        }
        for (;;) {
            float p = rtrt_renderer_progress(r);
            uint64_t now = rtrt_now_ns();
            if (!o->quiet && now - t0 > 1000000000ull && now - last_print > (tty ? 200000000ull : 5000000000ull)) {
                float done = 100.0f * ((float)pass + p) / (float)passes;
                fprintf(stderr, tty ? "\rrtrt render: %5.1f %% (pass %d/%d)" : "rtrt render: %.1f %% (pass %d/%d)\n",
                        done, pass + 1, passes);
                last_print = now;
                printed = 1;
            }
            if (p >= 1.0f || interrupt_signal()) break;
            struct timespec ts = {0, 20000000};
            nanosleep(&ts, NULL);
        }
        if (rtrt_renderer_finish(r)) {
            rc = render_failed(o, s->ctx);
            break;
        }
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        *frame_ns += st.frame_ns;
        *rays += st.rays;
    }
    if (printed && tty) fputc('\n', stderr);
    if (rc == 0 && interrupt_signal()) rc = render_failed(o, s->ctx); /* no image from a cut-short run */
    return rc;
}

static int write_aovs(const cli_options *o, cli_setup *s, rtrt_renderer *r, const rtrt_frame_desc *f, int passes)
{
    if (o->aovs && passes > 1) {
        /* the AOVs belong to the first sample; the later passes replaced the
         * frame, so render that first pass again, once, for them */
        rtrt_frame_desc fa = *f;
        fa.accumulate = 0;
        fa.aovs = o->aovs;
        if (rtrt_render_frame(r, &fa)) {
            cli_error(o, "%s", rtrt_context_last_error(s->ctx));
            return EXIT_RUNTIME;
        }
    }
    for (int k = 0; k < 2; k++) {
        int aov = k == 0 ? RTRT_AOV_DEPTH : RTRT_AOV_NORMAL;
        if (!(o->aovs & aov)) continue;
        int ch = aov == RTRT_AOV_DEPTH ? 1 : 3;
        float *px = malloc(sizeof(float) * (size_t)ch * o->width * o->height);
        char path[4096];
        aov_path(o->output, k == 0 ? "depth" : "normal", path, sizeof path);
        int bad = !px || rtrt_renderer_read_aov(r, aov, px) || rtrt_image_write_pfm(s->ctx, path, px, o->width, o->height, ch);
        if (bad) cli_error(o, "%s", px ? rtrt_context_last_error(s->ctx) : "out of memory");
        free(px);
        if (bad) return EXIT_RUNTIME;
    }
    return EXIT_OK;
}

static int check_output(const cli_options *o)
{
    if (cli_is_stdio(o->output)) {
        if (o->aovs) {
            cli_error(o, "--aov names its files after -o FILE; it cannot go with -o -");
            return EXIT_USAGE;
        }
        return 0;
    }
    if (!cli_has_suffix(o->output, ".png") && !cli_has_suffix(o->output, ".ppm")) {
        cli_error(o, "output '%s' must end in .png or .ppm (or be - for a PNG on standard output)", o->output);
        return EXIT_USAGE;
    }
    return 0;
}

int cmd_render(int argc, char **argv)
{
    cli_options o;
    int rc = cli_parse(argc, argv, 2, CMD_RENDER, "render", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if ((rc = check_output(&o))) return rc;
    if (o.aovs && cli_dist_ranks() > 1) {
        cli_error(&o, "--aov is not available under mpirun (a distributed frame renders no AOVs)");
        return EXIT_USAGE;
    }
    cli_setup s;
    rc = cli_setup_create(&o, &s);
    if (!rtrt_dist_agree(rc == 0)) { /* under mpirun: a rank that cannot load the input stops them all */
        if (rc == 0) cli_setup_destroy(&s);
        return rc ? rc : EXIT_RUNTIME;
    }
    o.width = s.width; /* a scene file may set the size */
    o.height = s.height;
    rtrt_renderer *r;
    if (rtrt_renderer_create(s.ctx, s.scene, o.width, o.height, &r)) {
        cli_error(&o, "%s", rtrt_context_last_error(s.ctx));
        cli_setup_destroy(&s);
        return EXIT_RUNTIME;
    }
    int passes = s.frame.spp > 0 ? s.frame.spp : 1;
    rtrt_frame_desc f = s.frame;
    f.spp = 1;
    uint64_t frame_ns = 0, rays = 0;
    if (cli_dist_ranks() > 1) {
        /* ranks: every sample in one frame (the same image: a pixel's
         * samples are summed in the same order either way) */
        f.spp = passes;
        rc = cli_dist_begin(&o, &s, r, 0);
        if (rc == 0 && cli_render_frame(r, &f)) rc = render_failed(&o, s.ctx);
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        frame_ns = st.frame_ns;
        rays = st.rays;
        f.spp = 1;
    } else {
        rc = render_passes(&o, &s, r, passes, &f, &frame_ns, &rays);
    }
    if (rc == 0 && rtrt_dist_rank() == 0) rc = write_image(&o, &s, r); /* only rank 0 has the whole image */
    if (rc == 0) rc = write_aovs(&o, &s, r, &f, passes);
    if (rc == 0 && !o.quiet && rtrt_dist_rank() == 0) {
        /* with the image on stdout, the summary goes beside it on stderr */
        int threads = rtrt_context_threads(s.ctx), ranks = cli_dist_ranks();
        char rk[32] = "";
        if (ranks > 1) snprintf(rk, sizeof rk, "%d ranks x ", ranks);
        fprintf(cli_is_stdio(o.output) ? stderr : stdout,
                "rtrt render: %dx%d, %s%d thread%s, %d spp: frame %.2f ms, %.2f Mrays/s -> %s\n", o.width, o.height,
                rk, threads, threads == 1 ? "" : "s", passes, frame_ns / 1e6 / passes,
                frame_ns ? rays / (frame_ns / 1e9) / 1e6 : 0.0, cli_is_stdio(o.output) ? "standard output" : o.output);
    }
    cli_dist_end();
    rtrt_renderer_destroy(r);
    cli_setup_destroy(&s);
    return rc;
}

/* cmd_render.c — `rtrt render`: one image, with a progress bar for long
 * renders on a terminal; what is written (formats, AOVs, `-o -`) is
 * app/output.c's; `--camera-path` animations are app/animation.c's. */
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "oneshot.h"
#include "interrupt.h"
#include "json_out.h"
#include "output.h"

/* One line for a failed frame; an interrupt is said as such. detail: the
 * animation's "frame k/N" (its earlier frames are on disk), or NULL. */
static int render_failed_in(const cli_options *o, rtrt_context *ctx, const char *detail)
{
    if (interrupt_signal()) {
        if (detail)
            cli_error(o, "interrupted by signal %d at %s; the frames before it were written, this one was not",
                      interrupt_signal(), detail);
        else
            cli_error(o, "interrupted by signal %d; no output written", interrupt_signal());
        return interrupt_exit_code();
    }
    cli_error(o, "%s", rtrt_context_last_error(ctx));
    return EXIT_RUNTIME;
}

static int render_failed(const cli_options *o, rtrt_context *ctx) { return render_failed_in(o, ctx, NULL); }

/* Renders `passes` frames of one sample each into r (the same samples as
 * --spp in one frame, and a place to report progress), the bar showing
 * base + span * the fraction done; adds up the frame times and rays. */
int render_passes(const cli_options *o, cli_setup *s, rtrt_renderer *r, int passes, rtrt_frame_desc *f,
                  uint64_t *frame_ns, uint64_t *rays, cli_progress *bar, double base, double span, const char *detail)
{
    int rc = 0;
    for (int pass = 0; pass < passes && rc == 0; pass++) {
        f->accumulate = pass > 0;
        f->aovs = pass == 0 ? o->aovs : 0;
        if (rtrt_renderer_submit(r, f)) {
            progress_end(bar); /* the message gets a line of its own */
            rc = render_failed_in(o, s->ctx, detail);
            break;
        }
        /* no bar (not a terminal, --quiet, --json): wait in finish. The poll
         * below sleeps 20 ms a look, which a 15 ms frame would pay in full;
         * a signal still stops the frame (its handler cancels the context) */
        for (; bar->on;) {
            float p = rtrt_renderer_progress(r);
            progress_update(bar, base + span * ((double)pass + p) / passes, detail);
            if (p >= 1.0f || interrupt_signal()) break;
            struct timespec ts = {0, 20000000};
            nanosleep(&ts, NULL);
        }
        if (rtrt_renderer_finish(r)) {
            progress_end(bar);
            rc = render_failed_in(o, s->ctx, detail);
            break;
        }
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        *frame_ns += st.frame_ns;
        *rays += st.rays;
    }
    if (rc == 0 && interrupt_signal()) { /* no image from a cut-short run */
        progress_end(bar);
        rc = render_failed_in(o, s->ctx, detail);
    }
    return rc;
}

/* The one-line summary: on stdout, or stderr when the image is there; --json: one object. */
static int print_summary(const cli_options *o, cli_setup *s, int passes, uint64_t frame_ns, uint64_t rays)
{
    int threads = rtrt_context_threads(s->ctx), ranks = cli_dist_ranks();
    double ms = frame_ns / 1e6 / passes, mrays = frame_ns ? rays / (frame_ns / 1e9) / 1e6 : 0.0;
    if (o->json) {
        cJSON *j = cJSON_CreateObject();
        int bad = !j;
        if (j) {
            bad |= json_put(j, "width", cJSON_CreateNumber(o->width)) | json_put(j, "height", cJSON_CreateNumber(o->height));
            bad |= json_put(j, "ranks", cJSON_CreateNumber(ranks));
            bad |= json_put(j, "threads", cJSON_CreateNumber(threads)) | json_put(j, "spp", cJSON_CreateNumber(passes));
            bad |= json_put(j, "frame_ms", json_fixed(ms, 3)) | json_put(j, "mrays_per_s", json_fixed(mrays, 3));
            bad |= json_put(j, "output", json_str(o->output));
        }
        bad = bad || json_out_print(stdout, j, 0);
        cJSON_Delete(j);
        if (bad) cli_error(o, "cannot print the JSON summary");
        return bad ? EXIT_RUNTIME : EXIT_OK;
    }
    if (o->quiet) return EXIT_OK;
    char rk[32] = "";
    if (ranks > 1) snprintf(rk, sizeof rk, "%d ranks x ", ranks);
    /* with the image on stdout, the summary goes beside it on stderr */
    fprintf(cli_is_stdio(o->output) ? stderr : stdout,
            "rtrt render: %dx%d, %s%d thread%s, %d spp: frame %.2f ms, %.2f Mrays/s -> %s\n", o->width, o->height, rk,
            threads, threads == 1 ? "" : "s", passes, ms, mrays, cli_is_stdio(o->output) ? "standard output" : o->output);
    return EXIT_OK;
}

int cmd_render(int argc, char **argv)
{
    oneshot_begin(); /* its heap on 2 MiB pages (app/oneshot.c) */
    cli_options o;
    int rc = cli_parse(argc, argv, 2, CMD_RENDER, "render", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if ((o.camera_path || o.anim_frames || o.fps > 0) && cli_dist_ranks() > 1) {
        cli_error(&o, "--camera-path is not available under mpirun (render the frames one by one)");
        return EXIT_USAGE;
    }
    if (o.camera_path || o.anim_frames || o.fps > 0) return cmd_render_animation(&o);
    if ((rc = output_check(&o, o.output))) return rc;
    if (o.json && cli_is_stdio(o.output)) {
        cli_error(&o, "--json prints on standard output: it cannot go with -o -");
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
    int passes_out = passes;
    if (cli_dist_ranks() > 1) {
        /* ranks: every sample in one frame (the same image: a pixel's
         * samples are summed in the same order either way), its AOVs with
         * it (sample 0 is in it); rank 0 keeps the whole accumulation, which
         * the 16-bit PNG and the EXR read */
        f.spp = passes;
        f.aovs = o.aovs;
        rc = cli_dist_begin(&o, &s, r, 0, 1);
        if (rc == 0 && cli_render_frame(r, &f)) rc = render_failed(&o, s.ctx);
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        frame_ns = st.frame_ns;
        rays = st.rays;
        f.spp = 1;
        passes_out = 1; /* the AOVs are that frame's: nothing to render again */
    } else {
        cli_progress bar;
        progress_start(&bar, &o, "rtrt render");
        rc = render_passes(&o, &s, r, passes, &f, &frame_ns, &rays, &bar, 0, 1, NULL);
        progress_end(&bar);
    }
    /* only rank 0 has the whole image */
    if (rc == 0 && rtrt_dist_rank() == 0) rc = output_write(&o, &s, r, &f, passes_out, o.output);
    if (rc == 0 && rtrt_dist_rank() == 0) rc = print_summary(&o, &s, passes, frame_ns, rays);
    /* one process, the image in place: the process ends here, its memory
     * taken back by the kernel whole (under the sanitizers this returns
     * and everything below is freed) */
    if (rc == EXIT_OK && cli_dist_ranks() == 1) oneshot_end(rc);
    cli_dist_end();
    rtrt_renderer_destroy(r);
    cli_setup_destroy(&s);
    return rc;
}

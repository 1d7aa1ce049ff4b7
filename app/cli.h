/* cli.h — what the rtrt commands share: the parsed command line
 * (options.h), the set-up every rendering command needs, and the commands. */
#ifndef RTRT_CLI_H
#define RTRT_CLI_H

#include <stdio.h>

#include "options.h"
#include "progress.h"
#include "rtrt.h"

/* What a command renders: context, scene (the default room, a scene file,
 * a mesh or a volume in an otherwise empty scene), the default camera. */
typedef struct cli_setup {
    rtrt_context *ctx;
    rtrt_scene *scene;
    const rtrt_volume *volume;  /* the input when it is a volume alone (the scene owns it), else NULL */
    rtrt_camera camera;
    rtrt_frame_desc frame;
    int width, height;          /* image size: the command line's, else the scene file's */
    int spp, max_depth, no_shadows; /* the scene file's render settings */
    int key_light;              /* index of the key light made from the camera (a volume or mesh alone), -1: none */
} cli_setup;

int cli_setup_create(const cli_options *o, cli_setup *s);
/* The key light a volume or mesh alone gets for camera cam (an animation
 * moves it with the camera, so each frame is the single render of its camera). */
rtrt_light cli_key_light_for(rtrt_camera cam);
void cli_setup_destroy(cli_setup *s);

/* Changes the style of every volume in the scene (a volume alone is its
 * one volume): what the command line's volume options, bench's iso sweep
 * and the viewer's keys act on. edit gets each volume and its style; 0, or
 * EXIT_RUNTIME when the library refuses a style (message printed). */
typedef void (*cli_style_edit)(rtrt_volume_style *style, const rtrt_volume *v, void *user);
int cli_setup_restyle(const cli_options *o, cli_setup *s, cli_style_edit edit, void *user);
/* The first volume's style (0), or -1 when the scene has no volume. */
int cli_setup_first_style(const cli_setup *s, rtrt_volume_style *style);
/* The background the tool gives a volume loaded alone: black behind a MIP,
 * else the plain dark grey of lone meshes and volumes. */
rtrt_vec3 cli_volume_background(int mip);

/* Under mpirun (cli_dist.c): the distributed driver beside the renderer.
 * With one rank begin does nothing and frames go to the renderer. */
typedef struct cJSON cJSON;
int cli_dist_ranks(void);
int cli_dist_begin(const cli_options *o, cli_setup *s, rtrt_renderer *r, int gather_jobs, int accumulation);
void cli_dist_end(void);
int cli_dist_threads(const cli_setup *s); /* all ranks' threads: the workers of a frame's figures */
rtrt_status cli_render_frame(rtrt_renderer *r, const rtrt_frame_desc *f);
void cli_dist_record_frame(void);
int cli_dist_worker_rank(int worker, int *thread);
int cli_dist_rank_threads(int rank);
int cli_dist_json(cJSON *j);
void cli_dist_text(void);

int cmd_render(int argc, char **argv);
/* `rtrt render --camera-path` (app/animation.c): after cli_parse. */
int cmd_render_animation(cli_options *o);
/* Renders `passes` one-sample frames of f into r (cmd_render.c), the bar
 * showing base + span * the fraction done, with detail; adds up frame times
 * and rays. 0, or the exit status of a failure (message printed). */
int render_passes(const cli_options *o, cli_setup *s, rtrt_renderer *r, int passes, rtrt_frame_desc *f,
                  uint64_t *frame_ns, uint64_t *rays, cli_progress *bar, double base, double span, const char *detail);
int cmd_bench(int argc, char **argv);
int cmd_bench_barrier(cli_options *o);
int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_plot(int argc, char **argv);
int cmd_view(int argc, char **argv);
/* The man page and the bash completion script, from the option table. */
int cmd_man(FILE *f);
int cmd_completion(FILE *f);

#endif

/* cli.h — the rtrt command line: options shared by the commands, parsing
 * with one-line errors (exit status 2), and the set-up they all need. */
#ifndef RTRT_CLI_H
#define RTRT_CLI_H

#include <stdio.h>

#include "rtrt.h"

enum { EXIT_OK = 0, EXIT_RUNTIME = 1, EXIT_USAGE = 2 };

/* Which commands take an option. */
enum { CMD_RENDER = 1, CMD_BENCH = 2, CMD_BARRIER = 4, CMD_INFO = 8, CMD_VIEW = 16 };

typedef struct cli_options {
    int command;
    const char *command_name;
    const char *input;
    const char *output;
    int width, height;
    int have_size;
    int threads;
    rtrt_schedule schedule;
    int spp, max_depth, no_shadows;
    int have_eye, have_look, have_up, have_fov;
    rtrt_vec3 eye, look, up;
    float fov;
    /* volumes */
    int have_dims;
    int dims[3];
    int have_type;
    rtrt_voxel_type type;
    float spacing[3];
    int big_endian;
    long long header_bytes;
    int iso_n;
    float iso[RTRT_MAX_ISOVALUES];
    int iso_color_n;
    rtrt_vec3 iso_color[RTRT_MAX_ISOVALUES];
    int iso_opacity_n;
    float iso_opacity[RTRT_MAX_ISOVALUES];
    int mip;
    int have_window;
    float window[2];
    int clip_enabled;
    float clip[6];
    int no_macrocells, no_bricking;
    int aovs;
    /* bench */
    int frames, warmup;
    int json;
    const char *trace, *tile_costs;
    int sweep;
    float sweep_from, sweep_to;
    int episodes;
    int quiet;
    int no_job_timing;
    int strict; /* a mesh file's unusable texture is an error, not a warning */
    /* view */
    const char *screenshot;
    int frameless;
    float blend;
    int benchmark_camera;
    int lowres;
} cli_options;

/* Parses argv[first..]; on error prints one line and returns EXIT_USAGE.
 * Returns -1 when --help was printed (exit 0). */
int cli_parse(int argc, char **argv, int first, int command, const char *name, cli_options *o);
void cli_print_help(int command, FILE *f);
/* The viewer's key and mouse bindings, one line each, NULL-terminated. */
extern const char *const cli_view_controls[];

/* What a command renders: context, scene (the default room, or a volume in
 * an otherwise empty scene), the default camera. */
typedef struct cli_setup {
    rtrt_context *ctx;
    rtrt_scene *scene;
    rtrt_volume *volume;
    uint32_t volume_id;
    rtrt_volume_style style;
    rtrt_camera camera;
    rtrt_frame_desc frame;
    int width, height;          /* image size: the command line's, else the scene file's */
    int spp, max_depth, no_shadows; /* the scene file's render settings */
} cli_setup;

int cli_setup_create(const cli_options *o, cli_setup *s);
void cli_setup_destroy(cli_setup *s);
/* Prints "rtrt CMD: message" to stderr. */
void cli_error(const cli_options *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

int cmd_render(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_bench_barrier(cli_options *o);
/* Times `episodes` barrier episodes on `threads` threads (rtrt's barrier, or
 * pthread_barrier_wait): mean and median per-episode latency in ns. */
int bench_barrier_time(int threads, int episodes, int use_pthread, double *mean, double *median, double *total_s);
int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_plot(int argc, char **argv);
int cmd_view(int argc, char **argv);

#endif

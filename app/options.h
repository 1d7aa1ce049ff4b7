/* options.h — the command line of every rtrt command: one table of options
 * (options.c), one getopt_long-style parser over it, and help texts printed
 * from the same table, so a name, a range or a default is written once.
 *
 * Accepted forms: `--opt value`, `--opt=value`, `-o value`; `--` ends the
 * options (what follows is an input file even if it starts with '-'); a
 * switch given `=value` is an error. Every error is one line naming the
 * option and the value, exit status 2 (EXIT_USAGE). */
#ifndef RTRT_APP_OPTIONS_H
#define RTRT_APP_OPTIONS_H

#include <stdio.h>

#include "rtrt.h"

enum { EXIT_OK = 0, EXIT_RUNTIME = 1, EXIT_USAGE = 2 };

/* Which commands take an option (bits, so one table row serves several). */
enum {
    CMD_RENDER = 1,
    CMD_BENCH = 2,
    CMD_BARRIER = 4, /* bench barrier */
    CMD_INFO = 8,
    CMD_VIEW = 16,
    CMD_SIMULATE = 32,
    CMD_PLOT = 64
};

/* Defaults the help texts print, and the parser starts from. */
#define CLI_DEFAULT_OUTPUT "rtrt.png"
#define CLI_DEFAULT_FRAMES 20     /* bench: timed frames */
#define CLI_DEFAULT_WARMUP 2      /* bench: untimed frames first */
#define CLI_DEFAULT_EPISODES 20000 /* bench barrier */
#define CLI_DEFAULT_BARRIER_THREADS 2
#define CLI_ROOM_FOV_DEG 55.0f    /* the built-in room's camera */
#define CLI_SIM_DEFAULT_PROCS "1,2,4,8,16,32,48,64,96,128"
#define CLI_SIM_DEFAULT_SCHEDULES "linear,static,fixed:1,fixed:4,fixed:16,fixed:64"
#define CLI_SIM_MAX_PROCS 64     /* --procs entries */
#define CLI_SIM_MAX_PROC_COUNT 4096
#define CLI_SIM_MAX_SCHEDULES 16
#define CLI_SIM_MAX_MEASURED 8
#define CLI_DEFAULT_FPS 24        /* render --camera-path */
#define CLI_MAX_ANIM_FRAMES 1000000

typedef struct cli_options {
    int command;
    const char *command_name;
    const char *input;
    const char *output; /* "-": standard output */
    int have_output;
    int width, height;
    int have_size;
    int threads;
    rtrt_schedule schedule;
    int spp, max_depth, no_shadows;
    int have_accel;
    rtrt_accel_kind accel; /* --accel, when have_accel */
    rtrt_shade_mode shade;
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
    int have_mip_step;  /* --mip-step */
    float mip_step;
    int have_window;
    float window[2];
    int clip_enabled;
    float clip[6];
    int no_macrocells, no_bricking;
    int have_origin;    /* --origin */
    float origin[3];
    int have_time;      /* --time */
    int time;
    int time_sweep;     /* bench --time-sweep */
    int aovs;
    /* render: output formats and animations */
    const char *format; /* -o -: "ppm" or "png"; NULL = ppm */
    int bit_depth;      /* 8 or 16 (PNG) */
    int exr_float;
    const char *camera_path;
    int anim_frames;    /* --frames for render; 0 = from the path */
    float fps;          /* 0 = from the path */
    /* DVR, slices, colour maps, camera (issue 14) */
    int dvr;
    const char *tf; /* --tf FILE|PRESET; NULL = ramp */
    int have_step, have_tf_shift;
    float step, tf_shift;
    int no_early_termination;
    int have_early_stop;
    float early_stop;
    int slice_axis; /* --slice: 1..3 = x, y, z; 0 none */
    float slice_frac;
    int have_slice_plane;
    rtrt_vec3 slice_plane_n;
    float slice_plane_d;
    int have_colormap;
    rtrt_colormap colormap;
    int ortho;
    int have_view;
    rtrt_view_preset view;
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
    /* simulate */
    int procs[CLI_SIM_MAX_PROCS], nprocs;
    rtrt_schedule scheds[CLI_SIM_MAX_SCHEDULES];
    int nscheds;
    int tune;
    int have_claim, have_serial, have_barrier;
    rtrt_sim_costs costs;
    int measured_p[CLI_SIM_MAX_MEASURED];
    double measured_ms[CLI_SIM_MAX_MEASURED];
    int nmeasured;
    /* plot */
    int frame; /* -1: the last */
    /* under mpirun (render, bench, view), and simulate's network model */
    rtrt_dist_desc dist;
    int sim_ranks; /* simulate --ranks: 0 or 1 = one process */
    int have_net_claim, have_net_bw;
    rtrt_net_costs net;
} cli_options;

/* Parses argv[first..] for `command` (one CMD_* bit; name is how messages
 * call it). On an error prints one line and returns EXIT_USAGE; returns -1
 * when --help was printed (exit 0), else 0. */
int cli_parse(int argc, char **argv, int first, int command, const char *name, cli_options *o);
void cli_print_help(int command, FILE *f);
/* Row i of the option table (0), or -1 past its end: what --help prints,
 * for the man page and the completion script (app/cmd_doc.c). */
typedef struct cli_option_info {
    const char *name;
    int cmds;          /* CMD_* bits */
    const char *value; /* metavar; NULL: a switch */
    const char *def;   /* default text; NULL: none */
    const char *help;
    char def_buf[128]; /* where a computed default lives */
} cli_option_info;
int cli_option_at(size_t i, cli_option_info *out);
/* Command i (a CMD_* bit) and its usage text ("rtrt render [SCENE|...] [options]\n  what it does"); -1 past the end. */
int cli_command_at(size_t i, int *command, const char **usage);
/* Prints "rtrt CMD: message" to stderr. */
void cli_error(const cli_options *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The viewer's key and mouse bindings, one line each, NULL-terminated. */
extern const char *const cli_view_controls[];
/* Whether path is "-", standard output (or input). */
int cli_is_stdio(const char *path);
/* Whether s ends with suffix, ignoring ASCII case (file extensions). */
int cli_has_suffix(const char *s, const char *suffix);

#endif

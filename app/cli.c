/* cli.c — option table, parsing and help for the rtrt commands. */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "../src/par/jobqueue.h"
#include "../src/volume/volume.h"

enum opt_id {
    O_HELP, O_OUT, O_SIZE, O_THREADS, O_SCHEDULE, O_SPP, O_DEPTH, O_NO_SHADOWS, O_EYE, O_LOOK, O_UP, O_FOV,
    O_DIMS, O_TYPE, O_SPACING, O_ENDIAN, O_HEADER, O_ISO, O_ISO_COLOR, O_ISO_OPACITY, O_MIP, O_WINDOW, O_CLIP,
    O_NO_MACROCELLS, O_NO_BRICKING, O_AOV, O_FRAMES, O_WARMUP, O_JSON, O_TRACE, O_TILE_COSTS, O_ISO_SWEEP,
    O_EPISODES, O_QUIET, O_NO_JOB_TIMING, O_SCREENSHOT, O_FRAMELESS, O_BLEND, O_BENCH_CAMERA, O_LOWRES, O_STRICT
};

#define ALL (CMD_RENDER | CMD_BENCH | CMD_VIEW)
#define VOL (CMD_RENDER | CMD_BENCH | CMD_INFO | CMD_VIEW)

typedef struct opt {
    const char *name;
    int id, cmds;
    const char *value; /* NULL: a switch */
    const char *help;
} opt;

static const opt options[] = {
    {"--help", O_HELP, ALL | CMD_BARRIER | CMD_INFO, NULL, "show this help"},
    {"-o", O_OUT, CMD_RENDER, "FILE", "output image, .png or .ppm (default rtrt.png)"},
    {"--size", O_SIZE, ALL, "WxH", "image size in pixels (default 512x512)"},
    {"--threads", O_THREADS, ALL | CMD_BARRIER, "N", "worker threads, 1..1024 (default: all cores)"},
    {"--schedule", O_SCHEDULE, ALL, "S", "linear[:ROUNDS] (default), fixed:K or static"},
    {"--spp", O_SPP, ALL, "N", "jittered samples per pixel (default 1)"},
    {"--depth", O_DEPTH, ALL, "N", "maximum reflection depth (default 4)"},
    {"--no-shadows", O_NO_SHADOWS, ALL, NULL, "skip shadow rays"},
    {"--eye", O_EYE, ALL, "X,Y,Z", "camera position"},
    {"--look", O_LOOK, ALL, "X,Y,Z", "point the camera looks at"},
    {"--up", O_UP, ALL, "X,Y,Z", "camera up direction (default 0,1,0)"},
    {"--fov", O_FOV, ALL, "DEG", "vertical field of view in degrees (default 50)"},
    {"--dims", O_DIMS, VOL, "XxYxZ", "raw volume: voxels along x, y, z (x fastest)"},
    {"--type", O_TYPE, VOL, "T", "raw volume: u8, i8, u16, i16 or f32 (default u8)"},
    {"--spacing", O_SPACING, VOL, "SX,SY,SZ", "voxel size in world units (default from the file, or 1,1,1)"},
    {"--endian", O_ENDIAN, VOL, "E", "raw volume byte order: little (default) or big"},
    {"--header", O_HEADER, VOL, "BYTES", "raw volume: bytes to skip before the voxels"},
    {"--iso", O_ISO, ALL, "V[,V...]", "isovalues to show (up to 4; default the volume's mid-range)"},
    {"--iso-color", O_ISO_COLOR, ALL, "R,G,B[/R,G,B...]", "colour of each isosurface"},
    {"--iso-opacity", O_ISO_OPACITY, ALL, "A[,A...]", "opacity of each isosurface, (0,1] (default 1)"},
    {"--mip", O_MIP, ALL, NULL, "maximum-intensity projection instead of isosurfaces"},
    {"--window", O_WINDOW, ALL, "LO,HI", "MIP values shown black and white (default the volume's range)"},
    {"--clip", O_CLIP, ALL, "X0,Y0,Z0,X1,Y1,Z1", "keep only this world-space box of the volume"},
    {"--no-macrocells", O_NO_MACROCELLS, ALL, NULL, "visit every cell along the ray (for measuring)"},
    {"--no-bricking", O_NO_BRICKING, VOL, NULL, "store voxels x-fastest instead of 4x4x4 bricks"},
    {"--aov", O_AOV, CMD_RENDER, "depth,normal", "also write float images OUT-depth.pfm / OUT-normal.pfm"},
    {"--frames", O_FRAMES, CMD_BENCH | CMD_VIEW, "N", "bench: frames to time (default 20); view: quit after N frames"},
    {"--warmup", O_WARMUP, CMD_BENCH, "N", "untimed frames first (default 2)"},
    {"--json", O_JSON, CMD_BENCH | CMD_BARRIER | CMD_INFO | CMD_VIEW, NULL, "print the figures as one JSON object"},
    {"--trace", O_TRACE, CMD_BENCH, "FILE", "write every job of every timed frame as JSON"},
    {"--tile-costs", O_TILE_COSTS, CMD_BENCH, "FILE", "write the cost of each tile rendered alone as JSON"},
    {"--iso-sweep", O_ISO_SWEEP, CMD_BENCH, "A:B", "change the isovalue every frame from A to B"},
    {"--episodes", O_EPISODES, CMD_BARRIER, "N", "barrier episodes to time (default 20000)"},
    {"--quiet", O_QUIET, CMD_RENDER, NULL, "no progress or summary lines"},
    {"--screenshot", O_SCREENSHOT, CMD_VIEW, "FILE", "write the last shown image to FILE (PNG) when quitting"},
    {"--frameless", O_FRAMELESS, CMD_VIEW, NULL, "start in frameless mode (no frame barrier)"},
    {"--blend", O_BLEND, CMD_VIEW, "A", "frameless: weight of the old pixel, [0,1) (default 0)"},
    {"--benchmark-camera", O_BENCH_CAMERA, CMD_VIEW, NULL, "replay a fixed orbit, print per-frame ms and input latency"},
    {"--lowres", O_LOWRES, CMD_VIEW, NULL, "render at half resolution while the camera moves"},
    {"--no-job-timing", O_NO_JOB_TIMING, CMD_BENCH, NULL, "skip per-job clock reads (measures the cost of tracing)"},
    {"--strict", O_STRICT, ALL | CMD_INFO, NULL, "a mesh file's unusable texture (or invalid data) is an error, not a warning"},
};

static const char *const command_usage[] = {
    [CMD_RENDER] = "rtrt render [SCENE|VOLUME] [options]\n"
                   "  Ray traces one image. With no input, the built-in room.",
    [CMD_BENCH] = "rtrt bench [SCENE|VOLUME] [options]\n"
                  "  Renders frames and prints per-frame ms (min/median/max), fps, Mrays/s,\n"
                  "  per-thread busy time and load imbalance.",
    [CMD_BARRIER] = "rtrt bench barrier [options]\n"
                    "  Times rtrt's frame barrier against pthread_barrier_wait.",
    [CMD_INFO] = "rtrt info FILE [options]\n"
                 "  Prints what a scene, mesh or volume holds: counts, bounds, materials, memory.",
    [CMD_VIEW] = "rtrt view [SCENE|VOLUME] [options]\n"
                 "  Opens a window and ray traces every frame live (SDL2). Press h or F1 for the controls.",
};

const char *const cli_view_controls[] = {
    "left drag          orbit around the centre",
    "right drag, wheel  zoom",
    "middle drag, shift+left drag  pan",
    "W A S D  Q E       fly forward/left/back/right, down/up",
    "+ - (= and keypad), ctrl+wheel  isovalue up/down (shift: finer)",
    "m                  MIP / isosurface",
    "x                  shadows on/off",
    "f                  frameless mode on/off",
    "c                  next schedule (linear, static, fixed:4)",
    "[ ]                one thread less / more",
    "b                  half resolution while moving",
    "p                  screenshot (rtrt-screenshot-N.png)",
    "r                  reset the view",
    "h, F1              this help",
    "Esc, close         quit",
    NULL};

void cli_print_help(int command, FILE *f)
{
    fprintf(f, "usage: %s\n\noptions:\n", command_usage[command]);
    for (size_t i = 0; i < sizeof options / sizeof options[0]; i++) {
        const opt *p = &options[i];
        if (!(p->cmds & command)) continue;
        char left[64];
        snprintf(left, sizeof left, "%s%s%s", p->name, p->value ? " " : "", p->value ? p->value : "");
        fprintf(f, "  %-30s %s\n", left, p->help);
    }
    if (command == CMD_VIEW) {
        fprintf(f, "\ncontrols:\n");
        for (int i = 0; cli_view_controls[i]; i++) fprintf(f, "  %s\n", cli_view_controls[i]);
    }
    if (command & (CMD_RENDER | CMD_BENCH | CMD_VIEW))
        fprintf(f, "\nVOLUME is .nrrd/.nhdr, .nii/.nii.gz, or a raw file with --dims and --type.\n"
                   "Exit status: 0 success, 1 failure (bad file, I/O), 2 bad command line.\n");
}

void cli_error(const cli_options *o, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "rtrt %s: ", o->command_name);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static int parse_int(const char *s, long lo, long hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < lo || v > hi) return -1;
    *out = (int)v;
    return 0;
}

static int parse_float(const char *s, float *out)
{
    char *end;
    errno = 0;
    float v = strtof(s, &end);
    if (end == s || errno || !isfinite(v)) return -1;
    *out = v;
    return (int)(end - s);
}

/* Comma-separated floats, exactly n of them unless max_n > 0 (then 1..max_n). */
static int parse_floats(const char *s, float *out, int n, int max_n, char sep)
{
    int count = 0, limit = max_n > 0 ? max_n : n;
    for (;;) {
        if (count == limit) return -1;
        int used = parse_float(s, &out[count]);
        if (used < 0) return -1;
        count++;
        s += used;
        if (*s == '\0') break;
        if (*s != sep) return -1;
        s++;
    }
    if (max_n > 0) return count;
    return count == n ? count : -1;
}

static int parse_vec(const char *s, rtrt_vec3 *v)
{
    float f[3];
    if (parse_floats(s, f, 3, 0, ',') < 0) return -1;
    *v = (rtrt_vec3){f[0], f[1], f[2]};
    return 0;
}

static int parse_dims(const char *s, int *d, int n, int lo, int hi)
{
    for (int i = 0; i < n; i++) {
        char *end;
        errno = 0;
        long v = strtol(s, &end, 10);
        if (end == s || errno || v < lo || v > hi) return -1;
        d[i] = (int)v;
        s = end;
        if (i < n - 1) {
            if (*s != 'x' && *s != 'X') return -1;
            s++;
        }
    }
    return *s ? -1 : 0;
}

int cli_parse(int argc, char **argv, int first, int command, const char *name, cli_options *o)
{
    memset(o, 0, sizeof *o);
    o->command = command;
    o->command_name = name;
    o->output = "rtrt.png";
    o->width = o->height = 512;
    o->schedule = (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0};
    o->frames = 20;
    o->warmup = 2;
    o->episodes = 20000;
    if (command == CMD_VIEW) o->frames = 0;
    o->type = RTRT_VOXEL_U8;
    for (int i = first; i < argc; i++) {
        const char *a = argv[i];
        if (a[0] != '-' || strcmp(a, "-") == 0) {
            if (o->input) {
                cli_error(o, "unexpected argument '%s' (one input file at most; see --help)", a);
                return EXIT_USAGE;
            }
            o->input = a;
            continue;
        }
        const opt *p = NULL;
        for (size_t k = 0; k < sizeof options / sizeof options[0]; k++)
            if (strcmp(options[k].name, a) == 0 && (options[k].cmds & command)) p = &options[k];
        if (!p) {
            cli_error(o, "unknown option '%s' (see rtrt %s --help)", a, name);
            return EXIT_USAGE;
        }
        const char *v = NULL;
        if (p->value) {
            if (i + 1 >= argc) {
                cli_error(o, "option %s needs a value (%s)", a, p->value);
                return EXIT_USAGE;
            }
            v = argv[++i];
        }
        int bad = 0;
        switch ((enum opt_id)p->id) {
        case O_HELP: cli_print_help(command, stdout); return -1;
        case O_OUT: o->output = v; break;
        case O_SIZE: {
            int d[2];
            bad = parse_dims(v, d, 2, 1, 32768);
            o->width = d[0];
            o->height = d[1];
            o->have_size = 1;
            break;
        }
        case O_THREADS: bad = parse_int(v, 1, 1024, &o->threads); break;
        case O_SCHEDULE: bad = rtrt_schedule_parse(v, &o->schedule); break;
        case O_SPP: bad = parse_int(v, 1, 65536, &o->spp); break;
        case O_DEPTH: bad = parse_int(v, 1, 64, &o->max_depth); break;
        case O_NO_SHADOWS: o->no_shadows = 1; break;
        case O_EYE: bad = parse_vec(v, &o->eye), o->have_eye = 1; break;
        case O_LOOK: bad = parse_vec(v, &o->look), o->have_look = 1; break;
        case O_UP: bad = parse_vec(v, &o->up), o->have_up = 1; break;
        case O_FOV: {
            int used = parse_float(v, &o->fov);
            bad = used < 0 || v[used] || !(o->fov > 0 && o->fov < 180);
            o->have_fov = 1;
            break;
        }
        case O_DIMS: bad = parse_dims(v, o->dims, 3, 2, 65536), o->have_dims = 1; break;
        case O_TYPE: bad = rtrt_voxel_type_parse(v, &o->type), o->have_type = 1; break;
        case O_SPACING:
            bad = parse_floats(v, o->spacing, 3, 0, ',') < 0 || !(o->spacing[0] > 0 && o->spacing[1] > 0 && o->spacing[2] > 0);
            break;
        case O_ENDIAN:
            if (strcmp(v, "little") == 0)
                o->big_endian = 0;
            else if (strcmp(v, "big") == 0)
                o->big_endian = 1;
            else
                bad = 1;
            break;
        case O_HEADER: {
            char *end;
            errno = 0;
            o->header_bytes = strtoll(v, &end, 10);
            bad = end == v || *end || errno || o->header_bytes < 0;
            break;
        }
        case O_ISO: bad = (o->iso_n = parse_floats(v, o->iso, 0, RTRT_MAX_ISOVALUES, ',')) < 0; break;
        case O_ISO_COLOR: {
            o->iso_color_n = 0;
            char buf[256];
            snprintf(buf, sizeof buf, "%s", v);
            for (char *save = NULL, *tok = strtok_r(buf, "/", &save); tok && !bad; tok = strtok_r(NULL, "/", &save)) {
                if (o->iso_color_n == RTRT_MAX_ISOVALUES) {
                    bad = 1;
                    break;
                }
                bad = parse_vec(tok, &o->iso_color[o->iso_color_n++]);
            }
            bad |= o->iso_color_n == 0;
            break;
        }
        case O_ISO_OPACITY:
            bad = (o->iso_opacity_n = parse_floats(v, o->iso_opacity, 0, RTRT_MAX_ISOVALUES, ',')) < 0;
            for (int k = 0; !bad && k < o->iso_opacity_n; k++) bad = !(o->iso_opacity[k] > 0 && o->iso_opacity[k] <= 1);
            break;
        case O_MIP: o->mip = 1; break;
        case O_WINDOW:
            bad = parse_floats(v, o->window, 2, 0, ',') < 0 || !(o->window[1] > o->window[0]);
            o->have_window = 1;
            break;
        case O_CLIP:
            bad = parse_floats(v, o->clip, 6, 0, ',') < 0 || !(o->clip[0] < o->clip[3] && o->clip[1] < o->clip[4] && o->clip[2] < o->clip[5]);
            o->clip_enabled = 1;
            break;
        case O_NO_MACROCELLS: o->no_macrocells = 1; break;
        case O_NO_BRICKING: o->no_bricking = 1; break;
        case O_AOV: {
            char buf[64];
            snprintf(buf, sizeof buf, "%s", v);
            for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
                if (strcmp(tok, "depth") == 0)
                    o->aovs |= RTRT_AOV_DEPTH;
                else if (strcmp(tok, "normal") == 0)
                    o->aovs |= RTRT_AOV_NORMAL;
                else
                    bad = 1;
            }
            bad |= o->aovs == 0;
            break;
        }
        case O_FRAMES: bad = parse_int(v, 1, 1000000, &o->frames); break;
        case O_WARMUP: bad = parse_int(v, 0, 1000000, &o->warmup); break;
        case O_JSON: o->json = 1; break;
        case O_TRACE: o->trace = v; break;
        case O_TILE_COSTS: o->tile_costs = v; break;
        case O_ISO_SWEEP: {
            float f[2];
            bad = parse_floats(v, f, 2, 0, ':') < 0;
            o->sweep = 1;
            o->sweep_from = f[0];
            o->sweep_to = f[1];
            break;
        }
        case O_EPISODES: bad = parse_int(v, 1, 100000000, &o->episodes); break;
        case O_QUIET: o->quiet = 1; break;
        case O_NO_JOB_TIMING: o->no_job_timing = 1; break;
        case O_SCREENSHOT: o->screenshot = v; break;
        case O_FRAMELESS: o->frameless = 1; break;
        case O_BLEND: {
            int used = parse_float(v, &o->blend);
            bad = used < 0 || v[used] || !(o->blend >= 0 && o->blend < 1);
            break;
        }
        case O_BENCH_CAMERA: o->benchmark_camera = 1; break;
        case O_LOWRES: o->lowres = 1; break;
        case O_STRICT: o->strict = 1; break;
        }
        if (bad) {
            cli_error(o, "invalid value '%s' for %s (expected %s)", v, a, p->value);
            return EXIT_USAGE;
        }
    }
    if (o->input && (strcmp(o->input, "-") == 0)) {
        cli_error(o, "reading from standard input is not supported");
        return EXIT_USAGE;
    }
    if ((o->have_type || o->header_bytes || o->big_endian) && !o->have_dims) {
        cli_error(o, "--type, --endian and --header describe a raw volume and need --dims");
        return EXIT_USAGE;
    }
    if (o->have_dims && !o->input) {
        cli_error(o, "--dims needs a raw volume file");
        return EXIT_USAGE;
    }
    if (o->iso_n && o->mip) {
        cli_error(o, "--iso and --mip exclude each other");
        return EXIT_USAGE;
    }
    return 0;
}

/* options.c — the one option table of the rtrt commands, the parser that
 * reads argv against it, and the help texts printed from it. */
#include "options.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define XSTR_(x) #x
#define XSTR(x) XSTR_(x)

#define FRAME_CMDS (CMD_RENDER | CMD_BENCH | CMD_VIEW) /* commands that render frames */
#define VOL_CMDS (FRAME_CMDS | CMD_INFO)               /* commands that read a volume file */
#define ALL_CMDS (VOL_CMDS | CMD_BARRIER | CMD_SIMULATE | CMD_PLOT)
#define SIDE XSTR(RTRT_DEFAULT_IMAGE_SIDE)

/* X(id, name, commands, value metavar (NULL: a switch), default text (NULL:
 * none, or off for a switch), help). One name may have several rows for
 * different commands (-o is an image, a JSON file or a chart). Help lists
 * the rows of a command in this order. */
#define CLI_OPTION_LIST(X)                                                                                          \
    X(O_HELP, "--help", ALL_CMDS, NULL, NULL, "show this help")                                                      \
    X(O_OUT, "-o", CMD_RENDER, "FILE", CLI_DEFAULT_OUTPUT,                                                           \
      "output image: .png, .ppm or .exr (linear); - writes a PPM to standard output; with --camera-path a "       \
      "frame pattern (frames/f-%04d.png) or .mp4 (through ffmpeg)")                                                \
    X(O_SIM_OUT, "-o", CMD_SIMULATE, "FILE", NULL, "write the curves as JSON for rtrt plot; - to standard output")   \
    X(O_PLOT_OUT, "-o", CMD_PLOT, "OUT", NULL, "OUT.png or OUT.svg (needed); - writes the SVG to standard output")    \
    X(O_SIZE, "--size", FRAME_CMDS, "WxH", "the scene file's, else " SIDE "x" SIDE, "image size in pixels")        \
    X(O_THREADS, "--threads", FRAME_CMDS, "N", "all online cores", "worker threads, 1.." XSTR(RTRT_MAX_THREADS))     \
    X(O_BARRIER_THREADS, "--threads", CMD_BARRIER, "N", XSTR(CLI_DEFAULT_BARRIER_THREADS),                          \
      "threads meeting at the barrier, 2.." XSTR(RTRT_MAX_THREADS))                                                 \
    X(O_SCHEDULE, "--schedule", FRAME_CMDS, "S", "linear", "linear[:ROUNDS], fixed:K or static")                     \
    X(O_SPP, "--spp", FRAME_CMDS, "N", "the scene file's, else " XSTR(RTRT_DEFAULT_SPP),                            \
      "jittered samples per pixel, 1.." XSTR(RTRT_MAX_SPP))                                                          \
    X(O_DEPTH, "--depth", FRAME_CMDS, "N", "the scene file's, else " XSTR(RTRT_DEFAULT_MAX_DEPTH),                  \
      "maximum reflection depth, 1.." XSTR(RTRT_MAX_DEPTH))                                                          \
    X(O_NO_SHADOWS, "--no-shadows", FRAME_CMDS, NULL, NULL, "skip shadow rays")                                      \
    X(O_ACCEL, "--accel", FRAME_CMDS | CMD_INFO, "A", "the scene file's, else bvh",                                 \
      "acceleration structure: bvh (rtrt's own) or embree (when built with Embree 3)")                             \
    X(O_SHADE, "--shade", FRAME_CMDS, "MODE", "full",                                                               \
      "full, or eyelight: primary rays only, grey |cos| of normal and ray (as Embree's viewer)")                   \
    X(O_EYE, "--eye", FRAME_CMDS, "X,Y,Z", "the input's camera", "camera position")                                 \
    X(O_LOOK, "--look", FRAME_CMDS, "X,Y,Z", "the input's camera", "point the camera looks at")                     \
    X(O_UP, "--up", FRAME_CMDS, "X,Y,Z", "the input's camera", "camera up direction")                               \
    X(O_FOV, "--fov", FRAME_CMDS, "DEG", NULL /* computed: fov_default */, "vertical field of view in degrees")      \
    X(O_DIMS, "--dims", VOL_CMDS, "XxYxZ", NULL, "raw volume: voxels along x, y, z (x fastest)")                    \
    X(O_TYPE, "--type", VOL_CMDS, "T", "u8", "raw volume: u8, i8, u16, i16, i32, u32, f32 or f64")                                  \
    X(O_SPACING, "--spacing", VOL_CMDS, "SX,SY,SZ", "1,1,1", "raw volume: voxel size in world units")                \
    X(O_ENDIAN, "--endian", VOL_CMDS, "E", "little", "raw volume byte order: little or big")                        \
    X(O_HEADER, "--header", VOL_CMDS, "BYTES", "0", "raw volume: bytes to skip before the voxels")                  \
    X(O_ISO, "--iso", VOL_CMDS, "V[,V...]", "one a fifth of the way up the value range",                           \
      "isovalues to show, up to " XSTR(RTRT_MAX_ISOVALUES))                                                          \
    X(O_ISO_COLOR, "--iso-color", VOL_CMDS, "R,G,B[/R,G,B...]", "skin, bone, red, blue", "colour of each isosurface") \
    X(O_ISO_OPACITY, "--iso-opacity", VOL_CMDS, "A[,A...]", "1", "opacity of each isosurface, (0,1]")              \
    X(O_MIP, "--mip", VOL_CMDS, NULL, NULL, "maximum-intensity projection instead of isosurfaces")                  \
    X(O_WINDOW, "--window", VOL_CMDS, "LO,HI", "the bottom 5 % of the value range black, the top white",           \
      "MIP values shown black and white")                                                                            \
    X(O_CLIP, "--clip", VOL_CMDS, "X0,Y0,Z0,X1,Y1,Z1", NULL, "keep only this world-space box of the volume")       \
    X(O_MIP_STEP, "--mip-step", VOL_CMDS, "S", "0: the exact maximum",                                              \
      "MIP: the largest trilinear sample every S voxels (0.01..1e6), never above the exact value; on the MRI at S = 1 "  \
      "6-8x the speed of 72f8d25 (the exact MIP about 2.2x in CPU time), mean error 1.5 grey levels (max 28)")                  \
    X(O_NO_MACROCELLS, "--no-macrocells", VOL_CMDS, NULL, NULL, "visit every cell along the ray (for measuring)")  \
    X(O_NO_BRICKING, "--no-bricking", VOL_CMDS, NULL, NULL, "store voxels x-fastest instead of 4x4x4 bricks")       \
    X(O_AOV, "--aov", CMD_RENDER, "depth,normal", NULL,                                                             \
      "also write float images OUT-depth.pfm / OUT-normal.pfm (with -o OUT.exr: layers depth.Z, normal.XYZ)")     \
    /* output formats and animations (app/output.c, app/animation.c) */                                             \
    X(O_FORMAT, "--format", CMD_RENDER, "F", "ppm", "with -o -: the image format on standard output, ppm or png")   \
    X(O_BIT_DEPTH, "--bit-depth", CMD_RENDER, "N", "8",                                                             \
      "bits a PNG channel: 8, or 16 (sRGB from the linear float samples, not from the 8-bit image)")              \
    X(O_EXR_FLOAT, "--exr-float", CMD_RENDER, NULL, NULL, "EXR colour and normals as 32-bit float, not half")       \
    X(O_CAMERA_PATH, "--camera-path", CMD_RENDER, "FILE", NULL,                                                     \
      "render an animation along the key frames of FILE (JSON: time, eye, look, up, fov, iso, step)")            \
    X(O_ANIM_FRAMES, "--frames", CMD_RENDER, "N", "the path's \"frames\", else its duration x fps + 1",            \
      "animation: frames, spread evenly from the first key frame to the last")                                    \
    X(O_FPS, "--fps", CMD_RENDER, "F", "the path's \"fps\", else " XSTR(CLI_DEFAULT_FPS),                           \
      "animation: frames per second (frame count from the duration; the MP4's rate)")                             \
    /* direct volume rendering, slices, colour maps, orthographic and preset views (issue 14) */             \
    X(O_DVR, "--dvr", VOL_CMDS, NULL, NULL, "direct volume rendering through the transfer function (--tf)")         \
    X(O_TF, "--tf", VOL_CMDS, "FILE|PRESET", "ramp",                                                                \
      "transfer function: a ParaView colour-map JSON file, or ct-bone, ct-muscle, mr-default, ramp")               \
    X(O_STEP, "--step", VOL_CMDS, "S", "half the smallest voxel spacing", "DVR sample distance in world units")     \
    X(O_TF_SHIFT, "--tf-shift", VOL_CMDS, "V", "0", "read the transfer function at value - V (moves the opacity ramp)") \
    X(O_NO_EARLY_STOP, "--no-early-termination", VOL_CMDS, NULL, NULL, "DVR: march every ray to its end (for measuring)") \
    X(O_EARLY_STOP, "--early-stop", VOL_CMDS, "A", "when no pixel can change by more than one level",                \
      "DVR: stop a ray at accumulated opacity A (0,1] (VTK's fixed-point caster: 0.99222)")                         \
    X(O_SLICE, "--slice", VOL_CMDS, "AXIS=F", NULL,                                                                 \
      "show the slice x, y or z at fraction F (0..1) of the volume's box, e.g. z=0.5")                              \
    X(O_SLICE_PLANE, "--slice-plane", VOL_CMDS, "NX,NY,NZ,D", NULL,                                                 \
      "show the oblique slice {p : n.p = D} (world space)")                                                         \
    X(O_COLORMAP, "--colormap", VOL_CMDS, "MAP", "grey", "MIP and slices: grey, viridis, inferno or coolwarm")       \
    X(O_ORTHO, "--ortho", FRAME_CMDS, NULL, NULL, "orthographic camera (parallel rays)")                          \
    X(O_VIEW_PRESET, "--view", FRAME_CMDS, "V", NULL,                                                               \
      "frame the input from axial (along -z), coronal (-y) or sagittal (-x)")                                       \
    /* true orientation and time series (volumes with a matrix and time steps) */                                  \
    X(O_ORIGIN, "--origin", VOL_CMDS, "X,Y,Z", "the file's, else 0,0,0",                                            \
      "world position of voxel (0,0,0) (raw volumes; for a file it replaces the file's translation)")              \
    X(O_TIME, "--time", VOL_CMDS, "T", "0", "time step of a 4-D series to show, 0..steps-1")                        \
    X(O_TIME_SWEEP, "--time-sweep", CMD_BENCH, NULL, NULL, "show the next time step every frame; report each step's cost") \
    X(O_FRAMES, "--frames", CMD_BENCH, "N", XSTR(CLI_DEFAULT_FRAMES), "frames to time")                             \
    X(O_VIEW_FRAMES, "--frames", CMD_VIEW, "N", "until the window is closed", "quit after N frames")             \
    X(O_WARMUP, "--warmup", CMD_BENCH, "N", XSTR(CLI_DEFAULT_WARMUP), "untimed frames first")                       \
    X(O_JSON, "--json", CMD_RENDER | CMD_BENCH | CMD_BARRIER | CMD_INFO | CMD_VIEW | CMD_SIMULATE, NULL, NULL,     \
      "print the figures as one JSON object")                                                                        \
    X(O_TRACE, "--trace", CMD_BENCH, "FILE", NULL, "write every job of every timed frame as JSON")                  \
    X(O_TILE_COSTS, "--tile-costs", CMD_BENCH, "FILE", NULL, "write the cost of each tile rendered alone as JSON")   \
    X(O_ISO_SWEEP, "--iso-sweep", CMD_BENCH, "A:B", NULL, "change the first isovalue every frame from A to B")     \
    X(O_EPISODES, "--episodes", CMD_BARRIER, "N", XSTR(CLI_DEFAULT_EPISODES), "barrier episodes to time")           \
    X(O_QUIET, "--quiet", CMD_RENDER, NULL, NULL, "no progress bar or summary line")                                    \
    X(O_SCREENSHOT, "--screenshot", CMD_VIEW, "FILE", NULL, "write the last shown image to FILE (PNG) when quitting") \
    X(O_FRAMELESS, "--frameless", CMD_VIEW, NULL, NULL, "start in frameless mode (no frame barrier)")               \
    X(O_BLEND, "--blend", CMD_VIEW, "A", "0", "frameless: weight of the old pixel, [0,1)")                          \
    X(O_BENCH_CAMERA, "--benchmark-camera", CMD_VIEW, NULL, NULL,                                                    \
      "replay a fixed orbit, print per-frame ms and input latency")                                                  \
    X(O_LOWRES, "--lowres", CMD_VIEW, NULL, NULL, "render at half resolution while the camera moves")               \
    X(O_NO_JOB_TIMING, "--no-job-timing", CMD_BENCH, NULL, NULL, "skip per-job clock reads (measures the cost of tracing)") \
    X(O_STRICT, "--strict", VOL_CMDS, NULL, NULL, "a mesh file's unusable texture (or invalid data) is an error, not a warning") \
    X(O_PROCS, "--procs", CMD_SIMULATE, "P[,P...]", CLI_SIM_DEFAULT_PROCS,                                          \
      "processor counts, 1.." XSTR(CLI_SIM_MAX_PROC_COUNT) ", up to " XSTR(CLI_SIM_MAX_PROCS))                      \
    X(O_SIM_SCHEDULES, "--schedule", CMD_SIMULATE, "S[,S...]", CLI_SIM_DEFAULT_SCHEDULES,                          \
      "schedules, up to " XSTR(CLI_SIM_MAX_SCHEDULES))                                                               \
    X(O_TUNE, "--tune", CMD_SIMULATE, NULL, NULL, "also choose the linear schedule's rounds per P")                 \
    X(O_CLAIM_NS, "--claim-ns", CMD_SIMULATE, "X", "measured here", "cost of one job claim, ns")                    \
    X(O_SERIAL_NS, "--serial-ns", CMD_SIMULATE, "X", "measured here",                                               \
      "interval between claims the shared counter can serve, ns")                                                    \
    X(O_BARRIER_NS, "--barrier-ns", CMD_SIMULATE, "X", "measured here, 2 threads", "barrier cost per processor, ns") \
    X(O_MEASURED, "--measured", CMD_SIMULATE, "P:MS[,P:MS...]", NULL,                                               \
      "measured frame times to compare the prediction with, up to " XSTR(CLI_SIM_MAX_MEASURED))                     \
    X(O_FRAME, "--frame", CMD_PLOT, "N", "the last", "trace: the frame to draw")                                  \
    X(O_DIST_QUEUE, "--dist-queue", FRAME_CMDS | CMD_SIMULATE, "Q", "two-level", "under mpirun: two-level (batches) or flat claims") \
    X(O_DIST_BATCH, "--dist-batch", FRAME_CMDS | CMD_SIMULATE, "N", "the rank's threads", "under mpirun: jobs one two-level claim takes") \
    X(O_DIST_BARRIER, "--dist-barrier", FRAME_CMDS, "B", "mpi", "under mpirun: frame barrier, mpi or rma")          \
    X(O_RANKS, "--ranks", CMD_SIMULATE, "N", "1", "MPI ranks: each P is N ranks x P/N threads")                   \
    X(O_NET_CLAIM_NS, "--net-claim-ns", CMD_SIMULATE, "X", "measured under mpirun -np 2",                            \
      "with --ranks: remote claim (fetch-and-op round trip), ns")                                                   \
    X(O_NET_BW, "--net-bytes-per-ns", CMD_SIMULATE, "X", "measured under mpirun -np 2",                             \
      "with --ranks: put bandwidth into rank 0, bytes/ns (= GB/s)")

enum opt_id {
#define CLI_OPTION_ENUM_(id, name, cmds, value, def, help) id,
    CLI_OPTION_LIST(CLI_OPTION_ENUM_)
#undef CLI_OPTION_ENUM_
};

typedef struct opt {
    enum opt_id id;
    const char *name;
    int cmds;
    const char *value; /* NULL: a switch */
    const char *def;
    const char *help;
} opt;

static const opt options[] = {
#define CLI_OPTION_ROW_(id, name, cmds, value, def, help) {id, name, cmds, value, def, help},
    CLI_OPTION_LIST(CLI_OPTION_ROW_)
#undef CLI_OPTION_ROW_
};

#define OPTION_COUNT (sizeof options / sizeof options[0])

/* ---- help ---- */

static const struct {
    int command;
    const char *usage;
} command_usage[] = {
    {CMD_RENDER, "rtrt render [SCENE|MESH|VOLUME] [options]\n"
                 "  Ray traces one image, or with --camera-path an animation. With no input, the built-in room.\n"
                 "  On a terminal, a progress bar for jobs over a second."},
    {CMD_BENCH, "rtrt bench [SCENE|MESH|VOLUME] [options]\n"
                "  Renders frames and prints per-frame ms (min/median/max), fps, Mrays/s,\n"
                "  per-thread busy time and load imbalance."},
    {CMD_BARRIER, "rtrt bench barrier [options]\n"
                  "  Times rtrt's frame barrier against pthread_barrier_wait."},
    {CMD_INFO, "rtrt info FILE [options]\n"
               "  Prints what a scene, mesh or volume holds: counts, bounds, materials, memory,\n"
               "  and how each volume is shown (with the volume options applied)."},
    {CMD_VIEW, "rtrt view [SCENE|MESH|VOLUME] [options]\n"
               "  Opens a window and ray traces every frame live (SDL2). Press h or F1 for the controls."},
    {CMD_SIMULATE, "rtrt simulate COSTS.json [options]\n"
                   "  Replays per-tile costs (from rtrt bench --tile-costs) through each schedule on P\n"
                   "  virtual processors and prints predicted frame time, speedup and efficiency."},
    {CMD_PLOT, "rtrt plot FILE -o OUT.png|OUT.svg [options]\n"
               "  A trace (rtrt bench --trace) becomes a Gantt chart of one frame's jobs per worker;\n"
               "  a scaling file (rtrt simulate -o) becomes speedup curves. The trace is checked\n"
               "  first: every tile exactly once per frame, no overlapping jobs."},
};

const char *const cli_view_controls[] = {
    "left drag          orbit around the centre",
    "right drag, wheel  zoom",
    "middle drag, shift+left drag  pan",
    "W A S D  Q E       fly forward/left/back/right, down/up",
    "+ - (= and keypad), ctrl+wheel  isovalue up/down, every volume (shift: finer)",
    "m                  next volume mode: isosurface, MIP, DVR, slice (every volume)",
    "j k                DVR: opacity ramp down / up; slice: plane back / forward (shift: finer)",
    "o                  orthographic / perspective camera",
    ", .                previous / next time step of a 4-D series (wraps)",
    "space              play / pause the time series (about 10 steps a second)",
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

/* The field of view has no single default: it is the camera's. The two
 * numbers are the ones setup.c frames with. */
static const char *fov_default(char *buf, size_t size)
{
    snprintf(buf, size, "the scene file's camera, else %g framing the input; the built-in room %g",
             (double)RTRT_DEFAULT_FOV_DEG, (double)CLI_ROOM_FOV_DEG);
    return buf;
}

void cli_print_help(int command, FILE *f)
{
    for (size_t i = 0; i < sizeof command_usage / sizeof command_usage[0]; i++)
        if (command_usage[i].command == command) fprintf(f, "usage: %s\n\noptions:\n", command_usage[i].usage);
    for (size_t i = 0; i < OPTION_COUNT; i++) {
        const opt *p = &options[i];
        if (!(p->cmds & command)) continue;
        char left[64], buf[128];
        snprintf(left, sizeof left, "%s%s%s", p->name, p->value ? " " : "", p->value ? p->value : "");
        const char *def = p->id == O_FOV ? fov_default(buf, sizeof buf) : p->def;
        fprintf(f, "  %-30s %s%s%s%s\n", left, p->help, def ? " (default: " : "", def ? def : "", def ? ")" : "");
    }
    if (command == CMD_VIEW) {
        fprintf(f, "\ncontrols:\n");
        for (int i = 0; cli_view_controls[i]; i++) fprintf(f, "  %s\n", cli_view_controls[i]);
    }
    if (command & VOL_CMDS)
        fprintf(f, "\nVOLUME is .nrrd/.nhdr, .nii/.nii.gz, or a raw file with --dims and --type.\n"
                   "--iso, --iso-color, --iso-opacity, --mip, --mip-step, --window, --clip, --no-macrocells, --dvr, --tf,\n"
                   "--step, --tf-shift, --slice, --slice-plane and --colormap act on every volume, a scene file's too; where they say nothing, a scene file's volumes keep\n"
                   "what the file says. Options may be given as --opt value or --opt=value; -- ends them.\n");
    else
        fputc('\n', f);
    fprintf(f, "Exit status: 0 success, 1 failure (bad file, I/O), 2 bad command line.\n");
}

/* ---- the table for the other texts made from it (app/cmd_doc.c: the man
 * page and the bash completion) ---- */

int cli_option_at(size_t i, cli_option_info *out)
{
    if (i >= OPTION_COUNT) return -1;
    const opt *p = &options[i];
    *out = (cli_option_info){p->name, p->cmds, p->value, p->def, p->help, {0}};
    if (p->id == O_FOV) out->def = fov_default(out->def_buf, sizeof out->def_buf);
    return 0;
}

int cli_command_at(size_t i, int *command, const char **usage)
{
    if (i >= sizeof command_usage / sizeof command_usage[0]) return -1;
    *command = command_usage[i].command;
    *usage = command_usage[i].usage;
    return 0;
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

int cli_is_stdio(const char *path) { return path && strcmp(path, "-") == 0; }

int cli_has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

/* ---- values ---- */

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

/* One float and nothing after it, in (lo, hi) or [lo, hi) when lo_closed. */
static int parse_float_in(const char *s, float lo, int lo_closed, float hi, float *out)
{
    int used = parse_float(s, out);
    return used < 0 || s[used] || !((lo_closed ? *out >= lo : *out > lo) && *out < hi) ? -1 : 0;
}

/* sep-separated floats, exactly n of them unless max_n > 0 (then 1..max_n). */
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

/* A list value, split at sep by strtok_r into a private copy (empty items
 * are skipped); item() gets each with the index so far, -1 refuses. A list
 * longer than the copy is refused whole, never cut short. */
typedef int (*item_fn)(cli_options *o, const char *item, int index);

static int parse_list(cli_options *o, const char *v, const char *sep, item_fn item, int *count)
{
    char buf[512];
    if (strlen(v) >= sizeof buf) return -1;
    snprintf(buf, sizeof buf, "%s", v);
    int n = 0;
    for (char *save = NULL, *tok = strtok_r(buf, sep, &save); tok; tok = strtok_r(NULL, sep, &save))
        if (item(o, tok, n++)) return -1;
    *count = n;
    return n ? 0 : -1;
}

static int iso_color_item(cli_options *o, const char *t, int i)
{
    return i >= RTRT_MAX_ISOVALUES || parse_vec(t, &o->iso_color[i]);
}

static int aov_item(cli_options *o, const char *t, int i)
{
    (void)i;
    if (strcmp(t, "depth") == 0)
        o->aovs |= RTRT_AOV_DEPTH;
    else if (strcmp(t, "normal") == 0)
        o->aovs |= RTRT_AOV_NORMAL;
    else
        return -1;
    return 0;
}

static int procs_item(cli_options *o, const char *t, int i)
{
    return i >= CLI_SIM_MAX_PROCS || parse_int(t, 1, CLI_SIM_MAX_PROC_COUNT, &o->procs[i]);
}

static int schedule_item(cli_options *o, const char *t, int i)
{
    return i >= CLI_SIM_MAX_SCHEDULES || rtrt_schedule_parse(t, &o->scheds[i]) != RTRT_OK;
}

/* P:MS, a processor count and a finite positive frame time, nothing after. */
static int measured_item(cli_options *o, const char *t, int i)
{
    int p, used = 0;
    double ms;
    if (i >= CLI_SIM_MAX_MEASURED || sscanf(t, "%d:%lf%n", &p, &ms, &used) != 2 || t[used] || p < 1 ||
        p > CLI_SIM_MAX_PROC_COUNT || !isfinite(ms) || !(ms > 0))
        return -1;
    o->measured_p[i] = p;
    o->measured_ms[i] = ms;
    return 0;
}

/* A model cost in ns: finite, 0 .. 1e9. */
static int parse_cost(const char *v, double *out)
{
    char *end;
    errno = 0;
    double x = strtod(v, &end);
    if (end == v || *end || errno || !(x >= 0) || x > 1e9) return -1;
    *out = x;
    return 0;
}

/* What an option's value does to o: 0, or -1 for a value it refuses. The
 * options fall in three groups, one switch each (outputs and the frame;
 * volumes; the other commands' own); a switch returns 1 for another's ids. */
static int set_frame_option(cli_options *o, enum opt_id id, const char *v)
{
    switch (id) {
    case O_OUT:
    case O_SIM_OUT:
    case O_PLOT_OUT: o->output = v, o->have_output = 1; return 0;
    case O_SIZE: {
        int d[2];
        o->have_size = 1;
        if (parse_dims(v, d, 2, 1, RTRT_MAX_IMAGE_SIDE)) return -1;
        o->width = d[0];
        o->height = d[1];
        return 0;
    }
    case O_THREADS: return parse_int(v, 1, RTRT_MAX_THREADS, &o->threads);
    case O_BARRIER_THREADS: return parse_int(v, 2, RTRT_MAX_THREADS, &o->threads);
    case O_SCHEDULE: return rtrt_schedule_parse(v, &o->schedule) ? -1 : 0;
    case O_DIST_QUEUE: return rtrt_dist_queue_parse(v, &o->dist.queue);
    case O_DIST_BATCH: return parse_int(v, 1, 1000000, &o->dist.batch);
    case O_DIST_BARRIER: return rtrt_dist_barrier_parse(v, &o->dist.barrier);
    case O_RANKS: return parse_int(v, 1, CLI_SIM_MAX_PROC_COUNT, &o->sim_ranks);
    case O_NET_CLAIM_NS: o->have_net_claim = 1; return parse_cost(v, &o->net.claim_ns);
    case O_NET_BW: o->have_net_bw = 1; return parse_cost(v, &o->net.bytes_per_ns) || !(o->net.bytes_per_ns > 0) ? -1 : 0;
    case O_SPP: return parse_int(v, 1, RTRT_MAX_SPP, &o->spp);
    case O_DEPTH: return parse_int(v, 1, RTRT_MAX_DEPTH, &o->max_depth);
    case O_NO_SHADOWS: o->no_shadows = 1; return 0;
    case O_ACCEL: o->have_accel = 1; return rtrt_accel_parse(v, &o->accel) ? -1 : 0;
    case O_SHADE: return rtrt_shade_mode_parse(v, &o->shade) ? -1 : 0;
    case O_EYE: o->have_eye = 1; return parse_vec(v, &o->eye);
    case O_LOOK: o->have_look = 1; return parse_vec(v, &o->look);
    case O_UP: o->have_up = 1; return parse_vec(v, &o->up);
    case O_FOV: o->have_fov = 1; return parse_float_in(v, 0, 0, 180, &o->fov);
    case O_AOV: o->aovs = 0; return parse_list(o, v, ",", aov_item, &(int){0});
    case O_FORMAT: o->format = v; return strcmp(v, "ppm") == 0 || strcmp(v, "png") == 0 ? 0 : -1;
    case O_BIT_DEPTH: return parse_int(v, 8, 16, &o->bit_depth) || (o->bit_depth != 8 && o->bit_depth != 16) ? -1 : 0;
    case O_EXR_FLOAT: o->exr_float = 1; return 0;
    case O_CAMERA_PATH: o->camera_path = v; return 0;
    case O_ANIM_FRAMES: return parse_int(v, 1, CLI_MAX_ANIM_FRAMES, &o->anim_frames);
    case O_FPS: return parse_float_in(v, 0, 0, 1000, &o->fps);
    case O_ORTHO: o->ortho = 1; return 0;
    case O_VIEW_PRESET: o->have_view = 1; return rtrt_view_preset_parse(v, &o->view) ? -1 : 0;
    default: return 1;
    }
}

static int set_volume_option(cli_options *o, enum opt_id id, const char *v)
{
    switch (id) {
    case O_DIMS: o->have_dims = 1; return parse_dims(v, o->dims, 3, RTRT_MIN_VOLUME_SIDE, RTRT_MAX_VOLUME_SIDE);
    case O_TYPE: o->have_type = 1; return rtrt_voxel_type_parse(v, &o->type) ? -1 : 0;
    case O_SPACING:
        return parse_floats(v, o->spacing, 3, 0, ',') < 0 || !(o->spacing[0] > 0 && o->spacing[1] > 0 && o->spacing[2] > 0)
                   ? -1 : 0;
    case O_ENDIAN:
        o->big_endian = strcmp(v, "big") == 0;
        return o->big_endian || strcmp(v, "little") == 0 ? 0 : -1;
    case O_HEADER: {
        char *end;
        errno = 0;
        o->header_bytes = strtoll(v, &end, 10);
        return end == v || *end || errno || o->header_bytes < 0 ? -1 : 0;
    }
    case O_ISO: return (o->iso_n = parse_floats(v, o->iso, 0, RTRT_MAX_ISOVALUES, ',')) < 0 ? -1 : 0;
    case O_ISO_COLOR: return parse_list(o, v, "/", iso_color_item, &o->iso_color_n);
    case O_ISO_OPACITY:
        if ((o->iso_opacity_n = parse_floats(v, o->iso_opacity, 0, RTRT_MAX_ISOVALUES, ',')) < 0) return -1;
        for (int k = 0; k < o->iso_opacity_n; k++)
            if (!(o->iso_opacity[k] > 0 && o->iso_opacity[k] <= 1)) return -1;
        return 0;
    case O_MIP: o->mip = 1; return 0;
    case O_WINDOW: o->have_window = 1; return parse_floats(v, o->window, 2, 0, ',') < 0 || !(o->window[1] > o->window[0]) ? -1 : 0;
    case O_CLIP:
        o->clip_enabled = 1;
        return parse_floats(v, o->clip, 6, 0, ',') < 0 ||
                       !(o->clip[0] < o->clip[3] && o->clip[1] < o->clip[4] && o->clip[2] < o->clip[5])
                   ? -1 : 0;
    case O_NO_MACROCELLS: o->no_macrocells = 1; return 0;
    case O_MIP_STEP:
        o->have_mip_step = 1;
        return parse_float_in(v, 0, 1, 1.000001e6f, &o->mip_step) || (o->mip_step > 0.0f && o->mip_step < 0.01f) ? -1 : 0;
    case O_NO_BRICKING: o->no_bricking = 1; return 0;
    case O_ORIGIN: o->have_origin = 1; return parse_floats(v, o->origin, 3, 0, ',') < 0 ? -1 : 0;
    case O_TIME: o->have_time = 1; return parse_int(v, 0, RTRT_MAX_TIME_STEPS - 1, &o->time);
    case O_TIME_SWEEP: o->time_sweep = 1; return 0;
    case O_STRICT: o->strict = 1; return 0;
    case O_DVR: o->dvr = 1; return 0;
    case O_TF: o->tf = v; return *v ? 0 : -1;
    case O_STEP: o->have_step = 1; return parse_float_in(v, 0, 0, 1e30f, &o->step);
    case O_TF_SHIFT: o->have_tf_shift = 1; return parse_float_in(v, -1e30f, 0, 1e30f, &o->tf_shift);
    case O_NO_EARLY_STOP: o->no_early_termination = 1; return 0;
    case O_EARLY_STOP: o->have_early_stop = 1; return parse_float_in(v, 0, 0, 1.000001f, &o->early_stop);
    case O_SLICE: {
        const char *axes = "xyz";
        if (!v[0] || !strchr(axes, v[0]) || v[1] != '=') return -1;
        o->slice_axis = (int)(strchr(axes, v[0]) - axes) + 1;
        return parse_float_in(v + 2, -1e-6f, 0, 1.000001f, &o->slice_frac);
    }
    case O_SLICE_PLANE: {
        float p[4];
        if (parse_floats(v, p, 4, 0, ',') < 0 || !(p[0] != 0 || p[1] != 0 || p[2] != 0)) return -1;
        o->slice_axis = 0;
        o->have_slice_plane = 1;
        o->slice_plane_n = (rtrt_vec3){p[0], p[1], p[2]};
        o->slice_plane_d = p[3];
        return 0;
    }
    case O_COLORMAP: o->have_colormap = 1; return rtrt_colormap_parse(v, &o->colormap) ? -1 : 0;
    default: return 1;
    }
}

static int set_tool_option(cli_options *o, enum opt_id id, const char *v)
{
    switch (id) {
    case O_FRAMES: return parse_int(v, 1, 1000000, &o->frames);
    case O_VIEW_FRAMES: return parse_int(v, 1, 1000000, &o->frames);
    case O_WARMUP: return parse_int(v, 0, 1000000, &o->warmup);
    case O_JSON: o->json = 1; return 0;
    case O_TRACE: o->trace = v; return 0;
    case O_TILE_COSTS: o->tile_costs = v; return 0;
    case O_ISO_SWEEP: {
        float f[2];
        o->sweep = 1;
        if (parse_floats(v, f, 2, 0, ':') < 0) return -1;
        o->sweep_from = f[0];
        o->sweep_to = f[1];
        return 0;
    }
    case O_EPISODES: return parse_int(v, 1, 100000000, &o->episodes);
    case O_QUIET: o->quiet = 1; return 0;
    case O_NO_JOB_TIMING: o->no_job_timing = 1; return 0;
    case O_SCREENSHOT: o->screenshot = v; return 0;
    case O_FRAMELESS: o->frameless = 1; return 0;
    case O_BLEND: return parse_float_in(v, 0, 1, 1, &o->blend);
    case O_BENCH_CAMERA: o->benchmark_camera = 1; return 0;
    case O_LOWRES: o->lowres = 1; return 0;
    case O_PROCS: return parse_list(o, v, ",", procs_item, &o->nprocs);
    case O_SIM_SCHEDULES: return parse_list(o, v, ",", schedule_item, &o->nscheds);
    case O_TUNE: o->tune = 1; return 0;
    case O_CLAIM_NS: o->have_claim = 1; return parse_cost(v, &o->costs.claim_ns);
    case O_SERIAL_NS: o->have_serial = 1; return parse_cost(v, &o->costs.serial_ns);
    case O_BARRIER_NS: o->have_barrier = 1; return parse_cost(v, &o->costs.barrier_per_proc_ns);
    case O_MEASURED: return parse_list(o, v, ",", measured_item, &o->nmeasured);
    case O_FRAME: return parse_int(v, 0, 1000000, &o->frame);
    default: return 1;
    }
}

static int set_option(cli_options *o, enum opt_id id, const char *v)
{
    int r = set_frame_option(o, id, v);
    if (r == 1) r = set_volume_option(o, id, v);
    if (r == 1) r = set_tool_option(o, id, v);
    return r;
}

/* ---- parsing ---- */

static void set_defaults(int command, const char *name, cli_options *o)
{
    memset(o, 0, sizeof *o);
    o->command = command;
    o->command_name = name;
    o->output = command == CMD_RENDER ? CLI_DEFAULT_OUTPUT : NULL;
    o->width = o->height = RTRT_DEFAULT_IMAGE_SIDE;
    o->schedule = (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0};
    o->frames = command == CMD_VIEW ? 0 : CLI_DEFAULT_FRAMES;
    o->warmup = CLI_DEFAULT_WARMUP;
    o->episodes = CLI_DEFAULT_EPISODES;
    o->type = RTRT_VOXEL_U8;
    o->frame = -1;
    o->bit_depth = 8;
    /* the help's default lists, read by the same code as a given value */
    parse_list(o, CLI_SIM_DEFAULT_PROCS, ",", procs_item, &o->nprocs);
    parse_list(o, CLI_SIM_DEFAULT_SCHEDULES, ",", schedule_item, &o->nscheds);
}

static const opt *find_option(const char *name, size_t len, int command)
{
    for (size_t k = 0; k < OPTION_COUNT; k++)
        if ((options[k].cmds & command) && strlen(options[k].name) == len && strncmp(options[k].name, name, len) == 0)
            return &options[k];
    return NULL;
}

/* argv[*i] is an option: finds its row and its value (after '=' in a long
 * option, else the next argument, which *i then steps over). */
static int take_option(cli_options *o, int argc, char **argv, int *i, const opt **row, const char **value)
{
    const char *a = argv[*i];
    const char *eq = a[1] == '-' ? strchr(a, '=') : NULL;
    size_t len = eq ? (size_t)(eq - a) : strlen(a);
    const opt *p = find_option(a, len, o->command);
    if (!p) {
        cli_error(o, "unknown option '%.*s' (see rtrt %s --help)", (int)len, a, o->command_name);
        return EXIT_USAGE;
    }
    *row = p;
    *value = NULL;
    if (!p->value) {
        if (eq) {
            cli_error(o, "option %s takes no value (given '%s')", p->name, a);
            return EXIT_USAGE;
        }
        return 0;
    }
    if (eq) {
        *value = eq + 1;
    } else if (*i + 1 < argc) {
        *value = argv[++*i];
    } else {
        cli_error(o, "option %s needs a value (%s)", p->name, p->value);
        return EXIT_USAGE;
    }
    return 0;
}

/* Combinations no single option can refuse. */
static int check_combinations(cli_options *o)
{
    if (o->input && cli_is_stdio(o->input)) {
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
    int modes = (o->iso_n > 0) + o->mip + o->dvr + (o->slice_axis > 0 || o->have_slice_plane);
    if (modes > 1) {
        cli_error(o, "--iso, --mip, --dvr and --slice/--slice-plane exclude each other");
        return EXIT_USAGE;
    }
    return 0;
}

int cli_parse(int argc, char **argv, int first, int command, const char *name, cli_options *o)
{
    set_defaults(command, name, o);
    int options_end = 0;
    for (int i = first; i < argc; i++) {
        const char *a = argv[i];
        if (!options_end && strcmp(a, "--") == 0) {
            options_end = 1;
            continue;
        }
        if (options_end || a[0] != '-' || a[1] == '\0') {
            if (o->input) {
                cli_error(o, "unexpected argument '%s' (one input file at most; see --help)", a);
                return EXIT_USAGE;
            }
            o->input = a;
            continue;
        }
        const opt *p;
        const char *v;
        int rc = take_option(o, argc, argv, &i, &p, &v);
        if (rc) return rc;
        if (p->id == O_HELP) {
            cli_print_help(command, stdout);
            return -1;
        }
        if (set_option(o, p->id, v)) {
            cli_error(o, "invalid value '%s' for %s (expected %s)", v, p->name, p->value);
            return EXIT_USAGE;
        }
    }
    return check_combinations(o);
}

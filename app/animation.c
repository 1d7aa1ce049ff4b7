/* animation.c — `rtrt render SCENE --camera-path path.json -o OUT`: key
 * frames of a camera (and an isovalue) read from a JSON file, interpolated
 * to N frames, each rendered exactly as a single `rtrt render` with that
 * camera would render it, and written as numbered images (-o
 * frames/f-%04d.png, each through a temporary file + rename) or piped as
 * PPM into ffmpeg for an MP4 (-o anim.mp4).
 *
 * The path file:
 *   {"fps": 24, "frames": 48, "interpolation": "catmull-rom",
 *    "keys": [{"time": 0, "eye": [x, y, z], "look": [x, y, z], "up": [0, 1, 0], "fov": 40, "iso": 80,
 *              "step": 0},
 *             {"time": 2, "eye": [...]}, ...]}
 * Every key has "time" (seconds) or "frame" (a frame number at fps), rising
 * strictly. A key that leaves out eye, look, up, fov, iso or step keeps the
 * previous key's; the first key's come from the input's camera (what `rtrt
 * render` would show, --eye and friends included) and its first volume's
 * isovalue and time step. "step" is the time step of a 4-D series (every
 * volume shows it: `--time` per frame), interpolated linearly and rounded
 * to the nearest step. Positions (eye, look) follow a Catmull-Rom spline through the
 * keys, parametrized by time (tangents from the neighbours' differences,
 * so uneven key spacing does not overshoot): "interpolation": "linear"
 * makes them straight. up, fov and iso are always linear. The frames are
 * spread evenly from the first key's time to the last's, both included:
 * --frames N, else the file's "frames", else duration x fps + 1.
 *
 * A light made from the camera (the key light of a volume or mesh alone)
 * moves with it, so frame k is byte for byte the single render of frame
 * k's camera: `--json` prints those cameras, in digits that read back as
 * the same floats. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "interrupt.h"
#include "json_file.h"
#include "json_out.h"
#include "output.h"

#define ANIM_MAX_KEYS 100000

typedef struct anim_key {
    double time;
    int have_eye, have_look, have_up, have_fov, have_iso, have_step;
    rtrt_vec3 eye, look, up;
    float fov, iso;
    double step; /* a series' time step (whole) */
} anim_key;

typedef struct anim_path {
    anim_key *keys;
    int count;
    int frames; /* 0: not given */
    double fps; /* 0: not given */
    int linear;
    int have_iso;  /* some key sets the isovalue */
    int have_step; /* some key sets the time step */
} anim_path;

/* ---- the path file ---- */

static int vec_of(const cJSON *v, rtrt_vec3 *out)
{
    float f[3];
    int n = 0;
    if (!cJSON_IsArray(v)) return -1;
    for (const cJSON *e = v->child; e; e = e->next) {
        if (n == 3 || !cJSON_IsNumber(e) || !isfinite(e->valuedouble) || fabs(e->valuedouble) > 1e30) return -1;
        f[n++] = (float)e->valuedouble;
    }
    if (n != 3) return -1;
    *out = (rtrt_vec3){f[0], f[1], f[2]};
    return 0;
}

static int known(const char *key, const char *const *names)
{
    for (int i = 0; names[i]; i++)
        if (strcmp(key, names[i]) == 0) return 1;
    return 0;
}

/* One key frame: 0, or -1 with "key frame N (keys[i]): why" in err. */
static int read_key(const cJSON *k, int i, double fps, anim_key *out, char *err, int esz)
{
    static const char *const names[] = {"time", "frame", "eye", "look", "up", "fov", "iso", "step", NULL};
    char what[64];
    snprintf(what, sizeof what, "key frame %d (keys[%d])", i + 1, i);
    memset(out, 0, sizeof *out);
    if (!cJSON_IsObject(k)) {
        snprintf(err, (size_t)esz, "%s: must be an object", what);
        return -1;
    }
    for (const cJSON *m = k->child; m; m = m->next)
        if (!m->string || !known(m->string, names)) {
            snprintf(err, (size_t)esz, "%s: unknown key \"%s\" (known: time, frame, eye, look, up, fov, iso, step)", what,
                     m->string ? m->string : "");
            return -1;
        }
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(k, "time"), *fr = cJSON_GetObjectItemCaseSensitive(k, "frame");
    double x;
    char sub[96];
    if ((t != NULL) == (fr != NULL)) {
        snprintf(err, (size_t)esz, "%s: needs \"time\" (seconds) or \"frame\" (a frame number), one of them", what);
        return -1;
    }
    snprintf(sub, sizeof sub, "%s: \"%s\"", what, t ? "time" : "frame");
    if (json_number_in(t ? t : fr, sub, 0, 1e7, fr != NULL, &x, err, esz)) return -1;
    out->time = t ? x : x / fps;
    static const char *const vecs[] = {"eye", "look", "up"};
    rtrt_vec3 *dst[] = {&out->eye, &out->look, &out->up};
    int *have[] = {&out->have_eye, &out->have_look, &out->have_up};
    for (int v = 0; v < 3; v++) {
        const cJSON *e = cJSON_GetObjectItemCaseSensitive(k, vecs[v]);
        if (!e) continue;
        if (vec_of(e, dst[v])) {
            snprintf(err, (size_t)esz, "%s: \"%s\" must be an array of 3 finite numbers", what, vecs[v]);
            return -1;
        }
        *have[v] = 1;
    }
    const cJSON *f = cJSON_GetObjectItemCaseSensitive(k, "fov");
    if (f) {
        snprintf(sub, sizeof sub, "%s: \"fov\"", what);
        if (json_number_in(f, sub, 0, 180, 0, &x, err, esz)) return -1;
        if (!(x > 0 && x < 180)) {
            snprintf(err, (size_t)esz, "%s: \"fov\" must be in (0, 180) degrees", what);
            return -1;
        }
        out->fov = (float)x, out->have_fov = 1;
    }
    const cJSON *iso = cJSON_GetObjectItemCaseSensitive(k, "iso");
    if (iso) {
        snprintf(sub, sizeof sub, "%s: \"iso\"", what);
        if (json_number_in(iso, sub, -1e30, 1e30, 0, &x, err, esz)) return -1;
        out->iso = (float)x, out->have_iso = 1;
    }
    const cJSON *step = cJSON_GetObjectItemCaseSensitive(k, "step");
    if (step) {
        snprintf(sub, sizeof sub, "%s: \"step\"", what);
        if (json_number_in(step, sub, 0, RTRT_MAX_TIME_STEPS - 1, 1, &x, err, esz)) return -1;
        out->step = x, out->have_step = 1;
    }
    return 0;
}

/* fps_override: --fps (0: none), the rate "frame" keys are read at when given. */
static int path_load(const char *file, double fps_override, anim_path *p, char *err, int esz)
{
    static const char *const names[] = {"keys", "fps", "frames", "interpolation", NULL};
    char why[512];
    memset(p, 0, sizeof *p);
    cJSON *j = json_file_load(file, err, esz); /* syntax errors: file:line */
    if (!j) return -1;
    int rc = -1;
    why[0] = '\0';
    const cJSON *keys = cJSON_GetObjectItemCaseSensitive(j, "keys");
    const cJSON *fps = cJSON_GetObjectItemCaseSensitive(j, "fps"), *frames = cJSON_GetObjectItemCaseSensitive(j, "frames");
    const cJSON *interp = cJSON_GetObjectItemCaseSensitive(j, "interpolation");
    double x;
    if (!cJSON_IsObject(j)) {
        snprintf(why, sizeof why, "must be a JSON object with \"keys\"");
        goto done;
    }
    for (const cJSON *m = j->child; m; m = m->next)
        if (!m->string || !known(m->string, names)) {
            snprintf(why, sizeof why, "unknown key \"%s\" (known: keys, fps, frames, interpolation)",
                     m->string ? m->string : "");
            goto done;
        }
    if (fps) {
        if (json_number_in(fps, "\"fps\"", 0, 1000, 0, &x, why, sizeof why)) goto done;
        if (!(x > 0)) {
            snprintf(why, sizeof why, "\"fps\" must be above 0");
            goto done;
        }
        p->fps = x;
    }
    if (frames) {
        if (json_number_in(frames, "\"frames\"", 1, CLI_MAX_ANIM_FRAMES, 1, &x, why, sizeof why)) goto done;
        p->frames = (int)x;
    }
    if (interp) {
        int cr = cJSON_IsString(interp) && strcmp(interp->valuestring, "catmull-rom") == 0;
        p->linear = cJSON_IsString(interp) && strcmp(interp->valuestring, "linear") == 0;
        if (!cr && !p->linear) {
            snprintf(why, sizeof why, "\"interpolation\" must be \"catmull-rom\" or \"linear\"");
            goto done;
        }
    }
    int n = cJSON_IsArray(keys) ? cJSON_GetArraySize(keys) : 0;
    if (n < 1 || n > ANIM_MAX_KEYS) {
        snprintf(why, sizeof why, "\"keys\" must be an array of 1 to %d key frames", ANIM_MAX_KEYS);
        goto done;
    }
    p->keys = calloc((size_t)n, sizeof *p->keys);
    if (!p->keys) {
        snprintf(why, sizeof why, "out of memory");
        goto done;
    }
    double rate = fps_override > 0 ? fps_override : p->fps > 0 ? p->fps : CLI_DEFAULT_FPS;
    for (const cJSON *k = keys->child; k; k = k->next, p->count++) {
        anim_key *key = &p->keys[p->count];
        if (read_key(k, p->count, rate, key, why, sizeof why)) goto done;
        if (p->count > 0 && !(key->time > key[-1].time)) {
            snprintf(why, sizeof why, "key frame %d (keys[%d]): its time %g is not after the previous key's %g",
                     p->count + 1, p->count, key->time, key[-1].time);
            goto done;
        }
        p->have_iso |= key->have_iso;
        p->have_step |= key->have_step;
    }
    rc = 0;
done:
    if (rc && why[0]) snprintf(err, (size_t)esz, "%s: %s", file, why);
    cJSON_Delete(j);
    return rc;
}

/* Each key's missing values from the key before it; the first key's from
 * the input's camera and isovalue. */
static void path_resolve(anim_path *p, rtrt_camera cam, float iso, int step)
{
    for (int i = 0; i < p->count; i++) {
        anim_key *k = &p->keys[i];
        const anim_key *prev = i ? k - 1 : NULL;
        if (!k->have_eye) k->eye = prev ? prev->eye : cam.eye;
        if (!k->have_look) k->look = prev ? prev->look : cam.look;
        if (!k->have_up) k->up = prev ? prev->up : cam.up;
        if (!k->have_fov) k->fov = prev ? prev->fov : cam.fov_deg;
        if (!k->have_iso) k->iso = prev ? prev->iso : iso;
        if (!k->have_step) k->step = prev ? prev->step : step;
    }
}

/* ---- interpolation ---- */

static double lerp(double a, double b, double u) { return a + (b - a) * u; }

/* Component c (0..2) of a key's eye (which 0) or look (which 1). */
static double comp(const anim_key *k, int which, int c)
{
    const rtrt_vec3 *v = which ? &k->look : &k->eye;
    return c == 0 ? v->x : c == 1 ? v->y : v->z;
}

/* Velocity (per second) at key i: the neighbours' difference over their
 * time span (one-sided at the ends) — Catmull-Rom for even key spacing. */
static double tangent(const anim_path *p, int i, int which, int c)
{
    int a = i > 0 ? i - 1 : i, b = i + 1 < p->count ? i + 1 : i;
    if (a == b) return 0;
    return (comp(&p->keys[b], which, c) - comp(&p->keys[a], which, c)) / (p->keys[b].time - p->keys[a].time);
}

static float spline(const anim_path *p, int i, double u, int which, int c)
{
    const anim_key *k0 = &p->keys[i], *k1 = &p->keys[i + 1];
    double p0 = comp(k0, which, c), p1 = comp(k1, which, c);
    if (p->linear) return (float)lerp(p0, p1, u);
    double h = k1->time - k0->time, u2 = u * u, u3 = u2 * u;
    double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
    return (float)(h00 * p0 + h10 * h * tangent(p, i, which, c) + h01 * p1 + h11 * h * tangent(p, i + 1, which, c));
}

/* The camera, isovalue and time step at time t (within the keys' span). */
static void path_at(const anim_path *p, double t, rtrt_camera *cam, float *iso, int *step)
{
    int i = 0;
    while (i + 2 < p->count && t >= p->keys[i + 1].time) i++;
    if (p->count == 1 || t <= p->keys[0].time) {
        const anim_key *k = &p->keys[t <= p->keys[0].time ? 0 : p->count - 1];
        *cam = (rtrt_camera){k->eye, k->look, k->up, k->fov};
        *iso = k->iso;
        *step = (int)k->step;
        return;
    }
    const anim_key *k0 = &p->keys[i], *k1 = &p->keys[i + 1];
    double u = (t - k0->time) / (k1->time - k0->time);
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    rtrt_vec3 e, l;
    float *ev = &e.x, *lv = &l.x;
    for (int c = 0; c < 3; c++) {
        ev[c] = spline(p, i, u, 0, c);
        lv[c] = spline(p, i, u, 1, c);
    }
    rtrt_vec3 up = {(float)lerp(k0->up.x, k1->up.x, u), (float)lerp(k0->up.y, k1->up.y, u),
                    (float)lerp(k0->up.z, k1->up.z, u)};
    *cam = (rtrt_camera){e, l, up, (float)lerp(k0->fov, k1->fov, u)};
    *iso = (float)lerp(k0->iso, k1->iso, u);
    *step = (int)floor(lerp(k0->step, k1->step, u) + 0.5);
}

/* A camera that can frame: eye apart from look, up not along the view. */
static int camera_ok(const rtrt_camera *c)
{
    double d[3] = {c->look.x - c->eye.x, c->look.y - c->eye.y, c->look.z - c->eye.z};
    double u[3] = {c->up.x, c->up.y, c->up.z};
    double x[3] = {d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]};
    double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    double xl = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    return dl > 0 && ul > 0 && xl > 1e-6 * dl * ul;
}

/* ---- outputs: a frame pattern, or ffmpeg ---- */

/* "frames/f-%04d.png": the text before and after its one %d (flags: 0 and
 * a width), written here rather than handed to printf as a format. */
typedef struct frame_pattern {
    char head[4096], tail[256];
    int width, zero;
} frame_pattern;

static int pattern_parse(const char *s, frame_pattern *fp)
{
    memset(fp, 0, sizeof *fp);
    int conversions = 0;
    size_t hn = 0, tn = 0;
    for (const char *c = s; *c; c++) {
        char ch = *c;
        if (*c == '%') {
            if (c[1] == '%') {
                c++;
            } else {
                const char *q = c + 1;
                int zero = *q == '0', width = 0;
                while (*q >= '0' && *q <= '9' && width < 100) width = width * 10 + (*q++ - '0');
                if (*q != 'd' || width > 32 || conversions++) return -1;
                fp->zero = zero, fp->width = width;
                c = q;
                continue;
            }
        }
        if (conversions ? tn + 1 >= sizeof fp->tail : hn + 1 >= sizeof fp->head) return -1;
        if (conversions)
            fp->tail[tn++] = ch;
        else
            fp->head[hn++] = ch;
    }
    return conversions == 1 ? 0 : -1;
}

static void pattern_name(const frame_pattern *fp, int k, char *buf, size_t size)
{
    snprintf(buf, size, fp->zero ? "%s%0*d%s" : "%s%*d%s", fp->head, fp->width, k, fp->tail);
}

/* Whether `name` is an executable file in a directory of $PATH. */
static int on_path(const char *name)
{
    const char *path = getenv("PATH");
    char dir[4096], full[4096 + 64];
    while (path && *path) {
        size_t n = strcspn(path, ":");
        snprintf(dir, sizeof dir, "%.*s", (int)(n < sizeof dir ? n : sizeof dir - 1), path);
        snprintf(full, sizeof full, "%s/%s", n ? dir : ".", name);
        if (access(full, X_OK) == 0) return 1;
        path += n + (path[n] == ':');
    }
    return 0;
}

typedef struct encoder {
    pid_t pid;
    int fd; /* the pipe into ffmpeg's standard input */
    char tmp[4096];
    void (*old_pipe)(int);
} encoder;

/* ffmpeg reading PPM frames from a pipe, writing an H.264 MP4 (even sides:
 * yuv420p needs them, so an odd side is padded by one) to out.tmp-PID. */
static int encoder_start(const cli_options *o, const char *out, double fps, encoder *e)
{
    snprintf(e->tmp, sizeof e->tmp, "%s.tmp-%ld", out, (long)getpid());
    char rate[32];
    snprintf(rate, sizeof rate, "%.6g", fps);
    int fds[2];
    if (pipe(fds) != 0) {
        cli_error(o, "cannot make a pipe for ffmpeg: %s", strerror(errno));
        return EXIT_RUNTIME;
    }
    char *argv[] = {"ffmpeg", "-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-f", "image2pipe",
                    "-framerate", rate, "-c:v", "ppm", "-i", "pipe:0", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                    "-c:v", "libx264", "-pix_fmt", "yuv420p", "-r", rate, "-f", "mp4", e->tmp, NULL};
    /* a dying ffmpeg must be an error of the write, not a SIGPIPE death */
    e->old_pipe = signal(SIGPIPE, SIG_IGN);
    e->pid = fork();
    if (e->pid == 0) {
        dup2(fds[0], STDIN_FILENO);
        close(fds[0]);
        close(fds[1]);
        execvp("ffmpeg", argv);
        _exit(127);
    }
    close(fds[0]);
    if (e->pid < 0) {
        close(fds[1]);
        signal(SIGPIPE, e->old_pipe);
        cli_error(o, "cannot start ffmpeg: %s", strerror(errno));
        return EXIT_RUNTIME;
    }
    e->fd = fds[1];
    return EXIT_OK;
}

/* Closes the pipe and waits for ffmpeg; with ok, its exit status 0 puts the
 * file in place. */
static int encoder_finish(const cli_options *o, const char *out, encoder *e, int ok)
{
    close(e->fd);
    int status = 0;
    pid_t w;
    while ((w = waitpid(e->pid, &status, 0)) < 0 && errno == EINTR) {
    }
    signal(SIGPIPE, e->old_pipe);
    int good = w == e->pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (ok && good && rename(e->tmp, out) == 0) return EXIT_OK;
    remove(e->tmp);
    if (!ok) return EXIT_RUNTIME; /* the failure was reported already */
    if (!good)
        cli_error(o, "%s: ffmpeg %s %d", out, WIFSIGNALED(status) ? "was killed by signal" : "exited with status",
                  WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status));
    else
        cli_error(o, "%s: cannot rename into place: %s", out, strerror(errno));
    return EXIT_RUNTIME;
}

/* ---- the command ---- */

static void set_first_iso(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    (void)v;
    st->iso[0] = *(const float *)user;
}

static void set_time_step(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    (void)v;
    st->time = *(const int *)user;
}

static cJSON *json_vec(rtrt_vec3 v)
{
    cJSON *a = cJSON_CreateArray();
    if (a && (json_push(a, json_sig(v.x, 9)) | json_push(a, json_sig(v.y, 9)) | json_push(a, json_sig(v.z, 9)))) {
        cJSON_Delete(a);
        return NULL;
    }
    return a;
}

/* One frame's record for --json: index, time, file, camera (9 significant
 * digits: they read back as the same floats) and isovalue. */
static cJSON *frame_json(int k, double t, const char *name, const rtrt_camera *c, int have_iso, float iso, int have_step,
                         int step)
{
    cJSON *f = cJSON_CreateObject();
    if (!f) return NULL;
    int bad = json_put(f, "index", cJSON_CreateNumber(k)) | json_put(f, "time", json_sig(t, 9));
    if (name) bad |= json_put(f, "output", json_str(name));
    bad |= json_put(f, "eye", json_vec(c->eye)) | json_put(f, "look", json_vec(c->look)) | json_put(f, "up", json_vec(c->up));
    bad |= json_put(f, "fov", json_sig(c->fov_deg, 9));
    if (have_iso) bad |= json_put(f, "iso", json_sig(iso, 9));
    if (have_step) bad |= json_put(f, "step", cJSON_CreateNumber(step));
    if (bad) {
        cJSON_Delete(f);
        return NULL;
    }
    return f;
}

/* The command line's side of an animation, before anything is loaded. */
static int check_animation(const cli_options *o, int mp4, frame_pattern *fp)
{
    if (!o->camera_path) {
        cli_error(o, "--frames and --fps go with --camera-path");
        return EXIT_USAGE;
    }
    if (cli_is_stdio(o->output)) {
        cli_error(o, "--camera-path writes many frames: -o is a pattern with %%d (frames/frame-%%04d.png) or an .mp4, not -");
        return EXIT_USAGE;
    }
    if (mp4) {
        if (o->aovs || o->bit_depth != 8 || o->exr_float || o->format) {
            cli_error(o, "-o %s: an MP4 is 8-bit colour: --aov, --bit-depth 16, --exr-float and --format go with frame "
                         "files (-o frames/frame-%%04d.png or .exr)",
                      o->output);
            return EXIT_USAGE;
        }
        if (!on_path("ffmpeg")) {
            cli_error(o, "-o %s: ffmpeg is not on PATH (Debian: ffmpeg); or write frames: -o frames/frame-%%04d.png",
                      o->output);
            return EXIT_RUNTIME;
        }
        return 0;
    }
    if (pattern_parse(o->output, fp)) {
        cli_error(o, "-o %s: with --camera-path, -o is a frame pattern with one %%d (frames/frame-%%04d.png) or an .mp4",
                  o->output);
        return EXIT_USAGE;
    }
    return output_check(o, o->output);
}

static int print_anim_summary(const cli_options *o, cli_setup *s, int n, int passes, double fps, uint64_t frame_ns,
                              cJSON *frames)
{
    int threads = rtrt_context_threads(s->ctx);
    double ms = frame_ns / 1e6 / ((double)passes * n);
    if (!o->json) {
        if (!o->quiet)
            printf("rtrt render: %d frame%s of %dx%d, %d thread%s, %d spp: frame %.2f ms -> %s\n", n, n == 1 ? "" : "s",
                   o->width, o->height, threads, threads == 1 ? "" : "s", passes, ms * passes, o->output);
        return EXIT_OK;
    }
    cJSON *j = cJSON_CreateObject();
    int bad = !j || !frames;
    if (j) {
        bad |= json_put(j, "width", cJSON_CreateNumber(o->width)) | json_put(j, "height", cJSON_CreateNumber(o->height));
        bad |= json_put(j, "threads", cJSON_CreateNumber(threads)) | json_put(j, "spp", cJSON_CreateNumber(passes));
        bad |= json_put(j, "fps", json_sig(fps, 9)) | json_put(j, "output", json_str(o->output));
        bad |= json_put(j, "frame_ms", json_fixed(ms * passes, 3));
        bad |= json_put(j, "frames", frames);
        frames = NULL;
    }
    bad = bad || json_out_print(stdout, j, 0);
    cJSON_Delete(j);
    cJSON_Delete(frames);
    if (bad) cli_error(o, "cannot print the JSON summary");
    return bad ? EXIT_RUNTIME : EXIT_OK;
}

int cmd_render_animation(cli_options *o)
{
    int mp4 = cli_has_suffix(o->output, ".mp4");
    frame_pattern fp;
    int rc = check_animation(o, mp4, &fp);
    if (rc) return rc;
    anim_path p;
    char err[1024];
    if (path_load(o->camera_path, o->fps, &p, err, sizeof err)) {
        cli_error(o, "%s", err);
        free(p.keys);
        return EXIT_RUNTIME;
    }
    double fps = o->fps > 0 ? o->fps : p.fps > 0 ? p.fps : CLI_DEFAULT_FPS;
    double t0 = p.keys[0].time, t1 = p.keys[p.count - 1].time;
    double counted = floor((t1 - t0) * fps + 0.5) + 1;
    int n = o->anim_frames ? o->anim_frames : p.frames ? p.frames : counted > CLI_MAX_ANIM_FRAMES ? -1 : (int)counted;
    if (n < 1) {
        cli_error(o, "%s: %.0f frames at %g fps: more than %d (set --frames)", o->camera_path, counted, fps,
                  CLI_MAX_ANIM_FRAMES);
        free(p.keys);
        return EXIT_USAGE;
    }
    cli_setup s;
    if ((rc = cli_setup_create(o, &s))) {
        free(p.keys);
        return rc;
    }
    o->width = s.width;
    o->height = s.height;
    rtrt_volume_style first;
    int have_volume = cli_setup_first_style(&s, &first) == 0;
    if (p.have_iso && !have_volume) {
        cli_error(o, "%s: its key frames set \"iso\", but %s has no volume", o->camera_path,
                  o->input ? o->input : "the built-in room");
        rc = EXIT_RUNTIME;
    }
    if (!rc && p.have_step) {
        /* every step a key names must exist in the first volume's series */
        const rtrt_volume *v = NULL;
        int steps = have_volume && rtrt_scene_get_volume(s.scene, 0, &v, NULL) == RTRT_OK ? rtrt_volume_steps(v) : 0;
        for (int i = 0; i < p.count && !rc; i++)
            if (p.keys[i].have_step && p.keys[i].step >= steps) {
                if (steps)
                    cli_error(o, "%s: key frame %d (keys[%d]): \"step\" %g, but the series has %d step%s (0..%d)",
                              o->camera_path, i + 1, i, p.keys[i].step, steps, steps == 1 ? "" : "s", steps - 1);
                else
                    cli_error(o, "%s: its key frames set \"step\", but %s has no volume", o->camera_path,
                              o->input ? o->input : "the built-in room");
                rc = EXIT_RUNTIME;
            }
    }
    path_resolve(&p, s.camera, have_volume ? first.iso[0] : 0, have_volume ? first.time : 0);
    rtrt_renderer *r = NULL;
    if (!rc && rtrt_renderer_create(s.ctx, s.scene, o->width, o->height, &r)) {
        cli_error(o, "%s", rtrt_context_last_error(s.ctx));
        rc = EXIT_RUNTIME;
    }
    encoder enc = {0};
    int encoding = 0;
    if (!rc && mp4 && !(rc = encoder_start(o, o->output, fps, &enc))) encoding = 1;
    cJSON *frames = o->json ? cJSON_CreateArray() : NULL;
    int passes = s.frame.spp > 0 ? s.frame.spp : 1;
    uint64_t frame_ns = 0, rays = 0;
    cli_progress bar;
    progress_start(&bar, o, "rtrt render");
    uint8_t *rgba = mp4 ? malloc(4 * (size_t)o->width * o->height) : NULL;
    if (!rc && mp4 && !rgba) {
        cli_error(o, "out of memory");
        rc = EXIT_RUNTIME;
    }
    for (int k = 0; k < n && !rc; k++) {
        double t = n > 1 ? t0 + (t1 - t0) * k / (n - 1) : t0;
        rtrt_camera cam;
        float iso;
        int step;
        path_at(&p, t, &cam, &iso, &step);
        char name[4400], detail[64];
        if (!mp4) pattern_name(&fp, k, name, sizeof name);
        snprintf(detail, sizeof detail, "frame %d/%d", k + 1, n);
        if (!camera_ok(&cam)) {
            progress_end(&bar);
            cli_error(o, "%s: frame %d (time %g): the camera cannot frame (eye on look, or up along the view)",
                      o->camera_path, k, t);
            rc = EXIT_RUNTIME;
            break;
        }
        if (p.have_iso && (rc = cli_setup_restyle(o, &s, set_first_iso, &iso))) break; /* (a refused style: said) */
        if (p.have_step && (rc = cli_setup_restyle(o, &s, set_time_step, &step))) break;
        if (s.key_light >= 0) {
            rtrt_light key = cli_key_light_for(cam);
            if (rtrt_scene_set_light(s.scene, (uint32_t)s.key_light, &key)) {
                cli_error(o, "%s", rtrt_context_last_error(s.ctx));
                rc = EXIT_RUNTIME;
                break;
            }
        }
        rtrt_frame_desc f = s.frame;
        f.camera = cam;
        f.spp = 1;
        rc = render_passes(o, &s, r, passes, &f, &frame_ns, &rays, &bar, (double)k / n, 1.0 / n, detail);
        if (rc) break;
        if (mp4) {
            rtrt_renderer_read_rgba(r, rgba);
            if (rtrt_image_write_fd(s.ctx, enc.fd, "ppm", rgba, o->width, o->height)) {
                progress_end(&bar);
                cli_error(o, "%s: ffmpeg stopped reading frames (at frame %d)", o->output, k);
                rc = EXIT_RUNTIME;
            }
        } else if ((rc = output_write(o, &s, r, &f, passes, name))) {
            progress_end(&bar);
        }
        if (!rc && frames && json_push(frames, frame_json(k, t, mp4 ? NULL : name, &cam, p.have_iso, iso, p.have_step, step))) {
            progress_end(&bar);
            cli_error(o, "out of memory for the JSON summary");
            rc = EXIT_RUNTIME;
        }
    }
    progress_end(&bar);
    if (encoding) rc = encoder_finish(o, o->output, &enc, rc == 0) ? (rc ? rc : EXIT_RUNTIME) : rc;
    if (!rc) {
        rc = print_anim_summary(o, &s, n, passes, fps, frame_ns, frames);
        frames = NULL;
    }
    (void)rays;
    cJSON_Delete(frames);
    free(rgba);
    free(p.keys);
    rtrt_renderer_destroy(r);
    cli_setup_destroy(&s);
    return rc;
}

/* viewer.c — `rtrt view`: the interactive window. The only file that
 * includes SDL. Built as a loadable module (rtrt_view.so) so the rest of
 * rtrt runs where SDL is not installed.
 *
 * Frame loop: submit frame k+1 (returns when frame k is done), show frame k
 * while the workers render k+1. When the camera stops, jittered samples
 * accumulate until 256 are in; any change restarts. Under mpirun the window
 * is rank 0's and every rank renders each frame (see "under mpirun" below). */
#include <SDL2/SDL.h>
#include <SDL2/SDL_syswm.h>
#include <SDL2/SDL_ttf.h>
#include <dirent.h>
#include <unistd.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../cli.h"
#include "../interrupt.h"
#include "../json_out.h"
#include "../vmath.h"

#define MAX_SAMPLES 256
#define MOVE_SETTLE_NS 150000000ull /* still this long after the last input: refine */

typedef struct orbit {
    rtrt_vec3 center, up, e1, e2; /* e1, e2, up: orthonormal */
    float dist, yaw, pitch, fov;
    int ortho; /* orthographic, its height the perspective view's at the centre (so zoom works) */
} orbit;

/* An orthonormal basis around unit n (Duff et al. 2017, branchless). */
static void basis(rtrt_vec3 n, rtrt_vec3 *t, rtrt_vec3 *b)
{
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float c = n.x * n.y * a;
    *t = (rtrt_vec3){1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
    *b = (rtrt_vec3){c, sign + n.y * n.y * a, -n.y};
}

static orbit orbit_from(rtrt_camera c)
{
    orbit o;
    o.center = c.look;
    o.up = vm_norm(c.up);
    rtrt_vec3 off = vm_sub(c.eye, o.center);
    o.dist = vm_len(off);
    if (!(o.dist > 0)) o.dist = 1;
    basis(o.up, &o.e1, &o.e2);
    float h = vm_dot(off, o.up) / o.dist;
    o.pitch = asinf(h < -1 ? -1 : h > 1 ? 1 : h);
    o.yaw = atan2f(vm_dot(off, o.e2), vm_dot(off, o.e1));
    o.fov = c.fov_deg;
    o.ortho = c.ortho;
    return o;
}

static rtrt_camera orbit_camera(const orbit *o)
{
    rtrt_vec3 dir = vm_add(vm_scale(vm_add(vm_scale(o->e1, cosf(o->yaw)), vm_scale(o->e2, sinf(o->yaw))), cosf(o->pitch)),
                           vm_scale(o->up, sinf(o->pitch)));
    rtrt_vec3 eye = vm_madd(o->center, dir, o->dist);
    rtrt_camera c = {eye, o->center, o->up, o->fov, o->ortho, 0.0f};
    return c;
}

static void orbit_axes(const orbit *o, rtrt_vec3 *fwd, rtrt_vec3 *right, rtrt_vec3 *up)
{
    rtrt_camera c = orbit_camera(o);
    *fwd = vm_norm(vm_sub(o->center, c.eye));
    *right = vm_norm(vm_cross(*fwd, o->up));
    *up = vm_cross(*right, *fwd);
}

typedef struct viewer {
    cli_options *opt;
    cli_setup *setup;
    SDL_Window *win;
    SDL_Renderer *sdl;
    SDL_Texture *tex;
    int tex_w, tex_h;
    TTF_Font *font;
    rtrt_renderer *hi, *lo, *last;
    int w, h;
    uint8_t *rgba;
    orbit cam, home;
    int changed;          /* the view changed since the last submit */
    uint64_t last_input_ns;
    int samples;          /* accumulated in the hi renderer */
    int help;
    int redraw; /* the window lacks the last frame or the overlay: show it again when idle */
    int frameless;
    int lowres;
    int mip;
    rtrt_volume_mode mode; /* the volumes' mode, m cycles it (mip == (mode == MIP)) */
    int shadows;
    int sched_index;
    rtrt_schedule sched;
    int shots;
    /* time series: the step shown (every volume), playing, when it last moved */
    int time, playing;
    uint64_t play_ns;
    /* figures */
    uint64_t frames_shown, rays_window, window_start_ns;
    double fps, mrays;
    double *frame_ms;
    int frame_ms_n, frame_ms_cap;
    /* the frame loop's own figures */
    uint64_t frames_done, title_ns, loop_start_ns;
    double lat_sum; /* input-to-display latencies, ms (benchmark camera) */
    int lat_n;
    int bench_step;
    uint64_t pending_input_ns; /* benchmark: when the camera of the frame in flight was set */
    int pending;
    /* under mpirun: the distributed drivers of hi and lo; on ranks above 0
     * the volume values last applied */
    rtrt_dist *dhi, *dlo;
    uint64_t dist_frames;
} viewer;

static const rtrt_schedule schedules[] = {{RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_STATIC, 0}, {RTRT_SCHEDULE_FIXED, 4}};

static void touch(viewer *vw)
{
    vw->changed = 1;
    vw->last_input_ns = rtrt_now_ns();
}

static const char *font_path(void)
{
    static const char *candidates[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf",
                                       "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"};
    for (size_t i = 0; i < sizeof candidates / sizeof candidates[0]; i++)
        if (access(candidates[i], R_OK) == 0) return candidates[i];
    return NULL;
}

static int make_texture(viewer *vw, int w, int h)
{
    if (vw->tex && vw->tex_w == w && vw->tex_h == h) return 0;
    if (vw->tex) SDL_DestroyTexture(vw->tex);
    vw->tex = SDL_CreateTexture(vw->sdl, SDL_PIXELFORMAT_ABGR8888, SDL_TEXTUREACCESS_STREAMING, w, h);
    vw->tex_w = w;
    vw->tex_h = h;
    return vw->tex ? 0 : -1;
}

static void draw_overlay(viewer *vw)
{
    if (!vw->help || !vw->font) return;
    int y = 10;
    SDL_SetRenderDrawBlendMode(vw->sdl, SDL_BLENDMODE_BLEND);
    SDL_SetRenderDrawColor(vw->sdl, 0, 0, 0, 170);
    int n = 0;
    while (cli_view_controls[n]) n++;
    SDL_Rect bg = {6, 6, 560 < vw->w - 12 ? 560 : vw->w - 12, 18 * n + 10};
    SDL_RenderFillRect(vw->sdl, &bg);
    SDL_Color white = {255, 255, 255, 255};
    for (int i = 0; cli_view_controls[i]; i++, y += 18) {
        SDL_Surface *s = TTF_RenderUTF8_Blended(vw->font, cli_view_controls[i], white);
        if (!s) continue;
        SDL_Texture *t = SDL_CreateTextureFromSurface(vw->sdl, s);
        SDL_Rect dst = {14, y, s->w, s->h};
        if (t) SDL_RenderCopy(vw->sdl, t, NULL, &dst);
        SDL_DestroyTexture(t);
        SDL_FreeSurface(s);
    }
}

/* Shows a frame: the renderer's pixels go straight into the locked texture
 * (one copy, not two: the display thread shares the cores with the workers). */
/* Half of n, at least 1: the size of the low-resolution renderer. */
static int half(int n) { return n / 2 > 0 ? n / 2 : 1; }

/* The size of r's frames: the window's, or half of it for the low-resolution renderer. */
static void frame_size(const viewer *vw, const rtrt_renderer *r, int *w, int *h)
{
    *w = r == vw->lo ? half(vw->w) : vw->w;
    *h = r == vw->lo ? half(vw->h) : vw->h;
}

static void show(viewer *vw, rtrt_renderer *r)
{
    int w, h;
    frame_size(vw, r, &w, &h);
    if (make_texture(vw, w, h)) return;
    void *px = NULL;
    int pitch = 0;
    if (SDL_LockTexture(vw->tex, NULL, &px, &pitch) == 0 && pitch == w * 4) {
        if (vw->frameless)
            rtrt_frameless_read_rgba(r, px);
        else
            rtrt_renderer_read_rgba(r, px);
        SDL_UnlockTexture(vw->tex);
    } else {
        if (px) SDL_UnlockTexture(vw->tex);
        if (vw->frameless)
            rtrt_frameless_read_rgba(r, vw->rgba);
        else
            rtrt_renderer_read_rgba(r, vw->rgba);
        SDL_UpdateTexture(vw->tex, NULL, vw->rgba, w * 4);
    }
    SDL_RenderCopy(vw->sdl, vw->tex, NULL, NULL); /* a half-size frame is stretched */
    draw_overlay(vw);
    SDL_RenderPresent(vw->sdl);
}

static int series_steps(const viewer *vw);

static void update_title(viewer *vw, int w, int h)
{
    char title[256], sched[32];
    rtrt_schedule_name(vw->sched, sched, sizeof sched);
    int n = snprintf(title, sizeof title, "rtrt  %.1f fps  %.1f Mrays/s  %d threads  %dx%d  %s", vw->fps, vw->mrays,
                     rtrt_context_threads(vw->setup->ctx), w, h, vw->frameless ? "frameless" : sched);
    rtrt_volume_style st;
    float mip_step = 0.0f;
    if (cli_setup_first_style(vw->setup, &st) == 0) {
        rtrt_scene_get_volume_mip_step(vw->setup->scene, 0, &mip_step);
        switch (vw->mode) {
        case RTRT_VOLUME_MIP:
            if (mip_step > 0.0f) /* --mip-step: say the image is sampled, not exact */
                snprintf(title + n, sizeof title - (size_t)n, "  MIP step %g", mip_step);
            else
                snprintf(title + n, sizeof title - (size_t)n, "  MIP");
            break;
        case RTRT_VOLUME_DVR: snprintf(title + n, sizeof title - (size_t)n, "  DVR shift %.1f", st.tf_shift); break;
        case RTRT_VOLUME_SLICE: snprintf(title + n, sizeof title - (size_t)n, "  slice %.2f", st.slice_offset); break;
        default: snprintf(title + n, sizeof title - (size_t)n, "  iso %.2f", st.iso[0]); break;
        }
    }
    if (series_steps(vw) > 1)
        snprintf(title + strlen(title), sizeof title - strlen(title), "  t %d/%d%s", vw->time, series_steps(vw),
                 vw->playing ? " playing" : "");
    if (vw->samples > 1 && !vw->frameless)
        snprintf(title + strlen(title), sizeof title - strlen(title), "  %d spp", vw->samples);
    SDL_SetWindowTitle(vw->win, title);
}

/* The isovalue and MIP keys act on every volume of the scene, a scene
 * file's too (as the command line's --iso and --mip do). */
static int has_volumes(const viewer *vw) { return rtrt_scene_volume_count(vw->setup->scene) > 0; }

/* The m key's mode for every volume. DVR without a transfer function gets
 * the ramp preset over its range, a slice without a plane the middle z
 * slice (both owned by the scene from then on). */
typedef struct mode_edit {
    viewer *vw;
    uint32_t id;
} mode_edit;

static void set_mode(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    mode_edit *e = user;
    viewer *vw = e->vw;
    uint32_t id = e->id++;
    st->mode = vw->mode;
    if (st->mode == RTRT_VOLUME_DVR && !st->tf) {
        float mn, mx;
        rtrt_volume_info(v, NULL, &mn, &mx, NULL);
        rtrt_transfer_function *tf = NULL;
        if (rtrt_transfer_function_preset(vw->setup->ctx, "ramp", mn, mx > mn ? mx : mn + 1, &tf) == RTRT_OK &&
            rtrt_scene_adopt_transfer_function(vw->setup->scene, tf) == RTRT_OK)
            st->tf = tf;
        else
            rtrt_transfer_function_destroy(tf), st->mode = RTRT_VOLUME_ISOSURFACE;
    }
    rtrt_vec3 n = st->slice_normal;
    if (st->mode == RTRT_VOLUME_SLICE && n.x == 0 && n.y == 0 && n.z == 0) {
        rtrt_vec3 lo, hi;
        rtrt_scene_volume_bounds(vw->setup->scene, id, &lo, &hi);
        st->slice_normal = (rtrt_vec3){0, 0, 1};
        st->slice_offset = 0.5f * (lo.z + hi.z);
    }
}

static void apply_mode(viewer *vw)
{
    if (!has_volumes(vw)) return;
    mode_edit e = {vw, 0};
    vw->mip = vw->mode == RTRT_VOLUME_MIP;
    cli_setup_restyle(vw->opt, vw->setup, set_mode, &e);
    /* the tool chose a volume alone's background; a scene file keeps its own */
    if (vw->setup->volume)
        rtrt_scene_set_background(vw->setup->scene, cli_volume_background(vw->mode != RTRT_VOLUME_ISOSURFACE));
    touch(vw);
}

/* j / k: DVR moves the opacity ramp (tf_shift), a slice its plane, by
 * 1/100 of the value range / of the volume's extent along the normal. */
typedef struct ramp_edit {
    viewer *vw;
    uint32_t id;
    float steps;
} ramp_edit;

static void step_ramp(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    ramp_edit *e = user;
    uint32_t id = e->id++;
    if (st->mode == RTRT_VOLUME_DVR) {
        float mn, mx;
        rtrt_volume_info(v, NULL, &mn, &mx, NULL);
        st->tf_shift += e->steps * ((mx - mn) / 100.0f > 0 ? (mx - mn) / 100.0f : 1.0f);
    } else if (st->mode == RTRT_VOLUME_SLICE) {
        rtrt_vec3 lo, hi, n = st->slice_normal;
        rtrt_scene_volume_bounds(e->vw->setup->scene, id, &lo, &hi);
        float ext = fabsf(n.x) * (hi.x - lo.x) + fabsf(n.y) * (hi.y - lo.y) + fabsf(n.z) * (hi.z - lo.z);
        st->slice_offset += e->steps * (ext > 0 ? ext / 100.0f : 1.0f);
    }
}

static void change_ramp(viewer *vw, float steps)
{
    if (!has_volumes(vw) || (vw->mode != RTRT_VOLUME_DVR && vw->mode != RTRT_VOLUME_SLICE)) return;
    ramp_edit e = {vw, 0, steps};
    cli_setup_restyle(vw->opt, vw->setup, step_ramp, &e);
    touch(vw);
}

/* One step is 1/200 of the volume's value range (each volume its own). */
static void step_iso(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    float mn, mx, steps = *(const float *)user;
    rtrt_volume_info(v, NULL, &mn, &mx, NULL);
    float step = (mx - mn) / 200.0f > 0 ? (mx - mn) / 200.0f : 1.0f;
    st->iso[0] += steps * step;
}

static void change_iso(viewer *vw, float steps)
{
    if (!has_volumes(vw) || vw->mode != RTRT_VOLUME_ISOSURFACE) return;
    cli_setup_restyle(vw->opt, vw->setup, step_iso, &steps);
    touch(vw);
}

/* The time step of every volume of the scene (each clamped to its own series). */
static int series_steps(const viewer *vw)
{
    int n = 1;
    for (uint32_t id = 0; id < rtrt_scene_volume_count(vw->setup->scene); id++) {
        const rtrt_volume *v;
        if (rtrt_scene_get_volume(vw->setup->scene, id, &v, NULL) == RTRT_OK && rtrt_volume_steps(v) > n)
            n = rtrt_volume_steps(v);
    }
    return n;
}

static void set_time(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    int t = *(const int *)user, n = rtrt_volume_steps(v);
    st->time = t < n ? t : n - 1;
}

/* Steps by delta (wrapping); a volume's style is read every frame, so this
 * rebuilds nothing: each step already has its bricks and macrocells. */
static void step_time(viewer *vw, int delta)
{
    int n = series_steps(vw);
    if (n <= 1) return;
    vw->time = ((vw->time + delta) % n + n) % n;
    cli_setup_restyle(vw->opt, vw->setup, set_time, &vw->time);
    touch(vw);
}

static void screenshot(viewer *vw, const char *path)
{
    char name[64];
    if (!path) {
        snprintf(name, sizeof name, "rtrt-screenshot-%03d.png", vw->shots++);
        path = name;
    }
    int w = vw->w, h = vw->h;
    if (vw->frameless) {
        rtrt_frameless_read_rgba(vw->hi, vw->rgba);
    } else {
        rtrt_renderer *r = vw->last ? vw->last : vw->hi;
        rtrt_renderer_finish(r);
        frame_size(vw, r, &w, &h);
        rtrt_renderer_read_rgba(r, vw->rgba);
    }
    if (rtrt_image_write(vw->setup->ctx, path, vw->rgba, w, h))
        fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
    else
        printf("rtrt view: screenshot %s (%dx%d)\n", path, w, h);
    fflush(stdout);
}

static void set_frameless(viewer *vw, int on)
{
    if (on == vw->frameless) return;
    if (on && vw->dhi) {
        fprintf(stderr, "rtrt view: frameless rendering is not available under mpirun\n");
        return;
    }
    if (on) {
        if (vw->last) rtrt_renderer_finish(vw->last);
        rtrt_frame_desc f = vw->setup->frame;
        f.camera = orbit_camera(&vw->cam);
        f.no_shadows = !vw->shadows;
        if (rtrt_frameless_start(vw->hi, &f, vw->opt->blend) != RTRT_OK) {
            fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
            return;
        }
        vw->last = NULL;
    } else {
        rtrt_frameless_stop(vw->hi);
    }
    vw->frameless = on;
    touch(vw);
}

static int resize(viewer *vw, int w, int h)
{
    int fl = vw->frameless;
    set_frameless(vw, 0);
    if (vw->last) rtrt_renderer_finish(vw->last);
    vw->last = NULL;
    uint8_t *rgba = realloc(vw->rgba, 4 * (size_t)w * h);
    if (!rgba) return -1;
    vw->rgba = rgba;
    if (rtrt_renderer_resize(vw->hi, w, h) || rtrt_renderer_resize(vw->lo, half(w), half(h)))
        return -1;
    vw->w = w;
    vw->h = h;
    touch(vw);
    set_frameless(vw, fl);
    return 0;
}

static void set_threads(viewer *vw, int n)
{
    if (n < 1 || n > 1024) return;
    if (vw->dhi) { /* the driver shares the jobs out by every rank's thread count, fixed at its start */
        fprintf(stderr, "rtrt view: the thread count is fixed under mpirun (--threads)\n");
        return;
    }
    int fl = vw->frameless;
    set_frameless(vw, 0);
    if (vw->last) rtrt_renderer_finish(vw->last);
    vw->last = NULL;
    if (rtrt_context_set_threads(vw->setup->ctx, n)) fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
    set_frameless(vw, fl);
    touch(vw);
}

/* Drags: pan (middle, or shift+left), orbit (left), zoom (right). */
static void handle_drag(viewer *vw, const SDL_MouseMotionEvent *m, SDL_Keymod mod)
{
    int dx = m->xrel, dy = m->yrel;
    Uint32 b = m->state;
    if ((b & SDL_BUTTON_MMASK) || ((b & SDL_BUTTON_LMASK) && (mod & KMOD_SHIFT))) {
        rtrt_vec3 f, r, u;
        orbit_axes(&vw->cam, &f, &r, &u);
        float scale = 2.0f * vw->cam.dist * tanf(vw->cam.fov * 0.5f * 3.14159265f / 180.0f) / (float)vw->h;
        vw->cam.center = vm_add(vw->cam.center, vm_add(vm_scale(r, -dx * scale), vm_scale(u, dy * scale)));
        touch(vw);
    } else if (b & SDL_BUTTON_LMASK) {
        vw->cam.yaw -= dx * 0.008f;
        vw->cam.pitch += dy * 0.008f;
        if (vw->cam.pitch > 1.55f) vw->cam.pitch = 1.55f;
        if (vw->cam.pitch < -1.55f) vw->cam.pitch = -1.55f;
        touch(vw);
    } else if (b & SDL_BUTTON_RMASK) {
        vw->cam.dist *= expf(dy * 0.01f);
        touch(vw);
    }
}

/* W A S D Q E: move the orbit's centre along the view's axes. 0 for another key. */
static int handle_fly(viewer *vw, SDL_Keycode k)
{
    rtrt_vec3 f, r, u;
    orbit_axes(&vw->cam, &f, &r, &u);
    float step = vw->cam.dist * 0.05f;
    switch (k) {
    case SDLK_w: vw->cam.center = vm_madd(vw->cam.center, f, step); break;
    case SDLK_s: vw->cam.center = vm_madd(vw->cam.center, f, -step); break;
    case SDLK_a: vw->cam.center = vm_madd(vw->cam.center, r, -step); break;
    case SDLK_d: vw->cam.center = vm_madd(vw->cam.center, r, step); break;
    case SDLK_q: vw->cam.center = vm_madd(vw->cam.center, u, -step); break;
    case SDLK_e: vw->cam.center = vm_madd(vw->cam.center, u, step); break;
    default: return 0;
    }
    touch(vw);
    return 1;
}

/* The keys of cli_view_controls. Returns 0 to quit. */
static int handle_key(viewer *vw, SDL_Keycode k, float fine)
{
    if (handle_fly(vw, k)) return 1;
    switch (k) {
    case SDLK_ESCAPE: return 0;
    case SDLK_h:
    case SDLK_F1:
        vw->help = !vw->help;
        vw->redraw = 1;
        break;
    case SDLK_PLUS:
    case SDLK_EQUALS:
    case SDLK_KP_PLUS: change_iso(vw, fine); break;
    case SDLK_MINUS:
    case SDLK_KP_MINUS: change_iso(vw, -fine); break;
    case SDLK_m:
        if (has_volumes(vw)) {
            vw->mode = (rtrt_volume_mode)((vw->mode + 1) % (RTRT_VOLUME_SLICE + 1));
            apply_mode(vw);
        }
        break;
    case SDLK_j: change_ramp(vw, -fine); break;
    case SDLK_k: change_ramp(vw, fine); break;
    case SDLK_o:
        vw->cam.ortho = !vw->cam.ortho;
        touch(vw);
        break;
    case SDLK_x:
        vw->shadows = !vw->shadows;
        if (vw->frameless) { /* frameless reads settings at start */
            set_frameless(vw, 0);
            set_frameless(vw, 1);
        }
        touch(vw);
        break;
    case SDLK_f: set_frameless(vw, !vw->frameless); break;
    case SDLK_c:
        vw->sched_index = (vw->sched_index + 1) % 3;
        vw->sched = schedules[vw->sched_index];
        touch(vw);
        break;
    case SDLK_LEFTBRACKET: set_threads(vw, rtrt_context_threads(vw->setup->ctx) - 1); break;
    case SDLK_RIGHTBRACKET: set_threads(vw, rtrt_context_threads(vw->setup->ctx) + 1); break;
    case SDLK_b: vw->lowres = !vw->lowres, touch(vw); break;
    case SDLK_p: screenshot(vw, NULL); break;
    case SDLK_r: vw->cam = vw->home, touch(vw); break;
    case SDLK_COMMA: step_time(vw, -1); break;
    case SDLK_PERIOD: step_time(vw, 1); break;
    case SDLK_SPACE:
        vw->playing = !vw->playing && series_steps(vw) > 1;
        vw->play_ns = rtrt_now_ns();
        break;
    default: break;
    }
    return 1;
}

/* Returns 0 to quit. */
static int handle_event(viewer *vw, const SDL_Event *e)
{
    /* a key's own modifiers, as they were when it was pressed: the state now
     * (SDL_GetModState) depends on how soon the loop gets to the event, so
     * typed keys changed by a tenth or a whole step by the frame rate (the
     * wheel's events carry none: the state now is the best there is) */
    SDL_Keymod mod = e->type == SDL_KEYDOWN ? (SDL_Keymod)e->key.keysym.mod : SDL_GetModState();
    float fine = (mod & KMOD_SHIFT) ? 0.1f : 1.0f;
    switch (e->type) {
    case SDL_QUIT: return 0;
    case SDL_WINDOWEVENT:
        if (e->window.event == SDL_WINDOWEVENT_SIZE_CHANGED && (e->window.data1 != vw->w || e->window.data2 != vw->h))
            if (resize(vw, e->window.data1 > 0 ? e->window.data1 : 1, e->window.data2 > 0 ? e->window.data2 : 1))
                fprintf(stderr, "rtrt view: cannot resize to %dx%d\n", e->window.data1, e->window.data2);
        if (e->window.event == SDL_WINDOWEVENT_EXPOSED) vw->redraw = 1;
        if (e->window.event == SDL_WINDOWEVENT_CLOSE) return 0;
        break;
    case SDL_MOUSEMOTION: handle_drag(vw, &e->motion, mod); break;
    case SDL_MOUSEWHEEL:
        if (mod & (KMOD_CTRL | KMOD_ALT)) {
            change_iso(vw, (float)e->wheel.y * fine);
        } else {
            vw->cam.dist *= expf(-0.1f * (float)e->wheel.y);
            touch(vw);
        }
        break;
    case SDL_KEYDOWN: return handle_key(vw, e->key.keysym.sym, fine);
    }
    return 1;
}

static void record_frame(viewer *vw, rtrt_renderer *r)
{
    rtrt_frame_stats st;
    rtrt_renderer_stats(r, &st);
    vw->rays_window += st.rays;
    if (vw->frame_ms_n == vw->frame_ms_cap) {
        int cap = vw->frame_ms_cap ? 2 * vw->frame_ms_cap : 256;
        double *p = realloc(vw->frame_ms, sizeof *p * (size_t)cap);
        if (!p) return;
        vw->frame_ms = p;
        vw->frame_ms_cap = cap;
    }
    vw->frame_ms[vw->frame_ms_n++] = st.frame_ns / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static int count_threads(void)
{
    DIR *d = opendir("/proc/self/task");
    if (!d) return -1;
    int n = 0;
    for (struct dirent *e; (e = readdir(d));) n += e->d_name[0] != '.';
    closedir(d);
#ifdef __SANITIZE_THREAD__
    n -= 1; /* ThreadSanitizer's own background thread lives to the end */
#endif
    return n;
}

__attribute__((visibility("default"))) int rtrt_view_main(int argc, char **argv);

/* Frameless: publish a moved camera, show the live image. */
static void frameless_step(viewer *vw)
{
    if (vw->changed) {
        uint64_t t_in = rtrt_now_ns();
        rtrt_camera c = orbit_camera(&vw->cam);
        uint64_t version = rtrt_frameless_update(vw->hi, &c);
        vw->changed = 0;
        if (vw->opt->benchmark_camera) {
            uint64_t seen = 0;
            for (int i = 0; i < 100000 && !(seen = rtrt_frameless_seen_ns(vw->hi, version)); i++) SDL_Delay(0);
            if (seen) {
                vw->lat_sum += (seen - t_in) / 1e6;
                vw->lat_n++;
                printf("frame %d: first pixels of the new view after %.3f ms\n", vw->bench_step - 1, (seen - t_in) / 1e6);
            }
        }
    }
    show(vw, vw->hi);
    vw->frames_done++;
    SDL_Delay(8); /* the display refreshes at its own rate */
}

/* Framed: submit the next frame (returns when the previous one is done),
 * then show the previous one while this one renders. 0, or -1 when the
 * submit failed (message printed). */
/* The next frame: which renderer (half size while moving with --lowres)
 * and its description (one sample, onto the earlier ones when still). */
static rtrt_renderer *next_frame(viewer *vw, uint64_t now, rtrt_frame_desc *f)
{
    int moving = now - vw->last_input_ns < MOVE_SETTLE_NS;
    rtrt_renderer *cur = vw->lowres && moving ? vw->lo : vw->hi;
    *f = vw->setup->frame;
    f->camera = orbit_camera(&vw->cam);
    f->schedule = vw->sched;
    f->no_shadows = !vw->shadows;
    f->spp = 1;
    f->aovs = 0;
    f->accumulate = cur == vw->hi && !vw->changed && vw->samples > 0 && vw->samples < MAX_SAMPLES;
    return cur;
}

static int dist_step(viewer *vw, uint64_t now);

/* A frame of r is on the window: its figures, and with --benchmark-camera
 * the latency from the input it answered (input: it answered one). */
static void count_frame(viewer *vw, rtrt_renderer *r, int input, uint64_t input_ns)
{
    record_frame(vw, r);
    vw->frames_done++;
    if (vw->opt->benchmark_camera && input) {
        double lat = (rtrt_now_ns() - input_ns) / 1e6;
        vw->lat_sum += lat;
        vw->lat_n++;
        printf("frame %llu: %.3f ms render, input to display %.3f ms\n", (unsigned long long)vw->frames_done,
               vw->frame_ms[vw->frame_ms_n - 1], lat);
    }
}

/* Idle (the still view has all its samples), no frame comes to show the
 * last one or a toggled overlay: show it here, once it is done. */
static void show_last(viewer *vw)
{
    rtrt_renderer *r = vw->last;
    vw->redraw = 0;
    if (!r) return;
    rtrt_renderer_finish(r);
    show(vw, r);
}

static int framed_step(viewer *vw, uint64_t now)
{
    if (vw->dhi) return dist_step(vw, now);
    rtrt_frame_desc f;
    rtrt_renderer *cur = next_frame(vw, now, &f);
    if (vw->last && vw->last != cur) rtrt_renderer_finish(vw->last);
    rtrt_renderer *shown = vw->last;
    uint64_t shown_input_ns = vw->pending_input_ns;
    int shown_pending = vw->pending;
    if (rtrt_renderer_submit(cur, &f) != RTRT_OK) {
        fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
        return -1;
    }
    vw->samples = cur == vw->hi ? (f.accumulate ? vw->samples + 1 : 1) : 0;
    vw->redraw = 1; /* this frame is shown by the next step, or by show_last if none comes */
    vw->pending = vw->changed;
    vw->pending_input_ns = vw->last_input_ns;
    vw->changed = 0;
    vw->last = cur;
    if (!shown) return 0;
    /* the previous frame is complete: show it while this one renders */
    show(vw, shown);
    count_frame(vw, shown, shown_pending, shown_input_ns);
    return 0;
}

/* ---- under mpirun: the window on rank 0, the frames on every rank ----
 *
 * Rank 0 runs the viewer as one process does, but before each frame it
 * broadcasts one view_sync: the frame (camera, schedule, shadows,
 * accumulate), which renderer (full or half size) and the window's size,
 * the volumes' mode and each volume's values the keys change. Then every
 * rank renders that frame through the distributed driver (rank 0's
 * renderer gets every tile; the full-size one keeps the whole accumulation,
 * so a still camera's samples add up as in one process) and rank 0 shows
 * it. The other ranks open no window: they wait on the broadcast (asleep
 * while the window is idle), apply what changed, render, until rank 0 says
 * quit. A driver's frame is collective, so rank 0 shows the frame it just
 * rendered; it counts frames as one process does (where a frame is shown
 * when the next one starts), so --frames N --screenshot is the same image. */
#define SYNC_VOLUMES 16
enum { SYNC_FRAME = 1, SYNC_QUIT = 2 };

typedef struct sync_volume {
    float iso0, tf_shift, slice_offset;
    rtrt_vec3 slice_normal;
    int time;
} sync_volume;

typedef struct view_sync {
    int cmd, lo, w, h, mode;
    rtrt_frame_desc frame;
    sync_volume vol[SYNC_VOLUMES];
} view_sync;

static void sync_volumes(const viewer *vw, sync_volume *out)
{
    memset(out, 0, SYNC_VOLUMES * sizeof *out);
    for (uint32_t id = 0; id < rtrt_scene_volume_count(vw->setup->scene) && id < SYNC_VOLUMES; id++) {
        rtrt_volume_style st;
        if (rtrt_scene_get_volume(vw->setup->scene, id, NULL, &st) == RTRT_OK)
            out[id] = (sync_volume){st.iso[0], st.tf_shift, st.slice_offset, st.slice_normal, st.time};
    }
}

typedef struct sync_edit {
    const sync_volume *vol;
    uint32_t id;
} sync_edit;

static void set_synced(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    (void)v;
    sync_edit *e = user;
    const sync_volume *sv = &e->vol[e->id++];
    st->iso[0] = sv->iso0;
    st->tf_shift = sv->tf_shift;
    st->slice_offset = sv->slice_offset;
    st->slice_normal = sv->slice_normal;
    st->time = sv->time;
}

/* Rank above 0: rank 0's state into this rank's renderers and scene. The
 * mode goes through apply_mode, as the m key does (the DVR ramp preset and
 * the middle slice are made the same way from the same volume); the values
 * are restyled only when they changed. Returns 0, or -1 (message printed). */
static int sync_apply(viewer *vw, const view_sync *m)
{
    if (m->w != vw->w || m->h != vw->h) {
        if (m->w < 1 || m->h < 1 || rtrt_renderer_resize(vw->hi, m->w, m->h) ||
            rtrt_renderer_resize(vw->lo, half(m->w), half(m->h))) {
            fprintf(stderr, "rtrt view: cannot resize to %dx%d: %s\n", m->w, m->h, rtrt_context_last_error(vw->setup->ctx));
            return -1;
        }
        vw->w = m->w;
        vw->h = m->h;
    }
    if (m->mode != (int)vw->mode) {
        vw->mode = (rtrt_volume_mode)m->mode;
        apply_mode(vw);
    }
    sync_volume now[SYNC_VOLUMES];
    sync_volumes(vw, now);
    if (memcmp(now, m->vol, sizeof now) != 0) {
        sync_edit e = {m->vol, 0};
        if (cli_setup_restyle(vw->opt, vw->setup, set_synced, &e)) return -1;
    }
    return 0;
}

/* Rank 0's framed step under mpirun. 0, or -1 when the frame failed. */
static int dist_step(viewer *vw, uint64_t now)
{
    rtrt_frame_desc f;
    rtrt_renderer *cur = next_frame(vw, now, &f);
    view_sync m = {SYNC_FRAME, cur == vw->lo, vw->w, vw->h, (int)vw->mode, f, {{0}}};
    sync_volumes(vw, m.vol);
    int input = vw->changed;
    uint64_t input_ns = vw->last_input_ns;
    if (rtrt_dist_broadcast(&m, sizeof m) != RTRT_OK || rtrt_dist_render_frame(cur == vw->lo ? vw->dlo : vw->dhi, &f)) {
        fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
        return -1;
    }
    vw->samples = cur == vw->hi ? (f.accumulate ? vw->samples + 1 : 1) : 0;
    vw->changed = 0;
    vw->last = cur;
    show(vw, cur);
    if (vw->dist_frames++ == 0) return 0; /* one process shows its first frame with the second */
    count_frame(vw, cur, input, input_ns);
    return 0;
}

/* Rank 0: the other ranks leave their loop. */
static void dist_quit(void)
{
    view_sync m;
    memset(&m, 0, sizeof m);
    m.cmd = SYNC_QUIT;
    rtrt_dist_broadcast(&m, sizeof m);
}

/* A rank above 0: frames as rank 0 says, until it says quit. EXIT_OK, or
 * EXIT_RUNTIME when a frame failed (on every rank: the driver agrees). */
static int follow_loop(viewer *vw)
{
    for (;;) {
        view_sync m;
        if (rtrt_dist_broadcast(&m, sizeof m) != RTRT_OK) return EXIT_RUNTIME;
        if (m.cmd == SYNC_QUIT) return EXIT_OK;
        /* rank 0 renders this frame whatever happens here: a rank that
         * cannot must end the job rather than leave it waiting */
        if (m.cmd != SYNC_FRAME || sync_apply(vw, &m)) rtrt_dist_abort("rtrt view: a rank could not follow the window", 3);
        if (rtrt_dist_render_frame(m.lo ? vw->dlo : vw->dhi, &m.frame) != RTRT_OK) {
            fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
            return EXIT_RUNTIME;
        }
    }
}

/* A rank above 0: the viewer's state and its two renderers, no window. */
static int follow_open(viewer *vw, cli_options *o, cli_setup *s)
{
    memset(vw, 0, sizeof *vw);
    vw->opt = o;
    vw->setup = s;
    vw->w = s->width;
    vw->h = s->height;
    rtrt_volume_style st;
    vw->mode = cli_setup_first_style(s, &st) == 0 ? st.mode : o->mip ? RTRT_VOLUME_MIP : RTRT_VOLUME_ISOSURFACE;
    if (rtrt_renderer_create(s->ctx, s->scene, vw->w, vw->h, &vw->hi) ||
        rtrt_renderer_create(s->ctx, s->scene, half(vw->w), half(vw->h), &vw->lo)) {
        fprintf(stderr, "rtrt view: cannot create the renderer: %s\n", rtrt_context_last_error(s->ctx));
        return EXIT_RUNTIME;
    }
    return EXIT_OK;
}

/* Every rank: the drivers of both renderers (collective). */
static int dist_open(viewer *vw)
{
    rtrt_dist_desc d = vw->opt->dist;
    d.accumulation = 1; /* the full-size view accumulates while the camera is still */
    if (rtrt_dist_create(vw->hi, &d, &vw->dhi) == RTRT_OK) {
        d.accumulation = 0;
        if (rtrt_dist_create(vw->lo, &d, &vw->dlo) == RTRT_OK) return EXIT_OK;
    }
    fprintf(stderr, "rtrt view: %s\n", rtrt_context_last_error(vw->setup->ctx));
    return EXIT_RUNTIME;
}

static void dist_close(viewer *vw)
{
    rtrt_dist_destroy(vw->dlo);
    rtrt_dist_destroy(vw->dhi);
    vw->dlo = vw->dhi = NULL;
}

/* Twice a second: fps and Mrays/s over the last half second, in the title. */
static void update_figures(viewer *vw)
{
    uint64_t now = rtrt_now_ns();
    if (now - vw->title_ns <= 500000000ull) return;
    double dt = (now - vw->window_start_ns) / 1e9;
    vw->fps = (vw->frames_done - vw->frames_shown) / dt;
    vw->mrays = vw->frameless ? 0 : vw->rays_window / dt / 1e6;
    vw->frames_shown = vw->frames_done;
    vw->rays_window = 0;
    vw->window_start_ns = now;
    vw->title_ns = now;
    update_title(vw, vw->w, vw->h);
}

/* An idle view's wait for input: up to MS milliseconds, polling. Not
 * SDL_WaitEventTimeout: SDL 2's X11 driver wakes that wait by sending the
 * window a ClientMessage over a second X connection whenever an event is
 * queued during it (the Escape key press included). The viewer then
 * destroys the window over the first connection, and the X server orders
 * requests per connection only: on a loaded machine the DestroyWindow can
 * run first, the wake-up fails with BadWindow (X_SendEvent), and SDL_Quit
 * reads that error back with Xlib's default handler in place, which calls
 * exit(1). A normal quit then exited 1 (view.dvr: 12 runs in 30 under
 * load). SDL_PollEvent never sends the wake-up. A 10 ms nap between polls
 * keeps an idle viewer under 1% of a core (0.3% before, 2.3% with 2 ms
 * naps); input to an idle view waits at most that long, less than a 60 Hz
 * frame. */
static int wait_event(SDL_Event *e, int ms)
{
    uint64_t until = rtrt_now_ns() + (uint64_t)ms * 1000000u;
    for (;;) {
        if (SDL_PollEvent(e)) return 1;
        if (rtrt_now_ns() >= until || interrupt_signal()) return 0;
        SDL_Delay(10);
    }
}

/* Events, then a frame, until quit, a signal or --frames. EXIT_OK or
 * EXIT_RUNTIME. */
static int frame_loop(viewer *vw)
{
    const cli_options *o = vw->opt;
    vw->window_start_ns = vw->loop_start_ns = rtrt_now_ns();
    vw->changed = 1;
    for (int running = 1; running;) {
        SDL_Event e;
        if (vw->playing && rtrt_now_ns() - vw->play_ns >= 100000000ull) {
            vw->play_ns = rtrt_now_ns();
            step_time(vw, 1);
        }
        int idle = !vw->frameless && !vw->changed && vw->samples >= MAX_SAMPLES && !o->benchmark_camera && !vw->playing;
        if (idle ? wait_event(&e, 50) : SDL_PollEvent(&e)) {
            do {
                if (!handle_event(vw, &e)) running = 0;
            } while (running && SDL_PollEvent(&e));
        }
        if (!running || interrupt_signal()) break;
        if (o->benchmark_camera) {
            /* a fixed path: swing 20 degrees either way, as if dragged */
            vw->cam.yaw = vw->home.yaw + 0.35f * sinf(0.06f * (float)vw->bench_step++);
            vw->changed = 1;
            vw->last_input_ns = rtrt_now_ns();
        }
        if (vw->frameless)
            frameless_step(vw);
        else if (!idle && framed_step(vw, rtrt_now_ns()))
            return EXIT_RUNTIME;
        else if (idle && vw->redraw)
            show_last(vw);
        update_figures(vw);
        if (o->frames > 0 && vw->frames_done >= (uint64_t)o->frames) running = 0;
    }
    return EXIT_OK;
}

/* --frames or --benchmark-camera: what the run came to, as a line or JSON. */
static int print_figures(viewer *vw)
{
    const cli_options *o = vw->opt;
    double med = 0;
    if (vw->frame_ms_n) {
        qsort(vw->frame_ms, (size_t)vw->frame_ms_n, sizeof *vw->frame_ms, cmp_double);
        med = vw->frame_ms[vw->frame_ms_n / 2];
    }
    /* shown frames per second of wall clock, start-up excluded: what a person sees */
    double wall = (rtrt_now_ns() - vw->loop_start_ns) / 1e9;
    double fps_wall = wall > 0 ? vw->frames_done / wall : 0;
    double lat = vw->lat_n ? vw->lat_sum / vw->lat_n : 0;
    if (!o->json) {
        printf("rtrt view: %llu frames %s, median render %.3f ms (%.1f fps), %.1f frames shown per second, "
               "mean input latency %.3f ms\n",
               (unsigned long long)vw->frames_done, vw->frameless ? "frameless" : "framed", med, med > 0 ? 1000.0 / med : 0,
               fps_wall, lat);
        return EXIT_OK;
    }
    cJSON *j = cJSON_CreateObject();
    int bad = !j;
    bad |= json_put(j, "frames", json_u64(vw->frames_done));
    bad |= json_put(j, "mode", cJSON_CreateString(vw->frameless ? "frameless" : "framed"));
    bad |= json_put(j, "frame_ms_median", json_fixed(med, 4));
    bad |= json_put(j, "fps_median", json_fixed(med > 0 ? 1000.0 / med : 0, 3));
    bad |= json_put(j, "fps_wall", json_fixed(fps_wall, 3));
    bad |= json_put(j, "latency_ms_mean", json_fixed(lat, 4));
    bad |= json_put(j, "threads", cJSON_CreateNumber(rtrt_context_threads(vw->setup->ctx)));
    bad |= json_put(j, "width", cJSON_CreateNumber(vw->w));
    bad |= json_put(j, "height", cJSON_CreateNumber(vw->h));
    bad = bad || json_out_print(stdout, j, 0);
    cJSON_Delete(j);
    if (bad) fprintf(stderr, "rtrt view: cannot print the figures (out of memory or a write error)\n");
    return bad ? EXIT_RUNTIME : EXIT_OK;
}

/* SDL for a window (a display is needed), with rtrt's signal handling.
 * EXIT_OK, or EXIT_RUNTIME with the message printed and nothing left. */
static int open_display(void)
{
    const char *disp = getenv("DISPLAY"), *wl = getenv("WAYLAND_DISPLAY");
    if ((!disp || !*disp) && (!wl || !*wl)) {
        fprintf(stderr, "rtrt view: no display (DISPLAY is not set); use rtrt render for images\n");
        return EXIT_RUNTIME;
    }
    /* The frame is ready-made pixels: a plain copy to the window is all the
     * display needs. A GL renderer can be a software rasteriser (llvmpipe
     * under Xvfb or without a GPU) that takes the workers' cores away.
     * RTRT_VIEW_RENDERER=opengl (or any SDL driver name) overrides. */
    const char *drv = getenv("RTRT_VIEW_RENDERER");
    SDL_SetHint(SDL_HINT_RENDER_DRIVER, drv && *drv ? drv : "software");
    SDL_SetHint(SDL_HINT_FRAMEBUFFER_ACCELERATION, "0");
    /* our SIGINT/SIGTERM handlers, not SDL's quit event: an interrupted
     * viewer cancels its frame and exits 130/143 like every other command */
    SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
    interrupt_install();
    if (SDL_Init(SDL_INIT_VIDEO) != 0) {
        fprintf(stderr, "rtrt view: cannot open the display: %s\n", SDL_GetError());
        interrupt_uninstall();
        return EXIT_RUNTIME;
    }
    return EXIT_OK;
}

/* For scripted runs (the tests): with RTRT_VIEW_WINDOW_FILE set, the X11
 * window id goes into that file once the window exists, so a driver needs
 * no search of the window tree (slow and flaky on a loaded machine). */
static void report_window(SDL_Window *win)
{
    const char *path = getenv("RTRT_VIEW_WINDOW_FILE");
    if (!path || !*path) return;
    SDL_SysWMinfo info;
    SDL_VERSION(&info.version);
    if (!SDL_GetWindowWMInfo(win, &info) || info.subsystem != SDL_SYSWM_X11) return;
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f) return;
    int ok = fprintf(f, "%lu\n", (unsigned long)info.info.x11.window) > 0;
    ok &= fclose(f) == 0;
    if (ok) rename(tmp, path); /* whole or not at all: the reader polls for the name */
}

/* The viewer's state from the set-up, the window and its two renderers
 * (full and half size). */
static int open_window(viewer *vw, cli_options *o, cli_setup *s)
{
    memset(vw, 0, sizeof *vw);
    vw->opt = o;
    vw->setup = s;
    vw->w = s->width;
    vw->h = s->height;
    vw->cam = vw->home = orbit_from(s->camera);
    vw->shadows = !o->no_shadows;
    vw->lowres = o->lowres;
    rtrt_volume_style st;
    vw->mode = cli_setup_first_style(s, &st) == 0 ? st.mode : o->mip ? RTRT_VOLUME_MIP : RTRT_VOLUME_ISOSURFACE;
    vw->mip = vw->mode == RTRT_VOLUME_MIP;
    vw->time = cli_setup_first_style(s, &st) == 0 ? st.time : 0;
    vw->sched = o->schedule;
    vw->win = SDL_CreateWindow("rtrt", SDL_WINDOWPOS_UNDEFINED, SDL_WINDOWPOS_UNDEFINED, vw->w, vw->h, SDL_WINDOW_RESIZABLE);
    /* no scaling filter work for the display thread: nearest is enough for half-size frames */
    SDL_SetHint(SDL_HINT_RENDER_SCALE_QUALITY, "0");
    vw->sdl = vw->win ? SDL_CreateRenderer(vw->win, -1, 0) : NULL;
    vw->rgba = malloc(4 * (size_t)vw->w * vw->h);
    if (!vw->win || !vw->sdl || !vw->rgba || rtrt_renderer_create(s->ctx, s->scene, vw->w, vw->h, &vw->hi) ||
        rtrt_renderer_create(s->ctx, s->scene, half(vw->w), half(vw->h), &vw->lo)) {
        fprintf(stderr, "rtrt view: cannot create the window or renderer: %s%s\n", SDL_GetError(),
                rtrt_context_last_error(s->ctx));
        return EXIT_RUNTIME;
    }
    const char *fp = font_path();
    if (TTF_Init() == 0 && fp) vw->font = TTF_OpenFont(fp, 13);
    if (o->frameless) set_frameless(vw, 1);
    report_window(vw->win);
    return EXIT_OK;
}

static void close_window(viewer *vw)
{
    set_frameless(vw, 0);
    rtrt_renderer_destroy(vw->hi);
    rtrt_renderer_destroy(vw->lo);
    free(vw->rgba);
    free(vw->frame_ms);
    if (vw->font) TTF_CloseFont(vw->font);
    if (TTF_WasInit()) TTF_Quit();
    if (vw->tex) SDL_DestroyTexture(vw->tex);
    if (vw->sdl) SDL_DestroyRenderer(vw->sdl);
    if (vw->win) SDL_DestroyWindow(vw->win);
}

int rtrt_view_main(int argc, char **argv)
{
    cli_options o;
    int rc = cli_parse(argc, argv, 2, CMD_VIEW, "view", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    /* under mpirun: the window is rank 0's; each step below that can fail
     * on one rank is agreed, so every rank goes on or none does */
    int ranks = rtrt_dist_size(), lead = rtrt_dist_rank() == 0;
    if (ranks > 1 && o.frameless) {
        cli_error(&o, "--frameless is not available under mpirun (its workers never meet at a frame's end)");
        return EXIT_USAGE;
    }
    if (lead) {
        rc = open_display();
    } else {
        interrupt_install(); /* mpirun's SIGTERM reaches every rank: rank 0 ends the loop for all */
    }
    if (ranks > 1 && !rtrt_dist_agree(rc == EXIT_OK)) {
        if (rc == EXIT_OK) SDL_Quit();
        interrupt_uninstall();
        return rc ? rc : EXIT_RUNTIME;
    }
    if (rc) return rc;
    cli_setup s;
    rc = cli_setup_create(&o, &s);
    int created = rc == EXIT_OK;
    if (rc == EXIT_OK && ranks > 1 && rtrt_scene_volume_count(s.scene) > SYNC_VOLUMES) {
        cli_error(&o, "under mpirun the viewer follows at most %d volumes (this scene has %u)", SYNC_VOLUMES,
                  rtrt_scene_volume_count(s.scene));
        rc = EXIT_USAGE;
    }
    if (ranks > 1 && !rtrt_dist_agree(rc == EXIT_OK) && rc == EXIT_OK) rc = EXIT_RUNTIME;
    if (rc) {
        if (created) cli_setup_destroy(&s);
        if (lead) SDL_Quit();
        if (interrupt_signal()) rc = interrupt_exit_code(); /* a load cut short */
        interrupt_uninstall();
        return rc;
    }
    viewer vw;
    rc = lead ? open_window(&vw, &o, &s) : follow_open(&vw, &o, &s);
    if (ranks > 1 && !rtrt_dist_agree(rc == EXIT_OK) && rc == EXIT_OK) rc = EXIT_RUNTIME;
    if (rc == EXIT_OK && ranks > 1) rc = dist_open(&vw);
    int opened = rc == EXIT_OK;
    if (opened) rc = lead ? frame_loop(&vw) : follow_loop(&vw);
    if (opened && lead) {
        if (rc == EXIT_OK && vw.dhi) dist_quit(); /* a failed frame ended every rank's loop already */
        /* a failed submit still ends with the screenshot and figures asked for */
        if (o.screenshot) screenshot(&vw, o.screenshot);
        if ((o.frames > 0 || o.benchmark_camera) && print_figures(&vw) && rc == EXIT_OK) rc = EXIT_RUNTIME;
    }
    dist_close(&vw);
    close_window(&vw);
    cli_setup_destroy(&s);
    if (lead) SDL_Quit();
    if (interrupt_signal()) {
        fprintf(stderr, "rtrt view: interrupted by signal %d\n", interrupt_signal());
        rc = interrupt_exit_code();
    }
    /* the handlers live in this module, which rtrt unloads after we return */
    interrupt_uninstall();
    /* every worker must be gone: the pool joins them in cli_setup_destroy
     * (under mpirun Open MPI's own threads live on to MPI_Finalize) */
    int left = ranks > 1 ? 1 : count_threads();
    if (left > 1) {
        fprintf(stderr, "rtrt view: %d threads still running at exit\n", left - 1);
        if (rc == EXIT_OK) rc = EXIT_RUNTIME;
    }
    return rc;
}

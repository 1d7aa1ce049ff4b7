/* setup.c — from parsed options to a context, a scene and a first frame.
 * The input's kind is rtrt_file_kind_of's (one place decides it); each kind
 * has its own step below, then the command line's camera and volume
 * options apply to whatever was loaded. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "interrupt.h"
#include "progress.h"
#include "vmath.h"

/* The background and ambient light the tool gives a volume or a mesh alone
 * (a scene file brings its own). */
static const rtrt_vec3 plain_background = {0.06f, 0.07f, 0.09f};
static const rtrt_ambient plain_ambient = {{0.30f, 0.30f, 0.33f}, {0.10f, 0.09f, 0.08f}, {0, 1, 0}};

rtrt_vec3 cli_volume_background(int mip) { return mip ? (rtrt_vec3){0, 0, 0} : plain_background; }

/* A loader's warning, as the command's own line on stderr. */
static void warn_line(void *user, const char *message)
{
    const cli_options *o = user;
    fprintf(stderr, "rtrt %s: warning: %s\n", o->command_name, message);
}

/* A failure: one line (what, then the library's message), nothing kept. */
static int fail(const cli_options *o, cli_setup *s, const char *what, int rc)
{
    const char *why = rtrt_context_last_error(s->ctx);
    if (what)
        cli_error(o, "%s%s%s", what, *why ? ": " : "", why);
    else
        cli_error(o, "%s", why);
    cli_setup_destroy(s);
    return rc;
}

/* ---- volume styles ---- */

/* The command line's volume options over a style: what they say replaces,
 * what they leave out stays (the default for a volume alone, the file's
 * for a scene file's volumes). */
static void style_from_options(rtrt_volume_style *vs, const rtrt_volume *v, void *user)
{
    const cli_options *o = user;
    (void)v;
    if (o->mip) vs->mode = RTRT_VOLUME_MIP;
    if (o->iso_n) {
        vs->mode = RTRT_VOLUME_ISOSURFACE;
        vs->iso_count = o->iso_n;
        for (int i = 0; i < o->iso_n; i++) vs->iso[i] = o->iso[i];
    }
    for (int i = 0; i < o->iso_color_n; i++) vs->iso_color[i] = o->iso_color[i];
    for (int i = 0; i < o->iso_opacity_n; i++) vs->iso_opacity[i] = o->iso_opacity[i];
    if (o->have_window) {
        vs->window_lo = o->window[0];
        vs->window_hi = o->window[1];
    }
    if (o->clip_enabled) {
        vs->clip_enabled = 1;
        vs->clip_lo = (rtrt_vec3){o->clip[0], o->clip[1], o->clip[2]};
        vs->clip_hi = (rtrt_vec3){o->clip[3], o->clip[4], o->clip[5]};
    }
    if (o->no_macrocells) vs->no_macrocells = 1;
    if (o->have_time) vs->time = o->time;
}

/* --mip-step on every volume: a setting beside the style (the style is a
 * value struct whose layout the library keeps). 0, or an exit status. */
static int mip_step_from_options(const cli_options *o, cli_setup *s)
{
    if (!o->have_mip_step) return 0;
    uint32_t n = rtrt_scene_volume_count(s->scene);
    for (uint32_t id = 0; id < n; id++)
        if (rtrt_scene_set_volume_mip_step(s->scene, id, o->mip_step)) {
            cli_error(o, "volume %u: %s", id, rtrt_context_last_error(s->ctx));
            return EXIT_USAGE;
        }
    return 0;
}

static int options_style_volumes(const cli_options *o)
{
    return o->mip || o->iso_n || o->iso_color_n || o->iso_opacity_n || o->have_window || o->clip_enabled ||
           o->no_macrocells || o->have_time || o->have_mip_step;
}

int cli_setup_restyle(const cli_options *o, cli_setup *s, cli_style_edit edit, void *user)
{
    uint32_t n = rtrt_scene_volume_count(s->scene);
    for (uint32_t id = 0; id < n; id++) {
        const rtrt_volume *v;
        rtrt_volume_style st;
        if (rtrt_scene_get_volume(s->scene, id, &v, &st)) return EXIT_RUNTIME;
        edit(&st, v, user);
        if (rtrt_scene_set_volume_style(s->scene, id, &st)) {
            cli_error(o, "volume %u: %s", id, rtrt_context_last_error(s->ctx));
            return EXIT_RUNTIME;
        }
    }
    return 0;
}

int cli_setup_first_style(const cli_setup *s, rtrt_volume_style *style)
{
    return rtrt_scene_volume_count(s->scene) && rtrt_scene_get_volume(s->scene, 0, NULL, style) == RTRT_OK ? 0 : -1;
}

/* ---- DVR, slices, colour maps (issue 14): a pass over every volume ---- */

static int options_dvr_volumes(const cli_options *o)
{
    return o->dvr || o->tf || o->have_step || o->have_tf_shift || o->no_early_termination || o->have_early_stop || o->slice_axis ||
           o->have_slice_plane || o->have_colormap;
}

typedef struct dvr_edit {
    const cli_options *o;
    cli_setup *s;
    const rtrt_transfer_function *tf;
    uint32_t id; /* the volume being edited (restyle visits them in order) */
} dvr_edit;

static void style_dvr(rtrt_volume_style *vs, const rtrt_volume *v, void *user)
{
    dvr_edit *e = user;
    const cli_options *o = e->o;
    uint32_t id = e->id++;
    if (e->tf) vs->tf = e->tf;
    if (o->dvr) vs->mode = RTRT_VOLUME_DVR;
    if (o->have_step) vs->step = o->step;
    if (o->have_tf_shift) vs->tf_shift = o->tf_shift;
    if (o->no_early_termination) vs->no_early_termination = 1;
    if (o->have_early_stop) vs->early_stop = o->early_stop > 1.0f ? 1.0f : o->early_stop;
    if (o->have_colormap) vs->colormap = o->colormap;
    if (o->slice_axis || o->have_slice_plane) {
        vs->mode = RTRT_VOLUME_SLICE;
        if (o->have_slice_plane) {
            vs->slice_normal = o->slice_plane_n;
            vs->slice_offset = o->slice_plane_d;
        } else {
            rtrt_vec3 lo, hi;
            rtrt_scene_volume_bounds(e->s->scene, id, &lo, &hi);
            float l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
            int a = o->slice_axis - 1;
            vs->slice_normal = (rtrt_vec3){a == 0, a == 1, a == 2};
            vs->slice_offset = l[a] + o->slice_frac * (h[a] - l[a]);
        }
        if (!o->have_window) { /* a slice shows the whole value range */
            float mn, mx;
            rtrt_volume_info(v, NULL, &mn, &mx, NULL);
            vs->window_lo = mn;
            vs->window_hi = mx > mn ? mx : mn + 1.0f;
        }
    }
}

/* The transfer function --tf names (a preset, else a ParaView file; ramp
 * by default, over the first volume's range), owned by the scene. */
static int make_tf(const cli_options *o, cli_setup *s, const rtrt_transfer_function **out)
{
    *out = NULL;
    if (!o->tf && !o->dvr) return 0;
    const char *name = o->tf ? o->tf : "ramp";
    float mn = 0.0f, mx = 1.0f;
    const rtrt_volume *v;
    if (rtrt_scene_get_volume(s->scene, 0, &v, NULL) == RTRT_OK) rtrt_volume_info(v, NULL, &mn, &mx, NULL);
    rtrt_transfer_function *tf = NULL;
    rtrt_status st = rtrt_transfer_function_preset(s->ctx, name, mn, mx > mn ? mx : mn + 1.0f, &tf);
    int is_file = strchr(name, '.') || strchr(name, '/');
    if (st && is_file) st = rtrt_transfer_function_load(s->ctx, name, &tf);
    if (st) {
        if (is_file)
            cli_error(o, "--tf: %s", rtrt_context_last_error(s->ctx));
        else
            cli_error(o, "--tf %s: not a preset (%s) nor a file (a .json path)", name, rtrt_transfer_function_presets());
        return is_file ? EXIT_RUNTIME : EXIT_USAGE;
    }
    if (rtrt_scene_adopt_transfer_function(s->scene, tf)) {
        rtrt_transfer_function_destroy(tf);
        cli_error(o, "%s", rtrt_context_last_error(s->ctx));
        return EXIT_RUNTIME;
    }
    *out = tf;
    return 0;
}

static int setup_dvr(const cli_options *o, cli_setup *s)
{
    if (!options_dvr_volumes(o)) return 0;
    if (rtrt_scene_volume_count(s->scene) == 0) {
        cli_error(o, "--dvr, --tf, --step, --tf-shift, --slice, --slice-plane and --colormap need a volume");
        return EXIT_USAGE;
    }
    dvr_edit e = {o, s, NULL, 0};
    int rc = make_tf(o, s, &e.tf);
    if (!rc) rc = cli_setup_restyle(o, s, style_dvr, &e);
    if (!rc && s->volume && (o->dvr || o->slice_axis || o->have_slice_plane))
        rtrt_scene_set_background(s->scene, cli_volume_background(1));
    return rc;
}

/* --view and --ortho over the input's camera. */
static void setup_view(const cli_options *o, cli_setup *s, rtrt_camera *cam)
{
    if (o->have_view) {
        rtrt_vec3 lo, hi;
        rtrt_scene_bounds(s->scene, &lo, &hi);
        /* as the default framing: NIfTI is RAS (z up), raw and NRRD stacks have rows down */
        int rows_down = !o->input || rtrt_file_kind_of(o->input) != RTRT_FILE_NIFTI;
        *cam = rtrt_camera_view(lo, hi, RTRT_DEFAULT_FOV_DEG, o->view, rows_down, o->ortho);
    } else if (o->ortho) {
        cam->ortho = 1;
    }
}

/* ---- one step per input kind: each fills s->scene and the camera ---- */

static int setup_room(const cli_options *o, cli_setup *s, rtrt_camera *cam)
{
    if (rtrt_scene_create_default(s->ctx, &s->scene)) return fail(o, s, "cannot build the default scene", EXIT_RUNTIME);
    /* the room comes committed with the BVH: another backend is built now */
    if (o->have_accel && rtrt_scene_set_accel(s->scene, o->accel)) return fail(o, s, "cannot build the scene", EXIT_RUNTIME);
    *cam = (rtrt_camera){{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, CLI_ROOM_FOV_DEG};
    return 0;
}

static int load_volume(const cli_options *o, cli_setup *s, rtrt_volume **v)
{
    if (o->spacing[0] > 0 && !o->have_dims) {
        cli_error(o, "--spacing describes a raw volume; %s carries its own spacing", o->input);
        cli_setup_destroy(s);
        return EXIT_USAGE;
    }
    rtrt_status st;
    if (o->have_dims) {
        rtrt_volume_desc d = {{o->dims[0], o->dims[1], o->dims[2]},
                              o->type,
                              {o->spacing[0], o->spacing[1], o->spacing[2]},
                              o->big_endian,
                              o->no_bricking,
                              (size_t)o->header_bytes};
        st = rtrt_volume_load_raw(s->ctx, o->input, &d, v);
    } else {
        st = rtrt_volume_load(s->ctx, o->input, o->no_bricking, v);
    }
    return st ? fail(o, s, NULL, EXIT_RUNTIME) : 0;
}

/* A volume alone in an empty scene, in its default style with the command
 * line's options, framed from a view that suits the file's axes. */
static int setup_volume(const cli_options *o, cli_setup *s, rtrt_file_kind kind, rtrt_camera *cam)
{
    rtrt_volume *v = NULL;
    int rc = load_volume(o, s, &v);
    if (rc) return rc;
    rtrt_volume_style vs = rtrt_volume_style_default(v);
    style_from_options(&vs, v, (void *)o);
    if (o->have_time && o->time >= rtrt_volume_steps(v)) {
        cli_error(o, "--time %d: %s has %d time step%s (0..%d)", o->time, o->input, rtrt_volume_steps(v),
                  rtrt_volume_steps(v) == 1 ? "" : "s", rtrt_volume_steps(v) - 1);
        rtrt_volume_destroy(v);
        cli_setup_destroy(s);
        return EXIT_USAGE;
    }
    /* where the file puts voxel (0,0,0) (its matrix's translation), unless
     * --origin says otherwise: a scan sits in its own world coordinates */
    double m[16];
    rtrt_world_space space = rtrt_volume_get_transform(v, m);
    rtrt_vec3 origin = o->have_origin ? (rtrt_vec3){o->origin[0], o->origin[1], o->origin[2]}
                                      : (rtrt_vec3){(float)m[3], (float)m[7], (float)m[11]};
    uint32_t id;
    if (rtrt_scene_create(s->ctx, &s->scene) || (o->have_accel && rtrt_scene_set_accel(s->scene, o->accel)) ||
        rtrt_scene_adopt_volume(s->scene, v, origin, &vs, &id)) {
        rtrt_volume_destroy(v); /* not adopted: still ours */
        return fail(o, s, "cannot place the volume", EXIT_RUNTIME);
    }
    if ((rc = mip_step_from_options(o, s))) {
        cli_setup_destroy(s);
        return rc;
    }
    s->volume = v;
    rtrt_scene_set_background(s->scene, cli_volume_background(o->mip));
    rtrt_scene_set_ambient(s->scene, &plain_ambient);
    if (rtrt_scene_commit(s->scene)) return fail(o, s, "cannot commit the scene", EXIT_RUNTIME);
    rtrt_vec3 lo, hi;
    rtrt_scene_bounds(s->scene, &lo, &hi);
    /* NIfTI is RAS (z up, y to the face), DICOM LPS (z up, -y to the face),
     * a NRRD says which; a raw or plain NRRD slice stack most often has
     * image rows running down (y down) and slices along z */
    if (kind == RTRT_FILE_NIFTI || space == RTRT_WORLD_RAS)
        *cam = rtrt_camera_frame_bounds_from(lo, hi, RTRT_DEFAULT_FOV_DEG, (rtrt_vec3){0.55f, 0.8f, 0.25f},
                                             (rtrt_vec3){0, 0, 1});
    else if (space == RTRT_WORLD_LPS)
        *cam = rtrt_camera_frame_bounds_from(lo, hi, RTRT_DEFAULT_FOV_DEG, (rtrt_vec3){-0.55f, -0.8f, 0.25f},
                                             (rtrt_vec3){0, 0, 1});
    else
        *cam = rtrt_camera_frame_bounds_from(lo, hi, RTRT_DEFAULT_FOV_DEG, (rtrt_vec3){-0.55f, -0.25f, 0.8f},
                                             (rtrt_vec3){0, -1, 0});
    return 0;
}

/* A scene file: its camera and render settings where the command line says
 * nothing; the command line's volume options over its volumes' styles. */
static int setup_scene_file(const cli_options *o, cli_setup *s, rtrt_camera *cam)
{
    rtrt_scene_settings set;
    rtrt_scene_load_desc sd = {o->strict, warn_line, (void *)o, o->have_accel, o->accel};
    if (rtrt_scene_load_with(s->ctx, o->input, &sd, &s->scene, &set)) return fail(o, s, NULL, EXIT_RUNTIME);
    rtrt_vec3 lo, hi;
    rtrt_scene_bounds(s->scene, &lo, &hi);
    *cam = set.have_camera ? set.camera : rtrt_camera_frame_bounds(lo, hi, RTRT_DEFAULT_FOV_DEG);
    if (!o->have_size && set.width) s->width = set.width, s->height = set.height;
    s->spp = set.spp;
    s->max_depth = set.max_depth;
    s->no_shadows = set.shadows == 0;
    if (options_style_volumes(o)) {
        int rc = cli_setup_restyle(o, s, style_from_options, (void *)o);
        if (!rc) rc = mip_step_from_options(o, s);
        if (rc) {
            cli_setup_destroy(s);
            return rc;
        }
    }
    return 0;
}

/* A mesh alone: its own materials, a camera that frames it (and a key
 * light, added with the camera's). */
static int setup_mesh(const cli_options *o, cli_setup *s, rtrt_camera *cam)
{
    if (rtrt_scene_create(s->ctx, &s->scene) || (o->have_accel && rtrt_scene_set_accel(s->scene, o->accel)))
        return fail(o, s, "cannot create a scene", EXIT_RUNTIME);
    rtrt_mesh_load_desc md = {.strict = o->strict, .warn = warn_line, .warn_user = (void *)o};
    if (rtrt_scene_load_mesh(s->scene, o->input, &md) || rtrt_scene_commit(s->scene))
        return fail(o, s, NULL, EXIT_RUNTIME);
    rtrt_scene_set_background(s->scene, plain_background);
    rtrt_scene_set_ambient(s->scene, &plain_ambient);
    rtrt_vec3 lo, hi;
    rtrt_scene_bounds(s->scene, &lo, &hi);
    *cam = rtrt_camera_frame_bounds(lo, hi, RTRT_DEFAULT_FOV_DEG);
    return 0;
}

static int setup_input(const cli_options *o, cli_setup *s, rtrt_camera *cam, int *key_light)
{
    if (!o->input) return setup_room(o, s, cam);
    /* --dims makes any file a raw volume (the data sets have no extension) */
    rtrt_file_kind kind = o->have_dims ? RTRT_FILE_RAW_VOLUME : rtrt_file_kind_of(o->input);
    switch (kind) {
    case RTRT_FILE_NIFTI:
    case RTRT_FILE_NRRD:
    case RTRT_FILE_DICOM: return setup_volume(o, s, kind, cam);
    case RTRT_FILE_RAW_VOLUME:
        if (o->have_dims) return setup_volume(o, s, kind, cam);
        cli_error(o, "%s: a raw volume needs --dims XxYxZ (and --type)", o->input);
        cli_setup_destroy(s);
        return EXIT_USAGE;
    case RTRT_FILE_SCENE: return setup_scene_file(o, s, cam);
    case RTRT_FILE_MESH: *key_light = 1; return setup_mesh(o, s, cam);
    case RTRT_FILE_UNKNOWN: break;
    }
    cli_error(o,
              "%s: unknown input type (scenes: .json; meshes: .obj, .ply, .gltf, .glb, .stl, ...; volumes: .nrrd, "
              ".nhdr, .nii, .nii.gz, a DICOM directory or .dcm, or raw with --dims)",
              o->input);
    cli_setup_destroy(s);
    return EXIT_RUNTIME;
}

/* Key light from above and to the left of the viewer. */
rtrt_light cli_key_light_for(rtrt_camera cam)
{
    rtrt_vec3 fwd = vm_norm(vm_sub(cam.look, cam.eye)), up = vm_norm(cam.up);
    rtrt_vec3 right = vm_norm(vm_cross(fwd, up));
    rtrt_vec3 dir = vm_norm(vm_add(fwd, vm_add(vm_scale(right, 0.45f), vm_scale(up, -0.6f))));
    return (rtrt_light){RTRT_LIGHT_DIRECTIONAL, {0, 0, 0}, dir, {0.85f, 0.83f, 0.8f}};
}

int cli_setup_create(const cli_options *o, cli_setup *s)
{
    memset(s, 0, sizeof *s);
    /* render runs each parallel step once (the build, a frame, the PNG's
     * bands), and the main thread works alone in between: workers that
     * spin 20000 pauses after each step took its cores from it and were
     * CPU time for nothing, so they go to sleep at once (a wake-up costs
     * microseconds a step). bench and view keep the automatic spin: frame
     * after frame, the spin is what keeps their barrier fast (info too, not
     * measured on the 1M knot's build). */
    rtrt_context_desc cd = {o->threads, o->command == CMD_RENDER ? 1 : 0};
    progress_for_loads(o, &cd); /* a bar on a terminal for loads over a second */
    rtrt_status st = rtrt_context_create(&cd, &s->ctx);
    if (st) {
        cli_error(o, "cannot start %d worker threads: %s", o->threads, rtrt_status_string(st));
        return EXIT_RUNTIME;
    }
    if (o->have_accel && !rtrt_accel_available(o->accel)) {
        cli_error(o, "--accel %s: not available: rtrt was built without Embree 3 (Debian: libembree-dev)",
                  rtrt_accel_name(o->accel));
        rtrt_context_destroy(s->ctx);
        memset(s, 0, sizeof *s);
        return EXIT_RUNTIME;
    }
    interrupt_watch(s->ctx); /* SIGINT/SIGTERM cancel loads and frames from here on */
    s->width = o->width;
    s->height = o->height;
    rtrt_camera cam;
    int key_light = 0, rc = setup_input(o, s, &cam, &key_light);
    if (rc) return rc;
    if ((rc = setup_dvr(o, s))) {
        cli_setup_destroy(s);
        return rc;
    }
    setup_view(o, s, &cam);
    if (o->have_eye) cam.eye = o->eye;
    if (o->have_look) cam.look = o->look;
    if (o->have_up) cam.up = o->up;
    if (o->have_fov) cam.fov_deg = o->fov;
    s->camera = cam;
    s->key_light = -1;
    if ((s->volume && !o->mip) || key_light) {
        rtrt_light key = cli_key_light_for(cam);
        rtrt_scene_counts counts;
        rtrt_scene_count(s->scene, &counts);
        s->key_light = (int)counts.lights;
        /* the scene is committed; lights are not part of the BVH */
        if (rtrt_scene_add_light(s->scene, &key)) return fail(o, s, "cannot add the light", EXIT_RUNTIME);
    }
    s->frame = (rtrt_frame_desc){cam,
                                 o->schedule,
                                 o->max_depth ? o->max_depth : s->max_depth,
                                 o->no_shadows || s->no_shadows,
                                 o->spp ? o->spp : s->spp,
                                 0,
                                 o->aovs,
                                 o->no_job_timing,
                                 o->shade};
    return EXIT_OK;
}

void cli_setup_destroy(cli_setup *s)
{
    rtrt_scene_destroy(s->scene); /* and a volume alone with it: the scene adopted it */
    interrupt_watch(NULL);
    rtrt_context_destroy(s->ctx);
    memset(s, 0, sizeof *s);
}

/* setup.c — from parsed options to a context, a scene and a first frame. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/core/vec.h"
#include "cli.h"
#include "interrupt.h"
#include "../src/core/text.h"

static int is_volume_file(const cli_options *o)
{
    const char *p = o->input;
    return o->have_dims || text_has_suffix(p, ".nii") || text_has_suffix(p, ".nii.gz") || text_has_suffix(p, ".hdr") ||
           text_has_suffix(p, ".nrrd") || text_has_suffix(p, ".nhdr");
}

/* The palette for isosurfaces without --iso-color: skin, bone, then two accents. */
static const rtrt_vec3 iso_palette[RTRT_MAX_ISOVALUES] = {
    {0.90f, 0.70f, 0.58f}, {0.95f, 0.93f, 0.86f}, {0.85f, 0.35f, 0.30f}, {0.35f, 0.55f, 0.90f}};

/* A loader's warning, as the command's own line on stderr. */
static void warn_line(void *user, const char *message)
{
    const cli_options *o = user;
    fprintf(stderr, "rtrt %s: warning: %s\n", o->command_name, message);
}

static int fail(const cli_options *o, cli_setup *s, const char *what)
{
    cli_error(o, "%s%s%s", what, *rtrt_context_last_error(s->ctx) ? ": " : "", rtrt_context_last_error(s->ctx));
    cli_setup_destroy(s);
    return EXIT_RUNTIME;
}

int cli_setup_create(const cli_options *o, cli_setup *s)
{
    memset(s, 0, sizeof *s);
    rtrt_context_desc cd = {o->threads, 0};
    rtrt_status st = rtrt_context_create(&cd, &s->ctx);
    if (st) {
        cli_error(o, "cannot start %d worker threads: %s", o->threads, rtrt_status_string(st));
        return EXIT_RUNTIME;
    }
    interrupt_watch(s->ctx); /* SIGINT/SIGTERM cancel loads and frames from here on */
    rtrt_camera cam = {{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, 55.0f};
    int key_light = 0;
    s->width = o->width;
    s->height = o->height;
    if (!o->input) {
        if (rtrt_scene_create_default(s->ctx, &s->scene)) return fail(o, s, "cannot build the default scene");
    } else if (is_volume_file(o)) {
        if (o->spacing[0] > 0 && !o->have_dims) {
            cli_error(o, "--spacing describes a raw volume; %s carries its own spacing", o->input);
            cli_setup_destroy(s);
            return EXIT_USAGE;
        }
        if (o->have_dims) {
            rtrt_volume_desc d = {{o->dims[0], o->dims[1], o->dims[2]},
                                  o->type,
                                  {o->spacing[0], o->spacing[1], o->spacing[2]},
                                  o->big_endian,
                                  o->no_bricking,
                                  (size_t)o->header_bytes};
            st = rtrt_volume_load_raw(s->ctx, o->input, &d, &s->volume);
        } else {
            st = rtrt_volume_load(s->ctx, o->input, o->no_bricking, &s->volume);
        }
        if (st) {
            cli_error(o, "%s", rtrt_context_last_error(s->ctx));
            cli_setup_destroy(s);
            return EXIT_RUNTIME;
        }
        rtrt_volume_desc info;
        float vmin, vmax;
        rtrt_volume_info(s->volume, &info, &vmin, &vmax, NULL);
        rtrt_volume_style *vs = &s->style;
        memset(vs, 0, sizeof *vs);
        vs->mode = o->mip ? RTRT_VOLUME_MIP : RTRT_VOLUME_ISOSURFACE;
        vs->iso_count = o->iso_n ? o->iso_n : 1;
        for (int i = 0; i < vs->iso_count; i++) {
            vs->iso[i] = o->iso_n ? o->iso[i] : floorf(vmin + 0.2f * (vmax - vmin)) + 0.5f;
            vs->iso_color[i] = i < o->iso_color_n ? o->iso_color[i] : iso_palette[i];
            vs->iso_opacity[i] = i < o->iso_opacity_n ? o->iso_opacity[i] : 1.0f;
        }
        /* default window: the bottom 5 % of the range (air and noise) shows black */
        vs->window_lo = o->have_window ? o->window[0] : vmin + 0.05f * (vmax - vmin);
        vs->window_hi = o->have_window ? o->window[1] : (vmax > vmin ? vmax : vmin + 1.0f);
        vs->clip_enabled = o->clip_enabled;
        vs->clip_lo = (rtrt_vec3){o->clip[0], o->clip[1], o->clip[2]};
        vs->clip_hi = (rtrt_vec3){o->clip[3], o->clip[4], o->clip[5]};
        vs->no_macrocells = o->no_macrocells;
        if (rtrt_scene_create(s->ctx, &s->scene) ||
            rtrt_scene_add_volume(s->scene, s->volume, (rtrt_vec3){0, 0, 0}, vs, &s->volume_id))
            return fail(o, s, "cannot place the volume");
        rtrt_scene_set_background(s->scene, o->mip ? (rtrt_vec3){0, 0, 0} : (rtrt_vec3){0.06f, 0.07f, 0.09f});
        rtrt_ambient amb = {{0.30f, 0.30f, 0.33f}, {0.10f, 0.09f, 0.08f}, {0, 1, 0}};
        rtrt_scene_set_ambient(s->scene, &amb);
        rtrt_vec3 lo, hi;
        if (rtrt_scene_commit(s->scene)) return fail(o, s, "cannot commit the scene");
        rtrt_scene_bounds(s->scene, &lo, &hi);
        /* NIfTI is RAS (z up, y to the face); a raw or NRRD slice stack most
         * often has image rows running down (y down) and slices along z */
        int nifti = !o->have_dims && (text_has_suffix(o->input, ".nii") || text_has_suffix(o->input, ".nii.gz") ||
                                      text_has_suffix(o->input, ".hdr"));
        cam = nifti ? rtrt_camera_frame_bounds_from(lo, hi, 40.0f, (rtrt_vec3){0.55f, 0.8f, 0.25f}, (rtrt_vec3){0, 0, 1})
                    : rtrt_camera_frame_bounds_from(lo, hi, 40.0f, (rtrt_vec3){-0.55f, -0.25f, 0.8f}, (rtrt_vec3){0, -1, 0});
    } else if (text_has_suffix(o->input, ".json") || text_has_suffix(o->input, ".yaml") ||
               text_has_suffix(o->input, ".yml")) {
        rtrt_scene_settings set;
        rtrt_scene_load_desc sd = {o->strict, warn_line, (void *)o};
        if (rtrt_scene_load_with(s->ctx, o->input, &sd, &s->scene, &set)) {
            cli_error(o, "%s", rtrt_context_last_error(s->ctx));
            cli_setup_destroy(s);
            return EXIT_RUNTIME;
        }
        rtrt_vec3 lo, hi;
        rtrt_scene_bounds(s->scene, &lo, &hi);
        cam = set.have_camera ? set.camera : rtrt_camera_frame_bounds(lo, hi, 40.0f);
        /* the file's render settings, where the command line says nothing */
        if (!o->have_size && set.width) s->width = set.width, s->height = set.height;
        s->spp = set.spp;
        s->max_depth = set.max_depth;
        s->no_shadows = set.shadows == 0;
    } else if (text_has_suffix(o->input, ".raw")) {
        /* assimp claims .raw for triangle lists; here it is what volumes are called */
        cli_error(o, "%s: a raw volume needs --dims XxYxZ (and --type)", o->input);
        cli_setup_destroy(s);
        return EXIT_USAGE;
    } else if (rtrt_mesh_format_supported(o->input)) {
        /* a mesh alone: its own materials, a key light, a camera that frames it */
        if (rtrt_scene_create(s->ctx, &s->scene)) return fail(o, s, "cannot create a scene");
        rtrt_mesh_load_desc md = {.strict = o->strict, .warn = warn_line, .warn_user = (void *)o};
        if (rtrt_scene_load_mesh(s->scene, o->input, &md) || rtrt_scene_commit(s->scene)) {
            cli_error(o, "%s", rtrt_context_last_error(s->ctx));
            cli_setup_destroy(s);
            return EXIT_RUNTIME;
        }
        rtrt_scene_set_background(s->scene, (rtrt_vec3){0.06f, 0.07f, 0.09f});
        rtrt_ambient amb = {{0.30f, 0.30f, 0.33f}, {0.10f, 0.09f, 0.08f}, {0, 1, 0}};
        rtrt_scene_set_ambient(s->scene, &amb);
        rtrt_vec3 lo, hi;
        rtrt_scene_bounds(s->scene, &lo, &hi);
        cam = rtrt_camera_frame_bounds(lo, hi, 40.0f);
        key_light = 1;
    } else {
        cli_error(o,
                  "%s: unknown input type (scenes: .json; meshes: .obj, .ply, .gltf, .glb, .stl, ...; volumes: .nrrd, "
                  ".nhdr, .nii, .nii.gz, or raw with --dims)",
                  o->input);
        cli_setup_destroy(s);
        return EXIT_RUNTIME;
    }
    if (o->have_eye) cam.eye = o->eye;
    if (o->have_look) cam.look = o->look;
    if (o->have_up) cam.up = o->up;
    if (o->have_fov) cam.fov_deg = o->fov;
    s->camera = cam;
    if ((s->volume && !o->mip) || key_light) {
        /* key light from above and to the left of the viewer */
        vec3 eye = v3(cam.eye.x, cam.eye.y, cam.eye.z), look = v3(cam.look.x, cam.look.y, cam.look.z);
        vec3 fwd = v3_norm(v3_sub(look, eye)), up = v3_norm(v3(cam.up.x, cam.up.y, cam.up.z));
        vec3 right = v3_norm(v3_cross(fwd, up));
        vec3 dir = v3_norm(v3_add(fwd, v3_add(v3_scale(right, 0.45f), v3_scale(up, -0.6f))));
        rtrt_light key = {RTRT_LIGHT_DIRECTIONAL, {0, 0, 0}, {dir.x, dir.y, dir.z}, {0.85f, 0.83f, 0.8f}};
        /* the scene is committed; lights are not part of the BVH */
        if (rtrt_scene_add_light(s->scene, &key)) return fail(o, s, "cannot add the light");
    }
    s->frame = (rtrt_frame_desc){cam,
                                 o->schedule,
                                 o->max_depth ? o->max_depth : s->max_depth,
                                 o->no_shadows || s->no_shadows,
                                 o->spp ? o->spp : s->spp,
                                 0,
                                 o->aovs,
                                 o->no_job_timing};
    return EXIT_OK;
}

void cli_setup_destroy(cli_setup *s)
{
    rtrt_scene_destroy(s->scene);
    rtrt_volume_destroy(s->volume);
    interrupt_watch(NULL);
    rtrt_context_destroy(s->ctx);
    memset(s, 0, sizeof *s);
}

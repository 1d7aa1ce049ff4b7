/* frame_state.c — the per-frame snapshot: defaults, validation, camera
 * basis and volume styles, in one place for every driver. */
#include "frame_state.h"

#include <string.h>

#include "../core/memory.h"
#include "../core/text.h"
#include "../volume/volume_cellmask.h"

int frame_state_init(frame_state *fs, uint32_t volume_count)
{
    memset(fs, 0, sizeof *fs);
    /* one spare entry: a scene without volumes still gets a valid pointer */
    fs->styles = mem_calloc(volume_count + 1, sizeof *fs->styles);
    fs->volume_count = volume_count;
    fs->cellmasks = mem_calloc(volume_count + 1, sizeof *fs->cellmasks);
    return fs->styles && fs->cellmasks ? 0 : -1;
}

void frame_state_prepare_cellmasks(frame_state *fs, const rtrt_scene *scene)
{
    if (!fs->cellmasks) return;
    for (uint32_t v = 0; v < fs->volume_count && v < scene->volumes_count; v++)
        volume_cellmask_prepare(&fs->cellmasks[v], &scene->volumes[v], &fs->styles[v]);
}

void frame_state_free(frame_state *fs)
{
    mem_free(fs->styles);
    fs->styles = NULL;
    if (fs->cellmasks)
        for (uint32_t v = 0; v < fs->volume_count; v++) volume_cellmask_free(fs->cellmasks[v]);
    mem_free(fs->cellmasks);
    fs->cellmasks = NULL;
    frame_cull *c = &fs->cull;
    mem_free(c->bits);
    mem_free(c->start);
    mem_free(c->key);
    mem_free(c->iso);
    mem_free(c->scratch);
    memset(c, 0, sizeof *c);
}

void frame_state_snapshot_scene(frame_state *fs, const rtrt_scene *scene)
{
    fs->shade.background = scene->background;
    fs->shade.ambient = scene->ambient;
    fs->cull.on = 0; /* the styles may have changed */
    for (uint32_t v = 0; v < fs->volume_count && v < scene->volumes_count; v++) fs->styles[v] = scene->volumes[v].style;
}

int frame_state_set_camera(frame_state *fs, const rtrt_camera *camera)
{
    camera_basis cb;
    if (camera_setup(camera, fs->width, fs->height, &cb)) return -1;
    fs->cam = cb;
    fs->cull.on = 0; /* built for another camera */
    return 0;
}

rtrt_status frame_state_build(frame_state *fs, rtrt_context *ctx, const rtrt_scene *scene, const rtrt_frame_desc *desc,
                              int width, int height)
{
    int spp = desc->spp > 0 ? desc->spp : RTRT_DEFAULT_SPP;
    if (spp > RTRT_MAX_SPP)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "spp %d is too large (at most %d)", desc->spp, RTRT_MAX_SPP);
    if ((desc->aovs & ~(RTRT_AOV_DEPTH | RTRT_AOV_NORMAL)) != 0)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown AOV bits 0x%x", desc->aovs);
    if (!rtrt_shade_mode_name(desc->shade))
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown shading mode %d", (int)desc->shade);
    fs->width = width;
    fs->height = height;
    if (frame_state_set_camera(fs, &desc->camera))
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT,
                        "degenerate camera: eye equals look, up is parallel to the view, or fov is outside (0,180)");
    fs->shade.max_depth = desc->max_depth > 0 ? desc->max_depth : RTRT_DEFAULT_MAX_DEPTH;
    fs->shade.shadows = !desc->no_shadows;
    fs->spp = spp;
    fs->sample_base = 0;
    fs->aovs = desc->aovs;
    fs->shade_mode = desc->shade;
    frame_state_snapshot_scene(fs, scene);
    return RTRT_OK;
}

void frame_state_copy(frame_state *dst, const frame_state *src)
{
    rtrt_volume_style *styles = dst->styles;
    volume_cellmask **cellmasks = dst->cellmasks;
    frame_cull cull = dst->cull;
    uint32_t n = dst->volume_count < src->volume_count ? dst->volume_count : src->volume_count;
    *dst = *src;
    dst->styles = styles;
    dst->cellmasks = cellmasks; /* dst's own, prepared (if ever) for dst's frames only */
    dst->cull = cull;           /* dst's own buffers, not yet filled: no culling until tile_cull_build */
    dst->cull.on = 0;
    dst->cull.key_len = 0;
    dst->volume_count = n;
    memcpy(styles, src->styles, n * sizeof *styles);
}

static const char *const shade_names[] = {
#define SHADE_NAME_(kind, name) name,
    RTRT_SHADE_LIST(SHADE_NAME_)
#undef SHADE_NAME_
};

TEXT_ENUM_NAMES(rtrt_shade_mode, RTRT_SHADE_COUNT, shade_names, rtrt_shade_mode_name, rtrt_shade_mode_parse)

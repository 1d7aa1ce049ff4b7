/* scene_query.c — read-only views of a scene for the layers above it (the
 * file loaders in io/), so they need the public header only, never the
 * scene's struct layout. */
#include "scene.h"

void rtrt_scene_get_ambient(const rtrt_scene *s, rtrt_ambient *out) { *out = s->ambient; }

rtrt_context *rtrt_scene_context(const rtrt_scene *s) { return s->ctx; }

int rtrt_scene_bvh_width(const rtrt_scene *s)
{
    if (!s->committed || s->use_embree || !s->bvh_built || s->tree.prim_count == 0) return 0;
    return s->wide8 ? 8 : 4;
}

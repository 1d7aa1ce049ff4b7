/* scene_warm.c — a committed scene's traversal data read into a core's
 * caches before a first frame.
 *
 * The master builds the scene (the BVH, the triangle packs, the shading
 * arrays) and the workers render it: in a one-shot render the frame is
 * the first time their cores see any of it, and its first tiles ran at
 * about half speed while the lines came over from the master's core. The
 * renderer has each worker read the arrays once, in the order traversal
 * meets them (tree, leaf packs, shading), while the master allocates the
 * frame buffers; a scene bigger than the budget has its first bytes of
 * each read (the top of the tree: nodes are root first). */
#include "scene_warm.h"

#include <stddef.h>

typedef struct budget {
    size_t left;
    unsigned sum;
} budget;

/* One byte of every 64-byte line of [p, p + bytes), within the budget. */
static void read_lines(budget *b, const void *p, size_t bytes)
{
    if (!p || bytes == 0 || b->left == 0) return;
    if (bytes > b->left) bytes = b->left;
    b->left -= bytes;
    const volatile unsigned char *c = p;
    unsigned sum = 0;
    for (size_t i = 0; i < bytes; i += 64) sum += c[i];
    b->sum += sum;
}

#define WARM_ARRAY_(b, s, name) read_lines(b, (s)->name, (size_t)(s)->name##_count * sizeof *(s)->name)

size_t scene_warm(const rtrt_scene *s, size_t max_bytes)
{
    budget b = {max_bytes, 0};
    if (!s->bvh_built || s->use_embree) {
        /* Embree's own tree: not ours to read */
    } else if (s->wide8) {
        read_lines(&b, s->tree8.nodes, (size_t)s->tree8.node_count * sizeof *s->tree8.nodes);
        WARM_ARRAY_(&b, s, tri8);
    } else {
        read_lines(&b, s->tree4.nodes, (size_t)s->tree4.node_count * sizeof *s->tree4.nodes);
        WARM_ARRAY_(&b, s, tri4);
    }
    WARM_ARRAY_(&b, s, materials);
    WARM_ARRAY_(&b, s, lights);
    WARM_ARRAY_(&b, s, tri_shading);
    WARM_ARRAY_(&b, s, normals);
    WARM_ARRAY_(&b, s, uvs);
    if (s->bvh_built) read_lines(&b, s->leaf_refs, (size_t)s->tree.prim_count * sizeof *s->leaf_refs);
#define WARM_SHAPE_(KIND, name, plural, shading, params) WARM_ARRAY_(&b, s, plural);
    RTRT_SHAPE_LIST(WARM_SHAPE_, RTRT_SHAPE_NO_PARAMS_)
#undef WARM_SHAPE_
    (void)b.sum;
    return max_bytes - b.left;
}

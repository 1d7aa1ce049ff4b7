/* camera.h — pinhole camera. Right-handed: the view looks from eye toward
 * look, up is projected to be the image's vertical, fov is vertical in
 * degrees, pixel (0,0) is the top-left corner of the image. */
#ifndef RTRT_CAMERA_H
#define RTRT_CAMERA_H

#include "../core/vec.h"
#include "rtrt.h"

typedef struct camera_basis {
    vec3 eye, right, up, fwd; /* right and up scaled to the image plane at distance 1 (ortho: half the view's width and height) */
    float inv_w, inv_h;
    int ortho;                /* rays parallel to fwd from the plane through eye */
} camera_basis;

/* Returns 0, or -1 if the camera is degenerate (eye == look, up parallel to view, bad fov). */
int camera_setup(const rtrt_camera *c, int width, int height, camera_basis *out);

/* The camera coordinates of a point q, in double: q - eye = a fwd +
 * b right + c up with a, b, c = (q - eye) . rows[0], [1], [2] over *det
 * (the rows r x u, u x f, f x r; det = f . (r x u)); the cull of tiles and
 * of isosurface pixels bound boxes through them. -1 where the basis is
 * degenerate. */
int camera_basis_rows(const camera_basis *cb, double rows[3][3], double *det);

/* Unit direction through image point (px, py) in pixels. */
static inline vec3 camera_dir(const camera_basis *cb, float px, float py)
{
    if (cb->ortho) return cb->fwd;
    float sx = 2.0f * px * cb->inv_w - 1.0f;
    float sy = 1.0f - 2.0f * py * cb->inv_h;
    return v3_norm(v3_add(cb->fwd, v3_add(v3_scale(cb->right, sx), v3_scale(cb->up, sy))));
}

/* Where the ray through image point (px, py) starts: the eye, or for an
 * orthographic camera that point's place on the plane through the eye. */
static inline vec3 camera_origin(const camera_basis *cb, float px, float py)
{
    if (!cb->ortho) return cb->eye;
    float sx = 2.0f * px * cb->inv_w - 1.0f;
    float sy = 1.0f - 2.0f * py * cb->inv_h;
    return v3_add(cb->eye, v3_add(v3_scale(cb->right, sx), v3_scale(cb->up, sy)));
}

#endif

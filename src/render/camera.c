/* camera.c — camera basis and the default framing of a bounding box. */
#include "camera.h"

#include <math.h>
#include <string.h>

static vec3 from_api(rtrt_vec3 v) { return v3(v.x, v.y, v.z); }

int camera_setup(const rtrt_camera *c, int width, int height, camera_basis *out)
{
    vec3 eye = from_api(c->eye), fwd = v3_sub(from_api(c->look), eye);
    if (!(v3_len(fwd) > 0.0f) || !(c->fov_deg > 0.0f && c->fov_deg < 180.0f) || width < 1 || height < 1) return -1;
    fwd = v3_norm(fwd);
    vec3 right = v3_cross(fwd, from_api(c->up));
    if (!(v3_len(right) > 1e-6f)) return -1;
    right = v3_norm(right);
    vec3 up = v3_cross(right, fwd);
    float th = tanf(c->fov_deg * 0.5f * 3.14159265358979f / 180.0f);
    float aspect = (float)width / (float)height;
    out->eye = eye;
    out->fwd = fwd;
    out->ortho = c->ortho != 0;
    if (out->ortho) {
        /* half the height: the given one, else the perspective view's at the look point */
        float half = c->ortho_height > 0.0f ? 0.5f * c->ortho_height : th * v3_len(v3_sub(from_api(c->look), eye));
        if (!(half > 0.0f) || !isfinite(half)) return -1;
        th = half;
    }
    out->right = v3_scale(right, th * aspect);
    out->up = v3_scale(up, th);
    out->inv_w = 1.0f / (float)width;
    out->inv_h = 1.0f / (float)height;
    return 0;
}

rtrt_camera rtrt_camera_frame_bounds(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg)
{
    return rtrt_camera_frame_bounds_from(lo, hi, fov_deg, (rtrt_vec3){0.55f, 0.35f, 0.76f}, (rtrt_vec3){0, 1, 0});
}

rtrt_camera rtrt_camera_frame_bounds_from(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg, rtrt_vec3 from, rtrt_vec3 up)
{
    if (!(fov_deg > 0.0f && fov_deg < 180.0f)) fov_deg = RTRT_DEFAULT_FOV_DEG;
    vec3 l = v3(lo.x, lo.y, lo.z), h = v3(hi.x, hi.y, hi.z);
    if (!(l.x <= h.x && l.y <= h.y && l.z <= h.z) || !isfinite(l.x + l.y + l.z + h.x + h.y + h.z)) {
        l = v3s(-1.0f);
        h = v3s(1.0f);
    }
    vec3 c = v3_scale(v3_add(l, h), 0.5f);
    vec3 dir = v3_norm(v3(from.x, from.y, from.z));
    vec3 u = v3_norm(v3(up.x, up.y, up.z));
    if (!(v3_len(v3_cross(dir, u)) > 1e-3f)) u = fabsf(dir.y) < 0.9f ? v3(0, 1, 0) : v3(0, 0, 1);
    vec3 right = v3_norm(v3_cross(v3_neg(dir), u));
    vec3 vup = v3_cross(right, v3_neg(dir));
    /* the nearest distance at which every corner of the box is inside the
     * vertical field of view (and so the horizontal one, for aspect >= 1) */
    float t = tanf(fov_deg * 0.5f * 3.14159265358979f / 180.0f) * 0.92f;
    float dist = 0.0f;
    for (int k = 0; k < 8; k++) {
        vec3 p = v3_sub(v3(k & 1 ? h.x : l.x, k & 2 ? h.y : l.y, k & 4 ? h.z : l.z), c);
        float depth = v3_dot(p, dir); /* towards the camera */
        float lat = maxf(fabsf(v3_dot(p, right)), fabsf(v3_dot(p, vup)));
        float need = depth + lat / t;
        dist = need > dist ? need : dist;
    }
    if (!(dist > 0.0f)) dist = 1.0f;
    vec3 eye = v3_madd(c, dir, dist);
    rtrt_camera cam = {{eye.x, eye.y, eye.z}, {c.x, c.y, c.z}, {vup.x, vup.y, vup.z}, fov_deg};
    return cam;
}

rtrt_status rtrt_view_preset_parse(const char *name, rtrt_view_preset *out)
{
    static const char *const names[] = {"axial", "coronal", "sagittal"};
    for (int i = 0; i < 3; i++)
        if (name && strcmp(name, names[i]) == 0) {
            *out = (rtrt_view_preset)i;
            return RTRT_OK;
        }
    return RTRT_ERR_INVALID_ARGUMENT;
}

rtrt_camera rtrt_camera_view(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg, rtrt_view_preset view, int rows_down, int ortho)
{
    rtrt_vec3 from = {0, 0, 1}, up = {0, rows_down ? -1.0f : 1.0f, 0};
    if (view == RTRT_VIEW_CORONAL) from = (rtrt_vec3){0, 1, 0}, up = (rtrt_vec3){0, 0, 1};
    if (view == RTRT_VIEW_SAGITTAL) from = (rtrt_vec3){1, 0, 0}, up = (rtrt_vec3){0, 0, 1};
    rtrt_camera c = rtrt_camera_frame_bounds_from(lo, hi, fov_deg, from, up);
    if (ortho) {
        /* the box's extent across the view, with the framing's margin */
        float ext[3] = {hi.x - lo.x, hi.y - lo.y, hi.z - lo.z};
        float w = view == RTRT_VIEW_SAGITTAL ? ext[1] : ext[0];
        float h = view == RTRT_VIEW_AXIAL ? ext[1] : ext[2];
        c.ortho = 1;
        c.ortho_height = (w > h ? w : h) * 1.08f;
        if (!(c.ortho_height > 0.0f)) c.ortho_height = 0.0f;
    }
    return c;
}

int camera_basis_rows(const camera_basis *cb, double rows[3][3], double *det)
{
    const double f[3] = {cb->fwd.x, cb->fwd.y, cb->fwd.z}, r[3] = {cb->right.x, cb->right.y, cb->right.z},
                 u[3] = {cb->up.x, cb->up.y, cb->up.z};
    const double *a[3] = {r, u, f}, *b[3] = {u, f, r}; /* row j: a[j] x b[j] */
    for (int j = 0; j < 3; j++) {
        rows[j][0] = a[j][1] * b[j][2] - a[j][2] * b[j][1];
        rows[j][1] = a[j][2] * b[j][0] - a[j][0] * b[j][2];
        rows[j][2] = a[j][0] * b[j][1] - a[j][1] * b[j][0];
    }
    *det = f[0] * rows[0][0] + f[1] * rows[0][1] + f[2] * rows[0][2];
    return fabs(*det) > 1e-12 && isfinite(*det) ? 0 : -1;
}

/* camera.c — camera basis and the default framing of a bounding box. */
#include "camera.h"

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
    out->right = v3_scale(right, th * aspect);
    out->up = v3_scale(up, th);
    out->inv_w = 1.0f / (float)width;
    out->inv_h = 1.0f / (float)height;
    return 0;
}

rtrt_camera rtrt_camera_frame_bounds(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg)
{
    if (!(fov_deg > 0.0f && fov_deg < 180.0f)) fov_deg = 40.0f;
    vec3 l = v3(lo.x, lo.y, lo.z), h = v3(hi.x, hi.y, hi.z);
    vec3 c = v3_scale(v3_add(l, h), 0.5f);
    float radius = 0.5f * v3_len(v3_sub(h, l));
    if (!(radius > 0.0f) || !isfinite(radius)) radius = 1.0f;
    /* distance at which the bounding sphere fits the vertical field of view */
    float dist = radius / sinf(fov_deg * 0.5f * 3.14159265358979f / 180.0f) * 1.05f;
    vec3 dir = v3_norm(v3(0.55f, 0.35f, 0.76f));
    vec3 eye = v3_madd(c, dir, dist);
    rtrt_camera cam = {{eye.x, eye.y, eye.z}, {c.x, c.y, c.z}, {0, 1, 0}, fov_deg};
    return cam;
}

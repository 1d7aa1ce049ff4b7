/* vmath.h — the little vector arithmetic the tool does on cameras (the key
 * light, the viewer's orbit), on the public rtrt_vec3: the library's own
 * vector header is internal. Same operations, same order, so a light the
 * tool places is bit for bit the one it placed before. */
#ifndef RTRT_APP_VMATH_H
#define RTRT_APP_VMATH_H

#include <math.h>

#include "rtrt.h"

static inline rtrt_vec3 vm_add(rtrt_vec3 a, rtrt_vec3 b) { return (rtrt_vec3){a.x + b.x, a.y + b.y, a.z + b.z}; }
static inline rtrt_vec3 vm_sub(rtrt_vec3 a, rtrt_vec3 b) { return (rtrt_vec3){a.x - b.x, a.y - b.y, a.z - b.z}; }
static inline rtrt_vec3 vm_scale(rtrt_vec3 a, float s) { return (rtrt_vec3){a.x * s, a.y * s, a.z * s}; }
/* a + b * s */
static inline rtrt_vec3 vm_madd(rtrt_vec3 a, rtrt_vec3 b, float s)
{
    return (rtrt_vec3){a.x + b.x * s, a.y + b.y * s, a.z + b.z * s};
}
static inline float vm_dot(rtrt_vec3 a, rtrt_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline rtrt_vec3 vm_cross(rtrt_vec3 a, rtrt_vec3 b)
{
    return (rtrt_vec3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
static inline float vm_len(rtrt_vec3 a) { return sqrtf(vm_dot(a, a)); }
/* a unit vector along a; a zero vector stays zero */
static inline rtrt_vec3 vm_norm(rtrt_vec3 a)
{
    float l = vm_len(a);
    return l > 0.0f ? vm_scale(a, 1.0f / l) : a;
}

#endif

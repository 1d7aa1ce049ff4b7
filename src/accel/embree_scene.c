/* embree_scene.c — the Embree 3 device, scene and single-ray queries behind
 * rtrt's `embree` backend (see embree_scene.h). */
#include "embree_scene.h"

#include <dlfcn.h>
#include <embree3/rtcore.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "../core/memory.h"

/* ---- libembree3, opened on the first embree scene ----
 *
 * No code links libembree3: it and the TBB it pulls in cost every process
 * ld.so relocations and static constructors at start (about a tenth of a
 * small scene's whole-process time), and only `--accel embree` uses them.
 * The functions below are looked up once, by the SONAME CMake found; their
 * types come from the declarations in rtcore.h, so a call through the table
 * is checked as a direct call would be. */
#ifndef RTRT_EMBREE_SONAME
#define RTRT_EMBREE_SONAME "libembree3.so.3"
#endif

#define EMBREE_API_LIST(X) \
    X(NewDevice) X(GetDeviceError) X(SetDeviceErrorFunction) X(SetDeviceMemoryMonitorFunction) \
    X(NewScene) X(SetSceneFlags) X(SetSceneBuildQuality) X(ReleaseScene) X(CommitScene) \
    X(NewGeometry) X(SetNewGeometryBuffer) X(SetGeometryBuildQuality) X(CommitGeometry) \
    X(AttachGeometry) X(ReleaseGeometry) X(SetGeometryUserPrimitiveCount) X(SetGeometryUserData) \
    X(SetGeometryBoundsFunction) X(SetGeometryIntersectFunction) X(SetGeometryOccludedFunction) \
    X(Intersect1) X(Occluded1)

#define EMBREE_API_FIELD(name) __typeof__(rtc##name) *name;
static struct embree_api {
    EMBREE_API_LIST(EMBREE_API_FIELD)
} rtc;
#undef EMBREE_API_FIELD
static char rtc_why[512]; /* why the library cannot be used, when a lookup failed */

/* 0 when every pointer in rtc is set; otherwise rtc_why says why not. */
static int embree_api_load(void)
{
    void *h = dlopen(RTRT_EMBREE_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(rtc_why, sizeof rtc_why, "%s", e ? e : RTRT_EMBREE_SONAME);
        return -1;
    }
#define EMBREE_API_LOOKUP(name)                                                             \
    if (!(*(void **)&rtc.name = dlsym(h, "rtc" #name))) {                                   \
        snprintf(rtc_why, sizeof rtc_why, "%s has no %s", RTRT_EMBREE_SONAME, "rtc" #name); \
        return -1;                                                                          \
    }
    EMBREE_API_LIST(EMBREE_API_LOOKUP)
#undef EMBREE_API_LOOKUP
    return 0;
}

/* Build on one Embree thread, the caller's: the tree then never depends on
 * how many threads there are (Embree's or rtrt's), so neither does any tie
 * between equally close hits, and the images are the same for every thread
 * count and schedule. Rays are traced by rtrt's own workers. */
#define EMBREE_DEVICE_CONFIG "threads=1,set_affinity=0,verbose=0"
#define EMBREE_QUALITY RTC_BUILD_QUALITY_MEDIUM
#define EMBREE_SCENE_FLAGS RTC_SCENE_FLAG_NONE

typedef struct embree_user {
    const void *user;
    embree_bounds_fn bounds;
    embree_intersect_fn intersect;
    embree_occluded_fn occluded;
} embree_user;

struct embree_scene {
    rtrt_context *ctx;
    RTCDevice device; /* the process's one device (see shared_device) */
    RTCScene scene;
    int failed;       /* the device reported an error during a call for this scene */
    embree_user *users; /* one per user geometry, owned: Embree keeps pointers to them */
    uint32_t user_count, user_cap;
    atomic_llong bytes; /* what the device holds now (its memory monitor) */
};

/* What every Embree query carries into the user callbacks: the ray in
 * rtrt's layout (with its precomputed constants) and the caller's payload.
 * base must stay first: Embree hands the callbacks a pointer to it. */
typedef struct embree_query_ctx {
    struct RTCIntersectContext base;
    const ray *r;
    void *query;
} embree_query_ctx;

/* One device for the whole process, made on first use and kept: releasing
 * an Embree 3 device leaves a TBB thread behind (which `rtrt view`'s check
 * that every worker is gone at exit would count), and a device per scene
 * would pay its start-up for every scene. Its error and memory callbacks
 * reach the scene whose call is running on this thread: with one build
 * thread every allocation, release and error happens on the caller's. */
static RTCDevice shared_device;
static pthread_once_t shared_device_once = PTHREAD_ONCE_INIT;
static _Thread_local embree_scene *current;

static void device_error(void *user, enum RTCError code, const char *message)
{
    (void)user;
    embree_scene *es = current;
    if (!es) return;
    es->failed = 1;
    rtrt_status st = code == RTC_ERROR_OUT_OF_MEMORY ? RTRT_ERR_OUT_OF_MEMORY
                     : code == RTC_ERROR_UNSUPPORTED_CPU ? RTRT_ERR_UNSUPPORTED
                                                          : RTRT_ERR_INVALID_ARGUMENT;
    ctx_fail(es->ctx, st, "embree: %s (error %d)", message ? message : "unknown error", (int)code);
}

/* Every allocation and release of the device, counted for the scene being
 * built or released, so its working set includes Embree's BVH and buffers. */
static bool memory_monitor(void *user, ssize_t bytes, bool post)
{
    (void)user;
    (void)post;
    embree_scene *es = current;
    if (es) atomic_fetch_add_explicit(&es->bytes, (long long)bytes, memory_order_relaxed);
    return true;
}

static void shared_device_init(void)
{
    if (embree_api_load()) return;
    shared_device = rtc.NewDevice(EMBREE_DEVICE_CONFIG);
    if (!shared_device) {
        snprintf(rtc_why, sizeof rtc_why, "cannot create a device (error %d)", (int)rtc.GetDeviceError(NULL));
        return;
    }
    rtc.SetDeviceErrorFunction(shared_device, device_error, NULL);
    rtc.SetDeviceMemoryMonitorFunction(shared_device, memory_monitor, NULL);
}

size_t embree_scene_bytes(const embree_scene *es)
{
    long long b = atomic_load_explicit(&((embree_scene *)es)->bytes, memory_order_relaxed);
    return b > 0 ? (size_t)b : 0;
}

embree_scene *embree_scene_create(rtrt_context *ctx)
{
    pthread_once(&shared_device_once, shared_device_init);
    if (!shared_device) {
        ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "embree (%s, Debian libembree3-3): %s", RTRT_EMBREE_SONAME, rtc_why);
        return NULL;
    }
    embree_scene *es = mem_calloc(1, sizeof *es);
    if (!es) {
        ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        return NULL;
    }
    es->ctx = ctx;
    es->device = shared_device;
    current = es;
    es->scene = rtc.NewScene(es->device);
    if (es->scene) {
        rtc.SetSceneFlags(es->scene, EMBREE_SCENE_FLAGS);
        rtc.SetSceneBuildQuality(es->scene, EMBREE_QUALITY);
    }
    current = NULL;
    if (!es->scene) {
        embree_scene_destroy(es);
        return NULL;
    }
    return es;
}

void embree_scene_destroy(embree_scene *es)
{
    if (!es) return;
    current = es;
    if (es->scene) rtc.ReleaseScene(es->scene);
    current = NULL;
    mem_free(es->users);
    mem_free(es);
}

/* Attaches and releases (the scene keeps its own reference). */
static int attach(embree_scene *es, RTCGeometry g, uint32_t *geom_id)
{
    rtc.SetGeometryBuildQuality(g, EMBREE_QUALITY);
    rtc.CommitGeometry(g);
    unsigned id = rtc.AttachGeometry(es->scene, g);
    rtc.ReleaseGeometry(g);
    if (id == RTC_INVALID_GEOMETRY_ID) return -1;
    *geom_id = id;
    return 0;
}

static int add_triangles(embree_scene *es, const float *xyz, size_t stride_bytes, uint32_t n, uint32_t *geom_id)
{
    RTCGeometry g = rtc.NewGeometry(es->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) return -1;
    /* Embree pads what it allocates (its vector loads read past the last vertex) */
    float *v = rtc.SetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * (size_t)n);
    unsigned *idx = rtc.SetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n);
    if (!v || !idx) {
        rtc.ReleaseGeometry(g);
        return -1;
    }
    const char *src = (const char *)xyz;
    for (uint32_t i = 0; i < n; i++, src += stride_bytes) {
        memcpy(v + 9 * (size_t)i, src, 9 * sizeof(float));
        idx[3 * (size_t)i] = 3 * i;
        idx[3 * (size_t)i + 1] = 3 * i + 1;
        idx[3 * (size_t)i + 2] = 3 * i + 2;
    }
    return attach(es, g, geom_id);
}

int embree_scene_add_triangles(embree_scene *es, const float *xyz, size_t stride_bytes, uint32_t n, uint32_t *geom_id)
{
    current = es;
    int rc = add_triangles(es, xyz, stride_bytes, n, geom_id);
    current = NULL;
    return rc || es->failed ? -1 : 0;
}

static void user_bounds(const struct RTCBoundsFunctionArguments *a)
{
    const embree_user *u = a->geometryUserPtr;
    aabb b = u->bounds(u->user, a->primID);
    a->bounds_o->lower_x = b.lo.x;
    a->bounds_o->lower_y = b.lo.y;
    a->bounds_o->lower_z = b.lo.z;
    a->bounds_o->upper_x = b.hi.x;
    a->bounds_o->upper_y = b.hi.y;
    a->bounds_o->upper_z = b.hi.z;
}

/* rtcIntersect1 and rtcOccluded1 call these with N = 1: the RTCRayHitN is an RTCRayHit. */
static void user_intersect(const struct RTCIntersectFunctionNArguments *a)
{
    if (!a->valid[0]) return;
    const embree_user *u = a->geometryUserPtr;
    const embree_query_ctx *q = (const embree_query_ctx *)a->context;
    struct RTCRayHit *rh = (struct RTCRayHit *)a->rayhit;
    ray r = *q->r;
    r.tmin = rh->ray.tnear;
    r.tmax = rh->ray.tfar;
    if (!u->intersect(q->query, u->user, a->primID, &r)) return;
    rh->ray.tfar = r.tmax;
    rh->hit.u = 0.0f;
    rh->hit.v = 0.0f;
    rh->hit.primID = a->primID;
    rh->hit.geomID = a->geomID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

static void user_occluded(const struct RTCOccludedFunctionNArguments *a)
{
    if (!a->valid[0]) return;
    const embree_user *u = a->geometryUserPtr;
    const embree_query_ctx *q = (const embree_query_ctx *)a->context;
    struct RTCRay *er = (struct RTCRay *)a->ray;
    ray r = *q->r;
    r.tmin = er->tnear;
    r.tmax = er->tfar;
    if (u->occluded(q->query, u->user, a->primID, &r)) er->tfar = -INFINITY;
}

int embree_scene_add_user(embree_scene *es, uint32_t n, const void *user, embree_bounds_fn bounds,
                          embree_intersect_fn intersect, embree_occluded_fn occluded, uint32_t *geom_id)
{
    if (es->user_count == es->user_cap) {
        /* Embree holds pointers into this array: it is sized before the first
         * geometry is attached and never moves after (see embree_scene_commit) */
        if (es->user_count) {
            ctx_fail(es->ctx, RTRT_ERR_INVALID_ARGUMENT, "embree: too many user geometries");
            return -1;
        }
        es->user_cap = 32;
        es->users = mem_calloc(es->user_cap, sizeof *es->users);
        if (!es->users) {
            ctx_fail(es->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
            return -1;
        }
    }
    embree_user *u = &es->users[es->user_count];
    *u = (embree_user){user, bounds, intersect, occluded};
    current = es;
    RTCGeometry g = rtc.NewGeometry(es->device, RTC_GEOMETRY_TYPE_USER);
    int rc = -1;
    if (g) {
        rtc.SetGeometryUserPrimitiveCount(g, n);
        rtc.SetGeometryUserData(g, u);
        rtc.SetGeometryBoundsFunction(g, user_bounds, NULL);
        rtc.SetGeometryIntersectFunction(g, user_intersect);
        rtc.SetGeometryOccludedFunction(g, user_occluded);
        rc = attach(es, g, geom_id);
    }
    current = NULL;
    if (rc || es->failed) return -1;
    es->user_count++;
    return 0;
}

int embree_scene_commit(embree_scene *es)
{
    current = es;
    rtc.CommitScene(es->scene);
    current = NULL;
    return es->failed ? -1 : 0;
}

static inline void query_ctx_init(embree_query_ctx *q, const ray *r, void *query)
{
    rtcInitIntersectContext(&q->base);
    q->r = r;
    q->query = query;
}

int embree_intersect(const embree_scene *es, void *query, ray *r, embree_hit *h)
{
    embree_query_ctx q;
    query_ctx_init(&q, r, query);
    struct RTCRayHit rh;
    rh.ray.org_x = r->o.x;
    rh.ray.org_y = r->o.y;
    rh.ray.org_z = r->o.z;
    rh.ray.tnear = r->tmin;
    rh.ray.dir_x = r->d.x;
    rh.ray.dir_y = r->d.y;
    rh.ray.dir_z = r->d.z;
    rh.ray.time = 0.0f;
    rh.ray.tfar = r->tmax;
    rh.ray.mask = 0xffffffffu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtc.Intersect1(es->scene, &q.base, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return 0;
    h->geom = rh.hit.geomID;
    h->prim = rh.hit.primID;
    h->t = rh.ray.tfar;
    h->u = rh.hit.u;
    h->v = rh.hit.v;
    r->tmax = rh.ray.tfar;
    return 1;
}

int embree_occluded(const embree_scene *es, void *query, const ray *r)
{
    embree_query_ctx q;
    query_ctx_init(&q, r, query);
    struct RTCRay er;
    er.org_x = r->o.x;
    er.org_y = r->o.y;
    er.org_z = r->o.z;
    er.tnear = r->tmin;
    er.dir_x = r->d.x;
    er.dir_y = r->d.y;
    er.dir_z = r->d.z;
    er.time = 0.0f;
    er.tfar = r->tmax;
    er.mask = 0xffffffffu;
    er.id = 0;
    er.flags = 0;
    rtc.Occluded1(es->scene, &q.base, &er);
    return er.tfar < 0.0f;
}

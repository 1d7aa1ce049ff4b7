/* iso_occupancy.c — which macrocells can hold one of a set of isovalues,
 * as bits, per thread (iso_occupancy.h). */
#include <pthread.h>
#include <string.h>

#include "../core/memory.h"
#include "iso_occupancy.h"

/* A thread keeps the maps of the last ISO_OCC_SLOTS (volume step, isovalue
 * set) it walked: a frame's first-hit and shadow sets (shadows leave out
 * the translucent isovalues) of one or two volumes. */
#define ISO_OCC_SLOTS 4
typedef struct occ_slot {
    uint64_t vol; /* rtrt_volume.serial; 0: empty */
    int n;
    float iso[RTRT_MAX_ISOVALUES];
    unsigned used;
    size_t cap, dcap; /* words of bits, bytes of dist */
    iso_occ map;
} occ_slot;
/* initial-exec: asked twice a ray, and the general model's __tls_get_addr
 * call in a shared library cost more than the lookup (a few hundred bytes
 * of static TLS) */
#define OCC_TLS _Thread_local __attribute__((tls_model("initial-exec")))
static OCC_TLS occ_slot occ_tls[ISO_OCC_SLOTS];
static OCC_TLS unsigned occ_tick;
static OCC_TLS const occ_slot *occ_last; /* the last answer: a frame asks the same set ray after ray */
static pthread_key_t occ_key;
static int occ_key_ok;
static pthread_once_t occ_once = PTHREAD_ONCE_INIT;

static void occ_free(void *p)
{
    occ_slot *s = p;
    occ_last = NULL;
    for (int i = 0; i < ISO_OCC_SLOTS; i++) {
        mem_free(s[i].map.l0), s[i].map.l0 = NULL, s[i].cap = 0, s[i].vol = 0;
        mem_free(s[i].map.dist), s[i].map.dist = NULL, s[i].dcap = 0;
    }
}

static void occ_init(void) { occ_key_ok = pthread_key_create(&occ_key, occ_free) == 0; }

/* The same test as the walk's range test (volume_iso_walk.h: iso_hit_range),
 * on the same floats: a block's bit is the answer the walk would get. */
static inline int occ_in(const float *iso, int n, const float *mm)
{
    for (int k = 0; k < n; k++)
        if (iso[k] >= mm[0] && iso[k] <= mm[1]) return 1;
    return 0;
}

/* The same isovalues bit for bit (a loop: memcmp is a call, for one float) */
static inline int occ_same(const float *a, const float *b, int n)
{
    for (int k = 0; k < n; k++) {
        uint32_t x, y;
        memcpy(&x, a + k, 4), memcpy(&y, b + k, 4);
        if (x != y) return 0;
    }
    return 1;
}

static size_t blocks(const macro_level *L) { return (size_t)L->dims[0] * (size_t)L->dims[1] * (size_t)L->dims[2]; }

static void occ_build(const rtrt_volume *v, const float *iso, int n, iso_occ *m)
{
    size_t n0 = blocks(&v->macro[0]), n1 = blocks(&v->macro[1]);
    memset(m->l0, 0, (n0 / 32 + n1 / 32 + 2) * sizeof(uint32_t));
    for (int l = 0; l < MACRO_LEVELS; l++) {
        uint32_t *bits = l ? m->l1 : m->l0;
        const float *mm = v->macro[l].minmax;
        for (size_t id = 0, nb = l ? n1 : n0; id < nb; id++)
            if (occ_in(iso, n, mm + 2 * id)) bits[id >> 5] |= 1u << (id & 31);
    }
    if (m->dist) macro_distances(v, m->l0, m->dist);
}

const iso_occ *iso_occ_map(const rtrt_volume *v, const float *iso, int n)
{
    if (!v->serial) return NULL; /* not finished by volume_finish: no key */
    const occ_slot *l = occ_last;
    if (l && l->vol == v->serial && l->n == n && occ_same(l->iso, iso, n)) return &l->map;
    unsigned tick = ++occ_tick;
    occ_slot *s = &occ_tls[0];
    for (int i = 0; i < ISO_OCC_SLOTS; i++) {
        occ_slot *q = &occ_tls[i];
        if (q->vol == v->serial && q->n == n && occ_same(q->iso, iso, n)) {
            q->used = tick;
            occ_last = q;
            return &q->map;
        }
        if (q->used < s->used) s = q; /* the least recently used */
    }
    size_t n0 = blocks(&v->macro[0]), n1 = blocks(&v->macro[1]);
    if (n0 > ((size_t)1 << 30)) return NULL; /* 1 GB of distances: walk on the ranges */
    size_t words = n0 / 32 + n1 / 32 + 2;
    pthread_once(&occ_once, occ_init);
    if (!occ_key_ok) return NULL;
    if (s->cap < words || s->dcap < n0) {
        mem_free(s->map.l0), mem_free(s->map.dist);
        s->map.l0 = mem_malloc(words * sizeof(uint32_t));
        s->map.dist = mem_malloc(n0); /* NULL: bits without jumps */
        s->cap = s->map.l0 ? words : 0;
        s->dcap = s->map.dist ? n0 : 0;
        s->vol = 0;
        if (!s->map.l0) return NULL;
        pthread_setspecific(occ_key, occ_tls); /* occ_free at the thread's end */
    }
    s->map.l1 = s->map.l0 + n0 / 32 + 1;
    occ_build(v, iso, n, &s->map);
    s->vol = v->serial, s->n = n, s->used = tick;
    memcpy(s->iso, iso, (size_t)n * sizeof *iso);
    occ_last = s;
    return &s->map;
}

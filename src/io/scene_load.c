/* scene_load.c — scene description files. The format is JSON; it is read
 * through libyaml (JSON documents are YAML flow documents), because libyaml
 * records the line and column of every node: every error below names
 * file:line and the key, where a JSON library would only know the offset of
 * a syntax error. Unknown keys are errors, never ignored.
 *
 * Hostile input: the file must be a regular file of at most SCENE_MAX_BYTES
 * and nest at most SCENE_MAX_DEPTH brackets deep, both checked before libyaml
 * sees a byte (its time grows with the square of the nesting depth); every
 * number must be finite as a float (one helper, to_number, reads them all);
 * every mapping key must be a string. */
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#include "../core/memory.h"
#include "../core/text.h"
#include "../volume/volume.h"
#include "../scene/scene.h" /* owned_volumes: until io uses the public adoption call */
#include "../core/open_regular.h"

#define MAX_NAMED 256
/* A scene is a page of text; meshes and volumes live in their own files. */
#define SCENE_MAX_BYTES (16u << 20)
/* The deepest real scene nests 4 levels (iso_color in a volume in objects). */
#define SCENE_MAX_DEPTH 64

typedef struct loader {
    rtrt_context *ctx;
    const char *path;
    char dir[PATH_MAX];
    yaml_document_t doc;
    rtrt_scene *scene;
    rtrt_scene_settings *set;
    rtrt_scene_load_desc opt; /* strict and warnings for the meshes */
    char names[MAX_NAMED][64];
    uint32_t ids[MAX_NAMED];
    int named;
    uint32_t default_mat;
    int have_default_mat;
    char tex_names[MAX_NAMED][64];
    uint32_t tex_ids[MAX_NAMED];
    int tex_named;
} loader;

static rtrt_status fail(loader *L, const yaml_node_t *n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

static rtrt_status fail(loader *L, const yaml_node_t *n, const char *fmt, ...)
{
    char msg[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return ctx_fail(L->ctx, RTRT_ERR_PARSE, "%s:%zu: %s", L->path, n ? n->start_mark.line + 1 : 0, msg);
}

static yaml_node_t *node(loader *L, int id) { return yaml_document_get_node(&L->doc, id); }

/* A mapping key's text, or NULL when the key is not a string (a number, an
 * array or an object as a key: reading those as text reads past the node). */
static const char *key_text(const yaml_node_t *k)
{
    if (!k || k->type != YAML_SCALAR_NODE || k->data.scalar.style == YAML_PLAIN_SCALAR_STYLE) return NULL;
    return (const char *)k->data.scalar.value;
}

/* Refuses any mapping whose keys are not all strings, anywhere in the
 * document; called once before anything is read. A linear pass over the
 * document's node table: no recursion, every node seen once. */
static rtrt_status check_keys(loader *L)
{
    size_t count = (size_t)(L->doc.nodes.top - L->doc.nodes.start);
    for (size_t i = 0; i < count; i++) {
        yaml_node_t *m = L->doc.nodes.start + i;
        if (m->type != YAML_MAPPING_NODE) continue;
        for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
            yaml_node_t *k = node(L, p->key);
            if (!key_text(k)) {
                char msg[768];
                snprintf(msg, sizeof msg, "%s:%zu: a key must be a quoted string", L->path,
                         (k ? k : m)->start_mark.line + 1);
                return ctx_fail(L->ctx, RTRT_ERR_PARSE, "%s", msg);
            }
        }
    }
    return RTRT_OK;
}

/* The value of key in mapping m, or NULL; *key_node receives the key. */
static yaml_node_t *get(loader *L, yaml_node_t *m, const char *key, yaml_node_t **key_node)
{
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(L, p->key);
        const char *name = key_text(k);
        if (name && strcmp(name, key) == 0) {
            if (key_node) *key_node = k;
            return node(L, p->value);
        }
    }
    return NULL;
}

/* Refuses keys not in allowed (NULL-terminated). */
static rtrt_status only_keys(loader *L, yaml_node_t *m, const char *what, const char *const *allowed)
{
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(L, p->key);
        const char *name = key_text(k) ? key_text(k) : "?";
        int ok = 0;
        for (int i = 0; allowed[i] && !ok; i++) ok = strcmp(name, allowed[i]) == 0;
        if (!ok) {
            char list[512] = "";
            for (int i = 0; allowed[i]; i++)
                snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "", allowed[i]);
            return fail(L, k, "unknown key '%s' in %s (expected one of: %s)", name, what, list);
        }
    }
    return RTRT_OK;
}

static int is_plain(const yaml_node_t *n)
{
    return n->type == YAML_SCALAR_NODE && n->data.scalar.style == YAML_PLAIN_SCALAR_STYLE;
}

/* Every number of a scene file is read here. The values end up as floats, so
 * a double beyond FLT_MAX (1e39 passes isfinite()) would become inf after the
 * cast and NaN after the first product: finite means finite as a float. */
static rtrt_status to_number(loader *L, yaml_node_t *n, const char *key, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = is_plain(n) ? strtod((const char *)n->data.scalar.value, &end) : 0;
    if (!is_plain(n) || !end || end == (char *)n->data.scalar.value || *end)
        return fail(L, n, "'%s': expected a number", key);
    if (!isfinite(v) || (errno == ERANGE && v != 0))
        return fail(L, n, "'%s': %s is not a finite number", key, (const char *)n->data.scalar.value);
    if (v > FLT_MAX || v < -FLT_MAX)
        return fail(L, n, "'%s': %s is beyond the float range (+-%g)", key, (const char *)n->data.scalar.value,
                    (double)FLT_MAX);
    /* an underflow (1e-400) reads as zero or a denormal: harmless */
    *out = v;
    return RTRT_OK;
}

/* A number in [lo, hi]; missing is fine when not required (out untouched). */
static rtrt_status number(loader *L, yaml_node_t *m, const char *key, double lo, double hi, int required, double *out)
{
    yaml_node_t *kn = NULL, *v = get(L, m, key, &kn);
    if (!v) return required ? fail(L, m, "missing '%s'", key) : RTRT_OK;
    double x = 0;
    rtrt_status st = to_number(L, v, key, &x);
    if (st) return st;
    if (x < lo || x > hi) return fail(L, v, "'%s' = %g is out of range [%g, %g]", key, x, lo, hi);
    *out = x;
    return RTRT_OK;
}

/* An array of exactly n numbers (n_max > n: between n and n_max; *count gets it). */
static rtrt_status numbers(loader *L, yaml_node_t *m, const char *key, int n, int n_max, int required, double *out,
                           int *count)
{
    yaml_node_t *v = get(L, m, key, NULL);
    if (!v) return required ? fail(L, m, "missing '%s'", key) : RTRT_OK;
    if (v->type != YAML_SEQUENCE_NODE) return fail(L, v, "'%s': expected an array of %d numbers", key, n);
    int k = 0;
    for (yaml_node_item_t *it = v->data.sequence.items.start; it < v->data.sequence.items.top; it++, k++) {
        if (k >= (n_max > n ? n_max : n)) return fail(L, v, "'%s': expected %d numbers, got more", key, n_max > n ? n_max : n);
        rtrt_status st = to_number(L, node(L, *it), key, &out[k]);
        if (st) return st;
    }
    if (k < n) return fail(L, v, "'%s': expected %d numbers, got %d", key, n, k);
    if (count) *count = k;
    return RTRT_OK;
}

static rtrt_status vec(loader *L, yaml_node_t *m, const char *key, int required, rtrt_vec3 *out)
{
    double d[3];
    yaml_node_t *v = get(L, m, key, NULL);
    if (!v) return required ? fail(L, m, "missing '%s'", key) : RTRT_OK;
    rtrt_status st = numbers(L, m, key, 3, 0, 1, d, NULL);
    if (!st) *out = (rtrt_vec3){(float)d[0], (float)d[1], (float)d[2]};
    return st;
}

static rtrt_status string(loader *L, yaml_node_t *m, const char *key, int required, const char **out)
{
    yaml_node_t *v = get(L, m, key, NULL);
    if (!v) return required ? fail(L, m, "missing '%s'", key) : RTRT_OK;
    if (v->type != YAML_SCALAR_NODE || is_plain(v)) return fail(L, v, "'%s': expected a string", key);
    *out = (const char *)v->data.scalar.value;
    return RTRT_OK;
}

static rtrt_status boolean(loader *L, yaml_node_t *m, const char *key, int *out)
{
    yaml_node_t *v = get(L, m, key, NULL);
    if (!v) return RTRT_OK;
    const char *t = v->type == YAML_SCALAR_NODE ? (const char *)v->data.scalar.value : "";
    if (is_plain(v) && strcmp(t, "true") == 0)
        *out = 1;
    else if (is_plain(v) && strcmp(t, "false") == 0)
        *out = 0;
    else
        return fail(L, v, "'%s': expected true or false", key);
    return RTRT_OK;
}

/* A path relative to the scene file's folder. */
static void resolve(loader *L, const char *rel, char *out, size_t size)
{
    if (rel[0] == '/' || !L->dir[0])
        snprintf(out, size, "%s", rel);
    else
        snprintf(out, size, "%s/%s", L->dir, rel);
}

static rtrt_status api(loader *L, const yaml_node_t *n, rtrt_status st)
{
    if (st == RTRT_OK) return st;
    /* keep the library's message, put the place in front */
    char msg[1024];
    snprintf(msg, sizeof msg, "%s", rtrt_context_last_error(L->ctx));
    return ctx_fail(L->ctx, st == RTRT_ERR_OUT_OF_MEMORY ? st : st == RTRT_ERR_IO ? st : RTRT_ERR_PARSE, "%s:%zu: %s",
                    L->path, n->start_mark.line + 1, msg);
}

/* ---- sections ---- */

static rtrt_status load_camera(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"eye", "look", "up", "fov", NULL};
    rtrt_status st;
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'camera': expected an object");
    rtrt_camera c = {{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 50};
    double fov = c.fov_deg;
    if ((st = only_keys(L, m, "camera", keys)) || (st = vec(L, m, "eye", 1, &c.eye)) || (st = vec(L, m, "look", 1, &c.look)) ||
        (st = vec(L, m, "up", 0, &c.up)) || (st = number(L, m, "fov", 1e-3, 179.9, 0, &fov)))
        return st;
    c.fov_deg = (float)fov;
    L->set->camera = c;
    L->set->have_camera = 1;
    return RTRT_OK;
}

static rtrt_status load_render(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"size", "spp", "max_depth", "background", "shadows", "environment", NULL};
    rtrt_status st;
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'render': expected an object");
    if ((st = only_keys(L, m, "render", keys))) return st;
    double size[2] = {0, 0}, spp = 0, depth = 0;
    if ((st = numbers(L, m, "size", 2, 0, 0, size, NULL)) || (st = number(L, m, "spp", 1, 65536, 0, &spp)) ||
        (st = number(L, m, "max_depth", 1, 64, 0, &depth)))
        return st;
    if (get(L, m, "size", NULL) && !(size[0] >= 1 && size[0] <= 32768 && size[1] >= 1 && size[1] <= 32768 &&
                                     size[0] == floor(size[0]) && size[1] == floor(size[1])))
        return fail(L, get(L, m, "size", NULL), "'size': expected two whole numbers in 1..32768");
    L->set->width = (int)size[0];
    L->set->height = (int)size[1];
    L->set->spp = (int)spp;
    L->set->max_depth = (int)depth;
    rtrt_vec3 bg;
    if (get(L, m, "background", NULL)) {
        if ((st = vec(L, m, "background", 1, &bg))) return st;
        rtrt_scene_set_background(L->scene, bg);
    }
    const char *env = NULL;
    if ((st = string(L, m, "environment", 0, &env))) return st;
    if (env) {
        char path[2 * PATH_MAX];
        resolve(L, env, path, sizeof path);
        if ((st = api(L, get(L, m, "environment", NULL), rtrt_scene_set_environment(L->scene, path)))) return st;
    }
    int shadows = -1;
    if ((st = boolean(L, m, "shadows", &shadows))) return st;
    L->set->shadows = shadows;
    return RTRT_OK;
}

static rtrt_status load_ambient(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"sky", "ground", "up", NULL};
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'ambient': expected an object");
    rtrt_ambient a = {{0.2f, 0.2f, 0.22f}, {0.06f, 0.05f, 0.04f}, {0, 1, 0}};
    rtrt_status st;
    if ((st = only_keys(L, m, "ambient", keys)) || (st = vec(L, m, "sky", 0, &a.sky)) ||
        (st = vec(L, m, "ground", 0, &a.ground)) || (st = vec(L, m, "up", 0, &a.up)))
        return st;
    rtrt_scene_set_ambient(L->scene, &a);
    return RTRT_OK;
}

static rtrt_status texture_of(loader *L, yaml_node_t *m, const char *key, uint32_t *out)
{
    const char *name = NULL;
    rtrt_status st = string(L, m, key, 0, &name);
    if (st || !name) return st;
    for (int i = 0; i < L->tex_named; i++)
        if (strcmp(L->tex_names[i], name) == 0) {
            *out = L->tex_ids[i];
            return RTRT_OK;
        }
    return fail(L, get(L, m, key, NULL), "unknown texture '%s'", name);
}

static rtrt_status load_textures(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"type", "file", "wrap", "colors", "scale", NULL};
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'textures': expected an object of named textures");
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(L, p->key), *v = node(L, p->value);
        const char *name = key_text(k);
        if (!name) return fail(L, k ? k : m, "a key must be a quoted string");
        if (v->type != YAML_MAPPING_NODE) return fail(L, v, "texture '%s': expected an object", name);
        if (L->tex_named == MAX_NAMED || strlen(name) >= sizeof L->tex_names[0])
            return fail(L, k, "too many textures, or name '%s' too long", name);
        char what[96];
        snprintf(what, sizeof what, "texture '%s'", name);
        const char *type = NULL, *file = NULL, *wrap = "repeat";
        double scale = 1, colors[2][3] = {{0.9, 0.9, 0.9}, {0.1, 0.1, 0.1}};
        rtrt_status st;
        if ((st = only_keys(L, v, what, keys)) || (st = string(L, v, "type", 1, &type)) ||
            (st = string(L, v, "file", 0, &file)) || (st = string(L, v, "wrap", 0, &wrap)) ||
            (st = number(L, v, "scale", 1e-6, 1e6, 0, &scale)))
            return st;
        yaml_node_t *cols = get(L, v, "colors", NULL);
        if (cols) {
            if (cols->type != YAML_SEQUENCE_NODE || cols->data.sequence.items.top - cols->data.sequence.items.start != 2)
                return fail(L, cols, "'colors': expected two [r, g, b]");
            for (int c = 0; c < 2; c++) {
                yaml_node_t *cn = node(L, cols->data.sequence.items.start[c]);
                if (cn->type != YAML_SEQUENCE_NODE || cn->data.sequence.items.top - cn->data.sequence.items.start != 3)
                    return fail(L, cn, "'colors': expected two [r, g, b]");
                for (int j = 0; j < 3; j++)
                    if ((st = to_number(L, node(L, cn->data.sequence.items.start[j]), "colors", &colors[c][j]))) return st;
            }
        }
        rtrt_texture_desc d;
        memset(&d, 0, sizeof d);
        char path[2 * PATH_MAX];
        if (strcmp(type, "image") == 0) {
            if (!file) return fail(L, v, "texture '%s': an image needs 'file'", name);
            resolve(L, file, path, sizeof path);
            d.kind = RTRT_TEXTURE_IMAGE;
            d.path = path;
        } else if (strcmp(type, "checker") == 0) {
            d.kind = RTRT_TEXTURE_CHECKER;
        } else if (strcmp(type, "noise") == 0) {
            d.kind = RTRT_TEXTURE_NOISE;
        } else if (strcmp(type, "marble") == 0) {
            d.kind = RTRT_TEXTURE_MARBLE;
        } else {
            return fail(L, get(L, v, "type", NULL), "texture '%s': unknown type '%s' (image, checker, noise, marble)", name,
                        type);
        }
        if (strcmp(wrap, "repeat") != 0 && strcmp(wrap, "clamp") != 0)
            return fail(L, get(L, v, "wrap", NULL), "'wrap': repeat or clamp");
        d.clamp = strcmp(wrap, "clamp") == 0;
        d.scale = (float)scale;
        d.a = (rtrt_vec3){(float)colors[0][0], (float)colors[0][1], (float)colors[0][2]};
        d.b = (rtrt_vec3){(float)colors[1][0], (float)colors[1][1], (float)colors[1][2]};
        if ((st = api(L, get(L, v, "file", NULL) ? get(L, v, "file", NULL) : v,
                      rtrt_scene_add_texture(L->scene, &d, &L->tex_ids[L->tex_named]))))
            return st;
        snprintf(L->tex_names[L->tex_named++], sizeof L->tex_names[0], "%s", name);
    }
    return RTRT_OK;
}

static rtrt_status load_materials(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"type",      "color", "specular", "shininess",  "ior",
                                       "absorb",    "roughness", "texture", "bump", "bump_scale", NULL};
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'materials': expected an object of named materials");
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(L, p->key), *v = node(L, p->value);
        const char *name = key_text(k);
        if (!name) return fail(L, k ? k : m, "a key must be a quoted string");
        if (v->type != YAML_MAPPING_NODE) return fail(L, v, "material '%s': expected an object", name);
        if (L->named == MAX_NAMED) return fail(L, k, "more than %d materials", MAX_NAMED);
        if (strlen(name) >= sizeof L->names[0]) return fail(L, k, "material name '%s' is too long", name);
        for (int i = 0; i < L->named; i++)
            if (strcmp(L->names[i], name) == 0) return fail(L, k, "material '%s' is defined twice", name);
        rtrt_status st;
        const char *type = "diffuse";
        rtrt_material mat = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.7f}, {0, 0, 0}, 32};
        double shin = 32, ior = 1.5, rough = 0;
        char what[96];
        snprintf(what, sizeof what, "material '%s'", name);
        if ((st = only_keys(L, v, what, keys)) || (st = string(L, v, "type", 0, &type)) ||
            (st = vec(L, v, "color", 0, &mat.color)) || (st = vec(L, v, "specular", 0, &mat.specular)) ||
            (st = number(L, v, "shininess", 1, 100000, 0, &shin)) || (st = number(L, v, "ior", 1, 10, 0, &ior)) ||
            (st = vec(L, v, "absorb", 0, &mat.absorb)) || (st = number(L, v, "roughness", 0, 1, 0, &rough)))
            return st;
        mat.ior = (float)ior;
        mat.roughness = (float)rough;
        double bump_scale = 1;
        if ((st = texture_of(L, v, "texture", &mat.texture)) || (st = texture_of(L, v, "bump", &mat.bump)) ||
            (st = number(L, v, "bump_scale", -100, 100, 0, &bump_scale)))
            return st;
        mat.bump_scale = (float)bump_scale;
        if (mat.absorb.x < 0 || mat.absorb.y < 0 || mat.absorb.z < 0)
            return fail(L, get(L, v, "absorb", NULL), "material '%s': 'absorb' must not be negative", name);
        if (strcmp(type, "diffuse") == 0)
            mat.kind = RTRT_MATERIAL_DIFFUSE;
        else if (strcmp(type, "phong") == 0)
            mat.kind = RTRT_MATERIAL_PHONG;
        else if (strcmp(type, "metal") == 0)
            mat.kind = RTRT_MATERIAL_METAL;
        else if (strcmp(type, "dielectric") == 0 || strcmp(type, "glass") == 0)
            mat.kind = RTRT_MATERIAL_DIELECTRIC;
        else if (strcmp(type, "polished") == 0)
            mat.kind = RTRT_MATERIAL_POLISHED;
        else if (strcmp(type, "emissive") == 0)
            mat.kind = RTRT_MATERIAL_EMISSIVE;
        else
            return fail(L, get(L, v, "type", NULL),
                        "material '%s': unknown type '%s' (diffuse, phong, metal, dielectric, polished, emissive)", name,
                        type);
        mat.shininess = (float)shin;
        if ((st = api(L, v, rtrt_scene_add_material(L->scene, &mat, &L->ids[L->named])))) return st;
        snprintf(L->names[L->named++], sizeof L->names[0], "%s", name);
    }
    return RTRT_OK;
}

static rtrt_status material_of(loader *L, yaml_node_t *obj, uint32_t *out, int optional)
{
    const char *name = NULL;
    rtrt_status st = string(L, obj, "material", 0, &name);
    if (st) return st;
    if (!name) {
        if (optional) {
            *out = UINT32_MAX;
            return RTRT_OK;
        }
        if (!L->have_default_mat) {
            rtrt_material dm = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.7f}, {0, 0, 0}, 32};
            if ((st = api(L, obj, rtrt_scene_add_material(L->scene, &dm, &L->default_mat)))) return st;
            L->have_default_mat = 1;
        }
        *out = L->default_mat;
        return RTRT_OK;
    }
    for (int i = 0; i < L->named; i++)
        if (strcmp(L->names[i], name) == 0) {
            *out = L->ids[i];
            return RTRT_OK;
        }
    return fail(L, get(L, obj, "material", NULL), "unknown material '%s'", name);
}

static rtrt_status load_lights(loader *L, yaml_node_t *seq)
{
    static const char *const keys[] = {"type", "position", "direction", "color", "angle", "soft",
                                       "radius", "edge1", "edge2", "samples", NULL};
    if (seq->type != YAML_SEQUENCE_NODE) return fail(L, seq, "'lights': expected an array");
    for (yaml_node_item_t *it = seq->data.sequence.items.start; it < seq->data.sequence.items.top; it++) {
        yaml_node_t *m = node(L, *it);
        if (m->type != YAML_MAPPING_NODE) return fail(L, m, "light: expected an object");
        rtrt_status st;
        const char *type = NULL;
        rtrt_light l = {RTRT_LIGHT_POINT, {0, 0, 0}, {0, -1, 0}, {1, 1, 1}};
        if ((st = only_keys(L, m, "light", keys)) || (st = string(L, m, "type", 1, &type)) ||
            (st = vec(L, m, "color", 0, &l.color)))
            return st;
        if (strcmp(type, "point") == 0) {
            if ((st = vec(L, m, "position", 1, &l.position))) return st;
        } else if (strcmp(type, "directional") == 0) {
            l.kind = RTRT_LIGHT_DIRECTIONAL;
            if ((st = vec(L, m, "direction", 1, &l.direction))) return st;
        } else if (strcmp(type, "spot") == 0) {
            double angle = 30, soft = 5;
            l.kind = RTRT_LIGHT_SPOT;
            if ((st = vec(L, m, "position", 1, &l.position)) || (st = vec(L, m, "direction", 1, &l.direction)) ||
                (st = number(L, m, "angle", 0.1, 89.9, 0, &angle)) || (st = number(L, m, "soft", 0.01, 89.9, 0, &soft)))
                return st;
            l.spot_angle = (float)angle;
            l.spot_soft = (float)soft;
        } else if (strcmp(type, "sphere") == 0 || strcmp(type, "rect") == 0) {
            double radius = 0, samples = 4;
            l.kind = type[0] == 's' ? RTRT_LIGHT_SPHERE : RTRT_LIGHT_RECT;
            if ((st = vec(L, m, "position", 1, &l.position)) || (st = number(L, m, "samples", 1, 1024, 0, &samples)))
                return st;
            if (l.kind == RTRT_LIGHT_SPHERE && (st = number(L, m, "radius", 1e-6, 1e6, 1, &radius))) return st;
            if (l.kind == RTRT_LIGHT_RECT && ((st = vec(L, m, "edge1", 1, &l.edge1)) || (st = vec(L, m, "edge2", 1, &l.edge2))))
                return st;
            l.radius = (float)radius;
            l.samples = (int)samples;
        } else {
            return fail(L, get(L, m, "type", NULL), "light: unknown type '%s' (point, directional, spot, sphere, rect)",
                        type);
        }
        if ((st = api(L, m, rtrt_scene_add_light(L->scene, &l)))) return st;
    }
    return RTRT_OK;
}

/* translate, rotate (degrees about x, then y, then z), scale, or matrix. */
static rtrt_status load_transform(loader *L, yaml_node_t *m, float out[16])
{
    static const char *const keys[] = {"translate", "rotate", "scale", "matrix", NULL};
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'transform': expected an object");
    rtrt_status st = only_keys(L, m, "transform", keys);
    if (st) return st;
    double mat[16];
    if (get(L, m, "matrix", NULL)) {
        if (get(L, m, "translate", NULL) || get(L, m, "rotate", NULL) || get(L, m, "scale", NULL))
            return fail(L, m, "'matrix' excludes translate, rotate and scale");
        if ((st = numbers(L, m, "matrix", 16, 0, 1, mat, NULL))) return st;
        for (int i = 0; i < 16; i++) out[i] = (float)mat[i];
        return RTRT_OK;
    }
    double t[3] = {0, 0, 0}, r[3] = {0, 0, 0}, sc[3] = {1, 1, 1};
    int ns = 0;
    if ((st = numbers(L, m, "translate", 3, 0, 0, t, NULL)) || (st = numbers(L, m, "rotate", 3, 0, 0, r, NULL)))
        return st;
    yaml_node_t *sv = get(L, m, "scale", NULL);
    if (sv && sv->type == YAML_SCALAR_NODE) {
        if ((st = to_number(L, sv, "scale", &sc[0]))) return st;
        sc[1] = sc[2] = sc[0];
    } else if (sv && (st = numbers(L, m, "scale", 3, 0, 1, sc, &ns))) {
        return st;
    }
    if (sc[0] == 0 || sc[1] == 0 || sc[2] == 0) return fail(L, sv, "'scale' must not be zero");
    /* M = T * Rz * Ry * Rx * S */
    double cx = cos(r[0] * M_PI / 180), sx = sin(r[0] * M_PI / 180), cy = cos(r[1] * M_PI / 180),
           sy = sin(r[1] * M_PI / 180), cz = cos(r[2] * M_PI / 180), sz = sin(r[2] * M_PI / 180);
    double R[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                      {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                      {-sy, cy * sx, cy * cx}};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) out[4 * i + j] = (float)(R[i][j] * sc[j]);
        out[4 * i + 3] = (float)t[i];
    }
    out[12] = out[13] = out[14] = 0;
    out[15] = 1;
    return RTRT_OK;
}

static rtrt_status load_volume(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"type", "file", "dims", "voxel_type", "spacing", "endian", "header", "origin",
                                       "iso", "iso_color", "iso_opacity", "mip", "window", "clip", "no_bricking", NULL};
    rtrt_status st;
    const char *file = NULL, *vtype = "u8", *endian = "little";
    if ((st = only_keys(L, m, "volume", keys)) || (st = string(L, m, "file", 1, &file)) ||
        (st = string(L, m, "voxel_type", 0, &vtype)) || (st = string(L, m, "endian", 0, &endian)))
        return st;
    char path[2 * PATH_MAX];
    resolve(L, file, path, sizeof path);
    int no_bricking = 0, mip = 0;
    if ((st = boolean(L, m, "no_bricking", &no_bricking)) || (st = boolean(L, m, "mip", &mip))) return st;
    rtrt_volume *v = NULL;
    if (get(L, m, "dims", NULL)) {
        double dims[3], sp[3] = {1, 1, 1}, header = 0;
        rtrt_volume_desc d;
        memset(&d, 0, sizeof d);
        if ((st = numbers(L, m, "dims", 3, 0, 1, dims, NULL)) || (st = numbers(L, m, "spacing", 3, 0, 0, sp, NULL)) ||
            (st = number(L, m, "header", 0, 1e15, 0, &header)))
            return st;
        if (rtrt_voxel_type_parse(vtype, &d.type))
            return fail(L, get(L, m, "voxel_type", NULL), "unknown voxel_type '%s' (u8, i8, u16, i16, f32)", vtype);
        if (strcmp(endian, "little") != 0 && strcmp(endian, "big") != 0)
            return fail(L, get(L, m, "endian", NULL), "'endian': little or big");
        for (int a = 0; a < 3; a++) {
            if (!(dims[a] >= 2 && dims[a] <= 65536 && dims[a] == floor(dims[a])))
                return fail(L, get(L, m, "dims", NULL), "'dims': whole numbers in 2..65536");
            if (!(sp[a] > 0)) return fail(L, get(L, m, "spacing", NULL), "'spacing' must be positive");
            d.dims[a] = (int)dims[a];
            d.spacing[a] = (float)sp[a];
        }
        d.big_endian = strcmp(endian, "big") == 0;
        d.no_bricking = no_bricking;
        d.header_bytes = (size_t)header;
        st = rtrt_volume_load_raw(L->ctx, path, &d, &v);
    } else {
        if (get(L, m, "voxel_type", NULL) || get(L, m, "endian", NULL) || get(L, m, "header", NULL))
            return fail(L, m, "'voxel_type', 'endian' and 'header' describe raw volumes (with 'dims'); %s has its own", file);
        double sp[3] = {0, 0, 0};
        if ((st = numbers(L, m, "spacing", 3, 0, 0, sp, NULL))) return st;
        if (get(L, m, "spacing", NULL) && !(sp[0] > 0 && sp[1] > 0 && sp[2] > 0))
            return fail(L, get(L, m, "spacing", NULL), "'spacing' must be positive");
        st = rtrt_volume_load(L->ctx, path, no_bricking, &v);
        /* the scene owns this volume: its world size may be set here (a head in metres, say) */
        if (!st && sp[0] > 0) v->spacing = v3((float)sp[0], (float)sp[1], (float)sp[2]);
    }
    if (st) return api(L, get(L, m, "file", NULL), st);
    if (scene_reserve_owned(L->scene)) {
        rtrt_volume_destroy(v);
        return ctx_fail(L->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    L->scene->owned_volumes[L->scene->owned_volumes_count++] = v;
    float vmin, vmax;
    rtrt_volume_info(v, NULL, &vmin, &vmax, NULL);
    rtrt_volume_style vs;
    memset(&vs, 0, sizeof vs);
    vs.mode = mip ? RTRT_VOLUME_MIP : RTRT_VOLUME_ISOSURFACE;
    double iso[RTRT_MAX_ISOVALUES], op[RTRT_MAX_ISOVALUES], win[2] = {vmin, vmax}, clip[6];
    int n_iso = 0, n_op = 0;
    if ((st = numbers(L, m, "iso", 1, RTRT_MAX_ISOVALUES, 0, iso, &n_iso)) ||
        (st = numbers(L, m, "iso_opacity", 1, RTRT_MAX_ISOVALUES, 0, op, &n_op)) ||
        (st = numbers(L, m, "window", 2, 0, 0, win, NULL)))
        return st;
    if (mip && n_iso) return fail(L, get(L, m, "iso", NULL), "'iso' and 'mip' exclude each other");
    if (!mip && !n_iso) return fail(L, m, "a volume needs 'iso' (or \"mip\": true)");
    vs.iso_count = n_iso;
    for (int i = 0; i < n_iso; i++) {
        vs.iso[i] = (float)iso[i];
        vs.iso_opacity[i] = i < n_op ? (float)op[i] : 1.0f;
        vs.iso_color[i] = (rtrt_vec3){0.9f, 0.72f, 0.6f};
    }
    yaml_node_t *cols = get(L, m, "iso_color", NULL);
    if (cols) {
        if (cols->type != YAML_SEQUENCE_NODE) return fail(L, cols, "'iso_color': expected an array of [r, g, b]");
        int k = 0;
        for (yaml_node_item_t *it = cols->data.sequence.items.start; it < cols->data.sequence.items.top; it++, k++) {
            yaml_node_t *c = node(L, *it);
            if (k >= n_iso || c->type != YAML_SEQUENCE_NODE || c->data.sequence.items.top - c->data.sequence.items.start != 3)
                return fail(L, c, "'iso_color': one [r, g, b] per isovalue");
            double rgb[3];
            for (int j = 0; j < 3; j++)
                if ((st = to_number(L, node(L, c->data.sequence.items.start[j]), "iso_color", &rgb[j]))) return st;
            vs.iso_color[k] = (rtrt_vec3){(float)rgb[0], (float)rgb[1], (float)rgb[2]};
        }
    }
    vs.window_lo = (float)win[0];
    vs.window_hi = (float)win[1];
    if (!(vs.window_hi > vs.window_lo)) vs.window_hi = vs.window_lo + 1.0f;
    if (get(L, m, "clip", NULL)) {
        if ((st = numbers(L, m, "clip", 6, 0, 1, clip, NULL))) return st;
        vs.clip_enabled = 1;
        vs.clip_lo = (rtrt_vec3){(float)clip[0], (float)clip[1], (float)clip[2]};
        vs.clip_hi = (rtrt_vec3){(float)clip[3], (float)clip[4], (float)clip[5]};
    }
    rtrt_vec3 origin = {0, 0, 0};
    if ((st = vec(L, m, "origin", 0, &origin))) return st;
    uint32_t id;
    return api(L, m, rtrt_scene_add_volume(L->scene, v, origin, &vs, &id));
}

static rtrt_status load_object(loader *L, yaml_node_t *m)
{
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "object: expected an object");
    const char *type = NULL;
    rtrt_status st = string(L, m, "type", 1, &type);
    if (st) return st;
    if (strcmp(type, "volume") == 0) return load_volume(L, m);
    uint32_t mat;
    rtrt_vec3 a = {0, 0, 0}, b = {0, 0, 0}, c = {0, 0, 0};
    double r = 0;
#define KEYS(...) static const char *const keys_[] = {"type", "material", __VA_ARGS__, NULL}
    if (strcmp(type, "sphere") == 0) {
        KEYS("center", "radius");
        if ((st = only_keys(L, m, "sphere", keys_)) || (st = material_of(L, m, &mat, 0)) ||
            (st = vec(L, m, "center", 1, &a)) || (st = number(L, m, "radius", 1e-30, 1e30, 1, &r)))
            return st;
        return api(L, m, rtrt_scene_add_sphere(L->scene, a, (float)r, mat));
    }
    if (strcmp(type, "plane") == 0) {
        KEYS("point", "normal");
        if ((st = only_keys(L, m, "plane", keys_)) || (st = material_of(L, m, &mat, 0)) ||
            (st = vec(L, m, "point", 1, &a)) || (st = vec(L, m, "normal", 1, &b)))
            return st;
        return api(L, m, rtrt_scene_add_plane(L->scene, a, b, mat));
    }
    if (strcmp(type, "quad") == 0) {
        KEYS("corner", "edge1", "edge2");
        if ((st = only_keys(L, m, "quad", keys_)) || (st = material_of(L, m, &mat, 0)) ||
            (st = vec(L, m, "corner", 1, &a)) || (st = vec(L, m, "edge1", 1, &b)) || (st = vec(L, m, "edge2", 1, &c)))
            return st;
        return api(L, m, rtrt_scene_add_quad(L->scene, a, b, c, mat));
    }
    if (strcmp(type, "box") == 0) {
        KEYS("min", "max");
        if ((st = only_keys(L, m, "box", keys_)) || (st = material_of(L, m, &mat, 0)) || (st = vec(L, m, "min", 1, &a)) ||
            (st = vec(L, m, "max", 1, &b)))
            return st;
        return api(L, m, rtrt_scene_add_box(L->scene, a, b, mat));
    }
    if (strcmp(type, "disc") == 0) {
        KEYS("center", "normal", "radius");
        if ((st = only_keys(L, m, "disc", keys_)) || (st = material_of(L, m, &mat, 0)) ||
            (st = vec(L, m, "center", 1, &a)) || (st = vec(L, m, "normal", 1, &b)) ||
            (st = number(L, m, "radius", 1e-30, 1e30, 1, &r)))
            return st;
        return api(L, m, rtrt_scene_add_disc(L->scene, a, b, (float)r, mat));
    }
    if (strcmp(type, "cylinder") == 0) {
        KEYS("base", "top", "radius");
        if ((st = only_keys(L, m, "cylinder", keys_)) || (st = material_of(L, m, &mat, 0)) ||
            (st = vec(L, m, "base", 1, &a)) || (st = vec(L, m, "top", 1, &b)) ||
            (st = number(L, m, "radius", 1e-30, 1e30, 1, &r)))
            return st;
        return api(L, m, rtrt_scene_add_cylinder(L->scene, a, b, (float)r, mat));
    }
    if (strcmp(type, "mesh") == 0) {
        KEYS("file", "transform");
        const char *file = NULL;
        if ((st = only_keys(L, m, "mesh", keys_)) || (st = material_of(L, m, &mat, 1)) ||
            (st = string(L, m, "file", 1, &file)))
            return st;
        float xf[16];
        yaml_node_t *t = get(L, m, "transform", NULL);
        if (t && (st = load_transform(L, t, xf))) return st;
        char path[2 * PATH_MAX];
        resolve(L, file, path, sizeof path);
        /* mat is UINT32_MAX when the object names no material: the file's own then */
        rtrt_mesh_load_desc md = {t ? xf : NULL, mat != UINT32_MAX, mat == UINT32_MAX ? 0 : mat, L->opt.strict,
                                  L->opt.warn, L->opt.warn_user};
        return api(L, get(L, m, "file", NULL), rtrt_scene_load_mesh(L->scene, path, &md));
    }
#undef KEYS
    return fail(L, get(L, m, "type", NULL),
                "unknown object type '%s' (sphere, plane, quad, box, disc, cylinder, mesh, volume)", type);
}

/* libyaml's scanner keeps a stack of possible simple keys that it walks on
 * every token, so its time grows with the square of the nesting depth (10^5
 * nested arrays take minutes). Its events come one at a time, so a first pass
 * over them stops at SCENE_MAX_DEPTH after a few hundred tokens, long before
 * that cost; flow brackets and block indentation count alike. A syntax error
 * here is left for the real load, which reports it with its place. */
static rtrt_status check_depth(loader *L, const char *text, size_t len)
{
    /* JSON: one object first. This also keeps out YAML directives, whose
     * duplicate check in libyaml is quadratic in their number. */
    size_t i = 0, line = 1;
    if (len >= 3 && memcmp(text, "\xef\xbb\xbf", 3) == 0) i = 3;
    for (; i < len && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n'); i++) line += text[i] == '\n';
    if (i == len || text[i] != '{')
        return ctx_fail(L->ctx, RTRT_ERR_PARSE, "%s:%zu: a scene file is one JSON object", L->path, line);
    yaml_parser_t p;
    if (!yaml_parser_initialize(&p)) return ctx_fail(L->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    yaml_parser_set_input_string(&p, (const unsigned char *)text, len);
    rtrt_status st = RTRT_OK;
    int depth = 0, done = 0;
    while (!done && !st) {
        yaml_event_t e;
        if (!yaml_parser_parse(&p, &e)) break;
        /* anchors, aliases and tags are YAML, not JSON; libyaml resolves
         * each alias by a linear search of the anchors (10^5 of each take
         * a minute), so they are refused before it builds the document */
        const yaml_char_t *anchor = NULL, *tag = NULL;
        if (e.type == YAML_SCALAR_EVENT) anchor = e.data.scalar.anchor, tag = e.data.scalar.tag;
        if (e.type == YAML_SEQUENCE_START_EVENT) anchor = e.data.sequence_start.anchor, tag = e.data.sequence_start.tag;
        if (e.type == YAML_MAPPING_START_EVENT) anchor = e.data.mapping_start.anchor, tag = e.data.mapping_start.tag;
        if (e.type == YAML_ALIAS_EVENT || anchor || tag) {
            st = ctx_fail(L->ctx, RTRT_ERR_PARSE, "%s:%zu: YAML anchors, aliases and tags are not JSON", L->path,
                          e.start_mark.line + 1);
            yaml_event_delete(&e);
            break;
        }
        switch (e.type) {
        case YAML_SEQUENCE_START_EVENT:
        case YAML_MAPPING_START_EVENT:
            if (++depth > SCENE_MAX_DEPTH)
                st = ctx_fail(L->ctx, RTRT_ERR_PARSE, "%s:%zu: nested more than %d levels deep", L->path,
                              e.start_mark.line + 1, SCENE_MAX_DEPTH);
            break;
        case YAML_SEQUENCE_END_EVENT:
        case YAML_MAPPING_END_EVENT: depth--; break;
        case YAML_DOCUMENT_END_EVENT: /* only the first document is loaded */
        case YAML_STREAM_END_EVENT: done = 1; break;
        default: break;
        }
        yaml_event_delete(&e);
    }
    yaml_parser_delete(&p);
    return st;
}

/* Reads the whole file, a regular file of at most SCENE_MAX_BYTES, and checks
 * its nesting before libyaml builds a document of it. */
static rtrt_status read_scene_text(loader *L, char **out, size_t *len)
{
    const char *why = NULL;
    unsigned long long size = 0;
    int fd = io_open_regular(L->path, &why, &size);
    if (fd < 0) return ctx_fail(L->ctx, RTRT_ERR_IO, "%s: cannot open: %s", L->path, why);
    if (size > SCENE_MAX_BYTES) {
        close(fd);
        return ctx_fail(L->ctx, RTRT_ERR_PARSE, "%s: %llu bytes is too large for a scene file (at most %u)", L->path,
                        size, SCENE_MAX_BYTES);
    }
    char *buf = mem_malloc((size_t)size + 1);
    if (!buf) {
        close(fd);
        return ctx_fail(L->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    size_t got = 0;
    while (got < size) {
        ssize_t n = read(fd, buf + got, (size_t)size - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        got += (size_t)n;
    }
    int err = errno;
    close(fd);
    if (got < size) {
        mem_free(buf);
        return ctx_fail(L->ctx, RTRT_ERR_IO, "%s: read error: %s", L->path, got ? "file shrank" : strerror(err));
    }
    buf[got] = '\0';
    rtrt_status st = check_depth(L, buf, got);
    if (st) {
        mem_free(buf);
        return st;
    }
    *out = buf;
    *len = got;
    return RTRT_OK;
}

rtrt_status rtrt_scene_load(rtrt_context *ctx, const char *path, rtrt_scene **out, rtrt_scene_settings *settings)
{
    return rtrt_scene_load_with(ctx, path, NULL, out, settings);
}

rtrt_status rtrt_scene_load_with(rtrt_context *ctx, const char *path, const rtrt_scene_load_desc *desc,
                                 rtrt_scene **out, rtrt_scene_settings *settings)
{
    *out = NULL;
    rtrt_scene_settings dummy;
    loader L;
    memset(&L, 0, sizeof L);
    if (desc) L.opt = *desc;
    L.ctx = ctx;
    L.path = path;
    L.set = settings ? settings : &dummy;
    memset(L.set, 0, sizeof *L.set);
    L.set->shadows = -1;
    const char *slash = strrchr(path, '/');
    if (slash) snprintf(L.dir, sizeof L.dir, "%.*s", (int)(slash - path), path);
    char *text = NULL;
    size_t text_len = 0;
    rtrt_status st = read_scene_text(&L, &text, &text_len);
    if (st) return st;
    yaml_parser_t parser;
    if (!yaml_parser_initialize(&parser)) {
        mem_free(text);
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, text_len);
    int ok = yaml_parser_load(&parser, &L.doc);
    if (!ok) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s:%zu:%zu: syntax error: %s", path, parser.problem_mark.line + 1,
                                  parser.problem_mark.column + 1, parser.problem ? parser.problem : "unreadable");
        yaml_parser_delete(&parser);
        mem_free(text);
        return st;
    }
    yaml_parser_delete(&parser);
    mem_free(text);
    yaml_node_t *root = yaml_document_get_root_node(&L.doc);
    if (root && (st = check_keys(&L))) goto done;
    if (!root || root->type != YAML_MAPPING_NODE) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s:1: a scene file is one JSON object", path);
        goto done;
    }
    if ((st = rtrt_scene_create(ctx, &L.scene))) goto done;
    static const char *const keys[] = {"camera", "render", "ambient", "textures", "materials", "lights", "objects", NULL};
    if ((st = only_keys(&L, root, "the scene", keys))) goto done;
    yaml_node_t *n;
    /* textures, then materials: later sections refer to them by name, wherever they stand */
    if ((n = get(&L, root, "textures", NULL)) && (st = load_textures(&L, n))) goto done;
    if ((n = get(&L, root, "materials", NULL)) && (st = load_materials(&L, n))) goto done;
    if ((n = get(&L, root, "camera", NULL)) && (st = load_camera(&L, n))) goto done;
    if ((n = get(&L, root, "render", NULL)) && (st = load_render(&L, n))) goto done;
    if ((n = get(&L, root, "ambient", NULL)) && (st = load_ambient(&L, n))) goto done;
    if ((n = get(&L, root, "lights", NULL)) && (st = load_lights(&L, n))) goto done;
    n = get(&L, root, "objects", NULL);
    if (!n) {
        st = fail(&L, root, "missing 'objects'");
        goto done;
    }
    if (n->type != YAML_SEQUENCE_NODE) {
        st = fail(&L, n, "'objects': expected an array");
        goto done;
    }
    for (yaml_node_item_t *it = n->data.sequence.items.start; it < n->data.sequence.items.top && !st; it++)
        st = load_object(&L, node(&L, *it));
    if (!st) st = api(&L, root, rtrt_scene_commit(L.scene));
done:
    yaml_document_delete(&L.doc);
    if (st) {
        rtrt_scene_destroy(L.scene);
        return st;
    }
    *out = L.scene;
    return RTRT_OK;
}

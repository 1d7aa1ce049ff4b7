/* scene_load.c — scene description files: the sections of a scene file
 * (camera, render, ambient, textures, materials, lights, objects) into a
 * scene, through the public API. The format is JSON, read through libyaml
 * (yaml_read.h: the document, its hostile-input checks and the typed value
 * readers, every error with file:line and the key). Unknown keys are errors,
 * never ignored. What a file leaves out takes the library's defaults (the
 * scene's ambient light, rtrt_volume_style_default), so a scene file and the
 * tool show the same thing for the same data. */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "../par/context.h"
#include "yaml_read.h"

#define MAX_NAMED 256

typedef struct loader {
    yr_doc y; /* the document: every reader below goes through it */
    rtrt_context *ctx;
    const char *path;
    char dir[PATH_MAX];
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

/* The yaml_read.h readers over the loader's document, under the short names
 * every section (and the primitive branches of load_object) is written in. */
static rtrt_status fail(loader *L, const yaml_node_t *n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static rtrt_status fail(loader *L, const yaml_node_t *n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    rtrt_status st = yr_vfail(&L->y, n, fmt, ap);
    va_end(ap);
    return st;
}
static inline yaml_node_t *node(loader *L, int id) { return yr_node(&L->y, id); }
static inline const char *key_text(const yaml_node_t *k) { return yr_key_text(k); }
static inline yaml_node_t *get(loader *L, yaml_node_t *m, const char *key, yaml_node_t **key_node)
{
    return yr_get(&L->y, m, key, key_node);
}
static inline rtrt_status only_keys(loader *L, yaml_node_t *m, const char *what, const char *const *allowed)
{
    return yr_only_keys(&L->y, m, what, allowed);
}
static inline rtrt_status to_number(loader *L, yaml_node_t *n, const char *key, double *out)
{
    return yr_to_number(&L->y, n, key, out);
}
static inline rtrt_status number(loader *L, yaml_node_t *m, const char *key, double lo, double hi, int required,
                                 double *out)
{
    return yr_number(&L->y, m, key, lo, hi, required, out);
}
static inline rtrt_status numbers(loader *L, yaml_node_t *m, const char *key, int n, int n_max, int required,
                                  double *out, int *count)
{
    return yr_numbers(&L->y, m, key, n, n_max, required, out, count);
}
static inline rtrt_status vec(loader *L, yaml_node_t *m, const char *key, int required, rtrt_vec3 *out)
{
    return yr_vec(&L->y, m, key, required, out);
}
static inline rtrt_status string(loader *L, yaml_node_t *m, const char *key, int required, const char **out)
{
    return yr_string(&L->y, m, key, required, out);
}
static inline rtrt_status boolean(loader *L, yaml_node_t *m, const char *key, int *out)
{
    return yr_boolean(&L->y, m, key, out);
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
    static const char *const keys[] = {"eye", "look", "up", "fov", "ortho", "ortho_height", NULL};
    rtrt_status st;
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'camera': expected an object");
    rtrt_camera c = {{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 50};
    double fov = c.fov_deg, height = 0;
    if ((st = only_keys(L, m, "camera", keys)) || (st = vec(L, m, "eye", 1, &c.eye)) || (st = vec(L, m, "look", 1, &c.look)) ||
        (st = vec(L, m, "up", 0, &c.up)) || (st = number(L, m, "fov", 1e-3, 179.9, 0, &fov)) ||
        (st = boolean(L, m, "ortho", &c.ortho)) || (st = number(L, m, "ortho_height", 0, 1e30, 0, &height)))
        return st;
    c.fov_deg = (float)fov;
    c.ortho_height = (float)height;
    L->set->camera = c;
    L->set->have_camera = 1;
    return RTRT_OK;
}

static rtrt_status load_render(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"size", "spp", "max_depth", "background", "shadows", "environment", "accel", NULL};
    rtrt_status st;
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'render': expected an object");
    if ((st = only_keys(L, m, "render", keys))) return st;
    double size[2] = {0, 0}, spp = 0, depth = 0;
    if ((st = numbers(L, m, "size", 2, 0, 0, size, NULL)) || (st = number(L, m, "spp", 1, RTRT_MAX_SPP, 0, &spp)) ||
        (st = number(L, m, "max_depth", 1, RTRT_MAX_DEPTH, 0, &depth)))
        return st;
    if (get(L, m, "size", NULL) &&
        !(size[0] >= 1 && size[0] <= RTRT_MAX_IMAGE_SIDE && size[1] >= 1 && size[1] <= RTRT_MAX_IMAGE_SIDE &&
          size[0] == floor(size[0]) && size[1] == floor(size[1])))
        return fail(L, get(L, m, "size", NULL), "'size': expected two whole numbers in 1..%d", RTRT_MAX_IMAGE_SIDE);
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
    const char *accel = NULL;
    if ((st = string(L, m, "accel", 0, &accel))) return st;
    if (accel) {
        rtrt_accel_kind k;
        yaml_node_t *an = get(L, m, "accel", NULL);
        if (rtrt_accel_parse(accel, &k)) {
#define ACCEL_NAME_(kind, name) " " name
            return fail(L, an, "'accel': unknown acceleration structure '%s' (one of:" RTRT_ACCEL_LIST(ACCEL_NAME_) ")", accel);
#undef ACCEL_NAME_
        }
        L->set->accel = (int)k;
        /* the caller's choice, when it makes one, stands over the file's */
        if (!L->opt.override_accel && (st = api(L, an, rtrt_scene_set_accel(L->scene, k)))) return st;
    }
    return RTRT_OK;
}

static rtrt_status load_ambient(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"sky", "ground", "up", NULL};
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'ambient': expected an object");
    /* a key the file leaves out keeps the library's value */
    rtrt_ambient a;
    rtrt_scene_get_ambient(L->scene, &a);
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

/* One [r, g, b] array node; `shape` is the message when n is not one. */
static rtrt_status rgb_node(loader *L, yaml_node_t *n, const char *key, const char *shape, rtrt_vec3 *out)
{
    if (n->type != YAML_SEQUENCE_NODE || n->data.sequence.items.top - n->data.sequence.items.start != 3)
        return fail(L, n, "%s", shape);
    double c[3];
    for (int j = 0; j < 3; j++) {
        rtrt_status st = to_number(L, node(L, n->data.sequence.items.start[j]), key, &c[j]);
        if (st) return st;
    }
    *out = (rtrt_vec3){(float)c[0], (float)c[1], (float)c[2]};
    return RTRT_OK;
}

/* A procedural texture's two colours, "colors": [[r, g, b], [r, g, b]]. */
static rtrt_status texture_colors(loader *L, yaml_node_t *v, rtrt_texture_desc *d)
{
    static const char shape[] = "'colors': expected two [r, g, b]";
    yaml_node_t *cols = get(L, v, "colors", NULL);
    if (!cols) return RTRT_OK;
    if (cols->type != YAML_SEQUENCE_NODE || cols->data.sequence.items.top - cols->data.sequence.items.start != 2)
        return fail(L, cols, shape);
    rtrt_status st = rgb_node(L, node(L, cols->data.sequence.items.start[0]), "colors", shape, &d->a);
    if (!st) st = rgb_node(L, node(L, cols->data.sequence.items.start[1]), "colors", shape, &d->b);
    return st;
}

/* The kind a texture's "type" names; an image's file is resolved into path. */
static rtrt_status texture_kind(loader *L, yaml_node_t *v, const char *name, const char *type, const char *file,
                                char *path, size_t size, rtrt_texture_desc *d)
{
    if (strcmp(type, "image") == 0) {
        if (!file) return fail(L, v, "texture '%s': an image needs 'file'", name);
        resolve(L, file, path, size);
        d->kind = RTRT_TEXTURE_IMAGE;
        d->path = path;
    } else if (strcmp(type, "checker") == 0) {
        d->kind = RTRT_TEXTURE_CHECKER;
    } else if (strcmp(type, "noise") == 0) {
        d->kind = RTRT_TEXTURE_NOISE;
    } else if (strcmp(type, "marble") == 0) {
        d->kind = RTRT_TEXTURE_MARBLE;
    } else {
        return fail(L, get(L, v, "type", NULL), "texture '%s': unknown type '%s' (image, checker, noise, marble)", name,
                    type);
    }
    return RTRT_OK;
}

/* Texture `name` (key node k) described by object v. */
static rtrt_status load_texture(loader *L, yaml_node_t *k, yaml_node_t *v, const char *name)
{
    static const char *const keys[] = {"type", "file", "wrap", "colors", "scale", NULL};
    if (v->type != YAML_MAPPING_NODE) return fail(L, v, "texture '%s': expected an object", name);
    if (L->tex_named == MAX_NAMED || strlen(name) >= sizeof L->tex_names[0])
        return fail(L, k, "too many textures, or name '%s' too long", name);
    char what[96];
    snprintf(what, sizeof what, "texture '%s'", name);
    const char *type = NULL, *file = NULL, *wrap = "repeat";
    double scale = 1;
    rtrt_texture_desc d = {RTRT_TEXTURE_IMAGE, NULL, 0, {0.9f, 0.9f, 0.9f}, {0.1f, 0.1f, 0.1f}, 0};
    char path[2 * PATH_MAX];
    rtrt_status st;
    if ((st = only_keys(L, v, what, keys)) || (st = string(L, v, "type", 1, &type)) ||
        (st = string(L, v, "file", 0, &file)) || (st = string(L, v, "wrap", 0, &wrap)) ||
        (st = number(L, v, "scale", 1e-6, 1e6, 0, &scale)) || (st = texture_colors(L, v, &d)) ||
        (st = texture_kind(L, v, name, type, file, path, sizeof path, &d)))
        return st;
    if (strcmp(wrap, "repeat") != 0 && strcmp(wrap, "clamp") != 0)
        return fail(L, get(L, v, "wrap", NULL), "'wrap': repeat or clamp");
    d.clamp = strcmp(wrap, "clamp") == 0;
    d.scale = (float)scale;
    if ((st = api(L, get(L, v, "file", NULL) ? get(L, v, "file", NULL) : v,
                  rtrt_scene_add_texture(L->scene, &d, &L->tex_ids[L->tex_named]))))
        return st;
    snprintf(L->tex_names[L->tex_named++], sizeof L->tex_names[0], "%s", name);
    return RTRT_OK;
}

/* A section of named things ("textures", "materials"): each entry, in file
 * order, through load_one(L, key node, value, name). */
static rtrt_status load_named(loader *L, yaml_node_t *m, const char *section,
                              rtrt_status (*load_one)(loader *L, yaml_node_t *k, yaml_node_t *v, const char *name))
{
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "'%s': expected an object of named %s", section, section);
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(L, p->key);
        const char *name = key_text(k);
        if (!name) return fail(L, k ? k : m, "a key must be a quoted string");
        rtrt_status st = load_one(L, k, node(L, p->value), name);
        if (st) return st;
    }
    return RTRT_OK;
}

static rtrt_status load_textures(loader *L, yaml_node_t *m) { return load_named(L, m, "textures", load_texture); }
/* The material kind a "type" names ("glass" is another name for dielectric). */
static rtrt_status material_kind(loader *L, yaml_node_t *v, const char *name, const char *type,
                                 rtrt_material_kind *kind)
{
    static const struct {
        const char *type;
        rtrt_material_kind kind;
    } kinds[] = {{"diffuse", RTRT_MATERIAL_DIFFUSE},       {"phong", RTRT_MATERIAL_PHONG},
                 {"metal", RTRT_MATERIAL_METAL},           {"dielectric", RTRT_MATERIAL_DIELECTRIC},
                 {"glass", RTRT_MATERIAL_DIELECTRIC},      {"polished", RTRT_MATERIAL_POLISHED},
                 {"emissive", RTRT_MATERIAL_EMISSIVE}};
    for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
        if (strcmp(type, kinds[i].type) == 0) {
            *kind = kinds[i].kind;
            return RTRT_OK;
        }
    return fail(L, get(L, v, "type", NULL),
                "material '%s': unknown type '%s' (diffuse, phong, metal, dielectric, polished, emissive)", name, type);
}

/* Material `name` (key node k) described by object v. */
static rtrt_status load_material(loader *L, yaml_node_t *k, yaml_node_t *v, const char *name)
{
    static const char *const keys[] = {"type",      "color", "specular", "shininess",  "ior",
                                       "absorb",    "roughness", "texture", "bump", "bump_scale", NULL};
    if (v->type != YAML_MAPPING_NODE) return fail(L, v, "material '%s': expected an object", name);
    if (L->named == MAX_NAMED) return fail(L, k, "more than %d materials", MAX_NAMED);
    if (strlen(name) >= sizeof L->names[0]) return fail(L, k, "material name '%s' is too long", name);
    for (int i = 0; i < L->named; i++)
        if (strcmp(L->names[i], name) == 0) return fail(L, k, "material '%s' is defined twice", name);
    rtrt_status st;
    const char *type = "diffuse";
    rtrt_material mat = RTRT_DEFAULT_MATERIAL;
    double shin = RTRT_DEFAULT_SHININESS, ior = RTRT_DEFAULT_IOR, rough = 0, bump_scale = 1;
    char what[96];
    snprintf(what, sizeof what, "material '%s'", name);
    if ((st = only_keys(L, v, what, keys)) || (st = string(L, v, "type", 0, &type)) ||
        (st = vec(L, v, "color", 0, &mat.color)) || (st = vec(L, v, "specular", 0, &mat.specular)) ||
        (st = number(L, v, "shininess", 1, 100000, 0, &shin)) || (st = number(L, v, "ior", 1, 10, 0, &ior)) ||
        (st = vec(L, v, "absorb", 0, &mat.absorb)) || (st = number(L, v, "roughness", 0, 1, 0, &rough)) ||
        (st = texture_of(L, v, "texture", &mat.texture)) || (st = texture_of(L, v, "bump", &mat.bump)) ||
        (st = number(L, v, "bump_scale", -100, 100, 0, &bump_scale)))
        return st;
    mat.ior = (float)ior;
    mat.roughness = (float)rough;
    mat.bump_scale = (float)bump_scale;
    if (mat.absorb.x < 0 || mat.absorb.y < 0 || mat.absorb.z < 0)
        return fail(L, get(L, v, "absorb", NULL), "material '%s': 'absorb' must not be negative", name);
    if ((st = material_kind(L, v, name, type, &mat.kind))) return st;
    mat.shininess = (float)shin;
    if ((st = api(L, v, rtrt_scene_add_material(L->scene, &mat, &L->ids[L->named])))) return st;
    snprintf(L->names[L->named++], sizeof L->names[0], "%s", name);
    return RTRT_OK;
}

static rtrt_status load_materials(loader *L, yaml_node_t *m) { return load_named(L, m, "materials", load_material); }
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
            rtrt_material dm = RTRT_DEFAULT_MATERIAL;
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

/* A spot light's cone: position, direction, half-angle and soft edge. */
static rtrt_status light_spot(loader *L, yaml_node_t *m, rtrt_light *l)
{
    double angle = 30, soft = 5;
    rtrt_status st;
    l->kind = RTRT_LIGHT_SPOT;
    if ((st = vec(L, m, "position", 1, &l->position)) || (st = vec(L, m, "direction", 1, &l->direction)) ||
        (st = number(L, m, "angle", 0.1, 89.9, 0, &angle)) || (st = number(L, m, "soft", 0.01, 89.9, 0, &soft)))
        return st;
    l->spot_angle = (float)angle;
    l->spot_soft = (float)soft;
    return RTRT_OK;
}

/* An area light (kind sphere or rect): its shape and shadow rays. */
static rtrt_status light_area(loader *L, yaml_node_t *m, rtrt_light_kind kind, rtrt_light *l)
{
    double radius = 0, samples = 4;
    rtrt_status st;
    l->kind = kind;
    if ((st = vec(L, m, "position", 1, &l->position)) ||
        (st = number(L, m, "samples", 1, RTRT_MAX_LIGHT_SAMPLES, 0, &samples)))
        return st;
    if (kind == RTRT_LIGHT_SPHERE && (st = number(L, m, "radius", 1e-6, 1e6, 1, &radius))) return st;
    if (kind == RTRT_LIGHT_RECT && ((st = vec(L, m, "edge1", 1, &l->edge1)) || (st = vec(L, m, "edge2", 1, &l->edge2))))
        return st;
    l->radius = (float)radius;
    l->samples = (int)samples;
    return RTRT_OK;
}

static rtrt_status load_light(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"type", "position", "direction", "color", "angle", "soft",
                                       "radius", "edge1", "edge2", "samples", NULL};
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "light: expected an object");
    rtrt_status st;
    const char *type = NULL;
    rtrt_light l = {RTRT_LIGHT_POINT, {0, 0, 0}, {0, -1, 0}, {1, 1, 1}};
    if ((st = only_keys(L, m, "light", keys)) || (st = string(L, m, "type", 1, &type)) ||
        (st = vec(L, m, "color", 0, &l.color)))
        return st;
    if (strcmp(type, "point") == 0) {
        st = vec(L, m, "position", 1, &l.position);
    } else if (strcmp(type, "directional") == 0) {
        l.kind = RTRT_LIGHT_DIRECTIONAL;
        st = vec(L, m, "direction", 1, &l.direction);
    } else if (strcmp(type, "spot") == 0) {
        st = light_spot(L, m, &l);
    } else if (strcmp(type, "sphere") == 0 || strcmp(type, "rect") == 0) {
        st = light_area(L, m, type[0] == 's' ? RTRT_LIGHT_SPHERE : RTRT_LIGHT_RECT, &l);
    } else {
        return fail(L, get(L, m, "type", NULL), "light: unknown type '%s' (point, directional, spot, sphere, rect)",
                    type);
    }
    return st ? st : api(L, m, rtrt_scene_add_light(L->scene, &l));
}

static rtrt_status load_lights(loader *L, yaml_node_t *seq)
{
    if (seq->type != YAML_SEQUENCE_NODE) return fail(L, seq, "'lights': expected an array");
    for (yaml_node_item_t *it = seq->data.sequence.items.start; it < seq->data.sequence.items.top; it++) {
        rtrt_status st = load_light(L, node(L, *it));
        if (st) return st;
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

/* A raw volume: the object gives dims, voxel type, byte order, header size. */
static rtrt_status volume_raw(loader *L, yaml_node_t *m, const char *path, const char *vtype, const char *endian,
                              int no_bricking, rtrt_volume **v)
{
    double dims[3], sp[3] = {1, 1, 1}, header = 0;
    rtrt_volume_desc d;
    memset(&d, 0, sizeof d);
    rtrt_status st;
    if ((st = numbers(L, m, "dims", 3, 0, 1, dims, NULL)) || (st = numbers(L, m, "spacing", 3, 0, 0, sp, NULL)) ||
        (st = number(L, m, "header", 0, 1e15, 0, &header)))
        return st;
    if (rtrt_voxel_type_parse(vtype, &d.type))
        return fail(L, get(L, m, "voxel_type", NULL), "unknown voxel_type '%s' (u8, i8, u16, i16, i32, u32, f32, f64)", vtype);
    if (strcmp(endian, "little") != 0 && strcmp(endian, "big") != 0)
        return fail(L, get(L, m, "endian", NULL), "'endian': little or big");
    for (int a = 0; a < 3; a++) {
        if (!(dims[a] >= RTRT_MIN_VOLUME_SIDE && dims[a] <= RTRT_MAX_VOLUME_SIDE && dims[a] == floor(dims[a])))
            return fail(L, get(L, m, "dims", NULL), "'dims': whole numbers in %d..%d", RTRT_MIN_VOLUME_SIDE,
                        RTRT_MAX_VOLUME_SIDE);
        if (!(sp[a] > 0)) return fail(L, get(L, m, "spacing", NULL), "'spacing' must be positive");
        d.dims[a] = (int)dims[a];
        d.spacing[a] = (float)sp[a];
    }
    d.big_endian = strcmp(endian, "big") == 0;
    d.no_bricking = no_bricking;
    d.header_bytes = (size_t)header;
    return api(L, get(L, m, "file", NULL), rtrt_volume_load_raw(L->ctx, path, &d, v));
}

/* A NIfTI or NRRD file, which knows its own layout; "spacing" (a head in
 * metres, say) replaces the file's. */
static rtrt_status volume_file(loader *L, yaml_node_t *m, const char *file, const char *path, int no_bricking,
                               rtrt_volume **v)
{
    if (get(L, m, "voxel_type", NULL) || get(L, m, "endian", NULL) || get(L, m, "header", NULL))
        return fail(L, m, "'voxel_type', 'endian' and 'header' describe raw volumes (with 'dims'); %s has its own", file);
    double sp[3] = {0, 0, 0};
    rtrt_status st = numbers(L, m, "spacing", 3, 0, 0, sp, NULL);
    if (st) return st;
    if (get(L, m, "spacing", NULL) && !(sp[0] > 0 && sp[1] > 0 && sp[2] > 0))
        return fail(L, get(L, m, "spacing", NULL), "'spacing' must be positive");
    /* the reader is chosen where the tool and rtrt_volume_load choose it; a
     * raw file is told what a scene file needs (rtrt_volume_load would name
     * the tool's options) */
    if (rtrt_file_kind_of(path) == RTRT_FILE_RAW_VOLUME)
        return fail(L, get(L, m, "file", NULL), "%s: a raw volume needs 'dims' (and 'voxel_type' unless u8)", file);
    if ((st = api(L, get(L, m, "file", NULL), rtrt_volume_load(L->ctx, path, no_bricking, v)))) return st;
    const float spacing[3] = {(float)sp[0], (float)sp[1], (float)sp[2]};
    if (sp[0] > 0 && (st = api(L, get(L, m, "spacing", NULL), rtrt_volume_set_spacing(L->ctx, *v, spacing)))) {
        rtrt_volume_destroy(*v);
        *v = NULL;
    }
    return st;
}

/* "iso_color": one [r, g, b] for each of the first isovalues. */
static rtrt_status volume_iso_colors(loader *L, yaml_node_t *m, int n_iso, rtrt_volume_style *vs)
{
    static const char shape[] = "'iso_color': one [r, g, b] per isovalue";
    yaml_node_t *cols = get(L, m, "iso_color", NULL);
    if (!cols) return RTRT_OK;
    if (cols->type != YAML_SEQUENCE_NODE) return fail(L, cols, "'iso_color': expected an array of [r, g, b]");
    int k = 0;
    for (yaml_node_item_t *it = cols->data.sequence.items.start; it < cols->data.sequence.items.top; it++, k++) {
        yaml_node_t *c = node(L, *it);
        if (k >= n_iso) return fail(L, c, shape);
        rtrt_status st = rgb_node(L, c, "iso_color", shape, &vs->iso_color[k]);
        if (st) return st;
    }
    return RTRT_OK;
}

/* How volume v is shown: rtrt_volume_style_default(v) (the palette, the MIP
 * window the tool uses), with what the object gives in place of it. */
static rtrt_status volume_style(loader *L, yaml_node_t *m, const rtrt_volume *v, int mip, rtrt_volume_style *vs)
{
    *vs = rtrt_volume_style_default(v);
    if (mip) vs->mode = RTRT_VOLUME_MIP;
    double iso[RTRT_MAX_ISOVALUES], op[RTRT_MAX_ISOVALUES], win[2] = {vs->window_lo, vs->window_hi}, clip[6];
    int n_iso = 0, n_op = 0;
    rtrt_status st;
    if ((st = numbers(L, m, "iso", 1, RTRT_MAX_ISOVALUES, 0, iso, &n_iso)) ||
        (st = numbers(L, m, "iso_opacity", 1, RTRT_MAX_ISOVALUES, 0, op, &n_op)) ||
        (st = numbers(L, m, "window", 2, 0, 0, win, NULL)))
        return st;
    int dvr = 0, shown = mip + (n_iso > 0) + (get(L, m, "slice", NULL) != NULL);
    if ((st = boolean(L, m, "dvr", &dvr))) return st;
    if (shown + dvr > 1) return fail(L, m, "'iso', 'mip', 'dvr' and 'slice' exclude each other");
    if (!shown && !dvr) return fail(L, m, "a volume needs 'iso' (or \"mip\": true, \"dvr\": true, \"slice\": [..])");
    if (n_iso) vs->iso_count = n_iso;
    for (int i = 0; i < n_iso; i++) vs->iso[i] = (float)iso[i];
    for (int i = 0; i < n_op && i < n_iso; i++) vs->iso_opacity[i] = (float)op[i];
    if ((st = volume_iso_colors(L, m, n_iso, vs))) return st;
    vs->window_lo = (float)win[0];
    vs->window_hi = (float)win[1];
    if (!(vs->window_hi > vs->window_lo)) vs->window_hi = vs->window_lo + 1.0f;
    if (get(L, m, "clip", NULL)) {
        if ((st = numbers(L, m, "clip", 6, 0, 1, clip, NULL))) return st;
        vs->clip_enabled = 1;
        vs->clip_lo = (rtrt_vec3){(float)clip[0], (float)clip[1], (float)clip[2]};
        vs->clip_hi = (rtrt_vec3){(float)clip[3], (float)clip[4], (float)clip[5]};
    }
    return RTRT_OK;
}

/* DVR, slices and colour maps (issue 14): "dvr": true with "tf" (a preset
 * name or a ParaView colour-map file, relative to the scene file; default
 * ramp), "step", "tf_shift"; "slice": [nx, ny, nz, d] (world plane n.p = d);
 * "colormap" for MIP and slices. The transfer function is the scene's. */
static rtrt_status volume_dvr_keys(loader *L, yaml_node_t *m, const rtrt_volume *v, rtrt_volume_style *vs)
{
    int dvr = 0;
    const char *tf_name = NULL, *cmap = NULL;
    double step = 0, shift = 0, plane[4];
    rtrt_status st;
    if ((st = boolean(L, m, "dvr", &dvr)) || (st = string(L, m, "tf", 0, &tf_name)) ||
        (st = number(L, m, "step", 1e-6, 1e30, 0, &step)) || (st = number(L, m, "tf_shift", -1e30, 1e30, 0, &shift)) ||
        (st = string(L, m, "colormap", 0, &cmap)))
        return st;
    vs->step = (float)step;
    vs->tf_shift = (float)shift;
    if (cmap && rtrt_colormap_parse(cmap, &vs->colormap))
        return fail(L, get(L, m, "colormap", NULL), "'colormap': unknown map '%s' (grey, viridis, inferno, coolwarm)", cmap);
    if (get(L, m, "slice", NULL)) {
        if ((st = numbers(L, m, "slice", 4, 0, 1, plane, NULL))) return st;
        if (plane[0] == 0 && plane[1] == 0 && plane[2] == 0)
            return fail(L, get(L, m, "slice", NULL), "'slice': the plane's normal [nx, ny, nz] must not be zero");
        vs->mode = RTRT_VOLUME_SLICE;
        vs->slice_normal = (rtrt_vec3){(float)plane[0], (float)plane[1], (float)plane[2]};
        vs->slice_offset = (float)plane[3];
        if (!get(L, m, "window", NULL)) { /* a slice shows the whole range */
            rtrt_volume_info(v, NULL, &vs->window_lo, &vs->window_hi, NULL);
            if (!(vs->window_hi > vs->window_lo)) vs->window_hi = vs->window_lo + 1.0f;
        }
    }
    if (!dvr && !tf_name) return RTRT_OK;
    if (dvr) vs->mode = RTRT_VOLUME_DVR;
    float mn, mx;
    rtrt_volume_info(v, NULL, &mn, &mx, NULL);
    rtrt_transfer_function *tf = NULL;
    const char *name = tf_name ? tf_name : "ramp";
    yaml_node_t *at = tf_name ? get(L, m, "tf", NULL) : m;
    if (rtrt_transfer_function_preset(L->ctx, name, mn, mx > mn ? mx : mn + 1.0f, &tf) != RTRT_OK) {
        if (!strchr(name, '.') && !strchr(name, '/'))
            return fail(L, at, "'tf': '%s' is not a preset (%s) nor a file (a .json path)", name,
                        rtrt_transfer_function_presets());
        char path[2 * PATH_MAX];
        resolve(L, name, path, sizeof path);
        if ((st = api(L, at, rtrt_transfer_function_load(L->ctx, path, &tf)))) return st;
    }
    if ((st = api(L, at, rtrt_scene_adopt_transfer_function(L->scene, tf)))) {
        rtrt_transfer_function_destroy(tf);
        return st;
    }
    vs->tf = tf;
    return RTRT_OK;
}

/* A volume object: raw when it gives "dims", else a file that knows its own
 * layout. The scene adopts the volume (destroyed with it). */
static rtrt_status load_volume(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"type", "file", "dims", "voxel_type", "spacing", "endian", "header", "origin",
                                       "iso", "iso_color", "iso_opacity", "mip", "mip_step", "window", "clip",
                                       "no_bricking", "dvr", "tf", "step", "tf_shift", "slice", "colormap", "time", NULL};
    rtrt_status st;
    const char *file = NULL, *vtype = "u8", *endian = "little";
    int no_bricking = 0, mip = 0;
    if ((st = only_keys(L, m, "volume", keys)) || (st = string(L, m, "file", 1, &file)) ||
        (st = string(L, m, "voxel_type", 0, &vtype)) || (st = string(L, m, "endian", 0, &endian)) ||
        (st = boolean(L, m, "no_bricking", &no_bricking)) || (st = boolean(L, m, "mip", &mip)))
        return st;
    char path[2 * PATH_MAX];
    resolve(L, file, path, sizeof path);
    rtrt_volume *v = NULL;
    st = get(L, m, "dims", NULL) ? volume_raw(L, m, path, vtype, endian, no_bricking, &v)
                                 : volume_file(L, m, file, path, no_bricking, &v);
    if (st) return st;
    rtrt_volume_style vs;
    /* the file's own placement of voxel (0,0,0) unless "origin" gives one */
    double xf[16];
    rtrt_volume_get_transform(v, xf);
    rtrt_vec3 origin = {(float)xf[3], (float)xf[7], (float)xf[11]};
    double t = 0, mstep = 0;
    uint32_t id;
    if (!(st = volume_style(L, m, v, mip, &vs)) && !(st = volume_dvr_keys(L, m, v, &vs)) &&
        !(st = vec(L, m, "origin", 0, &origin)) && !(st = number(L, m, "time", 0, RTRT_MAX_TIME_STEPS - 1, 0, &t)) &&
        !(st = number(L, m, "mip_step", 0, RTRT_MAX_MIP_STEP, 0, &mstep))) {
        if (t != floor(t) || t >= rtrt_volume_steps(v))
            st = fail(L, get(L, m, "time", NULL), "'time': a whole step number, 0..%d for %s", rtrt_volume_steps(v) - 1, file);
        else if (mstep > 0 && mstep < RTRT_MIN_MIP_STEP)
            st = fail(L, get(L, m, "mip_step", NULL), "'mip_step': 0 (exact) or 0.01..1e6 voxels");
        vs.time = (int)t;
    }
    if (!st) st = api(L, m, rtrt_scene_adopt_volume(L->scene, v, origin, &vs, &id));
    if (st) {
        rtrt_volume_destroy(v); /* not adopted: still ours */
        return st;
    }
    /* beside the style, not in it (rtrt_volume_style keeps its layout) */
    return api(L, m, rtrt_scene_set_volume_mip_step(L->scene, id, (float)mstep));
}
/* Shape parameters from the scene file, by kind (VEC or NUM, as
 * RTRT_SHAPE_LIST names them): every one required; a number is positive. */
static inline rtrt_status shape_param_VEC(loader *L, yaml_node_t *m, const char *key, rtrt_vec3 *out)
{
    return vec(L, m, key, 1, out);
}

static inline rtrt_status shape_param_NUM(loader *L, yaml_node_t *m, const char *key, float *out)
{
    double d = 0;
    rtrt_status st = number(L, m, key, 1e-30, 1e30, 1, &d);
    *out = (float)d;
    return st;
}

/* One reader per shape kind, generated from the list: its keys (besides
 * "type" and "material"), then each parameter in the list's order. */
#define SHAPE_KEY_(type, key) #key,
#define SHAPE_READ_(type, key) (st = shape_param_##type(L, m, #key, &p->key)) ||
#define SHAPE_READER_(KIND, name, plural, shading, params)                                   \
    static rtrt_status read_##name(loader *L, yaml_node_t *m, rtrt_shape_##name *p)         \
    {                                                                                        \
        rtrt_status st = RTRT_OK;                                                            \
        if (params 0) return st;                                                             \
        return RTRT_OK;                                                                      \
    }
RTRT_SHAPE_LIST(SHAPE_READER_, SHAPE_READ_)
#undef SHAPE_READER_
#define SHAPE_KEYS_(KIND, name, plural, shading, params) \
    static const char *const name##_keys[] = {"type", "material", params NULL};
RTRT_SHAPE_LIST(SHAPE_KEYS_, SHAPE_KEY_)
#undef SHAPE_KEYS_
#undef SHAPE_KEY_
#undef SHAPE_READ_

/* A shape object: 1 in *matched when `type` names a shape kind. */
static rtrt_status load_shape(loader *L, yaml_node_t *m, const char *type, int *matched)
{
    rtrt_status st;
    uint32_t mat;
    rtrt_shape sh;
    memset(&sh, 0, sizeof sh);
    *matched = 1;
#define SHAPE_CASE_(KIND, name, plural, shading, params)                                             \
    if (strcmp(type, #name) == 0) {                                                                  \
        sh.kind = RTRT_SHAPE_##KIND;                                                                 \
        if ((st = only_keys(L, m, #name, name##_keys)) || (st = material_of(L, m, &mat, 0)) ||       \
            (st = read_##name(L, m, &sh.name)))                                                      \
            return st;                                                                               \
        return api(L, m, rtrt_scene_add_shape(L->scene, &sh, mat));                                  \
    }
    RTRT_SHAPE_LIST(SHAPE_CASE_, RTRT_SHAPE_NO_PARAMS_)
#undef SHAPE_CASE_
    *matched = 0;
    return RTRT_OK;
}

/* A mesh object: a file read through rtrt_scene_load_mesh, with its own
 * materials unless the object names one. */
static rtrt_status load_mesh_object(loader *L, yaml_node_t *m)
{
    static const char *const keys[] = {"type", "material", "file", "transform", NULL};
    uint32_t mat;
    const char *file = NULL;
    rtrt_status st;
    if ((st = only_keys(L, m, "mesh", keys)) || (st = material_of(L, m, &mat, 1)) || (st = string(L, m, "file", 1, &file)))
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

static rtrt_status load_object(loader *L, yaml_node_t *m)
{
    if (m->type != YAML_MAPPING_NODE) return fail(L, m, "object: expected an object");
    const char *type = NULL;
    rtrt_status st = string(L, m, "type", 1, &type);
    if (st) return st;
    if (strcmp(type, "volume") == 0) return load_volume(L, m);
    if (strcmp(type, "mesh") == 0) return load_mesh_object(L, m);
    int matched;
    st = load_shape(L, m, type, &matched);
    if (matched) return st;
#define SHAPE_NAME_(KIND, name, plural, shading, params) #name ", "
    return fail(L, get(L, m, "type", NULL), "unknown object type '%s' (%smesh, volume)", type,
                RTRT_SHAPE_LIST(SHAPE_NAME_, RTRT_SHAPE_NO_PARAMS_));
#undef SHAPE_NAME_
}

/* The sections of the root object. Textures, then materials: later
 * sections refer to them by name, wherever they stand in the file. */
static rtrt_status load_sections(loader *L, yaml_node_t *root)
{
    static const char *const keys[] = {"camera", "render", "ambient", "textures", "materials", "lights", "objects", NULL};
    static const struct {
        const char *key;
        rtrt_status (*load)(loader *L, yaml_node_t *n);
    } sections[] = {{"textures", load_textures}, {"materials", load_materials}, {"camera", load_camera},
                    {"render", load_render},     {"ambient", load_ambient},     {"lights", load_lights}};
    rtrt_status st = only_keys(L, root, "the scene", keys);
    yaml_node_t *n;
    for (size_t i = 0; !st && i < sizeof sections / sizeof sections[0]; i++)
        if ((n = get(L, root, sections[i].key, NULL))) st = sections[i].load(L, n);
    if (st) return st;
    n = get(L, root, "objects", NULL);
    if (!n) return fail(L, root, "missing 'objects'");
    if (n->type != YAML_SEQUENCE_NODE) return fail(L, n, "'objects': expected an array");
    for (yaml_node_item_t *it = n->data.sequence.items.start; it < n->data.sequence.items.top && !st; it++)
        st = load_object(L, node(L, *it));
    return st;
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
    CTX_DESC(ctx, CTX_DESC_SCENE_LOAD, desc, L.opt); /* the fields the caller's header has */
    L.ctx = ctx;
    L.path = path;
    L.set = settings ? settings : &dummy;
    memset(L.set, 0, sizeof *L.set);
    L.set->shadows = -1;
    L.set->accel = -1;
    const char *slash = strrchr(path, '/');
    if (slash) snprintf(L.dir, sizeof L.dir, "%.*s", (int)(slash - path), path);
    yaml_node_t *root = NULL;
    rtrt_status st = yr_load(&L.y, ctx, path, &root);
    if (st) return st;
    if (!(st = rtrt_scene_create(ctx, &L.scene)) &&
        !(st = L.opt.override_accel ? rtrt_scene_set_accel(L.scene, L.opt.accel) : RTRT_OK) &&
        !(st = load_sections(&L, root)))
        st = api(&L, root, rtrt_scene_commit(L.scene));
    yr_free(&L.y);
    if (st) {
        rtrt_scene_destroy(L.scene);
        return st;
    }
    *out = L.scene;
    return RTRT_OK;
}

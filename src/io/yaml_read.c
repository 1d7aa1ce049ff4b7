/* yaml_read.c — typed readers of a scene document's values. Every number
 * of a scene file is read by yr_to_number; every mapping key is text
 * (yaml_doc.c refused any other before the first read). */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "../par/context.h"
#include "yaml_read.h"

rtrt_status yr_vfail(yr_doc *d, const yaml_node_t *n, const char *fmt, va_list ap)
{
    char msg[768];
    vsnprintf(msg, sizeof msg, fmt, ap);
    return ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s:%zu: %s", d->path, n ? n->start_mark.line + 1 : 0, msg);
}

rtrt_status yr_fail(yr_doc *d, const yaml_node_t *n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    rtrt_status st = yr_vfail(d, n, fmt, ap);
    va_end(ap);
    return st;
}

yaml_node_t *yr_node(yr_doc *d, int id) { return yaml_document_get_node(&d->doc, id); }

/* Not a string: a number, an array or an object as a key (reading those as
 * text reads past the node). */
const char *yr_key_text(const yaml_node_t *k)
{
    if (!k || k->type != YAML_SCALAR_NODE || k->data.scalar.style == YAML_PLAIN_SCALAR_STYLE) return NULL;
    return (const char *)k->data.scalar.value;
}

yaml_node_t *yr_get(yr_doc *d, yaml_node_t *m, const char *key, yaml_node_t **key_node)
{
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yr_node(d, p->key);
        const char *name = yr_key_text(k);
        if (name && strcmp(name, key) == 0) {
            if (key_node) *key_node = k;
            return yr_node(d, p->value);
        }
    }
    return NULL;
}

/* Unknown keys are errors, never ignored: a misspelt key would otherwise
 * silently render the default. */
rtrt_status yr_only_keys(yr_doc *d, yaml_node_t *m, const char *what, const char *const *allowed)
{
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yr_node(d, p->key);
        const char *name = yr_key_text(k) ? yr_key_text(k) : "?";
        int ok = 0;
        for (int i = 0; allowed[i] && !ok; i++) ok = strcmp(name, allowed[i]) == 0;
        if (!ok) {
            char list[512] = "";
            for (int i = 0; allowed[i]; i++)
                snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "", allowed[i]);
            return yr_fail(d, k, "unknown key '%s' in %s (expected one of: %s)", name, what, list);
        }
    }
    return RTRT_OK;
}

static int is_plain(const yaml_node_t *n)
{
    return n->type == YAML_SCALAR_NODE && n->data.scalar.style == YAML_PLAIN_SCALAR_STYLE;
}

/* The values end up as floats, so a double beyond FLT_MAX (1e39 passes
 * isfinite()) would become inf after the cast and NaN after the first
 * product: finite means finite as a float. */
rtrt_status yr_to_number(yr_doc *d, yaml_node_t *n, const char *key, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = is_plain(n) ? strtod((const char *)n->data.scalar.value, &end) : 0;
    if (!is_plain(n) || !end || end == (char *)n->data.scalar.value || *end)
        return yr_fail(d, n, "'%s': expected a number", key);
    if (!isfinite(v) || (errno == ERANGE && v != 0))
        return yr_fail(d, n, "'%s': %s is not a finite number", key, (const char *)n->data.scalar.value);
    if (v > FLT_MAX || v < -FLT_MAX)
        return yr_fail(d, n, "'%s': %s is beyond the float range (+-%g)", key, (const char *)n->data.scalar.value,
                       (double)FLT_MAX);
    /* an underflow (1e-400) reads as zero or a denormal: harmless */
    *out = v;
    return RTRT_OK;
}

rtrt_status yr_number(yr_doc *d, yaml_node_t *m, const char *key, double lo, double hi, int required, double *out)
{
    yaml_node_t *kn = NULL, *v = yr_get(d, m, key, &kn);
    if (!v) return required ? yr_fail(d, m, "missing '%s'", key) : RTRT_OK;
    double x = 0;
    rtrt_status st = yr_to_number(d, v, key, &x);
    if (st) return st;
    if (x < lo || x > hi) return yr_fail(d, v, "'%s' = %g is out of range [%g, %g]", key, x, lo, hi);
    *out = x;
    return RTRT_OK;
}

rtrt_status yr_numbers(yr_doc *d, yaml_node_t *m, const char *key, int n, int n_max, int required, double *out,
                       int *count)
{
    yaml_node_t *v = yr_get(d, m, key, NULL);
    if (!v) return required ? yr_fail(d, m, "missing '%s'", key) : RTRT_OK;
    if (v->type != YAML_SEQUENCE_NODE) return yr_fail(d, v, "'%s': expected an array of %d numbers", key, n);
    int k = 0;
    for (yaml_node_item_t *it = v->data.sequence.items.start; it < v->data.sequence.items.top; it++, k++) {
        if (k >= (n_max > n ? n_max : n))
            return yr_fail(d, v, "'%s': expected %d numbers, got more", key, n_max > n ? n_max : n);
        rtrt_status st = yr_to_number(d, yr_node(d, *it), key, &out[k]);
        if (st) return st;
    }
    if (k < n) return yr_fail(d, v, "'%s': expected %d numbers, got %d", key, n, k);
    if (count) *count = k;
    return RTRT_OK;
}

rtrt_status yr_vec(yr_doc *d, yaml_node_t *m, const char *key, int required, rtrt_vec3 *out)
{
    double x[3];
    yaml_node_t *v = yr_get(d, m, key, NULL);
    if (!v) return required ? yr_fail(d, m, "missing '%s'", key) : RTRT_OK;
    rtrt_status st = yr_numbers(d, m, key, 3, 0, 1, x, NULL);
    if (!st) *out = (rtrt_vec3){(float)x[0], (float)x[1], (float)x[2]};
    return st;
}

rtrt_status yr_string(yr_doc *d, yaml_node_t *m, const char *key, int required, const char **out)
{
    yaml_node_t *v = yr_get(d, m, key, NULL);
    if (!v) return required ? yr_fail(d, m, "missing '%s'", key) : RTRT_OK;
    if (v->type != YAML_SCALAR_NODE || is_plain(v)) return yr_fail(d, v, "'%s': expected a string", key);
    *out = (const char *)v->data.scalar.value;
    return RTRT_OK;
}

rtrt_status yr_boolean(yr_doc *d, yaml_node_t *m, const char *key, int *out)
{
    yaml_node_t *v = yr_get(d, m, key, NULL);
    if (!v) return RTRT_OK;
    const char *t = v->type == YAML_SCALAR_NODE ? (const char *)v->data.scalar.value : "";
    if (is_plain(v) && strcmp(t, "true") == 0)
        *out = 1;
    else if (is_plain(v) && strcmp(t, "false") == 0)
        *out = 0;
    else
        return yr_fail(d, v, "'%s': expected true or false", key);
    return RTRT_OK;
}

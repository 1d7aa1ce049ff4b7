/* yaml_read.h — a JSON document read through libyaml (JSON documents are
 * YAML flow documents; libyaml records the line of every node, so every
 * error names file:line and the key, where a JSON library would only know
 * the offset of a syntax error), and typed readers of its values.
 *
 * Loading (yaml_doc.c) refuses hostile text before libyaml builds a
 * document; the value readers (yaml_read.c) check every type and range and
 * read every number through one helper, so nothing non-finite gets through.
 * Readers of an optional key leave *out untouched when the key is missing:
 * the caller's initial value is the default. */
#ifndef RTRT_YAML_READ_H
#define RTRT_YAML_READ_H

#include <stdarg.h>
#include <yaml.h>

#include "rtrt.h"

typedef struct yr_doc {
    rtrt_context *ctx;  /* where errors are recorded */
    const char *path;   /* named in every message */
    yaml_document_t doc;
} yr_doc;

/* Reads the scene file at path into d: a regular file of bounded size and
 * nesting, one JSON object, every key a string. On success *root is that
 * object and yr_free releases d; on failure nothing needs releasing. */
rtrt_status yr_load(yr_doc *d, rtrt_context *ctx, const char *path, yaml_node_t **root);
void yr_free(yr_doc *d);

/* Records "path:line: message" (the line of n, 0 without one) and returns
 * RTRT_ERR_PARSE. */
rtrt_status yr_fail(yr_doc *d, const yaml_node_t *n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
rtrt_status yr_vfail(yr_doc *d, const yaml_node_t *n, const char *fmt, va_list ap) __attribute__((format(printf, 3, 0)));
yaml_node_t *yr_node(yr_doc *d, int id);
/* A mapping key's text, or NULL when the key is not a string. */
const char *yr_key_text(const yaml_node_t *k);
/* The value of key in mapping m, or NULL; *key_node (if not NULL) receives the key. */
yaml_node_t *yr_get(yr_doc *d, yaml_node_t *m, const char *key, yaml_node_t **key_node);
/* Refuses keys of m not in allowed (NULL-terminated); `what` names m in the message. */
rtrt_status yr_only_keys(yr_doc *d, yaml_node_t *m, const char *what, const char *const *allowed);

/* The number node n holds, finite as a float; key names it in messages. */
rtrt_status yr_to_number(yr_doc *d, yaml_node_t *n, const char *key, double *out);
/* The number under key, in [lo, hi]; missing is an error only when required. */
rtrt_status yr_number(yr_doc *d, yaml_node_t *m, const char *key, double lo, double hi, int required, double *out);
/* An array of exactly n numbers (n_max > n: between n and n_max; *count, if
 * not NULL, gets how many). */
rtrt_status yr_numbers(yr_doc *d, yaml_node_t *m, const char *key, int n, int n_max, int required, double *out,
                       int *count);
rtrt_status yr_vec(yr_doc *d, yaml_node_t *m, const char *key, int required, rtrt_vec3 *out);
/* A quoted string (the text stays the document's). */
rtrt_status yr_string(yr_doc *d, yaml_node_t *m, const char *key, int required, const char **out);
/* true or false, unquoted; *out 1 or 0. */
rtrt_status yr_boolean(yr_doc *d, yaml_node_t *m, const char *key, int *out);

#endif

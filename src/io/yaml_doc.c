/* yaml_doc.c — a scene file as a libyaml document, read safely.
 *
 * Hostile input: the file must be a regular file of at most SCENE_MAX_BYTES
 * and nest at most SCENE_MAX_DEPTH brackets deep, both checked before libyaml
 * sees a byte (its time grows with the square of the nesting depth); YAML's
 * anchors, aliases and tags are refused (quadratic in libyaml, and not
 * JSON); every mapping key must be a string. */
#include <errno.h>
#include <string.h>
#include <unistd.h>

#include "../par/context.h"
#include "../core/memory.h"
#include "../core/open_regular.h"
#include "yaml_read.h"

/* A scene is a page of text; meshes and volumes live in their own files. */
#define SCENE_MAX_BYTES (16u << 20)
/* The deepest real scene nests 4 levels (iso_color in a volume in objects). */
#define SCENE_MAX_DEPTH 64

/* Refuses any mapping whose keys are not all strings, anywhere in the
 * document; called once before anything is read. A linear pass over the
 * document's node table: no recursion, every node seen once. */
static rtrt_status check_keys(yr_doc *d)
{
    size_t count = (size_t)(d->doc.nodes.top - d->doc.nodes.start);
    for (size_t i = 0; i < count; i++) {
        yaml_node_t *m = d->doc.nodes.start + i;
        if (m->type != YAML_MAPPING_NODE) continue;
        for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
            yaml_node_t *k = yr_node(d, p->key);
            if (!yr_key_text(k)) {
                char msg[768];
                snprintf(msg, sizeof msg, "%s:%zu: a key must be a quoted string", d->path,
                         (k ? k : m)->start_mark.line + 1);
                return ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s", msg);
            }
        }
    }
    return RTRT_OK;
}

/* Anchors, aliases and tags are YAML, not JSON; libyaml resolves each alias
 * by a linear search of the anchors (10^5 of each take a minute), so they
 * are refused before it builds the document. */
static rtrt_status refuse_yaml_only(yr_doc *d, const yaml_event_t *e)
{
    const yaml_char_t *anchor = NULL, *tag = NULL;
    if (e->type == YAML_SCALAR_EVENT) anchor = e->data.scalar.anchor, tag = e->data.scalar.tag;
    if (e->type == YAML_SEQUENCE_START_EVENT) anchor = e->data.sequence_start.anchor, tag = e->data.sequence_start.tag;
    if (e->type == YAML_MAPPING_START_EVENT) anchor = e->data.mapping_start.anchor, tag = e->data.mapping_start.tag;
    if (e->type == YAML_ALIAS_EVENT || anchor || tag)
        return ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s:%zu: YAML anchors, aliases and tags are not JSON", d->path,
                        e->start_mark.line + 1);
    return RTRT_OK;
}

/* libyaml's scanner keeps a stack of possible simple keys that it walks on
 * every token, so its time grows with the square of the nesting depth (10^5
 * nested arrays take minutes). Its events come one at a time, so a first pass
 * over them stops at SCENE_MAX_DEPTH after a few hundred tokens, long before
 * that cost; flow brackets and block indentation count alike. A syntax error
 * here is left for the real load, which reports it with its place. */
static rtrt_status check_depth(yr_doc *d, const char *text, size_t len)
{
    /* JSON: one object first. This also keeps out YAML directives, whose
     * duplicate check in libyaml is quadratic in their number. */
    size_t i = 0, line = 1;
    if (len >= 3 && memcmp(text, "\xef\xbb\xbf", 3) == 0) i = 3;
    for (; i < len && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n'); i++) line += text[i] == '\n';
    if (i == len || text[i] != '{')
        return ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s:%zu: a scene file is one JSON object", d->path, line);
    yaml_parser_t p;
    if (!yaml_parser_initialize(&p)) return ctx_fail(d->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    yaml_parser_set_input_string(&p, (const unsigned char *)text, len);
    rtrt_status st = RTRT_OK;
    int depth = 0, done = 0;
    while (!done && !st) {
        yaml_event_t e;
        if (!yaml_parser_parse(&p, &e)) break;
        st = refuse_yaml_only(d, &e);
        switch (st ? YAML_NO_EVENT : e.type) {
        case YAML_SEQUENCE_START_EVENT:
        case YAML_MAPPING_START_EVENT:
            if (++depth > SCENE_MAX_DEPTH)
                st = ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s:%zu: nested more than %d levels deep", d->path,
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
static rtrt_status read_scene_text(yr_doc *d, char **out, size_t *len)
{
    const char *why = NULL;
    unsigned long long size = 0;
    int fd = io_open_regular(d->path, &why, &size);
    if (fd < 0) return ctx_fail(d->ctx, RTRT_ERR_IO, "%s: cannot open: %s", d->path, why);
    if (size > SCENE_MAX_BYTES) {
        close(fd);
        return ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s: %llu bytes is too large for a scene file (at most %u)", d->path,
                        size, SCENE_MAX_BYTES);
    }
    char *buf = mem_malloc((size_t)size + 1);
    if (!buf) {
        close(fd);
        return ctx_fail(d->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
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
        return ctx_fail(d->ctx, RTRT_ERR_IO, "%s: read error: %s", d->path, got ? "file shrank" : strerror(err));
    }
    buf[got] = '\0';
    rtrt_status st = check_depth(d, buf, got);
    if (st) {
        mem_free(buf);
        return st;
    }
    *out = buf;
    *len = got;
    return RTRT_OK;
}

/* The checked text as a document; the text is freed either way (libyaml
 * copies every scalar). */
static rtrt_status parse_text(yr_doc *d, char *text, size_t len)
{
    rtrt_status st = RTRT_OK;
    yaml_parser_t parser;
    if (!yaml_parser_initialize(&parser)) {
        mem_free(text);
        return ctx_fail(d->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, len);
    if (!yaml_parser_load(&parser, &d->doc))
        st = ctx_fail(d->ctx, RTRT_ERR_PARSE, "%s:%zu:%zu: syntax error: %s", d->path, parser.problem_mark.line + 1,
                      parser.problem_mark.column + 1, parser.problem ? parser.problem : "unreadable");
    yaml_parser_delete(&parser);
    mem_free(text);
    return st;
}

rtrt_status yr_load(yr_doc *d, rtrt_context *ctx, const char *path, yaml_node_t **root)
{
    memset(d, 0, sizeof *d);
    d->ctx = ctx;
    d->path = path;
    char *text = NULL;
    size_t len = 0;
    rtrt_status st = read_scene_text(d, &text, &len);
    if (!st) st = parse_text(d, text, len);
    if (st) return st;
    yaml_node_t *r = yaml_document_get_root_node(&d->doc);
    if (r && (st = check_keys(d))) {
        yr_free(d);
        return st;
    }
    if (!r || r->type != YAML_MAPPING_NODE) {
        yr_free(d);
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s:1: a scene file is one JSON object", path);
    }
    *root = r;
    return RTRT_OK;
}

void yr_free(yr_doc *d) { yaml_document_delete(&d->doc); }

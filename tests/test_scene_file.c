/* test_scene_file.c — scene files and mesh files: every object kind parses
 * into the expected objects; every error names file:line and the key; OBJ,
 * PLY, STL and glTF written here load with the right counts, bounds,
 * normals and UVs. */
#include <sys/stat.h>

#include "../src/scene/scene.h"
#include "check.h"

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
}

static rtrt_context *ctx_new(void)
{
    rtrt_context *c;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &c);
    return c;
}

static const char *obj_text = "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                              "vn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";

static void test_full_scene(void)
{
    mkdir("scene_case", 0755);
    write_text("scene_case/quad.obj", obj_text);
    FILE *f = fopen("scene_case/vol.raw", "wb");
    for (int i = 0; i < 4 * 4 * 4; i++) fputc(i, f);
    fclose(f);
    write_text("scene_case/all.json",
               "{\n"
               "  \"camera\": {\"eye\": [1, 2, 10], \"look\": [0, 1, 0], \"up\": [0, 1, 0], \"fov\": 35},\n"
               "  \"render\": {\"size\": [64, 48], \"spp\": 3, \"max_depth\": 2, \"shadows\": false,\n"
               "             \"background\": [0.1, 0.2, 0.3]},\n"
               "  \"ambient\": {\"sky\": [0.3, 0.3, 0.3], \"ground\": [0.1, 0.1, 0.1]},\n"
               "  \"materials\": {\"m\": {\"type\": \"metal\", \"specular\": [0.9, 0.9, 0.9]},\n"
               "                 \"p\": {\"type\": \"phong\", \"color\": [1, 0, 0], \"shininess\": 80}},\n"
               "  \"lights\": [{\"type\": \"point\", \"position\": [0, 5, 0]},\n"
               "             {\"type\": \"directional\", \"direction\": [0, -1, 0], \"color\": [0.5, 0.5, 0.5]}],\n"
               "  \"objects\": [\n"
               "    {\"type\": \"sphere\", \"center\": [0, 1, 0], \"radius\": 1, \"material\": \"m\"},\n"
               "    {\"type\": \"plane\", \"point\": [0, 0, 0], \"normal\": [0, 1, 0]},\n"
               "    {\"type\": \"quad\", \"corner\": [0, 0, 0], \"edge1\": [1, 0, 0], \"edge2\": [0, 1, 0], \"material\": \"p\"},\n"
               "    {\"type\": \"box\", \"min\": [1, 1, 1], \"max\": [2, 2, 2]},\n"
               "    {\"type\": \"disc\", \"center\": [0, 0.1, 0], \"normal\": [0, 1, 0], \"radius\": 0.5},\n"
               "    {\"type\": \"cylinder\", \"base\": [3, 0, 0], \"top\": [3, 1, 0], \"radius\": 0.2},\n"
               "    {\"type\": \"triangle\", \"v0\": [5, 0, 0], \"v1\": [6, 0, 0], \"v2\": [5, 1, 0], \"material\": \"p\"},\n"
               "    {\"type\": \"mesh\", \"file\": \"quad.obj\", \"material\": \"p\",\n"
               "     \"transform\": {\"translate\": [10, 0, 0], \"scale\": 2}},\n"
               "    {\"type\": \"mesh\", \"file\": \"quad.obj\", \"transform\": {\"rotate\": [0, 0, 90]}},\n"
               "    {\"type\": \"volume\", \"file\": \"vol.raw\", \"dims\": [4, 4, 4], \"voxel_type\": \"u8\",\n"
               "     \"origin\": [-5, 0, 0], \"iso\": [20.5, 40.5], \"iso_opacity\": [0.5, 1],\n"
               "     \"iso_color\": [[1, 0, 0], [0, 1, 0]], \"clip\": [-5, 0, 0, -4, 3, 3]}\n"
               "  ]\n"
               "}\n");
    rtrt_context *ctx = ctx_new();
    rtrt_scene *s;
    rtrt_scene_settings set;
    rtrt_status st = rtrt_scene_load(ctx, "scene_case/all.json", &s, &set);
    CHECK(st == RTRT_OK, "load: %s", rtrt_context_last_error(ctx));
    if (st) {
        rtrt_context_destroy(ctx);
        return;
    }
    rtrt_scene_counts c;
    rtrt_scene_count(s, &c);
    CHECK(c.spheres == 1 && c.planes == 1 && c.quads == 1 && c.boxes == 1 && c.discs == 1 && c.cylinders == 1 &&
              c.volumes == 1 && c.lights == 2,
          "object counts");
    CHECK(c.triangles == 5 && c.with_normals == 4 && c.with_uvs == 4,
          "two quads of two triangles with normals and UVs, and one triangle object without");
    /* the triangle object: the fifth triangle, where the file put it, with its material */
    int tri = -1;
    for (uint32_t i = 0; i < s->triangles_count; i++)
        if (s->triangles[i].v0.x == 5 && s->triangles[i].v1.x == 6 && s->triangles[i].v2.y == 1) tri = (int)i;
    CHECK(tri >= 0 && s->materials[s->tri_shading[tri].mat].kind == RTRT_MATERIAL_PHONG, "triangle object");
    CHECK(set.have_camera && set.camera.fov_deg == 35 && set.camera.eye.z == 10, "camera");
    CHECK(set.width == 64 && set.height == 48 && set.spp == 3 && set.max_depth == 2 && set.shadows == 0, "render");
    CHECK(s->background.z == 0.3f && s->ambient.sky.x == 0.3f, "background and ambient");
    /* the translated, scaled quad spans x 10..14, y 0..6; the rotated one x -3..0 */
    int found_scaled = 0, found_rotated = 0;
    for (uint32_t i = 0; i < s->triangles_count; i++) {
        aabb b = triangle_bounds(&s->triangles[i]);
        if (b.lo.x >= 9.99f && b.hi.x <= 14.01f && b.hi.y <= 6.01f && b.hi.x >= 13.99f) found_scaled++;
        if (b.lo.x >= -3.01f && b.hi.x <= 0.01f && b.hi.y <= 2.01f && b.lo.x <= -2.99f) found_rotated++;
    }
    CHECK(found_scaled >= 1 && found_rotated >= 1, "transforms: scaled %d rotated %d", found_scaled, found_rotated);
    const volume_instance *vi = &s->volumes[0];
    CHECK(vi->style.iso_count == 2 && vi->style.iso_opacity[0] == 0.5f && vi->style.iso_color[1].y == 1 &&
              vi->style.clip_enabled && vi->origin.x == -5,
          "volume style");
    int metal = 0;
    for (uint32_t i = 0; i < s->materials_count; i++) metal += s->materials[i].kind == RTRT_MATERIAL_METAL;
    CHECK(metal == 1, "one metal material");
    rtrt_scene_destroy(s); /* frees the volume it loaded */
    rtrt_context_destroy(ctx);
}

typedef struct bad_case {
    const char *text;
    int line;
    const char *part;
} bad_case;

static void test_errors(void)
{
    const bad_case cases[] = {
        {"{\"objects\": [\n  {\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1}\n", 3, "syntax error"},
        {"{\"objects\": [\n {\"type\": \"sphere\",\n  \"centre\": [0,0,0], \"radius\": 1}]}", 3, "unknown key 'centre'"},
        {"{\"objects\": [\n {\"type\": \"sphere\", \"center\": [0,0,0],\n  \"radius\": \"1\"}]}", 3, "'radius': expected a number"},
        {"{\"objects\": [\n {\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": -2}]}", 2, "out of range"},
        {"{\"camera\": {\"eye\": [0,0,5], \"look\": [0,0,0],\n  \"fov\": 200}, \"objects\": []}", 2, "'fov' = 200"},
        {"{\"objects\": [\n {\"type\": \"sphere\", \"center\": [0,0], \"radius\": 1}]}", 2, "expected 3 numbers, got 2"},
        {"{\"objects\": [\n {\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n  \"material\": \"gold\"}]}", 3,
         "unknown material 'gold'"},
        {"{\"objects\": [\n {\"type\": \"teapot\"}]}", 2,
         "unknown object type 'teapot' (sphere, triangle, quad, box, disc, cylinder, plane, mesh, volume)"},
        {"{\"objects\": [\n {\"type\": \"triangle\", \"v0\": [0,0,0],\n \"v1\": [1,0,0]}]}", 2, "missing 'v2'"},
        {"{\"objects\": [\n {\"type\": \"triangle\", \"v0\": [0,0,0], \"v1\": [1,0,0], \"v2\": [2,0,0],\n \"radius\": 1}]}",
         3, "unknown key 'radius'"},
        {"{\"camera\": {\"eye\": [0,0,5], \"look\": [0,0,0]}}", 1, "missing 'objects'"},
        {"{\"objects\": [\n {\"type\": \"mesh\", \"file\": \"missing.obj\"}]}", 2, "missing.obj"},
        {"{\"objects\": [\n {\"type\": \"sphere\", \"radius\": 1}]}", 2, "missing 'center'"},
        {"{\"materials\": {\"a\": {\"type\": \"plastic\"}}, \"objects\": []}", 1, "unknown type 'plastic'"},
        {"{\"materials\": {\"a\": {\"type\": \"dielectric\",\n \"ior\": 0.5}}, \"objects\": []}", 2, "'ior' = 0.5"},
        {"{\"materials\": {\"a\": {},\n \"a\": {}}, \"objects\": []}", 2, "defined twice"},
        {"{\"render\": {\"shadows\": \"yes\"}, \"objects\": []}", 1, "expected true or false"},
        {"{\"objects\": [],\n \"lights\": [{\"type\": \"area\", \"position\": [0,0,0]}]}", 2, "unknown type 'area'"},
        {"{\"objects\": [],\n \"lights\": [{\"type\": \"sphere\", \"position\": [0,0,0]}]}", 2, "missing 'radius'"},
        {"{\"objects\": [],\n \"lights\": [{\"type\": \"spot\", \"position\": [0,0,0]}]}", 2, "missing 'direction'"},
        {"{\"objects\": [\n {\"type\": \"volume\", \"file\": \"v.raw\", \"dims\": [4,4,4]}]}", 2, "needs 'iso'"},
        {"{\"objects\": [\n {\"type\": \"volume\", \"file\": \"absent.raw\", \"dims\": [4,4,4], \"iso\": [1]}]}", 2,
         "absent.raw"},
        {"{\"size\": 3, \"objects\": []}", 1, "unknown key 'size' in the scene"},
        {"[1, 2, 3]", 1, "one JSON object"},
    };
    rtrt_context *ctx = ctx_new();
    mkdir("scene_case", 0755);
    FILE *f = fopen("scene_case/v.raw", "wb");
    for (int i = 0; i < 64; i++) fputc(i, f);
    fclose(f);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        write_text("scene_case/bad.json", cases[i].text);
        rtrt_scene *s = NULL;
        rtrt_status st = rtrt_scene_load(ctx, "scene_case/bad.json", &s, NULL);
        const char *msg = rtrt_context_last_error(ctx);
        char where[64];
        snprintf(where, sizeof where, "scene_case/bad.json:%d:", cases[i].line);
        CHECK(st != RTRT_OK && s == NULL && strncmp(msg, where, strlen(where)) == 0 && strstr(msg, cases[i].part),
              "case %zu: got '%s', wanted '%s...%s'", i, msg, where, cases[i].part);
    }
    rtrt_scene *s = NULL;
    CHECK(rtrt_scene_load(ctx, "scene_case/nothing.json", &s, NULL) == RTRT_ERR_IO &&
              strstr(rtrt_context_last_error(ctx), "nothing.json: cannot open"),
          "missing scene file: %s", rtrt_context_last_error(ctx));
    rtrt_context_destroy(ctx);
}

/* Loads one mesh file and checks it. */
static void check_mesh(const char *path, size_t tris, int normals, int uvs, aabb want)
{
    rtrt_context *ctx = ctx_new();
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    rtrt_status st = rtrt_scene_add_mesh_file(s, path, NULL, UINT32_MAX);
    CHECK(st == RTRT_OK, "%s: %s", path, rtrt_context_last_error(ctx));
    if (st == RTRT_OK) {
        rtrt_scene_commit(s);
        rtrt_scene_counts c;
        rtrt_scene_count(s, &c);
        CHECK(c.triangles == tris, "%s: %zu triangles, expected %zu", path, c.triangles, tris);
        CHECK(c.with_normals == (normals ? tris : 0) || (normals && c.with_normals == tris), "%s: normals", path);
        CHECK(c.with_uvs == (uvs ? tris : 0), "%s: %zu with UVs", path, c.with_uvs);
        aabb b = s->bounds;
        CHECK(fabsf(b.lo.x - want.lo.x) < 1e-5f && fabsf(b.hi.x - want.hi.x) < 1e-5f && fabsf(b.lo.y - want.lo.y) < 1e-5f &&
                  fabsf(b.hi.y - want.hi.y) < 1e-5f && fabsf(b.hi.z - want.hi.z) < 1e-5f,
              "%s: bounds %g,%g,%g..%g,%g,%g", path, b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
        if (normals && c.with_normals) {
            vec3 n = s->normals[0];
            CHECK(fabsf(fabsf(n.z) - 1) < 1e-4f, "%s: normal %g,%g,%g", path, n.x, n.y, n.z);
        }
        if (uvs && c.with_uvs) {
            int in_range = 1;
            for (uint32_t i = 0; i < s->uvs_count; i++) in_range &= s->uvs[i].u >= 0 && s->uvs[i].u <= 1;
            CHECK(in_range, "%s: UVs", path);
        }
    }
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static const char b64chars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

static void base64(const unsigned char *in, size_t n, char *out)
{
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)in[i] << 16 | (i + 1 < n ? (unsigned)in[i + 1] << 8 : 0) | (i + 2 < n ? in[i + 2] : 0);
        out[o++] = b64chars[(v >> 18) & 63];
        out[o++] = b64chars[(v >> 12) & 63];
        out[o++] = i + 1 < n ? b64chars[(v >> 6) & 63] : '=';
        out[o++] = i + 2 < n ? b64chars[v & 63] : '=';
    }
    out[o] = '\0';
}

/* Warnings of a mesh load, collected instead of printed. */
typedef struct warnings {
    int count;
    char last[256];
} warnings;

static void collect_warning(void *user, const char *message)
{
    warnings *w = user;
    w->count++;
    snprintf(w->last, sizeof w->last, "%s", message);
}

static void test_mesh_formats(void)
{
    mkdir("scene_case", 0755);
    aabb quad = {v3(0, 0, 0), v3(2, 3, 0)};
    write_text("scene_case/m.obj", obj_text);
    check_mesh("scene_case/m.obj", 2, 1, 1, quad);
    write_text("scene_case/m.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                   "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                   "0 0 0 0 0 1\n2 0 0 0 0 1\n2 3 0 0 0 1\n0 3 0 0 0 1\n4 0 1 2 3\n");
    check_mesh("scene_case/m.ply", 2, 1, 0, quad);
    write_text("scene_case/m.stl", "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\nvertex 2 3 0\n"
                                   "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 3 0\n"
                                   "vertex 0 3 0\nendloop\nendfacet\nendsolid q\n");
    check_mesh("scene_case/m.stl", 2, 1, 0, quad);
    /* glTF 2.0 with an embedded buffer: 4 positions, 4 normals, 4 UVs, 6 indices */
    unsigned char buf[48 + 48 + 32 + 12];
    float pos[12] = {0, 0, 0, 2, 0, 0, 2, 3, 0, 0, 3, 0}, nrm[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1},
          uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    unsigned short idx[6] = {0, 1, 2, 0, 2, 3};
    memcpy(buf, pos, 48);
    memcpy(buf + 48, nrm, 48);
    memcpy(buf + 96, uv, 32);
    memcpy(buf + 128, idx, 12);
    char b64[256], gltf[2048];
    base64(buf, sizeof buf, b64);
    snprintf(gltf, sizeof gltf,
             "{\"asset\": {\"version\": \"2.0\"}, \"scene\": 0, \"scenes\": [{\"nodes\": [0]}], \"nodes\": [{\"mesh\": 0}],"
             "\"meshes\": [{\"primitives\": [{\"attributes\": {\"POSITION\": 0, \"NORMAL\": 1, \"TEXCOORD_0\": 2},"
             "\"indices\": 3}]}],"
             "\"buffers\": [{\"byteLength\": %zu, \"uri\": \"data:application/octet-stream;base64,%s\"}],"
             "\"bufferViews\": [{\"buffer\": 0, \"byteOffset\": 0, \"byteLength\": 48},"
             "{\"buffer\": 0, \"byteOffset\": 48, \"byteLength\": 48}, {\"buffer\": 0, \"byteOffset\": 96, \"byteLength\": 32},"
             "{\"buffer\": 0, \"byteOffset\": 128, \"byteLength\": 12}],"
             "\"accessors\": [{\"bufferView\": 0, \"componentType\": 5126, \"count\": 4, \"type\": \"VEC3\","
             "\"min\": [0, 0, 0], \"max\": [2, 3, 0]},"
             "{\"bufferView\": 1, \"componentType\": 5126, \"count\": 4, \"type\": \"VEC3\"},"
             "{\"bufferView\": 2, \"componentType\": 5126, \"count\": 4, \"type\": \"VEC2\"},"
             "{\"bufferView\": 3, \"componentType\": 5123, \"count\": 6, \"type\": \"SCALAR\"}]}",
             sizeof buf, b64);
    write_text("scene_case/m.gltf", gltf);
    check_mesh("scene_case/m.gltf", 2, 1, 1, quad);
    /* an MTL diffuse map becomes the texture; a missing one is an error naming it */
    {
        rtrt_context *c2 = ctx_new();
        uint8_t px[16] = {10, 200, 30, 255, 10, 200, 30, 255, 10, 200, 30, 255, 10, 200, 30, 255};
        rtrt_image_write(c2, "scene_case/green.png", px, 2, 2);
        write_text("scene_case/t.mtl", "newmtl g\nKd 1 1 1\nmap_Kd green.png\n");
        write_text("scene_case/t.obj", "mtllib t.mtl\nusemtl g\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
        rtrt_scene *ts;
        rtrt_scene_create(c2, &ts);
        rtrt_status tst = rtrt_scene_add_mesh_file(ts, "scene_case/t.obj", NULL, UINT32_MAX);
        CHECK(tst == RTRT_OK && ts->textures_count == 1, "map_Kd: %s", rtrt_context_last_error(c2));
        if (tst == RTRT_OK) {
            rtrt_scene_commit(ts);
            trace_ctx tc = {ts, NULL, 0, 0};
            ray r = ray_make(v3(0.2f, 0.2f, 1), v3(0, 0, -1), 0, INFINITY);
            hit h;
            surface sf;
            CHECK(scene_intersect(&tc, &r, &h), "hit the textured triangle");
            scene_surface(&tc, &r, &h, &sf);
            CHECK(sf.m.color.y > 0.5f && sf.m.color.x < 0.05f, "texture colour %g %g %g", sf.m.color.x, sf.m.color.y,
                  sf.m.color.z);
        }
        rtrt_scene_destroy(ts);
        /* a texture the model names but that is missing: rendered without
         * it and said once; strict makes it an error naming the file */
        write_text("scene_case/t.mtl", "newmtl g\nKd 0.75 0.5 0.25\nmap_Kd lost.png\n");
        rtrt_scene_create(c2, &ts);
        warnings w = {0, ""};
        rtrt_mesh_load_desc md = {NULL, 0, 0, 0, collect_warning, &w};
        tst = rtrt_scene_load_mesh(ts, "scene_case/t.obj", &md);
        CHECK(tst == RTRT_OK && ts->textures_count == 0 && ts->triangles_count == 1, "missing map_Kd, lenient: %s (%u textures)",
              rtrt_context_last_error(c2), ts->textures_count);
        CHECK(w.count == 1 && strstr(w.last, "lost.png") && !strchr(w.last, '\n'), "missing map_Kd: %d warnings, '%s'",
              w.count, w.last);
        if (tst == RTRT_OK && ts->tri_shading_count == 1) {
            const rtrt_material *mm = &ts->materials[ts->tri_shading[0].mat];
            CHECK(mm->texture == 0 && mm->color.x == 0.75f && mm->color.y == 0.5f && mm->color.z == 0.25f,
                  "without its map the material keeps Kd: texture %u colour %g %g %g", mm->texture, mm->color.x,
                  mm->color.y, mm->color.z);
        }
        rtrt_scene_destroy(ts);
        rtrt_scene_create(c2, &ts);
        md.strict = 1;
        w.count = 0;
        tst = rtrt_scene_load_mesh(ts, "scene_case/t.obj", &md);
        CHECK(tst == RTRT_ERR_IO && strstr(rtrt_context_last_error(c2), "lost.png") && w.count == 0,
              "missing map_Kd, strict: %s, '%s', %d warnings", rtrt_status_string(tst), rtrt_context_last_error(c2), w.count);
        rtrt_scene_destroy(ts);
        rtrt_context_destroy(c2);
    }
    /* unreadable meshes are errors naming the file */
    write_text("scene_case/broken.obj", "this is not a mesh\n");
    rtrt_context *ctx = ctx_new();
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    rtrt_status st = rtrt_scene_add_mesh_file(s, "scene_case/broken.obj", NULL, UINT32_MAX);
    CHECK(st != RTRT_OK && strstr(rtrt_context_last_error(ctx), "broken.obj"), "broken mesh: %s",
          rtrt_context_last_error(ctx));
    st = rtrt_scene_add_mesh_file(s, "scene_case/none.ply", NULL, UINT32_MAX);
    CHECK(st == RTRT_ERR_IO && strstr(rtrt_context_last_error(ctx), "none.ply"), "missing mesh");
    CHECK(rtrt_mesh_format_supported("a.obj") && rtrt_mesh_format_supported("a.PLY") && rtrt_mesh_format_supported("a.glb") &&
              rtrt_mesh_format_supported("a.stl") && !rtrt_mesh_format_supported("a.nii"),
          "extensions");
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

/* Renders scene file `path` at 32 x 24 with its own camera into rgba;
 * the scene's first volume style into *vs (when it has one). */
static int render_file(rtrt_context *ctx, const char *path, uint8_t *rgba, rtrt_volume_style *vs)
{
    rtrt_scene *s = NULL;
    rtrt_scene_settings set;
    rtrt_status st = rtrt_scene_load(ctx, path, &s, &set);
    CHECK(st == RTRT_OK, "%s: %s", path, rtrt_context_last_error(ctx));
    if (st) return -1;
    if (vs && rtrt_scene_volume_count(s) > 0) rtrt_scene_get_volume(s, 0, NULL, vs);
    rtrt_renderer *r = NULL;
    if ((st = rtrt_renderer_create(ctx, s, 32, 24, &r)) == RTRT_OK) {
        rtrt_frame_desc f;
        memset(&f, 0, sizeof f);
        f.camera = set.camera;
        st = rtrt_render_frame(r, &f);
        if (!st) rtrt_renderer_read_rgba(r, rgba);
        rtrt_renderer_destroy(r);
    }
    rtrt_scene_destroy(s);
    CHECK(st == RTRT_OK, "%s: render: %s", path, rtrt_context_last_error(ctx));
    return st ? -1 : 0;
}

/* What a scene file leaves out takes the library's defaults: a volume
 * without iso_color shows the default palette (pixel for pixel the image of
 * the same file giving the palette's colour, and not the image of the old
 * scene-file colour), a MIP volume without a window gets the default
 * window, and ambient keys left out keep the scene's default ambient. */
static void test_library_defaults(void)
{
    static const rtrt_vec3 palette[RTRT_MAX_ISOVALUES] = RTRT_DEFAULT_ISO_COLORS;
    mkdir("scene_case", 0755);
    enum { N = 8 };
    FILE *f = fopen("scene_case/ball.raw", "wb");
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                float dx = x - 3.5f, dy = y - 3.5f, dz = z - 3.5f;
                fputc(dx * dx + dy * dy + dz * dz < 9.0f ? 200 : 0, f);
            }
    fclose(f);
    const char *head = "{\"camera\": {\"eye\": [3.5, 3.5, 16], \"look\": [3.5, 3.5, 3.5], \"fov\": 40},\n"
                       " \"lights\": [{\"type\": \"point\", \"position\": [3.5, 12, 16]}],\n"
                       " \"objects\": [{\"type\": \"volume\", \"file\": \"ball.raw\", \"dims\": [8, 8, 8], ";
    const char *tails[] = {"\"iso\": [100.5, 150.5]}]}\n",
                           "\"iso\": [100.5, 150.5], \"iso_color\": [[0.90, 0.70, 0.58]]}]}\n",
                           "\"iso\": [100.5, 150.5], \"iso_color\": [[0.9, 0.72, 0.6]]}]}\n",
                           "\"mip\": true}]}\n"};
    rtrt_context *ctx = ctx_new();
    uint8_t img[4][32 * 24 * 4];
    rtrt_volume_style vs[4];
    memset(vs, 0, sizeof vs);
    int ok = 1;
    for (int i = 0; i < 4; i++) {
        char text[1024];
        snprintf(text, sizeof text, "%s%s", head, tails[i]);
        write_text("scene_case/defaults.json", text);
        ok &= render_file(ctx, "scene_case/defaults.json", img[i], &vs[i]) == 0;
    }
    if (ok) {
        CHECK(vs[0].iso_color[0].x == palette[0].x && vs[0].iso_color[0].y == palette[0].y &&
                  vs[0].iso_color[0].z == palette[0].z && vs[0].iso_color[1].y == palette[1].y,
              "no iso_color: %g %g %g, %g %g %g", vs[0].iso_color[0].x, vs[0].iso_color[0].y, vs[0].iso_color[0].z,
              vs[0].iso_color[1].x, vs[0].iso_color[1].y, vs[0].iso_color[1].z);
        CHECK(memcmp(img[0], img[1], sizeof img[0]) == 0, "no iso_color renders as the palette's first colour");
        CHECK(memcmp(img[0], img[2], sizeof img[0]) != 0, "no iso_color is not the old scene-file colour");
        /* the ball's middle: lit, warm, the palette's order of channels */
        const uint8_t *c = img[0] + 4 * (12 * 32 + 16);
        CHECK(c[0] > 60 && c[0] > c[1] && c[1] > c[2], "centre pixel %d %d %d", c[0], c[1], c[2]);
        /* the default window shows the bottom 5 % of the range (0..200) black */
        CHECK(vs[3].mode == RTRT_VOLUME_MIP && vs[3].window_lo == 10.0f && vs[3].window_hi == 200.0f,
              "MIP window %g..%g", vs[3].window_lo, vs[3].window_hi);
    }
    /* ambient: only ground given */
    rtrt_scene *fresh, *s = NULL;
    rtrt_ambient lib, got;
    rtrt_scene_create(ctx, &fresh);
    rtrt_scene_get_ambient(fresh, &lib);
    rtrt_scene_destroy(fresh);
    write_text("scene_case/ambient.json", "{\"ambient\": {\"ground\": [0.1, 0.05, 0.02]},\n"
                                          " \"objects\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1}]}\n");
    CHECK(rtrt_scene_load(ctx, "scene_case/ambient.json", &s, NULL) == RTRT_OK, "ambient: %s", rtrt_context_last_error(ctx));
    if (s) {
        rtrt_scene_get_ambient(s, &got);
        CHECK(got.sky.x == lib.sky.x && got.sky.y == lib.sky.y && got.sky.z == lib.sky.z && got.up.y == lib.up.y &&
                  got.ground.x == 0.1f && got.ground.z == 0.02f,
              "ambient sky %g %g %g (library %g %g %g), ground %g", got.sky.x, got.sky.y, got.sky.z, lib.sky.x, lib.sky.y,
              lib.sky.z, got.ground.x);
        rtrt_scene_destroy(s);
    }
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"full_scene", test_full_scene}, {"errors", test_errors}, {"mesh_formats", test_mesh_formats},
          {"library_defaults", test_library_defaults})

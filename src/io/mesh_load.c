/* mesh_load.c — meshes from files through assimp's C API: triangulated,
 * identical vertices joined, smooth normals generated where the file has
 * none, the node hierarchy's transforms baked in. */
#include <assimp/cimport.h>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../scene/scene.h"

/* An assimp material as an rtrt one: diffuse colour, and a Phong highlight
 * when the file gives a specular colour. */
static rtrt_material convert_material(const struct aiMaterial *m)
{
    struct aiColor4D kd = {0.7f, 0.7f, 0.7f, 1.0f}, ks = {0, 0, 0, 1};
    aiGetMaterialColor(m, AI_MATKEY_COLOR_DIFFUSE, &kd);
    aiGetMaterialColor(m, AI_MATKEY_COLOR_SPECULAR, &ks);
    float shininess = 32.0f;
    unsigned int one = 1;
    aiGetMaterialFloatArray(m, AI_MATKEY_SHININESS, &shininess, &one);
    if (!(shininess > 0.0f) || shininess > 10000.0f) shininess = 32.0f;
    int phong = ks.r + ks.g + ks.b > 0.0f;
    rtrt_material out = {phong ? RTRT_MATERIAL_PHONG : RTRT_MATERIAL_DIFFUSE, {kd.r, kd.g, kd.b}, {ks.r, ks.g, ks.b},
                         shininess};
    return out;
}

rtrt_status rtrt_scene_add_mesh_file(rtrt_scene *s, const char *path, const float *xf, uint32_t mat_override)
{
    if (access(path, R_OK) != 0) return ctx_fail(s->ctx, RTRT_ERR_IO, "%s: cannot open mesh file", path);
    if (mat_override != UINT32_MAX && mat_override >= s->materials_count)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "material %u does not exist", mat_override);
    /* generated normals are smooth only across edges under 80 degrees: a
     * cube keeps its faces, a sphere stays round */
    struct aiPropertyStore *props = aiCreatePropertyStore();
    aiSetImportPropertyFloat(props, AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 80.0f);
    const struct aiScene *sc = aiImportFileExWithProperties(
        path,
        aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
            aiProcess_PreTransformVertices | aiProcess_SortByPType,
        NULL, props);
    aiReleasePropertyStore(props);
    if (!sc) {
        /* assimp's message may end in a newline; one line is enough */
        char why[256];
        snprintf(why, sizeof why, "%s", aiGetErrorString());
        why[strcspn(why, "\r\n")] = '\0';
        return ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: cannot read mesh: %s", path, why);
    }
    rtrt_status st = RTRT_OK;
    uint32_t *mats = calloc(sc->mNumMaterials + 1, sizeof *mats);
    if (!mats) st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    for (unsigned i = 0; !st && i < sc->mNumMaterials && mat_override == UINT32_MAX; i++) {
        rtrt_material m = convert_material(sc->mMaterials[i]);
        /* a diffuse texture map (MTL map_Kd, glTF baseColor) becomes an image
         * texture, found relative to the mesh file; missing is an error */
        struct aiString tp;
        if (aiGetMaterialTexture(sc->mMaterials[i], aiTextureType_DIFFUSE, 0, &tp, NULL, NULL, NULL, NULL, NULL, NULL) ==
                AI_SUCCESS &&
            tp.length > 0 && tp.data[0] != '*') {
            char full[8192];
            const char *slash = strrchr(path, '/');
            if (tp.data[0] == '/' || !slash)
                snprintf(full, sizeof full, "%s", tp.data);
            else
                snprintf(full, sizeof full, "%.*s/%s", (int)(slash - path), path, tp.data);
            rtrt_texture_desc td = {RTRT_TEXTURE_IMAGE, full, 0, {0, 0, 0}, {0, 0, 0}, 0};
            if ((st = rtrt_scene_add_texture(s, &td, &m.texture))) {
                char why[1024];
                snprintf(why, sizeof why, "%s", rtrt_context_last_error(s->ctx));
                st = ctx_fail(s->ctx, RTRT_ERR_IO, "%s: material %u: %s", path, i, why);
                break;
            }
            m.color = (rtrt_vec3){1, 1, 1}; /* the map is the colour */
        }
        st = rtrt_scene_add_material(s, &m, &mats[i]);
    }
    size_t triangles = 0;
    for (unsigned mi = 0; !st && mi < sc->mNumMeshes; mi++) {
        const struct aiMesh *me = sc->mMeshes[mi];
        if (!(me->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue; /* points and lines */
        size_t nv = me->mNumVertices, nt = 0;
        float *pos = malloc(nv * 3 * sizeof(float)), *nrm = me->mNormals ? malloc(nv * 3 * sizeof(float)) : NULL;
        float *uv = me->mTextureCoords[0] ? malloc(nv * 2 * sizeof(float)) : NULL;
        uint32_t *idx = malloc((size_t)me->mNumFaces * 3 * sizeof(uint32_t) + 1);
        if (!pos || !idx || (me->mNormals && !nrm) || (me->mTextureCoords[0] && !uv)) {
            st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        } else {
            for (size_t v = 0; v < nv; v++) {
                float p[3] = {me->mVertices[v].x, me->mVertices[v].y, me->mVertices[v].z};
                float n[3] = {0, 0, 0};
                if (nrm) n[0] = me->mNormals[v].x, n[1] = me->mNormals[v].y, n[2] = me->mNormals[v].z;
                if (xf) {
                    float q[3], m[3];
                    for (int r = 0; r < 3; r++) {
                        q[r] = xf[4 * r] * p[0] + xf[4 * r + 1] * p[1] + xf[4 * r + 2] * p[2] + xf[4 * r + 3];
                        /* normals by the same linear part; exact for rotations and uniform scale,
                         * a fair approximation otherwise, renormalised by the scene */
                        m[r] = xf[4 * r] * n[0] + xf[4 * r + 1] * n[1] + xf[4 * r + 2] * n[2];
                    }
                    memcpy(p, q, sizeof p);
                    memcpy(n, m, sizeof n);
                }
                memcpy(pos + 3 * v, p, sizeof p);
                if (nrm) memcpy(nrm + 3 * v, n, sizeof n);
                if (uv) uv[2 * v] = me->mTextureCoords[0][v].x, uv[2 * v + 1] = me->mTextureCoords[0][v].y;
            }
            for (unsigned f = 0; f < me->mNumFaces; f++) {
                if (me->mFaces[f].mNumIndices != 3) continue;
                memcpy(idx + 3 * nt, me->mFaces[f].mIndices, 3 * sizeof(uint32_t));
                nt++;
            }
            uint32_t mat = mat_override != UINT32_MAX ? mat_override
                           : me->mMaterialIndex < sc->mNumMaterials ? mats[me->mMaterialIndex]
                                                                    : 0;
            if (s->materials_count == 0) {
                rtrt_material dm = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.7f}, {0, 0, 0}, 0};
                st = rtrt_scene_add_material(s, &dm, &mat);
            }
            if (!st && nt) st = rtrt_scene_add_mesh(s, pos, nrm, uv, nv, idx, nt, mat);
            triangles += nt;
        }
        free(pos);
        free(nrm);
        free(uv);
        free(idx);
    }
    if (!st && triangles == 0) st = ctx_fail(s->ctx, RTRT_ERR_PARSE, "%s: the file holds no triangles", path);
    free(mats);
    aiReleaseImport(sc);
    return st;
}

int rtrt_mesh_format_supported(const char *path)
{
    const char *dot = strrchr(path, '.');
    return dot && aiIsExtensionSupported(dot) == AI_TRUE;
}

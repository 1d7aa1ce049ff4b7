/* test_volume_load.c — loader round trips for every voxel type and byte
 * order (raw, NIfTI-1, NRRD), the shared real data, and every malformed
 * input giving its own error. */
#include <nifti2_io.h>
#include <teem/nrrd.h>
#include <unistd.h>

#include "../src/volume/volume.h"
#include "check.h"

enum { NX = 7, NY = 5, NZ = 4 };

/* Voxel i of the test volumes: scrambled (the extremes sit neither at the
 * first nor at the last voxel) and inside the type's limits (a range taken
 * from the type instead of the data would be caught). */
static double expected(rtrt_voxel_type t, int i)
{
    switch (t) {
    case RTRT_VOXEL_U8: return 3 + (i * 37 + 100) % 241;
    case RTRT_VOXEL_I8: return (i * 37 + 100) % 241 - 117;
    case RTRT_VOXEL_U16: return (i * 2741 + 40000) % 65536;
    case RTRT_VOXEL_I16: return (i * 2741 + 40000) % 65536 - 32768;
    case RTRT_VOXEL_F32: return ((i * 53 + 17) % 140) * 0.37 - 5.5;
    default: break; /* the wider types have their own tests (test_medical.c) */
    }
    return 0;
}

/* The value range of those 7 x 5 x 4 voxels, worked out by hand (not from
 * expected() above): U8 3..243 (at voxels 95 and 108), I8 -117..123 (same
 * voxels), U16 125..65413 (voxels 105, 81), I16 -32643..32645, F32 -5.5 ..
 * 139 * 0.37 - 5.5 = 45.93 (voxels 71, 34). */
static const float range_lo[5] = {3, -117, 125, -32643, -5.5f};
static const float range_hi[5] = {243, 123, 65413, 32645, (float)(139 * 0.37 - 5.5)};

static void check_range(const rtrt_volume *v, rtrt_voxel_type t, const char *what)
{
    float lo, hi;
    rtrt_volume_info(v, NULL, &lo, &hi, NULL);
    CHECK(lo == range_lo[t] && hi == range_hi[t], "%s: range %.9g..%.9g, expected %.9g..%.9g", what, lo, hi,
          range_lo[t], range_hi[t]);
    CHECK(v->vmin == lo && v->vmax == hi, "%s: rtrt_volume_info disagrees with the volume's own range", what);
}

/* Encodes voxel i of type t at p, in the byte order asked for. */
static void encode(rtrt_voxel_type t, int i, int big, uint8_t *p)
{
    double v = expected(t, i);
    uint8_t b[4];
    size_t n = rtrt_voxel_type_size(t);
    if (t == RTRT_VOXEL_F32) {
        float f = (float)v;
        memcpy(b, &f, 4);
    } else if (n == 2) {
        uint16_t w = (uint16_t)(int)v;
        memcpy(b, &w, 2);
    } else {
        b[0] = (uint8_t)(int)v;
    }
    for (size_t k = 0; k < n; k++) p[k] = big ? b[n - 1 - k] : b[k]; /* host is little-endian */
}

static int check_values(const rtrt_volume *v, rtrt_voxel_type t, const char *what)
{
    int bad = 0;
    for (int z = 0; z < NZ; z++)
        for (int y = 0; y < NY; y++)
            for (int x = 0; x < NX; x++) {
                double e = expected(t, (z * NY + y) * NX + x), got = volume_voxel(v, x, y, z);
                if (fabs(got - (t == RTRT_VOXEL_F32 ? (float)e : e)) > 0) bad++;
            }
    CHECK(bad == 0, "%s: %d voxels differ", what, bad);
    return bad;
}

static void test_raw(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    for (int t = 0; t < 5; t++)
        for (int big = 0; big < 2; big++)
            for (int hdr = 0; hdr < 2; hdr++)
                for (int nb = 0; nb < 2; nb++) {
                    size_t es = rtrt_voxel_type_size((rtrt_voxel_type)t), header = hdr ? 7 : 0;
                    size_t bytes = header + es * NX * NY * NZ;
                    uint8_t *buf = calloc(1, bytes);
                    for (int i = 0; i < NX * NY * NZ; i++) encode((rtrt_voxel_type)t, i, big, buf + header + es * i);
                    FILE *f = fopen("raw_case.raw", "wb");
                    fwrite(buf, 1, bytes, f);
                    fclose(f);
                    rtrt_volume_desc d = {{NX, NY, NZ}, (rtrt_voxel_type)t, {1, 2, 3}, big, nb, header};
                    rtrt_volume *v = NULL;
                    char what[64];
                    snprintf(what, sizeof what, "raw %s %s header %zu%s", rtrt_voxel_type_name((rtrt_voxel_type)t),
                             big ? "big" : "little", header, nb ? " linear" : "");
                    CHECK(rtrt_volume_load_raw(ctx, "raw_case.raw", &d, &v) == RTRT_OK, "%s: %s", what,
                          rtrt_context_last_error(ctx));
                    if (v) {
                        check_values(v, (rtrt_voxel_type)t, what);
                        CHECK(v->spacing.y == 2 && v->spacing.z == 3, "%s: spacing", what);
                        check_range(v, (rtrt_voxel_type)t, what);
                    }
                    rtrt_volume_destroy(v);
                    free(buf);
                }
    remove("raw_case.raw");
    rtrt_context_destroy(ctx);
}

static void write_nifti(const char *path, int dt, int nz)
{
    int64_t dims[8] = {3, NX, NY, nz, 1, 1, 1, 1};
    nifti_image *nim = nifti_make_new_nim(dims, dt, 1);
    nim->dx = nim->pixdim[1] = 0.5f;
    nim->dy = nim->pixdim[2] = 0.75f;
    nim->dz = nim->pixdim[3] = 2.0f;
    rtrt_voxel_type t = dt == DT_UINT8 ? RTRT_VOXEL_U8 : dt == DT_INT16 ? RTRT_VOXEL_I16 : RTRT_VOXEL_F32;
    for (int i = 0; i < NX * NY * nz; i++) encode(t, i, 0, (uint8_t *)nim->data + rtrt_voxel_type_size(t) * i);
    nifti_set_filenames(nim, path, 0, 1);
    nifti_image_write(nim);
    nifti_image_free(nim);
}

static void test_nifti(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    const int dts[] = {DT_UINT8, DT_INT16, DT_FLOAT32};
    const rtrt_voxel_type ts[] = {RTRT_VOXEL_U8, RTRT_VOXEL_I16, RTRT_VOXEL_F32};
    const char *paths[] = {"vol_test.nii", "vol_test.nii.gz"};
    for (int k = 0; k < 3; k++)
        for (int p = 0; p < 2; p++) {
            write_nifti(paths[p], dts[k], NZ);
            rtrt_volume *v = NULL;
            CHECK(rtrt_volume_load(ctx, paths[p], 0, &v) == RTRT_OK, "%s: %s", paths[p], rtrt_context_last_error(ctx));
            if (!v) continue;
            CHECK(v->dims[0] == NX && v->dims[1] == NY && v->dims[2] == NZ && v->type == ts[k], "%s dims/type", paths[p]);
            CHECK(v->spacing.x == 0.5f && v->spacing.y == 0.75f && v->spacing.z == 2.0f, "%s spacing %g %g %g", paths[p],
                  v->spacing.x, v->spacing.y, v->spacing.z);
            check_values(v, ts[k], paths[p]);
            check_range(v, ts[k], paths[p]);
            rtrt_volume_destroy(v);
            remove(paths[p]);
        }
    rtrt_context_destroy(ctx);
}

static void test_nrrd(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    const int types[] = {nrrdTypeUChar, nrrdTypeShort, nrrdTypeUShort, nrrdTypeFloat};
    const rtrt_voxel_type ts[] = {RTRT_VOXEL_U8, RTRT_VOXEL_I16, RTRT_VOXEL_U16, RTRT_VOXEL_F32};
    for (int k = 0; k < 4; k++)
        for (int form = 0; form < 5; form++) {
            /* 0 raw, 1 gzip, 2 detached header, 3 ascii (teem reads it), 4 raw big-endian */
            uint8_t *data = malloc(4 * NX * NY * NZ);
            /* teem writes the array's bytes as they are and only labels their
             * order, so big-endian data is made big-endian here */
            for (int i = 0; i < NX * NY * NZ; i++) encode(ts[k], i, form == 4, data + rtrt_voxel_type_size(ts[k]) * i);
            Nrrd *n = nrrdNew();
            nrrdWrap_va(n, data, types[k], 3, (size_t)NX, (size_t)NY, (size_t)NZ);
            nrrdAxisInfoSet_va(n, nrrdAxisInfoSpacing, 1.5, 1.0, 0.25);
            NrrdIoState *nio = nrrdIoStateNew();
            nio->encoding = form == 1 ? nrrdEncodingGzip : form == 3 ? nrrdEncodingAscii : nrrdEncodingRaw;
            if (form == 4) nio->endian = airEndianBig;
            const char *path = form == 2 ? "nrrd_case.nhdr" : "nrrd_case.nrrd";
            CHECK(nrrdSave(path, n, nio) == 0, "teem could not write %s", path);
            nrrdIoStateNix(nio);
            nrrdNix(n);
            free(data);
            rtrt_volume *v = NULL;
            CHECK(rtrt_volume_load(ctx, path, 0, &v) == RTRT_OK, "%s form %d: %s", path, form, rtrt_context_last_error(ctx));
            if (!v) continue;
            CHECK(v->type == ts[k] && v->dims[0] == NX && v->dims[2] == NZ, "nrrd type/dims");
            CHECK(v->spacing.x == 1.5f && v->spacing.z == 0.25f, "nrrd spacing %g %g", v->spacing.x, v->spacing.z);
            check_values(v, ts[k], path);
            check_range(v, ts[k], path);
            rtrt_volume_destroy(v);
            remove(path);
            remove("nrrd_case.raw");
        }
    rtrt_context_destroy(ctx);
}

static void test_real_data(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_volume *v = NULL;
    CHECK(rtrt_volume_load(ctx, RTRT_CH2_FILE, 0, &v) == RTRT_OK, "ch2: %s", rtrt_context_last_error(ctx));
    if (v) {
        CHECK(v->dims[0] == 181 && v->dims[1] == 217 && v->dims[2] == 181 && v->type == RTRT_VOXEL_U8, "ch2 dims");
        CHECK(v->spacing.x == 1.0f && v->vmax > 100 && v->vmin >= 0, "ch2 spacing %g range %g..%g", v->spacing.x,
              v->vmin, v->vmax);
        size_t bytes;
        rtrt_volume_info(v, NULL, NULL, NULL, &bytes);
        double raw = 181.0 * 217 * 181;
        CHECK(bytes <= 1.5 * raw, "memory %.3fx the raw voxels", bytes / raw);
    }
    rtrt_volume_destroy(v);
    rtrt_volume_desc d = {{256, 256, 109}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    CHECK(rtrt_volume_load_raw(ctx, RTRT_MRI_FILE, &d, &v) == RTRT_OK, "brain");
    if (v) {
        double sum = 0;
        for (int z = 0; z < 109; z++)
            for (int y = 0; y < 256; y++)
                for (int x = 0; x < 256; x++) sum += volume_voxel(v, x, y, z);
        double mean = sum / (256.0 * 256 * 109);
        /* the data README measured mean 14.2 */
        CHECK(fabs(mean - 14.2) < 0.1 && v->vmax == 255 && v->vmin == 0, "brain mean %.3f range %g..%g", mean, v->vmin,
              v->vmax);
    }
    rtrt_volume_destroy(v);
    rtrt_context_destroy(ctx);
}

static void write_bytes(const char *path, const void *p, size_t n)
{
    FILE *f = fopen(path, "wb");
    fwrite(p, 1, n, f);
    fclose(f);
}

/* Expects status st and a message naming path and containing part. */
static void expect_error(rtrt_context *ctx, rtrt_status got, rtrt_status st, const char *path, const char *part)
{
    const char *msg = rtrt_context_last_error(ctx);
    CHECK(got == st && strstr(msg, path) && strstr(msg, part), "%s: status %s, message '%s' (wanted %s, '%s')", path,
          rtrt_status_string(got), msg, rtrt_status_string(st), part);
}

static void test_malformed(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_volume *v = NULL;
    uint8_t junk[1000];
    for (int i = 0; i < 1000; i++) junk[i] = (uint8_t)(i * 91 + 7);
    /* raw: size disagreeing with the dimensions, both ways */
    write_bytes("bad.raw", junk, 999);
    rtrt_volume_desc d = {{10, 10, 10}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    expect_error(ctx, rtrt_volume_load_raw(ctx, "bad.raw", &d, &v), RTRT_ERR_PARSE, "bad.raw", "999 bytes");
    d.dims[2] = 9;
    expect_error(ctx, rtrt_volume_load_raw(ctx, "bad.raw", &d, &v), RTRT_ERR_PARSE, "bad.raw", "need 900");
    d.dims[0] = 1;
    expect_error(ctx, rtrt_volume_load_raw(ctx, "bad.raw", &d, &v), RTRT_ERR_INVALID_ARGUMENT, "bad.raw", "2..65536");
    d = (rtrt_volume_desc){{70000, 10, 10}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    expect_error(ctx, rtrt_volume_load_raw(ctx, "bad.raw", &d, &v), RTRT_ERR_INVALID_ARGUMENT, "bad.raw", "70000");
    d = (rtrt_volume_desc){{10, 10, 10}, RTRT_VOXEL_U8, {1, 1, 1}, 0, 0, 0};
    expect_error(ctx, rtrt_volume_load_raw(ctx, "missing.raw", &d, &v), RTRT_ERR_IO, "missing.raw", "cannot open");
    /* NIfTI: truncated gzip, garbage, 2D, unsupported type, short data */
    FILE *f = fopen(RTRT_CH2_FILE, "rb");
    static uint8_t half[1 << 20];
    size_t n = f ? fread(half, 1, sizeof half, f) : 0;
    if (f) fclose(f);
    write_bytes("trunc.nii.gz", half, n);
    expect_error(ctx, rtrt_volume_load(ctx, "trunc.nii.gz", 0, &v), RTRT_ERR_PARSE, "trunc.nii.gz", "truncated");
    write_bytes("junk.nii", junk, sizeof junk);
    expect_error(ctx, rtrt_volume_load(ctx, "junk.nii", 0, &v), RTRT_ERR_PARSE, "junk.nii", "NIfTI");
    write_bytes("junk.nii.gz", junk, sizeof junk);
    expect_error(ctx, rtrt_volume_load(ctx, "junk.nii.gz", 0, &v), RTRT_ERR_PARSE, "junk.nii.gz", "NIfTI");
    write_nifti("flat.nii", DT_UINT8, 1);
    expect_error(ctx, rtrt_volume_load(ctx, "flat.nii", 0, &v), RTRT_ERR_PARSE, "flat.nii", "not a 3D volume");
    write_bytes("tiny.nii", junk, 100);
    expect_error(ctx, rtrt_volume_load(ctx, "tiny.nii", 0, &v), RTRT_ERR_PARSE, "tiny.nii", "too short");
    {
        int64_t dims[8] = {3, 4, 4, 4, 1, 1, 1, 1};
        nifti_image *nim = nifti_make_new_nim(dims, DT_COMPLEX64, 1);
        nifti_set_filenames(nim, "f64.nii", 0, 1);
        nifti_image_write(nim);
        nifti_image_free(nim);
    }
    expect_error(ctx, rtrt_volume_load(ctx, "f64.nii", 0, &v), RTRT_ERR_UNSUPPORTED, "f64.nii", "COMPLEX64");
    write_nifti("short.nii", DT_INT16, NZ);
    if (truncate("short.nii", 352 + 100) != 0) CHECK(0, "truncate");
    expect_error(ctx, rtrt_volume_load(ctx, "short.nii", 0, &v), RTRT_ERR_PARSE, "short.nii", "bytes");
    /* NRRD: garbage, and a 2D image */
#define WRITE_TEXT(path, text) write_bytes(path, text, strlen(text))
    WRITE_TEXT("junk.nrrd", "NRRD0004\ntype: banana\n\n");
    expect_error(ctx, rtrt_volume_load(ctx, "junk.nrrd", 0, &v), RTRT_ERR_PARSE, "junk.nrrd", "banana");
    WRITE_TEXT("flat.nrrd", "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw\n\nabcd");
    expect_error(ctx, rtrt_volume_load(ctx, "flat.nrrd", 0, &v), RTRT_ERR_PARSE, "flat.nrrd", "2 dimensions");
    WRITE_TEXT("short.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\nabcd");
    expect_error(ctx, rtrt_volume_load(ctx, "short.nrrd", 0, &v), RTRT_ERR_PARSE, "short.nrrd", "need at least");
    expect_error(ctx, rtrt_volume_load(ctx, "scan.dcm", 0, &v), RTRT_ERR_IO, "scan.dcm", "cannot open");
    expect_error(ctx, rtrt_volume_load(ctx, "scan.xyz", 0, &v), RTRT_ERR_UNSUPPORTED, "scan.xyz", "unknown volume format");
    CHECK(v == NULL, "no volume after failures");
    const char *files[] = {"bad.raw", "trunc.nii.gz", "junk.nii", "junk.nii.gz", "flat.nii", "tiny.nii", "f64.nii", "short.nii",
                           "junk.nrrd", "flat.nrrd", "short.nrrd"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) remove(files[i]);
    rtrt_context_destroy(ctx);
}

/* rtrt_file_kind_of decides the reader, ignoring case: a NIfTI and a NRRD
 * named in capitals load, as does a scene file's volume of that name (with
 * the spacing the scene gives); a raw file there without dims is told what
 * a scene file needs. */
static void test_file_kinds(void)
{
    static const struct {
        const char *name;
        rtrt_file_kind kind;
    } names[] = {{"a.NII", RTRT_FILE_NIFTI}, {"a.Nii.Gz", RTRT_FILE_NIFTI}, {"a.HDR", RTRT_FILE_NIFTI},
                 {"a.NRRD", RTRT_FILE_NRRD}, {"a.nHdr", RTRT_FILE_NRRD},     {"a.RAW", RTRT_FILE_RAW_VOLUME},
                 {"a.JSON", RTRT_FILE_SCENE}, {"a.Yml", RTRT_FILE_SCENE},    {"a.OBJ", RTRT_FILE_MESH},
                 {"a.DCM", RTRT_FILE_DICOM}, {"nii", RTRT_FILE_UNKNOWN}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        CHECK(rtrt_file_kind_of(names[i].name) == names[i].kind, "%s: kind %d, expected %d", names[i].name,
              (int)rtrt_file_kind_of(names[i].name), (int)names[i].kind);
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    /* written under a lower-case name (the NIfTI library's writer wants
     * one), then renamed */
    write_nifti("kind_case.nii", DT_UINT8, NZ);
    rename("kind_case.nii", "KIND_CASE.NII");
    uint8_t data[NX * NY * NZ];
    for (int i = 0; i < NX * NY * NZ; i++) encode(RTRT_VOXEL_U8, i, 0, data + i);
    Nrrd *n = nrrdNew();
    nrrdWrap_va(n, data, nrrdTypeUChar, 3, (size_t)NX, (size_t)NY, (size_t)NZ);
    CHECK(nrrdSave("KIND_CASE.NRRD", n, NULL) == 0, "teem could not write KIND_CASE.NRRD");
    nrrdNix(n);
    const char *files[] = {"KIND_CASE.NII", "KIND_CASE.NRRD"};
    for (int f = 0; f < 2; f++) {
        rtrt_volume *v = NULL;
        CHECK(rtrt_volume_load(ctx, files[f], 0, &v) == RTRT_OK, "%s: %s", files[f], rtrt_context_last_error(ctx));
        if (v) check_values(v, RTRT_VOXEL_U8, files[f]);
        rtrt_volume_destroy(v);
    }
    FILE *sf = fopen("kind_case.json", "w");
    fputs("{\"objects\": [{\"type\": \"volume\", \"file\": \"KIND_CASE.NRRD\", \"spacing\": [0.5, 2, 3], \"iso\": [100.5]}]}\n",
          sf);
    fclose(sf);
    rtrt_scene *s = NULL;
    CHECK(rtrt_scene_load(ctx, "kind_case.json", &s, NULL) == RTRT_OK, "scene with KIND_CASE.NRRD: %s",
          rtrt_context_last_error(ctx));
    const rtrt_volume *sv = NULL;
    if (s && rtrt_scene_get_volume(s, 0, &sv, NULL) == RTRT_OK) {
        rtrt_volume_desc d;
        rtrt_volume_info(sv, &d, NULL, NULL, NULL);
        CHECK(d.dims[0] == NX && d.spacing[0] == 0.5f && d.spacing[1] == 2.0f && d.spacing[2] == 3.0f,
              "scene volume: dims %d, spacing %g %g %g", d.dims[0], d.spacing[0], d.spacing[1], d.spacing[2]);
    }
    rtrt_scene_destroy(s);
    sf = fopen("kind_case.json", "w");
    fputs("{\"objects\": [\n {\"type\": \"volume\", \"file\": \"KIND_CASE.RAW\", \"iso\": [1]}]}\n", sf);
    fclose(sf);
    s = NULL;
    rtrt_status st = rtrt_scene_load(ctx, "kind_case.json", &s, NULL);
    CHECK(st == RTRT_ERR_PARSE && s == NULL && strstr(rtrt_context_last_error(ctx), "kind_case.json:2: KIND_CASE.RAW") &&
              strstr(rtrt_context_last_error(ctx), "needs 'dims'"),
          "raw volume without dims in a scene: %s", rtrt_context_last_error(ctx));
    remove("KIND_CASE.NII");
    remove("KIND_CASE.NRRD");
    remove("kind_case.json");
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"raw", test_raw}, {"nifti", test_nifti}, {"nrrd", test_nrrd}, {"real_data", test_real_data},
          {"malformed", test_malformed}, {"file_kinds", test_file_kinds})

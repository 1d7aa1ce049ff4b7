/* volume_dicom.c — DICOM series into rtrt volumes: the GDCM shim
 * (volume_dicom.cpp, dicom_shim.h) reads, sorts and checks the slices; here
 * they become a volume with Rescale Slope/Intercept as its value scale and
 * the matrix from Image Orientation/Position (Patient) and Pixel Spacing as
 * its voxel-to-world transform (LPS). Without GDCM at build time, a clear
 * error. The shim is a module, loaded on the first DICOM input. */
#include <stdlib.h>

#include "../par/context.h"
#include "volume_load.h"

#ifdef RTRT_HAVE_GDCM
#include <dlfcn.h>

#include "dicom_shim.h"
#include "module_load.h"

_Static_assert((int)DICOM_U8 == (int)RTRT_VOXEL_U8 && (int)DICOM_I16 == (int)RTRT_VOXEL_I16 &&
                   (int)DICOM_F32 == (int)RTRT_VOXEL_F32 && (int)DICOM_F64 == (int)RTRT_VOXEL_F64 &&
                   (int)DICOM_I32 == (int)RTRT_VOXEL_I32 && (int)DICOM_U32 == (int)RTRT_VOXEL_U32,
               "the shim's voxel types are rtrt's");

rtrt_status vload_dicom(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    *out = NULL;
    /* GDCM lives in a module of its own (CMakeLists.txt says why) */
    char why[512];
    void *mod = io_module_open("rtrt_dicom.so", why, sizeof why);
    int (*read_series)(const char *, dicom_series *) =
        mod ? (int (*)(const char *, dicom_series *))dlsym(mod, "dicom_read_series") : NULL;
    if (!read_series)
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: DICOM: the GDCM module rtrt_dicom.so cannot be loaded: %s", path,
                        mod ? "it has no dicom_read_series" : why);
    dicom_series ds;
    int rc = read_series(path, &ds);
    if (rc != DICOM_OK) {
        rtrt_status st = rc == DICOM_ERR_IO            ? RTRT_ERR_IO
                         : rc == DICOM_ERR_UNSUPPORTED ? RTRT_ERR_UNSUPPORTED
                         : rc == DICOM_ERR_MEMORY      ? RTRT_ERR_OUT_OF_MEMORY
                                                       : RTRT_ERR_PARSE;
        return ctx_fail(ctx, st, "%s: DICOM: %s", path, ds.error);
    }
    rtrt_volume_desc d = {{ds.dims[0], ds.dims[1], ds.dims[2]}, (rtrt_voxel_type)ds.type, {1, 1, 1}, 0, no_bricking, 0, 1};
    rtrt_volume *v = NULL;
    rtrt_status st = rtrt_volume_create(ctx, &d, ds.voxels, &v);
    free(ds.voxels);
    if (!st && !(ds.slope == 1.0 && ds.intercept == 0.0))
        st = rtrt_volume_set_value_scale(ctx, v, (float)ds.slope, (float)ds.intercept);
    if (!st) st = rtrt_volume_set_transform(ctx, v, ds.matrix, RTRT_WORLD_LPS);
    if (st) {
        rtrt_volume_destroy(v);
        return st;
    }
    *out = v;
    return RTRT_OK;
}
#else
#include <errno.h>
#include <string.h>
#include <sys/stat.h>

rtrt_status vload_dicom(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    (void)no_bricking;
    *out = NULL;
    struct stat sb;
    if (stat(path, &sb) != 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: DICOM: cannot open: %s", path, strerror(errno));
    return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED,
                    "%s: rtrt was built without DICOM support (install GDCM, Debian libgdcm-dev, and rebuild)", path);
}
#endif

/* volume_by_kind.c — rtrt_volume_load: the reader that the file's kind
 * (rtrt_file_kind_of) names. Kept apart from the readers' shared steps
 * (volume_load.c), which the format readers use in turn. */
#include "../par/context.h"
#include "volume_load.h"

rtrt_status rtrt_volume_load(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    *out = NULL;
    switch (rtrt_file_kind_of(path)) {
    case RTRT_FILE_NIFTI: return vload_nifti(ctx, path, no_bricking, out);
    case RTRT_FILE_NRRD: return vload_nrrd(ctx, path, no_bricking, out);
    case RTRT_FILE_DICOM: return vload_dicom(ctx, path, no_bricking, out);
    default: break;
    }
    return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED,
                    "%s: unknown volume format (.nrrd, .nhdr, .nii, .nii.gz, a DICOM directory or .dcm; raw files need --dims and --type)", path);
}

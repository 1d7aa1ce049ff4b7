/* file_kind.c — what a file is, from its name: the one place rtrt decides
 * which reader an input goes to (the tool, scene files and the volume
 * loader all ask here). A directory without a known suffix is a DICOM
 * series (the form scanners write: one file a slice, often without an
 * extension). */
#include <sys/stat.h>

#include "../core/text.h"
#include "rtrt.h"

rtrt_file_kind rtrt_file_kind_of(const char *path)
{
    static const struct {
        const char *suffix;
        rtrt_file_kind kind;
    } table[] = {
        {".json", RTRT_FILE_SCENE},  {".yaml", RTRT_FILE_SCENE},  {".yml", RTRT_FILE_SCENE},
        {".nii", RTRT_FILE_NIFTI},   {".nii.gz", RTRT_FILE_NIFTI}, {".hdr", RTRT_FILE_NIFTI},
        {".nrrd", RTRT_FILE_NRRD},   {".nhdr", RTRT_FILE_NRRD},
        /* assimp claims .raw for triangle lists; in rtrt it is what raw volumes are called */
        {".raw", RTRT_FILE_RAW_VOLUME},
        {".dcm", RTRT_FILE_DICOM},   {".dicom", RTRT_FILE_DICOM},
    };
    if (!path) return RTRT_FILE_UNKNOWN;
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (text_has_suffix(path, table[i].suffix)) return table[i].kind;
    if (rtrt_mesh_format_supported(path)) return RTRT_FILE_MESH;
    /* the name says nothing: a directory is a series of slices */
    struct stat sb;
    return stat(path, &sb) == 0 && S_ISDIR(sb.st_mode) ? RTRT_FILE_DICOM : RTRT_FILE_UNKNOWN;
}

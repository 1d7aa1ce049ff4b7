/* dicom_shim.h — the C interface of the GDCM shim (volume_dicom.cpp): a
 * DICOM series read, sorted and checked into one block of voxels. It knows
 * nothing of rtrt's internals (C++ sees only this header), so volume_dicom.c
 * builds the volume. */
#ifndef RTRT_DICOM_SHIM_H
#define RTRT_DICOM_SHIM_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { DICOM_U8 = 0, DICOM_I8, DICOM_U16, DICOM_I16, DICOM_F32, DICOM_F64, DICOM_I32, DICOM_U32 }; /* = rtrt_voxel_type */
enum { DICOM_OK = 0, DICOM_ERR_IO, DICOM_ERR_PARSE, DICOM_ERR_UNSUPPORTED, DICOM_ERR_MEMORY };

typedef struct dicom_series {
    int dims[3];        /* columns, rows, slices */
    int type;           /* DICOM_U8 .. */
    double matrix[16];  /* voxel-to-world, row-major, in DICOM's LPS patient space (mm) */
    double slope, intercept; /* Rescale Slope / Intercept (1, 0 when absent) */
    int files;          /* slice files read (1 for a multi-frame file) */
    void *voxels;       /* dims[0]*dims[1]*dims[2] voxels, x fastest, slice 0 first, host order; free() */
    char error[512];    /* why, when the call fails (no path prefix) */
} dicom_series;

/* path: a directory of slice files (files that are not DICOM images are
 * passed over; sub-directories are not entered) or one DICOM file (a
 * multi-frame one is a volume by itself). Slices are sorted by Image
 * Position (Patient) along the slice normal (the cross product of Image
 * Orientation (Patient)'s two directions). Returns DICOM_OK or an error
 * code with out->error set; out->voxels is NULL then. */
int dicom_read_series(const char *path, dicom_series *out);

#ifdef __cplusplus
}
#endif
#endif

/* volume_load.h — the volume readers' shared steps (volume_load.c: voxels
 * memory-mapped or gzip-streamed straight into bricks) and the format
 * readers rtrt_volume_load dispatches to (volume_nifti.c, volume_nrrd.c). */
#ifndef RTRT_VOLUME_LOAD_H
#define RTRT_VOLUME_LOAD_H

#include <stdint.h>
#include <zlib.h>

#include "rtrt.h"

/* Maps [offset, offset + bytes) of the open file fd (named path in
 * messages) and bricks it into a new volume; exact_size: the file must end
 * there. fd stays open. */
rtrt_status vload_mapped_fd(rtrt_context *ctx, const char *path, int fd, const rtrt_volume_desc *desc,
                            uint64_t offset, int exact_size, int swap, rtrt_volume **out);
/* The same for the file at path. */
rtrt_status vload_mapped(rtrt_context *ctx, const char *path, const rtrt_volume_desc *desc, uint64_t offset,
                         int exact_size, int swap, rtrt_volume **out);
/* Streams the voxels from gz (`skip` bytes into its decompressed stream)
 * into bricks, allocating only once the stream is known to hold them all.
 * Closes gz. */
rtrt_status vload_gz_stream(rtrt_context *ctx, const char *path, gzFile gz, uint64_t skip,
                            const rtrt_volume_desc *desc, int swap, rtrt_volume **out);
/* A gzFile of a regular file (zlib reads plain files as they are, too);
 * NULL with *st set on failure. */
gzFile vload_gz_open(rtrt_context *ctx, const char *path, rtrt_status *st);

rtrt_status vload_nifti(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out);
rtrt_status vload_nrrd(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out);
/* A DICOM series: a directory of slices or one (multi-frame) file, through
 * GDCM (volume_dicom.c over the C++ shim volume_dicom.cpp); without GDCM at
 * build time, an RTRT_ERR_UNSUPPORTED error that says so. */
rtrt_status vload_dicom(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out);

#endif

/* output.h — what `rtrt render` writes for a finished frame: the image in
 * the format its path and options ask for (8-bit PNG/PPM, 16-bit PNG,
 * OpenEXR with its AOV layers, PPM or PNG on standard output) and the AOVs
 * beside it as PFM files. One place for single renders and animation frames. */
#ifndef RTRT_APP_OUTPUT_H
#define RTRT_APP_OUTPUT_H

#include "cli.h"

/* Whether path names an image rtrt writes (.png, .ppm, .exr, any case). */
int output_is_image(const char *path);
/* Refuses combinations of -o PATH and the output options that cannot be
 * written (one message, EXIT_USAGE); 0 when fine. path: the output, or an
 * animation's frame pattern. */
int output_check(const cli_options *o, const char *path);
/* Writes the last completed frame of r to path ("-": standard output).
 * f and passes: the frame as render_passes rendered it (the AOVs belong to
 * its first sample and are rendered again when passes > 1). EXIT_OK or
 * EXIT_RUNTIME (message printed). */
int output_write(const cli_options *o, cli_setup *s, rtrt_renderer *r, const rtrt_frame_desc *f, int passes,
                 const char *path);

#endif

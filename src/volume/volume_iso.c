/* volume_iso.c — the isosurface walk (volume_iso_walk.h) built for any CPU. */
#define ISO_NAME(x) volume_iso_##x##_base
#include "volume_iso_walk.h"

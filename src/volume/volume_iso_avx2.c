/* volume_iso_avx2.c — the isosurface walk (volume_iso_walk.h) built with
 * -mavx2 -mno-fma -ffp-contract=off (CMakeLists.txt), for CPUs with AVX2
 * (volume_trace.c asks). Without an AVX2 compiler flag there is nothing. */
#ifdef RTRT_HAVE_AVX2
#define ISO_NAME(x) volume_iso_##x##_avx2
#define ISO_CUBIC volume_mip_cubic
#include "volume_iso_walk.h"
#else
typedef int volume_iso_avx2_empty; /* ISO C: a translation unit holds something */
#endif

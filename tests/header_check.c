/* header_check.c — the public header alone is clean C11 (-pedantic). */
#include "rtrt.h"

int rtrt_header_check(void);
int rtrt_header_check(void) { return RTRT_OK + (int)sizeof(rtrt_frame_desc) * 0; }

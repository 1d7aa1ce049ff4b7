/* cpu.h — facts about the machine the code runs on. */
#ifndef RTRT_CPU_H
#define RTRT_CPU_H

#include <unistd.h>

/* Number of online processors (at least 1). */
static inline int cpu_online_cores(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (int)n;
}

#endif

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

/* Bytes of physical memory (0 if unknown). */
static inline unsigned long long cpu_physical_memory(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    return pages > 0 && size > 0 ? (unsigned long long)pages * (unsigned long long)size : 0;
}

#endif

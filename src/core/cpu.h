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

/* Whether the CPU runs AVX2 code (the 8-wide BVH traversal's). */
static inline int cpu_has_avx2(void)
{
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2");
#else
    return 0;
#endif
}

/* Whether the CPU (and the OS, which must save the zmm state) runs
 * AVX-512 F and DQ code (the 16-wide DVR march's). */
static inline int cpu_has_avx512(void)
{
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
#else
    return 0;
#endif
}

#endif

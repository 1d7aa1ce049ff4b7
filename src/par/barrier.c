/* barrier.c — sense-reversing (generation) barrier on C11 atomics + futex. */
#include "barrier.h"

#include <limits.h>
#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include "../core/cpu.h"

static inline void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

static void futex_wait(atomic_uint *word, unsigned expected)
{
#if defined(__SANITIZE_THREAD__)
    /* ThreadSanitizer runs a signal's handler only when the thread that took
     * the signal next enters a call it intercepts; a raw futex wait is none,
     * so a SIGINT to the master waiting out a long frame would wait for the
     * frame's end. Under TSan only: wake every 20 ms and pass through one
     * (usleep) so the handler runs and cancels the frame. */
    struct timespec ts = {0, 20 * 1000 * 1000};
    syscall(SYS_futex, (unsigned *)word, FUTEX_WAIT_PRIVATE, expected, &ts, NULL, 0);
    usleep(0);
#else
    syscall(SYS_futex, (unsigned *)word, FUTEX_WAIT_PRIVATE, expected, NULL, NULL, 0);
#endif
}

static void futex_wake_all(atomic_uint *word)
{
    syscall(SYS_futex, (unsigned *)word, FUTEX_WAKE_PRIVATE, INT_MAX, NULL, NULL, 0);
}

void barrier_init(barrier *b, unsigned count, unsigned spinners, int spin)
{
    atomic_init(&b->arrived, 0);
    atomic_init(&b->generation, 0);
    atomic_init(&b->sleepers, 0);
    b->count = count;
    int oversubscribed = (int)spinners > cpu_online_cores();
    /* Spinning only pays when every waiter has a core of its own: then the
     * release is seen within nanoseconds. Oversubscribed, a spinning waiter
     * steals the core from the thread everyone waits for. */
    b->spin = spin > 0 ? spin : (oversubscribed ? 64 : 20000);
    b->yields = oversubscribed ? 4 : 16;
}

int barrier_arrive(barrier *b)
{
    if (atomic_fetch_add_explicit(&b->arrived, 1, memory_order_acq_rel) + 1 != b->count) return 0;
    atomic_store_explicit(&b->arrived, 0, memory_order_relaxed);
    /* seq_cst pairs with the sleepers increment in barrier_wait (Dekker-style):
     * either we see the sleeper, or it sees the new generation. */
    atomic_fetch_add_explicit(&b->generation, 1, memory_order_seq_cst);
    if (atomic_load_explicit(&b->sleepers, memory_order_seq_cst) != 0) futex_wake_all(&b->generation);
    return 1;
}

void barrier_wait(barrier *b) { barrier_wait_spin(b, b->spin); }

void barrier_wait_spin(barrier *b, int spin)
{
    unsigned gen = atomic_load_explicit(&b->generation, memory_order_acquire);
    if (barrier_arrive(b)) return;
    for (int i = 0; i < spin; i++) {
        if (atomic_load_explicit(&b->generation, memory_order_acquire) != gen) return;
        cpu_relax();
    }
    /* a caller that does not spin (the pool's master) does not yield
     * either: each sched_yield would hand it a core a worker needs */
    int yields = spin > 0 ? b->yields : 0;
    for (int i = 0; i < yields; i++) {
        if (atomic_load_explicit(&b->generation, memory_order_acquire) != gen) return;
        sched_yield();
    }
    atomic_fetch_add_explicit(&b->sleepers, 1, memory_order_seq_cst);
    while (atomic_load_explicit(&b->generation, memory_order_seq_cst) == gen)
        futex_wait(&b->generation, gen);
    atomic_fetch_sub_explicit(&b->sleepers, 1, memory_order_release);
    /* pair with the releasing increment for the data published before it */
    (void)atomic_load_explicit(&b->generation, memory_order_acquire);
}

/* barrier.h — the frame barrier: one atomic arrival counter, a generation
 * word on its own cache line that the last arrival bumps; waiters spin
 * briefly, then yield, then sleep on a futex, so runs with more threads than
 * cores do not collapse. */
#ifndef RTRT_BARRIER_H
#define RTRT_BARRIER_H

#include <stdatomic.h>

typedef struct barrier {
    _Alignas(64) atomic_uint arrived;
    _Alignas(64) atomic_uint generation; /* futex word; waiters spin on this line alone */
    _Alignas(64) atomic_uint sleepers;   /* waiters inside futex_wait */
    unsigned count;
    int spin;   /* pause iterations before yielding */
    int yields; /* sched_yield calls before sleeping */
} barrier;

/* count parties, of which `spinners` wait by spinning (the others pass spin
 * 0 to barrier_wait_spin and sleep at once, as the pool's master does).
 * spin <= 0 picks a default from the spinners against the online cores:
 * the master's sleeping arrival takes no core, so P workers on P cores
 * still spin. */
void barrier_init(barrier *b, unsigned count, unsigned spinners, int spin);
void barrier_wait(barrier *b);
/* The same with an explicit spin count: the pool's master passes 0, so it
 * never spins on a core that a worker needs. */
void barrier_wait_spin(barrier *b, int spin);
/* Counts one arrival without waiting; 1 if it was the last (released the others). */
int barrier_arrive(barrier *b);

#endif

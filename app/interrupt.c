/* interrupt.c — the first SIGINT/SIGTERM cancels the watched context's work
 * (an atomic store: async-signal-safe) and the command unwinds by its normal
 * error path, removing temporary files. Work that cannot listen — an
 * assimp import, a BVH build — gets a grace period: if the process is still
 * there GRACE_S seconds later it ends with the same status, as it does at
 * once on a second signal (a user who presses Ctrl-C twice means it). */
#include "interrupt.h"

#include <signal.h>
#include <stdatomic.h>
#include <string.h>
#include <unistd.h>

enum { GRACE_S = 3 };

static _Atomic(rtrt_context *) watched;
static volatile sig_atomic_t received;

/* Only async-signal-safe calls here and below: write, _exit, alarm. */
static void give_up(void)
{
    static const char msg[] = "rtrt: interrupted\n";
    ssize_t n = write(2, msg, sizeof msg - 1);
    (void)n;
    _exit(128 + received);
}

static void on_alarm(int sig)
{
    (void)sig;
    give_up();
}

static void on_signal(int sig)
{
    if (received) give_up();
    received = sig;
    rtrt_context *ctx = atomic_load(&watched);
    if (ctx) rtrt_context_cancel(ctx);
    alarm(GRACE_S);
}

void interrupt_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    /* reads and writes in progress go on (stdio, zlib, teem would otherwise
     * fail with EINTR and print misleading errors): the cancel flag stops
     * the work */
    sa.sa_flags = SA_RESTART;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = on_alarm;
    sigaction(SIGALRM, &sa, NULL);
}

void interrupt_watch(rtrt_context *ctx)
{
    atomic_store(&watched, ctx);
    /* a signal that came before there was anything to cancel still counts */
    if (ctx && received) rtrt_context_cancel(ctx);
}

void interrupt_uninstall(void)
{
    alarm(0);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGALRM, SIG_DFL);
    atomic_store(&watched, NULL);
}

int interrupt_signal(void) { return received; }

int interrupt_exit_code(void) { return received ? 128 + received : 0; }

/* interrupt.c — the first SIGINT/SIGTERM cancels the watched context's work
 * (an atomic store: async-signal-safe) and the command unwinds by its normal
 * error path, removing temporary files; a second one, for a user whose
 * first was not answered quickly (a long library call that cannot be cut
 * short), ends the process at once with the default action. */
#include "interrupt.h"

#include <signal.h>
#include <stdatomic.h>
#include <string.h>

static _Atomic(rtrt_context *) watched;
static volatile sig_atomic_t received;

static void on_signal(int sig)
{
    if (received) {
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    received = sig;
    rtrt_context *ctx = atomic_load(&watched);
    if (ctx) rtrt_context_cancel(ctx);
}

void interrupt_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

void interrupt_watch(rtrt_context *ctx)
{
    atomic_store(&watched, ctx);
    /* a signal that came before there was anything to cancel still counts */
    if (ctx && received) rtrt_context_cancel(ctx);
}

int interrupt_signal(void) { return received; }

int interrupt_exit_code(void) { return received ? 128 + received : 0; }

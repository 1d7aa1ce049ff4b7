/* interrupt.h — SIGINT and SIGTERM as a user means them: stop the work in
 * progress, remove what is half-written, exit 128 + the signal's number. */
#ifndef RTRT_APP_INTERRUPT_H
#define RTRT_APP_INTERRUPT_H

#include "rtrt.h"

/* Installs the handlers (once, at start-up). */
void interrupt_install(void);
/* Back to the default actions, no grace alarm pending: for a module (the
 * viewer) whose handlers must not outlive its unloading. */
void interrupt_uninstall(void);
/* The context whose work a signal cancels (NULL: none). */
void interrupt_watch(rtrt_context *ctx);
/* The signal received so far, or 0. */
int interrupt_signal(void);
/* 128 + the signal received (130 for SIGINT, 143 for SIGTERM), or 0. */
int interrupt_exit_code(void);

#endif

/* oneshot.h — the process of a one-shot command (oneshot.c): its heap on
 * 2 MiB pages, its end without teardown once the output is in place. */
#ifndef RTRT_APP_ONESHOT_H
#define RTRT_APP_ONESHOT_H

/* First thing in the command: glibc's heap tuned for one piece of work
 * (blocks under 4 MB from the heap, none given back, the next 2 MiB
 * pages huge). A no-op off glibc and under the sanitizers. */
void oneshot_begin(void);
/* Ends the process with status rc (after a successful command whose
 * output is complete): exit() without freeing what the kernel takes back
 * anyway. Under the sanitizers it returns, and the caller frees as usual
 * (the leak checks see every block). */
void oneshot_end(int rc);

#endif

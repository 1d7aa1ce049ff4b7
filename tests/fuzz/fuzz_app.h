/* fuzz_app.h — calling the rtrt tool's commands from a harness: the app's
 * sources (all but main.c) are linked in as a library, and each command is
 * called as main would, with an argv the harness builds. */
#ifndef RTRT_FUZZ_APP_H
#define RTRT_FUZZ_APP_H

int cmd_render(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_plot(int argc, char **argv);

/* The commands' exit statuses: 0, 1 (runtime error) or 2 (usage). Anything
 * else (a crash is caught by the sanitizers) is a finding. */
static inline void fuzz_check_exit(int rc)
{
    if (rc < 0 || rc > 2) {
        fprintf(stderr, "fuzz: the command returned %d\n", rc);
        abort();
    }
}

#endif

/* main.c — the rtrt command: dispatch to render, bench, info. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "interrupt.h"

static void usage(FILE *f)
{
    fprintf(f, "usage: rtrt COMMAND [options]\n\n"
               "commands:\n"
               "  render [SCENE|VOLUME]   ray trace one image (default: the built-in room)\n"
               "  view [SCENE|VOLUME]     interactive window: fly, orbit, drag the isovalue\n"
               "  bench [SCENE|VOLUME]    time frames: ms, fps, Mrays/s, per-thread load\n"
               "  bench barrier           rtrt's frame barrier against pthread_barrier_wait\n"
               "  info FILE               describe a scene, mesh or volume file\n"
               "  simulate COSTS.json     predicted scaling to many processors from measured tile costs\n"
               "  plot FILE -o OUT.png    Gantt chart of a trace, or speedup curves of a simulation\n"
               "  version                 the version of rtrt and of librtrt (also --version)\n"
               "  help                    this text; 'rtrt COMMAND --help' for each command\n");
}

static int dispatch(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "render") == 0) return cmd_render(argc, argv);
    if (strcmp(cmd, "bench") == 0) return cmd_bench(argc, argv);
    if (strcmp(cmd, "info") == 0) return cmd_info(argc, argv);
    if (strcmp(cmd, "simulate") == 0) return cmd_simulate(argc, argv);
    if (strcmp(cmd, "plot") == 0) return cmd_plot(argc, argv);
    if (strcmp(cmd, "view") == 0) return cmd_view(argc, argv);
    if (strcmp(cmd, "version") == 0 || strcmp(cmd, "--version") == 0 || strcmp(cmd, "-V") == 0) {
        /* the header the tool was built with and the library it runs on */
        printf("rtrt %s (librtrt %s)\n", RTRT_VERSION_STRING, rtrt_version());
        return EXIT_OK;
    }
    /* texts generated from the option table at build time (app/cmd_doc.c) */
    if (strcmp(cmd, "--man") == 0) return cmd_man(stdout);
    if (strcmp(cmd, "--bash-completion") == 0) return cmd_completion(stdout);
    if (strcmp(cmd, "help") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
        usage(stdout);
        return EXIT_OK;
    }
    fprintf(stderr, "rtrt: unknown command '%s' (see rtrt help)\n", cmd);
    return EXIT_USAGE;
}

int main(int argc, char **argv)
{
    /* under mpirun with several ranks every rank runs the same command;
     * without it this is a no-op and rtrt is one process */
    rtrt_dist_init(&argc, &argv);
    interrupt_install();
    int rc = dispatch(argc, argv);
    /* a rank that failed alone would leave the others waiting: all say how
     * they ended before MPI ends (rank 0 prints a failed rank's message) */
    if (rtrt_dist_size() > 1 && !rtrt_dist_agree(rc == EXIT_OK) && rc == EXIT_OK && rtrt_dist_rank() == 0)
        rc = EXIT_RUNTIME;
    rtrt_dist_finalize(rc); /* a no-op unless MPI was started */
    /* interrupted: the command has unwound and removed what it was writing
     * (a command that had already finished its work keeps its status) */
    return rc != EXIT_OK && interrupt_signal() ? interrupt_exit_code() : rc;
}

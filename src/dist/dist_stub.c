/* dist_stub.c — the distributed calls in a build without MPI: one rank,
 * and the calls that would need more say "built without MPI". */
#include "../par/context.h"

int rtrt_dist_available(void) { return 0; }
int rtrt_dist_init(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    return 1;
}
void rtrt_dist_finalize(int exit_code) { (void)exit_code; }
int rtrt_dist_rank(void) { return 0; }
int rtrt_dist_size(void) { return 1; }
int rtrt_dist_agree(int ok) { return ok; }
void rtrt_dist_abort(const char *message, int exit_code)
{
    (void)message;
    (void)exit_code;
}

rtrt_status rtrt_dist_create(rtrt_renderer *r, const rtrt_dist_desc *desc, rtrt_dist **out)
{
    (void)r;
    (void)desc;
    *out = NULL;
    return RTRT_ERR_UNSUPPORTED; /* "built without MPI": the tool never gets here with one rank */
}
void rtrt_dist_destroy(rtrt_dist *d) { (void)d; }
rtrt_status rtrt_dist_render_frame(rtrt_dist *d, const rtrt_frame_desc *frame)
{
    (void)d;
    (void)frame;
    return RTRT_ERR_UNSUPPORTED;
}
void rtrt_dist_get_stats(const rtrt_dist *d, rtrt_dist_stats *out)
{
    (void)d;
    *out = (rtrt_dist_stats){.ranks = 1};
}
rtrt_status rtrt_dist_broadcast(void *buf, size_t bytes)
{
    (void)buf;
    (void)bytes;
    return RTRT_OK;
}
rtrt_status rtrt_dist_measure(double *claim_ns, double *put_bytes_per_ns)
{
    *claim_ns = *put_bytes_per_ns = 0;
    return RTRT_ERR_UNSUPPORTED;
}

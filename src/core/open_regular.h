/* open_regular.h — opening an input file that must be a regular file. A
 * directory, /dev/zero, a FIFO or a terminal named as a scene, volume or
 * image would otherwise fail obscurely, read forever or block in open(), so
 * every loader opens its inputs through here: O_NONBLOCK keeps open() from
 * waiting for a FIFO's writer, fstat decides, and the flag is cleared again
 * for the reads that follow. */
#ifndef RTRT_OPEN_REGULAR_H
#define RTRT_OPEN_REGULAR_H

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A read-only descriptor of path, or -1 with *why set to a static reason
 * ("is a directory", "not a regular file", strerror). *size gets the size. */
static inline int io_open_regular(const char *path, const char **why, unsigned long long *size)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        *why = strerror(errno);
        return -1;
    }
    struct stat sb;
    if (fstat(fd, &sb) != 0) {
        *why = strerror(errno);
        close(fd);
        return -1;
    }
    if (!S_ISREG(sb.st_mode)) {
        *why = S_ISDIR(sb.st_mode) ? "is a directory, not a file" : "not a regular file";
        close(fd);
        return -1;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl >= 0) fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    if (size) *size = (unsigned long long)sb.st_size;
    return fd;
}

#endif

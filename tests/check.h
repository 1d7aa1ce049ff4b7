/* check.h — a minimal test harness: named cases, value assertions, one
 * ctest entry per case (the case name is argv[1]). */
#ifndef RTRT_CHECK_H
#define RTRT_CHECK_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int check_failures_;
static int check_count_;

#define CHECK(cond, ...)                                                              \
    do {                                                                              \
        check_count_++;                                                               \
        if (!(cond)) {                                                                \
            if (check_failures_++ < 20) {                                             \
                fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond); \
                fprintf(stderr, __VA_ARGS__);                                         \
                fputc('\n', stderr);                                                  \
            }                                                                         \
        }                                                                             \
    } while (0)

typedef struct test_case {
    const char *name;
    void (*fn)(void);
} test_case;

static inline int test_main(const test_case *cases, int n, int argc, char **argv)
{
    int ran = 0;
    for (int i = 0; i < n; i++) {
        if (argc > 1 && strcmp(argv[1], cases[i].name) != 0) continue;
        int before = check_failures_;
        cases[i].fn();
        ran++;
        printf("%s: %s (%d checks)\n", cases[i].name, check_failures_ == before ? "ok" : "FAILED", check_count_);
    }
    if (ran == 0) {
        fprintf(stderr, "no test case named '%s'\n", argc > 1 ? argv[1] : "");
        return 2;
    }
    return check_failures_ ? 1 : 0;
}

#define TEST_MAIN(...)                                                        \
    int main(int argc, char **argv)                                           \
    {                                                                         \
        static const test_case cases_[] = {__VA_ARGS__};                      \
        return test_main(cases_, (int)(sizeof cases_ / sizeof cases_[0]), argc, argv); \
    }

/* Deterministic random numbers for test inputs. */
static inline double test_rand(unsigned *state)
{
    *state = *state * 1664525u + 1013904223u;
    return (double)(*state >> 8) / 16777216.0;
}

#endif

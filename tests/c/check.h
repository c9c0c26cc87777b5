/* A minimal test harness: CHECK macros count failures; each test file's main
 * returns nonzero if any check failed. Tests may use double and stdio; the
 * core may not. */
#ifndef ECOMPASS_TEST_CHECK_H
#define ECOMPASS_TEST_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_failures = 0;
static int check_count = 0;

#define CHECK(cond)                                                          \
    do {                                                                     \
        ++check_count;                                                       \
        if (!(cond)) {                                                       \
            ++check_failures;                                                \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, \
                    #cond);                                                  \
        }                                                                    \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                  \
    do {                                                                       \
        const double check_a_ = (double)(a), check_b_ = (double)(b);           \
        ++check_count;                                                         \
        if (!(fabs(check_a_ - check_b_) <= (double)(tol))) {                   \
            ++check_failures;                                                  \
            fprintf(stderr, "%s:%d: %s = %.9g, expected %s = %.9g (tol %g)\n", \
                    __FILE__, __LINE__, #a, check_a_, #b, check_b_,            \
                    (double)(tol));                                            \
        }                                                                      \
    } while (0)

#define CHECK_REPORT(name)                                                  \
    (printf("%s: %d checks, %d failed\n", (name), check_count,              \
            check_failures),                                                \
     check_failures ? 1 : 0)

#endif

/* Independent double-precision references for the C tests: Table 1
 * compositions of the passive elementary rotations, and a test-local
 * generator. Never the code under test. */
#ifndef ECOMPASS_TEST_REFERENCE_H
#define ECOMPASS_TEST_REFERENCE_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "ecompass/frame.h"

#define PI 3.14159265358979323846

/* Test-local generator (not the core's) for picking angles. */
static uint64_t lcg = 88172645463325252u;
static inline double urand(void)
{
    lcg = lcg * 6364136223846793005u + 1442695040888963407u;
    return (double)(lcg >> 11) * (1.0 / 9007199254740992.0);
}

static inline void mat_mul(const double a[3][3], const double b[3][3], double c[3][3])
{
    int i, j, k;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            c[i][j] = 0.0;
            for (k = 0; k < 3; ++k) c[i][j] += a[i][k] * b[k][j];
        }
}

/* Passive elementary rotation about axis (0 x, 1 y, 2 z); anticlockwise
 * (Android) is its transpose, i.e. the rotation by -angle. */
static inline void elem(int axis, double deg, double r[3][3])
{
    const double c = cos(deg * PI / 180.0), s = sin(deg * PI / 180.0);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    memset(r, 0, 9 * sizeof(double));
    r[axis][axis] = 1.0;
    r[i][i] = c;
    r[j][j] = c;
    r[i][j] = s;
    r[j][i] = -s;
}

/* Table 1 composition of R for a frame. */
static inline void table1_rotation(ec_frame f, double roll, double pitch, double yaw,
                            double r[3][3])
{
    double a[3][3], b[3][3], c[3][3], t[3][3];
    if (f == EC_FRAME_NED) {
        elem(0, roll, a), elem(1, pitch, b), elem(2, yaw, c);
    } else if (f == EC_FRAME_ANDROID) {
        elem(0, -pitch, a), elem(1, -roll, b), elem(2, -yaw, c);
    } else {
        elem(1, roll, a), elem(0, pitch, b), elem(2, yaw, c);
    }
    mat_mul(a, b, t);
    mat_mul(t, c, r);
}


/* Geodesic angle between two rotation matrices, degrees, from the
 * Frobenius distance: |A - B|_F = 2 sqrt(2) sin(angle / 2). Unlike
 * acos((trace - 1) / 2) it keeps its precision for small angles. */
static inline double geodesic_deg(const double a[3][3], const double b[3][3])
{
    double f = 0.0, s;
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) f += (a[i][j] - b[i][j]) * (a[i][j] - b[i][j]);
    s = sqrt(f) / (2.0 * sqrt(2.0));
    return 2.0 * asin(s > 1.0 ? 1.0 : s) * 180.0 / PI;
}

/* |a - b| modulo 360, degrees. */
static inline double wrap_diff_deg(double a, double b)
{
    double d = fmod(fabs(a - b), 360.0);
    return d > 180.0 ? 360.0 - d : d;
}

#endif

/*
 * The small dense linear algebra the magnetic fits share: 3x3 symmetric
 * eigen-decomposition and solves, and Cholesky for the normal equations of
 * the geometric refinement and the uncertainty figures.
 */
#include "magcal_internal.h"

#include <math.h>
#include <string.h>

#include "mathf_inline.h"

/* ---- 3x3 symmetric helpers -------------------------------------------------- */

/* Eigen-decomposition a = V diag(d) V^T of a symmetric 3x3 (cyclic Jacobi). */
void ec_mc_sym3_eigen(const float a_in[9], float d[3], float v[9])
{
    float a[9];
    int sweep, p, q, k;
    memcpy(a, a_in, sizeof a);
    ec_i_eye3(v);
    for (sweep = 0; sweep < 12; ++sweep) {
        const float off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        if (off <= 1.0e-24f * (a[0] * a[0] + a[4] * a[4] + a[8] * a[8]) || off == 0.0f) break;
        for (p = 0; p < 2; ++p)
            for (q = p + 1; q < 3; ++q) {
                const float apq = a[3 * p + q];
                float theta, t, c, s;
                if (apq == 0.0f) continue;
                theta = (a[3 * q + q] - a[3 * p + p]) / (2.0f * apq);
                t = (theta >= 0.0f ? 1.0f : -1.0f) / (fabsf(theta) + sqrtf(theta * theta + 1.0f));
                c = 1.0f / sqrtf(t * t + 1.0f);
                s = t * c;
                for (k = 0; k < 3; ++k) { /* a <- J^T a J */
                    const float akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (k = 0; k < 3; ++k) {
                    const float apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
                for (k = 0; k < 3; ++k) {
                    const float vkp = v[3 * k + p], vkq = v[3 * k + q];
                    v[3 * k + p] = c * vkp - s * vkq;
                    v[3 * k + q] = s * vkp + c * vkq;
                }
            }
    }
    d[0] = a[0], d[1] = a[4], d[2] = a[8];
}

/* out = V diag(f(d)) V^T */
void ec_mc_sym3_compose(const float d[3], const float v[9], float out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            out[3 * i + j] = v[3 * i] * d[0] * v[3 * j] + v[3 * i + 1] * d[1] * v[3 * j + 1] +
                             v[3 * i + 2] * d[2] * v[3 * j + 2];
}

float ec_mc_det3(const float m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/* x = m^-1 y by Cramer's rule; 0 if singular. */
int ec_mc_solve3(const float m[9], const float y[3], float x[3])
{
    const float d = ec_mc_det3(m);
    float t[9];
    int c, k;
    if (!(fabsf(d) > 0.0f) || !isfinite(d)) return 0;
    for (c = 0; c < 3; ++c) {
        memcpy(t, m, sizeof t);
        for (k = 0; k < 3; ++k) t[3 * k + c] = y[k];
        x[c] = ec_mc_det3(t) / d;
    }
    return 1;
}

/* ---- Cholesky ------------------------------------------------------------- */

/* Cholesky factor m = L L^T in place (lower triangle); 0 if not positive definite. */
int ec_mc_cholesky_factor(float *m, int np)
{
    int i, j, k;
    for (j = 0; j < np; ++j) {
        float d = m[j * np + j];
        for (k = 0; k < j; ++k) d -= m[j * np + k] * m[j * np + k];
        if (!(d > 0.0f)) return 0;
        d = sqrtf(d);
        m[j * np + j] = d;
        for (i = j + 1; i < np; ++i) {
            float t = m[i * np + j];
            for (k = 0; k < j; ++k) t -= m[i * np + k] * m[j * np + k];
            m[i * np + j] = t / d;
        }
    }
    return 1;
}

/* Solve L L^T x = y with a factor from ec_mc_cholesky_factor (x may alias y). */
void ec_mc_cholesky_apply(const float *m, int np, const float *y, float *x)
{
    int i, k;
    for (i = 0; i < np; ++i) {
        float t = y[i];
        for (k = 0; k < i; ++k) t -= m[i * np + k] * x[k];
        x[i] = t / m[i * np + i];
    }
    for (i = np - 1; i >= 0; --i) {
        float t = x[i];
        for (k = i + 1; k < np; ++k) t -= m[k * np + i] * x[k];
        x[i] = t / m[i * np + i];
    }
}

/* Solve (m) x = y, m symmetric positive definite np x np, by Cholesky. */
int ec_mc_cholesky_solve(float *m, int np, const float *y, float *x)
{
    if (!ec_mc_cholesky_factor(m, np)) return 0;
    ec_mc_cholesky_apply(m, np, y, x);
    return 1;
}


int ec_mc_sym3_ratio_ok(const float a[9], float ratio)
{
    float d[3], v[9], lo, hi;
    int k;
    ec_mc_sym3_eigen(a, d, v);
    for (k = 0; k < 3; ++k)
        if (!(d[k] > 0.0f)) return 0; /* NaN fails too */
    lo = fminf(d[0], fminf(d[1], d[2])), hi = fmaxf(d[0], fmaxf(d[1], d[2]));
    return hi <= ratio * lo;
}

/*
 * The geometric residual of an ellipsoid fit, r_i = |L (p_i - c)| - 1, and
 * its Jacobian: the cost the 10-element fit uses to pick between its two
 * quadric scales (magcal_fit.c) and the normal equations of the
 * Levenberg-Marquardt refinement (magcal_refine.c, magcal_job.c). Below both
 * in the units' order, so neither depends on the other for it.
 */
#include "magcal_internal.h"

#include <math.h>
#include <string.h>

/* Parameters in scaled units: c (3), then L: 4 -> radius r (L = I / r);
 * 7 -> diagonal (3); 10 -> symmetric (6: 00 11 22 01 02 12). */
void ec_mc_params_to_l(int32_t model, const float *th, float l[9])
{
    memset(l, 0, 9 * sizeof(float));
    if (model == 4) {
        l[0] = l[4] = l[8] = 1.0f / th[3];
    } else {
        l[0] = th[3], l[4] = th[4], l[8] = th[5];
        if (model == 10) {
            l[1] = l[3] = th[6];
            l[2] = l[6] = th[7];
            l[5] = l[7] = th[8];
        }
    }
}

/* Over samples [i0, i1): adds sum r_i^2, r_i = |L (p_i - c)| - 1, into
 * *cost, and into the lower triangle of J^T J and J^T r when jtj is given. */
void ec_mc_lm_acc(int32_t model, const ec_magcal_sample_set *s, const float *th, size_t i0, size_t i1,
                  float *jtj, float *jtr, float *cost)
{
    const int np = ec_mc_n_params(model);
    const float k = 1.0f / s->scale;
    float l[9];
    size_t i;
    int a, b;
    ec_mc_params_to_l(model, th, l);
    for (i = i0; i < i1; ++i) {
        float p[3], d[3], u[3], rho, r, j[9];
        ec_mc_sample_pk(s, i, k, p);
        d[0] = p[0] - th[0], d[1] = p[1] - th[1], d[2] = p[2] - th[2];
        u[0] = l[0] * d[0] + l[1] * d[1] + l[2] * d[2];
        u[1] = l[3] * d[0] + l[4] * d[1] + l[5] * d[2];
        u[2] = l[6] * d[0] + l[7] * d[1] + l[8] * d[2];
        rho = sqrtf(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        r = rho - 1.0f;
        *cost += r * r;
        if (!jtj || !(rho > 0.0f)) continue;
        /* d rho / d c = -L u / rho (L symmetric) */
        for (a = 0; a < 3; ++a)
            j[a] = -(l[3 * a] * u[0] + l[3 * a + 1] * u[1] + l[3 * a + 2] * u[2]) / rho;
        if (model == 4) { /* u = d / r: d rho / d r = -rho / r */
            j[3] = -rho / th[3];
        } else { /* d rho / d L_jk = (u_j d_k + u_k d_j) / rho, halved on the diagonal */
            j[3] = u[0] * d[0] / rho, j[4] = u[1] * d[1] / rho, j[5] = u[2] * d[2] / rho;
            if (model == 10) {
                j[6] = (u[0] * d[1] + u[1] * d[0]) / rho;
                j[7] = (u[0] * d[2] + u[2] * d[0]) / rho;
                j[8] = (u[1] * d[2] + u[2] * d[1]) / rho;
            }
        }
        for (a = 0; a < np; ++a) {
            jtr[a] += j[a] * r;
            for (b = 0; b <= a; ++b) jtj[a * np + b] += j[a] * j[b];
        }
    }
}

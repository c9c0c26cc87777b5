/*
 * Geometric (Levenberg-Marquardt) refinement of an algebraic fit, and the
 * linearised uncertainty figures computed from the same Jacobian.
 */
#include "magcal_internal.h"

#include <math.h>
#include <string.h>

void ec_mc_lm_symmetrise(float *jtj, int np)
{
    int a, b;
    for (a = 0; a < np; ++a)
        for (b = a + 1; b < np; ++b) jtj[a * np + b] = jtj[b * np + a];
}

/* ec_mc_lm_acc over all samples, with J^T J complete when asked for. */
static float lm_cost(int32_t model, const ec_magcal_sample_set *s, const float *th, float *jtj,
                     float *jtr)
{
    const int np = ec_mc_n_params(model);
    float cost;
    if (jtj) {
        memset(jtj, 0, (size_t)(np * np) * sizeof(float));
        memset(jtr, 0, (size_t)np * sizeof(float));
    }
    cost = 0.0f;
    ec_mc_lm_acc(model, s, th, 0, s->n, jtj, jtr, &cost);
    if (jtj) ec_mc_lm_symmetrise(jtj, np);
    return cost;
}

/* Plausible next to the algebraic start: centre within half a radius, every
 * eigenvalue of L within 2x of the start's spectrum, L positive definite. */
int ec_mc_lm_plausible(int32_t model, const float *th0, const float *th)
{
    float l0[9], l1[9], d0[3], d1[3], v[9], dc;
    int k;
    ec_mc_params_to_l(model, th0, l0);
    ec_mc_params_to_l(model, th, l1);
    ec_mc_sym3_eigen(l0, d0, v);
    ec_mc_sym3_eigen(l1, d1, v);
    dc = sqrtf((th[0] - th0[0]) * (th[0] - th0[0]) + (th[1] - th0[1]) * (th[1] - th0[1]) +
               (th[2] - th0[2]) * (th[2] - th0[2]));
    if (!(dc <= 0.5f)) return 0;
    {
        float lo0 = d0[0], hi0 = d0[0], lo1 = d1[0], hi1 = d1[0];
        for (k = 1; k < 3; ++k) {
            lo0 = d0[k] < lo0 ? d0[k] : lo0, hi0 = d0[k] > hi0 ? d0[k] : hi0;
            lo1 = d1[k] < lo1 ? d1[k] : lo1, hi1 = d1[k] > hi1 ? d1[k] : hi1;
        }
        return lo1 > 0.5f * lo0 && hi1 < 2.0f * hi0 && lo1 > 0.0f;
    }
}

/* A fit as LM parameters in the scaled units of s: c = (V - centre) / scale,
 * L = W^-1 scale / B, so that |L (p - c)| = 1 on the fitted ellipsoid. */
void ec_mc_fit_to_params(const ec_magcal_result *fit, const ec_magcal_sample_set *s, float *th)
{
    float li[9];
    int k;
    th[0] = (fit->hard_iron_ut.x - s->centre[0]) / s->scale;
    th[1] = (fit->hard_iron_ut.y - s->centre[1]) / s->scale;
    th[2] = (fit->hard_iron_ut.z - s->centre[2]) / s->scale;
    for (k = 0; k < 9; ++k) li[k] = fit->inv_soft_iron.m[k / 3][k % 3] * s->scale / fit->field_ut;
    if (fit->model == 4) {
        th[3] = 1.0f / li[0];
    } else {
        th[3] = li[0], th[4] = li[4], th[5] = li[8];
        if (fit->model == 10) th[6] = li[1], th[7] = li[2], th[8] = li[5];
    }
}

/* The figures from a complete J^T J and cost on n samples of scale s. */
int ec_mc_uncertainty_finish(const ec_magcal_result *fit, float scale, size_t n,
                             const float *jtj, float cost, ec_magcal_figures *q)
{
    const int np = ec_mc_n_params(fit->model);
    float s2, var_c = 0.0f, var_l = 0.0f;
    int i, k;
    if ((int)n <= np) return 0;
    /* Residual variance, and the information counted as if at most
     * EC_MAGCAL_MAX_INDEPENDENT samples were independent (measured:
     * hemispheres at N = 1000 otherwise pass with 2-10 deg of heading error). */
    s2 = cost / (float)((int)n - np);
    if (n > EC_MAGCAL_MAX_INDEPENDENT) s2 *= (float)n / (float)EC_MAGCAL_MAX_INDEPENDENT;
    {
        float a[81];
        memcpy(a, jtj, (size_t)(np * np) * sizeof(float));
        if (!ec_mc_cholesky_factor(a, np)) return 0;
        for (i = 0; i < np; ++i) { /* diagonal of (J^T J)^-1, column by column */
            float e[9], x[9];
            for (k = 0; k < np; ++k) e[k] = k == i ? 1.0f : 0.0f;
            ec_mc_cholesky_apply(a, np, e, x);
            if (i < 3) var_c += s2 * x[i];
            else var_l += s2 * x[i];
        }
    }
    if (fit->model == 4) { /* the radius r: relative error var(r) / r^2 */
        const float r = fit->field_ut / fit->inv_soft_iron.m[0][0] / scale;
        var_l /= r * r;
    }
    q->hard_iron_sigma_ut = scale * sqrtf(var_c);
    q->soft_iron_sigma = sqrtf(var_l);
    {
        const float dv = q->hard_iron_sigma_ut / fit->fitted_field_ut;
        q->heading_sigma_deg = EC_I_RAD2DEG_F * sqrtf(dv * dv + var_l);
    }
    return isfinite(q->heading_sigma_deg);
}

/* Linearised covariance of the fit, cov = s2 (J^T J)^-1 with s2 the
 * residual variance, reduced to 1-sigma figures: V (uT), W^-1 (relative),
 * and the heading error they cause for a horizontal field (deg): a hard-iron
 * error dV turns a horizontal field B by up to dV / B, a relative soft-iron
 * error e by up to e. Returns 0 when J^T J is singular (undetermined). */
int ec_mc_fit_uncertainty(const ec_magcal_result *fit, const float *mag, size_t n,
                          ec_magcal_figures *q)
{
    ec_magcal_sample_set s;
    float th[9], jtj[81], jtr[9], cost;
    memset(&s, 0, sizeof s);
    s.b = mag;
    s.n = n;
    if ((int)n <= ec_mc_n_params(fit->model) || !ec_mc_normalise(&s)) return 0;
    ec_mc_fit_to_params(fit, &s, th);
    cost = lm_cost(fit->model, &s, th, jtj, jtr);
    return ec_mc_uncertainty_finish(fit, s.scale, n, jtj, cost, q);
}

ec_status ec_magcal_refine(const float *mag_ut, size_t n, float field_ut, ec_magcal_result *fit)
{
    ec_magcal_sample_set s;
    float th[9], th0[9], trial[9], jtj[81], a[81], jtr[9], step[9], cost, mu = 1.0e-3f;
    float l_scaled[9];
    int np, it, diagnostic;
    ec_status st;
    if (!fit) return EC_ERR_NULL;
    st = ec_mc_check_input(fit->model, mag_ut, n, field_ut, fit);
    if (st != EC_OK) return st;
    memset(&s, 0, sizeof s);
    s.b = mag_ut;
    s.n = n;
    if (!ec_mc_normalise(&s)) return EC_ERR_DEGENERATE;
    np = ec_mc_n_params(fit->model);
    ec_mc_fit_to_params(fit, &s, th);
    memcpy(th0, th, sizeof th);
    fit->refined = 0;
    /* On partial coverage the geometric cost has a valley toward the
     * collapse (huge offset, tiny W^-1); even bounded steps along it cost
     * heading accuracy (measured in bench/bench_calibrate.py), so refine
     * only near-complete spheres. */
    {
        const float cov = ec_mc_coverage_pct(fit, mag_ut, n);
        if (cov < EC_MAGCAL_REFINE_MIN_COVERAGE_PCT) return EC_OK;
        /* below EC_MAGCAL_REFINE_MIN_COVERAGE_10_PCT a 10-element
         * refinement is kept only when it shows a collapse (see magcal.h) */
        diagnostic = fit->model == EC_MAGCAL_MODEL_10 && cov < EC_MAGCAL_REFINE_MIN_COVERAGE_10_PCT;
    }
    cost = lm_cost(fit->model, &s, th, jtj, jtr);
    for (it = 0; it < 40; ++it) {
        float c1;
        int i;
        memcpy(a, jtj, sizeof a);
        for (i = 0; i < np; ++i) a[i * np + i] *= 1.0f + mu;
        for (i = 0; i < np; ++i) step[i] = -jtr[i];
        if (!ec_mc_cholesky_solve(a, np, step, step)) {
            mu *= 10.0f;
            if (mu > 1.0e6f) break;
            continue;
        }
        for (i = 0; i < np; ++i) trial[i] = th[i] + step[i];
        c1 = lm_cost(fit->model, &s, trial, NULL, NULL);
        if (c1 < cost && isfinite(c1)) {
            const float gain = cost - c1;
            memcpy(th, trial, sizeof th);
            cost = lm_cost(fit->model, &s, th, jtj, jtr);
            mu = mu * 0.3f > 1.0e-7f ? mu * 0.3f : 1.0e-7f;
            if (gain <= 1.0e-7f * cost + 1.0e-12f) break; /* converged */
        } else {
            mu *= 10.0f;
            if (mu > 1.0e6f) break;
        }
    }
    if (memcmp(th, th0, sizeof th) == 0 || !ec_mc_lm_plausible(fit->model, th0, th)) return EC_OK;
    ec_mc_params_to_l(fit->model, th, l_scaled);
    {
        const float det = ec_mc_det3(l_scaled);
        if (!(det > 0.0f) || !isfinite(det)) return EC_OK;
    }
    {
        ec_magcal_result refined;
        refined = *fit;
        if (!ec_mc_unscale(fit->model, &s, th, l_scaled, field_ut, &refined)) return EC_OK;
        refined.refined = 1;
        refined.fit_error_pct = ec_mc_fit_error_pct(&refined, mag_ut, n);
        if (diagnostic && !(ec_mc_coverage_pct(&refined, mag_ut, n) <
                            EC_MAGCAL_LIMITS_DEFAULT.min_coverage_pct[2]))
            return EC_OK; /* no collapse: the algebraic fit stands */
        *fit = refined;
    }
    return EC_OK;
}

ec_status ec_magcal_fit(ec_magcal_model model, const float *mag_ut, size_t n, float field_ut,
                        int refine, ec_magcal_result *out)
{
    ec_status st = ec_magcal_fit_algebraic(model, mag_ut, n, field_ut, out);
    if (st == EC_OK && refine) st = ec_magcal_refine(mag_ut, n, field_ut, out);
    return st;
}

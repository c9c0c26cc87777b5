/* What the magcal_*.c files and the accelerometer-aided fit (aided.c) share.
 * Internal: the names carry the ec_mc_ prefix and may change.
 *
 * ec_magcal_sample_set maps raw samples b_i to p_i = (T(b_i) - centre) / scale,
 * T the identity (has_cal = 0) or a calibration W^-1 (b - V).
 *
 * The units build on each other in one order, each calling only those
 * before it: magcal_linalg, magcal_residual, magcal_fit, magcal_coverage,
 * magcal_refine, magcal_quality, magcal_job; aided.c, accelcal.c and
 * online.c sit above them (tests/python/test_dag.py fails on a cycle). */
#ifndef ECOMPASS_MAGCAL_INTERNAL_H
#define ECOMPASS_MAGCAL_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "ecompass/magcal.h"
#include "mathf_inline.h"

#define QR_MAX 11 /* 10 monomials + 1 right-hand side */
/* Design rows folded at once (magcal_fit.c): a block costs one square root
 * and one division per column, so ~2 w / k a sample, and k floats of stack
 * per column. Measured (bench/bench_fit.py) at N = 300, 10 elements: k = 4
 * ..., 8 ..., 16 ... */
#ifndef EC_MC_FOLD_ROWS
#define EC_MC_FOLD_ROWS 8
#endif
/* The 7/10-element fits take the smallest singular vector of the quadric's
 * monomials under |x| = 1, and the answer depends on the scale of the
 * centred data: it weighs the constant term against the quadratic ones.
 * Measured on 40 seeded trials per cell (0.3 uT, |V| <= 500 uT; heading
 * RMS median, scale as a multiple of the RMS radius 1 / 0.5 / 0.25): 60 deg
 * cap N = 100 2.87 / 2.30 / 2.27 deg, N = 1000 1.86 / 0.48 / 0.44; vehicle
 * N = 1000 11.1 / 3.2 / 1.5; 90 deg cap and full sphere equal within 0.02.
 * So the monomials are formed of 4 p (a quarter of the RMS radius). */
#define EC_MC_QUADRIC_SCALE 4.0f
/* No one scale is best everywhere: at 1 uT of noise 10 p does better on
 * vehicle sets (tilt < 15 deg; N = 1000 11.1 -> 8.2 deg, N = 100 16.2 ->
 * 12.1) and worse on 60 deg caps (N = 1000 3.6 -> 4.4). So the
 * 10-element fit solves at both (one fold: scaling the monomials scales the
 * columns of the triangular factor) and keeps the ellipsoid that fits the
 * samples better geometrically, the lower sum of (|L (p - c)| - 1)^2; never
 * significantly worse than either in any cell of bench/bench_calibrate.py's
 * grid (docs/calibration.md). */
#define EC_MC_QUADRIC_SCALE_ALT 10.0f
/* The uncertainty figures count at most this many samples as independent:
 * the noise-induced bias of a fit on partial coverage does not shrink with
 * more samples, while (J^T J)^-1 would. */
#define EC_MAGCAL_MAX_INDEPENDENT 300u

/* ---- sample access (inline: it sits in every per-sample loop) ------------- */

/* t = T(b_i) */
static inline void ec_mc_sample_raw(const ec_magcal_sample_set *s, size_t i, float t[3])
{
    const float *b = s->b + 3 * i;
    if (s->has_cal) {
        const float x = b[0] - s->v[0], y = b[1] - s->v[1], z = b[2] - s->v[2];
        t[0] = s->wi[0] * x + s->wi[1] * y + s->wi[2] * z;
        t[1] = s->wi[3] * x + s->wi[4] * y + s->wi[5] * z;
        t[2] = s->wi[6] * x + s->wi[7] * y + s->wi[8] * z;
    } else {
        t[0] = b[0], t[1] = b[1], t[2] = b[2];
    }
}

/* p = (T(b_i) - centre) k, k = 1 / scale taken once a pass (times a power
 * of two: the same bits as scaling p after) */
static EC_I_ALWAYS_INLINE void ec_mc_sample_pk(const ec_magcal_sample_set *s, size_t i, float k,
                                               float p[3])
{
    float t[3];
    ec_mc_sample_raw(s, i, t);
    p[0] = (t[0] - s->centre[0]) * k;
    p[1] = (t[1] - s->centre[1]) * k;
    p[2] = (t[2] - s->centre[2]) * k;
}

/* p = (T(b_i) - centre) / scale */
static inline void ec_mc_sample_p(const ec_magcal_sample_set *s, size_t i, float p[3])
{
    ec_mc_sample_pk(s, i, 1.0f / s->scale, p);
}

/* out = W^-1 (b - V) of a calibration, for one sample. */
static inline void ec_mc_calibrate_one(const ec_magcal_result *c, const float b[3],
                                       float out[3])
{
    const float x = b[0] - c->hard_iron_ut.x, y = b[1] - c->hard_iron_ut.y,
                z = b[2] - c->hard_iron_ut.z;
    int k;
    for (k = 0; k < 3; ++k)
        out[k] = c->inv_soft_iron.m[k][0] * x + c->inv_soft_iron.m[k][1] * y +
                 c->inv_soft_iron.m[k][2] * z;
}

/* floor(f) clamped to [0, n - 1]; clamped before the cast, since casting a
 * NaN or an out-of-range float to int is undefined (NaN goes to 0). */
static inline int ec_mc_bin(float f, int n)
{
    if (!(f >= 1.0f)) return 0;
    if (f >= (float)(n - 1)) return n - 1;
    return (int)f;
}

/* Equal-area region of a direction among nb x ns: nb bands of equal height
 * in z (equal area, Archimedes) times ns equal sectors in azimuth. uz is
 * z / |d|; (x, y) give the azimuth. */
static inline int ec_mc_region(float uz, float y, float x, int nb, int ns)
{
    return ns * ec_mc_bin((uz + 1.0f) * 0.5f * (float)nb, nb) +
           ec_mc_bin((ec_i_atan2_deg(y, x) + 180.0f) * ((float)ns / 360.0f), ns);
}

/* Columns of the algebraic fit's design matrix, right-hand side included. */
static inline int ec_mc_qr_width(int32_t model) { return model == 4 ? 5 : model == 7 ? 7 : 10; }

/* LM parameters: c (3), then L: 4 -> radius (1); 7 -> diagonal (3);
 * 10 -> symmetric (6). */
static inline int ec_mc_n_params(int32_t model) { return model == 4 ? 4 : model == 7 ? 6 : 9; }
/* The index of a model (4, 7, 10) in the limits' per-model arrays: 0, 1, 2. */
static inline int ec_mc_model_index(int32_t model) { return model == 4 ? 0 : model == 7 ? 1 : 2; }

/* ---- magcal_job.c --------------------------------------------------------------- */

/* The job's stages (ec_magcal_job.phase), in the order they run: mean,
 * radius, fold, the two quadric solves, the pick between them, fit error,
 * coverage, the uncertainty, then the reported-only field spread and
 * wobble (from J_DEV on the job is decidable). */
enum {
    J_MEAN, J_R2, J_FOLD, J_SOLVE, J_SOLVE_ALT, J_PICK, J_ERR, J_COVER, J_UNC, J_UNCFIN,
    J_DEV, J_WMEAN, J_WR2, J_WFOLD, J_WSOLVE, J_DONE
};

/* ---- magcal_linalg.c ---------------------------------------------------------- */

void ec_mc_sym3_eigen(const float a_in[9], float d[3], float v[9]);
/* 1 when the symmetric a is positive definite with its largest eigenvalue
 * at most ratio x its smallest (a NaN fails): the soft-iron and the
 * accelerometer gain plausibility tests. */
int ec_mc_sym3_ratio_ok(const float a[9], float ratio);
void ec_mc_sym3_compose(const float d[3], const float v[9], float out[9]);
float ec_mc_det3(const float m[9]);
int ec_mc_solve3(const float m[9], const float y[3], float x[3]);
int ec_mc_cholesky_factor(float *m, int np);
void ec_mc_cholesky_apply(const float *m, int np, const float *y, float *x);
int ec_mc_cholesky_solve(float *m, int np, const float *y, float *x);

/* ---- magcal_fit.c ------------------------------------------------------------- */

void ec_mc_qr_init(ec_magcal_qr_state *q, int w);
void ec_mc_acc_sum(const ec_magcal_sample_set *s, size_t i0, size_t i1, float sum[3]);
void ec_mc_acc_r2(const ec_magcal_sample_set *s, size_t i0, size_t i1, float *r2);
void ec_mc_set_centre(ec_magcal_sample_set *s, const float sum[3]);
int ec_mc_set_scale(ec_magcal_sample_set *s, float r2);
int ec_mc_normalise(ec_magcal_sample_set *s);
void ec_mc_fold_range(int32_t model, const ec_magcal_sample_set *s, ec_magcal_qr_state *q, size_t i0,
                      size_t i1);
int ec_mc_solve_scaled(int32_t model, const ec_magcal_qr_state *q, float c[3], float l[9]);
/* The quadric from a factor of monomials formed of qs p; ec_mc_qr_rescale
 * turns a factor of qs p into one of t qs p, in place. */
int ec_mc_solve_scaled_at(int32_t model, const ec_magcal_qr_state *q, float qs, float c[3],
                          float l[9]);
void ec_mc_qr_rescale(int32_t model, ec_magcal_qr_state *q, float t);
/* Add sum (|L (p_i - c)| - 1)^2 over [i0, i1) into *cost_a and *cost_b for
 * two quadrics (L symmetric; a NULL cost is skipped), in one pass. */
void ec_mc_acc_geo_costs(const ec_magcal_sample_set *s, const float ca[3], const float la[9],
                         float *cost_a, const float cb[3], const float lb[9], float *cost_b,
                         size_t i0, size_t i1);
/* Which of two solved quadrics to keep: 0 (a), 1 (b) or -1 (neither solved). */
int ec_mc_pick_quadric(int ok_a, float cost_a, int ok_b, float cost_b);
int ec_mc_fit_scaled(int32_t model, const ec_magcal_sample_set *s, float c[3], float l[9]);
/* 1 when V, W^-1 and B came out finite (an extreme sample's scale can
 * carry a finite scaled fit past float range: then no calibration). */
int ec_mc_unscale(int32_t model, const ec_magcal_sample_set *s, const float c[3], const float l[9],
                  float field_ut, ec_magcal_result *out);
void ec_mc_fit_to_samples(const ec_magcal_result *fit, const float *mag, size_t n,
                          ec_magcal_sample_set *s);
void ec_mc_acc_fit_error(const ec_magcal_result *fit, const float *mag, size_t i0, size_t i1,
                         float *sum);
float ec_mc_fit_error_pct(const ec_magcal_result *fit, const float *mag, size_t n);
ec_status ec_mc_check_input(int32_t model, const float *mag, size_t n, float field_ut,
                            const void *out);

/* ---- magcal_residual.c -------------------------------------------------------- */

void ec_mc_params_to_l(int32_t model, const float *th, float l[9]);
void ec_mc_lm_acc(int32_t model, const ec_magcal_sample_set *s, const float *th, size_t i0,
                  size_t i1, float *jtj, float *jtr, float *cost);

/* ---- magcal_refine.c ---------------------------------------------------------- */

void ec_mc_lm_symmetrise(float *jtj, int np);
int ec_mc_lm_plausible(int32_t model, const float *th0, const float *th);
void ec_mc_fit_to_params(const ec_magcal_result *fit, const ec_magcal_sample_set *s, float *th);
int ec_mc_uncertainty_finish(const ec_magcal_result *fit, float scale, size_t n,
                             const float *jtj, float cost, ec_magcal_figures *q);
int ec_mc_fit_uncertainty(const ec_magcal_result *fit, const float *mag, size_t n,
                          ec_magcal_figures *q);

/* ---- magcal_coverage.c -------------------------------------------------------- */

int ec_mc_acc_cover(const ec_magcal_sample_set *s, size_t i0, size_t i1, uint32_t occupied[4],
                    float *sum);
float ec_mc_count_regions(const uint32_t occupied[4]);
float ec_mc_coverage_pct(const ec_magcal_result *fit, const float *mag, size_t n);

/* ---- magcal_quality.c --------------------------------------------------------- */

void ec_mc_acc_dev2(const ec_magcal_sample_set *s, size_t i0, size_t i1, float mean, float *dev2);
float ec_mc_wobble_pct(const ec_magcal_sample_set *s, const float c[3], float field_ut);

#endif

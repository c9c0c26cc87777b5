/* Accelerometer-aided calibration; see ecompass/aided.h. */
#include "ecompass/aided.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "aided_internal.h"
#include "magcal_internal.h"
#include "mathf_inline.h"

#define AIDED_MAX_PARAMS EC_AIDED_MAX_PARAMS

/* |v| into *norm; 1 if it is finite and nonzero (a direction exists).
 * A huge finite v whose square overflows counts as unusable. */
static int usable_norm(const float v[3], float *norm)
{
    *norm = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return *norm > 0.0f && *norm <= FLT_MAX;
}

/* A sample the dip terms may use: flagged static with a usable accelerometer. */
static int usable_static(const uint8_t *st, const float *accel, size_t i, float *na)
{
    *na = 0.0f;
    return (!st || st[i]) && usable_norm(accel + 3 * i, na);
}

ec_status ec_aided_static_detect(const float *a, size_t n, float tol_g, uint32_t hw,
                                 float max_std, uint8_t *st)
{
    size_t i, j;
    if (!a || !st) return EC_ERR_NULL;
    if (!(tol_g > 0.0f)) tol_g = EC_AIDED_STATIC_TOL_G;
    if (!(max_std > 0.0f)) max_std = EC_AIDED_STATIC_MAX_STD_G;
    for (i = 0; i < n; ++i) {
        const size_t lo = i >= hw ? i - hw : 0, hi = i + hw < n ? i + hw : n - 1;
        float mean[3] = {0.0f, 0.0f, 0.0f}, var = 0.0f;
        int ok = 1;
        for (j = lo; j <= hi; ++j) {
            const float *v = a + 3 * j;
            float m;
            /* a NaN, infinite or overflowing row is never static, whatever tol_g */
            if (!usable_norm(v, &m) || !(fabsf(m - 1.0f) <= tol_g)) ok = 0;
            mean[0] += v[0], mean[1] += v[1], mean[2] += v[2];
        }
        for (j = 0; j < 3; ++j) mean[j] /= (float)(hi - lo + 1);
        for (j = lo; j <= hi && ok; ++j) {
            const float *v = a + 3 * j;
            var += (v[0] - mean[0]) * (v[0] - mean[0]) + (v[1] - mean[1]) * (v[1] - mean[1]) +
                   (v[2] - mean[2]) * (v[2] - mean[2]);
        }
        st[i] = (uint8_t)(ok && sqrtf(var / (float)(hi - lo + 1)) <= max_std);
    }
    return EC_OK;
}

/* Rotation matrix of the rotation vector w (Rodrigues). */
static void rodrigues(const float w[3], float q[9])
{
    const float t = sqrtf(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    float s, c, k[3];
    int i, j;
    if (t < 1.0e-12f) {
        ec_i_eye3(q);
        q[1] = -w[2], q[2] = w[1], q[3] = w[2], q[5] = -w[0], q[6] = -w[1], q[7] = w[0];
        return;
    }
    ec_i_sincos_deg(t * EC_I_RAD2DEG_F, &s, &c);
    for (i = 0; i < 3; ++i) k[i] = w[i] / t;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) q[3 * i + j] = (1.0f - c) * k[i] * k[j] + (i == j ? c : 0.0f);
    q[1] -= s * k[2], q[2] += s * k[1], q[3] += s * k[2];
    q[5] -= s * k[0], q[6] -= s * k[1], q[7] += s * k[0];
}


typedef ec_aided_problem aided_problem;

/* The accelerometer row i for the dip terms into a, |a| into na; 1 when the
 * sample is static and its accelerometer usable. */
static int static_acc(const aided_problem *P, size_t i, float a[3], float *na)
{
    if (P->accel_q) { /* unit vectors x 32767; zero: not static */
        const int16_t *q = P->accel_q + 3 * i;
        int k;
        for (k = 0; k < 3; ++k) a[k] = (float)q[k] * (1.0f / 32767.0f);
        return usable_norm(a, na);
    }
    a[0] = P->accel[3 * i], a[1] = P->accel[3 * i + 1], a[2] = P->accel[3 * i + 2];
    return usable_static(P->st, P->accel, i, na);
}

/* One pass of the dip figures over samples [i0, i1) under cal (NULL: raw)
 * and q (NULL: identity): pass 0 sums the dip into *sum and counts *m,
 * pass 1 sums (dip - mean)^2 into *sum. n_usable (may be NULL) counts the
 * usable static samples, whatever the calibration makes of them. */
static void dip_range(const aided_problem *P, const ec_magcal_result *cal, const float *q,
                      size_t i0, size_t i1, int pass, float mean, float *sum, uint32_t *m,
                      size_t *n_usable)
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        const float *b = P->s.b + 3 * i;
        float t[3], u[3], a[3], d, na, nb;
        int k;
        if (!static_acc(P, i, a, &na)) continue;
        if (n_usable) ++*n_usable;
        if (cal) ec_mc_calibrate_one(cal, b, t);
        else for (k = 0; k < 3; ++k) t[k] = b[k];
        for (k = 0; k < 3; ++k) u[k] = q ? q[3 * k] * t[0] + q[3 * k + 1] * t[1] + q[3 * k + 2] * t[2] : t[k];
        if (!usable_norm(u, &nb)) continue;
        /* unit vectors first: na * nb may overflow where each is finite */
        d = (a[0] / na) * (u[0] / nb) + (a[1] / na) * (u[1] / nb) + (a[2] / na) * (u[2] / nb);
        d = ec_i_asin_deg(d > 1.0f ? 1.0f : d < -1.0f ? -1.0f : d);
        if (pass == 0) *sum += d, ++*m;
        else *sum += (d - mean) * (d - mean);
    }
}

static ec_status dip_finish(float sum, float dev, uint32_t m, ec_aided_dip *out)
{
    out->n_static = m;
    out->dip_deg = m ? sum / (float)m : NAN;
    out->dip_std_deg = m ? sqrtf(dev / (float)m) : NAN;
    return m ? EC_OK : EC_ERR_TOO_FEW;
}

ec_status ec_aided_dip_figures(const float *a, const float *b, const uint8_t *st, size_t n,
                               const ec_magcal_result *cal, const float q[9], ec_aided_dip *out)
{
    aided_problem P;
    float sum = 0.0f, dev = 0.0f;
    uint32_t m = 0;
    if (!a || !b || !out) return EC_ERR_NULL;
    memset(&P, 0, sizeof P);
    P.accel = a, P.st = st, P.s.b = b, P.s.n = n;
    dip_range(&P, cal, q, 0, n, 0, 0.0f, &sum, &m, NULL);
    dip_range(&P, cal, q, 0, n, 1, m ? sum / (float)m : 0.0f, &dev, &m, NULL);
    return dip_finish(sum, dev, m, out);
}

const ec_aided_bounds EC_AIDED_BOUNDS_DEFAULT = EC_AIDED_BOUNDS_INIT;

float ec_aided_dip_bound_deg(float noise, float gravity, const ec_aided_bounds *b)
{
    float bound;
    if (!b) b = &EC_AIDED_BOUNDS_DEFAULT;
    bound = b->max_dip_std_deg;
    /* written as "within range", so a NaN noise or gravity adds nothing */
    if (noise >= 0.0f && noise <= FLT_MAX && gravity > 0.0f && gravity <= FLT_MAX) {
        const float from_noise = b->dip_noise_factor * EC_I_RAD2DEG_F * (noise / gravity);
        if (from_noise > bound) bound = from_noise;
    }
    return bound;
}

uint32_t ec_aided_reasons(int32_t model, const ec_aided_result *a, const ec_magcal_figures *q,
                          size_t n, float noise, float gravity, const ec_magcal_limits *lim,
                          const ec_aided_bounds *b)
{
    uint32_t why;
    float sigma, dip_std;
    if (!a || !q) return EC_MAGCAL_FIT_FAILED;
    if (!lim) lim = &EC_MAGCAL_LIMITS_DEFAULT;
    if (!b) b = &EC_AIDED_BOUNDS_DEFAULT;
    why = ec_magcal_reasons(&a->fit, q, n, lim) & ~(uint32_t)EC_MAGCAL_UNCERTAIN;
    if (a->fit.model == EC_MAGCAL_MODEL_10) why &= ~(uint32_t)EC_MAGCAL_LOW_COVERAGE;
    sigma = a->heading_sigma_deg;
    if (!(sigma <= lim->max_heading_sigma_deg &&
          (q->coverage_pct >= b->low_coverage_pct || sigma <= b->low_coverage_sigma_deg)))
        why |= EC_MAGCAL_UNCERTAIN;
    dip_std = a->dip.dip_std_deg;
    if (!(dip_std <= a->raw_dip.dip_std_deg + b->max_dip_increase_deg))
        why |= EC_AIDED_DIP_SPREAD_INCREASED;
    if (!(dip_std <= ec_aided_dip_bound_deg(noise, gravity, b))) why |= EC_AIDED_DIP_SPREAD_TOO_HIGH;
    if (a->fit.model != model) why |= EC_MAGCAL_FIT_FAILED;
    return why;
}

const char *ec_aided_reason_str(uint32_t bit)
{
    switch (bit) {
    case EC_AIDED_DIP_SPREAD_TOO_HIGH: return "dip_spread_too_high";
    case EC_AIDED_DIP_SPREAD_INCREASED: return "dip_spread_increased";
    default: return ec_magcal_reason_str(bit);
    }
}

typedef struct {
    float th[AIDED_MAX_PARAMS], l[9], q[9];
} aided_point;

static void point_at(const aided_problem *P, const float *th, aided_point *x)
{
    memcpy(x->th, th, (size_t)P->np * sizeof(float));
    ec_mc_params_to_l(P->model, th, x->l);
    if (P->rot) rodrigues(th + P->np - 3, x->q);
    else ec_i_eye3(x->q);
}

/* What a sample's residuals and Jacobian rows share: d = p - c, u = L d,
 * rho = |u| (computed once per sample by residuals()). */
typedef struct {
    float d[3], u[3], rho;
} aided_geom;

/* The two residuals of a sample (scaled p, accelerometer a, |a|) at x; r2
 * only for static samples; g gets what the Jacobian rows reuse. */
static int residuals(const aided_problem *P, const aided_point *x, const float p[3],
                     const float *a, float na, int is_static, float r[2], aided_geom *g)
{
    const float *th = x->th, *l = x->l, *q = x->q;
    float *d = g->d, *u = g->u, rho, v[3];
    int k;
    for (k = 0; k < 3; ++k) d[k] = p[k] - th[k];
    for (k = 0; k < 3; ++k) u[k] = l[3 * k] * d[0] + l[3 * k + 1] * d[1] + l[3 * k + 2] * d[2];
    rho = g->rho = sqrtf(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    r[0] = P->w1 * (rho - 1.0f);
    if (!is_static) return 1;
    for (k = 0; k < 3; ++k) v[k] = (q[3 * k] * u[0] + q[3 * k + 1] * u[1] + q[3 * k + 2] * u[2]) / rho;
    r[1] = P->w2 * ((a[0] * v[0] + a[1] * v[1] + a[2] * v[2]) / na - th[3 + P->nl]);
    return 2;
}

/* The analytic Jacobian rows of a sample's residuals at x (m = 1 or 2
 * rows of P->np). With u = L d, d = p - c, rho = |u|, u^ = u / rho,
 * y = Q u^, a^ = a / |a|, f = a^.y:
 *   d rho / dc = -L u^,  d f / dc = -L h,  h = (Q^T a^ - f u^) / rho
 *   d rho / dL_jk = u^_j d_k + u^_k d_j (halved on the diagonal), d f / dL_jk alike with h
 *   (model 4, L = I / s: d rho / ds = -rho / s, d f / ds = 0: the dip has no scale)
 *   d f / dk = -1,  d f / dw = J_l(w)^T (y x a^)  (J_l: SO(3)'s left Jacobian)
 * each times its weight. */
static void jacobian_rows(const aided_problem *P, const aided_point *x, const aided_geom *gm,
                          const float *acc, float na, int m, float j[2][AIDED_MAX_PARAMS])
{
    const float *th = x->th, *l = x->l, *q = x->q, *d = gm->d, *u = gm->u, rho = gm->rho;
    float uh[3], h[3], g[3], y[3], f = 0.0f;
    int k, a;
    for (a = 0; a < P->np; ++a) j[0][a] = j[1][a] = 0.0f;
    if (!(rho > 0.0f)) return;
    for (k = 0; k < 3; ++k) uh[k] = u[k] / rho;
    for (k = 0; k < 3; ++k) /* rho: centre */
        j[0][k] = -P->w1 * (l[3 * k] * uh[0] + l[3 * k + 1] * uh[1] + l[3 * k + 2] * uh[2]);
    if (P->model == 4) {
        j[0][3] = -P->w1 * rho / th[3];
    } else {
        j[0][3] = P->w1 * uh[0] * d[0], j[0][4] = P->w1 * uh[1] * d[1], j[0][5] = P->w1 * uh[2] * d[2];
        if (P->model == 10) {
            j[0][6] = P->w1 * (uh[0] * d[1] + uh[1] * d[0]);
            j[0][7] = P->w1 * (uh[0] * d[2] + uh[2] * d[0]);
            j[0][8] = P->w1 * (uh[1] * d[2] + uh[2] * d[1]);
        }
    }
    if (m < 2) return;
    for (k = 0; k < 3; ++k) y[k] = q[3 * k] * uh[0] + q[3 * k + 1] * uh[1] + q[3 * k + 2] * uh[2];
    for (k = 0; k < 3; ++k) g[k] = (q[k] * acc[0] + q[3 + k] * acc[1] + q[6 + k] * acc[2]) / na;
    for (k = 0; k < 3; ++k) f += g[k] * uh[k];
    for (k = 0; k < 3; ++k) h[k] = (g[k] - f * uh[k]) / rho;
    for (k = 0; k < 3; ++k)
        j[1][k] = -P->w2 * (l[3 * k] * h[0] + l[3 * k + 1] * h[1] + l[3 * k + 2] * h[2]);
    if (P->model != 4) {
        j[1][3] = P->w2 * h[0] * d[0], j[1][4] = P->w2 * h[1] * d[1], j[1][5] = P->w2 * h[2] * d[2];
        if (P->model == 10) {
            j[1][6] = P->w2 * (h[0] * d[1] + h[1] * d[0]);
            j[1][7] = P->w2 * (h[0] * d[2] + h[2] * d[0]);
            j[1][8] = P->w2 * (h[1] * d[2] + h[2] * d[1]);
        }
    }
    j[1][3 + P->nl] = -P->w2;
    if (P->rot) {
        const float *w = th + P->np - 3;
        const float t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        float e[3], ah[3], jl[9], wx[9], wx2[9], c1, c2;
        int r, c;
        for (k = 0; k < 3; ++k) ah[k] = acc[k] / na;
        e[0] = y[1] * ah[2] - y[2] * ah[1]; /* y x a^ */
        e[1] = y[2] * ah[0] - y[0] * ah[2];
        e[2] = y[0] * ah[1] - y[1] * ah[0];
        /* J_l = I + c1 [w]x + c2 [w]x^2; series below 1e-4 rad^2 */
        if (t2 < 1.0e-4f) {
            c1 = 0.5f - t2 / 24.0f, c2 = 1.0f / 6.0f - t2 / 120.0f;
        } else {
            const float t = sqrtf(t2);
            float sn, cs;
            ec_i_sincos_deg(t * EC_I_RAD2DEG_F, &sn, &cs);
            c1 = (1.0f - cs) / t2, c2 = (t - sn) / (t2 * t);
        }
        wx[0] = 0.0f, wx[1] = -w[2], wx[2] = w[1];
        wx[3] = w[2], wx[4] = 0.0f, wx[5] = -w[0];
        wx[6] = -w[1], wx[7] = w[0], wx[8] = 0.0f;
        for (r = 0; r < 3; ++r)
            for (c = 0; c < 3; ++c)
                wx2[3 * r + c] = wx[3 * r] * wx[c] + wx[3 * r + 1] * wx[3 + c] + wx[3 * r + 2] * wx[6 + c];
        ec_i_eye3(jl);
        for (k = 0; k < 9; ++k) jl[k] = jl[k] + c1 * wx[k] + c2 * wx2[k];
        for (c = 0; c < 3; ++c) /* J_l^T e */
            j[1][P->np - 3 + c] = P->w2 * (jl[c] * e[0] + jl[3 + c] * e[1] + jl[6 + c] * e[2]);
    }
}

/* The same rows by central differences (the check of jacobian_rows; the
 * points are rebuilt per sample so that the fit's stack holds none). */
static void fd_rows(const aided_problem *P, const float *th, const float p[3], const float *acc,
                    float na, int is_static, int m, float j[2][AIDED_MAX_PARAMS])
{
    const float h = 1.0e-3f;
    int a, b;
    for (a = 0; a < P->np; ++a) {
        float tp[AIDED_MAX_PARAMS], rp[2], rm[2];
        aided_point x;
        aided_geom g;
        memcpy(tp, th, (size_t)P->np * sizeof(float));
        tp[a] = th[a] + h;
        point_at(P, tp, &x);
        residuals(P, &x, p, acc, na, is_static, rp, &g);
        tp[a] = th[a] - h;
        point_at(P, tp, &x);
        residuals(P, &x, p, acc, na, is_static, rm, &g);
        for (b = 0; b < m; ++b) j[b][a] = (rp[b] - rm[b]) / (2.0f * h);
    }
}
/* J^T J's lower triangle and J^T r += a sample's m rows, both in one pass
 * over the triangle; row 0 (the field magnitude) is zero beyond the centre
 * and L (its first n0 entries): the k and rotation rows take row 1 alone. */
static inline void accumulate(float *jtj, float *jtr, float j[2][AIDED_MAX_PARAMS],
                              const float r[2], int m, const int np, const int n0)
{
    int a, c;
    if (m < 2) {
        for (a = 0; a < n0; ++a) {
            float *row = jtj + a * np;
            jtr[a] += j[0][a] * r[0];
            for (c = 0; c <= a; ++c) row[c] += j[0][a] * j[0][c];
        }
        return;
    }
    for (a = 0; a < np; ++a) {
        const float j0 = j[0][a], j1 = j[1][a];
        float *row = jtj + a * np;
        if (a < n0) {
            jtr[a] += j0 * r[0] + j1 * r[1];
            for (c = 0; c <= a; ++c) row[c] += j0 * j[0][c] + j1 * j[1][c];
        } else {
            jtr[a] += j1 * r[1];
            for (c = 0; c <= a; ++c) row[c] += j1 * j[1][c];
        }
    }
}

/* Cost (and with jtj, J^T J's lower triangle and J^T r: analytic, or by
 * central differences with P->fd) over samples [i0, i1) at x, added into
 * *cost, and per residual kind into sq[] and cnt[]. */
static void cost_range(const aided_problem *P, const aided_point *x, size_t i0, size_t i1,
                       float *cost, float sq[2], uint32_t cnt[2], float *jtj, float *jtr)
{
    size_t i;
    int a;
    for (i = i0; i < i1; ++i) {
        float r[2], j[2][AIDED_MAX_PARAMS], p[3], acc[3], na = 0.0f;
        const int is_static = static_acc(P, i, acc, &na);
        aided_geom g;
        int m;
        ec_mc_sample_p(&P->s, i, p);
        m = residuals(P, x, p, acc, na, is_static, r, &g);
        for (a = 0; a < m; ++a) {
            *cost += r[a] * r[a];
            sq[a] += r[a] * r[a];
            cnt[a]++;
        }
        if (!jtj) continue;
        if (P->fd) fd_rows(P, x->th, p, acc, na, is_static, m, j);
        else jacobian_rows(P, x, &g, acc, na, m, j);
        /* a constant np lets the compiler unroll the triangle */
        switch (P->np) {
        case 10: accumulate(jtj, jtr, j, r, m, 10, 9); break;
        case 13: accumulate(jtj, jtr, j, r, m, 13, 9); break;
        default: accumulate(jtj, jtr, j, r, m, P->np, 3 + P->nl); break;
        }
    }
}

/* The problem of fitting model to the samples (not yet normalised). */
static void problem_init(aided_problem *P, ec_magcal_model model, const float *mag,
                         const float *accel, const uint8_t *st, const int16_t *accel_q,
                         size_t n, int fit_rotation)
{
    memset(P, 0, sizeof *P);
    P->model = (int32_t)model, P->rot = fit_rotation != 0;
    P->nl = ec_mc_n_params((int32_t)model) - 3;
    P->np = 3 + P->nl + 1 + (P->rot ? 3 : 0);
    P->accel = accel, P->st = st, P->accel_q = accel_q;
    P->s.b = mag, P->s.n = n;
    P->w1 = P->w2 = 1.0f;
}

ec_status ec_aided_i_jacobian_check(ec_magcal_model model, const float *mag, const float *accel,
                                    const uint8_t *st, size_t n, int fit_rotation,
                                    const float *th, float *max_rel_err)
{
    aided_problem P;
    aided_point x;
    float ja[AIDED_MAX_PARAMS * AIDED_MAX_PARAMS], ra[AIDED_MAX_PARAMS];
    float jf[AIDED_MAX_PARAMS * AIDED_MAX_PARAMS], rf[AIDED_MAX_PARAMS], err = 0.0f, cost = 0.0f;
    float sq[2] = {0.0f, 0.0f};
    uint32_t cnt[2] = {0u, 0u};
    int a, b;
    if (!mag || !accel || !st || !th || !max_rel_err) return EC_ERR_NULL;
    if (model != 4 && model != 7 && model != 10) return EC_ERR_MODEL;
    problem_init(&P, model, mag, accel, st, NULL, n, fit_rotation);
    if (!ec_mc_normalise(&P.s)) return EC_ERR_DEGENERATE;
    point_at(&P, th, &x);
    memset(ja, 0, sizeof ja), memset(ra, 0, sizeof ra), memset(jf, 0, sizeof jf), memset(rf, 0, sizeof rf);
    cost_range(&P, &x, 0, n, &cost, sq, cnt, ja, ra);
    ec_mc_lm_symmetrise(ja, P.np);
    P.fd = 1;
    {
        float c2 = 0.0f;
        cost_range(&P, &x, 0, n, &c2, sq, cnt, jf, rf);
    }
    ec_mc_lm_symmetrise(jf, P.np);
    /* each entry on the scale of its own parameters: sqrt(F_aa F_bb) for
     * J^T J, sqrt(F_aa cost) for J^T r, so no small block hides */
    for (a = 0; a < P.np; ++a) {
        for (b = 0; b < P.np; ++b) {
            const float scale = sqrtf(jf[a * P.np + a] * jf[b * P.np + b]);
            const float e = fabsf(ja[a * P.np + b] - jf[a * P.np + b]) / scale;
            err = e > err || !(scale > 0.0f) ? e : err;
        }
        {
            const float e = fabsf(ra[a] - rf[a]) / sqrtf(jf[a * P.np + a] * cost);
            err = e > err ? e : err;
        }
    }
    *max_rel_err = err;
    return EC_OK;
}

/* ---- the fit as a job in bounded slices -------------------------------------- */

enum {
    A_DIPR, A_DIP0, A_MEAN, A_R2, A_RMS, A_JTJ, A_SOLVE, A_TRIAL, A_CHECK, A_FERR, A_DIP1, A_COV, A_DONE
};

static void job_done(ec_aided_job *j, ec_status st)
{
    j->status = st;
    j->phase = A_DONE;
}

/* Fall back to the algebraic start (aided = 0); a sphere start that fell
 * back says what it is. */
static void job_fall_back(ec_aided_job *j)
{
    j->out.fit = j->alg, j->out.dip = j->alg_dip;
    j->out.rotation_deg = 0.0f, j->out.aided = 0, j->out.heading_sigma_deg = INFINITY;
    ec_i_eye3(j->out.accel_to_mag_rotation);
    if (j->sphere_start) j->out.fit.model = EC_MAGCAL_MODEL_4;
    job_done(j, EC_OK);
}

/* Advance a pass over [next, next + budget); 1 when it ended (next back to 0). */
static int job_pass(ec_aided_job *j, size_t budget, size_t *i0, size_t *i1)
{
    const size_t n = j->p.s.n;
    *i0 = j->next;
    *i1 = n - j->next < budget ? n : j->next + budget;
    j->next = *i1;
    if (j->next < n) return 0;
    j->next = 0;
    return 1;
}

/* Start a cost pass, with J^T J and J^T r into jtj / jtr (NULL: none). */
static void cost_begin(ec_aided_job *j, float *jtj, float *jtr)
{
    j->acc = 0.0f, j->sq[0] = j->sq[1] = 0.0f, j->cnt[0] = j->cnt[1] = 0u;
    if (jtj) {
        memset(jtj, 0, sizeof j->jtj);
        memset(jtr, 0, sizeof j->jtr);
    }
}

/* A_DIPR, A_DIP0 and A_DIP1: the dip figures of cal (rotated by q, NULL: none)
 * into j->out.dip, in two passes of `visits` samples a step: the mean,
 * then the spread about it (j->sum[0..1], j->dip_m and j->pass start at 0).
 * n_usable (may be NULL) counts the usable static samples on the first
 * pass. 1 when both passes are done, dip_finish's status in *st. */
static int job_dip(ec_aided_job *j, const ec_magcal_result *cal, const float *q, size_t visits,
                   size_t *n_usable, ec_status *st)
{
    size_t a, b;
    const int end = job_pass(j, visits, &a, &b);
    if (j->pass == 0) {
        dip_range(&j->p, cal, q, a, b, 0, 0.0f, &j->sum[0], &j->dip_m, n_usable);
        if (end) j->pass = 1, j->sum[1] = 0.0f, j->sum[2] = j->dip_m ? j->sum[0] / (float)j->dip_m : 0.0f;
        return 0;
    }
    dip_range(&j->p, cal, q, a, b, 1, j->sum[2], &j->sum[1], &j->dip_m, NULL);
    if (!end) return 0;
    j->pass = 0;
    *st = dip_finish(j->sum[0], j->sum[1], j->dip_m, &j->out.dip);
    return 1;
}

/* The RMS of each residual kind over the pass that just ended. */
static void job_rms(const ec_aided_job *j, float r[2])
{
    int k;
    for (k = 0; k < 2; ++k) r[k] = j->cnt[k] ? sqrtf(j->sq[k] / (float)j->cnt[k]) : 0.0f;
}

ec_status ec_aided_i_job_start(ec_aided_job *j, const ec_magcal_result *start, int sphere_start,
                               const float *mag, const float *accel, const uint8_t *st,
                               const int16_t *accel_q, size_t n, float field_ut, int fit_rotation)
{
    if (!j || !start || !mag || (!accel && !accel_q)) return EC_ERR_NULL;
    memset(j, 0, sizeof *j);
    problem_init(&j->p, (ec_magcal_model)start->model, mag, accel, st, accel_q, n, fit_rotation);
    j->field_ut = field_ut;
    j->alg = *start;
    j->sphere_start = sphere_start;
    j->out.fit = *start;
    j->out.heading_sigma_deg = INFINITY; /* until the aided fit is kept */
    ec_i_eye3(j->out.accel_to_mag_rotation);
    j->phase = A_DIPR;
    return EC_OK;
}

/* A_CHECK: plausibility against the algebraic start, as for the
 * magnetometer-only refinement, and a mounting rotation of at most 10 deg;
 * then the aided calibration in raw units. 0 when it falls back. */
static int job_check(ec_aided_job *j)
{
    const aided_problem *P = &j->p;
    const float *th = j->th;
    float l[9], wrot = 0.0f;
    ec_mc_params_to_l(P->model, th, l);
    if (P->rot)
        wrot = sqrtf(th[P->np - 3] * th[P->np - 3] + th[P->np - 2] * th[P->np - 2] +
                     th[P->np - 1] * th[P->np - 1]);
    if (!(ec_mc_lm_plausible(P->model, j->th0, th) && wrot <= 10.0f * EC_I_DEG2RAD_F &&
          ec_mc_det3(l) > 0.0f))
        return 0;
    {
        ec_magcal_result fit = j->out.fit; /* kept unless finite */
        if (!ec_mc_unscale(P->model, &P->s, th, l, j->field_ut, &fit)) return 0;
        j->out.fit = fit;
    }
    j->out.rotation_deg = wrot * EC_I_RAD2DEG_F;
    j->out.fit.refined = 1;
    if (P->rot) rodrigues(th + P->np - 3, j->out.accel_to_mag_rotation);
    return 1;
}

/* A_COV: the predicted heading uncertainty from the covariance at the
 * solution (j->jtj, j->cost are at th with the final weights): centre,
 * soft iron and rotation terms. */
static void job_sigma(ec_aided_job *j)
{
    const aided_problem *P = &j->p;
    const size_t n = P->s.n;
    const float m_res = (float)(n + j->n_static), np_f = (float)P->np;
    float s2 = j->cost / (m_res > np_f ? m_res - np_f : 1.0f), var_c = 0.0f, var_l = 0.0f,
          var_w = 0.0f;
    int k;
    if (n > EC_MAGCAL_MAX_INDEPENDENT) /* the same independence cap as ec_magcal */
        s2 *= (float)n / (float)EC_MAGCAL_MAX_INDEPENDENT;
    if (!ec_mc_cholesky_factor(j->jtj, P->np)) {
        j->out.heading_sigma_deg = INFINITY;
        return;
    }
    for (k = 0; k < P->np; ++k) {
        float e[AIDED_MAX_PARAMS], x[AIDED_MAX_PARAMS];
        int i;
        for (i = 0; i < P->np; ++i) e[i] = i == k ? 1.0f : 0.0f;
        ec_mc_cholesky_apply(j->jtj, P->np, e, x);
        if (k < 3) var_c += s2 * x[k];
        else if (k < 3 + P->nl) var_l += s2 * x[k];
        else if (k >= 3 + P->nl + 1) var_w += s2 * x[k];
    }
    if (P->model == 4) var_l /= j->th[3] * j->th[3];
    {
        const float dv = P->s.scale * sqrtf(var_c) / j->out.fit.fitted_field_ut;
        j->out.heading_sigma_deg = EC_I_RAD2DEG_F * sqrtf(dv * dv + var_l + var_w);
    }
}

/* One LM solve (A_SOLVE): the damped step from th into trial; 0 when the
 * damped matrix did not factor (then the damping rose). Converged when a
 * step gains under EC_AIDED_GAIN_TOL of the cost, or three damping
 * increases in a row find no lower cost: waiting for mu to reach 1e8 took
 * ~17 cost passes for nothing. The residuals are weighted to unit RMS, so
 * the cost is about the number of residuals m and a gain of 1e-4 m (0.06
 * at 300 samples) is far inside the parameters' 1-sigma region (a cost
 * change of 1): the steps after it moved nothing that matters (1e-5 took
 * one or two more passes per round). */
#define EC_AIDED_GAIN_TOL 1.0e-4f
static int job_solve(ec_aided_job *j)
{
    const int np = j->p.np;
    float step[AIDED_MAX_PARAMS];
    int i;
    memcpy(j->fac, j->jtj, sizeof j->fac);
    for (i = 0; i < np; ++i) j->fac[i * np + i] = j->fac[i * np + i] * (1.0f + j->mu) + 1e-12f;
    if (!ec_mc_cholesky_factor(j->fac, np)) {
        j->mu *= 10.0f, ++j->fails;
        return 0;
    }
    for (i = 0; i < np; ++i) step[i] = -j->jtr[i];
    ec_mc_cholesky_apply(j->fac, np, step, step);
    for (i = 0; i < np; ++i) j->trial[i] = j->th[i] + step[i];
    return 1;
}

/* Re-weight each residual kind by 1 / its RMS; LM starts afresh. */
static void job_reweight(ec_aided_job *j, float r0, float r1)
{
    j->p.w1 *= 1.0f / (r0 > 1.0e-6f ? r0 : 1.0e-6f);
    j->p.w2 *= 1.0f / (r1 > 1.0e-6f ? r1 : 1.0e-6f);
    j->mu = 1.0e-3f, j->it = 0, j->fails = 0;
    cost_begin(j, j->jtj, j->jtr);
    j->phase = A_JTJ;
}

/* The end of an LM round: re-weight and go again (at most three rounds),
 * or check. The RMS of each residual at the solution, under the round's
 * weights, is that of the last J^T J pass (it was at th), so no pass is
 * needed. The weights only set the estimate's efficiency (with the model
 * right, any weights give an unbiased fit, and a weight off by e loses
 * ~e^2 of it): weights within EC_AIDED_REWEIGHT_TOL (10 %, ~1 % of
 * efficiency) of the residuals' RMS end the rounds (the third round was
 * ~30 % of the fit's time for nothing). */
#define EC_AIDED_REWEIGHT_TOL 0.1f
static void job_round_end(ec_aided_job *j)
{
    const float r0 = j->rms_th[0], r1 = j->rms_th[1];
    if (++j->round < 3 && !(fabsf(r0 - 1.0f) <= EC_AIDED_REWEIGHT_TOL &&
                            fabsf(r1 - 1.0f) <= EC_AIDED_REWEIGHT_TOL))
        job_reweight(j, r0, r1);
    else
        j->phase = A_CHECK;
}

/* Sample visits per step, as in ec_magcal_job_step: max_samples on a pass
 * of ~760 x86 instructions per sample, by the measured cost of each:
 * J^T J ~1140 (half: also the trial's pass), cost and dip ~200-240 (x3,
 * the start's dip x2, the raw dip, without a calibration to apply, x3),
 * fit error ~40 (x8), sums ~10-25 (x16). */
int ec_aided_i_job_step(ec_aided_job *j, size_t max_samples)
{
    const size_t budget = max_samples ? max_samples : 1;
    aided_problem *P;
    aided_point x;
    size_t a, b;
    int end;
    ec_status st;
    if (!j || j->phase == A_DONE) return 0;
    P = &j->p;
    switch (j->phase) {
    case A_DIPR: /* the raw field's dip: what the calibration must not make worse */
        if (job_dip(j, NULL, NULL, budget * 3u, NULL, &st)) {
            j->out.raw_dip = j->out.dip;
            j->sum[0] = j->sum[1] = j->sum[2] = 0.0f, j->dip_m = 0u;
            j->phase = A_DIP0;
        }
        break;
    case A_DIP0: /* the start's dip: k's start, and the fallback's figures */
        if (job_dip(j, &j->alg, NULL, budget * 2u, &j->n_static, &st)) {
            j->alg_dip = j->out.dip;
            /* no usable static sample under the start means no dip term
             * to fit (its NaN must not reach the start value k) */
            if (j->n_static < (size_t)P->model || st != EC_OK) job_done(j, EC_ERR_TOO_FEW);
            else j->sum[0] = j->sum[1] = j->sum[2] = 0.0f, j->phase = A_MEAN;
        }
        break;
    case A_MEAN:
        if (job_pass(j, budget * 16u, &a, &b), ec_mc_acc_sum(&P->s, a, b, j->sum), j->next == 0) {
            ec_mc_set_centre(&P->s, j->sum);
            j->acc = 0.0f;
            j->phase = A_R2;
        }
        break;
    case A_R2:
        if (job_pass(j, budget * 16u, &a, &b), ec_mc_acc_r2(&P->s, a, b, &j->acc), j->next == 0) {
            float sk, ck;
            int k;
            if (!ec_mc_set_scale(&P->s, j->acc)) { /* no scale: fall back */
                job_fall_back(j);
                break;
            }
            ec_mc_fit_to_params(&j->alg, &P->s, j->th);
            ec_i_sincos_deg(j->alg_dip.dip_deg, &sk, &ck);
            j->th[3 + P->nl] = sk; /* k, the constant a^.Bc^ */
            for (k = 3 + P->nl + 1; k < P->np; ++k) j->th[k] = 0.0f;
            memcpy(j->th0, j->th, sizeof j->th);
            cost_begin(j, NULL, NULL);
            j->phase = A_RMS;
        }
        break;
    case A_RMS: /* the first weights: 1 / each residual's RMS at the start */
        end = job_pass(j, budget * 3u, &a, &b);
        point_at(P, j->th, &x);
        cost_range(P, &x, a, b, &j->acc, j->sq, j->cnt, NULL, NULL);
        if (end) {
            float rms[2];
            job_rms(j, rms);
            job_reweight(j, rms[0], rms[1]);
        }
        break;
    case A_JTJ: /* cost, J^T J, J^T r at th */
        end = job_pass(j, (budget + 1u) / 2u, &a, &b);
        point_at(P, j->th, &x);
        cost_range(P, &x, a, b, &j->acc, j->sq, j->cnt, j->jtj, j->jtr);
        if (end) { /* a round's start: a trial's pass builds the rest */
            ec_mc_lm_symmetrise(j->jtj, P->np);
            j->cost = j->acc;
            job_rms(j, j->rms_th);
            j->phase = A_SOLVE;
        }
        break;
    case A_SOLVE:
        if (!(j->it < 60 && j->fails < 3)) {
            job_round_end(j);
            break;
        }
        j->it++;
        if (job_solve(j)) { /* the trial's pass also builds its J^T J (into fac, free now) */
            cost_begin(j, j->fac, j->jtr_t);
            j->phase = A_TRIAL;
        }
        break;
    case A_TRIAL: /* cost at the trial, and its J^T J and J^T r should it be kept:
                   * a kept step (most are) then needs no pass of its own */
        end = job_pass(j, (budget + 1u) / 2u, &a, &b);
        point_at(P, j->trial, &x);
        cost_range(P, &x, a, b, &j->acc, j->sq, j->cnt, j->fac, j->jtr_t);
        if (end) {
            const float c1 = j->acc;
            if (c1 < j->cost && isfinite(c1)) {
                const float gain = j->cost - c1;
                memcpy(j->th, j->trial, (size_t)P->np * sizeof(float));
                memcpy(j->jtj, j->fac, sizeof j->jtj);
                memcpy(j->jtr, j->jtr_t, sizeof j->jtr);
                ec_mc_lm_symmetrise(j->jtj, P->np);
                j->cost = c1;
                job_rms(j, j->rms_th);
                j->mu = j->mu * 0.3f > 1.0e-9f ? j->mu * 0.3f : 1.0e-9f;
                j->fails = 0;
                if (gain <= EC_AIDED_GAIN_TOL * j->cost + 1.0e-14f) job_round_end(j);
                else j->phase = A_SOLVE;
            } else {
                j->mu *= 10.0f, ++j->fails;
                j->phase = A_SOLVE;
            }
        }
        break;
    case A_CHECK:
        if (!job_check(j)) {
            job_fall_back(j);
            break;
        }
        j->acc = 0.0f;
        j->phase = A_FERR;
        break;
    case A_FERR:
        if (job_pass(j, budget * 8u, &a, &b), ec_mc_acc_fit_error(&j->out.fit, P->s.b, a, b, &j->acc),
            j->next == 0) {
            j->out.fit.fit_error_pct = 50.0f * sqrtf(j->acc / (float)P->s.n);
            j->sum[0] = j->sum[1] = 0.0f, j->dip_m = 0u, j->pass = 0;
            j->phase = A_DIP1;
        }
        break;
    case A_DIP1: /* the aided fit's own dip figures: none usable means implausible */
        if (job_dip(j, &j->out.fit, j->out.accel_to_mag_rotation, budget * 3u, NULL, &st)) {
            if (st != EC_OK) {
                job_fall_back(j);
                break;
            }
            j->out.aided = 1;
            j->phase = A_COV;
        }
        break;
    case A_COV:
        job_sigma(j);
        job_done(j, EC_OK);
        break;
    default:
        job_done(j, EC_ERR_STATE);
        break;
    }
    return j->phase != A_DONE;
}

ec_status ec_aided_fit(ec_magcal_model model, const float *mag, const float *accel,
                       const uint8_t *st, size_t n, float field_ut, int fit_rotation,
                       ec_aided_result *out)
{
    ec_aided_job j;
    ec_magcal_result start;
    int sphere_start = 0;
    ec_status s;
    if (!out || !mag || !accel || !st) return EC_ERR_NULL;
    memset(out, 0, sizeof *out);
    ec_i_eye3(out->accel_to_mag_rotation);
    s = ec_magcal_fit_algebraic(model, mag, n, field_ut, &start);
    if (s == EC_ERR_DEGENERATE) { /* start from the sphere when no ellipsoid fits */
        s = ec_magcal_fit_algebraic(4, mag, n, field_ut, &start);
        start.model = (int32_t)model; /* the start of a model fit; a fallback says 4 */
        sphere_start = 1;
    }
    if (s != EC_OK) {
        out->fit = start;
        return s;
    }
    (void)ec_aided_i_job_start(&j, &start, sphere_start, mag, accel, st, NULL, n, field_ut,
                               fit_rotation);
    while (ec_aided_i_job_step(&j, n)) {
    }
    *out = j.out;
    return j.status;
}

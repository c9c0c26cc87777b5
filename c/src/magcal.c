/*
 * Magnetic calibration fits; the models, the method and the acceptance
 * bounds are documented in ecompass/magcal.h.
 *
 * Units inside: samples are mapped to p = (T(b) - centre) / scale, with T
 * the identity (raw data) or a calibration (quality figures), centre their
 * mean and scale their RMS radius about it, so every quantity is O(1).
 */
#include "ecompass/magcal.h"

#include <math.h>
#include <string.h>

#include "mathf_inline.h"

#define QR_MAX 11 /* 10 monomials + 1 right-hand side */
#define EC_MAGCAL_MAX_INDEPENDENT 300u

/* Defaults, each with its reason. A calibration that would leave a large
 * heading error must not pass: on partial coverage a sphere (4) or an
 * axis-aligned ellipsoid (7) fits a patch of a tilted ellipsoid well while V
 * is far off, so those models need the coverage at which their model error
 * shows in the fit error; the 10-element model is held by its predicted
 * heading uncertainty instead. */
const ec_magcal_limits EC_MAGCAL_LIMITS_DEFAULT = {
    10.0f, 90.0f, /* field, uT: the companion software's bounds (REFERENCES.md) */
    3.0f, /* fit error, %: the companion software allows 15. A 4- or 7-element
           * fit of a non-diagonal W shows 4-13 % with degrees of heading error,
           * while 1 uT of noise on 50 uT costs 2 %. */
    {70.0f, 70.0f, 40.0f}, /* coverage, % of 100 equal-area regions, for 4, 7, 10:
                            * on a hemisphere (~50 %) 7-element fits of a tilted
                            * W still pass the fit-error bound with 5-10 deg of
                            * heading error */
    {12u, 21u, 30u},       /* samples: three per unknown */
    3.0f,                  /* largest / smallest eigenvalue of W^-1 (ArduPilot
                            * allows diagonals 0.2-5; a real board is near 1) */
    1.0f                   /* predicted heading sigma, deg: it tracks the true
                            * heading RMS within about 2x on simulated data */
};

/* ---- sample access -------------------------------------------------------- */

typedef ec__magcal_samples samples;

static void sample_raw(const samples *s, size_t i, float t[3])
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

/* p = (T(b_i) - centre) / scale */
static void sample_p(const samples *s, size_t i, float p[3])
{
    float t[3];
    const float k = 1.0f / s->scale;
    sample_raw(s, i, t);
    p[0] = (t[0] - s->centre[0]) * k;
    p[1] = (t[1] - s->centre[1]) * k;
    p[2] = (t[2] - s->centre[2]) * k;
}

/* Sum of T(b_i) over [i0, i1). */
static void acc_sum(const samples *s, size_t i0, size_t i1, float sum[3])
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        float t[3];
        sample_raw(s, i, t);
        sum[0] += t[0], sum[1] += t[1], sum[2] += t[2];
    }
}

/* Add |T(b_i) - centre|^2 over [i0, i1) into *r2 (scale must be 1). The
 * acc_* functions add into a running sum so that a pass split into slices
 * rounds exactly as the pass in one go. */
static void acc_r2(const samples *s, size_t i0, size_t i1, float *r2)
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        float p[3];
        sample_p(s, i, p);
        *r2 += p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    }
}

static void set_centre(samples *s, const float sum[3])
{
    int k;
    for (k = 0; k < 3; ++k) s->centre[k] = sum[k] / (float)s->n;
    s->scale = 1.0f;
}

static int set_scale(samples *s, float r2)
{
    s->scale = sqrtf(r2 / (float)s->n);
    return s->scale > 0.0f && isfinite(s->scale);
}

/* Centre (mean) and scale (RMS radius about it); 0 if degenerate. */
static int samples_normalise(samples *s)
{
    float sum[3] = {0.0f, 0.0f, 0.0f}, r2 = 0.0f;
    acc_sum(s, 0, s->n, sum);
    set_centre(s, sum);
    acc_r2(s, 0, s->n, &r2);
    return set_scale(s, r2);
}

/* ---- incremental QR by Givens rotations ------------------------------------ */

typedef ec__magcal_qr qr;

static void qr_init(qr *q, int w)
{
    memset(q, 0, sizeof *q);
    q->w = w;
}

/* Fold one design row into R: R' = the triangular factor of [R; row]. */
static void qr_fold(qr *q, float *row)
{
    int i, j;
    for (i = 0; i < q->w; ++i) {
        const float a = q->r[i][i], b = row[i];
        float h, c, s;
        if (b == 0.0f) continue;
        h = sqrtf(a * a + b * b);
        c = a / h;
        s = b / h;
        q->r[i][i] = h;
        for (j = i + 1; j < q->w; ++j) {
            const float t = q->r[i][j];
            q->r[i][j] = c * t + s * row[j];
            row[j] = c * row[j] - s * t;
        }
    }
}

/* Smallest right singular vector of the w x w triangular R, by inverse
 * iteration x <- (R^T R)^-1 x with two triangular solves; tiny pivots are
 * lifted to keep the solves finite (they mark the null direction). */
static void qr_null_vector(const qr *q, float *x)
{
    float y[QR_MAX], piv[QR_MAX], big = 0.0f;
    const int w = q->w;
    int it, i, j;
    for (i = 0; i < w; ++i) big = fabsf(q->r[i][i]) > big ? fabsf(q->r[i][i]) : big;
    for (i = 0; i < w; ++i) {
        const float d = q->r[i][i];
        const float tiny = 1.0e-12f * big + 1.0e-30f;
        piv[i] = fabsf(d) < tiny ? (d < 0.0f ? -tiny : tiny) : d;
        x[i] = 1.0f - 0.05f * (float)i; /* generic start */
    }
    for (it = 0; it < 6; ++it) {
        float norm = 0.0f;
        for (i = 0; i < w; ++i) { /* R^T y = x */
            float t = x[i];
            for (j = 0; j < i; ++j) t -= q->r[j][i] * y[j];
            y[i] = t / piv[i];
        }
        for (i = w - 1; i >= 0; --i) { /* R x = y */
            float t = y[i];
            for (j = i + 1; j < w; ++j) t -= q->r[i][j] * x[j];
            x[i] = t / piv[i];
        }
        for (i = 0; i < w; ++i) norm = fabsf(x[i]) > norm ? fabsf(x[i]) : norm;
        for (i = 0; i < w; ++i) x[i] /= norm; /* avoid overflow first */
        norm = 0.0f;
        for (i = 0; i < w; ++i) norm += x[i] * x[i];
        norm = sqrtf(norm);
        for (i = 0; i < w; ++i) x[i] /= norm;
    }
}

/* Least squares with the last column as right-hand side: R[0..w-2] x = R[.][w-1]. */
static int qr_solve_ls(const qr *q, float *x)
{
    const int m = q->w - 1;
    int i, j;
    for (i = m - 1; i >= 0; --i) {
        float t = q->r[i][m];
        for (j = i + 1; j < m; ++j) t -= q->r[i][j] * x[j];
        if (fabsf(q->r[i][i]) <= 1.0e-6f * fabsf(q->r[0][0])) return 0;
        x[i] = t / q->r[i][i];
    }
    return 1;
}

/* ---- 3x3 symmetric helpers -------------------------------------------------- */

/* Eigen-decomposition a = V diag(d) V^T of a symmetric 3x3 (cyclic Jacobi). */
static void sym3_eigen(const float a_in[9], float d[3], float v[9])
{
    float a[9];
    int sweep, p, q, k;
    memcpy(a, a_in, sizeof a);
    for (k = 0; k < 9; ++k) v[k] = (k % 4 == 0) ? 1.0f : 0.0f;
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
static void sym3_compose(const float d[3], const float v[9], float out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            out[3 * i + j] = v[3 * i] * d[0] * v[3 * j] + v[3 * i + 1] * d[1] * v[3 * j + 1] +
                             v[3 * i + 2] * d[2] * v[3 * j + 2];
}

static float det3(const float m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/* x = m^-1 y by Cramer's rule; 0 if singular. */
static int solve3(const float m[9], const float y[3], float x[3])
{
    const float d = det3(m);
    float t[9];
    int c, k;
    if (!(fabsf(d) > 0.0f) || !isfinite(d)) return 0;
    for (c = 0; c < 3; ++c) {
        memcpy(t, m, sizeof t);
        for (k = 0; k < 3; ++k) t[3 * k + c] = y[k];
        x[c] = det3(t) / d;
    }
    return 1;
}

/* ---- the fits --------------------------------------------------------------- */

static int qr_width(int32_t model) { return model == 4 ? 5 : model == 7 ? 7 : 10; }

/* Fold the design rows of samples [i0, i1) into q (qr_init(q, qr_width)). */
static void fold_range(int32_t model, const samples *s, qr *q, size_t i0, size_t i1)
{
    float row[QR_MAX];
    size_t i;
    for (i = i0; i < i1; ++i) {
        float p[3];
        int m = 0;
        sample_p(s, i, p);
        if (model == 4) { /* |p|^2 = 2 p.c + (r^2 - |c|^2): linear in (c, k) */
            row[0] = 2.0f * p[0], row[1] = 2.0f * p[1], row[2] = 2.0f * p[2], row[3] = 1.0f;
            row[4] = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        } else { /* quadric monomials x2 y2 z2 [xy xz yz] x y z 1 */
            row[m++] = p[0] * p[0], row[m++] = p[1] * p[1], row[m++] = p[2] * p[2];
            if (model == 10) row[m++] = p[0] * p[1], row[m++] = p[0] * p[2], row[m++] = p[1] * p[2];
            row[m++] = p[0], row[m++] = p[1], row[m++] = p[2], row[m++] = 1.0f;
        }
        qr_fold(q, row);
    }
}

/* From the folded factor, in scaled units: centre c and symmetric L with
 * |L (p - c)| = 1 on the fitted ellipsoid. Returns 0 when no ellipsoid fits. */
static int solve_scaled(int32_t model, const qr *q, float c[3], float l[9])
{
    float x[QR_MAX];
    int k;
    for (k = 0; k < 9; ++k) l[k] = (k % 4 == 0) ? 1.0f : 0.0f;
    if (model == 4) {
        if (!qr_solve_ls(q, x)) return 0;
        c[0] = x[0], c[1] = x[1], c[2] = x[2];
        {
            const float r2 = x[3] + c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
            if (!(r2 > 0.0f)) return 0;
            for (k = 0; k < 9; ++k) l[k] = (k % 4 == 0) ? 1.0f / sqrtf(r2) : 0.0f;
        }
        return 1;
    }
    {
        /* Quadric p^T A p + g.p + h = 0 */
        const int full = model == 10, w = full ? 10 : 7;
        float a[9], g[3], h, ev[3], evec[9], kk, root[3];
        qr_null_vector(q, x);
        memset(a, 0, sizeof a);
        a[0] = x[0], a[4] = x[1], a[8] = x[2];
        if (full) {
            a[1] = a[3] = 0.5f * x[3];
            a[2] = a[6] = 0.5f * x[4];
            a[5] = a[7] = 0.5f * x[5];
        }
        g[0] = x[w - 4], g[1] = x[w - 3], g[2] = x[w - 2];
        h = x[w - 1];
        if (a[0] + a[4] + a[8] < 0.0f) { /* the null vector's sign is arbitrary */
            for (k = 0; k < 9; ++k) a[k] = -a[k];
            g[0] = -g[0], g[1] = -g[1], g[2] = -g[2], h = -h;
        }
        sym3_eigen(a, ev, evec);
        if (!(ev[0] > 0.0f && ev[1] > 0.0f && ev[2] > 0.0f)) return 0; /* not an ellipsoid */
        {
            const float mg[3] = {-0.5f * g[0], -0.5f * g[1], -0.5f * g[2]};
            if (!solve3(a, mg, c)) return 0; /* centre: A c = -g/2 */
        }
        /* (p - c)^T A (p - c) = c^T A c - h = kk */
        kk = -h;
        for (k = 0; k < 3; ++k)
            kk += c[k] * (a[3 * k] * c[0] + a[3 * k + 1] * c[1] + a[3 * k + 2] * c[2]);
        if (!(kk > 0.0f)) return 0;
        for (k = 0; k < 3; ++k) root[k] = sqrtf(ev[k] / kk);
        sym3_compose(root, evec, l); /* L = sqrt(A / kk), symmetric */
        return isfinite(l[0] + l[4] + l[8] + c[0] + c[1] + c[2]);
    }
}

static int fit_scaled(int32_t model, const samples *s, float c[3], float l[9])
{
    qr q;
    qr_init(&q, qr_width(model));
    fold_range(model, s, &q, 0, s->n);
    return solve_scaled(model, &q, c, l);
}

/* From scaled (c, L) to uT; det W^-1 = 1 or |Bc| = field_ut. */
static void unscale(int32_t model, const samples *s, const float c[3], const float l[9],
                    float field_ut, ec_magcal_result *out)
{
    const float det = det3(l); /* > 0: L is positive definite */
    const float b_scaled = 1.0f / ec__cbrt_pos(det);
    const float b_ut = s->scale * b_scaled;
    const float k = field_ut > 0.0f ? b_scaled * field_ut / b_ut : b_scaled;
    int i;
    out->model = model;
    out->hard_iron_ut.x = s->centre[0] + s->scale * c[0];
    out->hard_iron_ut.y = s->centre[1] + s->scale * c[1];
    out->hard_iron_ut.z = s->centre[2] + s->scale * c[2];
    for (i = 0; i < 9; ++i) out->inv_soft_iron.m[i / 3][i % 3] = l[i] * k;
    if (model == 10) { /* exactly symmetric */
        out->inv_soft_iron.m[1][0] = out->inv_soft_iron.m[0][1];
        out->inv_soft_iron.m[2][0] = out->inv_soft_iron.m[0][2];
        out->inv_soft_iron.m[2][1] = out->inv_soft_iron.m[1][2];
    }
    out->field_ut = field_ut > 0.0f ? field_ut : b_ut;
    out->fitted_field_ut = b_ut;
}

static void fit_to_samples(const ec_magcal_result *fit, const float *mag, size_t n, samples *s)
{
    int i;
    s->b = mag;
    s->n = n;
    s->has_cal = 1;
    for (i = 0; i < 9; ++i) s->wi[i] = fit->inv_soft_iron.m[i / 3][i % 3];
    s->v[0] = fit->hard_iron_ut.x, s->v[1] = fit->hard_iron_ut.y, s->v[2] = fit->hard_iron_ut.z;
    for (i = 0; i < 3; ++i) s->centre[i] = 0.0f;
    s->scale = 1.0f;
}

/* Add (|Bc|^2 / B^2 - 1)^2 over [i0, i1) into *sum. */
static void acc_fit_error(const ec_magcal_result *fit, const float *mag, size_t i0, size_t i1,
                          float *sum)
{
    samples s;
    const float b2 = fit->field_ut * fit->field_ut;
    size_t i;
    fit_to_samples(fit, mag, i1, &s);
    for (i = i0; i < i1; ++i) {
        float t[3], e;
        sample_raw(&s, i, t);
        e = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) / b2 - 1.0f;
        *sum += e * e;
    }
}

/* 50 sqrt(mean((|Bc|^2 - B^2)^2)) / B^2 */
static float fit_error_pct(const ec_magcal_result *fit, const float *mag, size_t n)
{
    float sum = 0.0f;
    acc_fit_error(fit, mag, 0, n, &sum);
    return 50.0f * sqrtf(sum / (float)n);
}

static ec_status check_input(int32_t model, const float *mag, size_t n, float field_ut,
                             const void *out)
{
    size_t i;
    if (!out || (n > 0 && !mag)) return EC_ERR_NULL;
    if (model != 4 && model != 7 && model != 10) return EC_ERR_MODE;
    if (!(field_ut >= 0.0f) || !isfinite(field_ut)) return EC_ERR_FIELD;
    if (n < (size_t)model) return EC_ERR_TOO_FEW;
    for (i = 0; i < 3 * n; ++i)
        if (!isfinite(mag[i])) return EC_ERR_NONFINITE;
    return EC_OK;
}

ec_status ec_magcal_fit_algebraic(int32_t model, const float *mag_ut, size_t n,
                                  float field_ut, ec_magcal_result *out)
{
    samples s;
    float c[3], l[9];
    const ec_status st = check_input(model, mag_ut, n, field_ut, out);
    if (st != EC_OK) return st;
    memset(&s, 0, sizeof s);
    s.b = mag_ut;
    s.n = n;
    if (!samples_normalise(&s) || !fit_scaled(model, &s, c, l)) return EC_ERR_DEGENERATE;
    unscale(model, &s, c, l, field_ut, out);
    out->refined = 0;
    out->fit_error_pct = fit_error_pct(out, mag_ut, n);
    return EC_OK;
}

/* ---- geometric refinement ---------------------------------------------------- */

/* Parameters in scaled units: c (3), then L: 4 -> radius r (L = I / r);
 * 7 -> diagonal (3); 10 -> symmetric (6: 00 11 22 01 02 12). */
static int n_params(int32_t model) { return model == 4 ? 4 : model == 7 ? 6 : 9; }

static void params_to_l(int32_t model, const float *th, float l[9])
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
static void lm_acc(int32_t model, const samples *s, const float *th, size_t i0, size_t i1,
                   float *jtj, float *jtr, float *cost)
{
    const int np = n_params(model);
    float l[9];
    size_t i;
    int a, b;
    params_to_l(model, th, l);
    for (i = i0; i < i1; ++i) {
        float p[3], d[3], u[3], rho, r, j[9];
        sample_p(s, i, p);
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

static void lm_symmetrise(float *jtj, int np)
{
    int a, b;
    for (a = 0; a < np; ++a)
        for (b = a + 1; b < np; ++b) jtj[a * np + b] = jtj[b * np + a];
}

/* lm_acc over all samples, with J^T J complete when asked for. */
static float lm_cost(int32_t model, const samples *s, const float *th, float *jtj, float *jtr)
{
    const int np = n_params(model);
    float cost;
    if (jtj) {
        memset(jtj, 0, (size_t)(np * np) * sizeof(float));
        memset(jtr, 0, (size_t)np * sizeof(float));
    }
    cost = 0.0f;
    lm_acc(model, s, th, 0, s->n, jtj, jtr, &cost);
    if (jtj) lm_symmetrise(jtj, np);
    return cost;
}

/* Cholesky factor m = L L^T in place (lower triangle); 0 if not positive definite. */
static int cholesky_factor(float *m, int np)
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

/* Solve L L^T x = y with a factor from cholesky_factor (x may alias y). */
static void cholesky_apply(const float *m, int np, const float *y, float *x)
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
static int cholesky_solve(float *m, int np, const float *y, float *x)
{
    if (!cholesky_factor(m, np)) return 0;
    cholesky_apply(m, np, y, x);
    return 1;
}

/* Plausible next to the algebraic start: centre within half a radius, every
 * eigenvalue of L within 2x of the start's spectrum, L positive definite. */
static int lm_plausible(int32_t model, const float *th0, const float *th)
{
    float l0[9], l1[9], d0[3], d1[3], v[9], dc;
    int k;
    params_to_l(model, th0, l0);
    params_to_l(model, th, l1);
    sym3_eigen(l0, d0, v);
    sym3_eigen(l1, d1, v);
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
static void fit_to_params(const ec_magcal_result *fit, const samples *s, float *th)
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

/* Linearised covariance of the fit, cov = s2 (J^T J)^-1 with s2 the
 * residual variance, reduced to 1-sigma figures: V (uT), W^-1 (relative),
 * and the heading error they cause for a horizontal field (deg): a hard-iron
 * error dV turns a horizontal field B by up to dV / B, a relative soft-iron
 * error e by up to e. Returns 0 when J^T J is singular (undetermined). */
/* The figures from a complete J^T J and cost on n samples of scale s. */
static int uncertainty_finish(const ec_magcal_result *fit, float scale, size_t n,
                              const float *jtj, float cost, ec_magcal_figures *q)
{
    const int np = n_params(fit->model);
    float s2, var_c = 0.0f, var_l = 0.0f;
    int i, k;
    if ((int)n <= np) return 0;
    /* Residual variance, and the information counted as if at most
     * EC_MAGCAL_MAX_INDEPENDENT samples were independent: the noise-induced
     * bias of a fit on partial coverage does not shrink with more samples,
     * while (J^T J)^-1 would (measured: hemispheres at N = 1000 otherwise pass
     * with 2-10 deg of heading error). */
    s2 = cost / (float)((int)n - np);
    if (n > EC_MAGCAL_MAX_INDEPENDENT) s2 *= (float)n / (float)EC_MAGCAL_MAX_INDEPENDENT;
    {
        float a[81];
        memcpy(a, jtj, (size_t)(np * np) * sizeof(float));
        if (!cholesky_factor(a, np)) return 0;
        for (i = 0; i < np; ++i) { /* diagonal of (J^T J)^-1, column by column */
            float e[9], x[9];
            for (k = 0; k < np; ++k) e[k] = k == i ? 1.0f : 0.0f;
            cholesky_apply(a, np, e, x);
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
        q->heading_sigma_deg = EC__RAD2DEG_F * sqrtf(dv * dv + var_l);
    }
    return isfinite(q->heading_sigma_deg);
}

/* Linearised covariance of the fit, cov = s2 (J^T J)^-1 with s2 the
 * residual variance, reduced to 1-sigma figures: V (uT), W^-1 (relative),
 * and the heading error they cause for a horizontal field (deg): a hard-iron
 * error dV turns a horizontal field B by up to dV / B, a relative soft-iron
 * error e by up to e. Returns 0 when J^T J is singular (undetermined). */
static int fit_uncertainty(const ec_magcal_result *fit, const float *mag, size_t n,
                           ec_magcal_figures *q)
{
    samples s;
    float th[9], jtj[81], jtr[9], cost;
    memset(&s, 0, sizeof s);
    s.b = mag;
    s.n = n;
    if ((int)n <= n_params(fit->model) || !samples_normalise(&s)) return 0;
    fit_to_params(fit, &s, th);
    cost = lm_cost(fit->model, &s, th, jtj, jtr);
    return uncertainty_finish(fit, s.scale, n, jtj, cost, q);
}

/* Coverage (% of the 100 regions) of the calibrated directions. */
static float coverage_pct(const ec_magcal_result *fit, const float *mag, size_t n);

ec_status ec_magcal_refine(const float *mag_ut, size_t n, float field_ut, ec_magcal_result *fit)
{
    samples s;
    float th[9], th0[9], trial[9], jtj[81], a[81], jtr[9], step[9], cost, mu = 1.0e-3f;
    float l_scaled[9];
    int np, it;
    ec_status st;
    if (!fit) return EC_ERR_NULL;
    st = check_input(fit->model, mag_ut, n, field_ut, fit);
    if (st != EC_OK) return st;
    memset(&s, 0, sizeof s);
    s.b = mag_ut;
    s.n = n;
    if (!samples_normalise(&s)) return EC_ERR_DEGENERATE;
    np = n_params(fit->model);
    fit_to_params(fit, &s, th);
    memcpy(th0, th, sizeof th);
    fit->refined = 0;
    /* On partial coverage the geometric cost has a valley toward the
     * collapse (huge offset, tiny W^-1); even bounded steps along it cost
     * heading accuracy (measured in bench/bench_calibrate.py), so refine
     * only near-complete spheres. */
    if (coverage_pct(fit, mag_ut, n) < EC_MAGCAL_REFINE_MIN_COVERAGE_PCT) return EC_OK;
    cost = lm_cost(fit->model, &s, th, jtj, jtr);
    for (it = 0; it < 40; ++it) {
        float c1;
        int i;
        memcpy(a, jtj, sizeof a);
        for (i = 0; i < np; ++i) a[i * np + i] *= 1.0f + mu;
        for (i = 0; i < np; ++i) step[i] = -jtr[i];
        if (!cholesky_solve(a, np, step, step)) {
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
    if (memcmp(th, th0, sizeof th) == 0 || !lm_plausible(fit->model, th0, th)) return EC_OK;
    params_to_l(fit->model, th, l_scaled);
    {
        const float det = det3(l_scaled);
        if (!(det > 0.0f) || !isfinite(det)) return EC_OK;
    }
    {
        ec_magcal_result refined;
        refined = *fit;
        unscale(fit->model, &s, th, l_scaled, field_ut, &refined);
        refined.refined = 1;
        refined.fit_error_pct = fit_error_pct(&refined, mag_ut, n);
        *fit = refined;
    }
    return EC_OK;
}

ec_status ec_magcal_fit(int32_t model, const float *mag_ut, size_t n, float field_ut,
                        int refine, ec_magcal_result *out)
{
    ec_status st = ec_magcal_fit_algebraic(model, mag_ut, n, field_ut, out);
    if (st == EC_OK && refine) st = ec_magcal_refine(mag_ut, n, field_ut, out);
    return st;
}

/* ---- quality and acceptance --------------------------------------------------- */

/* Region of a unit vector among 100 equal-area regions: 10 bands of equal
 * height in z (equal area, Archimedes) times 10 equal sectors in azimuth. */
static int region(const float u[3])
{
    int band = (int)((u[2] + 1.0f) * 5.0f);
    const float az = ec__atan2_deg(u[1], u[0]) + 180.0f; /* [0, 360] */
    int sector = (int)(az * (10.0f / 360.0f));
    band = band < 0 ? 0 : band > 9 ? 9 : band;
    sector = sector < 0 ? 0 : sector > 9 ? 9 : sector;
    return 10 * band + sector;
}

/* Mark the regions of the directions of T(b_i), i in [i0, i1); add |T(b_i)|
 * into *sum. Returns 0 on a zero or non-finite sample. */
static int acc_cover(const samples *s, size_t i0, size_t i1, uint32_t occupied[4], float *sum)
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        float t[3], m;
        sample_raw(s, i, t);
        m = sqrtf(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (!(m > 0.0f) || !isfinite(m)) return 0;
        {
            const float u[3] = {t[0] / m, t[1] / m, t[2] / m};
            const int r = region(u);
            occupied[r / 32] |= 1u << (r % 32);
        }
        *sum += m;
    }
    return 1;
}

static float count_regions(const uint32_t occupied[4])
{
    int k, count = 0;
    for (k = 0; k < 100; ++k) count += (int)((occupied[k / 32] >> (k % 32)) & 1u);
    return (float)count;
}

/* Add (|T(b_i)| - mean)^2 over [i0, i1) into *dev2: the spread's second pass. */
static void acc_dev2(const samples *s, size_t i0, size_t i1, float mean, float *dev2)
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        float t[3], d;
        sample_raw(s, i, t);
        d = sqrtf(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) - mean;
        *dev2 += d * d;
    }
}

static float coverage_pct(const ec_magcal_result *fit, const float *mag, size_t n)
{
    samples s;
    uint32_t occupied[4] = {0u, 0u, 0u, 0u};
    float sum = 0.0f;
    fit_to_samples(fit, mag, n, &s);
    (void)acc_cover(&s, 0, n, occupied, &sum);
    return count_regions(occupied);
}

/* Wobble from the scaled sphere fit (c) of the calibrated samples s. */
static float wobble_pct(const samples *s, const float c[3], float field_ut)
{
    float o[3];
    int k;
    for (k = 0; k < 3; ++k) o[k] = s->centre[k] + s->scale * c[k];
    return 100.0f * sqrtf(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) / field_ut;
}

ec_status ec_magcal_quality(const float *mag_ut, size_t n, const ec_magcal_result *fit,
                            ec_magcal_figures *q)
{
    samples s;
    uint32_t occupied[4] = {0u, 0u, 0u, 0u};
    float sum = 0.0f, mean, dev2 = 0.0f, c[3], l[9];
    if (!fit || !q || (n > 0 && !mag_ut)) return EC_ERR_NULL;
    if (n == 0) return EC_ERR_TOO_FEW;
    fit_to_samples(fit, mag_ut, n, &s);
    if (!acc_cover(&s, 0, n, occupied, &sum)) return EC_ERR_NONFINITE;
    q->coverage_pct = count_regions(occupied);
    mean = sum / (float)n;
    acc_dev2(&s, 0, n, mean, &dev2);
    q->field_spread_pct = 100.0f * sqrtf(dev2 / (float)n) / mean;
    /* wobble: centre of the sphere best fitting the calibrated samples */
    q->wobble_pct = NAN;
    if (n >= 4 && samples_normalise(&s) && fit_scaled(4, &s, c, l))
        q->wobble_pct = wobble_pct(&s, c, fit->field_ut);
    q->fit_error_pct = fit_error_pct(fit, mag_ut, n);
    if (!fit_uncertainty(fit, mag_ut, n, q))
        q->hard_iron_sigma_ut = q->soft_iron_sigma = q->heading_sigma_deg = INFINITY;
    return EC_OK;
}

uint32_t ec_magcal_reasons(const ec_magcal_result *fit, const ec_magcal_figures *q, size_t n,
                           const ec_magcal_limits *lim)
{
    uint32_t why = 0u;
    int m;
    float wi[9], d[3], v[9], lo, hi;
    if (!lim) lim = &EC_MAGCAL_LIMITS_DEFAULT;
    if (!fit || !q) return EC_MAGCAL_FIT_FAILED;
    m = fit->model == 4 ? 0 : fit->model == 7 ? 1 : 2;
    if (n < lim->min_samples[m]) why |= EC_MAGCAL_TOO_FEW_SAMPLES;
    if (!(q->coverage_pct >= lim->min_coverage_pct[m])) why |= EC_MAGCAL_LOW_COVERAGE;
    if (!(fit->fitted_field_ut >= lim->min_field_ut && fit->fitted_field_ut <= lim->max_field_ut))
        why |= EC_MAGCAL_FIELD_RANGE;
    if (!(q->fit_error_pct <= lim->max_fit_error_pct)) why |= EC_MAGCAL_FIT_ERROR;
    for (m = 0; m < 9; ++m) wi[m] = fit->inv_soft_iron.m[m / 3][m % 3];
    sym3_eigen(wi, d, v);
    lo = d[0] < d[1] ? (d[0] < d[2] ? d[0] : d[2]) : (d[1] < d[2] ? d[1] : d[2]);
    hi = d[0] > d[1] ? (d[0] > d[2] ? d[0] : d[2]) : (d[1] > d[2] ? d[1] : d[2]);
    if (!(lo > 0.0f && hi <= lim->max_soft_iron_ratio * lo)) why |= EC_MAGCAL_SOFT_IRON;
    if (!(q->heading_sigma_deg <= lim->max_heading_sigma_deg)) why |= EC_MAGCAL_UNCERTAIN;
    return why;
}

int ec_magcal_model_too_simple(float lower_pct, float ten_pct)
{
    return lower_pct > 1.5f * ten_pct + 0.3f;
}

const char *ec_magcal_reason_str(uint32_t bit)
{
    switch (bit) {
    case EC_MAGCAL_TOO_FEW_SAMPLES: return "too_few_samples";
    case EC_MAGCAL_LOW_COVERAGE: return "insufficient_coverage";
    case EC_MAGCAL_FIELD_RANGE: return "field_out_of_range";
    case EC_MAGCAL_FIT_ERROR: return "fit_error_too_high";
    case EC_MAGCAL_SOFT_IRON: return "implausible_soft_iron";
    case EC_MAGCAL_FIT_FAILED: return "fit_failed";
    case EC_MAGCAL_UNCERTAIN: return "uncertain";
    case EC_MAGCAL_MODEL_TOO_SIMPLE: return "model_too_simple";
    default: return "unknown";
    }
}

ec_status ec_magcal_apply(const ec_magcal_result *fit, const float *mag_ut, size_t n,
                          float *calibrated_ut)
{
    samples s;
    size_t i;
    if (!fit || (n > 0 && (!mag_ut || !calibrated_ut))) return EC_ERR_NULL;
    fit_to_samples(fit, mag_ut, n, &s);
    for (i = 0; i < n; ++i) {
        float t[3];
        sample_raw(&s, i, t);
        calibrated_ut[3 * i] = t[0];
        calibrated_ut[3 * i + 1] = t[1];
        calibrated_ut[3 * i + 2] = t[2];
    }
    return EC_OK;
}

/* ---- the same fit and figures in bounded slices --------------------------------- */

enum {
    J_MEAN, J_R2, J_FOLD, J_SOLVE, J_ERR, J_COVER, J_DEV,
    J_WMEAN, J_WR2, J_WFOLD, J_WSOLVE, J_UNC, J_UNCFIN, J_DONE
};

static void job_finish(ec_magcal_job *j, ec_status st)
{
    j->status = st;
    j->phase = J_DONE;
}

ec_status ec_magcal_job_start(ec_magcal_job *j, int32_t model, const float *mag_ut, size_t n,
                              float field_ut)
{
    ec_status st;
    if (!j) return EC_ERR_NULL;
    memset(j, 0, sizeof *j);
    j->model = model;
    j->field_ut = field_ut;
    j->raw.b = mag_ut;
    j->raw.n = n;
    j->raw.scale = 1.0f;
    st = check_input(model, mag_ut, n, field_ut, j);
    j->phase = J_MEAN;
    if (st != EC_OK) job_finish(j, st);
    return st;
}

/* Advance one stage's pass over [next, next + budget); 1 when the pass ended. */
static int job_pass(ec_magcal_job *j, size_t budget, size_t *i0, size_t *i1)
{
    *i0 = j->next;
    *i1 = j->raw.n - j->next < budget ? j->raw.n : j->next + budget;
    j->next = *i1;
    if (j->next < j->raw.n) return 0;
    j->next = 0;
    return 1;
}

int ec_magcal_job_step(ec_magcal_job *j, size_t max_samples)
{
    const size_t n = j ? j->raw.n : 0;
    const size_t budget = max_samples ? max_samples : 1;
    size_t a, b;
    float c[3], l[9];
    if (!j || j->phase == J_DONE) return 0;
    switch (j->phase) {
    case J_MEAN:
        if (job_pass(j, budget, &a, &b), acc_sum(&j->raw, a, b, j->sum), j->next == 0) {
            set_centre(&j->raw, j->sum);
            j->acc = 0.0f;
            j->phase = J_R2;
        }
        break;
    case J_R2:
        if (job_pass(j, budget, &a, &b), acc_r2(&j->raw, a, b, &j->acc), j->next == 0) {
            if (!set_scale(&j->raw, j->acc)) {
                job_finish(j, EC_ERR_DEGENERATE);
                break;
            }
            qr_init(&j->q, qr_width(j->model));
            j->phase = J_FOLD;
        }
        break;
    case J_FOLD:
        if (job_pass(j, budget, &a, &b), fold_range(j->model, &j->raw, &j->q, a, b), j->next == 0)
            j->phase = J_SOLVE;
        break;
    case J_SOLVE:
        if (!solve_scaled(j->model, &j->q, c, l)) {
            job_finish(j, EC_ERR_DEGENERATE);
            break;
        }
        unscale(j->model, &j->raw, c, l, j->field_ut, &j->fit);
        j->fit.refined = 0;
        fit_to_samples(&j->fit, j->raw.b, n, &j->cal);
        j->acc = 0.0f;
        j->phase = J_ERR;
        break;
    case J_ERR:
        if (job_pass(j, budget, &a, &b), acc_fit_error(&j->fit, j->raw.b, a, b, &j->acc),
            j->next == 0) {
            j->fit.fit_error_pct = 50.0f * sqrtf(j->acc / (float)n);
            j->figures.fit_error_pct = j->fit.fit_error_pct;
            j->acc = 0.0f;
            j->phase = J_COVER;
        }
        break;
    case J_COVER:
        job_pass(j, budget, &a, &b);
        if (!acc_cover(&j->cal, a, b, j->occupied, &j->acc)) {
            job_finish(j, EC_ERR_NONFINITE);
            break;
        }
        if (j->next == 0) {
            j->figures.coverage_pct = count_regions(j->occupied);
            j->sum[0] = j->acc / (float)n; /* mean |Bc| */
            j->acc = 0.0f;
            j->phase = J_DEV;
        }
        break;
    case J_DEV:
        if (job_pass(j, budget, &a, &b), acc_dev2(&j->cal, a, b, j->sum[0], &j->acc),
            j->next == 0) {
            j->figures.field_spread_pct = 100.0f * sqrtf(j->acc / (float)n) / j->sum[0];
            j->sum[0] = j->sum[1] = j->sum[2] = 0.0f;
            j->phase = J_WMEAN;
        }
        break;
    case J_WMEAN:
        if (job_pass(j, budget, &a, &b), acc_sum(&j->cal, a, b, j->sum), j->next == 0) {
            set_centre(&j->cal, j->sum);
            j->acc = 0.0f;
            j->phase = J_WR2;
        }
        break;
    case J_WR2:
        if (job_pass(j, budget, &a, &b), acc_r2(&j->cal, a, b, &j->acc), j->next == 0) {
            j->figures.wobble_pct = NAN;
            if (n >= 4 && set_scale(&j->cal, j->acc)) {
                qr_init(&j->q, qr_width(4));
                j->phase = J_WFOLD;
            } else {
                j->q.w = 0; /* no wobble */
                j->phase = J_WSOLVE;
            }
        }
        break;
    case J_WFOLD:
        if (job_pass(j, budget, &a, &b), fold_range(4, &j->cal, &j->q, a, b), j->next == 0)
            j->phase = J_WSOLVE;
        break;
    case J_WSOLVE:
        if (j->q.w == 5 && solve_scaled(4, &j->q, c, l))
            j->figures.wobble_pct = wobble_pct(&j->cal, c, j->fit.field_ut);
        fit_to_params(&j->fit, &j->raw, j->th);
        memset(j->jtj, 0, sizeof j->jtj);
        memset(j->jtr, 0, sizeof j->jtr);
        j->acc = 0.0f;
        j->phase = (int)n > n_params(j->model) ? J_UNC : J_UNCFIN;
        break;
    case J_UNC:
        if (job_pass(j, budget, &a, &b),
            lm_acc(j->model, &j->raw, j->th, a, b, j->jtj, j->jtr, &j->acc), j->next == 0)
            j->phase = J_UNCFIN;
        break;
    case J_UNCFIN:
        lm_symmetrise(j->jtj, n_params(j->model));
        if (!uncertainty_finish(&j->fit, j->raw.scale, n, j->jtj, j->acc, &j->figures))
            j->figures.hard_iron_sigma_ut = j->figures.soft_iron_sigma =
                j->figures.heading_sigma_deg = INFINITY;
        job_finish(j, EC_OK);
        break;
    default:
        job_finish(j, EC_ERR_MODE);
        break;
    }
    return j->phase != J_DONE;
}

/* ---- internal entry points for aided.c (magcal_internal.h) ----------------------- */

#include "magcal_internal.h"

int ec__mc_normalise(ec__magcal_samples *s) { return samples_normalise(s); }
void ec__mc_sample_p(const ec__magcal_samples *s, size_t i, float p[3]) { sample_p(s, i, p); }
int ec__mc_n_params(int32_t model) { return n_params(model); }
void ec__mc_params_to_l(int32_t model, const float *th, float l[9]) { params_to_l(model, th, l); }
void ec__mc_fit_to_params(const ec_magcal_result *fit, const ec__magcal_samples *s, float *th)
{
    fit_to_params(fit, s, th);
}
void ec__mc_unscale(int32_t model, const ec__magcal_samples *s, const float c[3],
                    const float l[9], float field_ut, ec_magcal_result *out)
{
    unscale(model, s, c, l, field_ut, out);
}
int ec__mc_cholesky_factor(float *m, int np) { return cholesky_factor(m, np); }
void ec__mc_cholesky_apply(const float *m, int np, const float *y, float *x)
{
    cholesky_apply(m, np, y, x);
}
void ec__mc_sym3_eigen(const float a[9], float d[3], float v[9]) { sym3_eigen(a, d, v); }
float ec__mc_fit_error_pct(const ec_magcal_result *fit, const float *mag, size_t n)
{
    return fit_error_pct(fit, mag, n);
}
float ec__mc_det3(const float m[9]) { return det3(m); }

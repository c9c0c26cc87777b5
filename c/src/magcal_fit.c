/*
 * The algebraic magnetic calibration fits (4, 7 and 10 elements); the
 * models, the method and the acceptance bounds are documented in
 * ecompass/magcal.h.
 *
 * Units inside: samples are mapped to p = (T(b) - centre) / scale, with T
 * the identity (raw data) or a calibration (quality figures), centre their
 * mean and scale their RMS radius about it, so every quantity is O(1).
 */
#include "magcal_internal.h"

#include <math.h>
#include <string.h>

/* ---- sample normalisation --------------------------------------------------- */

/* Sum of T(b_i) over [i0, i1). */
void ec_mc_acc_sum(const ec_magcal_sample_set *s, size_t i0, size_t i1, float sum[3])
{
    size_t i;
    for (i = i0; i < i1; ++i) {
        float t[3];
        ec_mc_sample_raw(s, i, t);
        sum[0] += t[0], sum[1] += t[1], sum[2] += t[2];
    }
}

/* Add |T(b_i) - centre|^2 over [i0, i1) into *r2 (scale must be 1). The
 * acc_* functions add into a running sum so that a pass split into slices
 * rounds exactly as the pass in one go. */
void ec_mc_acc_r2(const ec_magcal_sample_set *s, size_t i0, size_t i1, float *r2)
{
    const float k = 1.0f / s->scale;
    size_t i;
    for (i = i0; i < i1; ++i) {
        float p[3];
        ec_mc_sample_pk(s, i, k, p);
        *r2 += p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    }
}

void ec_mc_set_centre(ec_magcal_sample_set *s, const float sum[3])
{
    int k;
    for (k = 0; k < 3; ++k) s->centre[k] = sum[k] / (float)s->n;
    s->scale = 1.0f;
}

int ec_mc_set_scale(ec_magcal_sample_set *s, float r2)
{
    s->scale = sqrtf(r2 / (float)s->n);
    return s->scale > 0.0f && isfinite(s->scale);
}

/* Centre (mean) and scale (RMS radius about it); 0 if degenerate. */
int ec_mc_normalise(ec_magcal_sample_set *s)
{
    float sum[3] = {0.0f, 0.0f, 0.0f}, r2 = 0.0f;
    ec_mc_acc_sum(s, 0, s->n, sum);
    ec_mc_set_centre(s, sum);
    ec_mc_acc_r2(s, 0, s->n, &r2);
    return ec_mc_set_scale(s, r2);
}

/* ---- incremental QR by blocked Householder reflections -------------------- */

/* The design rows are folded EC_MC_FOLD_ROWS at a time, so no design
 * matrix is stored; the fold stays in this file so that it inlines into the
 * per-sample loop. One reflection per column zeroes a block's column below
 * R's diagonal: a square root and a division per column and block, where a
 * Givens rotation per row and column took a square root and two divisions,
 * and about half the multiply-adds (2 (k + 1) against 4 k per entry). */

typedef ec_magcal_qr_state qr;

void ec_mc_qr_init(ec_magcal_qr_state *q, int w)
{
    memset(q, 0, sizeof *q);
    q->w = w;
}

/* R' = the triangular factor of [R; B], B held by column (b[col][row];
 * overwritten). A block of fewer rows is padded with zero rows, which
 * change no sum, so every block runs the loops of one known length. R's
 * diagonal stays >= 0. */
static void ec_mc_qr_fold_block(ec_magcal_qr_state *q, float b[][EC_MC_FOLD_ROWS])
{
    const int w = q->w;
    int i, j, r;
    for (i = 0; i < w; ++i) {
        const float a = q->r[i][i]; /* >= 0 */
        float bi[EC_MC_FOLD_ROWS], sig = 0.0f, norm, v0, tau;
        for (r = 0; r < EC_MC_FOLD_ROWS; ++r) bi[r] = b[i][r], sig += bi[r] * bi[r];
        if (sig == 0.0f) continue; /* nothing below the diagonal */
        /* H = I - tau v v^T, v = (a + norm, b[i]): H (a, b[i]) = (-norm, 0);
         * the row is negated after it, so the diagonal ends at +norm. */
        norm = sqrtf(a * a + sig);
        v0 = a + norm; /* no cancellation: a >= 0 */
        tau = 1.0f / (norm * v0);
        q->r[i][i] = norm;
        for (j = i + 1; j < w; ++j) {
            float *bj = b[j], d = v0 * q->r[i][j], f;
            for (r = 0; r < EC_MC_FOLD_ROWS; ++r) d += bi[r] * bj[r];
            f = d * tau;
            q->r[i][j] = f * v0 - q->r[i][j];
            for (r = 0; r < EC_MC_FOLD_ROWS; ++r) bj[r] -= f * bi[r];
        }
    }
}

/* Smallest right singular vector of the w x w triangular R, by inverse
 * iteration x <- (R^T R)^-1 x with two triangular solves; tiny pivots are
 * lifted to keep the solves finite (they mark the null direction). */
static void ec_mc_qr_null_vector(const ec_magcal_qr_state *q, float *x)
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
static int ec_mc_qr_solve_ls(const ec_magcal_qr_state *q, float *x)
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

/* ---- the fits --------------------------------------------------------------- */

/* Fold the design rows of samples [i0, i1) into q (ec_mc_qr_init(q,
 * ec_mc_qr_width)), in blocks of EC_MC_FOLD_ROWS from i0 and a shorter one
 * at i1. A pass split into ranges that start at multiples of
 * EC_MC_FOLD_ROWS forms the same blocks, so it rounds as the pass in one go. */
void ec_mc_fold_range(int32_t model, const ec_magcal_sample_set *s, ec_magcal_qr_state *q, size_t i0, size_t i1)
{
    float b[QR_MAX][EC_MC_FOLD_ROWS];
    /* the quadric's own scale: see EC_MC_QUADRIC_SCALE */
    const float k = model == 4 ? 1.0f / s->scale : EC_MC_QUADRIC_SCALE * (1.0f / s->scale);
    size_t i = i0;
    while (i < i1) {
        const int nb = i1 - i < EC_MC_FOLD_ROWS ? (int)(i1 - i) : EC_MC_FOLD_ROWS;
        int r;
        for (r = 0; r < nb; ++r, ++i) {
            float p[3];
            int m = 0;
            ec_mc_sample_pk(s, i, k, p);
            if (model == 4) { /* |p|^2 = 2 p.c + (r^2 - |c|^2): linear in (c, k) */
                b[0][r] = 2.0f * p[0], b[1][r] = 2.0f * p[1], b[2][r] = 2.0f * p[2];
                b[3][r] = 1.0f, b[4][r] = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
            } else { /* quadric monomials x2 y2 z2 [xy xz yz] x y z 1 */
                b[m++][r] = p[0] * p[0], b[m++][r] = p[1] * p[1], b[m++][r] = p[2] * p[2];
                if (model == 10)
                    b[m++][r] = p[0] * p[1], b[m++][r] = p[0] * p[2], b[m++][r] = p[1] * p[2];
                b[m++][r] = p[0], b[m++][r] = p[1], b[m++][r] = p[2], b[m++][r] = 1.0f;
            }
        }
        for (r = nb; r < EC_MC_FOLD_ROWS; ++r) {
            int m;
            for (m = 0; m < q->w; ++m) b[m][r] = 0.0f;
        }
        ec_mc_qr_fold_block(q, b);
    }
}

/* From a factor whose quadric monomials were formed of qs p, in scaled
 * units: centre c and symmetric L with |L (p - c)| = 1 on the fitted
 * ellipsoid. Returns 0 when no ellipsoid fits. */
int ec_mc_solve_scaled_at(int32_t model, const ec_magcal_qr_state *q, float qs, float c[3],
                          float l[9])
{
    float x[QR_MAX];
    int k;
    for (k = 0; k < 9; ++k) l[k] = (k % 4 == 0) ? 1.0f : 0.0f;
    if (model == 4) {
        if (!ec_mc_qr_solve_ls(q, x)) return 0;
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
        ec_mc_qr_null_vector(q, x);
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
        ec_mc_sym3_eigen(a, ev, evec);
        if (!(ev[0] > 0.0f && ev[1] > 0.0f && ev[2] > 0.0f)) return 0; /* not an ellipsoid */
        {
            const float mg[3] = {-0.5f * g[0], -0.5f * g[1], -0.5f * g[2]};
            if (!ec_mc_solve3(a, mg, c)) return 0; /* centre: A c = -g/2 */
        }
        /* (p - c)^T A (p - c) = c^T A c - h = kk */
        kk = -h;
        for (k = 0; k < 3; ++k)
            kk += c[k] * (a[3 * k] * c[0] + a[3 * k + 1] * c[1] + a[3 * k + 2] * c[2]);
        if (!(kk > 0.0f)) return 0;
        for (k = 0; k < 3; ++k) root[k] = qs * sqrtf(ev[k] / kk);
        ec_mc_sym3_compose(root, evec, l); /* L = sqrt(A / kk), symmetric */
        for (k = 0; k < 3; ++k) c[k] *= 1.0f / qs; /* back to p units */
        return isfinite(l[0] + l[4] + l[8] + c[0] + c[1] + c[2]);
    }
}

/* The folded factor (monomials of EC_MC_QUADRIC_SCALE p). */
int ec_mc_solve_scaled(int32_t model, const ec_magcal_qr_state *q, float c[3], float l[9])
{
    return ec_mc_solve_scaled_at(model, q, EC_MC_QUADRIC_SCALE, c, l);
}

/* The factor of the quadric's monomials formed of t times the scale, in
 * place: a degree-d monomial's column is t^d times the folded one, and R
 * diag(t^d) is the factor of the scaled design (column scaling keeps R
 * triangular). */
void ec_mc_qr_rescale(int32_t model, ec_magcal_qr_state *q, float t)
{
    const float t2 = t * t;
    const int nq = model == 10 ? 6 : 3; /* quadratic columns, then 3 linear, 1 constant */
    int i, j;
    for (i = 0; i < q->w; ++i)
        for (j = i; j < q->w; ++j) q->r[i][j] *= j < nq ? t2 : j < nq + 3 ? t : 1.0f;
}

/* The geometric refinement's cost of (c, L) as its 10-element parameters
 * (L symmetric): sum (|L (p_i - c)| - 1)^2, as ec_mc_lm_acc rounds it. */
static EC_I_ALWAYS_INLINE float ec_mc_geo_term(const float p[3], const float c[3], const float l[9])
{
    const float d0 = p[0] - c[0], d1 = p[1] - c[1], d2 = p[2] - c[2];
    const float u0 = l[0] * d0 + l[1] * d1 + l[2] * d2;
    const float u1 = l[1] * d0 + l[4] * d1 + l[5] * d2;
    const float u2 = l[2] * d0 + l[5] * d1 + l[8] * d2;
    const float r = sqrtf(u0 * u0 + u1 * u1 + u2 * u2) - 1.0f;
    return r * r;
}

/* Both quadrics' costs in one pass over [i0, i1) (a NULL cost is skipped). */
void ec_mc_acc_geo_costs(const ec_magcal_sample_set *s, const float ca[3], const float la[9],
                         float *cost_a, const float cb[3], const float lb[9], float *cost_b,
                         size_t i0, size_t i1)
{
    const float k = 1.0f / s->scale;
    size_t i;
    for (i = i0; i < i1; ++i) {
        float p[3];
        ec_mc_sample_pk(s, i, k, p);
        if (cost_a) *cost_a += ec_mc_geo_term(p, ca, la);
        if (cost_b) *cost_b += ec_mc_geo_term(p, cb, lb);
    }
}

int ec_mc_pick_quadric(int ok_a, float cost_a, int ok_b, float cost_b)
{
    if (!ok_b) return ok_a ? 0 : -1;
    return ok_a && !(cost_b < cost_a) ? 0 : 1; /* ties and NaN keep the first */
}

int ec_mc_fit_scaled(int32_t model, const ec_magcal_sample_set *s, float c[3], float l[9])
{
    ec_magcal_qr_state q;
    ec_mc_qr_init(&q, ec_mc_qr_width(model));
    ec_mc_fold_range(model, s, &q, 0, s->n);
    if (model == 10) { /* both scales, the better geometric fit (EC_MC_QUADRIC_SCALE_ALT) */
        float cb[3], lb[9], cost_a = 0.0f, cost_b = 0.0f;
        const int ok_a = ec_mc_solve_scaled(model, &q, c, l);
        int ok_b, pick;
        ec_mc_qr_rescale(model, &q, EC_MC_QUADRIC_SCALE_ALT / EC_MC_QUADRIC_SCALE);
        ok_b = ec_mc_solve_scaled_at(model, &q, EC_MC_QUADRIC_SCALE_ALT, cb, lb);
        ec_mc_acc_geo_costs(s, c, l, ok_a ? &cost_a : NULL, cb, lb, ok_b ? &cost_b : NULL, 0, s->n);
        pick = ec_mc_pick_quadric(ok_a, cost_a, ok_b, cost_b);
        if (pick == 1) memcpy(c, cb, sizeof cb), memcpy(l, lb, sizeof lb);
        return pick >= 0;
    }
    return ec_mc_solve_scaled(model, &q, c, l);
}

/* From scaled (c, L) to uT; det W^-1 = 1 or |Bc| = field_ut. */
int ec_mc_unscale(int32_t model, const ec_magcal_sample_set *s, const float c[3], const float l[9],
                  float field_ut, ec_magcal_result *out)
{
    const float det = ec_mc_det3(l); /* > 0: L is positive definite */
    const float b_scaled = 1.0f / ec_i_cbrt_pos(det);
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
    {
        float sum = out->hard_iron_ut.x + out->hard_iron_ut.y + out->hard_iron_ut.z + b_ut;
        for (i = 0; i < 9; ++i) sum += out->inv_soft_iron.m[i / 3][i % 3];
        return isfinite(sum) && isfinite(out->field_ut); /* an inf or NaN anywhere fails */
    }
}

void ec_mc_fit_to_samples(const ec_magcal_result *fit, const float *mag, size_t n, ec_magcal_sample_set *s)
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
void ec_mc_acc_fit_error(const ec_magcal_result *fit, const float *mag, size_t i0, size_t i1,
                         float *sum)
{
    ec_magcal_sample_set s;
    const float inv_b2 = 1.0f / (fit->field_ut * fit->field_ut); /* no division a sample */
    size_t i;
    ec_mc_fit_to_samples(fit, mag, i1, &s);
    for (i = i0; i < i1; ++i) {
        float t[3], e;
        ec_mc_sample_raw(&s, i, t);
        e = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) * inv_b2 - 1.0f;
        *sum += e * e;
    }
}

/* 50 sqrt(mean((|Bc|^2 - B^2)^2)) / B^2 */
float ec_mc_fit_error_pct(const ec_magcal_result *fit, const float *mag, size_t n)
{
    float sum = 0.0f;
    ec_mc_acc_fit_error(fit, mag, 0, n, &sum);
    return 50.0f * sqrtf(sum / (float)n);
}

ec_status ec_mc_check_input(int32_t model, const float *mag, size_t n, float field_ut,
                            const void *out)
{
    size_t i;
    if (!out || (n > 0 && !mag)) return EC_ERR_NULL;
    if (model != 4 && model != 7 && model != 10) return EC_ERR_MODEL;
    if (!(field_ut >= 0.0f) || !isfinite(field_ut)) return EC_ERR_FIELD;
    if (n < (size_t)model) return EC_ERR_TOO_FEW;
    for (i = 0; i < 3 * n; ++i)
        if (!isfinite(mag[i])) return EC_ERR_NONFINITE;
    return EC_OK;
}

ec_status ec_magcal_fit_algebraic(ec_magcal_model model, const float *mag_ut, size_t n,
                                  float field_ut, ec_magcal_result *out)
{
    ec_magcal_sample_set s;
    float c[3], l[9];
    const ec_status st = ec_mc_check_input((int32_t)model, mag_ut, n, field_ut, out);
    if (st != EC_OK) return st;
    memset(&s, 0, sizeof s);
    s.b = mag_ut;
    s.n = n;
    if (!ec_mc_normalise(&s) || !ec_mc_fit_scaled((int32_t)model, &s, c, l) ||
        !ec_mc_unscale((int32_t)model, &s, c, l, field_ut, out))
        return EC_ERR_DEGENERATE;
    out->refined = 0;
    out->fit_error_pct = ec_mc_fit_error_pct(out, mag_ut, n);
    return EC_OK;
}

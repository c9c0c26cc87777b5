/* Each sensor error term alone against its definition (sensor.h), with
 * expectations computed here in double, never taken from the core. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/sensor.h"

#define N 20000

static float xa[N * 3], xm[N * 3], ya[N * 3], ym[N * 3];

/* Deterministic true readings in [-1, 1] g and [-60, 60] uT. */
static void truth(void)
{
    uint32_t s = 12345u;
    int i;
    for (i = 0; i < N * 3; ++i) {
        s = s * 1664525u + 1013904223u;
        xa[i] = (float)((double)(s >> 8) / 16777216.0 * 2.0 - 1.0);
        xm[i] = 60.0f * xa[i];
    }
}

static ec_status run(const ec_sensor_model *a, const ec_sensor_model *m, uint64_t seed,
                     uint8_t *clip)
{
    ec_rng rng;
    float walk[6] = {0};
    memcpy(ya, xa, sizeof ya);
    memcpy(ym, xm, sizeof ym);
    ec_sensor_seed(&rng, seed);
    return ec_sensor_apply(ya, ym, N, a, m, &rng, walk, clip);
}

static void test_ideal_is_identity(void)
{
    CHECK(ec_sensor_is_ideal(&EC_SENSOR_IDEAL));
    CHECK(run(&EC_SENSOR_IDEAL, &EC_SENSOR_IDEAL, 1, NULL) == EC_OK);
    CHECK(memcmp(ya, xa, sizeof ya) == 0 && memcmp(ym, xm, sizeof ym) == 0);
}

static void test_bias_and_scale(void)
{
    ec_sensor_model a = EC_SENSOR_IDEAL, m = EC_SENSOR_IDEAL;
    double sa[3] = {0}, sm[3] = {0}, num[3] = {0}, den[3] = {0};
    int i, k;
    a.bias.x = 0.02f, a.bias.y = -0.01f, a.bias.z = 0.005f;
    a.noise_rms = 0.003f;
    m.scale_error.x = 0.03f, m.scale_error.y = -0.02f, m.scale_error.z = 0.01f;
    m.noise_rms = 0.3f;
    CHECK(run(&a, &m, 7, NULL) == EC_OK);
    for (i = 0; i < N; ++i)
        for (k = 0; k < 3; ++k) {
            sa[k] += (double)ya[3 * i + k] - (double)xa[3 * i + k];
            num[k] += (double)ym[3 * i + k] * (double)xm[3 * i + k];
            den[k] += (double)xm[3 * i + k] * (double)xm[3 * i + k];
            sm[k] += 0.0;
        }
    /* mean of N noisy differences: 5 sigma/sqrt(N) = 1.1e-4 g */
    CHECK_NEAR(sa[0] / N, 0.02, 1.1e-4);
    CHECK_NEAR(sa[1] / N, -0.01, 1.1e-4);
    CHECK_NEAR(sa[2] / N, 0.005, 1.1e-4);
    /* gain by least squares through 0: sigma/(rms x sqrt N) = 0.3/(34.6*141) */
    CHECK_NEAR(num[0] / den[0], 1.03, 5.0 * 6.2e-5);
    CHECK_NEAR(num[1] / den[1], 0.98, 5.0 * 6.2e-5);
    CHECK_NEAR(num[2] / den[2], 1.01, 5.0 * 6.2e-5);
    (void)sm;
}

/* Solve the 3x3 normal equations (X'X) a = X'y by Cramer's rule. */
static void solve3(double A[3][3], const double b[3], double x[3])
{
    double d = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
               A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
               A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    int c, i, j;
    for (c = 0; c < 3; ++c) {
        double M[3][3];
        for (i = 0; i < 3; ++i)
            for (j = 0; j < 3; ++j) M[i][j] = j == c ? b[i] : A[i][j];
        x[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / d;
    }
}

static void test_misalignment_by_regression(void)
{
    static const float MIS[3][3] = {{1.0f, 0.01f, -0.02f}, {0.015f, 0.995f, 0.005f},
                                    {-0.01f, 0.02f, 1.002f}};
    ec_sensor_model m = EC_SENSOR_IDEAL;
    double XtX[3][3] = {{0}}, Xty[3][3] = {{0}};
    int i, j, k, r;
    memcpy(m.misalignment.m, MIS, sizeof MIS);
    m.noise_rms = 0.1f;
    CHECK(run(&EC_SENSOR_IDEAL, &m, 3, NULL) == EC_OK);
    for (i = 0; i < N; ++i)
        for (j = 0; j < 3; ++j)
            for (k = 0; k < 3; ++k) {
                XtX[j][k] += (double)xm[3 * i + j] * xm[3 * i + k];
                Xty[j][k] += (double)xm[3 * i + k] * ym[3 * i + j]; /* row j of M */
            }
    for (r = 0; r < 3; ++r) {
        double row[3];
        solve3(XtX, Xty[r], row);
        for (k = 0; k < 3; ++k) CHECK_NEAR(row[k], MIS[r][k], 1e-4); /* ~5 sigma */
    }
}

static void test_noise_rms(void)
{
    ec_sensor_model a = EC_SENSOR_IDEAL;
    double ss = 0.0, chi_lo, chi_hi;
    int i;
    a.noise_rms = 0.004f;
    CHECK(run(&a, &EC_SENSOR_IDEAL, 11, NULL) == EC_OK);
    for (i = 0; i < N * 3; ++i) ss += ((double)ya[i] - xa[i]) * ((double)ya[i] - xa[i]);
    /* sample variance of 3N normals: relative sd sqrt(2/3N) = 0.58 %; 5 sd */
    chi_lo = 0.004 * 0.004 * (1.0 - 5.0 * 0.00577);
    chi_hi = 0.004 * 0.004 * (1.0 + 5.0 * 0.00577);
    CHECK(ss / (3.0 * N) > chi_lo && ss / (3.0 * N) < chi_hi);
    CHECK(memcmp(ym, xm, sizeof ym) == 0); /* the other sensor untouched */
}

static void test_saturation_and_quantisation(void)
{
    ec_sensor_model m = EC_SENSOR_IDEAL;
    static uint8_t clip[N];
    int i, inside = 0, flagged = 0, bad_flag = 0;
    double worst_q = 0.0, worst_round = 0.0;
    m.range = 40.0f;
    m.lsb = 0.15f;
    CHECK(run(&EC_SENSOR_IDEAL, &m, 5, clip) == EC_OK);
    for (i = 0; i < N; ++i) {
        int k, over = 0;
        for (k = 0; k < 3; ++k) {
            const double x = xm[3 * i + k], y = ym[3 * i + k];
            const double q = y / 0.15 - floor(y / 0.15 + 0.5);
            if (fabs(x) > 40.0 + 0.075) {
                over = 1;
                CHECK(fabs(y) == 40.0 && y * x > 0.0);
            } else if (fabs(x) < 40.0 - 0.075) {
                ++inside;
                if (fabs(q) > worst_q) worst_q = fabs(q);
                if (fabs(y - x) > worst_round) worst_round = fabs(y - x);
            }
        }
        flagged += clip[i];
        if (over && !clip[i]) ++bad_flag;
    }
    CHECK(inside > 0 && flagged > 0 && bad_flag == 0);
    CHECK(worst_q < 1e-3);                /* every output a multiple of the LSB */
    CHECK(worst_round <= 0.075 + 1e-5);   /* at most half an LSB away */
    CHECK(worst_round > 0.07);            /* and the step really is the LSB */
}

static void test_bias_walk_variance(void)
{
    /* after k steps, var(w) = k sigma_w^2: check at the last sample over many runs */
    ec_sensor_model a = EC_SENSOR_IDEAL;
    float acc[3 * 100], mag[3 * 100];
    double ss = 0.0;
    int run_i, k;
    a.bias_walk = 0.001f;
    for (run_i = 0; run_i < 400; ++run_i) {
        ec_rng rng;
        float walk[6] = {0};
        memset(acc, 0, sizeof acc);
        memset(mag, 0, sizeof mag);
        ec_sensor_seed(&rng, (uint64_t)run_i + 1000u);
        CHECK(ec_sensor_apply(acc, mag, 100, &a, &EC_SENSOR_IDEAL, &rng, walk, NULL) == EC_OK);
        for (k = 0; k < 3; ++k) ss += (double)acc[3 * 99 + k] * acc[3 * 99 + k];
    }
    /* 1200 draws of N(0, 100 sigma^2): relative sd sqrt(2/1200) = 4.1 %; 5 sd */
    CHECK_NEAR(ss / 1200.0 / (100.0 * 1e-6), 1.0, 0.204);
}

static void test_chunks_and_errors(void)
{
    ec_sensor_model a = EC_SENSOR_IDEAL, bad;
    ec_rng r1, r2, before;
    float w1[6] = {0}, w2[6] = {0};
    static float a1[300], m1[300], a2[300], m2[300];
    memcpy(a1, xa, sizeof a1), memcpy(m1, xm, sizeof m1);
    memcpy(a2, xa, sizeof a2), memcpy(m2, xm, sizeof m2);
    a.noise_rms = 0.01f, a.bias_walk = 0.001f, a.lsb = 0.001f;
    ec_sensor_seed(&r1, 9), ec_sensor_seed(&r2, 9);
    CHECK(ec_sensor_apply(a1, m1, 100, &a, &a, &r1, w1, NULL) == EC_OK);
    CHECK(ec_sensor_apply(a2, m2, 37, &a, &a, &r2, w2, NULL) == EC_OK);
    CHECK(ec_sensor_apply(a2 + 111, m2 + 111, 63, &a, &a, &r2, w2, NULL) == EC_OK);
    CHECK(memcmp(a1, a2, sizeof a1) == 0 && memcmp(m1, m2, sizeof m1) == 0);
    CHECK(memcmp(w1, w2, sizeof w1) == 0);
    before = r1;
    bad = a, bad.noise_rms = -1.0f;
    CHECK(ec_sensor_apply(a1, m1, 100, &bad, &a, &r1, w1, NULL) == EC_ERR_NOISE);
    bad = a, bad.bias_walk = NAN;
    CHECK(ec_sensor_apply(a1, m1, 100, &a, &bad, &r1, w1, NULL) == EC_ERR_NOISE);
    bad = a, bad.scale_error.y = -1.0f;
    CHECK(ec_sensor_check(&bad) == EC_ERR_CONFIG);
    bad = a, bad.range = -1.0f;
    CHECK(ec_sensor_check(&bad) == EC_ERR_CONFIG);
    bad = a, bad.misalignment.m[1][2] = INFINITY;
    CHECK(ec_sensor_check(&bad) == EC_ERR_CONFIG);
    CHECK(memcmp(&before, &r1, sizeof before) == 0 && memcmp(a1, a2, sizeof a1) == 0);
    CHECK(ec_sensor_apply(a1, m1, 1, &a, &a, NULL, w1, NULL) == EC_ERR_NULL);
    CHECK(ec_sensor_seed(NULL, 1) == EC_ERR_NULL);
}

/* Counts by the rule of docs/simulation.md: the expected values are typed
 * here from the rule (ties to even, clamp, flag), not computed by the core. */
static void test_counts(void)
{
    /* at 10 counts/uT: 0.05 -> 0.5 -> 0; 0.15 -> 1.5 -> 2; 0.25 -> 2.5 -> 2; -0.25 -> -2 */
    const float v[6 * 3] = {0.05f, 0.15f, 0.25f,    -0.25f, -0.35f, 3276.7f,
                            3276.75f, 0.0f, 0.0f,   0.0f, -3276.8f, 0.0f,
                            0.0f, 0.0f, -3276.86f,  NAN, 0.0f, 0.0f};
    /* float32(0.35) x 10 rounds to 3.5 exactly in float32: a tie, to even 4 */
    const int16_t want[6 * 3] = {0, 2, 2,  -2, -4, 32767,  32767, 0, 0,  0, -32768, 0,
                                 0, 0, -32768,  -32768, 0, 0};
    const uint8_t want_sat[6] = {7, 0, 1, 0, 1, 1};
    int16_t c[6 * 3];
    uint8_t sat[6] = {7, 0, 0, 0, 0, 0};  /* row 0 already flagged: left alone */
    int i;
    CHECK(ec_sensor_counts(v, 6, 10.0f, c, sat) == EC_OK);
    for (i = 0; i < 6 * 3; ++i) CHECK(c[i] == want[i]);
    for (i = 0; i < 6; ++i) CHECK(sat[i] == want_sat[i]);
    /* the product is float32: 4096 counts/g of 1/3 g is 1365.33 -> 1365 */
    {
        const float third[3] = {1.0f / 3.0f, -1.0f / 3.0f, 2.0f};
        int16_t t[3];
        CHECK(ec_sensor_counts(third, 1, 4096.0f, t, NULL) == EC_OK);
        CHECK(t[0] == 1365 && t[1] == -1365 && t[2] == 8192);
    }
    /* bad scales and pointers: nothing written */
    memset(c, 0x55, sizeof c);
    CHECK(ec_sensor_counts(v, 6, 0.0f, c, sat) == EC_ERR_SCALE);
    CHECK(ec_sensor_counts(v, 6, -1.0f, c, sat) == EC_ERR_SCALE);
    CHECK(ec_sensor_counts(v, 6, NAN, c, sat) == EC_ERR_SCALE);
    CHECK(ec_sensor_counts(v, 6, INFINITY, c, sat) == EC_ERR_SCALE);
    CHECK(ec_sensor_counts(v, 6, 2.0e9f, c, sat) == EC_ERR_SCALE);
    CHECK(ec_sensor_counts(NULL, 6, 10.0f, c, sat) == EC_ERR_NULL);
    CHECK(ec_sensor_counts(v, 6, 10.0f, NULL, sat) == EC_ERR_NULL);
    for (i = 0; i < 6 * 3; ++i) CHECK(c[i] == 0x5555);
    CHECK(ec_sensor_counts(NULL, 0, 10.0f, NULL, NULL) == EC_OK);
}

int main(void)
{
    truth();
    test_ideal_is_identity();
    test_bias_and_scale();
    test_misalignment_by_regression();
    test_noise_rms();
    test_saturation_and_quantisation();
    test_bias_walk_variance();
    test_chunks_and_errors();
    test_counts();
    return CHECK_REPORT("test_sensor");
}

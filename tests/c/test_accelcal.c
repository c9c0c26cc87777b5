/* Accelerometer calibration in C: six poses give offset and per-axis scale
 * exactly; the ellipsoid fit of static samples recovers offset 0.03 g,
 * scale +-3 % and cross-axis 1 % to a tenth of their size; bad input. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "ecompass/accelcal.h"
#include "ecompass/sim.h"

#define N 400

static float ang[4 * N], acc[3 * N], mag[3 * N];
static int16_t cnt[6 * N];
static uint8_t sat[N];

/* The simulated board: r = A g + b, A symmetric. */
static const float A[3][3] = {{1.03f, 0.01f, -0.01f}, {0.01f, 0.97f, 0.01f}, {-0.01f, 0.01f, 1.02f}};
static const float B[3] = {0.03f, -0.03f, 0.03f};

static void distort(const float *g, float *r)
{
    int i;
    for (i = 0; i < 3; ++i) r[i] = A[i][0] * g[0] + A[i][1] * g[1] + A[i][2] * g[2] + B[i];
}

int main(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_out o = {ang, ang + N, ang + 2 * N, ang + 3 * N, acc, mag, cnt, cnt + 3 * N, sat};
    ec_accelcal_result r;
    float poses[18], worst_b = 0.0f, worst_scale = 0.0f, worst_cross = 0.0f;
    size_t i;
    int k, j;
    /* six poses: axis k down (+g on it, gravity-positive) and up */
    for (k = 0; k < 3; ++k) {
        float e[3] = {0.0f, 0.0f, 0.0f};
        e[k] = 1.0f;
        distort(e, poses + 3 * (2 * k));
        e[k] = -1.0f;
        distort(e, poses + 3 * (2 * k + 1));
    }
    CHECK(ec_accelcal_six_pose(poses, &r) == EC_OK);
    CHECK(r.model == 6);
    CHECK_NEAR(r.offset.x, 0.03, 1e-6);
    CHECK_NEAR(r.offset.y, -0.03, 1e-6);
    CHECK_NEAR(r.offset.z, 0.03, 1e-6);
    /* per-axis scale: the norm of each channel's column of A (cross-axis
     * makes a channel see a little of the other axes) */
    for (k = 0; k < 3; ++k) {
        const double s = sqrt((double)(A[k][0] * A[k][0] + A[k][1] * A[k][1] + A[k][2] * A[k][2]));
        CHECK_NEAR(r.gain.m[k][k], 1.0 / s, 1e-5);
    }
    CHECK(r.gain.m[0][1] == 0.0f && r.reasons == 0u);
    /* ellipsoid fit of static samples over the sphere, 0.005 g of noise */
    cfg.accel_noise_g = 0.005f;
    ec_sim_rng_seed(&rng, 3u);
    CHECK(ec_sim_batch_random(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, N, &rng, &o) == EC_OK);
    for (i = 0; i < N; ++i) {
        float g[3];
        memcpy(g, acc + 3 * i, sizeof g);
        distort(g, acc + 3 * i);
    }
    CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_10, acc, N, &r) == EC_OK);
    CHECK(r.model == 10 && r.reasons == 0u && r.n_samples == N);
    {
        const float b[3] = {r.offset.x, r.offset.y, r.offset.z};
        for (k = 0; k < 3; ++k) {
            const float e = fabsf(b[k] - B[k]);
            worst_b = e > worst_b ? e : worst_b;
        }
    }
    for (k = 0; k < 3; ++k) /* K A = I: the gain undoes scale and cross-axis */
        for (j = 0; j < 3; ++j) {
            const float ka = r.gain.m[k][0] * A[0][j] + r.gain.m[k][1] * A[1][j] + r.gain.m[k][2] * A[2][j];
            const float e = fabsf(ka - (k == j ? 1.0f : 0.0f));
            float *worst = k == j ? &worst_scale : &worst_cross;
            *worst = e > *worst ? e : *worst;
        }
    printf("ellipsoid fit: offset error %.4f g (of 0.03), scale error %.4f (of 0.03), cross-axis "
           "error %.4f (of 0.01), fit error %.2f %%, coverage %.0f %%\n", (double)worst_b,
           (double)worst_scale, (double)worst_cross, (double)r.fit_error_pct, (double)r.coverage_pct);
    /* each to a tenth of its size */
    CHECK(worst_b <= 0.003f && worst_scale <= 0.003f && worst_cross <= 0.001f);
    /* apply: |a| = 1 at rest */
    {
        float c[3];
        CHECK(ec_accelcal_apply(acc, 1, &r, c) == EC_OK);
        CHECK_NEAR(sqrt((double)(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])), 1.0, 0.02);
    }
    /* model 7 leaves the cross-axis out */
    CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_7, acc, N, &r) == EC_OK);
    CHECK(r.model == 7 && r.gain.m[0][1] == 0.0f);
    /* a hemisphere of directions (gravity within 90 deg of one axis' down)
     * is too little coverage */
    {
        size_t m = 0;
        for (i = 0; i < N; ++i)
            if (acc[3 * i + 2] > 0.3f) memmove(acc + 3 * m++, acc + 3 * i, 3 * sizeof(float));
        CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_10, acc, m, &r) == EC_OK);
        CHECK((r.reasons & EC_ACCELCAL_LOW_COVERAGE) != 0u);
        CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_10, acc, 20, &r) == EC_OK);
        CHECK((r.reasons & EC_ACCELCAL_TOO_FEW_SAMPLES) != 0u);
    }
    /* a board that never moved: its noise about one reading reaches one or
     * two of the 100 regions, whatever an ellipsoid fitted to the noise
     * makes of it */
    for (i = 0; i < N; ++i) {
        const float t = (float)i;
        acc[3 * i] = 0.30f + 0.003f * sinf(1.7f * t);
        acc[3 * i + 1] = -0.20f + 0.003f * cosf(2.3f * t);
        acc[3 * i + 2] = 0.93f + 0.003f * sinf(0.9f * t + 0.4f);
    }
    CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_10, acc, N, &r) == EC_OK);
    CHECK(r.reasons & EC_ACCELCAL_LOW_COVERAGE);
    CHECK(r.coverage_pct >= 1.0f && r.coverage_pct <= 2.0f);
    /* all in one plane: no ellipsoid */
    for (i = 0; i < N; ++i) acc[3 * i + 2] = 0.0f;
    CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_10, acc, N, &r) == EC_OK);
    CHECK(r.reasons == EC_ACCELCAL_FIT_FAILED && isnan(r.offset.x));
    /* bad input */
    CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_4, acc, N, &r) == EC_ERR_MODEL);
    CHECK(ec_accelcal_fit(EC_MAGCAL_MODEL_10, NULL, N, &r) == EC_ERR_NULL);
    CHECK(ec_accelcal_six_pose(NULL, &r) == EC_ERR_NULL);
    poses[4] = NAN;
    CHECK(ec_accelcal_six_pose(poses, &r) == EC_ERR_NONFINITE);
    for (k = 0; k < 18; ++k) poses[k] = 1.0f;
    CHECK(ec_accelcal_six_pose(poses, &r) == EC_ERR_DEGENERATE);
    CHECK(strcmp(ec_accelcal_reason_str(EC_ACCELCAL_CROSS_AXIS), "implausible_cross_axis") == 0);
    /* finite poses near the float32 limit: the offset is their mean, finite
     * (about 1.1e38 on each axis: two of six poses at 3.4e38), and a fit
     * error that cannot be computed fails its bound */
    {
        const float big[18] = {3.39615136e38f, 3.39615136e38f, 3.39615136e38f,
                               3.39615136e38f, 3.39615136e38f, 3.39615136e38f,
                               -25443.248f, -25443.387f, -25443.387f,
                               1.78e-4f, 0.0268f, 7.25e-41f,
                               0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        const ec_status s = ec_accelcal_six_pose(big, &r);
        CHECK(s == EC_OK || s == EC_ERR_DEGENERATE);
        if (s == EC_OK) {
            CHECK(isfinite(r.offset.x) && isfinite(r.offset.y) && isfinite(r.offset.z));
            CHECK_NEAR(r.offset.x, 3.39615136e38 / 3.0, 1e33);
            CHECK(isfinite(r.gain.m[0][0]) && isfinite(r.gain.m[1][1]) && isfinite(r.gain.m[2][2]));
            CHECK(r.reasons != 0u);
            CHECK(isfinite(r.fit_error_pct) || (r.reasons & EC_ACCELCAL_FIT_ERROR) != 0u);
        }
    }
    /* a NaN figure never passes its bound */
    {
        float bad[3 * 40];
        for (k = 0; k < 3 * 40; ++k) bad[k] = (k % 3 == 0) ? 3.0e38f * ((k / 3) % 2 ? 1.0f : -1.0f) : 1.0f;
        if (ec_accelcal_fit(EC_MAGCAL_MODEL_10, bad, 40, &r) == EC_OK && r.reasons == 0u)
            CHECK(isfinite(r.fit_error_pct) && isfinite(r.coverage_pct) && isfinite(r.offset.x));
    }
    return CHECK_REPORT("test_accelcal");
}

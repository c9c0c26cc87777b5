/* The on-target harness scores the core's eCompass as exact and a
 * deliberately wrong one (heading off by 5 deg, or refusing everything) as
 * wrong. */
#include "check.h"
#include "ecompass/harness.h"

static ec_compass_status off_by_five(void *ctx, ec_frame f, const float a[3], const float m[3],
                                     float *h)
{
    const ec_compass_status st = ec_harness_ours(ctx, f, a, m, h);
    *h += 5.0f;
    return st;
}

static ec_compass_status refuses(void *ctx, ec_frame f, const float a[3], const float m[3],
                                 float *h)
{
    (void)ctx, (void)f, (void)a, (void)m;
    *h = 0.0f;
    return EC_COMPASS_FREE_FALL;
}

int main(void)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_harness_report rep;
    int f;
    for (f = 0; f < 3; ++f) {
        CHECK(ec_harness_compass((ec_frame)f, &cfg, EC_ORIENT_UNIFORM, 3u, 2000u, ec_harness_ours,
                                 NULL, &rep) == EC_OK);
        CHECK(rep.n == 2000u && rep.n_flagged == 0u && rep.n_scored > 1900u);
        CHECK(rep.heading_rms_deg < 1e-3f);
        CHECK(ec_harness_compass((ec_frame)f, &cfg, EC_ORIENT_EULER, 3u, 500u, off_by_five, NULL,
                                 &rep) == EC_OK);
        CHECK_NEAR(rep.heading_rms_deg, 5.0, 0.01);
    }
    CHECK(ec_harness_compass(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, 1u, 100u, refuses, NULL,
                             &rep) == EC_OK);
    CHECK(rep.n_flagged == 100u && rep.n_scored == 0u);
    cfg.field_ut = -1.0f;
    CHECK(ec_harness_compass(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, 1u, 10u, ec_harness_ours,
                             NULL, &rep) == EC_ERR_FIELD);
    return CHECK_REPORT("test_harness");
}

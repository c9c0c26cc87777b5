/* The aided acceptance (ec_aided_reasons): each bound on either side, on
 * constructed figures; the expected values are the bounds the header
 * documents (EC_AIDED_BOUNDS_DEFAULT, EC_MAGCAL_LIMITS_DEFAULT). */
#include <string.h>

#include "check.h"
#include "ecompass/aided.h"

/* An aided 10-element fit every test accepts: 30 % coverage (under the
 * 10-element model's 40 %, which the dip stands in for), aided sigma
 * 0.5 deg, dip spread 1 deg against 30 deg raw. */
static void good(ec_aided_result *a, ec_magcal_figures *q)
{
    int k;
    memset(a, 0, sizeof *a);
    memset(q, 0, sizeof *q);
    a->fit.model = EC_MAGCAL_MODEL_10;
    for (k = 0; k < 3; ++k) a->fit.inv_soft_iron.m[k][k] = 1.0f;
    a->fit.field_ut = a->fit.fitted_field_ut = 50.0f;
    a->fit.fit_error_pct = 1.0f;
    a->heading_sigma_deg = 0.5f;
    a->aided = 1;
    a->dip.dip_deg = 60.0f, a->dip.dip_std_deg = 1.0f, a->dip.n_static = 100u;
    a->raw_dip.dip_deg = 55.0f, a->raw_dip.dip_std_deg = 30.0f, a->raw_dip.n_static = 100u;
    q->coverage_pct = 30.0f;
    q->fit_error_pct = 1.0f;
    q->heading_sigma_deg = 5.0f; /* the magnetometer-only sigma: not read */
}

static uint32_t why(const ec_aided_result *a, int32_t model, const ec_magcal_figures *q)
{
    return ec_aided_reasons(model, a, q, 100u, 0.0f, 1.0f, NULL, NULL);
}

static void test_heading_sigma_bound_tightens_under_40_pct_coverage(void)
{
    ec_aided_result a;
    ec_magcal_figures q;
    good(&a, &q);
    CHECK(why(&a, 10, &q) == 0u);
    a.heading_sigma_deg = 0.64f;
    CHECK(why(&a, 10, &q) == 0u);
    a.heading_sigma_deg = 0.66f;
    CHECK(why(&a, 10, &q) == EC_MAGCAL_UNCERTAIN);
    q.coverage_pct = 40.0f; /* at 40 % the limits' 1 deg applies */
    CHECK(why(&a, 10, &q) == 0u);
    a.heading_sigma_deg = 0.99f;
    CHECK(why(&a, 10, &q) == 0u);
    a.heading_sigma_deg = 1.01f;
    CHECK(why(&a, 10, &q) == EC_MAGCAL_UNCERTAIN);
    a.heading_sigma_deg = INFINITY; /* a fit that fell back */
    CHECK(why(&a, 10, &q) == EC_MAGCAL_UNCERTAIN);
    a.heading_sigma_deg = NAN;
    CHECK(why(&a, 10, &q) == EC_MAGCAL_UNCERTAIN);
    /* a tighter limit than 0.65 (the online engine's 0.5) holds at low coverage too */
    {
        ec_magcal_limits lim = EC_MAGCAL_LIMITS_DEFAULT;
        lim.max_heading_sigma_deg = 0.5f;
        good(&a, &q);
        a.heading_sigma_deg = 0.55f;
        CHECK(ec_aided_reasons(10, &a, &q, 100u, 0.0f, 1.0f, &lim, NULL) == EC_MAGCAL_UNCERTAIN);
        a.heading_sigma_deg = 0.45f;
        CHECK(ec_aided_reasons(10, &a, &q, 100u, 0.0f, 1.0f, &lim, NULL) == 0u);
    }
}

static void test_dip_spread_bound_widens_with_the_accelerometer_noise(void)
{
    ec_aided_result a;
    ec_magcal_figures q;
    ec_aided_bounds b = EC_AIDED_BOUNDS_DEFAULT;
    /* 3 x 0.02 rad in deg */
    const double wide = 3.0 * 0.02 * 57.29577951308232;
    good(&a, &q);
    a.dip.dip_std_deg = 1.99f;
    CHECK(why(&a, 10, &q) == 0u);
    a.dip.dip_std_deg = 2.01f;
    CHECK(why(&a, 10, &q) == EC_AIDED_DIP_SPREAD_TOO_HIGH);
    CHECK_NEAR(ec_aided_dip_bound_deg(0.0f, 1.0f, NULL), 2.0, 0.0);
    CHECK_NEAR(ec_aided_dip_bound_deg(0.02f, 1.0f, NULL), wide, 1e-5);
    /* any unit: m/s^2 */
    CHECK_NEAR(ec_aided_dip_bound_deg(0.02f * 9.80665f, 9.80665f, NULL), wide, 1e-5);
    /* a noise floor under 2 / 3 deg leaves the 2 deg */
    CHECK_NEAR(ec_aided_dip_bound_deg(0.01f, 1.0f, NULL), 2.0, 0.0);
    /* no usable noise or gravity: the fixed bound */
    CHECK_NEAR(ec_aided_dip_bound_deg(NAN, 1.0f, NULL), 2.0, 0.0);
    CHECK_NEAR(ec_aided_dip_bound_deg(-0.1f, 1.0f, NULL), 2.0, 0.0);
    CHECK_NEAR(ec_aided_dip_bound_deg(0.02f, 0.0f, NULL), 2.0, 0.0);
    CHECK_NEAR(ec_aided_dip_bound_deg(0.02f, INFINITY, NULL), 2.0, 0.0);
    a.dip.dip_std_deg = (float)wide - 0.01f;
    CHECK(ec_aided_reasons(10, &a, &q, 100u, 0.02f, 1.0f, NULL, NULL) == 0u);
    a.dip.dip_std_deg = (float)wide + 0.01f;
    CHECK(ec_aided_reasons(10, &a, &q, 100u, 0.02f, 1.0f, NULL, NULL) ==
          EC_AIDED_DIP_SPREAD_TOO_HIGH);
    a.dip.dip_std_deg = NAN;
    CHECK(why(&a, 10, &q) & EC_AIDED_DIP_SPREAD_TOO_HIGH);
    /* the caller's bounds */
    good(&a, &q);
    b.max_dip_std_deg = 0.5f;
    CHECK(ec_aided_reasons(10, &a, &q, 100u, 0.0f, 1.0f, NULL, &b) == EC_AIDED_DIP_SPREAD_TOO_HIGH);
    CHECK_NEAR(ec_aided_dip_bound_deg(0.0f, 1.0f, &b), 0.5, 0.0);
}

static void test_a_calibration_may_not_spread_the_dip_beyond_the_raw_field(void)
{
    ec_aided_result a;
    ec_magcal_figures q;
    good(&a, &q);
    a.raw_dip.dip_std_deg = 0.5f;
    a.dip.dip_std_deg = 0.505f; /* within the 0.01 deg allowance */
    CHECK(why(&a, 10, &q) == 0u);
    a.dip.dip_std_deg = 0.515f;
    CHECK(why(&a, 10, &q) == EC_AIDED_DIP_SPREAD_INCREASED);
    a.dip.dip_std_deg = 0.3f;
    CHECK(why(&a, 10, &q) == 0u);
}

static void test_only_the_10_element_model_drops_the_coverage_bound(void)
{
    ec_aided_result a;
    ec_magcal_figures q;
    good(&a, &q);
    a.fit.model = EC_MAGCAL_MODEL_7;
    CHECK(why(&a, 7, &q) == EC_MAGCAL_LOW_COVERAGE);
    q.coverage_pct = 70.0f;
    CHECK(why(&a, 7, &q) == 0u);
    /* a 10-element fit that fell back to the sphere: the sphere's bound, and failed */
    good(&a, &q);
    a.fit.model = EC_MAGCAL_MODEL_4;
    CHECK(why(&a, 10, &q) == (EC_MAGCAL_LOW_COVERAGE | EC_MAGCAL_FIT_FAILED));
    q.coverage_pct = 70.0f;
    CHECK(why(&a, 10, &q) == EC_MAGCAL_FIT_FAILED);
    CHECK(why(&a, 4, &q) == 0u);
}

static void test_the_magnetometer_bounds_still_apply(void)
{
    ec_aided_result a;
    ec_magcal_figures q;
    good(&a, &q);
    CHECK(ec_aided_reasons(10, &a, &q, 30u, 0.0f, 1.0f, NULL, NULL) == 0u);
    CHECK(ec_aided_reasons(10, &a, &q, 29u, 0.0f, 1.0f, NULL, NULL) == EC_MAGCAL_TOO_FEW_SAMPLES);
    a.fit.fitted_field_ut = 91.0f;
    CHECK(why(&a, 10, &q) == EC_MAGCAL_FIELD_RANGE);
    good(&a, &q);
    q.fit_error_pct = 3.1f;
    CHECK(why(&a, 10, &q) == EC_MAGCAL_FIT_ERROR);
    good(&a, &q);
    a.fit.inv_soft_iron.m[0][0] = 2.0f, a.fit.inv_soft_iron.m[2][2] = 0.5f; /* ratio 4 > 3 */
    CHECK(why(&a, 10, &q) == EC_MAGCAL_SOFT_IRON);
    CHECK(ec_aided_reasons(10, NULL, &q, 100u, 0.0f, 1.0f, NULL, NULL) == EC_MAGCAL_FIT_FAILED);
    CHECK(ec_aided_reasons(10, &a, NULL, 100u, 0.0f, 1.0f, NULL, NULL) == EC_MAGCAL_FIT_FAILED);
}

static void test_reason_names(void)
{
    CHECK(strcmp(ec_aided_reason_str(EC_AIDED_DIP_SPREAD_TOO_HIGH), "dip_spread_too_high") == 0);
    CHECK(strcmp(ec_aided_reason_str(EC_AIDED_DIP_SPREAD_INCREASED), "dip_spread_increased") == 0);
    CHECK(strcmp(ec_aided_reason_str(EC_MAGCAL_UNCERTAIN), "uncertain") == 0);
    /* the aided bits are beside every EC_MAGCAL_* one */
    CHECK((EC_AIDED_DIP_SPREAD_TOO_HIGH & 0xFFu) == 0u && (EC_AIDED_DIP_SPREAD_INCREASED & 0xFFu) == 0u);
}

int main(void)
{
    test_heading_sigma_bound_tightens_under_40_pct_coverage();
    test_dip_spread_bound_widens_with_the_accelerometer_noise();
    test_a_calibration_may_not_spread_the_dip_beyond_the_raw_field();
    test_only_the_10_element_model_drops_the_coverage_bound();
    test_the_magnetometer_bounds_still_apply();
    test_reason_names();
    return CHECK_REPORT("test_aided_verdict");
}

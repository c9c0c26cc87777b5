/* Accuracy of the core's float32 functions against the C library in double. */
#include "check.h"
#include "ecompass/mathf.h"

#define PI 3.14159265358979323846

static void test_sincos(void)
{
    double worst_s = 0.0, worst_c = 0.0;
    long i;
    /* Every 1/64 deg over [-1080, 1080] plus exact multiples of 90. */
    for (i = -69120; i <= 69120; ++i) {
        const float x = (float)i / 64.0f;
        float s, c;
        double es, ec;
        ec_sincos_deg(x, &s, &c);
        es = fabs((double)s - sin((double)x * PI / 180.0));
        ec = fabs((double)c - cos((double)x * PI / 180.0));
        if (es > worst_s) worst_s = es;
        if (ec > worst_c) worst_c = ec;
    }
    CHECK(worst_s <= 2e-7);
    CHECK(worst_c <= 2e-7);
    for (i = -8; i <= 8; ++i) { /* exact at the quadrant points */
        float s, c;
        ec_sincos_deg(90.0f * (float)i, &s, &c);
        CHECK(fabsf(s) == (i % 2 ? 1.0f : 0.0f));
        CHECK(fabsf(c) == (i % 2 ? 0.0f : 1.0f));
    }
}

static void test_atan2_asin(void)
{
    double worst = 0.0, worst_asin = 0.0;
    int i, j;
    for (i = -200; i <= 200; ++i)
        for (j = -200; j <= 200; ++j) {
            const float y = (float)i * 0.37f, x = (float)j * 0.41f;
            const double e = (double)ec_atan2_deg(y, x);
            double d;
            if (i == 0 && j == 0) {
                CHECK(e == 0.0);
                continue;
            }
            d = fabs(e - atan2((double)y, (double)x) * 180.0 / PI);
            if (d > 180.0) d = 360.0 - d; /* +-180 at the cut */
            if (d > worst) worst = d;
        }
    CHECK(worst <= 2e-5);
    for (i = -100000; i <= 100000; ++i) {
        const float x = (float)i / 100000.0f;
        const double d = fabs((double)ec_asin_deg(x) - asin((double)x) * 180.0 / PI);
        if (d > worst_asin) worst_asin = d;
    }
    CHECK(worst_asin <= 2e-5);
    CHECK(ec_asin_deg(1.0f) == 90.0f);
    CHECK(ec_asin_deg(-1.0f) == -90.0f);
}

static void test_log_wrap(void)
{
    double worst = 0.0;
    long i;
    for (i = 1; i <= 1 << 24; i += 997) {
        const float u = (float)i * (1.0f / 16777216.0f);
        const double d = fabs((double)ec_logf(u) - log((double)u));
        if (d > worst) worst = d;
    }
    CHECK(worst <= 3e-7);
    CHECK(ec_logf(1.0f) == 0.0f);
    CHECK_NEAR(ec_wrap360_deg(-30.0f), 330.0, 0.0);
    CHECK_NEAR(ec_wrap360_deg(720.5f), 0.5, 0.0);
    CHECK(ec_wrap360_deg(360.0f) == 0.0f);
    CHECK(ec_wrap360_deg(-1e-6f) < 360.0f);
    CHECK(ec_wrap360_deg(-1e-6f) >= 0.0f);
    CHECK(ec_wrap360_deg(-99999.5f) == 80.5f);
}

int main(void)
{
    test_sincos();
    test_atan2_asin();
    test_log_wrap();
    return CHECK_REPORT("test_mathf");
}

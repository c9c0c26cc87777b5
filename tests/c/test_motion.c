/* The trajectories of motion.h: golden rotations from the independent
 * float64 reference (tests/vectors/gen_motion.py), and properties checked
 * here in double: the rate against finite differences of the rotations,
 * the vehicle never upside down, the handheld's tilt, the dance's coverage,
 * the six poses held, determinism per seed, and the refusals. */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "ecompass/motion.h"
#include "motion_golden.h"

#define NMAX 6001u

static float roll[NMAX], pitch[NMAX], yaw[NMAX], rate[NMAX * 3], rot[NMAX * 9];
static float roll2[NMAX], pitch2[NMAX], yaw2[NMAX], rate2[NMAX * 3], rot2[NMAX * 9];
static const ec_motion_out OUT = {roll, pitch, yaw, rate, rot};
static const ec_motion_out OUT2 = {roll2, pitch2, yaw2, rate2, rot2};

static double entry(const float *r, uint32_t k, int i, int j) { return (double)r[9u * k + (unsigned)(3 * i + j)]; }

static void test_golden_rotations(void)
{
    int kind, s, i;
    for (kind = 0; kind < 5; ++kind) {
        CHECK(ec_motion_trajectory((ec_motion_kind)kind, EC_FRAME_NED, GOLDEN_N, GOLDEN_ODR_HZ,
                                   GOLDEN_HOLD_S, GOLDEN_SEED, &OUT) == EC_OK);
        for (s = 0; s < GOLDEN_SAMPLES; ++s)
            for (i = 0; i < 9; ++i)  /* float32 evaluation of the same definition */
                CHECK_NEAR(rot[9u * golden_k[s] + (unsigned)i], golden_rotation[kind][s][i], 2e-5);
    }
}

/* (R_{k+1} R_k^T)'s small-angle vector, deg/s, against the rate. */
static void check_rates(uint32_t n, double odr)
{
    uint32_t k;
    double worst = 0.0;
    for (k = 0; k + 1 < n; ++k) {
        double m[3][3], w[3];
        int i, j, c;
        for (i = 0; i < 3; ++i)
            for (j = 0; j < 3; ++j) {
                m[i][j] = 0.0;
                for (c = 0; c < 3; ++c) m[i][j] += entry(rot, k + 1, i, c) * entry(rot, k, j, c);
            }
        /* exp(-[w dt]x) = I - [w dt]x + ...: w = vee(m^T - m) / 2 / dt */
        w[0] = (m[1][2] - m[2][1]) / 2.0, w[1] = (m[2][0] - m[0][2]) / 2.0, w[2] = (m[0][1] - m[1][0]) / 2.0;
        for (i = 0; i < 3; ++i) {
            const double got = w[i] * odr * 57.29577951308232, want = (double)rate[3u * k + (unsigned)i];
            /* sin(|w| dt) ~ |w| dt: relative (|w| dt)^2 / 6, plus float32 noise */
            const double a = fabs(want) / 57.29577951308232 / odr;
            const double err = fabs(got - want) - (0.05 + fabs(want) * a * a / 3.0);
            if (err > worst) worst = err;
        }
    }
    CHECK(worst <= 0.0);
    for (k = 0; k < 3; ++k) CHECK(rate[3u * (n - 1u) + k] == rate[3u * (n - 2u) + k]);
}

static void test_rates_and_determinism(void)
{
    int kind;
    for (kind = 0; kind < 5; ++kind) {
        CHECK(ec_motion_trajectory((ec_motion_kind)kind, EC_FRAME_WIN8, 2001u, 50.0f, 3.0f, 3u, &OUT) == EC_OK);
        check_rates(2001u, 50.0);
        CHECK(ec_motion_trajectory((ec_motion_kind)kind, EC_FRAME_WIN8, 2001u, 50.0f, 3.0f, 3u, &OUT2) == EC_OK);
        CHECK(memcmp(rot, rot2, sizeof(float) * 9u * 2001u) == 0);
        CHECK(memcmp(rate, rate2, sizeof(float) * 3u * 2001u) == 0);
        CHECK(memcmp(yaw, yaw2, sizeof(float) * 2001u) == 0);
    }
    CHECK(ec_motion_trajectory(EC_MOTION_HANDHELD, EC_FRAME_NED, 100u, 50.0f, 3.0f, 4u, &OUT2) == EC_OK);
    CHECK(memcmp(rot, rot2, sizeof(float) * 9u * 100u) != 0);
}

static void test_vehicle_and_handheld(void)
{
    uint64_t seed;
    for (seed = 0; seed < 5; ++seed) {
        uint32_t k;
        double worst_vehicle = 0.0, max_tilt = 0.0;
        CHECK(ec_motion_trajectory(EC_MOTION_VEHICLE, EC_FRAME_NED, 2401u, 20.0f, 3.0f, seed, &OUT) == EC_OK);
        for (k = 0; k < 2401u; ++k) {
            const double t = acos(entry(rot, k, 2, 2)) * 57.29577951308232;
            if (t > worst_vehicle) worst_vehicle = t;
        }
        CHECK(worst_vehicle < 10.0);
        CHECK(ec_motion_trajectory(EC_MOTION_HANDHELD, EC_FRAME_NED, 2401u, 20.0f, 3.0f, seed, &OUT) == EC_OK);
        for (k = 0; k < 2401u; ++k) {
            const double t = acos(entry(rot, k, 2, 2)) * 57.29577951308232;
            if (t > max_tilt) max_tilt = t;
        }
        CHECK(max_tilt > 40.0 && max_tilt <= 75.0);
    }
}

static void test_dance_covers_the_sphere(void)
{
    int seen[24] = {0}, covered = 0, i;
    uint32_t k;
    CHECK(ec_motion_trajectory(EC_MOTION_DANCE, EC_FRAME_NED, 1501u, 25.0f, 3.0f, 4u, &OUT) == EC_OK);
    for (k = 0; k < 1501u; ++k) {  /* the reference vertical's body direction, column 2 */
        const double dx = entry(rot, k, 0, 2), dy = entry(rot, k, 1, 2), dz = entry(rot, k, 2, 2);
        int band = (int)((dz + 1.0) / 0.5), sector = (int)((atan2(dy, dx) + 3.141592653589793) / (3.141592653589793 / 3.0));
        band = band > 3 ? 3 : band, sector = sector > 5 ? 5 : sector;
        seen[band * 6 + sector] = 1;
    }
    for (i = 0; i < 24; ++i) covered += seen[i];
    CHECK(covered >= 22);  /* 90 % of 24 equal-area regions */
}

static void test_six_poses_held(void)
{
    const double axes[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    int a;
    CHECK(ec_motion_trajectory(EC_MOTION_SIX_POSE, EC_FRAME_NED, 1200u, 50.0f, 3.0f, 0u, &OUT) == EC_OK);
    for (a = 0; a < 6; ++a) {
        uint32_t k, held = 0;
        for (k = 0; k < 1200u; ++k) {
            const double c = entry(rot, k, 0, 2) * axes[a][0] + entry(rot, k, 1, 2) * axes[a][1] +
                             entry(rot, k, 2, 2) * axes[a][2];
            held += c > cos(1.0 / 57.29577951308232);
        }
        CHECK(held >= 150u);  /* hold 3 s at 50 Hz */
    }
    check_rates(1200u, 50.0);  /* the 180 deg turns (x to -x) too */
}

static void test_refusals(void)
{
    ec_motion_out no_rate = OUT;
    no_rate.rate_dps = NULL;
    memset(roll, 0x7f, sizeof(float) * 4);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, EC_FRAME_NED, 4u, 50.0f, 3.0f, 1u, NULL) == EC_ERR_NULL);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, EC_FRAME_NED, 4u, 50.0f, 3.0f, 1u, &no_rate) == EC_ERR_NULL);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, (ec_frame)3, 4u, 50.0f, 3.0f, 1u, &OUT) == EC_ERR_FRAME);
    CHECK(ec_motion_trajectory((ec_motion_kind)5, EC_FRAME_NED, 4u, 50.0f, 3.0f, 1u, &OUT) == EC_ERR_MOTION_KIND);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, EC_FRAME_NED, 1u, 50.0f, 3.0f, 1u, &OUT) == EC_ERR_CONFIG);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, EC_FRAME_NED, 4u, 0.0f, 3.0f, 1u, &OUT) == EC_ERR_CONFIG);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, EC_FRAME_NED, 4u, NAN, 3.0f, 1u, &OUT) == EC_ERR_CONFIG);
    CHECK(ec_motion_trajectory(EC_MOTION_STATIC, EC_FRAME_NED, 4u, INFINITY, 3.0f, 1u, &OUT) == EC_ERR_CONFIG);
    CHECK(ec_motion_trajectory(EC_MOTION_SIX_POSE, EC_FRAME_NED, 4u, 50.0f, 0.0f, 1u, &OUT) == EC_ERR_CONFIG);
    CHECK(ec_motion_trajectory(EC_MOTION_SIX_POSE, EC_FRAME_NED, 4u, 50.0f, NAN, 1u, &OUT) == EC_ERR_CONFIG);
    {
        uint32_t bits;
        memcpy(&bits, roll, sizeof bits);
        CHECK(bits == 0x7f7f7f7fu);  /* nothing written */
    }
}

int main(void)
{
    test_golden_rotations();
    test_rates_and_determinism();
    test_vehicle_and_handheld();
    test_dance_covers_the_sphere();
    test_six_poses_held();
    test_refusals();
    CHECK(strcmp(ec_motion_kind_str(EC_MOTION_STATIC), "static") == 0);
    CHECK(strcmp(ec_motion_kind_str(EC_MOTION_DANCE), "calibration-dance") == 0);
    CHECK(strcmp(ec_motion_kind_str(EC_MOTION_VEHICLE), "vehicle") == 0);
    CHECK(EC_MOTION_VEHICLE + 1 == EC_MOTION_KIND_COUNT);
    CHECK(strcmp(ec_motion_kind_str((ec_motion_kind)EC_MOTION_KIND_COUNT), "unknown") == 0);
    return CHECK_REPORT("test_motion");
}

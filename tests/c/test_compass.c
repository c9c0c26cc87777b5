/* The float32 eCompass against truth from the simulation's angles, with the
 * expected rotation composed here in double (reference.h). */
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/compass.h"
#include "ecompass/sim.h"
#include "reference.h"

#define N 20000

static const ec_frame FRAMES[3] = {EC_FRAME_NED, EC_FRAME_ANDROID, EC_FRAME_WIN8};

typedef struct {
    float roll[N], pitch[N], yaw[N], heading[N], accel[3 * N], mag[3 * N];
    int16_t ac[3 * N], mc[3 * N];
    uint8_t sat[N];
    float o_roll[N], o_pitch[N], o_yaw[N], o_heading[N], o_incl[N], o_field[N];
    float o_rot[9 * N], o_q[4 * N];
    uint8_t o_status[N];
} data;

static ec_sim_out sim_view(data *d)
{
    ec_sim_out o = {d->roll, d->pitch, d->yaw, d->heading, d->accel, d->mag, d->ac, d->mc, d->sat};
    return o;
}

static ec_compass_out compass_view(data *d)
{
    ec_compass_out o = {d->o_roll, d->o_pitch, d->o_yaw, d->o_heading, d->o_incl,
                        d->o_field, d->o_rot, d->o_q, d->o_status};
    return o;
}

/* Distance of an orientation from the frame's singular set, deg: gimbal lock
 * (middle angle +-90) and, in Windows 8, the roll branch cut at +-90. */
static double singular_margin(ec_frame f, double roll, double pitch)
{
    const double middle = f == EC_FRAME_ANDROID ? roll : pitch;
    double m = 90.0 - fabs(fmod(fabs(middle), 180.0) > 90.0 ? 180.0 - fmod(fabs(middle), 180.0) : fmod(fabs(middle), 180.0));
    if (f == EC_FRAME_WIN8 && 90.0 - fabs(roll) < m) m = 90.0 - fabs(roll);
    return m;
}

static void round_trip(data *d, ec_frame f, ec_orient_mode mode, int calibrated)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_out so = sim_view(d);
    ec_compass_out co = compass_view(d);
    ec_calibration cal;
    size_t n_ok, i;
    double worst_r = 0.0, worst_angle = 0.0, worst_incl = 0.0, worst_q = 0.0;
    cfg.inclination_deg = calibrated ? -62.0f : 50.0f;
    if (calibrated) { /* W = diag(1.25, 0.8, 1) plus a shear, inverse written out */
        cfg.hard_iron_ut.x = 300.0f;
        cfg.hard_iron_ut.y = -120.0f;
        cfg.hard_iron_ut.z = 45.0f;
        cfg.soft_iron.m[0][0] = 1.25f;
        cfg.soft_iron.m[1][1] = 0.8f;
        cfg.soft_iron.m[0][1] = 0.1f;
    }
    memset(&cal, 0, sizeof cal);
    cal.hard_iron_ut = cfg.hard_iron_ut;
    cal.inv_soft_iron.m[0][0] = 1.0f / 1.25f;
    cal.inv_soft_iron.m[0][1] = -0.1f / (1.25f * 0.8f);
    cal.inv_soft_iron.m[1][1] = 1.0f / 0.8f;
    cal.inv_soft_iron.m[2][2] = 1.0f;
    if (!calibrated) cal.inv_soft_iron.m[0][1] = 0.0f, cal.inv_soft_iron.m[0][0] = 1.0f, cal.inv_soft_iron.m[1][1] = 1.0f;
    ec_sim_rng_seed(&rng, 21u + (uint64_t)f);
    CHECK(ec_sim_batch_random(f, &cfg, mode, N, &rng, &so) == EC_OK);
    CHECK(ec_compass_batch(f, d->accel, d->mag, N, &cal, &co, &n_ok) == EC_OK);
    CHECK(n_ok == N);
    for (i = 0; i < N; ++i) {
        double truth[3][3], got[3][3], qm[3][3];
        const float *q = d->o_q + 4 * i;
        int j;
        table1_rotation(f, d->roll[i], d->pitch[i], d->yaw[i], truth);
        for (j = 0; j < 9; ++j) got[j / 3][j % 3] = d->o_rot[9 * i + (size_t)j];
        if (geodesic_deg(got, truth) > worst_r) worst_r = geodesic_deg(got, truth);
        /* quaternion -> matrix (Hamilton), compared with R */
        qm[0][0] = 1 - 2.0 * (q[2] * q[2] + q[3] * q[3]);
        qm[0][1] = 2.0 * (q[1] * q[2] - q[0] * q[3]);
        qm[0][2] = 2.0 * (q[1] * q[3] + q[0] * q[2]);
        qm[1][0] = 2.0 * (q[1] * q[2] + q[0] * q[3]);
        qm[1][1] = 1 - 2.0 * (q[1] * q[1] + q[3] * q[3]);
        qm[1][2] = 2.0 * (q[2] * q[3] - q[0] * q[1]);
        qm[2][0] = 2.0 * (q[1] * q[3] - q[0] * q[2]);
        qm[2][1] = 2.0 * (q[2] * q[3] + q[0] * q[1]);
        qm[2][2] = 1 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
        if (geodesic_deg(qm, truth) > worst_q) worst_q = geodesic_deg(qm, truth);
        CHECK(q[0] >= 0.0f);
        if (fabs(d->o_incl[i] - cfg.inclination_deg) > worst_incl)
            worst_incl = fabs(d->o_incl[i] - cfg.inclination_deg);
        CHECK_NEAR(d->o_field[i], 50.0, 50.0 * 2e-5);
        if (singular_margin(f, d->roll[i], d->pitch[i]) > 1.0) {
            const double e[4] = {wrap_diff_deg(d->o_roll[i], d->roll[i]),
                                 wrap_diff_deg(d->o_pitch[i], d->pitch[i]),
                                 wrap_diff_deg(d->o_yaw[i], d->yaw[i]),
                                 wrap_diff_deg(d->o_heading[i], d->heading[i])};
            for (j = 0; j < 4; ++j)
                if (e[j] > worst_angle) worst_angle = e[j];
        }
    }
    printf("frame %d mode %d cal %d: R %.2e deg, q %.2e deg, angles %.2e deg, incl %.2e deg\n",
           (int)f, (int)mode, calibrated, worst_r, worst_q, worst_angle, worst_incl);
    CHECK(worst_r <= 0.01);
    CHECK(worst_q <= 0.01);
    CHECK(worst_angle <= 0.01);
    CHECK(worst_incl <= 0.01);
}

static void test_ranges_and_batch_equals_scalar(data *d)
{
    int fi;
    for (fi = 0; fi < 3; ++fi) {
        const ec_frame f = FRAMES[fi];
        ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
        ec_sim_rng rng;
        ec_sim_out so = sim_view(d);
        ec_compass_out co = compass_view(d);
        size_t i;
        int ok = 1, same = 1;
        ec_sim_rng_seed(&rng, 5u);
        ec_sim_batch_random(f, &cfg, EC_ORIENT_UNIFORM, N, &rng, &so);
        ec_compass_batch(f, d->accel, d->mag, N, NULL, &co, NULL);
        for (i = 0; i < N; ++i) {
            ec_attitude att;
            ec_vec3 a = {d->accel[3 * i], d->accel[3 * i + 1], d->accel[3 * i + 2]};
            ec_vec3 m = {d->mag[3 * i], d->mag[3 * i + 1], d->mag[3 * i + 2]};
            if (f == EC_FRAME_NED)
                ok &= d->o_roll[i] >= -180.0f && d->o_roll[i] < 180.0f &&
                      d->o_pitch[i] >= -90.0f && d->o_pitch[i] <= 90.0f;
            else
                ok &= d->o_roll[i] >= -90.0f && d->o_roll[i] <= 90.0f &&
                      d->o_pitch[i] >= -180.0f && d->o_pitch[i] < 180.0f;
            ok &= d->o_yaw[i] >= 0.0f && d->o_yaw[i] < 360.0f;
            ok &= d->o_heading[i] >= 0.0f && d->o_heading[i] < 360.0f;
            CHECK(ec_compass_solve(f, a, m, NULL, &att) == EC_COMPASS_OK);
            same &= att.roll_deg == d->o_roll[i] && att.yaw_deg == d->o_yaw[i] &&
                    att.heading_deg == d->o_heading[i] &&
                    memcmp(&att.rotation, d->o_rot + 9 * i, 9 * sizeof(float)) == 0 &&
                    memcmp(att.quaternion_wxyz, d->o_q + 4 * i, 4 * sizeof(float)) == 0;
        }
        CHECK(ok);
        CHECK(same);
    }
}

static void solve_angles(ec_frame f, float roll, float pitch, float yaw, ec_attitude *att,
                         double truth[3][3], double *err_deg)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_reading r;
    ec_vec3 a, m;
    double got[3][3];
    int j;
    ec_sim_sample(f, &cfg, roll, pitch, yaw, NULL, &r);
    a.x = r.accel_g[0], a.y = r.accel_g[1], a.z = r.accel_g[2];
    m.x = r.mag_ut[0], m.y = r.mag_ut[1], m.z = r.mag_ut[2];
    CHECK(ec_compass_solve(f, a, m, NULL, att) == EC_COMPASS_OK);
    table1_rotation(f, roll, pitch, yaw, truth);
    for (j = 0; j < 9; ++j) got[j / 3][j % 3] = att->rotation.m[j / 3][j % 3];
    *err_deg = geodesic_deg(got, truth);
}

static void test_singular_sets(void)
{
    /* Gimbal lock: x axis vertical (NED pitch +-90, Android roll +-90), y axis
     * vertical (Windows 8 pitch +-90). R is still exact. */
    const float locks[3][2] = {{0.0f, 90.0f}, {90.0f, 0.0f}, {0.0f, 90.0f}};
    ec_attitude att;
    double truth[3][3], err;
    int fi, s;
    for (fi = 0; fi < 3; ++fi)
        for (s = -1; s <= 1; s += 2) {
            solve_angles(FRAMES[fi], (float)s * locks[fi][0] + (fi == 0 ? 30.0f : 0.0f),
                         (float)s * locks[fi][1] + (fi == 1 ? 25.0f : 0.0f), 70.0f, &att, truth, &err);
            CHECK(err <= 0.01);
        }
    /* Windows 8 branch cut: roll 89.5 and 90.5 (the latter is reported as
     * roll -89.5, pitch 180 - theta, yaw + 180): R continuous, heading +180. */
    {
        ec_attitude a1, a2;
        double t1[3][3], t2[3][3], e1, e2;
        solve_angles(EC_FRAME_WIN8, 89.5f, 20.0f, 40.0f, &a1, t1, &e1);
        solve_angles(EC_FRAME_WIN8, 90.5f, 20.0f, 40.0f, &a2, t2, &e2);
        CHECK(e1 <= 0.01 && e2 <= 0.01);
        CHECK_NEAR(a2.roll_deg, -89.5, 0.01);
        CHECK_NEAR(a2.pitch_deg, 160.0, 0.01);
        CHECK_NEAR(wrap_diff_deg(a2.heading_deg, a1.heading_deg), 180.0, 0.05);
        CHECK(geodesic_deg(t1, t2) < 1.01); /* 1 deg of roll apart */
    }
    /* Upside down is regular: angles recovered. */
    {
        const float up[3][2] = {{170.0f, 10.0f}, {20.0f, 160.0f}, {-30.0f, -150.0f}};
        for (fi = 0; fi < 3; ++fi) {
            solve_angles(FRAMES[fi], up[fi][0], up[fi][1], 123.0f, &att, truth, &err);
            CHECK(err <= 0.01);
            CHECK_NEAR(att.roll_deg, up[fi][0], 0.01);
            CHECK_NEAR(att.pitch_deg, up[fi][1], 0.01);
            CHECK_NEAR(att.yaw_deg, 123.0, 0.01);
        }
    }
}

static void test_degenerate(void)
{
    const float nan = strtof("nan", NULL), inf = strtof("inf", NULL);
    /* rows: a good sample, then each degenerate case, then good again */
    float acc[7][3] = {{0, 0, 1}, {0, 0, 0}, {0.01f, 0, 0.05f}, {0, 0, 1}, {0, 0, 1}, {nan, 0, 1}, {0, 0, 1}};
    float mag[7][3] = {{30, 0, 40}, {30, 0, 40}, {30, 0, 40}, {0, 0, 0}, {0, 0, 40}, {30, 0, 40}, {30, 5, inf}};
    const uint8_t expect[7] = {EC_COMPASS_OK, EC_COMPASS_FREE_FALL, EC_COMPASS_FREE_FALL,
                               EC_COMPASS_NO_FIELD, EC_COMPASS_FIELD_PARALLEL,
                               EC_COMPASS_NONFINITE, EC_COMPASS_NONFINITE};
    float roll[7], pitch[7], yaw[7], hd[7], incl[7], field[7], rot[63], q[28];
    uint8_t st[7];
    ec_compass_out o = {roll, pitch, yaw, hd, incl, field, rot, q, st};
    size_t n_ok, i;
    int j;
    ec_calibration bad_cal;
    CHECK(ec_compass_batch(EC_FRAME_NED, &acc[0][0], &mag[0][0], 7, NULL, &o, &n_ok) == EC_OK);
    CHECK(n_ok == 1);
    for (i = 0; i < 7; ++i) {
        CHECK(st[i] == expect[i]);
        if (i == 0) {
            CHECK(yaw[i] == 0.0f && incl[i] > 53.12f && incl[i] < 53.14f); /* atan(40/30) */
            continue;
        }
        CHECK(isnan(roll[i]) && isnan(pitch[i]) && isnan(yaw[i]) && isnan(hd[i]));
        CHECK(isnan(incl[i]) && isnan(field[i]));
        for (j = 0; j < 9; ++j) CHECK(isnan(rot[9 * i + (size_t)j]));
        for (j = 0; j < 4; ++j) CHECK(isnan(q[4 * i + (size_t)j]));
    }
    CHECK(strcmp(ec_compass_status_str(EC_COMPASS_FIELD_PARALLEL), "field_parallel") == 0);
    memset(&bad_cal, 0, sizeof bad_cal);
    bad_cal.inv_soft_iron.m[1][1] = nan;
    CHECK(ec_compass_batch(EC_FRAME_NED, &acc[0][0], &mag[0][0], 7, &bad_cal, &o, &n_ok) == EC_ERR_NONFINITE);
    CHECK(ec_compass_batch((ec_frame)9, &acc[0][0], &mag[0][0], 7, NULL, &o, &n_ok) == EC_ERR_FRAME);
    o.status = NULL;
    CHECK(ec_compass_batch(EC_FRAME_NED, &acc[0][0], &mag[0][0], 7, NULL, &o, &n_ok) == EC_ERR_NULL);
}

static void test_tilt(void)
{
    int fi;
    for (fi = 0; fi < 3; ++fi) {
        ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
        ec_sim_reading r;
        ec_vec3 a;
        float roll, pitch;
        const float want_roll = fi == 0 ? 150.0f : 40.0f, want_pitch = fi == 0 ? -35.0f : -120.0f;
        ec_sim_sample(FRAMES[fi], &cfg, want_roll, want_pitch, 77.0f, NULL, &r);
        a.x = r.accel_g[0], a.y = r.accel_g[1], a.z = r.accel_g[2];
        CHECK(ec_compass_tilt(FRAMES[fi], a, &roll, &pitch) == EC_COMPASS_OK);
        CHECK_NEAR(roll, want_roll, 0.01);
        CHECK_NEAR(pitch, want_pitch, 0.01);
        a.x = a.y = a.z = 0.0f;
        CHECK(ec_compass_tilt(FRAMES[fi], a, &roll, &pitch) == EC_COMPASS_FREE_FALL);
        CHECK(isnan(roll) && isnan(pitch));
    }
}

/* Every output of one solved sample: finite if ok, all NaN otherwise. */
static int honest(const ec_attitude *att, ec_compass_status st)
{
    const float *v = &att->roll_deg;
    int j, finite = 1, nan = 1;
    for (j = 0; j < 6; ++j) finite &= isfinite(v[j]) != 0, nan &= isnan(v[j]) != 0;
    for (j = 0; j < 9; ++j)
        finite &= isfinite(att->rotation.m[j / 3][j % 3]) != 0,
        nan &= isnan(att->rotation.m[j / 3][j % 3]) != 0;
    for (j = 0; j < 4; ++j)
        finite &= isfinite(att->quaternion_wxyz[j]) != 0, nan &= isnan(att->quaternion_wxyz[j]) != 0;
    return st == EC_COMPASS_OK ? finite : nan;
}

/* Squared norms that overflow float32 must not give inf (or a heading of 0)
 * with status ok. */
static void test_overflow(void)
{
    const ec_vec3 flat = {0.0f, 0.0f, 1.0f}, m40 = {20.0f, 5.0f, 40.0f};
    ec_vec3 a, m;
    ec_attitude att;
    ec_calibration cal;
    ec_compass_status st;
    float roll, pitch;
    int fi, e;
    /* field north and down, equal parts: heading 0, inclination 45 deg,
     * |B| = sqrt(2) s, for any scale s whose square fits in float32 */
    a = flat, m.x = 1.0e19f, m.y = 0.0f, m.z = 1.0e19f;
    CHECK(ec_compass_solve(EC_FRAME_NED, a, m, NULL, &att) == EC_COMPASS_OK);
    CHECK_NEAR(att.heading_deg, 0.0, 1e-4);
    CHECK_NEAR(att.inclination_deg, 45.0, 1e-4);
    CHECK_NEAR(att.field_ut / 1.0e19, sqrt(2.0), 1e-6);
    m.x = m.z = 1.0e20f; /* |B|^2 = 2e40 overflows */
    st = ec_compass_solve(EC_FRAME_NED, a, m, NULL, &att);
    CHECK(st == EC_COMPASS_NONFINITE);
    CHECK(honest(&att, st));
    a.z = 1.0e20f, m.x = 20.0f, m.z = 40.0f; /* |a|^2 overflows */
    st = ec_compass_solve(EC_FRAME_NED, a, m, NULL, &att);
    CHECK(st == EC_COMPASS_NONFINITE);
    CHECK(honest(&att, st));
    /* W^-1 = 1e30 I: its application overflows, so no row is ok */
    memset(&cal, 0, sizeof cal);
    cal.inv_soft_iron.m[0][0] = cal.inv_soft_iron.m[1][1] = cal.inv_soft_iron.m[2][2] = 1.0e30f;
    st = ec_compass_solve(EC_FRAME_NED, flat, m40, &cal, &att);
    CHECK(st == EC_COMPASS_NONFINITE);
    CHECK(honest(&att, st));
    /* W^-1 = 1e10 I stays finite: the field's +y (east) share puts north at
     * -atan2(5, 20) from the x axis (psi with m_y = -B_h sin psi) */
    cal.inv_soft_iron.m[0][0] = cal.inv_soft_iron.m[1][1] = cal.inv_soft_iron.m[2][2] = 1.0e10f;
    CHECK(ec_compass_solve(EC_FRAME_NED, flat, m40, &cal, &att) == EC_COMPASS_OK);
    CHECK_NEAR(att.heading_deg, 360.0 - atan2(5.0, 20.0) * 45.0 / atan(1.0), 1e-3);
    CHECK_NEAR(att.field_ut / 1.0e10, sqrt(425.0 + 1600.0), 1e-3);
    /* a hard iron that overflows m - V */
    cal.inv_soft_iron.m[0][0] = cal.inv_soft_iron.m[1][1] = cal.inv_soft_iron.m[2][2] = 1.0f;
    cal.hard_iron_ut.x = -3.0e38f, m.x = 3.0e38f, m.y = 0.0f, m.z = 1.0f;
    st = ec_compass_solve(EC_FRAME_NED, flat, m, &cal, &att);
    CHECK(st == EC_COMPASS_NONFINITE);
    CHECK(honest(&att, st));
    /* every scale 1e-30 .. 1e38 of both inputs, every frame: ok only when finite */
    for (fi = 0; fi < 3; ++fi)
        for (e = -30; e <= 38; ++e) {
            const float k = (float)pow(10.0, e);
            a.x = 0.3f * k, a.y = -0.2f * k, a.z = 0.9f * k;
            m.x = 20.0f * k, m.y = 7.0f * k, m.z = 40.0f * k;
            st = ec_compass_solve(FRAMES[fi], a, m, NULL, &att);
            CHECK(honest(&att, st));
            CHECK((st == EC_COMPASS_OK) == (e >= 0 && e <= 17)); /* |m|^2 = 2049 k^2 */
            st = ec_compass_tilt(FRAMES[fi], a, &roll, &pitch);
            CHECK((st == EC_COMPASS_OK) == (e >= 0 && e <= 19)); /* |a|^2 < 3.4e38 */
            CHECK(st == EC_COMPASS_OK ? isfinite(roll) && isfinite(pitch) : isnan(roll) && isnan(pitch));
        }
}

/* A tiny z must not make the horizontal field underflow to 0 and 1/0 give a
 * NaN that reaches an int cast (-fsanitize=float-cast-overflow sees it). */
static void test_underflow(void)
{
    const ec_vec3 a = {1.0f, 0.0f, 1.0e-40f}, m = {1.0f, 0.0f, 0.0f};
    ec_attitude att;
    int fi;
    for (fi = 0; fi < 3; ++fi) {
        const ec_compass_status st = ec_compass_solve(FRAMES[fi], a, m, NULL, &att);
        CHECK(st == EC_COMPASS_FIELD_PARALLEL);
        CHECK(honest(&att, st));
    }
}

/* The statuses at their thresholds, one float step at a time: |a| and |Bc|
 * across EC_COMPASS_MIN_ACCEL_G, EC_COMPASS_MIN_FIELD_UT and
 * EC_COMPASS_MAX_NORM (squares beyond FLT_MAX), the field's angle to
 * gravity across EC_COMPASS_MIN_HORIZONTAL, and NaN with either sign. The
 * solve (both paths), the batch and the heading must agree with the rule
 * on the float32 squared norms. */
static void test_status_thresholds(void)
{
    const float nan = strtof("nan", NULL);
    const ec_vec3 down = {0.0f, 0.0f, 1.0f}, field = {0.0f, 30.0f, 40.0f};
    int fi, k, which, seen_ok = 0, seen_parallel = 0;
    for (fi = 0; fi < 3; ++fi)
        for (which = 0; which < 5; ++which) {
            const float centre[4] = {EC_COMPASS_MIN_ACCEL_G, EC_COMPASS_MIN_FIELD_UT,
                                     1.8446743e19f, 1.8446743e19f};
            float v = which < 4 ? centre[which] : 40.0f * EC_COMPASS_MIN_HORIZONTAL;
            for (k = 0; k < 40; ++k) v = nextafterf(v, 0.0f);
            for (k = 0; k < 81; ++k, v = nextafterf(v, 1e30f)) {
                ec_vec3 a = down, m = field;
                ec_attitude att;
                float h, b2, a2;
                size_t n_ok;
                uint8_t st_b;
                float o[6], rot[9], q[4];
                ec_compass_out co = {&o[0], &o[1], &o[2], &o[3], &o[4], &o[5], rot, q, &st_b};
                float in_a[3], in_m[3];
                ec_compass_status want, st;
                if (which == 0 || which == 2) a.x = 0.0f, a.y = 0.0f, a.z = v;
                if (which == 1 || which == 3) m.x = 0.0f, m.y = 0.0f, m.z = v, a.x = 1.0f, a.z = 0.0f;
                if (which == 4) m.x = v, m.y = 0.0f, m.z = 40.0f; /* tan = v / 40 */
                a2 = a.x * a.x + a.y * a.y + a.z * a.z;
                b2 = m.x * m.x + m.y * m.y + m.z * m.z;
                if (!(a2 <= FLT_MAX) || !(b2 <= FLT_MAX)) want = EC_COMPASS_NONFINITE;
                else if (a2 < EC_COMPASS_MIN_ACCEL_G * EC_COMPASS_MIN_ACCEL_G) want = EC_COMPASS_FREE_FALL;
                else if (b2 < EC_COMPASS_MIN_FIELD_UT * EC_COMPASS_MIN_FIELD_UT) want = EC_COMPASS_NO_FIELD;
                else if (which == 4 && (double)v / 40.0 < 0.999e-3) want = EC_COMPASS_FIELD_PARALLEL;
                else if (which == 4 && (double)v / 40.0 > 1.001e-3) want = EC_COMPASS_OK;
                else if (which == 4) want = (ec_compass_status)99; /* rounding decides */
                else want = EC_COMPASS_OK;
                st = ec_compass_solve(FRAMES[fi], a, m, NULL, &att);
                CHECK(want == 99 ? st == EC_COMPASS_OK || st == EC_COMPASS_FIELD_PARALLEL : st == want);
                CHECK(honest(&att, st));
                CHECK(ec_compass_heading(FRAMES[fi], a, m, NULL, &h) == st);
                CHECK(st == EC_COMPASS_OK ? h >= 0.0f && h < 360.0f : isnan(h));
                in_a[0] = a.x, in_a[1] = a.y, in_a[2] = a.z;
                in_m[0] = m.x, in_m[1] = m.y, in_m[2] = m.z;
                CHECK(ec_compass_batch(FRAMES[fi], in_a, in_m, 1, NULL, &co, &n_ok) == EC_OK);
                CHECK(st_b == (uint8_t)st && n_ok == (st == EC_COMPASS_OK));
                seen_ok += which == 4 && st == EC_COMPASS_OK;
                seen_parallel += which == 4 && st == EC_COMPASS_FIELD_PARALLEL;
            }
        }
    CHECK(seen_ok > 0 && seen_parallel > 0);
    for (fi = 0; fi < 3; ++fi) { /* NaN of either sign in each input */
        ec_vec3 a = down, m = field;
        ec_attitude att;
        float h;
        a.y = -nan;
        CHECK(ec_compass_solve(FRAMES[fi], a, m, NULL, &att) == EC_COMPASS_NONFINITE);
        CHECK(ec_compass_heading(FRAMES[fi], a, m, NULL, &h) == EC_COMPASS_NONFINITE);
        a = down, m.x = nan;
        CHECK(ec_compass_solve(FRAMES[fi], a, m, NULL, &att) == EC_COMPASS_NONFINITE);
        m.x = -nan;
        CHECK(ec_compass_heading(FRAMES[fi], a, m, NULL, &h) == EC_COMPASS_NONFINITE);
    }
}

/* The heading-only entry point: the full solve's heading and status, for
 * random orientations (uniform and near the singular sets), with and without
 * a calibration, and every degenerate input; and the simulation's truth. */
static void test_heading_only(data *d)
{
    const float nan = strtof("nan", NULL), inf = strtof("inf", NULL);
    const float bad_a[9][3] = {{0, 0, 0}, {0.01f, 0, 0.05f}, {0, 0, 1}, {0, 0, 1}, {nan, 0, 1},
                               {0, 0, 1}, {0, 0, 1e20f}, {1.0f, 0.0f, 1.0e-40f}, {0, inf, 1}};
    const float bad_m[9][3] = {{30, 0, 40}, {30, 0, 40}, {0, 0, 0}, {0, 0, 40}, {30, 0, 40},
                               {30, 5, inf}, {20, 0, 40}, {1, 0, 0}, {30, 0, 40}};
    ec_calibration cal, bad_cal;
    int fi, mode, withcal, e;
    size_t i;
    memset(&cal, 0, sizeof cal);
    cal.hard_iron_ut.x = 12.0f, cal.hard_iron_ut.y = -7.0f, cal.hard_iron_ut.z = 3.0f;
    cal.inv_soft_iron.m[0][0] = 0.9f, cal.inv_soft_iron.m[1][1] = 1.1f;
    cal.inv_soft_iron.m[2][2] = 1.0f, cal.inv_soft_iron.m[0][1] = cal.inv_soft_iron.m[1][0] = 0.05f;
    for (fi = 0; fi < 3; ++fi)
        for (mode = 0; mode < 2; ++mode) {
            const ec_frame f = FRAMES[fi];
            ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
            ec_sim_rng rng;
            ec_sim_out so = sim_view(d);
            double worst = 0.0, worst_truth = 0.0;
            ec_sim_rng_seed(&rng, 11u + (uint64_t)mode);
            ec_sim_batch_random(f, &cfg, (ec_orient_mode)mode, N, &rng, &so);
            for (withcal = 0; withcal < 2; ++withcal)
                for (i = 0; i < N; ++i) {
                    ec_vec3 a = {d->accel[3 * i], d->accel[3 * i + 1], d->accel[3 * i + 2]};
                    ec_vec3 m = {d->mag[3 * i], d->mag[3 * i + 1], d->mag[3 * i + 2]};
                    const ec_calibration *c = withcal ? &cal : NULL;
                    ec_attitude att;
                    float h = -1.0f;
                    const ec_compass_status s1 = ec_compass_solve(f, a, m, c, &att);
                    CHECK(ec_compass_heading(f, a, m, c, &h) == s1);
                    CHECK(s1 == EC_COMPASS_OK && h >= 0.0f && h < 360.0f);
                    if (wrap_diff_deg(h, att.heading_deg) > worst)
                        worst = wrap_diff_deg(h, att.heading_deg);
                    if (!withcal && singular_margin(f, d->roll[i], d->pitch[i]) > 1.0 &&
                        wrap_diff_deg(h, d->heading[i]) > worst_truth)
                        worst_truth = wrap_diff_deg(h, d->heading[i]);
                }
            printf("heading only, frame %d mode %d: %.2e deg from the solve, %.2e from truth\n",
                   (int)f, mode, worst, worst_truth);
            CHECK(worst <= 1e-4);
            CHECK(worst_truth <= 0.01);
        }
    /* gimbal lock, exact: yaw carries the whole rotation in both */
    for (fi = 0; fi < 3; ++fi)
        for (e = 0; e < 36; ++e) {
            ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
            ec_sim_reading r;
            ec_attitude att;
            float h;
            ec_vec3 a, m;
            ec_sim_sample(FRAMES[fi], &cfg, fi == 1 ? 90.0f : 20.0f, fi == 1 ? 10.0f : -90.0f,
                          10.0f * (float)e, NULL, &r);
            a.x = r.accel_g[0], a.y = r.accel_g[1], a.z = r.accel_g[2];
            m.x = r.mag_ut[0], m.y = r.mag_ut[1], m.z = r.mag_ut[2];
            CHECK(ec_compass_solve(FRAMES[fi], a, m, NULL, &att) ==
                  ec_compass_heading(FRAMES[fi], a, m, NULL, &h));
            CHECK_NEAR(wrap_diff_deg(h, att.heading_deg), 0.0, 1e-4);
        }
    /* degenerate inputs: the same status as the solve, and NaN */
    for (fi = 0; fi < 3; ++fi)
        for (i = 0; i < 9; ++i) {
            const ec_vec3 a = {bad_a[i][0], bad_a[i][1], bad_a[i][2]};
            const ec_vec3 m = {bad_m[i][0], bad_m[i][1], bad_m[i][2]};
            ec_attitude att;
            float h = 0.0f;
            const ec_compass_status s1 = ec_compass_solve(FRAMES[fi], a, m, NULL, &att);
            CHECK(s1 != EC_COMPASS_OK);
            CHECK(ec_compass_heading(FRAMES[fi], a, m, NULL, &h) == s1);
            CHECK(isnan(h));
            CHECK(ec_compass_heading(FRAMES[fi], a, m, NULL, NULL) == s1);
        }
    {
        const ec_vec3 a = {0, 0, 1}, m = {30, 0, 40};
        ec_attitude att;
        float h = 0.0f;
        memset(&bad_cal, 0, sizeof bad_cal);
        bad_cal.inv_soft_iron.m[1][1] = nan;
        CHECK(ec_compass_heading(EC_FRAME_NED, a, m, &bad_cal, &h) == EC_COMPASS_NONFINITE);
        CHECK(isnan(h));
        /* the scalar paths leave a bad calibration to the per-sample test */
        CHECK(ec_compass_solve(EC_FRAME_NED, a, m, &bad_cal, &att) == EC_COMPASS_NONFINITE);
        CHECK(honest(&att, EC_COMPASS_NONFINITE));
        bad_cal.inv_soft_iron.m[1][1] = 1.0f, bad_cal.hard_iron_ut.z = inf;
        h = 0.0f;
        CHECK(ec_compass_heading(EC_FRAME_NED, a, m, &bad_cal, &h) == EC_COMPASS_NONFINITE);
        CHECK(isnan(h));
        CHECK(ec_compass_solve(EC_FRAME_ANDROID, a, m, &bad_cal, &att) == EC_COMPASS_NONFINITE);
        CHECK(honest(&att, EC_COMPASS_NONFINITE));
        h = 0.0f;
        CHECK(ec_compass_heading((ec_frame)9, a, m, NULL, &h) == EC_COMPASS_NONFINITE);
        CHECK(isnan(h));
        /* field north and down: heading 0 in NED; the overflow limits of the solve */
        CHECK(ec_compass_heading(EC_FRAME_NED, a, m, NULL, &h) == EC_COMPASS_OK && h == 0.0f);
    }
    for (fi = 0; fi < 3; ++fi)
        for (e = -30; e <= 38; ++e) {
            const float k = (float)pow(10.0, e);
            const ec_vec3 a = {0.3f * k, -0.2f * k, 0.9f * k}, m = {20.0f * k, 7.0f * k, 40.0f * k};
            float h;
            const ec_compass_status st = ec_compass_heading(FRAMES[fi], a, m, NULL, &h);
            CHECK((st == EC_COMPASS_OK) == (e >= 0 && e <= 17)); /* |m|^2 = 2049 k^2 */
            CHECK(st == EC_COMPASS_OK ? isfinite(h) : isnan(h));
        }
}

int main(void)
{
    data *d = malloc(sizeof *d);
    int fi, mode;
    if (!d) return 2;
    for (fi = 0; fi < 3; ++fi)
        for (mode = 0; mode < 2; ++mode) {
            round_trip(d, FRAMES[fi], (ec_orient_mode)mode, 0);
            round_trip(d, FRAMES[fi], (ec_orient_mode)mode, 1);
        }
    test_ranges_and_batch_equals_scalar(d);
    test_heading_only(d);
    test_singular_sets();
    test_degenerate();
    test_tilt();
    test_overflow();
    test_underflow();
    test_status_thresholds();
    free(d);
    return CHECK_REPORT("test_compass");
}

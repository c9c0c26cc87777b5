/* HAL mappings in C: the 24 proper ones, inversion, saturating negation,
 * and the six-pose solve on readings built here from first principles. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/hal.h"

#define LOG 60

/* A free-motion log built here: LOG orientations (rotations about three
 * axes by angles stepping through the circle), accel = R^T g and the field
 * in accelerometer axes R^T b, the magnetometer reading it through the
 * inverse of mapping k. Scaled by sa and sm. */
static void make_log(int k, double sa, double sm, float *acc, float *mag)
{
    ec_hal_map m, inv;
    const double dip = 50.0 * atan(1.0) / 45.0;
    const double g[3] = {0.0, 0.0, 1.0}, b[3] = {cos(dip), 0.0, sin(dip)};
    float prod[3 * LOG];
    int i, r, c;
    for (i = 0; i < LOG; ++i) {
        const double x = 0.37 * i, y = 0.23 * i + 0.5, z = 0.61 * i;
        const double cx = cos(x), sx = sin(x), cy = cos(y), sy = sin(y), cz = cos(z), sz = sin(z);
        /* R = Rz Ry Rx, rows r; accel = R^T g: column r of R is row r of R^T */
        const double R[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                                {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                                {-sy, cy * sx, cy * cx}};
        for (c = 0; c < 3; ++c) {
            double ga = 0.0, ba = 0.0;
            for (r = 0; r < 3; ++r) ga += R[r][c] * g[r], ba += R[r][c] * b[r];
            acc[3 * i + c] = (float)(sa * ga);
            prod[3 * i + c] = (float)(sm * ba);
        }
    }
    ec_hal_proper(k, &m);
    ec_hal_invert(&m, &inv);
    ec_hal_apply_f(prod, LOG, &inv, mag);
}

static int is_identity(const ec_hal_map *m)
{
    return m->channel[0] == 0 && m->channel[1] == 1 && m->channel[2] == 2 && m->sign[0] == 1 &&
           m->sign[1] == 1 && m->sign[2] == 1;
}

/* detect on degenerate and huge input. */
static void test_detect(void)
{
    static float acc[3 * LOG], mag[3 * LOG];
    float spread[24], b1, b2;
    ec_hal_map want, got;
    const double scales[4][2] = {{1.0, 50.0}, {1.0e36, 1.0e37}, {1.0e-30, 1.0e-35},
                                 {1.0e-38, 1.0e-39}}; /* the last: subnormal entries */
    int s, i, k;
    for (s = 0; s < 4; ++s) /* huge and tiny finite values change nothing */
        for (k = 0; k < 24; k += 7) {
            memset(&got, 0xee, sizeof got);
            make_log(k, scales[s][0], scales[s][1], acc, mag);
            ec_hal_proper(k, &want);
            CHECK(ec_hal_detect(acc, mag, LOG, &got, &b1, &b2, spread) == EC_OK);
            CHECK(memcmp(&got, &want, sizeof got) == 0);
            CHECK(b1 < 0.01f && b2 > 1.0f);
        }
    /* a still device: every mapping gives the same constant angle */
    for (i = 0; i < LOG; ++i) {
        acc[3 * i] = 0.0f, acc[3 * i + 1] = 0.0f, acc[3 * i + 2] = 1.0f;
        mag[3 * i] = 20.0f, mag[3 * i + 1] = 0.0f, mag[3 * i + 2] = 40.0f;
    }
    memset(&got, 0xee, sizeof got);
    CHECK(ec_hal_detect(acc, mag, LOG, &got, &b1, &b2, spread) == EC_ERR_UNDETERMINED);
    CHECK(is_identity(&got) && isnan(b1) && isnan(b2));
    for (k = 0; k < 24; ++k) CHECK(isnan(spread[k]));
    /* ... or held still with noise: turning by 0.5 deg is not enough */
    for (i = 0; i < LOG; ++i) {
        const double t = 0.5 * atan(1.0) / 45.0 * sin(0.7 * i);
        acc[3 * i] = (float)sin(t), acc[3 * i + 2] = (float)cos(t);
        mag[3 * i + 1] = (float)(40.0 * sin(t));
    }
    CHECK(ec_hal_detect(acc, mag, LOG, &got, &b1, &b2, spread) == EC_ERR_UNDETERMINED);
    /* too few rows and NaN: an error, the outputs still written */
    memset(&got, 0xee, sizeof got), b1 = b2 = 0.0f;
    CHECK(ec_hal_detect(acc, mag, 2, &got, &b1, &b2, NULL) == EC_ERR_TOO_FEW);
    CHECK(is_identity(&got) && isnan(b1) && isnan(b2));
    make_log(3, 1.0, 50.0, acc, mag);
    mag[7] = strtof("nan", NULL);
    CHECK(ec_hal_detect(acc, mag, LOG, &got, &b1, &b2, NULL) == EC_ERR_NONFINITE);
    /* a zero vector has no direction: its row is skipped */
    mag[6] = mag[7] = mag[8] = 0.0f;
    ec_hal_proper(3, &want);
    CHECK(ec_hal_detect(acc, mag, LOG, &got, &b1, &b2, NULL) == EC_OK);
    CHECK(memcmp(&got, &want, sizeof got) == 0 && b1 < 0.01f);
    for (i = 0; i < 3 * (LOG - 2); ++i) acc[i] = 0.0f;
    CHECK(ec_hal_detect(acc, mag, LOG, &got, &b1, &b2, NULL) == EC_ERR_TOO_FEW);
    CHECK(ec_hal_detect(NULL, mag, LOG, &got, &b1, &b2, NULL) == EC_ERR_NULL);
    CHECK(is_identity(&got));
}

/* ec_hal_solve writes its result on the error paths too. */
static void test_solve_errors(void)
{
    float r[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    ec_hal_solution sol;
    memset(&sol, 0xee, sizeof sol);
    CHECK(ec_hal_solve((const float(*)[3])r, 0.0f, 0, &sol) == EC_ERR_ARGUMENT);
    CHECK(is_identity(&sol.map) && sol.ok == 0 && sol.proper == 0 && sol.bad_pose == -1);
    CHECK(isnan(sol.change[0]) && isnan(sol.worst_cross_ratio));
    memset(&sol, 0xee, sizeof sol);
    CHECK(ec_hal_solve(NULL, 1.0f, 0, &sol) == EC_ERR_NULL);
    CHECK(is_identity(&sol.map) && sol.ok == 0);
    /* finite readings whose difference down - up overflows */
    r[0][0] = 3.0e38f, r[1][0] = -3.0e38f;
    memset(&sol, 0xee, sizeof sol);
    CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 0, &sol) == EC_ERR_NONFINITE);
    CHECK(sol.ok == 0 && is_identity(&sol.map));
    r[0][0] = 1.0e38f, r[1][0] = -1.0e38f; /* fits: x changes by 2e38, the others by 2 */
    CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 1, &sol) == EC_OK);
    CHECK(sol.ok == 0 && sol.problem == 3); /* the changes disagree: not ok */
}

int main(void)
{
    int k, proper, n_proper = 0;
    ec_hal_map m, inv, bad = {{0, 0, 2}, {1, 1, 1}};
    const int16_t in[6] = {-32768, 32767, 100, 1, -2, 3};
    int16_t out[6], back[6];
    for (k = 0; k < 24; ++k) {
        float product[6][3], sensor[6][3];
        ec_hal_solution sol;
        int pose, i;
        CHECK(ec_hal_proper(k, &m) == EC_OK);
        CHECK(ec_hal_check(&m, &proper) == EC_OK && proper == 1);
        n_proper += proper;
        CHECK(ec_hal_invert(&m, &inv) == EC_OK);
        /* Gravity-positive poses: product axis a down reads +1 g there, -1 g up;
         * the sensor sees them through the inverse mapping, plus a bias. */
        for (pose = 0; pose < 6; ++pose)
            for (i = 0; i < 3; ++i)
                product[pose][i] = (i == pose / 2) ? (pose % 2 ? -1.0f : 1.0f) : 0.01f * (float)i;
        CHECK(ec_hal_apply_f(&product[0][0], 6, &inv, &sensor[0][0]) == EC_OK);
        CHECK(ec_hal_solve((const float(*)[3])sensor, 1.0f, 0, &sol) == EC_OK);
        CHECK(sol.ok && sol.proper);
        CHECK(memcmp(&sol.map, &m, sizeof m) == 0);
    }
    CHECK(n_proper == 24);
    CHECK(ec_hal_proper(24, &m) == EC_ERR_ARGUMENT);
    CHECK(ec_hal_check(&bad, &proper) == EC_ERR_HAL_MAP);
    m.channel[0] = 1, m.channel[1] = 0, m.channel[2] = 2; /* swap x, y: a mirror */
    m.sign[0] = m.sign[1] = m.sign[2] = 1;
    CHECK(ec_hal_check(&m, &proper) == EC_OK && proper == 0);
    m.sign[0] = -1; /* and one negation: proper again */
    CHECK(ec_hal_check(&m, &proper) == EC_OK && proper == 1);
    m.channel[0] = 0, m.channel[1] = 1, m.channel[2] = 2, m.sign[0] = -1, m.sign[1] = -1, m.sign[2] = 1;
    CHECK(ec_hal_apply_i16(in, 2, &m, out) == EC_OK);
    CHECK(out[0] == 32767 && out[1] == -32767 && out[2] == 100); /* -(-32768) saturates */
    CHECK(ec_hal_invert(&m, &inv) == EC_OK);
    CHECK(ec_hal_apply_i16(out, 2, &inv, back) == EC_OK);
    CHECK(back[1] == 32767 && back[3] == 1 && back[4] == -2 && back[5] == 3);
    /* Each documented check names its problem (and the pose, where one is to
     * blame) on identity-mounted accelerometer poses spoilt by hand. */
    {
        static const float good[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                         {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        float r[6][3];
        ec_hal_solution sol;
        memcpy(r, good, sizeof r);
        CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 0, &sol) == EC_OK);
        CHECK(sol.ok && sol.problem == EC_HAL_PROBLEM_NONE && sol.bad_pose == EC_HAL_POSE_NONE);
        r[EC_HAL_Y_UP][1] = -0.1f, r[EC_HAL_Y_UP][2] = 0.9f; /* y up reads z */
        CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 0, &sol) == EC_OK);
        CHECK(!sol.ok && sol.problem == EC_HAL_PROBLEM_POSE_PAIR && sol.bad_pose == EC_HAL_Y_UP);
        memcpy(r, good, sizeof r);
        memcpy(r[EC_HAL_Y_DOWN], good[EC_HAL_X_DOWN], sizeof r[0]); /* x poses twice */
        memcpy(r[EC_HAL_Y_UP], good[EC_HAL_X_UP], sizeof r[0]);
        CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 0, &sol) == EC_OK);
        CHECK(!sol.ok && sol.problem == EC_HAL_PROBLEM_CHANNEL_TWICE &&
              sol.bad_pose == EC_HAL_Y_DOWN);
        memcpy(r, good, sizeof r);
        r[EC_HAL_Z_DOWN][2] = 0.5f, r[EC_HAL_Z_UP][2] = -0.5f; /* change 1 against 2 */
        CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 0, &sol) == EC_OK);
        CHECK(!sol.ok && sol.problem == EC_HAL_PROBLEM_CHANGE_SIZE &&
              sol.bad_pose == EC_HAL_Z_DOWN);
        memcpy(r, good, sizeof r);
        r[EC_HAL_X_DOWN][1] = 0.4f, r[EC_HAL_X_UP][1] = -0.4f; /* y changes 40 % of x */
        CHECK(ec_hal_solve((const float(*)[3])r, 1.0f, 0, &sol) == EC_OK);
        CHECK(!sol.ok && sol.problem == EC_HAL_PROBLEM_CROSS_TALK &&
              sol.bad_pose == EC_HAL_POSE_NONE);
    }
    test_detect();
    test_solve_errors();
    /* the pose names, in ec_hal_solve's input order */
    CHECK(strcmp(ec_hal_pose_str(EC_HAL_X_DOWN), "x_down") == 0);
    CHECK(strcmp(ec_hal_pose_str(EC_HAL_Z_UP), "z_up") == 0);
    CHECK(EC_HAL_Z_UP + 1 == EC_HAL_POSE_COUNT);
    CHECK(strcmp(ec_hal_pose_str(EC_HAL_POSE_NONE), "none") == 0);
    CHECK(strcmp(ec_hal_pose_str((ec_hal_pose)EC_HAL_POSE_COUNT), "unknown") == 0);
    return CHECK_REPORT("test_hal");
}

/* The golden vectors of tests/vectors (float64, independent generator)
 * checked against the float32 C core. usage: test_vectors VECTOR_DIR */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/sim.h"

#define MAX_COLS 64

typedef struct {
    char name[32];
    double value;
} tolerance;

static tolerance tols[16];
static int n_tols = 0;

static double tol(const char *name)
{
    int i;
    for (i = 0; i < n_tols; ++i)
        if (strcmp(tols[i].name, name) == 0) return tols[i].value;
    fprintf(stderr, "missing tolerance %s\n", name);
    exit(2);
}

static FILE *open_vec(const char *dir, const char *file)
{
    char path[1024];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", dir, file);
    f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    return f;
}

/* Splits a data line into words; '#' lines read tolerances and give 0. */
static int split(char *line, char **words)
{
    int n = 0;
    char *tok;
    if (line[0] == '#') {
        char name[32];
        double v;
        if (sscanf(line, "# tolerance %31s %lf", name, &v) == 2 && n_tols < 16) {
            strcpy(tols[n_tols].name, name);
            tols[n_tols++].value = v;
        }
        return 0;
    }
    for (tok = strtok(line, " \t\r\n"); tok && n < MAX_COLS; tok = strtok(NULL, " \t\r\n"))
        words[n++] = tok;
    return n;
}

static ec_frame frame_of(const char *s)
{
    if (strcmp(s, "ned") == 0) return EC_FRAME_NED;
    if (strcmp(s, "android") == 0) return EC_FRAME_ANDROID;
    if (strcmp(s, "win8") == 0) return EC_FRAME_WIN8;
    fprintf(stderr, "bad frame %s\n", s);
    exit(2);
}

static double wrap_diff(double a, double b) /* |a - b| modulo 360 */
{
    double d = fmod(fabs(a - b), 360.0);
    return d > 180.0 ? 360.0 - d : d;
}

static void test_sim_vectors(const char *dir)
{
    FILE *f = open_vec(dir, "sim_vectors.txt");
    char line[4096], *w[MAX_COLS];
    int rows = 0;
    n_tols = 0;
    while (fgets(line, sizeof line, f)) {
        double x[MAX_COLS];
        ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
        ec_sim_reading r;
        ec_mat3 rot;
        ec_frame frame;
        double mag_tol, vmax = 0.0, wrow = 0.0;
        int n = split(line, w), i, j, near_tie;
        if (n == 0) continue;
        CHECK(n == 44);
        if (n != 44) continue;
        frame = frame_of(w[0]);
        for (i = 1; i < n; ++i) x[i] = strtod(w[i], NULL);
        cfg.field_ut = (float)x[4];
        cfg.inclination_deg = (float)x[5];
        cfg.hard_iron_ut.x = (float)x[6];
        cfg.hard_iron_ut.y = (float)x[7];
        cfg.hard_iron_ut.z = (float)x[8];
        for (i = 0; i < 3; ++i) {
            double rs = 0.0;
            for (j = 0; j < 3; ++j) {
                cfg.soft_iron.m[i][j] = (float)x[9 + 3 * i + j];
                rs += fabs(x[9 + 3 * i + j]);
            }
            if (rs > wrow) wrow = rs;
            if (fabs(x[6 + i]) > vmax) vmax = fabs(x[6 + i]);
        }
        cfg.counts_per_g = (float)x[18];
        cfg.counts_per_ut = (float)x[19];
        CHECK(ec_frame_rotation(frame, (float)x[1], (float)x[2], (float)x[3], &rot) == EC_OK);
        for (i = 0; i < 9; ++i) CHECK_NEAR(rot.m[i / 3][i % 3], x[20 + i], tol("rotation"));
        CHECK(ec_sim_sample(frame, &cfg, (float)x[1], (float)x[2], (float)x[3], NULL, &r) == EC_OK);
        mag_tol = tol("mag_rel") * (x[4] * wrow + vmax);
        near_tie = x[43] != 0.0;
        for (i = 0; i < 3; ++i) {
            CHECK_NEAR(r.accel_g[i], x[29 + i], tol("accel_g"));
            CHECK_NEAR(r.mag_ut[i], x[32 + i], mag_tol);
            CHECK_NEAR(r.accel_counts[i], x[35 + i], near_tie ? tol("counts") : 0.0);
            CHECK_NEAR(r.mag_counts[i], x[38 + i], near_tie ? tol("counts") : 0.0);
        }
        if (!near_tie) CHECK(r.saturated == (uint8_t)x[41]);
        CHECK(wrap_diff(r.heading_deg, x[42]) <= tol("heading_deg"));
        ++rows;
    }
    fclose(f);
    CHECK(rows >= 300);
    printf("sim_vectors: %d rows\n", rows);
}

static void test_rng_vectors(const char *dir)
{
    FILE *f = open_vec(dir, "rng_vectors.txt");
    char line[1024], *w[MAX_COLS];
    unsigned long long last_seed = 0;
    ec_sim_rng rng;
    int rows = 0, started = 0;
    long expect_index = 0;
    const char *last_stream = "";
    char stream_buf[16] = "";
    while (fgets(line, sizeof line, f)) {
        unsigned long long seed;
        long index;
        uint32_t got;
        ec_rng *s;
        if (split(line, w) != 4) continue;
        seed = strtoull(w[0], NULL, 10);
        index = strtol(w[2], NULL, 10);
        if (!started || seed != last_seed || strcmp(w[1], last_stream) != 0) {
            ec_sim_rng_seed(&rng, (uint64_t)seed);
            last_seed = seed;
            strncpy(stream_buf, w[1], sizeof stream_buf - 1);
            last_stream = stream_buf;
            started = 1;
            expect_index = 0;
        }
        CHECK(index == expect_index);
        s = strcmp(w[1], "orient") == 0 ? &rng.orient : &rng.noise;
        got = ec_rng_next_u32(s);
        CHECK(got == (uint32_t)strtoul(w[3], NULL, 10));
        ++expect_index;
        ++rows;
    }
    fclose(f);
    CHECK(rows >= 100);
    printf("rng_vectors: %d rows\n", rows);
}

static void test_seeded_vectors(const char *dir)
{
    FILE *f = open_vec(dir, "seeded_vectors.txt");
    char line[4096], *w[MAX_COLS];
    char key[128] = "";
    ec_sim_rng rng;
    int rows = 0;
    n_tols = 0;
    while (fgets(line, sizeof line, f)) {
        double x[MAX_COLS];
        char k[128];
        ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
        ec_sim_reading r;
        ec_frame frame;
        ec_orient_mode mode;
        int n = split(line, w), i;
        if (n == 0) continue;
        CHECK(n == 19);
        if (n != 19) continue;
        for (i = 3; i < n; ++i) x[i] = strtod(w[i], NULL);
        frame = frame_of(w[0]);
        mode = strcmp(w[1], "uniform") == 0 ? EC_ORIENT_UNIFORM : EC_ORIENT_EULER;
        cfg.accel_noise_g = (float)x[14];
        cfg.mag_noise_ut = (float)x[15];
        cfg.hard_iron_ut.x = (float)x[16];
        cfg.hard_iron_ut.y = (float)x[17];
        cfg.hard_iron_ut.z = (float)x[18];
        snprintf(k, sizeof k, "%s %s %s %s %s", w[0], w[1], w[2], w[14], w[15]);
        if (strcmp(k, key) != 0) { /* a new block restarts its seed */
            strcpy(key, k);
            ec_sim_rng_seed(&rng, (uint64_t)strtoull(w[2], NULL, 10));
            CHECK(strtol(w[3], NULL, 10) == 0);
        }
        CHECK(ec_sim_random_sample(frame, &cfg, mode, &rng, &r) == EC_OK);
        CHECK(wrap_diff(r.roll_deg, x[4]) <= tol("angle_deg"));
        CHECK(wrap_diff(r.pitch_deg, x[5]) <= tol("angle_deg"));
        CHECK(wrap_diff(r.yaw_deg, x[6]) <= tol("angle_deg"));
        CHECK(wrap_diff(r.heading_deg, x[7]) <= tol("heading_deg"));
        for (i = 0; i < 3; ++i) {
            CHECK_NEAR(r.accel_g[i], x[8 + i], tol("accel_g"));
            CHECK_NEAR(r.mag_ut[i], x[11 + i], tol("mag_ut"));
        }
        ++rows;
    }
    fclose(f);
    CHECK(rows >= 1000);
    printf("seeded_vectors: %d rows\n", rows);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "tests/vectors";
    test_sim_vectors(dir);
    test_rng_vectors(dir);
    test_seeded_vectors(dir);
    return CHECK_REPORT("test_vectors");
}

/* The online calibration engine (online.h): input refusals, config and blob
 * plausibility, the figures a restored calibration reports, and the copy of
 * an engine into new storage. Built under -fsanitize=float-cast-overflow by
 * the sanitizer build: the sample sequences here once reached a float->int
 * cast of NaN in the region binning. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ecompass/online.h"
#include "ecompass/sim.h"
#include "../../c/src/magcal_internal.h"

#define CAP 64

/* Huge finite samples: their squares and the buffer's sum overflow float32. */
static void test_huge_samples(void)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(CAP) / sizeof(float)];
    const float seq[3][3] = {{0.0f, 0.0f, 3e38f}, {0.0f, 0.0f, 3.3e38f}, {0.0f, 0.0f, 1.0f}};
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    int i;
    cfg.capacity = CAP;
    cfg.min_samples[0] = 4u, cfg.min_samples[1] = 7u, cfg.min_samples[2] = 10u;
    CHECK(ec_online_init(&e, &cfg, storage, sizeof storage) == EC_OK);
    for (i = 0; i < 3; ++i) {
        const ec_status st = ec_online_update(&e, seq[i], -1.0f);
        ec_online_event ev;
        CHECK(st == (i < 2 ? EC_ERR_ARGUMENT : EC_OK));
        CHECK(ec_online_step(&e, &ev) == EC_OK);
    }
    CHECK(e.count == 1u && e.clock == 1u); /* only (0, 0, 1) was taken */
    CHECK(isfinite(e.sum[2]));
}

/* The region of a NaN or infinite direction is a valid region, not UB. */
static void test_region_of_nonfinite(void)
{
    const float bad[4] = {NAN, INFINITY, -INFINITY, 3e38f};
    int i, j;
    for (i = 0; i < 4; ++i)
        for (j = 0; j < 4; ++j) {
            const int r = ec_mc_region(bad[i], bad[j], bad[(i + j) % 4], 11, 23);
            CHECK(r >= 0 && r < 11 * 23);
        }
}

/* Every field outside its documented range is refused, by name. */
static void test_config_refusals(void)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(4096) / sizeof(float)];
    struct {
        const char *field;
        ec_online_config c;
    } bad[20];
    const char *why = NULL;
    int n = 0, i;
    for (i = 0; i < 20; ++i) bad[i].c = EC_ONLINE_CONFIG_DEFAULT;
    bad[n].field = "capacity", bad[n++].c.capacity = 15u;
    bad[n].field = "capacity", bad[n++].c.capacity = 4097u;
    bad[n].field = "slice_samples", bad[n++].c.slice_samples = 0u;
    bad[n].field = "min_samples[0]", bad[n++].c.min_samples[0] = 3u;
    bad[n].field = "min_samples[1]", bad[n++].c.min_samples[1] = 257u; /* > capacity */
    bad[n].field = "min_samples[2]", bad[n++].c.min_samples[2] = 9u;
    bad[n].field = "change_window", bad[n++].c.change_window = 0u;
    bad[n].field = "fit_interval", bad[n++].c.fit_interval = 0u;
    bad[n].field = "min_distance_ut", bad[n++].c.min_distance_ut = -1.0f;
    bad[n].field = "min_distance_ut", bad[n++].c.min_distance_ut = INFINITY;
    bad[n].field = "age_pct_per_day", bad[n++].c.age_pct_per_day = NAN;
    bad[n].field = "update_rate_hz", bad[n++].c.update_rate_hz = INFINITY;
    bad[n].field = "update_rate_hz", bad[n++].c.update_rate_hz = 0.0f;
    bad[n].field = "change_misfit_pct", bad[n++].c.change_misfit_pct = -2.0f;
    bad[n].field = "limits.min_field_ut", bad[n++].c.limits.max_field_ut = 5.0f;
    bad[n].field = "limits.max_fit_error_pct", bad[n++].c.limits.max_fit_error_pct = NAN;
    bad[n].field = "limits.min_coverage_pct", bad[n++].c.limits.min_coverage_pct[2] = 101.0f;
    bad[n].field = "limits.max_soft_iron_ratio", bad[n++].c.limits.max_soft_iron_ratio = 0.5f;
    bad[n].field = "limits.max_heading_sigma_deg", bad[n++].c.limits.max_heading_sigma_deg = 0.0f;
    for (i = 0; i < n; ++i) {
        CHECK(ec_online_check_config(&bad[i].c, &why) == EC_ERR_CONFIG);
        CHECK(why != NULL && strncmp(why, bad[i].field, strlen(bad[i].field)) == 0);
        CHECK(ec_online_init(&e, &bad[i].c, storage, sizeof storage) == EC_ERR_CONFIG);
    }
    CHECK(ec_online_check_config(&EC_ONLINE_CONFIG_DEFAULT, &why) == EC_OK && why == NULL);
    CHECK(ec_online_init(&e, NULL, storage, EC_ONLINE_STORAGE_BYTES(256) - 1u) == EC_ERR_STORAGE);
    CHECK(ec_online_init(&e, NULL, storage, EC_ONLINE_STORAGE_BYTES(256)) == EC_OK);
}

/* CRC-32 (IEEE 802.3) with a table, independent of online.c's bitwise one. */
static uint32_t crc32_table(const uint8_t *p, size_t n)
{
    uint32_t table[256], c;
    size_t i;
    int k;
    for (i = 0; i < 256; ++i) {
        c = (uint32_t)i;
        for (k = 0; k < 8; ++k) c = c & 1u ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
    c = 0xFFFFFFFFu;
    for (i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

static void put(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* A blob by the layout of online.h: model 10, V, W^-1 row-major, B, fitted B, fit error. */
static void make_blob(uint8_t blob[EC_ONLINE_BLOB_BYTES], const float v[3], const float w[9],
                      float b_ut, float fitted_ut, float err_pct)
{
    uint32_t crc;
    int k;
    memset(blob, 0, EC_ONLINE_BLOB_BYTES);
    memcpy(blob, "ECMC", 4);
    blob[4] = 1u, blob[6] = (uint8_t)EC_ONLINE_BLOB_BYTES, blob[8] = 10u;
    for (k = 0; k < 3; ++k) put(blob + 12 + 4 * k, v[k]);
    for (k = 0; k < 9; ++k) put(blob + 24 + 4 * k, w[k]);
    put(blob + 60, b_ut), put(blob + 64, fitted_ut), put(blob + 68, err_pct);
    crc = crc32_table(blob, 72);
    for (k = 0; k < 4; ++k) blob[72 + k] = (uint8_t)(crc >> (8 * k));
}

/* The blob's model byte set to m, its CRC recomputed. */
static void set_model(uint8_t blob[EC_ONLINE_BLOB_BYTES], uint8_t m)
{
    uint32_t crc;
    int k;
    blob[8] = m;
    crc = crc32_table(blob, 72);
    for (k = 0; k < 4; ++k) blob[72 + k] = (uint8_t)(crc >> (8 * k));
}

/* Blobs with a valid CRC but contents no accepted calibration can have. */
static void test_blob_plausibility(void)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(256) / sizeof(float)];
    const float v[3] = {10.0f, -5.0f, 3.0f}, big_v[3] = {2e5f, 0.0f, 0.0f};
    const float good[9] = {1.25f, 0.0f, 0.0f, 0.0f, 0.8f, 0.0f, 0.0f, 0.0f, 1.0f};
    const float bad_w[6][9] = {
        {0, 0, 0, 0, 0, 0, 0, 0, 0},                 /* singular */
        {2.0f, 0, 0, 0, 1.0f, 0, 0, 0, 1.0f},        /* det 2 */
        {-1.0f, 0, 0, 0, -1.0f, 0, 0, 0, 1.0f},      /* det 1, not positive definite */
        {4.0f, 0, 0, 0, 0.5f, 0, 0, 0, 0.5f},        /* det 1, eigenvalue ratio 8 > 3 */
        {1.0f, 0.2f, 0, 0, 1.0f, 0, 0, 0, 1.0f},     /* det 1, not symmetric */
        {1.0f, 0, 0, 0, 1.0f, 0, 0, 0, 1.0001f}};    /* det within tolerance: accepted */
    uint8_t blob[EC_ONLINE_BLOB_BYTES];
    int i;
    CHECK(ec_online_init(&e, NULL, storage, sizeof storage) == EC_OK);
    for (i = 0; i < 6; ++i) {
        make_blob(blob, v, bad_w[i], 45.0f, 45.0f, 0.5f);
        CHECK(ec_online_restore(&e, blob) == (i < 5 ? EC_ERR_BLOB : EC_OK));
        CHECK(e.have_cal == (i < 5 ? 0 : 1));
        e.have_cal = 0;
    }
    make_blob(blob, v, good, 45.0f, 45.0f, -0.1f); /* negative fit error */
    CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
    make_blob(blob, v, good, 45.0f, 45.0f, 3.5f); /* above limits.max_fit_error_pct (3) */
    CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
    make_blob(blob, v, good, 5.0f, 5.0f, 0.5f); /* B below limits.min_field_ut (10) */
    CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
    make_blob(blob, v, good, 95.0f, 95.0f, 0.5f); /* B above limits.max_field_ut (90) */
    CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
    make_blob(blob, v, good, 45.0f, 0.0f, 0.5f); /* fitted B 0 */
    CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
    make_blob(blob, big_v, good, 45.0f, 45.0f, 0.5f); /* V beyond EC_ONLINE_MAX_ABS_UT */
    CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
    {   /* a fitted B the acceptance's field bound refuses, B itself plausible */
        const float fitted[5] = {3e38f, 1e6f, 95.0f, 1e-38f, 1e-44f};
        for (i = 0; i < 5; ++i) {
            make_blob(blob, v, good, 50.0f, fitted[i], 0.5f);
            CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
        }
    }
    {   /* W^-1 of a shape the model cannot fit: 4 is s I, 7 diagonal */
        const float full[9] = {1.1f, 0.05f, 0.0f, 0.05f, 0.9114f, 0.0f, 0.0f, 0.0f, 1.0f};
        const float diag[9] = {1.0f, 0.2f, 0.0f, 0.2f, 1.04f, 0.0f, 0.0f, 0.0f, 1.0f};
        const float sphere[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
        make_blob(blob, v, full, 45.0f, 45.0f, 0.5f);
        set_model(blob, 4u);
        CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
        set_model(blob, 7u);
        CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
        make_blob(blob, v, diag, 45.0f, 45.0f, 0.5f);
        set_model(blob, 7u);
        CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
        make_blob(blob, v, good, 45.0f, 45.0f, 0.5f); /* diagonal, not a sphere */
        set_model(blob, 4u);
        CHECK(ec_online_restore(&e, blob) == EC_ERR_BLOB);
        CHECK(e.have_cal == 0);
        set_model(blob, 7u);
        CHECK(ec_online_restore(&e, blob) == EC_OK && e.cal.model == 7);
        make_blob(blob, v, sphere, 45.0f, 45.0f, 0.5f);
        set_model(blob, 4u);
        CHECK(ec_online_restore(&e, blob) == EC_OK && e.cal.model == 4);
        e.have_cal = 0;
    }
    CHECK(e.have_cal == 0); /* nothing changed */
    make_blob(blob, v, good, 45.0f, 45.0f, 0.5f);
    CHECK(ec_online_restore(&e, blob) == EC_OK);
    CHECK(e.have_cal == 1 && e.stale == 0 && e.cal_figures_known == 0);
    CHECK(e.cal.hard_iron_ut.x == 10.0f && e.cal.inv_soft_iron.m[1][1] == 0.8f);
    CHECK(e.cal.field_ut == 45.0f && e.cal.fit_error_pct == 0.5f);
    /* unknown, not 0: the sigmas unbounded, coverage, spread and wobble not measured */
    CHECK(isinf(e.cal_figures.heading_sigma_deg) && e.cal_figures.heading_sigma_deg > 0.0f);
    CHECK(isinf(e.cal_figures.hard_iron_sigma_ut) && isinf(e.cal_figures.soft_iron_sigma));
    CHECK(isnan(e.cal_figures.coverage_pct) && isnan(e.cal_figures.field_spread_pct) &&
          isnan(e.cal_figures.wobble_pct));
}

/* A MotionCal packet's calibration adopted as the current one: the model
 * from the shape of W^-1, the values as sent, the figures unknown; a
 * calibration the engine could not accept is refused, nothing changed. */
static void test_motioncal_calibration_is_adopted(void)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(256) / sizeof(float)];
    /* det = 1.1 * 0.9114 - 0.05^2 = 0.9999... (within EC_ONLINE_DET_TOLERANCE) */
    const float full[9] = {1.1f, 0.05f, 0.0f, 0.05f, 0.9114f, 0.0f, 0.0f, 0.0f, 1.0f};
    const float diag[9] = {1.25f, 0.0f, 0.0f, 0.0f, 0.8f, 0.0f, 0.0f, 0.0f, 1.0f};
    const float sphere[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
    const float det2[9] = {2.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
    const float *shapes[3] = {full, diag, sphere};
    const int32_t models[3] = {10, 7, 4};
    ec_motioncal_cal mc;
    uint8_t packet[EC_MOTIONCAL_PACKET_BYTES];
    int i, k;
    CHECK(ec_online_init(&e, NULL, storage, sizeof storage) == EC_OK);
    for (i = 0; i < 3; ++i) {
        ec_motioncal_cal got;
        memset(&mc, 0, sizeof mc);
        mc.hard_iron_ut.x = 31.5f, mc.hard_iron_ut.y = -12.25f, mc.hard_iron_ut.z = 40.0f;
        mc.field_ut = 48.5f;
        for (k = 0; k < 9; ++k) mc.inv_soft_iron.m[k / 3][k % 3] = shapes[i][k];
        /* through the wire format, as a board receives it */
        CHECK(ec_motioncal_encode(&mc, packet) == EC_OK);
        CHECK(ec_motioncal_decode(packet, &got) == EC_OK);
        CHECK(ec_online_adopt_motioncal(&e, &got) == EC_OK);
        CHECK(e.have_cal == 1 && e.stale == 0 && e.cal_figures_known == 0);
        CHECK(e.cal.model == models[i]);
        CHECK(e.cal.hard_iron_ut.x == 31.5f && e.cal.hard_iron_ut.y == -12.25f &&
              e.cal.hard_iron_ut.z == 40.0f);
        CHECK(e.cal.field_ut == 48.5f && e.cal.fitted_field_ut == 48.5f);
        for (k = 0; k < 9; ++k) CHECK(e.cal.inv_soft_iron.m[k / 3][k % 3] == shapes[i][k]);
        CHECK(e.cal.fit_error_pct == EC_ONLINE_CONFIG_DEFAULT.limits.max_fit_error_pct);
        CHECK(isinf(e.cal_figures.heading_sigma_deg) && isnan(e.cal_figures.coverage_pct));
        CHECK(isinf(ec_online_aged_error_pct(&e)) == 0);
        {   /* what it adopted saves and restores like its own */
            uint8_t blob[EC_ONLINE_BLOB_BYTES];
            CHECK(ec_online_save(&e, blob) == EC_OK);
            CHECK(ec_online_restore(&e, blob) == EC_OK && e.cal.model == models[i]);
        }
    }
    /* refused, the current calibration (the sphere) unchanged */
    memset(&mc, 0, sizeof mc);
    mc.hard_iron_ut.x = 5.0f;
    mc.field_ut = 48.5f;
    for (k = 0; k < 9; ++k) mc.inv_soft_iron.m[k / 3][k % 3] = det2[k];
    CHECK(ec_online_adopt_motioncal(&e, &mc) == EC_ERR_ARGUMENT);
    for (k = 0; k < 9; ++k) mc.inv_soft_iron.m[k / 3][k % 3] = sphere[k];
    mc.field_ut = 5.0f; /* below limits.min_field_ut */
    CHECK(ec_online_adopt_motioncal(&e, &mc) == EC_ERR_ARGUMENT);
    mc.field_ut = 48.5f;
    mc.hard_iron_ut.y = NAN;
    CHECK(ec_online_adopt_motioncal(&e, &mc) == EC_ERR_ARGUMENT);
    CHECK(e.cal.model == 4 && e.cal.hard_iron_ut.x == 31.5f);
    CHECK(ec_online_adopt_motioncal(NULL, &mc) == EC_ERR_NULL);
    CHECK(ec_online_adopt_motioncal(&e, NULL) == EC_ERR_NULL);
}

#define NS 3000

typedef struct {
    float mag[3 * NS];
} sim_buf;

/* NS uniform random orientations, V given, W = I, 0.3 uT noise. */
static void simulate(sim_buf *b, float vx, float vy, float vz)
{
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng;
    ec_sim_reading r;
    int i;
    cfg.hard_iron_ut.x = vx, cfg.hard_iron_ut.y = vy, cfg.hard_iron_ut.z = vz;
    cfg.mag_noise_ut = 0.3f;
    ec_sim_rng_seed(&rng, 11u);
    for (i = 0; i < NS; ++i) {
        CHECK(ec_sim_random_sample(EC_FRAME_NED, &cfg, EC_ORIENT_UNIFORM, &rng, &r) == EC_OK);
        memcpy(b->mag + 3 * i, r.mag_ut, sizeof r.mag_ut);
    }
}

/* A restored calibration of the right V and W^-1 with a tiny fit error: the
 * new fits' errors are larger (noise), so only their finite heading sigma
 * can replace it. With a restored sigma of 0 none ever did. */
static void test_restored_is_replaceable(sim_buf *b)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(256) / sizeof(float)];
    const float v[3] = {20.0f, -10.0f, 5.0f}, w[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    uint8_t blob[EC_ONLINE_BLOB_BYTES];
    int i, accepted = 0;
    simulate(b, v[0], v[1], v[2]);
    CHECK(ec_online_init(&e, NULL, storage, sizeof storage) == EC_OK);
    make_blob(blob, v, w, 50.0f, 50.0f, 0.01f);
    CHECK(ec_online_restore(&e, blob) == EC_OK);
    for (i = 0; i < NS && !accepted; ++i) {
        ec_online_event ev;
        CHECK(ec_online_update(&e, b->mag + 3 * i, -1.0f) == EC_OK);
        CHECK(ec_online_step(&e, &ev) == EC_OK);
        accepted = ev == EC_ONLINE_ACCEPTED;
    }
    CHECK(accepted && e.n_resets == 0u); /* replaced on its merits, not after a reset */
    CHECK(e.cal_figures_known == 1 && isfinite(e.cal_figures.heading_sigma_deg) &&
          e.cal.fit_error_pct > 0.01f);
}

/* A copy made mid-fit runs on in its own storage, exactly as the original
 * would have, after the original's storage is gone (ASan sees any access). */
static void test_copy_is_independent(const sim_buf *b)
{
    static ec_online a, ref, c;
    const size_t bytes = EC_ONLINE_STORAGE_BYTES(256);
    float *sa = calloc(bytes, 1), *sr = calloc(bytes, 1), *sc = calloc(bytes, 1);
    int i, copied = 0;
    CHECK(sa && sr && sc);
    if (!sa || !sr || !sc) return;
    CHECK(ec_online_init(&a, NULL, sa, bytes) == EC_OK);
    CHECK(ec_online_init(&ref, NULL, sr, bytes) == EC_OK);
    CHECK(ec_online_copy(&c, &a, sc, bytes - 1u) == EC_ERR_STORAGE);
    for (i = 0; i < NS; ++i) {
        ec_online_event ev;
        if (!copied && ref.fitting) { /* copy with a job running on the snapshot */
            CHECK(ec_online_copy(&c, &a, sc, bytes) == EC_OK);
            memset(sa, 0xFF, bytes);
            free(sa);
            copied = 1;
        }
        ec_online_update(&ref, b->mag + 3 * i, -1.0f);
        ec_online_step(&ref, &ev);
        ec_online_update(copied ? &c : &a, b->mag + 3 * i, -1.0f);
        ec_online_step(copied ? &c : &a, &ev);
    }
    CHECK(copied && ref.n_accepted >= 1u);
    CHECK(c.n_accepted == ref.n_accepted && c.count == ref.count && c.clock == ref.clock);
    CHECK(memcmp(&c.cal, &ref.cal, sizeof c.cal) == 0);
    CHECK(memcmp(sc, sr, bytes) == 0);
    if (!copied) free(sa);
    free(sr);
    free(sc);
}

/* A round's first fit takes the samples stored while it folds (its
 * snapshot ends up larger than the buffer was when it began), and it is
 * accepted once its acceptance figures are known: the field spread and
 * wobble, reported only, read NaN at the acceptance and follow a few steps
 * later, equal to the one-shot figures of the fit on its snapshot. */
static void test_rounds_take_new_samples_and_decide_early(sim_buf *b)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(256) / sizeof(float)];
    uint32_t began_with = 0u;
    int i, fitting = 0, accepted_at = -1, pending_steps = 0;
    simulate(b, -35.0f, 60.0f, 12.0f);
    CHECK(ec_online_init(&e, NULL, storage, sizeof storage) == EC_OK);
    for (i = 0; i < NS && accepted_at < 0; ++i) {
        ec_online_event ev;
        CHECK(ec_online_update(&e, b->mag + 3 * i, -1.0f) == EC_OK);
        CHECK(ec_online_step(&e, &ev) == EC_OK);
        if (e.fitting && !fitting) began_with = e.count;
        fitting = e.fitting;
        if (ev == EC_ONLINE_ACCEPTED) accepted_at = i;
    }
    CHECK(accepted_at > 0 && e.cal.model == 10);
    CHECK(e.round_count > began_with);
    CHECK(e.figures_pending && isnan(e.cal_figures.field_spread_pct) &&
          isnan(e.cal_figures.wobble_pct) && isfinite(e.cal_figures.heading_sigma_deg));
    for (; i < NS && e.figures_pending; ++i, ++pending_steps) {
        ec_online_event ev;
        CHECK(ec_online_update(&e, b->mag + 3 * i, -1.0f) == EC_OK);
        CHECK(ec_online_step(&e, &ev) == EC_OK && ev == EC_ONLINE_NONE);
    }
    CHECK(!e.figures_pending && !e.fitting && pending_steps > 0);
    {
        ec_magcal_figures q;
        CHECK(ec_magcal_quality(e.snap, e.round_count, &e.cal, &q) == EC_OK);
        CHECK(e.cal_figures.field_spread_pct == q.field_spread_pct &&
              e.cal_figures.wobble_pct == q.wobble_pct &&
              e.cal_figures.coverage_pct == q.coverage_pct);
        /* computed in the fit's scaled units, whose centre and scale are
         * those of the samples the round began with: 0.05 % here */
        CHECK(fabsf(e.cal_figures.heading_sigma_deg / q.heading_sigma_deg - 1.0f) < 2e-3f);
    }
}

static float frac_of(float x) { return x - floorf(x); }

/* A hand-held device (roll, pitch within +-50 deg) with the accelerometer:
 * some rounds' 10-element fit is refused on coverage and the aided fit
 * that follows is accepted, near the truth (V within 1 uT); without the
 * accelerometer no sample is static and no fit is aided. */
static void test_handheld_is_calibrated_through_the_aided_fit(void)
{
    static float storage[EC_ONLINE_STORAGE_BYTES(256) / sizeof(float)];
    ec_sim_config board = EC_SIM_CONFIG_DEFAULT;
    int with_accel;
    board.hard_iron_ut.x = 120.0f, board.hard_iron_ut.y = -40.0f, board.soft_iron.m[0][0] = 1.15f;
    board.mag_noise_ut = 0.3f, board.accel_noise_g = 0.005f;
    for (with_accel = 0; with_accel < 2; ++with_accel) {
        ec_online e;
        ec_sim_rng rng;
        int i, aided_accepts = 0;
        ec_sim_rng_seed(&rng, 77u);
        CHECK(ec_online_init(&e, NULL, storage, sizeof storage) == EC_OK);
        for (i = 0; i < 3000; ++i) {
            const float t = (float)i / 50.0f;
            ec_sim_reading r;
            ec_online_event ev;
            ec_sim_sample(EC_FRAME_NED, &board, 50.0f * (4.0f * fabsf(frac_of(0.13f * t) - 0.5f) - 1.0f),
                          50.0f * (4.0f * fabsf(frac_of(0.071f * t) - 0.5f) - 1.0f),
                          360.0f * frac_of(0.047f * t), &rng, &r);
            CHECK(ec_online_update_accel(&e, r.mag_ut, with_accel ? r.accel_g : NULL, t) == EC_OK);
            CHECK(ec_online_step(&e, &ev) == EC_OK);
            aided_accepts += ev == EC_ONLINE_ACCEPTED && e.cal_aided;
        }
        if (with_accel) {
            CHECK(aided_accepts > 0);
            CHECK(e.have_cal && e.cal.model == 10);
            CHECK(e.n_static > 200u);
            CHECK(fabsf(e.cal.hard_iron_ut.x - 120.0f) < 1.0f);
            CHECK(fabsf(e.cal.hard_iron_ut.y + 40.0f) < 1.0f);
            CHECK(fabsf(e.cal.hard_iron_ut.z) < 1.0f);
        } else {
            CHECK(aided_accepts == 0 && e.n_static == 0u);
        }
    }
}

/* The getters: nothing before a calibration, then what was adopted, and the
 * counters of what was offered. */
static void test_getters_report_the_calibration_and_counters(void)
{
    static ec_online e;
    static float storage[EC_ONLINE_STORAGE_BYTES(256) / sizeof(float)];
    const float w[9] = {1.25f, 0.0f, 0.0f, 0.0f, 0.8f, 0.0f, 0.0f, 0.0f, 1.0f};
    const float samples[3][3] = {{20.0f, 0.0f, 40.0f}, {0.0f, 20.0f, 40.0f}, {-20.0f, 0.0f, 40.0f}};
    ec_motioncal_cal mc;
    ec_magcal_result cal;
    ec_magcal_figures fig;
    ec_online_state st;
    int k;
    CHECK(ec_online_init(&e, NULL, storage, sizeof storage) == EC_OK);
    CHECK(ec_online_get_state(&e, &st) == EC_OK);
    CHECK(st.has_calibration == 0 && st.stale == 0 && st.fitting == 0 && st.updates == 0u &&
          st.stored_samples == 0u && st.n_accepted == 0u && st.last_model == 0);
    cal.model = -7; /* refused: nothing written */
    CHECK(ec_online_calibration(&e, &cal, &fig) == EC_ERR_NO_CALIBRATION && cal.model == -7);
    for (k = 0; k < 3; ++k) CHECK(ec_online_update(&e, samples[k], -1.0f) == EC_OK);
    CHECK(ec_online_get_state(&e, &st) == EC_OK);
    CHECK(st.updates == 3u && st.stored_samples >= 1u && st.stored_samples <= 3u &&
          st.static_samples == 0u);
    memset(&mc, 0, sizeof mc);
    mc.hard_iron_ut.x = -4.5f, mc.hard_iron_ut.y = 7.0f, mc.hard_iron_ut.z = 12.25f;
    mc.field_ut = 45.0f;
    for (k = 0; k < 9; ++k) mc.inv_soft_iron.m[k / 3][k % 3] = w[k];
    CHECK(ec_online_adopt_motioncal(&e, &mc) == EC_OK);
    CHECK(ec_online_calibration(&e, &cal, NULL) == EC_OK);
    CHECK(cal.model == 7 && cal.hard_iron_ut.x == -4.5f && cal.hard_iron_ut.y == 7.0f &&
          cal.hard_iron_ut.z == 12.25f && cal.field_ut == 45.0f);
    for (k = 0; k < 9; ++k) CHECK(cal.inv_soft_iron.m[k / 3][k % 3] == w[k]);
    CHECK(ec_online_calibration(&e, &cal, &fig) == EC_OK && isinf(fig.heading_sigma_deg));
    CHECK(ec_online_get_state(&e, &st) == EC_OK);
    CHECK(st.has_calibration == 1 && st.figures_known == 0 && st.calibration_aided == 0 &&
          st.stale == 0);
    CHECK(ec_online_get_state(NULL, &st) == EC_ERR_NULL && ec_online_get_state(&e, NULL) == EC_ERR_NULL);
    CHECK(ec_online_calibration(NULL, &cal, NULL) == EC_ERR_NULL &&
          ec_online_calibration(&e, NULL, &fig) == EC_ERR_NULL);
}

int main(void)
{
    static sim_buf b;
    test_huge_samples();
    test_region_of_nonfinite();
    test_config_refusals();
    test_blob_plausibility();
    test_motioncal_calibration_is_adopted();
    test_getters_report_the_calibration_and_counters();
    test_restored_is_replaceable(&b);
    test_copy_is_independent(&b);
    test_rounds_take_new_samples_and_decide_early(&b);
    test_handheld_is_calibrated_through_the_aided_fit();
    CHECK(strcmp(ec_online_event_str(EC_ONLINE_NONE), "none") == 0);
    CHECK(strcmp(ec_online_event_str(EC_ONLINE_RESET), "reset") == 0);
    CHECK(EC_ONLINE_RESET + 1 == EC_ONLINE_EVENT_COUNT);
    CHECK(strcmp(ec_online_event_str((ec_online_event)EC_ONLINE_EVENT_COUNT), "unknown") == 0);
    return CHECK_REPORT("test_online");
}

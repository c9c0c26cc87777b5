/* ec_sim_batch_random / ec_sim_batch_angles with arbitrary configurations,
 * angles and seeds. Contract: no crash; an error writes nothing and leaves
 * the generator unchanged; ok outputs are finite, headings in [0, 360),
 * the counts are the rounded, clamped readings with `saturated` telling
 * when one was clamped; one batch equals n single-sample calls bit for bit. */
#include "ecompass/sim.h"
#include "fuzz.h"

#define MAXN 70 /* more than one block of 64 */

typedef struct {
    float ang[4][MAXN], acc[3 * MAXN], mag[3 * MAXN];
    int16_t ac[3 * MAXN], mc[3 * MAXN];
    uint8_t sat[MAXN];
} sim_buf;

static ec_sim_out view(sim_buf *b)
{
    ec_sim_out o = {b->ang[0], b->ang[1], b->ang[2], b->ang[3], b->acc, b->mag, b->ac, b->mc, b->sat};
    return o;
}

/* int16 count of a reading as documented: round to nearest, clamp. */
static int count_ok(float v, float scale, int16_t c, int *clamped)
{
    const double x = rint((double)(v * scale)); /* the product is a float32 in the core */
    const double want = x > 32767.0 ? 32767.0 : x < -32768.0 ? -32768.0 : x;
    *clamped |= want != x;
    return (double)c == want;
}

static void check_ok(const ec_sim_config *cfg, sim_buf *b, size_t n)
{
    size_t i;
    int j;
    FUZZ_ASSERT(all_finite(b->acc, 3 * n) && all_finite(b->mag, 3 * n));
    for (i = 0; i < n; ++i) {
        int clamped = 0;
        FUZZ_ASSERT(b->ang[3][i] >= 0.0f && b->ang[3][i] < 360.0f);
        for (j = 0; j < 3; ++j) {
            FUZZ_ASSERT(count_ok(b->acc[3 * i + (size_t)j], cfg->counts_per_g, b->ac[3 * i + (size_t)j], &clamped));
            FUZZ_ASSERT(count_ok(b->mag[3 * i + (size_t)j], cfg->counts_per_ut, b->mc[3 * i + (size_t)j], &clamped));
        }
        FUZZ_ASSERT(b->sat[i] == clamped);
    }
}

static void same_as_batch(const ec_sim_reading *r, const sim_buf *b, size_t i)
{
    FUZZ_ASSERT(memcmp(&r->roll_deg, &b->ang[0][i], 4) == 0 && memcmp(&r->pitch_deg, &b->ang[1][i], 4) == 0);
    FUZZ_ASSERT(memcmp(&r->yaw_deg, &b->ang[2][i], 4) == 0 && memcmp(&r->heading_deg, &b->ang[3][i], 4) == 0);
    FUZZ_ASSERT(memcmp(r->accel_g, b->acc + 3 * i, 12) == 0 && memcmp(r->mag_ut, b->mag + 3 * i, 12) == 0);
    FUZZ_ASSERT(memcmp(r->accel_counts, b->ac + 3 * i, 6) == 0 && memcmp(r->mag_counts, b->mc + 3 * i, 6) == 0);
    FUZZ_ASSERT(r->saturated == b->sat[i]);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static sim_buf b1, b2, before;
    fuzz_in in = {data, size};
    const uint8_t head = fuzz_u8(&in);
    const ec_frame f = (ec_frame)(head % 4);
    const ec_orient_mode mode = (ec_orient_mode)((head >> 2) % 3); /* 2: unknown */
    ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    ec_sim_rng rng, rng0;
    ec_sim_out o1 = view(&b1);
    float *cf = &cfg.field_ut;
    size_t n, i;
    int j;
    ec_status s;
    /* overwrite a prefix of the config's floats: the rest stays plausible */
    const int nf = fuzz_u8(&in) % 21; /* sizeof(ec_sim_config) / 4 = 20 */
    for (j = 0; j < nf && j < (int)(sizeof cfg / sizeof(float)); ++j) cf[j] = fuzz_f32(&in);
    ec_sim_rng_seed(&rng, ((uint64_t)fuzz_u32(&in) << 32) | fuzz_u32(&in));
    n = fuzz_u8(&in) % (MAXN + 1);
    memset(&b1, 0xa5, sizeof b1), memset(&before, 0xa5, sizeof before);
    if (head & 0x40) { /* at given angles */
        for (i = 0; i < n; ++i)
            b2.ang[0][i] = fuzz_f32(&in), b2.ang[1][i] = fuzz_f32(&in), b2.ang[2][i] = fuzz_f32(&in);
        rng0 = rng;
        s = ec_sim_batch_angles(f, &cfg, b2.ang[0], b2.ang[1], b2.ang[2], n, &rng, &o1);
        if (s != EC_OK) {
            FUZZ_ASSERT(memcmp(&b1, &before, sizeof b1) == 0);
            FUZZ_ASSERT(memcmp(&rng, &rng0, sizeof rng) == 0);
            return 0;
        }
        FUZZ_ASSERT(ec_sim_check_config(f, &cfg) == EC_OK);
        check_ok(&cfg, &b1, n);
        for (i = 0; i < n; ++i) { /* scalar loop from the same generator state */
            ec_sim_reading r;
            FUZZ_ASSERT(ec_sim_sample(f, &cfg, b2.ang[0][i], b2.ang[1][i], b2.ang[2][i], &rng0, &r) == EC_OK);
            same_as_batch(&r, &b1, i);
        }
        FUZZ_ASSERT(memcmp(&rng, &rng0, sizeof rng) == 0);
        return 0;
    }
    rng0 = rng;
    s = ec_sim_batch_random(f, &cfg, mode, n, &rng, &o1);
    if (s != EC_OK) {
        FUZZ_ASSERT(memcmp(&b1, &before, sizeof b1) == 0);
        FUZZ_ASSERT(memcmp(&rng, &rng0, sizeof rng) == 0);
        return 0;
    }
    check_ok(&cfg, &b1, n);
    /* n single samples from the same start: the same bits */
    for (i = 0; i < n; ++i) {
        ec_sim_reading r;
        FUZZ_ASSERT(ec_sim_random_sample(f, &cfg, mode, &rng0, &r) == EC_OK);
        same_as_batch(&r, &b1, i);
    }
    FUZZ_ASSERT(memcmp(&rng, &rng0, sizeof rng) == 0);
    return 0;
}

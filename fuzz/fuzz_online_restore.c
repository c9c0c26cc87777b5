/* ec_online_restore on arbitrary 76-byte blobs. Half the inputs get a valid
 * header and (independently) a valid CRC-32 patched in, so the fuzzer
 * reaches the value checks behind them. Contract: no crash; a refused blob
 * (EC_ERR_BLOB) changes nothing; an accepted one saves back to the same
 * bytes, has finite values, and the engine keeps working with it (the
 * compass on it: an ok row is finite, updates and steps run). */
#include "ecompass/compass.h"
#include "ecompass/online.h"
#include "fuzz.h"

#define CAP 16u

/* CRC-32 (IEEE 802.3, reflected 0xEDB88320), four bits at a time from a
 * 16-entry table: an implementation independent of the engine's. */
static uint32_t crc32_ieee(const uint8_t *p, size_t n)
{
    static const uint32_t t[16] = {
        0x00000000u, 0x1db71064u, 0x3b6e20c8u, 0x26d930acu, 0x76dc4190u, 0x6b6b51f4u,
        0x4db26158u, 0x5005713cu, 0xedb88320u, 0xf00f9344u, 0xd6d6a3e8u, 0xcb61b38cu,
        0x9b64c2b0u, 0x86d3d2d4u, 0xa00ae278u, 0xbdbdf21cu};
    uint32_t c = 0xffffffffu;
    size_t i;
    for (i = 0; i < n; ++i) {
        c = t[(c ^ p[i]) & 15u] ^ (c >> 4);
        c = t[(c ^ (uint32_t)(p[i] >> 4)) & 15u] ^ (c >> 4);
    }
    return ~c;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static float storage[EC_ONLINE_STORAGE_BYTES(CAP) / sizeof(float) + 1];
    static ec_online e, e0;
    fuzz_in in = {data, size};
    const uint8_t flags = fuzz_u8(&in);
    uint8_t blob[EC_ONLINE_BLOB_BYTES], back[EC_ONLINE_BLOB_BYTES];
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    ec_status s;
    int i;
    cfg.capacity = CAP, cfg.min_samples[0] = 4, cfg.min_samples[1] = 7, cfg.min_samples[2] = 10;
    cfg.fit_interval = 5;
    fuzz_bytes(&in, blob, sizeof blob);
    if (flags & 1) {
        static const uint8_t models[3] = {4, 7, 10};
        blob[0] = 'E', blob[1] = 'C', blob[2] = 'M', blob[3] = 'C';
        blob[4] = 1, blob[5] = 0, blob[6] = EC_ONLINE_BLOB_BYTES, blob[7] = 0;
        blob[8] = models[blob[8] % 3], blob[9] &= 1, blob[10] = blob[11] = 0;
    }
    if (flags & 2) {
        const uint32_t c = crc32_ieee(blob, 72);
        for (i = 0; i < 4; ++i) blob[72 + i] = (uint8_t)(c >> (8 * i));
    }
    FUZZ_ASSERT(ec_online_init(&e, &cfg, storage, sizeof storage) == EC_OK);
    e0 = e;
    s = ec_online_restore(&e, blob);
    if (s != EC_OK) {
        FUZZ_ASSERT(s == EC_ERR_BLOB);
        FUZZ_ASSERT(memcmp(&e, &e0, sizeof e) == 0);
        FUZZ_ASSERT(ec_online_save(&e, back) == EC_ERR_NO_CALIBRATION);
        return 0;
    }
    FUZZ_ASSERT(ec_online_save(&e, back) == EC_OK);
    FUZZ_ASSERT(memcmp(back, blob, sizeof blob) == 0);
    FUZZ_ASSERT(all_finite(&e.cal.hard_iron_ut.x, 3) && all_finite(&e.cal.inv_soft_iron.m[0][0], 9));
    FUZZ_ASSERT(!isnan(ec_online_aged_error_pct(&e)));
    {
        /* the restored calibration in the compass */
        ec_calibration cal;
        float acc[3] = {0.1f, -0.2f, 0.97f}, mag[3], o[6][1], rot[9], q[4];
        uint8_t st;
        ec_compass_out co = {o[0], o[1], o[2], o[3], o[4], o[5], rot, q, &st};
        cal.hard_iron_ut = e.cal.hard_iron_ut;
        cal.inv_soft_iron = e.cal.inv_soft_iron;
        mag[0] = fuzz_f32(&in), mag[1] = fuzz_f32(&in), mag[2] = fuzz_f32(&in);
        FUZZ_ASSERT(ec_compass_batch(EC_FRAME_NED, acc, mag, 1, &cal, &co, NULL) == EC_OK);
        if (st == EC_COMPASS_OK) FUZZ_ASSERT(all_finite(rot, 9) && all_finite(q, 4) && isfinite(o[5][0]));
    }
    while (in.n >= 12) { /* the engine goes on from the restored state */
        float m[3];
        ec_online_event ev;
        m[0] = fuzz_f32(&in), m[1] = fuzz_f32(&in), m[2] = fuzz_f32(&in);
        s = ec_online_update(&e, m, -1.0f);
        FUZZ_ASSERT(s == update_status_expected(m));
        FUZZ_ASSERT(ec_online_step(&e, &ev) == EC_OK);
    }
    return 0;
}

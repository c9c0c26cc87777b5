/* Updates to the first accepted calibration, for bench/bench_online_latency.py.
 * Reads S streams of N float32 magnetometer samples (uT, [S][N][3], native
 * byte order) from a file and prints, per stream, three update counts (0:
 * never within N):
 *  - engine: the default online engine, one ec_online_step per update;
 *  - oracle: the engine's own 10-element fit and bounds (ec_magcal_fit_algebraic,
 *    ec_magcal_quality, ec_magcal_reasons with the engine's limits) run on
 *    its buffer after every update: the engine with no latency at all;
 *  - fill: the update at which the buffer (capacity 360) first holds
 *    FILL_SAMPLES samples, when the companion software's first 10-element
 *    fit could start under the same duplicate rule.
 * usage: bench_online_latency FILE S N */
#include <stdio.h>
#include <stdlib.h>

#include "ecompass/magcal.h"
#include "ecompass/online.h"

#define FILL_SAMPLES 250u /* docs/references.md section 2: v5's 10-element minimum */
#define FILL_CAPACITY 360u

static uint8_t store_a[EC_ONLINE_STORAGE_BYTES(256)], store_b[EC_ONLINE_STORAGE_BYTES(256)];
static uint8_t store_c[EC_ONLINE_STORAGE_BYTES(FILL_CAPACITY)];

/* The 10-element fit of the buffer passes every acceptance bound. */
static int oracle_accepts(const ec_online *e)
{
    ec_magcal_result fit;
    ec_magcal_figures q;
    if (e->count < e->cfg.min_samples[2]) return 0;
    return ec_magcal_fit_algebraic(10, e->mag, e->count, 0.0f, &fit) == EC_OK &&
           ec_magcal_quality(e->mag, e->count, &fit, &q) == EC_OK &&
           ec_magcal_reasons(&fit, &q, e->count, &e->cfg.limits) == 0u;
}

int main(int argc, char **argv)
{
    FILE *f;
    float *mag;
    long s, n, k, ns;
    if (argc != 4 || (ns = atol(argv[2])) <= 0 || (n = atol(argv[3])) <= 0) {
        fprintf(stderr, "usage: bench_online_latency FILE STREAMS SAMPLES\n");
        return 2;
    }
    mag = malloc((size_t)(n * 3) * sizeof *mag);
    f = fopen(argv[1], "rb");
    if (!mag || !f) {
        fprintf(stderr, "bench_online_latency: cannot read %s\n", argv[1]);
        return 2;
    }
    for (s = 0; s < ns; ++s) {
        ec_online engine, oracle, fill;
        ec_online_config big = EC_ONLINE_CONFIG_DEFAULT;
        long first[3] = {0, 0, 0};
        if (fread(mag, sizeof *mag, (size_t)(n * 3), f) != (size_t)(n * 3)) {
            fprintf(stderr, "bench_online_latency: %s holds fewer than %ld streams\n", argv[1], ns);
            return 2;
        }
        big.capacity = FILL_CAPACITY;
        if (ec_online_init(&engine, NULL, store_a, sizeof store_a) != EC_OK ||
            ec_online_init(&oracle, NULL, store_b, sizeof store_b) != EC_OK ||
            ec_online_init(&fill, &big, store_c, sizeof store_c) != EC_OK)
            return 2;
        for (k = 0; k < n && !(first[0] && first[1] && first[2]); ++k) {
            ec_online_event ev;
            const float *b = mag + 3 * k;
            if (!first[0]) {
                ec_online_update(&engine, b, -1.0f);
                ec_online_step(&engine, &ev);
                if (ev == EC_ONLINE_ACCEPTED) first[0] = k + 1;
            }
            if (!first[1]) {
                ec_online_update(&oracle, b, -1.0f);
                if (oracle_accepts(&oracle)) first[1] = k + 1;
            }
            if (!first[2]) {
                ec_online_update(&fill, b, -1.0f);
                if (fill.count >= FILL_SAMPLES) first[2] = k + 1;
            }
        }
        printf("%ld %ld %ld\n", first[0], first[1], first[2]);
    }
    fclose(f);
    free(mag);
    return 0;
}

/**
 * @file rng.h
 * @brief The specified pseudo-random generator: xoshiro128+ seeded by SplitMix64.
 *
 * Specified here, not left to rand(), so that the same seed gives the same
 * output on every platform, from C and from Python alike.
 *
 * - SplitMix64 (Steele, Lea & Flood, OOPSLA 2014): s += 0x9E3779B97F4A7C15;
 *   z = s; z = (z ^ z>>30) * 0xBF58476D1CE4E5B9; z = (z ^ z>>27) * 0x94D049BB133111EB;
 *   return z ^ z>>31.
 * - xoshiro128+ (Blackman & Vigna, 2018), 32-bit state words s0..s3:
 *   out = s0 + s3; t = s1 << 9; s2 ^= s0; s3 ^= s1; s1 ^= s2; s0 ^= s3;
 *   s2 ^= t; s3 = rotl(s3, 11).
 * - uniform: (out >> 8) * 2^-24, in [0, 1) with 24 bits: the high bits, since
 *   the low bits of xoshiro128+ are the weak ones.
 * - normal pair (Box & Muller 1958): u1 = ((a >> 8) + 1) 2^-24 in (0, 1],
 *   u2 = (b >> 8) 2^-24, r = sqrt(-2 ln u1): (r cos 2 pi u2, r sin 2 pi u2).
 */
#ifndef ECOMPASS_RNG_H
#define ECOMPASS_RNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** xoshiro128+ state (16 bytes). Never all zero. */
typedef struct {
    uint32_t s[4];
} ec_rng;

/**
 * Seed from a SplitMix64 generator whose state is @p *splitmix_state; takes
 * two of its outputs o1, o2 and sets s = (lo o1, hi o1, lo o2, hi o2).
 */
void ec_rng_seed_splitmix(ec_rng *rng, uint64_t *splitmix_state);

/** Next raw 32-bit output. */
uint32_t ec_rng_next_u32(ec_rng *rng);

/** Uniform in [0, 1), 24-bit resolution. */
float ec_rng_uniform(ec_rng *rng);

/** Two independent standard normal deviates (consumes two outputs). */
void ec_rng_normal_pair(ec_rng *rng, float *z0, float *z1);

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_RNG_H */

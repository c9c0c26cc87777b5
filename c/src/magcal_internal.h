/* Pieces of magcal.c that the accelerometer-aided fit (aided.c) builds on.
 * Internal: the names carry a double underscore and may change. */
#ifndef ECOMPASS_MAGCAL_INTERNAL_H
#define ECOMPASS_MAGCAL_INTERNAL_H

#include "ecompass/magcal.h"

int ec__mc_normalise(ec__magcal_samples *s);
void ec__mc_sample_p(const ec__magcal_samples *s, size_t i, float p[3]);
int ec__mc_n_params(int32_t model);
void ec__mc_params_to_l(int32_t model, const float *th, float l[9]);
void ec__mc_fit_to_params(const ec_magcal_result *fit, const ec__magcal_samples *s, float *th);
void ec__mc_unscale(int32_t model, const ec__magcal_samples *s, const float c[3],
                    const float l[9], float field_ut, ec_magcal_result *out);
int ec__mc_cholesky_factor(float *m, int np);
void ec__mc_cholesky_apply(const float *m, int np, const float *y, float *x);
void ec__mc_sym3_eigen(const float a[9], float d[3], float v[9]);
float ec__mc_fit_error_pct(const ec_magcal_result *fit, const float *mag, size_t n);
float ec__mc_det3(const float m[9]);

#endif

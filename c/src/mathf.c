#include "ecompass/mathf.h"

#include "mathf_inline.h"

void ec_sincos_deg(float x_deg, float *sin_out, float *cos_out)
{
    float s, c;
    ec__sincos_deg(x_deg, &s, &c);
    if (sin_out) *sin_out = s;
    if (cos_out) *cos_out = c;
}

float ec_atan2_deg(float y, float x) { return ec__atan2_deg(y, x); }

float ec_asin_deg(float x) { return ec__asin_deg(x); }

float ec_logf(float x) { return ec__logf(x); }

float ec_wrap360_deg(float x_deg) { return ec__wrap360(x_deg); }

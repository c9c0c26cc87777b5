/**
 * @file types.h
 * @brief Small value types shared by every module: 3-vectors and 3x3 matrices.
 *
 * Passed and returned by value; row-major, m[row][col].
 */
#ifndef ECOMPASS_TYPES_H
#define ECOMPASS_TYPES_H

#ifdef __cplusplus
extern "C" {
#endif

/** A 3-vector; the frame and unit are given by the name of the variable. */
typedef struct {
    float x, y, z;
} ec_vec3;

/** A 3x3 matrix, row-major: m[row][col]. */
typedef struct {
    float m[3][3];
} ec_mat3;

#ifdef __cplusplus
}
#endif

#endif /* ECOMPASS_TYPES_H */

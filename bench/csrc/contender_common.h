/*
 * Pieces shared by the two numeric contenders of the benchmark (handwritten.c and
 * paper_numeric.c): the lumped parameters, a 3x3 inverse by the adjugate, the small
 * products, M = I_b 1 + m_nt J^T J.  Static inline, so each contender stays one
 * translation unit that the compiler optimises whole.
 */
#ifndef CONTENDER_COMMON_H
#define CONTENDER_COMMON_H

#include <math.h>

#include "reference_c.h"

/* The emitted kernels' normalised singularity threshold (deltagen.derivation.program.Tolerances.singular). */
#define SING_TOL 1e-6

static inline void nan_fill(double *v, int n) {
    int i;
    for (i = 0; i < n; ++i) v[i] = (double)NAN;
}

/* Lumped quantities: m_nt, m_b r_Gb g and I_b (docs/model.md, "Parameters"). */
static inline void lumped(const delta_params *p, double *m_nt, double *mrg, double *i_b) {
    const double r = p->r_forearm, la = p->l_a;
    *m_nt = p->m_plate + p->m_payload + 3.0 * (1.0 - r) * p->m_forearm;
    *mrg = la * (0.5 * p->m_arm + p->m_elbow + r * p->m_forearm) * p->g;
    *i_b = p->i_motor + la * la * (p->m_arm * (1.0 / 3.0) + p->m_elbow + r * p->m_forearm);
}

/* inv = m^-1 by the adjugate; returns det(m). */
static inline double inverse3(const double m[9], double inv[9]) {
    double det, r;
    inv[0] = m[4] * m[8] - m[5] * m[7];
    inv[3] = m[5] * m[6] - m[3] * m[8];
    inv[6] = m[3] * m[7] - m[4] * m[6];
    det = m[0] * inv[0] + m[1] * inv[3] + m[2] * inv[6];
    r = 1.0 / det;
    inv[0] *= r;
    inv[3] *= r;
    inv[6] *= r;
    inv[1] = (m[2] * m[7] - m[1] * m[8]) * r;
    inv[2] = (m[1] * m[5] - m[2] * m[4]) * r;
    inv[4] = (m[0] * m[8] - m[2] * m[6]) * r;
    inv[5] = (m[2] * m[3] - m[0] * m[5]) * r;
    inv[7] = (m[1] * m[6] - m[0] * m[7]) * r;
    inv[8] = (m[0] * m[4] - m[1] * m[3]) * r;
    return det;
}

/* out = m v */
static inline void mul3v(const double m[9], const double v[3], double out[3]) {
    out[0] = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
    out[1] = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
    out[2] = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
}

/* out = m^T v */
static inline void mul3tv(const double m[9], const double v[3], double out[3]) {
    out[0] = m[0] * v[0] + m[3] * v[1] + m[6] * v[2];
    out[1] = m[1] * v[0] + m[4] * v[1] + m[7] * v[2];
    out[2] = m[2] * v[0] + m[5] * v[1] + m[8] * v[2];
}

/* M = I_b 1 + m_nt J^T J (symmetric). */
static inline void mass_of(double m_nt, double i_b, const double J[9], double M[9]) {
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = i; j < 3; ++j) {
            const double v = m_nt * (J[i] * J[j] + J[3 + i] * J[3 + j] + J[6 + i] * J[6 + j]);
            M[3 * i + j] = v;
            M[3 * j + i] = v;
        }
        M[4 * i] += i_b;
    }
}

#endif

/*
 * A replica of the input validation that wraps every emitted kernel (the template's
 * load_params, the finiteness of the inputs, the NaN-or-copy store), without any model
 * computation: timed on its own, it is the share of an emitted kernel's time that the
 * public contract costs.  Three input vectors, three outputs (as delta_inverse_dynamics).
 * The benchmark prefers a replica extracted from the emitted file itself (bench/validation.py);
 * this hand-written one is the fallback when that extraction fails.
 */
#include <math.h>
#include <stddef.h>

#include "reference_c.h"

static int all_finite(const double *v, int n) {
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

static int load_params(const delta_params *p, double pv[12]) {
    if (p == NULL) return DELTA_BAD_INPUT;
    pv[0] = p->r_a;
    pv[1] = p->r_b;
    pv[2] = p->l_a;
    pv[3] = p->l_b;
    pv[4] = p->m_plate;
    pv[5] = p->m_payload;
    pv[6] = p->m_forearm;
    pv[7] = p->m_arm;
    pv[8] = p->m_elbow;
    pv[9] = p->i_motor;
    pv[10] = p->r_forearm;
    pv[11] = p->g;
    if (!all_finite(pv, 12)) return DELTA_BAD_INPUT;
    if (!(p->r_a >= 0.0) || !(p->r_b >= 0.0) || !(p->l_a > 0.0) || !(p->l_b > 0.0))
        return DELTA_BAD_INPUT;
    if (!(p->m_plate >= 0.0) || !(p->m_payload >= 0.0) || !(p->m_forearm >= 0.0) ||
        !(p->m_arm >= 0.0) || !(p->m_elbow >= 0.0) || !(p->i_motor >= 0.0))
        return DELTA_BAD_INPUT;
    if (!(p->r_forearm >= 0.0) || !(p->r_forearm <= 1.0) || !(p->g >= 0.0))
        return DELTA_BAD_INPUT;
    if (!(p->l_a + p->l_b > fabs(p->r_a - p->r_b))) return DELTA_BAD_INPUT;
    return DELTA_OK;
}

int contract_checks(const delta_params *p, const double a[3], const double b[3],
                    const double c[3], double out[3]) {
    double pv[12], res[3];
    int status, i;
    if (out == NULL) return DELTA_BAD_INPUT;
    status = load_params(p, pv);
    if (status == DELTA_OK && (a == NULL || !all_finite(a, 3))) status = DELTA_BAD_INPUT;
    if (status == DELTA_OK && (b == NULL || !all_finite(b, 3))) status = DELTA_BAD_INPUT;
    if (status == DELTA_OK && (c == NULL || !all_finite(c, 3))) status = DELTA_BAD_INPUT;
    for (i = 0; i < 3; ++i) res[i] = a[i];
    if (status == DELTA_OK && !all_finite(res, 3)) status = DELTA_SINGULAR;
    for (i = 0; i < 3; ++i) out[i] = status == DELTA_OK ? res[i] : (double)NAN;
    return status;
}

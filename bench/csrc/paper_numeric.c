/*
 * The paper's original numeric method (Codourey 1996, section 3 and eq. 24, 28):
 * everything from the direct geometric model f(q) (FK by sphere intersection, hw_fk).
 *
 *   J_ij       = (f_i(q + D e_j) - f_i(q)) / D                     (eq. 3-4, forward differences)
 *   X-ddot     = (f(q(h)) - 2 f(q) + f(q(-h))) / h^2,  q(t) = q + t q-dot + t^2/2 q-ddot   (eq. 28)
 *   J-dot q-dot: the same with q-ddot = 0 (eq. 25)
 *   M = I_b + m_nt J^T J, c = m_nt J^T J-dot q-dot, g = -J^T G_n - Gamma_Gb  (eq. 27a-c)
 *   tau = I_b q-ddot + m_nt J^T (X-ddot + g e_z) - m_b r_Gb g cos q     (eq. 24)
 *
 * The kernels that take x (from fk) use it as f(q), so J costs three extra FK
 * evaluations (the paper's four, one of them handed in).  The paper gives no
 * numeric Christoffel matrix: there is no paper_coriolis_matrix.
 * Steps: D = sqrt(eps) |q|-scaled for first differences, h = eps^(1/4) / |q-dot|
 * for second differences (the usual optimum of truncation against round-off).
 */
#include <math.h>
#include <stddef.h>

#include "contender_common.h"

#define FD_STEP 1.4901161193847656e-08   /* sqrt(2^-52) */
#define FD2_STEP 1.220703125e-04         /* (2^-52)^(1/4) */

/* J by forward differences of FK around (q, x = f(q)); 3 FK evaluations. */
static int fd_jacobian(const delta_params *p, const double q[3], const double x[3], double J[9]) {
    int i, j;
    for (j = 0; j < 3; ++j) {
        double qh[3], xh[3];
        const double step = FD_STEP * (1.0 + fabs(q[j]));
        double delta;
        qh[0] = q[0];
        qh[1] = q[1];
        qh[2] = q[2];
        qh[j] += step;
        delta = qh[j] - q[j]; /* the step actually taken */
        if (hw_fk(p, qh, xh) != DELTA_OK) return DELTA_SINGULAR;
        for (i = 0; i < 3; ++i) J[3 * i + j] = (xh[i] - x[i]) / delta;
    }
    return DELTA_OK;
}

/* Second time derivative of f(q(t)) at t = 0 with q(t) = q + t qd + t^2/2 qdd (qdd may be NULL). */
static int fd_accel(const delta_params *p, const double q[3], const double x[3],
                    const double qd[3], const double qdd[3], double acc[3]) {
    double qp[3], qm[3], xp[3], xm[3];
    const double speed = fabs(qd[0]) + fabs(qd[1]) + fabs(qd[2]);
    const double h = FD2_STEP / (speed > 1.0 ? speed : 1.0);
    int k;
    for (k = 0; k < 3; ++k) {
        const double curve = qdd ? 0.5 * h * h * qdd[k] : 0.0;
        qp[k] = q[k] + h * qd[k] + curve;
        qm[k] = q[k] - h * qd[k] + curve;
    }
    if (hw_fk(p, qp, xp) != DELTA_OK || hw_fk(p, qm, xm) != DELTA_OK) return DELTA_SINGULAR;
    for (k = 0; k < 3; ++k) acc[k] = (xp[k] - 2.0 * x[k] + xm[k]) / (h * h);
    return DELTA_OK;
}

int paper_ik(const delta_params *p, const double x[3], double q[3]) { return hw_ik(p, x, q); }

int paper_fk(const delta_params *p, const double q[3], double x[3]) { return hw_fk(p, q, x); }

int paper_jacobian(const delta_params *p, const double q[3], const double x[3], double J[9]) {
    int st = fd_jacobian(p, q, x, J);
    if (st != DELTA_OK) nan_fill(J, 9);
    return st;
}

int paper_jacobian_inverse(const delta_params *p, const double q[3], const double x[3],
                           double Jinv[9]) {
    double J[9], det, scale;
    int st = fd_jacobian(p, q, x, J);
    if (st == DELTA_OK) {
        det = inverse3(J, Jinv);
        scale = p->l_a * p->l_a * p->l_a;
        if (!(fabs(det) >= SING_TOL * scale)) st = DELTA_SINGULAR;
    }
    if (st != DELTA_OK) nan_fill(Jinv, 9);
    return st;
}

int paper_jdot_qdot(const delta_params *p, const double q[3], const double x[3],
                    const double qd[3], double a[3]) {
    int st = fd_accel(p, q, x, qd, NULL, a);
    if (st != DELTA_OK) nan_fill(a, 3);
    return st;
}

int paper_mass_matrix(const delta_params *p, const double q[3], const double x[3], double M[9]) {
    double J[9], m_nt, mrg, i_b;
    int st = fd_jacobian(p, q, x, J);
    if (st != DELTA_OK) {
        nan_fill(M, 9);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    mass_of(m_nt, i_b, J, M);
    return DELTA_OK;
}

int paper_coriolis(const delta_params *p, const double q[3], const double x[3],
                   const double qd[3], double c[3]) {
    double J[9], a[3], m_nt, mrg, i_b;
    int k, st = fd_jacobian(p, q, x, J);
    if (st == DELTA_OK) st = fd_accel(p, q, x, qd, NULL, a);
    if (st != DELTA_OK) {
        nan_fill(c, 3);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    mul3tv(J, a, c);
    for (k = 0; k < 3; ++k) c[k] *= m_nt;
    return DELTA_OK;
}

int paper_gravity(const delta_params *p, const double q[3], const double x[3], double g[3]) {
    double J[9], m_nt, mrg, i_b;
    int k, st = fd_jacobian(p, q, x, J);
    if (st != DELTA_OK) {
        nan_fill(g, 3);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    for (k = 0; k < 3; ++k) g[k] = m_nt * p->g * J[6 + k] - mrg * cos(q[k]);
    return DELTA_OK;
}

int paper_inverse_dynamics(const delta_params *p, const double q[3], const double qd[3],
                           const double qdd[3], double tau[3]) {
    double x[3], J[9], xdd[3], f[3], m_nt, mrg, i_b;
    int k, st = hw_fk(p, q, x);
    if (st == DELTA_OK) st = fd_jacobian(p, q, x, J);
    if (st == DELTA_OK) st = fd_accel(p, q, x, qd, qdd, xdd);
    if (st != DELTA_OK) {
        nan_fill(tau, 3);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    xdd[2] += p->g;
    mul3tv(J, xdd, f);
    for (k = 0; k < 3; ++k) tau[k] = i_b * qdd[k] + m_nt * f[k] - mrg * cos(q[k]);
    return DELTA_OK;
}

int paper_forward_dynamics(const delta_params *p, const double q[3], const double qd[3],
                           const double tau[3], double qdd[3]) {
    double x[3], J[9], a[3], M[9], Mi[9], f[3], rhs[3], m_nt, mrg, i_b, det, tr;
    int k, st = hw_fk(p, q, x);
    if (st == DELTA_OK) st = fd_jacobian(p, q, x, J);
    if (st == DELTA_OK) st = fd_accel(p, q, x, qd, NULL, a);
    if (st != DELTA_OK) {
        nan_fill(qdd, 3);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    mass_of(m_nt, i_b, J, M);
    a[2] += p->g;
    mul3tv(J, a, f);
    for (k = 0; k < 3; ++k) rhs[k] = tau[k] - m_nt * f[k] + mrg * cos(q[k]);
    det = inverse3(M, Mi);
    tr = (M[0] + M[4] + M[8]) / 3.0;
    if (!(det >= SING_TOL * tr * tr * tr)) {
        nan_fill(qdd, 3);
        return DELTA_SINGULAR;
    }
    for (k = 0; k < 3; ++k) qdd[k] = Mi[3 * k] * rhs[0] + Mi[3 * k + 1] * rhs[1] + Mi[3 * k + 2] * rhs[2];
    return DELTA_OK;
}

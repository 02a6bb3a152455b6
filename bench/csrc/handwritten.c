/*
 * Hand-written numeric Delta model (Codourey 1996, lumped masses), the benchmark's
 * baseline: what a controls engineer writes from the paper and docs/model.md.
 *
 *   P_i  = Rz(phi_i) [R + l_a cos q_i, 0, -l_a sin q_i],  R = r_a - r_b   (sphere centres)
 *   s_i  = x - P_i                                           (eq. 7, forearm vector)
 *   b_i  = Rz(phi_i) [l_a sin q_i, 0, l_a cos q_i]           (eq. 11)
 *   e_i  = Rz(phi_i) [l_a cos q_i, 0, -l_a sin q_i]          (b-dot_i / q-dot_i, eq. 15)
 *   S J = -D,  D = diag(s_i . b_i)                           (eq. 12-13)
 *   S a = -r,  r_i = |s-dot_i|^2 + q-dot_i^2 s_i . e_i       (eq. 14: a = J-dot q-dot)
 *   tau = I_b q-ddot + m_nt J^T (X-ddot + g e_z) - m_b r_Gb g cos q   (eq. 24)
 *
 * S^-1 by its adjugate and one division.  FK: the plate point is where the three
 * spheres |x - P_i| = l_b meet, on the normal through the circumcentre of the
 * triangle P_1 P_2 P_3; of the two points the lower one (conventions).
 */
#include <math.h>
#include <stddef.h>

#include "contender_common.h"

#define HALF_SQRT3 0.86602540378443864676
static const double CPHI[3] = {1.0, -0.5, -0.5};
static const double SPHI[3] = {0.0, HALF_SQRT3, -HALF_SQRT3};

/* Per-arm geometry at q, and s_i when the plate position is known. */
typedef struct arms {
    double c[3], s[3]; /* cos q_i, sin q_i */
    double P[9];       /* sphere centres, row i */
    double S[9];       /* s_i, row i */
    double b[9];       /* b_i, row i */
    double d[3];       /* s_i . b_i */
} arms;

static inline void centres(const delta_params *p, const double q[3], arms *a) {
    const double R = p->r_a - p->r_b;
    int i;
    for (i = 0; i < 3; ++i) {
        const double qi = q[i]; /* one local, so the compiler merges sin and cos into sincos */
        const double c = cos(qi), s = sin(qi);
        const double rho = R + p->l_a * c;
        a->c[i] = c;
        a->s[i] = s;
        a->P[3 * i] = rho * CPHI[i];
        a->P[3 * i + 1] = rho * SPHI[i];
        a->P[3 * i + 2] = -p->l_a * a->s[i];
    }
}

static inline void forearms(const delta_params *p, const double x[3], arms *a) {
    int i;
    for (i = 0; i < 3; ++i) {
        const double ls = p->l_a * a->s[i];
        double *s = a->S + 3 * i, *b = a->b + 3 * i;
        s[0] = x[0] - a->P[3 * i];
        s[1] = x[1] - a->P[3 * i + 1];
        s[2] = x[2] - a->P[3 * i + 2];
        b[0] = ls * CPHI[i];
        b[1] = ls * SPHI[i];
        b[2] = p->l_a * a->c[i];
        a->d[i] = s[0] * b[0] + s[1] * b[1] + s[2] * b[2];
    }
}

/* S^-1 of the arms, with the type-2 test |det S| / l_b^3. */
static inline int s_inverse(const delta_params *p, const arms *a, double Si[9]) {
    const double det = inverse3(a->S, Si);
    const double lb3 = p->l_b * p->l_b * p->l_b;
    return fabs(det) >= SING_TOL * lb3 ? DELTA_OK : DELTA_SINGULAR;
}

static inline void jacobian_of(const arms *a, const double Si[9], double J[9]) {
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) J[3 * i + j] = -Si[3 * i + j] * a->d[j];
}

/* Plate velocity X-dot = J q-dot = -S^-1 D q-dot and s-dot_i = X-dot + b_i q-dot_i. */
static inline void forearm_rates(const arms *a, const double Si[9], const double qd[3], double xd[3],
                          double sd[9]) {
    double dq[3];
    int i, k;
    for (i = 0; i < 3; ++i) dq[i] = -a->d[i] * qd[i];
    mul3v(Si, dq, xd);
    for (i = 0; i < 3; ++i)
        for (k = 0; k < 3; ++k) sd[3 * i + k] = xd[k] + a->b[3 * i + k] * qd[i];
}

/* s_i . e_i, with e_i = d b_i / d q_i. */
static inline double s_dot_e(const delta_params *p, const arms *a, int i) {
    const double lc = p->l_a * a->c[i];
    const double *s = a->S + 3 * i;
    return lc * (s[0] * CPHI[i] + s[1] * SPHI[i]) - p->l_a * a->s[i] * s[2];
}

/* r_i = |s-dot_i|^2 + q-dot_i^2 (s_i . e_i): the right-hand side of S a = -r. */
static inline void velocity_products(const delta_params *p, const arms *a, const double sd[9],
                              const double qd[3], double r[3]) {
    int i;
    for (i = 0; i < 3; ++i) {
        const double *v = sd + 3 * i;
        r[i] = v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + qd[i] * qd[i] * s_dot_e(p, a, i);
    }
}

int hw_ik(const delta_params *p, const double x[3], double q[3]) {
    const double R = p->r_a - p->r_b, la = p->l_a;
    int i;
    for (i = 0; i < 3; ++i) {
        const double xi = CPHI[i] * x[0] + SPHI[i] * x[1] - R;
        const double yi = -SPHI[i] * x[0] + CPHI[i] * x[1];
        const double A = 2.0 * la * x[2], B = -2.0 * la * xi;
        const double C = xi * xi + yi * yi + x[2] * x[2] + la * la - p->l_b * p->l_b;
        const double rho2 = A * A + B * B, disc = rho2 - C * C;
        double w;
        if (!(rho2 > 0.0)) {
            nan_fill(q, 3);
            return DELTA_SINGULAR;
        }
        if (!(disc >= 0.0)) {
            nan_fill(q, 3);
            return DELTA_UNREACHABLE;
        }
        /* atan2(A, B) + acos(-C / rho) as one atan2 of the angle sum, in (-pi, pi] */
        w = sqrt(disc);
        q[i] = atan2(B * w - A * C, -B * C - A * w);
    }
    return DELTA_OK;
}

/* Sphere intersection from the centres in a->P; the lower of the two points. */
static inline int intersect(const delta_params *p, const arms *a, double x[3]) {
    const double *p3 = a->P + 6;
    double u[3], v[3], n[3], w[3], c[3], nn, uu, vv, h2, t, inv;
    int k;
    for (k = 0; k < 3; ++k) {
        u[k] = a->P[k] - p3[k];
        v[k] = a->P[3 + k] - p3[k];
    }
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
    nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (!(nn > 1e-18 * uu * vv)) return DELTA_SINGULAR;
    for (k = 0; k < 3; ++k) w[k] = uu * v[k] - vv * u[k];
    /* circumcentre relative to P_3: (|u|^2 v - |v|^2 u) x (u x v) / (2 |u x v|^2) */
    inv = 1.0 / nn;
    c[0] = 0.5 * inv * (w[1] * n[2] - w[2] * n[1]);
    c[1] = 0.5 * inv * (w[2] * n[0] - w[0] * n[2]);
    c[2] = 0.5 * inv * (w[0] * n[1] - w[1] * n[0]);
    h2 = p->l_b * p->l_b - (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (!(h2 >= 0.0)) return DELTA_UNREACHABLE;
    t = -copysign(sqrt(h2 * inv), n[2]);
    for (k = 0; k < 3; ++k) x[k] = p3[k] + c[k] + t * n[k];
    return DELTA_OK;
}

int hw_fk(const delta_params *p, const double q[3], double x[3]) {
    arms a;
    int st;
    centres(p, q, &a);
    st = intersect(p, &a, x);
    if (st != DELTA_OK) nan_fill(x, 3);
    return st;
}

int hw_jacobian(const delta_params *p, const double q[3], const double x[3], double J[9]) {
    arms a;
    double Si[9];
    centres(p, q, &a);
    forearms(p, x, &a);
    if (s_inverse(p, &a, Si) != DELTA_OK) {
        nan_fill(J, 9);
        return DELTA_SINGULAR;
    }
    jacobian_of(&a, Si, J);
    return DELTA_OK;
}

int hw_jacobian_inverse(const delta_params *p, const double q[3], const double x[3],
                        double Jinv[9]) {
    arms a;
    int i, k;
    centres(p, q, &a);
    forearms(p, x, &a);
    for (i = 0; i < 3; ++i) {
        if (!(fabs(a.d[i]) >= SING_TOL * p->l_a * p->l_b)) {
            nan_fill(Jinv, 9);
            return DELTA_SINGULAR;
        }
    }
    for (i = 0; i < 3; ++i) {
        const double r = -1.0 / a.d[i];
        for (k = 0; k < 3; ++k) Jinv[3 * i + k] = a.S[3 * i + k] * r;
    }
    return DELTA_OK;
}

/* a = J-dot q-dot = -S^-1 r; also J when wanted (J may be NULL). */
static inline int accel_terms(const delta_params *p, const arms *a, const double qd[3], double acc[3],
                       double J[9]) {
    double Si[9], xd[3], sd[9], r[3];
    if (s_inverse(p, a, Si) != DELTA_OK) return DELTA_SINGULAR;
    forearm_rates(a, Si, qd, xd, sd);
    velocity_products(p, a, sd, qd, r);
    mul3v(Si, r, acc);
    acc[0] = -acc[0];
    acc[1] = -acc[1];
    acc[2] = -acc[2];
    if (J != NULL) jacobian_of(a, Si, J);
    return DELTA_OK;
}

int hw_jdot_qdot(const delta_params *p, const double q[3], const double x[3],
                 const double qd[3], double acc[3]) {
    arms a;
    centres(p, q, &a);
    forearms(p, x, &a);
    if (accel_terms(p, &a, qd, acc, NULL) != DELTA_OK) {
        nan_fill(acc, 3);
        return DELTA_SINGULAR;
    }
    return DELTA_OK;
}

int hw_mass_matrix(const delta_params *p, const double q[3], const double x[3], double M[9]) {
    double J[9], m_nt, mrg, i_b;
    int st = hw_jacobian(p, q, x, J);
    if (st != DELTA_OK) {
        nan_fill(M, 9);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    mass_of(m_nt, i_b, J, M);
    return DELTA_OK;
}

int hw_coriolis(const delta_params *p, const double q[3], const double x[3], const double qd[3],
                double c[3]) {
    arms a;
    double acc[3], J[9], m_nt, mrg, i_b;
    centres(p, q, &a);
    forearms(p, x, &a);
    if (accel_terms(p, &a, qd, acc, J) != DELTA_OK) {
        nan_fill(c, 3);
        return DELTA_SINGULAR;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    mul3tv(J, acc, c);
    c[0] *= m_nt;
    c[1] *= m_nt;
    c[2] *= m_nt;
    return DELTA_OK;
}

/* J-dot = -S^-1 (S-dot J + D-dot), D-dot_ii = s-dot_i . b_i + q-dot_i s_i . e_i. */
int hw_coriolis_matrix(const delta_params *p, const double q[3], const double x[3],
                       const double qd[3], double C[9]) {
    arms a;
    double Si[9], J[9], xd[3], sd[9], T[9], Jd[9], m_nt, mrg, i_b;
    int i, j;
    centres(p, q, &a);
    forearms(p, x, &a);
    if (s_inverse(p, &a, Si) != DELTA_OK) {
        nan_fill(C, 9);
        return DELTA_SINGULAR;
    }
    jacobian_of(&a, Si, J);
    forearm_rates(&a, Si, qd, xd, sd);
    for (i = 0; i < 3; ++i) {
        const double *v = sd + 3 * i, *b = a.b + 3 * i;
        for (j = 0; j < 3; ++j) T[3 * i + j] = v[0] * J[j] + v[1] * J[3 + j] + v[2] * J[6 + j];
        T[4 * i] += v[0] * b[0] + v[1] * b[1] + v[2] * b[2] + qd[i] * s_dot_e(p, &a, i);
    }
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            Jd[3 * i + j] = -(Si[3 * i] * T[j] + Si[3 * i + 1] * T[3 + j] + Si[3 * i + 2] * T[6 + j]);
    lumped(p, &m_nt, &mrg, &i_b);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            C[3 * i + j] = m_nt * (J[i] * Jd[j] + J[3 + i] * Jd[3 + j] + J[6 + i] * Jd[6 + j]);
    return DELTA_OK;
}

/* g_i = m_nt g J_zi - m_b r_Gb g cos q_i: only the z row of J, -(S^-1)_z. d_i. */
int hw_gravity(const delta_params *p, const double q[3], const double x[3], double g[3]) {
    arms a;
    double Si[9], m_nt, mrg, i_b;
    int i;
    centres(p, q, &a);
    forearms(p, x, &a);
    if (s_inverse(p, &a, Si) != DELTA_OK) {
        nan_fill(g, 3);
        return DELTA_SINGULAR;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    for (i = 0; i < 3; ++i) g[i] = -m_nt * p->g * Si[6 + i] * a.d[i] - mrg * a.c[i];
    return DELTA_OK;
}

/* Eq. 24 without forming J: X-ddot = -S^-1 (D q-ddot + r), J^T f = -D S^-T f. */
int hw_inverse_dynamics(const delta_params *p, const double q[3], const double qd[3],
                        const double qdd[3], double tau[3]) {
    arms a;
    double x[3], Si[9], xd[3], sd[9], r[3], xdd[3], y[3], m_nt, mrg, i_b;
    int i, st;
    centres(p, q, &a);
    st = intersect(p, &a, x);
    if (st == DELTA_OK) {
        forearms(p, x, &a);
        st = s_inverse(p, &a, Si);
    }
    if (st != DELTA_OK) {
        nan_fill(tau, 3);
        return st;
    }
    forearm_rates(&a, Si, qd, xd, sd);
    velocity_products(p, &a, sd, qd, r);
    for (i = 0; i < 3; ++i) r[i] += a.d[i] * qdd[i];
    mul3v(Si, r, xdd); /* -X-ddot */
    lumped(p, &m_nt, &mrg, &i_b);
    xdd[0] = m_nt * -xdd[0];
    xdd[1] = m_nt * -xdd[1];
    xdd[2] = m_nt * (p->g - xdd[2]);
    mul3tv(Si, xdd, y);
    for (i = 0; i < 3; ++i) tau[i] = i_b * qdd[i] - a.d[i] * y[i] - mrg * a.c[i];
    return DELTA_OK;
}

/* q-ddot = M^-1 (tau - c - g), M by the adjugate. */
int hw_forward_dynamics(const delta_params *p, const double q[3], const double qd[3],
                        const double tau[3], double qdd[3]) {
    arms a;
    double x[3], acc[3], J[9], M[9], Mi[9], rhs[3], jt[3], m_nt, mrg, i_b, det, tr;
    int i, st;
    centres(p, q, &a);
    st = intersect(p, &a, x);
    if (st == DELTA_OK) {
        forearms(p, x, &a);
        st = accel_terms(p, &a, qd, acc, J);
    }
    if (st != DELTA_OK) {
        nan_fill(qdd, 3);
        return st;
    }
    lumped(p, &m_nt, &mrg, &i_b);
    mass_of(m_nt, i_b, J, M);
    acc[2] += p->g;
    mul3tv(J, acc, jt);
    for (i = 0; i < 3; ++i) rhs[i] = tau[i] - m_nt * jt[i] + mrg * a.c[i];
    det = inverse3(M, Mi);
    tr = (M[0] + M[4] + M[8]) / 3.0;
    if (!(det >= SING_TOL * tr * tr * tr)) {
        nan_fill(qdd, 3);
        return DELTA_SINGULAR;
    }
    mul3v(Mi, rhs, qdd);
    return DELTA_OK;
}

/* One controller cycle: see delta_controller.h. */
#include <math.h>

#include "delta_controller.h"

ctrl_lumped ctrl_lumped_masses(const delta_params *p)
{
    ctrl_lumped lm;
    double r = p->r_forearm;
    lm.m_nt = p->m_plate + p->m_payload + 3.0 * (1.0 - r) * p->m_forearm;
    lm.mb_rgb = p->l_a * (p->m_arm / 2.0 + p->m_elbow + r * p->m_forearm);
    lm.i_b = p->i_motor + p->l_a * p->l_a * (p->m_arm / 3.0 + p->m_elbow + r * p->m_forearm);
    return lm;
}

static void fill_nan(double *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        v[i] = NAN;
    }
}

static int feedforward(const delta_params *p, const ctrl_lumped *lm,
                       const ctrl_reference *f, double tau_ff[3])
{
    double jac[9], force[3];
    int i, j, status;
    status = delta_jacobian(p, f->q, f->x, jac);
    if (status != DELTA_OK) {
        return status;
    }
    for (j = 0; j < 3; ++j) {
        force[j] = lm->m_nt * (f->xdd[j] + (j == 2 ? p->g : 0.0));
    }
    for (i = 0; i < 3; ++i) {
        double plate = jac[0 * 3 + i] * force[0] + jac[1 * 3 + i] * force[1]
                       + jac[2 * 3 + i] * force[2];
        tau_ff[i] = lm->i_b * f->qdd[i] - lm->mb_rgb * p->g * cos(f->q[i]) + plate;
    }
    return DELTA_OK;
}

/* M(q_m) from one delta_control_terms call (fused) or from delta_fk and
 * delta_mass_matrix (the two calls it replaces). */
static int measured_mass(const delta_params *p, const double q_m[3], const double qd_m[3],
                         int fused, double mass[9])
{
    double x_m[3], jac[9], cor[3], grav[3];
    int status;
    if (fused) {
        return delta_control_terms(p, q_m, qd_m, x_m, jac, mass, cor, grav);
    }
    status = delta_fk(p, q_m, x_m);
    if (status == DELTA_OK) {
        status = delta_mass_matrix(p, q_m, x_m, mass);
    }
    return status;
}

static int feedback(const delta_params *p, const ctrl_gains *g, const ctrl_reference *r,
                    const double q_m[3], const double qd_m[3], int fused, double tau_fb[3])
{
    double mass[9], a[3];
    int i, status;
    status = measured_mass(p, q_m, qd_m, fused, mass);
    if (status != DELTA_OK) {
        return status;
    }
    for (i = 0; i < 3; ++i) {
        a[i] = g->kp * (r->q[i] - q_m[i]) + g->kd * (r->qd[i] - qd_m[i]);
    }
    for (i = 0; i < 3; ++i) {
        tau_fb[i] = mass[i * 3 + 0] * a[0] + mass[i * 3 + 1] * a[1] + mass[i * 3 + 2] * a[2];
    }
    return DELTA_OK;
}

static int step(const delta_params *p, const ctrl_lumped *lm, const ctrl_gains *g,
                const ctrl_reference *ref_pd, const ctrl_reference *ref_ff,
                const double q_m[3], const double qd_m[3], int fused,
                double tau[3], double tau_ff[3], double tau_fb[3])
{
    int i, status;
    if (!p || !lm || !g || !ref_pd || !ref_ff || !q_m || !qd_m || !tau || !tau_ff || !tau_fb) {
        return DELTA_BAD_INPUT;
    }
    status = feedforward(p, lm, ref_ff, tau_ff);
    if (status == DELTA_OK) {
        status = feedback(p, g, ref_pd, q_m, qd_m, fused, tau_fb);
    }
    if (status != DELTA_OK) {
        fill_nan(tau, 3);
        fill_nan(tau_ff, 3);
        fill_nan(tau_fb, 3);
        return status;
    }
    for (i = 0; i < 3; ++i) {
        tau[i] = tau_ff[i] + tau_fb[i];
    }
    return DELTA_OK;
}

int ctrl_step(const delta_params *p, const ctrl_lumped *lm, const ctrl_gains *g,
              const ctrl_reference *ref_pd, const ctrl_reference *ref_ff,
              const double q_m[3], const double qd_m[3],
              double tau[3], double tau_ff[3], double tau_fb[3])
{
    return step(p, lm, g, ref_pd, ref_ff, q_m, qd_m, 1, tau, tau_ff, tau_fb);
}

int ctrl_step_separate(const delta_params *p, const ctrl_lumped *lm, const ctrl_gains *g,
                       const ctrl_reference *ref_pd, const ctrl_reference *ref_ff,
                       const double q_m[3], const double qd_m[3],
                       double tau[3], double tau_ff[3], double tau_fb[3])
{
    return step(p, lm, g, ref_pd, ref_ff, q_m, qd_m, 0, tau, tau_ff, tau_fb);
}

/*
 * One cycle of Codourey's controller (1996, Fig. 5) on the emitted kernels of
 * generated/c only: dynamic-model feedforward (eq. 24) plus the PD command
 * decoupled by the mass matrix (eq. 34).  No heap, no global state, no I/O.
 *
 *   a_fb   = kp (q_d - q_m) + kd (qd_d - qd_m)                    rad/s^2
 *   tau_fb = M(q_m) a_fb                                          N m
 *   tau_ff = I_b qdd_f + m_nt J(q_f)^T (xdd_f + g e_z)
 *            - m_b r_Gb g cos q_f                                 N m (eq. 24)
 *   tau    = tau_ff + tau_fb
 *
 * The feedforward reference (q_f, x_f, xdd_f, qdd_f) may be the PD reference
 * advanced by the current rise time T_m (Codourey's "phase shift").
 */
#ifndef DELTA_CONTROLLER_H
#define DELTA_CONTROLLER_H

#include "delta_model.h"

typedef struct ctrl_gains {
    double kp;      /* 1/s^2, omega^2 */
    double kd;      /* 1/s, 2 zeta omega */
} ctrl_gains;

typedef struct ctrl_reference {
    double q[3];    /* rad */
    double qd[3];   /* rad/s */
    double qdd[3];  /* rad/s^2 */
    double x[3];    /* m, plate position of q */
    double xdd[3];  /* m/s^2 */
} ctrl_reference;

/* Lumped quantities of Codourey's model (eq. 16-18), from the parameters. */
typedef struct ctrl_lumped {
    double m_nt;    /* kg, plate + payload + 3 (1 - r) forearm */
    double mb_rgb;  /* kg m, m_b r_Gb */
    double i_b;     /* kg m^2, arm and motor inertia */
} ctrl_lumped;

ctrl_lumped ctrl_lumped_masses(const delta_params *p);

/* Returns a delta_ status code; on failure every output is NaN.  M(q_m) comes
 * from one delta_control_terms call (x = fk(q_m) inside); the feedforward needs J
 * at the reference, a different state: one delta_jacobian call. */
int ctrl_step(const delta_params *p, const ctrl_lumped *lm, const ctrl_gains *g,
              const ctrl_reference *ref_pd, const ctrl_reference *ref_ff,
              const double q_m[3], const double qd_m[3],
              double tau[3], double tau_ff[3], double tau_fb[3]);

/* The same cycle on delta_fk and delta_mass_matrix (the calls delta_control_terms
 * replaces): the same torques, kept to measure the two side by side. */
int ctrl_step_separate(const delta_params *p, const ctrl_lumped *lm, const ctrl_gains *g,
                       const ctrl_reference *ref_pd, const ctrl_reference *ref_ff,
                       const double q_m[3], const double qd_m[3],
                       double tau[3], double tau_ff[3], double tau_fb[3]);

#endif /* DELTA_CONTROLLER_H */

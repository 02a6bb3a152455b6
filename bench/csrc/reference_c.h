/*
 * Contenders of the benchmark that are written by hand (bench/csrc/):
 *
 *   hw_*     a careful numeric implementation of Codourey's lumped model, the way a
 *            controls engineer writes it from the paper: s_i, b_i, one 3x3 solve
 *            by the adjugate, FK by sphere intersection (handwritten.c);
 *   paper_*  the paper's original numeric method: FK by sphere intersection, J by
 *            forward differences of FK (Codourey eq. 3-4), J-dot q-dot and the
 *            plate acceleration by second differences of FK along the motion
 *            (eq. 28) (paper_numeric.c).
 *
 * Same signatures, status codes and NaN-on-failure as the emitted delta_* kernels.
 * Unlike the emitted kernels they do not validate the parameters or the finiteness
 * of the inputs on every call (an engineer validates the parameters once).
 */
#ifndef BENCH_REFERENCE_C_H
#define BENCH_REFERENCE_C_H

#include "delta_common.h"

#define BENCH_KERNELS(X) \
    X(ik) X(fk) X(jacobian) X(jacobian_inverse) X(jdot_qdot) X(mass_matrix) \
    X(coriolis) X(coriolis_matrix) X(gravity) X(inverse_dynamics) X(forward_dynamics)

#define BENCH_DECLARE(prefix)                                                                  \
    int prefix##ik(const delta_params *p, const double x[3], double q[3]);                     \
    int prefix##fk(const delta_params *p, const double q[3], double x[3]);                     \
    int prefix##jacobian(const delta_params *p, const double q[3], const double x[3],          \
                         double J[9]);                                                         \
    int prefix##jacobian_inverse(const delta_params *p, const double q[3], const double x[3],  \
                                 double Jinv[9]);                                              \
    int prefix##jdot_qdot(const delta_params *p, const double q[3], const double x[3],         \
                          const double qd[3], double a[3]);                                    \
    int prefix##mass_matrix(const delta_params *p, const double q[3], const double x[3],       \
                            double M[9]);                                                      \
    int prefix##coriolis(const delta_params *p, const double q[3], const double x[3],          \
                         const double qd[3], double c[3]);                                     \
    int prefix##coriolis_matrix(const delta_params *p, const double q[3], const double x[3],   \
                                const double qd[3], double C[9]);                              \
    int prefix##gravity(const delta_params *p, const double q[3], const double x[3],           \
                        double g[3]);                                                          \
    int prefix##inverse_dynamics(const delta_params *p, const double q[3], const double qd[3], \
                                 const double qdd[3], double tau[3]);                          \
    int prefix##forward_dynamics(const delta_params *p, const double q[3], const double qd[3], \
                                 const double tau[3], double qdd[3]);

BENCH_DECLARE(hw_)
BENCH_DECLARE(paper_)
/* The emitted wrappers without their model, and the emitted kernels without the
 * contract's validation (bench/validation.py writes both). */
BENCH_DECLARE(vr_)
BENCH_DECLARE(nv_)

/* The emitted wrapper's validation alone (validation_replicas.c, written by bench/validation.py). */
int contract_checks(const delta_params *p, const double a[3], const double b[3],
                    const double c[3], double out[3]);
/* sin and cos of the three joint angles alone (trig_floor.c). */
int trig_floor(const delta_params *p, const double q[3], const double b[3], const double c[3],
               double out[3]);

#endif /* BENCH_REFERENCE_C_H */

/*
 * Codourey's joint-space controllers (1996, section 5, Fig. 5 and 6) for a
 * real fixed-step loop, on the emitted kernels only.  C99; no heap, no I/O,
 * no global state; every tick runs a fixed, bounded number of kernel calls
 * (at most 8: control_terms, jacobian, gravity, and ik, jacobian_inverse,
 * jdot_qdot twice for the online reference; fk and gravity in the safe stop).  All state lives in the
 * caller-owned dl_state.
 *
 * One tick k (period dt), from the measured q_m and the reference
 * (q_d, qd_d, qdd_d, X_d, Xdd_d):
 *
 *   v_m   = F(q_m)   velocity estimate, F(z) = (1 - a)(1 - z^-1) / (dt (1 - a z^-1)),
 *   v_d   = F(q_d)   a = exp(-2 pi f_c dt): the matched pole-zero discretisation of
 *                    2 pi f_c s / (s + 2 pi f_c) with unit gain on a ramp; f_c = 0
 *                    gives a = 0, the backward difference (q_k - q_k-1) / dt
 *   e     = q_d - q_m,   ed = v_d - v_m           (the derivative of the error)
 *   a_fb  = kp e + kd ed + ki z                   rad/s^2; z = sum of e dt
 *   tau_fb = M(q_m) a_fb  (decouple)  or  diag(I_c) a_fb
 *   tau_ff = 0                                      pd
 *          = diag(I_c) qdd_d                        ff-const
 *          = I_b qdd_d + m_nt J^T (Xdd_d + g e_z) - m_b r_Gb g cos q_d     ff-dyn (eq. 24)
 *          = eq. 24 on the reference advanced by the phase shift          ff-dyn-shift
 *          (+ g(q_d) for pd and ff-const with `gravity`)
 *   tau   = sat(tau_ff + tau_fb),  |tau_i| <= tau_max_i
 *
 * With ki = 0 (Codourey's four laws have no integrator) nothing can wind up.
 * With ki > 0 and anti_windup, z_i is not integrated on a tick where motor i
 * saturates and e_i drives it further into the limit (conditional integration).
 *
 * Faults.  A tick whose kernels return a non-OK status (or whose command is
 * not finite) outputs the last good command, sets DL_HELD and counts the
 * fault; a good tick resets the count.  After fault_limit consecutive faults
 * the controller latches DL_SAFE_STOP until dl_reset: the reference is
 * dropped (zero velocity reference) and the command is damping plus the
 * model's gravity torque,
 *   tau = sat(g(q_m) - stop_damping I_c qd_hat),
 * g and qd_hat from the measurement when fk accepts it; otherwise g of the
 * last accepted measurement and no damping term.  Damping alone leaves a creep
 * of (gravity model error) / (stop_damping I_c).  DL_STANDSTILL is set while
 * every |qd_hat_i| <= standstill_speed; then the caller applies the brakes
 * and removes torque (stop category 1).
 */
#ifndef DELTA_LOOP_H
#define DELTA_LOOP_H

#include "delta_jerk.h"

enum dl_law { DL_PD = 0, DL_FF_CONST = 1, DL_FF_DYN = 2, DL_FF_DYN_SHIFT = 3 };

/* Return codes besides the DELTA_* kernel codes. */
enum {
    DL_STOPPED = 8, /* the tick ran the safe stop (no reference followed) */
    DL_BUSY = 9     /* dl_move_to while a move is under way */
};

/* Flags of dl_state.flags (the last tick). */
enum {
    DL_SAT_1 = 1, DL_SAT_2 = 2, DL_SAT_3 = 4, /* motor i saturated this tick */
    DL_HELD = 8,           /* this tick output the last good command */
    DL_SAFE_STOP = 16,     /* latched safe stop (until dl_reset) */
    DL_STANDSTILL = 32,    /* in safe stop: every |qd_hat_i| <= standstill_speed */
    DL_WINDUP_HELD = 64,   /* anti-windup stopped an integrator this tick */
    DL_MOVING = 128        /* this tick's online reference was inside the move */
};

typedef struct dl_config {
    dl_params p;              /* the controller's model (12 parameters) */
    dl_real dt;               /* s, control period */
    int law;                  /* enum dl_law */
    int decouple;             /* 1: tau_fb = M(q_m) a_fb (Fig. 5); 0: diag(I_c) a_fb */
    int gravity;              /* 1: add g(q_d) to pd and ff-const */
    int anti_windup;          /* 1: conditional integration (ki > 0) */
    dl_real kp;               /* 1/s^2 (omega^2) */
    dl_real kd;               /* 1/s (2 zeta omega) */
    dl_real ki;               /* 1/s^3; 0 for Codourey's laws */
    dl_real inertia[3];       /* I_c, kg m^2, > 0: ff-const, decouple = 0, safe stop */
    dl_real phase_shift;      /* s, advance of ff-dyn-shift's online reference */
    dl_real tau_max[3];       /* N m, > 0 (INFINITY: no saturation) */
    dl_real velocity_cutoff;  /* Hz, f_c of the velocity estimate; 0: backward difference */
    int fault_limit;          /* N >= 1 consecutive faults -> safe stop */
    dl_real stop_damping;     /* 1/s, >= 0 */
    dl_real standstill_speed; /* rad/s, >= 0 */
    dl_limits limits;         /* the online move's path limits */
} dl_config;

typedef struct dl_reference {
    dl_real q[3];   /* rad */
    dl_real qd[3];  /* rad/s (not used by the laws: they difference q) */
    dl_real qdd[3]; /* rad/s^2 */
    dl_real x[3];   /* m, the plate position of q */
    dl_real xdd[3]; /* m/s^2 */
} dl_reference;

typedef struct dl_state {
    dl_config cfg;
    dl_real m_nt, mb_rgb, i_b;   /* Codourey's lumped quantities (eq. 16-18) */
    dl_real pole;                /* a of the velocity estimate */
    /* readable by the caller after every tick */
    unsigned flags;              /* DL_* flags */
    int status;                  /* the tick's return code */
    int consecutive_faults;
    long faults;                 /* faulty ticks since dl_init / dl_reset */
    long ticks;
    dl_real qd_hat[3];           /* rad/s, velocity estimate of q_m */
    dl_real tau[3];              /* N m, the command of the last tick */
    dl_real tau_ff[3], tau_fb[3];/* N m, before saturation (good ticks) */
    dl_real integral[3];         /* rad s, z */
    /* internal */
    dl_real q_prev[3], qr_prev[3], qdr_hat[3], tau_good[3], g_good[3];
    int have_prev;
    long gap;                    /* ticks since the last accepted measurement */
    dl_move move;
    long move_ticks;             /* ticks since the move started (t = move_ticks dt) */
    dl_real x_set[3];            /* m, the online set-point (end of the move) */
    int have_set;
    int configured;              /* dl_init accepted the configuration */
} dl_state;

/* DELTA_OK, or DELTA_BAD_INPUT for a NULL pointer or a field out of range:
 * then *s is left unconfigured (DL_SAFE_STOP set), and every tick on it
 * outputs zero torque and returns DELTA_BAD_INPUT. */
int dl_init(dl_state *s, const dl_config *cfg);

/* Clear faults, the safe stop, the filters and the integrators, and forget
 * the online set-point (the robot may have stopped anywhere: dl_set_position
 * before the next dl_tick_online); keeps the configuration. */
void dl_reset(dl_state *s);

/* One tick with the caller's reference: `now` at t_k, `ahead` at t_k + shift
 * (ff-dyn-shift; may be NULL for the other laws).  tau[3] (N m) is always
 * finite.  Returns DELTA_OK, the failing DELTA_* code (command held or safe
 * stop entered), or DL_STOPPED. */
int dl_tick(dl_state *s, const dl_reference *now, const dl_reference *ahead,
            const dl_real q_m[3], dl_real tau[3]);

/* A tick the caller knows to be faulty (e.g. the drive reports an encoder
 * error): handled as a kernel fault with code `status` (held command, then
 * the safe stop; DELTA_OK is taken as DELTA_BAD_INPUT).  Returns the code, or
 * DL_STOPPED in the safe stop. */
int dl_tick_fault(dl_state *s, int status, const dl_real q_m[3], dl_real tau[3]);

/* delta_online.c: the online reference.
 * Joint reference of a Cartesian one through the kernels:
 * q = ik(X), qd = J^-1 Xd, qdd = J^-1 (Xdd - Jdot qd) (Codourey eq. 13, 25). */
int dl_joint_reference(const dl_params *p, const dl_real x[3], const dl_real xd[3],
                       const dl_real xdd[3], dl_reference *out);

/* Set the online set-point (at rest): DELTA_OK or ik's status. */
int dl_set_position(dl_state *s, const dl_real x[3]);

/* Start a jerk-limited straight move from the set-point to x (cfg.limits):
 * DELTA_OK, DL_BUSY, or the status of ik at x (unreachable target). */
int dl_move_to(dl_state *s, const dl_real x[3]);

/* One tick on the online reference (the move at t and t + phase_shift), then
 * the move's clock advances by dt.  Returns as dl_tick. */
int dl_tick_online(dl_state *s, const dl_real q_m[3], dl_real tau[3]);

/* sizeof, for bindings that check their layout. */
unsigned long dl_config_size(void);
unsigned long dl_state_size(void);

#endif /* DELTA_LOOP_H */

/* Codourey's controllers for a real loop: see delta_loop.h. */
#include "delta_loop.h"

#define DL_TWO_PI DL_R(6.283185307179586)

static int nonneg(dl_real v)
{
    return isfinite(v) && v >= DL_R(0.0);
}

static int positive(dl_real v)
{
    return isfinite(v) && v > DL_R(0.0);
}

static int config_ok(const dl_config *c)
{
    int i, ok = positive(c->dt) && c->law >= DL_PD && c->law <= DL_FF_DYN_SHIFT
                && nonneg(c->kp) && nonneg(c->kd) && nonneg(c->ki) && nonneg(c->phase_shift)
                && nonneg(c->velocity_cutoff) && c->fault_limit >= 1
                && nonneg(c->stop_damping) && nonneg(c->standstill_speed)
                && positive(c->limits.v_max) && positive(c->limits.a_max)
                && positive(c->limits.j_max);
    for (i = 0; i < 3; ++i) {
        ok = ok && positive(c->inertia[i]) && c->tau_max[i] > DL_R(0.0); /* NaN fails too */
    }
    return ok;
}

static void zero3(dl_real v[3])
{
    v[0] = v[1] = v[2] = DL_R(0.0);
}

void dl_reset(dl_state *s)
{
    if (!s) {
        return;
    }
    s->flags = 0u;
    s->status = DELTA_OK;
    s->consecutive_faults = 0;
    s->faults = 0;
    s->have_prev = 0;
    s->gap = 1;
    zero3(s->qd_hat);
    zero3(s->qdr_hat);
    zero3(s->integral);
    zero3(s->tau);
    zero3(s->tau_ff);
    zero3(s->tau_fb);
    zero3(s->tau_good);
    zero3(s->g_good);
    zero3(s->q_prev);
    zero3(s->qr_prev);
    s->have_set = 0;
    s->move_ticks = 0;
}

int dl_init(dl_state *s, const dl_config *cfg)
{
    const dl_params *p;
    dl_real r;
    if (!s) {
        return DELTA_BAD_INPUT;
    }
    dl_reset(s);
    s->ticks = 0;
    s->configured = 0;
    if (!cfg || !config_ok(cfg)) {
        s->flags = DL_SAFE_STOP;
        s->status = DELTA_BAD_INPUT;
        return DELTA_BAD_INPUT;
    }
    s->cfg = *cfg;
    p = &cfg->p;
    r = p->r_forearm;
    s->m_nt = p->m_plate + p->m_payload + DL_R(3.0) * (DL_R(1.0) - r) * p->m_forearm;
    s->mb_rgb = p->l_a * (DL_R(0.5) * p->m_arm + p->m_elbow + r * p->m_forearm);
    s->i_b = p->i_motor + p->l_a * p->l_a * (p->m_arm / DL_R(3.0) + p->m_elbow + r * p->m_forearm);
    s->pole = cfg->velocity_cutoff > DL_R(0.0)
                  ? DL_EXP(-DL_TWO_PI * cfg->velocity_cutoff * cfg->dt) : DL_R(0.0);
    s->configured = 1;
    return DELTA_OK;
}

/* Velocity estimates of this tick (measurement and reference), not yet stored. */
static void estimate(const dl_state *s, const dl_real q_m[3], const dl_real q_r[3],
                     const dl_real qd_r0[3], dl_real v_m[3], dl_real v_r[3])
{
    const dl_real a = s->pole, span = (dl_real)s->gap * s->cfg.dt;
    int i;
    for (i = 0; i < 3; ++i) {
        if (s->have_prev) {
            v_m[i] = a * s->qd_hat[i] + (DL_R(1.0) - a) * ((q_m[i] - s->q_prev[i]) / span);
            v_r[i] = q_r ? a * s->qdr_hat[i] + (DL_R(1.0) - a) * ((q_r[i] - s->qr_prev[i]) / span)
                         : DL_R(0.0);
        } else {
            v_m[i] = DL_R(0.0);
            v_r[i] = qd_r0 ? qd_r0[i] : DL_R(0.0);
        }
    }
}

/* Store the estimates of an accepted measurement. */
static void accept(dl_state *s, const dl_real q_m[3], const dl_real q_r[3],
                   const dl_real v_m[3], const dl_real v_r[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        s->q_prev[i] = q_m[i];
        s->qd_hat[i] = v_m[i];
        s->qr_prev[i] = q_r ? q_r[i] : DL_R(0.0);
        s->qdr_hat[i] = v_r[i];
    }
    s->have_prev = 1;
    s->gap = 1;
}

/* Eq. 24 at the reference f: I_b qdd + m_nt J^T (xdd + g e_z) - m_b r_Gb g cos q. */
static int eq24(const dl_state *s, const dl_reference *f, dl_real out[3])
{
    dl_real jac[9], force[3];
    const dl_real g = s->cfg.p.g;
    int i, st = DL_K(jacobian)(&s->cfg.p, f->q, f->x, jac);
    if (st != DELTA_OK) {
        return st;
    }
    for (i = 0; i < 3; ++i) {
        force[i] = s->m_nt * (f->xdd[i] + (i == 2 ? g : DL_R(0.0)));
    }
    for (i = 0; i < 3; ++i) {
        out[i] = s->i_b * f->qdd[i] - s->mb_rgb * g * DL_COS(f->q[i])
                 + jac[i] * force[0] + jac[3 + i] * force[1] + jac[6 + i] * force[2];
    }
    return DELTA_OK;
}

static int feedforward(const dl_state *s, const dl_reference *now, const dl_reference *ahead,
                       dl_real out[3])
{
    const dl_config *c = &s->cfg;
    dl_real grav[3];
    int i, st;
    if (c->law == DL_FF_DYN) {
        return eq24(s, now, out);
    }
    if (c->law == DL_FF_DYN_SHIFT) {
        return ahead ? eq24(s, ahead, out) : DELTA_BAD_INPUT;
    }
    for (i = 0; i < 3; ++i) {
        out[i] = c->law == DL_FF_CONST ? c->inertia[i] * now->qdd[i] : DL_R(0.0);
    }
    if (c->gravity) {
        st = DL_K(gravity)(&c->p, now->q, now->x, grav);
        if (st != DELTA_OK) {
            return st;
        }
        for (i = 0; i < 3; ++i) {
            out[i] += grav[i];
        }
    }
    return DELTA_OK;
}

/* Saturate u into tau and set the DL_SAT_* flags; 0 if u is not finite. */
static int saturate(dl_state *s, const dl_real u[3], dl_real tau[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        const dl_real lim = s->cfg.tau_max[i];
        if (!isfinite(u[i])) {
            return 0;
        }
        tau[i] = u[i] > lim ? lim : u[i] < -lim ? -lim : u[i];
        if (tau[i] != u[i]) {
            s->flags |= (unsigned)DL_SAT_1 << i;
        }
    }
    return 1;
}

/* z += e dt, except where anti-windup holds it (motor saturated, e pushing on). */
static void integrate(dl_state *s, const dl_real e[3], const dl_real u[3], const dl_real tau[3])
{
    int i;
    if (!(s->cfg.ki > DL_R(0.0))) {
        return;
    }
    for (i = 0; i < 3; ++i) {
        if (s->cfg.anti_windup && e[i] * (u[i] - tau[i]) > DL_R(0.0)) {
            s->flags |= DL_WINDUP_HELD;
        } else {
            s->integral[i] += e[i] * s->cfg.dt;
        }
    }
}

/* The law's command on a tick; commits the state only when every step is OK. */
static int law_tick(dl_state *s, const dl_reference *now, const dl_reference *ahead,
                    const dl_real q_m[3], dl_real tau[3])
{
    const dl_config *c = &s->cfg;
    dl_real v_m[3], v_r[3], x[3], jac[9], mass[9], cor[3], grav[3];
    dl_real e[3], a[3], ff[3], fb[3], u[3];
    int i, st;
    estimate(s, q_m, now->q, now->qd, v_m, v_r);
    st = DL_K(control_terms)(&c->p, q_m, v_m, x, jac, mass, cor, grav);
    if (st == DELTA_OK) {
        st = feedforward(s, now, ahead, ff);
    }
    if (st != DELTA_OK) {
        return st;
    }
    for (i = 0; i < 3; ++i) {
        e[i] = now->q[i] - q_m[i];
        a[i] = c->kp * e[i] + c->kd * (v_r[i] - v_m[i]) + c->ki * s->integral[i];
    }
    for (i = 0; i < 3; ++i) {
        fb[i] = c->decouple ? mass[3 * i] * a[0] + mass[3 * i + 1] * a[1] + mass[3 * i + 2] * a[2]
                            : c->inertia[i] * a[i];
        u[i] = ff[i] + fb[i];
    }
    if (!saturate(s, u, tau)) {
        return DELTA_BAD_INPUT;
    }
    integrate(s, e, u, tau);
    accept(s, q_m, now->q, v_m, v_r);
    for (i = 0; i < 3; ++i) {
        s->tau_ff[i] = ff[i];
        s->tau_fb[i] = fb[i];
        s->tau_good[i] = tau[i];
        s->g_good[i] = grav[i];
    }
    return DELTA_OK;
}

/* The safe stop: sat(g - stop_damping I_c qd_hat).  A measurement that fk and
 * gravity accept updates qd_hat and g = g(q_m); otherwise g keeps its last
 * value and the damping term is dropped. */
static int stop_tick(dl_state *s, const dl_real q_m[3], dl_real tau[3])
{
    const dl_config *c = &s->cfg;
    dl_real x[3], grav[3], v_m[3], v_r[3], u[3];
    int i, valid = q_m && DL_K(fk)(&c->p, q_m, x) == DELTA_OK
                   && DL_K(gravity)(&c->p, q_m, x, grav) == DELTA_OK;
    int still = valid;
    if (valid) {
        estimate(s, q_m, NULL, NULL, v_m, v_r);
        accept(s, q_m, NULL, v_m, v_r);
        for (i = 0; i < 3; ++i) {
            s->g_good[i] = grav[i];
        }
    } else {
        s->gap += 1;
    }
    for (i = 0; i < 3; ++i) {
        const dl_real v = valid ? s->qd_hat[i] : DL_R(0.0);
        u[i] = s->g_good[i] - c->stop_damping * c->inertia[i] * v;
        still = still && DL_FABS(v) <= c->standstill_speed;
    }
    if (!saturate(s, u, tau)) {
        for (i = 0; i < 3; ++i) {
            tau[i] = DL_R(0.0);
        }
    }
    s->flags |= DL_SAFE_STOP | (still ? (unsigned)DL_STANDSTILL : 0u);
    return DL_STOPPED;
}

/* A faulty tick: hold the last good command; the fault_limit-th in a row latches
 * the safe stop (whose command this tick then is). */
static int fault_tick(dl_state *s, int status, const dl_real q_m[3], dl_real tau[3])
{
    int i;
    s->faults += 1;
    s->consecutive_faults += 1;
    s->flags &= ~(unsigned)(DL_SAT_1 | DL_SAT_2 | DL_SAT_3 | DL_WINDUP_HELD);
    if (s->consecutive_faults >= s->cfg.fault_limit) {
        (void)stop_tick(s, q_m, tau);
        return status;
    }
    s->gap += 1;
    for (i = 0; i < 3; ++i) {
        tau[i] = s->tau_good[i];
    }
    s->flags |= DL_HELD;
    return status;
}

static void finish(dl_state *s, int status, const dl_real tau[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        s->tau[i] = tau[i];
    }
    s->status = status;
    s->ticks += 1;
}

/* 1 (and tau = 0) unless s can tick: a NULL pointer or an unconfigured state. */
static int refused(const dl_state *s, dl_real *tau)
{
    if (tau) {
        zero3(tau);
    }
    return !s || !tau || !s->configured;
}

int dl_tick_fault(dl_state *s, int status, const dl_real q_m[3], dl_real tau[3])
{
    int st;
    if (refused(s, tau)) {
        return DELTA_BAD_INPUT;
    }
    if (status == DELTA_OK) {
        status = DELTA_BAD_INPUT; /* a reported fault is never OK */
    }
    s->flags &= (unsigned)(DL_SAFE_STOP | DL_MOVING);
    st = (s->flags & DL_SAFE_STOP) ? stop_tick(s, q_m, tau) : fault_tick(s, status, q_m, tau);
    finish(s, st, tau);
    return st;
}

int dl_tick(dl_state *s, const dl_reference *now, const dl_reference *ahead,
            const dl_real q_m[3], dl_real tau[3])
{
    int st;
    if (refused(s, tau)) {
        return DELTA_BAD_INPUT;
    }
    s->flags &= (unsigned)(DL_SAFE_STOP | DL_MOVING);
    if (s->flags & DL_SAFE_STOP) {
        st = stop_tick(s, q_m, tau);
    } else if (!now || !q_m) {
        st = fault_tick(s, DELTA_BAD_INPUT, q_m, tau);
    } else {
        st = law_tick(s, now, ahead, q_m, tau);
        if (st == DELTA_OK) {
            s->consecutive_faults = 0;
        } else {
            st = fault_tick(s, st, q_m, tau);
        }
    }
    finish(s, st, tau);
    return st;
}

unsigned long dl_config_size(void)
{
    return (unsigned long)sizeof(dl_config);
}

unsigned long dl_state_size(void)
{
    return (unsigned long)sizeof(dl_state);
}

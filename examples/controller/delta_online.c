/* The online reference of the real-loop controller: see delta_loop.h. */
#include "delta_loop.h"

int dl_joint_reference(const dl_params *p, const dl_real x[3], const dl_real xd[3],
                       const dl_real xdd[3], dl_reference *out)
{
    dl_real jinv[9], jdqd[3], acc[3];
    int i, st;
    if (!p || !x || !xd || !xdd || !out) {
        return DELTA_BAD_INPUT;
    }
    st = DL_K(ik)(p, x, out->q);
    if (st == DELTA_OK) {
        st = DL_K(jacobian_inverse)(p, out->q, x, jinv);
    }
    for (i = 0; i < 3 && st == DELTA_OK; ++i) {
        out->qd[i] = jinv[3 * i] * xd[0] + jinv[3 * i + 1] * xd[1] + jinv[3 * i + 2] * xd[2];
    }
    if (st == DELTA_OK) {
        st = DL_K(jdot_qdot)(p, out->q, x, out->qd, jdqd);
    }
    if (st != DELTA_OK) {
        return st;
    }
    for (i = 0; i < 3; ++i) {
        acc[i] = xdd[i] - jdqd[i];
    }
    for (i = 0; i < 3; ++i) {
        out->qdd[i] = jinv[3 * i] * acc[0] + jinv[3 * i + 1] * acc[1] + jinv[3 * i + 2] * acc[2];
        out->x[i] = x[i];
        out->xdd[i] = xdd[i];
    }
    return DELTA_OK;
}

static int moving(const dl_state *s)
{
    return (dl_real)s->move_ticks * s->cfg.dt < dl_profile_duration(&s->move.prof);
}

/* ik at x: DELTA_OK when x can be a set-point. */
static int reachable(const dl_state *s, const dl_real x[3])
{
    dl_real q[3];
    return DL_K(ik)(&s->cfg.p, x, q);
}

int dl_set_position(dl_state *s, const dl_real x[3])
{
    int st;
    if (!s || !x || !s->configured) {
        return DELTA_BAD_INPUT;
    }
    if (s->have_set && moving(s)) {
        return DL_BUSY;
    }
    st = reachable(s, x);
    if (st == DELTA_OK) {
        st = dl_move_plan(x, x, &s->cfg.limits, &s->move);
    }
    if (st == DELTA_OK) {
        int i;
        for (i = 0; i < 3; ++i) {
            s->x_set[i] = x[i];
        }
        s->move_ticks = 0;
        s->have_set = 1;
    }
    return st;
}

int dl_move_to(dl_state *s, const dl_real x[3])
{
    dl_move next;
    int i, st;
    if (!s || !x || !s->configured || !s->have_set) {
        return DELTA_BAD_INPUT;
    }
    if (moving(s)) {
        return DL_BUSY;
    }
    st = reachable(s, x);
    if (st == DELTA_OK) {
        st = dl_move_plan(s->x_set, x, &s->cfg.limits, &next);
    }
    if (st != DELTA_OK) {
        return st;
    }
    s->move = next;
    s->move_ticks = 0;
    for (i = 0; i < 3; ++i) {
        s->x_set[i] = x[i];
    }
    return DELTA_OK;
}

/* The online reference at t: the move's X, Xd, Xdd through the kernels. */
static int online_reference(const dl_state *s, dl_real t, dl_reference *out)
{
    dl_real x[3], xd[3], xdd[3];
    dl_move_eval(&s->move, t, x, xd, xdd);
    return dl_joint_reference(&s->cfg.p, x, xd, xdd, out);
}

int dl_tick_online(dl_state *s, const dl_real q_m[3], dl_real tau[3])
{
    dl_reference now, ahead;
    dl_real t;
    int st;
    if (!s || !tau || !s->configured) {
        return dl_tick(s, NULL, NULL, q_m, tau); /* refused: zero torque */
    }
    if (!s->have_set || (s->flags & DL_SAFE_STOP)) {
        st = dl_tick(s, NULL, NULL, q_m, tau); /* a fault, or the safe stop */
        return st;
    }
    t = (dl_real)s->move_ticks * s->cfg.dt;
    st = online_reference(s, t, &now);
    if (st == DELTA_OK && s->cfg.law == DL_FF_DYN_SHIFT) {
        st = online_reference(s, t + s->cfg.phase_shift, &ahead);
    }
    if (st == DELTA_OK) {
        st = dl_tick(s, &now, &ahead, q_m, tau);
    } else {
        st = dl_tick_fault(s, st, q_m, tau);
    }
    s->flags = moving(s) ? s->flags | DL_MOVING : s->flags & ~(unsigned)DL_MOVING;
    s->move_ticks += 1;
    return st;
}

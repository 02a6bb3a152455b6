/*
 * Timing harness of one control tick: the fused kernel against what it replaces,
 * in one binary, on the prepared states of bench/states.py.
 *
 *   control_tick STATES_FILE REPS
 *
 * Contenders (ns per tick):
 *   fused             delta_control_terms(q, qd) -> x, J, M, c, g
 *   separate          delta_fk, then delta_jacobian, delta_mass_matrix, delta_coriolis
 *                     and delta_gravity at that x (the same outputs, five calls)
 *   inverse_dynamics  delta_inverse_dynamics(q, qd, qdd) alone
 *   ctrl_separate     one cycle of examples/controller on the separate kernels
 *   ctrl_fused        the same cycle on delta_control_terms (ctrl_step)
 *   loop_tick         one tick of the real-loop controller (delta_loop.h, dl_tick):
 *                     ff-dyn-shift, decoupled, saturation, velocity filter, fault checks;
 *                     one dl_state carried from tick to tick
 *   loop_online       dl_tick_online: the same plus the jerk-limited reference at t and
 *                     t + T_m through ik, jacobian_inverse and jdot_qdot
 * Per repetition the states are taken in chunks of CHUNK, every chunk is timed for
 * every contender in turn (the order rotates from one repetition to the next), and
 * a repetition's time is the median over its chunks (as bench/csrc/harness.c).
 * Output records (parsed by bench/ctiming.py):
 *   meta <states> <reps>
 *   agree control_tick separate <max |diff| / max |fused|> <status mismatches> <not ok>
 *   agree control_tick ctrl_separate <max |diff| / max |tau|> <status mismatches> <not ok>
 *   agree control_tick loop_tick <max |diff| / max |tau| against ctrl_step> 0 <not ok>
 *     (dl_tick from a fresh dl_state: measured velocity 0, reference velocity qd)
 *   agree control_tick loop_online 0 0 <non-OK ticks while timing either loop contender>
 *   ticks control_tick <loop contender> <n> <p50> <p90> <p99> <p99.9> <max>
 *     (ns of single ticks, each timed alone, over every state and repetition)
 *   time|latency control_tick <contender> <rep> <ns per tick>
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "delta_controller.h"
#include "delta_loop.h"
#include "delta_model.h"
#include "timing_common.h"

enum { C_FUSED, C_SEPARATE, C_ID, C_CTRL_SEP, C_CTRL_FUSED, C_LOOP, C_ONLINE, N_CONTENDERS };
static const char *NAMES[N_CONTENDERS] = {"fused", "separate", "inverse_dynamics",
                                          "ctrl_separate", "ctrl_fused", "loop_tick",
                                          "loop_online"};
#define OUT 27 /* x, J, M, c, g one after another */
#define CHUNK 250
#define MAX_CHUNKS 4096

typedef struct states {
    delta_params p;
    ctrl_lumped lm;
    ctrl_gains gains;
    size_t n;
    double *q, *x, *qd, *qdd;
} states;

static volatile double sink;
/* The real-loop controllers' states, carried from tick to tick (loop_tick, loop_online). */
static dl_state loop_state, online_state;
static long loop_not_ok;

static int separate(const delta_params *p, const double *q, const double *qd, double *o) {
    int st = delta_fk(p, q, o);
    if (st == DELTA_OK) st = delta_jacobian(p, q, o, o + 3);
    if (st == DELTA_OK) st = delta_mass_matrix(p, q, o, o + 12);
    if (st == DELTA_OK) st = delta_coriolis(p, q, o, qd, o + 21);
    if (st == DELTA_OK) st = delta_gravity(p, q, o, o + 24);
    return st;
}

/* The controller's references for state i: the PD and feedforward references are
 * state i itself, the measurement is state i + 1 (mod n), so every kernel of the
 * cycle sees a valid state. */
static int controller(const states *s, size_t i, int fused, double *o) {
    ctrl_reference r;
    const size_t m = (i + 1) % s->n;
    memcpy(r.q, s->q + 3 * i, sizeof r.q);
    memcpy(r.qd, s->qd + 3 * i, sizeof r.qd);
    memcpy(r.qdd, s->qdd + 3 * i, sizeof r.qdd);
    memcpy(r.x, s->x + 3 * i, sizeof r.x);
    memset(r.xdd, 0, sizeof r.xdd);
    return (fused ? ctrl_step : ctrl_step_separate)(&s->p, &s->lm, &s->gains, &r, &r,
                                                   s->q + 3 * m, s->qd + 3 * m, o, o + 3, o + 6);
}

static void to_reference(const states *s, size_t i, dl_reference *r) {
    memcpy(r->q, s->q + 3 * i, sizeof r->q);
    memcpy(r->qd, s->qd + 3 * i, sizeof r->qd);
    memcpy(r->qdd, s->qdd + 3 * i, sizeof r->qdd);
    memcpy(r->x, s->x + 3 * i, sizeof r->x);
    memset(r->xdd, 0, sizeof r->xdd);
}

/* One real-loop tick: reference state i, measurement state i + 1 (as controller()). */
static int loop_tick(const states *s, size_t i, int online, double *o) {
    dl_reference r;
    int st;
    const size_t m = (i + 1) % s->n;
    if (online) {
        st = dl_tick_online(&online_state, s->q + 3 * m, o);
    } else {
        to_reference(s, i, &r);
        st = dl_tick(&loop_state, &r, &r, s->q + 3 * m, o);
    }
    loop_not_ok += st != DELTA_OK;
    return st;
}

static int call(int c, const states *s, size_t i, double *o) {
    const double *q = s->q + 3 * i, *qd = s->qd + 3 * i;
    switch (c) {
    case C_LOOP: return loop_tick(s, i, 0, o);
    case C_ONLINE: return loop_tick(s, i, 1, o);
    case C_FUSED: return delta_control_terms(&s->p, q, qd, o, o + 3, o + 12, o + 21, o + 24);
    case C_SEPARATE: return separate(&s->p, q, qd, o);
    case C_ID: return delta_inverse_dynamics(&s->p, q, qd, s->qdd + 3 * i, o);
    default: return controller(s, i, c == C_CTRL_FUSED, o);
    }
}

static int n_out(int c) {
    return c == C_ID || c >= C_LOOP ? 3 : c >= C_CTRL_SEP ? 9 : OUT;
}

/* Seconds of the calls on states lo..hi-1; dependent: each call's state index waits
 * for the previous output ((size_t)(o[0] * 0.0) is 0, known only once o[0] is). */
static double chunk(int c, const states *s, size_t lo, size_t hi, int dependent) {
    double o[OUT], acc = 0.0, t0, t1;
    size_t i, dep = 0;
    int st = 0, j;
    t0 = now();
    for (i = lo; i < hi; ++i) {
        st |= call(c, s, i + dep, o);
        for (j = 0; j < n_out(c); ++j) acc += o[j];
        if (dependent) dep = (size_t)(o[0] * 0.0);
    }
    t1 = now();
    sink = acc + (double)st;
    return t1 - t0;
}

static void repetition(const states *s, int rep, int dependent, double ns_out[N_CONTENDERS]) {
    static double ns[N_CONTENDERS][MAX_CHUNKS];
    size_t lo, m = 0;
    int ci, c;
    for (lo = 0; lo < s->n && m < MAX_CHUNKS; lo += CHUNK, ++m) {
        const size_t hi = lo + CHUNK < s->n ? lo + CHUNK : s->n;
        for (ci = 0; ci < N_CONTENDERS; ++ci) {
            c = (ci + rep) % N_CONTENDERS;
            ns[c][m] = 1e9 * chunk(c, s, lo, hi, dependent) / (double)(hi - lo);
        }
    }
    for (c = 0; c < N_CONTENDERS; ++c) {
        ns_out[c] = median(ns[c], m);
    }
}

/* max |a - b| / max |b| over every state and output of contenders a and b. */
static void agree(const states *s, int a, int b) {
    double oa[OUT], ob[OUT], worst = 0.0, scale = 0.0;
    long mismatch = 0, bad = 0;
    size_t i;
    int j;
    for (i = 0; i < s->n; ++i) {
        const int sa = call(a, s, i, oa), sb = call(b, s, i, ob);
        mismatch += sa != sb;
        bad += sa != DELTA_OK;
        if (sa != DELTA_OK || sb != DELTA_OK) continue;
        for (j = 0; j < n_out(a); ++j) {
            const double e = fabs(oa[j] - ob[j]);
            if (!(e <= worst)) worst = e; /* a NaN sticks */
            if (fabs(ob[j]) > scale) scale = fabs(ob[j]);
        }
    }
    printf("agree control_tick %s %.3e %ld %ld\n", NAMES[a], worst / scale, mismatch, bad);
}

static int read_states(const char *path, states *s) {
    FILE *f = fopen(path, "rb");
    double head[13], *in[5];
    int k;
    if (f == NULL || fread(head, sizeof(double), 13, f) != 13) return 1;
    s->n = (size_t)head[0];
    memcpy(&s->p, head + 1, sizeof(double) * 12);
    for (k = 0; k < 5; ++k) { /* q, x, qd, qdd, tau */
        in[k] = malloc(sizeof(double) * 3 * s->n);
        if (in[k] == NULL || fread(in[k], sizeof(double), 3 * s->n, f) != 3 * s->n) return 1;
    }
    fclose(f);
    s->q = in[0], s->x = in[1], s->qd = in[2], s->qdd = in[3];
    free(in[4]);
    s->lm = ctrl_lumped_masses(&s->p);
    s->gains.kp = 2500.0, s->gains.kd = 90.0;
    return s->n < 2;
}

/* The real-loop controller's configuration: ff-dyn-shift on the states' robot. */
static int loop_setup(const states *s) {
    dl_config c;
    size_t i;
    int k;
    memset(&c, 0, sizeof c);
    c.p = s->p;
    c.dt = 1e-3;
    c.law = DL_FF_DYN_SHIFT;
    c.decouple = 1;
    c.anti_windup = 1;
    c.kp = s->gains.kp;
    c.kd = s->gains.kd;
    c.phase_shift = 2e-3;
    for (k = 0; k < 3; ++k) {
        c.inertia[k] = s->lm.i_b;
        c.tau_max[k] = 1e9; /* the clamp runs, never active */
    }
    c.velocity_cutoff = 100.0;
    c.fault_limit = 5;
    c.stop_damping = 40.0;
    c.standstill_speed = 0.01;
    c.limits.v_max = 1.0, c.limits.a_max = 10.0, c.limits.j_max = 200.0;
    if (dl_init(&loop_state, &c) != DELTA_OK || dl_init(&online_state, &c) != DELTA_OK) return 1;
    for (i = 0; i < s->n; ++i) { /* a 1 cm move down from the first state that allows it */
        double x1[3];
        memcpy(x1, s->x + 3 * i, sizeof x1);
        x1[2] -= 0.01;
        if (dl_set_position(&online_state, s->x + 3 * i) == DELTA_OK
            && dl_move_to(&online_state, x1) == DELTA_OK) return 0;
    }
    return 1;
}

/* dl_tick from a fresh state against ctrl_step with qd_m = 0 (the same command). */
static void agree_loop(const states *s) {
    double a[3], b[9], zero[3] = {0.0, 0.0, 0.0}, worst = 0.0, scale = 0.0;
    long bad = 0;
    size_t i;
    int j;
    for (i = 0; i < s->n; ++i) {
        dl_state fresh;
        dl_reference r;
        ctrl_reference cr;
        const size_t m = (i + 1) % s->n;
        to_reference(s, i, &r);
        memcpy(&cr, &r, sizeof cr); /* the same five 3-vectors in the same order */
        if (dl_init(&fresh, &loop_state.cfg) != DELTA_OK
            || dl_tick(&fresh, &r, &r, s->q + 3 * m, a) != DELTA_OK
            || ctrl_step(&s->p, &s->lm, &s->gains, &cr, &cr, s->q + 3 * m, zero, b, b + 3, b + 6)
                   != DELTA_OK) {
            ++bad;
            continue;
        }
        for (j = 0; j < 3; ++j) {
            const double e = fabs(a[j] - b[j]);
            if (!(e <= worst)) worst = e;
            if (fabs(b[j]) > scale) scale = fabs(b[j]);
        }
    }
    printf("agree control_tick loop_tick %.3e 0 %ld\n", worst / scale, bad);
}

/* Every tick of contender c timed alone, over reps passes of the states:
 * percentiles of the single-tick time (the jitter a real loop sees). */
static void single_ticks(const states *s, int c, int reps) {
    const size_t total = s->n * (size_t)reps;
    double *ns = malloc(sizeof(double) * total), o[OUT], acc = 0.0;
    size_t i, k = 0;
    int r;
    if (ns == NULL) return;
    for (r = 0; r < reps; ++r)
        for (i = 0; i < s->n; ++i, ++k) {
            const double t0 = now();
            (void)call(c, s, i, o);
            ns[k] = 1e9 * (now() - t0);
            acc += o[0];
        }
    sink = acc;
    qsort(ns, total, sizeof(double), by_value);
    printf("ticks control_tick %s %lu %.1f %.1f %.1f %.1f %.1f\n", NAMES[c],
           (unsigned long)total, ns[total / 2], ns[total * 9 / 10], ns[total * 99 / 100],
           ns[total * 999 / 1000], ns[total - 1]);
    free(ns);
}

int main(int argc, char **argv) {
    states s;
    double ns[N_CONTENDERS];
    int reps, r, c, dependent;
    if (argc < 3 || read_states(argv[1], &s) != 0) {
        fprintf(stderr, "usage: control_tick STATES_FILE REPS (cannot read states)\n");
        return 2;
    }
    reps = atoi(argv[2]);
    printf("meta %lu %d\n", (unsigned long)s.n, reps);
    agree(&s, C_SEPARATE, C_FUSED);
    agree(&s, C_CTRL_SEP, C_CTRL_FUSED);
    if (loop_setup(&s) != 0) {
        fprintf(stderr, "control_tick: the real-loop controller refused its configuration\n");
        return 2;
    }
    agree_loop(&s);
    repetition(&s, 0, 0, ns); /* warm-up */
    for (dependent = 0; dependent < 2; ++dependent)
        for (r = 0; r < reps; ++r) {
            repetition(&s, r, dependent, ns);
            for (c = 0; c < N_CONTENDERS; ++c)
                printf("%s control_tick %s %d %.3f\n", dependent ? "latency" : "time", NAMES[c],
                       r, ns[c]);
        }
    single_ticks(&s, C_LOOP, reps);
    single_ticks(&s, C_ONLINE, reps);
    printf("agree control_tick loop_online 0 0 %ld\n", loop_not_ok);
    return 0;
}

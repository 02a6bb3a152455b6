/*
 * MuJoCo against the emitted forward dynamics, in C (libmujoco from the mujoco wheel).
 *
 *   mujoco_bench eval MODEL.xml STATES_FILE REPS
 *     per evaluation: set qpos = (q, x), qvel = (qd, J qd), qfrc_applied = tau and call
 *     mj_forward, against delta_forward_dynamics(q, qd, tau); same states, interleaved.
 *     Prints  time <contender> <rep> <ns>  and  agree <what> <max |diff| / max |emitted|>.
 *   mujoco_bench sim MODEL.xml STATES_FILE q1 q2 q3 qd1 qd2 qd3 tau1 tau2 tau3 T
 *     (the robot's parameters are read from the head of STATES_FILE)
 *     one free motion over T seconds under the constant torque tau: a reference by RK4
 *     on the emitted dynamics at 1e-5 s, then mj_step at the model's timestep and RK4 at
 *     a ladder of steps.  Prints  sim <integrator> <dt> <cpu s per run> <max |q - q_ref|>.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

#include "delta_model.h"
#include "timing_common.h"

static volatile double sink;

static double cpu(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static mjModel *load(const char *path) {
    char err[1000] = "";
    mjModel *m = mj_loadXML(path, NULL, err, sizeof err);
    if (m == NULL) {
        fprintf(stderr, "mj_loadXML(%s): %s\n", path, err);
        exit(2);
    }
    return m;
}

/* ---------------------------------------------------------------- eval */

typedef struct states {
    delta_params p;
    size_t n;
    double *q, *x, *qd, *qdd, *tau, *xd;
} states;

static double *read_block(FILE *f, size_t n) {
    double *v = malloc(sizeof(double) * 3 * n);
    if (v == NULL || fread(v, sizeof(double), 3 * n, f) != 3 * n) exit(2);
    return v;
}

static void read_states(const char *path, states *s) {
    FILE *f = fopen(path, "rb");
    double head[13];
    size_t i;
    if (f == NULL || fread(head, sizeof(double), 13, f) != 13) exit(2);
    s->n = (size_t)head[0];
    memcpy(&s->p, head + 1, sizeof(double) * 12);
    s->q = read_block(f, s->n);
    s->x = read_block(f, s->n);
    s->qd = read_block(f, s->n);
    s->qdd = read_block(f, s->n);
    s->tau = read_block(f, s->n);
    fclose(f);
    s->xd = malloc(sizeof(double) * 3 * s->n);
    for (i = 0; i < s->n; ++i) { /* plate velocity J qd, outside any timing */
        double J[9];
        int k;
        if (delta_jacobian(&s->p, s->q + 3 * i, s->x + 3 * i, J) != DELTA_OK) exit(3);
        for (k = 0; k < 3; ++k)
            s->xd[3 * i + k] = J[3 * k] * s->qd[3 * i] + J[3 * k + 1] * s->qd[3 * i + 1]
                               + J[3 * k + 2] * s->qd[3 * i + 2];
    }
}

static void mj_state(const mjModel *m, mjData *d, const states *s, size_t i, double speed) {
    int k;
    (void)m;
    for (k = 0; k < 3; ++k) {
        d->qpos[k] = s->q[3 * i + k];
        d->qpos[3 + k] = s->x[3 * i + k];
        d->qvel[k] = speed * s->qd[3 * i + k];
        d->qvel[3 + k] = speed * s->xd[3 * i + k];
        d->qfrc_applied[k] = s->tau[3 * i + k];
    }
}

#define CHUNK 100

/* ns per evaluation of states lo..hi-1: mj_forward (which = 0) or the emitted kernel. */
static double chunk(const mjModel *m, mjData *d, const states *s, int which, size_t lo,
                    size_t hi) {
    double acc = 0.0, out[3], t0 = now();
    size_t i;
    int st = 0;
    for (i = lo; i < hi; ++i) {
        if (which == 0) {
            mj_state(m, d, s, i, 1.0);
            mj_forward(m, d);
            acc += d->qacc[0] + d->qacc[1] + d->qacc[2];
        } else {
            st |= delta_forward_dynamics(&s->p, s->q + 3 * i, s->qd + 3 * i, s->tau + 3 * i,
                                         out);
            acc += out[0] + out[1] + out[2];
        }
    }
    sink = acc + st;
    return 1e9 * (now() - t0) / (double)(hi - lo);
}

/* One repetition: chunks alternate between the two contenders; medians over chunks. */
static void repetition(const mjModel *m, mjData *d, const states *s, int rep, double ns[2]) {
    size_t nch = (s->n + CHUNK - 1) / CHUNK, c, lo;
    double *v[2];
    int w;
    v[0] = malloc(sizeof(double) * nch);
    v[1] = malloc(sizeof(double) * nch);
    if (v[0] == NULL || v[1] == NULL) exit(3);
    for (c = 0, lo = 0; c < nch; ++c, lo += CHUNK) {
        const size_t hi = lo + CHUNK < s->n ? lo + CHUNK : s->n;
        for (w = 0; w < 2; ++w) {
            const int which = (w + rep) % 2;
            v[which][c] = chunk(m, d, s, which, lo, hi);
        }
    }
    ns[0] = median(v[0], nch);
    ns[1] = median(v[1], nch);
    free(v[0]);
    free(v[1]);
}

/* max |qacc_mujoco - qdd_emitted| / max |qdd_emitted|, at the states' speed times `speed`. */
static double agreement(const mjModel *m, mjData *d, const states *s, double speed) {
    double worst = 0.0, scale = 0.0, qd[3], out[3];
    size_t i;
    int k;
    for (i = 0; i < s->n; ++i) {
        for (k = 0; k < 3; ++k) qd[k] = speed * s->qd[3 * i + k];
        if (delta_forward_dynamics(&s->p, s->q + 3 * i, qd, s->tau + 3 * i, out) != DELTA_OK)
            return NAN;
        mj_state(m, d, s, i, speed);
        mj_forward(m, d);
        for (k = 0; k < 3; ++k) {
            worst = fmax(worst, fabs(d->qacc[k] - out[k]));
            scale = fmax(scale, fabs(out[k]));
        }
    }
    return worst / scale;
}

static int eval(const char *xml, const char *states_file, int reps) {
    mjModel *m = load(xml);
    mjData *d = mj_makeData(m);
    states s;
    double ns[2];
    int r;
    read_states(states_file, &s);
    printf("agree mj_forward_at_rest %.3e\n", agreement(m, d, &s, 0.0));
    printf("agree mj_forward %.3e\n", agreement(m, d, &s, 1.0));
    repetition(m, d, &s, 0, ns); /* warm-up */
    for (r = 0; r < reps; ++r) {
        repetition(m, d, &s, r, ns);
        printf("time mj_forward %d %.3f\ntime emitted %d %.3f\n", r, ns[0], r, ns[1]);
    }
    mj_deleteData(d);
    mj_deleteModel(m);
    return 0;
}

/* ---------------------------------------------------------------- sim */

typedef struct motion {
    delta_params p;
    double y0[6], tau[3], T;
} motion;

static int deriv(const motion *mo, const double y[6], double dy[6]) {
    memcpy(dy, y + 3, sizeof(double) * 3);
    return delta_forward_dynamics(&mo->p, y, y + 3, mo->tau, dy + 3);
}

/* RK4 over [0, T] at step dt; final q in q_end; the status of the last failure (0: none). */
static int rk4(const motion *mo, double dt, double q_end[3]) {
    double y[6], k1[6], k2[6], k3[6], k4[6], t[6];
    long n = lround(mo->T / dt), s;
    int i, st = 0;
    memcpy(y, mo->y0, sizeof y);
    for (s = 0; s < n; ++s) {
        st |= deriv(mo, y, k1);
        for (i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * dt * k1[i];
        st |= deriv(mo, t, k2);
        for (i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * dt * k2[i];
        st |= deriv(mo, t, k3);
        for (i = 0; i < 6; ++i) t[i] = y[i] + dt * k3[i];
        st |= deriv(mo, t, k4);
        for (i = 0; i < 6; ++i) y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    memcpy(q_end, y, sizeof(double) * 3);
    return st;
}

static double err3(const double a[3], const double b[3]) {
    return fmax(fabs(a[0] - b[0]), fmax(fabs(a[1] - b[1]), fabs(a[2] - b[2])));
}

/* mj_step over T from the motion's start; CPU seconds; final q in q_end. */
static double mujoco_run(const mjModel *m, mjData *d, const motion *mo, double q_end[3]) {
    double x[3], J[9], t0;
    long n = lround(mo->T / m->opt.timestep), s;
    int k;
    mj_resetData(m, d);
    if (delta_fk(&mo->p, mo->y0, x) != DELTA_OK ||
        delta_jacobian(&mo->p, mo->y0, x, J) != DELTA_OK) exit(3);
    for (k = 0; k < 3; ++k) {
        d->qpos[k] = mo->y0[k];
        d->qpos[3 + k] = x[k];
        d->qvel[k] = mo->y0[3 + k];
        d->qvel[3 + k] = J[3 * k] * mo->y0[3] + J[3 * k + 1] * mo->y0[4] + J[3 * k + 2] * mo->y0[5];
        d->qfrc_applied[k] = mo->tau[k];
    }
    t0 = cpu();
    for (s = 0; s < n; ++s) mj_step(m, d);
    memcpy(q_end, d->qpos, sizeof(double) * 3);
    return cpu() - t0;
}

static const double LADDER[] = {1e-1, 5e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4};

static int sim(const char *xml, motion *mo) {
    mjModel *m = load(xml);
    mjData *d = mj_makeData(m);
    double ref[3], q[3], best = HUGE_VAL;
    size_t k;
    int r;
    if (rk4(mo, 1e-5, ref) != DELTA_OK) {
        fprintf(stderr, "the reference motion leaves the valid workspace\n");
        return 3;
    }
    for (r = 0; r < 3; ++r) best = fmin(best, mujoco_run(m, d, mo, q));
    printf("sim mj_step %.3g %.6e %.3e\n", m->opt.timestep, best, err3(q, ref));
    for (k = 0; k < sizeof LADDER / sizeof LADDER[0]; ++k) {
        double el = HUGE_VAL, total = 0.0;
        int st = 0;
        while (total < 0.05) { /* best of as many runs as fit in 50 ms CPU */
            const double t0 = cpu();
            st |= rk4(mo, LADDER[k], q);
            el = fmin(el, cpu() - t0);
            total += cpu() - t0;
        }
        printf("sim rk4_emitted %.3g %.6e %.3e%s\n", LADDER[k], el, err3(q, ref),
               st ? " failed" : "");
    }
    mj_deleteData(d);
    mj_deleteModel(m);
    return 0;
}

static void params_from(const char *path, delta_params *p) {
    FILE *f = fopen(path, "rb");
    double head[13];
    if (f == NULL || fread(head, sizeof(double), 13, f) != 13) exit(2);
    memcpy(p, head + 1, sizeof(double) * 12);
    fclose(f);
}

int main(int argc, char **argv) {
    if (argc == 5 && strcmp(argv[1], "eval") == 0) return eval(argv[2], argv[3], atoi(argv[4]));
    if (argc == 14 && strcmp(argv[1], "sim") == 0) {
        motion mo;
        int k;
        params_from(argv[3], &mo.p);
        for (k = 0; k < 6; ++k) mo.y0[k] = atof(argv[4 + k]);
        for (k = 0; k < 3; ++k) mo.tau[k] = atof(argv[10 + k]);
        mo.T = atof(argv[13]);
        return sim(argv[2], &mo);
    }
    fprintf(stderr, "usage: mujoco_bench eval MODEL.xml STATES REPS | "
                    "sim MODEL.xml STATES q1 q2 q3 qd1 qd2 qd3 tau1 tau2 tau3 T\n");
    return 2;
}

/*
 * Timing harness of one model family (linear, four-axis): ns per call of every kernel,
 * for every contender, on the same prepared states, in a C loop.
 *
 *   family_harness STATES_FILE REPS [MJ_MODEL.xml MJ_STATES_FILE]
 *
 * The kernels and contenders come from family_table.h, which bench/families.py writes
 * from the model's KernelSpecs: per (kernel, contender) a chunk function that calls the
 * contender directly on states i0..i0+n-1 and sums every output (the sum goes to a
 * volatile sink), and an eval function for the agreement check.  The scheme is
 * harness.c's: chunks of CHUNK states, every chunk timed for every contender in turn
 * (the order rotating over the repetitions), a repetition's time per call the median
 * over its chunks, one untimed repetition first.  With -DHAVE_MUJOCO and the two extra
 * arguments, mj_forward on the family's MuJoCo peer (qpos, qvel, ctrl copied in per
 * state, prepared by bench/families.py) is a contender of forward_dynamics.
 *
 * Output (parsed by bench/ctiming.py):
 *   meta <states> <reps>
 *   agree <kernel> <contender> <max |diff| / max |emitted|> <status mismatches> <not ok>
 *   time <kernel> <contender> <rep> <ns per call>
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "timing_common.h"

enum { IN_Q, IN_X, IN_QD, IN_QDD, IN_TAU, N_IN };
enum { C_EMITTED, C_SYMPY, C_MJ, N_CONTENDERS };
static const char *CONTENDER_NAMES[N_CONTENDERS] = {"emitted", "sympy", "mj_forward"};

#ifdef HAVE_MUJOCO
#include <mujoco/mujoco.h>
static mjModel *mj_m;
static mjData *mj_d;
static size_t mj_n;
static double *mj_states; /* per state: qpos[nq], qvel[nv], ctrl[nu] */
#endif

#include "family_table.h" /* params_t, N_PARAMS, DIM, MAX_OUT, KERNELS, N_KERNELS */

#define CHUNK 250
#define MAX_CHUNKS 4096
static volatile double sink;

static double *read_doubles(FILE *f, size_t n, const char *what) {
    double *v = malloc(sizeof(double) * (n ? n : 1));
    if (v == NULL || fread(v, sizeof(double), n, f) != n) {
        fprintf(stderr, "family_harness: cannot read %s (%zu doubles)\n", what, n);
        exit(2);
    }
    return v;
}

/* The states file: n, N_PARAMS, DIM, p[N_PARAMS], then q, x, qd, qdd, tau (n x DIM each). */
static size_t read_states(const char *path, params_t *p, double **in) {
    FILE *f = fopen(path, "rb");
    double *head, *pv;
    size_t n, k;
    if (f == NULL) { fprintf(stderr, "family_harness: cannot open %s\n", path); exit(2); }
    head = read_doubles(f, 3, "the head");
    n = (size_t)head[0];
    if ((int)head[1] != N_PARAMS || (int)head[2] != DIM || n == 0) {
        fprintf(stderr, "family_harness: %s has %g parameters and %g-vectors, expected %d and %d\n",
                path, head[1], head[2], N_PARAMS, DIM);
        exit(2);
    }
    pv = read_doubles(f, N_PARAMS, "the parameters");
    memcpy(p, pv, sizeof *p); /* a struct of N_PARAMS doubles in field order (the ABI) */
    for (k = 0; k < N_IN; ++k) in[k] = read_doubles(f, n * DIM, "a state block");
    fclose(f);
    free(head);
    free(pv);
    return n;
}

#ifdef HAVE_MUJOCO
static void load_mujoco(const char *xml, const char *states_path) {
    char err[1000] = "";
    FILE *f;
    double *head;
    mj_m = mj_loadXML(xml, NULL, err, sizeof err);
    if (mj_m == NULL) { fprintf(stderr, "mj_loadXML(%s): %s\n", xml, err); exit(2); }
    mj_d = mj_makeData(mj_m);
    f = fopen(states_path, "rb");
    if (f == NULL) { fprintf(stderr, "family_harness: cannot open %s\n", states_path); exit(2); }
    head = read_doubles(f, 4, "the MuJoCo head");
    mj_n = (size_t)head[0];
    if ((int)head[1] != mj_m->nq || (int)head[2] != mj_m->nv || (int)head[3] != mj_m->nu) {
        fprintf(stderr, "family_harness: %s does not fit %s\n", states_path, xml);
        exit(2);
    }
    mj_states = read_doubles(f, mj_n * (size_t)(mj_m->nq + mj_m->nv + mj_m->nu), "MuJoCo states");
    fclose(f);
    free(head);
}

static double chunk_mj_forward(const params_t *p, double *const *in, size_t i0, size_t n) {
    const size_t width = (size_t)(mj_m->nq + mj_m->nv + mj_m->nu);
    double acc = 0.0;
    size_t i;
    int j;
    (void)p; (void)in;
    for (i = i0; i < i0 + n; ++i) {
        const double *s = mj_states + (i % mj_n) * width;
        memcpy(mj_d->qpos, s, sizeof(double) * (size_t)mj_m->nq);
        memcpy(mj_d->qvel, s + mj_m->nq, sizeof(double) * (size_t)mj_m->nv);
        memcpy(mj_d->ctrl, s + mj_m->nq + mj_m->nv, sizeof(double) * (size_t)mj_m->nu);
        mj_forward(mj_m, mj_d);
        for (j = 0; j < mj_m->nv; ++j) acc += mj_d->qacc[j];
    }
    return acc;
}
#endif

/* 1 if contender c of kernel k runs (mj_forward only when a peer was loaded). */
static int runs(const kernel *k, size_t c) {
    if (k->chunk[c] == NULL) return 0;
#ifdef HAVE_MUJOCO
    if (c == C_MJ) return mj_m != NULL;
#endif
    return 1;
}

static void agreement(const kernel *k, const params_t *p, double *const *in, size_t n) {
    double out_e[MAX_OUT], out_s[MAX_OUT], diff = 0.0, scale = 0.0;
    size_t i, mismatch = 0, not_ok = 0;
    int j;
    for (i = 0; i < n; ++i) {
        const int se = k->eval[C_EMITTED](p, in, i, out_e), ss = k->eval[C_SYMPY](p, in, i, out_s);
        if (se != 0) ++not_ok;
        if (se != ss) ++mismatch;
        if (se != 0 || ss != 0) continue;
        for (j = 0; j < k->nout; ++j) {
            const double d = fabs(out_e[j] - out_s[j]);
            if (!(d <= diff)) diff = d; /* a NaN difference sticks */
            if (fabs(out_e[j]) > scale) scale = fabs(out_e[j]);
        }
    }
    printf("agree %s emitted 0 0 %zu\n", k->name, not_ok);
    printf("agree %s sympy %.3e %zu %zu\n", k->name, scale > 0 ? diff / scale : diff, mismatch,
           not_ok);
}

static void time_kernel(const kernel *k, const params_t *p, double *const *in, size_t n,
                        int rep, int print) {
    static double per[N_CONTENDERS][MAX_CHUNKS];
    size_t c, i0, chunks = 0;
    int order;
    for (i0 = 0; i0 < n && chunks < MAX_CHUNKS; i0 += CHUNK, ++chunks) {
        const size_t m = n - i0 < CHUNK ? n - i0 : CHUNK;
        for (order = 0; order < N_CONTENDERS; ++order) {
            const size_t cc = (size_t)(order + rep) % N_CONTENDERS;
            double t0;
            if (!runs(k, cc)) continue;
            t0 = now();
            sink += k->chunk[cc](p, in, i0, m);
            per[cc][chunks] = (now() - t0) * 1e9 / (double)m;
        }
    }
    if (!print) return;
    for (c = 0; c < N_CONTENDERS; ++c)
        if (runs(k, c))
            printf("time %s %s %d %.3f\n", k->name, CONTENDER_NAMES[c], rep, median(per[c], chunks));
}

int main(int argc, char **argv) {
    params_t p;
    double *in[N_IN];
    size_t n, k;
    int reps, rep;
    if (argc != 3 && argc != 5) {
        fprintf(stderr, "usage: %s STATES_FILE REPS [MJ_MODEL.xml MJ_STATES_FILE]\n", argv[0]);
        return 2;
    }
    n = read_states(argv[1], &p, in);
    reps = atoi(argv[2]);
    if (reps < 1) { fprintf(stderr, "family_harness: REPS = %s\n", argv[2]); return 2; }
#ifdef HAVE_MUJOCO
    if (argc == 5) load_mujoco(argv[3], argv[4]);
#endif
    printf("meta %zu %d\n", n, reps);
    for (k = 0; k < N_KERNELS; ++k) agreement(&KERNELS[k], &p, in, n);
    for (rep = -1; rep < reps; ++rep)
        for (k = 0; k < N_KERNELS; ++k) {
            time_kernel(&KERNELS[k], &p, in, n, rep < 0 ? 0 : rep, rep >= 0);
        }
    return 0;
}

/*
 * Timing harness: ns per call of every kernel, for every contender, on the same
 * prepared states (bench/states.py writes them), in a C loop.
 *
 *   harness STATES_FILE REPS [KERNEL,...]
 *
 * Per repetition every (kernel, contender) pair is timed once over all states;
 * the order of the contenders rotates from one repetition to the next, so slow
 * drifts of the machine hit all of them alike.  Each pair is warmed up by one
 * untimed pass first.  Every output element is summed and the sums go to a
 * volatile sink, so no call can be dropped (the contenders live in other
 * translation units and are compiled without LTO anyway).
 *
 * Before timing, every contender's outputs are compared with the emitted ones.
 * Output, one record a line (parsed by bench/ctiming.py):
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

#include "delta_model.h"
#include "reference_c.h"
#include "sympy_kernels.h"

enum { IN_Q, IN_X, IN_QD, IN_QDD, IN_TAU, N_IN };
enum { C_EMITTED, C_HAND, C_PAPER, C_SYMPY, N_CONTENDERS };
static const char *CONTENDER_NAMES[N_CONTENDERS] = {"emitted", "handwritten", "paper", "sympy"};

typedef int (*fn1)(const delta_params *, const double *, double *);
typedef int (*fn2)(const delta_params *, const double *, const double *, double *);
typedef int (*fn3)(const delta_params *, const double *, const double *, const double *,
                   double *);
typedef union kfn { fn1 f1; fn2 f2; fn3 f3; } kfn;

typedef struct kernel {
    const char *name;
    int arity, in[3], nout;
    kfn fn[N_CONTENDERS];
} kernel;

#define ROW1(k, a, n) {#k, 1, {a, 0, 0}, n, \
    {{.f1 = delta_##k}, {.f1 = hw_##k}, {.f1 = paper_##k}, {.f1 = sy_##k}}}
#define ROW2(k, a, b, n) {#k, 2, {a, b, 0}, n, \
    {{.f2 = delta_##k}, {.f2 = hw_##k}, {.f2 = paper_##k}, {.f2 = sy_##k}}}
#define ROW3(k, a, b, c, n) {#k, 3, {a, b, c}, n, \
    {{.f3 = delta_##k}, {.f3 = hw_##k}, {.f3 = paper_##k}, {.f3 = sy_##k}}}

static const kernel KERNELS[] = {
    ROW1(ik, IN_X, 3),
    ROW1(fk, IN_Q, 3),
    ROW2(jacobian, IN_Q, IN_X, 9),
    ROW2(jacobian_inverse, IN_Q, IN_X, 9),
    ROW3(jdot_qdot, IN_Q, IN_X, IN_QD, 3),
    ROW2(mass_matrix, IN_Q, IN_X, 9),
    ROW3(coriolis, IN_Q, IN_X, IN_QD, 3),
    {"coriolis_matrix", 3, {IN_Q, IN_X, IN_QD}, 9,
     {{.f3 = delta_coriolis_matrix}, {.f3 = hw_coriolis_matrix}, {.f3 = NULL},
      {.f3 = sy_coriolis_matrix}}},
    ROW2(gravity, IN_Q, IN_X, 3),
    ROW3(inverse_dynamics, IN_Q, IN_QD, IN_QDD, 3),
    ROW3(forward_dynamics, IN_Q, IN_QD, IN_TAU, 3),
};
#define N_KERNELS (sizeof KERNELS / sizeof KERNELS[0])

typedef struct states {
    delta_params p;
    size_t n;
    double *in[N_IN];
} states;

static volatile double sink;

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int available(const kernel *k, int c) { return k->fn[c].f1 != NULL; }

/* One call on state i; the status is returned, the outputs land in out. */
static int call(const kernel *k, int c, const states *s, size_t i, double *out) {
    const double *a = s->in[k->in[0]] + 3 * i, *b = s->in[k->in[1]] + 3 * i;
    const double *d = s->in[k->in[2]] + 3 * i;
    switch (k->arity) {
    case 1: return k->fn[c].f1(&s->p, a, out);
    case 2: return k->fn[c].f2(&s->p, a, b, out);
    default: return k->fn[c].f3(&s->p, a, b, d, out);
    }
}

/* Time one pass over all states; ns per call. */
static double pass(const kernel *k, int c, const states *s) {
    double out[9], acc = 0.0, t0, t1;
    int st = 0, j;
    size_t i;
    t0 = now();
    for (i = 0; i < s->n; ++i) {
        double t = 0.0;
        st |= call(k, c, s, i, out);
        for (j = 0; j < k->nout; ++j) t += out[j];
        acc += t;
    }
    t1 = now();
    sink = acc + (double)st;
    return 1e9 * (t1 - t0) / (double)s->n;
}

static void agree(const kernel *k, const states *s) {
    double *ref = malloc(sizeof(double) * 9 * s->n), out[9];
    int *ref_st = malloc(sizeof(int) * s->n), c, j;
    size_t i;
    double scale = 0.0;
    long not_ok = 0;
    if (ref == NULL || ref_st == NULL) exit(3);
    for (i = 0; i < s->n; ++i) {
        ref_st[i] = call(k, C_EMITTED, s, i, ref + 9 * i);
        not_ok += ref_st[i] != DELTA_OK;
        for (j = 0; j < k->nout; ++j)
            if (fabs(ref[9 * i + j]) > scale) scale = fabs(ref[9 * i + j]);
    }
    for (c = 1; c < N_CONTENDERS; ++c) {
        double worst = 0.0;
        long mismatch = 0, bad = 0;
        if (!available(k, c)) continue;
        for (i = 0; i < s->n; ++i) {
            int st = call(k, c, s, i, out);
            mismatch += st != ref_st[i];
            bad += st != DELTA_OK;
            if (st != DELTA_OK || ref_st[i] != DELTA_OK) continue;
            for (j = 0; j < k->nout; ++j) {
                double e = fabs(out[j] - ref[9 * i + j]);
                if (!(e <= worst)) worst = e; /* a NaN sticks */
            }
        }
        printf("agree %s %s %.3e %ld %ld\n", k->name, CONTENDER_NAMES[c], worst / scale,
               mismatch, bad);
    }
    printf("agree %s emitted 0 0 %ld\n", k->name, not_ok);
    free(ref);
    free(ref_st);
}

static int read_states(const char *path, states *s) {
    FILE *f = fopen(path, "rb");
    double head[13];
    int k;
    if (f == NULL || fread(head, sizeof(double), 13, f) != 13) return 1;
    s->n = (size_t)head[0];
    memcpy(&s->p, head + 1, sizeof(double) * 12);
    for (k = 0; k < N_IN; ++k) {
        s->in[k] = malloc(sizeof(double) * 3 * s->n);
        if (s->in[k] == NULL || fread(s->in[k], sizeof(double), 3 * s->n, f) != 3 * s->n)
            return 1;
    }
    fclose(f);
    return 0;
}

static int selected(const char *list, const char *name) {
    const char *hit;
    size_t len = strlen(name);
    if (list == NULL) return 1;
    for (hit = strstr(list, name); hit != NULL; hit = strstr(hit + 1, name))
        if ((hit == list || hit[-1] == ',') && (hit[len] == ',' || hit[len] == '\0')) return 1;
    return 0;
}

int main(int argc, char **argv) {
    states s;
    int reps, r, c, ci;
    size_t k;
    const char *only = argc > 3 ? argv[3] : NULL;
    if (argc < 3 || read_states(argv[1], &s) != 0) {
        fprintf(stderr, "usage: harness STATES_FILE REPS [KERNEL,...] (cannot read states)\n");
        return 2;
    }
    reps = atoi(argv[2]);
    printf("meta %lu %d\n", (unsigned long)s.n, reps);
    for (k = 0; k < N_KERNELS; ++k)
        if (selected(only, KERNELS[k].name)) agree(&KERNELS[k], &s);
    for (k = 0; k < N_KERNELS; ++k)
        for (c = 0; c < N_CONTENDERS; ++c)
            if (selected(only, KERNELS[k].name) && available(&KERNELS[k], c))
                (void)pass(&KERNELS[k], c, &s); /* warm-up */
    for (r = 0; r < reps; ++r) {
        for (k = 0; k < N_KERNELS; ++k) {
            if (!selected(only, KERNELS[k].name)) continue;
            for (ci = 0; ci < N_CONTENDERS; ++ci) {
                c = (ci + r) % N_CONTENDERS;
                if (!available(&KERNELS[k], c)) continue;
                printf("time %s %s %d %.3f\n", KERNELS[k].name, CONTENDER_NAMES[c], r,
                       pass(&KERNELS[k], c, &s));
            }
        }
    }
    return 0;
}

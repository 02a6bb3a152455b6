/*
 * Timing harness: ns per call of every kernel, for every contender, on the same
 * prepared states (bench/states.py writes them), in a C loop.
 *
 *   harness STATES_FILE REPS [KERNEL,...]
 *
 * Per repetition and kernel, the states are taken in chunks of CHUNK and every
 * chunk is timed for every contender in turn (the order rotates from one
 * repetition to the next); a repetition's time per call is the median over its
 * chunks, which drops the chunks in which the shared machine preempted the
 * harness.  One untimed repetition warms every kernel up first.  Every output
 * element is summed and the sums go to a volatile sink, so no call can be dropped
 * (the contenders live in other translation units, compiled without LTO anyway).
 *
 * Before timing, every contender's outputs are compared with the emitted ones.
 * Output, one record a line (parsed by bench/ctiming.py):
 *   meta <states> <reps>
 *   agree <kernel> <contender> <max |diff| / max |emitted|> <status mismatches> <not ok>
 *   time <kernel> <contender> <rep> <ns per call>       (independent calls: throughput)
 *   latency <kernel> <contender> <rep> <ns per call>    (each call waits for the last)
 *
 * With -DHAVE_BATCH the emitted batch kernels (delta_<kernel>_batch, one call per
 * chunk, ns per state) and with -DHAVE_FLOAT the single-precision kernels
 * (deltaf_<kernel>, on the states rounded to float) are contenders too.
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
#include "timing_common.h"
#ifdef HAVE_FLOAT
#include "deltaf_model.h"
#endif

enum { IN_Q, IN_X, IN_QD, IN_QDD, IN_TAU, N_IN };
/* C_VALID and C_TRIG are not kernels but parts of one: the emitted wrapper's validation
 * alone (beside every kernel with -DHAVE_REPLICAS, else beside inverse dynamics only),
 * and sin/cos of the three angles alone (beside inverse dynamics). */
enum { C_EMITTED, C_HAND, C_PAPER, C_SYMPY, C_VALID, C_TRIG, C_NOVAL, C_BATCH, C_FLOAT,
       N_CONTENDERS };
static const char *CONTENDER_NAMES[N_CONTENDERS] = {"emitted", "handwritten", "paper", "sympy",
                                                    "validation", "trig_floor", "unvalidated",
                                                    "batch", "float"};

typedef int (*fn1)(const delta_params *, const double *, double *);
typedef int (*fn2)(const delta_params *, const double *, const double *, double *);
typedef int (*fn3)(const delta_params *, const double *, const double *, const double *,
                   double *);
typedef union kfn { fn1 f1; fn2 f2; fn3 f3; } kfn;
typedef int (*bt1)(const delta_params *, size_t, const double *, double *);
typedef int (*bt2)(const delta_params *, size_t, const double *, const double *, double *);
typedef int (*bt3)(const delta_params *, size_t, const double *, const double *, const double *,
                   double *);
typedef union bfn { bt1 b1; bt2 b2; bt3 b3; } bfn;
#ifdef HAVE_FLOAT
typedef int (*ft1)(const deltaf_params *, const float *, float *);
typedef int (*ft2)(const deltaf_params *, const float *, const float *, float *);
typedef int (*ft3)(const deltaf_params *, const float *, const float *, const float *, float *);
typedef union ffn { ft1 f1; ft2 f2; ft3 f3; } ffn;
#endif

typedef struct kernel {
    const char *name;
    int arity, in[3], nout;
    kfn fn[C_BATCH]; /* per-call double contenders */
    bfn batch;
#ifdef HAVE_FLOAT
    ffn flt;
#endif
} kernel;

#ifdef HAVE_BATCH
#define BATCH(k, m) {.m = delta_##k##_batch}
#else
#define BATCH(k, m) {.m = NULL}
#endif
#ifdef HAVE_FLOAT
#define FLOAT(k, m) , {.m = deltaf_##k}
#else
#define FLOAT(k, m)
#endif
#ifdef HAVE_REPLICAS
#define VALID(k, m) , [C_VALID] = {.m = vr_##k}
#else
#define VALID(k, m)
#endif
#ifdef HAVE_UNVALIDATED /* the emitted kernels without the contract's validation */
#define NOVAL(k, m) , [C_NOVAL] = {.m = nv_##k}
#else
#define NOVAL(k, m)
#endif

#define ROW1(k, a, n) {#k, 1, {a, 0, 0}, n, \
    {{.f1 = delta_##k}, {.f1 = hw_##k}, {.f1 = paper_##k}, {.f1 = sy_##k} VALID(k, f1) NOVAL(k, f1)}, \
    BATCH(k, b1) FLOAT(k, f1)}
#define ROW2(k, a, b, n) {#k, 2, {a, b, 0}, n, \
    {{.f2 = delta_##k}, {.f2 = hw_##k}, {.f2 = paper_##k}, {.f2 = sy_##k} VALID(k, f2) NOVAL(k, f2)}, \
    BATCH(k, b2) FLOAT(k, f2)}
#define ROW3(k, a, b, c, n) {#k, 3, {a, b, c}, n, \
    {{.f3 = delta_##k}, {.f3 = hw_##k}, {.f3 = paper_##k}, {.f3 = sy_##k} VALID(k, f3) NOVAL(k, f3)}, \
    BATCH(k, b3) FLOAT(k, f3)}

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
      {.f3 = sy_coriolis_matrix} VALID(coriolis_matrix, f3) NOVAL(coriolis_matrix, f3)},
     BATCH(coriolis_matrix, b3) FLOAT(coriolis_matrix, f3)},
    ROW2(gravity, IN_Q, IN_X, 3),
    {"inverse_dynamics", 3, {IN_Q, IN_QD, IN_QDD}, 3,
     {{.f3 = delta_inverse_dynamics}, {.f3 = hw_inverse_dynamics},
      {.f3 = paper_inverse_dynamics}, {.f3 = sy_inverse_dynamics}, {.f3 = contract_checks},
      {.f3 = trig_floor} NOVAL(inverse_dynamics, f3)},
     BATCH(inverse_dynamics, b3) FLOAT(inverse_dynamics, f3)},
    ROW3(forward_dynamics, IN_Q, IN_QD, IN_TAU, 3),
};
#define N_KERNELS (sizeof KERNELS / sizeof KERNELS[0])

typedef struct states {
    delta_params p;
    size_t n;
    double *in[N_IN];
    double *out; /* n * 9, for the batch kernels */
#ifdef HAVE_FLOAT
    deltaf_params pf;
    float *fin[N_IN];
#endif
} states;

static volatile double sink;
#define CHUNK 250        /* states per timed chunk */
#define MAX_CHUNKS 4096

static int available(const kernel *k, int c) {
    if (c == C_BATCH) return k->batch.b1 != NULL;
#ifdef HAVE_FLOAT
    if (c == C_FLOAT) return k->flt.f1 != NULL;
#endif
    return c < C_BATCH && k->fn[c].f1 != NULL;
}

/* States lo..hi-1 in one batch call; outputs in s->out (same offsets). */
static int call_batch(const kernel *k, const states *s, size_t lo, size_t hi) {
    const double *a = s->in[k->in[0]] + 3 * lo, *b = s->in[k->in[1]] + 3 * lo;
    const double *d = s->in[k->in[2]] + 3 * lo;
    double *out = s->out + (size_t)k->nout * lo;
    switch (k->arity) {
    case 1: return k->batch.b1(&s->p, hi - lo, a, out);
    case 2: return k->batch.b2(&s->p, hi - lo, a, b, out);
    default: return k->batch.b3(&s->p, hi - lo, a, b, d, out);
    }
}

#ifdef HAVE_FLOAT
static int call_float(const kernel *k, const states *s, size_t i, double *out) {
    const float *a = s->fin[k->in[0]] + 3 * i, *b = s->fin[k->in[1]] + 3 * i;
    const float *d = s->fin[k->in[2]] + 3 * i;
    float fo[9];
    int st, j;
    switch (k->arity) {
    case 1: st = k->flt.f1(&s->pf, a, fo); break;
    case 2: st = k->flt.f2(&s->pf, a, b, fo); break;
    default: st = k->flt.f3(&s->pf, a, b, d, fo); break;
    }
    for (j = 0; j < k->nout; ++j) out[j] = (double)fo[j];
    return st;
}
#endif

/* One call on state i; the status is returned, the outputs land in out. */
static int call(const kernel *k, int c, const states *s, size_t i, double *out) {
    const double *a = s->in[k->in[0]] + 3 * i, *b = s->in[k->in[1]] + 3 * i;
    const double *d = s->in[k->in[2]] + 3 * i;
#ifdef HAVE_FLOAT
    if (c == C_FLOAT) return call_float(k, s, i, out);
#endif
    switch (k->arity) {
    case 1: return k->fn[c].f1(&s->p, a, out);
    case 2: return k->fn[c].f2(&s->p, a, b, out);
    default: return k->fn[c].f3(&s->p, a, b, d, out);
    }
}

/* Seconds of one batch call over states lo..hi-1. */
static double chunk_batch(const kernel *k, const states *s, size_t lo, size_t hi) {
    double acc = 0.0, t0, t1;
    size_t i;
    int st;
    t0 = now();
    st = call_batch(k, s, lo, hi);
    t1 = now();
    for (i = (size_t)k->nout * lo; i < (size_t)k->nout * hi; ++i) acc += s->out[i];
    sink = acc + (double)st;
    return t1 - t0;
}

/* Seconds of the calls on states lo..hi-1, every output summed into the sink.
 * dependent: each call's input address depends on the previous call's output
 * ((size_t)(out[0] * 0.0) is 0, but only once out[0] is known: x * 0.0 cannot be
 * folded without -ffast-math), so the calls cannot overlap: latency, not throughput. */
static double chunk(const kernel *k, int c, const states *s, size_t lo, size_t hi,
                    int dependent) {
    double out[9], acc = 0.0, t0, t1;
    int st = 0, j;
    size_t i, dep = 0;
    if (c == C_BATCH) return chunk_batch(k, s, lo, hi);
    t0 = now();
    for (i = lo; i < hi; ++i) {
        double t = 0.0;
        st |= call(k, c, s, i + dep, out);
        for (j = 0; j < k->nout; ++j) t += out[j];
        acc += t;
        if (dependent) dep = (size_t)(out[0] * 0.0);
    }
    t1 = now();
    sink = acc + (double)st;
    return t1 - t0;
}

/* One repetition of one kernel: the states in chunks, every chunk timed for every
 * contender in turn (order rotated by rep).  A chunk lasts tens of microseconds, so
 * when the shared machine preempts the harness, the time slice lands in one chunk of
 * one contender; the median over the chunks drops it.  ns per call in ns_out. */
static void repetition(const kernel *k, const states *s, int rep, int dependent,
                       double ns_out[N_CONTENDERS]) {
    static double ns[N_CONTENDERS][MAX_CHUNKS];
    size_t lo, m = 0;
    int ci, c;
    for (lo = 0; lo < s->n && m < MAX_CHUNKS; lo += CHUNK, ++m) {
        const size_t hi = lo + CHUNK < s->n ? lo + CHUNK : s->n;
        for (ci = 0; ci < N_CONTENDERS; ++ci) {
            c = (ci + rep) % N_CONTENDERS;
            if (available(k, c) && !(dependent && c == C_BATCH))
                ns[c][m] = 1e9 * chunk(k, c, s, lo, hi, dependent) / (double)(hi - lo);
        }
    }
    for (c = 0; c < N_CONTENDERS; ++c) {
        if (!available(k, c) || (dependent && c == C_BATCH)) continue;
        ns_out[c] = median(ns[c], m);
    }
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
        if (!available(k, c) || c == C_VALID || c == C_TRIG) continue;
        if (c == C_BATCH) (void)call_batch(k, s, 0, s->n);
        for (i = 0; i < s->n; ++i) {
            int st;
            if (c == C_BATCH) { /* a failed state of a batch is NaN */
                memcpy(out, s->out + (size_t)k->nout * i, sizeof(double) * (size_t)k->nout);
                st = isnan(out[0]) ? DELTA_SINGULAR : DELTA_OK;
            } else {
                st = call(k, c, s, i, out);
            }
            mismatch += (st == DELTA_OK) != (ref_st[i] == DELTA_OK);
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
    s->out = malloc(sizeof(double) * 9 * s->n);
    if (s->out == NULL) return 1;
#ifdef HAVE_FLOAT
    {
        const double *pv = head + 1;
        float *pf = &s->pf.r_a; /* deltaf_params: twelve floats in the same order */
        size_t i;
        for (k = 0; k < 12; ++k) pf[k] = (float)pv[k];
        for (k = 0; k < N_IN; ++k) {
            s->fin[k] = malloc(sizeof(float) * 3 * s->n);
            if (s->fin[k] == NULL) return 1;
            for (i = 0; i < 3 * s->n; ++i) s->fin[k][i] = (float)s->in[k][i];
        }
    }
#endif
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
    int reps, r, c;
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
    for (k = 0; k < N_KERNELS; ++k) {
        double ns[N_CONTENDERS];
        int dependent;
        if (!selected(only, KERNELS[k].name)) continue;
        repetition(&KERNELS[k], &s, 0, 0, ns); /* warm-up */
        for (dependent = 0; dependent < 2; ++dependent) {
            for (r = 0; r < reps; ++r) {
                repetition(&KERNELS[k], &s, r, dependent, ns);
                for (c = 0; c < N_CONTENDERS; ++c)
                    if (available(&KERNELS[k], c) && !(dependent && c == C_BATCH))
                        printf("%s %s %s %d %.3f\n", dependent ? "latency" : "time",
                               KERNELS[k].name, CONTENDER_NAMES[c], r, ns[c]);
            }
        }
    }
    return 0;
}

/*
 * Fixed-step controller loop on generated/c (replay driver).
 *
 * stdin, whitespace-separated numbers:
 *   header: the 12 parameters of delta_params (in ABI order), kp, kd, repeats
 *   then one record per control cycle k (36 numbers):
 *     q_m[3] qd_m[3]                      measurement (rad, rad/s)
 *     ref_pd: q qd qdd x xdd  (5 x 3)     reference at t_k, qd differenced like q_m
 *     ref_ff: q qd qdd x xdd  (5 x 3)     feedforward reference (t_k + T_m)
 * stdout: per cycle "tau[3] tau_ff[3] tau_fb[3]" (N m, %.17g).
 * stderr: compute time per cycle over `repeats` passes (ns: median, p05, p95, max).
 *
 * On a target the loop body is the same; the measurement comes from the
 * encoders and the loop waits for the next tick where the comment says so.
 */
#define _POSIX_C_SOURCE 199309L

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "delta_controller.h"

#define RECORD 36

static int read_doubles(double *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (scanf("%lf", &v[i]) != 1) {
            return i;
        }
    }
    return n;
}

static void unpack_reference(const double *v, ctrl_reference *r)
{
    int i;
    for (i = 0; i < 3; ++i) {
        r->q[i] = v[i];
        r->qd[i] = v[3 + i];
        r->qdd[i] = v[6 + i];
        r->x[i] = v[9 + i];
        r->xdd[i] = v[12 + i];
    }
}

static int compare_long(const void *a, const void *b)
{
    long x = *(const long *)a, y = *(const long *)b;
    return (x > y) - (x < y);
}

static long elapsed_ns(const struct timespec *a, const struct timespec *b)
{
    return (long)(b->tv_sec - a->tv_sec) * 1000000000L + (b->tv_nsec - a->tv_nsec);
}

int main(void)
{
    double head[15], *rec = NULL, *out = NULL;
    long *ns = NULL;
    size_t n = 0, cap = 0, k, repeats, r, total;
    delta_params p;
    ctrl_gains g;
    ctrl_lumped lm;
    int failed = 0;

    if (read_doubles(head, 15) != 15 || head[14] < 1.0) {
        fprintf(stderr, "controller: header must hold 12 parameters, kp, kd, repeats >= 1\n");
        return 2;
    }
    p.r_a = head[0]; p.r_b = head[1]; p.l_a = head[2]; p.l_b = head[3];
    p.m_plate = head[4]; p.m_payload = head[5]; p.m_forearm = head[6]; p.m_arm = head[7];
    p.m_elbow = head[8]; p.i_motor = head[9]; p.r_forearm = head[10]; p.g = head[11];
    g.kp = head[12];
    g.kd = head[13];
    repeats = (size_t)head[14];
    lm = ctrl_lumped_masses(&p);
    for (;;) {
        double buf[RECORD];
        int got = read_doubles(buf, RECORD);
        if (got == 0) {
            break;
        }
        if (got != RECORD) {
            fprintf(stderr, "controller: record %lu has %d of %d numbers\n",
                    (unsigned long)n, got, RECORD);
            return 2;
        }
        if (n == cap) {
            double *grown;
            cap = cap ? 2 * cap : 1024;
            grown = realloc(rec, cap * RECORD * sizeof *rec);
            if (!grown) {
                fprintf(stderr, "controller: out of memory\n");
                return 2;
            }
            rec = grown;
        }
        for (k = 0; k < RECORD; ++k) {
            rec[n * RECORD + k] = buf[k];
        }
        ++n;
    }
    total = n * repeats;
    out = malloc((n ? n : 1) * 9 * sizeof *out);
    ns = malloc((total ? total : 1) * sizeof *ns);
    if (!out || !ns) {
        fprintf(stderr, "controller: out of memory\n");
        return 2;
    }
    for (r = 0; r < repeats; ++r) {
        for (k = 0; k < n; ++k) {        /* the fixed-step loop: one pass per tick */
            struct timespec t0, t1;
            ctrl_reference ref_pd, ref_ff;
            const double *v = rec + k * RECORD;
            double *o = out + k * 9;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            unpack_reference(v + 6, &ref_pd);
            unpack_reference(v + 21, &ref_ff);
            failed |= ctrl_step(&p, &lm, &g, &ref_pd, &ref_ff, v, v + 3, o, o + 3, o + 6);
            clock_gettime(CLOCK_MONOTONIC, &t1);
            ns[r * n + k] = elapsed_ns(&t0, &t1);
            /* on a target: apply o[0..2] to the drives, wait for the next tick */
        }
    }
    for (k = 0; k < n; ++k) {
        const double *o = out + k * 9;
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
               o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], o[8]);
    }
    if (total) {
        qsort(ns, total, sizeof *ns, compare_long);
        fprintf(stderr, "cycles %lu repeats %lu ns per cycle: median %ld p05 %ld p95 %ld max %ld\n",
                (unsigned long)n, (unsigned long)repeats, ns[total / 2], ns[total / 20],
                ns[total - 1 - total / 20], ns[total - 1]);
    }
    free(rec);
    free(out);
    free(ns);
    return failed ? 1 : 0;
}

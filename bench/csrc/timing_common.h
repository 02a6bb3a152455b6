/*
 * Pieces shared by the timing programs of the benchmark (harness.c, control_tick.c,
 * mujoco_bench.c): the monotonic clock and the median of a repetition's chunk times.
 * Static, so each program stays one translation unit; included by a relative path.
 * The including file defines _POSIX_C_SOURCE (clock_gettime) before any system header.
 */
#ifndef TIMING_COMMON_H
#define TIMING_COMMON_H

#include <stdlib.h>
#include <time.h>

/* Seconds on the monotonic clock. */
static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of v[0..m-1] (m >= 1); sorts v in place. */
static double median(double *v, size_t m) {
    qsort(v, m, sizeof(double), by_value);
    return m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
}

#endif

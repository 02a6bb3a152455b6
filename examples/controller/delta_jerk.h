/*
 * Jerk-limited point-to-point motion: the time-optimal rest-to-rest "double S"
 * profile of a path coordinate s (0 -> L) under |s'| <= v_max, |s''| <= a_max,
 * |s'''| <= j_max, and a straight Cartesian line X0 -> X1 that follows it.
 *
 * Seven phases, jerk +j, 0, -j, 0, -j, 0, +j, of durations
 *   T_j, T_a - 2 T_j, T_j, T_v, T_j, T_a - 2 T_j, T_j     (total 2 T_a + T_v).
 * Planning (closed form, bounded time):
 *   T_j = a/j, T_a = T_j + v/a        if v j >= a^2 (a_max is reached)
 *   T_j = sqrt(v/j), T_a = 2 T_j      otherwise
 *   T_v = L/v - T_a; if T_v < 0 (v_max not reached): T_v = 0 and
 *     T_j = a/j, T_a = T_j/2 + sqrt(T_j^2/4 + L/a)   if L >= 2 a^3/j^2
 *     T_j = cbrt(L/(2 j)), T_a = 2 T_j              otherwise.
 * No heap, no I/O, no global state.
 */
#ifndef DELTA_JERK_H
#define DELTA_JERK_H

#include "delta_real.h"

typedef struct dl_limits {
    dl_real v_max; /* m/s (path speed) */
    dl_real a_max; /* m/s^2 */
    dl_real j_max; /* m/s^3 */
} dl_limits;

typedef struct dl_profile {
    dl_real length;  /* L, m */
    dl_real jerk;    /* j_max of the plan, m/s^3 */
    dl_real t_j;     /* s, jerk phase */
    dl_real t_a;     /* s, acceleration phase (and deceleration phase) */
    dl_real t_v;     /* s, constant-speed phase */
} dl_profile;

/* A straight move X0 -> X1 along a dl_profile. */
typedef struct dl_move {
    dl_real x0[3];   /* m */
    dl_real x1[3];   /* m */
    dl_real dir[3];  /* unit vector (X1 - X0) / L; zero for L = 0 */
    dl_profile prof;
} dl_move;

/* 0 on success; DELTA_BAD_INPUT unless every limit is finite and > 0 and L is
 * finite and >= 0 (then *out is a zero-length profile). */
int dl_profile_plan(dl_real length, const dl_limits *lim, dl_profile *out);

/* Total duration 2 T_a + T_v (s). */
dl_real dl_profile_duration(const dl_profile *prof);

/* s, s', s'', s''' at time t (s): (0, 0, 0, 0) for t <= 0, (L, 0, 0, 0) from
 * the end on.  out[4]: m, m/s, m/s^2, m/s^3. */
void dl_profile_eval(const dl_profile *prof, dl_real t, dl_real out[4]);

/* Plan the line X0 -> X1: 0 or DELTA_BAD_INPUT (non-finite point or limit). */
int dl_move_plan(const dl_real x0[3], const dl_real x1[3], const dl_limits *lim, dl_move *out);

/* X, X-dot, X-ddot (m, m/s, m/s^2) of the move at time t (s); X = X1 exactly
 * from the end on. */
void dl_move_eval(const dl_move *mv, dl_real t, dl_real x[3], dl_real xd[3], dl_real xdd[3]);

#endif /* DELTA_JERK_H */

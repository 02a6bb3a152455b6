/* Jerk-limited point-to-point profile: see delta_jerk.h. */
#include "delta_jerk.h"

static int positive_finite(dl_real v)
{
    return isfinite(v) && v > DL_R(0.0);
}

int dl_profile_plan(dl_real length, const dl_limits *lim, dl_profile *out)
{
    dl_real v, a, j, t_j, t_a, t_v;
    if (!out) {
        return DELTA_BAD_INPUT;
    }
    out->length = out->jerk = out->t_j = out->t_a = out->t_v = DL_R(0.0);
    if (!lim || !positive_finite(lim->v_max) || !positive_finite(lim->a_max)
        || !positive_finite(lim->j_max) || !isfinite(length) || length < DL_R(0.0)) {
        return DELTA_BAD_INPUT;
    }
    if (length == DL_R(0.0)) {
        return DELTA_OK;
    }
    v = lim->v_max;
    a = lim->a_max;
    j = lim->j_max;
    if (v * j >= a * a) {
        t_j = a / j;
        t_a = t_j + v / a;
    } else {
        t_j = DL_SQRT(v / j);
        t_a = DL_R(2.0) * t_j;
    }
    t_v = length / v - t_a;
    if (t_v < DL_R(0.0)) {
        t_v = DL_R(0.0);
        if (length >= DL_R(2.0) * a * a * a / (j * j)) {
            t_j = a / j;
            t_a = DL_R(0.5) * t_j + DL_SQRT(DL_R(0.25) * t_j * t_j + length / a);
        } else {
            t_j = DL_CBRT(length / (DL_R(2.0) * j));
            t_a = DL_R(2.0) * t_j;
        }
    }
    out->length = length;
    out->jerk = j;
    out->t_j = t_j;
    out->t_a = t_a;
    out->t_v = t_v;
    return DELTA_OK;
}

dl_real dl_profile_duration(const dl_profile *prof)
{
    return DL_R(2.0) * prof->t_a + prof->t_v;
}

void dl_profile_eval(const dl_profile *prof, dl_real t, dl_real out[4])
{
    const dl_real j = prof->jerk, t_c = prof->t_a - DL_R(2.0) * prof->t_j;
    const dl_real dur[7] = {prof->t_j, t_c, prof->t_j, prof->t_v, prof->t_j, t_c, prof->t_j};
    const dl_real jerk[7] = {j, DL_R(0.0), -j, DL_R(0.0), -j, DL_R(0.0), j};
    dl_real s = DL_R(0.0), sd = DL_R(0.0), sdd = DL_R(0.0);
    int k;
    out[0] = out[1] = out[2] = out[3] = DL_R(0.0);
    if (!(t > DL_R(0.0)) || prof->length == DL_R(0.0)) {
        return;
    }
    if (t >= dl_profile_duration(prof)) {
        out[0] = prof->length;
        return;
    }
    for (k = 0; k < 7; ++k) {
        /* the state at the start of phase k is (s, sd, sdd); advance by h */
        const dl_real h = t < dur[k] ? t : dur[k];
        const dl_real jk = jerk[k];
        const dl_real s1 = s + h * (sd + h * (DL_R(0.5) * sdd + h * jk / DL_R(6.0)));
        const dl_real sd1 = sd + h * (sdd + DL_R(0.5) * h * jk);
        const dl_real sdd1 = sdd + h * jk;
        if (t <= dur[k]) {
            out[0] = s1;
            out[1] = sd1;
            out[2] = sdd1;
            out[3] = jk;
            return;
        }
        s = s1;
        sd = sd1;
        sdd = sdd1;
        t -= dur[k];
    }
    out[0] = prof->length; /* t beyond the sum of the phases by round-off */
}

int dl_move_plan(const dl_real x0[3], const dl_real x1[3], const dl_limits *lim, dl_move *out)
{
    dl_real len2 = DL_R(0.0), len;
    int i;
    if (!x0 || !x1 || !out) {
        return DELTA_BAD_INPUT;
    }
    for (i = 0; i < 3; ++i) {
        if (!isfinite(x0[i]) || !isfinite(x1[i])) {
            return DELTA_BAD_INPUT;
        }
        out->x0[i] = x0[i];
        out->x1[i] = x1[i];
        len2 += (x1[i] - x0[i]) * (x1[i] - x0[i]);
    }
    len = DL_SQRT(len2);
    for (i = 0; i < 3; ++i) {
        out->dir[i] = len > DL_R(0.0) ? (x1[i] - x0[i]) / len : DL_R(0.0);
    }
    return dl_profile_plan(len, lim, &out->prof);
}

void dl_move_eval(const dl_move *mv, dl_real t, dl_real x[3], dl_real xd[3], dl_real xdd[3])
{
    dl_real s[4];
    int i;
    dl_profile_eval(&mv->prof, t, s);
    for (i = 0; i < 3; ++i) {
        const int done = t >= dl_profile_duration(&mv->prof);
        x[i] = done ? mv->x1[i] : mv->x0[i] + mv->dir[i] * s[0];
        xd[i] = mv->dir[i] * s[1];
        xdd[i] = mv->dir[i] * s[2];
    }
}

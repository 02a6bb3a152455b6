/*
 * The sines and cosines of the three joint angles alone, which every kernel of q needs:
 * the transcendental floor under the kernels' times.
 */
#include <math.h>

#include "reference_c.h"

int trig_floor(const delta_params *p, const double q[3], const double b[3], const double c[3],
               double out[3]) {
    int i;
    (void)p;
    (void)b;
    (void)c;
    for (i = 0; i < 3; ++i) {
        const double qi = q[i];
        out[i] = sin(qi) + cos(qi); /* one sincos call */
    }
    return DELTA_OK;
}

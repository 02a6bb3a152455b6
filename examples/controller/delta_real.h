/*
 * Precision of the real-loop controller (delta_loop.c, delta_jerk.c).
 *
 * Default: double, on the delta_* kernels of delta_model.h.  Compiled with
 * -DDL_FLOAT: float, on the deltaf_* kernels of deltaf_model.h (for an FPU
 * that has single precision only, e.g. a Cortex-M4F); then no double
 * operation is left in the controller.
 */
#ifndef DELTA_REAL_H
#define DELTA_REAL_H

#include <math.h>

#ifdef DL_FLOAT
#include "deltaf_model.h"
typedef float dl_real;
typedef deltaf_params dl_params;
#define DL_R(x) x##f            /* a literal in the controller's precision */
#define DL_K(name) deltaf_##name /* a kernel in the controller's precision */
#define DL_SQRT sqrtf
#define DL_CBRT cbrtf
#define DL_COS cosf
#define DL_EXP expf
#define DL_FABS fabsf
#else
#include "delta_model.h"
typedef double dl_real;
typedef delta_params dl_params;
#define DL_R(x) x
#define DL_K(name) delta_##name
#define DL_SQRT sqrt
#define DL_CBRT cbrt
#define DL_COS cos
#define DL_EXP exp
#define DL_FABS fabs
#endif

#endif /* DELTA_REAL_H */

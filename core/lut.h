/*
 * Lookup tables, 1-D (linear) and 2-D (bilinear), clamped at the ends.
 * Fixed capacity, held by value in caller memory: evaluating never
 * allocates, so tables are safe on the real-time path.
 */
#ifndef STEERLAB_LUT_H
#define STEERLAB_LUT_H

#include "core.h"

#define CORE_LUT_MAX 32

typedef struct core_lut1 {
	int n;                  /* breakpoints, >= 1 */
	double x[CORE_LUT_MAX]; /* strictly increasing */
	double y[CORE_LUT_MAX];
} core_lut1;

typedef struct core_lut2 {
	int nx, ny;
	double x[CORE_LUT_MAX];                /* strictly increasing */
	double y[CORE_LUT_MAX];                /* strictly increasing */
	double z[CORE_LUT_MAX * CORE_LUT_MAX]; /* z[iy * nx + ix] */
} core_lut2;

/* Builds a table from arrays; checks sizes and monotonic breakpoints. */
int core_lut1_set(core_lut1 *t, const double *x, const double *y, int n, core_err *e);
int core_lut2_set(core_lut2 *t, const double *x, int nx, const double *y, int ny, const double *z,
                  core_err *e);
double core_lut1_eval(const core_lut1 *t, double x);
double core_lut2_eval(const core_lut2 *t, double x, double y);

/* The y segment of a 2-D table at y, found once for many x at the same y (a table of
 * speed at the 10 steering sub-steps of one vehicle step): core_lut2_eval_seg(t, x, &sy)
 * after core_lut2_y_segment(t, y, &sy) is core_lut2_eval(t, x, y), bit for bit. */
typedef struct core_lut_seg {
	int i;      /* segment */
	double f;   /* fraction along it, [0, 1] */
	int is_nan; /* y was NaN: every evaluation is NaN */
} core_lut_seg;
void core_lut2_y_segment(const core_lut2 *t, double y, core_lut_seg *sy);
double core_lut2_eval_seg(const core_lut2 *t, double x, const core_lut_seg *sy);

#endif

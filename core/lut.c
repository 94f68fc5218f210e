/* Lookup tables: 1-D linear, 2-D bilinear, clamped at the ends (lut.h). */
#include "lut.h"

#include <math.h>
#include <string.h>

static int check_axis(const double *x, int n, const char *what, core_err *e)
{
	if (n < 1 || n > CORE_LUT_MAX)
		return core_errorf(e, CORE_ERANGE, "table %s: %d breakpoints, need 1..%d", what, n,
		                   CORE_LUT_MAX);
	for (int i = 0; i < n; i++) {
		if (!isfinite(x[i]))
			return core_errorf(e, CORE_EINVAL, "table %s: breakpoint %d is not finite",
			                   what, i + 1);
		if (i > 0 && !(x[i] > x[i - 1]))
			return core_errorf(
			        e, CORE_EINVAL,
			        "table %s: breakpoint %d (%.9g) is not above breakpoint %d "
			        "(%.9g); breakpoints must strictly increase",
			        what, i + 1, x[i], i, x[i - 1]);
	}
	return CORE_OK;
}

static int check_values(const double *v, int n, core_err *e)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(v[i]))
			return core_errorf(e, CORE_EINVAL, "table value %d is not finite", i + 1);
	return CORE_OK;
}

int core_lut1_set(core_lut1 *t, const double *x, const double *y, int n, core_err *e)
{
	CORE_ASSERT(t && x && y);
	int r;
	if ((r = check_axis(x, n, "x", e)) || (r = check_values(y, n, e)))
		return r;
	t->n = n;
	memcpy(t->x, x, (size_t)n * sizeof x[0]);
	memcpy(t->y, y, (size_t)n * sizeof y[0]);
	return CORE_OK;
}

int core_lut2_set(core_lut2 *t, const double *x, int nx, const double *y, int ny, const double *z,
                  core_err *e)
{
	CORE_ASSERT(t && x && y && z);
	int r;
	if ((r = check_axis(x, nx, "x", e)) || (r = check_axis(y, ny, "y", e)) ||
	    (r = check_values(z, nx * ny, e)))
		return r;
	t->nx = nx;
	t->ny = ny;
	memcpy(t->x, x, (size_t)nx * sizeof x[0]);
	memcpy(t->y, y, (size_t)ny * sizeof y[0]);
	memcpy(t->z, z, (size_t)(nx * ny) * sizeof z[0]);
	return CORE_OK;
}

/* Segment i with x[i] <= v < x[i+1] and the fraction along it; clamped, so
 * f is in [0, 1]. n == 1 gives i = 0, f = 0.
 *
 * Inside the table i is the number of inner breakpoints x[1..n-2] at or below v (the
 * breakpoints increase strictly, so that count is the segment a bisection finds): the
 * comparisons are independent of each other, without the chain of dependent loads and
 * branches of a bisection, which at these sizes (<= CORE_LUT_MAX) costs more. */
static int segment(const double *x, int n, double v, double *f)
{
	if (n == 1 || !(v > x[0])) { /* NaN lands here too: f = 0 */
		*f = 0.0;
		return 0;
	}
	if (v >= x[n - 1]) {
		*f = 1.0;
		return n - 2;
	}
	int lo = 0;
	for (int i = 1; i < n - 1; i++)
		lo += x[i] <= v;
	*f = (v - x[lo]) / (x[lo + 1] - x[lo]);
	return lo;
}

double core_lut1_eval(const core_lut1 *t, double x)
{
	CORE_ASSERT(t && t->n >= 1);
	if (isnan(x))
		return NAN;
	double f;
	int i = segment(t->x, t->n, x, &f);
	if (f == 0.0)
		return t->y[i];
	if (f == 1.0)
		return t->y[i + 1];
	return t->y[i] + (t->y[i + 1] - t->y[i]) * f;
}

/* The bilinear blend at x on row segment (iy, fy). */
static double lut2_blend(const core_lut2 *t, double x, int iy, double fy)
{
	double fx;
	int ix = segment(t->x, t->nx, x, &fx);
	int nx = t->nx;
	int ix1 = t->nx > 1 ? ix + 1 : ix, iy1 = t->ny > 1 ? iy + 1 : iy;
	double z00 = t->z[iy * nx + ix], z10 = t->z[iy * nx + ix1];
	double z01 = t->z[iy1 * nx + ix], z11 = t->z[iy1 * nx + ix1];
	double a = fx == 0.0 ? z00 : fx == 1.0 ? z10 : z00 + (z10 - z00) * fx;
	double b = fx == 0.0 ? z01 : fx == 1.0 ? z11 : z01 + (z11 - z01) * fx;
	return fy == 0.0 ? a : fy == 1.0 ? b : a + (b - a) * fy;
}

double core_lut2_eval(const core_lut2 *t, double x, double y)
{
	CORE_ASSERT(t && t->nx >= 1 && t->ny >= 1);
	if (isnan(x) || isnan(y))
		return NAN;
	double fy;
	int iy = segment(t->y, t->ny, y, &fy);
	return lut2_blend(t, x, iy, fy);
}

void core_lut2_y_segment(const core_lut2 *t, double y, core_lut_seg *sy)
{
	CORE_ASSERT(t && t->nx >= 1 && t->ny >= 1);
	sy->is_nan = isnan(y);
	sy->i = segment(t->y, t->ny, y, &sy->f);
}

double core_lut2_eval_seg(const core_lut2 *t, double x, const core_lut_seg *sy)
{
	CORE_ASSERT(t && t->nx >= 1 && t->ny >= 1);
	if (isnan(x) || sy->is_nan)
		return NAN;
	return lut2_blend(t, x, sy->i, sy->f);
}

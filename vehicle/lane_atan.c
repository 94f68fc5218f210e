/*
 * The tyres' atan kernel (tire_math.h) in four lanes, for the multibody
 * read-back (mb_vehicle.c): after every step it takes eight angles from the
 * chassis and wheel states, four or eight at a time here. Lane for lane the
 * bits of veh_tire_k_atan (the same operations in the same order; the lanes are
 * plain GCC vectors, no contraction), and atan2's quadrants as mb_vehicle.c's
 * scalar k_atan2 takes them: atan(y / x), +-pi for x < 0, libm's atan2 on
 * the axis x = 0 and for NaN.
 */
#pragma GCC diagnostic ignored "-Wpsabi" /* static functions only: no ABI to keep */

#include "lane_atan.h"

#include "core.h"

#define TK_LANES  4
#define TK_SUFFIX _rb
#include "tire_lanes.h"
#include "tire_math.h"
#include "tire_lanes_end.h"

/* an AVX2 clone and a baseline one, picked at load time (as engine/mls_star.c) */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define LANE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LANE_CLONES
#endif

/* atan2 of four lanes: atan(y / x), +-pi for x < 0; the lanes on the axis
 * x = 0 and NaN are the caller's (libm's atan2) */
static inline __attribute__((always_inline)) tk_v4d atan2_lanes(tk_v4d vy, tk_v4d vx)
{
	tk_v4d a = tk_atan_rb(vy / vx);
	/* x < 0: +pi for y >= 0 (also y = -0), -pi below */
	tk_v4di neg = (tk_v4di)(vx < 0.0), up = (tk_v4di)(vy >= 0.0);
	const tk_v4d pp = {CORE_PI, CORE_PI, CORE_PI, CORE_PI};
	tk_v4d pi = (tk_v4d)(((tk_v4di)pp & up) | ((tk_v4di)-pp & ~up));
	return (tk_v4d)(((tk_v4di)(a + pi) & neg) | ((tk_v4di)a & ~neg));
}

/* x != 0 and not NaN in every lane */
static inline __attribute__((always_inline)) tk_v4di lanes_ok(tk_v4d vx)
{
	return (tk_v4di)(vx != 0.0) & (tk_v4di)(vx == vx); /* NaN: not ok */
}

static __attribute__((noinline, cold)) void axis_lanes(const double *y, const double *x,
                                                       double *out, int n)
{
	for (int l = 0; l < n; l++)
		if (!(x[l] > 0.0 || x[l] < 0.0))
			out[l] = atan2(y[l], x[l]); /* on the axis, and NaN */
}

LANE_CLONES void veh_k_atan2_4(const double y[4], const double x[4], double out[4])
{
	tk_v4d vy, vx;
	memcpy(&vy, y, sizeof vy);
	memcpy(&vx, x, sizeof vx);
	tk_v4d a = atan2_lanes(vy, vx);
	memcpy(out, &a, sizeof a);
	tk_v4di ok = lanes_ok(vx);
	if (__builtin_expect(!(ok[0] & ok[1] & ok[2] & ok[3]), 0))
		axis_lanes(y, x, out, 4);
}

LANE_CLONES void veh_k_atan2_8(const double y[8], const double x[8], double out[8])
{
	tk_v4d vy0, vx0, vy1, vx1;
	memcpy(&vy0, y, sizeof vy0);
	memcpy(&vx0, x, sizeof vx0);
	memcpy(&vy1, y + 4, sizeof vy1);
	memcpy(&vx1, x + 4, sizeof vx1);
	tk_v4d a0 = atan2_lanes(vy0, vx0), a1 = atan2_lanes(vy1, vx1);
	memcpy(out, &a0, sizeof a0);
	memcpy(out + 4, &a1, sizeof a1);
	tk_v4di ok = lanes_ok(vx0) & lanes_ok(vx1);
	if (__builtin_expect(!(ok[0] & ok[1] & ok[2] & ok[3]), 0))
		axis_lanes(y, x, out, 8);
}

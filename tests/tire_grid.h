/*
 * The tyre grid of test_tires' forces_match_reference_grid: tyre variants and inputs,
 * shared by the test and by the tool that wrote the reference values
 * (tests/tire_grid_ref.h, from the code before the tyre performance pass of 2026-12-13:
 * `tire_grid_gen > tests/tire_grid_ref.h`, built against that code).
 *
 * Each grid point runs three consecutive steps of veh_tire_forces() from a zero state
 * (so the relaxation states take part) and records fx, fy, mz, trail, residual torque and
 * the effective slips of the third step.
 */
#ifndef STEERLAB_TEST_TIRE_GRID_H
#define STEERLAB_TEST_TIRE_GRID_H

#include "tire.h"

#include <math.h>
#include <string.h>

enum {
	TIRE_GRID_DEFS = 6,
	TIRE_GRID_OUT = 8, /* fx, fy, fz, mz, trail, mzr, alpha', kappa' */
};

/* Variant k of the tyre: 0 MF default (relaxation, ellipse), 1 MF saturation 0.6 with
 * the low-speed damper, 2 MF weighting functions (RBX/RBY), 3 MF without relaxation,
 * saturation 0 (the linear limit), 4 linear with saturation, 5 linear plain. */
static inline veh_tire_def tire_grid_def(int k)
{
	veh_tire_def d = veh_tire_default_def();
	switch (k) {
	case 1:
		d.saturation = 0.6;
		d.mf.pdy3 = 2.0;
		d.mf.pvy4 = 0.1;
		d.mf.qdz8 = -0.3;
		d.mf.qdz9 = 0.05;
		d.mf.qez4 = 0.2;
		d.mf.qez5 = -0.5;
		break;
	case 2:
		d.combined = VEH_TIRE_COMBINED_MF;
		d.mf.rbx1 = 12.0;
		d.mf.rbx2 = 10.0;
		d.mf.rcx1 = 1.05;
		d.mf.rex1 = -0.2;
		d.mf.rhx1 = 0.002;
		d.mf.rby1 = 10.0;
		d.mf.rby2 = 8.0;
		d.mf.rby3 = 0.002;
		d.mf.rcy1 = 1.02;
		d.mf.rhy1 = 0.001;
		d.mf.rvy1 = 0.05;
		d.mf.rvy4 = 20.0;
		d.mf.rvy5 = 1.9;
		d.mf.rvy6 = 10.0;
		d.mf.ssz1 = 0.01;
		d.mf.ssz2 = 0.02;
		d.mf.ssz3 = 0.3;
		break;
	case 3:
		d.relaxation_length_m = 0.0;
		d.long_relaxation_length_m = 0.0;
		d.saturation = 0.0;
		break;
	case 4:
		d = veh_tire_linear_def(60000.0);
		d.saturation = 1.0;
		d.linear_trail_m = 0.03;
		d.trail_scale = 1.0;
		d.relaxation_length_m = 0.3;
		break;
	case 5:
		d = veh_tire_linear_def(16000.0);
		break;
	default:
		break;
	}
	return d;
}

/* Inputs: forward speed, lateral speed as a slip angle, wheel speed as a slip ratio, load
 * (by penetration or given), camber and road friction. */
static const double tire_grid_vx[] = {25.0, 3.0, 0.4, -6.0};
static const double tire_grid_alpha[] = {-0.5, -0.12, -0.02, 0.0, 0.004, 0.07, 0.3, 1.2};
static const double tire_grid_kappa[] = {-0.6, -0.05, 0.0, 0.01, 0.2};
static const double tire_grid_fz[] = {0.0, 900.0, 4200.0, 15000.0};
static const double tire_grid_gamma[] = {-0.06, 0.0, 0.035};
static const double tire_grid_mu[] = {1.0, 0.45};

#define TIRE_GRID_N(a) ((int)(sizeof(a) / sizeof(a)[0]))

static inline int tire_grid_points(void)
{
	return TIRE_GRID_DEFS * TIRE_GRID_N(tire_grid_vx) * TIRE_GRID_N(tire_grid_alpha) *
	       TIRE_GRID_N(tire_grid_kappa) * TIRE_GRID_N(tire_grid_fz) *
	       TIRE_GRID_N(tire_grid_gamma) * TIRE_GRID_N(tire_grid_mu);
}

/* Grid point i: the tyre variant (returned) and its input. */
static inline int tire_grid_input(int i, veh_tire_input *in)
{
	int r = i;
	int imu = r % TIRE_GRID_N(tire_grid_mu);
	r /= TIRE_GRID_N(tire_grid_mu);
	int ig = r % TIRE_GRID_N(tire_grid_gamma);
	r /= TIRE_GRID_N(tire_grid_gamma);
	int ifz = r % TIRE_GRID_N(tire_grid_fz);
	r /= TIRE_GRID_N(tire_grid_fz);
	int ik = r % TIRE_GRID_N(tire_grid_kappa);
	r /= TIRE_GRID_N(tire_grid_kappa);
	int ia = r % TIRE_GRID_N(tire_grid_alpha);
	r /= TIRE_GRID_N(tire_grid_alpha);
	int iv = r % TIRE_GRID_N(tire_grid_vx);
	r /= TIRE_GRID_N(tire_grid_vx);
	veh_tire_def d = tire_grid_def(r);
	memset(in, 0, sizeof *in);
	double vx = tire_grid_vx[iv];
	in->vx_m_s = vx;
	in->vy_m_s = fabs(vx) * tan(tire_grid_alpha[ia]);
	in->omega_rad_s = (vx + fabs(vx) * tire_grid_kappa[ik]) / (d.unloaded_radius_m - 0.005);
	in->use_penetration = (ifz & 1) == 0;
	in->fz_n = tire_grid_fz[ifz];
	in->penetration_m = tire_grid_fz[ifz] / d.vertical_stiffness_n_m;
	in->penetration_rate_m_s = 0.01 * (ifz - 1);
	in->camber_rad = tire_grid_gamma[ig];
	in->mu_scale = tire_grid_mu[imu];
	in->dt_s = 1e-3;
	return r;
}

/* Grid point i: the tyre variant (*def_k) and its outputs after three steps. Returns the
 * last step's result code. */
static inline int tire_grid_eval(int i, int *def_k, double out[TIRE_GRID_OUT])
{
	veh_tire_input in;
	*def_k = tire_grid_input(i, &in);
	veh_tire_def d = tire_grid_def(*def_k);
	veh_tire_state st;
	veh_tire_state_init(&st);
	veh_tire_output o;
	int rc = 0;
	for (int step = 0; step < 3; step++)
		rc = veh_tire_forces(&d, &st, &in, &o);
	out[0] = o.fx_n;
	out[1] = o.fy_n;
	out[2] = o.fz_n;
	out[3] = o.mz_nm;
	out[4] = o.pneumatic_trail_m;
	out[5] = o.residual_torque_nm;
	out[6] = o.slip_angle_eff_rad;
	out[7] = o.slip_ratio_eff;
	return rc;
}

/* Checksums of one output channel over a tyre variant's points: two weighted sums with
 * weights in [0.5, 1.5) (different per point and per sum) and the sum of magnitudes, the
 * scale of the tolerance. A change at one point of more than about 1e-12 of the channel's
 * summed magnitude shows in the weighted sums. */
static inline double tire_grid_weight(int i, int which)
{
	double x = (double)i * (which ? 0.7548776662466927 : 0.6180339887498949);
	return 0.5 + (x - floor(x));
}

static inline void tire_grid_checksums(double sums[TIRE_GRID_DEFS][TIRE_GRID_OUT][3], int *n_bad)
{
	memset(sums, 0, sizeof(double) * TIRE_GRID_DEFS * TIRE_GRID_OUT * 3);
	*n_bad = 0;
	int n = tire_grid_points();
	for (int i = 0; i < n; i++) {
		int k;
		double o[TIRE_GRID_OUT];
		int rc = tire_grid_eval(i, &k, o);
		for (int j = 0; j < TIRE_GRID_OUT; j++) {
			if (rc != 0 || !isfinite(o[j]))
				(*n_bad)++;
			sums[k][j][0] += tire_grid_weight(i, 0) * o[j];
			sums[k][j][1] += tire_grid_weight(i, 1) * o[j];
			sums[k][j][2] += fabs(o[j]);
		}
	}
}

#endif

/*
 * The linear tyre (seed 000 eq. 4) and the step every tyre model shares:
 * load, slips, relaxation, combined slip, aligning moment; and the contact
 * geometry of a wheel on the road.
 *
 * Step (veh_tire_forces), in order:
 *   1. load: Fz = k * penetration + c * rate (>= 0), or the caller's Fz;
 *      out of contact every force is 0 and the relaxation states reset;
 *   2. kinematic slips (ISO): alpha = atan(vy / V), kappa = (omega Re - vx) / V,
 *      V = max(|vx|, low_speed_floor_m_s), Re = R0 - penetration / 3;
 *   3. relaxation (first order, deflection form, Pacejka 2006 §7.2.2):
 *          dv/dt = vy - |vx| v / sigma_a,         tan alpha' = v / sigma_a
 *          du/dt = (omega Re - vx) - |vx| u / sigma_k,   kappa' = u / sigma_k
 *      integrated exactly over dt for constant inputs:
 *          v+ = v e^-a + vy dt (1 - e^-a) / a,   a = |vx| dt / sigma
 *      (-> vy dt as a -> 0: a spring at standstill, no division by vx);
 *      sigma = 0 skips it: alpha' = alpha exactly. Below 2 * floor a
 *      damper fades in (Pacejka's low-speed damping, §8.7 in spirit):
 *      tan alpha' = (v + w tau vy) / sigma, w = (1 + cos(pi |vx| / 2 floor))/2,
 *      tau = low_speed_damping_s, so at standstill the tread is a spring
 *      K/sigma with a damper K tau/sigma;
 *   4. combined slip by a normalised-slip friction ellipse: with
 *      psi_x = Kx kappa'/Fx_peak, psi_y = Ky alpha'/Fy_peak, psi = |psi|,
 *          Fx = Fx0(kappa' psi/|psi_x|) |psi_x| / psi,
 *          Fy = Fy0(alpha' psi/|psi_y|) |psi_y| / psi,
 *      so the force follows the normalised slip direction, keeps the pure
 *      stiffnesses at small slip, equals pure slip when the other slip is 0,
 *      and (Fx/Fx_peak)^2 + (Fy/Fy_peak)^2 <= 1 (guarded). The equivalent
 *      slip alpha' psi/|psi_y| is Pacejka's alpha_eq (eq. 4.E78) when the
 *      peaks are equal; Mz takes the trail and residual torque at it;
 *      With an MF file that has RBX1 and RBY1 (def->combined =
 *      VEH_TIRE_COMBINED_MF) the MF 5.2 weighting functions G_x_alpha,
 *      G_y_kappa and SVyk are used instead (tire_mf.c), with
 *      Mz = -t(alpha_eq) (Fy - SVyk) + Mzr(alpha_eq) + s Fx;
 *   5. Mz = -t Fy + Mzr.
 *
 * Linear pure slip (seed 000 eq. 4, ISO sign): Fy = -K alpha, Fx = C kappa,
 * Mz = -t Fy with a constant trail. With the saturation effect s > 0 the
 * force is limited smoothly: Fy = -F tanh(K alpha / F), F = mu Fz / s, which
 * keeps K at alpha = 0 and tends to -K alpha as s -> 0 (s = 0 is exact).
 */
#include "tire_model.h"

#include <math.h>
#include <string.h>

/* ---- linear model ---- */

void tire_curves_linear(tire_curves *c, const veh_tire_def *def, double fz_n, double mu_scale)
{
	memset(c, 0, sizeof *c);
	c->def = def;
	c->fz_n = fz_n;
	c->mu_scale = mu_scale;
	c->s = def->saturation;
	c->ky_n_rad = def->cornering_stiffness_n_rad;
	c->kx_n = def->longitudinal_stiffness_n;
	c->sigma_scale = 1.0;
	if (c->s > 0.0) {
		double peak = def->linear_mu * mu_scale * fz_n / c->s;
		c->fy_peak_n = peak;
		c->fx_peak_n = peak;
	} else {
		c->fy_peak_n = INFINITY;
		c->fx_peak_n = INFINITY;
	}
}

static double linear_sat(double k, double slip, double peak, double s)
{
	if (s == 0.0)
		return k * slip; /* seed 000 eq. 4 */
	if (!(peak > 0.0))
		return 0.0;
	return peak * tanh(k * slip / peak);
}

static double linear_fy(const tire_curves *c, double alpha_rad)
{
	return -linear_sat(c->ky_n_rad, alpha_rad, c->fy_peak_n, c->s); /* ISO: Fy = -K alpha */
}

static double linear_fx(const tire_curves *c, double kappa)
{
	return linear_sat(c->kx_n, kappa, c->fx_peak_n, c->s);
}

static double linear_mz(const tire_curves *c, double fy_n, double *trail_m, double *mzr_nm)
{
	const veh_tire_def *def = c->def;
	*mzr_nm = 0.0;
	if (def->trail_scale == 0.0) {
		*trail_m = 0.0;
		return 0.0;
	}
	*trail_m = def->linear_trail_m * def->trail_scale;
	return -*trail_m * fy_n;
}

/* ---- the shared step ---- */

void veh_tire_state_init(veh_tire_state *s)
{
	s->lat_deflection_m = 0.0;
	s->long_deflection_m = 0.0;
}

static double pure_fy(const tire_curves *c, double a)
{
	return c->def->model == VEH_TIRE_MF ? tire_curves_fy(c, a) : linear_fy(c, a);
}

static double pure_fx(const tire_curves *c, double k)
{
	return c->def->model == VEH_TIRE_MF ? tire_curves_fx(c, k) : linear_fx(c, k);
}

static double pure_mz(const tire_curves *c, double a, double fy, double *t, double *mzr)
{
	if (c->def->model == VEH_TIRE_MF)
		return tire_curves_mz(c, a, fy, t, mzr);
	return linear_mz(c, fy, t, mzr);
}

/* One exact step of dq/dt = w - |vx| q / sigma; returns q(t + dt). */
static double relax_step(double q, double w, double vx_abs, double sigma, double dt)
{
	double a = vx_abs * dt / sigma;
	if (a < 1e-12)
		return q + w * dt; /* (1 - e^-a)/a = 1 to double precision */
	double em1 = expm1(-a);    /* e^-a - 1, accurate for small a */
	return q * (1.0 + em1) + w * dt * (-em1 / a);
}

int veh_tire_forces(const veh_tire_def *def, veh_tire_state *st, const veh_tire_input *in,
                    veh_tire_output *out)
{
	memset(out, 0, sizeof *out);
	if (CORE_NEVER(!isfinite(in->vx_m_s) || !isfinite(in->vy_m_s) ||
	               !isfinite(in->omega_rad_s) || !isfinite(in->camber_rad) ||
	               !isfinite(in->mu_scale) || !isfinite(in->dt_s) ||
	               (in->use_penetration ? !isfinite(in->penetration_m) ||
	                                              !isfinite(in->penetration_rate_m_s)
	                                    : !isfinite(in->fz_n)) ||
	               !isfinite(st->lat_deflection_m) || !isfinite(st->long_deflection_m)))
		return CORE_ENUM;

	/* 1. load */
	double pen, fz;
	if (in->use_penetration) {
		pen = in->penetration_m;
		fz = pen > 0.0 ? def->vertical_stiffness_n_m * pen +
		                         def->vertical_damping_n_s_m * in->penetration_rate_m_s
		               : 0.0;
	} else {
		fz = in->fz_n;
		pen = fz > 0.0 ? fz / def->vertical_stiffness_n_m : 0.0;
	}
	if (fz < 0.0)
		fz = 0.0;
	double mu = in->mu_scale > 0.0 ? in->mu_scale : 0.0;
	double dt = in->dt_s > 0.0 ? in->dt_s : 0.0;

	/* 2. kinematic slips */
	double re = def->unloaded_radius_m - (pen > 0.0 ? pen : 0.0) / 3.0;
	double vx_abs = fabs(in->vx_m_s);
	double vden = vx_abs > def->low_speed_floor_m_s ? vx_abs : def->low_speed_floor_m_s;
	double vsx = in->omega_rad_s * re - in->vx_m_s; /* = -(ISO slip velocity) */
	out->slip_angle_rad = atan(in->vy_m_s / vden);
	out->slip_ratio = vsx / vden;
	out->effective_radius_m = re;
	out->fz_n = fz;

	if (fz == 0.0) {
		veh_tire_state_init(st); /* airborne: the tread relaxes at once */
		out->slip_angle_eff_rad = out->slip_angle_rad;
		out->slip_ratio_eff = out->slip_ratio;
		return CORE_OK;
	}

	/* the model's values at this load, camber and friction */
	tire_curves c;
	if (def->model == VEH_TIRE_MF)
		tire_curves_mf(&c, def, fz, in->camber_rad, mu);
	else
		tire_curves_linear(&c, def, fz, mu);

	/* 3. relaxation. Below 2 * floor the tread also gets a damper that fades
	 * out with speed (tau * slip velocity added to the deflection), so a
	 * tyre at standstill is a damped spring, not an undamped one. */
	double alpha = out->slip_angle_rad, kappa = out->slip_ratio;
	double v_fade = 2.0 * def->low_speed_floor_m_s;
	double wd = 0.0;
	if (def->low_speed_damping_s > 0.0 && vx_abs < v_fade)
		wd = def->low_speed_damping_s * 0.5 * (1.0 + cos(CORE_PI * vx_abs / v_fade));
	if (def->relaxation_length_m > 0.0) {
		double sig = def->relaxation_length_m * c.sigma_scale;
		st->lat_deflection_m =
		        relax_step(st->lat_deflection_m, in->vy_m_s, vx_abs, sig, dt);
		alpha = atan((st->lat_deflection_m + wd * in->vy_m_s) / sig);
	}
	if (def->long_relaxation_length_m > 0.0) {
		double sig = def->long_relaxation_length_m;
		st->long_deflection_m = relax_step(st->long_deflection_m, vsx, vx_abs, sig, dt);
		kappa = (st->long_deflection_m + wd * vsx) / sig;
	}
	out->slip_angle_eff_rad = alpha;
	out->slip_ratio_eff = kappa;

	/* 4. combined slip */
	double fx, fy, a_eq = alpha, fy_mz, fx_arm = 0.0;
	double px =
	        (c.fx_peak_n > 0.0 && isfinite(c.fx_peak_n)) ? c.kx_n * kappa / c.fx_peak_n : 0.0;
	double py = (c.fy_peak_n > 0.0 && isfinite(c.fy_peak_n)) ? c.ky_n_rad * alpha / c.fy_peak_n
	                                                         : 0.0;
	if (px == 0.0 || py == 0.0 || c.s == 0.0) {
		fx = pure_fx(&c, kappa);
		fy = pure_fy(&c, alpha);
		fy_mz = fy;
	} else if (def->model == VEH_TIRE_MF && def->combined == VEH_TIRE_COMBINED_MF) {
		/* MF weighting functions (Pacejka 2006 eqs. 4.E50-4.E67) */
		double svyk;
		tire_curves_mf_combined(&c, alpha, kappa, pure_fx(&c, kappa), pure_fy(&c, alpha),
		                        &fx, &fy, &svyk);
		fy_mz = fy - svyk; /* eq. 4.E74: Mz acts with Fy - SVyk */
		/* equivalent slip for t and Mzr (eq. 4.E77-4.E78, shifts left out) */
		double r = c.kx_n / c.ky_n_rad * kappa;
		a_eq = copysign(sqrt(alpha * alpha + r * r), alpha);
		if (fabs(a_eq) > 0.5 * CORE_PI)
			a_eq = copysign(0.5 * CORE_PI, alpha);
		fx_arm = tire_curves_mf_fx_arm(&c, fy);
	} else {
		double p = hypot(px, py);
		double wx = fabs(px) / p, wy = fabs(py) / p;
		/* alpha psi/|psi_y| written so it cannot overflow; |alpha_eq| <= 90 deg */
		a_eq = copysign(p * (c.fy_peak_n / c.ky_n_rad), alpha);
		if (fabs(a_eq) > 0.5 * CORE_PI)
			a_eq = copysign(0.5 * CORE_PI, alpha);
		double k_eq = copysign(p * (c.fx_peak_n / c.kx_n), kappa);
		fx = pure_fx(&c, k_eq) * wx;
		fy = pure_fy(&c, a_eq) * wy;
		/* guard: shifts can lift a pure curve above its peak. The product form (no
		 * division, a 1e-9 margin far above its rounding) clears the usual case
		 * without forming r, which decides only beyond it. */
		double qx = fx * c.fy_peak_n, qy = fy * c.fx_peak_n, pp = c.fx_peak_n * c.fy_peak_n;
		double r = qx * qx + qy * qy < (1.0 - 1e-9) * (pp * pp)
		                   ? 0.0
		                   : (fx / c.fx_peak_n) * (fx / c.fx_peak_n) +
		                             (fy / c.fy_peak_n) * (fy / c.fy_peak_n);
		if (r > 1.0) {
			double k = 1.0 / sqrt(r);
			fx *= k;
			fy *= k;
		}
		fy_mz = fy;
	}

	/* 5. aligning moment */
	double t = 0.0, mzr = 0.0;
	double mz = pure_mz(&c, a_eq, fy_mz, &t, &mzr);
	if (fx_arm != 0.0)
		mz += fx_arm * fx; /* eq. 4.E76: + s Fx */

	if (CORE_NEVER(!isfinite(fx) || !isfinite(fy) || !isfinite(mz))) {
		memset(out, 0, sizeof *out);
		veh_tire_state_init(st);
		return CORE_ENUM;
	}
	out->fx_n = fx;
	out->fy_n = fy;
	out->mz_nm = mz;
	out->pneumatic_trail_m = t;
	out->residual_torque_nm = mzr;
	return CORE_OK;
}

/* ---- contact geometry ---- */

static double dot3(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double o[3])
{
	o[0] = a[1] * b[2] - a[2] * b[1];
	o[1] = a[2] * b[0] - a[0] * b[2];
	o[2] = a[0] * b[1] - a[1] * b[0];
}

static void unit3(double v[3])
{
	double n = sqrt(dot3(v, v));
	if (n > 0.0) {
		v[0] /= n;
		v[1] /= n;
		v[2] /= n;
	}
}

void veh_tire_contact_compute(const veh_road_point *rp, double x_m, double y_m, const double c[3],
                              const double a[3], double r0_m, veh_tire_contact *out)
{
	const double *n = rp->normal;
	for (int i = 0; i < 3; i++)
		out->normal[i] = n[i];
	/* heading: axle x normal (a points left, n up -> x forward) */
	cross3(a, n, out->x_dir);
	unit3(out->x_dir);
	cross3(n, out->x_dir, out->y_dir);
	/* distance of the centre above the road plane through (x, y, height) */
	double p0[3] = {x_m, y_m, rp->height_m};
	double d[3] = {c[0] - p0[0], c[1] - p0[1], c[2] - p0[2]};
	double h = dot3(d, n);
	double an = dot3(a, n);
	if (an > 1.0)
		an = 1.0;
	if (an < -1.0)
		an = -1.0;
	out->camber_rad = asin(an);
	/* lowest point of the disc: from c along -(n - (n.a) a)/|..|; its depth
	 * below the plane is r0 * cos(camber) - h */
	double cg = sqrt(1.0 - an * an);
	out->penetration_m = r0_m * cg - h;
	for (int i = 0; i < 3; i++)
		out->point[i] = c[i] - h * n[i];
	out->mu = rp->mu;
}

void veh_tire_output_world(const veh_tire_contact *c, const veh_tire_output *o, double f[3],
                           double m[3])
{
	for (int i = 0; i < 3; i++) {
		f[i] = o->fx_n * c->x_dir[i] + o->fy_n * c->y_dir[i] + o->fz_n * c->normal[i];
		m[i] = o->mz_nm * c->normal[i];
	}
}

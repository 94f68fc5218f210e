/*
 * Hydraulic power steering, seed 002 eqs. 6.1-6.4.
 *
 *     Isw thetä_sw = (Td + Tm) - Bsc (thetȧ_sw - thetȧ_sp) - Ksc (theta_sw - theta_sp) -
 * Tfr,sc   6.1 thetȧ_sp     = thetȧ_sw + [-Ksc (theta_sp - theta_sw) - Kt theta_t] / Bsc 6.2
 *     theta_t      = theta_sp - y_r / r_p
 *     mr ÿ_r       = Kt theta_t / r_p - Ffr,r - Br ẏ_r + 2 KL/rL (delta_F - y_r/rL) + Fboost    6.3
 *     Iw deltä_F   = -KL (delta_F - y_r/rL) - Tfr,kp - Bkp deltȧ_F + Tfb / 2                   6.4
 *
 * The steering wheel and column (Isw = Jsw + Jsc: the seed's lumped inertia) drive the valve
 * spool through Ksc, Bsc; the massless spool (eq. 6.2) twists the torsion bar Kt (here with the
 * valve's end stop, torsion_bar.c) against the pinion; the valve's boost is a table of the
 * torsion-bar twist (assist.boost_n), scaled by assist.gain; the rack carries friction with
 * load dependence (lugre.c) and, with kingpin feedback, the two linkages to the road-wheel DOF
 * (kingpin.c, which also explains the Tfb sign). With rack-force feedback the vehicle's tie
 * rods replace the linkage term of eq. 6.3. (Td + Tm) is the torque at the rim: the driver's,
 * or on a rig the driver's plus the motor's; the caller passes it as driver_torque_nm.
 *
 * The wheel drives Ksc, Bsc through the intermediate shaft's Cardan joints: theta_sw and its
 * rate enter eqs. 6.1-6.2 as f(theta_sw), f' thetȧ_sw, and the column torque comes back times
 * f' (steer_private.h; not in seed 002; eps = 0 gives eqs. 6.1-6.2 exactly).
 *
 * Eq. 6.3 as extracted reads "Kt rp theta_t" and "2 KL rL (delta_F - yr rL)": the fractions
 * lost their bars; dimensionally a torque over the pinion radius and a kingpin torque over
 * the steering arm are forces, which is what is used.
 */
#include "steer_private.h"

#include <math.h>

void steer_hps_derive(steer_system *s)
{
	const steer_def *d = &s->def;
	double isw = d->column.inertia_kg_m2;
	if (!STEER_OFF(s, STEER_FX_WHEEL_INERTIA))
		isw = d->steering_wheel.inertia_kg_m2 + isw;
	s->j[0] = isw;
	s->j[1] = 0.0;
	s->j[2] = d->rack.mass_kg;
	s->k1 = d->column.stiffness_nm_rad;
	s->d1 = d->column.damping_nm_s_rad;
	steer_cardan_derive(s);
}

int steer_hps_step(steer_system *s, const steer_input *in, steer_output *out)
{
	const steer_def *d = &s->def;
	const double dt = d->dt_s, rp = d->rack.gain_m_rad;
	const double ksc = s->k1, bsc = s->d1;
	double th = s->q[0], sp = s->q[1], y = s->q[2];
	double w = s->qd[0], yd = s->qd[2];
	const int angle = in->mode == STEER_DRIVE_ANGLE;
	if (angle) {
		th = in->sw_angle_rad;
		w = in->sw_rate_rad_s;
	}

	steer_wheel_step ws = {0.0, 0.0, 0.0};
	double f_rack;
	if (in->feedback == STEER_FEEDBACK_KINGPIN) {
		steer_wheel_forces(s, y, in, &ws);
		f_rack = ws.rack_force_n;
	} else {
		s->delta_valid = 0;
		f_rack = in->rack_force_n;
	}

	const double twist = sp - y / rp;
	const double tt =
	        steer_torsion_bar_torque(d, !STEER_OFF(s, STEER_FX_TORSION_BAR_STOP), twist);
	/* Ksc, Bsc act behind the Cardan joints, which pass f' (tcol) back (steer_private.h) */
	const int cardan = s->cardan_amp != 0.0;
	double thc = th, wc = w, gear = 1.0;
	if (cardan) {
		thc = steer_cardan_angle(s, th, &gear);
		wc = gear * w;
	}
	const double spd = wc + (-ksc * (sp - thc) - tt) / bsc; /* seed 002 eq. 6.2 */
	double tcol = bsc * (wc - spd) + ksc * (thc - sp);
	if (cardan)
		tcol *= gear;
	double tf = 0.0;
	if (!STEER_OFF(s, STEER_FX_COLUMN_FRICTION))
		tf = steer_lugre_step(&s->fr_col, w, 0.0, dt);
	double a1, rim;
	if (angle) {
		a1 = (w - s->prev_sw_rate_rad_s) / dt;
		rim = s->j[0] * a1 + tcol + tf;
	} else {
		rim = in->driver_torque_nm;
		a1 = (rim - tcol - tf) / s->j[0]; /* seed 002 eq. 6.1 */
	}

	double boost = 0.0;
	if (!STEER_OFF(s, STEER_FX_POWER_ASSIST))
		/* "+ 0.0" turns a -0 into +0, so that a neutral gain is bit-identical to no term */
		boost = d->assist.gain * core_lut1_eval(&d->assist.boost_n, twist) + 0.0;
	double fsum = tt / rp + f_rack + boost; /* seed 002 eq. 6.3 */
	if (!STEER_OFF(s, STEER_FX_RACK_FRICTION))
		fsum -= steer_lugre_step(&s->fr_rack, yd, f_rack, dt);
	if (!STEER_OFF(s, STEER_FX_RACK_DAMPING))
		fsum -= d->rack.damping_n_s_m * yd;
	const double ya = fsum / s->j[2];

	if (!angle) {
		w += a1 * dt;
		th += w * dt;
	}
	sp += spd * dt;
	yd += ya * dt;
	y += yd * dt;
	double dr = s->delta_rate_rad_s, de = s->delta_rad;
	if (in->feedback == STEER_FEEDBACK_KINGPIN) {
		dr += ws.delta_acc * dt;
		de += dr * dt;
	} else {
		de = y / d->kingpin.arm_m;
		dr = yd / d->kingpin.arm_m;
	}
	if (CORE_NEVER(!isfinite(th) || !isfinite(w) || !isfinite(sp) || !isfinite(y) ||
	               !isfinite(yd) || !isfinite(de) || !isfinite(dr) || !isfinite(rim)))
		return CORE_ENUM;
	s->q[0] = th;
	s->q[1] = sp;
	s->q[2] = y;
	s->qd[0] = w;
	s->qd[1] = spd;
	s->qd[2] = yd;
	s->delta_rad = de;
	s->delta_rate_rad_s = dr;
	s->prev_sw_rate_rad_s = w;

	out->sw_angle_rad = th;
	out->sw_rate_rad_s = w;
	out->sw_torque_nm = rim;
	out->rack_pos_m = y;
	out->rack_vel_m_s = yd;
	out->road_wheel_angle_rad = de;
	out->assist_torque_nm = boost * rp;
	out->tas_torque_nm = tt;
	out->kingpin_torque_nm = ws.kingpin_nm;
	out->column_twist_rad = twist;
	out->rack_force_n = f_rack;
	return CORE_OK;
}

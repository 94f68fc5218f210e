/*
 * The 3-DOF EPS steering of seed 001 (eqs. 3-13).
 *
 *     J thetä + D thetȧ + K theta = F                                  seed 001 eq. 3
 *
 * DOF 1: steering wheel + half the column (+ the added sensor), DOF 2: the other half of the
 * column + torsion bar input, DOF 3: pinion, with the rack, tie rods and EPS motor referred
 * to the pinion angle (rack travel y = tau theta3). The matrices of eq. 4 form a chain
 * ground-free at DOF 1, spring/damper 1-2 (K1, D1), 2-3 (K2, D2), and 3-ground (D3, K3 = 0):
 *
 *     J1 thetä1 = Tsw - T12 - Tf1
 *     J2 thetä2 = T12 - T23 - Tf2
 *     J3 thetä3 = T23 - D3 thetȧ3 + Teps + tau F_rack - tau F_f,rack      (eq. 5)
 *     T12 = K1 (theta1 - theta2) + D1 (thetȧ1 - thetȧ2)
 *     T23 = Ttb(theta2 - theta3) + D2 (thetȧ2 - thetȧ3)    (bilinear torsion bar)
 *
 * Stock (eqs. 6-8): J1 = Jsw + Jsc/2, J2 = Jsc/2 + Jtb,
 *     J3 = Jpn + (mrack + mtierod) tau^2 + Jbldc (2 pi tau tau_p / h)^2,
 *     D1 = Dsc, D2 = Dtb, D3 = Drack, K1 = ksc, K2 = ktb, K3 = 0.
 * Added sensor (eqs. 9-11): J1 += Jtbn, K1 = ksc ktbn / (ksc + ktbn), D1 = Dsc Dtbn/(Dsc + Dtbn),
 * written here with compliances, K1 = ksc / (1 + ksc c), so c = 0 gives ksc exactly.
 *
 * Corrections to the extracted text, from the physics:
 *   - eq. 4's middle diagonal reads "D2 + D3" / "K2 + K3"; a chain has D1 + D2, K1 + K2 there
 *     (the minus signs of the off-diagonals were also lost);
 *   - eq. 6's motor term reads "Jbldc (2 pi h tau_p)^2"; the motor turns 2 pi tau tau_p / h
 *     radians per pinion radian (ball-screw lead h, belt ratio tau_p), so that is the factor;
 *   - Drack is a rack damping (N s/m) in the files; at the pinion D3 = Drack tau^2;
 *   - eq. 13 reads T_TAS = (theta1 - theta2) ktbn; theta1 - theta2 spans the column and the
 *     sensor in series (K1), and the torque through the series pair is K1 (theta1 - theta2),
 *     which is what the sensor reads; that is used.
 *
 * Column: K1, D1 act behind the intermediate shaft's Cardan joints, T12 = K1 (f(theta1) - theta2)
 * + D1 (f' thetȧ1 - thetȧ2), and DOF 1 feels f'(theta1) T12 (steer_private.h; not in seed 001;
 * eps = 0 gives the plain chain exactly).
 * Friction: LuGre at every DOF (seed 001 §2.1, eqs. 1-2), the rack's with load dependence.
 * Integration: semi-implicit (symplectic) Euler at dt_s; LuGre bristles implicit (lugre.c).
 * Angle drive: DOF 1 follows the imposed angle and rate; the rim torque is what imposes it,
 * J1 (rate change)/dt + T12 + Tf1.
 */
#include "steer_private.h"

#include <math.h>

void steer_eps_derive(steer_system *s)
{
	const steer_def *d = &s->def;
	const double tau = d->rack.gain_m_rad;
	const int added =
	        d->layout == STEER_LAYOUT_ADDED_SENSOR && !STEER_OFF(s, STEER_FX_SENSOR_COMPLIANCE);
	double j1 = d->column.inertia_kg_m2 / 2.0; /* seed 001 eq. 6 / eq. 9 */
	if (!STEER_OFF(s, STEER_FX_WHEEL_INERTIA))
		j1 = d->steering_wheel.inertia_kg_m2 + j1;
	if (added)
		j1 = j1 + d->sensor.inertia_kg_m2;
	s->j[0] = j1;
	s->j[1] = d->column.inertia_kg_m2 / 2.0 + d->torsion_bar.inertia_kg_m2;
	double n_motor = 2.0 * CORE_PI * tau * d->motor.belt_ratio / d->motor.ball_screw_lead_m;
	s->j[2] = d->rack.pinion_inertia_kg_m2 +
	          (d->rack.mass_kg + d->rack.tie_rod_mass_kg) * tau * tau +
	          d->motor.inertia_kg_m2 * n_motor * n_motor; /* seed 001 eq. 6, corrected */
	double d1 = STEER_OFF(s, STEER_FX_COLUMN_DAMPING) ? 0.0 : d->column.damping_nm_s_rad;
	double k1 = d->column.stiffness_nm_rad; /* seed 001 eq. 8 */
	if (added) {
		k1 = k1 / (1.0 + k1 * d->sensor.compliance_rad_nm); /* seed 001 eq. 11 */
		d1 = d1 / (1.0 + d1 * d->sensor.mobility_rad_nm_s); /* seed 001 eq. 10 */
	}
	s->k1 = k1;
	s->d1 = d1;
	/* the assist compensator's constants (eps_control.c) */
	const double lag = d->assist.lag_s, dt = d->dt_s;
	s->comp_a = lag / (lag + dt);
	s->comp_b = 1.0 / (lag + dt);
	s->comp_c = STEER_OFF(s, STEER_FX_ASSIST_COMPENSATOR) ? 0.0 : d->assist.lead_s - lag;
	steer_cardan_derive(s);
}

/* The sub-step (after steer_prepare; the terms in s->fast.on, steer_private.h). Nothing
 * is written to s before the new state is known finite. */
int steer_eps_step(steer_system *s, const steer_input *in, steer_output *out)
{
	const steer_def *d = &s->def;
	steer_fast *f = &s->fast;
	const unsigned on = f->on;
	const double dt = d->dt_s, tau = d->rack.gain_m_rad;
	double th1 = s->q[0], th2 = s->q[1], th3 = s->q[2];
	double w1 = s->qd[0], w2 = s->qd[1], w3 = s->qd[2];
	const int angle = f->mode == STEER_DRIVE_ANGLE;
	if (angle) {
		th1 = in->sw_angle_rad;
		w1 = in->sw_rate_rad_s;
	}
	const double y = tau * th3, yd = tau * w3;

	/* road feedback */
	steer_wheel_step ws;
	const int kingpin = f->feedback == STEER_FEEDBACK_KINGPIN;
	const double f_rack = steer_road_feedback(s, in, y, &ws);

	/* elastic and viscous couplings, eq. 4; K1, D1 act behind the intermediate shaft's
	 * Cardan joints, which pass f' (t12) back to DOF 1 (steer_private.h) */
	const double twist = th2 - th3;
	const int cardan = s->cardan_amp != 0.0;
	double th1c = th1, w1c = w1, gear = 1.0;
	if (cardan) {
		th1c = steer_cardan_angle(s, th1, &gear);
		w1c = gear * w1;
	}
	const double t12 = s->k1 * (th1c - th2) + s->d1 * (w1c - w2);
	const double t12w = cardan ? gear * t12 : t12; /* at the steering wheel */
	double t23 = steer_torsion_bar_fast(d, on & STEER_ON_STOP, twist);
	if (on & STEER_ON_TB_DAMP)
		t23 += f->c_tb * (w2 - w3);

	/* friction at each DOF, eqs. 1-2 */
	double tf1 = 0.0, tf2 = 0.0, tf3 = 0.0;
	double z1 = s->fr_col.z, z2 = s->fr_tb.z, z3 = s->fr_rack.z;
	if (on & STEER_ON_COL_FR) {
		const steer_lugre_out o = steer_lugre_fast(&s->fr_col, z1, w1, dt);
		tf1 = o.f;
		z1 = o.z;
	}
	if (on & STEER_ON_TB_FR) {
		const steer_lugre_out o = steer_lugre_fast(&s->fr_tb, z2, w2, dt);
		tf2 = o.f;
		z2 = o.z;
	}
	if (on & STEER_ON_RACK_FR) {
		const steer_lugre_out o = steer_lugre_fast_load(&s->fr_rack, z3, yd, f_rack, dt);
		tf3 = tau * o.f;
		z3 = o.z;
	}

	/* the torque-and-angle sensor, eqs. 12-13, and the EPS, eq. 14 */
	double theta_s, rate_s, tas;
	const double tbar = d->torsion_bar.stiffness_nm_rad * twist;
	if (on & STEER_ON_ADDED_SENSOR) {
		theta_s = th1;
		rate_s = w1;
		tas = s->k1 * (th1c - th2); /* eq. 13, corrected (see top) */
		if (cardan)
			tas *= gear; /* the sensor sits above the joints */
	} else {
		theta_s = th2;
		rate_s = w2;
		tas = tbar; /* eq. 12 */
	}
	steer_eps_ctl_state cs;
	const double teps = steer_eps_control(s, theta_s, rate_s, tas, tbar, &cs);

	double t3 = t23 + teps + tau * f_rack - tf3; /* eq. 5, row 3 */
	if (on & STEER_ON_RACK_DAMP)
		t3 -= f->c_rack * w3;
	const double a2 = (t12 - t23 - tf2) * f->inv_j1;
	const double a3 = t3 * f->inv_j2;
	double a1, rim;
	if (angle) {
		a1 = (w1 - s->prev_sw_rate_rad_s) * f->inv_dt;
		rim = s->j[0] * a1 + t12w + tf1;
	} else {
		rim = in->driver_torque_nm;
		a1 = (rim - t12w - tf1) * f->inv_j0;
	}

	/* semi-implicit Euler */
	if (!angle)
		w1 += a1 * dt;
	w2 += a2 * dt;
	w3 += a3 * dt;
	if (!angle)
		th1 += w1 * dt;
	th2 += w2 * dt;
	th3 += w3 * dt;
	double dr, de;
	if (kingpin) {
		dr = ws.rate_rad_s + ws.delta_acc * dt;
		de = ws.delta_rad + dr * dt;
	} else {
		de = tau * th3 * f->inv_arm;
		dr = tau * w3 * f->inv_arm;
	}
	if (CORE_NEVER(!steer_all_finite10(th1, th2, th3, w1, w2, w3, de, dr, rim, teps)))
		return CORE_ENUM;
	s->q[0] = th1;
	s->q[1] = th2;
	s->q[2] = th3;
	s->qd[0] = w1;
	s->qd[1] = w2;
	s->qd[2] = w3;
	s->delta_rad = de;
	s->delta_rate_rad_s = dr;
	s->delta_valid = kingpin; /* rack-force feedback: the wheel DOF follows the rack */
	if (kingpin)
		s->fr_kp.z = ws.z_kp;
	s->prev_sw_rate_rad_s = w1;
	s->fr_col.z = z1;
	s->fr_tb.z = z2;
	s->fr_rack.z = z3;
	s->fr_comp.z = cs.z_comp;
	s->comp_tas_prev_nm = cs.comp_tas_prev_nm;
	s->comp_rate_nm_s = cs.comp_rate_nm_s;

	out->sw_angle_rad = th1;
	out->sw_rate_rad_s = w1;
	out->sw_torque_nm = rim;
	out->rack_pos_m = tau * th3;
	out->rack_vel_m_s = tau * w3;
	out->road_wheel_angle_rad = de;
	out->assist_torque_nm = teps;
	out->tas_torque_nm = tas;
	out->kingpin_torque_nm = ws.kingpin_nm;
	out->column_twist_rad = twist;
	out->rack_force_n = f_rack;
	return CORE_OK;
}

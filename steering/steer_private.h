/* steering internals shared between the model files (not part of the API). */
#ifndef STEERLAB_STEER_PRIVATE_H
#define STEERLAB_STEER_PRIVATE_H

#include "steering.h"

#include <math.h>

#define STEER_OFF(s, fx) (((s)->term_off >> (fx)) & 1u)

/*
 * The intermediate shaft's Cardan joints (effect cardan_joints).
 *
 * The column reaches the pinion through an intermediate shaft with a Cardan (Hooke's)
 * joint at each end. A single joint bent by beta turns its output by the standard
 * Hooke's-joint relation (e.g. Shigley & Uicker, Theory of Machines and Mechanisms, the
 * universal joint; the same relation is behind the joint-angle and phasing rules for
 * steering intermediate shafts):
 *
 *     tan theta2 = tan theta1 / cos beta,
 *     dtheta2/dtheta1 = cos beta / (1 - sin^2 beta cos^2 theta1)
 *                     = 1 + (beta^2 / 2) cos 2 theta1 + O(beta^4),
 *
 * (expand cos beta = 1 - beta^2/2 and 1/(1 - x) = 1 + x to order beta^2): the ratio
 * fluctuates at twice the shaft angle with the amplitude eps = beta^2/2. With two joints
 * the fluctuations add as phasors of 2 theta, eps e^(2i phi0) = (beta1^2 e^(2i phi1) -
 * beta2^2 e^(2i phi2)) / 2 to this order: equal bend angles with correctly phased yokes
 * cancel (the constant-velocity arrangement, eps = 0); unequal angles or a phasing error
 * leave a fluctuation eps at a phase phi0 (0.02-0.05 on production columns). Integrated,
 * with the wheel centred when the pinion is (f(0) = 0):
 *
 *     f(theta)  = theta + (eps/2) (sin 2(theta - phi0) + sin 2 phi0)     the shaft's output
 *     f'(theta) = 1 + eps cos 2(theta - phi0)                             the local ratio
 *
 * The column spring and damper (K1, D1 of seed 001 eq. 4; Ksc, Bsc of seed 002 eqs.
 * 6.1-6.2) act across f(theta_wheel) - theta_pinion-side, and a joint without friction
 * passes power through, T_in w_in = T_out w_out, so the torque at the wheel side is
 * f'(theta) times the torque in the column. eps enters linearly (both f - theta and
 * f' - 1 are proportional to it), so the analysis' finite-difference signature at eps = 0 is
 * not zero. eps = 0, or the term switched off, leaves cardan_amp = 0 and the step takes the
 * plain branch: the same bits as a model without joints.
 */
static inline void steer_cardan_derive(steer_system *s)
{
	const steer_def *d = &s->def;
	s->cardan_amp = STEER_OFF(s, STEER_FX_CARDAN) ? 0.0 : d->column.cardan.ratio_amplitude;
	s->cardan_off = 0.5 * s->cardan_amp * sin(2.0 * d->column.cardan.phase_rad);
}

/* f(theta_in), and f'(theta_in) in *ratio; only called when s->cardan_amp != 0 */
static inline double steer_cardan_angle(const steer_system *s, double theta_in_rad, double *ratio)
{
	const double a = 2.0 * (theta_in_rad - s->def.column.cardan.phase_rad);
	*ratio = 1.0 + s->cardan_amp * cos(a);
	return theta_in_rad + 0.5 * s->cardan_amp * sin(a) + s->cardan_off;
}

/* torsion_bar.c: bilinear torsion-bar torque with end stop (seed 001 Fig. 3a). */
double steer_torsion_bar_torque(const steer_def *def, int stop_on, double twist_rad);

/* kingpin.c: one step of the road-wheel DOF (seed 002 eq. 6.4, per side) driven by the rack;
 * returns the rack force of the two linkages (seed 002 eq. 6.3 term 2 KL/rL (delta - y/rL))
 * and writes the kingpin torque. Uses the state *before* the step. */
typedef struct steer_wheel_step {
	double rack_force_n; /* force of both linkages on the rack, + toward +travel */
	double kingpin_nm;   /* Tfb, both sides */
	double delta_acc;    /* road-wheel angular acceleration */
} steer_wheel_step;
void steer_wheel_forces(steer_system *s, double rack_pos_m, const steer_input *in,
                        steer_wheel_step *w);

/* eps_control.c: Teps = Tpa + Tar + Tad + Tfc (seed 001 eq. 14), at the pinion; tas_nm from
 * the layout's sensor (eqs. 12-13), tbar_nm = ktb (theta2 - theta3) for the compensator. */
double steer_eps_control(steer_system *s, double theta_s, double rate_s, double tas_nm,
                         double tbar_nm, double speed_m_s);

/* eps.c and hps.c */
void steer_eps_derive(steer_system *s);
int steer_eps_step(steer_system *s, const steer_input *in, steer_output *out);
void steer_hps_derive(steer_system *s);
int steer_hps_step(steer_system *s, const steer_input *in, steer_output *out);

#endif

/*
 * Magic Formula tyre: pure lateral force Fy, pure longitudinal force Fx and
 * aligning moment Mz = -t * Fy + Mzr.
 *
 * Equations: MF 5.2 as published in H. B. Pacejka, "Tire and Vehicle
 * Dynamics", 2nd ed. 2006, §4.3.2 (eqs. 4.E1-4.E49), with the MF 6.1 shape
 * factor PKY4 (the "2" of 5.2's 2*atan) when given. Turn slip, inflation
 * pressure terms and the gamma scale factors are not modelled.
 *
 * Signs: steerlab's slip angle is ISO 8855, alpha = atan(vy/|vx|). Files
 * come in two conventions, told apart by the sign of PKY1 (mf_slip()):
 * Pacejka's adapted ISO (PKY1 > 0: positive slip, positive Fy), evaluated at
 * alpha_p = -alpha, and ISO (PKY1 < 0), evaluated at alpha. Forces, moments
 * and camber are in ISO axes in both (the adapted system only flips the
 * slip angle).
 *
 * Saturation effect (tire_effects.c): s scales the peak to D/s and B to B*s,
 * keeping the cornering stiffness BCD. s = 1 is the file's tyre; s -> 0 is the
 * linear tyre Fy = -BCD * alpha, which s = 0 gives exactly. The trail and
 * residual-torque curves take B*s as well, so s = 0 leaves a constant trail.
 */
#include "tire_model.h"

#include <math.h>

static double clampd(double x, double lo, double hi)
{
	return x < lo ? lo : (x > hi ? hi : x);
}

static double sgn(double x)
{
	return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

/* The magic formula y = D sin(C atan(Bx - E(Bx - atan Bx))) (Pacejka eq. 4.49). */
static double magic(double b, double c, double d, double e, double x)
{
	double bx = b * x;
	return d * sin(c * atan(bx - e * (bx - atan(bx))));
}

/* The slip angle in the file's convention. A file with positive cornering
 * stiffness (PKY1 * LKY > 0, Pacejka's adapted ISO, as in his book) wants
 * alpha_p = -alpha; one with negative PKY1 (ISO 8855 / TYDEX W axes, as MSC
 * Adams PAC2002 files are written) wants alpha itself. Either way the
 * linear region gives Fy = -|K| alpha. */
static double mf_slip(const veh_tire_mf *m, double alpha_rad)
{
	return m->pky1 * m->lky < 0.0 ? alpha_rad : -alpha_rad;
}

static double fz0_eff(const veh_tire_def *def)
{
	return def->mf.fnomin_n * def->mf.lfzo; /* Fz0' (eq. 4.E1) */
}

/* The characteristic values at load fz_n, with fz0 = Fz0', fzc the clamped load and dfz
 * its normalised change (eq. 4.E2a), which tire_curves_mf forms once for all its uses. */
static void mf_values(const veh_tire_def *def, double fz_n, double fz0, double fzc, double dfz,
                      double gamma_rad, double mu_scale, veh_tire_mf_values *v)
{
	const veh_tire_mf *m = &def->mf;
	double g = gamma_rad, g2 = gamma_rad * gamma_rad;

	/* Longitudinal, pure slip (eqs. 4.E9-4.E18), camber on mu only. */
	v->cx = m->pcx1 * m->lcx;
	double mux = (m->pdx1 + m->pdx2 * dfz) * (1.0 - m->pdx3 * g2) * m->lmux * mu_scale;
	if (mux < 0.0)
		mux = 0.0;
	v->dx = mux * fz_n;
	v->ex = (m->pex1 + m->pex2 * dfz + m->pex3 * dfz * dfz) * m->lex; /* sgn term per slip */
	v->kx_n = fz_n * (m->pkx1 + m->pkx2 * dfz) * exp(m->pkx3 * dfz) * m->lkx;
	v->shx = (m->phx1 + m->phx2 * dfz) * m->lhx;
	v->svx = fz_n * (m->pvx1 + m->pvx2 * dfz) * m->lvx * m->lmux * mu_scale;
	v->bx = (v->cx * v->dx != 0.0) ? v->kx_n / (v->cx * v->dx) : 0.0;

	/* Lateral, pure slip (eqs. 4.E19-4.E30). */
	v->cy = m->pcy1 * m->lcy;
	double muy = (m->pdy1 + m->pdy2 * dfz) * (1.0 - m->pdy3 * g2) * m->lmuy * mu_scale;
	if (muy < 0.0)
		muy = 0.0;
	v->dy = muy * fz_n;
	v->ey = (m->pey1 + m->pey2 * dfz) * m->ley; /* (1 - (PEY3 + PEY4 g) sgn) per slip */
	double pky4 = m->pky4 != 0.0 ? m->pky4 : 2.0;
	/* sin(2 atan x) = 2x / (1 + x^2): one division instead of two calls */
	double xk = fzc / (m->pky2 * fz0);
	double sk = pky4 == 2.0 ? 2.0 * xk / (1.0 + xk * xk) : sin(pky4 * atan(xk));
	double ky = m->pky1 * fz0 * sk * (1.0 - m->pky3 * fabs(g)) * m->lky;
	/* Stiffness scales with the actual load above the clamp (keeps Fz -> 0 smooth). */
	if (fzc != 0.0 && fz_n < fzc)
		ky *= fz_n / fzc;
	v->ky_n_rad = ky;
	v->shy = (m->phy1 + m->phy2 * dfz) * m->lhy + m->phy3 * g;
	v->svy = fz_n * (m->pvy1 + m->pvy2 * dfz + (m->pvy3 + m->pvy4 * dfz) * g) * m->lvy *
	         m->lmuy * mu_scale;
	v->by = (v->cy * v->dy != 0.0) ? v->ky_n_rad / (v->cy * v->dy) : 0.0;
}

void veh_tire_mf_eval_values(const veh_tire_def *def, double fz_n, double gamma_rad,
                             double mu_scale, veh_tire_mf_values *v)
{
	const veh_tire_mf *m = &def->mf;
	double fz0 = fz0_eff(def);
	/* Load used in the coefficients is clamped to the file's range. */
	double fzc = clampd(fz_n, m->fzmin_n, m->fzmax_n);
	double dfz = (fzc - fz0) / fz0; /* eq. 4.E2a */
	mf_values(def, fz_n, fz0, fzc, dfz, gamma_rad, mu_scale, v);
}

void tire_curves_mf(tire_curves *c, const veh_tire_def *def, double fz_n, double gamma_rad,
                    double mu_scale)
{
	c->def = def;
	c->fz_n = fz_n;
	c->gamma_rad = gamma_rad;
	c->mu_scale = mu_scale;
	c->s = def->saturation;
	double fz0 = fz0_eff(def);
	double fzc = clampd(fz_n, def->mf.fzmin_n, def->mf.fzmax_n);
	c->dfz = (fzc - fz0) / fz0; /* eq. 4.E2a */
	mf_values(def, fz_n, fz0, fzc, c->dfz, gamma_rad, mu_scale, &c->mf);
	c->ky_n_rad = fabs(c->mf.ky_n_rad);
	/* Lateral relaxation length follows the load as the cornering stiffness
	 * does (PAC2002 / MF 6.1: sigma_alpha = PTY1 sin(2 atan(Fz / (PTY2 Fz0)))
	 * R0), so the carcass lateral stiffness K / sigma stays near constant;
	 * veh_tire_def.relaxation_length_m is the value at FNOMIN. */
	c->sigma_scale = 1.0;
	if (def->mf.pty1 > 0.0 && def->mf.pty2 > 0.0) {
		/* sin(2 atan x) = 2x / (1 + x^2) with x = Fz / q, q = PTY2 Fz0:
		 * the ratio to x0 = 1 / PTY2 is Fz (q^2 + Fz0^2) / (Fz0 (q^2 + Fz^2)) */
		double f = fzc;
		double q = def->mf.pty2 * fz0;
		c->sigma_scale = f * (q * q + fz0 * fz0) / (fz0 * (q * q + f * f));
		if (c->sigma_scale < 1e-3)
			c->sigma_scale = 1e-3;
	}
	c->kx_n = fabs(c->mf.kx_n);
	if (c->s > 0.0) {
		c->fy_peak_n = c->mf.dy / c->s;
		c->fx_peak_n = c->mf.dx / c->s;
	} else {
		c->fy_peak_n = INFINITY;
		c->fx_peak_n = INFINITY;
	}
}

double tire_curves_fy(const tire_curves *c, double alpha_rad)
{
	const veh_tire_mf *m = &c->def->mf;
	const veh_tire_mf_values *v = &c->mf;
	double ap = mf_slip(&c->def->mf, alpha_rad);
	double ay = ap + v->shy; /* eq. 4.E20 */
	if (c->s == 0.0)
		return v->ky_n_rad * ay + v->svy; /* the s -> 0 limit, exactly linear */
	double ey = v->ey * (1.0 - (m->pey3 + m->pey4 * c->gamma_rad) * sgn(ay));
	if (ey > 1.0)
		ey = 1.0;
	double d = c->s > 0.0 ? c->fy_peak_n : v->dy / c->s;   /* D / s, formed by tire_curves_mf */
	return magic(v->by * c->s, v->cy, d, ey, ay) + v->svy; /* eq. 4.E19 */
}

double tire_curves_fx(const tire_curves *c, double kappa)
{
	const veh_tire_mf *m = &c->def->mf;
	const veh_tire_mf_values *v = &c->mf;
	double kx = kappa + v->shx; /* eq. 4.E10 */
	if (c->s == 0.0)
		return v->kx_n * kx + v->svx;
	double ex = v->ex * (1.0 - m->pex4 * sgn(kx));
	if (ex > 1.0)
		ex = 1.0;
	double d = c->s > 0.0 ? c->fx_peak_n : v->dx / c->s;   /* D / s, formed by tire_curves_mf */
	return magic(v->bx * c->s, v->cx, d, ex, kx) + v->svx; /* eq. 4.E9 */
}

double tire_curves_mz(const tire_curves *c, double alpha_rad, double fy_n, double *trail_m,
                      double *mzr_nm)
{
	const veh_tire_def *def = c->def;
	const veh_tire_mf *m = &def->mf;
	const veh_tire_mf_values *v = &c->mf;
	double fz0 = fz0_eff(def), r0 = def->unloaded_radius_m;
	double dfz = c->dfz, g = c->gamma_rad;
	double ap = mf_slip(m, alpha_rad);
	double ta = tan(alpha_rad);
	double cosa = 1.0 / sqrt(1.0 + ta * ta); /* cos(alpha), |alpha| <= 90 deg */
	double s = c->s;
	double lmuy = m->lmuy != 0.0 ? m->lmuy : 1.0;
	double t = 0.0, mzr = 0.0;

	if (def->trail_scale != 0.0) {
		/* Pneumatic trail (eqs. 4.E31-4.E43). */
		double sht = m->qhz1 + m->qhz2 * dfz + (m->qhz3 + m->qhz4 * dfz) * g;
		double at = ap + sht;
		double bt = (m->qbz1 + m->qbz2 * dfz + m->qbz3 * dfz * dfz) *
		            (1.0 + m->qbz4 * g + m->qbz5 * fabs(g)) * m->lky / lmuy;
		double ct = m->qcz1;
		double dt = c->fz_n * (m->qdz1 + m->qdz2 * dfz) *
		            (1.0 + m->qdz3 * g + m->qdz4 * g * g) * (r0 / fz0) * m->ltr *
		            def->trail_scale;
		double et = m->qez1 + m->qez2 * dfz + m->qez3 * dfz * dfz;
		double qe = m->qez4 + m->qez5 * g;
		if (qe != 0.0)
			et *= 1.0 + qe * (2.0 / CORE_PI) * atan(bt * s * ct * at);
		if (et > 1.0)
			et = 1.0;
		double bts = bt * s * at;
		/* t = Dt cos(Ct atan(Bt at - Et (Bt at - atan Bt at))) cos(alpha) (eq. 4.E33) */
		t = dt * cos(ct * atan(bts - et * (bts - atan(bts)))) * cosa;
	}
	if (def->residual_scale != 0.0) {
		/* Residual torque (eqs. 4.E38, 4.E44-4.E48). */
		double shf = v->shy + (v->ky_n_rad != 0.0 ? v->svy / v->ky_n_rad : 0.0);
		double ar = ap + shf;
		double br = m->qbz9 * m->lky / lmuy + m->qbz10 * v->by * v->cy;
		double dr = c->fz_n *
		            ((m->qdz6 + m->qdz7 * dfz) * m->lres + (m->qdz8 + m->qdz9 * dfz) * g) *
		            r0 * m->lmuy * c->mu_scale * def->residual_scale;
		double xr = br * s * ar;
		mzr = dr / sqrt(1.0 + xr * xr) * cosa; /* cos(atan x) = 1/sqrt(1 + x^2) */
	}
	if (trail_m)
		*trail_m = t;
	if (mzr_nm)
		*mzr_nm = mzr;
	double mz = 0.0;
	if (def->trail_scale != 0.0)
		mz = -t * fy_n; /* eq. 4.E31: Mz' = -t Fy */
	if (def->residual_scale != 0.0)
		mz += mzr;
	return mz;
}

/* ---- public pure-slip curves ---- */

double veh_tire_mf_fy(const veh_tire_def *def, double alpha_rad, double fz_n, double gamma_rad,
                      double mu_scale)
{
	tire_curves c;
	tire_curves_mf(&c, def, fz_n, gamma_rad, mu_scale);
	return tire_curves_fy(&c, alpha_rad);
}

double veh_tire_mf_fx(const veh_tire_def *def, double kappa, double fz_n, double mu_scale)
{
	tire_curves c;
	tire_curves_mf(&c, def, fz_n, 0.0, mu_scale);
	return tire_curves_fx(&c, kappa);
}

double veh_tire_mf_mz(const veh_tire_def *def, double alpha_rad, double fz_n, double gamma_rad,
                      double mu_scale, double *trail_m, double *mzr_nm)
{
	tire_curves c;
	tire_curves_mf(&c, def, fz_n, gamma_rad, mu_scale);
	double fy = tire_curves_fy(&c, alpha_rad);
	return tire_curves_mz(&c, alpha_rad, fy, trail_m, mzr_nm);
}

double veh_tire_cornering_stiffness(const veh_tire_def *def, double fz_n)
{
	if (def->model == VEH_TIRE_LINEAR)
		return def->cornering_stiffness_n_rad;
	veh_tire_mf_values v;
	veh_tire_mf_eval_values(def, fz_n, 0.0, 1.0, &v);
	return fabs(v.ky_n_rad);
}

/* ---- combined slip, MF 5.2 weighting functions (Pacejka 2006 eqs. 4.E50-4.E67) ---- */

static double weight(double b, double c, double e, double x)
{
	double bx = b * x;
	return cos(c * atan(bx - e * (bx - atan(bx))));
}

void tire_curves_mf_combined(const tire_curves *c, double alpha_rad, double kappa, double fx0_n,
                             double fy0_n, double *fx_n, double *fy_n, double *svyk_n)
{
	const veh_tire_mf *m = &c->def->mf;
	double dfz = c->dfz, g = c->gamma_rad;
	double ap = mf_slip(m, alpha_rad);

	/* Fx: G_x_alpha (eqs. 4.E50-4.E57) */
	double bxa = m->rbx1 * cos(atan(m->rbx2 * kappa)) * m->lxal;
	double exa = m->rex1 + m->rex2 * dfz;
	if (exa > 1.0)
		exa = 1.0;
	double shxa = m->rhx1;
	double gx0 = weight(bxa, m->rcx1, exa, shxa);
	double gx = weight(bxa, m->rcx1, exa, ap + shxa);
	*fx_n = gx0 != 0.0 ? fx0_n * (gx / gx0) : fx0_n;

	/* Fy: G_y_kappa and the kappa-induced side force SVyk (eqs. 4.E58-4.E67) */
	double muy_fz = c->mf.dy; /* mu_y Fz */
	double dvyk = muy_fz * (m->rvy1 + m->rvy2 * dfz + m->rvy3 * g) * cos(atan(m->rvy4 * ap));
	double svyk = dvyk * sin(m->rvy5 * atan(m->rvy6 * kappa)) * m->lvyka;
	double shyk = m->rhy1 + m->rhy2 * dfz;
	double byk = m->rby1 * cos(atan(m->rby2 * (ap - m->rby3))) * m->lyka;
	double eyk = m->rey1 + m->rey2 * dfz;
	if (eyk > 1.0)
		eyk = 1.0;
	double gy0 = weight(byk, m->rcy1, eyk, shyk);
	double gy = weight(byk, m->rcy1, eyk, kappa + shyk);
	*fy_n = (gy0 != 0.0 ? fy0_n * (gy / gy0) : fy0_n) + svyk;
	*svyk_n = svyk;
}

double tire_curves_mf_fx_arm(const tire_curves *c, double fy_n)
{
	const veh_tire_def *def = c->def;
	const veh_tire_mf *m = &def->mf;
	if (def->trail_scale == 0.0)
		return 0.0;
	double fz0 = fz0_eff(def);
	/* eq. 4.E76: s = (SSZ1 + SSZ2 Fy/Fz0 + (SSZ3 + SSZ4 dfz) gamma) R0 LS */
	return (m->ssz1 + m->ssz2 * (fy_n / fz0) + (m->ssz3 + m->ssz4 * c->dfz) * c->gamma_rad) *
	       def->unloaded_radius_m * m->ls * def->trail_scale;
}

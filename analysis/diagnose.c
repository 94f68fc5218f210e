/*
 * diagnose: which effect is missing, or has a wrong parameter?
 *
 * Design note
 * -----------
 * Residual r = y - yhat(p0) over the compared channels, each channel scaled
 * by 1/std of its measurement and its mean removed (an_resid_fill). For each
 * candidate parameter p_j the signature is the finite difference of two
 * whole re-simulations,
 *     s_j = (yhat(p0 + d_j e_j) - yhat(p0)) / d_j,
 * in the same normalised units per unit of the parameter. d_j: half the
 * typical value when the effect is absent (at neutral), else 20 % of the
 * current value, kept inside the bounds. The model is nonlinear in most
 * effects (friction, end stop), so at neutral s_j is the secant toward a
 * typical strength, not a tangent at zero. Away from neutral (a parameter the
 * file has, perhaps wrong) it is the central difference
 *     s_j = (yhat(p0 + d_j e_j) - yhat(p0 - d_j e_j)) / (2 d_j),
 * the tangent at the file's value: a one-sided secant looks only one way,
 * and when the truth lies the other way a nonlinear term's secant has the
 * wrong shape (the assist gain 1.25 against a car at 1.0: the secant toward
 * 1.5 correlated better with the aligning-moment gain than with the residual,
 * ranked that first and left the assist gain in its group only at r = 0.905,
 * just over the 0.9 threshold; the tangent ranks the assist gain first).
 *
 * Ranking: orthogonal forward regression (Billings, Chen & Korenberg 1989):
 * the columns q_j = s_j / |s_j| are taken greedily; at each step every
 * remaining column is orthogonalised against those chosen (Gram-Schmidt),
 * w_j = q_j - sum_k (w_k.q_j / w_k.w_k) w_k, and its error-reduction ratio
 *     ERR_j = (w_j . r)^2 / ((w_j . w_j)(r . r))
 * is the share of the residual variance it explains on top of them. The
 * largest is chosen. The estimate of the first parameter is p0 + s.r/s.s,
 * its standard deviation sigma/|s| with sigma^2 the variance of the residual
 * left over (white-noise assumption: optimistic when the residual is
 * coloured, which the fails report shows).
 *
 * Collinearity: the correlation of two signatures is q_i . q_j. Candidates
 * whose signatures correlate above def->collinear with a ranked one cannot
 * be told apart by these data: they are reported as a group, with a test
 * that would separate them (an_separating_test).
 */
#include "an_private.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

an_diagnose_def an_diagnose_default_def(void)
{
	an_diagnose_def d;
	memset(&d, 0, sizeof d);
	d.min_share = 0.05;
	d.collinear = 0.9; /* issue 4: "correlation above about 0.9" */
	d.threads = 2;
	return d;
}

typedef enum fx_kind {
	FX_FRICTION, /* rate-independent, sign of the rate: hysteresis */
	FX_DAMPING,  /* proportional to rate */
	FX_INERTIA,  /* proportional to acceleration: grows as f^2 */
	FX_STIFF,    /* proportional to angle or lateral force */
	FX_LAG,      /* a delay growing with frequency, shrinking with speed */
	FX_LIMIT,    /* only at large twist or force */
	FX_GAIN,     /* scales the assist: grows with torque level */
	FX_PERIODIC, /* periodic in the wheel angle: a ratio fluctuating twice per turn */
} fx_kind;

static fx_kind kind_of(const core_effect *e)
{
	const char *n = e->name;
	if (strstr(n, "cardan"))
		return FX_PERIODIC;
	if (strstr(n, "friction") && !strstr(n, "compensation"))
		return FX_FRICTION;
	if (strstr(n, "compensation"))
		return FX_FRICTION;
	if (strstr(n, "damping"))
		return FX_DAMPING;
	if (strstr(n, "inertia"))
		return FX_INERTIA;
	if (strstr(n, "relaxation"))
		return FX_LAG;
	if (strstr(n, "stop") || strstr(n, "saturation"))
		return FX_LIMIT;
	if (strstr(n, "assist") || strstr(n, "return"))
		return FX_GAIN;
	return FX_STIFF;
}

const char *an_effect_physics(const core_effect *eff)
{
	static const struct {
		const char *name, *words;
	} w[] = {
	        {"column_friction", "dry friction in the column bearings: a torque step when the "
	                            "wheel reverses, a flat hysteresis loop around centre"},
	        {"pinion_friction", "dry friction at the input shaft and pinion: hysteresis felt "
	                            "before the assist acts"},
	        {"rack_friction", "dry friction of the rack with a Stribeck dip (stick-slip): a "
	                          "hysteresis that the assist partly hides, larger under load"},
	        {"kingpin_friction", "friction in the strut bearings and ball joints: hysteresis "
	                             "that grows with the road-wheel torque"},
	        {"steering_wheel_inertia",
	         "the steering wheel's own inertia: torque in phase with "
	         "the angular acceleration, growing with frequency squared"},
	        {"torsion_bar_end_stop", "the torsion bar reaching its end stop: the torque rises "
	                                 "steeply at large driver torque"},
	        {"added_sensor_compliance", "an added torque sensor's compliance: a phase lag "
	                                    "between rim angle and torque at higher frequency"},
	        {"column_damping", "viscous damping in the column: torque proportional to the "
	                           "steering rate"},
	        {"rack_damping", "viscous damping at the rack (motor, ball screw): torque "
	                         "proportional to the steering rate"},
	        {"kingpin_damping", "viscous damping about the kingpins: torque proportional to "
	                            "the road-wheel rate"},
	        {"jacking_torque",
	         "the car lifted as the wheels steer (kingpin offset): a centring "
	         "torque growing with angle, present at any speed"},
	        {"caster_torque", "lateral force acting on the caster trail: centring torque "
	                          "proportional to lateral acceleration"},
	        {"aligning_moment", "the tyres' aligning moment on the steering axes"},
	        {"power_assist", "the assist level: the driver torque scales with the assist "
	                         "curve, most at high torque"},
	        {"active_return", "EPS active return: a torque returning the wheel to centre"},
	        {"active_damping", "EPS active damping: a torque opposing the steering rate"},
	        {"friction_compensation", "EPS friction compensation: the felt friction is lower "
	                                  "than the hardware's"},
	        {"tire_pneumatic_trail",
	         "the tyre's pneumatic trail: the lateral force acts behind "
	         "the contact patch centre, a centring torque that builds "
	         "with lateral force and collapses near the limit"},
	        {"tire_residual_torque", "the tyre's residual aligning torque (camber, ply steer)"},
	        {"tire_saturation", "the tyre's peak friction: force saturates, torque drops off "
	                            "before the limit"},
	        {"cardan_joints",
	         "the intermediate shaft's Cardan joints: the ratio from wheel to pinion "
	         "fluctuates twice per turn of the wheel, so the torque is a few per cent too "
	         "high, then too low, changing every 90 deg of wheel angle"},
	        {"tire_relaxation", "the tyre's relaxation length: lateral force lags the slip by "
	                            "a distance, so yaw and torque lag the steering more at higher "
	                            "frequency and lower speed"},
	};
	for (size_t i = 0; i < sizeof w / sizeof w[0]; i++)
		if (!strcmp(w[i].name, eff->name))
			return w[i].words;
	return eff->summary;
}

void an_separating_test(const core_effect *a, const core_effect *b, char *buf, size_t cap)
{
	fx_kind ka = kind_of(a), kb = kind_of(b);
	if (ka == kb && ka == FX_FRICTION)
		snprintf(buf, cap,
		         "a slow on-centre weave at two amplitudes (friction before the assist is "
		         "felt "
		         "in full at small torque, friction behind it is hidden by the assist at "
		         "large "
		         "torque) or a rig test with the rack held");
	else if (ka == FX_PERIODIC || kb == FX_PERIODIC)
		snprintf(buf, cap,
		         "a slow weave or ramp through a whole turn of the wheel (+-180 deg): the "
		         "Cardan joints' ratio repeats every half turn, so their torque error "
		         "changes "
		         "sign every 90 deg of wheel angle, while a stiffness, gain or trail grows "
		         "steadily with the angle");
	else if ((ka == FX_FRICTION && kb == FX_DAMPING) || (kb == FX_FRICTION && ka == FX_DAMPING))
		snprintf(buf, cap,
		         "weaves at two steering rates (0.2 and 1 Hz): friction stays, "
		         "damping grows with the rate");
	else if (ka == FX_INERTIA || kb == FX_INERTIA)
		snprintf(buf, cap,
		         "a frequency sweep to 3 Hz: inertia torque grows with frequency "
		         "squared, stiffness-like torque does not");
	else if (ka == FX_LAG || kb == FX_LAG)
		snprintf(buf, cap,
		         "the same weave at two speeds and a sweep: relaxation lag grows "
		         "with frequency and shrinks with speed");
	else if (ka == FX_LIMIT || kb == FX_LIMIT)
		snprintf(buf, cap,
		         "a ramp steer to high lateral acceleration: end stops and "
		         "saturation appear only at large torque");
	else if (ka == FX_GAIN || kb == FX_GAIN)
		snprintf(buf, cap,
		         "weaves at two amplitudes: an assist level scales the torque most "
		         "at high torque, a stiffness at every amplitude alike");
	else if (ka == FX_STIFF && kb == FX_STIFF)
		snprintf(
		        buf, cap,
		        "a slow ramp steer to high lateral acceleration (pneumatic trail collapses "
		        "toward the limit, caster and jacking torque do not) and a parking-speed "
		        "test "
		        "(jacking torque stays, the lateral-force torques vanish)");
	else
		snprintf(buf, cap, "another amplitude, another frequency and a slow ramp steer");
}

static int skip_param(const core_effect *e, int k)
{
	const core_effect_param *p = &e->params[k];
	if (p->typical == p->neutral)
		return 1;
	const char *dot = strrchr(p->key, '.');
	const char *tail = dot ? dot + 1 : p->key;
	if (!strncmp(tail, "static", 6))
		return 1; /* follows its Coulomb level */
	return 0;
}

static int simulate_vec(an_model *m, const tr_trace *meas, const an_resid_layout *l, double *out,
                        core_err *e)
{
	tr_trace *p = NULL;
	int r = m->simulate(m->ctx, meas, &p, e);
	if (r)
		return r;
	r = an_resid_fill(l, meas, p, 1, out, e);
	tr_destroy(p);
	return r;
}

/* One candidate's signature into s (N values), on model m (a clone in a worker). */
static int signature(an_model *m, const tr_trace *meas, const an_resid_layout *l, an_candidate *c,
                     const double *y0, double *s, size_t N, core_err *e)
{
	const core_effect_param *pp = &c->p.eff->params[c->p.k];
	c->p0 = an_param_get(m, &c->p);
	double delta;
	if (fabs(c->p0 - pp->neutral) <= 1e-12 * (fabs(pp->typical) + 1e-300))
		delta = 0.5 * (pp->typical - pp->neutral);
	else
		delta = 0.2 * (c->p0 != 0 ? c->p0 : pp->typical);
	if (c->p0 + delta > pp->hi || c->p0 + delta < pp->lo)
		delta = -delta;
	c->delta = delta;
	an_param_set(m, &c->p, c->p0 + delta);
	int r = simulate_vec(m, meas, l, s, e);
	an_param_set(m, &c->p, c->p0);
	if (r) {
		char msg[512];
		snprintf(msg, sizeof msg, "%s", e ? e->msg : "");
		return core_errorf(e, r, "candidate %s at %g: %s", c->p.name, c->p0 + delta, msg);
	}
	const int at_neutral = fabs(c->p0 - pp->neutral) <= 1e-12 * (fabs(pp->typical) + 1e-300);
	if (!at_neutral && c->p0 - delta <= pp->hi && c->p0 - delta >= pp->lo) {
		/* away from neutral: the central difference, the tangent at the file's value */
		double *s2 = malloc(N * sizeof *s2);
		if (!s2)
			return core_errorf(e, CORE_ENOMEM, "out of memory");
		an_param_set(m, &c->p, c->p0 - delta);
		r = simulate_vec(m, meas, l, s2, e);
		an_param_set(m, &c->p, c->p0);
		if (r) {
			free(s2);
			return r;
		}
		for (size_t j = 0; j < N; j++)
			s[j] = (s[j] - s2[j]) / (2.0 * delta);
		free(s2);
		return CORE_OK;
	}
	for (size_t j = 0; j < N; j++)
		s[j] = (s[j] - y0[j]) / delta;
	return CORE_OK;
}

typedef struct sig_job {
	an_model model; /* a clone */
	const tr_trace *meas;
	const an_resid_layout *l;
	an_diagnosis *d;
	const an_diagnose_def *def;
	const double *y0;
	double *S;
	size_t N;
	int first, stride, rc;
	core_err e;
} sig_job;

static void *sig_worker(void *arg)
{
	sig_job *j = arg;
	for (int i = j->first; i < j->d->n && !j->rc; i += j->stride) {
		if (j->def->progress && j->first == 0)
			j->def->progress(j->def->progress_user, j->d->c[i].p.name, i, j->d->n);
		j->rc = signature(&j->model, j->meas, j->l, &j->d->c[i], j->y0,
		                  j->S + (size_t)i * j->N, j->N, &j->e);
	}
	return NULL;
}

int an_diagnose(an_model *m, const tr_trace *meas, const an_diagnose_def *def, an_diagnosis *d,
                core_err *e)
{
	memset(d, 0, sizeof *d);
	int r;
	tr_trace *pred = NULL;
	if ((r = m->simulate(m->ctx, meas, &pred, e)))
		return r;
	an_resid_layout l;
	if ((r = an_resid_layout_init(meas, pred, &l, e))) {
		tr_destroy(pred);
		return r;
	}
	const size_t N = (size_t)l.n_ch * l.n;
	double *res = malloc(N * sizeof *res), *y0 = malloc(N * sizeof *y0);
	double *S = malloc((size_t)AN_MAX_CANDIDATES * N * sizeof *S);
	if (!res || !y0 || !S) {
		r = core_errorf(e, CORE_ENOMEM, "out of memory");
		goto out;
	}
	if ((r = an_resid_fill(&l, meas, pred, 0, res, e)) ||
	    (r = an_resid_fill(&l, meas, pred, 1, y0, e)))
		goto out;
	d->residual_rms = sqrt(an_dot(res, res, N) / N);

	/* candidates */
	int ne = 0;
	const core_effect *all = m->effects(m->ctx, &ne);
	if (def->candidates && def->n_candidates > 0) {
		for (int i = 0; i < def->n_candidates && d->n < AN_MAX_CANDIDATES; i++) {
			/* an effect name means all of its (non-follower) parameters */
			int found = 0;
			for (int j = 0; j < ne; j++)
				if (!strcmp(all[j].name, def->candidates[i])) {
					found = 1;
					if (!m->effect_applies(m->ctx, &all[j]))
						break;
					for (int k = 0;
					     k < all[j].n_params && d->n < AN_MAX_CANDIDATES; k++)
						if (!skip_param(&all[j], k))
							an_param_init(m, &all[j], k,
							              &d->c[d->n++].p);
				}
			if (!found &&
			    (r = an_param_resolve(m, def->candidates[i], &d->c[d->n].p, e)) == 0)
				d->n++;
			else if (!found)
				goto out;
		}
	} else {
		for (int j = 0; j < ne; j++) {
			if (!m->effect_applies(m->ctx, &all[j]))
				continue;
			for (int k = 0; k < all[j].n_params && d->n < AN_MAX_CANDIDATES; k++)
				if (!skip_param(&all[j], k))
					an_param_init(m, &all[j], k, &d->c[d->n++].p);
		}
	}
	if (!d->n) {
		r = core_errorf(e, CORE_EINVAL, "no candidate effect applies to this vehicle");
		goto out;
	}
	/* signatures: the candidates split over the worker threads, each on its own clone */
	{
		int nt = def->threads > 1 && m->clone ? 2 : 1;
		sig_job jobs[2];
		pthread_t th[2];
		int started[2] = {0, 0};
		for (int t = 0; t < nt; t++) {
			memset(&jobs[t], 0, sizeof jobs[t]);
			jobs[t].model = *m;
			if (nt > 1) {
				jobs[t].model.ctx = m->clone(m->ctx);
				if (!jobs[t].model.ctx) {
					for (int u = 0; u < t; u++)
						m->destroy(jobs[u].model.ctx);
					nt = 1;
					memset(&jobs[0], 0, sizeof jobs[0]);
					jobs[0].model = *m;
					break;
				}
			}
		}
		for (int t = 0; t < nt; t++) {
			jobs[t].meas = meas;
			jobs[t].l = &l;
			jobs[t].d = d;
			jobs[t].def = def;
			jobs[t].y0 = y0;
			jobs[t].S = S;
			jobs[t].N = N;
			jobs[t].first = t;
			jobs[t].stride = nt;
		}
		if (nt > 1) {
			for (int t = 0; t < nt; t++)
				started[t] =
				        pthread_create(&th[t], NULL, sig_worker, &jobs[t]) == 0;
			for (int t = 0; t < nt; t++)
				if (started[t])
					pthread_join(th[t], NULL);
				else
					sig_worker(&jobs[t]);
			for (int t = 0; t < nt; t++)
				m->destroy(jobs[t].model.ctx);
		} else {
			sig_worker(&jobs[0]);
		}
		for (int t = 0; t < nt; t++)
			if (jobs[t].rc) {
				r = jobs[t].rc;
				if (e)
					*e = jobs[t].e;
				goto out;
			}
	}
	for (int i = 0; i < d->n; i++) {
		an_candidate *c = &d->c[i];
		const core_effect_param *pp = &c->p.eff->params[c->p.k];
		double *s = S + (size_t)i * N;
		c->norm = sqrt(an_dot(s, s, N));
		const double typ_effect =
		        c->norm * fabs(pp->typical - pp->neutral) / sqrt((double)N);
		c->invisible = !(typ_effect > 1e-4) &&
		               !(c->norm * fabs(c->delta) / sqrt((double)N) > 1e-4);
		const double ss = c->norm * c->norm;
		if (ss > 0) {
			double th = an_dot(s, res, N) / ss;
			c->estimate = c->p0 + th;
			double rr = 0;
			for (size_t j = 0; j < N; j++) {
				double q = res[j] - th * s[j];
				rr += q * q;
			}
			c->std = sqrt(rr / (double)(N - 1)) / c->norm;
		} else {
			c->estimate = c->p0;
			c->std = NAN;
		}
	}
	if (def->progress)
		def->progress(def->progress_user, "ranking", d->n, d->n);
	/* correlations */
	for (int i = 0; i < d->n; i++)
		for (int j = 0; j < d->n; j++) {
			const double *a = S + (size_t)i * N, *b = S + (size_t)j * N;
			double na = d->c[i].norm, nb = d->c[j].norm;
			d->corr[i][j] = (na > 0 && nb > 0) ? an_dot(a, b, N) / (na * nb) : 0;
		}
	/* orthogonal forward regression */
	{
		const double rr = an_dot(res, res, N);
		double *W = malloc((size_t)d->n * N * sizeof *W);
		int *chosen = calloc((size_t)d->n, sizeof *chosen);
		if (!W || !chosen) {
			free(W);
			free(chosen);
			r = core_errorf(e, CORE_ENOMEM, "out of memory");
			goto out;
		}
		int nsel = 0;
		double *wsel[AN_MAX_CANDIDATES];
		const int max_sel = d->n < 6 ? d->n : 6;
		while (nsel < max_sel && rr > 0) {
			int best = -1;
			double best_err = 0;
			for (int i = 0; i < d->n; i++) {
				if (chosen[i] || d->c[i].invisible || !(d->c[i].norm > 0))
					continue;
				double *w = W + (size_t)i * N;
				const double *q = S + (size_t)i * N;
				for (size_t j = 0; j < N; j++)
					w[j] = q[j] / d->c[i].norm;
				for (int k = 0; k < nsel; k++) {
					double ww = an_dot(wsel[k], wsel[k], N);
					double c = an_dot(wsel[k], w, N) / ww;
					for (size_t j = 0; j < N; j++)
						w[j] -= c * wsel[k][j];
				}
				double ww = an_dot(w, w, N);
				if (!(ww > 1e-8)) /* collinear with those chosen */
					continue;
				double wr = an_dot(w, res, N);
				double err = wr * wr / (ww * rr);
				if (err > best_err) {
					best_err = err;
					best = i;
				}
			}
			if (best < 0 || best_err < 1e-4)
				break;
			chosen[best] = 1;
			d->c[best].err = best_err;
			d->c[best].rank = nsel + 1;
			d->order[nsel] = best;
			/* keep a copy of w for later orthogonalisations */
			wsel[nsel] = W + (size_t)best * N;
			nsel++;
			/* recompute W for the others next round (they overwrite their own rows) */
		}
		d->n_ranked = nsel;
		/* unranked ones after, by their single-column share */
		int no = nsel;
		for (int i = 0; i < d->n; i++)
			if (!chosen[i]) {
				const double *q = S + (size_t)i * N;
				double sr = d->c[i].norm > 0 ? an_dot(q, res, N) / d->c[i].norm : 0;
				d->c[i].err = rr > 0 ? sr * sr / rr : 0;
				d->order[no++] = i;
			}
		/* sort the unranked tail by that share */
		for (int a = nsel; a < d->n; a++)
			for (int b = a + 1; b < d->n; b++)
				if (d->c[d->order[b]].err > d->c[d->order[a]].err) {
					int t = d->order[a];
					d->order[a] = d->order[b];
					d->order[b] = t;
				}
		free(W);
		free(chosen);
	}
	/* collinear groups around each ranked significant candidate */
	int gid = 0;
	for (int k = 0; k < d->n_ranked; k++) {
		int i = d->order[k];
		if (d->c[i].err < def->min_share || d->c[i].group)
			continue;
		int members = 0;
		for (int j = 0; j < d->n; j++)
			if (j != i && !d->c[j].invisible && fabs(d->corr[i][j]) > def->collinear &&
			    !d->c[j].group)
				members++;
		if (!members)
			continue;
		gid++;
		d->c[i].group = gid;
		for (int j = 0; j < d->n; j++)
			if (j != i && !d->c[j].invisible && fabs(d->corr[i][j]) > def->collinear &&
			    !d->c[j].group)
				d->c[j].group = gid;
	}
	/* verdict */
	d->explained = 0;
	for (int k = 0; k < d->n_ranked; k++)
		if (d->c[d->order[k]].err >= def->min_share)
			d->explained += d->c[d->order[k]].err;
	d->significant = d->n_ranked > 0 && d->c[d->order[0]].err >= def->min_share;
	if (!d->significant) {
		snprintf(
		        d->verdict, sizeof d->verdict,
		        "no candidate explains a significant share of the residual (best %.1f %% < "
		        "%.0f %%): the model matches within the noise, or the missing effect is "
		        "not "
		        "among the candidates",
		        d->n_ranked ? 100 * d->c[d->order[0]].err : 0.0, 100 * def->min_share);
	} else {
		const an_candidate *c = &d->c[d->order[0]];
		size_t len = (size_t)snprintf(d->verdict, sizeof d->verdict,
		                              "%s explains %.1f %% of the residual: %s", c->p.name,
		                              100 * c->err, an_effect_physics(c->p.eff));
		if (c->group) {
			len += (size_t)snprintf(d->verdict + len, sizeof d->verdict - len,
			                        ". Indistinguishable on these data from:");
			const core_effect *other = NULL;
			for (int j = 0; j < d->n; j++)
				if (&d->c[j] != c && d->c[j].group == c->group &&
				    len < sizeof d->verdict) {
					len += (size_t)snprintf(d->verdict + len,
					                        sizeof d->verdict - len, " %s",
					                        d->c[j].p.name);
					/* the member whose kind differs most: another kind first */
					if (d->c[j].p.eff != c->p.eff &&
					    (!other ||
					     (kind_of(other) == kind_of(c->p.eff) &&
					      kind_of(d->c[j].p.eff) != kind_of(c->p.eff))))
						other = d->c[j].p.eff;
				}
			if (other && len < sizeof d->verdict) {
				char t[256];
				an_separating_test(c->p.eff, other, t, sizeof t);
				snprintf(d->verdict + len, sizeof d->verdict - len,
				         ". To separate them: %s", t);
			}
		}
	}
	r = CORE_OK;
out:
	tr_destroy(pred);
	free(res);
	free(y0);
	free(S);
	return r;
}

void an_diagnosis_print(const an_diagnosis *d, FILE *f)
{
	fprintf(f, "\n%-4s %-48s %8s %12s %12s %11s %5s %7s\n", "rank", "candidate", "share %",
	        "model", "estimate", "+- std", "group", "r(1st)");
	const int first = d->n ? d->order[0] : 0;
	for (int k = 0; k < d->n; k++) {
		const an_candidate *c = &d->c[d->order[k]];
		char rk[8];
		if (c->rank)
			snprintf(rk, sizeof rk, "%d", c->rank);
		else
			snprintf(rk, sizeof rk, "-");
		if (c->invisible) {
			fprintf(f,
			        "%-4s %-48s %8s %12.4g %12s %11s %5s  (no visible effect on these "
			        "data)\n",
			        rk, c->p.name, "-", c->p0, "-", "-", "");
			continue;
		}
		char g[8] = "";
		if (c->group)
			snprintf(g, sizeof g, "G%d", c->group);
		fprintf(f, "%-4s %-48s %8.2f %12.4g %12.4g %11.3g %5s %7.3f\n", rk, c->p.name,
		        100 * c->err, c->p0, c->estimate, c->std, g, d->corr[first][d->order[k]]);
	}
	fprintf(f, "\n%s\n", d->verdict);
	for (int k = 0; k < d->n_ranked && k < 3; k++) {
		const an_candidate *c = &d->c[d->order[k]];
		if (c->err < 0.01)
			break;
		fprintf(f, "  %d. %s (%s): %s\n", k + 1, c->p.eff->name, c->p.eff->source,
		        an_effect_physics(c->p.eff));
	}
}

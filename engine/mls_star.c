/*
 * The star path of the massless solver (mls_star.h): the same KKT system of
 * seed 000 eq. 2 as the general block elimination in massless.c, for the
 * vehicle's topology, written out for it.
 *
 * With the hub h (chassis) and leaves l (uprights), each leaf joined to the
 * hub by its group of rows with Jacobian blocks J_l (on the leaf) and J_h
 * (on the hub), the system
 *
 *     M_l a_l + J_l^T lambda_l = Q_l                (each leaf)
 *     M_h a_h + sum_l J_h^T lambda_l = Q_h
 *     J_l a_l + J_h a_h = c_l                       (each group)
 *
 * condenses leaf by leaf. With G = J_l M_l^-1 J_l^T (symmetric positive
 * definite for independent rows), u = M_l^-1 Q_l and z = G^-1 (J_l u - c):
 *
 *     lambda_l = z + G^-1 J_h a_h,      a_l = u - M_l^-1 J_l^T lambda_l,
 *     (M_h + sum_l J_h^T G^-1 J_h) a_h = Q_h - sum_l J_h^T z,
 *
 * the Schur complement of the general path's order (leaf, its group, ...,
 * hub last), with M_l^-1 = (1/m) I (+) R I_body^-1 R^T taken directly
 * instead of factoring the leaf's block. The leaves go four at a time, one
 * per lane of a GCC vector; every lane does the operations of one leaf in
 * the same order, so a leaf's result does not depend on its lane. G = L D L^T
 * is checked pivot by pivot as the general path checks its group pivots:
 * a pivot below singular_tol G_jj names the constraint.
 */
#include "mls_star.h"

/* The vectors are passed between inlined helpers only; the ABI note about
 * 32-byte vectors without AVX does not concern them. */
#pragma GCC diagnostic ignored "-Wpsabi"

/* Built twice: for AVX2 (a lane vector is one register) and for the baseline
 * x86-64 (two SSE2 registers), chosen once at load time (GCC ifunc). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define MLS_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MLS_CLONES
#endif

typedef mls_v4 V;

static inline __attribute__((always_inline)) V splat(double a)
{
	return (V){a, a, a, a};
}

static inline __attribute__((always_inline)) double hsum(V a)
{
	return (a[0] + a[1]) + (a[2] + a[3]);
}

/* index of (a, b) in the symmetric 3 x 3 (xx xy xz yy yz zz) */
static inline int s3(int a, int b)
{
	static const int ix[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
	return ix[a][b];
}

static int fail_singular(const eng_world *w, const mls_star *st, int ch, const V *dj,
                         const V *ref, int j, core_err *e)
{
	const double tol = w->def.singular_tol;
	for (int l = 0; l < MLS_LANES; l++)
		if (!((*dj)[l] > tol * (*ref)[l]) || !isfinite((*dj)[l])) {
			int i = ch * MLS_LANES + l;
			const eng_joint *jt = &w->joint[st->joint[i][j]];
			return core_errorf(e, CORE_ENUM,
			                   "massless: singular constraint '%s' (its equation %d): "
			                   "redundant or degenerate",
			                   jt->name, st->row[i][j] - jt->row0 + 1);
		}
	return 0;
}

/* t <- G^-1 t with G = L diag(d) L^T of the chunk (ng rows, lanes) */
static inline __attribute__((always_inline)) void ldl_solve(const mls_star_chunk *c, V *t,
                                                           const int ng)
{
	for (int r = 0; r < ng; r++)
		for (int q = 0; q < r; q++)
			t[r] -= c->l[r][q] * t[q];
	for (int r = ng - 1; r >= 0; r--) {
		t[r] *= c->id[r];
		for (int q = r + 1; q < ng; q++)
			t[r] -= c->l[q][r] * t[q];
	}
}

/* One chunk: gather, M^-1, G, its factor, X = G^-1 J_h, and the chunk's
 * part of the hub's Schur complement (S, lower triangle, 21 entries). ng is
 * a constant where this is inlined. */
static inline __attribute__((always_inline)) int
chunk_factor(eng_world *w, mls_star *st, int ch, V S[21], const int ng, core_err *e)
{
	mls_star_chunk *c = &st->c[ch];
	/* lanes gathered in registers (a vector built from four loads), not by
	 * storing lanes one by one: a vector load of four 8-byte stores made a
	 * moment before waits for them (a failed store-to-load forward) */
	const int i0 = ch * MLS_LANES;
	const eng_body *b0 = &w->body[st->leaf[i0]], *b1 = &w->body[st->leaf[i0 + 1]],
	               *b2 = &w->body[st->leaf[i0 + 2]], *b3 = &w->body[st->leaf[i0 + 3]];
	c->im = 1.0 / (V){b0->m, b1->m, b2->m, b3->m};
	V R[3][3];
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			R[a][b] = (V){b0->R[a][b], b1->R[a][b], b2->R[a][b], b3->R[a][b]};
	for (int r = 0; r < ng && !st->direct; r++) {
		const double *jl[MLS_LANES], *jh[MLS_LANES];
		for (int l = 0; l < MLS_LANES; l++) {
			const eng_row *row = &w->row[st->row[i0 + l][r]];
			jl[l] = st->leaf_a[i0 + l][r] ? row->ja : row->jb;
			jh[l] = st->leaf_a[i0 + l][r] ? row->jb : row->ja;
		}
		for (int k = 0; k < 6; k++) {
			c->jl[r][k] = (V){jl[0][k], jl[1][k], jl[2][k], jl[3][k]};
			c->jh[r][k] = (V){jh[0][k], jh[1][k], jh[2][k], jh[3][k]};
		}
	}
	/* I_world^-1 = R I_body^-1 R^T */
	V T[3][3];
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			T[a][b] = R[a][0] * c->ibinv[0][b] + R[a][1] * c->ibinv[1][b] +
			          R[a][2] * c->ibinv[2][b];
	for (int a = 0; a < 3; a++)
		for (int b = a; b < 3; b++)
			c->ma[s3(a, b)] = T[a][0] * R[b][0] + T[a][1] * R[b][1] + T[a][2] * R[b][2];
	/* Y = M^-1 J_l^T, G = J_l Y (lower triangle into l) */
	for (int r = 0; r < ng; r++) {
		for (int k = 0; k < 3; k++)
			c->y[r][k] = c->jl[r][k] * c->im;
		for (int a = 0; a < 3; a++)
			c->y[r][3 + a] = c->ma[s3(a, 0)] * c->jl[r][3] +
			                 c->ma[s3(a, 1)] * c->jl[r][4] + c->ma[s3(a, 2)] * c->jl[r][5];
	}
	for (int r = 0; r < ng; r++)
		for (int q = 0; q <= r; q++) {
			V g = c->jl[r][0] * c->y[q][0];
			for (int k = 1; k < 6; k++)
				g += c->jl[r][k] * c->y[q][k];
			c->l[r][q] = g;
		}
	/* G = L diag(d) L^T in place */
	V v[MLS_STAR_ROWS], d[MLS_STAR_ROWS];
	for (int j = 0; j < ng; j++) {
		V gjj = c->l[j][j], dj = gjj;
		for (int q = 0; q < j; q++) {
			v[q] = c->l[j][q] * d[q];
			dj -= c->l[j][q] * v[q];
		}
		mls_m4 ok = dj > splat(w->def.singular_tol) * gjj;
		if (!(ok[0] & ok[1] & ok[2] & ok[3]) || !isfinite(hsum(dj)))
			return fail_singular(w, st, ch, &dj, &gjj, j, e);
		d[j] = dj;
		c->id[j] = 1.0 / dj;
		for (int i = j + 1; i < ng; i++) {
			V t = c->l[i][j];
			for (int q = 0; q < j; q++)
				t -= c->l[i][q] * v[q];
			c->l[i][j] = t * c->id[j];
		}
	}
	/* X = G^-1 J_h, column by column */
	for (int k = 0; k < 6; k++) {
		V t[MLS_STAR_ROWS];
		for (int r = 0; r < ng; r++)
			t[r] = c->jh[r][k];
		ldl_solve(c, t, ng);
		for (int r = 0; r < ng; r++)
			c->x[r][k] = t[r];
	}
	/* S += J_h^T X (lower triangle) */
	int n = 0;
	for (int a = 0; a < 6; a++)
		for (int b = 0; b <= a; b++, n++)
			for (int r = 0; r < ng; r++)
				S[n] += c->jh[r][a] * c->x[r][b];
	return 0;
}

static inline __attribute__((always_inline)) void chunk_down(mls_star *st, int ch,
                                                             const double *x, V bh[6],
                                                             const int ng)
{
	mls_star_chunk *c = &st->c[ch];
	const int i0 = ch * MLS_LANES;
	const double *q0 = x + st->leaf_off[i0], *q1 = x + st->leaf_off[i0 + 1],
	             *q2 = x + st->leaf_off[i0 + 2], *q3 = x + st->leaf_off[i0 + 3];
	V Q[6], cr[MLS_STAR_ROWS];
	for (int k = 0; k < 6; k++)
		Q[k] = (V){q0[k], q1[k], q2[k], q3[k]};
	for (int r = 0; r < ng; r++)
		cr[r] = st->direct ? c->cr[r]
		                   : (V){x[st->row_off[i0][r]], x[st->row_off[i0 + 1][r]],
		                         x[st->row_off[i0 + 2][r]], x[st->row_off[i0 + 3][r]]};
	for (int k = 0; k < 3; k++)
		c->u[k] = Q[k] * c->im;
	for (int a = 0; a < 3; a++)
		c->u[3 + a] = c->ma[s3(a, 0)] * Q[3] + c->ma[s3(a, 1)] * Q[4] +
		              c->ma[s3(a, 2)] * Q[5];
	V t[MLS_STAR_ROWS];
	for (int r = 0; r < ng; r++) {
		V s = c->jl[r][0] * c->u[0];
		for (int k = 1; k < 6; k++)
			s += c->jl[r][k] * c->u[k];
		t[r] = s - cr[r];
	}
	ldl_solve(c, t, ng);
	for (int r = 0; r < ng; r++)
		c->z[r] = t[r];
	for (int k = 0; k < 6; k++)
		for (int r = 0; r < ng; r++)
			bh[k] -= c->jh[r][k] * c->z[r];
}

static inline __attribute__((always_inline)) void chunk_up(mls_star *st, int ch, double *x,
                                                           const double ah[6], const int ng)
{
	mls_star_chunk *c = &st->c[ch];
	V lam[MLS_STAR_ROWS], a[6];
	for (int r = 0; r < ng; r++) {
		V s = c->z[r];
		for (int k = 0; k < 6; k++)
			s += c->x[r][k] * splat(ah[k]);
		lam[r] = s;
	}
	for (int k = 0; k < 6; k++) {
		V s = c->u[k];
		for (int r = 0; r < ng; r++)
			s -= c->y[r][k] * lam[r];
		a[k] = s;
	}
	for (int l = 0; l < MLS_LANES; l++) {
		int i = ch * MLS_LANES + l;
		double *q = x + st->leaf_off[i];
		for (int k = 0; k < 6; k++)
			q[k] = a[k][l];
		for (int r = 0; r < ng; r++)
			x[st->row_off[i][r]] = lam[r][l];
	}
}

static inline __attribute__((always_inline)) int star_factor(eng_world *w, mls_star *st,
                                                             const double Iw[3][3], const int ng,
                                                             core_err *e)
{
	V S[21];
	for (int n = 0; n < 21; n++)
		S[n] = splat(0.0);
	for (int ch = 0; ch < st->nch; ch++) {
		int r = chunk_factor(w, st, ch, S, ng, e);
		if (r < 0)
			return r;
	}
	/* the hub: M_h + S, then L diag(kd) L^T (positive definite) */
	const eng_body *hb = &w->body[st->hub];
	double(*K)[6] = st->k;
	int n = 0;
	for (int a = 0; a < 6; a++)
		for (int b = 0; b <= a; b++, n++) {
			double m = 0.0;
			if (a < 3 && a == b)
				m = hb->m;
			else if (a >= 3 && b >= 3)
				m = Iw[a - 3][b - 3];
			K[a][b] = m + hsum(S[n]);
		}
	double v[6], d[6];
	for (int j = 0; j < 6; j++) {
		double dj = K[j][j], ref = dj;
		for (int q = 0; q < j; q++) {
			v[q] = K[j][q] * d[q];
			dj -= K[j][q] * v[q];
		}
		if (!(dj > w->def.singular_tol * ref) || !isfinite(dj))
			return core_errorf(e, CORE_ENUM, "massless: singular mass matrix of body '%s'",
			                   hb->name);
		d[j] = dj;
		st->kid[j] = 1.0 / dj;
		for (int i = j + 1; i < 6; i++) {
			double t = K[i][j];
			for (int q = 0; q < j; q++)
				t -= K[i][q] * v[q];
			K[i][j] = t * st->kid[j];
		}
	}
	return 0;
}

static inline __attribute__((always_inline)) void star_solve(mls_star *st, double *x,
                                                             const int ng)
{
	V bh[6];
	for (int k = 0; k < 6; k++)
		bh[k] = splat(0.0);
	for (int ch = 0; ch < st->nch; ch++)
		chunk_down(st, ch, x, bh, ng);
	double *xh = x + st->hub_off, t[6];
	for (int k = 0; k < 6; k++) {
		t[k] = xh[k] + hsum(bh[k]);
		for (int q = 0; q < k; q++)
			t[k] -= st->k[k][q] * t[q];
	}
	for (int k = 5; k >= 0; k--) {
		t[k] *= st->kid[k];
		for (int q = k + 1; q < 6; q++)
			t[k] -= st->k[q][k] * t[q];
	}
	for (int k = 0; k < 6; k++)
		xh[k] = t[k];
	for (int ch = 0; ch < st->nch; ch++)
		chunk_up(st, ch, x, t, ng);
}

MLS_CLONES int mls_star_factor(eng_world *w, mls_star *st, const double Iw_hub[3][3],
                                core_err *e)
{
	switch (st->ng) {
	case 5:
		return star_factor(w, st, Iw_hub, 5, e);
	case 6:
		return star_factor(w, st, Iw_hub, 6, e);
	default:
		return star_factor(w, st, Iw_hub, st->ng, e);
	}
}

MLS_CLONES void mls_star_solve(mls_star *st, double *x)
{
	switch (st->ng) {
	case 5:
		star_solve(st, x, 5);
		break;
	case 6:
		star_solve(st, x, 6);
		break;
	default:
		star_solve(st, x, st->ng);
		break;
	}
}

/* ---- direct rows ---------------------------------------------------------- */

/* r = R p, R the same for every lane (the hub) or a lane each */
static inline __attribute__((always_inline)) void mv3(V r[3], V R[3][3], const V p[3])
{
	for (int a = 0; a < 3; a++)
		r[a] = R[a][0] * p[0] + R[a][1] * p[1] + R[a][2] * p[2];
}

static inline __attribute__((always_inline)) void cross3v(V r[3], const V a[3], const V b[3])
{
	V x = a[1] * b[2] - a[2] * b[1];
	V y = a[2] * b[0] - a[0] * b[2];
	V z = a[0] * b[1] - a[1] * b[0];
	r[0] = x;
	r[1] = y;
	r[2] = z;
}

static inline __attribute__((always_inline)) void hub_frame(const eng_body *hb, V R[3][3],
                                                            V x[3], V v[3], V om[3])
{
	for (int a = 0; a < 3; a++) {
		for (int b = 0; b < 3; b++)
			R[a][b] = splat(hb->R[a][b]);
		x[a] = splat(hb->x[a]);
		v[a] = splat(hb->v[a]);
		om[a] = splat(hb->w[a]);
	}
}

static inline __attribute__((always_inline)) void
leaf_frame(const eng_world *w, const mls_star *st, int ch, V R[3][3], V x[3], V v[3], V om[3])
{
	const int i0 = ch * MLS_LANES;
	const eng_body *b0 = &w->body[st->leaf[i0]], *b1 = &w->body[st->leaf[i0 + 1]],
	               *b2 = &w->body[st->leaf[i0 + 2]], *b3 = &w->body[st->leaf[i0 + 3]];
	for (int a = 0; a < 3; a++) {
		for (int b = 0; b < 3; b++)
			R[a][b] = (V){b0->R[a][b], b1->R[a][b], b2->R[a][b], b3->R[a][b]};
		x[a] = (V){b0->x[a], b1->x[a], b2->x[a], b3->x[a]};
		v[a] = (V){b0->v[a], b1->v[a], b2->v[a], b3->v[a]};
		om[a] = (V){b0->w[a], b1->w[a], b2->w[a], b3->w[a]};
	}
}

/* the slide travel of row r in each lane (0 where the row does not slide) */
static inline __attribute__((always_inline)) void slide_of(const eng_world *w,
                                                           const mls_star *st, int ch, int r,
                                                           double back_s, V *sp, V *sv)
{
	for (int l = 0; l < MLS_LANES; l++) {
		int i = ch * MLS_LANES + l;
		double p = 0.0, v = 0.0;
		if (st->slides[i][r]) {
			const eng_joint *j = &w->joint[st->joint[i][r]];
			p = j->slide_pos - back_s * j->slide_vel;
			v = j->slide_vel;
		}
		(*sp)[l] = p;
		(*sv)[l] = v;
	}
}

/* The distance row of constraint.c (row_distance), lane by lane: with
 * d = P_leaf - P_hub the leaf's block is (d, r_leaf x d) / L and the hub's
 * -(d, r_hub x d) / L whichever end is the joint's body a (d changes sign
 * with the order, and so does each block: the same values). */
static inline __attribute__((always_inline)) void star_rows(eng_world *w, mls_star *st,
                                                            const int ng)
{
	const eng_body *hb = &w->body[st->hub];
	const double h = w->def.dt_s, ih = 1.0 / h;
	const double b2 = w->def.baumgarte_beta_1_s * w->def.baumgarte_beta_1_s;
	V Rh[3][3], xh[3], vh[3], wh[3];
	hub_frame(hb, Rh, xh, vh, wh);
	for (int ch = 0; ch < st->nch; ch++) {
		mls_star_chunk *c = &st->c[ch];
		V Rl[3][3], xl[3], vl[3], wl[3];
		leaf_frame(w, st, ch, Rl, xl, vl, wl);
		for (int r = 0; r < ng; r++) {
			V sp, sv, p[3], rh[3], rl[3], t[3], u[3], d[3], dd[3];
			slide_of(w, st, ch, r, h, &sp, &sv);
			for (int k = 0; k < 3; k++)
				p[k] = c->ph[r][k] + sp * c->us[r][k];
			mv3(rh, Rh, p);
			mv3(u, Rh, c->us[r]);
			cross3v(t, wh, rh);
			V Ph[3], Pdh[3], Pl[3], Pdl[3];
			for (int k = 0; k < 3; k++) {
				Ph[k] = xh[k] + rh[k];
				Pdh[k] = vh[k] + t[k];
				Pdh[k] += sv * u[k];
			}
			mv3(rl, Rl, c->pl[r]);
			cross3v(t, wl, rl);
			for (int k = 0; k < 3; k++) {
				Pl[k] = xl[k] + rl[k];
				Pdl[k] = vl[k] + t[k];
				d[k] = Pl[k] - Ph[k];
				dd[k] = Pdl[k] - Pdh[k];
			}
			const V il = c->ilen[r], L = c->len[r];
			for (int k = 0; k < 3; k++) {
				c->jl[r][k] = d[k] * il;
				c->jh[r][k] = -d[k] * il;
			}
			cross3v(t, rl, d);
			for (int k = 0; k < 3; k++)
				c->jl[r][3 + k] = t[k] * il;
			cross3v(t, rh, d);
			for (int k = 0; k < 3; k++)
				c->jh[r][3 + k] = -t[k] * il;
			V ph = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - L * L) * 0.5 * il;
			V pd = (d[0] * dd[0] + d[1] * dd[1] + d[2] * dd[2]) * il;
			c->cr[r] = -pd * ih - b2 * ph;
		}
	}
}

/* eng_joint_phi of constraint.c for the direct rows, lane by lane */
static inline __attribute__((always_inline)) void
star_phi(const eng_world *w, mls_star *st, double *viol, int *worst, const int ng)
{
	const eng_body *hb = &w->body[st->hub];
	V Rh[3][3], xh[3], vh[3], wh[3];
	hub_frame(hb, Rh, xh, vh, wh);
	double v = 0.0;
	int wj = -1;
	for (int ch = 0; ch < st->nch; ch++) {
		mls_star_chunk *c = &st->c[ch];
		V Rl[3][3], xl[3], vl[3], wl[3];
		leaf_frame(w, st, ch, Rl, xl, vl, wl);
		for (int r = 0; r < ng; r++) {
			V sp, sv, p[3], rh[3], rl[3], d[3];
			slide_of(w, st, ch, r, 0.0, &sp, &sv);
			for (int k = 0; k < 3; k++)
				p[k] = c->ph[r][k] + sp * c->us[r][k];
			mv3(rh, Rh, p);
			mv3(rl, Rl, c->pl[r]);
			for (int k = 0; k < 3; k++)
				d[k] = (xl[k] + rl[k]) - (xh[k] + rh[k]);
			const V L = c->len[r];
			V ph = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - L * L) * 0.5 / L;
			c->cr[r] = -ph;
			for (int l = 0; l < MLS_LANES; l++) {
				double a = fabs(ph[l]);
				if (!(a <= v)) {
					v = a;
					wj = st->joint[ch * MLS_LANES + l][r];
				}
			}
		}
	}
	*viol = v;
	*worst = wj;
}

MLS_CLONES void mls_star_rows(eng_world *w, mls_star *st)
{
	if (st->ng == 5)
		star_rows(w, st, 5);
	else
		star_rows(w, st, st->ng);
}

MLS_CLONES void mls_star_phi(const eng_world *w, mls_star *st, double *viol, int *worst)
{
	if (st->ng == 5)
		star_phi(w, st, viol, worst, 5);
	else
		star_phi(w, st, viol, worst, st->ng);
}

void mls_star_row_jac(const eng_world *w, const mls_star *st, int row, int on_b, double j[6])
{
	const int i = st->row_leaf[row], r = st->row_r[row];
	const mls_star_chunk *c = &st->c[i / MLS_LANES];
	const eng_joint *jt = &w->joint[st->joint[i][r]];
	const int leaf = (on_b ? jt->b : jt->a) == st->leaf[i];
	for (int k = 0; k < 6; k++)
		j[k] = leaf ? c->jl[r][k][i % MLS_LANES] : c->jh[r][k][i % MLS_LANES];
}

/* ---- integration of the leaves -------------------------------------------- */

static inline __attribute__((always_inline)) void
star_integrate(eng_world *w, const mls_star *st, const double *x, const int projection)
{
	const double h = w->def.dt_s, ih = 1.0 / h;
	for (int ch = 0; ch < st->nch; ch++) {
		const int i0 = ch * MLS_LANES;
		eng_body *bd[MLS_LANES];
		const double *a[MLS_LANES];
		for (int l = 0; l < MLS_LANES; l++) {
			bd[l] = &w->body[st->leaf[i0 + l]];
			a[l] = x + st->leaf_off[i0 + l];
		}
		V A[6], P[3], Vl[3], W[3], q[4];
		for (int k = 0; k < 6; k++)
			A[k] = (V){a[0][k], a[1][k], a[2][k], a[3][k]};
		for (int k = 0; k < 3; k++) {
			P[k] = (V){bd[0]->x[k], bd[1]->x[k], bd[2]->x[k], bd[3]->x[k]};
			Vl[k] = (V){bd[0]->v[k], bd[1]->v[k], bd[2]->v[k], bd[3]->v[k]};
			W[k] = (V){bd[0]->w[k], bd[1]->w[k], bd[2]->w[k], bd[3]->w[k]};
		}
		for (int k = 0; k < 4; k++)
			q[k] = (V){bd[0]->q[k], bd[1]->q[k], bd[2]->q[k], bd[3]->q[k]};
		V dth[3];
		if (!projection) { /* as eng_mls_step's loop for one body */
			for (int k = 0; k < 3; k++) {
				Vl[k] += h * A[k];
				W[k] += h * A[3 + k];
				P[k] += h * Vl[k];
				dth[k] = W[k] * h;
			}
		} else {
			for (int k = 0; k < 3; k++) {
				P[k] = P[k] + A[k];
				dth[k] = A[3 + k];
			}
		}
		/* eng_quat_rotate: q <- normalise(q + (0, dth / 2) q) */
		V p0 = splat(0.0), p1 = 0.5 * dth[0], p2 = 0.5 * dth[1], p3 = 0.5 * dth[2];
		V d0 = p0 * q[0] - p1 * q[1] - p2 * q[2] - p3 * q[3];
		V d1 = p0 * q[1] + p1 * q[0] + p2 * q[3] - p3 * q[2];
		V d2 = p0 * q[2] - p1 * q[3] + p2 * q[0] + p3 * q[1];
		V d3 = p0 * q[3] + p1 * q[2] - p2 * q[1] + p3 * q[0];
		q[0] += d0;
		q[1] += d1;
		q[2] += d2;
		q[3] += d3;
		V n = splat(0.0);
		for (int k = 0; k < 4; k++)
			n += q[k] * q[k];
		n = 1.0 / (V){sqrt(n[0]), sqrt(n[1]), sqrt(n[2]), sqrt(n[3])};
		for (int k = 0; k < 4; k++)
			q[k] *= n;
		if (projection)
			for (int k = 0; k < 3; k++) {
				Vl[k] += ih * A[k];
				W[k] += ih * A[3 + k];
			}
		/* eng_quat_to_rot */
		V qw = q[0], qx = q[1], qy = q[2], qz = q[3], R[3][3];
		R[0][0] = 1 - 2 * (qy * qy + qz * qz);
		R[0][1] = 2 * (qx * qy - qw * qz);
		R[0][2] = 2 * (qx * qz + qw * qy);
		R[1][0] = 2 * (qx * qy + qw * qz);
		R[1][1] = 1 - 2 * (qx * qx + qz * qz);
		R[1][2] = 2 * (qy * qz - qw * qx);
		R[2][0] = 2 * (qx * qz - qw * qy);
		R[2][1] = 2 * (qy * qz + qw * qx);
		R[2][2] = 1 - 2 * (qx * qx + qy * qy);
		for (int l = 0; l < MLS_LANES; l++) {
			eng_body *b = bd[l];
			for (int k = 0; k < 3; k++) {
				b->x[k] = P[k][l];
				b->v[k] = Vl[k][l];
				b->w[k] = W[k][l];
			}
			for (int k = 0; k < 4; k++)
				b->q[k] = q[k][l];
			for (int r = 0; r < 3; r++)
				for (int c = 0; c < 3; c++)
					b->R[r][c] = R[r][c][l];
		}
	}
}

MLS_CLONES void mls_star_integrate(eng_world *w, const mls_star *st, const double *x,
                                   int projection)
{
	if (projection)
		star_integrate(w, st, x, 1);
	else
		star_integrate(w, st, x, 0);
}

/* ---- the leaves' forces ----------------------------------------------------- */

static inline __attribute__((always_inline)) void star_body_rhs(const eng_world *w,
                                                                const mls_star *st, double *x)
{
	const double *g = w->def.gravity_m_s2;
	for (int ch = 0; ch < st->nch; ch++) {
		const mls_star_chunk *c = &st->c[ch];
		V R[3][3], xl[3], vl[3], om[3], u[3], t[3], Iw[3], gy[3];
		leaf_frame(w, st, ch, R, xl, vl, om);
		/* I_world w = R I_body R^T w */
		for (int a = 0; a < 3; a++)
			u[a] = R[0][a] * om[0] + R[1][a] * om[1] + R[2][a] * om[2];
		for (int a = 0; a < 3; a++)
			t[a] = c->ib[a][0] * u[0] + c->ib[a][1] * u[1] + c->ib[a][2] * u[2];
		mv3(Iw, R, t);
		cross3v(gy, om, Iw);
		for (int l = 0; l < MLS_LANES; l++) {
			const int i = ch * MLS_LANES + l;
			const eng_body *bd = &w->body[st->leaf[i]];
			double *q = x + st->leaf_off[i];
			for (int k = 0; k < 3; k++) {
				q[k] = bd->f[k] + bd->m * g[k];
				q[3 + k] = bd->t[k] - gy[k][l];
			}
		}
	}
}

MLS_CLONES void mls_star_body_rhs(const eng_world *w, const mls_star *st, double *x)
{
	star_body_rhs(w, st, x);
}

/* ---- springs ------------------------------------------------------------------ */

/* eng_springs_apply of world.c in lanes: with e the unit vector from the hub
 * end to the leaf end, the spring force F (+ apart) acts as F e on the leaf
 * and -F e on the hub, whichever end is the spring's body a. */
static inline __attribute__((always_inline)) void star_springs(eng_world *w, const mls_star *st)
{
	eng_body *hb = &w->body[st->hub];
	V Rh[3][3], xh[3], vh[3], wh[3];
	hub_frame(hb, Rh, xh, vh, wh);
	double len[ENG_MAX_SPRINGS], F[ENG_MAX_SPRINGS];
	V E[MLS_STAR_CH][3], RH[MLS_STAR_CH][3], RL[MLS_STAR_CH][3];
	for (int ch = 0; ch < st->nch; ch++) {
		const mls_star_chunk *c = &st->c[ch];
		V Rl[3][3], xl[3], vl[3], wl[3], t[3], d[3], dv[3];
		leaf_frame(w, st, ch, Rl, xl, vl, wl);
		mv3(RH[ch], Rh, c->sph);
		mv3(RL[ch], Rl, c->spl);
		cross3v(t, wh, RH[ch]);
		V th[3] = {t[0], t[1], t[2]};
		cross3v(t, wl, RL[ch]);
		for (int k = 0; k < 3; k++) {
			d[k] = (xl[k] + RL[ch][k]) - (xh[k] + RH[ch][k]);
			dv[k] = (vl[k] + t[k]) - (vh[k] + th[k]);
		}
		V l = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
		l = (V){sqrt(l[0]), sqrt(l[1]), sqrt(l[2]), sqrt(l[3])};
		V il = 1.0 / l;
		for (int k = 0; k < 3; k++)
			E[ch][k] = d[k] * il;
		V ld = dv[0] * E[ch][0] + dv[1] * E[ch][1] + dv[2] * E[ch][2];
		V f = c->sk * (c->sl0 - l) + c->spre - c->sc * ld;
		for (int ln = 0; ln < MLS_LANES; ln++) {
			const int s = st->spring_of[ch * MLS_LANES + ln];
			w->spring[s].length = len[s] = l[ln];
			w->spring[s].force = F[s] = f[ln];
		}
	}
	eng_couples_add(w, len, F);
	double fh[3] = {0, 0, 0}, th[3] = {0, 0, 0};
	for (int ch = 0; ch < st->nch; ch++) {
		V f = {F[st->spring_of[ch * MLS_LANES]], F[st->spring_of[ch * MLS_LANES + 1]],
		       F[st->spring_of[ch * MLS_LANES + 2]], F[st->spring_of[ch * MLS_LANES + 3]]};
		V fl[3], tl[3], tq[3];
		for (int k = 0; k < 3; k++)
			fl[k] = E[ch][k] * f;
		cross3v(tl, RL[ch], fl);
		cross3v(tq, RH[ch], fl); /* the hub's, negated below */
		for (int ln = 0; ln < MLS_LANES; ln++) {
			eng_body *b = &w->body[st->leaf[ch * MLS_LANES + ln]];
			for (int k = 0; k < 3; k++) {
				b->f[k] += fl[k][ln];
				b->t[k] += tl[k][ln];
			}
		}
		for (int k = 0; k < 3; k++) {
			fh[k] += hsum(fl[k]);
			th[k] += hsum(tq[k]);
		}
	}
	for (int k = 0; k < 3; k++) {
		hb->f[k] -= fh[k];
		hb->t[k] -= th[k];
	}
}

MLS_CLONES void mls_star_springs(eng_world *w, const mls_star *st)
{
	star_springs(w, st);
}

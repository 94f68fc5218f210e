/* bench_tires: cost of one veh_tire_forces() call, one veh_tire_forces4() call
 * (four tyres) and one veh_road_query(),
 * min/median/max over repetitions (a command, not a test: no timing is
 * asserted). Usage: bench_tires [repetitions, default 51] */
#include "core.h"
#include "road.h"
#include "tire.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { CALLS = 20000 };

static volatile double sink;

static double run_tire(const veh_tire_def *d, int combined)
{
	veh_tire_state st;
	veh_tire_state_init(&st);
	veh_tire_input in;
	memset(&in, 0, sizeof in);
	in.vx_m_s = 20.0;
	in.fz_n = 4000.0;
	in.mu_scale = 1.0;
	in.dt_s = 1e-3;
	veh_tire_output o;
	double acc = 0.0;
	long long t0 = core_now_ns();
	for (int i = 0; i < CALLS; i++) {
		in.vy_m_s = 1.5 * ((i & 63) - 32) / 32.0;
		in.omega_rad_s = combined ? 20.0 / 0.31 * (1.0 + 0.001 * (i & 31)) : 0.0;
		veh_tire_forces(d, &st, &in, &o);
		acc += o.fy_n + o.mz_nm;
	}
	long long t1 = core_now_ns();
	sink = acc;
	return (double)(t1 - t0) / CALLS;
}

/* four tyres (defs d[0..3]) in one veh_tire_forces4 call, ns per call of four */
static double run_tire4(const veh_tire_pack4 *pk, int combined)
{
	veh_tire_state st[4];
	veh_tire_input in[4];
	veh_tire_output o[4];
	memset(in, 0, sizeof in);
	for (int w = 0; w < 4; w++) {
		veh_tire_state_init(&st[w]);
		in[w].vx_m_s = 20.0;
		in[w].fz_n = 3600.0 + 200.0 * w;
		in[w].mu_scale = 1.0;
		in[w].dt_s = 1e-3;
	}
	double acc = 0.0;
	long long t0 = core_now_ns();
	for (int i = 0; i < CALLS; i++) {
		for (int w = 0; w < 4; w++) {
			in[w].vy_m_s = 1.5 * (((i + 5 * w) & 63) - 32) / 32.0;
			in[w].omega_rad_s =
			        combined ? 20.0 / 0.31 * (1.0 + 0.001 * ((i + w) & 31)) : 0.0;
		}
		veh_tire_forces4(pk, st, in, o, NULL);
		acc += o[0].fy_n + o[3].mz_nm;
	}
	long long t1 = core_now_ns();
	sink = acc;
	return (double)(t1 - t0) / CALLS;
}

static double run_road(const veh_road *r)
{
	veh_road_point p;
	double acc = 0.0;
	long long t0 = core_now_ns();
	for (int i = 0; i < CALLS; i++) {
		veh_road_query(r, 0.01 * i, -4.0 + 0.0004 * (i & 1023), &p);
		acc += p.height_m + p.mu;
	}
	long long t1 = core_now_ns();
	sink = acc;
	return (double)(t1 - t0) / CALLS;
}

int main(int argc, char **argv)
{
	int reps = argc > 1 ? atoi(argv[1]) : 51;
	if (reps < 3 || reps > 100000) {
		fprintf(stderr, "bench_tires: repetitions must be in [3, 100000]\n");
		return 2;
	}
	veh_tire_def lin = veh_tire_linear_def(8000.0);
	veh_tire_def mf = veh_tire_default_def();
	veh_tire_def mf0 = mf;
	mf0.relaxation_length_m = mf0.long_relaxation_length_m = 0.0;
	veh_road_def road = veh_road_default_def();
	road.right_edge.enabled = 1;
	road.n_patches = 4;
	for (int i = 0; i < 4; i++)
		road.patches[i] = (veh_road_patch){50.0 * i, 50.0 * i + 20.0, -3.0, 0.0, 0.3};
	struct {
		const char *name;
		const veh_tire_def *d;
		int combined;
	} cfg[] = {
	        {"linear, pure lateral", &lin, 0},
	        {"MF, pure lateral, no relaxation", &mf0, 0},
	        {"MF, combined slip + relaxation", &mf, 1},
	};
	const veh_tire_def *lin4[4] = {&lin, &lin, &lin, &lin};
	const veh_tire_def *mf4[4] = {&mf, &mf, &mf, &mf};
	const veh_tire_def *mf04[4] = {&mf0, &mf0, &mf0, &mf0};
	veh_tire_pack4 pk[3];
	veh_tire_pack4_init(&pk[0], lin4);
	veh_tire_pack4_init(&pk[1], mf04);
	veh_tire_pack4_init(&pk[2], mf4);
	struct {
		const char *name;
		int combined;
	} cfg4[] = {
	        {"4 x linear, pure lateral (forces4)", 0},
	        {"4 x MF, pure lat., no relax (forces4)", 0},
	        {"4 x MF, combined + relax (forces4)", 1},
	};
	double *s = malloc(sizeof(double) * (size_t)reps);
	if (!s)
		return 1;
	printf("bench_tires: %d repetitions of %d calls, ns per call\n", reps, CALLS);
	printf("%-38s %8s %8s %8s\n", "case", "min", "median", "max");
	for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++) {
		for (int r = 0; r < reps; r++)
			s[r] = run_tire(cfg[c].d, cfg[c].combined);
		core_stats st = core_stats_compute(s, (size_t)reps);
		printf("%-38s %8.1f %8.1f %8.1f\n", cfg[c].name, st.min, st.median, st.max);
	}
	for (size_t c = 0; c < sizeof cfg4 / sizeof cfg4[0]; c++) {
		for (int r = 0; r < reps; r++)
			s[r] = run_tire4(&pk[c], cfg4[c].combined);
		core_stats st = core_stats_compute(s, (size_t)reps);
		printf("%-38s %8.1f %8.1f %8.1f\n", cfg4[c].name, st.min, st.median, st.max);
	}
	for (int r = 0; r < reps; r++)
		s[r] = run_road(&road);
	core_stats st = core_stats_compute(s, (size_t)reps);
	printf("%-38s %8.1f %8.1f %8.1f\n", "veh_road_query (edge + 4 patches)", st.min, st.median,
	       st.max);
	free(s);
	return 0;
}

/*
 * The machine's own stalls: a bare loop that reads CLOCK_MONOTONIC as fast
 * as it can, on the servo's CPU, and counts the gaps between consecutive
 * readings. `steerlab timing --baseline` runs it under SCHED_FIFO whatever
 * the servo's policy: under normal scheduling a loop that never sleeps
 * shares its CPU with every other runnable task (a sleeping servo thread
 * does not: the scheduler favours it when it wakes), so its gaps would be
 * the policy's cost, not the machine's. A gap is time the
 * thread did not run although it never slept: an interrupt, a kernel
 * thread, another task, or (in a virtual machine) the host taking the
 * virtual CPU away. No servo loop on the same machine can do better than
 * this loop, so its gaps are the misses the machine forces.
 *
 * Gaps are held against the loop's period (hap_gaps): besides the largest
 * gap and the number of gaps longer than the period, the counter lays the
 * loop's deadline grid (one deadline every period from the first reading)
 * on the readings and counts the deadlines an ideal loop, one that needs no
 * time for its work and never sleeps, would have missed: a deadline d that
 * falls in a gap (a, b) is missed when the loop, running again at b, is
 * past the next deadline, b > d + period (the servo loop's own definition,
 * servo.c). A gap of g costs about g / period - 1 deadlines.
 *
 * SCHED_FIFO: a FIFO thread that never sleeps is stopped by the kernel's
 * RT throttling for the rest of each second once it has used
 * sched_rt_runtime_us of it (950 ms by default), a 50 ms stall the loop
 * would cause itself. So the loop reads in bursts (burst_s, 0.2 s) with a
 * rest (rest_s, 0.05 s: 80 % of the CPU) between them, and covers
 * duration_s of reading time in all; a rest is not a gap (hap_gaps_break).
 */
#include "haptics.h"
#include "rt_thread.h"

#include <errno.h>
#include <string.h>
#include <time.h>

void hap_gaps_init(hap_gaps *g, long long period_ns)
{
	memset(g, 0, sizeof *g);
	g->period_ns = period_ns;
	g->last_ns = -1;
}

void hap_gaps_break(hap_gaps *g)
{
	g->last_ns = -1;
}

void hap_gaps_add(hap_gaps *g, long long t_ns)
{
	g->reads++;
	if (!g->started) {
		g->started = 1;
		g->grid0_ns = t_ns;
	}
	if (g->last_ns < 0) {
		g->last_ns = t_ns;
		return;
	}
	long long a = g->last_ns, b = t_ns, p = g->period_ns;
	g->last_ns = t_ns;
	if (b <= a)
		return;
	long long gap = b - a;
	g->span_ns += gap;
	if (gap > g->max_gap_ns)
		g->max_gap_ns = gap;
	if (gap > p)
		g->over_period++;
	if (gap > 1000000)
		g->over_1ms++;
	/* deadlines d = grid0 + k·p with a < d and d + p < b */
	long long x = b - p - g->grid0_ns;
	if (x <= 0)
		return;
	long long k_lo = (a - g->grid0_ns) / p + 1; /* a >= grid0 */
	long long k_hi = (x - 1) / p;
	if (k_hi >= k_lo)
		g->forced_misses += (uint64_t)(k_hi - k_lo + 1);
}

hap_baseline_def hap_baseline_default_def(void)
{
	hap_baseline_def d;
	memset(&d, 0, sizeof d);
	d.duration_s = 10.0;
	d.rt_priority = 80;
	d.cpu = -1;
	d.burst_s = 0.2;
	d.rest_s = 0.05;
	return d;
}

typedef struct baseline_run {
	const hap_baseline_def *def;
	hap_gaps *const *gaps;
	int n;
} baseline_run;

static void sleep_s(double s)
{
	struct timespec ts;
	ts.tv_sec = (time_t)s;
	ts.tv_nsec = (long)((s - (double)ts.tv_sec) * 1e9);
	while (nanosleep(&ts, &ts) == -1 && errno == EINTR) {
	}
}

static void *baseline_thread(void *arg)
{
	baseline_run *r = arg;
	const hap_baseline_def *d = r->def;
	sleep_s(0.01); /* settle on the CPU it was pinned to */
	long long total = (long long)(d->duration_s * 1e9);
	long long burst = d->burst_s > 0.0 ? (long long)(d->burst_s * 1e9) : total;
	long long covered = 0;
	while (covered < total) {
		long long len = total - covered < burst ? total - covered : burst;
		long long t0 = core_now_ns(), t = t0;
		for (int i = 0; i < r->n; i++)
			hap_gaps_break(r->gaps[i]);
		while (t - t0 < len) {
			t = core_now_ns();
			for (int i = 0; i < r->n; i++)
				hap_gaps_add(r->gaps[i], t);
		}
		covered += t - t0;
		if (covered < total && d->rest_s > 0.0)
			sleep_s(d->rest_s);
	}
	return NULL;
}

int hap_baseline_run(const hap_baseline_def *def, hap_gaps *const *gaps, int n, int *rt_ok,
                     char *msg, size_t cap, core_err *e)
{
	if (!(def->duration_s > 0.0) || def->burst_s < 0.0 || def->rest_s < 0.0)
		return core_errorf(e, CORE_ERANGE, "baseline: duration %g s, burst %g s, rest %g s",
		                   def->duration_s, def->burst_s, def->rest_s);
	if (def->rt_priority > 0 && def->burst_s <= 0.0)
		return core_errorf(e, CORE_EINVAL,
		                   "baseline: SCHED_FIFO without rests would be RT-throttled");
	baseline_run r = {def, gaps, n};
	pthread_t th;
	int ok = 0;
	if (msg && cap)
		msg[0] = '\0';
	char scratch[160] = "";
	int rc = hap_rt_thread_start(&th, baseline_thread, &r, def->rt_priority, def->cpu, &ok,
	                             msg && cap ? msg : scratch, msg && cap ? cap : sizeof scratch);
	if (rc != 0)
		return core_errorf(e, CORE_EINVAL, "baseline: cannot create thread: %s",
		                   strerror(rc));
	pthread_join(th, NULL);
	if (rt_ok)
		*rt_ok = ok;
	return 0;
}

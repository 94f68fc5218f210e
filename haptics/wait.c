/*
 * Waiting for a deadline: plain sleep, or the hybrid wait (sleep, then spin).
 *
 * A thread that sleeps to an absolute deadline (clock_nanosleep with
 * TIMER_ABSTIME) wakes when the kernel's timer interrupt fires and the
 * scheduler runs it: on a stock kernel, and more so in a virtual machine
 * whose virtual CPU is itself a host thread, that wake-up can be tens of
 * microseconds to milliseconds late. The hybrid wait sleeps only until a
 * margin before the deadline (spin_ns) and then reads the clock in a busy
 * loop until the deadline: a wake-up up to spin_ns late still starts the
 * period on time. The price is CPU: the thread spends up to spin_ns of
 * every period spinning, so spin_ns is bounded (HAP_SPIN_MAX_FRACTION of
 * the period): a SCHED_FIFO thread that never sleeps would run into the
 * kernel's RT throttling (sched_rt_runtime_us, 95 % of each second by
 * default) and be stopped for the rest of the second, and the other work
 * on its CPU (kernel threads, interrupts' bottom halves) would starve.
 *
 * The spin loop only reads the clock: no PAUSE instruction, because in a
 * virtual machine a loop of PAUSEs can make the hypervisor take the virtual
 * CPU away (pause-loop exiting), the very stall the spin is there to avoid.
 *
 * The wait reads time through a hap_clock so tests can inject a fake clock
 * (tests/test_haptics.c: wait_* cases); the servo thread uses
 * hap_clock_monotonic().
 */
#include "haptics.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static long long mono_now_ns(void *ctx)
{
	(void)ctx;
	return core_now_ns();
}

static void mono_sleep_until_ns(void *ctx, long long t_ns)
{
	(void)ctx;
	struct timespec ts;
	ts.tv_sec = (time_t)(t_ns / 1000000000LL);
	ts.tv_nsec = (long)(t_ns % 1000000000LL);
	/* EINTR (a signal) returns early: hap_wait_until looks at the clock
	 * again and sleeps the rest. */
	clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
}

const hap_clock *hap_clock_monotonic(void)
{
	static const hap_clock c = {mono_now_ns, mono_sleep_until_ns, NULL};
	return &c;
}

long long hap_wait_until(const hap_clock *c, long long deadline_ns, long long spin_ns,
                         hap_wait_result *r)
{
	long long target = spin_ns > 0 ? deadline_ns - spin_ns : deadline_ns;
	/* Sleep phase: to the target, again after an early return, so the spin
	 * phase never starts before the target (the CPU bound above). */
	long long t = c->now_ns(c->ctx);
	while (t < target) {
		c->sleep_until_ns(c->ctx, target);
		t = c->now_ns(c->ctx);
	}
	long long woke = t;
	/* Spin phase: to the deadline. A sleep that overshot the deadline skips it. */
	long long spins = 0;
	while (t < deadline_ns) {
		t = c->now_ns(c->ctx);
		spins++;
	}
	if (r) {
		r->woke_ns = woke;
		r->end_ns = t;
		r->spins = spins;
	}
	return t;
}

long long hap_spin_default_ns(double rate_hz)
{
	/* Measured on the development VM (docs/BENCHMARKS.md ## haptics): see
	 * docs/rig.md "Real time" for the choice. */
	if (!(rate_hz >= HAP_SPIN_DEFAULT_FROM_HZ))
		return 0;
	return (long long)llround(HAP_SPIN_DEFAULT_FRACTION * 1e9 / rate_hz);
}

long long hap_spin_max_ns(double rate_hz)
{
	return (long long)floor(HAP_SPIN_MAX_FRACTION * 1e9 / rate_hz);
}

int hap_spin_parse(const char *flag, const char *text, double rate_hz, long long *spin_ns,
                   core_err *e)
{
	if (!strcmp(text, "auto")) {
		*spin_ns = hap_spin_default_ns(rate_hz);
		return 0;
	}
	char *end;
	errno = 0;
	double us = strtod(text, &end);
	if (errno || end == text || *end || !isfinite(us) || us < 0.0)
		return core_errorf(e, CORE_EINVAL,
		                   "%s '%s': expected microseconds (a number >= 0) or auto", flag,
		                   text);
	long long ns = (long long)llround(us * 1e3);
	long long max_ns = hap_spin_max_ns(rate_hz);
	if (ns > max_ns)
		return core_errorf(e, CORE_ERANGE,
		                   "%s '%s': more than %.1f us, %.0f%% of the %.1f us period at %g "
		                   "Hz (the servo thread must sleep the rest of every period)",
		                   flag, text, (double)max_ns * 1e-3, 100.0 * HAP_SPIN_MAX_FRACTION,
		                   1e6 / rate_hz, rate_hz);
	*spin_ns = ns;
	return 0;
}

/*
 * The servo loop.
 *
 * Threading: hap_servo_start() creates one thread, SCHED_FIFO where the
 * process may (root or CAP_SYS_NICE or an rtprio rlimit; otherwise it says
 * why and runs under normal scheduling), locks memory (mlockall) and
 * pre-faults its stack. The thread waits for absolute deadlines: deadline
 * k is t0 + k·period, so timing errors never accumulate. The wait
 * (hap_wait_until, wait.c) sleeps with clock_nanosleep(CLOCK_MONOTONIC,
 * TIMER_ABSTIME), to the deadline or, with a spin margin (spin_ns), to the
 * margin before it and then spins on the clock to the deadline.
 *
 * Bookkeeping, the same with or without spinning: the latency of a period
 * is the end of its wait minus its deadline; a deadline is missed when
 * the period's work finishes after the next deadline. A wake-up later
 * than the next deadline counts every deadline it skipped and runs the
 * period for the last of them; work that ends after the next deadline
 * counts the deadlines it ran past; either way the loop resynchronises to
 * the next deadline still ahead, and the misses reach the safety filter's
 * overrun bucket (repeated misses are a fault) in the period that follows
 * them.
 *
 * One period is hap_servo_step(), which is deterministic given the device
 * and the model, so tests drive it with a fake clock. Other threads reach
 * the servo thread only through atomics (e-stop, re-arm, stop) and the
 * sample ring; nothing on this path allocates, locks or does file I/O.
 */
#include "haptics.h"
#include "rt_thread.h"

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>
#include <time.h>

hap_servo_def hap_servo_default_def(void)
{
	hap_servo_def d;
	memset(&d, 0, sizeof d);
	d.rate_hz = 1000.0;
	d.safety = hap_safety_default_def();
	d.compensate = 1;
	d.rt_priority = 80;
	d.cpu = -1;
	d.lock_memory = 1;
	d.spin_ns = HAP_SPIN_AUTO;
	d.arm_on_start = 1;
	return d;
}

int hap_servo_init(hap_servo *s, const hap_servo_def *def, core_err *e)
{
	memset(s, 0, sizeof *s);
	if (!def->dev || !def->dev->ops || !def->dev->ops->read || !def->dev->ops->command ||
	    !def->dev->ops->enable || !def->dev->ops->disable)
		return core_errorf(e, CORE_EINVAL, "servo: no device (or its ops are incomplete)");
	if (!def->model)
		return core_errorf(e, CORE_EINVAL, "servo: no model function");
	if (!(def->rate_hz >= 50.0 && def->rate_hz <= 20000.0))
		return core_errorf(e, CORE_ERANGE, "servo: rate %g Hz out of range [50, 20000]",
		                   def->rate_hz);
	if (def->safety.watchdog_periods < 1)
		return core_errorf(e, CORE_ERANGE, "servo: watchdog_periods must be >= 1");
	long long spin_max = hap_spin_max_ns(def->rate_hz);
	long long spin =
	        def->spin_ns == HAP_SPIN_AUTO ? hap_spin_default_ns(def->rate_hz) : def->spin_ns;
	if (spin < 0 || spin > spin_max)
		return core_errorf(e, CORE_ERANGE,
		                   "servo: spin margin %lld ns out of range [0, %lld] at %g Hz (at "
		                   "most %.0f%% of the period: the thread must sleep the rest)",
		                   def->spin_ns, spin_max, def->rate_hz,
		                   100.0 * HAP_SPIN_MAX_FRACTION);
	s->def = *def;
	s->dt_s = 1.0 / def->rate_hz;
	s->period_ns = (long long)llround(1e9 / def->rate_hz);
	s->spin_ns = spin;
	hap_safety_def sd = def->safety;
	const hap_rig_params *rig = &def->dev->rig;
	if (rig->max_torque_nm > 0.0 && sd.max_torque_nm > rig->max_torque_nm)
		sd.max_torque_nm = rig->max_torque_nm; /* never above what the rig allows */
	if (rig->max_vel_rad_s > 0.0 && sd.overspeed_rad_s > rig->max_vel_rad_s)
		sd.overspeed_rad_s = rig->max_vel_rad_s;
	hap_safety_init(&s->safety, &sd);
	hap_comp_init(&s->comp, &def->comp);
	if (def->ring_buf) {
		int rc = hap_ring_init(&s->ring, def->ring_buf, sizeof(hap_sample),
		                       def->ring_capacity);
		if (rc)
			return core_errorf(e, rc, "servo: ring capacity %zu is not a power of two",
			                   def->ring_capacity);
	}
	s->stats.rate_hz = def->rate_hz;
	s->stats.spin_ns = spin;
	hap_hist_reset(&s->stats.latency);
	hap_hist_reset(&s->stats.compute);
	hap_hist_reset(&s->stats.timer_late);
	s->last.angle_rad = 0.0;
	s->last.vel_rad_s = 0.0;
	s->last.torque_nm = NAN;
	s->last.throttle = NAN;
	s->last.brake = NAN;
	s->last_seq = 0;
	s->have_sample = 0;
	atomic_init(&s->estop_req, 0);
	atomic_init(&s->rearm_req, def->arm_on_start ? 1 : 0);
	atomic_init(&s->stop_req, 0);
	atomic_init(&s->faults_pub, 0);
	atomic_init(&s->armed_pub, 0);
	atomic_init(&s->periods_pub, 0);
	return 0;
}

static void copy_text(char *dst, size_t cap, const char *src)
{
	size_t n = strnlen(src, cap - 1);
	memcpy(dst, src, n);
	dst[n] = '\0';
}

static void zero_and_disable(hap_servo *s)
{
	hap_device *d = s->def.dev;
	d->ops->command(d->self, 0.0);
	if (s->enabled) {
		d->ops->disable(d->self);
		s->enabled = 0;
	}
}

double hap_servo_step(hap_servo *s, long long now_ns, double latency_s, int missed)
{
	hap_device *d = s->def.dev;
	long long c0 = core_now_ns();

	/* An e-stop acts before anything else can go wrong this period. */
	int estop = atomic_exchange_explicit(&s->estop_req, 0, memory_order_acq_rel);
	if (estop)
		zero_and_disable(s);

	hap_wheel_state w;
	int fresh = 0;
	int rd = d->ops->read(d->self, &w);
	if (rd == HAP_READ_FRESH && (!s->have_sample || w.seq != s->last_seq)) {
		s->last = w;
		s->last_seq = w.seq;
		s->have_sample = 1;
		fresh = 1;
	}
	uint32_t df = 0;
	if (d->ops->poll_faults) {
		char detail[sizeof s->fault_detail];
		detail[0] = '\0';
		df = d->ops->poll_faults(d->self, detail, sizeof detail);
		if (df && detail[0] && df != s->dev_faults) {
			memcpy(s->fault_detail, detail, sizeof detail);
			s->fault_detail_mask = df;
		}
	}
	if (rd == HAP_READ_FAULT && df == 0)
		df = HAP_FAULT_BIT(HAP_FAULT_DEVICE_LOST);
	s->dev_faults = df;

	/* Re-arm only on request, only when the device is clean. */
	if (atomic_exchange_explicit(&s->rearm_req, 0, memory_order_acq_rel) && !estop &&
	    !s->safety.armed) { /* armed already: nothing to do (no new fade-in) */
		if (hap_safety_arm(&s->safety, df) == 0) {
			core_err e;
			if (!s->enabled && d->ops->enable(d->self, &e) != 0) {
				hap_safety_raise(&s->safety, HAP_FAULT_DRIVE_FAULT);
				copy_text(s->fault_detail, sizeof s->fault_detail, e.msg);
				s->fault_detail_mask = HAP_FAULT_BIT(HAP_FAULT_DRIVE_FAULT);
			} else {
				s->enabled = 1;
				hap_comp_init(&s->comp, &s->def.comp);
			}
		}
	}

	/* The model runs every period (the vehicle keeps going while disarmed). */
	/* Not before the wheel's first sample: the model would start from a
	 * made-up angle and then see a jump to the real one. */
	double model_nm = 0.0;
	int mrc = s->have_sample ? s->def.model(s->def.model_ctx, &s->last, s->dt_s, &model_nm) : 0;
	double comp_nm = 0.0;
	if (s->def.compensate)
		comp_nm = hap_comp_step(&s->comp, s->last.vel_rad_s, s->dt_s);
	hap_safety_in in;
	in.torque_nm = mrc == 0 ? model_nm + comp_nm : NAN;
	in.angle_rad = s->last.angle_rad;
	in.vel_rad_s = s->last.vel_rad_s;
	in.fresh = fresh;
	in.missed = missed;
	in.device_faults = df;
	in.estop = estop;
	double cmd = hap_safety_filter(&s->safety, &in, s->dt_s);

	/* Torque first: then disable on any latched fault, then the words. */
	d->ops->command(d->self, cmd);
	if (s->safety.latched && s->enabled) {
		d->ops->disable(d->self);
		s->enabled = 0;
	}
	atomic_store_explicit(&s->faults_pub, s->safety.latched, memory_order_release);
	atomic_store_explicit(&s->armed_pub, s->safety.armed, memory_order_release);

	long long c1 = core_now_ns();
	double compute_s = (double)(c1 - c0) * 1e-9;
	s->stats.periods++;
	s->stats.misses += (uint64_t)(missed > 0 ? missed : 0);
	hap_hist_add(&s->stats.latency, latency_s);
	hap_hist_add(&s->stats.compute, compute_s);
	atomic_store_explicit(&s->periods_pub, s->stats.periods, memory_order_release);

	if (s->def.ring_buf) {
		hap_sample smp;
		smp.t_ns = now_ns;
		smp.wheel = s->last;
		smp.model_nm = mrc == 0 ? model_nm : NAN;
		smp.comp_nm = comp_nm;
		smp.cmd_nm = cmd;
		smp.latency_s = latency_s;
		smp.compute_s = compute_s;
		smp.faults = s->safety.latched;
		smp.armed = (uint8_t)s->safety.armed;
		smp.fresh = (uint8_t)fresh;
		for (int i = 0; i < HAP_SAMPLE_AUX; i++)
			smp.aux[i] = NAN;
		if (s->def.model_aux)
			s->def.model_aux(s->def.model_ctx, smp.aux, HAP_SAMPLE_AUX);
		hap_ring_push(&s->ring, &smp);
	}
	return cmd;
}

void hap_servo_estop(hap_servo *s)
{
	atomic_store_explicit(&s->estop_req, 1, memory_order_release);
}

void hap_servo_rearm(hap_servo *s)
{
	atomic_store_explicit(&s->rearm_req, 1, memory_order_release);
}

uint32_t hap_servo_faults(const hap_servo *s)
{
	return atomic_load_explicit(&((hap_servo *)s)->faults_pub, memory_order_acquire);
}

int hap_servo_armed(const hap_servo *s)
{
	return atomic_load_explicit(&((hap_servo *)s)->armed_pub, memory_order_acquire);
}

int hap_servo_pop(hap_servo *s, hap_sample *out)
{
	if (!s->def.ring_buf)
		return 0;
	return hap_ring_pop(&s->ring, out);
}

static void prefault_stack(void)
{
	volatile unsigned char buf[64 * 1024];
	for (size_t i = 0; i < sizeof buf; i += 4096)
		buf[i] = 0;
}

static long long thread_cpu_ns(void)
{
	struct timespec ts;
	if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0)
		return 0;
	return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* Deadlines after `deadline` that `t` is past (t > deadline + k·period). */
static int deadlines_past(long long t, long long deadline, long long period)
{
	if (t <= deadline + period)
		return 0;
	long long k = (t - deadline - 1) / period;
	return (int)(k > 1000000 ? 1000000 : k);
}

void hap_servo_run(hap_servo *s, const hap_clock *clk, long long n_periods)
{
	const long long p = s->period_ns;
	long long cpu0 = thread_cpu_ns();
	long long next = clk->now_ns(clk->ctx);
	s->t0_ns = next;
	int missed = 0; /* found at the end of the previous period */
	for (long long n = 0; n != n_periods; n++) {
		if (atomic_load_explicit(&s->stop_req, memory_order_acquire))
			break;
		next += p;
		hap_wait_result w;
		long long now = hap_wait_until(clk, next, s->spin_ns, &w);
		long long late = now - next;
		hap_hist_add(&s->stats.timer_late,
		             (double)(w.woke_ns - (next - s->spin_ns)) * 1e-9);
		if (s->spin_ns > 0 && w.spins == 0)
			s->stats.spin_overshot++;
		/* woke after the next deadline: the skipped ones are missed, this
		 * period runs for the last of them */
		int skipped = late >= p ? deadlines_past(now + 1, next, p) : 0;
		next += (long long)skipped * p;
		hap_servo_step(s, next - s->t0_ns, (double)late * 1e-9, missed + skipped);
		/* the work finished after the next deadline: those are missed too */
		missed = deadlines_past(clk->now_ns(clk->ctx), next, p);
		next += (long long)missed * p;
	}
	s->stats.misses += (uint64_t)missed;
	s->stats.cpu_s += (double)(thread_cpu_ns() - cpu0) * 1e-9;
	s->stats.wall_s += (double)(clk->now_ns(clk->ctx) - s->t0_ns) * 1e-9;
}

static void *servo_thread(void *arg)
{
	hap_servo *s = arg;
	prefault_stack();
	hap_servo_run(s, hap_clock_monotonic(), -1);
	zero_and_disable(s);
	return NULL;
}

int hap_servo_start(hap_servo *s, core_err *e)
{
	if (s->running)
		return core_errorf(e, CORE_EINVAL, "servo: already running");
	s->rt_msg[0] = '\0';
	s->mlock_ok = 0;
	if (s->def.lock_memory) {
		/* MCL_FUTURE under a finite memlock limit would make every later
		 * allocation of the process fail once the limit is reached: lock
		 * the future too only where the limit cannot bite. */
		struct rlimit rl;
		int future = geteuid() == 0 ||
		             (getrlimit(RLIMIT_MEMLOCK, &rl) == 0 && rl.rlim_cur == RLIM_INFINITY);
		if (mlockall(MCL_CURRENT | (future ? MCL_FUTURE : 0)) == 0)
			s->mlock_ok = 1;
		else
			snprintf(s->rt_msg, sizeof s->rt_msg, "mlockall failed (%s); ",
			         strerror(errno));
	}
	atomic_store(&s->stop_req, 0);
	int rc = hap_rt_thread_start(&s->thread, servo_thread, s, s->def.rt_priority, s->def.cpu,
	                             &s->rt_ok, s->rt_msg, sizeof s->rt_msg);
	if (rc != 0)
		return core_errorf(e, CORE_EINVAL, "servo: cannot create thread: %s", strerror(rc));
	s->running = 1;
	return 0;
}

void hap_servo_stop(hap_servo *s)
{
	if (!s->running)
		return;
	atomic_store_explicit(&s->stop_req, 1, memory_order_release);
	pthread_join(s->thread, NULL);
	s->running = 0;
}

void hap_servo_fini(hap_servo *s)
{
	hap_servo_stop(s);
	if (s->def.dev && s->def.dev->ops)
		zero_and_disable(s);
}

/* Signals: one servo per process. The handler only stores atomics. */
static hap_servo *volatile sig_servo;
static volatile atomic_int *volatile sig_quit;

static void on_signal(int sig)
{
	hap_servo *s = sig_servo;
	if (s)
		atomic_store_explicit(&s->estop_req, 1, memory_order_release);
	if ((sig == SIGINT || sig == SIGTERM) && sig_quit)
		atomic_store(sig_quit, 1);
}

void hap_servo_install_signals(hap_servo *s, volatile atomic_int *quit)
{
	sig_servo = s;
	sig_quit = quit;
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigemptyset(&sa.sa_mask);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGUSR1, &sa, NULL);
}

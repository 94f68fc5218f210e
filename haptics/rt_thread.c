#define _GNU_SOURCE /* CPU_SET, pthread_setaffinity_np */
#include "rt_thread.h"

#include <sched.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static void append(char *msg, size_t cap, const char *fmt, ...)
{
	size_t n = strlen(msg);
	if (n + 1 >= cap)
		return;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg + n, cap - n, fmt, ap);
	va_end(ap);
}

int hap_rt_thread_start(pthread_t *th, void *(*fn)(void *), void *arg, int rt_priority, int cpu,
                        int *rt_ok, char *msg, size_t cap)
{
	*rt_ok = 0;
	int rc = -1;
	if (rt_priority > 0) {
		pthread_attr_t attr;
		pthread_attr_init(&attr);
		struct sched_param sp;
		memset(&sp, 0, sizeof sp);
		int maxp = sched_get_priority_max(SCHED_FIFO);
		sp.sched_priority = rt_priority > maxp ? maxp : rt_priority;
		pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
		pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
		pthread_attr_setschedparam(&attr, &sp);
		rc = pthread_create(th, &attr, fn, arg);
		pthread_attr_destroy(&attr);
		if (rc == 0)
			*rt_ok = 1;
		else
			append(msg, cap,
			       "SCHED_FIFO priority %d not permitted (%s): running under normal "
			       "scheduling, expect larger latencies (run as root, or grant "
			       "CAP_SYS_NICE or an rtprio limit)",
			       sp.sched_priority, strerror(rc));
	}
	if (!*rt_ok) {
		rc = pthread_create(th, NULL, fn, arg);
		if (rc != 0)
			return rc;
	}
	if (cpu >= 0) {
		cpu_set_t set;
		CPU_ZERO(&set);
		if (cpu < CPU_SETSIZE)
			CPU_SET(cpu, &set);
		int ar = pthread_setaffinity_np(*th, sizeof set, &set);
		if (ar != 0)
			append(msg, cap, "%scannot pin the thread to CPU %d (%s)",
			       msg[0] ? "; " : "", cpu, strerror(ar));
	}
	return 0;
}

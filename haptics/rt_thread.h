/*
 * Private to haptics: starting a thread the way the servo wants it
 * (SCHED_FIFO at a priority where permitted, else normal scheduling with a
 * message; optionally pinned to one CPU). The servo thread and the machine
 * baseline (baseline.c) share it so both run under the same policy.
 */
#ifndef STEERLAB_HAPTICS_RT_THREAD_H
#define STEERLAB_HAPTICS_RT_THREAD_H

#include <pthread.h>
#include <stddef.h>

/* rt_priority > 0 tries SCHED_FIFO at that priority (clamped to the
 * maximum); when refused, *rt_ok = 0 and msg gets why, and the thread runs
 * under normal scheduling. cpu >= 0 pins it (a failure is appended to msg).
 * msg is appended to (it may already hold text). Returns 0 or the
 * pthread_create error of the normal-scheduling attempt. */
int hap_rt_thread_start(pthread_t *th, void *(*fn)(void *), void *arg, int rt_priority, int cpu,
                        int *rt_ok, char *msg, size_t cap);

#endif

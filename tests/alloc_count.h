/*
 * Allocation counter for the tests that prove a step allocates nothing.
 * The test program is linked with -Wl,--wrap=malloc,--wrap=calloc,
 * --wrap=realloc (its tests/<module>.cmake), so every allocation made by
 * the statically linked steerlab code passes through here and counts in
 * n_allocs. Include it once, in the test program's one source file.
 */
#ifndef STEERLAB_TESTS_ALLOC_COUNT_H
#define STEERLAB_TESTS_ALLOC_COUNT_H

#include <stddef.h>

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);

/* volatile: the compiler may assume a call to malloc leaves a static it
 * never saw escape untouched, and fold the count across it */
static volatile long n_allocs;

void *__wrap_malloc(size_t n)
{
	n_allocs++;
	return __real_malloc(n);
}

void *__wrap_calloc(size_t n, size_t m)
{
	n_allocs++;
	return __real_calloc(n, m);
}

void *__wrap_realloc(void *p, size_t n)
{
	n_allocs++;
	return __real_realloc(p, n);
}

#endif

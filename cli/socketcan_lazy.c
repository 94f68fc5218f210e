/*
 * libsocketcan loaded on first use, for steerlab (the light executable).
 *
 * The CAN backend (haptics/socketcan.c) asks libsocketcan for one thing, a
 * bus's error state; only the commands that drive a CAN servo get there.
 * As for PLplot and ODE (plplot_lazy.c, ode_lazy.c), steerlab defines that
 * function here and loads the library with dlopen on its first call, so
 * -Wl,--as-needed drops it from the libraries every start maps.
 *
 * A missing library says so once on stderr and reports no state (the call
 * fails, which socketcan.c takes as "no state", as for a vcan interface).
 */
#include <dlfcn.h>
#include <libsocketcan.h>
#include <stdio.h>

#ifndef STEERLAB_SOCKETCAN_SONAME
#define STEERLAB_SOCKETCAN_SONAME "libsocketcan.so"
#endif

int can_get_state(const char *name, int *state)
{
	static int (*f)(const char *, int *);
	static int failed;
	if (!f && !failed) {
		void *lib = dlopen(STEERLAB_SOCKETCAN_SONAME, RTLD_NOW | RTLD_LOCAL);
		if (lib)
			*(void **)&f = dlsym(lib, "can_get_state");
		if (!f) {
			fprintf(stderr, "steerlab: no CAN bus state without %s: %s\n",
			        STEERLAB_SOCKETCAN_SONAME, dlerror());
			failed = 1;
		}
	}
	return f ? f(name, state) : -1;
}

/*
 * The uinput force-feedback wheel the evdev tests drive: ABS_X
 * -32768..32767 (the wheel), ABS_Z and ABS_RZ 0..255 (throttle, brake), two
 * buttons, FF_CONSTANT, FF_GAIN and FF_AUTOCENTER with 4 effect slots.
 * Shared by tests/test_haptics.c (in process) and tests/uinput_wheel.c (the
 * VM's stand-alone wheel).
 */
#ifndef STEERLAB_TESTS_UINPUT_DEV_H
#define STEERLAB_TESTS_UINPUT_DEV_H

#include <linux/uinput.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

/* Declares and creates the wheel on the open /dev/uinput descriptor ufd.
 * 0, or -1 with *what naming the step that failed (errno is its cause). */
static int uinput_wheel_create(int ufd, const char *name, int product, const char **what)
{
	static const int keys[] = {BTN_TRIGGER, BTN_THUMB};
	static const int abs_axes[] = {ABS_X, ABS_Z, ABS_RZ};
	static const int ffs[] = {FF_CONSTANT, FF_GAIN, FF_AUTOCENTER};
	int bad = ioctl(ufd, UI_SET_EVBIT, EV_KEY) < 0 || ioctl(ufd, UI_SET_EVBIT, EV_ABS) < 0 ||
	          ioctl(ufd, UI_SET_EVBIT, EV_FF) < 0;
	for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
		bad |= ioctl(ufd, UI_SET_KEYBIT, keys[i]) < 0;
	for (size_t i = 0; i < sizeof abs_axes / sizeof abs_axes[0]; i++)
		bad |= ioctl(ufd, UI_SET_ABSBIT, abs_axes[i]) < 0;
	for (size_t i = 0; i < sizeof ffs / sizeof ffs[0]; i++)
		bad |= ioctl(ufd, UI_SET_FFBIT, ffs[i]) < 0;
	if (bad) {
		*what = "UI_SET_*BIT";
		return -1;
	}
	struct uinput_user_dev ud;
	memset(&ud, 0, sizeof ud);
	snprintf(ud.name, sizeof ud.name, "%s", name);
	ud.id.bustype = BUS_VIRTUAL;
	ud.id.vendor = 0x1234;
	ud.id.product = (unsigned short)product;
	ud.ff_effects_max = 4;
	ud.absmin[ABS_X] = -32768;
	ud.absmax[ABS_X] = 32767;
	ud.absmax[ABS_Z] = 255;
	ud.absmax[ABS_RZ] = 255;
	if (write(ufd, &ud, sizeof ud) != (ssize_t)sizeof ud) {
		*what = "write uinput_user_dev";
		return -1;
	}
	if (ioctl(ufd, UI_DEV_CREATE) < 0) {
		*what = "UI_DEV_CREATE";
		return -1;
	}
	return 0;
}

#endif

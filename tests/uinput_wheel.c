/*
 * uinput_wheel: a force-feedback steering wheel made with uinput, for
 * running `steerlab drive --rig evdev:/dev/input/eventN` against it (the
 * rig VM test, tests/rig_vm.cmake; needs a kernel with uinput and evdev).
 *
 *   uinput_wheel NODE_FILE EVENT_LOG [DURATION_S]
 *
 * Creates "steerlab uinput wheel" (ABS_X -32768..32767, pedals ABS_Z and
 * ABS_RZ 0..255, two buttons, FF_CONSTANT with 4 effect slots), writes its
 * event node (/dev/input/eventN) to NODE_FILE once it exists, then, from the
 * first force-feedback upload (the program under test opened the wheel) on,
 * moves it every 10 ms: ABS_X = 8192 sin(2 pi 0.5 t), the throttle (ABS_Z)
 * full for the first second, with t = 10 ms per report (see the loop). It answers the
 * force-feedback uploads and erases and logs what the driver of the wheel sees, one line each, to
 * EVENT_LOG:
 *
 *   T_S upload ID LEVEL       EVIOCSFF of an FF_CONSTANT effect (level -32767..32767)
 *   T_S play ID VALUE         EV_FF play (VALUE 1) or stop (0)
 *   T_S erase ID              the effect erased (close or EVIOCRMFF)
 *   T_S end UPLOADS           at the end (SIGTERM, SIGINT or DURATION_S)
 *
 * Exit 0, or 1 with a message naming what failed.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/uinput.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "uinput_dev.h"

static volatile sig_atomic_t g_quit;

static void on_signal(int sig)
{
	(void)sig;
	g_quit = 1;
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void emit(int fd, int type, int code, int value)
{
	struct input_event ev;
	memset(&ev, 0, sizeof ev);
	ev.type = (unsigned short)type;
	ev.code = (unsigned short)code;
	ev.value = value;
	if (write(fd, &ev, sizeof ev) != (ssize_t)sizeof ev)
		fprintf(stderr, "uinput_wheel: write event: %s\n", strerror(errno));
}

static int die(const char *what)
{
	fprintf(stderr, "uinput_wheel: %s: %s\n", what, strerror(errno));
	return 1;
}

/* /sys/devices/virtual/input/inputN/eventM -> /dev/input/eventM */
static int event_node(int ufd, char *path, size_t cap)
{
	char sys[64] = "";
	if (ioctl(ufd, UI_GET_SYSNAME(sizeof sys), sys) < 0)
		return -1;
	for (int m = 0; m < 256; m++) {
		char p[160];
		snprintf(p, sizeof p, "/sys/devices/virtual/input/%s/event%d", sys, m);
		if (access(p, F_OK) == 0) {
			snprintf(path, cap, "/dev/input/event%d", m);
			return access(path, F_OK);
		}
	}
	return -1;
}

int main(int argc, char **argv)
{
	if (argc < 3 || argc > 4) {
		fprintf(stderr, "usage: uinput_wheel NODE_FILE EVENT_LOG [DURATION_S]\n");
		return 2;
	}
	double duration_s = argc == 4 ? atof(argv[3]) : 1e9;
	FILE *log = fopen(argv[2], "w");
	if (!log)
		return die(argv[2]);
	int ufd = open("/dev/uinput", O_RDWR | O_NONBLOCK);
	if (ufd < 0)
		return die("/dev/uinput");
	const char *what = "";
	if (uinput_wheel_create(ufd, "steerlab uinput wheel", 0x5679, &what) < 0)
		return die(what);

	char node[64] = "";
	int found = -1;
	for (int i = 0; i < 500 && found != 0; i++) {
		found = event_node(ufd, node, sizeof node);
		if (found != 0)
			usleep(10000);
	}
	if (found != 0) {
		fprintf(stderr, "uinput_wheel: no /dev/input/event node for the wheel after 5 s\n");
		return 1;
	}
	char tmp[4200];
	snprintf(tmp, sizeof tmp, "%s.tmp", argv[1]);
	FILE *nf = fopen(tmp, "w");
	if (!nf || fprintf(nf, "%s\n", node) < 0 || fclose(nf) != 0 || rename(tmp, argv[1]) != 0)
		return die(argv[1]);

	signal(SIGTERM, on_signal);
	signal(SIGINT, on_signal);
	double t0 = now_s(), t_move = t0, t_open = -1.0;
	long n_moves = 0;
	int uploads = 0;
	while (!g_quit && now_s() - t0 < duration_s) {
		struct pollfd p = {.fd = ufd, .events = POLLIN};
		poll(&p, 1, 5);
		struct input_event ev;
		while (read(ufd, &ev, sizeof ev) == (ssize_t)sizeof ev) {
			double t = now_s() - t0;
			if (ev.type == EV_UINPUT && ev.code == UI_FF_UPLOAD) {
				struct uinput_ff_upload up;
				memset(&up, 0, sizeof up);
				up.request_id = (unsigned)ev.value;
				if (ioctl(ufd, UI_BEGIN_FF_UPLOAD, &up) < 0)
					return die("UI_BEGIN_FF_UPLOAD");
				up.retval = up.effect.type == FF_CONSTANT ? 0 : -EINVAL;
				if (up.retval == 0) {
					if (uploads++ == 0)
						t_open = t;
					fprintf(log, "%.6f upload %d %d\n", t, up.effect.id,
					        up.effect.u.constant.level);
				}
				if (ioctl(ufd, UI_END_FF_UPLOAD, &up) < 0)
					return die("UI_END_FF_UPLOAD");
			} else if (ev.type == EV_UINPUT && ev.code == UI_FF_ERASE) {
				struct uinput_ff_erase er;
				memset(&er, 0, sizeof er);
				er.request_id = (unsigned)ev.value;
				if (ioctl(ufd, UI_BEGIN_FF_ERASE, &er) < 0)
					return die("UI_BEGIN_FF_ERASE");
				er.retval = 0;
				fprintf(log, "%.6f erase %u\n", t, er.effect_id);
				if (ioctl(ufd, UI_END_FF_ERASE, &er) < 0)
					return die("UI_END_FF_ERASE");
			} else if (ev.type == EV_FF && ev.code < FF_GAIN) {
				fprintf(log, "%.6f play %d %d\n", t, ev.code, ev.value);
			}
		}
		double now = now_s();
		if (t_open >= 0.0 && now - t_move >= 0.01) {
			/* The hand's time advances 10 ms a report, not by the clock: a
			 * stall of this slow guest between reading the clock and the
			 * write (which stamps the event) would otherwise move the wheel
			 * by the stall's worth between two stamps a few ms apart, a
			 * speed no hand reached (a false OVERSPEED, seen under load). A
			 * stall now slows the hand down instead. */
			double t = 0.01 * (double)n_moves++;
			emit(ufd, EV_ABS, ABS_X, (int)lround(8192.0 * sin(2.0 * M_PI * 0.5 * t)));
			emit(ufd, EV_ABS, ABS_Z, t < 1.0 ? 255 : 0);
			emit(ufd, EV_ABS, ABS_RZ, 0);
			emit(ufd, EV_SYN, SYN_REPORT, 0);
			/* the next report 10 ms after this one's write, when its
			 * stamp was taken: two stamps never closer than the hand's
			 * 10 ms step, so the wheel is never faster than the sine */
			t_move = now_s();
		}
		fflush(log);
	}
	fprintf(log, "%.6f end %d\n", now_s() - t0, uploads);
	fclose(log);
	ioctl(ufd, UI_DEV_DESTROY);
	close(ufd);
	return 0;
}

/*
 * One line per event with a UTC timestamp and a level; a single fprintf per
 * line under the stdio lock keeps lines from different threads whole, and
 * repeated lines are rate-limited.
 */
#include "config.h"

#include <pthread.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "log.h"

static enum om_log_level min_level = OM_LOG_INFO;

static const char *const level_names[] = {
	[OM_LOG_ERROR] = "ERROR",
	[OM_LOG_WARN] = "WARN",
	[OM_LOG_INFO] = "INFO",
	[OM_LOG_DEBUG] = "DEBUG",
};

void
srv_log_set_level(enum om_log_level level)
{
	min_level = level;
}

/*
 * Repeated lines are rate-limited (issue 23, finding 2: a failing accept()
 * logged a million lines a second): lines that are the same text but for
 * their digits (session numbers, errnos, counts) share a slot, which prints
 * SRV_LOG_BURST of them per second; the rest are counted, and the next line
 * of that slot to print says how many were left out.
 */
#define SLOTS 64

struct slot {
	uint64_t key;
	time_t second;		/* CLOCK_MONOTONIC second of the window */
	unsigned printed;	/* in that second */
	unsigned long dropped;	/* since the last line printed */
};

static pthread_mutex_t slots_lock = PTHREAD_MUTEX_INITIALIZER;
static struct slot slots[SLOTS];	/* {slots_lock} */

/* FNV-1a of the text without its digits. */
static uint64_t
shape(const char *msg)
{
	uint64_t h = 1469598103934665603ull;

	for (const unsigned char *p = (const unsigned char *)msg; *p; p++)
		if (*p < '0' || *p > '9') {
			h ^= *p;
			h *= 1099511628211ull;
		}
	return h;
}

/* Whether to print; *dropped is how many like it were left out before. */
static bool
admit(const char *msg, unsigned long *dropped)
{
	uint64_t key = shape(msg);
	struct timespec now;
	struct slot *sl, *oldest = &slots[0];
	bool print;

	clock_gettime(CLOCK_MONOTONIC, &now);
	pthread_mutex_lock(&slots_lock);
	for (sl = slots; sl < slots + SLOTS; sl++) {
		if (sl->key == key)
			break;
		if (sl->second < oldest->second)
			oldest = sl;
	}
	if (sl == slots + SLOTS) {
		sl = oldest;	/* a slot quiet the longest */
		*sl = (struct slot){ .key = key, .second = now.tv_sec };
	}
	if (sl->second != now.tv_sec) {
		sl->second = now.tv_sec;
		sl->printed = 0;
	}
	print = sl->printed < SRV_LOG_BURST;
	*dropped = 0;
	if (print) {
		sl->printed++;
		*dropped = sl->dropped;
		sl->dropped = 0;
	} else {
		sl->dropped++;
	}
	pthread_mutex_unlock(&slots_lock);
	return print;
}

static void __attribute__((format(printf, 3, 0)))
vlog(enum om_log_level level, const char *prefix, const char *fmt,
     va_list ap)
{
	char msg[1024], stamp[32], more[64] = "";
	unsigned long dropped;
	struct timespec ts;
	struct tm tm;

	if (level > min_level)
		return;
	vsnprintf(msg, sizeof(msg), fmt, ap);
	if (!admit(msg, &dropped))
		return;
	if (dropped)
		snprintf(more, sizeof(more), " (and %lu more like it, not "
			 "logged)", dropped);
	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	strftime(stamp, sizeof(stamp), "%Y-%m-%dT%H:%M:%S", &tm);
	fprintf(stderr, "%s.%03ldZ %-5s %s%s%s%s\n", stamp,
		ts.tv_nsec / 1000000, level_names[level], prefix ? prefix : "",
		prefix ? ": " : "", msg, more);
}

void
srv_log(enum om_log_level level, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	vlog(level, NULL, fmt, ap);
	va_end(ap);
}

static void
core_log_fn(void *user, enum om_log_level level, const char *msg)
{
	struct srv_core_log *cl = user;

	if (level == OM_LOG_ERROR && !cl->first_error[0])
		snprintf(cl->first_error, sizeof(cl->first_error), "%s", msg);
	srv_log(level, "%s%s%s", cl->prefix ? cl->prefix : "",
		cl->prefix ? ": " : "", msg);
}

void
srv_core_log_init(struct srv_core_log *cl, const char *prefix)
{
	cl->log.fn = core_log_fn;
	cl->log.user = cl;
	cl->prefix = prefix;
	cl->first_error[0] = '\0';
}

/* The environment variable `name` if it is a number from min to max,
 * else dflt (a warning names the variable and its value). */
int
srv_env_int(const char *name, int min, int max, int dflt)
{
	const char *e = getenv(name);
	char *end;
	long v;

	if (!e || !*e)
		return dflt;
	v = strtol(e, &end, 10);
	if (*end || v < min || v > max) {
		srv_warn("%s=%s: not a number from %d to %d; %d", name, e, min,
			 max, dflt);
		return dflt;
	}
	return (int)v;
}

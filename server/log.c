/*
 * One line per event with a UTC timestamp and a level; a single fprintf per
 * line under the stdio lock keeps lines from different threads whole.
 */
#include "config.h"

#include <stdarg.h>
#include <stdio.h>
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

static void
vlog(enum om_log_level level, const char *prefix, const char *fmt,
     va_list ap)
{
	char msg[1024], stamp[32];
	struct timespec ts;
	struct tm tm;

	if (level > min_level)
		return;
	vsnprintf(msg, sizeof(msg), fmt, ap);
	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	strftime(stamp, sizeof(stamp), "%Y-%m-%dT%H:%M:%S", &tm);
	fprintf(stderr, "%s.%03ldZ %-5s %s%s%s\n", stamp, ts.tv_nsec / 1000000,
		level_names[level], prefix ? prefix : "", prefix ? ": " : "",
		msg);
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

/*
 * Server logging: one line per event on stderr, "TIME LEVEL message", from
 * any thread. Also the adapter that turns core's struct om_log callbacks
 * into the same lines, with a prefix naming what core was working on.
 */
#ifndef SRV_LOG_H
#define SRV_LOG_H

#include "core/log.h"

/*
 * Lines that differ only in their digits print at most SRV_LOG_BURST times a
 * second; the next one printed after a pause says how many were left out.
 */
#define SRV_LOG_BURST 10

/* Minimum level printed (OM_LOG_INFO by default; --verbose: DEBUG). */
void srv_log_set_level(enum om_log_level level);

void srv_log(enum om_log_level level, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

#define srv_err(...) srv_log(OM_LOG_ERROR, __VA_ARGS__)
#define srv_warn(...) srv_log(OM_LOG_WARN, __VA_ARGS__)
#define srv_info(...) srv_log(OM_LOG_INFO, __VA_ARGS__)
#define srv_debug(...) srv_log(OM_LOG_DEBUG, __VA_ARGS__)

/*
 * A core log that forwards to srv_log and also keeps the first error message
 * (for the client's Error.message). Caller's storage; one thread at a time.
 */
struct srv_core_log {
	struct om_log log;
	const char *prefix;	/* e.g. "enroll 'alice'", borrowed */
	char first_error[256];	/* "" until an error is logged */
};

void srv_core_log_init(struct srv_core_log *cl, const char *prefix);

/* The environment variable `name` if it is a number from min to max,
 * else dflt (a warning names the variable and its value). */
int srv_env_int(const char *name, int min, int max, int dflt);

#endif

/*
 * Diagnostics from core: core never prints. Every fallible core call takes
 * an optional `struct om_log *` and sends one human-readable line per problem
 * to it, naming what was wrong and where (file, line, field, point).
 */
#ifndef OM_LOG_H
#define OM_LOG_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

enum om_log_level {
	OM_LOG_ERROR,
	OM_LOG_WARN,
	OM_LOG_INFO,
	OM_LOG_DEBUG,
};

/* Receives one message without a trailing newline. */
typedef void (*om_log_fn)(void *user, enum om_log_level level,
			  const char *msg);

struct om_log {
	om_log_fn fn;
	void *user;
};

/*
 * Formats a message and hands it to log->fn. `log` may be NULL (the message
 * is dropped). Messages longer than 1023 bytes are truncated.
 */
void om_log(const struct om_log *log, enum om_log_level level,
	    const char *fmt, ...) __attribute__((format(printf, 3, 4)));

void om_logv(const struct om_log *log, enum om_log_level level,
	     const char *fmt, va_list ap) __attribute__((format(printf, 3, 0)));

#define om_log_error(log, ...) om_log((log), OM_LOG_ERROR, __VA_ARGS__)
#define om_log_warn(log, ...) om_log((log), OM_LOG_WARN, __VA_ARGS__)
#define om_log_info(log, ...) om_log((log), OM_LOG_INFO, __VA_ARGS__)

/*
 * For checks that hand their reason to the caller instead of a log: formats
 * it into why[why_len] (unless why is NULL or why_len 0) and returns code.
 */
static inline int __attribute__((format(printf, 4, 5)))
om_why(int code, char *why, size_t why_len, const char *fmt, ...)
{
	va_list ap;

	if (why && why_len) {
		va_start(ap, fmt);
		vsnprintf(why, why_len, fmt, ap);
		va_end(ap);
	}
	return code;
}

#endif

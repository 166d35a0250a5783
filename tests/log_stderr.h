/* A struct om_log for the test programs: core's errors and warnings on
 * stderr as "PROGRAM: message" and "PROGRAM: warning: message". */
#ifndef OM_TEST_LOG_STDERR_H
#define OM_TEST_LOG_STDERR_H

#include <stdio.h>

#include "core/log.h"

static inline void
log_stderr_fn(void *program, enum om_log_level level, const char *msg)
{
	if (level > OM_LOG_WARN)
		return;
	fprintf(stderr, "%s: %s%s\n", (const char *)program,
		level == OM_LOG_ERROR ? "" : "warning: ", msg);
}

/* static const struct om_log NAME, saying PROGRAM (a string literal) */
#define LOG_STDERR(name, program)					\
	static char name##_program[] = program;				\
	static const struct om_log name = { log_stderr_fn, name##_program }

#endif

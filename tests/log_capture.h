/* A struct om_log that keeps the last error message, for tests to check. */
#ifndef OM_TEST_LOG_CAPTURE_H
#define OM_TEST_LOG_CAPTURE_H

#include <stdio.h>

#include "core/log.h"

struct log_capture {
	char last[1024];
	int count;
};

static void
log_capture_fn(void *user, enum om_log_level level, const char *msg)
{
	struct log_capture *cap = user;

	if (level > OM_LOG_WARN)
		return;
	snprintf(cap->last, sizeof(cap->last), "%s", msg);
	cap->count++;
}

#define LOG_CAPTURE(name)						\
	struct log_capture name##_cap = { "", 0 };			\
	struct om_log name = { log_capture_fn, &name##_cap }

#endif

/*
 * Shared by the libFuzzer targets: a log that counts error messages, so each
 * target can insist that every refusal of bad input says why, and FUZZ_CHECK,
 * which aborts (a libFuzzer crash, saved as a reproducer) when a property of
 * the decoder does not hold.
 */
#ifndef OM_FUZZ_H
#define OM_FUZZ_H

#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"

struct fuzz_log {
	int errors;		/* messages at error level */
	int empty;		/* messages with no text at all */
};

static inline void
fuzz_log_fn(void *user, enum om_log_level level, const char *msg)
{
	struct fuzz_log *fl = user;

	if (level == OM_LOG_ERROR)
		fl->errors++;
	if (!msg || !msg[0])
		fl->empty++;
}

#define FUZZ_LOG(name)							\
	struct fuzz_log name##_state = { 0, 0 };			\
	struct om_log name = { fuzz_log_fn, &name##_state }

#define FUZZ_CHECK(cond)						\
	do {								\
		if (!(cond)) {						\
			fprintf(stderr, "%s:%d: property failed: %s\n",	\
				__FILE__, __LINE__, #cond);		\
			abort();					\
		}							\
	} while (0)

/*
 * The contract every decoder keeps: 0, or -EINVAL with at least one error
 * message (a clear error and nothing else), or -ENOMEM.
 */
#define FUZZ_CHECK_RESULT(ret, name)					\
	do {								\
		FUZZ_CHECK((ret) == 0 || (ret) == -EINVAL ||		\
			   (ret) == -ENOMEM);				\
		FUZZ_CHECK((ret) != -EINVAL || name##_state.errors > 0);	\
		FUZZ_CHECK(name##_state.empty == 0);			\
	} while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#endif

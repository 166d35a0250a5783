/*
 * Whole-file reads and atomic writes: core's thin path helpers and the
 * command line use them (the server's store does its own I/O and hands
 * core the bytes).
 */
#ifndef OM_CORE_FILE_H
#define OM_CORE_FILE_H

#include <stddef.h>
#include <stdint.h>

#include "core/log.h"

/*
 * Reads a whole file of at most `max` bytes (SIZE_MAX: any) into a malloc'd
 * buffer with one extra NUL byte after the data (so text parsers may treat
 * it as a string), owned by the caller. Returns 0, -EFBIG (above max) or
 * -errno, with a message naming the path.
 */
int om_file_read(const char *path, size_t max, char **buf, size_t *len,
		 const struct om_log *log);

/*
 * Writes `len` bytes to path.tmp and renames it over path, so a reader
 * never sees half a file. Returns 0 or -errno with a message.
 */
int om_file_write(const char *path, const void *buf, size_t len,
		  const struct om_log *log);

#endif

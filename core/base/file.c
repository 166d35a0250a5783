/*
 * Whole-file reads and atomic (temporary name + rename) writes for the path
 * helpers of core's file formats and the command line (core/file.h).
 */
#include "config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/file.h"

int
om_file_read(const char *path, size_t max, char **buf, size_t *len,
	     const struct om_log *log)
{
	FILE *f = fopen(path, "rb");
	char *data = NULL;
	size_t cap = 0, n = 0;
	int ret;

	if (!f) {
		ret = -errno;
		om_log_error(log, "%s: %s", path, strerror(errno));
		return ret;
	}
	for (;;) {
		size_t got;

		if (n + 1 >= cap) {
			char *p;

			cap = cap ? cap * 2 : 1 << 16;
			p = realloc(data, cap);
			if (!p) {
				ret = -ENOMEM;
				goto err;
			}
			data = p;
		}
		got = fread(data + n, 1, cap - n - 1, f);
		n += got;
		if (n > max) {
			ret = -EFBIG;
			om_log_error(log, "%s: above %zu bytes, the limit",
				     path, max);
			goto err;
		}
		if (got == 0)
			break;
	}
	if (ferror(f)) {
		ret = -EIO;
		om_log_error(log, "%s: read error", path);
		goto err;
	}
	fclose(f);
	data[n] = '\0';
	*buf = data;
	*len = n;
	return 0;
err:
	fclose(f);
	free(data);
	return ret;
}

int
om_file_write(const char *path, const void *buf, size_t len,
	      const struct om_log *log)
{
	size_t tlen = strlen(path) + 5;
	char *tmp = malloc(tlen);
	FILE *f;
	int ret = 0;

	if (!tmp)
		return -ENOMEM;
	snprintf(tmp, tlen, "%s.tmp", path);
	f = fopen(tmp, "wb");
	if (!f) {
		ret = -errno;
		om_log_error(log, "%s: %s", tmp, strerror(errno));
		free(tmp);
		return ret;
	}
	if (fwrite(buf, 1, len, f) != len)
		ret = -EIO;
	if (fclose(f) != 0 && ret == 0)
		ret = -EIO;
	if (ret == 0 && rename(tmp, path) != 0)
		ret = -errno;
	if (ret < 0) {
		om_log_error(log, "%s: cannot write: %s", path,
			     strerror(-ret));
		unlink(tmp);
	}
	free(tmp);
	return ret;
}

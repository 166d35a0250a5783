/*
 * The ICT Face Model as a face template (core/face_template.h).
 */
#include "config.h"

#include <errno.h>
#include <lzma.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/face_template.h"

#define ICT_VERTICES 11248	/* face, head and neck: what the modes cover */
#define ICT_MODES 20
#define ICT_NOSE_TIP 4857	/* lm30 of the 68 */

/* The ICT vertex of each of the 59 points, in file order (the table of
 * core/data/gen/README.md, made by ict_dataset.py --print-vertices). */
static const uint32_t ict_point[OM_LANDMARK_COUNT] = {
	1401, 1914, 268, 3615, 4114, 2509, 343, 2584, 2052, 1507, 1961, 1554,
	3721, 4161, 3768, 1130, 3350, 1140, 3360, 4857, 2165, 4358, 399, 2640,
	213, 2454, 144, 2385, 966, 1722, 3927, 964, 1644, 0, 5768, 6273, 5518,
	5870, 6375, 7, 468, 2709, 5708, 6213, 5632, 5848, 6023, 6010, 6527,
	6514, 6137, 6353, 194, 2435, 1147, 1528, 3742, 8129, 7402,
};

/* A whole file, or NAME.xz decompressed. */
static int
read_ict(const char *dir, const char *name, size_t max, char **out,
	 size_t *len, const struct om_log *log)
{
	char path[4096];
	FILE *f;
	size_t cap = 1 << 20, n = 0;
	char *buf;
	int xz;

	snprintf(path, sizeof(path), "%s/%s", dir, name);
	f = fopen(path, "rb");
	xz = !f;
	if (!f) {
		snprintf(path, sizeof(path), "%s/%s.xz", dir, name);
		f = fopen(path, "rb");
	}
	if (!f) {
		om_log_error(log, "face model: %s/%s(.xz): %s", dir, name,
			     strerror(errno));
		return -ENOENT;
	}
	buf = malloc(cap + 1);
	if (!buf) {
		fclose(f);
		return -ENOMEM;
	}
	if (!xz) {
		size_t k;

		while ((k = fread(buf + n, 1, cap - n, f)) > 0) {
			n += k;
			if (n == cap) {
				char *b;

				if (cap >= max)
					goto big;
				cap *= 2;
				b = realloc(buf, cap + 1);
				if (!b)
					goto oom;
				buf = b;
			}
		}
	} else {
		lzma_stream s = LZMA_STREAM_INIT;
		uint8_t in[1 << 16];
		lzma_ret r;

		if (lzma_stream_decoder(&s, UINT64_MAX, 0) != LZMA_OK)
			goto oom;
		s.next_out = (uint8_t *)buf;
		s.avail_out = cap;
		do {
			if (s.avail_in == 0 && !feof(f)) {
				s.next_in = in;
				s.avail_in = fread(in, 1, sizeof(in), f);
			}
			r = lzma_code(&s, feof(f) && !s.avail_in ? LZMA_FINISH :
				      LZMA_RUN);
			if (s.avail_out == 0 && r == LZMA_OK) {
				char *b;

				if (cap >= max) {
					lzma_end(&s);
					goto big;
				}
				b = realloc(buf, 2 * cap + 1);
				if (!b) {
					lzma_end(&s);
					goto oom;
				}
				buf = b;
				s.next_out = (uint8_t *)buf + cap;
				s.avail_out = cap;
				cap *= 2;
			}
		} while (r == LZMA_OK);
		n = cap - s.avail_out;
		lzma_end(&s);
		if (r != LZMA_STREAM_END) {
			om_log_error(log, "face model: %s: not a whole xz "
				     "file", path);
			free(buf);
			fclose(f);
			return -EINVAL;
		}
	}
	fclose(f);
	buf[n] = '\0';
	*out = buf;
	*len = n;
	return 0;
big:
	om_log_error(log, "face model: %s: larger than %zu bytes", path,
		     max);
	free(buf);
	fclose(f);
	return -EINVAL;
oom:
	free(buf);
	fclose(f);
	return -ENOMEM;
}

int
om_ict_model_load(const char *dir, struct om_ict_model *ft,
		  const struct om_log *log)
{
	char *obj = NULL, *ids = NULL, *p;
	size_t obj_len, ids_len, nv = 0;
	int ret;

	memset(ft, 0, sizeof(*ft));
	ret = read_ict(dir, "generic_neutral_mesh.obj", 64u << 20, &obj,
		       &obj_len, log);
	if (ret == 0)
		ret = read_ict(dir, "identity_deltas_20x11248x3_f32le.bin",
			       8u << 20, &ids, &ids_len, log);
	if (ret < 0)
		goto out;
	ret = -EINVAL;
	if (ids_len != (size_t)ICT_MODES * ICT_VERTICES * 3 * 4) {
		om_log_error(log, "face model: %s: identity deltas of %zu "
			     "bytes, not 20 x 11248 x 3 floats", dir, ids_len);
		goto out;
	}
	ft->mean = malloc(ICT_VERTICES * 3 * sizeof(float));
	ft->mode = malloc((size_t)ICT_MODES * ICT_VERTICES * 3 *
			  sizeof(float));
	ft->fit = calloc(ICT_VERTICES, 1);
	if (!ft->mean || !ft->mode || !ft->fit) {
		ret = -ENOMEM;
		goto out;
	}
	for (p = obj; p && *p && nv < ICT_VERTICES; p = strchr(p, '\n'),
	     p = p ? p + 1 : NULL) {
		float x, y, z;

		if (p[0] != 'v' || p[1] != ' ')
			continue;
		if (sscanf(p + 2, "%f %f %f", &x, &y, &z) != 3) {
			om_log_error(log, "face model: %s: a bad vertex "
				     "line", dir);
			goto out;
		}
		ft->mean[3 * nv] = x;
		ft->mean[3 * nv + 1] = y;
		ft->mean[3 * nv + 2] = z;
		nv++;
	}
	if (nv != ICT_VERTICES) {
		om_log_error(log, "face model: %s: %zu vertices, not %d", dir,
			     nv, ICT_VERTICES);
		goto out;
	}
	/* little-endian floats, the host's order on x86-64 and aarch64 */
	memcpy(ft->mode, ids, ids_len);
	/* every other vertex takes part in the fit */
	for (size_t v = 0; v < ICT_VERTICES; v += 2)
		ft->fit[v] = 1;
	ft->t.vertex_count = ICT_VERTICES;
	ft->t.mean = ft->mean;
	ft->t.mode_count = ICT_MODES;
	ft->t.mode = ft->mode;
	ft->t.fit = ft->fit;
	ft->t.mm_per_unit = 10.0;
	ft->t.nose_tip = ICT_NOSE_TIP;
	memcpy(ft->t.point, ict_point, sizeof(ict_point));
	ret = 0;
out:
	free(obj);
	free(ids);
	if (ret < 0)
		om_ict_model_fini(ft);
	return ret;
}

void
om_ict_model_fini(struct om_ict_model *ft)
{
	free(ft->mean);
	free(ft->mode);
	free(ft->fit);
	memset(ft, 0, sizeof(*ft));
}

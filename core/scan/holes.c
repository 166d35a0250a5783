/*
 * Holes in a scan (core/holes.h): found as 4-connected components of pixels
 * without range data that touch neither border row, the small ones filled by
 * a membrane from their rim, a large one in the face refused.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/holes.h"
#include "core/mem.h"

void
om_holes_where(const struct om_scan *scan, double c, double r, char *buf,
	       size_t len)
{
	double deg = om_scan_theta(scan, c) * 180.0 / M_PI;
	const char *part = fabs(deg) <= OM_HOLES_FACE_DEG ? "front" :
			   fabs(deg) <= 120.0 ? "side" : "back";

	snprintf(buf, len, "%s of the head, %.0f degrees to the subject's "
		 "%s, y %.1f mm", part, fabs(deg), deg < 0 ? "right" : "left",
		 om_scan_height(scan, r));
}

static int
cmp_hole(const void *a, const void *b)
{
	const struct om_hole *x = a, *y = b;

	return x->pixels < y->pixels ? 1 : x->pixels > y->pixels ? -1 : 0;
}

/* One component: its pixels are order[start .. start + n). */
struct comp {
	size_t start, n;
	int open;		/* touches row 0 or the last row */
	struct om_hole h;
};

/* Initial values: the mean of the linear interpolations along the row and
 * the column between the nearest pixels with data (the membrane's
 * relaxation then needs few sweeps). */
static void
seed_value(const struct om_scan *s, const int32_t *label, int lab, int c,
	   int r, float out[4])
{
	int cols = s->cols;
	float acc[4] = { 0, 0, 0, 0 };
	int ways = 0;

	for (int axis = 0; axis < 2; axis++) {
		int d[2], end[2][2];
		int ok = 1;

		for (int side = 0; side < 2; side++) {
			int step = side ? 1 : -1, cc = c, rr = r, k = 0;

			do {
				k++;
				if (axis == 0)
					cc = ((c + step * k) % cols + cols) %
					     cols;
				else
					rr = r + step * k;
				if (rr < 0 || rr >= s->rows || k > cols) {
					ok = 0;
					break;
				}
			} while (label[(size_t)rr * cols + cc] == lab);
			d[side] = k;
			end[side][0] = cc;
			end[side][1] = rr;
		}
		if (!ok)
			continue;
		for (int side = 0; side < 2; side++) {
			size_t p = (size_t)end[side][1] * cols + end[side][0];
			float w = (float)d[1 - side] / (float)(d[0] + d[1]);

			if (!om_range_valid(s->range[p])) {
				ok = 0;
				break;
			}
			acc[0] += w * s->range[p];
			for (int k = 0; k < 3; k++)
				acc[1 + k] += w * s->rgb[3 * p + k];
		}
		if (ok)
			ways++;
		else
			for (int k = 0; k < 4; k++)
				acc[k] = 0;
	}
	for (int k = 0; k < 4; k++)
		out[k] = ways ? acc[k] / (float)ways : 0.0f;
}

static void
fill_one(struct om_scan *s, const int32_t *label, int lab,
	 const size_t *pix, size_t n, int extent)
{
	int cols = s->cols, sweeps = 2 * extent + 40;
	float v[4];

	if (sweeps > 400)
		sweeps = 400;
	/* Seeds first, all from pixels with data (labels still mark the
	 * hole, so seeds never read one another). */
	for (size_t i = 0; i < n; i++) {
		int c = (int)(pix[i] % cols), r = (int)(pix[i] / cols);

		seed_value(s, label, lab, c, r, v);
		s->range[pix[i]] = v[0];
		for (int k = 0; k < 3; k++)
			s->rgb[3 * pix[i] + k] = v[1 + k];
	}
	/* Over-relaxed Gauss-Seidel on the membrane: every hole pixel the
	 * mean of its four neighbours (all exist: no hole touches the first
	 * or last row, and columns wrap). */
	for (int it = 0; it < sweeps; it++)
		for (size_t i = 0; i < n; i++) {
			size_t p = pix[i];
			int c = (int)(p % cols);
			size_t nb[4] = { p - cols, p + cols,
					 p - c + (c + cols - 1) % cols,
					 p - c + (c + 1) % cols };

			for (int k = 0; k < 4; k++) {
				float *dst = k ? s->rgb + 3 * p + (k - 1) :
						 s->range + p;
				float m = 0;

				for (int j = 0; j < 4; j++)
					m += k ? s->rgb[3 * nb[j] + (k - 1)] :
						 s->range[nb[j]];
				*dst += 1.7f * (0.25f * m - *dst);
			}
		}
}

int
om_holes_fill(struct om_scan *s, double max_mm, uint8_t *mask,
	      struct om_holes *out, const struct om_log *log)
{
	size_t n = (size_t)s->cols * (size_t)s->rows, used = 0, ncomp = 0,
	       cap = 0, filled = 0, filled_px = 0;
	int32_t *label = NULL;
	size_t *order = NULL;
	int *ucol = NULL;
	struct comp *comp = NULL;
	int cols = s->cols, ret = 0;

	if (!(max_mm > 0))
		max_mm = OM_HOLES_MAX_MM;
	label = malloc(n * sizeof(*label));
	order = malloc(n * sizeof(*order));
	ucol = malloc(n * sizeof(*ucol));
	if (!label || !order || !ucol) {
		ret = -ENOMEM;
		goto out;
	}
	for (size_t i = 0; i < n; i++)
		label[i] = om_range_valid(s->range[i]) ? 0 : -1;
	for (size_t seed = 0; seed < n; seed++) {
		struct comp *k;
		size_t head;
		double rim = 0;
		size_t nrim = 0;
		int cmin, cmax;

		if (label[seed] != -1)
			continue;
		if (om_grow(&comp, &cap, ncomp + 1, sizeof(*comp), 64) < 0) {
			ret = -ENOMEM;
			goto out;
		}
		k = &comp[ncomp++];
		memset(k, 0, sizeof(*k));
		k->start = used;
		label[seed] = (int32_t)ncomp;
		order[used] = seed;
		ucol[used++] = (int)(seed % cols);
		k->h.row_lo = k->h.row_hi = (int)(seed / cols);
		cmin = cmax = (int)(seed % cols);
		for (head = k->start; head < used; head++) {
			size_t p = order[head];
			int c = (int)(p % cols), r = (int)(p / cols),
			    uc = ucol[head];
			int nc[4] = { c, c, (c + cols - 1) % cols,
				      (c + 1) % cols };
			int nr[4] = { r - 1, r + 1, r, r };
			int du[4] = { 0, 0, -1, 1 };

			if (r == 0 || r == s->rows - 1)
				k->open = 1;
			if (r < k->h.row_lo)
				k->h.row_lo = r;
			if (r > k->h.row_hi)
				k->h.row_hi = r;
			if (uc < cmin)
				cmin = uc;
			if (uc > cmax)
				cmax = uc;
			k->h.centre_row += r;
			k->h.centre_col += uc;
			for (int j = 0; j < 4; j++) {
				size_t q;

				if (nr[j] < 0 || nr[j] >= s->rows)
					continue;
				q = (size_t)nr[j] * cols + nc[j];
				if (label[q] == 0) {
					rim += s->range[q];
					nrim++;
				} else if (label[q] == -1) {
					label[q] = (int32_t)ncomp;
					order[used] = q;
					ucol[used++] = uc + du[j];
				}
			}
		}
		k->n = used - k->start;
		k->h.pixels = k->n;
		k->h.centre_row /= (double)k->n;
		k->h.centre_col /= (double)k->n;
		k->h.col_lo = cmin;
		k->h.col_hi = cmax;
		if (cmin < 0) {
			k->h.col_lo += cols;
			k->h.col_hi += cols;
			k->h.centre_col += cols;
		}
		rim = nrim ? rim / (double)nrim : 0;
		k->h.width_mm = (cmax - cmin + 1) * 2.0 * M_PI * rim / cols;
		k->h.height_mm = (k->h.row_hi - k->h.row_lo + 1) * s->pitch;
		if (cmax - cmin + 1 >= cols)
			k->open = 1;	/* a band all round: not a hole */
	}
	/* Refuse before changing anything. */
	for (size_t i = 0; i < ncomp; i++) {
		struct comp *k = &comp[i];
		double deg;
		char where[160];

		if (k->open)
			continue;
		if (k->h.width_mm <= max_mm && k->h.height_mm <= max_mm)
			continue;
		deg = om_scan_theta(s, fmod(k->h.centre_col, cols)) * 180.0 /
		      M_PI;
		if (fabs(deg) > OM_HOLES_FACE_DEG)
			continue;
		om_holes_where(s, fmod(k->h.centre_col, cols),
			       k->h.centre_row, where, sizeof(where));
		om_log_error(log, "a hole of %.0f x %.0f mm (%zu pixels) in "
			     "the face at columns %d..%d, rows %d..%d (%s): "
			     "holes up to %.0f mm are filled, a larger one in "
			     "the face is not a usable scan", k->h.width_mm,
			     k->h.height_mm, k->h.pixels,
			     k->h.col_lo % cols, k->h.col_hi % cols,
			     k->h.row_lo, k->h.row_hi, where, max_mm);
		ret = -EINVAL;
		goto out;
	}
	if (mask)
		memset(mask, 0, n);
	for (size_t i = 0; i < ncomp; i++) {
		struct comp *k = &comp[i];
		int ext = k->h.col_hi - k->h.col_lo + 1;

		if (k->open || k->h.width_mm > max_mm ||
		    k->h.height_mm > max_mm)
			continue;
		if (k->h.row_hi - k->h.row_lo + 1 > ext)
			ext = k->h.row_hi - k->h.row_lo + 1;
		fill_one(s, label, (int32_t)(i + 1), order + k->start, k->n,
			 ext);
		k->h.filled = 1;
		filled++;
		filled_px += k->n;
		for (size_t j = 0; j < k->n; j++) {
			label[order[k->start + j]] = 0;
			if (mask)
				mask[order[k->start + j]] = 1;
		}
	}
	if (filled)
		om_log_info(log, "holes: filled %zu (%zu pixels)", filled,
			    filled_px);
	if (out) {
		size_t m = 0;

		memset(out, 0, sizeof(*out));
		for (size_t i = 0; i < ncomp; i++)
			m += !comp[i].open;
		out->hole = calloc(m ? m : 1, sizeof(*out->hole));
		if (!out->hole) {
			ret = -ENOMEM;
			goto out;
		}
		for (size_t i = 0; i < ncomp; i++)
			if (!comp[i].open)
				out->hole[out->count++] = comp[i].h;
		qsort(out->hole, out->count, sizeof(*out->hole), cmp_hole);
		out->filled = filled;
		out->filled_pixels = filled_px;
	}
out:
	free(label);
	free(order);
	free(ucol);
	free(comp);
	return ret;
}

void
om_holes_fini(struct om_holes *holes)
{
	if (!holes)
		return;
	free(holes->hole);
	memset(holes, 0, sizeof(*holes));
}

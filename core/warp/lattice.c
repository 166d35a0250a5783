/*
 * The coarse warp (om_warp_params.coarse): Psi only on a lattice and where
 * the lattice cannot stand in; the other region vertices get the mean of
 * their neighbours, chosen once here and expanded every frame.
 */
#include "config.h"

#include <errno.h>
#include <immintrin.h>
#include <stdlib.h>
#include <string.h>

#include "state.h"
#include "lattice.h"
#include "rbf.h"

#define N (warp->n)
#define P WARP_PANEL
#define BATCH WARP_BATCH

/*
 * The lattice has two levels: nodes at every fourth column and row (always
 * exact), level 1 the other vertices of even column and row, level 0 the
 * rest. Region indices of the neighbours whose mean stands in for region
 * vertex v at `level` (1-4 of them, in node[]): those 2^level pixels away
 * in the column and/or row where v is off the next level's grid. 0 when v
 * is not a vertex of that level, -1 when no mean can stand in: a neighbour
 * off the grid, outside the region, across the slit, or (wrapping around
 * the cylinder when cols is not a multiple of 2^(level+1)) not one of the
 * next level's vertices.
 */
static int
lattice_nodes(const struct om_warp *warp, size_t v, int level, long node[4])
{
	int cols = warp->scan->cols, rows = warp->scan->rows;
	int c = warp->region_cr[v * 2], r = warp->region_cr[v * 2 + 1];
	int s = 1 << level, cs[2] = { c, c }, rs[2] = { r, r }, nc = 1, nr = 1;
	int n = 0;
	double p[2] = { c, r };

	if (c % s || r % s)
		return 0;
	if (c % (2 * s)) {
		cs[0] = c - s;
		cs[1] = c + s;
		nc = 2;
	}
	if (r % (2 * s)) {
		if (r + s >= rows)
			return -1;
		rs[0] = r - s;
		rs[1] = r + s;
		nr = 2;
	}
	if (nc == 1 && nr == 1)
		return 0;
	for (int i = 0; i < nr; i++)
		for (int j = 0; j < nc; j++) {
			double q[2] = { cs[j], rs[i] };
			long k = warp->region_of[(size_t)rs[i] * cols +
						 cs[j] % cols];

			if (k < 0 || (cs[j] % cols) % (2 * s) ||
			    om_warp_across(warp, p, q))
				return -1;
			node[n++] = k;
		}
	return n;
}

/* Rows 0 .. nb of the batch `rows` (BATCH x n, column-major): vertex
 * v[b]'s Psi row minus the mean of its m[b] neighbours' rows node[b].
 * Point by point over the batch, so that Psi's panels and the batch are
 * read and written in order (vertex by vertex, each row's points are a
 * cache line apart: most of the lattice's precompute). */
static void
lattice_diff(const struct om_warp *warp, const size_t *v, long node[][4],
	     const int *m, size_t nb, double *rows)
{
	size_t at[BATCH][5];	/* each row's place in Psi: v, then nodes */
	double inv[BATCH];

	for (size_t b = 0; b < nb; b++) {
		at[b][0] = (v[b] / P) * N * P + v[b] % P;
		for (int i = 0; i < m[b]; i++)
			at[b][i + 1] = (node[b][i] / P) * N * P + node[b][i] % P;
		/* m is 2 or 4: times 1 / m is the same double as over m */
		inv[b] = 1.0 / m[b];
	}
	for (int j = 0; j < N; j++) {
		const float *psi = warp->psi + (size_t)j * P;
		double *row = rows + (size_t)j * BATCH;

		for (size_t b = 0; b < nb; b++) {
			double mean = 0;

			for (int i = 0; i < m[b]; i++)
				mean += psi[at[b][i + 1]];
			row[b] = psi[at[b][0]] - mean * inv[b];
		}
	}
}

/*
 * Between the levels: each level-1 vertex chosen for a mean gets, in place
 * of its Psi row, the mean of its neighbours' rows, which is what level 0
 * then sees of it (its own row is not needed again: Psi keeps only exact
 * vertices). Neighbours of level 1 are nodes, never overwritten.
 */
static void
lattice_level_rows(struct om_warp *warp, const uint8_t *lat)
{
	for (size_t v = 0; v < warp->region_n; v++) {
		long node[4];
		int m = lat[v] == LAT_EXACT ? 0 :
			lattice_nodes(warp, v, 1, node);
		float *at_v = warp->psi + (v / P) * N * P + v % P;

		for (int j = 0; j < N && m > 0; j++) {
			double mean = 0;

			for (int i = 0; i < m; i++)
				mean += warp->psi[(node[i] / P) * N * P +
						  node[i] % P + j * P];
			at_v[j * P] = (float)(mean / m);
		}
	}
}

/* Whether vertex v, the mean of its m nodes, is the next of run `r`:
 * the same neighbours' offsets, and one step on (the first step fixes
 * it, under 256). */
static bool
run_extends(const struct lat_run *r, size_t v, const long node[4], int m)
{
	if (!r || r->m != m || r->n == UINT16_MAX)
		return false;
	if (r->n == 1 ? v - r->v0 > 255 :
			v != r->v0 + (size_t)r->n * r->step)
		return false;
	for (int i = 0; i < m; i++)
		if ((long)v + r->off[i] != node[i])
			return false;
	return true;
}

/* Appends a run that starts at vertex v to warp->runs (cap entries). */
static int
run_push(struct om_warp *warp, size_t *cap, size_t v, const long node[4],
	 int m)
{
	struct lat_run *r;

	if (warp->runs_n == *cap) {
		size_t nc = *cap ? *cap * 2 : 1024;
		struct lat_run *p = realloc(warp->runs, nc * sizeof(*p));

		if (!p)
			return -ENOMEM;
		warp->runs = p;
		*cap = nc;
	}
	r = &warp->runs[warp->runs_n++];
	*r = (struct lat_run){ .v0 = (uint32_t)v, .n = 1, .m = (uint8_t)m };
	for (int i = 0; i < m; i++)
		r->off[i] = (int32_t)(node[i] - (long)v);
	return 0;
}

/* A run's place in om_warp.runs: a level-0 run of row r reads rows
 * r - 1 .. r + 1, so the level-1 runs of rows up to r + 1 go before it
 * (key row: r for the level-0 run, its row - 1 for a level-1 run). */
struct run_key {
	int row, level;
	uint32_t v0;
	size_t at;
};

static int
run_key_cmp(const void *pa, const void *pb)
{
	const struct run_key *a = pa, *b = pb;

	if (a->row != b->row)
		return a->row < b->row ? -1 : 1;
	if (a->level != b->level)
		return a->level > b->level ? -1 : 1;	/* level 1 first */
	return (a->v0 > b->v0) - (a->v0 < b->v0);
}

/*
 * Orders the runs (built level 1 then level 0) so that the means go down
 * the grid once, not once per level: each level-1 run as late as the
 * level-0 runs that read it allow. A level-1 run reads only exact vertices
 * (from Psi), and no run reads a level-0 vertex, so the frame is the same.
 * A level-1 run goes by its first row, a level-0 run by its last (runs
 * keep to one row in practice: a step is under 256 vertices).
 */
static int
runs_interleave(struct om_warp *warp)
{
	size_t n = warp->runs_n;
	struct run_key *key = malloc((n ? n : 1) * sizeof(*key));
	struct lat_run *sorted = malloc((n ? n : 1) * sizeof(*sorted));

	if (!key || !sorted) {
		free(key);
		free(sorted);
		return -ENOMEM;
	}
	for (size_t k = 0; k < n; k++) {
		const struct lat_run *r = &warp->runs[k];
		size_t last = r->v0 + (size_t)(r->n - 1) * r->step;
		int c = warp->region_cr[(size_t)r->v0 * 2];
		int row = warp->region_cr[(size_t)r->v0 * 2 + 1];
		int level = c % 2 == 0 && row % 2 == 0;

		key[k] = (struct run_key){
			level ? row - 1 : warp->region_cr[last * 2 + 1], level,
			r->v0, k };
	}
	qsort(key, n, sizeof(*key), run_key_cmp);
	for (size_t k = 0; k < n; k++)
		sorted[k] = warp->runs[key[k].at];
	free(warp->runs);
	warp->runs = sorted;
	free(key);
	return 0;
}

/*
 * Chooses each region vertex's LAT_* and keeps in Psi only the LAT_EXACT ones.
 * A vertex is interpolated when the bound of om__rbf_bound_setup, applied to
 * its Psi row minus the mean of its neighbours' rows (the error of the mean is
 * that row times alpha), stays under OM_WARP_COARSE_TOL_MM for every weight:
 * the approximation's error is bounded where it is used, and range steps or the
 * slit's fade, where the field is not smooth, stay exact. At level 0 a level-1
 * neighbour's row is already its own mean's, so the bound is of the whole
 * chain.
 */
int
om__lattice_build(struct om_warp *warp)
{
	size_t n = warp->region_n, k = 0, nb = 0, cap = 0;
	double *lin = malloc(N * 3 * OM_EXPR_COUNT * sizeof(*lin));
	double beta[WARP_MAX];
	double *rows = malloc(BATCH * N * sizeof(*rows));
	double *prod = malloc(BATCH * 3 * OM_EXPR_COUNT * sizeof(*prod));
	size_t batch[BATCH];
	long nodes[BATCH][4];
	int ms[BATCH];
	double bound[BATCH];
	uint8_t kind[BATCH], *lat = calloc(n ? n : 1, 1);
	bool all;
	int ret = -ENOMEM;

	warp->exact = malloc((n + P) * sizeof(*warp->exact));
	if (!lin || !rows || !prod || !lat || !warp->exact)
		goto err;
	/* With `all` (the image domain's remainder has no bound: a point
	 * could reach the axis at the extreme weights) beta stays 0 and the
	 * bound is that of the part linear in w; BENCHMARKS.md has the
	 * measured error. */
	ret = om__rbf_bound_setup(warp, lin, beta, &all);
	if (ret < 0)
		goto err;
	/* Level 1, then level 0 against the rows level 1 leaves: batches
	 * of difference rows (BATCH x n, column-major), one dgemm for their
	 * linear parts, as om__rbf_region's bound. */
	for (int level = 1; level >= 0; level--) {
		if (level == 0)
			lattice_level_rows(warp, lat);
		for (size_t v = 0; v <= n; v++) {
			long node[4];
			int m = v < n ? lattice_nodes(warp, v, level, node) : 0;

			if (m > 0) {
				memcpy(nodes[nb], node, sizeof(node));
				ms[nb] = m;
				kind[nb] = m == 4 ? LAT_CELL :
					   warp->region_cr[v * 2] >> level & 1 ?
					   LAT_ROW : LAT_COL;
				batch[nb++] = v;
			}
			if (nb < BATCH && v < n)
				continue;
			if (nb == 0)
				continue;
			lattice_diff(warp, batch, nodes, ms, nb, rows);
			om__rbf_batch_bounds(warp, rows, nb, lin,
					     all ? NULL : beta, prod, bound);
			for (size_t b = 0; b < nb; b++)
				if (bound[b] < OM_WARP_COARSE_TOL_MM)
					lat[batch[b]] = kind[b];
			nb = 0;
		}
	}
	/* the runs, level by level in region order (runs_interleave then
	 * puts them in the order the means run). The row, column and cell
	 * vertices alternate along a row, so each kind has a run of its own
	 * open (last[kind]); a vertex that does not continue it starts a new
	 * one. */
	for (int level = 1; level >= 0; level--) {
		size_t last[LAT_CELL + 1] = { SIZE_MAX, SIZE_MAX, SIZE_MAX,
					      SIZE_MAX };

		for (size_t v = 0; v < n; v++) {
			long node[4];
			int m = lat[v] == LAT_EXACT ? 0 :
				lattice_nodes(warp, v, level, node);
			struct lat_run *r;

			if (m <= 0)
				continue;	/* exact, or another level */
			r = last[lat[v]] == SIZE_MAX ? NULL :
			    &warp->runs[last[lat[v]]];
			if (run_extends(r, v, node, m)) {
				r->step = r->n == 1 ? (uint8_t)(v - r->v0) :
						      r->step;
				r->n++;
				continue;
			}
			ret = run_push(warp, &cap, v, node, m);
			if (ret < 0)
				goto err;
			last[lat[v]] = warp->runs_n - 1;
		}
	}
	ret = runs_interleave(warp);	/* also leaves them exactly sized */
	if (ret < 0)
		goto err;
	/* Compact Psi to the exact vertices in place: vertex v's elements
	 * move to slot k <= v, never onto an element not yet moved. */
	for (size_t v = 0; v < n; v++) {
		if (lat[v] != LAT_EXACT)
			continue;
		for (int j = 0; j < N; j++)
			warp->psi[((k / P) * N + j) * P + k % P] =
				warp->psi[((v / P) * N + j) * P + v % P];
		warp->exact[k++] = (uint32_t)v;
	}
	warp->exact_n = k;
	/* (kept where it is when half precision replaces it next) */
	om__rbf_psi_finish(warp, k, warp->params.half ? 0 : warp->panels + 1);
	for (; k < warp->panels * P; k++)
		warp->exact[k] = (uint32_t)n;
	{	/* the compaction needed n + P slots; Psi alpha reads these */
		uint32_t *fit = realloc(warp->exact, warp->panels * P *
						     sizeof(*fit));

		warp->exact = fit ? fit : warp->exact;
	}
	ret = 0;
err:
	free(lin);
	free(rows);
	free(prod);
	free(lat);
	return ret;
}

/*
 * Coarse warp, per frame, after Psi alpha has stored the exact vertices:
 * each interpolated one gets the mean of its neighbours, level 1 first
 * (from nodes, all exact) before the level 0 (from nodes and level 1)
 * that read it, run after run (struct lat_run, in runs_interleave's order:
 * one sweep down the grid): a run's vertices are a fixed step apart and
 * their neighbours at fixed offsets, so nothing but disp is read per
 * vertex.
 */
/* The x, y, z at p as the first three lanes; the fourth is the next
 * vertex's x (disp has a spare panel at its end), unused. */
static inline __m128
xyz_load(const float *p)
{
	return _mm_loadu_ps(p);
}

static inline void
xyz_store(float *p, __m128 v)
{
	_mm_storel_pi((__m64 *)p, v);
	_mm_store_ss(p + 2, _mm_movehl_ps(v, v));
}

void
om__lattice_expand(const struct om_warp *warp, float *disp)
{
	const struct lat_run *run = warp->runs, *end = run + warp->runs_n;
	const __m128 quarter = _mm_set1_ps(0.25f), half = _mm_set1_ps(0.5f);

	for (; run < end; run++) {
		float *o = disp + (size_t)run->v0 * 3;
		const ptrdiff_t st = (ptrdiff_t)run->step * 3;
		const ptrdiff_t a = (ptrdiff_t)run->off[0] * 3;
		const ptrdiff_t b = (ptrdiff_t)run->off[1] * 3;

		if (run->m == 4) {
			const ptrdiff_t c = (ptrdiff_t)run->off[2] * 3;
			const ptrdiff_t f = (ptrdiff_t)run->off[3] * 3;

			/* o = ((a + b) + (c + f)) / 4, per coordinate */
			for (int k = 0; k < run->n; k++, o += st)
				xyz_store(o, _mm_mul_ps(_mm_add_ps(
					_mm_add_ps(xyz_load(o + a), xyz_load(o + b)),
					_mm_add_ps(xyz_load(o + c), xyz_load(o + f))),
					quarter));
		} else {
			/* o = (a + b) / 2 */
			for (int k = 0; k < run->n; k++, o += st)
				xyz_store(o, _mm_mul_ps(_mm_add_ps(xyz_load(o + a),
								   xyz_load(o + b)),
							half));
		}
	}
}

/*
 * The view mesh (om_basis_view_mesh_create, core/basis.h): the expression
 * basis's grid (grid.h) finer on the face, along the ears' outline and the
 * lips, within a vertex budget.
 */
#include "config.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "core/basis.h"
#include "grid.h"

/*
 * The face box of the view mesh: the bounding box of the thesis's 59 points
 * (a denser model's extras lie within it) but the
 * two beside the ears (which would widen it to half the head), with a
 * margin of a quarter of its size on each side (forehead, cheeks, under
 * the chin), clamped to the grid.
 */
static void
face_box(const struct om_warp *warp, int box[4])
{
	const struct om_scan *scan = om_warp_scan(warp);
	double lo[2] = { 1e30, 1e30 }, hi[2] = { -1e30, -1e30 };
	double img[OM_POINT_MAX][2];
	int lim[2] = { scan->cols - 1, scan->rows - 1 };

	om_warp_source_pixels(warp, img);
	for (int i = 0; i < OM_LANDMARK_COUNT; i++)
		for (int k = 0; i != OM_LM_E_R && i != OM_LM_E_L && k < 2;
		     k++) {
			lo[k] = fmin(lo[k], img[i][k]);
			hi[k] = fmax(hi[k], img[i][k]);
		}
	for (int k = 0; k < 2; k++) {
		double m = 0.25 * (hi[k] - lo[k]);

		box[k] = (int)fmax(0, floor(lo[k] - m));
		box[k + 2] = (int)fmin(lim[k], ceil(hi[k] + m));
	}
}

/*
 * The view mesh's ear bands: the columns from EAR_BACK of a 512-column
 * scan's width (scaled) behind the points beside the ears, E_r and E_l, to
 * EAR_FRONT in front of them (the ear's outermost rim, seen from the
 * front, lies 5-25 columns behind them on the demo). Seen from the front the outline of the head, the ears, the neck and
 * the shoulders lies there (a quarter turn from the face): sampled at the
 * back's coarse step it is a staircase, so the bands keep the face's step.
 * In the rows from EAR_UP above those points to EAR_DOWN below (a 450-row
 * scan's, scaled; the demo's ear tops are 44 rows above)
 * the bands are sampled every EAR_STEP columns (or the face's step, if
 * finer): the ear's rim turns within
 * a few columns, and a coarser step misses where it is outermost row by
 * row (saw-teeth along the ear's outline). Level 2 is all of it, 1 the
 * bands only, 0 none (what a tight budget falls back to).
 */
#define EAR_BACK 32
#define EAR_FRONT 16
#define EAR_UP 48
#define EAR_DOWN 40
#define EAR_STEP 2

static void
ear_bands(const struct om_warp *warp, double sc, double sr, int level,
	  struct grid *g)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double img[OM_POINT_MAX][2];
	/* the part behind in angle (a smaller scan's is narrower, never
	 * under the front's) */
	int wf = (int)lrint(EAR_FRONT * sc);
	int wb = (int)fmax(wf, lrint(EAR_BACK * scan->cols /
				     (double)OM_SCAN_DEFAULT_COLS));
	double lo = 1e30, hi = -1e30;

	if (level == 0)
		return;
	om_warp_source_pixels(warp, img);
	g->col.nband = 2;
	g->col.band_step = g->col.fine;
	for (int j = 0; j < 2; j++) {
		const double *e = img[j ? OM_LM_E_L : OM_LM_E_R];
		int c = (int)lrint(e[0]);
		/* behind: towards column 0 on the left of the face's middle */
		bool left = c < scan->cols / 2;
		int b = c - (left ? wb : wf), f = c + (left ? wf : wb);

		g->col.band_lo[j] = b < 0 ? 0 : b;
		g->col.band_hi[j] = f > scan->cols - 1 ? scan->cols - 1 : f;
		lo = fmin(lo, e[1]);
		hi = fmax(hi, e[1]);
	}
	g->ear_col = g->col;
	if (level < 2)
		return;
	/* never coarser than the face's own step (a small scan's finest mesh
	 * has step 1, and its bands may cover most of the head) */
	g->ear_col.band_step = (int)fmax(1, fmin(g->col.fine,
						 lrint(EAR_STEP * sc)));
	g->ear_lo = (int)floor(lo) - (int)lrint(EAR_UP * sr);
	g->ear_hi = (int)ceil(hi) + (int)lrint(EAR_DOWN * sr);
}

/*
 * The view mesh's rows of their own (grid.seg): the back of the head keeps
 * only its own step's rows (its columns' step: the face's rows there were
 * thin slivers of 4 x 1), the lips' rows (every row the slit's box
 * touches, every column) only around the slit, the ears' bands (in up to
 * three pieces: band_pieces) the face's rows and those ear_rows adds.
 * Segment ends are columns every row keeps
 * (no vertex added for them); their T-junctions are split. False, g
 * unchanged, when the layout is not the usual one (the bands over the
 * face box on a small scan): the global rows then.
 */
enum { BACK, BAND, SIDE, FACE, SLIT };

static int
snap(const int *list, int n, int x, bool up)
{
	int best = up ? INT_MAX : -1;

	for (int i = 0; i < n; i++)
		if (up ? list[i] >= x && list[i] < best :
			 list[i] <= x && list[i] > best)
			best = list[i];
	return best;
}

/* Range at (c, r) for interpolation: 0 without data. */
static double
rho_at(const struct om_scan *scan, int c, int r)
{
	float v = scan->range[(size_t)r * scan->cols + c % scan->cols];

	return om_range_valid(v) ? v : 0.0;
}

/*
 * Row r's outline seen from the front over band j's columns: the column
 * of the largest x = rho |sin theta| (-1 without data), x in *x.
 */
static int
outline_col(const struct om_scan *scan, const struct grid *g, int j, int r,
	    double *x)
{
	int best = -1;

	*x = 0;
	for (int c = g->col.band_lo[j]; c <= g->col.band_hi[j]; c++) {
		double v = rho_at(scan, c, r) * fabs(sin(om_scan_theta(scan, c)));

		if (v > *x) {
			*x = v;
			best = c;
		}
	}
	return best;
}

/*
 * The ear's rim in band j: the columns where the ears' rows' outline lies
 * behind the point beside the ear (E_r, E_l: in front of it, the head's
 * side above and below the ear), RIM_PAD more either side, widened to
 * columns every row keeps (both, nl of them). False without such rows.
 */
#define RIM_PAD 2

static bool
rim_cols(const struct om_warp *warp, const struct grid *g, int j,
	 const int *both, int nl, int *a, int *b)
{
	const struct om_scan *scan = om_warp_scan(warp);
	double img[OM_POINT_MAX][2], x;
	int lo = INT_MAX, hi = -1, ce;
	bool left;

	om_warp_source_pixels(warp, img);
	ce = (int)lrint(img[j ? OM_LM_E_L : OM_LM_E_R][0]);
	left = ce < scan->cols / 2;
	for (int r = (int)fmax(0, g->ear_lo); r <= g->ear_hi && r < scan->rows;
	     r++) {
		int c = outline_col(scan, g, j, r, &x);

		if (c >= 0 && (left ? c < ce : c > ce)) {
			lo = c < lo ? c : lo;
			hi = c > hi ? c : hi;
		}
	}
	if (hi < 0)
		return false;
	*a = snap(both, nl, lo - RIM_PAD, false);
	*b = snap(both, nl, hi + RIM_PAD, true);
	return *a >= 0 && *b != INT_MAX;
}

/*
 * Band j's segments' first columns: the band's own, then, with the ears'
 * rows, the rim's ends inside it (the rim a segment of its own: ear_rows
 * adds rows only where the outline lies, at the rim's columns' cost).
 */
static int
band_pieces(const struct om_warp *warp, const struct grid *g, int j,
	    const int *both, int nl, int out[3])
{
	int lo = g->col.band_lo[j], hi = snap(both, nl, g->col.band_hi[j],
					      false), a, b, n = 0;

	out[n++] = lo;
	if (g->ear_hi < g->ear_lo || !rim_cols(warp, g, j, both, nl, &a, &b))
		return n;
	if (a > lo && a < hi)
		out[n++] = a;
	if (b > out[n - 1] && b < hi)
		out[n++] = b;
	return n;
}

static bool
local_rows(const struct om_warp *warp, const int box[4], int fc,
	   uint8_t *masks, struct grid *g)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols, rows = scan->rows, nb = 0, nl = 0;
	int *a = malloc((size_t)cols * sizeof(*a));
	int *e = malloc((size_t)cols * sizeof(*e));
	int *both = malloc((size_t)cols * sizeof(*both));
	int *rl = malloc((size_t)rows * sizeof(*rl));
	int bound[MAX_SEG + 1], type[MAX_SEG], piece[3];
	struct axis face = g->row, back = g->row;
	double slit[4];
	bool has_slit = om_warp_slit_box(warp, slit), ok = false;

	if (!a || !e || !both || !rl)
		goto out;
	{
		int na = om__kept_lines(cols, &g->col, a);
		int ne = om__kept_lines(cols, &g->ear_col, e);

		for (int i = 0, j = 0; i < na && j < ne;) {
			if (a[i] == e[j]) {
				both[nl++] = a[i];
				i++;
				j++;
			} else if (a[i] < e[j]) {
				i++;
			} else {
				j++;
			}
		}
	}
#define BOUND(x, t) (bound[nb] = (x), type[nb++] = (t))
	BOUND(0, BACK);
	if (g->col.nband == 2) {
		int j0 = g->col.band_lo[0] <= g->col.band_lo[1] ? 0 : 1;

		for (int i = 0, n = band_pieces(warp, g, j0, both, nl, piece);
		     i < n; i++)
			BOUND(piece[i], BAND);
		BOUND(snap(both, nl, g->col.band_hi[j0], false), SIDE);
	}
	BOUND(box[0], FACE);
	if (has_slit) {
		BOUND(snap(both, nl, (int)floor(slit[0]) - fc, false), SLIT);
		BOUND(snap(both, nl, (int)ceil(slit[2]) + fc, true), FACE);
	}
	BOUND(snap(both, nl, box[2], false), g->col.nband == 2 ? SIDE : BACK);
	if (g->col.nband == 2) {
		int j1 = g->col.band_lo[0] <= g->col.band_lo[1] ? 1 : 0;

		for (int i = 0, n = band_pieces(warp, g, j1, both, nl, piece);
		     i < n; i++)
			BOUND(piece[i], BAND);
		BOUND(snap(both, nl, g->col.band_hi[j1], false), BACK);
	}
#undef BOUND
	bound[nb] = cols;
	for (int k = 0; k < nb; k++)
		if (bound[k] < 0 || bound[k] == INT_MAX ||
		    bound[k + 1] <= bound[k])
			goto out;
	/* face rows: the row axis without the slit's; back rows: every
	 * m-th of them in the face box (its coarse step), the same outside */
	face.keep_lo = back.keep_lo = 1;
	face.keep_hi = back.keep_hi = 0;
	back.fine = back.coarse;
	memset(masks, 0, (size_t)MAX_SEG * rows);
	for (int k = 0; k < nb; k++) {
		uint8_t *m = masks + (size_t)k * rows;
		int n = om__kept_lines(rows, type[k] == BACK ? &back : &face, rl);

		for (int i = 0; i < n; i++)
			m[rl[i]] = 1;
		if (type[k] == SLIT)
			for (int r = (int)fmax(0, g->row.keep_lo);
			     r <= g->row.keep_hi && r < rows; r++)
				m[r] = 1;
		g->seg[k] = (struct seg){ bound[k], bound[k + 1], m,
					  type[k] == SLIT, type[k] == BAND };
	}
	g->nseg = nb;
	/* the lips' rows: every column around the slit */
	g->slit_col = (struct axis){ 1, 1, 0, cols - 1, 1, 0, 0, 0,
				     { 0 }, { 0 } };
	g->slit_lo = (int)g->row.keep_lo;
	g->slit_hi = (int)g->row.keep_hi;
	ok = true;
out:
	free(a);
	free(e);
	free(both);
	free(rl);
	return ok;
}

/*
 * Rows added to the ears' bands' pieces where their outline changes most:
 * per row the band's outline seen from the front (its largest |x| = rho
 * |sin theta| over every column of the band, data or not kept); of the
 * rows [ear_lo, ear_hi] a piece does not keep and whose outline lies in
 * its columns, the one whose outline is furthest from the straight line
 * between the kept rows either side of it (what the mesh shows there),
 * while over EAR_TOL mm and the row's vertices fit in `allowance`: the
 * ear's top and bottom, where the outline jumps, get rows first, then the
 * rim's middle, in the rim's piece at its columns' cost (band_pieces).
 * Returns the vertices added (an upper bound: the columns with data in
 * those rows and the piece's two ends).
 */
#define EAR_TOL 0.3

static size_t
ear_rows(const struct om_warp *warp, struct grid *g, size_t allowance)
{
	const struct om_scan *scan = om_warp_scan(warp);
	int cols = scan->cols, rows = scan->rows;
	int *e = malloc((size_t)cols * sizeof(*e)), ne;
	double *X = calloc((size_t)MAX_SEG * rows, sizeof(*X));
	int *A = calloc((size_t)MAX_SEG * rows, sizeof(*A));
	size_t added = 0;

	if (!e || !X || !A)
		goto out;
	ne = om__kept_lines(cols, &g->ear_col, e);
	for (int s = 0; s < g->nseg; s++) {
		const struct seg *sg = &g->seg[s];
		/* the band the segment is a piece of */
		int j = sg->lo >= g->col.band_lo[1] &&
			sg->lo < g->col.band_hi[1] ? 1 : 0;
		/* the piece's columns; the band's last piece reaches to
		 * band_hi (it ends at a column every row keeps) */
		int hi = s + 1 < g->nseg && g->seg[s + 1].band ? sg->hi :
			 g->col.band_hi[j];

		if (!sg->band)
			continue;
		for (int r = 0; r < rows; r++) {
			int c = outline_col(scan, g, j, r, &X[s * rows + r]);

			/* -1: the outline lies in another piece (or none) */
			A[s * rows + r] = c >= sg->lo && c <= hi ? c : -1;
		}
	}
	for (;;) {
		double worst = EAR_TOL;
		int bs = -1, br = -1;
		size_t bcost = 0;

		for (int s = 0; s < g->nseg; s++) {
			const struct seg *sg = &g->seg[s];
			const double *x = X + s * rows;

			if (!sg->band)
				continue;
			for (int r = (int)fmax(1, g->ear_lo);
			     r <= g->ear_hi && r < rows - 1; r++) {
				int ra = r, rb = r;
				double err;
				size_t cost = 2;	/* the segment's ends */

				/* a row helps where the outline lies */
				if (sg->rows[r] || A[s * rows + r] < 0)
					continue;
				while (ra > 0 && !sg->rows[ra])
					ra--;
				while (rb < rows - 1 && !sg->rows[rb])
					rb++;
				if (!sg->rows[ra] || !sg->rows[rb])
					continue;
				err = fabs(x[r] - (x[ra] + (x[rb] - x[ra]) *
						   (r - ra) / (rb - ra)));
				for (int i = 0; i < ne; i++)
					cost += e[i] > sg->lo && e[i] < sg->hi &&
						rho_at(scan, e[i], r) > 0;
				if (err > worst && cost <= allowance - added) {
					worst = err;
					bs = s;
					br = r;
					bcost = cost;
				}
			}
		}
		if (bs < 0)
			break;
		g->seg[bs].rows[br] = 1;
		added += bcost;
	}
out:
	free(A);
	free(X);
	free(e);
	return added;	/* what the rows add */
}

/*
 * The finest face and back the budget takes, the ears' outline first
 * (core/basis.h); what the budget leaves goes to the ears' rows.
 */
int
om_basis_view_mesh_create(const struct om_warp *warp, size_t max_vertices,
			  struct om_mesh **out, const struct om_log *log)
{
	int box[4], ret = 0;
	size_t last = 0;
	/* Steps are counted on a 512 x 450 scan and scaled with a larger one,
	 * so the same budget is met at any scan size (the slit keeps about
	 * the same share of the columns, the face of the rows). */
	const struct om_scan *scan = om_warp_scan(warp);
	double sc = fmax(1.0, scan->cols / (double)OM_SCAN_DEFAULT_COLS);
	double sr = fmax(1.0, scan->rows / (double)OM_SCAN_DEFAULT_ROWS);
	uint8_t *masks = malloc((size_t)MAX_SEG * scan->rows);

	if (!masks) {
		om_log_error(log, "view mesh: out of memory");
		return -ENOMEM;
	}
	face_box(warp, box);
	/* The ears' outline first (ear_bands' levels 2, 1, 0: the saw-teeth
	 * are what a viewer sees first); for each level the finest face, and
	 * for each the back of the head at 2, 3, 4 times the face's step (at
	 * most 32 pixels of a 512 x 450 scan: a coarser back would cut
	 * through the silhouette's curve visibly); at level 2 what the
	 * budget leaves goes to ear_rows. */
	for (int ears = 2; ears >= 0; ears--)
		for (int fine = 1; fine <= OM_BASIS_MAX_STEP; fine++)
		for (int m = 2; m <= 4; m++) {
			int fc = (int)lrint(fine * sc), fr = (int)lrint(fine * sr);
			struct grid g;
			struct om_mesh *mesh;
			size_t added = 0;
			bool local;

			if (fine * m > 32)
				continue;
			om__uniform_grid(warp, fine, &g);
			g.col.fine = fc;
			g.row.fine = fr;
			g.col.coarse = fc * m;
			g.row.coarse = fr * m;
			g.col.lo = box[0];
			g.col.hi = box[2];
			g.row.lo = box[1];
			g.row.hi = box[3];
			ear_bands(warp, sc, sr, ears, &g);
			local = local_rows(warp, box, fc, masks, &g);
			ret = om__grid_mesh(warp, &g, &mesh, log);
			if (ret < 0)
				goto out;
			last = mesh->vertex_count;
			if (max_vertices && last > max_vertices) {
				om_mesh_destroy(mesh);
				continue;
			}
			if (local && ears == 2) {
				added = ear_rows(warp, &g, max_vertices ?
						 max_vertices - last : SIZE_MAX);
				om_mesh_destroy(mesh);
				ret = om__grid_mesh(warp, &g, &mesh, log);
				if (ret < 0)
					goto out;
				last = mesh->vertex_count;
				if (max_vertices && last > max_vertices) {
					om_mesh_destroy(mesh);	/* not expected */
					continue;
				}
			}
			om_log_info(log, "view mesh: %zu vertices, face step "
				    "%d x %d in columns %d..%d, rows %d..%d, "
				    "back step %d x %d, ears %s (%zu vertices "
				    "in rows of their own)%s", last, fc, fr,
				    box[0], box[2], box[1], box[3], fc * m,
				    fr * m, ears == 2 ? "and their rows" : ears ?
				    "columns only" : "at the back's step",
				    added, local ? ", the lips' rows every "
				    "column around the slit" : "");
			*out = mesh;
			goto out;
		}
	om_log_error(log, "view mesh: a budget of %zu vertices is below the "
		     "coarsest view mesh (%zu vertices)", max_vertices, last);
	ret = -EINVAL;
out:
	free(masks);
	return ret;
}


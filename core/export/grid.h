/*
 * The coarse grids of the expression basis's meshes (basis.c) and the
 * view mesh's (view_mesh.c). Private to core/export/.
 */
#ifndef OM_EXPORT_GRID_H
#define OM_EXPORT_GRID_H

#include <stdbool.h>
#include <stdint.h>

#include "core/basis.h"

/*
 * Which grid lines of one axis (n of them) a coarse grid keeps: every
 * fine-th line from lo within [lo, hi], every band_step-th from band_lo[j]
 * within each of the nband bands [band_lo[j], band_hi[j]], every
 * coarse-th one (from 0)
 * outside them, line 0 always (the column that closes the cylinder), and
 * every line in [keep_lo, keep_hi] (the rows the mouth slit's bounding
 * box touches, so that the lips keep their full-grid edges and the closed
 * mouth shows a one-row gap, not a step-high one). Returns the count; out
 * (caller's, n entries) gets them ascending.
 */
struct axis {
	int fine, coarse, lo, hi;
	double keep_lo, keep_hi;
	int nband, band_step, band_lo[2], band_hi[2];
};

int om__kept_lines(int n, const struct axis *a, int *out);

/*
 * A grid's kept rows and, per row, its kept columns: those of `col`, of
 * `ear_col` in the rows [ear_lo, ear_hi] (finer around the ears), of
 * `slit_col` in the rows [slit_lo, slit_hi] (finer along the lips). With
 * nseg > 0 the rows are the segments': seg[k] is the columns [lo, hi]
 * (hi = cols: column 0 again, around the cylinder), in order around it,
 * each with its own rows (rows[r] nonzero: kept), so that the back of the
 * head, the ears and the lips keep the rows they need only where they need
 * them (the view mesh); nseg 0: one segment of the `row` axis' rows.
 */
#define MAX_SEG 13
struct grid {
	struct axis col, row, ear_col, slit_col;
	int ear_lo, ear_hi, slit_lo, slit_hi;
	int nseg;
	struct seg {
		int lo, hi;
		uint8_t *rows;
		bool slit;	/* its slit rows take slit_col */
		bool band;	/* an ear's band: ear_rows adds rows */
	} seg[MAX_SEG];
};

/* The uniform grid of om_basis_mesh_create: every step-th line. */
void om__uniform_grid(const struct om_warp *warp, int step, struct grid *g);

/* The mesh of grid g (triangles as om_basis_mesh_create makes them). */
int om__grid_mesh(const struct om_warp *warp, const struct grid *g,
		  struct om_mesh **out, const struct om_log *log);

#endif

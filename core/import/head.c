/*
 * A head from a mesh, ready to enrol (import.h, om_import_head): the cast
 * with its holes filled and, with a face model, the proposed landmarks.
 * omote enroll --mesh and the server's Propose (server/propose.c) both
 * come here.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#include "core/import.h"

/* Millimetres per unit of a head mesh: of 1 (mm), 10 (cm), 25.4 (inch)
 * and 1000 (m), the one that makes the upper half's width nearest 160 mm. */
static double
guess_units(const struct om_import_mesh *m)
{
	static const double units[] = { 1, 10, 25.4, 1000 };
	double ylo = INFINITY, yhi = -INFINITY, xlo = INFINITY,
	       xhi = -INFINITY, best = 1, err = INFINITY;

	for (size_t i = 0; i < m->vertex_count; i++) {
		ylo = fmin(ylo, m->position[3 * i + 1]);
		yhi = fmax(yhi, m->position[3 * i + 1]);
	}
	for (size_t i = 0; i < m->vertex_count; i++)
		if (m->position[3 * i + 1] >= 0.5 * (ylo + yhi)) {
			xlo = fmin(xlo, m->position[3 * i]);
			xhi = fmax(xhi, m->position[3 * i]);
		}
	for (size_t k = 0; k < sizeof(units) / sizeof(units[0]); k++) {
		double e = fabs(log((xhi - xlo) * units[k] / 160.0));

		if (e < err) {
			err = e;
			best = units[k];
		}
	}
	return best;
}

/* The cast with holes filled, as omote import makes it. */
static int
cast(const struct om_import_mesh *mesh, const struct om_import_params *ip,
     struct om_head *h, const struct om_log *log)
{
	int rc;

	om_scan_destroy(h->scan);
	h->scan = NULL;
	om_holes_fini(&h->holes);
	rc = om_import_cast(mesh, ip, &h->scan, &h->geo, log);
	if (rc == 0)
		rc = om_holes_fill(h->scan, 0, NULL, &h->holes, log);
	if (rc < 0)
		return rc;
	om_log_info(log, "cast into %d x %d (coverage %.1f %%), %zu hole%s "
		    "filled", h->scan->cols, h->scan->rows,
		    100 * h->geo.coverage, h->holes.filled,
		    h->holes.filled == 1 ? "" : "s");
	return 0;
}

int
om_import_head(const struct om_import_mesh *mesh,
	       const struct om_import_params *params,
	       const struct om_face_template *t, struct om_head *out,
	       const struct om_log *log)
{
	struct om_import_params ip = *params;
	struct om_head h;
	int rc;

	memset(&h, 0, sizeof(h));
	if (!(ip.mm_per_unit > 0)) {
		h.units_guessed = true;
		ip.mm_per_unit = guess_units(mesh);
		om_log_info(log, "%g mm per unit (from the head's width)",
			    ip.mm_per_unit);
	}
	rc = cast(mesh, &ip, &h, log);
	if (rc == 0 && t)
		rc = om_autolandmarks_propose(h.scan, t, &h.proposal, log);
	/* A guessed unit is set right by the face model's size (a mesh
	 * without units, as LeePerrySmith.glb): cast again. */
	if (rc == 0 && t && h.units_guessed &&
	    fabs(h.proposal.scale / t->mm_per_unit - 1) > 0.1) {
		ip.mm_per_unit *= t->mm_per_unit / h.proposal.scale;
		om_log_info(log, "the face is %.0f %% of an average one at that "
			    "unit: %.3g mm per unit instead",
			    100 * h.proposal.scale / t->mm_per_unit,
			    ip.mm_per_unit);
		rc = cast(mesh, &ip, &h, log);
		if (rc == 0)
			rc = om_autolandmarks_propose(h.scan, t, &h.proposal,
						      log);
	}
	if (rc < 0) {
		om_head_fini(&h);
		return rc;
	}
	h.proposed = t != NULL;
	h.mm_per_unit = ip.mm_per_unit;
	*out = h;
	return 0;
}

void
om_head_fini(struct om_head *h)
{
	om_scan_destroy(h->scan);
	om_holes_fini(&h->holes);
	memset(h, 0, sizeof(*h));
}

/*
 * The mouth's interior (issue 20: the ICT truth of anger reads angry
 * because its upper lip lifts off the teeth; a parted mouth without teeth
 * is either a dark hole, which reads as surprise, or the lip's colour).
 *
 * Where the warp parts the lips (the pixels of the opened slit that no
 * triangle covered: raster_holes.c), the frame shows what a real mouth
 * shows there. The upper teeth belong to the skull: their edge stays
 * TEETH_EDGE_MM below the neutral slit whatever the lips do, and a rising
 * upper lip uncovers them from its own edge down. The lower teeth ride the
 * jaw: their edge starts TEETH_OVERBITE_MM above the upper one (behind it,
 * hidden) and drops with the chin (menton, point 29), so the dark cavity
 * opens between the two rows only when the jaw does. Teeth show only where
 * the lips parted by TEETH_PART_MM or more: the neutral's slit (the lips'
 * one row apart) that a closed mouth carries along stays as it was. Each crown is
 * TEETH_CROWN_MM tall; past it (a lip raised further) the pixel is the
 * lip's again. Everything is the scan's own: the neutral slit, the warped
 * lips and the chin of this frame.
 *
 * The shading: a light ivory, in the lips' shadow right under each lip
 * edge (TEETH_LIP_SHADOW_MM), darker toward the mouth corners where the
 * arch turns away into the cheeks, the lower row darker than the upper
 * (it stands behind it), and a faint line between the front teeth.
 */
#include "config.h"

#include <math.h>
#include <string.h>

#include "core/teeth.h"
#include "ramp.h"
#include "teeth.h"

#define TEETH_EDGE_MM OM_TEETH_EDGE_MM
#define TEETH_OVERBITE_MM OM_TEETH_OVERBITE_MM
#define TEETH_CROWN_MM OM_TEETH_CROWN_MM
#define TEETH_PART_MM 1.0	/* the lips' parting that shows teeth */
#define TEETH_LIP_SHADOW_MM 1.5	/* shadow under a lip's edge */

static const float tooth_rgb[3] = OM_TEETH_RGB;

void
om__teeth_frame(const struct om_warp *warp, const double poly[10][2],
		const double chin[2], struct om__mouth *m)
{
	static const int upper[SLIT_VERTS] = {
		OM_LM_MOUTH_CORNER_R, OM_LM_SLIT_UPPER_20, OM_LM_SLIT_UPPER_40,
		OM_LM_SLIT_UPPER_60, OM_LM_SLIT_UPPER_80, OM_LM_MOUTH_CORNER_L };

	for (int k = 0; k < SLIT_VERTS; k++) {
		int lower = k == 0 || k == SLIT_VERTS - 1 ? upper[k] :
			    upper[k] + 1;
		/* poly: 0 and 5 the corners, 1..4 the upper lip, 9..6 the
		 * lower one */
		const double *lo = poly[k == 0 ? 0 : k == 5 ? 5 : 10 - k];

		memcpy(m->upper[k], poly[k], sizeof(m->upper[k]));
		memcpy(m->lower[k], lo, sizeof(m->lower[k]));
		m->parted[k][0] = (m->upper[k][0] + m->lower[k][0]) / 2.0;
		m->parted[k][1] = (m->lower[k][1] - m->upper[k][1] -
				   (warp->src_img[lower][1] -
				    warp->src_img[upper[k]][1])) * warp->s_r;
	}
	m->jaw_mm = fmax((chin[1] - warp->src_img[OM_LM_CHIN_TIP][1]) *
			 warp->s_r, 0.0);
	m->c_mid = (warp->slit[0][0] + warp->slit[SLIT_VERTS - 1][0]) / 2.0;
	m->half_mm = fabs(warp->slit[SLIT_VERTS - 1][0] - warp->slit[0][0]) /
		     2.0 * warp->s_c;
}

float
om_teeth_shade(double x, double half_mm, double gap_mm, double from_lip_mm)
{
	static const double gaps[] = OM_TEETH_GAPS_MM;
	double f, u;

	u = half_mm > 0 ? fabs(x) / half_mm : 1.0;
	f = 1.0 - (1.0 - OM_TEETH_CORNER_DARK) *
		  om__smooth01((u - OM_TEETH_CORNER_IN) / (1.0 - OM_TEETH_CORNER_IN));
	f *= 0.45 + 0.55 * om__smooth01(from_lip_mm / TEETH_LIP_SHADOW_MM);
	for (size_t k = 0; k < sizeof(gaps) / sizeof(gaps[0]); k++) {
		double d = fabs(x - gaps[k]) / gap_mm;	/* gap widths */

		if (d < 1.0)
			f *= 1.0 - OM_TEETH_GAP_DARK * (1.0 - d);
	}
	return (float)f;
}

/* The shade of a tooth at column c, mm from its lip's edge (a gap line
 * one pixel wide) */
static float
tooth_shade(const struct om_warp *warp, const struct om__mouth *m, int c,
	    double from_lip_mm)
{
	return om_teeth_shade((c - m->c_mid) * warp->s_c, m->half_mm,
			      warp->s_c, from_lip_mm);
}

enum om__tooth
om__teeth_pixel(const struct om_warp *warp, const struct om__mouth *m,
		double s, int c, int r, float rgb[3])
{
	double y = (r - s) * warp->s_r;	/* mm under the neutral slit */
	double lower_edge = TEETH_EDGE_MM - TEETH_OVERBITE_MM + m->jaw_mm;
	double lip_mm;
	float f;

	if (om__polyline_row(m->parted, SLIT_VERTS, c) < TEETH_PART_MM)
		return OM_TOOTH_NONE;
	if (y < TEETH_EDGE_MM) {
		lip_mm = (r - om__polyline_row(m->upper, SLIT_VERTS, c)) *
			 warp->s_r;
		if (y < TEETH_EDGE_MM - TEETH_CROWN_MM)
			return OM_TOOTH_NONE;
		f = tooth_shade(warp, m, c, lip_mm);
	} else if (y >= lower_edge) {
		lip_mm = (om__polyline_row(m->lower, SLIT_VERTS, c) - r) *
			 warp->s_r;
		if (y >= lower_edge + TEETH_CROWN_MM)
			return OM_TOOTH_NONE;
		f = OM_TEETH_LOWER_SHADE * tooth_shade(warp, m, c, lip_mm);
	} else {
		return OM_TOOTH_CAVITY;
	}
	for (int d = 0; d < 3; d++)
		rgb[d] = tooth_rgb[d] * f;
	return y < TEETH_EDGE_MM ? OM_TOOTH_UPPER : OM_TOOTH_LOWER;
}

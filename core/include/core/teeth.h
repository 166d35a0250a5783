/*
 * The mouth's interior, as the frame output draws it (core/warp/teeth.c,
 * core/warp/raster_holes.c) and the glTF export builds it
 * (core/export/gltf_mouth.c): one set of sizes and colours for both.
 *
 * Sizes are mm, "under the slit" counted down from the neutral mouth slit:
 * the upper incisal edge OM_TEETH_EDGE_MM under it (fixed to the skull),
 * the lower one OM_TEETH_OVERBITE_MM above that with the jaw closed (behind
 * the upper row), dropping with the chin tip (OM_LM_CHIN_TIP); each crown
 * OM_TEETH_CROWN_MM tall, the gum past it. Colours are linear RGB.
 */
#ifndef OM_TEETH_H
#define OM_TEETH_H

#define OM_TEETH_EDGE_MM 1.5	/* upper incisal edge under the neutral slit */
#define OM_TEETH_OVERBITE_MM 2.0	/* the lower edge above it, jaw closed */
#define OM_TEETH_CROWN_MM 8.0	/* a crown's visible height, to the gum */
#define OM_TEETH_LOWER_SHADE 0.75f	/* the lower row stands behind */
/* the arch's turn: full light inside CORNER_IN of the half width,
 * CORNER_DARK of it left at the corners */
#define OM_TEETH_CORNER_IN 0.35
#define OM_TEETH_CORNER_DARK 0.15
/* the lines between teeth, mm from the middle (incisors 8.5 mm, laterals
 * 6.5 mm, seen a little turned), and how much they darken */
#define OM_TEETH_GAPS_MM { 0.0, 8.0, -8.0, 14.0, -14.0 }
#define OM_TEETH_GAP_DARK 0.3

#define OM_TEETH_RGB { 0.70f, 0.64f, 0.50f }	/* ivory */
#define OM_TEETH_GUM_RGB { 0.42f, 0.11f, 0.10f }	/* (the export's) */
/* the mouth cavity: a dark red-brown, the inside of a mouth in shadow */
#define OM_TEETH_CAVITY_RGB { 0.035f, 0.008f, 0.006f }

/*
 * The light on a tooth x_mm from the mouth's middle (half_mm the neutral
 * mouth's half width): darker towards the corners, where the arch turns
 * away, in a lip's shadow within 1.5 mm of its edge (from_lip_mm; INFINITY
 * for none), and a line gap_mm wide at each of OM_TEETH_GAPS_MM.
 */
float om_teeth_shade(double x_mm, double half_mm, double gap_mm,
		     double from_lip_mm);

#endif

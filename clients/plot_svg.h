/*
 * Line charts as plain SVG, for `omote analyze --plots`: one or more
 * stacked panels sharing an x axis (the 59 feature points) and a legend,
 * like the thesis's figures 14, 15 and 18-26.
 */
#ifndef OM_PLOT_SVG_H
#define OM_PLOT_SVG_H

#include <stdbool.h>

struct plot_series {
	const char *label;
	const double *y;	/* npoints values, y[k] at x = k + 1 */
	const double *band;	/* NULL, or a +- spread drawn as a shaded band */
	bool emphasis;		/* drawn thick (e.g. the mean) */
	const char *color;	/* NULL: the next colour of the palette */
};

struct plot_panel {
	const char *title;	/* e.g. "parameter a" */
	const char *ylabel;	/* e.g. "change in a" */
	const struct plot_series *series;
	int nseries;		/* the legend lists panel 0's series */
};

/*
 * Writes the chart to `path`. Labels are escaped for XML. Returns 0 or
 * -errno (the caller reports it).
 */
int plot_svg_write(const char *path, const char *title, const char *xlabel,
		   int npoints, const struct plot_panel *panels, int npanels);

#endif

/*
 * Line charts as SVG written with fprintf (plot_svg.h): nice tick steps,
 * a zero line, grid, axis titles and a legend, so that the plots of
 * `omote analyze` read like the thesis's figures without any library.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plot_svg.h"

#define WIDTH 1100
#define LEFT 90		/* room for tick labels and the y axis title */
#define RIGHT 200	/* room for the legend */
#define TOP 70
#define PANEL_H 250
#define GAP 70		/* between panels: the x tick labels and a title */

/* Ten colours that stay apart on screen and in grey (Tableau 10). */
static const char *const palette[] = {
	"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
	"#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
};

static void
put_escaped(FILE *f, const char *s)
{
	static const char *const entity[128] = {
		['&'] = "&amp;", ['<'] = "&lt;", ['>'] = "&gt;", ['"'] = "&quot;",
	};

	for (; s && *s; s++) {
		unsigned char c = (unsigned char)*s;

		if (c < 128 && entity[c])
			fputs(entity[c], f);
		else
			fputc(c, f);
	}
}

static void
text(FILE *f, double x, double y, const char *anchor, int size,
     const char *extra, const char *s)
{
	fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"%s\" "
		"font-size=\"%d\"%s%s>", x, y, anchor, size, extra ? " " : "",
		extra ? extra : "");
	put_escaped(f, s);
	fputs("</text>\n", f);
}

/* A tick step of 1, 2 or 5 times a power of ten giving about 5 ticks. */
static double
nice_step(double range)
{
	double raw = range / 5, p = pow(10, floor(log10(raw))), m = raw / p;

	return p * (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10);
}

static const char *
series_color(const struct plot_series *s, int k)
{
	if (s->color)
		return s->color;
	return palette[k % (int)(sizeof(palette) / sizeof(palette[0]))];
}

static void
panel(FILE *f, const struct plot_panel *p, int npoints, double y0,
      const char *xlabel)
{
	double w = WIDTH - LEFT - RIGHT, lo = 0, hi = 0, step;
	char buf[64];

	for (int s = 0; s < p->nseries; s++)
		for (int k = 0; k < npoints; k++) {
			double v = p->series[s].y[k];
			double b = p->series[s].band ? p->series[s].band[k] : 0;

			if (!isfinite(v))
				continue;
			lo = fmin(lo, v - b);
			hi = fmax(hi, v + b);
		}
	if (hi - lo < 1e-12) {
		lo -= 1;
		hi += 1;
	}
	step = nice_step(hi - lo);
	lo = floor(lo / step) * step;
	hi = ceil(hi / step) * step;
#define X(k) (LEFT + w * ((k) + 0.5) / npoints)
#define Y(v) (y0 + PANEL_H * (hi - (v)) / (hi - lo))
	text(f, LEFT, y0 - 10, "start", 15, "font-weight=\"bold\"", p->title);
	fprintf(f, "<rect x=\"%d\" y=\"%.1f\" width=\"%.1f\" height=\"%d\" "
		"fill=\"white\" stroke=\"#444\"/>\n", LEFT, y0, w, PANEL_H);
	/* y grid and tick labels; the zero line darker */
	for (double v = lo; v <= hi + step / 2; v += step) {
		double vy = Y(v), shown = fabs(v) < step / 1e6 ? 0 : v;

		fprintf(f, "<line x1=\"%d\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
			"stroke=\"%s\" stroke-width=\"%s\"/>\n", LEFT, vy,
			LEFT + w, vy, shown == 0 ? "#555" : "#ddd",
			shown == 0 ? "1.2" : "0.8");
		snprintf(buf, sizeof(buf), "%g", shown);
		text(f, LEFT - 6, vy + 4, "end", 12, NULL, buf);
	}
	/* x ticks at every point, labels at 1, 5, 10, ... */
	for (int k = 0; k < npoints; k++) {
		int n = k + 1;
		bool label = n == 1 || n % 5 == 0 || n == npoints;

		fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" "
			"y2=\"%.1f\" stroke=\"%s\"/>\n", X(k), y0 + PANEL_H,
			X(k), y0 + PANEL_H + (label ? 6 : 3),
			label ? "#444" : "#999");
		if (label) {
			fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" "
				"y2=\"%.1f\" stroke=\"#eee\"/>\n", X(k), y0,
				X(k), y0 + PANEL_H);
			snprintf(buf, sizeof(buf), "%d", n);
			text(f, X(k), y0 + PANEL_H + 19, "middle", 12, NULL,
			     buf);
		}
	}
	text(f, LEFT + w / 2, y0 + PANEL_H + 38, "middle", 13, NULL, xlabel);
	snprintf(buf, sizeof(buf), "transform=\"rotate(-90 %d %.1f)\"",
		 LEFT - 58, y0 + PANEL_H / 2.0);
	text(f, LEFT - 58, y0 + PANEL_H / 2.0, "middle", 13, buf, p->ylabel);
	/* bands first, then thin lines, then emphasised ones on top */
	for (int pass = 0; pass < 3; pass++)
		for (int s = 0; s < p->nseries; s++) {
			const struct plot_series *ser = &p->series[s];
			const char *col = series_color(ser, s);
			bool started = false;

			if (pass == 0 && ser->band) {
				fprintf(f, "<polygon fill=\"%s\" "
					"fill-opacity=\"0.15\" points=\"", col);
				for (int k = 0; k < npoints; k++)
					fprintf(f, "%.1f,%.1f ", X(k),
						Y(ser->y[k] + ser->band[k]));
				for (int k = npoints - 1; k >= 0; k--)
					fprintf(f, "%.1f,%.1f ", X(k),
						Y(ser->y[k] - ser->band[k]));
				fputs("\"/>\n", f);
			}
			if (pass != (ser->emphasis ? 2 : 1))
				continue;
			fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" "
				"stroke-width=\"%s\" stroke-linejoin=\"round\" "
				"points=\"", col, ser->emphasis ? "3" : "1.3");
			for (int k = 0; k < npoints; k++) {
				if (!isfinite(ser->y[k]))
					continue;
				fprintf(f, "%s%.1f,%.1f", started ? " " : "",
					X(k), Y(ser->y[k]));
				started = true;
			}
			fputs("\"/>\n", f);
		}
#undef X
#undef Y
}

int
plot_svg_write(const char *path, const char *title, const char *xlabel,
	       int npoints, const struct plot_panel *panels, int npanels)
{
	int height = TOP + npanels * (PANEL_H + GAP);
	FILE *f = fopen(path, "w");
	int ret = 0;

	if (!f)
		return -errno;
	fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
		"<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" "
		"height=\"%d\" viewBox=\"0 0 %d %d\" "
		"font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n"
		"<rect width=\"100%%\" height=\"100%%\" fill=\"#fafafa\"/>\n",
		WIDTH, height, WIDTH, height);
	text(f, WIDTH / 2.0, 30, "middle", 18, "font-weight=\"bold\"", title);
	for (int p = 0; p < npanels; p++)
		panel(f, &panels[p], npoints, TOP + 20 + p * (PANEL_H + GAP),
		      xlabel);
	/* legend, beside the first panel */
	for (int s = 0; npanels > 0 && s < panels[0].nseries; s++) {
		const struct plot_series *ser = &panels[0].series[s];
		double ly = TOP + 30 + s * 20;
		double lx = WIDTH - RIGHT + 20;

		if (ly > height - 20)
			break;
		fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" "
			"y2=\"%.1f\" stroke=\"%s\" stroke-width=\"%s\"/>\n",
			lx, ly - 4, lx + 28, ly - 4, series_color(ser, s),
			ser->emphasis ? "3" : "1.5");
		text(f, lx + 36, ly, "start", 13, NULL, ser->label);
	}
	fputs("</svg>\n", f);
	if (ferror(f))
		ret = -EIO;
	if (fclose(f) != 0 && ret == 0)
		ret = -errno;
	return ret;
}

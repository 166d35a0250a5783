/* The SVG plots of `omote analyze --plots DIR` (thesis figs 14, 15, 18-26). */
#ifndef OM_ANALYZE_PLOTS_H
#define OM_ANALYZE_PLOTS_H

#include "core/analysis.h"
#include "core/model.h"

/*
 * Writes into dir (made if missing): neutral_subjects.svg (fig. 15),
 * neutral_trials_<subject>.svg (fig. 14), change_<expression>.svg
 * (figs 18-23) and mean_<e1>_<e2>.svg (figs 24-26). Returns the number of
 * files written, or -errno after a message.
 */
int analyze_write_plots(const char *dir, const struct om_analysis *an,
			const struct om_model *model);

#endif

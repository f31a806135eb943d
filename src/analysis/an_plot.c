/* Running gnuplot for the analysis figures. The scripts are written next to their data (so a
 * user can edit and rerun them by hand); gnuplot runs as a child process in that directory with
 * its output in gnuplot.log (src/io/gnuplot.c, shared with the continuum plots). gnuplot is
 * $SEGFLUX_GNUPLOT (a name looked up on PATH, or a path), else "gnuplot" on PATH; when it is
 * missing or fails the figure is skipped with a warning: the numbers never depend on it. */
#include "segflux/analysis.h"
#include "segflux/gnuplot.h"

sf_status sf_analysis_gnuplot(const char *dir, const char *script, int *ran) {
  return sf_gnuplot_run(dir, script, "figure", ran);
}

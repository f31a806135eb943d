/* Running gnuplot on a script written by segflux (figures are optional: a missing or failing
 * gnuplot is a warning, never an error). */
#ifndef SEGFLUX_GNUPLOT_H
#define SEGFLUX_GNUPLOT_H

#include "segflux/core.h"

/* Run gnuplot (the program in $SEGFLUX_GNUPLOT, else "gnuplot" on PATH) on SCRIPT inside DIR,
 * output appended to DIR/gnuplot.log. *ran is 1 when gnuplot ran and exited 0; otherwise a
 * warning naming `what` (the figure) is logged and SF_OK returned. */
sf_status sf_gnuplot_run(const char *dir, const char *script, const char *what, int *ran);

#endif

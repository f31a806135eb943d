/* Markdown + self-contained HTML report (apps/segflux/report.c). */
#ifndef SEGFLUX_APP_REPORT_H
#define SEGFLUX_APP_REPORT_H

#include <stddef.h>

#include "segflux/analysis.h"
#include "segflux/core.h"

typedef struct sf_report {
  char dir[4096];
  sf_afile md, html;
  int ncol;
} sf_report;

/* Opens DIR/report.md and DIR/report.html (temporary files until sf_report_close). */
sf_status sf_report_open(sf_report *r, const char *dir, const char *title);
void sf_report_h2(sf_report *r, const char *title);
/* A paragraph (printf format); `code` and **bold** are rendered in the HTML. */
void sf_report_p(sf_report *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void sf_report_table_begin(sf_report *r, int ncol, const char *const *head);
void sf_report_row(sf_report *r, const char *const *cells);
void sf_report_table_end(sf_report *r);
/* A PNG at DIR/relpath: linked in Markdown, embedded in HTML. Returns 0 (and writes a note)
 * when the file is missing. */
int sf_report_figure(sf_report *r, const char *relpath, const char *caption);
sf_status sf_report_close(sf_report *r);
void sf_report_abort(sf_report *r);

/* DEM fields of the three runs above the continuum model's (apps/segflux/report_fields.c):
 * DIR/fields/fields.gp and, when plot and gnuplot is installed (*ran = 1), fields_cinC.png for
 * C = cins[k]. cg[k] are the runs' CG tables at DIR/heap_cinC/cg/cg.csv; the model's fields are
 * read from DIR/continuum/cinC_quadratic/field.csv; L_model, delta_model set the frame. */
sf_status sf_report_fields(const char *out, const char *const cg[3], const double cins[3], double L_model,
                           double delta_model, int plot, int *ran);

/* Report section "what the scale study says" (apps/segflux/report_scale.c): this run's S', A_l,
 * B_l, c_s,peak (v, se in sf_analysis_scale_q order) against the scale study's table at PATH at
 * heap length W_dl; a paragraph instead where the table cannot be read. Also prints one line per
 * quantity on stdout. */
void sf_report_scale_study(sf_report *r, const char *path, double W_dl, const double v[SF_SCALE_NQ],
                           const double se[SF_SCALE_NQ]);
/* The scale study's table: GIVEN when not NULL, else results/scale-R2.2/table.csv in the working
 * directory when it exists, else the same path in the source tree (BUF of size N). */
const char *sf_report_scale_path(const char *given, char *buf, size_t n);

#endif

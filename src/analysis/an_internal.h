/* Helpers shared by the analysis sources (not public): JSON and CSV number output, paths,
 * gnuplot terminals and labels that depend on the mode (size or density). */
#ifndef SEGFLUX_AN_INTERNAL_H
#define SEGFLUX_AN_INTERNAL_H

#include <stdio.h>

#include "segflux/analysis.h"

/* JSON number (%.10g; NaN and inf as null) and escaped string. */
void sf_an_json_num(FILE *f, double v);
void sf_an_json_str(FILE *f, const char *s);
/* CSV number: %.10g, NaN as "nan". */
void sf_an_csv_num(FILE *f, double v);

/* dir/name into buf; error when it does not fit. */
sf_status sf_an_path(char *buf, size_t n, const char *dir, const char *name);

/* gnuplot: a loop over two outputs, PNG (pngcairo, else png) then PDF (pdfcairo, else SVG).
 * sf_an_gp_begin opens "do for [sf_term = 1:2] {" and sets the terminal and output BASE.png /
 * BASE.pdf (BASE.svg); the caller writes the plot commands and closes with sf_an_gp_end. w, h in
 * inches (PNG at 150 dpi). */
void sf_an_gp_begin(FILE *f, const char *base, double w_in, double h_in);
void sf_an_gp_end(FILE *f);

/* Mode-dependent labels (gnuplot enhanced text, UTF-8). */
typedef struct sf_an_labels {
  const char *c1;       /* "c_s" or "c_H" */
  const char *c1_peak;  /* "c_{s,peak}" or "c_{H,peak}" */
  const char *ratio;    /* "R" or "R_D" */
  const char *s1, *s2;  /* species subscripts: "s"/"l" or "H"/"L" */
  const char *n1, *n2;  /* "small"/"large" or "heavy"/"light" */
  const char *cin;      /* "c_{s,inlet}" or "c_{H,inlet}" */
} sf_an_labels;
void sf_an_labels_get(sf_analysis_mode mode, sf_an_labels *l);

/* Figure frames: the y range a reader needs. sf_an_frame_points sets it from the 5-95 %
 * percentiles of the points (widened by a quarter of that span, always including 0);
 * sf_an_frame_include widens it to a curve value; sf_an_frame_finish adds a margin and counts
 * the points outside; sf_an_frame_note writes the count for a caption or title. */
typedef struct sf_an_frame {
  double lo, hi;
  long npts, out;
} sf_an_frame;
void sf_an_frame_points(sf_an_frame *fr, const double *v, size_t n);
void sf_an_frame_include(sf_an_frame *fr, double v);
void sf_an_frame_finish(sf_an_frame *fr, const double *v, size_t n);
void sf_an_frame_note(const sf_an_frame *fr, char *buf, size_t n);

/* Fit diagnostics (an_check.c): fill q->check / f->check at the end of the fits, and write a
 * check's JSON members ("status", "status_reason", "converged", ...; no braces). */
void sf_an_check_quadratic(const sf_analysis_data *d, sf_analysis_quad *q);
void sf_an_check_sl(sf_sl_fit *f);
void sf_an_check_json(FILE *f, const sf_fit_check *c);

/* Weighted rms and median absolute residual over both species' rows of d (rows with a positive
 * weight and a finite w_p) of the model that fills m[0], m[1] (species 1 and 2) at row i of d
 * (an_check.c); sf_analysis_residuals is this for the linear and quadratic fits. */
typedef void (*sf_an_model)(const sf_analysis_data *d, size_t i, const void *ctx, double m[2]);
sf_status sf_an_residuals(const sf_analysis_data *d, sf_an_model model, const void *ctx, double *rms, double *mad);

#endif

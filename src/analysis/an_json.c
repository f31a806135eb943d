/* JSON and CSV number output for the analysis writers (null / empty for non-finite values),
 * JSON string escaping, and the small output helpers shared by the writers (paths, CSV numbers, gnuplot
 * terminals, labels). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

void sf_an_json_num(FILE *f, double v) {
  if (isfinite(v)) fprintf(f, "%.10g", v);
  else fputs("null", f);
}

void sf_an_json_str(FILE *f, const char *s) {
  fputc('"', f);
  for (; *s; s++) {
    const unsigned char c = (unsigned char)*s;
    if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
    else if (c == '\n') fputs("\\n", f);
    else if (c == '\t') fputs("\\t", f);
    else if (c < 0x20) fprintf(f, "\\u%04x", c);
    else fputc(c, f);
  }
  fputc('"', f);
}

void sf_an_csv_num(FILE *f, double v) {
  if (isnan(v)) fputs("nan", f);
  else fprintf(f, "%.10g", v);
}

sf_status sf_an_path(char *buf, size_t n, const char *dir, const char *name) {
  const int k = snprintf(buf, n, "%s/%s", dir, name);
  if (k < 0 || (size_t)k >= n) return SF_ERROR(SF_EINVAL, "path too long: %s/%s", dir, name);
  return SF_OK;
}

void sf_an_gp_begin(FILE *f, const char *base, double w, double h) {
  fprintf(f,
          "set encoding utf8\n"
          "do for [sf_term = 1:2] {\n"
          "  if (sf_term == 1) {\n"
          "    if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
          "      set terminal pngcairo enhanced size %d,%d font 'Sans,17' linewidth 2\n"
          "    } else {\n"
          "      set terminal png enhanced size %d,%d font ',14'\n"
          "    }\n"
          "    set output '%s.png'\n"
          "  } else {\n"
          "    if (strstrt(GPVAL_TERMINALS, 'pdfcairo') > 0) {\n"
          "      set terminal pdfcairo enhanced size %.2fin,%.2fin font 'Sans,11' linewidth 1.5\n"
          "      set output '%s.pdf'\n"
          "    } else {\n"
          "      set terminal svg enhanced size %d,%d font 'Sans,17' linewidth 2\n"
          "      set output '%s.svg'\n"
          "    }\n"
          "  }\n",
          (int)(w * 150), (int)(h * 150), (int)(w * 150), (int)(h * 150), base, w, h, base, (int)(w * 150),
          (int)(h * 150), base);
}

void sf_an_gp_end(FILE *f) { fputs("  set output\n}\n", f); }

void sf_an_labels_get(sf_analysis_mode mode, sf_an_labels *l) {
  if (mode == SF_ANALYSIS_SIZE) {
    l->c1 = "c_s";
    l->c1_peak = "c_{s,peak}";
    l->ratio = "R";
    l->s1 = "s";
    l->s2 = "l";
    l->n1 = "small";
    l->n2 = "large";
    l->cin = "c_{s,inlet}";
  } else {
    l->c1 = "c_H";
    l->c1_peak = "c_{H,peak}";
    l->ratio = "R_D";
    l->s1 = "H";
    l->s2 = "L";
    l->n1 = "heavy";
    l->n2 = "light";
    l->cin = "c_{H,inlet}";
  }
}

static int cmp_dbl(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

void sf_an_frame_points(sf_an_frame *fr, const double *v, size_t n) {
  double *a = malloc((n + 1) * sizeof *a);
  size_t m = 0;
  if (a)
    for (size_t i = 0; i < n; i++)
      if (isfinite(v[i])) a[m++] = v[i];
  fr->npts = (long)m;
  fr->out = 0;
  if (!a || m < 4) {
    fr->lo = fr->hi = 0.0;
    free(a);
    return;
  }
  qsort(a, m, sizeof *a, cmp_dbl);
  const double p05 = a[(size_t)floor(0.05 * (double)(m - 1))], p95 = a[(size_t)ceil(0.95 * (double)(m - 1))];
  const double span = p95 - p05;
  fr->lo = fmin(0.0, p05 - 0.25 * span);
  fr->hi = fmax(0.0, p95 + 0.25 * span);
  free(a);
}

void sf_an_frame_include(sf_an_frame *fr, double v) {
  if (!isfinite(v)) return;
  fr->lo = fmin(fr->lo, v);
  fr->hi = fmax(fr->hi, v);
}

void sf_an_frame_finish(sf_an_frame *fr, const double *v, size_t n) {
  const double span = fr->hi - fr->lo > 0 ? fr->hi - fr->lo : 1.0;
  fr->lo -= 0.06 * span;
  fr->hi += 0.06 * span;
  fr->out = 0;
  for (size_t i = 0; i < n; i++)
    if (isfinite(v[i]) && (v[i] < fr->lo || v[i] > fr->hi)) fr->out++;
}

void sf_an_frame_note(const sf_an_frame *fr, char *buf, size_t n) {
  if (fr->out > 0)
    snprintf(buf, n, "%ld of %ld points outside the frame (5–95 %% range, widened)",
             fr->out, fr->npts);
  else snprintf(buf, n, "all %ld points inside the frame", fr->npts);
}

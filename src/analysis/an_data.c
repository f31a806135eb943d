/* Reader for the coarse-graining CSV tables of `segflux cg` (schema in docs/analysis.md) and the
 * point store of the analysis.
 *
 * Algorithm: one pass over the file. Leading '#' lines are "key = value" metadata (the first
 * must be "# segflux-cg 1"); the first other line is the header, whose names locate the
 * columns (extra columns are ignored, missing used ones refused); every later line is one bin.
 * Bins with flowing = 1 and gammadot > gammadot_min become points: c_1, gammadot and the
 * normalised segregation velocities y_i = w_p,i / (d_s gammadot) (the paper's Fig. 3 axes).
 * A species absent from a bin (c_i = 0, or c_i <= c_min on request) has no defined (or no
 * meaningful) velocity; its NaN is accepted there and the point then only serves the other
 * species. Every error names the file and line.
 *
 * Data layout: struct of arrays grown together (sf_grow); one sf_analysis_file per input with
 * its metadata and counts; c_inlet groups for plotting.
 *
 * References: the paper (../shared/seed/000_90802642fee7ce7b.txt) section II.A for the
 * quantities, issue 4 for the file format. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/analysis.h"

void sf_analysis_opts_default(sf_analysis_opts *o) {
  memset(o, 0, sizeof *o);
  o->gammadot_min = 0.1;
  o->weights = SF_ANALYSIS_W_UNIT;
  o->skip_nan = 0;
  o->bin_width = 0.02;
  o->linear_all = 0;
  o->tune = 4.685;
  o->c_min = 0.0;
}

sf_status sf_analysis_data_create(sf_analysis_data **d) {
  *d = calloc(1, sizeof **d);
  if (!*d) return SF_ERROR(SF_ENOMEM, "out of memory");
  return SF_OK;
}

static void free_arrays(sf_analysis_data *d) {
  sf_free(d->file);
  sf_free(d->group);
  sf_free(d->ratio);
  sf_free(d->c1);
  sf_free(d->gammadot);
  sf_free(d->y1);
  sf_free(d->y2);
  sf_free(d->wt1);
  sf_free(d->wt2);
  sf_free(d->x);
  sf_free(d->z);
}

void sf_analysis_data_destroy(sf_analysis_data **d) {
  if (!d || !*d) return;
  free_arrays(*d);
  sf_free((*d)->files);
  free(*d);
  *d = NULL;
}

/* Make room for n points in every array. */
static sf_status reserve(sf_analysis_data *d, size_t n) {
  if (n <= d->cap && d->c1) return SF_OK;
  size_t cap;
  cap = d->cap;
  SF_CHECK(sf_grow((void **)&d->c1, &cap, n, sizeof(double)));
#define GROW(a, T)                                          \
  do {                                                      \
    size_t c_ = d->cap;                                     \
    SF_CHECK(sf_grow((void **)&d->a, &c_, cap, sizeof(T))); \
  } while (0)
  GROW(file, int);
  GROW(group, int);
  GROW(ratio, double);
  GROW(gammadot, double);
  GROW(y1, double);
  GROW(y2, double);
  GROW(wt1, double);
  GROW(wt2, double);
  GROW(x, double);
  GROW(z, double);
#undef GROW
  d->cap = cap;
  return SF_OK;
}

static sf_status push_point(sf_analysis_data *d, int file, int group, double ratio, double c1, double gd, double y1,
                            double y2, double w1, double w2, double x, double z) {
  SF_CHECK(reserve(d, d->n + 1));
  const size_t i = d->n++;
  d->file[i] = file;
  d->group[i] = group;
  d->ratio[i] = ratio;
  d->c1[i] = c1;
  d->gammadot[i] = gd;
  d->y1[i] = y1;
  d->y2[i] = y2;
  d->wt1[i] = w1;
  d->wt2[i] = w2;
  d->x[i] = x;
  d->z[i] = z;
  return SF_OK;
}

/* Fill derived metadata (d_s, R, R_D) and check what the analysis needs. */
static sf_status finish_meta(sf_analysis_file *fm, const sf_analysis_table *t, const char *path) {
  const sf_analysis_seen *seen = &t->seen;
  if (!seen->mode) return SF_ERROR(SF_EFORMAT, "%s: metadata line '# mode = size|density' missing", path);
  if (!seen->d_s || !isfinite(fm->d_s)) {
    if (isfinite(fm->d1) && isfinite(fm->d2)) fm->d_s = fmin(fm->d1, fm->d2);
  }
  if (!(isfinite(fm->d_s) && fm->d_s > 0))
    return SF_ERROR(SF_EFORMAT, "%s: metadata '# d_s = <m>' (or d1 and d2) missing or not positive", path);
  if (!seen->R || !isfinite(fm->R)) {
    if (isfinite(fm->d1) && isfinite(fm->d2) && fm->d1 > 0 && fm->d2 > 0)
      fm->R = fmax(fm->d1, fm->d2) / fmin(fm->d1, fm->d2);
  }
  if (!seen->R_D || !isfinite(fm->R_D)) {
    if (isfinite(fm->rho1) && isfinite(fm->rho2) && fm->rho1 > 0 && fm->rho2 > 0)
      fm->R_D = fmax(fm->rho1, fm->rho2) / fmin(fm->rho1, fm->rho2);
  }
  if (fm->mode == SF_ANALYSIS_SIZE && !(isfinite(fm->R) && fm->R >= 1.0))
    return SF_ERROR(SF_EFORMAT, "%s: size mode needs '# R = d_l/d_s' >= 1 (or d1 and d2), got %g", path, fm->R);
  if (fm->mode == SF_ANALYSIS_DENSITY && !(isfinite(fm->R_D) && fm->R_D >= 1.0))
    return SF_ERROR(SF_EFORMAT, "%s: density mode needs '# R_D = rho_h/rho_l' >= 1 (or rho1 and rho2), got %g", path,
                    fm->R_D);
  if (!fm->species1[0]) snprintf(fm->species1, sizeof fm->species1, "%s", fm->mode ? "heavy" : "small");
  if (!fm->species2[0]) snprintf(fm->species2, sizeof fm->species2, "%s", fm->mode ? "light" : "large");
  const char *want1 = fm->mode ? "heavy" : "small", *want2 = fm->mode ? "light" : "large";
  if (strcmp(fm->species1, want1) || strcmp(fm->species2, want2))
    return SF_ERROR(SF_EFORMAT,
                    "%s: species1 = %s, species2 = %s, but %s mode needs species1 = %s (sinking) and species2 = %s",
                    path, fm->species1, fm->species2, fm->mode ? "density" : "size", want1, want2);
  return SF_OK;
}

static int find_group(sf_analysis_data *d, double cin) {
  for (int g = 0; g < d->ngroups; g++) {
    const double c = d->group_cin[g];
    if ((isnan(c) && isnan(cin)) || fabs(c - cin) < 1e-6) return g;
  }
  if (d->ngroups >= (int)(sizeof d->group_cin / sizeof d->group_cin[0])) return -1;
  d->group_cin[d->ngroups] = cin;
  return d->ngroups++;
}

/* The fit's requirements on a table read by sf_analysis_table_read. */
static sf_status check_columns(const sf_analysis_table *t, const sf_analysis_opts *o, const char *path) {
  static const int required[] = {SF_CGT_C1, SF_CGT_C2, SF_CGT_WP1, SF_CGT_WP2, SF_CGT_GD, SF_CGT_FLOWING};
  char missing[256] = "";
  for (size_t r = 0; r < sizeof required / sizeof required[0]; r++)
    if (t->col[required[r]] < 0) {
      strncat(missing, missing[0] ? ", " : "", sizeof missing - strlen(missing) - 1);
      strncat(missing, sf_analysis_table_cols[required[r]], sizeof missing - strlen(missing) - 1);
    }
  if (o->weights == SF_ANALYSIS_W_COUNT && (t->col[SF_CGT_N1] < 0 || t->col[SF_CGT_N2] < 0))
    strncat(missing, missing[0] ? ", n1/n2 (needed by --weights count)" : "n1/n2 (needed by --weights count)",
            sizeof missing - strlen(missing) - 1);
  if (o->weights == SF_ANALYSIS_W_SAMPLES && t->col[SF_CGT_SAMPLES] < 0)
    strncat(missing, missing[0] ? ", samples (needed by --weights samples)" : "samples (needed by --weights samples)",
            sizeof missing - strlen(missing) - 1);
  if (missing[0]) {
    return SF_ERROR(SF_EFORMAT, "%s:%ld: header lacks column(s) %s", path, t->head_line, missing);
  }
  return SF_OK;
}

static double val(const sf_analysis_table *t, int k, size_t r) {
  return t->v[k] ? t->v[k][r] : NAN;
}

/* One flowing row of the table as a point (or a counted skip). */
static sf_status add_row(sf_analysis_data *d, sf_analysis_file *fm, const sf_analysis_table *t, size_t r,
                         const sf_analysis_opts *o, int fidx, int group, double ratio) {
  const char *path = fm->path;
  const long lineno = t->line[r];
  if (val(t, SF_CGT_FLOWING, r) == 0.0) return SF_OK;
  fm->flowing++;
  const double c1 = val(t, SF_CGT_C1, r), c2 = val(t, SF_CGT_C2, r), gd = val(t, SF_CGT_GD, r);
  const char *bad = NULL;
  if (!isfinite(c1))
    bad = "c1";
  else if (!isfinite(c2))
    bad = "c2";
  else if (!isfinite(gd))
    bad = "gammadot";
  else if (o->weights == SF_ANALYSIS_W_COUNT && (!isfinite(val(t, SF_CGT_N1, r)) || !isfinite(val(t, SF_CGT_N2, r))))
    bad = "n1/n2";
  else if (o->weights == SF_ANALYSIS_W_SAMPLES && !isfinite(val(t, SF_CGT_SAMPLES, r)))
    bad = "samples";
  const double cmin = fmax(o->c_min, 1e-12);
  const int has1 = !bad && c1 > cmin, has2 = !bad && c2 > cmin;
  if (!bad && has1 && !isfinite(val(t, SF_CGT_WP1, r))) bad = "wp1";
  if (!bad && has2 && !isfinite(val(t, SF_CGT_WP2, r))) bad = "wp2";
  if (bad) {
    if (o->skip_nan) {
      fm->skipped_nan++;
      return SF_OK;
    }
    return SF_ERROR(SF_EFORMAT,
                    "%s:%ld: flowing bin with non-finite %s (use --skip-nan to drop such bins and count them)", path,
                    lineno, bad);
  }
  if (!(gd > o->gammadot_min)) {
    fm->skipped_gammadot++;
    return SF_OK;
  }
  const double scale = fm->d_s * gd;
  double w1 = 1.0, w2 = 1.0;
  if (o->weights == SF_ANALYSIS_W_COUNT) {
    w1 = val(t, SF_CGT_N1, r);
    w2 = val(t, SF_CGT_N2, r);
  } else if (o->weights == SF_ANALYSIS_W_SAMPLES) {
    w1 = w2 = val(t, SF_CGT_SAMPLES, r);
  }
  const double cc1 = fmin(fmax(c1, 0.0), 1.0);
  const double y1 = has1 ? val(t, SF_CGT_WP1, r) / scale : NAN, y2 = has2 ? val(t, SF_CGT_WP2, r) / scale : NAN;
  if (!has1) fm->absent1++;
  if (!has2) fm->absent2++;
  SF_CHECK(push_point(d, fidx, group, ratio, cc1, gd, y1, y2, has1 ? w1 : 0.0, has2 ? w2 : 0.0, val(t, SF_CGT_X, r),
                      val(t, SF_CGT_Z, r)));
  fm->kept++;
  return SF_OK;
}

/* Relative shear-rate threshold: drop this file's points (from n0 on) whose gammadot is at most
 * rel times the largest gammadot of their column (points with the same x; the flowing layer's
 * shear rate is largest near the free surface). Points without x are kept. Returns the number
 * dropped. */
static long rel_filter(sf_analysis_data *d, size_t n0, double rel) {
  size_t m = n0;
  long dropped = 0;
  for (size_t i = n0; i < d->n; i++) {
    double gmax = 0.0;
    if (isfinite(d->x[i]))
      for (size_t j = n0; j < d->n; j++)
        if (d->x[j] == d->x[i]) gmax = fmax(gmax, d->gammadot[j]);
    if (isfinite(d->x[i]) && !(d->gammadot[i] > rel * gmax)) {
      dropped++;
      continue;
    }
    d->file[m] = d->file[i];
    d->group[m] = d->group[i];
    d->ratio[m] = d->ratio[i];
    d->c1[m] = d->c1[i];
    d->gammadot[m] = d->gammadot[i];
    d->y1[m] = d->y1[i];
    d->y2[m] = d->y2[i];
    d->wt1[m] = d->wt1[i];
    d->wt2[m] = d->wt2[i];
    d->x[m] = d->x[i];
    d->z[m] = d->z[i];
    m++;
  }
  d->n = m;
  return dropped;
}

sf_status sf_analysis_add_table(sf_analysis_data *d, const sf_analysis_table *t, const sf_analysis_opts *o) {
  sf_analysis_file fm = t->meta;
  const char *path = t->meta.path;
  fm.flowing = fm.kept = fm.skipped_gammadot = fm.skipped_nan = fm.absent1 = fm.absent2 = 0;
  SF_CHECK(finish_meta(&fm, t, path));
  if (d->nfiles > 0 && fm.mode != d->mode)
    return SF_ERROR(SF_EINVAL, "%s: mode '%s' differs from the earlier inputs ('%s'); analyse them separately", path,
                    fm.mode ? "density" : "size", d->mode ? "density" : "size");
  SF_CHECK(check_columns(t, o, path));
  SF_CHECK(sf_analysis_table_norows(t));
  const size_t n0 = d->n;
  const int ng0 = d->ngroups;
  const int fidx = d->nfiles;
  const double ratio = fm.mode == SF_ANALYSIS_SIZE ? fm.R : fm.R_D;
  const int group = find_group(d, fm.c_inlet);
  sf_status st = SF_OK;
  if (group < 0) st = SF_ERROR(SF_EINVAL, "%s: more than 64 distinct c_inlet values among the inputs", path);
  for (size_t r = 0; st == SF_OK && r < t->n; r++) st = add_row(d, &fm, t, r, o, fidx, group, ratio);
  if (st == SF_OK && o->gammadot_rel > 0) {
    const long k = rel_filter(d, n0, o->gammadot_rel);
    fm.skipped_gammadot += k;
    fm.kept -= k;
  }
  if (st == SF_OK && fm.kept == 0)
    st = SF_ERROR(SF_EFORMAT,
                  "%s: no usable flowing-layer bins (%ld rows, %ld flowing, %ld with gammadot <= %g 1/s, %ld skipped "
                  "for NaN)",
                  path, fm.rows, fm.flowing, fm.skipped_gammadot, o->gammadot_min, fm.skipped_nan);
  if (st == SF_OK) {
    size_t cap = (size_t)d->cap_files;
    st = sf_grow((void **)&d->files, &cap, (size_t)d->nfiles + 1, sizeof *d->files);
    if (st == SF_OK) {
      d->cap_files = (int)cap;
      d->files[d->nfiles++] = fm;
      d->mode = fm.mode;
    }
  }
  if (st != SF_OK) {
    d->n = n0; /* drop this file's points */
    d->ngroups = ng0;
  }
  return st;
}

sf_status sf_analysis_read_cg(sf_analysis_data *d, const char *path, const sf_analysis_opts *o) {
  sf_analysis_table *t = NULL;
  SF_CHECK(sf_analysis_table_read(path, &t));
  sf_status st;
  if (t->col[SF_CGT_BLOCK] >= 0) {
    /* a block table: the fit of all its blocks together is the fit of the whole average */
    sf_analysis_table *all = NULL;
    st = sf_analysis_blocks_combine(t, NULL, 0, &all);
    if (st == SF_OK) st = sf_analysis_add_table(d, all, o);
    sf_analysis_table_destroy(&all);
  } else {
    st = sf_analysis_add_table(d, t, o);
  }
  sf_analysis_table_destroy(&t);
  return st;
}

sf_status sf_analysis_data_subset(const sf_analysis_data *d, double ratio, double rel_tol, sf_analysis_data **out) {
  SF_CHECK(sf_analysis_data_create(out));
  sf_analysis_data *s = *out;
  s->mode = d->mode;
  sf_status st = SF_OK;
  size_t cap = 0;
  if (d->nfiles > 0) st = sf_grow((void **)&s->files, &cap, (size_t)d->nfiles, sizeof *s->files);
  if (st == SF_OK) {
    s->cap_files = (int)cap;
    s->nfiles = d->nfiles;
    if (d->nfiles > 0) memcpy(s->files, d->files, (size_t)d->nfiles * sizeof *d->files);
    s->ngroups = d->ngroups;
    memcpy(s->group_cin, d->group_cin, sizeof s->group_cin);
  }
  for (size_t i = 0; i < d->n && st == SF_OK; i++)
    if (fabs(d->ratio[i] - ratio) <= rel_tol * ratio)
      st = push_point(s, d->file[i], d->group[i], d->ratio[i], d->c1[i], d->gammadot[i], d->y1[i], d->y2[i], d->wt1[i],
                      d->wt2[i], d->x[i], d->z[i]);
  if (st != SF_OK) sf_analysis_data_destroy(out);
  return st;
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int sf_analysis_data_ratios(const sf_analysis_data *d, double rel_tol, double *out, int max) {
  /* ratios are per file, so scanning the files is enough */
  double r[1024];
  int n = 0;
  for (int f = 0; f < d->nfiles && n < 1024; f++) {
    const double v = d->mode == SF_ANALYSIS_SIZE ? d->files[f].R : d->files[f].R_D;
    int seen = 0;
    for (int k = 0; k < n; k++) seen |= fabs(r[k] - v) <= rel_tol * v;
    if (!seen) r[n++] = v;
  }
  qsort(r, (size_t)n, sizeof r[0], cmp_double);
  for (int k = 0; k < n && k < max; k++) out[k] = r[k];
  return n < max ? n : max;
}

/* DEM fields for the demo's report: c_s, u, gammadot and w_p,l of each run's flowing layer
 * (from its cg.csv, in the surface-following frame: z = 0 at the free surface, x from the start
 * of the flowing layer as in the continuum model), drawn above the continuum model's fields of
 * the same c_inlet (the quadratic run of `continuum/`) with the same axes, colour map and colour
 * ranges, the DEM's flowing-layer boundary drawn on both rows (the paper's supplementary figure
 * shows DEM and model rows together).
 *
 * Writes DIR/fields/boundary_cinC.csv (per column: the bottom of the lowest flowing bin, two
 * points per column so the line follows the bins) and DIR/fields/fields.gp, which makes
 * fields_cin0.2.png, fields_cin0.5.png and fields_cin0.8.png. Colour ranges come from gnuplot's
 * `stats` on the DEM's flowing bins and on the model's cells: the quartiles widened by 1.5
 * interquartile ranges (Tukey's fences), clipped to the data, the union of both, so that a few
 * noisy bins near the surface (or the model's peak at the feed) do not wash out the field; c_s
 * is always [0, 1]. */
#define _POSIX_C_SOURCE 200809L
#include "report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/gnuplot.h"

#define MAXCOLS 4096

typedef struct cg_cols {
  int n;
  double x[MAXCOLS], zb[MAXCOLS];
  double bdx, bdz, x0, zmin;
} cg_cols;

static int col_index(char *hdr, const char *name) {
  int k = 0;
  for (char *t = strtok(hdr, ",\r\n"); t; t = strtok(NULL, ",\r\n"), k++)
    if (!strcmp(t, name)) return k;
  return -1;
}

/* Field k (0-based) of a CSV line as a number (NaN when missing). */
static double field(const char *line, int k) {
  const char *p = line;
  for (int i = 0; i < k && p; i++) {
    p = strchr(p, ',');
    if (p) p++;
  }
  return p ? strtod(p, NULL) : NAN;
}

/* Columns of the flowing layer of one CG table: x and the bottom of the lowest flowing bin. */
static sf_status read_cols(const char *path, cg_cols *c) {
  FILE *f = fopen(path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot read %s", path);
  memset(c, 0, sizeof *c);
  c->bdx = c->bdz = NAN;
  c->zmin = 0;
  char line[8192];
  int ix = -1, iz = -1, ifl = -1;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '#') {
      if (!strncmp(line, "# bin_dx = ", 11)) c->bdx = strtod(line + 11, NULL);
      if (!strncmp(line, "# bin_dz = ", 11)) c->bdz = strtod(line + 11, NULL);
      continue;
    }
    if (ix < 0) {
      char h[8192];
      snprintf(h, sizeof h, "%s", line);
      ix = col_index(h, "x");
      snprintf(h, sizeof h, "%s", line);
      iz = col_index(h, "z");
      snprintf(h, sizeof h, "%s", line);
      ifl = col_index(h, "flowing");
      if (ix < 0 || iz < 0 || ifl < 0) break;
      continue;
    }
    if (field(line, ifl) != 1.0) continue;
    const double x = field(line, ix), z = field(line, iz);
    if (c->n == 0 || x != c->x[c->n - 1]) {
      if (c->n == MAXCOLS) break;
      c->x[c->n] = x;
      c->zb[c->n++] = z;
    } else if (z < c->zb[c->n - 1]) {
      c->zb[c->n - 1] = z;
    }
  }
  fclose(f);
  if (ix < 0 || iz < 0 || ifl < 0 || c->n < 2 || !isfinite(c->bdx) || !isfinite(c->bdz))
    return SF_ERROR(SF_EFORMAT, "%s: no x, z, flowing columns, bin sizes or flowing bins", path);
  c->x0 = c->x[0] - 0.5 * c->bdx;
  for (int k = 0; k < c->n; k++) {
    c->zb[k] -= 0.5 * c->bdz;
    c->zmin = fmin(c->zmin, c->zb[k]);
  }
  return SF_OK;
}

static sf_status write_boundary(const char *path, const cg_cols *c) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  fputs("# bottom of the DEM's flowing layer, x from its start (m), z below the free surface (m)\nx,z\n", af.fp);
  for (int k = 0; k < c->n; k++)
    fprintf(af.fp, "%.6g,%.6g\n%.6g,%.6g\n", c->x[k] - 0.5 * c->bdx - c->x0, c->zb[k], c->x[k] + 0.5 * c->bdx - c->x0,
            c->zb[k]);
  return sf_afile_commit(&af);
}

/* One figure: two rows (DEM, model) of four fields. */
static void script_case(FILE *f, double cin, const char *cg, const char *model, const cg_cols *c, double L,
                        double zlo) {
  /* DEM columns of cg.csv: c1 3, u 9, gammadot 12, wp2 14, flowing 15; model: c 3, u 4, gammadot 6, wp_l 9 */
  static const int dcol[4] = {3, 9, 12, 14}, mcol[4] = {3, 4, 6, 9};
  static const char *name[4] = {"c_s", "u (m/s)", "γ̇ (1/s)", "w_{p,l} (m/s)"};
  /* stats obeys the ranges of the previous figure: clear them first */
  fprintf(f, "set output 'fields_cin%.1f.png'\nset autoscale\n", cin);
  for (int q = 1; q < 4; q++) {
    fprintf(f, "stats '%s' using ($15==1 ? $%d : 1/0) nooutput name 'D%d'\n", cg, dcol[q], q);
    fprintf(f, "stats '%s' using %d nooutput name 'M%d'\n", model, mcol[q], q);
    fprintf(f, "lo%d = fences_lo(D%d_lo_quartile, D%d_up_quartile, D%d_min)\n", q, q, q, q);
    fprintf(f, "hi%d = fences_hi(D%d_lo_quartile, D%d_up_quartile, D%d_max)\n", q, q, q, q);
    fprintf(f, "mlo = fences_lo(M%d_lo_quartile, M%d_up_quartile, M%d_min)\n", q, q, q);
    fprintf(f, "mhi = fences_hi(M%d_lo_quartile, M%d_up_quartile, M%d_max)\n", q, q, q);
    fprintf(f, "lo%d = lo%d < mlo ? lo%d : mlo\nhi%d = hi%d > mhi ? hi%d : mhi\n", q, q, q, q, q, q);
  }
  fprintf(f,
          "set multiplot layout 2,4 title 'c_{s,inlet} = %.1f: DEM (top, coarse-grained flowing bins; the black line is "
          "the bottom of its flowing layer) and continuum model (bottom, quadratic w_p)'\n"
          "set xrange [0:%.6g]\nset yrange [%.6g:%.6g]\nset xlabel 'x (m)'\nset ylabel 'z (m)'\nunset key\n",
          cin, L, zlo, 0.5 * c->bdz);
  for (int row = 0; row < 2; row++)
    for (int q = 0; q < 4; q++) {
      if (q == 0) fputs("set cbrange [0:1]\n", f);
      else fprintf(f, "set cbrange [lo%d:hi%d]\n", q, q);
      fprintf(f, "set title '%s %s'\n", row == 0 ? "DEM" : "model", name[q]);
      if (row == 0)
        fprintf(f,
                "plot '%s' using ($1-%.6g):2:(%.6g):(%.6g):($15==1 ? $%d : 1/0) with boxxyerror fs solid 1.0 noborder "
                "fc palette, \\\n",
                cg, c->x0, 0.5 * c->bdx, 0.5 * c->bdz, dcol[q]);
      else fprintf(f, "plot '%s' using 1:2:%d with image, \\\n", model, mcol[q]);
      fprintf(f, "     'boundary_cin%.1f.csv' using 1:2 with lines lw 2 lc rgb 'black'\n", cin);
    }
  fputs("unset multiplot\nset output\n", f);
}

sf_status sf_report_fields(const char *out, const char *const cg[3], const double cins[3], double L_model,
                           double delta_model, int plot, int *ran) {
  char dir[3400], path[3600], rel[3][3400], mod[3][3400];
  *ran = 0;
  snprintf(dir, sizeof dir, "%s/fields", out);
  SF_CHECK(sf_mkdir_p(dir));
  cg_cols *c = malloc(3 * sizeof *c);
  if (!c) return SF_ERROR(SF_ENOMEM, "out of memory");
  double L = L_model, zlo = -delta_model;
  sf_status st = SF_OK;
  for (int k = 0; k < 3 && st == SF_OK; k++) {
    st = read_cols(cg[k], &c[k]);
    if (st != SF_OK) break;
    snprintf(path, sizeof path, "%s/boundary_cin%.1f.csv", dir, cins[k]);
    st = write_boundary(path, &c[k]);
    L = fmax(L, c[k].x[c[k].n - 1] + 0.5 * c[k].bdx - c[k].x0);
    zlo = fmin(zlo, c[k].zmin);
    /* paths relative to DIR/fields, where gnuplot runs */
    snprintf(rel[k], sizeof rel[k], "../heap_cin%.1f/cg/cg.csv", cins[k]);
    snprintf(mod[k], sizeof mod[k], "../continuum/cin%.1f_quadratic/field.csv", cins[k]);
  }
  if (st == SF_OK) {
    sf_afile af;
    snprintf(path, sizeof path, "%s/fields.gp", dir);
    st = sf_afile_open(&af, path, "w");
    if (st == SF_OK) {
      FILE *f = af.fp;
      fputs("# segflux demo: DEM fields above the continuum model's (run 'gnuplot fields.gp' here)\n"
            "set encoding utf8\nif (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
            "  set terminal pngcairo enhanced size 1900,700 font 'Sans,11'\n} else {\n"
            "  set terminal png size 1900,700\n}\nset datafile separator ','\nset key autotitle columnhead\nset format cb '%g'\n"
            "set palette defined (0 '#00008f', 0.125 '#0000ff', 0.375 '#00ffff', 0.625 '#ffff00', 0.875 '#ff0000', "
            "1 '#800000')\n"
            "fences_lo(a, b, mn) = (a - 1.5 * (b - a)) > mn ? a - 1.5 * (b - a) : mn\n"
            "fences_hi(a, b, mx) = (b + 1.5 * (b - a)) < mx ? b + 1.5 * (b - a) : mx\n",
            f);
      for (int k = 0; k < 3; k++) script_case(f, cins[k], rel[k], mod[k], &c[k], L, zlo);
      st = sf_afile_commit(&af);
    }
  }
  free(c);
  if (st == SF_OK && plot) st = sf_gnuplot_run(dir, "fields.gp", "figure", ran);
  return st;
}

/* `segflux fit --aggregate DIR...`: the quadratic-fit results of many size ratios (or density
 * ratios) side by side: A(R), B(R), c_s,peak(R), Phi_max(R) (the paper's Fig. 6), and the flux
 * surface Phi_l(c_s, R) with the c_s = 0.5 and c_s,peak curves and Phi_max projected (Fig. 7;
 * Fig. 10 for density ratios).
 *
 * Algorithm: read every DIR/fit.json (sf_json, src/io/json.c), check that the modes agree, group the
 * entries into sets of equal (d_s, q) (1 % tolerance; the paper's four series of Fig. 6), sort by
 * set and ratio, and write aggregate.csv, aggregate.json, flux_surface.csv (Phi_l(c) =
 * c (1 - c)(A_l + B_l c) on 101 points per entry, blank-line separated blocks for gnuplot's
 * splot) and the gnuplot scripts. The surface figure shows the set with the most entries. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"
#include "segflux/json.h"

typedef struct agg_entry {
  char dir[SF_ANALYSIS_PATH_LEN];
  double ratio, d_s, q;
  double A_l, B_l, A_s, B_s, se_Al, se_Bl, se_As, se_Bs;
  double cs_peak, se_cs, phi_max, se_phi, phi_half, kappa, S_prime, S, S_ref;
  double bins;
  int set;
} agg_entry;

static int same(double a, double b) {
  if (isnan(a) && isnan(b)) return 1;
  return fabs(a - b) <= 0.01 * fmax(fabs(a), fabs(b));
}

static int cmp_entry(const void *a, const void *b) {
  const agg_entry *x = a, *y = b;
  if (x->set != y->set) return x->set - y->set;
  return (x->ratio > y->ratio) - (x->ratio < y->ratio);
}

static sf_status load_entry(const char *dir, agg_entry *e, sf_analysis_mode *mode) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  SF_CHECK(sf_an_path(path, sizeof path, dir, "fit.json"));
  sf_json *j = NULL;
  SF_CHECK(sf_json_load(path, &j));
  memset(e, 0, sizeof *e);
  snprintf(e->dir, sizeof e->dir, "%s", dir);
  sf_status st = SF_OK;
  const char *m = NULL;
  if (!sf_json_string(j, "mode", &m) || (strcmp(m, "size") && strcmp(m, "density")))
    st = SF_ERROR(SF_EFORMAT, "%s: no \"mode\" (\"size\" or \"density\"): not a segflux fit.json", path);
  if (st == SF_OK) *mode = strcmp(m, "size") ? SF_ANALYSIS_DENSITY : SF_ANALYSIS_SIZE;
  static const char *req[] = {"ratio", "quadratic.A_l", "quadratic.B_l", "quadratic.A_s", "quadratic.B_s",
                              "quadratic.cs_peak", "quadratic.phi_max"};
  double *dst[] = {&e->ratio, &e->A_l, &e->B_l, &e->A_s, &e->B_s, &e->cs_peak, &e->phi_max};
  for (size_t k = 0; k < sizeof req / sizeof req[0] && st == SF_OK; k++)
    if (!sf_json_number(j, req[k], dst[k]))
      st = SF_ERROR(SF_EFORMAT, "%s: the number \"%s\" is missing", path, req[k]);
  static const char *opt[] = {"d_s", "q", "quadratic.se.A_l", "quadratic.se.B_l", "quadratic.se.A_s",
                              "quadratic.se.B_s", "quadratic.se.cs_peak", "quadratic.se.phi_max", "quadratic.phi_half",
                              "quadratic.kappa", "linear.S_prime", "linear.S", "linear.S_ref", "n_points.bins"};
  double *odst[] = {&e->d_s, &e->q, &e->se_Al, &e->se_Bl, &e->se_As, &e->se_Bs, &e->se_cs,
                    &e->se_phi, &e->phi_half, &e->kappa, &e->S_prime, &e->S, &e->S_ref, &e->bins};
  for (size_t k = 0; k < sizeof opt / sizeof opt[0] && st == SF_OK; k++)
    if (!sf_json_number(j, opt[k], odst[k])) *odst[k] = NAN;
  sf_json_destroy(&j);
  return st;
}

static sf_status write_plots(const char *out, const agg_entry *e, int n, int nsets, const double (*sets)[2],
                             sf_analysis_mode mode, int run) {
  sf_an_labels L;
  sf_an_labels_get(mode, &L);
  char path[SF_ANALYSIS_PATH_LEN + 64];
  sf_afile af;
  static const int pts[] = {4, 6, 12, 3, 8, 10, 14};
  /* Fig. 6: coefficients, c_peak and Phi_max against the ratio */
  SF_CHECK(sf_an_path(path, sizeof path, out, "coefficients.gp"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f, "# segflux fit --aggregate: quadratic coefficients, %s and Φ_max against %s (the paper's Fig. 6)\n",
          L.c1_peak, L.ratio);
  sf_an_gp_begin(f, "coefficients", 7.5, 11.0);
  fprintf(f, "  reset\n  set datafile separator ','\n  set multiplot layout 3,1\n  set xlabel '%s'\n"
             "  set key inside samplen 2 font ',11' box opaque\n  set xzeroaxis lt -1 lw 0.5\n",
          L.ratio);
  static const char *titles[3] = {"(a) quadratic coefficients", "(b) concentration at the maximum flux",
                                  "(c) flux maximum and flux at 0.5"};
  for (int panel = 0; panel < 3; panel++) {
    fprintf(f, "  set title '%s'\n", titles[panel]);
    if (panel == 0) fprintf(f, "  set ylabel 'A_{%s}, B_{%s}'\n  set yrange [*:*]\n  set key right center\n", L.s2, L.s2);
    if (panel == 1) fprintf(f, "  set ylabel '%s'\n  set yrange [0:1]\n  set key right top\n", L.c1_peak);
    if (panel == 2) fprintf(f, "  set ylabel 'Φ_{%s} / (d_s γ̇)'\n  set yrange [0:*]\n  set key right bottom\n", L.s2);
    fputs("  plot \\\n", f);
    for (int s = 0; s < nsets; s++) {
      char t[128];
      snprintf(t, sizeof t, "%s = %.3g mm, q = %.3g cm^2/s", mode == SF_ANALYSIS_SIZE ? "d_s" : "d", 1e3 * sets[s][0],
               1e4 * sets[s][1]);
      const int pt = pts[s % 7];
      const char *sep = s + 1 < nsets ? ", \\\n" : "\n";
      if (panel == 0)
        fprintf(f,
                "    'aggregate.csv' skip 1 using ($2==%d ? $1 : 1/0):5:6 with yerrorlines pt %d ps 1.3 lc rgb 'black' "
                "title 'A_{%s}, %s', \\\n"
                "    'aggregate.csv' skip 1 using ($2==%d ? $1 : 1/0):7:8 with yerrorlines pt %d ps 1.3 lc rgb '#1f5fbf' "
                "title 'B_{%s}'%s",
                s, pt, L.s2, t, s, pt, L.s2, sep);
      else if (panel == 1)
        fprintf(f,
                "    'aggregate.csv' skip 1 using ($2==%d ? $1 : 1/0):13:14 with yerrorlines pt %d ps 1.3 lc rgb "
                "'#1f5fbf' title '%s'%s",
                s, pt, t, sep);
      else
        fprintf(f,
                "    'aggregate.csv' skip 1 using ($2==%d ? $1 : 1/0):15:16 with yerrorlines pt %d ps 1.3 lc rgb "
                "'black' title 'Φ_{max}, %s', \\\n"
                "    'aggregate.csv' skip 1 using ($2==%d ? $1 : 1/0):17 with linespoints dt 2 pt %d ps 1.0 lc rgb "
                "'#d62728' title 'Φ(%s = 0.5)'%s",
                s, pt, t, s, pt, L.c1, sep);
    }
    if (panel == 1) fputs("  set yrange [*:*]\n", f);
  }
  fputs("  unset multiplot\n", f);
  sf_an_gp_end(f);
  SF_CHECK(sf_afile_commit(&af));

  /* Fig. 7 / Fig. 10: flux surface */
  int count[64] = {0}, big = 0;
  for (int i = 0; i < n; i++)
    if (e[i].set < 64) count[e[i].set]++;
  for (int s = 1; s < nsets && s < 64; s++)
    if (count[s] > count[big]) big = s;
  double rmin = INFINITY, rmax = -INFINITY, pmax = 0.0;
  for (int i = 0; i < n; i++)
    if (e[i].set == big) {
      rmin = fmin(rmin, e[i].ratio);
      rmax = fmax(rmax, e[i].ratio);
      pmax = fmax(pmax, e[i].phi_max);
    }
  if (!(rmax > rmin)) {
    rmin -= 0.5;
    rmax += 0.5;
  }
  SF_CHECK(sf_an_path(path, sizeof path, out, "flux_surface.gp"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  f = af.fp;
  fprintf(f, "# segflux fit --aggregate: flux Φ_%s(%s, %s) from the quadratic fits (the paper's Fig. %s)\n", L.s2,
          L.c1, L.ratio, mode == SF_ANALYSIS_SIZE ? "7" : "10");
  sf_an_gp_begin(f, "flux_surface", 9.0, 7.0);
  fprintf(f,
          "  reset\n  set datafile separator ','\n  set view 58, 122\n  set xyplane at 0\n  set xrange [1:0]\n"
          "  set yrange [%g:%g]\n  set zrange [0:%g]\n  set xlabel '%s' offset 0,-1\n  set ylabel '%s' offset 1,-1\n"
          "  set zlabel 'Φ_{%s} / (d_s γ̇)' rotate parallel offset -1,0\n  set ticslevel 0\n"
          "  set key at screen 0.98, screen 0.97 samplen 2 font ',11' box opaque\n  set grid x y z lt 1 lc rgb 'gray85'\n"
          "  set title '%s = %.3g mm, q = %.3g cm^2/s'\n",
          rmin, rmax, 1.1 * pmax, L.c1, L.ratio, L.s2, mode == SF_ANALYSIS_SIZE ? "d_s" : "d", 1e3 * sets[big][0],
          1e4 * sets[big][1]);
  fprintf(f,
          "  splot 'flux_surface.csv' skip 1 using ($4==%d ? $1 : 1/0):2:3 with lines lw 1.5 lc rgb 'black' title 'Φ_{%s}(%s) "
          "at each %s', \\\n"
          "    'aggregate.csv' skip 1 using ($2==%d ? 0.5 : 1/0):1:17 with linespoints lw 2.5 pt 7 ps 0.7 lc rgb '#d62728' "
          "title '%s = 0.5', \\\n"
          "    'aggregate.csv' skip 1 using ($2==%d ? 0.5 : 1/0):1:(0) with lines lw 2 dt 2 lc rgb '#d62728' notitle, \\\n"
          "    'aggregate.csv' skip 1 using ($2==%d ? $13 : 1/0):1:15 with linespoints lw 2.5 pt 7 ps 0.7 lc rgb '#1f5fbf' "
          "title '%s', \\\n"
          "    'aggregate.csv' skip 1 using ($2==%d ? $13 : 1/0):1:(0) with lines lw 2 dt 2 lc rgb '#1f5fbf' notitle, \\\n"
          "    'aggregate.csv' skip 1 using ($2==%d ? 0 : 1/0):1:15 with linespoints lw 2 pt 5 ps 0.6 lc rgb '#2ca02c' "
          "title 'Φ_{max} projected'\n",
          big, L.s2, L.c1, L.ratio, big, L.c1, big, big, L.c1_peak, big, big);
  sf_an_gp_end(f);
  SF_CHECK(sf_afile_commit(&af));
  if (run) {
    int ran;
    SF_CHECK(sf_analysis_gnuplot(out, "coefficients.gp", &ran));
    SF_CHECK(sf_analysis_gnuplot(out, "flux_surface.gp", &ran));
  }
  return SF_OK;
}

sf_status sf_analysis_aggregate(const char *out, const char *const *dirs, int ndirs, int plot) {
  if (ndirs < 1) return SF_ERROR(SF_EINVAL, "--aggregate needs at least one fit directory");
  agg_entry *e = calloc((size_t)ndirs, sizeof *e);
  if (!e) return SF_ERROR(SF_ENOMEM, "out of memory");
  sf_status st = SF_OK;
  sf_analysis_mode mode = SF_ANALYSIS_SIZE, m = SF_ANALYSIS_SIZE;
  double sets[64][2];
  int nsets = 0;
  for (int i = 0; i < ndirs && st == SF_OK; i++) {
    st = load_entry(dirs[i], &e[i], &m);
    if (st != SF_OK) break;
    if (i == 0) mode = m;
    else if (m != mode) {
      st = SF_ERROR(SF_EINVAL, "%s/fit.json is %s mode but %s/fit.json is %s mode: aggregate them separately", dirs[i],
                    m ? "density" : "size", dirs[0], mode ? "density" : "size");
      break;
    }
    int s = -1;
    for (int k = 0; k < nsets; k++)
      if (same(sets[k][0], e[i].d_s) && same(sets[k][1], e[i].q)) s = k;
    if (s < 0) {
      if (nsets == 64) {
        st = SF_ERROR(SF_EINVAL, "more than 64 distinct (d_s, q) sets among the fit directories");
        break;
      }
      sets[nsets][0] = e[i].d_s;
      sets[nsets][1] = e[i].q;
      s = nsets++;
    }
    e[i].set = s;
  }
  if (st == SF_OK) qsort(e, (size_t)ndirs, sizeof *e, cmp_entry);
  if (st == SF_OK) st = sf_mkdir_p(out);
  char path[SF_ANALYSIS_PATH_LEN + 64];
  sf_afile af;
  if (st == SF_OK) st = sf_an_path(path, sizeof path, out, "aggregate.csv");
  if (st == SF_OK) st = sf_afile_open(&af, path, "w");
  if (st == SF_OK) {
    FILE *f = af.fp;
    fputs("ratio,set,d_s,q,A_l,se_A_l,B_l,se_B_l,A_s,se_A_s,B_s,se_B_s,cs_peak,se_cs_peak,phi_max,se_phi_max,phi_half,"
          "kappa,S_prime,S,S_ref,n_bins,dir\n",
          f);
    for (int i = 0; i < ndirs; i++) {
      const agg_entry *x = &e[i];
      const double v[] = {x->ratio, x->set,   x->d_s,   x->q,     x->A_l,     x->se_Al,   x->B_l,   x->se_Bl,
                          x->A_s,   x->se_As, x->B_s,   x->se_Bs, x->cs_peak, x->se_cs,   x->phi_max, x->se_phi,
                          x->phi_half, x->kappa, x->S_prime, x->S, x->S_ref, x->bins};
      for (size_t k = 0; k < sizeof v / sizeof v[0]; k++) {
        sf_an_csv_num(f, v[k]);
        fputc(',', f);
      }
      fprintf(f, "%s\n", x->dir);
    }
    st = sf_afile_commit(&af);
  }
  if (st == SF_OK) st = sf_an_path(path, sizeof path, out, "flux_surface.csv");
  if (st == SF_OK) st = sf_afile_open(&af, path, "w");
  if (st == SF_OK) {
    FILE *f = af.fp;
    fputs("c1,ratio,phi_rising,set\n", f);
    for (int i = 0; i < ndirs; i++) {
      for (int k = 0; k <= 100; k++) {
        const double c = k / 100.0;
        fprintf(f, "%.4f,%.10g,%.10g,%d\n", c, e[i].ratio, c * (1 - c) * (e[i].A_l + e[i].B_l * c), e[i].set);
      }
      fputs("\n\n", f); /* two blank lines: separate curves for splot */
    }
    st = sf_afile_commit(&af);
  }
  if (st == SF_OK) st = sf_an_path(path, sizeof path, out, "aggregate.json");
  if (st == SF_OK) st = sf_afile_open(&af, path, "w");
  if (st == SF_OK) {
    FILE *f = af.fp;
    fprintf(f, "{\n  \"segflux_aggregate\": 1,\n  \"mode\": \"%s\",\n  \"ratio_name\": \"%s\",\n  \"sets\": [",
            mode ? "density" : "size", mode ? "R_D" : "R");
    for (int s = 0; s < nsets; s++) {
      fputs(s ? ", {\"d_s\": " : "{\"d_s\": ", f);
      sf_an_json_num(f, sets[s][0]);
      fputs(", \"q\": ", f);
      sf_an_json_num(f, sets[s][1]);
      fputs("}", f);
    }
    fputs("],\n  \"entries\": [\n", f);
    for (int i = 0; i < ndirs; i++) {
      const agg_entry *x = &e[i];
      fputs("    {\"dir\": ", f);
      sf_an_json_str(f, x->dir);
      fprintf(f, ", \"set\": %d", x->set);
      const char *names[] = {"ratio", "A_l", "B_l", "A_s", "B_s", "se_A_l", "se_B_l", "cs_peak", "se_cs_peak", "phi_max",
                             "se_phi_max", "phi_half", "kappa", "S_prime", "S", "S_ref"};
      const double v[] = {x->ratio, x->A_l,   x->B_l,   x->A_s,      x->B_s, x->se_Al,     x->se_Bl, x->cs_peak,
                          x->se_cs, x->phi_max, x->se_phi, x->phi_half, x->kappa, x->S_prime, x->S,     x->S_ref};
      for (size_t k = 0; k < sizeof v / sizeof v[0]; k++) {
        fprintf(f, ", \"%s\": ", names[k]);
        sf_an_json_num(f, v[k]);
      }
      fprintf(f, "}%s\n", i + 1 < ndirs ? "," : "");
    }
    fputs("  ]\n}\n", f);
    st = sf_afile_commit(&af);
  }
  if (st == SF_OK) st = write_plots(out, e, ndirs, nsets, (const double(*)[2])sets, mode, plot);
  free(e);
  return st;
}

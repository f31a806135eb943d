/* The paper's continuum comparison (supplementary section, figure "modelResults"): steady
 * solutions for c_inlet = 0.2, 0.5 and 0.8, each with the linear (Fan et al. 2014,
 * S = C d_s ln R) and the quadratic (the paper's eq. WPoly, A_l, B_l) segregation velocity,
 * and with the Savage-Lun velocity (the paper's eqs. 1-3) when its parameters are given, on
 * the same heap, grid and diffusion law.
 *
 * Outputs in DIR: one sub-directory per run (cin0.2_linear, cin0.2_quadratic,
 * cin0.2_savage-lun, ...) with the outputs of sf_ads_write_outputs; compare_deposition.csv
 * (x and every run's deposition profile); compare_summary.csv (one row per run: mass balance,
 * deposition range, the mean and max absolute difference to the linear model (the linear
 * row: to the quadratic) and, when a DEM deposition profile is given for that c_inlet, to
 * the DEM); compare.gp and compare.png, laid out like the paper's figure: one row of fields
 * per model and a last row of deposition profiles (DEM overlaid when given). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/continuum.h"
#include "segflux/version.h"

static const double cins[3] = {0.2, 0.5, 0.8};
static const sf_ads_seg models[3] = {SF_ADS_SEG_LINEAR, SF_ADS_SEG_QUADRATIC, SF_ADS_SEG_SL};
static const char *mnames[3] = {"linear", "quadratic", "savage-lun"};
static const char *mcolours[3] = {"#c00000", "#000000", "#008000"};

static void run_name(char *buf, size_t n, int k, int m) { snprintf(buf, n, "cin%.1f_%s", cins[k], mnames[m]); }

static sf_status write_compare_plot(const char *dir, const sf_ads *const *runs, int nm,
                                    const sf_ads_profile *const dem[3]) {
  const sf_ads_params *p = &runs[0]->par;
  const char *cl = p->kind == SF_ADS_SIZE ? "c_s" : "c_H";
  char path[SF_ADS_PATH_LEN + 64];
  sf_afile af;
  snprintf(path, sizeof path, "%s/compare.gp", dir);
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  const int height = 350 * (nm + 1);
  fprintf(f, "# segflux continuum: %s segregation velocity, c_inlet = 0.2, 0.5, 0.8\n",
          nm == 3 ? "linear, quadratic and Savage-Lun" : "linear against quadratic");
  fprintf(f, "# (the layout of the paper's supplementary figure); run with 'gnuplot compare.gp' here\n");
  fprintf(f, "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size 1650,%d font ',12'\n} "
             "else {\n  set terminal png size 1650,%d\n}\n",
          height, height);
  fprintf(f, "set output 'compare.png'\nset datafile separator ','\nset key autotitle columnhead\n");
  fprintf(f, "set palette defined (0 '#00008f', 0.125 '#0000ff', 0.375 '#00ffff', 0.625 '#ffff00', 0.875 '#ff0000', 1 "
             "'#800000')\n");
  fprintf(f, "set multiplot layout %d,3 title '%s: model with %s segregation velocity (one row each); deposition "
             "(last row)'\n",
          nm + 1, cl, nm == 3 ? "linear, quadratic and Savage-Lun" : "linear and quadratic");
  for (int m = 0; m < nm; m++)
    for (int k = 0; k < 3; k++) {
      char rn[64];
      run_name(rn, sizeof rn, k, m);
      fprintf(f, "set xrange [0:%.10g]\nset yrange [%.10g:0]\nset cbrange [0:1]\nunset key\n", p->L, -p->delta);
      fprintf(f, "set xlabel 'x (m)'\nset ylabel 'z (m)'\nset title '%s, %s_{,inlet} = %.1f'\n", mnames[m], cl, cins[k]);
      fprintf(f, "plot '%s/field.csv' using 1:2:3 with image notitle\n", rn);
    }
  for (int k = 0; k < 3; k++) {
    fprintf(f, "set key top right\nset xrange [0:%.10g]\nset yrange [0:1]\nset grid\nset ylabel 'deposited %s'\n", p->L,
            cl);
    fprintf(f, "set title 'deposition, %s_{,inlet} = %.1f'\nplot ", cl, cins[k]);
    for (int m = 0; m < nm; m++) {
      char rn[64];
      run_name(rn, sizeof rn, k, m);
      fprintf(f, "%s'%s/deposition.csv' using 1:2 with lines lw 2 lc rgb '%s' title '%s'", m ? ", \\\n     " : "", rn,
              mcolours[m], mnames[m]);
    }
    if (dem && dem[k]) {
      char rn[64];
      run_name(rn, sizeof rn, k, 0);
      fprintf(f, ", \\\n     '%s/dem_deposition.csv' using 1:2 with linespoints lw 1.5 lc rgb '#0040c0' title 'DEM'",
              rn);
    }
    fprintf(f, "\nunset grid\n");
  }
  fprintf(f, "unset multiplot\n");
  return sf_afile_commit(&af);
}

static void dep_stats(const sf_ads *a, double *mean, double *mn, double *mx) {
  double s = 0.0, lo = 1.0, hi = 0.0;
  for (int i = 0; i < a->par.nx; i++) {
    s += a->c_dep[i];
    lo = fmin(lo, a->c_dep[i]);
    hi = fmax(hi, a->c_dep[i]);
  }
  *mean = s / a->par.nx;
  *mn = lo;
  *mx = hi;
}

static void dep_diff(const sf_ads *a, const sf_ads *b, double *l1, double *linf) {
  double s = 0.0, m = 0.0;
  for (int i = 0; i < a->par.nx; i++) {
    const double d = fabs(a->c_dep[i] - b->c_dep[i]);
    s += d;
    m = fmax(m, d);
  }
  *l1 = s / a->par.nx;
  *linf = m;
}

sf_status sf_ads_compare(const sf_ads_params *base, const char *dir, const sf_ads_profile *const dem[3], int plot,
                         sf_ads_compare_row rows[SF_ADS_COMPARE_MAX], int *nrows) {
  if (!isfinite(base->A_l) || !isfinite(base->B_l))
    return SF_ERROR(SF_EINVAL, "continuum --compare needs the quadratic coefficients: set [segregation] A_l and B_l, "
                               "or fit = fit.json");
  const int nm = base->have_sl && base->kind == SF_ADS_SIZE ? 3 : 2, nr = 3 * nm;
  SF_CHECK(sf_mkdir_p(dir));
  sf_ads *runs[SF_ADS_COMPARE_MAX] = {NULL};
  sf_status st = SF_OK;
  for (int k = 0; k < 3 && st == SF_OK; k++)
    for (int m = 0; m < nm && st == SF_OK; m++) {
      const int r = nm * k + m;
      if ((st = sf_ads_create(&runs[r])) != SF_OK) break;
      sf_ads *a = runs[r];
      a->par = *base;
      a->par.c_inlet = cins[k];
      a->par.seg = models[m];
      a->par.mode = SF_ADS_STEADY;
      a->par.dt = a->par.t_end = 0.0;
      if ((st = sf_ads_setup(a)) != SF_OK) break;
      if ((st = sf_ads_solve_steady(a)) != SF_OK) break;
      char rn[64], sub[SF_ADS_PATH_LEN + 80];
      run_name(rn, sizeof rn, k, m);
      snprintf(sub, sizeof sub, "%s/%s", dir, rn);
      st = sf_ads_write_outputs(a, sub, plot, dem ? dem[k] : NULL);
      sf_ads_compare_row *row = &rows[r];
      memset(row, 0, sizeof *row);
      row->c_inlet = cins[k];
      row->model = a->par.seg;
      row->mass_rel_err = a->mass_rel_err;
      row->seconds = a->solve_seconds;
      dep_stats(a, &row->c_dep_mean, &row->c_dep_min, &row->c_dep_max);
      row->l1_vs_dem = row->linf_vs_dem = NAN;
      if (st == SF_OK && dem && dem[k]) {
        int used;
        st = sf_ads_profile_diff(a, dem[k], &row->l1_vs_dem, &row->linf_vs_dem, &used);
      }
    }
  if (st == SF_OK) {
    *nrows = nr;
    for (int k = 0; k < 3; k++)
      for (int m = 0; m < nm; m++)
        dep_diff(runs[nm * k + m], runs[nm * k + (m ? 0 : 1)], &rows[nm * k + m].l1_vs_other,
                 &rows[nm * k + m].linf_vs_other);
    char path[SF_ADS_PATH_LEN + 64];
    sf_afile af;
    const char *cn = sf_ads_cname(runs[0]);
    snprintf(path, sizeof path, "%s/compare_deposition.csv", dir);
    st = sf_afile_open(&af, path, "w");
    if (st == SF_OK) {
      fprintf(af.fp, "# segflux %s continuum comparison: deposited %s(x) at z = -delta for each run\n",
              SF_VERSION_STRING, cn);
      if (base->source[0]) fprintf(af.fp, "# config: %s\n", base->source);
      fprintf(af.fp, "x");
      for (int r = 0; r < nr; r++) fprintf(af.fp, ",%s_%s_%.1f", cn, mnames[r % nm], cins[r / nm]);
      fprintf(af.fp, "\n");
      for (int i = 0; i < runs[0]->par.nx; i++) {
        fprintf(af.fp, "%.8g", (i + 0.5) * runs[0]->dx);
        for (int r = 0; r < nr; r++) fprintf(af.fp, ",%.10g", runs[r]->c_dep[i]);
        fprintf(af.fp, "\n");
      }
      st = sf_afile_commit(&af);
    }
    snprintf(path, sizeof path, "%s/compare_summary.csv", dir);
    if (st == SF_OK) st = sf_afile_open(&af, path, "w");
    if (st == SF_OK) {
      fprintf(af.fp, "# segflux %s continuum comparison; l1 = mean |difference| of the deposition profiles, linf = max\n",
              SF_VERSION_STRING);
      fprintf(af.fp, "# *_other: against the linear model at the same c_inlet (the linear rows: against the "
                     "quadratic); *_dem: against the DEM profile (empty without one)\n");
      fprintf(af.fp, "c_inlet,model,mass_rel_err,c_dep_mean,c_dep_min,c_dep_max,l1_other,linf_other,l1_dem,linf_dem,"
                     "solve_s\n");
      for (int r = 0; r < nr; r++) {
        const sf_ads_compare_row *w = &rows[r];
        fprintf(af.fp, "%.1f,%s,%.3e,%.6f,%.6f,%.6f,%.6f,%.6f,", w->c_inlet, mnames[r % nm], w->mass_rel_err,
                w->c_dep_mean, w->c_dep_min, w->c_dep_max, w->l1_vs_other, w->linf_vs_other);
        if (isfinite(w->l1_vs_dem)) fprintf(af.fp, "%.6f,%.6f,", w->l1_vs_dem, w->linf_vs_dem);
        else fprintf(af.fp, ",,");
        fprintf(af.fp, "%.4f\n", w->seconds);
      }
      st = sf_afile_commit(&af);
    }
    if (st == SF_OK) st = write_compare_plot(dir, (const sf_ads *const *)runs, nm, dem);
    if (st == SF_OK && plot) {
      int ran;
      st = sf_ads_gnuplot(dir, "compare.gp", &ran);
    }
  }
  for (int r = 0; r < nr; r++) sf_ads_destroy(&runs[r]);
  return st;
}

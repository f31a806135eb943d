/* Output of `segflux sl` and `segflux sl --fit`.
 *
 * sl (grid): the Savage-Lun model (an_sl.c) on a grid of c_s and R, with the large-particle flux
 * peak at each R and its range over the paper's parameter box (Ebar on 8 points in (E_m, 1],
 * M/N on 7 points in [0.5, 2], k_av on 5 points in [0.466, 0.765]): sl_grid.csv, sl_peaks.csv,
 * sl.json, and the figures sl_flux_surface (the paper's Fig. 8) and sl_peaks.
 *
 * sl --fit: the model fitted to all ratios together and to each ratio alone, next to the
 * quadratic fit of each ratio (the paper's Fig. 5: velocity against 1 - c_i and flux against
 * c_s, with the data averaged in 0.02 bins), then the grid of the global fit: sl_fit.json,
 * sl_fit_points.csv, sl_fit_binned.csv, sl_fit_curves.csv, sl_fit.gp (Fig. 5) and the grid files.
 * Residuals are compared as weighted root-mean-square and median absolute residuals of all
 * rows (both species). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

static void params_json(FILE *f, const sf_sl_params *p) {
  fputs("\"Ebar\": ", f);
  sf_an_json_num(f, p->Ebar);
  fputs(", \"MN\": ", f);
  sf_an_json_num(f, p->MN);
  fputs(", \"kav\": ", f);
  sf_an_json_num(f, p->kav);
  fputs(", \"klt\": ", f);
  sf_an_json_num(f, p->klt);
}

static void surface_script(FILE *f, const char *L_ratio, double rmin, double rmax, double pmax, const sf_sl_params *p) {
  sf_an_gp_begin(f, "sl_flux_surface", 9.0, 7.0);
  fprintf(f,
          "  reset\n  set datafile separator ','\n  set view 58, 122\n  set xyplane at 0\n  set xrange [1:0]\n"
          "  set yrange [%g:%g]\n  set zrange [0:%g]\n  set xlabel 'c_s' offset 0,-1\n  set ylabel '%s' offset 1,-1\n"
          "  set zlabel 'Φ_l / (d_s γ̇)' rotate parallel offset -1,0\n  set ticslevel 0\n"
          "  set key at screen 0.98, screen 0.97 samplen 2 font ',11' box opaque\n  set grid x y z lt 1 lc rgb 'gray85'\n"
          "  set title 'Savage–Lun: Ē = %.3f, M/N = %.3f, k_{av} = %.3f, k_{LT} = %.3g'\n"
          "  splot 'sl_grid.csv' skip 1 using 2:1:11 with lines lw 1.5 lc rgb 'black' title 'Φ_l(c_s) at each R', \\\n"
          "    'sl_peaks.csv' skip 1 using (0.5):1:4 with linespoints lw 2.5 pt 7 ps 0.6 lc rgb '#d62728' title 'c_s = "
          "0.5', \\\n"
          "    'sl_peaks.csv' skip 1 using (0.5):1:(0) with lines lw 2 dt 2 lc rgb '#d62728' notitle, \\\n"
          "    'sl_peaks.csv' skip 1 using 2:1:3 with linespoints lw 2.5 pt 7 ps 0.6 lc rgb '#1f5fbf' title 'c_{s,peak}', "
          "\\\n"
          "    'sl_peaks.csv' skip 1 using 2:1:(0) with lines lw 2 dt 2 lc rgb '#1f5fbf' notitle, \\\n"
          "    'sl_peaks.csv' skip 1 using (0):1:3 with linespoints lw 2 pt 5 ps 0.5 lc rgb '#2ca02c' title 'Φ_{max} "
          "projected'\n",
          rmin, rmax, 1.1 * pmax, L_ratio, p->Ebar, p->MN, p->kav, p->klt);
  sf_an_gp_end(f);
}

/* The R of grid row i of nR on [R_min, R_max]. */
static double grid_R(double R_min, double R_max, int nR, int i) {
  return nR > 1 ? R_min + (R_max - R_min) * i / (nR - 1) : R_min;
}

/* sl_grid.csv: the model at nc values of c_s for each R, one splot curve per R. */
static sf_status write_grid_csv(const char *path, const sf_sl_params *p, double R_min, double R_max, int nR, int nc) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("R,c_s,eta,G,ws_star,wl_star,f,wp_s,wp_l,phi_s,phi_l\n", f);
  for (int i = 0; i < nR; i++) {
    const double R = grid_R(R_min, R_max, nR, i);
    for (int k = 0; k < nc; k++) {
      const double c = (double)k / (nc - 1);
      sf_sl_point pt;
      sf_sl_eval(p, c, R, &pt);
      const double v[] = {R, c, pt.eta, pt.G, pt.ws_star, pt.wl_star, pt.f, pt.wp_s, pt.wp_l, pt.phi_s, pt.phi_l};
      for (size_t m = 0; m < sizeof v / sizeof v[0]; m++) {
        if (m) fputc(',', f);
        if (isinf(v[m])) fputs("inf", f);
        else sf_an_csv_num(f, v[m]);
      }
      fputc('\n', f);
    }
    fputs("\n\n", f); /* two blank lines: separate curves for splot */
  }
  return sf_afile_commit(&af);
}

/* sl_peaks.csv: the flux peak at each R and its range over the parameter box; *pmax the
 * largest peak. */
static sf_status write_peaks_csv(const char *path, const sf_sl_params *p, double R_min, double R_max, int nR,
                                 double *pmax) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("R,cs_peak,phi_max,phi_half,box_cs_peak_min,box_cs_peak_max,box_phi_max_min,box_phi_max_max\n", f);
  *pmax = 0.0;
  sf_status st = SF_OK;
  for (int i = 0; i < nR && st == SF_OK; i++) {
    const double R = grid_R(R_min, R_max, nR, i);
    double c, ph;
    sf_sl_box box;
    st = sf_sl_peak(p, R, &c, &ph);
    if (st == SF_OK) st = sf_sl_box_scan(p, R, 8, 7, 5, &box);
    if (st != SF_OK) break;
    sf_sl_point half;
    sf_sl_eval(p, 0.5, R, &half);
    *pmax = fmax(*pmax, ph);
    const double v[] = {R, c, ph, half.phi_l, box.cs_peak_min, box.cs_peak_max, box.phi_max_min, box.phi_max_max};
    for (size_t m = 0; m < sizeof v / sizeof v[0]; m++) {
      if (m) fputc(',', f);
      sf_an_csv_num(f, v[m]);
    }
    fputc('\n', f);
  }
  if (st != SF_OK) {
    sf_afile_abort(&af);
    return st;
  }
  return sf_afile_commit(&af);
}

/* sl.json: the parameters, the box, and the peaks at each R. */
static sf_status write_sl_json(const char *path, const sf_sl_params *p, double R_min, double R_max, int nR) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("{\n  \"segflux_sl\": 1,\n  \"model\": \"Savage & Lun (1988), the paper's eqs. (1)-(3)\",\n  \"params\": {", f);
  params_json(f, p);
  fprintf(f, "},\n  \"scale\": \"%s\",\n  \"E_m\": %.17g,\n", p->scale_ds ? "d_s" : "d_l", SF_SL_EM);
  fputs("  \"box\": {\"Ebar\": \"8 points E_m + (1 - E_m) k/8, k = 1..8\", \"MN\": \"7 points in [0.5, 2]\", \"kav\": "
        "\"5 points in [0.466, 0.765]\"},\n  \"peaks\": [\n",
        f);
  for (int i = 0; i < nR; i++) {
    const double R = grid_R(R_min, R_max, nR, i);
    double c, ph;
    sf_sl_box box;
    SF_CHECK(sf_sl_peak(p, R, &c, &ph));
    SF_CHECK(sf_sl_box_scan(p, R, 8, 7, 5, &box));
    fputs("    {\"R\": ", f);
    sf_an_json_num(f, R);
    fputs(", \"cs_peak\": ", f);
    sf_an_json_num(f, c);
    fputs(", \"phi_max\": ", f);
    sf_an_json_num(f, ph);
    fputs(", \"box_cs_peak\": [", f);
    sf_an_json_num(f, box.cs_peak_min);
    fputs(", ", f);
    sf_an_json_num(f, box.cs_peak_max);
    fputs("], \"box_phi_max\": [", f);
    sf_an_json_num(f, box.phi_max_min);
    fputs(", ", f);
    sf_an_json_num(f, box.phi_max_max);
    fputs("], \"box_phi_max_argmax\": {", f);
    params_json(f, &box.at_phi_max);
    fprintf(f, "}}%s\n", i + 1 < nR ? "," : "");
  }
  fputs("  ]\n}\n", f);
  return sf_afile_commit(&af);
}

/* sl_peaks.gp: c_s,peak and Phi_max against R with their ranges over the parameter box. */
static sf_status write_peaks_gp(const char *path, const sf_sl_params *p) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("# segflux sl: c_s,peak and Φ_max against R, with their range over the paper's parameter box\n", f);
  sf_an_gp_begin(f, "sl_peaks", 7.5, 8.0);
  fprintf(f,
          "  reset\n  set datafile separator ','\n  set multiplot layout 2,1\n  set xlabel 'R'\n"
          "  set key top right box opaque samplen 2 font ',11'\n  set style fill transparent solid 0.25 noborder\n"
          "  set title '(a) c_{s,peak}: Ē = %.3f, M/N = %.3f, k_{av} = %.3f'\n  set ylabel 'c_{s,peak}'\n  set yrange [0:1]\n"
          "  plot 'sl_peaks.csv' skip 1 using 1:5:6 with filledcurves lc rgb '#1f5fbf' title 'range over the parameter "
          "box', \\\n"
          "    'sl_peaks.csv' skip 1 using 1:2 with linespoints lw 2 pt 7 ps 0.7 lc rgb '#1f5fbf' title 'c_{s,peak}'\n"
          "  set title '(b) Φ_{max}'\n  set ylabel 'Φ_{max} / (d_s γ̇)'\n  set yrange [0:*]\n"
          "  plot 'sl_peaks.csv' skip 1 using 1:7:8 with filledcurves lc rgb '#2ca02c' title 'range over the parameter "
          "box', \\\n"
          "    'sl_peaks.csv' skip 1 using 1:3 with linespoints lw 2 pt 7 ps 0.7 lc rgb '#2ca02c' title 'Φ_{max}', \\\n"
          "    'sl_peaks.csv' skip 1 using 1:4 with lines lw 2 dt 2 lc rgb '#d62728' title 'Φ(c_s = 0.5)'\n"
          "  unset multiplot\n",
          p->Ebar, p->MN, p->kav);
  sf_an_gp_end(f);
  return sf_afile_commit(&af);
}

sf_status sf_sl_write_grid(const char *dir, const sf_sl_params *p, double R_min, double R_max, int nR, int nc,
                           int plot) {
  SF_CHECK(sf_sl_params_check(p));
  if (!(R_min >= 1.0 && R_max >= R_min && isfinite(R_max)))
    return SF_ERROR(SF_EINVAL, "Savage-Lun grid: need 1 <= R_min <= R_max, got %g, %g", R_min, R_max);
  if (nR < 1 || nR > 10000 || nc < 3 || nc > 100000)
    return SF_ERROR(SF_EINVAL, "Savage-Lun grid: need 1 <= nR <= 10000 and 3 <= nc <= 100000 (got %d, %d)", nR, nc);
  if (nR == 1 && R_max != R_min) return SF_ERROR(SF_EINVAL, "Savage-Lun grid: nR = 1 needs R_min = R_max");
  SF_CHECK(sf_mkdir_p(dir));
  char path[SF_ANALYSIS_PATH_LEN + 64];
  double pmax;
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl_grid.csv"));
  SF_CHECK(write_grid_csv(path, p, R_min, R_max, nR, nc));
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl_peaks.csv"));
  SF_CHECK(write_peaks_csv(path, p, R_min, R_max, nR, &pmax));
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl.json"));
  SF_CHECK(write_sl_json(path, p, R_min, R_max, nR));
  sf_afile af;
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl_flux_surface.gp"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  fputs("# segflux sl: Savage-Lun large-particle flux over (c_s, R) (the paper's Fig. 8)\n", af.fp);
  surface_script(af.fp, "R", R_min, R_max > R_min ? R_max : R_min + 1, pmax, p);
  SF_CHECK(sf_afile_commit(&af));
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl_peaks.gp"));
  SF_CHECK(write_peaks_gp(path, p));
  if (plot) {
    int ran;
    SF_CHECK(sf_analysis_gnuplot(dir, "sl_flux_surface.gp", &ran));
    SF_CHECK(sf_analysis_gnuplot(dir, "sl_peaks.gp", &ran));
  }
  return SF_OK;
}

/* ---- fit ---- */

typedef struct ratio_res {
  double R;
  size_t n;
  sf_sl_fit fit;
  int have_fit, have_quad;
  sf_analysis_quad quad;
  double rms_quad, rms_slg, rms_slr, mad_quad, mad_slg, mad_slr;
  double cs_g, phi_g, cs_r, phi_r;
  sf_an_frame fy, fphi; /* y ranges of the velocity and flux panels of this ratio */
} ratio_res;

static void sl_model(const sf_analysis_data *d, size_t i, const void *ctx, double m[2]) {
  sf_sl_point pt;
  sf_sl_eval(ctx, d->c1[i], d->ratio[i], &pt);
  m[0] = pt.wp_s;
  m[1] = pt.wp_l;
}

/* Weighted rms and median absolute residual of a model over the rows of d. model: 0 quadratic
 * (q), 1 Savage-Lun (p). */
static sf_status residuals(const sf_analysis_data *d, int model, const sf_analysis_quad *q, const sf_sl_params *p,
                           double *rms, double *mad) {
  if (model == 0) return sf_analysis_residuals(d, q, NULL, rms, mad);
  return sf_an_residuals(d, sl_model, p, rms, mad);
}

/* Frames of one ratio's panels: the points (both species' w_p; the large species' flux), the
 * quadratic and both Savage-Lun curves. */
static sf_status sl_frames(const sf_analysis_data *sub, ratio_res *r, const sf_sl_params *pg) {
  double *v = malloc((2 * sub->n + 1) * sizeof *v), *ph = malloc((sub->n + 1) * sizeof *ph);
  if (!v || !ph) {
    free(v);
    free(ph);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  size_t m = 0, mp = 0;
  for (size_t i = 0; i < sub->n; i++) {
    if (sub->wt1[i] > 0) v[m++] = sub->y1[i];
    if (sub->wt2[i] > 0) {
      v[m++] = sub->y2[i];
      ph[mp++] = (1 - sub->c1[i]) * sub->y2[i];
    }
  }
  sf_an_frame_points(&r->fy, v, m);
  sf_an_frame_points(&r->fphi, ph, mp);
  for (int k = 0; k <= 50; k++) {
    const double c = k / 50.0;
    sf_sl_point a, b;
    sf_sl_eval(pg, c, r->R, &a);
    sf_an_frame_include(&r->fy, a.wp_s);
    sf_an_frame_include(&r->fy, a.wp_l);
    sf_an_frame_include(&r->fphi, a.phi_l);
    if (r->have_fit) {
      sf_sl_eval(&r->fit.p, c, r->R, &b);
      sf_an_frame_include(&r->fy, b.wp_s);
      sf_an_frame_include(&r->fy, b.wp_l);
      sf_an_frame_include(&r->fphi, b.phi_l);
    }
    if (r->have_quad) {
      const sf_analysis_quad *q = &r->quad;
      sf_an_frame_include(&r->fy, -(q->A_s * (1 - c) + q->B_s * (1 - c) * (1 - c)));
      sf_an_frame_include(&r->fy, q->A_l * c + q->B_l * c * c);
      sf_an_frame_include(&r->fphi, c * (1 - c) * (q->A_l + q->B_l * c));
    }
  }
  sf_an_frame_finish(&r->fy, v, m);
  sf_an_frame_finish(&r->fphi, ph, mp);
  free(v);
  free(ph);
  return SF_OK;
}

static void fit_json(FILE *f, const sf_sl_fit *g) {
  params_json(f, &g->p);
  fputs(", \"se\": {\"Ebar\": ", f);
  sf_an_json_num(f, g->se_Ebar);
  fputs(", \"MN\": ", f);
  sf_an_json_num(f, g->se_MN);
  fputs(", \"kav\": ", f);
  sf_an_json_num(f, g->se_kav);
  fprintf(f, "}, \"at_bound\": {\"Ebar\": %d, \"MN\": %d, \"kav\": %d}, \"n\": %zu, \"chisq\": ", g->at_bound[0],
          g->at_bound[1], g->at_bound[2], g->n);
  sf_an_json_num(f, g->chisq);
  fputs(", \"rmse\": ", f);
  sf_an_json_num(f, g->rmse);
  fprintf(f, ", \"iterations\": %d, \"starts\": %d, \"gsl_status\": %d, \"cov\": [", g->iterations, g->starts,
          g->status);
  for (int i = 0; i < 3; i++) {
    fputs(i ? ", [" : "[", f);
    for (int j = 0; j < 3; j++) {
      if (j) fputs(", ", f);
      sf_an_json_num(f, g->cov[i][j]);
    }
    fputs("]", f);
  }
  fputs("], ", f);
  sf_an_check_json(f, &g->check);
}

/* The global fit's residuals against the per-ratio quadratic fits' (rms combined over the
 * ratios by row count, median |residual| as the row-weighted mean of the per-ratio medians),
 * and one warning per fit that is not ok. */
static sf_status check_global(const sf_analysis_data *d, ratio_res *rr, int nr, sf_sl_fit *g) {
  double rms, mad, ssq = 0.0, smad = 0.0, n = 0.0;
  SF_CHECK(residuals(d, 1, NULL, &g->p, &rms, &mad));
  int all_quad = 1;
  for (int i = 0; i < nr; i++) {
    all_quad &= rr[i].have_quad;
    ssq += (double)rr[i].n * rr[i].rms_quad * rr[i].rms_quad;
    smad += (double)rr[i].n * rr[i].mad_quad;
    n += (double)rr[i].n;
  }
  if (all_quad && n > 0) sf_fit_check_residuals(&g->check, rms, mad, sqrt(ssq / n), smad / n);
  if (nr == 1) rr[0].fit.check = g->check;
  if (g->check.state != SF_FIT_OK)
    sf_log(SF_LOG_WARN, "Savage-Lun fit (all ratios): %s: %s", sf_fit_state_name(g->check.state), g->check.reason);
  for (int i = 0; i < nr && nr > 1; i++)
    if (rr[i].have_fit && rr[i].fit.check.state != SF_FIT_OK)
      sf_log(SF_LOG_WARN, "Savage-Lun fit (R = %g): %s: %s", rr[i].R, sf_fit_state_name(rr[i].fit.check.state),
             rr[i].fit.check.reason);
  return SF_OK;
}

/* The three tables of sl --fit (curves, binned means, points), opened together: n of them are
 * open. */
typedef struct fit_tables {
  sf_afile f[3];
  int n;
} fit_tables;

static sf_status fit_tables_open(fit_tables *t, const char *dir) {
  static const char *names[3] = {"sl_fit_curves.csv", "sl_fit_binned.csv", "sl_fit_points.csv"};
  static const char *heads[3] = {
      "ratio,c1,omc1,omc2,quad_y1,quad_y2,quad_phi2,slg_y1,slg_y2,slg_phi2,slr_y1,slr_y2,slr_phi2\n",
      "ratio,species,omc,c1,n,y,y_sem,phi,phi_sem\n", "ratio,c1,y1,y2,phi1,phi2\n"};
  char path[SF_ANALYSIS_PATH_LEN + 64];
  t->n = 0;
  for (int k = 0; k < 3; k++) {
    SF_CHECK(sf_an_path(path, sizeof path, dir, names[k]));
    SF_CHECK(sf_afile_open(&t->f[k], path, "w"));
    t->n++;
  }
  for (int k = 0; k < 3; k++) fputs(heads[k], t->f[k].fp);
  return SF_OK;
}

/* Commits the open tables when st is SF_OK (the first failure aborts the rest), else aborts
 * them; the resulting status. */
static sf_status fit_tables_close(fit_tables *t, sf_status st) {
  for (int k = 0; k < t->n; k++) {
    if (st == SF_OK)
      st = sf_afile_commit(&t->f[k]);
    else
      sf_afile_abort(&t->f[k]);
  }
  return st;
}

static void csv_row(FILE *f, const double *v, size_t n) {
  for (size_t m = 0; m < n; m++) {
    if (m) fputc(',', f);
    sf_an_csv_num(f, v[m]);
  }
  fputc('\n', f);
}

/* One ratio's rows of the three tables: the models on 201 values of c, the binned means, the
 * points. */
static void fit_tables_ratio(fit_tables *t, const ratio_res *r, const sf_sl_params *pg, const sf_analysis_bins *b,
                             const sf_analysis_data *sub) {
  const double R = r->R;
  FILE *fc = t->f[0].fp, *fb = t->f[1].fp, *fp = t->f[2].fp;
  for (int k = 0; k <= 200; k++) {
    const double c = k / 200.0;
    sf_sl_point pg_, pr;
    sf_sl_eval(pg, c, R, &pg_);
    if (r->have_fit) sf_sl_eval(&r->fit.p, c, R, &pr);
    const sf_analysis_quad *q = &r->quad;
    const double q1 = r->have_quad ? -(q->A_s * (1 - c) + q->B_s * (1 - c) * (1 - c)) : NAN;
    const double q2 = r->have_quad ? q->A_l * c + q->B_l * c * c : NAN;
    const double v[] = {R,
                        c,
                        1 - c,
                        c,
                        q1,
                        q2,
                        (1 - c) * q2,
                        pg_.wp_s,
                        pg_.wp_l,
                        pg_.phi_l,
                        r->have_fit ? pr.wp_s : NAN,
                        r->have_fit ? pr.wp_l : NAN,
                        r->have_fit ? pr.phi_l : NAN};
    csv_row(fc, v, sizeof v / sizeof v[0]);
  }
  fputc('\n', fc);
  for (int k = 0; k < 2; k++)
    for (int j = 0; j < b->nb; j++) {
      if (b->n[k][j] == 0) continue;
      const double omc = b->omc[k][j];
      fprintf(fb, "%.10g,%d,", R, k + 1);
      const double v[] = {omc,          k == 0 ? 1 - omc : omc, (double)b->n[k][j], b->y[k][j], b->y_sem[k][j],
                          b->phi[k][j], b->phi_sem[k][j]};
      csv_row(fb, v, sizeof v / sizeof v[0]);
    }
  for (size_t k = 0; k < sub->n; k++) {
    const double c = sub->c1[k];
    const double v[] = {R, c, sub->y1[k], sub->y2[k], c * sub->y1[k], (1 - c) * sub->y2[k]};
    csv_row(fp, v, sizeof v / sizeof v[0]);
  }
}

/* The fits of one ratio's rows (sub, binned in b): its quadratic fit, its own Savage-Lun fit
 * (per_ratio, several ratios; the global fit g when there is one ratio), the residuals of the
 * three models, the panel frames and the flux peaks. Skipped fits are warnings. */
static sf_status fit_ratio(const sf_analysis_data *sub, const sf_analysis_bins *b, const sf_analysis_opts *o,
                           const sf_sl_params *p0, int robust, int per_ratio, int nr, const sf_sl_fit *g,
                           ratio_res *r) {
  const double R = r->R;
  const sf_status qs = sf_analysis_fit_quadratic(sub, o, b, &r->quad);
  r->have_quad = qs == SF_OK;
  if (qs != SF_OK) {
    sf_log(SF_LOG_WARN, "sl --fit: R = %g: quadratic fit skipped: %s", R, sf_error_message());
    sf_error_clear();
  }
  if (per_ratio && nr > 1) {
    const sf_status fs = sf_sl_fit_data(sub, o, p0, robust, &r->fit);
    r->have_fit = fs == SF_OK;
    if (fs != SF_OK) {
      sf_log(SF_LOG_WARN, "sl --fit: R = %g: per-ratio Savage-Lun fit skipped: %s", R, sf_error_message());
      sf_error_clear();
    }
  } else if (nr == 1) {
    r->fit = *g;
    r->have_fit = 1;
  }
  sf_status st = SF_OK;
  if (r->have_quad)
    st = residuals(sub, 0, &r->quad, NULL, &r->rms_quad, &r->mad_quad);
  else
    r->rms_quad = r->mad_quad = NAN;
  if (st == SF_OK) st = residuals(sub, 1, NULL, &g->p, &r->rms_slg, &r->mad_slg);
  if (st == SF_OK && r->have_fit)
    st = residuals(sub, 1, NULL, &r->fit.p, &r->rms_slr, &r->mad_slr);
  else
    r->rms_slr = r->mad_slr = NAN;
  if (st == SF_OK && r->have_fit && r->have_quad)
    sf_fit_check_residuals(&r->fit.check, r->rms_slr, r->mad_slr, r->rms_quad, r->mad_quad);
  if (st == SF_OK) st = sl_frames(sub, r, &g->p);
  if (st == SF_OK) st = sf_sl_peak(&g->p, R, &r->cs_g, &r->phi_g);
  if (st == SF_OK && r->have_fit)
    st = sf_sl_peak(&r->fit.p, R, &r->cs_r, &r->phi_r);
  else
    r->cs_r = r->phi_r = NAN;
  return st;
}

/* Fits every ratio of d (fit_ratio) and writes its rows of the tables. */
static sf_status fit_ratios(const char *dir, const sf_analysis_data *d, const sf_analysis_opts *o,
                            const sf_sl_params *p0, int robust, int per_ratio, const sf_sl_fit *g, ratio_res *rr,
                            const double *rs, int nr) {
  fit_tables t;
  sf_status st = fit_tables_open(&t, dir);
  for (int i = 0; i < nr && st == SF_OK; i++) {
    ratio_res *r = &rr[i];
    r->R = rs[i];
    sf_analysis_data *sub = NULL;
    st = sf_analysis_data_subset(d, rs[i], 1e-3, &sub);
    if (st != SF_OK) break;
    r->n = sub->n;
    sf_analysis_bins b;
    st = sf_analysis_bins_compute(sub, o->bin_width, &b);
    if (st == SF_OK) {
      st = fit_ratio(sub, &b, o, p0, robust, per_ratio, nr, g, r);
      if (st == SF_OK) fit_tables_ratio(&t, r, &g->p, &b, sub);
      sf_analysis_bins_free(&b);
    }
    sf_analysis_data_destroy(&sub);
  }
  return fit_tables_close(&t, st);
}

/* One ratio's entry of sl_fit.json's "per_ratio" list. */
static void per_ratio_json(FILE *f, const ratio_res *r, int last) {
  fputs("    {\"R\": ", f);
  sf_an_json_num(f, r->R);
  fprintf(f, ", \"bins\": %zu, \"fit\": ", r->n);
  if (r->have_fit) {
    fputs("{", f);
    fit_json(f, &r->fit);
    fputs("}", f);
  } else {
    fputs("null", f);
  }
  const char *mk[3] = {"quadratic", "sl_global", "sl_ratio"};
  const double rms[3] = {r->rms_quad, r->rms_slg, r->rms_slr}, mad[3] = {r->mad_quad, r->mad_slg, r->mad_slr};
  fputs(",\n      \"rmse\": {", f);
  for (int k = 0; k < 3; k++) {
    fprintf(f, "%s\"%s\": ", k ? ", " : "", mk[k]);
    sf_an_json_num(f, rms[k]);
  }
  fputs("}, \"median_abs_residual\": {", f);
  for (int k = 0; k < 3; k++) {
    fprintf(f, "%s\"%s\": ", k ? ", " : "", mk[k]);
    sf_an_json_num(f, mad[k]);
  }
  fputs("},\n      \"quadratic\": ", f);
  if (r->have_quad) {
    const char *qk[6] = {"A_l", "B_l", "A_s", "B_s", "cs_peak", "phi_max"};
    const double qv[6] = {r->quad.A_l, r->quad.B_l, r->quad.A_s, r->quad.B_s, r->quad.cs_peak, r->quad.phi_max};
    for (int k = 0; k < 6; k++) {
      fprintf(f, "%s\"%s\": ", k ? ", " : "{", qk[k]);
      sf_an_json_num(f, qv[k]);
    }
    fputs("}", f);
  } else {
    fputs("null", f);
  }
  fputs(",\n      \"sl_global_peak\": {\"cs_peak\": ", f);
  sf_an_json_num(f, r->cs_g);
  fputs(", \"phi_max\": ", f);
  sf_an_json_num(f, r->phi_g);
  fputs("}, \"sl_ratio_peak\": {\"cs_peak\": ", f);
  sf_an_json_num(f, r->cs_r);
  fputs(", \"phi_max\": ", f);
  sf_an_json_num(f, r->phi_r);
  fprintf(f, "}}%s\n", last ? "" : ",");
}

/* sl_fit.json: the global fit, the worst status of all fits, and each ratio's fits. */
static sf_status write_fit_json(const char *dir, const sf_sl_params *p0, int robust, const sf_sl_fit *g,
                                const ratio_res *rr, int nr) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  sf_afile af;
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl_fit.json"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f,
          "{\n  \"segflux_sl_fit\": 1,\n  \"model\": \"Savage & Lun (1988), the paper's eqs. (1)-(3)\",\n"
          "  \"E_m\": %.17g,\n  \"scale\": \"%s\",\n  \"robust\": %s,\n"
          "  \"method\": \"gsl_multifit_nlinear trust region (Levenberg-Marquardt), logistic map onto the bounds, 5 "
          "starts; se from sigma^2 (J^T J)^-1 through the map; null se on a bound\",\n"
          "  \"bounds\": {\"Ebar\": [%.17g, 1], \"MN\": [0.5, 2], \"kav\": [0.466, 0.765], \"klt\": \"fixed\"},\n"
          "  \"paper_global\": {\"Ebar\": 0.477, \"MN\": 0.781, \"kav\": 0.466, \"klt\": 1},\n  \"global\": {",
          SF_SL_EM, p0->scale_ds ? "d_s" : "d_l", robust ? "true" : "false", SF_SL_EM);
  fit_json(f, g);
  sf_fit_state worst = g->check.state;
  for (int i = 0; i < nr; i++)
    if (rr[i].have_fit && rr[i].fit.check.state > worst) worst = rr[i].fit.check.state;
  fprintf(f, "},\n  \"status\": \"%s\", \"status_reason\": ", sf_fit_state_name(worst));
  sf_an_json_str(f, worst == SF_FIT_OK            ? "every fit converged inside its bounds"
                    : g->check.state != SF_FIT_OK ? g->check.reason
                                                  : "a per-ratio fit is not ok (see its status)");
  fputs(",\n  \"per_ratio\": [\n", f);
  for (int i = 0; i < nr; i++) per_ratio_json(f, &rr[i], i + 1 == nr);
  fputs("  ]\n}\n", f);
  return sf_afile_commit(&af);
}

/* Fig. 5's velocity panel of ratio R (tol: how close a row's ratio must be). */
static void fig5_velocity(FILE *f, double R, double tol) {
  fprintf(f,
          "  set xlabel '1 − c_i'\n  set ylabel 'w_{p,i} / (d_s γ̇)'\n"
          "  plot 'sl_fit_points.csv' skip 1 using (abs($1-%.10g)<%g ? $2 : 1/0):4 with points pt 2 ps 0.6 lc "
          "rgb '#d62728' title 'large', \\\n"
          "    'sl_fit_points.csv' skip 1 using (abs($1-%.10g)<%g ? 1-$2 : 1/0):3 with points pt 6 ps 0.6 lc rgb "
          "'#1f5fbf' title 'small', \\\n"
          "    'sl_fit_binned.csv' skip 1 using (abs($1-%.10g)<%g && $5>2 ? $3 : 1/0):6:7 with yerrorbars pt 7 "
          "ps 0.8 lc rgb 'black' title 'binned mean ± s.e.', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $4 : 1/0):6 with lines lw 2.5 lc rgb 'black' "
          "title 'quadratic', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $3 : 1/0):5 with lines lw 2.5 lc rgb 'black' "
          "notitle, \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $4 : 1/0):9 with lines lw 2.5 dt 2 lc rgb "
          "'#444444' title 'SL, all R', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $3 : 1/0):8 with lines lw 2.5 dt 2 lc rgb "
          "'#444444' notitle, \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $4 : 1/0):12 with lines lw 2.5 dt 4 lc rgb "
          "'#7f3fbf' title 'SL, this R', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $3 : 1/0):11 with lines lw 2.5 dt 4 lc rgb "
          "'#7f3fbf' notitle\n",
          R, tol, R, tol, R, tol, R, tol, R, tol, R, tol, R, tol, R, tol, R, tol);
}

/* Fig. 5's flux panel of ratio R. */
static void fig5_flux(FILE *f, double R, double tol) {
  fprintf(f,
          "  set xlabel 'c_s'\n  set ylabel 'Φ_l / (d_s γ̇)'\n"
          "  plot 'sl_fit_points.csv' skip 1 using (abs($1-%.10g)<%g ? $2 : 1/0):6 with points pt 2 ps 0.6 lc "
          "rgb '#d62728' title 'large', \\\n"
          "    'sl_fit_binned.csv' skip 1 using (abs($1-%.10g)<%g && $2==2 && $5>2 ? $4 : 1/0):8:9 with "
          "yerrorbars pt 7 ps 0.8 lc rgb 'black' title 'binned mean ± s.e.', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $2 : 1/0):7 with lines lw 2.5 lc rgb 'black' "
          "title 'quadratic', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $2 : 1/0):10 with lines lw 2.5 dt 2 lc rgb "
          "'#444444' title 'SL, all R', \\\n"
          "    'sl_fit_curves.csv' skip 1 using (abs($1-%.10g)<%g ? $2 : 1/0):13 with lines lw 2.5 dt 4 lc rgb "
          "'#7f3fbf' title 'SL, this R'\n",
          R, tol, R, tol, R, tol, R, tol, R, tol);
}

/* sl_fit.gp, the paper's Fig. 5: up to three ratios (first, middle, last), as the paper shows,
 * velocity above flux. */
static sf_status write_fig5(const char *dir, const ratio_res *rr, int nr) {
  int show[3];
  const int ns = nr < 3 ? nr : 3;
  for (int k = 0; k < ns; k++) show[k] = ns > 1 ? (int)lround((double)k * (nr - 1) / (ns - 1)) : 0;
  char path[SF_ANALYSIS_PATH_LEN + 64];
  sf_afile af;
  SF_CHECK(sf_an_path(path, sizeof path, dir, "sl_fit.gp"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("# segflux sl --fit: velocity and flux with the quadratic and Savage-Lun fits (the paper's Fig. 5)\n", f);
  sf_an_gp_begin(f, "sl_fit", 4.6 * ns + 0.8, 9.0);
  fprintf(f,
          "  reset\n  set datafile separator ','\n  set multiplot layout 2,%d\n  set key top left samplen 2 font ',10' "
          "box opaque\n  set xzeroaxis lt -1 lw 0.5\n  set xrange [0:1]\n",
          ns);
  for (int row = 0; row < 2; row++)
    for (int k = 0; k < ns; k++) {
      const ratio_res *r = &rr[show[k]];
      const double R = r->R, tol = 1e-3 * R;
      const char *lab = row == 0 ? "abc" : "def";
      const sf_an_frame *fr = row == 0 ? &r->fy : &r->fphi;
      char note[160];
      sf_an_frame_note(fr, note, sizeof note);
      fprintf(f, "  set title \"(%c) R = %.3g\\n{/*0.6 %s}\"\n  set yrange [%g:%g]\n", lab[k < 3 ? k : 2], R, note,
              fr->lo, fr->hi);
      if (row == 0)
        fig5_velocity(f, R, tol);
      else
        fig5_flux(f, R, tol);
    }
  fputs("  unset multiplot\n", f);
  sf_an_gp_end(f);
  return sf_afile_commit(&af);
}

sf_status sf_sl_write_fit(const char *dir, const sf_analysis_data *d, const sf_analysis_opts *o, const sf_sl_params *p0,
                          int robust, int per_ratio, int plot) {
  if (d->mode != SF_ANALYSIS_SIZE)
    return SF_ERROR(SF_EINVAL,
                    "sl --fit: the Savage-Lun model is for size-bidisperse data; the inputs are density mode");
  double rs[256];
  const int nr = sf_analysis_data_ratios(d, 1e-3, rs, 256);
  if (nr < 1) return SF_ERROR(SF_EINVAL, "sl --fit: no data");
  sf_sl_fit g;
  SF_CHECK(sf_sl_fit_data(d, o, p0, robust, &g));
  SF_CHECK(sf_mkdir_p(dir));
  ratio_res *rr = calloc((size_t)nr, sizeof *rr);
  if (!rr) return SF_ERROR(SF_ENOMEM, "out of memory");
  sf_status st = fit_ratios(dir, d, o, p0, robust, per_ratio, &g, rr, rs, nr);
  if (st == SF_OK) st = check_global(d, rr, nr, &g);
  if (st == SF_OK) st = write_fit_json(dir, p0, robust, &g, rr, nr);
  if (st == SF_OK) st = write_fig5(dir, rr, nr);
  if (st == SF_OK && plot) {
    int ran;
    st = sf_analysis_gnuplot(dir, "sl_fit.gp", &ran);
  }
  if (st == SF_OK) {
    const double rmin = fmin(1.0, rs[0]), rmax = fmax(3.0, rs[nr - 1]);
    st = sf_sl_write_grid(dir, &g.p, rmin, rmax, (int)lround((rmax - rmin) / 0.1) + 1, 101, plot);
  }
  free(rr);
  return st;
}

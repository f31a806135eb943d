/* Output of `segflux fit`: fit.json (schema in docs/analysis.md), the tables points.csv,
 * binned.csv, binned_sum.csv and curves.csv, and gnuplot scripts for the paper's Fig. 3
 * (w_p against 1 - c_i with binned means and both fits) and Fig. 4 (w_p and Phi against c_s
 * with the measured sum of the fluxes); in density mode the same scripts are Fig. 9 (a, b).
 *
 * Every file is written through sf_afile (temporary name, fsync, rename), so an interrupted run
 * leaves either the old file or the new one. Tables are plain CSV with one header row; NaN is
 * written as "nan" (gnuplot skips it). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

/* ---- fit.json ---- */

static void reg_json(FILE *f, const char *name, const sf_analysis_reg *r, const char *cn0, const char *cn1) {
  fprintf(f, "    \"%s\": {\"n\": %zu, \"%s\": ", name, r->n, cn0);
  sf_an_json_num(f, r->c[0]);
  if (r->p > 1) {
    fprintf(f, ", \"%s\": ", cn1);
    sf_an_json_num(f, r->c[1]);
  }
  fprintf(f, ", \"se_%s\": ", cn0);
  sf_an_json_num(f, r->se[0]);
  if (r->p > 1) {
    fprintf(f, ", \"se_%s\": ", cn1);
    sf_an_json_num(f, r->se[1]);
    fputs(", \"cov\": ", f);
    sf_an_json_num(f, r->cov[0][1]);
  }
  fputs(", \"sigma\": ", f);
  sf_an_json_num(f, r->sigma);
  fputs(", \"rmse\": ", f);
  sf_an_json_num(f, r->rmse);
  fputs(", \"rsq\": ", f);
  sf_an_json_num(f, r->rsq);
  fprintf(f, ", \"iterations\": %d, \"converged\": %s, \"downweighted\": %ld, \"ols_%s\": ", r->iterations,
          r->converged ? "true" : "false", r->downweighted, cn0);
  sf_an_json_num(f, r->ols_c[0]);
  if (r->p > 1) {
    fprintf(f, ", \"ols_%s\": ", cn1);
    sf_an_json_num(f, r->ols_c[1]);
  }
  fputs("}", f);
}

#define JN(key, v)                 \
  do {                             \
    fprintf(f, "\"%s\": ", key);   \
    sf_an_json_num(f, v);          \
  } while (0)

static double file_mean(const sf_analysis_data *d, int which) {
  double s = 0, w = 0;
  for (int k = 0; k < d->nfiles; k++) {
    const sf_analysis_file *fl = &d->files[k];
    const double v = which == 0 ? fl->d_s : which == 1 ? fl->q : which == 2 ? fl->R : fl->R_D;
    if (!isfinite(v)) continue;
    s += v * (double)fl->kept;
    w += (double)fl->kept;
  }
  return w > 0 ? s / w : NAN;
}

static double file_dl(const sf_analysis_data *d) {
  const sf_analysis_file *fl = &d->files[0];
  if (isfinite(fl->d1) && isfinite(fl->d2)) return fmax(fl->d1, fl->d2);
  return fl->d_s * (d->mode == SF_ANALYSIS_SIZE ? fl->R : 1.0);
}

/* fit.json's opening: mode, the worst status of the two fits and why, the species, the ratio,
 * diameters and q of the inputs, units and sign convention. */
static void json_head(FILE *f, const sf_analysis_data *d, const sf_analysis_linear *lin, const sf_analysis_quad *q) {
  const int size = d->mode == SF_ANALYSIS_SIZE;
  fprintf(f, "{\n  \"segflux_fit\": 1,\n  \"mode\": \"%s\",\n", size ? "size" : "density");
  {
    const sf_fit_state worst = q->check.state > lin->check.state ? q->check.state : lin->check.state;
    fprintf(f, "  \"status\": \"%s\", \"status_reason\": ", sf_fit_state_name(worst));
    char why[900];
    snprintf(why, sizeof why, "%s%s%s%s%s%s", q->check.state ? "quadratic: " : "", q->check.reason,
             q->check.state && lin->check.state ? "; " : "", lin->check.state ? "linear: " : "", lin->check.reason,
             worst ? "" : "every fit converged inside its bounds");
    sf_an_json_str(f, why);
    fputs(",\n", f);
  }
  fprintf(f, "  \"species\": {\"sinking\": \"%s\", \"rising\": \"%s\", \"sinking_symbol\": \"%s\", \"rising_symbol\": "
             "\"%s\", \"coefficient_subscripts\": \"s = sinking, l = rising (also in density mode)\"},\n",
          size ? "small" : "heavy", size ? "large" : "light", size ? "s" : "H", size ? "l" : "L");
  fputs("  ", f);
  JN("R", size ? file_mean(d, 2) : 1.0);
  fputs(", ", f);
  JN("R_D", size ? 1.0 : file_mean(d, 3));
  fputs(", ", f);
  JN("ratio", size ? file_mean(d, 2) : file_mean(d, 3));
  fputs(",\n  ", f);
  JN("d_s", file_mean(d, 0));
  fputs(", ", f);
  JN("d_l", file_dl(d));
  fputs(", ", f);
  JN("q", file_mean(d, 1));
  fputs(",\n  \"units\": \"w_p and Phi divided by d_s gammadot (dimensionless); S, d_s, d_l in m; q in m^2/s\",\n", f);
  fputs("  \"sign_convention\": \"measured w_p: rising species +, sinking -; fitted A, B are magnitudes: "
        "w_p,l = +d_s gammadot [A_l + B_l (1 - c_l)](1 - c_l), w_p,s = -d_s gammadot [A_s + B_s (1 - c_s)](1 - c_s)\",\n",
        f);
}

/* fit.json's "inputs": each CG table with its metadata and row counts. */
static void json_inputs(FILE *f, const sf_analysis_data *d) {
  fputs("  \"inputs\": [\n", f);
  for (int k = 0; k < d->nfiles; k++) {
    const sf_analysis_file *fl = &d->files[k];
    fputs("    {\"path\": ", f);
    sf_an_json_str(f, fl->path);
    fputs(", ", f);
    JN("c_inlet", fl->c_inlet);
    fputs(", ", f);
    JN("d_s", fl->d_s);
    fputs(", ", f);
    JN("R", fl->R);
    fputs(", ", f);
    JN("R_D", fl->R_D);
    fputs(", ", f);
    JN("q", fl->q);
    fprintf(f,
            ", \"frames\": %ld, \"rows\": %ld, \"flowing\": %ld, \"kept\": %ld, \"skipped_gammadot\": %ld, "
            "\"skipped_nan\": %ld, \"absent_sinking\": %ld, \"absent_rising\": %ld}%s\n",
            fl->frames, fl->rows, fl->flowing, fl->kept, fl->skipped_gammadot, fl->skipped_nan, fl->absent1,
            fl->absent2, k + 1 < d->nfiles ? "," : "");
  }
}

/* fit.json's "options", "figures" (the frames of the two figures) and "n_points". */
static void json_options(FILE *f, const sf_analysis_data *d, const sf_analysis_opts *o, const sf_an_frame *fw,
                         const sf_an_frame *fp) {
  size_t n1 = 0, n2 = 0;
  for (size_t i = 0; i < d->n; i++) {
    n1 += d->wt1[i] > 0 && isfinite(d->y1[i]);
    n2 += d->wt2[i] > 0 && isfinite(d->y2[i]);
  }
  fputs("  ],\n  \"options\": {", f);
  JN("gammadot_min", o->gammadot_min);
  fputs(", ", f);
  JN("gammadot_rel", o->gammadot_rel);
  fputs(", \"gammadot_choice\": \"" SF_ANALYSIS_GAMMADOT_CHOICE "\"", f);
  fprintf(f, ", \"weights\": \"%s\", ",
          o->weights == SF_ANALYSIS_W_UNIT ? "unit" : o->weights == SF_ANALYSIS_W_COUNT ? "count" : "samples");
  JN("bin_width", o->bin_width);
  fputs(", ", f);
  JN("bisquare_tune", o->tune);
  fputs(", ", f);
  JN("c_min", o->c_min);
  fprintf(f, ", \"skip_nan\": %s},\n", o->skip_nan ? "true" : "false");
  fprintf(f,
          "  \"figures\": {\"wp_points\": %ld, \"wp_outside\": %ld, \"wp_range\": [%.6g, %.6g], \"flux_points\": %ld, "
          "\"flux_outside\": %ld, \"flux_range\": [%.6g, %.6g]},\n",
          fw->npts, fw->out, fw->lo, fw->hi, fp->npts, fp->out, fp->lo, fp->hi);
  fprintf(f, "  \"n_points\": {\"sinking\": %zu, \"rising\": %zu, \"bins\": %zu},\n", n1, n2, d->n);
}

/* fit.json's "linear": the linear fit S' (Schlick et al. 2015) and its reference. */
static void json_linear(FILE *f, const sf_analysis_linear *lin, int size) {
  fprintf(f, "  \"linear\": {\"data\": \"%s\", \"n\": %zu, ", lin->all ? "all inputs" : "c_inlet = 0.5 inputs", lin->n);
  JN("S_prime", lin->S_prime);
  fputs(", ", f);
  JN("S_prime_se", lin->S_prime_se);
  fputs(", ", f);
  JN("S", lin->S);
  fputs(", ", f);
  JN("S_se", lin->S_se);
  fputs(", ", f);
  JN("S_ref", lin->S_ref);
  fputs(", ", f);
  JN("C", lin->C);
  fputs(", ", f);
  JN("C_ref", lin->C_ref);
  fputs(", ", f);
  JN("S_over_S_ref", lin->S / lin->S_ref);
  fputs(",\n    ", f);
  JN("S_prime_rising", lin->S_prime_rise);
  fputs(", ", f);
  JN("S_prime_rising_se", lin->S_prime_rise_se);
  fputs(", ", f);
  JN("S_prime_sinking", lin->S_prime_sink);
  fputs(", ", f);
  JN("S_prime_sinking_se", lin->S_prime_sink_se);
  fputs(", ", f);
  JN("sigma", lin->reg.sigma);
  fputs(", ", f);
  JN("rmse", lin->reg.rmse);
  fputs(", ", f);
  JN("ols_S_prime", lin->reg.ols_c[0]);
  fputs(",\n    ", f);
  sf_an_check_json(f, &lin->check);
  fprintf(f, ", \"S_ref_source\": \"%s\"},\n",
          size ? "S = 0.26 d_s ln R (Schlick et al. 2015)" : "S_D = 0.081 d ln R_D (Xiao et al. 2016, recalled)");
}

/* fit.json's "quadratic", its first part: coefficients, status, standard errors, flux peak. */
static void json_quadratic(FILE *f, const sf_analysis_quad *q, int size) {
  fputs("  \"quadratic\": {", f);
  JN("A_l", q->A_l);
  fputs(", ", f);
  JN("B_l", q->B_l);
  fputs(", ", f);
  JN("A_s", q->A_s);
  fputs(", ", f);
  JN("B_s", q->B_s);
  fputs(",\n    ", f);
  sf_an_check_json(f, &q->check);
  fputs(",\n    \"se\": {", f);
  JN("A_l", q->rise.se[0]);
  fputs(", ", f);
  JN("B_l", q->rise.se[1]);
  fputs(", ", f);
  JN("A_s", q->sink.se[0]);
  fputs(", ", f);
  JN("B_s", q->sink.se[1]);
  fputs(", ", f);
  JN("cs_peak", q->cs_peak_se);
  fputs(", ", f);
  JN("phi_max", q->phi_max_se);
  fputs(", ", f);
  JN("kappa", q->kappa_se);
  fputs("},\n    ", f);
  JN("cov_AB_l", q->rise.cov[0][1]);
  fputs(", ", f);
  JN("cov_AB_s", q->sink.cov[0][1]);
  fputs(",\n    ", f);
  JN("cs_peak", q->cs_peak);
  fputs(", ", f);
  if (!size) {
    JN("cH_peak", q->cs_peak);
    fputs(", ", f);
  }
  JN("phi_max", q->phi_max);
  fputs(", ", f);
  JN("phi_half", q->phi_half);
  fputs(", ", f);
  JN("beta", q->beta);
  fputs(", ", f);
  JN("kappa", q->kappa);
  fputs(",\n    ", f);
  JN("cs_peak_from_sinking", q->cs_peak_sink);
  fputs(", ", f);
  JN("phi_max_from_sinking", q->phi_max_sink);
}

/* fit.json's "quadratic", its second part: mass conservation, the sum of the fluxes, the joint
 * fit, the plain least-squares fits and both regressions, closing the object. */
static void json_quadratic_checks(FILE *f, const sf_analysis_quad *q) {
  fputs(",\n    \"mass_conservation\": {", f);
  JN("A_s_pred", q->A_s_pred);
  fputs(", ", f);
  JN("B_s_pred", q->B_s_pred);
  fputs(", ", f);
  JN("dA", q->dA);
  fputs(", ", f);
  JN("dB", q->dB);
  fputs(", ", f);
  JN("dA_se", q->dA_se);
  fputs(", ", f);
  JN("dB_se", q->dB_se);
  fputs(", ", f);
  JN("dA_sigma", q->dA / q->dA_se);
  fputs(", ", f);
  JN("dB_sigma", q->dB / q->dB_se);
  fputs("},\n    \"sum_flux\": {", f);
  JN("max_abs_binned", q->sum_max_abs);
  fputs(", ", f);
  JN("rms_binned", q->sum_rms);
  fputs(", ", f);
  JN("relative_to_phi_max", q->sum_max_abs / fabs(q->phi_max));
  fputs("},\n    \"joint\": {", f);
  JN("A_l", q->joint.c[0]);
  fputs(", ", f);
  JN("B_l", q->joint.c[1]);
  fputs(", ", f);
  JN("se_A_l", q->joint.se[0]);
  fputs(", ", f);
  JN("se_B_l", q->joint.se[1]);
  {
    double cp, pm;
    sf_analysis_flux_peak(q->joint.c[0], q->joint.c[1], &cp, &pm);
    fputs(", ", f);
    JN("cs_peak", cp);
    fputs(", ", f);
    JN("phi_max", pm);
  }
  fputs(", \"note\": \"both species in one fit with A_s = A_l + B_l, B_s = -B_l imposed\"},\n    \"ols\": {", f);
  JN("A_l", q->rise.ols_c[0]);
  fputs(", ", f);
  JN("B_l", q->rise.ols_c[1]);
  fputs(", ", f);
  JN("A_s", q->sink.ols_c[0]);
  fputs(", ", f);
  JN("B_s", q->sink.ols_c[1]);
  fputs("},\n", f);
  reg_json(f, "fit_rising", &q->rise, "A", "B");
  fputs(",\n", f);
  reg_json(f, "fit_sinking", &q->sink, "A", "B");
  fputs("\n  }\n}\n", f);
}

static sf_status write_json(const char *dir, const sf_analysis_data *d, const sf_analysis_opts *o,
                            const sf_analysis_linear *lin, const sf_analysis_quad *q, const sf_an_frame *fw,
                            const sf_an_frame *fp) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  SF_CHECK(sf_an_path(path, sizeof path, dir, "fit.json"));
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  const int size = d->mode == SF_ANALYSIS_SIZE;
  json_head(f, d, lin, q);
  json_inputs(f, d);
  json_options(f, d, o, fw, fp);
  json_linear(f, lin, size);
  json_quadratic(f, q, size);
  json_quadratic_checks(f, q);
  return sf_afile_commit(&af);
}

/* ---- tables ---- */

static sf_status write_points(const char *dir, const sf_analysis_data *d) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  SF_CHECK(sf_an_path(path, sizeof path, dir, "points.csv"));
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("file,group,c_inlet,x,z,gammadot,c1,c2,omc1,omc2,y1,y2,phi1,phi2,wt1,wt2\n", f);
  for (size_t i = 0; i < d->n; i++) {
    const double c1 = d->c1[i], c2 = 1.0 - c1;
    fprintf(f, "%d,%d,", d->file[i], d->group[i]);
    const double v[] = {d->files[d->file[i]].c_inlet,
                        d->x[i],
                        d->z[i],
                        d->gammadot[i],
                        c1,
                        c2,
                        1.0 - c1,
                        1.0 - c2,
                        d->y1[i],
                        d->y2[i],
                        c1 * d->y1[i],
                        c2 * d->y2[i],
                        d->wt1[i],
                        d->wt2[i]};
    for (size_t k = 0; k < sizeof v / sizeof v[0]; k++) {
      if (k) fputc(',', f);
      sf_an_csv_num(f, v[k]);
    }
    fputc('\n', f);
  }
  return sf_afile_commit(&af);
}

static sf_status write_binned(const char *dir, const sf_analysis_bins *b) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  SF_CHECK(sf_an_path(path, sizeof path, dir, "binned.csv"));
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("species,bin_lo,bin_hi,n,omc,c1,y,y_sem,phi,phi_sem\n", f);
  for (int k = 0; k < 2; k++)
    for (int j = 0; j < b->nb; j++) {
      if (b->n[k][j] == 0) continue;
      const double omc = b->omc[k][j];
      fprintf(f, "%d,%.6g,%.6g,%ld,", k + 1, j * b->width, fmin((j + 1) * b->width, 1.0), b->n[k][j]);
      const double v[] = {omc, k == 0 ? 1.0 - omc : omc, b->y[k][j], b->y_sem[k][j], b->phi[k][j], b->phi_sem[k][j]};
      for (size_t m = 0; m < sizeof v / sizeof v[0]; m++) {
        if (m) fputc(',', f);
        sf_an_csv_num(f, v[m]);
      }
      fputc('\n', f);
    }
  SF_CHECK(sf_afile_commit(&af));
  SF_CHECK(sf_an_path(path, sizeof path, dir, "binned_sum.csv"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  f = af.fp;
  fputs("bin_lo,bin_hi,n,c1,sum,sum_sem\n", f);
  for (int j = 0; j < b->nb; j++) {
    if (b->nsum[j] == 0) continue;
    fprintf(f, "%.6g,%.6g,%ld,", j * b->width, fmin((j + 1) * b->width, 1.0), b->nsum[j]);
    sf_an_csv_num(f, b->c1sum[j]);
    fputc(',', f);
    sf_an_csv_num(f, b->sum[j]);
    fputc(',', f);
    sf_an_csv_num(f, b->sum_sem[j]);
    fputc('\n', f);
  }
  return sf_afile_commit(&af);
}

/* Standard error of the fitted A x + B x^2 at x from the covariance of (A, B). */
static double band_se(const sf_analysis_reg *r, double x) {
  const double v = x * x * r->cov[0][0] + 2 * x * x * x * r->cov[0][1] + x * x * x * x * r->cov[1][1];
  return v > 0 ? sqrt(v) : 0.0;
}

static sf_status write_curves(const char *dir, const sf_analysis_linear *lin, const sf_analysis_quad *q) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  SF_CHECK(sf_an_path(path, sizeof path, dir, "curves.csv"));
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fputs("c1,omc1,omc2,y1_quad,y2_quad,y1_lin,y2_lin,phi1_quad,phi2_quad,phi_sum_quad,phi1_lin,phi2_lin,y1_mass,"
        "y1_joint,y2_joint,y1_lo,y1_hi,y2_lo,y2_hi,phi1_lo,phi1_hi,phi2_lo,phi2_hi\n",
        f);
  const double Aj = q->joint.c[0], Bj = q->joint.c[1];
  for (int k = 0; k <= 200; k++) {
    const double c1 = k / 200.0, x1 = 1.0 - c1, x2 = c1;
    const double y1 = -(q->A_s * x1 + q->B_s * x1 * x1), y2 = q->A_l * x2 + q->B_l * x2 * x2;
    const double y1l = -lin->S_prime * x1, y2l = lin->S_prime * x2;
    const double y1m = -(q->A_s_pred * x1 + q->B_s_pred * x1 * x1);
    const double y1j = -((Aj + Bj) * x1 - Bj * x1 * x1), y2j = Aj * x2 + Bj * x2 * x2;
    const double e1 = 1.96 * band_se(&q->sink, x1), e2 = 1.96 * band_se(&q->rise, x2);
    const double v[] = {c1,           x1,           x2,           y1,           y2,           y1l,
                        y2l,          c1 * y1,      x1 * y2,      c1 * y1 + x1 * y2, c1 * y1l, x1 * y2l,
                        y1m,          y1j,          y2j,          y1 - e1,      y1 + e1,      y2 - e2,
                        y2 + e2,      c1 * (y1 - e1), c1 * (y1 + e1), x1 * (y2 - e2), x1 * (y2 + e2)};
    for (size_t m = 0; m < sizeof v / sizeof v[0]; m++) {
      if (m) fputc(',', f);
      sf_an_csv_num(f, v[m]);
    }
    fputc('\n', f);
  }
  return sf_afile_commit(&af);
}

/* ---- figures ---- */

static const char *group_color(double cin, int g) {
  if (fabs(cin - 0.2) < 1e-6) return "#1f5fbf";
  if (fabs(cin - 0.5) < 1e-6) return "#d62728";
  if (fabs(cin - 0.8) < 1e-6) return "#8c8c8c";
  static const char *pal[] = {"#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#bcbd22"};
  return pal[g % 7];
}

static void cin_text(double cin, char *buf, size_t n) {
  if (isfinite(cin)) snprintf(buf, n, "%.3g", cin);
  else snprintf(buf, n, "unknown");
}

/* Frames of the two figures: w_p (flux = 0) or Phi (flux = 1) of every point of both species,
 * the quadratic curves and their bands. */
static sf_status frames(const sf_analysis_data *d, const sf_analysis_quad *q, int flux, sf_an_frame *fr) {
  double *v = malloc((2 * d->n + 1) * sizeof *v);
  if (!v) return SF_ERROR(SF_ENOMEM, "out of memory");
  size_t m = 0;
  for (size_t i = 0; i < d->n; i++) {
    const double c1 = d->c1[i];
    if (d->wt1[i] > 0) v[m++] = flux ? c1 * d->y1[i] : d->y1[i];
    if (d->wt2[i] > 0) v[m++] = flux ? (1 - c1) * d->y2[i] : d->y2[i];
  }
  sf_an_frame_points(fr, v, m);
  for (int k = 0; k <= 100; k++) {
    const double c = k / 100.0, x1 = 1 - c;
    const double e1 = 1.96 * band_se(&q->sink, x1), e2 = 1.96 * band_se(&q->rise, c);
    const double y1 = -(q->A_s * x1 + q->B_s * x1 * x1), y2 = q->A_l * c + q->B_l * c * c;
    const double f1 = flux ? c : 1.0, f2 = flux ? x1 : 1.0;
    sf_an_frame_include(fr, f1 * (y1 - e1));
    sf_an_frame_include(fr, f1 * (y1 + e1));
    sf_an_frame_include(fr, f2 * (y2 - e2));
    sf_an_frame_include(fr, f2 * (y2 + e2));
  }
  sf_an_frame_finish(fr, v, m);
  free(v);
  return SF_OK;
}

/* Fig. 3 (Fig. 9a): w_p against 1 - c_i, points by c_inlet group, binned means with standard
 * errors, the quadratic fits with their 95 % bands and the linear fit. */
static void plot_complement(FILE *f, const sf_analysis_data *d, const sf_analysis_linear *lin, const sf_an_frame *fr) {
  sf_an_labels L;
  sf_an_labels_get(d->mode, &L);
  const int size = d->mode == SF_ANALYSIS_SIZE;
  const double ratio = size ? d->files[0].R : d->files[0].R_D;
  char note[160];
  sf_an_frame_note(fr, note, sizeof note);
  fprintf(f, "# segflux fit: segregation velocity against 1 - c_i (the paper's Fig. %s); run 'gnuplot %s'\n",
          size ? "3" : "9a", "wp_vs_complement.gp");
  sf_an_gp_begin(f, "wp_vs_complement", 8.0, 6.0);
  fprintf(f,
          "  reset\n  set datafile separator ','\n  set xlabel '1 − c_i'\n  set ylabel 'w_{p,i} / (d_s γ̇)'\n"
          "  set xrange [0:1]\n  set yrange [%g:%g]\n  set key top left box opaque samplen 2 spacing 1.1 font ',12'\n"
          "  set xzeroaxis lt -1 lw 0.5\n  set style fill transparent solid 0.25 noborder\n"
          "  set title \"%s = %.3g: %s (o) and %s (x)\\n{/*0.7 %s}\"\n",
          fr->lo, fr->hi, L.ratio, ratio, L.n1, L.n2, note);
  fputs("  plot \\\n", f);
  for (int g = 0; g < d->ngroups; g++) {
    char ct[32];
    cin_text(d->group_cin[g], ct, sizeof ct);
    const char *col = group_color(d->group_cin[g], g);
    fprintf(f,
            "    'points.csv' skip 1 using ($2==%d ? $10 : 1/0):12 with points pt 2 ps 0.6 lc rgb '%s' title '%s = %s', "
            "\\\n"
            "    'points.csv' skip 1 using ($2==%d ? $9 : 1/0):11 with points pt 6 ps 0.6 lc rgb '%s' notitle, \\\n",
            g, col, L.cin, ct, g, col);
  }
  fprintf(f,
          "    'curves.csv' skip 1 using 3:18:19 with filledcurves lc rgb '#555555' title '95 %% band of the quadratic', "
          "\\\n"
          "    'curves.csv' skip 1 using 2:16:17 with filledcurves lc rgb '#555555' notitle, \\\n"
          "    'binned.csv' skip 1 using ($1==2 && $4>2 ? $5 : 1/0):7:8 with yerrorbars pt 2 ps 1.3 lw 1.5 lc rgb "
          "'black' title 'mean ± s.e. in bins of 1 − c_i', \\\n"
          "    'binned.csv' skip 1 using ($1==1 && $4>2 ? $5 : 1/0):7:8 with yerrorbars pt 6 ps 1.1 lw 1.5 lc rgb "
          "'black' notitle, \\\n"
          "    'curves.csv' skip 1 using 3:5 with lines lw 2.5 lc rgb 'black' title 'quadratic (all data)', \\\n"
          "    'curves.csv' skip 1 using 2:4 with lines lw 2.5 lc rgb 'black' notitle, \\\n"
          "    'curves.csv' skip 1 using 3:7 with lines lw 2.5 dt 2 lc rgb 'black' title 'linear (%s)', \\\n"
          "    'curves.csv' skip 1 using 2:6 with lines lw 2.5 dt 2 lc rgb 'black' notitle\n",
          lin->all ? "all data" : "c_{inlet} = 0.5");
  sf_an_gp_end(f);
}

/* Fig. 4 (Fig. 9b): (a) w_p and (b) Phi against c_1, with binned means, bands and the measured
 * sum of the fluxes. */
static void plot_flux(FILE *f, const sf_analysis_data *d, const sf_analysis_quad *q, const sf_an_frame *fw,
                      const sf_an_frame *fp) {
  sf_an_labels L;
  sf_an_labels_get(d->mode, &L);
  const int size = d->mode == SF_ANALYSIS_SIZE;
  const double ratio = size ? d->files[0].R : d->files[0].R_D;
  char nw[160], np[160];
  sf_an_frame_note(fw, nw, sizeof nw);
  sf_an_frame_note(fp, np, sizeof np);
  fprintf(f, "# segflux fit: segregation velocity and flux against %s (the paper's Fig. %s); run 'gnuplot %s'\n", L.c1,
          size ? "4" : "9b", "wp_flux_vs_c.gp");
  sf_an_gp_begin(f, "wp_flux_vs_c", 13.0, 5.5);
  fprintf(f,
          "  reset\n  set datafile separator ','\n  set multiplot layout 1,2\n  set xrange [0:1]\n  set xlabel '%s'\n"
          "  set xzeroaxis lt -1 lw 0.5\n  set key box opaque samplen 2 font ',12'\n"
          "  set style fill transparent solid 0.25 noborder\n",
          L.c1);
  fprintf(f,
          "  set title \"(a) %s = %.3g\\n{/*0.7 %s}\"\n  set ylabel 'w_{p,i} / (d_s γ̇)'\n  set yrange [%g:%g]\n"
          "  set key top right\n"
          "  plot 'points.csv' skip 1 using 7:12 with points pt 2 ps 0.6 lc rgb '#d62728' title '%s', \\\n"
          "    'points.csv' skip 1 using 7:11 with points pt 6 ps 0.6 lc rgb '#1f5fbf' title '%s', \\\n"
          "    'curves.csv' skip 1 using 1:18:19 with filledcurves lc rgb '#555555' title '95 %% band', \\\n"
          "    'curves.csv' skip 1 using 1:16:17 with filledcurves lc rgb '#555555' notitle, \\\n"
          "    'binned.csv' skip 1 using ($1==2 && $4>2 ? $6 : 1/0):7:8 with yerrorbars pt 2 ps 1.3 lw 1.5 lc rgb "
          "'black' title 'binned mean ± s.e.', \\\n"
          "    'binned.csv' skip 1 using ($1==1 && $4>2 ? $6 : 1/0):7:8 with yerrorbars pt 6 ps 1.1 lw 1.5 lc rgb "
          "'black' notitle, \\\n"
          "    'curves.csv' skip 1 using 1:5 with lines lw 2.5 lc rgb 'black' title 'quadratic fit', \\\n"
          "    'curves.csv' skip 1 using 1:4 with lines lw 2.5 lc rgb 'black' notitle\n",
          L.ratio, ratio, nw, fw->lo, fw->hi, L.n2, L.n1);
  fprintf(f,
          "  set title \"(b) flux, %s = %.3f, Φ_{max} = %.4f\\n{/*0.7 %s}\"\n  set ylabel 'Φ_i / (d_s γ̇)'\n"
          "  set yrange [%g:%g]\n  set arrow 1 from 0.5, graph 0 to 0.5, graph 1 nohead dt 3 lc rgb 'gray30'\n"
          "  set key top right\n"
          "  plot 'points.csv' skip 1 using 7:14 with points pt 2 ps 0.6 lc rgb '#d62728' title '%s', \\\n"
          "    'points.csv' skip 1 using 7:13 with points pt 6 ps 0.6 lc rgb '#1f5fbf' title '%s', \\\n"
          "    'curves.csv' skip 1 using 1:22:23 with filledcurves lc rgb '#555555' notitle, \\\n"
          "    'curves.csv' skip 1 using 1:20:21 with filledcurves lc rgb '#555555' notitle, \\\n"
          "    'binned.csv' skip 1 using ($1==2 && $4>2 ? $6 : 1/0):9:10 with yerrorbars pt 2 ps 1.3 lw 1.5 lc rgb "
          "'black' notitle, \\\n"
          "    'binned.csv' skip 1 using ($1==1 && $4>2 ? $6 : 1/0):9:10 with yerrorbars pt 6 ps 1.1 lw 1.5 lc rgb "
          "'black' notitle, \\\n"
          "    'curves.csv' skip 1 using 1:9 with lines lw 2.5 lc rgb 'black' title 'from the w_p fits', \\\n"
          "    'curves.csv' skip 1 using 1:8 with lines lw 2.5 lc rgb 'black' notitle, \\\n"
          "    'binned_sum.csv' skip 1 using 4:5 with linespoints lw 2 dt 2 pt 7 ps 0.6 lc rgb 'black' title 'measured "
          "Σ_i Φ_i'\n"
          "  unset arrow 1\n  unset multiplot\n",
          L.c1_peak, q->cs_peak, q->phi_max, np, fp->lo, fp->hi, L.n2, L.n1);
  sf_an_gp_end(f);
}

static sf_status write_plots(const char *dir, const sf_analysis_data *d, const sf_analysis_linear *lin,
                             const sf_analysis_quad *q, const sf_an_frame *fw, const sf_an_frame *fp, int run) {
  char path[SF_ANALYSIS_PATH_LEN + 64];
  sf_afile af;
  SF_CHECK(sf_an_path(path, sizeof path, dir, "wp_vs_complement.gp"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  plot_complement(af.fp, d, lin, fw);
  SF_CHECK(sf_afile_commit(&af));
  SF_CHECK(sf_an_path(path, sizeof path, dir, "wp_flux_vs_c.gp"));
  SF_CHECK(sf_afile_open(&af, path, "w"));
  plot_flux(af.fp, d, q, fw, fp);
  SF_CHECK(sf_afile_commit(&af));
  if (run) {
    int ran;
    SF_CHECK(sf_analysis_gnuplot(dir, "wp_vs_complement.gp", &ran));
    SF_CHECK(sf_analysis_gnuplot(dir, "wp_flux_vs_c.gp", &ran));
  }
  return SF_OK;
}

sf_status sf_analysis_write_fit(const char *dir, const sf_analysis_data *d, const sf_analysis_opts *o,
                                const sf_analysis_bins *b, const sf_analysis_linear *lin, const sf_analysis_quad *q,
                                int plot) {
  if (d->nfiles == 0) return SF_ERROR(SF_EINVAL, "no inputs to write");
  SF_CHECK(sf_mkdir_p(dir));
  sf_an_frame fw, fp;
  SF_CHECK(frames(d, q, 0, &fw));
  SF_CHECK(frames(d, q, 1, &fp));
  SF_CHECK(write_json(dir, d, o, lin, q, &fw, &fp));
  SF_CHECK(write_points(dir, d));
  SF_CHECK(write_binned(dir, b));
  SF_CHECK(write_curves(dir, lin, q));
  SF_CHECK(write_plots(dir, d, lin, q, &fw, &fp, plot));
  return SF_OK;
}

/* Recovery of known segregation-velocity coefficients from synthetic coarse-graining tables
 * (an_synth.h: the paper's A_l = 0.29, B_l = -0.22 at R = 2.2, three inlet concentrations,
 * 600 flowing bins each, noise sigma = 0.02 on the relative velocity, 5 % one-sided gross
 * outliers), and the outputs built on them: fit.json (read back by the continuum solver's reader
 * and by the aggregate's), the aggregate over two ratios, density mode, weights by count.
 *
 * Tolerances: the standard errors of A and B are about 0.003 and 0.006 here; the recovered
 * coefficients must lie within 0.02 (A) and 0.04 (B) of the truth, about 6 se, which a correct
 * estimator misses with negligible probability and a biased one (OLS with these outliers,
 * errors of 0.05 and more) fails. c_s,peak within 0.02 of 0.376. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "an_synth.h"
#include "segflux/analysis.h"
#include "segflux/json.h"
#include "segflux/continuum.h"
#include "sf_test.h"

static char tmpdir[256];

static void path_in(char *buf, size_t n, const char *name) { snprintf(buf, n, "%s/%s", tmpdir, name); }

static synth base(double cin, unsigned long seed) {
  synth s = {.mode = "size", .R = 2.2, .R_D = 1, .d_s = 0.002, .c_inlet = cin, .q = 0.004, .A = 0.29, .B = -0.22,
             .sigma = 0.02, .outliers = 0.05, .nbins = 600, .seed = seed};
  return s;
}

static sf_analysis_data *read_three(const char *prefix, synth s0, const sf_analysis_opts *o) {
  sf_analysis_data *d = NULL;
  SF_TEST_REQUIRE(sf_analysis_data_create(&d) == SF_OK, "create");
  const double cin[3] = {0.2, 0.5, 0.8};
  for (int k = 0; k < 3; k++) {
    synth s = s0;
    s.c_inlet = cin[k];
    s.seed = s0.seed + (unsigned long)k;
    char p[512], name[64];
    snprintf(name, sizeof name, "%s_%d.csv", prefix, k);
    path_in(p, sizeof p, name);
    SF_TEST_REQUIRE(synth_write(p, &s, NULL), "write %s", p);
    const sf_status st = sf_analysis_read_cg(d, p, o);
    SF_TEST_REQUIRE(st == SF_OK, "read %s: %s", p, sf_error_message());
  }
  return d;
}

static void test_quadratic(void) {
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  sf_analysis_data *d = read_three("size", base(0.5, 11), &o);
  sf_test(d->nfiles == 3 && d->ngroups == 3, "three inputs, three c_inlet groups", "%d files, %d groups", d->nfiles,
          d->ngroups);
  const sf_analysis_file *f0 = &d->files[0];
  sf_test(f0->rows == 660 && f0->flowing == 600, "rows and flowing bins counted", "rows %ld flowing %ld", f0->rows,
          f0->flowing);
  sf_test(f0->skipped_gammadot > 0 && f0->kept == f0->flowing - f0->skipped_gammadot, "gammadot threshold applied",
          "skipped %ld kept %ld", f0->skipped_gammadot, f0->kept);
  sf_test(f0->absent1 > 0, "bins without the sinking species kept for the rising one", "absent1 %ld", f0->absent1);

  sf_analysis_bins b;
  SF_TEST_REQUIRE(sf_analysis_bins_compute(d, 0.02, &b) == SF_OK, "bins: %s", sf_error_message());
  sf_test(b.nb == 50, "50 bins of width 0.02", "nb %d", b.nb);
  sf_analysis_quad q;
  SF_TEST_REQUIRE(sf_analysis_fit_quadratic(d, &o, &b, &q) == SF_OK, "quadratic: %s", sf_error_message());
  const double A = 0.29, B = -0.22, As = A + B, Bs = -B;
  sf_test_note("truth     A_l = %.4f B_l = %.4f A_s = %.4f B_s = %.4f", A, B, As, Bs);
  sf_test_note("bisquare  A_l = %.4f+-%.4f B_l = %.4f+-%.4f A_s = %.4f+-%.4f B_s = %.4f+-%.4f", q.A_l, q.rise.se[0],
               q.B_l, q.rise.se[1], q.A_s, q.sink.se[0], q.B_s, q.sink.se[1]);
  sf_test_note("OLS       A_l = %.4f B_l = %.4f A_s = %.4f B_s = %.4f", q.rise.ols_c[0], q.rise.ols_c[1],
               q.sink.ols_c[0], q.sink.ols_c[1]);
  sf_test_abs(q.A_l, A, 0.02, "robust A_l recovered within 0.02");
  sf_test_abs(q.B_l, B, 0.04, "robust B_l recovered within 0.04");
  sf_test_abs(q.A_s, As, 0.02, "robust A_s recovered within 0.02");
  sf_test_abs(q.B_s, Bs, 0.04, "robust B_s recovered within 0.04");
  const double er_l = fabs(q.A_l - A) + fabs(q.B_l - B), eo_l = fabs(q.rise.ols_c[0] - A) + fabs(q.rise.ols_c[1] - B);
  const double er_s = fabs(q.A_s - As) + fabs(q.B_s - Bs), eo_s = fabs(q.sink.ols_c[0] - As) + fabs(q.sink.ols_c[1] - Bs);
  sf_test_note("|dA| + |dB|: rising robust %.4f OLS %.4f; sinking robust %.4f OLS %.4f", er_l, eo_l, er_s, eo_s);
  sf_test(er_l < 0.5 * eo_l, "robust beats OLS (rising): error below half the OLS error", "robust %g OLS %g", er_l,
          eo_l);
  sf_test(er_s < 0.5 * eo_s, "robust beats OLS (sinking): error below half the OLS error", "robust %g OLS %g", er_s,
          eo_s);
  sf_test(q.rise.downweighted > 0.03 * (double)q.rise.n, "bisquare down-weights the outliers", "%ld of %zu",
          q.rise.downweighted, q.rise.n);
  sf_test(q.rise.se[0] > 0 && q.rise.se[0] < 0.01 && q.rise.se[1] > 0 && q.rise.se[1] < 0.02,
          "standard errors from the robust covariance are small and positive", "se %g %g", q.rise.se[0], q.rise.se[1]);
  /* the truth is inside a few standard errors (the se are honest) */
  sf_test(fabs(q.A_l - A) < 5 * q.rise.se[0] && fabs(q.B_l - B) < 5 * q.rise.se[1], "truth within 5 se (rising)",
          "dA/se %g dB/se %g", (q.A_l - A) / q.rise.se[0], (q.B_l - B) / q.rise.se[1]);
  /* mass conservation */
  sf_test(fabs(q.dA) < 0.03 && fabs(q.dB) < 0.05, "mass conservation A_s = A_l + B_l, B_s = -B_l holds", "dA %g dB %g",
          q.dA, q.dB);
  sf_test_abs(q.joint.c[0], A, 0.015, "joint (constrained) fit recovers A_l");
  sf_test_abs(q.joint.c[1], B, 0.03, "joint (constrained) fit recovers B_l");
  double cpt, pmt;
  sf_analysis_flux_peak(A, B, &cpt, &pmt);
  sf_test_abs(q.cs_peak, cpt, 0.02, "c_s,peak recovered within 0.02");
  sf_test_rel(q.phi_max, pmt, 0.05, "Phi_max recovered within 5 %");
  sf_test(q.cs_peak_se > 0 && q.cs_peak_se < 0.02, "c_s,peak standard error by the delta method", "%g", q.cs_peak_se);
  sf_test_abs(q.beta, q.A_l, 0, "Gajjar-Gray beta/(d_s gammadot) = A_l");
  sf_test_abs(q.kappa, -q.B_l / q.A_l, 1e-15, "Gajjar-Gray kappa = -B_l/A_l");
  sf_test_abs(q.cs_peak_sink, q.cs_peak, 0.03, "c_s,peak from the sinking species agrees");
  sf_test(q.sum_max_abs < 1e-6, "measured sum of fluxes vanishes in every bin (c1 wp1 + c2 wp2 = 0)", "max %g",
          q.sum_max_abs);
  /* binned means follow the truth (data without outliers: plain means are not robust) */
  {
    synth sc = base(0.5, 21);
    sc.outliers = 0.0;
    sf_analysis_data *dcl = read_three("clean", sc, &o);
    sf_analysis_bins bc;
    SF_TEST_REQUIRE(sf_analysis_bins_compute(dcl, 0.02, &bc) == SF_OK, "bins clean");
    int nbad = 0, nchk = 0;
    for (int k = 0; k < 2; k++)
      for (int j = 0; j < bc.nb; j++) {
        if (bc.n[k][j] < 10) continue;
        const double x = bc.omc[k][j];
        const double want = k == 1 ? A * x + B * x * x : -(As * x + Bs * x * x);
        nchk++;
        if (fabs(bc.y[k][j] - want) > 4 * bc.y_sem[k][j] + 0.004) nbad++; /* 4 standard errors of the mean */
      }
    sf_test(nchk > 60 && nbad == 0, "binned means follow the quadratic truth within 4 standard errors",
            "%d of %d bins off", nbad, nchk);
    sf_analysis_bins_free(&bc);
    sf_analysis_data_destroy(&dcl);
  }

  /* linear fit: default only c_inlet = 0.5 */
  sf_analysis_linear lin, lin_all;
  SF_TEST_REQUIRE(sf_analysis_fit_linear(d, &o, &lin) == SF_OK, "linear: %s", sf_error_message());
  size_t n05 = 0;
  for (size_t i = 0; i < d->n; i++)
    if (d->file[i] == 1) n05 += (d->wt1[i] > 0) + (d->wt2[i] > 0);
  sf_test(lin.all == 0 && lin.n == n05, "linear fit uses the c_inlet = 0.5 input only", "n %zu expected %zu", lin.n,
          n05);
  /* least-squares S' of the noise-free truth on c in [0.25, 0.75], both species: about 0.19 */
  sf_test(lin.S_prime > 0.15 && lin.S_prime < 0.25, "linear S' plausible for A = 0.29, B = -0.22", "S' %g",
          lin.S_prime);
  sf_test_rel(lin.S, lin.S_prime * 0.002, 1e-12, "S = S' d_s");
  sf_test_rel(lin.S_ref, 0.26 * 0.002 * log(2.2), 1e-9, "S_ref = 0.26 d_s ln R");
  sf_analysis_opts oa = o;
  oa.linear_all = 1;
  SF_TEST_REQUIRE(sf_analysis_fit_linear(d, &oa, &lin_all) == SF_OK, "linear all: %s", sf_error_message());
  sf_test(lin_all.all == 1 && lin_all.n > 2 * lin.n, "--linear-all uses every input", "n %zu", lin_all.n);

  /* outputs: fit.json read back by the continuum solver and by the JSON reader */
  char dir[512], p[600];
  path_in(dir, sizeof dir, "fit_R2.2");
  const sf_status ws = sf_analysis_write_fit(dir, d, &o, &b, &lin, &q, 0);
  SF_TEST_REQUIRE(ws == SF_OK, "write_fit: %s", sf_error_message());
  snprintf(p, sizeof p, "%s/fit.json", dir);
  double Al = NAN, Bl = NAN;
  const sf_status ls = sf_ads_fit_load(p, &Al, &Bl);
  sf_test(ls == SF_OK && fabs(Al - q.A_l) < 1e-9 && fabs(Bl - q.B_l) < 1e-9,
          "continuum reader (sf_ads_fit_load) reads quadratic.A_l, B_l from fit.json", "%s: %g %g",
          ls == SF_OK ? "ok" : sf_error_message(), Al, Bl);
  sf_error_clear();
  sf_json *j = NULL;
  SF_TEST_REQUIRE(sf_json_load(p, &j) == SF_OK, "json: %s", sf_error_message());
  double v;
  const char *s = NULL;
  sf_test(sf_json_number(j, "R", &v) && fabs(v - 2.2) < 1e-9, "fit.json R", "%g", v);
  sf_test(sf_json_string(j, "mode", &s) && !strcmp(s, "size"), "fit.json mode", "%s", s ? s : "?");
  const char *keys[] = {"linear.S_prime", "linear.S", "linear.S_ref", "quadratic.A_s", "quadratic.B_s",
                        "quadratic.se.A_l", "quadratic.se.B_l", "quadratic.se.A_s", "quadratic.se.B_s",
                        "quadratic.cs_peak", "quadratic.phi_max", "quadratic.beta", "quadratic.kappa",
                        "quadratic.mass_conservation.dA", "quadratic.sum_flux.max_abs_binned", "inputs[2].c_inlet"};
  int nmiss = 0;
  for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++)
    if (!sf_json_number(j, keys[k], &v) || !isfinite(v)) {
      nmiss++;
      sf_test_note("missing or null: %s", keys[k]);
    }
  sf_test(nmiss == 0, "fit.json has every documented key", "%d missing", nmiss);
  sf_json_destroy(&j);
  const char *tables[] = {"points.csv", "binned.csv", "binned_sum.csv", "curves.csv", "wp_vs_complement.gp",
                          "wp_flux_vs_c.gp"};
  int nt = 0;
  for (size_t k = 0; k < sizeof tables / sizeof tables[0]; k++) {
    snprintf(p, sizeof p, "%s/%s", dir, tables[k]);
    nt += access(p, R_OK) == 0;
  }
  sf_test(nt == 6, "tables and gnuplot scripts written", "%d of 6", nt);

  /* weights by count: still recovers */
  sf_analysis_opts oc = o;
  oc.weights = SF_ANALYSIS_W_COUNT;
  sf_analysis_data *dc = read_three("size", base(0.5, 11), &oc);
  sf_analysis_quad qc;
  SF_TEST_REQUIRE(sf_analysis_fit_quadratic(dc, &oc, NULL, &qc) == SF_OK, "count: %s", sf_error_message());
  sf_test(fabs(qc.A_l - A) < 0.03 && fabs(qc.B_l - B) < 0.06, "weights by particle count also recover A_l, B_l",
          "%g %g", qc.A_l, qc.B_l);
  sf_analysis_data_destroy(&dc);

  /* --c-min: a species below the threshold is treated as absent in that bin */
  {
    sf_analysis_opts om = o;
    om.c_min = 0.1;
    sf_analysis_data *dm = read_three("size", base(0.5, 11), &om);
    long lowc = 0;
    for (size_t i = 0; i < d->n; i++) lowc += d->file[i] == 0 && d->c1[i] > 0 && d->c1[i] <= 0.1;
    sf_test(dm->n == d->n && dm->files[0].absent1 == d->files[0].absent1 + lowc,
            "--c-min 0.1 drops the sinking species where c_s <= 0.1, keeps the bins", "absent %ld vs %ld + %ld",
            dm->files[0].absent1, d->files[0].absent1, lowc);
    sf_analysis_data_destroy(&dm);
  }

  /* a second ratio and the aggregate */
  synth s16 = base(0.5, 40);
  s16.R = 1.6;
  s16.A = 0.15;
  s16.B = -0.08;
  sf_analysis_data *d16 = read_three("size16", s16, &o);
  sf_analysis_bins b16;
  sf_analysis_linear l16;
  sf_analysis_quad q16;
  SF_TEST_REQUIRE(sf_analysis_bins_compute(d16, 0.02, &b16) == SF_OK, "bins16");
  SF_TEST_REQUIRE(sf_analysis_fit_linear(d16, &o, &l16) == SF_OK, "lin16");
  SF_TEST_REQUIRE(sf_analysis_fit_quadratic(d16, &o, &b16, &q16) == SF_OK, "quad16");
  char dir16[512], agg[512];
  path_in(dir16, sizeof dir16, "fit_R1.6");
  path_in(agg, sizeof agg, "agg");
  SF_TEST_REQUIRE(sf_analysis_write_fit(dir16, d16, &o, &b16, &l16, &q16, 0) == SF_OK, "write16");
  const char *dirs[2] = {dir, dir16};
  const sf_status as = sf_analysis_aggregate(agg, dirs, 2, 0);
  sf_test(as == SF_OK, "aggregate of two fit directories", "%s", sf_error_message());
  snprintf(p, sizeof p, "%s/aggregate.json", agg);
  if (as == SF_OK && sf_json_load(p, &j) == SF_OK) {
    double r0 = NAN, r1 = NAN, a0 = NAN, c1 = NAN;
    sf_json_number(j, "entries[0].ratio", &r0);
    sf_json_number(j, "entries[1].ratio", &r1);
    sf_json_number(j, "entries[0].A_l", &a0);
    sf_json_number(j, "entries[1].cs_peak", &c1);
    sf_test(fabs(r0 - 1.6) < 1e-9 && fabs(r1 - 2.2) < 1e-9, "aggregate sorted by R", "%g %g", r0, r1);
    sf_test(fabs(a0 - q16.A_l) < 1e-9 && fabs(c1 - q.cs_peak) < 1e-9, "aggregate carries A_l and c_s,peak", "%g %g", a0,
            c1);
    sf_json_destroy(&j);
  }
  sf_test_abs(q16.A_l, 0.15, 0.02, "R = 1.6: A_l recovered");
  sf_test_abs(q16.B_l, -0.08, 0.04, "R = 1.6: B_l recovered");
  /* fit refuses mixed ratios only at the command level; subsets split them */
  sf_analysis_bins_free(&b16);
  sf_analysis_data_destroy(&d16);
  sf_analysis_bins_free(&b);
  sf_analysis_data_destroy(&d);
}

static void test_density(void) {
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  synth s = base(0.5, 77);
  s.mode = "density";
  s.R_D = 6;
  s.d_s = 0.003;
  s.A = 0.12;
  s.B = -0.07;
  sf_analysis_data *d = read_three("dens", s, &o);
  sf_test(d->mode == SF_ANALYSIS_DENSITY && fabs(d->ratio[0] - 6) < 1e-12, "density mode and R_D read", "mode %d R_D %g",
          d->mode, d->ratio[0]);
  sf_analysis_bins b;
  sf_analysis_linear lin;
  sf_analysis_quad q;
  SF_TEST_REQUIRE(sf_analysis_bins_compute(d, 0.02, &b) == SF_OK, "bins");
  SF_TEST_REQUIRE(sf_analysis_fit_linear(d, &o, &lin) == SF_OK, "lin: %s", sf_error_message());
  SF_TEST_REQUIRE(sf_analysis_fit_quadratic(d, &o, &b, &q) == SF_OK, "quad: %s", sf_error_message());
  sf_test_note("density R_D = 6: A_L = %.4f B_L = %.4f A_H = %.4f B_H = %.4f c_H,peak = %.4f", q.A_l, q.B_l, q.A_s,
               q.B_s, q.cs_peak);
  sf_test_abs(q.A_l, 0.12, 0.02, "density: A_L recovered");
  sf_test_abs(q.B_l, -0.07, 0.04, "density: B_L recovered");
  sf_test_abs(q.A_s, 0.05, 0.02, "density: A_H = A_L + B_L recovered");
  sf_test_rel(lin.S_ref, 0.081 * 0.003 * log(6.0), 1e-9, "density: S_ref = 0.081 d ln R_D");
  char dir[512], p[600];
  path_in(dir, sizeof dir, "fit_dens");
  SF_TEST_REQUIRE(sf_analysis_write_fit(dir, d, &o, &b, &lin, &q, 0) == SF_OK, "write: %s", sf_error_message());
  snprintf(p, sizeof p, "%s/fit.json", dir);
  sf_json *j = NULL;
  SF_TEST_REQUIRE(sf_json_load(p, &j) == SF_OK, "json");
  double v = NAN, ch = NAN;
  const char *m = NULL;
  sf_json_number(j, "R_D", &v);
  sf_json_number(j, "quadratic.cH_peak", &ch);
  sf_json_string(j, "mode", &m);
  sf_test(fabs(v - 6) < 1e-9 && m && !strcmp(m, "density") && fabs(ch - q.cs_peak) < 1e-9,
          "density fit.json: mode, R_D, cH_peak", "%g %s %g", v, m ? m : "?", ch);
  sf_json_destroy(&j);
  sf_analysis_bins_free(&b);
  sf_analysis_data_destroy(&d);
}

int main(void) {
  snprintf(tmpdir, sizeof tmpdir, "/tmp/segflux_an_fit_XXXXXX");
  SF_TEST_REQUIRE(mkdtemp(tmpdir) != NULL, "mkdtemp");
  test_quadratic();
  test_density();
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", tmpdir);
  return sf_test_summary();
}

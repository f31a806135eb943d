/* The Savage-Lun model and the flux peak: identities and analytic values.
 *
 *  - eqs. (1)-(3) as printed in the paper (written here directly in eta, independently of the
 *    library's c_l-multiplied form) agree with sf_sl_eval to 1e-12;
 *  - the bracketed factors of eq. (1) equal -(1 - c_s) and (1 - c_l) (eta r^3 = c_s/c_l);
 *  - Phi_s + Phi_l = 0; f = 0 at R = 1; c_s = 1 (eta = inf) is the limit of c_s -> 1;
 *  - E_m = 2/sqrt(3) - 1;
 *  - the quadratic flux c (1 - c)(A + B c) with A = 0.29, B = -0.22 peaks at c_s = 0.376 (the
 *    paper, section II.B), B = 0 at 0.5, and the closed form agrees with a fine grid search;
 *  - the Savage-Lun peak search agrees with a grid search; the parameter-box scan brackets the
 *    paper's fitted set; out-of-bounds parameters are refused with a clear message;
 *  - the bounded fit recovers the parameters of synthetic data made from the model itself. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/analysis.h"
#include "sf_test.h"

/* eqs. (1)-(3) exactly as printed, in eta and r = 1/R */
static void sl_eta(const sf_sl_params *p, double cs, double R, double *wps, double *wpl, double *fs, double *fl) {
  const double r = 1.0 / R, cl = 1.0 - cs, eta = cs / cl * R * R * R, Em = 2.0 / sqrt(3.0) - 1.0;
  const double G = 4 * p->klt * p->klt * p->MN * (1 + eta * r) /
                   (3.14159265358979323846 * (1 + eta) * ((1 + eta) * (1 + eta * r * r) / ((1 + eta * r) * (1 + eta * r)) +
                                        p->Ebar * p->Ebar / p->kav * p->MN));
  const double as = (1 + eta) * r / (1 + eta * r), al = (1 + eta) / (1 + eta * r);
  const double ws = G * (p->Ebar - Em + 1 + as) * exp(-(as - Em) / (p->Ebar - Em));
  const double wl = G * (p->Ebar - Em + 1 + al) * exp(-(al - Em) / (p->Ebar - Em));
  *fs = -1.0 / (1 + eta * r * r * r);
  *fl = eta * r * r * r / (1 + eta * r * r * r);
  /* d_l gammadot / (d_s gammadot) = R */
  *wps = R * *fs * (ws - wl);
  *wpl = R * *fl * (ws - wl);
}

static void test_identities(void) {
  sf_sl_params p;
  sf_sl_params_paper(&p);
  /* the constant is the correctly rounded value; 2.0/sqrt(3.0) - 1.0 loses the last bits */
  sf_test_abs(SF_SL_EM, 2.0 / sqrt(3.0) - 1.0, 1e-15, "E_m = 2/sqrt(3) - 1");
  double maxd = 0, maxfac = 0, maxsum = 0, maxbr = 0;
  int fpos = 1;
  const double Rs[] = {1.1, 1.6, 2.2, 3.0, 5.0};
  for (size_t i = 0; i < sizeof Rs / sizeof Rs[0]; i++)
    for (int k = 1; k < 100; k++) {
      const double cs = k / 100.0, R = Rs[i];
      sf_sl_point pt;
      sf_sl_eval(&p, cs, R, &pt);
      double ws, wl, fs, fl;
      sl_eta(&p, cs, R, &ws, &wl, &fs, &fl);
      maxd = fmax(maxd, fmax(fabs(pt.wp_s - ws), fabs(pt.wp_l - wl)) / fmax(1e-3, fabs(wl)));
      maxbr = fmax(maxbr, fmax(fabs(fs + (1 - cs)), fabs(fl - cs))); /* 1 - c_l = c_s */
      maxfac = fmax(maxfac, fmax(fabs(pt.fac_s + (1 - cs)), fabs(pt.fac_l - cs)));
      maxsum = fmax(maxsum, fabs(pt.phi_s + pt.phi_l));
      fpos &= pt.f > 0;
    }
  sf_test(maxd < 1e-12, "sf_sl_eval equals eqs. (1)-(3) written in eta", "max rel diff %g", maxd);
  sf_test(maxbr < 1e-14, "bracketed factors of eq. (1) equal -(1 - c_s) and 1 - c_l (eta form)", "max %g", maxbr);
  sf_test(maxfac < 1e-14, "library factors fac_s, fac_l equal -(1 - c_s), 1 - c_l", "max %g", maxfac);
  sf_test(maxsum < 1e-15, "Phi_s + Phi_l = 0", "max %g", maxsum);
  sf_test(fpos, "w*_s > w*_l for R > 1 (small particles percolate down)", "f <= 0 somewhere");
  sf_sl_point a, b, one;
  sf_sl_eval(&p, 0.4, 1.0, &a);
  sf_test(fabs(a.f) < 1e-15 && fabs(a.wp_l) < 1e-15, "no segregation at R = 1", "f %g", a.f);
  sf_sl_eval(&p, 1.0 - 1e-9, 2.2, &b);
  sf_sl_eval(&p, 1.0, 2.2, &one);
  sf_test(isinf(one.eta) && isfinite(one.wp_l) && fabs(one.wp_l - b.wp_l) < 1e-7 && one.wp_s == 0.0,
          "c_s = 1 (eta = inf) is finite and the limit of c_s -> 1", "wp_l %g vs %g", one.wp_l, b.wp_l);
  sf_sl_eval(&p, 0.0, 2.2, &a);
  sf_test(a.eta == 0.0 && isfinite(a.wp_s) && a.wp_l == 0.0, "c_s = 0 (eta = 0) is finite", "wp_s %g", a.wp_s);
  sf_sl_params q = p;
  q.scale_ds = 1;
  sf_sl_eval(&q, 0.3, 2.2, &b);
  sf_sl_eval(&p, 0.3, 2.2, &a);
  sf_test_rel(a.wp_l, 2.2 * b.wp_l, 1e-14, "d_l scaling (eq. 1 as printed) is R times the d_s scaling");
}

static void test_quadratic_peak(void) {
  double c, ph;
  sf_analysis_flux_peak(0.29, -0.22, &c, &ph);
  sf_test_note("A = 0.29, B = -0.22: c_s,peak = %.6f, Phi_max = %.6f", c, ph);
  sf_test_abs(c, 0.376, 5e-4, "A = 0.29, B = -0.22 gives c_s,peak = 0.376 (the paper)");
  /* root of 0.66 c^2 - 1.02 c + 0.29 = 0 */
  sf_test_abs(c, (1.02 - sqrt(1.02 * 1.02 - 4 * 0.66 * 0.29)) / (2 * 0.66), 1e-12, "closed form: root of Phi'(c)");
  double gc = 0, gp = -1;
  for (int k = 0; k <= 1000000; k++) {
    const double x = k / 1e6, v = x * (1 - x) * (0.29 - 0.22 * x);
    if (v > gp) {
      gp = v;
      gc = x;
    }
  }
  sf_test_abs(c, gc, 2e-6, "closed form agrees with a grid search");
  sf_test_abs(ph, gp, 1e-12, "Phi_max agrees with a grid search");
  sf_analysis_flux_peak(0.2, 0.0, &c, &ph);
  sf_test_abs(c, 0.5, 1e-15, "B = 0 (linear w_p): symmetric flux, c_peak = 0.5");
  sf_test_abs(ph, 0.05, 1e-15, "B = 0: Phi_max = A/4");
  sf_analysis_flux_peak(0.1, 0.3, &c, &ph);
  sf_test(c > 0.5 && c < 1, "B > 0 moves the peak above 0.5", "c %g", c);
  sf_analysis_flux_peak(0.0, 0.0, &c, &ph);
  sf_test(c == 0.5 && ph == 0.0, "A = B = 0: no flux", "c %g phi %g", c, ph);
}

static void test_sl_peak_and_box(void) {
  sf_sl_params p;
  sf_sl_params_paper(&p);
  double c, ph;
  SF_TEST_REQUIRE(sf_sl_peak(&p, 2.2, &c, &ph) == SF_OK, "peak");
  double gc = 0, gp = -1;
  for (int k = 0; k <= 200000; k++) {
    sf_sl_point pt;
    sf_sl_eval(&p, k / 2e5, 2.2, &pt);
    if (pt.phi_l > gp) {
      gp = pt.phi_l;
      gc = k / 2e5;
    }
  }
  sf_test_note("Savage-Lun, paper parameters, R = 2.2: c_s,peak = %.4f, Phi_max = %.5f", c, ph);
  sf_test_abs(c, gc, 2e-5, "Savage-Lun peak agrees with a grid search");
  sf_test(c < 0.5, "Savage-Lun flux peaks below c_s = 0.5 (the paper's asymmetry)", "c %g", c);
  SF_TEST_REQUIRE(sf_sl_peak(&p, 1.0, &c, &ph) == SF_OK, "peak R=1");
  sf_test(isnan(c) && ph == 0.0, "R = 1: no peak", "c %g phi %g", c, ph);
  sf_sl_box box;
  SF_TEST_REQUIRE(sf_sl_box_scan(&p, 2.2, 8, 7, 5, &box) == SF_OK, "box");
  sf_sl_peak(&p, 2.2, &c, &ph);
  sf_test_note("box at R = 2.2: c_s,peak in [%.3f, %.3f], Phi_max in [%.4f, %.4f]", box.cs_peak_min, box.cs_peak_max,
               box.phi_max_min, box.phi_max_max);
  sf_test(box.cs_peak_min < c + 0.02 && box.cs_peak_max > c - 0.02 && box.phi_max_min < ph && box.phi_max_max > ph,
          "parameter-box ranges bracket the paper's fitted set", "c %g ph %g", c, ph);
  sf_test(box.cs_peak_max < 0.5, "c_s,peak < 0.5 over the whole box at R = 2.2 (the paper: insensitive)", "max %g",
          box.cs_peak_max);
  /* bounds */
  sf_sl_params bad = p;
  bad.Ebar = SF_SL_EM;
  sf_error_clear();
  sf_test(sf_sl_params_check(&bad) == SF_EINVAL, "Ebar = E_m refused", "accepted");
  sf_test_str(sf_error_message(), "singular", "message says the model is singular at E_m");
  sf_error_clear();
  bad = p;
  bad.kav = 0.8;
  sf_test(sf_sl_params_check(&bad) == SF_EINVAL, "k_av = 0.8 refused", "accepted");
  sf_test_str(sf_error_message(), "[0.466, 0.765]", "message gives the k_av bounds");
  sf_error_clear();
  bad = p;
  bad.MN = 0.4;
  sf_test(sf_sl_params_check(&bad) == SF_EINVAL, "M/N = 0.4 refused", "accepted");
  sf_error_clear();
}

/* Synthetic points from the model itself: y_i = wp_i + noise, three size ratios. */
static void test_sl_fit(void) {
  sf_sl_params t = {.Ebar = 0.55, .MN = 1.1, .kav = 0.6, .klt = 1.0, .scale_ds = 0};
  sf_analysis_data *d = NULL;
  SF_TEST_REQUIRE(sf_analysis_data_create(&d) == SF_OK, "create");
  /* build the store by hand through a file per ratio (the public reader) */
  char dir[] = "/tmp/segflux_an_sl_XXXXXX";
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp");
  const double Rs[3] = {1.6, 2.2, 2.8};
  unsigned long long x = 12345;
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  for (int i = 0; i < 3; i++) {
    char path[256];
    snprintf(path, sizeof path, "%s/sl_%d.csv", dir, i);
    FILE *f = fopen(path, "w");
    SF_TEST_REQUIRE(f != NULL, "open %s", path);
    fprintf(f, "# segflux-cg 1\n# mode = size\n# species1 = small\n# species2 = large\n# d_s = 0.002\n# R = %g\n"
               "# c_inlet = nan\nc1,c2,wp1,wp2,gammadot,flowing\n",
            Rs[i]);
    for (int k = 0; k < 400; k++) {
      const double cs = 0.1 + 0.85 * (k + 0.5) / 400, gd = 5.0;
      sf_sl_point pt;
      sf_sl_eval(&t, cs, Rs[i], &pt);
      /* deterministic pseudo-noise (LCG), uniform in [-0.5, 0.5] * 0.004 */
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
      const double e = ((double)(x >> 11) / 9007199254740992.0 - 0.5) * 0.004;
      const double wl = pt.wp_l + e, ws = -(cs < 1 ? (1 - cs) / cs : 0) * wl; /* c_s w_s + c_l w_l = 0 */
      fprintf(f, "%.10g,%.10g,%.10g,%.10g,%g,1\n", cs, 1 - cs, ws * 0.002 * gd, wl * 0.002 * gd, gd);
    }
    fclose(f);
    SF_TEST_REQUIRE(sf_analysis_read_cg(d, path, &o) == SF_OK, "read: %s", sf_error_message());
  }
  sf_sl_params p0;
  sf_sl_params_paper(&p0);
  sf_sl_fit fit;
  const sf_status st = sf_sl_fit_data(d, &o, &p0, 0, &fit);
  SF_TEST_REQUIRE(st == SF_OK, "fit: %s", sf_error_message());
  sf_test_note("truth Ebar = 0.55 M/N = 1.1 k_av = 0.6; fit Ebar = %.4f+-%.4f M/N = %.4f+-%.4f k_av = %.4f+-%.4f, rmse "
               "%.3g",
               fit.p.Ebar, fit.se_Ebar, fit.p.MN, fit.se_MN, fit.p.kav, fit.se_kav, fit.rmse);
  /* the model's prediction is what the data constrain; compare the curves */
  double maxd = 0;
  for (int i = 0; i < 3; i++)
    for (int k = 0; k <= 50; k++) {
      sf_sl_point a, b;
      sf_sl_eval(&t, k / 50.0, Rs[i], &a);
      sf_sl_eval(&fit.p, k / 50.0, Rs[i], &b);
      maxd = fmax(maxd, fabs(a.phi_l - b.phi_l));
    }
  sf_test(maxd < 1e-3, "fitted Savage-Lun flux matches the truth within 1e-3", "max |dPhi| %g", maxd);
  sf_test_abs(fit.p.Ebar, 0.55, 0.03, "Ebar recovered within 0.03");
  sf_test(fit.rmse < 0.003, "residual rmse at the noise level (0.004/sqrt(12) on the large species)", "%g", fit.rmse);
  sf_test(fit.p.Ebar > SF_SL_EM && fit.p.Ebar <= 1 && fit.p.MN >= 0.5 && fit.p.MN <= 2 && fit.p.kav >= 0.466 &&
              fit.p.kav <= 0.765,
          "fitted parameters inside the bounds", "%g %g %g", fit.p.Ebar, fit.p.MN, fit.p.kav);
  sf_analysis_data_destroy(&d);
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", dir);
}

/* Write a size-mode CG table at ratio R whose rising velocity is scale x the Savage-Lun model
 * at t (plus uniform noise of +-0.002), the sinking one from mass conservation. */
static int write_scaled_sl(const char *path, const sf_sl_params *t, double R, double scale, unsigned long long *x) {
  FILE *f = fopen(path, "w");
  if (!f) return 0;
  fprintf(f,
          "# segflux-cg 1\n# mode = size\n# species1 = small\n# species2 = large\n# d_s = 0.002\n# R = %g\n"
          "# c_inlet = nan\nc1,c2,wp1,wp2,gammadot,flowing\n",
          R);
  for (int k = 0; k < 300; k++) {
    const double cs = 0.1 + 0.85 * (k + 0.5) / 300, gd = 5.0;
    sf_sl_point pt;
    sf_sl_eval(t, cs, R, &pt);
    *x = *x * 6364136223846793005ULL + 1442695040888963407ULL;
    const double e = ((double)(*x >> 11) / 9007199254740992.0 - 0.5) * 0.004;
    const double wl = scale * pt.wp_l + e, ws = -(1 - cs) / cs * wl;
    fprintf(f, "%.10g,%.10g,%.10g,%.10g,%g,1\n", cs, 1 - cs, ws * 0.002 * gd, wl * 0.002 * gd, gd);
  }
  return fclose(f) == 0;
}

/* Data five times faster than the model can be anywhere in its box: M/N and k_av must end on
 * their upper bounds, and the fit must say so (status at_bound, in sl_fit.json too). */
static void test_sl_fit_at_bound(void) {
  const sf_sl_params t = {.Ebar = 0.5, .MN = 2.0, .kav = 0.765, .klt = 1.0, .scale_ds = 0};
  char dir[] = "/tmp/segflux_an_slb_XXXXXX";
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp");
  char path[400], out[300];
  snprintf(path, sizeof path, "%s/cg.csv", dir);
  unsigned long long x = 777;
  SF_TEST_REQUIRE(write_scaled_sl(path, &t, 2.2, 5.0, &x), "write %s", path);
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  sf_analysis_data *d = NULL;
  SF_TEST_REQUIRE(sf_analysis_data_create(&d) == SF_OK && sf_analysis_read_cg(d, path, &o) == SF_OK, "read: %s",
                  sf_error_message());
  sf_sl_params p0;
  sf_sl_params_paper(&p0);
  for (int robust = 0; robust < 2; robust++) {
    sf_sl_fit fit;
    SF_TEST_REQUIRE(sf_sl_fit_data(d, &o, &p0, robust, &fit) == SF_OK, "fit: %s", sf_error_message());
    sf_test_note("%s fit: M/N = %.4f (bound %d), k_av = %.4f (bound %d), status %s: %s", robust ? "robust" : "plain",
                 fit.p.MN, fit.at_bound[1], fit.p.kav, fit.at_bound[2], sf_fit_state_name(fit.check.state),
                 fit.check.reason);
    sf_test(fit.at_bound[1] == 1, robust ? "robust: M/N ends on its upper bound" : "plain: M/N ends on its upper bound",
            "M/N = %g", fit.p.MN);
    sf_test(fit.check.state >= SF_FIT_AT_BOUND && fit.check.n_at_bound >= 1 && strstr(fit.check.reason, "M/N = 2"),
            robust ? "robust: the fit is flagged at_bound with M/N named"
                   : "plain: the fit is flagged at_bound with M/N named",
            "state %s, reason '%s'", sf_fit_state_name(fit.check.state), fit.check.reason);
  }
  snprintf(out, sizeof out, "%s/out", dir);
  SF_TEST_REQUIRE(sf_sl_write_fit(out, d, &o, &p0, 1, 1, 0) == SF_OK, "write_fit: %s", sf_error_message());
  snprintf(path, sizeof path, "%s/sl_fit.json", out);
  char buf[1 << 16] = "";
  FILE *f = fopen(path, "r");
  const size_t nr = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
  if (f) fclose(f);
  buf[nr] = 0;
  sf_test(strstr(buf, "\"status\": \"at_bound\"") != NULL || strstr(buf, "\"status\": \"not_converged\"") != NULL,
          "sl_fit.json carries status at_bound (or worse) with a reason", "%.200s", buf);
  sf_test(strstr(buf, "\"status_reason\": \"M/N = 2") != NULL || strstr(buf, "at its upper bound") != NULL,
          "sl_fit.json names the parameter on its bound", "no reason found");
  sf_test(strstr(buf, "\"rms_over_quadratic\": ") != NULL, "sl_fit.json gives the rms against the quadratic's", "-");
  sf_analysis_data_destroy(&d);
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", dir);
}

int main(void) {
  test_identities();
  test_quadratic_peak();
  test_sl_peak_and_box();
  test_sl_fit();
  test_sl_fit_at_bound();
  return sf_test_summary();
}

/* `segflux sl`: the Savage-Lun kinetic-sieving model (the paper's eqs. 1-3) evaluated on a grid
 * of c_s and R, with the flux peak and its range over the paper's parameter box;
 * `segflux sl --fit CG.csv...`: {Ebar, M/N, k_av} fitted to coarse-graining tables of one or
 * many size ratios (bounded nonlinear least squares), compared with the quadratic fit
 * (docs/analysis.md). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "segflux/analysis.h"
#include "segflux/json.h"

static void usage(FILE *out) {
  fprintf(out,
          "usage: segflux sl --out DIR [model options] [grid options]\n"
          "       segflux sl --fit CG.csv... --out DIR [fit options]\n\n"
          "Evaluates the Savage-Lun (1988) segregation model, eqs. (1)-(3) of the paper, on a grid of c_s and R\n"
          "(sl_grid.csv, sl_peaks.csv with the range of c_s,peak and Phi_max over the paper's parameter box,\n"
          "sl.json, figures), or fits {Ebar, M/N, k_av} (k_LT fixed) to coarse-graining tables of size-bidisperse\n"
          "flows, all size ratios together and each alone (sl_fit.json, tables, figures; docs/analysis.md).\n\n"
          "model options:\n"
          "  --preset P           paper (Ebar 0.477, M/N 0.781, k_av 0.466; default) or sl88 (0.701, 0.6, 0.712)\n"
          "  --Ebar E             mean void ratio, in (E_m, 1], E_m = 2/sqrt(3) - 1\n"
          "  --MN M               M/N in [0.5, 2]\n"
          "  --kav K              k_av in [0.466, 0.765]\n"
          "  --klt K              k_LT (default 1; fixed in fits)\n"
          "  --scale S            dl (default: w_p = d_l gammadot (...) as eq. (1) prints it) or ds\n"
          "grid options:\n"
          "  --R-min R, --R-max R size-ratio range (default 1 to 3)\n"
          "  --R-step H           step in R (default 0.1)\n"
          "  --nc N               points in c_s on [0, 1] (default 101)\n"
          "fit options:\n"
          "  --fit                fit to the CG.csv inputs\n"
          "  --no-per-ratio       fit all size ratios together only\n"
          "  --robust             bisquare-reweighted fit (default: plain least squares, as the paper)\n"
          "  --gammadot-min G, --weights W, --skip-nan, --bin-width W, --c-min C   as for segflux fit\n"
          "  --out DIR            output directory (created)\n"
          "  --no-plot            write the gnuplot scripts but do not run gnuplot\n"
          "  --quiet              print errors and warnings only\n");
}

static int parse_double(const char *s, double *v) {
  char *e;
  errno = 0;
  *v = strtod(s, &e);
  return e != s && *e == 0 && errno == 0 && isfinite(*v);
}

static void print_params(const sf_json *j, const char *pre) {
  static const char *names[3] = {"Ebar", "MN", "kav"}, *show[3] = {"Ebar", "M/N", "k_av"};
  for (int k = 0; k < 3; k++) {
    char key[128];
    double v = NAN, se = NAN, b = 0;
    snprintf(key, sizeof key, "%s.%s", pre, names[k]);
    sf_json_number(j, key, &v);
    snprintf(key, sizeof key, "%s.se.%s", pre, names[k]);
    sf_json_number(j, key, &se);
    snprintf(key, sizeof key, "%s.at_bound.%s", pre, names[k]);
    sf_json_number(j, key, &b);
    if (b != 0) printf("%s%s = %.4f (at its %s bound)", k ? ", " : "", show[k], v, b < 0 ? "lower" : "upper");
    else printf("%s%s = %.4f +- %.4f", k ? ", " : "", show[k], v, se);
  }
}

/* Summary of sl_fit.json on stdout. */
static void print_fit(const char *out, int nr) {
  char path[4096];
  snprintf(path, sizeof path, "%s/sl_fit.json", out);
  sf_json *j = NULL;
  if (sf_json_load(path, &j) != SF_OK) {
    sf_error_clear();
    return;
  }
  double rm = NAN;
  sf_json_number(j, "global.rmse", &rm);
  printf("  all ratios: ");
  print_params(j, "global");
  printf("; rmse %.4g\n", rm);
  for (int i = 0; i < nr; i++) {
    char key[128];
    double R = NAN, rq = NAN, rg = NAN, rr = NAN, cq = NAN, cg = NAN;
    snprintf(key, sizeof key, "per_ratio[%d].R", i);
    if (!sf_json_number(j, key, &R)) break;
    snprintf(key, sizeof key, "per_ratio[%d].rmse.quadratic", i);
    sf_json_number(j, key, &rq);
    snprintf(key, sizeof key, "per_ratio[%d].rmse.sl_global", i);
    sf_json_number(j, key, &rg);
    snprintf(key, sizeof key, "per_ratio[%d].rmse.sl_ratio", i);
    sf_json_number(j, key, &rr);
    snprintf(key, sizeof key, "per_ratio[%d].quadratic.cs_peak", i);
    sf_json_number(j, key, &cq);
    snprintf(key, sizeof key, "per_ratio[%d].sl_global_peak.cs_peak", i);
    sf_json_number(j, key, &cg);
    printf("  R = %.3g: rmse quadratic %.4g, SL (all R) %.4g, SL (this R) %.4g; c_s,peak quadratic %.3f, SL %.3f\n", R,
           rq, rg, rr, cq, cg);
    if (nr > 1) {
      char pre[64];
      snprintf(pre, sizeof pre, "per_ratio[%d].fit", i);
      snprintf(key, sizeof key, "%s.Ebar", pre);
      double v;
      if (sf_json_number(j, key, &v)) {
        printf("      this R: ");
        print_params(j, pre);
        printf("\n");
      }
    }
  }
  printf("  wrote %s/sl_fit.json, sl_fit_*.csv, sl_grid.csv, sl_peaks.csv; figures sl_fit, sl_flux_surface, sl_peaks\n",
         out);
  sf_json_destroy(&j);
}

int sf_cmd_sl(int argc, char **argv) {
  sf_sl_params p;
  sf_sl_params_paper(&p);
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  const char *out = NULL;
  double Rmin = 1.0, Rmax = 3.0, Rstep = 0.1, E = NAN, MN = NAN, K = NAN, klt = 1.0;
  int nc = 101, fit = 0, per_ratio = 1, robust = 0, plot = 1, quiet = 0, nin = 0, scale_ds = 0;
  const char **in = calloc((size_t)argc + 1, sizeof *in);
  if (!in) {
    fprintf(stderr, "segflux sl: error: out of memory\n");
    return 1;
  }
  int rc = 0;
  for (int i = 1; i < argc && rc == 0; i++) {
    const char *a = argv[i];
    const int has = i + 1 < argc;
    double *dst = NULL;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      free(in);
      return 0;
    } else if (!strcmp(a, "--out") && has) {
      out = argv[++i];
    } else if (!strcmp(a, "--fit")) {
      fit = 1;
    } else if (!strcmp(a, "--no-per-ratio")) {
      per_ratio = 0;
    } else if (!strcmp(a, "--robust")) {
      robust = 1;
    } else if (!strcmp(a, "--no-plot")) {
      plot = 0;
    } else if (!strcmp(a, "--quiet")) {
      quiet = 1;
    } else if (!strcmp(a, "--skip-nan")) {
      o.skip_nan = 1;
    } else if (!strcmp(a, "--preset") && has) {
      const char *v = argv[++i];
      if (!strcmp(v, "paper")) sf_sl_params_paper(&p);
      else if (!strcmp(v, "sl88")) sf_sl_params_sl88(&p);
      else {
        fprintf(stderr, "segflux sl: error: --preset expects paper or sl88, got '%s'\n", v);
        rc = 2;
      }
    } else if (!strcmp(a, "--scale") && has) {
      const char *v = argv[++i];
      if (!strcmp(v, "dl")) scale_ds = 0;
      else if (!strcmp(v, "ds")) scale_ds = 1;
      else {
        fprintf(stderr, "segflux sl: error: --scale expects dl or ds, got '%s'\n", v);
        rc = 2;
      }
    } else if (!strcmp(a, "--weights") && has) {
      const char *w = argv[++i];
      if (!strcmp(w, "unit")) o.weights = SF_ANALYSIS_W_UNIT;
      else if (!strcmp(w, "count")) o.weights = SF_ANALYSIS_W_COUNT;
      else if (!strcmp(w, "samples")) o.weights = SF_ANALYSIS_W_SAMPLES;
      else {
        fprintf(stderr, "segflux sl: error: --weights expects unit, count or samples, got '%s'\n", w);
        rc = 2;
      }
    } else if (!strcmp(a, "--nc") && has) {
      char *e;
      errno = 0;
      const long v = strtol(argv[++i], &e, 10);
      if (*e || e == argv[i] || errno || v < 3 || v > 100000) {
        fprintf(stderr, "segflux sl: error: --nc expects an integer in [3, 100000], got '%s'\n", argv[i]);
        rc = 2;
      }
      nc = (int)v;
    } else if (has && ((!strcmp(a, "--Ebar") && (dst = &E)) || (!strcmp(a, "--MN") && (dst = &MN)) ||
                       (!strcmp(a, "--kav") && (dst = &K)) || (!strcmp(a, "--klt") && (dst = &klt)) ||
                       (!strcmp(a, "--R-min") && (dst = &Rmin)) || (!strcmp(a, "--R-max") && (dst = &Rmax)) ||
                       (!strcmp(a, "--R-step") && (dst = &Rstep)) || (!strcmp(a, "--gammadot-min") && (dst = &o.gammadot_min)) ||
                       (!strcmp(a, "--bin-width") && (dst = &o.bin_width)) || (!strcmp(a, "--c-min") && (dst = &o.c_min)))) {
      if (!parse_double(argv[++i], dst)) {
        fprintf(stderr, "segflux sl: error: %s expects a number, got '%s'\n", a, argv[i]);
        rc = 2;
      }
    } else if (a[0] == '-' && a[1]) {
      fprintf(stderr, "segflux sl: error: unknown option '%s' (or missing value)\n", a);
      usage(stderr);
      rc = 2;
    } else {
      in[nin++] = a;
    }
  }
  if (rc == 0 && !out) {
    fprintf(stderr, "segflux sl: error: --out DIR is required\n");
    rc = 2;
  }
  if (rc == 0 && fit && nin == 0) {
    fprintf(stderr, "segflux sl: error: --fit needs CG.csv inputs\n");
    rc = 2;
  }
  if (rc == 0 && !fit && nin > 0) {
    fprintf(stderr, "segflux sl: error: inputs given without --fit ('%s')\n", in[0]);
    rc = 2;
  }
  if (rc == 0 && !(Rstep > 0)) {
    fprintf(stderr, "segflux sl: error: --R-step must be positive\n");
    rc = 2;
  }
  if (rc != 0) {
    free(in);
    return rc;
  }
  if (quiet) sf_log_set_level(SF_LOG_WARN);
  if (isfinite(E)) p.Ebar = E;
  if (isfinite(MN)) p.MN = MN;
  if (isfinite(K)) p.kav = K;
  p.klt = klt;
  p.scale_ds = scale_ds;
  sf_status st = SF_OK;
  if (!fit) {
    const int nR = Rmax > Rmin ? (int)floor((Rmax - Rmin) / Rstep + 1e-9) + 1 : 1;
    if (nR > 1) Rmax = Rmin + (nR - 1) * Rstep;
    st = sf_sl_write_grid(out, &p, Rmin, Rmax, nR, nc, plot);
    if (st == SF_OK && !quiet) {
      printf("segflux sl: Ebar = %.4g, M/N = %.4g, k_av = %.4g, k_LT = %.4g (scale %s), R = %g..%g (%d values)\n",
             p.Ebar, p.MN, p.kav, p.klt, p.scale_ds ? "d_s" : "d_l", Rmin, Rmax, nR);
      for (int i = 0; i < nR; i++) {
        const double R = nR > 1 ? Rmin + (Rmax - Rmin) * i / (nR - 1) : Rmin;
        double c, ph;
        if (sf_sl_peak(&p, R, &c, &ph) != SF_OK) break;
        if (i % (nR > 11 ? 2 : 1) == 0 || i == nR - 1)
          printf("  R = %5.2f: c_s,peak = %.3f, Phi_max/(d_s gammadot) = %.5f\n", R, c, ph);
      }
      printf("  wrote %s/sl_grid.csv, sl_peaks.csv, sl.json; figures sl_flux_surface, sl_peaks\n", out);
    }
  } else {
    sf_analysis_data *d = NULL;
    st = sf_analysis_data_create(&d);
    for (int k = 0; k < nin && st == SF_OK; k++) st = sf_analysis_read_cg(d, in[k], &o);
    if (st == SF_OK) st = sf_sl_write_fit(out, d, &o, &p, robust, per_ratio, plot);
    if (st == SF_OK && !quiet) {
      double rs[256];
      const int nr = sf_analysis_data_ratios(d, 1e-3, rs, 256);
      printf("segflux sl --fit: %d input%s, %d size ratio%s, %zu flowing bins%s\n", nin, nin == 1 ? "" : "s", nr,
             nr == 1 ? "" : "s", d->n, robust ? " (bisquare-reweighted)" : "");
      print_fit(out, nr);
    }
    sf_analysis_data_destroy(&d);
  }
  free(in);
  return st == SF_OK ? 0 : sf_app_fail();
}

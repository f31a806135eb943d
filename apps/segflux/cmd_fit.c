/* `segflux fit CG.csv... --out DIR`: segregation-velocity fits of coarse-graining tables (issue 5,
 * docs/analysis.md): linear fit on the c_inlet = 0.5 inputs, bisquare-robust quadratic fit of
 * each species on all inputs, fluxes, c_s,peak, Gajjar-Gray beta and kappa, mass-conservation
 * check; fit.json, CSV tables, gnuplot figures (the paper's Figs. 3, 4; 9 in density mode).
 * `segflux fit --aggregate DIR... --out AGG`: A(R), B(R), c_s,peak(R), Phi_max(R) and the flux
 * surface (Figs. 6, 7; 10) from several fit directories. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "segflux/analysis.h"

static void usage(FILE *out) {
  fprintf(out,
          "usage: segflux fit CG.csv... --out DIR [options]\n"
          "       segflux fit --aggregate DIR... --out AGG [--no-plot]\n\n"
          "Fits the segregation velocity w_p,i/(d_s gammadot) of coarse-graining tables (segflux cg) against\n"
          "1 - c_i: a linear fit S'(1 - c_i) on the c_inlet = 0.5 inputs and a bisquare-robust quadratic\n"
          "A(1 - c) + B(1 - c)^2 of each species on all inputs (one size or density ratio per run). Writes\n"
          "fit.json, points.csv, binned.csv, binned_sum.csv, curves.csv and figures in DIR (docs/analysis.md).\n"
          "--aggregate collects the fit.json of several runs (one per ratio) into aggregate.csv/json and the\n"
          "figures of A, B, c_s,peak and Phi_max against the ratio and the flux surface.\n\n"
          "  --out DIR            output directory (created)\n"
          "  --gammadot-min G     drop flowing bins with gammadot <= G 1/s (default 0.1)\n"
          "  --weights W          regression weight of a bin: unit (default), count (species particle count,\n"
          "                       columns n1, n2) or samples (column samples)\n"
          "  --bin-width W        width of the averaging bins of 1 - c_i (default 0.02)\n"
          "  --linear-all         linear fit on all inputs instead of the c_inlet = 0.5 ones\n"
          "  --skip-nan           skip (and count) flowing bins with NaN in a used column instead of failing\n"
          "  --c-min C            ignore a species in bins where its concentration is <= C (default 0: only\n"
          "                       where it is absent); its velocity there rests on a sliver of a particle\n"
          "  --tune T             bisquare tuning constant (default 4.685)\n"
          "  --bootstrap N        N block-bootstrap replicates (>= 20): percentile intervals of A, B, c_s,peak,\n"
          "                       Phi_max and S' into fit.json (time blocks of a block table, else x columns)\n"
          "  --seed S             bootstrap seed (default 1); --block L block length (default: automatic);\n"
          "                       --level P interval level (default 0.9)\n"
          "  --no-plot            write the gnuplot scripts but do not run gnuplot\n"
          "  --quiet              print errors and warnings only\n");
}

static int parse_double(const char *s, double *v) {
  char *e;
  errno = 0;
  *v = strtod(s, &e);
  return e != s && *e == 0 && errno == 0 && isfinite(*v);
}

static void print_summary(const sf_analysis_data *d, const sf_analysis_linear *lin, const sf_analysis_quad *q,
                          const char *out) {
  const int size = d->mode == SF_ANALYSIS_SIZE;
  long kept = 0, flowing = 0, skg = 0, skn = 0;
  for (int f = 0; f < d->nfiles; f++) {
    kept += d->files[f].kept;
    flowing += d->files[f].flowing;
    skg += d->files[f].skipped_gammadot;
    skn += d->files[f].skipped_nan;
  }
  const double ratio = size ? d->files[0].R : d->files[0].R_D;
  printf("segflux fit: %d input%s, %s mode, %s = %.4g: %ld of %ld flowing bins kept (%ld below the gammadot "
         "threshold, %ld with NaN)\n",
         d->nfiles, d->nfiles == 1 ? "" : "s", size ? "size" : "density", size ? "R" : "R_D", ratio, kept, flowing,
         skg, skn);
  printf("  linear (%s, %zu points): S' = %.4f +- %.4f, S = S' d_s = %.4g mm; reference %s = %.4g mm (ratio %.3f)\n",
         lin->all ? "all inputs" : "c_inlet = 0.5", lin->n, lin->S_prime, lin->S_prime_se, 1e3 * lin->S,
         size ? "0.26 d_s ln R" : "0.081 d ln R_D", 1e3 * lin->S_ref, lin->S / lin->S_ref);
  const char *l = size ? "l" : "L", *s = size ? "s" : "H";
  printf("  quadratic (bisquare): A_%s = %.4f +- %.4f, B_%s = %.4f +- %.4f; A_%s = %.4f +- %.4f, B_%s = %.4f +- %.4f\n",
         l, q->A_l, q->rise.se[0], l, q->B_l, q->rise.se[1], s, q->A_s, q->sink.se[0], s, q->B_s, q->sink.se[1]);
  printf("  mass conservation: A_%s - (A_%s + B_%s) = %+.4f (%.1f sigma), B_%s + B_%s = %+.4f (%.1f sigma)\n", s, l, l,
         q->dA, fabs(q->dA / q->dA_se), s, l, q->dB, fabs(q->dB / q->dB_se));
  printf("  flux: c_%s,peak = %.4f +- %.4f, Phi_max/(d_s gammadot) = %.5f +- %.5f, Phi(0.5) = %.5f; beta/(d_s gammadot) "
         "= %.4f, kappa = %.4f; measured |sum Phi| <= %.2g\n",
         s, q->cs_peak, q->cs_peak_se, q->phi_max, q->phi_max_se, q->phi_half, q->beta, q->kappa, q->sum_max_abs);
  printf("  wrote %s/fit.json and tables; figures wp_vs_complement, wp_flux_vs_c\n", out);
}

/* `--bootstrap N`: re-read the tables and resample them (src/analysis/an_bootstrap.c). */
static sf_status run_bootstrap(const char **in, int nin, const sf_analysis_opts *o, const sf_analysis_boot_opts *bo,
                               const char *out, int quiet) {
  if (nin > SF_BOOT_MAX_TABLES) return SF_ERROR(SF_EINVAL, "--bootstrap: at most %d inputs", SF_BOOT_MAX_TABLES);
  sf_analysis_table *t[SF_BOOT_MAX_TABLES] = {0};
  sf_status st = SF_OK;
  for (int k = 0; k < nin && st == SF_OK; k++) st = sf_analysis_table_read(in[k], &t[k]);
  sf_analysis_boot b;
  if (st == SF_OK) st = sf_analysis_bootstrap((const sf_analysis_table *const *)t, nin, o, bo, &b);
  char path[SF_ANALYSIS_PATH_LEN + 16];
  snprintf(path, sizeof path, "%s/fit.json", out);
  if (st == SF_OK) st = sf_analysis_boot_append(path, &b);
  if (st == SF_OK && !quiet) {
    printf(
        "  bootstrap: %d of %d replicates fitted, circular blocks of %d %s (seed %lu), %.0f %% percentile intervals:\n",
        b.ok, b.n, b.block, b.by_block ? "time blocks" : "x columns", b.seed, 100 * b.level);
    printf("   ");
    for (int j = 0; j < SF_BOOT_NQ; j++)
      printf(" %s = %.4g [%.4g, %.4g]%s", sf_analysis_boot_names[j], b.estimate[j], b.lo[j], b.hi[j],
             j == 3 ? "\n   " : (j + 1 < SF_BOOT_NQ ? "," : "\n"));
  }
  for (int k = 0; k < nin; k++) sf_analysis_table_destroy(&t[k]);
  return st;
}

static int run_aggregate(const char *out, const char **dirs, int n, int plot, int quiet) {
  if (sf_analysis_aggregate(out, dirs, n, plot) != SF_OK) return sf_app_fail();
  if (!quiet) printf("segflux fit --aggregate: %d fit directories -> %s/aggregate.csv, aggregate.json, figures\n", n, out);
  return 0;
}

int sf_cmd_fit(int argc, char **argv) {
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  const char *out = NULL;
  int plot = 1, quiet = 0, aggregate = 0, nin = 0;
  sf_analysis_boot_opts bo = {0, 1, 0, 0.9};
  const char **in = calloc((size_t)argc + 1, sizeof *in);
  if (!in) {
    fprintf(stderr, "segflux fit: error: out of memory\n");
    return 1;
  }
  int rc = 0;
  for (int i = 1; i < argc && rc == 0; i++) {
    const char *a = argv[i];
    const int has = i + 1 < argc;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      free(in);
      return 0;
    } else if (!strcmp(a, "--out") && has) {
      out = argv[++i];
    } else if (!strcmp(a, "--aggregate")) {
      aggregate = 1;
    } else if (!strcmp(a, "--gammadot-min") && has) {
      if (!parse_double(argv[++i], &o.gammadot_min) || o.gammadot_min < 0) {
        fprintf(stderr, "segflux fit: error: --gammadot-min expects a number >= 0, got '%s'\n", argv[i]);
        rc = 2;
      }
    } else if (!strcmp(a, "--bin-width") && has) {
      if (!parse_double(argv[++i], &o.bin_width) || o.bin_width < 0.001 || o.bin_width > 0.5) {
        fprintf(stderr, "segflux fit: error: --bin-width expects a number in [0.001, 0.5], got '%s'\n", argv[i]);
        rc = 2;
      }
    } else if (!strcmp(a, "--c-min") && has) {
      if (!parse_double(argv[++i], &o.c_min) || o.c_min < 0 || o.c_min >= 0.5) {
        fprintf(stderr, "segflux fit: error: --c-min expects a number in [0, 0.5), got '%s'\n", argv[i]);
        rc = 2;
      }
    } else if (!strcmp(a, "--tune") && has) {
      if (!parse_double(argv[++i], &o.tune) || o.tune <= 0) {
        fprintf(stderr, "segflux fit: error: --tune expects a positive number, got '%s'\n", argv[i]);
        rc = 2;
      }
    } else if (!strcmp(a, "--weights") && has) {
      const char *w = argv[++i];
      if (!strcmp(w, "unit")) o.weights = SF_ANALYSIS_W_UNIT;
      else if (!strcmp(w, "count")) o.weights = SF_ANALYSIS_W_COUNT;
      else if (!strcmp(w, "samples")) o.weights = SF_ANALYSIS_W_SAMPLES;
      else {
        fprintf(stderr, "segflux fit: error: --weights expects unit, count or samples, got '%s'\n", w);
        rc = 2;
      }
    } else if (!strcmp(a, "--bootstrap") && has) {
      double v;
      if (!parse_double(argv[++i], &v) || v < 20 || v > 1e6 || v != floor(v)) {
        fprintf(stderr, "segflux fit: error: --bootstrap expects an integer in [20, 1000000], got '%s'\n", argv[i]);
        rc = 2;
      }
      bo.n = (int)v;
    } else if (!strcmp(a, "--seed") && has) {
      double v;
      if (!parse_double(argv[++i], &v) || v < 0 || v > 4294967295.0 || v != floor(v)) {
        fprintf(stderr, "segflux fit: error: --seed expects an integer in [0, 4294967295], got '%s'\n", argv[i]);
        rc = 2;
      }
      bo.seed = (unsigned long)v;
    } else if (!strcmp(a, "--block") && has) {
      double v;
      if (!parse_double(argv[++i], &v) || v < 1 || v > 1e6 || v != floor(v)) {
        fprintf(stderr, "segflux fit: error: --block expects a positive integer, got '%s'\n", argv[i]);
        rc = 2;
      }
      bo.block = (int)v;
    } else if (!strcmp(a, "--level") && has) {
      if (!parse_double(argv[++i], &bo.level) || !(bo.level > 0 && bo.level < 1)) {
        fprintf(stderr, "segflux fit: error: --level expects a number in (0, 1), got '%s'\n", argv[i]);
        rc = 2;
      }
    } else if (!strcmp(a, "--linear-all")) {
      o.linear_all = 1;
    } else if (!strcmp(a, "--skip-nan")) {
      o.skip_nan = 1;
    } else if (!strcmp(a, "--no-plot")) {
      plot = 0;
    } else if (!strcmp(a, "--quiet")) {
      quiet = 1;
    } else if (a[0] == '-' && a[1]) {
      fprintf(stderr, "segflux fit: error: unknown option '%s' (or missing value)\n", a);
      usage(stderr);
      rc = 2;
    } else {
      in[nin++] = a;
    }
  }
  if (rc == 0 && !out) {
    fprintf(stderr, "segflux fit: error: --out DIR is required\n");
    rc = 2;
  }
  if (rc == 0 && nin == 0) {
    fprintf(stderr, "segflux fit: error: no %s given\n", aggregate ? "fit directories" : "CG.csv inputs");
    usage(stderr);
    rc = 2;
  }
  if (rc != 0) {
    free(in);
    return rc;
  }
  if (quiet) sf_log_set_level(SF_LOG_WARN);
  if (aggregate) {
    rc = run_aggregate(out, in, nin, plot, quiet);
    free(in);
    return rc;
  }

  sf_analysis_data *d = NULL;
  sf_analysis_bins b;
  memset(&b, 0, sizeof b);
  sf_analysis_linear lin;
  sf_analysis_quad q;
  sf_status st = sf_analysis_data_create(&d);
  for (int k = 0; k < nin && st == SF_OK; k++) st = sf_analysis_read_cg(d, in[k], &o);
  if (st == SF_OK) {
    double r[8];
    const int nr = sf_analysis_data_ratios(d, 1e-3, r, 8);
    if (nr > 1)
      st = SF_ERROR(SF_EINVAL,
                    "the inputs have %d different %s (%g and %g ...): run segflux fit once per ratio and combine the "
                    "runs with --aggregate (or fit them together with segflux sl --fit)",
                    nr, d->mode == SF_ANALYSIS_SIZE ? "size ratios R" : "density ratios R_D", r[0], r[1]);
  }
  if (st == SF_OK) st = sf_analysis_bins_compute(d, o.bin_width, &b);
  if (st == SF_OK) st = sf_analysis_fit_linear(d, &o, &lin);
  if (st == SF_OK) st = sf_analysis_fit_quadratic(d, &o, &b, &q);
  if (st == SF_OK) st = sf_analysis_write_fit(out, d, &o, &b, &lin, &q, plot);
  if (st == SF_OK && !quiet) print_summary(d, &lin, &q, out);
  if (st == SF_OK && bo.n > 0) st = run_bootstrap(in, nin, &o, &bo, out, quiet);
  rc = st == SF_OK ? 0 : sf_app_fail();
  sf_analysis_bins_free(&b);
  sf_analysis_data_destroy(&d);
  free(in);
  return rc;
}

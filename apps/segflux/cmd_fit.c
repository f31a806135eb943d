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
#include "options.h"
#include "segflux/analysis.h"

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

/* The options of `segflux fit` (shared with sf_cmd_sl for --weights); SF_OPT_CONTINUE or the
 * exit status. Longer than the house limit only through its option table (one entry per
 * option, 16 of them, and the usage text: data, not logic), which the parser and --help share. */
static int fit_parse(int argc, char **argv, sf_analysis_opts *o, sf_analysis_boot_opts *bo, const char **out,
                     int *plot, int *quiet, int *aggregate, const char **in, int *nin) {
  int weights = -1;
  long long seed = (long long)bo->seed;
  const sf_opt opts[] = {
      {.name = "--out", .kind = SF_OPT_STR, .target = out, .arg = "DIR", .help = "output directory (created)"},
      {.name = "--aggregate",
       .kind = SF_OPT_FLAG,
       .target = aggregate,
       .help = "the inputs are fit directories of one ratio each (see above)"},
      {.name = "--gammadot-min",
       .kind = SF_OPT_NUM,
       .target = &o->gammadot_min,
       .arg = "G",
       .lo = 0,
       .hi = INFINITY,
       .help = "drop flowing bins with gammadot <= G 1/s (default 0.1)"},
      {.name = "--gammadot-rel",
       .kind = SF_OPT_NUM,
       .target = &o->gammadot_rel,
       .arg = "F",
       .lo = 0,
       .hi = 1,
       .open = SF_OPT_OPEN_HI,
       .help = "also drop bins with gammadot <= F x the largest gammadot of their column"},
      {.name = "--weights",
       .kind = SF_OPT_CHOICE,
       .target = &weights,
       .arg = "W",
       .choices = "unit|count|samples",
       .help = "regression weight of a bin: unit (default), count (species particle count,\ncolumns n1, n2) or samples "
               "(column samples)"},
      {.name = "--bin-width",
       .kind = SF_OPT_NUM,
       .target = &o->bin_width,
       .arg = "W",
       .lo = 0.001,
       .hi = 0.5,
       .help = "width of the averaging bins of 1 - c_i (default 0.02)"},
      {.name = "--linear-all",
       .kind = SF_OPT_FLAG,
       .target = &o->linear_all,
       .help = "linear fit on all inputs instead of the c_inlet = 0.5 ones"},
      {.name = "--skip-nan",
       .kind = SF_OPT_FLAG,
       .target = &o->skip_nan,
       .help = "skip (and count) flowing bins with NaN in a used column instead of failing"},
      {.name = "--c-min",
       .kind = SF_OPT_NUM,
       .target = &o->c_min,
       .arg = "C",
       .lo = 0,
       .hi = 0.5,
       .open = SF_OPT_OPEN_HI,
       .help = "ignore a species in bins where its concentration is <= C (default 0: only\nwhere it is absent); its "
               "velocity there rests on a sliver of a particle"},
      {.name = "--tune",
       .kind = SF_OPT_NUM,
       .target = &o->tune,
       .arg = "T",
       .lo = 0,
       .hi = INFINITY,
       .open = SF_OPT_OPEN_LO,
       .expects = "a positive number",
       .help = "bisquare tuning constant (default 4.685)"},
      {.name = "--no-plot",
       .kind = SF_OPT_CLEAR,
       .target = plot,
       .help = "write the gnuplot scripts but do not run gnuplot"},
      {.name = "--bootstrap",
       .kind = SF_OPT_INT,
       .target = &bo->n,
       .arg = "N",
       .lo = 20,
       .hi = 1000000,
       .help = "N block-bootstrap replicates: percentile intervals of A, B, c_s,peak and S'\nin fit.json "
               "(docs/analysis.md)"},
      {.name = "--seed",
       .kind = SF_OPT_LLONG,
       .target = &seed,
       .arg = "S",
       .lo = 0,
       .hi = 4294967295.0,
       .help = "bootstrap seed (default 1)"},
      {.name = "--block",
       .kind = SF_OPT_INT,
       .target = &bo->block,
       .arg = "L",
       .lo = 1,
       .hi = 1000000,
       .help = "bootstrap block length (default: automatic, from the autocorrelation)"},
      {.name = "--level",
       .kind = SF_OPT_NUM,
       .target = &bo->level,
       .arg = "P",
       .lo = 0,
       .hi = 1,
       .open = SF_OPT_OPEN_LO | SF_OPT_OPEN_HI,
       .help = "bootstrap interval level (default 0.9)"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = quiet, .help = "print errors and warnings only"},
      {.kind = SF_OPT_END}};
  const sf_opt_cmd cmd = {
      .name = "fit",
      .synopsis =
          "usage: segflux fit CG.csv... --out DIR [options]\n"
          "       segflux fit --aggregate DIR... --out AGG [--no-plot]\n",
      .description =
          "Fits the segregation velocity w_p,i/(d_s gammadot) of coarse-graining tables (segflux cg) against\n"
          "1 - c_i: a linear fit S'(1 - c_i) on the c_inlet = 0.5 inputs and a bisquare-robust quadratic\n"
          "A(1 - c) + B(1 - c)^2 of each species on all inputs (one size or density ratio per run). Writes\n"
          "fit.json, points.csv, binned.csv, binned_sum.csv, curves.csv and figures in DIR (docs/analysis.md).\n"
          "--aggregate collects the fit.json of several runs (one per ratio) into aggregate.csv/json and the\n"
          "figures of A, B, c_s,peak and Phi_max against the ratio and the flux surface.\n",
      .width = 18,
      .max_pos = -1,
      .opts = opts};
  const int st = sf_opt_parse(&cmd, argc, argv, in, nin);
  if (st != SF_OPT_CONTINUE) return st;
  static const sf_analysis_weights wmap[] = {SF_ANALYSIS_W_UNIT, SF_ANALYSIS_W_COUNT, SF_ANALYSIS_W_SAMPLES};
  if (weights >= 0) o->weights = wmap[weights];
  bo->seed = (unsigned long)seed;
  if (!*out) return sf_app_error(2, "--out DIR is required");
  if (*nin == 0) {
    sf_app_error(2, "no %s given", *aggregate ? "fit directories" : "CG.csv inputs");
    sf_opt_usage(&cmd, stderr);
    return 2;
  }
  return SF_OPT_CONTINUE;
}

int sf_cmd_fit(int argc, char **argv) {
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  const char *out = NULL;
  int plot = 1, quiet = 0, aggregate = 0, nin = 0;
  sf_analysis_boot_opts bo = {0, 1, 0, 0.9};
  const char **in = calloc((size_t)argc + 1, sizeof *in);
  if (!in) return sf_app_error(1, "out of memory");
  int rc = fit_parse(argc, argv, &o, &bo, &out, &plot, &quiet, &aggregate, in, &nin);
  if (rc != SF_OPT_CONTINUE) {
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
  if (st == SF_OK) st = sf_analysis_fit_assess(d, &lin, &q);
  if (st == SF_OK) st = sf_analysis_write_fit(out, d, &o, &b, &lin, &q, plot);
  if (st == SF_OK && !quiet) print_summary(d, &lin, &q, out);
  if (st == SF_OK && bo.n > 0) st = run_bootstrap(in, nin, &o, &bo, out, quiet);
  rc = st == SF_OK ? 0 : sf_app_fail();
  sf_analysis_bins_free(&b);
  sf_analysis_data_destroy(&d);
  free(in);
  return rc;
}

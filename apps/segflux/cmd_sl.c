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
#include "options.h"
#include "segflux/analysis.h"
#include "segflux/json.h"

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

/* What `segflux sl` was asked for (sf_cmd_sl's options). */
typedef struct sl_args {
  const char *out;
  double Rmin, Rmax, Rstep, E, MN, K, klt;
  int nc, fit, per_ratio, robust, plot, quiet, scale_ds, preset, weights;
} sl_args;

static int sl_parse(int argc, char **argv, sl_args *a, sf_analysis_opts *o, const char **in, int *nin) {
  const sf_opt opts[] = {
      {.name = "model options:", .kind = SF_OPT_HEADING},
      {.name = "--preset",
       .kind = SF_OPT_CHOICE,
       .target = &a->preset,
       .arg = "P",
       .choices = "paper|sl88",
       .help = "paper (Ebar 0.477, M/N 0.781, k_av 0.466; default) or sl88 (0.701, 0.6, 0.712)"},
      {.name = "--Ebar",
       .kind = SF_OPT_NUM,
       .target = &a->E,
       .arg = "E",
       .help = "mean void ratio, in (E_m, 1], E_m = 2/sqrt(3) - 1"},
      {.name = "--MN", .kind = SF_OPT_NUM, .target = &a->MN, .arg = "M", .help = "M/N in [0.5, 2]"},
      {.name = "--kav", .kind = SF_OPT_NUM, .target = &a->K, .arg = "K", .help = "k_av in [0.466, 0.765]"},
      {.name = "--klt", .kind = SF_OPT_NUM, .target = &a->klt, .arg = "K", .help = "k_LT (default 1; fixed in fits)"},
      {.name = "--scale",
       .kind = SF_OPT_CHOICE,
       .target = &a->scale_ds,
       .arg = "S",
       .choices = "dl|ds",
       .help = "dl (default: w_p = d_l gammadot (...) as eq. (1) prints it) or ds"},
      {.name = "grid options:", .kind = SF_OPT_HEADING},
      {.name = "--R-min",
       .kind = SF_OPT_NUM,
       .target = &a->Rmin,
       .label = "--R-min R, --R-max R",
       .help = "size-ratio range (default 1 to 3)"},
      {.name = "--R-max", .kind = SF_OPT_NUM, .target = &a->Rmax, .arg = "R"},
      {.name = "--R-step", .kind = SF_OPT_NUM, .target = &a->Rstep, .arg = "H", .help = "step in R (default 0.1)"},
      {.name = "--nc",
       .kind = SF_OPT_INT,
       .target = &a->nc,
       .arg = "N",
       .lo = 3,
       .hi = 100000,
       .help = "points in c_s on [0, 1] (default 101)"},
      {.name = "fit options:", .kind = SF_OPT_HEADING},
      {.name = "--fit", .kind = SF_OPT_FLAG, .target = &a->fit, .help = "fit to the CG.csv inputs"},
      {.name = "--no-per-ratio",
       .kind = SF_OPT_CLEAR,
       .target = &a->per_ratio,
       .help = "fit all size ratios together only"},
      {.name = "--robust",
       .kind = SF_OPT_FLAG,
       .target = &a->robust,
       .help = "bisquare-reweighted fit (default: plain least squares, as the paper)"},
      {.name = "--gammadot-min",
       .kind = SF_OPT_NUM,
       .target = &o->gammadot_min,
       .arg = "G",
       .label = "--gammadot-min G, --weights W, --skip-nan, --bin-width W, --c-min C",
       .help = "as for segflux fit"},
      {.name = "--weights", .kind = SF_OPT_CHOICE, .target = &a->weights, .arg = "W", .choices = "unit|count|samples"},
      {.name = "--skip-nan", .kind = SF_OPT_FLAG, .target = &o->skip_nan},
      {.name = "--bin-width", .kind = SF_OPT_NUM, .target = &o->bin_width, .arg = "W"},
      {.name = "--c-min", .kind = SF_OPT_NUM, .target = &o->c_min, .arg = "C"},
      {.name = "--out", .kind = SF_OPT_STR, .target = &a->out, .arg = "DIR", .help = "output directory (created)"},
      {.name = "--no-plot",
       .kind = SF_OPT_CLEAR,
       .target = &a->plot,
       .help = "write the gnuplot scripts but do not run gnuplot"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = &a->quiet, .help = "print errors and warnings only"},
      {.kind = SF_OPT_END}};
  const sf_opt_cmd cmd = {
      .name = "sl",
      .synopsis =
          "usage: segflux sl --out DIR [model options] [grid options]\n"
          "       segflux sl --fit CG.csv... --out DIR [fit options]\n",
      .description =
          "Evaluates the Savage-Lun (1988) segregation model, eqs. (1)-(3) of the paper, on a grid of c_s and R\n"
          "(sl_grid.csv, sl_peaks.csv with the range of c_s,peak and Phi_max over the paper's parameter box,\n"
          "sl.json, figures), or fits {Ebar, M/N, k_av} (k_LT fixed) to coarse-graining tables of size-bidisperse\n"
          "flows, all size ratios together and each alone (sl_fit.json, tables, figures; docs/analysis.md).\n",
      .width = 20,
      .max_pos = -1,
      .opts = opts};
  const int st = sf_opt_parse(&cmd, argc, argv, in, nin);
  if (st != SF_OPT_CONTINUE) return st;
  static const sf_analysis_weights wmap[] = {SF_ANALYSIS_W_UNIT, SF_ANALYSIS_W_COUNT, SF_ANALYSIS_W_SAMPLES};
  if (a->weights >= 0) o->weights = wmap[a->weights];
  if (!a->out) return sf_app_error(2, "--out DIR is required");
  if (a->fit && *nin == 0) return sf_app_error(2, "--fit needs CG.csv inputs");
  if (!a->fit && *nin > 0) return sf_app_error(2, "inputs given without --fit ('%s')", in[0]);
  if (!(a->Rstep > 0)) return sf_app_error(2, "--R-step must be positive");
  return SF_OPT_CONTINUE;
}

int sf_cmd_sl(int argc, char **argv) {
  sf_sl_params p;
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  sl_args a = {.Rmin = 1.0,
               .Rmax = 3.0,
               .Rstep = 0.1,
               .E = NAN,
               .MN = NAN,
               .K = NAN,
               .klt = 1.0,
               .nc = 101,
               .per_ratio = 1,
               .plot = 1,
               .weights = -1};
  int nin = 0;
  const char **in = calloc((size_t)argc + 1, sizeof *in);
  if (!in) return sf_app_error(1, "out of memory");
  const int rc = sl_parse(argc, argv, &a, &o, in, &nin);
  if (rc != SF_OPT_CONTINUE) {
    free(in);
    return rc;
  }
  if (a.preset == 1)
    sf_sl_params_sl88(&p);
  else
    sf_sl_params_paper(&p);
  const char *out = a.out;
  double Rmin = a.Rmin, Rmax = a.Rmax;
  const double Rstep = a.Rstep, E = a.E, MN = a.MN, K = a.K, klt = a.klt;
  const int nc = a.nc, fit = a.fit, per_ratio = a.per_ratio, robust = a.robust, plot = a.plot, quiet = a.quiet,
            scale_ds = a.scale_ds;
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

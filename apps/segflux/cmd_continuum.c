/* `segflux continuum CONFIG --out DIR`: the advection-diffusion-segregation model of the
 * bounded heap (docs/continuum.md). Loads the INI configuration, solves steady (marching in
 * x) or transient, and writes the field (CSV, VTK, PNG), the deposition profile (CSV, PNG)
 * and a summary; --compare runs the paper's c_inlet = 0.2, 0.5, 0.8 comparison of the linear
 * and quadratic segregation velocities, --convergence a grid-convergence study in x and z. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "options.h"
#include "segflux/continuum.h"

typedef struct hist_ctx {
  FILE *f;
  long every;
} hist_ctx;

static sf_status on_step(const sf_ads *a, void *ctx) {
  hist_ctx *h = ctx;
  if (h->f && (a->steps % h->every == 0 || a->t >= a->par.t_end * (1 - 1e-12)))
    fprintf(h->f, "%.10g,%.12g,%.12g,%.12g,%.6e,%.3e\n", a->t, a->inventory, a->fed, a->deposited, a->last_change,
            a->mass_rel_err);
  return SF_OK;
}

/* A DEM deposition profile: a profile CSV (x and c_s, c_H, c_dep or c), or a coarse-graining
 * table of `segflux cg` / in-situ CG, whose deposition (c of the lowest flowing bin of each
 * column) is taken as sf_ads_from_cg does for --from. */
static sf_status read_dem(const char *path, sf_ads_profile *prof) {
  if (sf_ads_profile_read(path, prof) == SF_OK) return SF_OK;
  char first[1024];
  snprintf(first, sizeof first, "%s", sf_error_message());
  sf_error_clear();
  sf_ads_params scratch;
  sf_ads_params_default(&scratch);
  if (sf_ads_from_cg(path, &scratch, prof) == SF_OK) return SF_OK;
  sf_error_clear();
  return SF_ERROR(SF_EFORMAT, "%s (nor is it a coarse-graining table)", first);
}

static const char *model_text(const sf_ads *a, char *buf, size_t n) {
  const sf_ads_params *p = &a->par;
  if (p->seg == SF_ADS_SEG_LINEAR) snprintf(buf, n, "linear w_p (S = %.4g mm)", a->Ssc * 1e3);
  else if (p->seg == SF_ADS_SEG_QUADRATIC) snprintf(buf, n, "quadratic w_p (A_l = %.4g, B_l = %.4g)", p->A_l, p->B_l);
  else if (p->seg == SF_ADS_SEG_SL)
    snprintf(buf, n, "Savage-Lun w_p (Ebar = %.4g, M/N = %.4g, k_av = %.4g, k_LT = %.4g, %s scale)", p->sl.Ebar, p->sl.MN,
             p->sl.kav, p->sl.klt, p->sl.scale_ds ? "d_s" : "d_l");
  else snprintf(buf, n, "no segregation");
  return buf;
}

/* --dem FILE or --dem CIN=FILE (CIN one of 0.2, 0.5, 0.8): an option-table converter. */
typedef struct dem_args {
  const char *single, *by[3];
} dem_args;

static int parse_dem(const char *v, void *target) {
  dem_args *d = target;
  const char *eq = strchr(v, '=');
  if (!eq) {
    d->single = v;
    return 1;
  }
  static const char *keys[3] = {"0.2", "0.5", "0.8"};
  for (int m = 0; m < 3; m++)
    if ((size_t)(eq - v) == strlen(keys[m]) && !strncmp(v, keys[m], (size_t)(eq - v))) {
      d->by[m] = eq + 1;
      return 1;
    }
  return 0;
}

typedef struct ct_args {
  const char *config, *out, *from, *fit, *slfit;
  int compare, convergence, plot, quiet, nx, nz, levels, model, kin;
  dem_args dem;
} ct_args;

static int ct_parse(int argc, char **argv, ct_args *a) {
  const sf_opt opts[] = {
      {.name = "--out", .kind = SF_OPT_STR, .target = &a->out, .arg = "DIR", .help = "output directory (created)"},
      {.name = "--compare",
       .kind = SF_OPT_FLAG,
       .target = &a->compare,
       .help =
           "run c_inlet = 0.2, 0.5, 0.8 with the linear and the quadratic segregation\nvelocity (steady; needs A_l and "
           "B_l or fit in [segregation]), and with\nSavage-Lun too when its parameters or sl_fit are given"},
      {.name = "--fit",
       .kind = SF_OPT_STR,
       .target = &a->fit,
       .arg = "FILE",
       .help = "quadratic A_l, B_l from a fit.json of `segflux fit` (overrides the config)"},
      {.name = "--sl-fit",
       .kind = SF_OPT_STR,
       .target = &a->slfit,
       .arg = "FILE",
       .help =
           "Savage-Lun parameters from an sl_fit.json of `segflux sl --fit` (the fit at\nthis R when the file has one, "
           "else its global fit; overrides the config)"},
      {.name = "--model",
       .kind = SF_OPT_CHOICE,
       .target = &a->model,
       .arg = "M",
       .choices = "none|linear|quadratic|savage-lun",
       .help = "segregation model: none, linear, quadratic or savage-lun (overrides the config)"},
      {.name = "--from",
       .kind = SF_OPT_STR,
       .target = &a->from,
       .arg = "CG.csv",
       .help = "take L, delta, q, alpha and c_inlet from a coarse-graining CSV of a DEM run\n(segflux cg), and its "
               "deposition profile as the DEM overlay"},
      {.name = "--kinematics",
       .kind = SF_OPT_CHOICE,
       .target = &a->kin,
       .arg = "K",
       .choices = "exponential|measured",
       .help = "exponential (the profiles of Fan et al.) or measured: u and gammadot per bin\nof the --from table, "
               "mass-consistent, w from continuity (overrides the config)"},
      {.name = "--dem",
       .kind = SF_OPT_FUNC,
       .target = &a->dem,
       .arg = "FILE",
       .fn = parse_dem,
       .expects = "FILE or CIN=FILE with CIN = 0.2, 0.5 or 0.8",
       .help =
           "DEM deposition profile (CSV with columns x and c_s or c_H, or a CG table of\nsegflux cg) to overlay and "
           "compare; with --compare give it per inlet as\n--dem 0.2=FILE (repeatable)"},
      {.name = "--convergence",
       .kind = SF_OPT_FLAG,
       .target = &a->convergence,
       .help = "grid-convergence study along x (nz fixed) and z (nx fixed), from the\nconfigured grid: writes "
               "convergence_x.csv and convergence_z.csv"},
      {.name = "--levels",
       .kind = SF_OPT_INT,
       .target = &a->levels,
       .arg = "N",
       .lo = 2,
       .hi = SF_ADS_CONV_MAX,
       .help = "refinement levels for --convergence (default 4, at most 8)"},
      {.name = "--nx",
       .kind = SF_OPT_INT,
       .target = &a->nx,
       .label = "--nx N, --nz N",
       .lo = 2,
       .hi = 1000000,
       .help = "override [grid] nx and nz"},
      {.name = "--nz", .kind = SF_OPT_INT, .target = &a->nz, .arg = "N", .lo = 2, .hi = 100000},
      {.name = "--no-plot",
       .kind = SF_OPT_CLEAR,
       .target = &a->plot,
       .help = "do not run gnuplot (the .gp scripts are still written)"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = &a->quiet, .help = "print errors and warnings only"},
      {.kind = SF_OPT_END}};
  const sf_opt_cmd cmd = {
      .name = "continuum",
      .synopsis = "usage: segflux continuum CONFIG --out DIR [options]\n",
      .description =
          "Solves the continuum advection-diffusion-segregation model of the bounded heap described by the\n"
          "INI file CONFIG (docs/continuum.md) and writes field.csv, field.vtk, field.png, deposition.csv,\n"
          "deposition.png and summary.json (history.csv in transient mode) in DIR.\n",
      .width = 16,
      .max_pos = 1,
      .pos_name = "CONFIG",
      .opts = opts};
  const char *pos[1] = {NULL};
  int npos = 0;
  const int st = sf_opt_parse(&cmd, argc, argv, pos, &npos);
  if (st != SF_OPT_CONTINUE) return st;
  a->config = pos[0];
  if (!a->config || !a->out) {
    if (!a->config)
      sf_app_error(2, "no CONFIG given");
    else
      sf_app_error(2, "--out DIR is required");
    sf_opt_usage(&cmd, stderr);
    return 2;
  }
  return SF_OPT_CONTINUE;
}

/* The options that cannot go together; 0 or the exit status. */
static int ct_check(const ct_args *ca) {
  const char *const *dem_by = ca->dem.by;
  if (ca->compare && ca->convergence) {
    return sf_app_error(2, "give --compare or --convergence, not both");
  }
  if (ca->compare && ca->dem.single) {
    return sf_app_error(2, "with --compare give the DEM profiles per inlet: --dem 0.2=FILE");
  }
  if (!ca->compare && (dem_by[0] || dem_by[1] || dem_by[2])) {
    return sf_app_error(2, "--dem CIN=FILE is for --compare; give --dem FILE for one run");
  }
  return 0;
}

/* The model's parameters: CONFIG, then the options over it (--kin, --from with its kinematics
 * and, for a single run without --dem, its deposition in *one: *from_dep; --nx, --nz, --fit,
 * --sl-fit, --model); 0 or the exit status. */
static int ct_params(const ct_args *ca, sf_ads_params *par, sf_ads_profile *one, int *from_dep) {
  const char *from = ca->from;
  if (sf_ads_config_load(ca->config, par) != SF_OK) return sf_app_fail();
  *from_dep = 0;
  if (ca->kin >= 0) par->kin = (sf_ads_kin)ca->kin;
  if (par->kin == SF_ADS_KIN_MEASURED && !from) {
    fprintf(stderr, "segflux continuum: error: measured kinematics need the run's CG table: --from CG.csv\n");
    return 2;
  }
  if (from) {
    snprintf(par->kin_cg, sizeof par->kin_cg, "%s", from);
    const int want_dep = !(ca->dem.single || ca->compare);
    if (sf_ads_from_cg(from, par, want_dep ? one : NULL) != SF_OK) return sf_app_fail();
    *from_dep = want_dep;
    if (!ca->quiet)
      printf(
          "segflux continuum: kinematics from %s: L = %.4g m, delta = %.4g m, q = %.4g m^2/s, alpha = %.2f deg, "
          "c_inlet = %.3g\n",
          from, par->L, par->delta, par->q, par->alpha * 180.0 / 3.14159265358979323846, par->c_inlet);
  }
  if (ca->nx) par->nx = ca->nx;
  if (ca->nz) par->nz = ca->nz;
  if (ca->fit) {
    if (sf_ads_fit_load(ca->fit, &par->A_l, &par->B_l) != SF_OK) return sf_app_fail();
    if (!(par->A_l >= 0.0 && par->A_l + par->B_l >= 0.0)) {
      return sf_app_error(1, "%s: A_l = %g, B_l = %g: need A_l >= 0 and A_l + B_l >= 0", ca->fit, par->A_l, par->B_l);
    }
  }
  if (ca->slfit) {
    if (par->kind != SF_ADS_SIZE) {
      return sf_app_error(1, "--sl-fit: Savage-Lun is for size-bidisperse mixtures");
    }
    double Ru;
    if (sf_ads_slfit_load(ca->slfit, par->d_l / par->d_s, &par->sl, &Ru) != SF_OK) return sf_app_fail();
    par->have_sl = 1;
    if (!ca->quiet)
      printf("segflux continuum: Savage-Lun parameters from %s (%s): Ebar = %.4g, M/N = %.4g, k_av = %.4g\n", ca->slfit,
             isfinite(Ru) ? "its fit at this R" : "its global fit", par->sl.Ebar, par->sl.MN, par->sl.kav);
  }
  if (ca->model >= 0) {
    static const sf_ads_seg segs[] = {SF_ADS_SEG_NONE, SF_ADS_SEG_LINEAR, SF_ADS_SEG_QUADRATIC, SF_ADS_SEG_SL};
    par->seg = segs[ca->model];
    if (par->seg == SF_ADS_SEG_SL) par->have_sl = 1;
  }
  return 0;
}

/* --compare: the paper's three inlets with each w_p model, against the DEM profiles given. */
static sf_status ct_compare(const ct_args *ca, const sf_ads_params *par, sf_ads_profile dem[3]) {
  const sf_ads_profile *dp[3] = {NULL, NULL, NULL};
  for (int k = 0; k < 3; k++)
    if (ca->dem.by[k]) {
      SF_CHECK(read_dem(ca->dem.by[k], &dem[k]));
      dp[k] = &dem[k];
    }
  sf_ads_compare_row rows[SF_ADS_COMPARE_MAX];
  int nrows = 0;
  const double t0 = sf_time_now();
  SF_CHECK(sf_ads_compare(par, ca->out, dp, ca->plot, rows, &nrows));
  if (ca->quiet) return SF_OK;
  printf("segflux continuum: comparison, grid %d x %d, %.3f s\n", par->nx, par->nz, sf_time_now() - t0);
  printf("%8s %10s %12s %10s %10s %10s %10s %10s\n", "c_inlet", "model", "mass_err", "dep_mean", "l1_other",
         "max_other", "l1_dem", "max_dem");
  for (int r = 0; r < nrows; r++) {
    printf("%8.1f %10s %12.3e %10.4f %10.4f %10.4f", rows[r].c_inlet,
           rows[r].model == SF_ADS_SEG_QUADRATIC ? "quadratic"
           : rows[r].model == SF_ADS_SEG_SL      ? "savage-lun"
                                                 : "linear",
           rows[r].mass_rel_err, rows[r].c_dep_mean, rows[r].l1_vs_other, rows[r].linf_vs_other);
    if (isfinite(rows[r].l1_vs_dem))
      printf(" %10.4f %10.4f\n", rows[r].l1_vs_dem, rows[r].linf_vs_dem);
    else
      printf(" %10s %10s\n", "-", "-");
  }
  printf(
      "segflux continuum: outputs in %s (compare_summary.csv, compare_deposition.csv, compare.png, one "
      "directory per run)\n",
      ca->out);
  return SF_OK;
}

/* --convergence: grid-convergence studies along x and along z. */
static sf_status ct_convergence(const ct_args *ca, const sf_ads_params *par) {
  SF_CHECK(sf_mkdir_p(ca->out));
  for (int ax = 0; ax < 2; ax++) {
    const char axis = ax ? 'z' : 'x';
    sf_ads_conv cv;
    SF_CHECK(sf_ads_convergence(par, axis, ca->levels, 2, &cv));
    char path[SF_ADS_PATH_LEN + 64];
    snprintf(path, sizeof path, "%s/convergence_%c.csv", ca->out, axis);
    SF_CHECK(sf_ads_write_convergence_csv(&cv, par, path));
    if (!ca->quiet) {
      printf("segflux continuum: convergence along %c (%s in x, %s in z; reference %d cells)\n", axis,
             par->xscheme == SF_ADS_X_TVD ? "tvd" : "upwind", par->zscheme == SF_ADS_Z_HYBRID ? "hybrid" : "upwind",
             cv.ref_n);
      printf("%8s %12s %8s %12s %8s %10s\n", axis == 'x' ? "nx" : "nz", "err_field", "order", "err_dep", "order",
             "mass_err");
      for (int l = 0; l < cv.levels; l++)
        printf("%8d %12.4e %8.3f %12.4e %8.3f %10.2e\n", cv.n[l], cv.err_field[l], cv.order_field[l], cv.err_dep[l],
               cv.order_dep[l], cv.mass_rel_err[l]);
    }
  }
  if (!ca->quiet) printf("segflux continuum: outputs in %s (convergence_x.csv, convergence_z.csv)\n", ca->out);
  return SF_OK;
}

/* The summary lines of a single run (against the DEM deposition one when dem is set). */
static sf_status ct_print_run(const sf_ads *a, const sf_ads_params *par, const char *dem, const sf_ads_profile *one,
                              const char *out) {
  char mt[128];
  if (par->kind == SF_ADS_SIZE)
    printf("segflux continuum: size-bidisperse, R = %.4g, c_s,inlet = %.4g, %s, %s\n", a->R, par->c_inlet,
           model_text(a, mt, sizeof mt), par->D > 0 ? "constant D" : "D = C_D gammadot dbar^2");
  else
    printf("segflux continuum: density-bidisperse, R_D = %.4g, c_H,inlet = %.4g, %s, %s\n", a->R, par->c_inlet,
           model_text(a, mt, sizeof mt), par->D > 0 ? "constant D" : "D = C_D gammadot dbar^2");
  printf("segflux continuum: grid %d x %d (%s in x, %s in z), ", par->nx, par->nz,
         par->xscheme == SF_ADS_X_TVD ? (par->limiter == SF_ADS_LIM_VANALBADA ? "tvd/vanalbada" : "tvd/vanleer")
                                      : "upwind",
         par->zscheme == SF_ADS_Z_HYBRID ? "hybrid" : "upwind");
  if (par->mode == SF_ADS_TRANSIENT)
    printf("transient to t = %.4g s: %ld steps, last max change %.3g, %ld Newton iterations, %.3f s\n", a->t, a->steps,
           a->last_change, a->newton_its, a->solve_seconds);
  else
    printf("steady: %d sweep(s), %ld Newton iterations, %.3f s\n", a->sweeps, a->newton_its, a->solve_seconds);
  printf(
      "segflux continuum: Lambda = %.4g, Pe = %.4g; c in [%.4g, %.4g]; fed %.6g m2/s, deposited %.6g m2/s, "
      "relative balance error %.2e\n",
      a->Lambda, a->Pe, a->c_min, a->c_max, a->fed, a->deposited, a->mass_rel_err);
  if (par->kin == SF_ADS_KIN_MEASURED)
    printf(
        "segflux continuum: measured kinematics from %s (w from continuity): measured flux rescaled to q (1 - x/L) "
        "by %.4f..%.4f, %d face(s) with the exponential profile\n",
        par->kin_cg, a->kin.scale_min, a->kin.scale_max, a->kin.fallback_faces);
  if (dem) {
    double l1, linf;
    int used;
    SF_CHECK(sf_ads_profile_diff(a, one, &l1, &linf, &used));
    printf("segflux continuum: against the DEM deposition (%d points): mean |diff| %.4f, max %.4f\n", used, l1, linf);
  }
  printf("segflux continuum: outputs in %s\n", out);
  return SF_OK;
}

/* The transient history, history.csv, opened in hf, its rows every hc->every steps (at most
 * about 10000 rows). */
static sf_status ct_open_history(const char *out, const sf_ads_params *par, sf_afile *hf, hist_ctx *hc) {
  char hpath[SF_ADS_PATH_LEN + 64];
  snprintf(hpath, sizeof hpath, "%s/history.csv", out);
  SF_CHECK(sf_afile_open(hf, hpath, "w"));
  hc->f = hf->fp;
  const double nsteps = ceil(par->t_end / par->dt);
  hc->every = nsteps > 10000 ? (long)(nsteps / 10000) : 1;
  fprintf(hc->f, "# segflux continuum transient history; inventory in m2 (per unit span), fluxes in m2/s\n");
  fprintf(hc->f, "t,inventory,fed,deposited,max_change,mass_rel_err\n");
  return SF_OK;
}

/* One run: solve, write the outputs (with the DEM deposition: --dem FILE, or the --from CG
 * table's when from_dep), print the summary. */
static sf_status ct_single(const ct_args *ca, const sf_ads_params *par, sf_ads_profile *one, int from_dep) {
  const char *dem = ca->dem.single, *out = ca->out;
  if (dem) SF_CHECK(read_dem(dem, one));
  if (from_dep) dem = ca->from; /* the CG file's deposition is the overlay */
  sf_ads *a = NULL;
  sf_afile hf = {0};
  hist_ctx hc = {NULL, 1};
  sf_status st = sf_ads_create(&a);
  if (st == SF_OK) {
    a->par = *par;
    st = sf_ads_setup(a);
  }
  if (st == SF_OK) st = sf_mkdir_p(out);
  if (st == SF_OK && par->mode == SF_ADS_TRANSIENT) st = ct_open_history(out, par, &hf, &hc);
  if (st == SF_OK) st = sf_ads_solve(a, on_step, &hc);
  if (st == SF_OK && hc.f) {
    hc.f = NULL;
    st = sf_afile_commit(&hf);
  }
  if (st == SF_OK) st = sf_ads_write_outputs(a, out, ca->plot, dem ? one : NULL);
  if (st == SF_OK && !ca->quiet) st = ct_print_run(a, par, dem, one, out);
  if (st != SF_OK && hf.fp) sf_afile_abort(&hf);
  sf_ads_destroy(&a);
  return st;
}

int sf_cmd_continuum(int argc, char **argv) {
  ct_args ca = {.plot = 1, .levels = 4, .model = -1, .kin = -1};
  int rc = ct_parse(argc, argv, &ca);
  if (rc != SF_OPT_CONTINUE) return rc;
  rc = ct_check(&ca);
  if (rc != 0) return rc;
  if (ca.quiet) sf_log_set_level(SF_LOG_WARN);
  sf_ads_params par;
  sf_ads_profile dem[3], one;
  memset(dem, 0, sizeof dem);
  memset(&one, 0, sizeof one);
  int from_dep = 0;
  rc = ct_params(&ca, &par, &one, &from_dep);
  if (rc == 0) {
    const sf_status st = ca.compare       ? ct_compare(&ca, &par, dem)
                         : ca.convergence ? ct_convergence(&ca, &par)
                                          : ct_single(&ca, &par, &one, from_dep);
    rc = st == SF_OK ? 0 : sf_app_fail();
  }
  for (int k = 0; k < 3; k++) sf_ads_profile_free(&dem[k]);
  sf_ads_profile_free(&one);
  return rc;
}

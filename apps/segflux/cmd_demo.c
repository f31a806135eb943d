/* `segflux demo [--out DIR]`: the whole system on one reduced bounded heap study, particles
 * to fluxes to continuum, with a report (docs/demo.md).
 *
 * Stages, each resumable (a finished stage is skipped when the demo is run again with the same
 * DIR; an interrupted heap run continues from its checkpoint):
 *   1. three DEM bounded heaps at R = 2.2 (d_s = 2 mm, d_l = 4.4 mm, q = 40 cm^2/s) for
 *      c_inlet = 0.2, 0.5, 0.8 (`segflux run`, in-situ coarse-graining from the steady state);
 *   2. the segregation-velocity fits on the three CG tables (`segflux fit`);
 *   3. the Savage-Lun model evaluated (`segflux sl`) and fitted (`segflux sl --fit`);
 *   4. the continuum model with the linear, quadratic and fitted Savage-Lun w_p, kinematics
 *      measured from the three runs' CG (mean L, delta, q, alpha), compared with the DEM
 *      depositions (the library's sf_ads_compare, as `segflux continuum --compare`);
 *   5. DIR/report.md and a self-contained DIR/report.html with the figures, compared with the
 *      paper (A_l = 0.29, B_l = -0.22 at R = 2.2, c_s,peak 0.35-0.38).
 * The stages call the subcommands' entry points in this process, so their progress lines and
 * messages are what a user sees running them by hand. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "commands.h"
#include "options.h"
#include "report.h"
#include "segflux/continuum.h"
#include "segflux/gnuplot.h"
#include "segflux/json.h"
#include "segflux/version.h"

/* DIR is at most 3000 characters (checked), every path built from it fits its buffer */
#pragma GCC diagnostic ignored "-Wformat-truncation"

#define NCASE 3
static const double cins[NCASE] = {0.2, 0.5, 0.8};

typedef struct demo_scale {
  const char *name;
  double W_dl, T_dl, q_cm2, t_after, t_end, cg_dt;
  double est_min; /* estimated minutes for the three heaps on 2 cores (the AMD EPYC machine) */
  double tol;     /* steady_tol_x and _t (0: the defaults) */
} demo_scale;

static const demo_scale scales[] = {
    /* measured 2026-12-18 on the 2-vCPU AMD EPYC machine (family 26), quiet, 2 threads, at cedf0bd
     * (each thread keeps its particles): the three heaps 523 s (1.355e10 particle-steps, 2.59e7 per
     * second), the whole demo 530 s (1583 s on the same kind of machine before the last speed-ups) */
    {"demo", 40, 6, 40, 1.5, 6.0, 0.02, 9, 0},
    /* 35 min measured on an Intel machine, scaled by the AMD demo's 1583 / 1001 s and then by the
     * demo's speed-up since (1574 -> 523 s for the heaps): an estimate */
    {"reduced", 50, 6, 40, 2.0, 8.0, 0.02, 18, 0},
    /* the paper's heap (W = 200 d_l) as examples/paper/base-size.ini: 10 s of averaging, CG every 0.05 s.
     * Estimate: `segflux sweep examples/paper/size.ini --dry-run` gives 6.85e10 + 1.36e11 + 2.04e11 =
     * 4.09e11 particle-steps for R2.2_ds2q40; at the demo's 2.59e7 per second on the AMD machine that is
     * 1.58e4 s = 263 min (bench/README.md, session 14, brackets it by 3.5-5.1 h). */
    {"paper", 200, 6, 40, 10.0, 60.0, 0.05, 263, 0},
    /* too small for a real steady state: declared after one window with loose tolerances */
    {"tiny", 20, 4, 20, 0.4, 2.5, 0.02, 2, 10},
};

/* Call a subcommand entry point with a printf-built, space-separated argument list (no
 * argument contains a space: the paths are built here from DIR, which is checked). */
static int call(int (*fn)(int, char **), const char *fmt, ...) {
  char line[16384];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  char *argv[128];
  int argc = 0;
  for (char *t = strtok(line, " "); t && argc < 127; t = strtok(NULL, " ")) argv[argc++] = t;
  argv[argc] = NULL;
  sf_error_clear();
  fflush(stdout);
  const char *me = sf_app_command();
  const int rc = fn(argc, argv);
  sf_app_set_command(me); /* errors after the call are the demo's */
  fflush(stdout);
  return rc;
}

static int exists(const char *fmt, ...) {
  char p[8192];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(p, sizeof p, fmt, ap);
  va_end(ap);
  struct stat st;
  return stat(p, &st) == 0 && st.st_size > 0;
}

static void stage(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  putchar('\n');
  sf_app_vstamp("segflux demo", fmt, ap);
  va_end(ap);
}

static sf_status write_heap_ini(const char *dir, const demo_scale *s, double cin, int mixed, int real) {
  char path[4200];
  snprintf(path, sizeof path, "%s/heap.ini", dir);
  char tol[128] = "";
  if (s->tol > 0)
    snprintf(tol, sizeof tol, "; loose steadiness tolerances: this heap is too small for a true steady state\n"
                              "steady_tol_x = %g\nsteady_tol_t = %g\n", s->tol, s->tol);
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  fprintf(af.fp,
          "; segflux demo (%s scale): bounded heap, R = 2.2, c_inlet = %.1f. Written by `segflux demo`;\n"
          "; run it alone with `segflux run %s`. Keys: docs/config.md, docs/heap.md.\n"
          "[heap]\nmode = size\nd_s = 2 mm\nd_l = 4.4 mm\nW = %g dl\nT = %g dl\nslope = 20\nq = %g cm2/s\n"
          "c_inlet = %.1f\n"
          "; stop %g s after the steady state (uniform, constant rise velocity), at the latest at t_end\n"
          "t_end = %g\nt_after_steady = %g\nseed = %d\n%s"
          "[run]\n; the feed's impacts compress the paper's soft contacts (t_c = 1 ms) by 15-20 %% of d_s\n"
          "max_overlap = 0.3\n%s"
          "[output]\ndir = %s\n; in-situ coarse-graining from the steady state on\ncg_interval = %g\n"
          "; a few dumps and ParaView frames of the steady heap\ndump_interval = %g\ndump_start = steady\n"
          "vtk_interval = %g\nthermo_every = 4000\n",
          s->name, cin, path, s->W_dl, s->T_dl, s->q_cm2, cin, s->t_after, s->t_end, s->t_after,
          100 * real + 1 + (int)(10 * cin), tol,
          mixed ? "; the opt-in single-precision contact law (segflux demo --precision mixed, docs/precision.md)\n"
                  "precision = mixed\n"
                : "",
          dir, s->cg_dt, s->t_after / 3.0, s->t_after / 3.0);
  return sf_afile_commit(&af);
}

/* A run is done when its run.json says completed and its CG table exists. */
static int heap_done(const char *dir) {
  char p[4200];
  snprintf(p, sizeof p, "%s/run.json", dir);
  sf_json *j = NULL;
  if (sf_json_load(p, &j) != SF_OK) {
    sf_error_clear();
    return 0;
  }
  double c = 0;
  const int ok = sf_json_number(j, "completed", &c) && c == 1.0;
  sf_json_destroy(&j);
  return ok && exists("%s/cg/cg.csv", dir);
}

/* Gnuplot picture of the last dump of a heap run: particles in the x-z plane coloured by
 * species. */
static void heap_picture(const char *dir, int plot, const char *png) {
  char p[4300];
  snprintf(p, sizeof p, "%s/heap.gp", dir);
  FILE *f = fopen(p, "w");
  if (!f) return;
  fprintf(f,
          "# last dump of the heap run: small (blue) and large (orange) particles of the front layer, x-z plane\n"
          "dumps = system('ls -1 dump.*.lammpstrj 2>/dev/null | sort -t. -k2 -n | tail -1')\n"
          "if (strlen(dumps) == 0) exit\n"
          "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size 1000,800 font ',10'\n} else {\n"
          "  set terminal png size 1000,800\n}\n"
          "set output '%s'\nset size ratio -1\nset xlabel 'x (m)'\nset ylabel 'z (m)'\nunset key\n"
          "set title sprintf('%s', dumps)\n"
          "set style fill solid 1.0 noborder\n"
          "# the particles that touch the front wall's layer (y < d_l), as seen through a glass front wall\n"
          "front(y) = y < 0.0044\n"
          "plot dumps every ::9 using 3:($2 == 2 && front($4) ? $5 : 1/0):12 with circles lc rgb '#ff7f0e', \\\n"
          "     dumps every ::9 using 3:($2 == 1 && front($4) ? $5 : 1/0):12 with circles lc rgb '#1f77b4'\n",
          png, "bounded heap, last frame (%s), front layer (y < d_l): small blue, large orange");
  fclose(f);
  if (plot) {
    int ran;
    sf_gnuplot_run(dir, "heap.gp", "heap picture", &ran);
    sf_error_clear();
  }
}

static void fmt(char *b, size_t n, const char *f, double v) {
  if (isfinite(v)) snprintf(b, n, f, v);
  else snprintf(b, n, "-");
}

static double jnum(const sf_json *j, const char *path) {
  double v = NAN;
  if (!j || !sf_json_number(j, path, &v)) return NAN;
  return v;
}

static const char *jstr(const sf_json *j, const char *path, const char *dflt) {
  const char *s = NULL;
  if (!j || !sf_json_string(j, path, &s)) return dflt;
  return s;
}

/* What a fit status (src/analysis/an_check.c) means for the numbers next to it. */
static const char *status_meaning(const char *st) {
  if (!strcmp(st, "ok")) return "converged inside its bounds, residuals comparable to the quadratic fit's";
  if (!strcmp(st, "poor"))
    return "converged, but its residuals are more than 1.5 times the quadratic fit's: the model does not describe "
           "these data, and numbers derived from it (peak, flux) are not measurements";
  if (!strcmp(st, "at_bound"))
    return "a parameter ended on the bound of its allowed range: the data ask for a value outside it, so the "
           "parameters are the edge of the box, not a measurement";
  if (!strcmp(st, "unphysical")) return "the coefficients make a species segregate the wrong way for some c";
  if (!strcmp(st, "not_converged")) return "the iteration stopped at its limit: the numbers are not a fit";
  return "no status recorded";
}

/* A value cell marked when its fit is not ok: "0.136 (at_bound)". */
static void append_status(char *b, size_t n, const char *st) {
  if (strcmp(st, "ok") != 0) {
    const size_t l = strlen(b);
    snprintf(b + l, n - l, " ⚠ %s", st);
  }
}

static void mark(char *b, size_t n, const char *f, double v, const char *st) {
  fmt(b, n, f, v);
  append_status(b, n, st);
}

/* "v ± se" to `digits` decimals with the fit's status mark; v alone when se is not finite */
static void mark_pm(char *b, size_t n, int digits, double v, double se, const char *st) {
  if (!isfinite(v))
    snprintf(b, n, "-");
  else if (isfinite(se))
    snprintf(b, n, "%.*f ± %.*f", digits, v, digits, se);
  else
    snprintf(b, n, "%.*f", digits, v);
  append_status(b, n, st);
}

/* One sentence per fit whose status is not ok, with its reason and what it means. */
static void report_statuses(sf_report *r, const sf_json *j, const char *const *paths, const char *const *names, int n) {
  for (int k = 0; k < n; k++) {
    char key[128];
    snprintf(key, sizeof key, "%s%sstatus", paths[k], paths[k][0] ? "." : "");
    const char *st = jstr(j, key, "unknown");
    if (!strcmp(st, "ok")) continue;
    snprintf(key, sizeof key, "%s%sstatus_reason", paths[k], paths[k][0] ? "." : "");
    sf_report_p(r, "**⚠ %s: %s.** %s. This means: %s.", names[k], st, jstr(j, key, "(no reason recorded)"),
                status_meaning(st));
  }
}

/* The DEM fields above the model's, one figure per c_inlet (report_fields.c). */
static void report_fields(sf_report *r, const char *out, char cg[NCASE][3300], const sf_ads_params *par, int plot) {
  const char *cgp[NCASE] = {cg[0], cg[1], cg[2]};
  int ran = 0;
  if (sf_report_fields(out, cgp, cins, par->L, par->delta, plot, &ran) != SF_OK) {
    sf_log(SF_LOG_WARN, "DEM field figures skipped: %s", sf_error_message());
    sf_error_clear();
    return;
  }
  sf_report_p(r,
              "**Fields.** What the fits and the continuum model stand on: for each run, c_s, the downslope velocity u, "
              "the shear rate γ̇ and the large-particle segregation velocity w_p,l of the DEM's flowing bins (top row, "
              "in the frame that follows the free surface, z = 0 at the surface, x from the start of the flowing "
              "layer), above the continuum model's fields for the same c_s,inlet (bottom row, quadratic w_p), with the "
              "same axes, colour map and colour range (quartiles ± 1.5 interquartile ranges of the DEM's bins, "
              "widened to the model's range; c_s on [0, 1]). The black line is the bottom of the DEM's flowing layer; "
              "the model's layer is its mean depth delta = %.1f mm.",
              par->delta * 1e3);
  for (int k = 0; k < NCASE; k++) {
    char rel[64], cap[160];
    snprintf(rel, sizeof rel, "fields/fields_cin%.1f.png", cins[k]);
    snprintf(cap, sizeof cap, "c_s,inlet = %.1f: DEM fields (top) and continuum model (bottom).", cins[k]);
    sf_report_figure(r, rel, cap);
  }
}

/* Section 3: the robust Savage-Lun fit (the continuum model's), with the plain least-squares
 * fit beside it only when both converged; each value marked with its fit's status. */
static void report_sl(sf_report *r, const sf_json *slf, const sf_json *slp, const sf_sl_params *used) {
  const char *st = jstr(slf, "global.status", "unknown"), *sp = jstr(slp, "global.status", "unknown");
  const int both = slp && strcmp(st, "not_converged") != 0 && strcmp(st, "unknown") != 0 &&
                   strcmp(sp, "not_converged") != 0 && strcmp(sp, "unknown") != 0;
  double cs_sl = NAN, phi_sl = NAN, cs_pp = NAN, phi_pp = NAN, cs_pl = NAN, phi_pl = NAN;
  sf_sl_peak(used, 2.2, &cs_sl, &phi_sl);
  sf_sl_params pp;
  sf_sl_params_paper(&pp);
  sf_sl_peak(&pp, 2.2, &cs_pp, &phi_pp);
  if (both) {
    sf_sl_params pl = pp;
    pl.Ebar = jnum(slp, "global.Ebar");
    pl.MN = jnum(slp, "global.MN");
    pl.kav = jnum(slp, "global.kav");
    if (sf_sl_params_check(&pl) == SF_OK) sf_sl_peak(&pl, 2.2, &cs_pl, &phi_pl);
  }
  sf_error_clear();
  sf_report_p(r,
              "Eqs. (1)–(3) of the paper fitted to the same flowing bins (`segflux sl --fit --robust`: nonlinear "
              "least squares over Ebar, M/N, k_av with k_LT = 1 and bisquare weights, `sl_fit/sl_fit.json`; this fit "
              "drives the continuum model below). %s",
              both ? "The plain least-squares fit (the paper's method, `sl_fit_plain/`) is shown beside it because "
                     "both converged."
                   : "The plain least-squares fit (`sl_fit_plain/`) is not shown: one of the two did not converge.");
  const char *head3[] = {"parameter", "robust fit", "paper (global fit)"};
  const char *head4[] = {"parameter", "robust fit", "plain fit", "paper (global fit)"};
  sf_report_table_begin(r, both ? 4 : 3, both ? head4 : head3);
  static const char *keys[4] = {"global.Ebar", "global.MN", "global.kav", "global.rmse"};
  static const char *names[5] = {"Ebar", "M/N", "k_av", "rms residual of w_p/(d_s gammadot) (robust: bisquare-weighted)",
                                 "c_s,peak of the large-particle flux at R = 2.2"};
  static const char *paper[5] = {"0.477", "0.781", "0.466", "-", ""};
  char a[6][96], b[6][96], pc[32];
  for (int k = 0; k < 4; k++) {
    mark(a[k], 96, k == 3 ? "%.4f" : "%.3f", jnum(slf, keys[k]), st);
    mark(b[k], 96, k == 3 ? "%.4f" : "%.3f", jnum(slp, keys[k]), sp);
  }
  mark(a[4], 96, "%.3f", cs_sl, st);
  mark(b[4], 96, "%.3f", cs_pl, sp);
  fmt(pc, sizeof pc, "%.3f", cs_pp);
  snprintf(a[5], 96, "%s", st);
  snprintf(b[5], 96, "%s", sp);
  for (int k = 0; k < 6; k++) {
    const char *nm = k < 5 ? names[k] : "fit status", *pv = k < 4 ? paper[k] : k == 4 ? pc : "-";
    const char *c4[4] = {nm, a[k], b[k], pv}, *c3[3] = {nm, a[k], pv};
    sf_report_row(r, both ? c4 : c3);
  }
  sf_report_table_end(r);
  const char *paths[1] = {"global"};
  const char *nm1[1] = {"Robust Savage–Lun fit"}, *nm2[1] = {"Plain Savage–Lun fit"};
  report_statuses(r, slf, paths, nm1, 1);
  if (both) report_statuses(r, slp, paths, nm2, 1);
}

/* The options of `segflux demo`; SF_OPT_CONTINUE or the exit status. */
static int demo_parse(int argc, char **argv, const char **out, int *threads, int *plot, int *quiet, int *scale,
                      const char **study, int *precision, int *real) {
  const sf_opt opts[] = {
      {.name = "--out", .kind = SF_OPT_STR, .target = out, .arg = "DIR", .help = "output directory (default out/demo)"},
      {.name = "--threads",
       .kind = SF_OPT_INT,
       .target = threads,
       .arg = "N",
       .lo = 1,
       .hi = 4096,
       .help = "OpenMP threads for the DEM (default: all cores)"},
      {.name = "--scale",
       .kind = SF_OPT_CHOICE,
       .target = scale,
       .arg = "S",
       .choices = "demo|reduced|paper|tiny",
       .help = "demo (default: W = 40 d_l, T = 6 d_l, about 9 min on 2 cores), reduced\n(W = 50 d_l, about 20 min), "
               "paper (the paper's W = 200 d_l, 10 s of averaging,\nabout 4-5 h on 2 cores) or tiny (W = 20 d_l, T = 4 "
               "d_l, q = 20 cm^2/s,\na 2-minute smoke test whose fits are not meaningful)"},
      {.name = "--study",
       .kind = SF_OPT_STR,
       .target = study,
       .arg = "FILE",
       .help = "the scale study's table.csv that the report compares with (default\nresults/scale-R2.2/table.csv here, "
               "else in the source tree)"},
      {.name = "--precision",
       .kind = SF_OPT_CHOICE,
       .target = precision,
       .arg = "P",
       .choices = "double|mixed",
       .help = "the contact law's arithmetic in the heaps: double (default) or mixed, the\nopt-in "
               "single-precision law (docs/precision.md)"},
      {.name = "--realisation",
       .kind = SF_OPT_INT,
       .target = real,
       .arg = "K",
       .lo = 0,
       .hi = 1000000,
       .help = "another realisation of the same heaps: the feed's seeds become 100 K + 1 +\n10 c_inlet (default "
               "0), to measure the run-to-run scatter of the fits"},
      {.name = "--no-plot",
       .kind = SF_OPT_CLEAR,
       .target = plot,
       .help = "write the gnuplot scripts but do not run gnuplot"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = quiet, .help = "stage lines, warnings and errors only"},
      {.kind = SF_OPT_END}};
  const sf_opt_cmd cmd = {
      .name = "demo",
      .synopsis =
          "usage: segflux demo [--out DIR] [--threads N] [--scale demo|reduced|paper|tiny] [--no-plot]\n"
          "                    [--study FILE] [--precision double|mixed] [--realisation K] [--quiet]\n",
      .description =
          "Runs the whole system on a reduced bounded heap at R = 2.2 (d_s = 2 mm, d_l = 4.4 mm,\n"
          "q = 40 cm^2/s): DEM heaps for c_inlet = 0.2, 0.5 and 0.8 with in-situ coarse-graining, the\n"
          "segregation-velocity fits, the Savage-Lun model (evaluated and fitted), the continuum model with\n"
          "linear, quadratic and Savage-Lun w_p compared with the DEM, and a report (DIR/report.md and a\n"
          "self-contained DIR/report.html). Rerunning with the same DIR skips finished stages and resumes an\n"
          "interrupted heap from its checkpoint (Ctrl-C stops cleanly).\n",
      .width = 13,
      .max_pos = 0,
      .opts = opts};
  int npos = 0;
  const char *pos[1] = {NULL};
  const int st = sf_opt_parse(&cmd, argc, argv, pos, &npos);
  if (st != SF_OPT_CONTINUE) return st;
  if (strchr(*out, ' ') || strlen(*out) > 3000)
    return sf_app_error(2, "--out DIR must not contain spaces and be under 3000 characters");
  return SF_OPT_CONTINUE;
}

/* What the stages share: the options, the paths built from DIR, and what the continuum stage
 * measured for the report. */
typedef struct demo_run {
  const char *out;
  const demo_scale *sc;
  int nth, plot, quiet;
  int mixed;          /* --precision mixed */
  int real;           /* --realisation K */
  const char *q, *np; /* " --quiet" and " --no-plot", or "" */
  const char *study;  /* --study FILE or NULL */
  double t0;
  char hd[NCASE][3200], cg[NCASE][3300];
  double wall_heap[NCASE];
  char fitd[3200], sld[3200], slfd[3200], cond[3200], fitjson[3300], slfitjson[3300];
  sf_ads_params par;
  sf_ads_compare_row rows[SF_ADS_COMPARE_MAX];
  int nrows;
} demo_run;

/* Stage 1, heap k: skipped when done, resumed from its checkpoint when one is there; 0 or the
 * exit status. */
static int demo_heap(demo_run *d, int k) {
  const demo_scale *sc = d->sc;
  snprintf(d->hd[k], sizeof d->hd[k], "%s/heap_cin%.1f", d->out, cins[k]);
  /* from DIR, not from hd[k]: both are in *d, and snprintf must not read what it writes */
  snprintf(d->cg[k], sizeof d->cg[k], "%s/heap_cin%.1f/cg/cg.csv", d->out, cins[k]);
  d->wall_heap[k] = NAN;
  if (heap_done(d->hd[k])) {
    stage("stage 1/5, heap %d/3 (c_inlet = %.1f): done earlier, kept (%s)", k + 1, cins[k], d->hd[k]);
    return 0;
  }
  if (sf_mkdir_p(d->hd[k]) != SF_OK) return sf_app_fail();
  const int resume = exists("%s/checkpoint.sfck", d->hd[k]);
  if (!resume && write_heap_ini(d->hd[k], sc, cins[k], d->mixed, d->real) != SF_OK) return sf_app_fail();
  stage("stage 1/5, heap %d/3: DEM bounded heap, c_inlet = %.1f, W = %g d_l, T = %g d_l%s", k + 1, cins[k], sc->W_dl,
        sc->T_dl, resume ? " (resuming from its checkpoint)" : "");
  const double ts = sf_time_now();
  const int rc =
      call(sf_cmd_run, "run %s/heap.ini --threads %d%s%s", d->hd[k], d->nth, resume ? " --resume" : "", d->q);
  d->wall_heap[k] = sf_time_now() - ts;
  if (rc == 130) {
    fprintf(stderr, "segflux demo: interrupted; run the same command again to resume\n");
    return 130;
  }
  if (rc != 0) {
    return sf_app_error(1, "the heap run for c_inlet = %.1f failed (see above; its files are in %s)", cins[k],
                        d->hd[k]);
  }
  if (!exists("%s", d->cg[k])) {
    return sf_app_error(1,
                        "the heap for c_inlet = %.1f did not reach a steady state by t_end, so there is no "
                        "coarse-grained average (%s); see %s/run.json",
                        cins[k], d->cg[k], d->hd[k]);
  }
  return 0;
}

/* Stages 2 and 3: the segregation-velocity fits and the Savage-Lun model, evaluated and fitted
 * (robust and plain); 0 or the exit status. */
static int demo_fits(demo_run *d) {
  snprintf(d->fitd, sizeof d->fitd, "%s/fit", d->out);
  snprintf(d->sld, sizeof d->sld, "%s/sl", d->out);
  snprintf(d->slfd, sizeof d->slfd, "%s/sl_fit", d->out);
  snprintf(d->cond, sizeof d->cond, "%s/continuum", d->out);
  snprintf(d->fitjson, sizeof d->fitjson, "%s/fit/fit.json", d->out);
  snprintf(d->slfitjson, sizeof d->slfitjson, "%s/sl_fit/sl_fit.json", d->out);
  const char *np = d->np, *q = d->q;
  char(*cg)[3300] = d->cg;
  stage("stage 2/5: segregation-velocity fits (segflux fit) -> %s", d->fitd);
  if (call(sf_cmd_fit, "fit %s %s %s --out %s%s%s", cg[0], cg[1], cg[2], d->fitd, np, q) != 0) {
    return sf_app_error(1, "segflux fit failed");
  }
  stage("stage 3/5: Savage-Lun model evaluated (segflux sl) -> %s, and fitted (segflux sl --fit) -> %s", d->sld,
        d->slfd);
  if (call(sf_cmd_sl, "sl --out %s --R-min 1 --R-max 3%s%s", d->sld, np, q) != 0 ||
      call(sf_cmd_sl, "sl --fit %s %s %s --robust --out %s%s%s", cg[0], cg[1], cg[2], d->slfd, np, q) != 0 ||
      call(sf_cmd_sl, "sl --fit %s %s %s --out %s_plain%s%s", cg[0], cg[1], cg[2], d->slfd, np, q) != 0) {
    return sf_app_error(1, "segflux sl failed");
  }
  return 0;
}

/* The continuum model's parameters: the kinematics as the mean of the three runs' CG (their
 * DEM deposition profiles in dem), the quadratic and Savage-Lun fits of stages 2 and 3. */
static sf_status demo_params(demo_run *d, sf_ads_profile dem[NCASE]) {
  sf_ads_params *par = &d->par;
  sf_ads_params_default(par);
  par->d_s = 2e-3;
  par->d_l = 4.4e-3;
  double Lm = 0, dm = 0, qm = 0, am = 0;
  sf_status st = SF_OK;
  for (int k = 0; k < NCASE && st == SF_OK; k++) {
    sf_ads_params pk = *par;
    st = sf_ads_from_cg(d->cg[k], &pk, &dem[k]);
    Lm += pk.L / NCASE;
    dm += pk.delta / NCASE;
    qm += pk.q / NCASE;
    am += pk.alpha / NCASE;
  }
  double Ru = NAN;
  if (st == SF_OK) {
    par->L = Lm;
    par->delta = dm;
    par->q = qm;
    par->alpha = am;
    st = sf_ads_fit_load(d->fitjson, &par->A_l, &par->B_l);
  }
  if (st == SF_OK) {
    st = sf_ads_slfit_load(d->slfitjson, par->d_l / par->d_s, &par->sl, &Ru);
    par->have_sl = 1;
  }
  if (st == SF_OK && !(par->A_l >= 0 && par->A_l + par->B_l >= 0))
    st = SF_ERROR(SF_EINVAL, "the fitted quadratic (A_l = %g, B_l = %g) lets the small particles rise somewhere",
                  par->A_l, par->B_l);
  snprintf(par->source, sizeof par->source, "segflux demo (kinematics from the three runs' CG)");
  return st;
}

static const char *model_name(sf_ads_seg m, const char *sl) {
  return m == SF_ADS_SEG_LINEAR ? "linear" : m == SF_ADS_SEG_QUADRATIC ? "quadratic" : sl;
}

/* Stage 4: the continuum model with the three w_p models against the DEM depositions; 0 or the
 * exit status. */
static int demo_continuum(demo_run *d) {
  stage("stage 4/5: continuum model, linear / quadratic / Savage-Lun w_p against the DEM -> %s", d->cond);
  sf_ads_profile dem[NCASE];
  memset(dem, 0, sizeof dem);
  sf_status st = demo_params(d, dem);
  d->nrows = 0;
  const sf_ads_profile *dp[NCASE] = {&dem[0], &dem[1], &dem[2]};
  if (st == SF_OK) st = sf_ads_compare(&d->par, d->cond, dp, d->plot, d->rows, &d->nrows);
  for (int k = 0; k < NCASE; k++) sf_ads_profile_free(&dem[k]);
  if (st != SF_OK) {
    return sf_app_error(1, "continuum stage failed: %s", sf_error_message());
  }
  if (!d->quiet) {
    const sf_ads_params *par = &d->par;
    printf(
        "segflux demo: continuum kinematics (mean of the three runs): L = %.4g m, delta = %.4g m, q = %.4g m^2/s, "
        "alpha = %.2f deg\n",
        par->L, par->delta, par->q, par->alpha * 180 / 3.14159265358979323846);
    for (int r = 0; r < d->nrows; r++)
      printf("  c_inlet %.1f %-10s mean |c_dep - DEM| = %.4f, max %.4f\n", d->rows[r].c_inlet,
             model_name(d->rows[r].model, "savage-lun"), d->rows[r].l1_vs_dem, d->rows[r].linf_vs_dem);
  }
  return 0;
}

/* The contact law's arithmetic of the three heaps (run.json "precision"; absent: double). */
static void report_precision(sf_report *r, sf_json *const run[NCASE]) {
  int nmixed = 0;
  for (int k = 0; k < NCASE; k++) {
    const char *p = NULL;
    nmixed += run[k] && sf_json_string(run[k], "precision", &p) && strcmp(p, "mixed") == 0;
  }
  if (nmixed == 0)
    sf_report_p(r, "Contact law in double precision (the default; docs/precision.md).");
  else
    sf_report_p(r,
                "**Contact law in mixed precision in %d of the 3 heaps** (`--precision mixed`: the law in single "
                "precision, docs/precision.md). A mixed-precision heap is statistically, not particle by particle, "
                "the same as a double one; compare its fits with the double demo's within their standard errors.",
                nmixed);
}

/* Report section 1: the three heaps, their run.json figures and pictures. */
static void report_runs(sf_report *r, const demo_run *d, sf_json *const run[NCASE]) {
  const demo_scale *sc = d->sc;
  sf_report_h2(r, "1. What was run");
  sf_report_p(r,
              "Three quasi-2D bounded heaps of size-bidisperse glass-like spheres (d_s = 2 mm, d_l = 4.4 mm, R = 2.2, "
              "each size uniform in ±10 %%, rho = 2500 kg/m³, t_c = 1 ms, e = 0.8, mu = 0.4, dt = t_c/40), fed at "
              "q = %g cm²/s with c_s,inlet = 0.2, 0.5 and 0.8 by volume, on a sticking rough base sloped at 20°. "
              "**Scale:** the heap is W = %g d_l long and T = %g d_l wide (the paper: W = 200 d_l, T = 6 d_l), so "
              "the rise velocity is about %.0f× the paper's and the steady state comes after a few seconds of feed "
              "instead of about a minute. Coarse-graining ran in situ from the steady state on (every %g s, "
              "bins of 3 d_l × 1.25 d_l following the free surface) for %g s.",
              sc->q_cm2, sc->W_dl, sc->T_dl, 200.0 / sc->W_dl * sc->q_cm2 / 40.0, sc->cg_dt, sc->t_after);
  const char *head[] = {"c_s,inlet",  "particles",   "simulated (s)",     "steady at (s)", "CG frames",
                        "v_r (mm/s)", "alpha (deg)", "wall (s), threads", "PTPS"};
  sf_report_table_begin(r, 9, head);
  for (int k = 0; k < NCASE; k++) {
    char c[9][64];
    snprintf(c[0], 64, "%.1f", cins[k]);
    fmt(c[1], 64, "%.0f", jnum(run[k], "n"));
    fmt(c[2], 64, "%.3f", jnum(run[k], "time"));
    fmt(c[3], 64, "%.2f", jnum(run[k], "surface.t_steady"));
    fmt(c[4], 64, "%.0f", jnum(run[k], "cg_frames"));
    fmt(c[5], 64, "%.2f", 1e3 * jnum(run[k], "surface.v_r"));
    fmt(c[6], 64, "%.1f", jnum(run[k], "surface.alpha_deg"));
    const double wall = isfinite(d->wall_heap[k]) ? d->wall_heap[k] : jnum(run[k], "wall_s");
    const double nth = jnum(run[k], "threads");
    if (isfinite(wall) && isfinite(nth))
      snprintf(c[7], 64, "%.0f, %.0f", wall, nth);
    else
      fmt(c[7], 64, "%.0f", wall);
    fmt(c[8], 64, "%.3g", jnum(run[k], "ptps"));
    const char *cells[9] = {c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]};
    sf_report_row(r, cells);
  }
  sf_report_table_end(r);
  report_precision(r, run);
  sf_report_p(r,
              "v_r is the heap's rise velocity along x (uniform at steady state; q/(phi W) expected), alpha the "
              "fitted angle of the free surface. Wall time and PTPS (particle-timesteps per second) are those of "
              "the last session of each run.");
  for (int k = 0; k < NCASE; k++) {
    char rel[64], cap[160];
    snprintf(rel, sizeof rel, "heap_cin%.1f/heap.png", cins[k]);
    snprintf(cap, sizeof cap, "Heap with c_s,inlet = %.1f at the end of the run (small blue, large orange).", cins[k]);
    sf_report_figure(r, rel, cap);
  }
}

/* The flux balance sum_i c_i w_p,i = 0 ties the species' laws: A_s = A_l + B_l, B_s = -B_l. The
 * sinking species is fitted on its own; its difference from that prediction, in standard errors. */
static void report_balance(sf_report *r, const sf_json *fit) {
  const double dA = jnum(fit, "quadratic.mass_conservation.dA"), dAs = jnum(fit, "quadratic.mass_conservation.dA_se");
  const double dB = jnum(fit, "quadratic.mass_conservation.dB"), dBs = jnum(fit, "quadratic.mass_conservation.dB_se");
  if (!isfinite(dA) || !isfinite(dB) || !(dAs > 0) || !(dBs > 0)) return;
  const double zA = dA / dAs, zB = dB / dBs;
  const int ok = fabs(zA) <= 2.0 && fabs(zB) <= 2.0;
  sf_report_p(
      r,
      "**Flux balance.** Σ c_i w_p,i = 0 makes the small particles' law follow from the large ones': "
      "A_s = A_l + B_l, B_s = −B_l. The separate fit of the small particles differs from that by "
      "%+.3f ± %.3f in A_s (%+.1f σ) and %+.3f ± %.3f in B_s (%+.1f σ): %s (fit.json, "
      "`quadratic.mass_conservation`; the joint fit with the balance imposed is `quadratic.joint`).",
      dA, dAs, zA, dB, dBs, zB,
      ok ? "consistent within 2 σ"
         : "**inconsistent beyond 2 σ**, so one pair of quadratic coefficients does not describe both "
           "species here; the table's A_l, B_l are the large particles' own fit (docs/validation.md, finding 6)");
}

/* Report section 2, its table: the quadratic and linear fits of fit.json against the paper's. */
static void report_fit_table(sf_report *r, const sf_json *fit) {
  const char *head[] = {"quantity", "segflux (this run)", "paper (R = 2.2)"};
  sf_report_table_begin(r, 3, head);
  char v[8][96];
  const char *qs = jstr(fit, "quadratic.status", "unknown"), *ls = jstr(fit, "linear.status", "unknown");
  const char *qk[] = {"A_l", "B_l", "A_s", "B_s", "cs_peak", "phi_max"};
  for (int k = 0; k < 6; k++) {
    char a[48], e[48];
    snprintf(a, sizeof a, "quadratic.%s", qk[k]);
    snprintf(e, sizeof e, "quadratic.se.%s", qk[k]);
    mark_pm(v[k], 96, k == 5 ? 4 : 3, jnum(fit, a), jnum(fit, e), qs);
  }
  mark_pm(v[6], 96, 3, jnum(fit, "linear.S_prime"), jnum(fit, "linear.S_prime_se"), ls);
  mark(v[7], 96, "%.3f", jnum(fit, "linear.C"), ls);
  const char *rows_q[][3] = {{"A_l", v[0], "0.29"},
                             {"B_l", v[1], "−0.22"},
                             {"A_s", v[2], "≈ A_l + B_l = 0.07"},
                             {"B_s", v[3], "≈ −B_l = 0.22"},
                             {"c_s,peak (flux maximum)", v[4], "0.35–0.38"},
                             {"Phi_max/(d_s gammadot)", v[5], "-"},
                             {"linear S/d_s (c_inlet 0.5)", v[6], "0.26 ln R = 0.205"},
                             {"linear C = S/(d_s ln R)", v[7], "0.26 (Schlick et al. 2015)"}};
  for (size_t k = 0; k < sizeof rows_q / sizeof rows_q[0]; k++) sf_report_row(r, rows_q[k]);
  sf_report_table_end(r);
  report_balance(r, fit);
  const char *paths[2] = {"quadratic", "linear"}, *names[2] = {"Quadratic fit", "Linear fit"};
  report_statuses(r, fit, paths, names, 2);
}

/* Report section 2: segregation velocity and flux, the fits and their figures. */
static void report_fits(sf_report *r, const sf_json *fit) {
  sf_report_h2(r, "2. Segregation velocity and flux");
  const double csp = jnum(fit, "quadratic.cs_peak");
  sf_report_p(r,
              "Robust (bisquare) quadratic fits of w_p,i/(d_s gammadot) against 1 − c_i on the flowing bins of all "
              "three runs (`segflux fit`, `%s/fit.json`), and the linear fit on the c_s,inlet = 0.5 run.",
              "fit");
  report_fit_table(r, fit);
  if (isfinite(csp))
    sf_report_p(r,
                "**Flux asymmetry.** The small-particle flux c_s(1 − c_s)(A_l + B_l c_s) peaks at c_s = %.3f, %s 0.5: "
                "%s The paper finds the peak at c_s ≈ 0.35–0.38 for R = 2.2 — large particles segregate faster "
                "through a mostly-large mixture than small ones through a mostly-small one.",
                csp, csp < 0.5 ? "below" : "above",
                csp < 0.5 ? "the flux is asymmetric in the same sense as in the paper."
                          : "the opposite sense to the paper's; at this reduced scale and averaging time the fit is "
                            "uncertain (see the standard errors in fit.json).");
  char cap[512];
  snprintf(cap, sizeof cap,
           "Segregation velocity of each species against the complementary concentration: points coloured by "
           "c_s,inlet, binned means ± standard error, the quadratic fits with their 95 %% band and the linear fit. "
           "%.0f of %.0f points lie outside the frame (its y range is the 5–95 %% range of the points, widened, "
           "and the fits).",
           jnum(fit, "figures.wp_outside"), jnum(fit, "figures.wp_points"));
  sf_report_figure(r, "fit/wp_vs_complement.png", cap);
  snprintf(cap, sizeof cap,
           "(a) Segregation velocity and (b) flux against c_s, with binned means, the fits and their 95 %% bands "
           "and the measured sum of the fluxes. Outside the frame: %.0f of %.0f points in (a), %.0f in (b).",
           jnum(fit, "figures.wp_outside"), jnum(fit, "figures.wp_points"), jnum(fit, "figures.flux_outside"));
  sf_report_figure(r, "fit/wp_flux_vs_c.png", cap);
}

/* Report section 3: the Savage-Lun fits and figures. */
static void report_savage_lun(sf_report *r, const sf_json *slf, const sf_json *slp, const sf_sl_params *used) {
  sf_report_h2(r, "3. Savage–Lun kinetic sieving model");
  report_sl(r, slf, slp, used);
  sf_report_figure(r, "sl_fit/sl_fit.png",
                   "Robust Savage–Lun fit against the measured segregation velocities (top) and the large-particle "
                   "flux (bottom), with the binned means ± standard error and the quadratic fit; the number of points "
                   "outside the frame is in each panel's title.");
  sf_report_figure(r, "sl/sl_peaks.png",
                   "Savage–Lun model with the paper's parameters: c_s,peak and Phi_max against R, with the range over "
                   "the paper's parameter box.");
  sf_report_figure(r, "sl/sl_flux_surface.png", "Savage–Lun large-particle flux over (c_s, R).");
}

/* Report section 4: the continuum model against the DEM, with the DEM's fields. */
static void report_continuum(sf_report *r, demo_run *d) {
  const sf_ads_params *par = &d->par;
  sf_report_h2(r, "4. Continuum model against the DEM");
  sf_report_p(r,
              "Advection–diffusion–segregation model of the bounded heap (`segflux continuum`), with the kinematics "
              "measured from the three runs' coarse-graining (mean L = %.3f m, delta = %.1f mm, q = %.3g m²/s), "
              "D = 0.042 gammadot d̄², and the segregation velocity linear (S = 0.26 d_s ln R), quadratic (the fit "
              "above) or Savage–Lun (the fit above). The numbers are the mean and max absolute difference of the "
              "deposited c_s(x) to the DEM's (c_s in the lowest flowing bin of each column).",
              par->L, par->delta * 1e3, par->q);
  const char *head[] = {"c_s,inlet", "w_p model", "mean |c_dep − DEM|", "max |c_dep − DEM|"};
  sf_report_table_begin(r, 4, head);
  for (int k = 0; k < d->nrows; k++) {
    char c[4][64];
    snprintf(c[0], 64, "%.1f", d->rows[k].c_inlet);
    snprintf(c[1], 64, "%s", model_name(d->rows[k].model, "Savage–Lun"));
    fmt(c[2], 64, "%.3f", d->rows[k].l1_vs_dem);
    fmt(c[3], 64, "%.3f", d->rows[k].linf_vs_dem);
    const char *cells[4] = {c[0], c[1], c[2], c[3]};
    sf_report_row(r, cells);
  }
  sf_report_table_end(r);
  sf_report_figure(r, "continuum/compare.png",
                   "Continuum c_s fields (one row per w_p model) and deposition profiles with the DEM (last row).");
  report_fields(r, d->out, d->cg, par, d->plot);
}

/* The report's opening paragraph: version, date, command. */
static void report_intro(sf_report *r, const demo_run *d) {
  time_t t = time(NULL);
  char when[64];
  strftime(when, sizeof when, "%Y-%m-%d %H:%M %Z", localtime(&t));
  sf_report_p(r,
              "segflux %s, %s, `segflux demo --scale %s` with %d thread(s) (each heap's own thread count is in "
              "section 1). Everything below was computed in this "
              "run, from particles to fluxes to the continuum model; the paper's values are quoted for comparison "
              "(Jones et al., *Asymmetric concentration dependence of segregation fluxes in granular flows*).",
              SF_VERSION_STRING, when, d->sc->name, d->nth);
}

/* A JSON file of an earlier stage, NULL where it cannot be read (the report shows "-"). */
static sf_json *load_or_null(const char *path) {
  sf_json *j = NULL;
  if (sf_json_load(path, &j) != SF_OK) sf_error_clear();
  return j;
}

/* Stage 5: DIR/report.md and report.html from the stages' JSON files; 0 or the exit status. */
static int demo_report(demo_run *d) {
  stage("stage 5/5: report -> %s/report.md, %s/report.html", d->out, d->out);
  sf_json *run[NCASE] = {NULL}, *fit = NULL, *slf = NULL, *slp = NULL;
  char p[3400];
  for (int k = 0; k < NCASE; k++) {
    snprintf(p, sizeof p, "%s/run.json", d->hd[k]);
    run[k] = load_or_null(p);
  }
  fit = load_or_null(d->fitjson);
  slf = load_or_null(d->slfitjson);
  snprintf(p, sizeof p, "%s_plain/sl_fit.json", d->slfd);
  slp = load_or_null(p);
  const double Al = jnum(fit, "quadratic.A_l"), Bl = jnum(fit, "quadratic.B_l"), csp = jnum(fit, "quadratic.cs_peak");
  sf_report r;
  const sf_status st = sf_report_open(&r, d->out, "segflux demo: size segregation in a bounded heap, R = 2.2");
  if (st == SF_OK) {
    report_intro(&r, d);
    report_runs(&r, d, run);
    report_fits(&r, fit);
    report_savage_lun(&r, slf, slp, &d->par.sl);
    report_continuum(&r, d);
    const double v[SF_SCALE_NQ] = {jnum(fit, "linear.S_prime"), Al, Bl, csp};
    const double se[SF_SCALE_NQ] = {jnum(fit, "linear.S_prime_se"), jnum(fit, "quadratic.se.A_l"),
                                    jnum(fit, "quadratic.se.B_l"), jnum(fit, "quadratic.se.cs_peak")};
    char sbuf[4200];
    sf_report_scale_study(&r, sf_report_scale_path(d->study, sbuf, sizeof sbuf), d->sc->W_dl, v, se);
    sf_report_h2(&r, "6. Files and how to go further");
    sf_report_p(&r,
                "Each heap's files are in `heap_cin*/` (heap.ini, thermo.csv, run.json, dumps, ParaView series "
                "`particles.pvd`, the CG table `cg/cg.csv` and `cg/cg.vtk`); the fits in `fit/`, `sl/`, `sl_fit/`; "
                "the continuum runs in `continuum/`. The paper-scale study is `segflux sweep examples/paper/size.ini` "
                "(see docs/sweep.md). Total time of this demo: %.0f s.",
                sf_time_now() - d->t0);
  }
  for (int k = 0; k < NCASE; k++) sf_json_destroy(&run[k]);
  sf_json_destroy(&fit);
  sf_json_destroy(&slf);
  sf_json_destroy(&slp);
  if (st != SF_OK || sf_report_close(&r) != SF_OK) return sf_app_fail();
  printf("\nsegflux demo: done in %.0f s. Report: %s/report.html (self-contained) and %s/report.md\n",
         sf_time_now() - d->t0, d->out, d->out);
  if (isfinite(Al))
    printf("segflux demo: A_l = %.3f (paper 0.29), B_l = %.3f (paper -0.22), c_s,peak = %.3f (paper 0.35-0.38)\n", Al, Bl,
           csp);
  return 0;
}

int sf_cmd_demo(int argc, char **argv) {
  const char *out = "out/demo";
  const char *study = NULL;
  int threads = 0, plot = 1, quiet = 0, scale = 0, precision = 0, real = 0;
  const int arc = demo_parse(argc, argv, &out, &threads, &plot, &quiet, &scale, &study, &precision, &real);
  if (arc != SF_OPT_CONTINUE) return arc;
  const demo_scale *sc = &scales[scale];
  if (sf_mkdir_p(out) != SF_OK) return sf_app_fail();
  if (threads > 0) sf_threads_set(threads);
  demo_run d;
  memset(&d, 0, sizeof d);
  d.out = out;
  d.sc = sc;
  d.nth = sf_threads_get();
  d.plot = plot;
  d.quiet = quiet;
  d.mixed = precision == 1;
  d.real = real;
  d.study = study;
  d.t0 = sf_time_now();
  d.q = quiet ? " --quiet" : "";
  d.np = plot ? "" : " --no-plot";

  printf(
      "segflux demo: %s scale, R = 2.2, c_inlet = 0.2, 0.5, 0.8, %d thread(s), %s contact law, realisation %d, "
      "outputs in %s\n",
      sc->name, d.nth, d.mixed ? "mixed-precision" : "double-precision", d.real, out);
  /* measured on 2 cores; other thread counts scaled linearly (an optimistic bound: shared memory bandwidth) */
  printf(
      "segflux demo: the three DEM heaps take about %.0f min on 2 cores (%.0f min on %d thread(s) if the DEM\n"
      "scales linearly; %.1f h); the rest about a minute\n",
      sc->est_min, sc->est_min * 2.0 / d.nth, d.nth, sc->est_min * 2.0 / d.nth / 60.0);
  for (int k = 0; k < NCASE; k++) {
    const int rc = demo_heap(&d, k);
    if (rc != 0) return rc;
  }
  for (int k = 0; k < NCASE; k++)
    if (!exists("%s/heap.png", d.hd[k])) heap_picture(d.hd[k], plot, "heap.png");
  int rc = demo_fits(&d);
  if (rc == 0) rc = demo_continuum(&d);
  if (rc == 0) rc = demo_report(&d);
  return rc;
}

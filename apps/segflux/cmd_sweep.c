/* `segflux sweep SWEEP.ini`: a study of bounded-heap runs over lists of size ratio R (or
 * density ratio R_D), inlet concentration and size/flow sets, run in parallel on one machine
 * or as a SLURM job array, and `segflux sweep collect` to aggregate them (docs/sweep.md).
 *
 * Cases are enumerated in a fixed order (ratio, then set, then c_inlet) and each gets
 * OUT/cases/NAME/case.ini: the base heap configuration (read with iniparser and written back
 * with iniparser_dump_ini) with the case's [heap] d_s/d_l (size) or rho_l/rho_h (density),
 * c_inlet, q and [output] dir set. A case's state is read from its directory: done (run.json
 * says completed), interrupted (a checkpoint without a completed run.json: resumed with
 * --resume), failed (FAILED marker, retried on the next sweep) or new. The runner starts up to
 * `jobs` children (this program's own `run CASE.ini --threads T --quiet`, output to
 * case/log.txt), waits for any to finish, records the outcome in OUT/sweep_status.csv
 * (atomically, after every event) and goes on; a failing case is reported with the end of
 * its log and does not stop the others. SIGINT/SIGTERM stop new starts and are passed to the
 * running cases, which write their checkpoints; the next `segflux sweep` resumes them.
 * --slurm writes OUT/slurm/array.sh (one array task per case: `segflux sweep SWEEP.ini --case
 * $SLURM_ARRAY_TASK_ID`), collect.sh and submit.sh (the array, then collect after it).
 * collect: per ratio, `segflux fit` over the CG tables of all its cases; `segflux fit
 * --aggregate` over the ratios (A(R), B(R), c_s,peak(R), Phi_max(R), the flux surface);
 * `segflux sl --fit` over all size cases. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <ctype.h>
#include <iniparser.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "commands.h"
#include "options.h"
#include "segflux/dem.h"
#include "segflux/heap.h"
#include "segflux/ini.h"
#include "segflux/io.h"
#include "segflux/json.h"

/* paths are built from directories of at most SW_DIR characters (checked) */
#pragma GCC diagnostic ignored "-Wformat-truncation"

#define SW_DIR 3000
#define SW_PATH 4096
#define SW_MAXLIST 256
#define SW_MAXSET 16

typedef struct sw_set {
  char name[64];
  double d_s, d_l; /* size: the fixed diameter (the other is set by R), m; 0 = from the base */
  double d, rho_l; /* density: common diameter and light density; 0 = from the base */
  char q[64];      /* flow rate as written ("40 cm2/s"); "" = from the base */
  /* heap geometry and duration as written ("75 dl", "12"); "" = from the base (scale studies) */
  char W[64], T[64], t_end[64];
} sw_set;

typedef struct sw_case {
  char name[128];
  double ratio, c_inlet;
  int set;
  char dir[SW_PATH], ini[SW_PATH];
  double est_psteps; /* estimated particle-steps */
  int state;         /* SW_NEW ... */
  int exit_code;
  double wall;
  pid_t pid;
  long holder; /* SW_BUSY: the pid in the lock of the process running it (0: unknown) */
  double t_start;
} sw_case;

/* SW_BUSY: another process (a second sweep, an array task, a user's run) holds the case's
 * lock; this sweep leaves it alone instead of starting it, failing on the lock and marking it
 * failed under the run that is writing it. */
enum { SW_NEW, SW_INTERRUPTED, SW_FAILED, SW_DONE, SW_RUNNING, SW_BUSY };
static const char *state_name[] = {"new", "interrupted", "failed", "done", "running", "busy"};

typedef struct sw_study {
  char path[SW_PATH], name[128], base[SW_PATH], out[SW_PATH];
  int density;
  double ratios[SW_MAXLIST];
  int nratio;
  double cins[SW_MAXLIST];
  int ncin;
  sw_set sets[SW_MAXSET];
  int nset;
  int jobs, threads;
  double ptps_per_core; /* for the cost estimate */
  char slurm_time[32], slurm_partition[64];
  sw_case *cases;
  int ncase;
} sw_study;

static volatile sig_atomic_t sw_stop = 0;
static void sw_on_signal(int sig) {
  (void)sig;
  sw_stop = 1;
}

static sf_status sw_err(const sw_study *s, const char *key, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return sf_ini_error(s->path, "sweep", key, msg);
}

/* "a, b, c" or "start:stop:step" (inclusive, to within step/1000) */
static sf_status parse_list(const sw_study *s, const char *sec, const char *key, const char *v, double lo, double hi,
                            double *out, int *n) {
  char buf[4096];
  snprintf(buf, sizeof buf, "%s", v);
  *n = 0;
  if (strchr(buf, ':')) {
    double a, b, h;
    char tail;
    if (sscanf(buf, "%lf:%lf:%lf%c", &a, &b, &h, &tail) != 3 || !(h > 0) || !(b >= a))
      return sw_err(s, key, "expected a list 'a, b, c' or a range 'start:stop:step' with step > 0, got '%s'", v);
    for (int k = 0;; k++) {
      const double x = a + k * h;
      if (x > b + 1e-3 * h) break;
      if (*n >= SW_MAXLIST) return sw_err(s, key, "more than %d values", SW_MAXLIST);
      out[(*n)++] = round(x * 1e9) / 1e9;
    }
  } else {
    for (char *t = strtok(buf, ","); t; t = strtok(NULL, ",")) {
      char *e;
      const double x = strtod(t, &e);
      while (*e == ' ' || *e == '\t') e++;
      if (e == t || *e) return sw_err(s, key, "'%s' is not a number (expected a list 'a, b, c')", t);
      if (*n >= SW_MAXLIST) return sw_err(s, key, "more than %d values", SW_MAXLIST);
      out[(*n)++] = x;
    }
  }
  (void)sec;
  if (*n == 0) return sw_err(s, key, "empty list");
  for (int k = 0; k < *n; k++)
    if (!(out[k] >= lo && out[k] <= hi)) return sw_err(s, key, "value %g out of range [%g, %g]", out[k], lo, hi);
  return SF_OK;
}

/* A set name becomes part of a directory name: a plain identifier (a letter, then letters,
 * digits, '_' or '-'), at most 63 characters, so that it can neither leave the sweep's
 * output directory nor be truncated into another set's name. */
static int sw_plain_name(const char *t) {
  const size_t n = strlen(t);
  if (n == 0 || n > 63 || !isalpha((unsigned char)t[0])) return 0;
  for (const char *c = t; *c; c++)
    if (!(isalnum((unsigned char)*c) || *c == '_' || *c == '-')) return 0;
  return 1;
}

/* One set [set.NAME] of the sweep: its fixed diameter or density and the heap keys it sets. */
static sf_status sw_load_set(const sw_study *s, const sf_ini *ci, const char *t, sw_set *z) {
  const char *path = s->path;
  sf_status st = SF_OK;
  snprintf(z->name, sizeof z->name, "%s", t);
  char sec[96];
  snprintf(sec, sizeof sec, "set.%s", t);
  for (char *c = sec; *c; c++) *c = (char)tolower((unsigned char)*c);
  if (!iniparser_find_entry(ci->d, sec)) return sw_err(s, "sets", "no section [set.%s] for set '%s'", t, t);
  const char *lk[4] = {"d_s", "d_l", "d", "rho_l"};
  double *lv[4] = {&z->d_s, &z->d_l, &z->d, &z->rho_l};
  for (int k = 0; k < 4 && st == SF_OK; k++) {
    const char *x = sf_ini_get(ci, sec, lk[k]);
    if (!x) continue;
    const int ok = k == 3 ? sf_ini_parse_qty(ci, x, SF_INI_Q_DENSITY, lv[k]) == 1 && *lv[k] > 0
                          : sf_ini_parse_qty(ci, x, SF_INI_Q_LENGTH, lv[k]) == 1 && *lv[k] > 0;
    if (!ok)
      st = sf_ini_errf(ci, sec, lk[k], "expected %s, got '%s'",
                       k == 3 ? "a density > 0 (kg/m3)" : "a length like '2 mm'", x);
  }
  if (st == SF_OK && !s->density && z->d_s > 0 && z->d_l > 0)
    st = SF_ERROR(SF_ECONFIG, "%s:%d: [%s]: give d_s or d_l (the fixed diameter), not both", path,
                  sf_ini_locate(path, sec, "d_l"), sec);
  if (st == SF_OK && !s->density && (z->d > 0 || z->rho_l > 0))
    st = SF_ERROR(SF_ECONFIG, "%s: [%s]: d and rho_l are for mode = density", path, sec);
  if (st == SF_OK && s->density && (z->d_s > 0 || z->d_l > 0))
    st = SF_ERROR(SF_ECONFIG, "%s: [%s]: d_s and d_l are for mode = size", path, sec);
  const char *x = sf_ini_get(ci, sec, "q");
  snprintf(z->q, sizeof z->q, "%s", x ? x : "");
  x = sf_ini_get(ci, sec, "W");
  snprintf(z->W, sizeof z->W, "%s", x ? x : "");
  x = sf_ini_get(ci, sec, "T");
  snprintf(z->T, sizeof z->T, "%s", x ? x : "");
  x = sf_ini_get(ci, sec, "t_end");
  snprintf(z->t_end, sizeof z->t_end, "%s", x ? x : "");
  return st;
}

static sf_status sw_load(const char *path, sw_study *s) {
  memset(s, 0, sizeof *s);
  snprintf(s->path, sizeof s->path, "%s", path);
  if (access(path, R_OK) != 0) return SF_ERROR(SF_EIO, "cannot read sweep file '%s': %s", path, strerror(errno));
  sf_ini ini;
  SF_CHECK(sf_ini_open(&ini, path));
  const sf_ini *ci = &ini;
  dictionary *d = ini.d;
  sf_status st = SF_OK;
  static const char *keys[] = {"name", "base", "out", "mode", "r", "r_d", "c_inlet", "sets", "jobs", "threads",
                               "ptps_per_core", "slurm_time", "slurm_partition", NULL};
  static const char *set_keys[] = {"d_s", "d_l", "d", "rho_l", "q", "w", "t", "t_end", NULL};
  const int nsec = iniparser_getnsec(d);
  for (int i = 0; i < nsec && st == SF_OK; i++) {
    const char *sec = iniparser_getsecname(d, i);
    if (!strcmp(sec, "sweep")) st = sf_ini_check_keys(d, path, sec, keys);
    else if (!strncmp(sec, "set.", 4) && sec[4]) st = sf_ini_check_keys(d, path, sec, set_keys);
    else st = SF_ERROR(SF_ECONFIG, "%s:%d: [%s]: unknown section (expected [sweep] and [set.NAME])", path,
                       sf_ini_locate(path, sec, NULL), sec);
  }
  const char *v;
  if (st == SF_OK && !iniparser_find_entry(d, "sweep")) st = SF_ERROR(SF_ECONFIG, "%s: no [sweep] section", path);
  if (st == SF_OK) {
    v = sf_ini_get(ci, "sweep", "name");
    const char *slash = strrchr(path, '/');
    snprintf(s->name, sizeof s->name, "%s", v ? v : (slash ? slash + 1 : path));
    char *dot = strrchr(s->name, '.');
    if (!v && dot) *dot = 0;
    for (char *c = s->name; *c; c++)
      if (!(isalnum((unsigned char)*c) || *c == '-' || *c == '_' || *c == '.')) *c = '_';
  }
  if (st == SF_OK) {
    v = sf_ini_get(ci, "sweep", "base");
    if (!v || !*v) st = sw_err(s, "base", "required key is missing (the heap configuration each case starts from)");
    else if (v[0] == '/' || !strrchr(path, '/')) snprintf(s->base, sizeof s->base, "%s", v);
    else snprintf(s->base, sizeof s->base, "%.*s/%s", (int)(strrchr(path, '/') - path), path, v);
    if (st == SF_OK && access(s->base, R_OK) != 0) st = sw_err(s, "base", "cannot read '%s'", s->base);
  }
  if (st == SF_OK) {
    v = sf_ini_get(ci, "sweep", "out");
    snprintf(s->out, sizeof s->out, "%s", v && *v ? v : "");
    if (!*s->out) snprintf(s->out, sizeof s->out, "out/sweep/%s", s->name);
    if (strlen(s->out) > SW_DIR || strchr(s->out, ' ')) st = sw_err(s, "out", "the path must have no spaces and be under %d characters", SW_DIR);
  }
  if (st == SF_OK) {
    v = sf_ini_get(ci, "sweep", "mode");
    if (!v || !strcasecmp(v, "size")) s->density = 0;
    else if (!strcasecmp(v, "density")) s->density = 1;
    else st = sw_err(s, "mode", "expected size or density, got '%s'", v);
  }
  if (st == SF_OK) {
    const char *rk = s->density ? "r_d" : "r", *other = s->density ? "r" : "r_d";
    if (sf_ini_get(ci, "sweep", other))
      st = sw_err(s, s->density ? "R" : "R_D", "only used with mode = %s", s->density ? "size" : "density");
    else if (!(v = sf_ini_get(ci, "sweep", rk)))
      st = sw_err(s, s->density ? "R_D" : "R", "required key is missing (a list like '1.5, 2.2, 3' or '1.1:3.0:0.1')");
    else st = parse_list(s, "sweep", s->density ? "R_D" : "R", v, 1.0, 100.0, s->ratios, &s->nratio);
  }
  if (st == SF_OK) {
    v = sf_ini_get(ci, "sweep", "c_inlet");
    if (!v) st = sw_err(s, "c_inlet", "required key is missing (a list like '0.2, 0.5, 0.8')");
    else st = parse_list(s, "sweep", "c_inlet", v, 0.0, 1.0, s->cins, &s->ncin);
  }
  {
    long long jobs = 1, threads = 1;
    double ptps = 8e6;
    if (st == SF_OK) st = sf_ini_int(ci, "sweep", "jobs", 1, 1024, &jobs);
    if (st == SF_OK) st = sf_ini_int(ci, "sweep", "threads", 1, 1024, &threads);
    if (st == SF_OK) st = sf_ini_num(ci, "sweep", "ptps_per_core", SF_INI_POS, &ptps);
    s->jobs = (int)jobs;
    s->threads = (int)threads;
    s->ptps_per_core = ptps;
  }
  snprintf(s->slurm_time, sizeof s->slurm_time, "%s", (v = sf_ini_get(ci, "sweep", "slurm_time")) ? v : "");
  snprintf(s->slurm_partition, sizeof s->slurm_partition, "%s",
           (v = sf_ini_get(ci, "sweep", "slurm_partition")) ? v : "");
  /* sets */
  if (st == SF_OK && (v = sf_ini_get(ci, "sweep", "sets"))) {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", v);
    for (char *t = strtok(buf, ", "); t && st == SF_OK; t = strtok(NULL, ", ")) {
      if (s->nset >= SW_MAXSET) {
        st = sw_err(s, "sets", "more than %d sets", SW_MAXSET);
        break;
      }
      if (!sw_plain_name(t)) {
        st = sw_err(s, "sets",
                    "expected set names that are plain identifiers (a letter, then letters, digits, "
                    "'_' or '-', at most 63 characters), got '%s'",
                    t);
        break;
      }
      st = sw_load_set(s, ci, t, &s->sets[s->nset++]);
    }
  }
  if (st == SF_OK && s->nset == 0) {
    s->nset = 1;
    memset(&s->sets[0], 0, sizeof s->sets[0]);
  }
  sf_ini_close(&ini);
  return st;
}

/* Write the case's configuration and estimate its cost from the resolved heap. */
static sf_status sw_prepare(const sw_study *s, sw_case *c) {
  SF_CHECK(sf_mkdir_p(c->dir));
  sf_ini bi;
  SF_CHECK(sf_ini_open(&bi, s->base));
  const sf_ini *bc = &bi;
  dictionary *d = bi.d;
  const sw_set *z = &s->sets[c->set];
  char v[128];
  sf_status st = SF_OK;
  const char *mode = sf_ini_get(bc, "heap", "mode");
  if (!iniparser_find_entry(d, "heap")) st = SF_ERROR(SF_ECONFIG, "%s: the base must be a heap configuration ([heap])", s->base);
  else if ((mode && !strcasecmp(mode, "density")) != s->density)
    st = SF_ERROR(SF_ECONFIG, "%s: [heap] mode must be %s for this sweep (%s)", s->base, s->density ? "density" : "size",
                  s->path);
  if (st == SF_OK && !s->density) {
    double ds = z->d_s, dl = z->d_l;
    const char *bds = sf_ini_get(bc, "heap", "d_s"), *bdl = sf_ini_get(bc, "heap", "d_l");
    if (!(ds > 0) && !(dl > 0)) {
      if (!bds || sf_ini_parse_qty(bc, bds, SF_INI_Q_LENGTH, &ds) != 1 || !(ds > 0))
        st = SF_ERROR(SF_ECONFIG, "%s: [heap] d_s must be a length like '2 mm' for a size sweep", s->base);
    }
    (void)bdl;
    if (st == SF_OK) {
      if (ds > 0) dl = c->ratio * ds;
      else ds = dl / c->ratio;
      snprintf(v, sizeof v, "%.10g m", ds);
      iniparser_set(d, "heap:d_s", v);
      snprintf(v, sizeof v, "%.10g m", dl);
      iniparser_set(d, "heap:d_l", v);
    }
  } else if (st == SF_OK) {
    double rl = z->rho_l > 0 ? z->rho_l : iniparser_getdouble(d, "heap:rho_l", 2500.0);
    snprintf(v, sizeof v, "%.10g", rl);
    iniparser_set(d, "heap:rho_l", v);
    snprintf(v, sizeof v, "%.10g", c->ratio * rl);
    iniparser_set(d, "heap:rho_h", v);
    if (z->d > 0) {
      snprintf(v, sizeof v, "%.10g m", z->d);
      iniparser_set(d, "heap:d", v);
    }
  }
  if (st == SF_OK) {
    snprintf(v, sizeof v, "%.10g", c->c_inlet);
    iniparser_set(d, "heap:c_inlet", v);
    if (z->q[0]) iniparser_set(d, "heap:q", z->q);
    if (z->W[0]) iniparser_set(d, "heap:w", z->W);
    if (z->T[0]) iniparser_set(d, "heap:t", z->T);
    if (z->t_end[0]) iniparser_set(d, "heap:t_end", z->t_end);
    if (!iniparser_find_entry(d, "output")) iniparser_set(d, "output", NULL);
    iniparser_set(d, "output:dir", c->dir);
    sf_afile af;
    st = sf_afile_open(&af, c->ini, "w");
    if (st == SF_OK) {
      fprintf(af.fp, "; case %s of sweep %s (written by segflux sweep from %s)\n", c->name, s->path, s->base);
      iniparser_dump_ini(d, af.fp);
      st = sf_afile_commit(&af);
    }
  }
  sf_ini_close(&bi);
  if (st != SF_OK) return st;
  /* cost: the steady state comes when the wedge between the base and a 27 deg surface and a
   * deposit 10 d_ref deep are filled, t_s ~ (W^2 (tan 27 deg - tan slope)/2 + 10 d_ref W)/q + 0.5 s
   * (0.5 s: the surface window); N_s = q t_s T n_v particles then (n_v particles per unit
   * solid volume); particle-steps ~ N_s (t_s/2 + t_after)/dt */
  sf_sim *sim = NULL;
  sf_run_config rc;
  SF_CHECK(sf_sim_create(&sim));
  st = sf_config_load(c->ini, sim, &rc);
  if (st == SF_OK && !rc.heap) st = SF_ERROR(SF_ECONFIG, "%s: not a heap configuration", c->ini);
  if (st == SF_OK) {
    const sf_heap_config *hc = &rc.heap->cfg;
    const double q = hc->q, W = hc->W, T = hc->T;
    const double ts =
        (0.5 * W * W * fmax(tan(27.0 * 3.14159265358979323846 / 180.0) - tan(hc->slope), 0.0) + 10.0 * hc->d_ref * W) /
            q +
        0.5;
    const double d0 = sim->species[0].diameter, d1 = sim->species[1].diameter;
    const double v0 = 3.14159265358979323846 / 6 * d0 * d0 * d0, v1 = 3.14159265358979323846 / 6 * d1 * d1 * d1;
    const double nv = c->c_inlet / v0 + (1 - c->c_inlet) / v1;
    const double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
    const double ta = hc->t_after_steady > 0 ? hc->t_after_steady : 0.0;
    const double tend = hc->t_end > 0 ? fmin(hc->t_end, ts + ta) : ts + ta;
    const double Ns = q * fmin(ts, tend) * T * nv;
    c->est_psteps = Ns * (fmin(ts, tend) / 2 + fmax(tend - ts, 0.0)) / dt;
  }
  sf_sim_destroy(&sim);
  return st;
}

static int file_exists(const char *dir, const char *name) {
  char p[SW_PATH + 64];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  return access(p, F_OK) == 0;
}

static int sw_state(sw_case *c) {
  char p[SW_PATH + 64];
  snprintf(p, sizeof p, "%s/run.json", c->dir);
  sf_json *j = NULL;
  if (access(p, F_OK) == 0 && sf_json_load(p, &j) == SF_OK) {
    double v = 0;
    const int done = sf_json_number(j, "completed", &v) && v == 1.0;
    sf_json_destroy(&j);
    if (done) return SW_DONE;
  }
  sf_error_clear();
  if (sf_dir_lock_held(c->dir, &c->holder)) return SW_BUSY;
  if (file_exists(c->dir, "FAILED")) return SW_FAILED;
  if (file_exists(c->dir, "checkpoint.sfck")) return SW_INTERRUPTED;
  return SW_NEW;
}

static sf_status sw_enumerate(sw_study *s) {
  s->ncase = s->nratio * s->nset * s->ncin;
  s->cases = calloc((size_t)s->ncase, sizeof *s->cases);
  if (!s->cases) return SF_ERROR(SF_ENOMEM, "out of memory");
  int k = 0;
  for (int r = 0; r < s->nratio; r++)
    for (int z = 0; z < s->nset; z++)
      for (int i = 0; i < s->ncin; i++, k++) {
        sw_case *c = &s->cases[k];
        c->ratio = s->ratios[r];
        c->c_inlet = s->cins[i];
        c->set = z;
        if (s->sets[z].name[0])
          snprintf(c->name, sizeof c->name, "%s%g_%s_cin%g", s->density ? "RD" : "R", c->ratio, s->sets[z].name,
                   c->c_inlet);
        else snprintf(c->name, sizeof c->name, "%s%g_cin%g", s->density ? "RD" : "R", c->ratio, c->c_inlet);
        snprintf(c->dir, sizeof c->dir, "%s/cases/%s", s->out, c->name);
        snprintf(c->ini, sizeof c->ini, "%s/case.ini", c->dir);
        c->state = sw_state(c);
        c->wall = NAN;
      }
  return SF_OK;
}

static sf_status sw_write_status(const sw_study *s) {
  char p[SW_PATH + 64];
  snprintf(p, sizeof p, "%s/sweep_status.csv", s->out);
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, p, "w"));
  fprintf(af.fp, "# segflux sweep %s (%s): one row per case\nindex,name,%s,set,c_inlet,state,exit,wall_s,est_particle_steps,dir\n",
          s->name, s->path, s->density ? "R_D" : "R");
  for (int k = 0; k < s->ncase; k++) {
    const sw_case *c = &s->cases[k];
    fprintf(af.fp, "%d,%s,%g,%s,%g,%s,%d,", k, c->name, c->ratio, s->sets[c->set].name, c->c_inlet,
            state_name[c->state], c->exit_code);
    if (isfinite(c->wall)) fprintf(af.fp, "%.1f", c->wall);
    fprintf(af.fp, ",%.4g,%s\n", c->est_psteps, c->dir);
  }
  return sf_afile_commit(&af);
}

static void stamp(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  sf_app_vstamp("sweep", fmt, ap);
  va_end(ap);
}

static void log_tail(const sw_case *c, int lines) {
  char p[SW_PATH + 64];
  snprintf(p, sizeof p, "%s/log.txt", c->dir);
  FILE *f = fopen(p, "r");
  if (!f) return;
  char ring[8][512];
  int n = 0;
  char line[512];
  while (fgets(line, sizeof line, f)) snprintf(ring[n++ % 8], sizeof ring[0], "%s", line);
  fclose(f);
  for (int k = n > lines ? n - lines : 0; k < n; k++) fprintf(stderr, "    | %s", ring[k % 8]);
}

static pid_t sw_spawn(const sw_case *c, int threads, int resume) {
  char p[SW_PATH + 64], th[16];
  snprintf(p, sizeof p, "%s/log.txt", c->dir);
  snprintf(th, sizeof th, "%d", threads);
  fflush(stdout);
  fflush(stderr);
  const pid_t pid = fork();
  if (pid != 0) return pid;
  FILE *lf = freopen(p, resume ? "a" : "w", stdout);
  if (!lf || dup2(fileno(stdout), STDERR_FILENO) < 0) _exit(126);
  setenv("OMP_NUM_THREADS", th, 1);
  char ini[SW_PATH];
  snprintf(ini, sizeof ini, "%s", c->ini);
  char *argv[] = {"segflux", "run", ini, "--threads", th, "--quiet", resume ? "--resume" : NULL, NULL};
  execv("/proc/self/exe", argv);
  fprintf(stderr, "segflux sweep: cannot execute /proc/self/exe: %s\n", strerror(errno));
  _exit(127);
}

static void mark_failed(const sw_case *c, int code) {
  char p[SW_PATH + 64];
  snprintf(p, sizeof p, "%s/FAILED", c->dir);
  FILE *f = fopen(p, "w");
  if (f) {
    fprintf(f, "exit status %d; see log.txt\n", code);
    fclose(f);
  }
}

static void clear_failed(const sw_case *c) {
  char p[SW_PATH + 64];
  snprintf(p, sizeof p, "%s/FAILED", c->dir);
  unlink(p);
}

static int sw_run_all(sw_study *s, int jobs, int threads) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = sw_on_signal;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  int ndone = 0, nfail = 0, nrun = 0, next = 0, nskip = 0;
  for (int k = 0; k < s->ncase; k++)
    if (s->cases[k].state == SW_DONE) ndone++, nskip++;
  stamp("%s: %d cases (%d done earlier), %d at a time with %d thread(s) each; status in %s/sweep_status.csv", s->name,
        s->ncase, nskip, jobs, threads, s->out);
  const double t0 = sf_time_now();
  int stopping = 0;
  for (;;) {
    while (!sw_stop && nrun < jobs && next < s->ncase) {
      sw_case *c = &s->cases[next++];
      if (c->state == SW_DONE) continue;
      if (c->state == SW_BUSY) {
        stamp("skip   %-28s (busy: another process, pid %ld, is running it; rerun the sweep after it ends)", c->name,
              c->holder);
        continue;
      }
      const int resume = c->state == SW_INTERRUPTED;
      if (c->state == SW_FAILED) clear_failed(c);
      if (!resume) {
        if (sw_prepare(s, c) != SF_OK) {
          c->state = SW_FAILED;
          c->exit_code = 1;
          nfail++;
          stamp("FAILED %s (configuration): %s", c->name, sf_error_message());
          sf_error_clear();
          mark_failed(c, 1);
          sw_write_status(s);
          continue;
        }
      }
      c->pid = sw_spawn(c, threads, resume);
      if (c->pid < 0) {
        c->state = SW_FAILED;
        nfail++;
        stamp("FAILED %s: cannot fork: %s", c->name, strerror(errno));
        continue;
      }
      c->state = SW_RUNNING;
      c->t_start = sf_time_now();
      nrun++;
      stamp("start  %-28s (%s; running %d, done %d, failed %d, waiting %d)", c->name, resume ? "resumed" : "new", nrun,
            ndone, nfail, s->ncase - next);
      sw_write_status(s);
    }
    if (nrun == 0) break;
    if (sw_stop && !stopping) {
      stopping = 1;
      stamp("stopping: the %d running case(s) write their checkpoints; run the same command to resume", nrun);
      for (int k = 0; k < s->ncase; k++)
        if (s->cases[k].state == SW_RUNNING) kill(s->cases[k].pid, SIGTERM);
    }
    int wst;
    const pid_t pid = waitpid(-1, &wst, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < s->ncase; k++) {
      sw_case *c = &s->cases[k];
      if (c->state != SW_RUNNING || c->pid != pid) continue;
      nrun--;
      c->wall = sf_time_now() - c->t_start;
      const int code = WIFEXITED(wst) ? WEXITSTATUS(wst) : 128 + WTERMSIG(wst);
      c->exit_code = code;
      if (code == 0 && sw_state(c) == SW_DONE) {
        c->state = SW_DONE;
        ndone++;
        stamp("done   %-28s in %.0f s (done %d/%d)", c->name, c->wall, ndone, s->ncase);
      } else if (code == 130 || (stopping && file_exists(c->dir, "checkpoint.sfck"))) {
        c->state = SW_INTERRUPTED;
        stamp("paused %-28s (checkpoint written)", c->name);
      } else {
        c->state = SW_FAILED;
        nfail++;
        mark_failed(c, code);
        stamp("FAILED %-28s exit status %d after %.0f s; the end of %s/log.txt:", c->name, code, c->wall, c->dir);
        log_tail(c, 4);
      }
      sw_write_status(s);
    }
  }
  int left = 0;
  for (int k = 0; k < s->ncase; k++) left += s->cases[k].state != SW_DONE && s->cases[k].state != SW_FAILED;
  stamp("%s: %d done, %d failed, %d not finished, %.0f s", s->name, ndone, nfail, left, sf_time_now() - t0);
  if (sw_stop) return 130;
  if (nfail) {
    fprintf(stderr, "segflux sweep: %d case(s) failed:", nfail);
    for (int k = 0; k < s->ncase; k++)
      if (s->cases[k].state == SW_FAILED) fprintf(stderr, " %s", s->cases[k].name);
    fprintf(stderr, " (rerun the sweep to retry them; logs in each case's log.txt)\n");
    return 1;
  }
  return 0;
}

static sf_status sw_slurm(sw_study *s, int threads, int jobs) {
  char dir[SW_PATH + 16], p[SW_PATH + 64], self[SW_PATH], abs_ini[SW_PATH], cwd[SW_PATH];
  snprintf(dir, sizeof dir, "%s/slurm", s->out);
  SF_CHECK(sf_mkdir_p(dir));
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return SF_ERROR(SF_EIO, "cannot resolve the segflux executable");
  self[n] = 0;
  if (!realpath(s->path, abs_ini)) return SF_ERROR(SF_EIO, "cannot resolve '%s'", s->path);
  if (!getcwd(cwd, sizeof cwd)) return SF_ERROR(SF_EIO, "getcwd failed");
  /* every path goes into the scripts as one single-quoted shell word; the #SBATCH lines are
   * read by SLURM, not the shell, so what they hold must be free of line breaks */
  char q_cwd[3 * SW_PATH], q_self[3 * SW_PATH], q_ini[3 * SW_PATH];
  SF_CHECK(sf_shell_quote(cwd, q_cwd, sizeof q_cwd));
  SF_CHECK(sf_shell_quote(self, q_self, sizeof q_self));
  SF_CHECK(sf_shell_quote(abs_ini, q_ini, sizeof q_ini));
  const char *sb[4] = {s->out, s->name, s->slurm_partition, s->slurm_time};
  for (int k = 0; k < 4; k++)
    for (const char *c = sb[k]; *c; c++)
      if (iscntrl((unsigned char)*c))
        return SF_ERROR(SF_EINVAL, "%s: a control character (line break?) in '%s' cannot go into an #SBATCH line",
                        s->path,
                        k == 0   ? "out"
                        : k == 1 ? "name"
                        : k == 2 ? "slurm_partition"
                                 : "slurm_time");
  double maxc = 0;
  for (int k = 0; k < s->ncase; k++) maxc = fmax(maxc, s->cases[k].est_psteps);
  char tl[64];
  if (s->slurm_time[0]) snprintf(tl, sizeof tl, "%s", s->slurm_time);
  else {
    /* twice the estimate of the costliest case, at least an hour */
    const double h = fmax(1.0, 2.0 * maxc / (s->ptps_per_core * threads * 0.9) / 3600.0);
    snprintf(tl, sizeof tl, "%d:00:00", (int)ceil(h));
  }
  sf_afile af;
  snprintf(p, sizeof p, "%s/array.sh", dir);
  SF_CHECK(sf_afile_open(&af, p, "w"));
  fprintf(
      af.fp,
      "#!/bin/bash\n# segflux sweep %s: one SLURM array task per case (%d cases); written by segflux sweep --slurm\n"
      "#SBATCH --job-name=sf-%s\n#SBATCH --array=0-%d%%%d\n#SBATCH --cpus-per-task=%d\n#SBATCH --ntasks=1\n"
      "#SBATCH --time=%s\n#SBATCH --output=%s/slurm/task-%%a.log\n%s%s%s"
      "cd %s\nexport OMP_NUM_THREADS=%d\n"
      "# finished cases return at once; interrupted ones (time limit, preemption) resume from their checkpoint\n"
      "exec %s sweep %s --case \"$SLURM_ARRAY_TASK_ID\" --threads %d\n",
      s->name, s->ncase, s->name, s->ncase - 1, jobs, threads, tl, s->out,
      s->slurm_partition[0] ? "#SBATCH --partition=" : "", s->slurm_partition, s->slurm_partition[0] ? "\n" : "", q_cwd,
      threads, q_self, q_ini, threads);
  SF_CHECK(sf_afile_commit(&af));
  chmod(p, 0755);
  snprintf(p, sizeof p, "%s/collect.sh", dir);
  SF_CHECK(sf_afile_open(&af, p, "w"));
  fprintf(af.fp,
          "#!/bin/bash\n# segflux sweep %s: aggregate the finished cases (after the array job)\n"
          "#SBATCH --job-name=sf-%s-collect\n#SBATCH --cpus-per-task=1\n#SBATCH --time=1:00:00\n"
          "#SBATCH --output=%s/slurm/collect.log\n%s%s%scd %s\nexec %s sweep collect %s --quiet\n",
          s->name, s->name, s->out, s->slurm_partition[0] ? "#SBATCH --partition=" : "", s->slurm_partition,
          s->slurm_partition[0] ? "\n" : "", q_cwd, q_self, q_ini);
  SF_CHECK(sf_afile_commit(&af));
  chmod(p, 0755);
  snprintf(p, sizeof p, "%s/submit.sh", dir);
  SF_CHECK(sf_afile_open(&af, p, "w"));
  fprintf(af.fp,
          "#!/bin/bash\n# submit the case array, then the collect step once every task has ended (afterany: a\n"
          "# failed case does not block the collection; collect lists and skips it)\nset -euo pipefail\n"
          "here=$(dirname \"$0\")\njid=$(sbatch --parsable \"$here/array.sh\")\n"
          "cid=$(sbatch --parsable --dependency=afterany:\"${jid%%%%;*}\" \"$here/collect.sh\")\n"
          "echo \"submitted array job $jid (%d cases) and collect job $cid\"\n",
          s->ncase);
  SF_CHECK(sf_afile_commit(&af));
  chmod(p, 0755);
  printf("segflux sweep: SLURM scripts in %s: array.sh (%d tasks, %d at a time, %d CPUs each, time limit %s), "
         "collect.sh, submit.sh\nsegflux sweep: submit with: %s/submit.sh\n",
         dir, s->ncase, jobs, threads, tl, dir);
  return SF_OK;
}

static int sw_one(sw_study *s, int idx, int threads) {
  if (idx < 0 || idx >= s->ncase) {
    return sf_app_error(2, "--case %d out of range (the sweep has %d cases, 0 to %d)", idx, s->ncase, s->ncase - 1);
  }
  sw_case *c = &s->cases[idx];
  if (c->state == SW_DONE) {
    printf("segflux sweep: case %d (%s) is done\n", idx, c->name);
    return 0;
  }
  if (c->state == SW_BUSY)
    return sf_app_error(1, "case %d (%s) is busy: another process (pid %ld) is running it in %s; nothing done", idx,
                        c->name, c->holder, c->dir);
  const int resume = c->state == SW_INTERRUPTED;
  clear_failed(c);
  if (!resume && sw_prepare(s, c) != SF_OK) {
    mark_failed(c, 1);
    return sf_app_fail();
  }
  printf("segflux sweep: case %d (%s)%s\n", idx, c->name, resume ? ", resuming" : "");
  char th[16];
  snprintf(th, sizeof th, "%d", threads);
  char *argv[] = {"run", c->ini, "--threads", th, "--quiet", resume ? "--resume" : NULL, NULL};
  const int rc = sf_cmd_run(resume ? 6 : 5, argv);
  if (rc != 0 && rc != 130) mark_failed(c, rc);
  return rc;
}

static int call_cmd(int (*fn)(int, char **), char **argv) {
  int argc = 0;
  while (argv[argc]) argc++;
  sf_error_clear();
  fflush(stdout);
  const char *me = sf_app_command();
  const int rc = fn(argc, argv);
  sf_app_set_command(me); /* errors after the call are the sweep's */
  fflush(stdout);
  return rc;
}

static int sw_collect(sw_study *s, int plot, int quiet) {
  char cdir[SW_PATH + 16];
  snprintf(cdir, sizeof cdir, "%s/collect", s->out);
  if (sf_mkdir_p(cdir) != SF_OK) return sf_app_fail();
  int missing = 0, nfit = 0, nall = 0;
  char **fits = calloc((size_t)s->nratio + 8, sizeof *fits);
  char **all = calloc((size_t)s->ncase + 8, sizeof *all);
  char **argv = calloc((size_t)s->ncase + 16, sizeof *argv);
  if (!fits || !all || !argv) {
    sf_app_error(1, "out of memory");
    return 1;
  }
  /* cases run by SLURM array tasks (--case) leave their state in their directories only */
  if (sw_write_status(s) != SF_OK) {
    sf_log(SF_LOG_WARN, "sweep_status.csv not updated: %s", sf_error_message());
    sf_error_clear();
  }
  for (int k = 0; k < s->ncase; k++)
    if (s->cases[k].state != SW_DONE) {
      if (!missing) fprintf(stderr, "segflux sweep collect: left out (not done):");
      fprintf(stderr, " %s (%s)", s->cases[k].name, state_name[s->cases[k].state]);
      missing++;
    }
  if (missing) fprintf(stderr, "\n");
  int rc = 0;
  for (int r = 0; r < s->nratio && rc == 0; r++) {
    int argc = 0;
    argv[argc++] = "fit";
    for (int k = 0; k < s->ncase; k++) {
      sw_case *c = &s->cases[k];
      if (c->ratio != s->ratios[r] || c->state != SW_DONE) continue;
      char *p = malloc(SW_PATH + 32);
      snprintf(p, SW_PATH + 32, "%s/cg/cg.csv", c->dir);
      if (access(p, R_OK) != 0) {
        fprintf(stderr, "segflux sweep collect: warning: %s has no in-situ CG table (%s): set [output] cg_interval in "
                        "the base\n",
                c->name, p);
        free(p);
        continue;
      }
      argv[argc++] = p;
      all[nall++] = p;
    }
    if (argc == 1) continue;
    char *od = malloc(SW_PATH + 64);
    snprintf(od, SW_PATH + 64, "%s/fit_%s%g", cdir, s->density ? "RD" : "R", s->ratios[r]);
    argv[argc++] = "--out";
    argv[argc++] = od;
    argv[argc++] = "--skip-nan";
    if (!plot) argv[argc++] = "--no-plot";
    if (quiet) argv[argc++] = "--quiet";
    argv[argc] = NULL;
    if (!quiet) stamp("collect: fit %s = %g over %d case(s) -> %s", s->density ? "R_D" : "R", s->ratios[r], argc - 5 - !plot - quiet, od);
    if (call_cmd(sf_cmd_fit, argv) != 0) {
      fprintf(stderr, "segflux sweep collect: warning: the fit at %s = %g failed (%s); left out of the aggregate\n",
              s->density ? "R_D" : "R", s->ratios[r], sf_error_message());
      sf_error_clear();
      free(od);
    } else {
      fits[nfit++] = od;
    }
  }
  if (nfit == 0) {
    sf_app_error(1, "no finished case with a CG table to fit");
    rc = 1;
  }
  char agg[SW_PATH + 32];
  snprintf(agg, sizeof agg, "%s/aggregate", cdir);
  if (rc == 0) {
    int argc = 0;
    argv[argc++] = "fit";
    argv[argc++] = "--aggregate";
    for (int k = 0; k < nfit; k++) argv[argc++] = fits[k];
    argv[argc++] = "--out";
    argv[argc++] = agg;
    if (!plot) argv[argc++] = "--no-plot";
    argv[argc] = NULL;
    if (!quiet) stamp("collect: aggregate %d ratio(s) -> %s", nfit, agg);
    if (call_cmd(sf_cmd_fit, argv) != 0) rc = sf_app_fail();
  }
  if (rc == 0 && !s->density && nall > 0) {
    char sl[SW_PATH + 32];
    snprintf(sl, sizeof sl, "%s/sl_fit", cdir);
    int argc = 0;
    argv[argc++] = "sl";
    argv[argc++] = "--fit";
    for (int k = 0; k < nall; k++) argv[argc++] = all[k];
    argv[argc++] = "--out";
    argv[argc++] = sl;
    argv[argc++] = "--skip-nan";
    if (!plot) argv[argc++] = "--no-plot";
    if (quiet) argv[argc++] = "--quiet";
    argv[argc] = NULL;
    if (!quiet) stamp("collect: Savage-Lun fit over %d case(s) -> %s", nall, sl);
    if (call_cmd(sf_cmd_sl, argv) != 0) {
      fprintf(stderr, "segflux sweep collect: warning: the Savage-Lun fit failed: %s\n", sf_error_message());
      sf_error_clear();
    }
  }
  if (rc == 0)
    printf("segflux sweep collect: %d ratio(s), %d case(s) (%d left out); A(R), B(R), c_s,peak(R), Phi_max(R) in "
           "%s/aggregate.csv and aggregate.json, figures in %s\n",
           nfit, nall, missing, agg, agg);
  for (int k = 0; k < nfit; k++) free(fits[k]);
  for (int k = 0; k < nall; k++) free(all[k]);
  free(fits);
  free(all);
  free(argv);
  return rc;
}

/* What `segflux sweep` was asked for (its options and sub-verb). */
typedef struct sw_args {
  const char *path;
  int jobs, threads, dry, slurm, one, collect, status, plot, quiet;
} sw_args;

static int sw_parse(int argc, char **argv, sw_args *a) {
  const sf_opt opts[] = {
      {.name = "--jobs",
       .kind = SF_OPT_INT,
       .target = &a->jobs,
       .arg = "N",
       .lo = 1,
       .hi = 1000000,
       .help = "cases run at the same time (default [sweep] jobs, else 1)"},
      {.name = "--threads",
       .kind = SF_OPT_INT,
       .target = &a->threads,
       .arg = "T",
       .lo = 1,
       .hi = 4096,
       .help = "OpenMP threads per case (default [sweep] threads, else 1)"},
      {.name = "--dry-run",
       .kind = SF_OPT_FLAG,
       .target = &a->dry,
       .help = "list the cases, their state and the cost estimate; run nothing"},
      {.name = "--slurm",
       .kind = SF_OPT_FLAG,
       .target = &a->slurm,
       .help = "write OUT/slurm/array.sh, collect.sh and submit.sh for a SLURM cluster; run nothing"},
      {.name = "--case",
       .kind = SF_OPT_INT,
       .target = &a->one,
       .arg = "I",
       .lo = 0,
       .hi = 1000000,
       .help = "run case I (0-based, the order of --dry-run) here and now: what each array task does"},
      {.name = "--no-plot",
       .kind = SF_OPT_CLEAR,
       .target = &a->plot,
       .help = "collect: write the gnuplot scripts but do not run gnuplot"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = &a->quiet, .help = "collect: print errors and warnings only"},
      {.kind = SF_OPT_END}};
  const sf_opt_cmd cmd = {
      .name = "sweep",
      .synopsis =
          "usage: segflux sweep SWEEP.ini [--jobs N] [--threads T] [--dry-run] [--slurm] [--case I]\n"
          "       segflux sweep collect SWEEP.ini [--no-plot] [--quiet]\n"
          "       segflux sweep status SWEEP.ini\n",
      .description =
          "Runs a study of bounded heaps over the lists of [sweep] R (or R_D), c_inlet and sets (docs/sweep.md):\n"
          "up to `jobs` cases at a time, each with `threads` OpenMP threads, in OUT/cases/NAME. Rerunning skips\n"
          "finished cases, resumes interrupted ones from their checkpoints and retries failed ones; a failing\n"
          "case is reported and the others go on. Ctrl-C (or SIGTERM) checkpoints the running cases and stops.\n",
      .footer =
          "collect         fit each ratio's cases (segflux fit), aggregate A(R), B(R), c_s,peak(R), Phi_max(R) and\n"
          "                the flux surface (segflux fit --aggregate), and fit Savage-Lun to all size cases, into\n"
          "                OUT/collect; cases that are not done are listed and left out\n"
          "status          the state of every case\n",
      .width = 12,
      .max_pos = 2,
      .pos_name = "SWEEP file",
      .opts = opts};
  const char *pos[2] = {NULL, NULL};
  int npos = 0;
  const int st = sf_opt_parse(&cmd, argc, argv, pos, &npos);
  if (st != SF_OPT_CONTINUE) return st;
  int k = 0;
  if (npos > 0 && !strcmp(pos[0], "collect"))
    a->collect = 1, k = 1;
  else if (npos > 0 && !strcmp(pos[0], "status"))
    a->status = 1, k = 1;
  if (npos > k + 1) return sf_app_usage_error("more than one SWEEP file given ('%s')", pos[k + 1]);
  a->path = k < npos ? pos[k] : NULL;
  if (!a->path) {
    sf_app_error(2, "no SWEEP file given");
    sf_opt_usage(&cmd, stderr);
    return 2;
  }
  return SF_OPT_CONTINUE;
}

int sf_cmd_sweep(int argc, char **argv) {
  sw_args a = {.one = -1, .plot = 1};
  const int arc = sw_parse(argc, argv, &a);
  if (arc != SF_OPT_CONTINUE) return arc;
  if (a.collect) sf_app_set_command("sweep collect");
  const char *path = a.path;
  int jobs = a.jobs, threads = a.threads;
  const int dry = a.dry, slurm = a.slurm, one = a.one, collect = a.collect, status = a.status, plot = a.plot,
            quiet = a.quiet;
  sw_study s;
  /* a directory or a NUL byte named as such, before the sweep file is parsed */
  if (access(path, F_OK) == 0 && sf_ini_precheck(path, NULL) != SF_OK) return sf_app_fail();
  if (sw_load(path, &s) != SF_OK) return sf_app_fail();
  if (jobs == 0) jobs = s.jobs;
  if (threads == 0) threads = s.threads;
  if (sw_enumerate(&s) != SF_OK) return sf_app_fail();
  if (sf_mkdir_p(s.out) != SF_OK) return sf_app_fail();
  int rc = 0;
  if (collect) {
    rc = sw_collect(&s, plot, quiet);
  } else if (one >= 0) {
    rc = sw_one(&s, one, threads);
  } else if (dry || status || slurm) {
    double total = 0;
    for (int k = 0; k < s.ncase; k++) {
      sw_case *c = &s.cases[k];
      if (sw_prepare(&s, c) != SF_OK) {
        fprintf(stderr, "segflux sweep: case %s: %s\n", c->name, sf_error_message());
        sf_error_clear();
        c->est_psteps = NAN;
        rc = 1;
        continue;
      }
      total += c->est_psteps;
    }
    if (!slurm || dry) {
      printf("%5s  %-28s %-12s %12s %10s\n", "index", "case", "state", "est. steps", "est. h");
      for (int k = 0; k < s.ncase; k++) {
        const sw_case *c = &s.cases[k];
        printf("%5d  %-28s %-12s %12.3g %10.2f\n", k, c->name, state_name[c->state], c->est_psteps,
               c->est_psteps / (s.ptps_per_core * threads * 0.9) / 3600);
      }
      printf("segflux sweep: %s, %d cases; estimated %.3g particle-steps in all: %.1f core-hours at %.3g PTPS per "
             "core; %.1f h with %d job(s) of %d thread(s) here\n",
             s.name, s.ncase, total, total / s.ptps_per_core / 3600, s.ptps_per_core,
             total / (s.ptps_per_core * 0.9 * threads * jobs) / 3600, jobs, threads);
    }
    if (slurm && rc == 0 && sw_slurm(&s, threads, jobs) != SF_OK) rc = sf_app_fail();
    if (rc == 0) sw_write_status(&s);
  } else {
    rc = sw_run_all(&s, jobs, threads);
  }
  free(s.cases);
  return rc;
}

/* INI configuration for `segflux run`, parsed with Debian's iniparser.
 *
 * Sections: [domain] [gravity] [contact] [contact.A.B] [species.NAME] [wall.NAME]
 * [particles] [run] [output] (docs/config.md lists every key, its unit and default).
 * Every key of every section is checked against a schema: unknown sections and keys,
 * missing required keys, malformed numbers and out-of-range values are refused.
 *
 * iniparser keeps no line numbers, so an error message locates the key itself: the file is
 * scanned for the "[section]" header and the "key =" line inside it (the closest iniparser
 * allows; syntax errors found by iniparser itself carry its own line number). */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <iniparser.h>

#include "segflux/ini.h"

#include "segflux/heap.h"
#include "segflux/io.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

typedef sf_ini cfg;

/* Schema: the keys each kind of section accepts. */
static const char *keys_domain[] = {"lo", "hi", "periodic", NULL};
static const char *keys_gravity[] = {"g", NULL};
static const char *keys_contact[] = {"tc", "e", "mu", "kt_ratio", "gt_ratio", NULL};
static const char *keys_species[] = {"diameter", "density", "spread", NULL};
static const char *keys_wall[] = {"point", "normal", "u", "half_u", "half_v", "sticking", "tc", "e", "mu",
                                  "kt_ratio", "gt_ratio", NULL};
static const char *keys_particles[] = {"file", "format", "type_map", "create", "lo", "hi", "spacing",
                                       "fraction", "velocity", "max_overlap", NULL};
static const char *keys_run[] = {"dt", "steps", "time", "skin", "threads", "seed", "health_every",
                                 "max_overlap", NULL};
static const char *keys_output[] = {"dir", "dump", "dump_every", "dump_interval", "dump_gzip", "dump_start",
                                    "checkpoint", "checkpoint_every", "vtk_every", "vtk_interval", "cg_every",
                                    "cg_interval",
                                    "thermo", "thermo_every", NULL};

static const char *keys_heap[] = {"mode", "w", "t", "h", "slope", "q", "c_inlet", "d_s", "d_l", "rho", "d", "rho_l",
                                  "rho_h", "spread", "feed_x", "feed_width", "drop", "band", "feed_velocity",
                                  "t_end", "t_after_steady", "surface_interval", "surface_bin", "steady_tol_x",
                                  "steady_tol_t", "seed", NULL};

static const char **schema_for(const char *sec) {
  if (!strcmp(sec, "heap")) return keys_heap;
  if (!strcmp(sec, "domain")) return keys_domain;
  if (!strcmp(sec, "gravity")) return keys_gravity;
  if (!strcmp(sec, "contact") || !strncmp(sec, "contact.", 8)) return keys_contact;
  if (!strncmp(sec, "species.", 8) && sec[8]) return keys_species;
  if (!strncmp(sec, "wall.", 5) && sec[5]) return keys_wall;
  if (!strcmp(sec, "particles")) return keys_particles;
  if (!strcmp(sec, "run")) return keys_run;
  if (!strcmp(sec, "output")) return keys_output;
  return NULL;
}

static sf_status check_schema(const cfg *c) {
  const int nsec = iniparser_getnsec(c->d);
  for (int s = 0; s < nsec; s++) {
    const char *sec = iniparser_getsecname(c->d, s);
    const char **schema = schema_for(sec);
    if (!schema)
      return sf_ini_errf(c, sec, NULL,
                         "unknown section (expected domain, gravity, contact, contact.A.B, species.NAME, "
                         "wall.NAME, particles, heap, run or output)");
    SF_CHECK(sf_ini_check_keys(c->d, c->path, sec, schema));
  }
  return SF_OK;
}

static sf_status read_contact(const cfg *c, const char *sec, sf_contact_spec *cs) {
  SF_CHECK(sf_ini_num(c, sec, "tc", SF_INI_POS, &cs->tc));
  SF_CHECK(sf_ini_num(c, sec, "e", SF_INI_UNIT_OC, &cs->e));
  SF_CHECK(sf_ini_num(c, sec, "mu", SF_INI_NONNEG, &cs->mu));
  SF_CHECK(sf_ini_num(c, sec, "kt_ratio", SF_INI_POS, &cs->kt_ratio));
  SF_CHECK(sf_ini_num(c, sec, "gt_ratio", SF_INI_NONNEG, &cs->gt_ratio));
  return SF_OK;
}

static int species_index(const sf_sim *sim, const char *name) {
  for (int a = 0; a < sim->nspecies; a++)
    if (!strcasecmp(sim->species[a].name, name)) return a;
  return -1;
}

/* "1=small 2=large 3=small:fixed" -> map[type], fixed[type]. */
static sf_status parse_type_map(const cfg *c, const sf_sim *sim, const char *s, int *map, int *fixed, int maxt) {
  char buf[1024];
  snprintf(buf, sizeof buf, "%s", s);
  char *save = NULL;
  for (char *tok = strtok_r(buf, " \t,", &save); tok; tok = strtok_r(NULL, " \t,", &save)) {
    char *eq = strchr(tok, '=');
    if (!eq) return sf_ini_errf(c, "particles", "type_map", "expected entries TYPE=SPECIES[:fixed], got '%s'", tok);
    *eq = 0;
    char *e;
    long t = strtol(tok, &e, 10);
    if (*e || t < 1 || t >= maxt)
      return sf_ini_errf(c, "particles", "type_map", "type must be an integer in [1, %d], got '%s'", maxt - 1, tok);
    char *name = eq + 1, *colon = strchr(name, ':');
    int fx = 0;
    if (colon) {
      *colon = 0;
      if (strcasecmp(colon + 1, "fixed"))
        return sf_ini_errf(c, "particles", "type_map", "only ':fixed' may follow a species name, got ':%s'", colon + 1);
      fx = 1;
    }
    int a = species_index(sim, name);
    if (a < 0) return sf_ini_errf(c, "particles", "type_map", "unknown species '%s'", name);
    map[t] = a;
    fixed[t] = fx;
  }
  return SF_OK;
}

/* Jittered-free simple cubic lattice of spheres, species drawn by volume fraction. */
static sf_status create_lattice(const cfg *c, sf_sim *sim, uint64_t seed) {
  const char *sec = "particles";
  double lo[3], hi[3], spacing = 0.0, vsig = 0.0;
  SF_CHECK(sf_ini_vec(c, sec, "lo", 1, lo));
  SF_CHECK(sf_ini_vec(c, sec, "hi", 1, hi));
  SF_CHECK(sf_ini_need_num(c, sec, "spacing", SF_INI_POS, &spacing));
  SF_CHECK(sf_ini_num(c, sec, "velocity", SF_INI_NONNEG, &vsig));
  double frac[SF_MAX_SPECIES] = {0};
  const char *fs = sf_ini_get(c, sec, "fraction");
  if (!fs) {
    frac[0] = 1.0;
  } else {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", fs);
    char *save = NULL;
    for (char *tok = strtok_r(buf, " \t,", &save); tok; tok = strtok_r(NULL, " \t,", &save)) {
      char *eq = strchr(tok, '=');
      double v;
      if (!eq || !sf_ini_parse_nums(eq + 1, &v, 1) || v < 0)
        return sf_ini_errf(c, sec, "fraction", "expected entries SPECIES=VOLUME_FRACTION, got '%s'", tok);
      *eq = 0;
      int a = species_index(sim, tok);
      if (a < 0) return sf_ini_errf(c, sec, "fraction", "unknown species '%s'", tok);
      frac[a] = v;
    }
  }
  double dmax = 0.0;
  for (int a = 0; a < sim->nspecies; a++)
    if (frac[a] > 0) dmax = fmax(dmax, sim->species[a].diameter * (1.0 + sim->species[a].spread));
  if (spacing < dmax)
    return sf_ini_errf(c, sec, "spacing", "must be at least the largest diameter %g m, got %g", dmax, spacing);
  /* number probabilities from volume fractions */
  double w[SF_MAX_SPECIES], wsum = 0.0;
  for (int a = 0; a < sim->nspecies; a++) {
    const double d = sim->species[a].diameter;
    w[a] = frac[a] / (d * d * d);
    wsum += w[a];
  }
  if (!(wsum > 0)) return sf_ini_errf(c, sec, "fraction", "all fractions are zero");
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  if (!rng) return SF_ERROR(SF_ENOMEM, "out of memory");
  gsl_rng_set(rng, (unsigned long)seed);
  int n[3];
  for (int d = 0; d < 3; d++) n[d] = (int)floor((hi[d] - lo[d]) / spacing);
  sf_status st = SF_OK;
  for (int ix = 0; ix < n[0] && st == SF_OK; ix++)
    for (int iy = 0; iy < n[1] && st == SF_OK; iy++)
      for (int iz = 0; iz < n[2] && st == SF_OK; iz++) {
        double u = gsl_rng_uniform(rng) * wsum, acc = 0.0;
        int a = 0;
        for (a = 0; a < sim->nspecies - 1; a++) {
          acc += w[a];
          if (u < acc) break;
        }
        const sf_species *spc = &sim->species[a];
        const double dia = spc->diameter * (1.0 + spc->spread * (2.0 * gsl_rng_uniform(rng) - 1.0));
        double x[3] = {lo[0] + (ix + 0.5) * spacing, lo[1] + (iy + 0.5) * spacing, lo[2] + (iz + 0.5) * spacing};
        double v[3] = {0, 0, 0};
        if (vsig > 0)
          for (int d = 0; d < 3; d++) v[d] = gsl_ran_gaussian(rng, vsig);
        st = sf_sim_add_particle(sim, 0, a, x, v, NULL, 0.5 * dia, 0);
      }
  gsl_rng_free(rng);
  return st;
}

/* iniparser silently drops keys given before any [section] and lets a repeated key
 * overwrite the first: scan the file the way iniparser splits it (comments '#'/';', "\"
 * continuation lines, sections and keys lower-cased) and refuse both, with line numbers. */
static sf_status check_lines(const cfg *c) {
  FILE *f = fopen(c->path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open configuration '%s': %s", c->path, strerror(errno));
  typedef struct seen {
    char key[320];
    int line;
  } seen;
  seen *tab = NULL;
  size_t n = 0, cap = 0;
  char line[4096], sec[256] = "";
  int ln = 0, cont = 0, insec = 0;
  sf_status st = SF_OK;
  while (st == SF_OK && fgets(line, sizeof line, f)) {
    ln++;
    size_t len = strlen(line);
    while (len > 0 && isspace((unsigned char)line[len - 1])) line[--len] = 0;
    const int was_cont = cont;
    cont = len > 0 && line[len - 1] == '\\';
    if (was_cont) continue; /* the rest of a value continued from the previous line */
    char *s = line;
    while (isspace((unsigned char)*s)) s++;
    if (!*s || *s == '#' || *s == ';') continue;
    if (*s == '[') {
      char *e = strrchr(s, ']');
      if (!e) continue; /* iniparser reports the syntax error */
      *e = 0;
      s++;
      while (isspace((unsigned char)*s)) s++;
      size_t k = strlen(s);
      while (k > 0 && isspace((unsigned char)s[k - 1])) s[--k] = 0;
      snprintf(sec, sizeof sec, "%s", s);
      for (char *q = sec; *q; q++) *q = (char)tolower((unsigned char)*q);
      insec = 1;
      continue;
    }
    char *eq = strchr(s, '=');
    if (!eq) continue; /* iniparser reports the syntax error */
    *eq = 0;
    size_t k = strlen(s);
    while (k > 0 && isspace((unsigned char)s[k - 1])) s[--k] = 0;
    for (char *q = s; *q; q++) *q = (char)tolower((unsigned char)*q);
    if (!insec) {
      st = SF_ERROR(SF_ECONFIG, "%s:%d: %s: key outside any section (put it under its [section] header)", c->path, ln, s);
      break;
    }
    char full[320];
    snprintf(full, sizeof full, "%.200s:%.100s", sec, s);
    for (size_t q = 0; q < n; q++)
      if (!strcmp(tab[q].key, full)) {
        st = SF_ERROR(SF_ECONFIG, "%s:%d: [%s] %s: duplicate key (first given at line %d)", c->path, ln, sec, s,
                      tab[q].line);
        break;
      }
    if (st != SF_OK) break;
    if (n == cap) {
      cap = cap ? 2 * cap : 64;
      seen *t = realloc(tab, cap * sizeof *tab);
      if (!t) {
        st = SF_ERROR(SF_ENOMEM, "out of memory");
        break;
      }
      tab = t;
    }
    snprintf(tab[n].key, sizeof tab[n].key, "%s", full);
    tab[n].line = ln;
    n++;
  }
  free(tab);
  fclose(f);
  return st;
}

static char ini_err[1024];
static int ini_errback(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  size_t n = strlen(ini_err);
  if (n < sizeof ini_err - 1) vsnprintf(ini_err + n, sizeof ini_err - n, fmt, ap);
  va_end(ap);
  return 0;
}

sf_status sf_config_load(const char *path, sf_sim *sim, sf_run_config *rc) {
  memset(rc, 0, sizeof *rc);
  snprintf(rc->path, sizeof rc->path, "%s", path);
  rc->health_every = 1000;
  rc->max_overlap = 0.1;
  rc->seed = 1;
  strcpy(rc->outdir, "out");
  strcpy(rc->dump_pattern, "dump.*.lammpstrj");
  strcpy(rc->thermo_name, "thermo.csv");
  strcpy(rc->checkpoint_name, "checkpoint.sfck");
  rc->checkpoint_every = 600.0;
  rc->thermo_every = 1000;

  FILE *f = fopen(path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open configuration '%s': %s", path, strerror(errno));
  fclose(f);
  ini_err[0] = 0;
  iniparser_set_error_callback(ini_errback);
  dictionary *d = iniparser_load(path);
  iniparser_set_error_callback(NULL);
  if (!d) {
    size_t n = strlen(ini_err);
    while (n > 0 && (ini_err[n - 1] == '\n' || ini_err[n - 1] == ' ')) ini_err[--n] = 0;
    for (char *q = ini_err; *q; q++)
      if (*q == '\n') *q = ' ';
    return SF_ERROR(SF_ECONFIG, "%s: not a valid INI file: %s", path, ini_err[0] ? ini_err : "parse error");
  }
  cfg c = {path, d};
  cfg *cp = &c;
  sf_status st = SF_OK;
#define TRY(expr)                 \
  do {                            \
    if ((st = (expr)) != SF_OK) { \
      goto done;                  \
    }                             \
  } while (0)
  TRY(check_lines(cp));
  TRY(check_schema(cp));

  /* contact defaults first: walls and pairs inherit them */
  TRY(read_contact(cp, "contact", &sim->contact));

  const int nsec = iniparser_getnsec(d);
  const int is_heap = iniparser_find_entry(d, "heap");
  if (is_heap) {
    for (int s = 0; s < nsec; s++) {
      const char *sec = iniparser_getsecname(d, s);
      if (!strncmp(sec, "species.", 8) || !strncmp(sec, "wall.", 5) || !strcmp(sec, "particles") ||
          !strcmp(sec, "domain") || !strncmp(sec, "contact.", 8)) {
        st = sf_ini_errf(cp, sec, NULL,
                         "not allowed together with [heap] (the heap defines its own species, box and walls)");
        goto done;
      }
    }
    sf_heap_config hc;
    TRY(sf_heap_config_read(cp, &hc));
    TRY(sf_heap_create(&rc->heap, &hc, sim));
  }
  /* species, in file order */
  for (int s = 0; s < nsec && !is_heap; s++) {
    const char *sec = iniparser_getsecname(d, s);
    if (strncmp(sec, "species.", 8)) continue;
    sf_species sp;
    memset(&sp, 0, sizeof sp);
    if (strlen(sec + 8) >= SF_NAME_LEN) {
      st = sf_ini_errf(cp, sec, NULL, "species name too long (at most %d characters)", SF_NAME_LEN - 1);
      goto done;
    }
    snprintf(sp.name, sizeof sp.name, "%s", sec + 8);
    TRY(sf_ini_need_num(cp, sec, "diameter", SF_INI_POS, &sp.diameter));
    TRY(sf_ini_need_num(cp, sec, "density", SF_INI_POS, &sp.density));
    TRY(sf_ini_num(cp, sec, "spread", SF_INI_FRAC, &sp.spread));
    if (sim->nspecies >= SF_MAX_SPECIES) {
      st = sf_ini_errf(cp, sec, NULL, "too many species (at most %d)", SF_MAX_SPECIES);
      goto done;
    }
    TRY(sf_sim_add_species(sim, &sp, NULL));
  }
  /* pair overrides [contact.A.B] */
  for (int s = 0; s < nsec; s++) {
    const char *sec = iniparser_getsecname(d, s);
    if (strncmp(sec, "contact.", 8)) continue;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", sec + 8);
    char *dot = strchr(buf, '.');
    if (!dot) {
      st = sf_ini_errf(cp, sec, NULL, "expected [contact.SPECIES_A.SPECIES_B]");
      goto done;
    }
    *dot = 0;
    int a = species_index(sim, buf), b = species_index(sim, dot + 1);
    if (a < 0 || b < 0) {
      st = sf_ini_errf(cp, sec, NULL, "unknown species '%s'", a < 0 ? buf : dot + 1);
      goto done;
    }
    sf_contact_spec cs = sim->contact;
    TRY(read_contact(cp, sec, &cs));
    TRY(sf_sim_set_pair_contact(sim, a, b, &cs));
  }

  if (!is_heap && sim->nspecies == 0) {
    st = SF_ERROR(SF_ECONFIG, "%s: no [species.NAME] section: at least one species is required", path);
    goto done;
  }
  /* domain */
  TRY(sf_ini_vec(cp, "domain", "lo", 0, sim->lo));
  TRY(sf_ini_vec(cp, "domain", "hi", 0, sim->hi));
  const int have_lo = is_heap || sf_ini_get(cp, "domain", "lo") != NULL,
            have_hi = is_heap || sf_ini_get(cp, "domain", "hi") != NULL;
  {
    const char *per = sf_ini_get(cp, "domain", "periodic");
    if (per) {
      for (const char *q = per; *q; q++) {
        if (*q == ' ' || *q == ',' || *q == '\t') continue;
        char ch = (char)tolower((unsigned char)*q);
        if (ch < 'x' || ch > 'z') {
          st = sf_ini_errf(cp, "domain", "periodic", "expected a list of axes from x, y, z, got '%s'", per);
          goto done;
        }
        sim->periodic[ch - 'x'] = 1;
      }
    }
  }
  {
    const char *gs = sf_ini_get(cp, "gravity", "g");
    if (gs && !sf_ini_parse_nums(gs, sim->g, 3)) {
      st = sf_ini_errf(cp, "gravity", "g", "expected three numbers 'gx gy gz' in m/s^2, got '%s'", gs);
      goto done;
    }
  }

  /* walls */
  for (int s = 0; s < nsec; s++) {
    const char *sec = iniparser_getsecname(d, s);
    if (strncmp(sec, "wall.", 5)) continue;
    sf_wall w;
    memset(&w, 0, sizeof w);
    snprintf(w.name, sizeof w.name, "%s", sec + 5);
    TRY(sf_ini_vec(cp, sec, "point", 1, w.p));
    TRY(sf_ini_vec(cp, sec, "normal", 1, w.n));
    if (!(fabs(w.n[0]) + fabs(w.n[1]) + fabs(w.n[2]) > 0)) {
      st = sf_ini_errf(cp, sec, "normal", "must be a non-zero vector");
      goto done;
    }
    const int bu = sf_ini_get(cp, sec, "u") != NULL, bh = sf_ini_get(cp, sec, "half_u") != NULL,
              bv = sf_ini_get(cp, sec, "half_v") != NULL;
    if (bu || bh || bv) {
      if (!(bu && bh && bv)) {
        st = sf_ini_errf(cp, sec,
                         !bu   ? "u"
                         : !bh ? "half_u"
                               : "half_v",
                         "a bounded wall needs all of u, half_u and half_v");
        goto done;
      }
      w.bounded = 1;
      TRY(sf_ini_vec(cp, sec, "u", 1, w.u));
      TRY(sf_ini_need_num(cp, sec, "half_u", SF_INI_POS, &w.hu));
      TRY(sf_ini_need_num(cp, sec, "half_v", SF_INI_POS, &w.hv));
    }
    TRY(sf_ini_bool(cp, sec, "sticking", &w.sticking));
    w.contact = sim->contact;
    TRY(read_contact(cp, sec, &w.contact));
    TRY(sf_sim_add_wall(sim, &w, NULL));
  }

  /* run control */
  {
    double v;
    v = 0.0;
    TRY(sf_ini_num(cp, "run", "dt", SF_INI_POS, &v));
    sim->dt = v;
    if (sim->dt > 0.0) {
      /* the same limit sf_sim_setup applies, reported at the key */
      double tcmin = INFINITY;
      for (int a = 0; a < sim->nspecies; a++)
        for (int b = 0; b < sim->nspecies; b++)
          tcmin = fmin(tcmin, sim->has_pair_contact[a][b] ? sim->pair_contact[a][b].tc : sim->contact.tc);
      for (int w = 0; w < sim->nwalls; w++) tcmin = fmin(tcmin, sim->walls[w].contact.tc);
      if (sim->dt > tcmin / 10.0) {
        st = sf_ini_errf(cp, "run", "dt",
                         "expected at most tc/10 = %g s (smallest collision time %g s; the contact would be "
                         "under-resolved), got %g",
                         tcmin / 10.0, tcmin, sim->dt);
        goto done;
      }
    }
    TRY(sf_ini_num(cp, "run", "skin", SF_INI_POS, &sim->skin));
    double steps = -1, time = -1;
    TRY(sf_ini_num(cp, "run", "steps", SF_INI_INT_NONNEG, &steps));
    TRY(sf_ini_num(cp, "run", "time", SF_INI_NONNEG, &time));
    if (steps >= 0 && time >= 0) {
      st = sf_ini_errf(cp, "run", "time", "give either steps or time, not both");
      goto done;
    }
    if (steps < 0 && time < 0 && !is_heap) {
      st = sf_ini_errf(cp, "run", "steps", "required key is missing (give steps or time)");
      goto done;
    }
    double thr = 0, seed = 1, he = 1000, mo = 0.1;
    TRY(sf_ini_num(cp, "run", "threads", SF_INI_INT_NONNEG, &thr));
    TRY(sf_ini_num(cp, "run", "seed", SF_INI_INT_NONNEG, &seed));
    TRY(sf_ini_num(cp, "run", "health_every", SF_INI_INT_POS, &he));
    TRY(sf_ini_num(cp, "run", "max_overlap", SF_INI_POS, &mo));
    rc->threads = (int)thr;
    rc->seed = (uint64_t)seed;
    rc->health_every = (int64_t)he;
    rc->max_overlap = mo;
    rc->steps = steps >= 0 ? (int64_t)steps : -1;
    if (time >= 0) {
      /* dt may still be 0 (tc/40 default); resolve with the smallest tc now */
      double dt = sim->dt;
      if (dt == 0.0) {
        double tcmin = sim->contact.tc;
        for (int a = 0; a < sim->nspecies; a++)
          for (int b = 0; b < sim->nspecies; b++)
            if (sim->has_pair_contact[a][b]) tcmin = fmin(tcmin, sim->pair_contact[a][b].tc);
        for (int w = 0; w < sim->nwalls; w++) tcmin = fmin(tcmin, sim->walls[w].contact.tc);
        dt = tcmin / 40.0;
      }
      rc->steps = (int64_t)llround(time / dt);
    }
  }

  /* output */
  {
    TRY(sf_ini_str(cp, "output", "dir", rc->outdir, sizeof rc->outdir));
    TRY(sf_ini_str(cp, "output", "dump", rc->dump_pattern, sizeof rc->dump_pattern));
    if (!strchr(rc->dump_pattern, '*')) {
      st = sf_ini_errf(cp, "output", "dump", "file name must contain '*' (replaced by the step number), got '%s'",
                       rc->dump_pattern);
      goto done;
    }
    TRY(sf_ini_str(cp, "output", "thermo", rc->thermo_name, sizeof rc->thermo_name));
    double de = -1, di = -1, te = 1000;
    TRY(sf_ini_num(cp, "output", "dump_every", SF_INI_INT_NONNEG, &de));
    TRY(sf_ini_num(cp, "output", "dump_interval", SF_INI_NONNEG, &di));
    TRY(sf_ini_num(cp, "output", "thermo_every", SF_INI_INT_POS, &te));
    if (de >= 0 && di >= 0) {
      st = sf_ini_errf(cp, "output", "dump_interval", "give either dump_every or dump_interval, not both");
      goto done;
    }
    rc->dump_every = de >= 0 ? (int64_t)de : 0;
    if (rc->heap && de < 0 && di < 0) di = rc->heap->cfg.dump_interval;
    if (di > 0) {
      double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
      rc->dump_every = (int64_t)llround(di / dt);
      if (rc->dump_every < 1) rc->dump_every = 1;
    }
    rc->thermo_every = (int64_t)te;
    TRY(sf_ini_bool(cp, "output", "dump_gzip", &rc->dump_gzip));
    TRY(sf_ini_str(cp, "output", "checkpoint", rc->checkpoint_name, sizeof rc->checkpoint_name));
    {
      double ce = -1, ci = -1;
      TRY(sf_ini_num(cp, "output", "cg_every", SF_INI_INT_NONNEG, &ce));
      TRY(sf_ini_num(cp, "output", "cg_interval", SF_INI_NONNEG, &ci));
      if (ce >= 0 && ci >= 0) {
        st = sf_ini_errf(cp, "output", "cg_interval", "give either cg_every or cg_interval, not both");
        goto done;
      }
      rc->cg_every = ce >= 0 ? (int64_t)ce : 0;
      if (ci > 0) {
        double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
        rc->cg_every = (int64_t)llround(ci / dt);
        if (rc->cg_every < 1) rc->cg_every = 1;
      }
    }
    {
      double ve = -1, vi = -1;
      TRY(sf_ini_num(cp, "output", "vtk_every", SF_INI_INT_NONNEG, &ve));
      TRY(sf_ini_num(cp, "output", "vtk_interval", SF_INI_NONNEG, &vi));
      if (ve >= 0 && vi >= 0) {
        st = sf_ini_errf(cp, "output", "vtk_interval", "give either vtk_every or vtk_interval, not both");
        goto done;
      }
      rc->vtk_every = ve >= 0 ? (int64_t)ve : 0;
      if (vi > 0) {
        double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
        rc->vtk_every = (int64_t)llround(vi / dt);
        if (rc->vtk_every < 1) rc->vtk_every = 1;
      }
    }
    TRY(sf_ini_num(cp, "output", "checkpoint_every", SF_INI_ANY, &rc->checkpoint_every));
    const char *ds = sf_ini_get(cp, "output", "dump_start");
    if (ds) {
      if (!strcasecmp(ds, "steady")) rc->dump_start_steady = 1;
      else if (strcmp(ds, "0")) {
        st = sf_ini_errf(cp, "output", "dump_start", "expected 0 (from the start) or steady, got '%s'", ds);
        goto done;
      }
    }
  }

  /* particles */
  if (!is_heap) {
    const char *file = sf_ini_get(cp, "particles", "file");
    const char *create = sf_ini_get(cp, "particles", "create");
    double mo = sim->max_initial_overlap;
    TRY(sf_ini_num(cp, "particles", "max_overlap", SF_INI_POS, &mo));
    sim->max_initial_overlap = mo;
    if (file && create) {
      st = sf_ini_errf(cp, "particles", "create", "give either file or create, not both");
      goto done;
    }
    if (!file && !create) {
      st = sf_ini_errf(cp, "particles", "file", "required key is missing (give file or create)");
      goto done;
    }
    if (create) {
      if (strcasecmp(create, "lattice")) {
        st = sf_ini_errf(cp, "particles", "create", "expected 'lattice', got '%s'", create);
        goto done;
      }
      TRY(create_lattice(cp, sim, rc->seed));
    } else {
      /* relative to the configuration's directory */
      char fpath[SF_PATH_LEN];
      const char *slash = strrchr(path, '/');
      if (file[0] != '/' && slash)
        snprintf(fpath, sizeof fpath, "%.*s/%s", (int)(slash - path), path, file);
      else
        snprintf(fpath, sizeof fpath, "%s", file);
      const char *fmt = sf_ini_get(cp, "particles", "format");
      const size_t fl = strlen(file);
      int is_csv = fl > 4 && !strcasecmp(file + fl - 4, ".csv");
      if (fmt) {
        if (!strcasecmp(fmt, "csv")) is_csv = 1;
        else if (!strcasecmp(fmt, "lammps")) is_csv = 0;
        else {
          st = sf_ini_errf(cp, "particles", "format", "expected csv or lammps, got '%s'", fmt);
          goto done;
        }
      }
      if (is_csv) {
        TRY(sf_read_particles_csv(fpath, sim));
      } else {
        int map[64], fixed[64];
        for (int t = 0; t < 64; t++) {
          map[t] = t - 1 < sim->nspecies ? t - 1 : -1;
          fixed[t] = 0;
        }
        const char *tm = sf_ini_get(cp, "particles", "type_map");
        if (tm) TRY(parse_type_map(cp, sim, tm, map, fixed, 64));
        double blo[3], bhi[3];
        int have_box = 0;
        TRY(sf_read_lammps_data(fpath, sim, map, fixed, 64, blo, bhi, &have_box));
        for (int k = 0; k < 3; k++) {
          if (!have_lo && have_box) sim->lo[k] = blo[k];
          if (!have_hi && have_box) sim->hi[k] = bhi[k];
        }
      }
    }
  }
  if (!is_heap && (!have_lo || !have_hi)) {
    if (!sf_ini_get(cp, "particles", "file") || strstr(sf_ini_get(cp, "particles", "file"), ".csv")) {
      st = sf_ini_errf(cp, "domain", !have_lo ? "lo" : "hi", "required key is missing (three numbers x y z, m)");
      goto done;
    }
  }
#undef TRY
done:
  iniparser_freedict(d);
  return st;
}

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

typedef struct cfg {
  const char *path;
  dictionary *d;
} cfg;

static sf_status cfg_err(const cfg *c, const char *sec, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static sf_status cfg_err(const cfg *c, const char *sec, const char *key, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return sf_ini_error(c->path, sec, key, msg);
}

static const char *get(const cfg *c, const char *sec, const char *key) {
  char full[512];
  snprintf(full, sizeof full, "%s:%s", sec, key);
  return iniparser_getstring(c->d, full, NULL);
}

static sf_status need(const cfg *c, const char *sec, const char *key, const char **out) {
  *out = get(c, sec, key);
  if (!*out || !**out) return cfg_err(c, sec, key, "required key is missing");
  return SF_OK;
}

/* Parse n numbers separated by spaces or commas. */
static int parse_nums(const char *s, double *v, int n) {
  const char *p = s;
  for (int k = 0; k < n; k++) {
    while (*p == ' ' || *p == '\t' || *p == ',') p++;
    char *e;
    errno = 0;
    v[k] = strtod(p, &e);
    if (e == p || errno == ERANGE || !isfinite(v[k])) return 0;
    p = e;
  }
  while (*p == ' ' || *p == '\t' || *p == ',') p++;
  return *p == 0;
}

/* Range codes for get_num. */
enum { R_ANY, R_POS, R_NONNEG, R_UNIT_OC, R_FRAC, R_INT_POS, R_INT_NONNEG };
static const char *range_text(int r) {
  switch (r) {
    case R_POS: return "a number > 0";
    case R_NONNEG: return "a number >= 0";
    case R_UNIT_OC: return "a number in (0, 1]";
    case R_FRAC: return "a number in [0, 1)";
    case R_INT_POS: return "an integer >= 1";
    case R_INT_NONNEG: return "an integer >= 0";
    default: return "a finite number";
  }
}

static int in_range(double v, int r) {
  switch (r) {
    case R_POS: return v > 0.0;
    case R_NONNEG: return v >= 0.0;
    case R_UNIT_OC: return v > 0.0 && v <= 1.0;
    case R_FRAC: return v >= 0.0 && v < 1.0;
    case R_INT_POS: return v >= 1.0 && v == floor(v) && v < 9.2e18;
    case R_INT_NONNEG: return v >= 0.0 && v == floor(v) && v < 9.2e18;
    default: return 1;
  }
}

/* Optional number: *out keeps its default when the key is absent. */
static sf_status get_num(const cfg *c, const char *sec, const char *key, int range, double *out) {
  const char *s = get(c, sec, key);
  if (!s) return SF_OK;
  double v;
  if (!parse_nums(s, &v, 1)) return cfg_err(c, sec, key, "expected %s, got '%s'", range_text(range), s);
  if (!in_range(v, range)) return cfg_err(c, sec, key, "expected %s, got %s", range_text(range), s);
  *out = v;
  return SF_OK;
}

static sf_status need_num(const cfg *c, const char *sec, const char *key, int range, double *out) {
  const char *s;
  SF_CHECK(need(c, sec, key, &s));
  return get_num(c, sec, key, range, out);
}

static sf_status get_vec(const cfg *c, const char *sec, const char *key, int required, double v[3]) {
  const char *s = get(c, sec, key);
  if (!s) return required ? cfg_err(c, sec, key, "required key is missing (three numbers x y z)") : SF_OK;
  if (!parse_nums(s, v, 3)) return cfg_err(c, sec, key, "expected three numbers 'x y z', got '%s'", s);
  return SF_OK;
}

static sf_status get_bool(const cfg *c, const char *sec, const char *key, int *out) {
  const char *s = get(c, sec, key);
  if (!s) return SF_OK;
  if (!strcasecmp(s, "true") || !strcasecmp(s, "yes") || !strcmp(s, "1") || !strcasecmp(s, "on")) *out = 1;
  else if (!strcasecmp(s, "false") || !strcasecmp(s, "no") || !strcmp(s, "0") || !strcasecmp(s, "off")) *out = 0;
  else return cfg_err(c, sec, key, "expected true or false, got '%s'", s);
  return SF_OK;
}

static sf_status get_str(const cfg *c, const char *sec, const char *key, char *out, size_t n) {
  const char *s = get(c, sec, key);
  if (!s) return SF_OK;
  if (strlen(s) >= n) return cfg_err(c, sec, key, "value too long (at most %zu characters)", n - 1);
  strcpy(out, s);
  return SF_OK;
}

/* Schema: the keys each kind of section accepts. */
static const char *keys_domain[] = {"lo", "hi", "periodic", NULL};
static const char *keys_gravity[] = {"g", NULL};
static const char *keys_contact[] = {"tc", "e", "mu", "kt_ratio", "gt_ratio", NULL};
static const char *keys_species[] = {"diameter", "density", "spread", NULL};
static const char *keys_wall[] = {"point", "normal", "u", "half_u", "half_v", "sticking", "tc", "e", "mu",
                                  "kt_ratio", "gt_ratio", NULL};
static const char *keys_particles[] = {"file", "format", "type_map", "create", "lo", "hi", "spacing",
                                       "fraction", "velocity", "max_overlap", NULL};
static const char *keys_run[] = {"dt",   "steps",        "time",        "skin",     "threads",
                                 "seed", "health_every", "max_overlap", "max_lost", NULL};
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
      return cfg_err(c, sec, NULL,
                     "unknown section (expected domain, gravity, contact, contact.A.B, species.NAME, "
                     "wall.NAME, particles, heap, run or output)");
    SF_CHECK(sf_ini_check_keys(c->d, c->path, sec, schema));
  }
  return SF_OK;
}

static sf_status read_contact(const cfg *c, const char *sec, sf_contact_spec *cs) {
  SF_CHECK(get_num(c, sec, "tc", R_POS, &cs->tc));
  SF_CHECK(get_num(c, sec, "e", R_UNIT_OC, &cs->e));
  SF_CHECK(get_num(c, sec, "mu", R_NONNEG, &cs->mu));
  SF_CHECK(get_num(c, sec, "kt_ratio", R_POS, &cs->kt_ratio));
  SF_CHECK(get_num(c, sec, "gt_ratio", R_NONNEG, &cs->gt_ratio));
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
    if (!eq) return cfg_err(c, "particles", "type_map", "expected entries TYPE=SPECIES[:fixed], got '%s'", tok);
    *eq = 0;
    char *e;
    long t = strtol(tok, &e, 10);
    if (*e || t < 1 || t >= maxt)
      return cfg_err(c, "particles", "type_map", "type must be an integer in [1, %d], got '%s'", maxt - 1, tok);
    char *name = eq + 1, *colon = strchr(name, ':');
    int fx = 0;
    if (colon) {
      *colon = 0;
      if (strcasecmp(colon + 1, "fixed"))
        return cfg_err(c, "particles", "type_map", "only ':fixed' may follow a species name, got ':%s'", colon + 1);
      fx = 1;
    }
    int a = species_index(sim, name);
    if (a < 0) return cfg_err(c, "particles", "type_map", "unknown species '%s'", name);
    map[t] = a;
    fixed[t] = fx;
  }
  return SF_OK;
}

/* Refuse a run whose particle count would need more memory than the machine has (estimated
 * at SF_BYTES_PER_PARTICLE, an upper bound of particle arrays, lists and history). */
#define SF_BYTES_PER_PARTICLE 1024.0
static sf_status check_count(const cfg *c, const char *sec, const char *key, double n, const char *what) {
  const double mem = sf_phys_mem_bytes(), need = n * SF_BYTES_PER_PARTICLE;
  if (!(n < 2.0e9) || (mem > 0 && need > mem))
    return cfg_err(c, sec, key,
                   "%s up to %.3g particles, about %.3g GiB, more than this machine's %.3g GiB of memory "
                   "(refused: check the sizes and units)",
                   what, n, need / 1073741824.0, mem / 1073741824.0);
  return SF_OK;
}

/* Jittered-free simple cubic lattice of spheres, species drawn by volume fraction. */
static sf_status create_lattice(const cfg *c, sf_sim *sim, uint64_t seed) {
  const char *sec = "particles";
  double lo[3], hi[3], spacing = 0.0, vsig = 0.0;
  SF_CHECK(get_vec(c, sec, "lo", 1, lo));
  SF_CHECK(get_vec(c, sec, "hi", 1, hi));
  SF_CHECK(need_num(c, sec, "spacing", R_POS, &spacing));
  SF_CHECK(get_num(c, sec, "velocity", R_NONNEG, &vsig));
  double frac[SF_MAX_SPECIES] = {0};
  const char *fs = get(c, sec, "fraction");
  if (!fs) {
    frac[0] = 1.0;
  } else {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", fs);
    char *save = NULL;
    for (char *tok = strtok_r(buf, " \t,", &save); tok; tok = strtok_r(NULL, " \t,", &save)) {
      char *eq = strchr(tok, '=');
      double v;
      if (!eq || !parse_nums(eq + 1, &v, 1) || v < 0)
        return cfg_err(c, sec, "fraction", "expected entries SPECIES=VOLUME_FRACTION, got '%s'", tok);
      *eq = 0;
      int a = species_index(sim, tok);
      if (a < 0) return cfg_err(c, sec, "fraction", "unknown species '%s'", tok);
      frac[a] = v;
    }
  }
  double dmax = 0.0;
  for (int a = 0; a < sim->nspecies; a++)
    if (frac[a] > 0) dmax = fmax(dmax, sim->species[a].diameter * (1.0 + sim->species[a].spread));
  if (spacing < dmax)
    return cfg_err(c, sec, "spacing", "must be at least the largest diameter %g m, got %g", dmax, spacing);
  /* number probabilities from volume fractions */
  double w[SF_MAX_SPECIES], wsum = 0.0;
  for (int a = 0; a < sim->nspecies; a++) {
    const double d = sim->species[a].diameter;
    w[a] = frac[a] / (d * d * d);
    wsum += w[a];
  }
  if (!(wsum > 0)) return cfg_err(c, sec, "fraction", "all fractions are zero");
  /* the lattice must lie in the box (particles outside are not silently dropped at step 0),
   * and its count must fit in memory */
  if (get(c, "domain", "lo") && get(c, "domain", "hi"))
    for (int d = 0; d < 3; d++)
      if (lo[d] < sim->lo[d] || hi[d] > sim->hi[d])
        return cfg_err(c, sec, lo[d] < sim->lo[d] ? "lo" : "hi",
                       "the lattice [%g, %g] along %c crosses the box [%g, %g] ([domain] lo, hi)", lo[d], hi[d],
                       (char)('x' + d), sim->lo[d], sim->hi[d]);
  double count = 1.0;
  for (int d = 0; d < 3; d++) {
    const double nd = fmax(0.0, floor((hi[d] - lo[d]) / spacing));
    count *= nd < 1e9 ? nd : INFINITY; /* one axis alone must not overflow the int below */
  }
  SF_CHECK(check_count(c, sec, "spacing", count, "the lattice holds"));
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

/* A length with an optional unit: m, cm, mm, or dl / d (multiples of the reference diameter). */
static sf_status get_len(const cfg *c, const char *sec, const char *key, double dref, int required, double *out) {
  const char *s = get(c, sec, key);
  if (!s) return required ? cfg_err(c, sec, key, "required key is missing (a length, e.g. '200 dl' or '0.88 m')") : SF_OK;
  char *e;
  errno = 0;
  double v = strtod(s, &e);
  if (e == s || errno == ERANGE || !isfinite(v)) return cfg_err(c, sec, key, "expected a length like '200 dl' or '0.88 m', got '%s'", s);
  while (*e == ' ') e++;
  double f = 1.0;
  if (!*e || !strcmp(e, "m")) f = 1.0;
  else if (!strcmp(e, "cm")) f = 1e-2;
  else if (!strcmp(e, "mm")) f = 1e-3;
  else if (!strcasecmp(e, "dl") || !strcasecmp(e, "d")) f = dref;
  else return cfg_err(c, sec, key, "unknown length unit '%s' (use m, cm, mm or dl)", e);
  if (!(v > 0)) return cfg_err(c, sec, key, "expected a length > 0, got '%s'", s);
  *out = v * f;
  return SF_OK;
}

/* A 2D flow rate: m2/s (default), cm2/s or mm2/s. */
static sf_status get_rate(const cfg *c, const char *sec, const char *key, double *out) {
  const char *s = get(c, sec, key);
  if (!s) return cfg_err(c, sec, key, "required key is missing (a 2D flow rate, e.g. '40 cm2/s')");
  char *e;
  errno = 0;
  double v = strtod(s, &e);
  if (e == s || errno == ERANGE || !isfinite(v)) return cfg_err(c, sec, key, "expected a flow rate like '40 cm2/s', got '%s'", s);
  while (*e == ' ') e++;
  double f = 1.0;
  if (!*e || !strcmp(e, "m2/s")) f = 1.0;
  else if (!strcmp(e, "cm2/s")) f = 1e-4;
  else if (!strcmp(e, "mm2/s")) f = 1e-6;
  else return cfg_err(c, sec, key, "unknown flow-rate unit '%s' (use m2/s, cm2/s or mm2/s)", e);
  if (!(v > 0)) return cfg_err(c, sec, key, "expected a flow rate > 0, got '%s'", s);
  *out = v * f;
  return SF_OK;
}

/* [heap]: the bounded heap of the paper's Fig. 1 (docs/heap.md). Builds species, box, walls
 * and the feed; the surface tracker's parameters go to rc. */
static sf_status load_heap(const cfg *c, sf_sim *sim, sf_run_config *rc) {
  const char *sec = "heap";
  const char *mode = get(c, sec, "mode");
  int density = 0;
  if (mode && !strcasecmp(mode, "density")) density = 1;
  else if (mode && strcasecmp(mode, "size")) return cfg_err(c, sec, "mode", "expected size or density, got '%s'", mode);
  double spread = 0.1;
  SF_CHECK(get_num(c, sec, "spread", R_FRAC, &spread));
  sf_species s0, s1;
  memset(&s0, 0, sizeof s0);
  memset(&s1, 0, sizeof s1);
  s0.spread = s1.spread = spread;
  double dref;
  if (!density) {
    double ds = 2e-3, dl = 4.4e-3, rho = 2500;
    SF_CHECK(get_len(c, sec, "d_s", 1.0, 0, &ds));
    SF_CHECK(get_len(c, sec, "d_l", 1.0, 0, &dl));
    SF_CHECK(get_num(c, sec, "rho", R_POS, &rho));
    if (!(dl >= ds)) return cfg_err(c, sec, "d_l", "expected d_l >= d_s (%g m), got %g m", ds, dl);
    snprintf(s0.name, sizeof s0.name, "small");
    snprintf(s1.name, sizeof s1.name, "large");
    s0.diameter = ds;
    s1.diameter = dl;
    s0.density = s1.density = rho;
    dref = dl;
  } else {
    double d = 3e-3, rl = 2500, rh = 7500;
    SF_CHECK(get_len(c, sec, "d", 1.0, 0, &d));
    SF_CHECK(get_num(c, sec, "rho_l", R_POS, &rl));
    SF_CHECK(get_num(c, sec, "rho_h", R_POS, &rh));
    if (!(rh >= rl)) return cfg_err(c, sec, "rho_h", "expected rho_h >= rho_l (%g kg/m^3), got %g", rl, rh);
    snprintf(s0.name, sizeof s0.name, "heavy");
    snprintf(s1.name, sizeof s1.name, "light");
    s0.diameter = s1.diameter = d;
    s0.density = rh;
    s1.density = rl;
    dref = d;
  }
  SF_CHECK(sf_sim_add_species(sim, &s0, NULL));
  SF_CHECK(sf_sim_add_species(sim, &s1, NULL));
  /* the fast feed stream would trigger list rebuilds every few steps with the usual
   * 0.2 d_s skin; 0.4 d_s halves the rebuilds for a few more list entries ([run] skin) */
  sim->skin = 0.4 * fmin(s0.diameter, s1.diameter);
  double W = 200 * dref, T = 6 * dref, slope = 25.0;
  SF_CHECK(get_len(c, sec, "w", dref, 0, &W));
  SF_CHECK(get_len(c, sec, "t", dref, 0, &T));
  SF_CHECK(get_num(c, sec, "slope", R_NONNEG, &slope));
  if (slope >= 60.0) return cfg_err(c, sec, "slope", "expected a base slope in [0, 60) degrees, got %g", slope);
  const double th = slope * M_PI / 180.0;
  const double zbase_left = W * tan(th);
  double H = zbase_left + 0.5 * W * tan(th) + 40 * dref + 0.1;
  SF_CHECK(get_len(c, sec, "h", dref, 0, &H));
  double q = 0, cin = 0.5;
  SF_CHECK(get_rate(c, sec, "q", &q));
  SF_CHECK(get_num(c, sec, "c_inlet", R_NONNEG, &cin));
  if (cin > 1.0) return cfg_err(c, sec, "c_inlet", "expected a volume concentration in [0, 1], got %g", cin);
  /* Feed defaults (the paper gives none): particles start at 0.5 m/s downwards (models.md),
   * 1 cm above the surface, in a band 2 d_l high. The zone is wide enough that the inlet
   * stream's solid fraction q / (width v_in) stays at or below 0.15, so random placement with
   * clearance keeps up with q; at least 4 d_l. */
  double fx = 0.0, drop = 0.01, band = 2 * dref, vin = 0.5;
  SF_CHECK(get_num(c, sec, "feed_velocity", R_POS, &vin));
  double fw = fmax(4 * dref, q / (0.15 * vin));
  {
    const char *fxs = get(c, sec, "feed_x");
    if (fxs) {
      double v;
      if (!parse_nums(fxs, &v, 1) || v < 0) SF_CHECK(get_len(c, sec, "feed_x", dref, 0, &fx));
      else fx = v;
    }
  }
  SF_CHECK(get_len(c, sec, "feed_width", dref, 0, &fw));
  SF_CHECK(get_len(c, sec, "drop", dref, 0, &drop));
  SF_CHECK(get_len(c, sec, "band", dref, 0, &band));
  if (fx + fw > W) return cfg_err(c, sec, "feed_width", "the feed zone (feed_x + feed_width = %g m) must fit in W = %g m", fx + fw, W);
  double seed = (double)rc->seed;
  SF_CHECK(get_num(c, sec, "seed", R_INT_NONNEG, &seed));
  rc->seed = (uint64_t)seed;
  /* box and walls */
  sim->lo[0] = sim->lo[1] = sim->lo[2] = 0.0;
  sim->hi[0] = W;
  sim->hi[1] = T;
  sim->hi[2] = H;
  sim->periodic[0] = sim->periodic[1] = sim->periodic[2] = 0;
  const struct {
    const char *name;
    double p[3], n[3];
    int sticking;
  } walls[5] = {
      {"front", {0, 0, 0}, {0, 1, 0}, 0},
      {"back", {0, T, 0}, {0, -1, 0}, 0},
      {"left", {0, 0, 0}, {1, 0, 0}, 0},
      {"right", {W, 0, 0}, {-1, 0, 0}, 0},
      {"base", {W, 0, 0}, {sin(th), 0, cos(th)}, 1},
  };
  for (int k = 0; k < 5; k++) {
    sf_wall w;
    memset(&w, 0, sizeof w);
    snprintf(w.name, sizeof w.name, "%s", walls[k].name);
    memcpy(w.p, walls[k].p, sizeof w.p);
    memcpy(w.n, walls[k].n, sizeof w.n);
    w.sticking = walls[k].sticking;
    w.contact = sim->contact;
    SF_CHECK(sf_sim_add_wall(sim, &w, NULL));
  }
  /* feed */
  sf_feed *f = NULL;
  SF_CHECK(sf_feed_create(&f, rc->seed));
  f->q = q;
  f->T = T;
  f->c_inlet = cin;
  f->x0 = fx;
  f->x1 = fx + fw;
  f->y0 = 0.0;
  f->y1 = T;
  f->drop = drop;
  f->band = band;
  f->vin = vin;
  f->species[0] = 0;
  f->species[1] = 1;
  f->z_surface = (W - f->x1) * tan(th);
  sf_feed_destroy(&sim->feed);
  sim->feed = f;
  /* run length and surface tracking */
  rc->is_heap = 1;
  rc->heap_W = W;
  rc->heap_T = T;
  rc->heap_slope = th;
  rc->heap_dref = dref;
  rc->t_end = -1;
  rc->t_after_steady = -1;
  SF_CHECK(get_num(c, sec, "t_end", R_POS, &rc->t_end));
  SF_CHECK(get_num(c, sec, "t_after_steady", R_NONNEG, &rc->t_after_steady));
  rc->surface_interval = 0.05;
  rc->surface_bin = 2 * dref;
  rc->steady_tol_x = 0.2;
  rc->steady_tol_t = 0.1;
  SF_CHECK(get_num(c, sec, "surface_interval", R_POS, &rc->surface_interval));
  SF_CHECK(get_len(c, sec, "surface_bin", dref, 0, &rc->surface_bin));
  SF_CHECK(get_num(c, sec, "steady_tol_x", R_POS, &rc->steady_tol_x));
  SF_CHECK(get_num(c, sec, "steady_tol_t", R_POS, &rc->steady_tol_t));
  if (!(W / rc->surface_bin <= SF_SURF_MAXBINS))
    return cfg_err(
        c, sec, "w",
        "W = %g m is %.3g surface bins of %g m, more than the surface tracker's %d (check the value and its unit)", W,
        W / rc->surface_bin, rc->surface_bin, SF_SURF_MAXBINS);
  if (rc->t_end < 0 && rc->t_after_steady < 0)
    return cfg_err(c, sec, "t_end", "required key is missing (give t_end, t_after_steady, or both)");
  {
    /* at most the box filled at random close packing with the smallest particles, and at most
     * what the feed delivers by t_end */
    const double dmin = fmin(s0.diameter, s1.diameter) * (1.0 - spread), vmin = M_PI / 6.0 * dmin * dmin * dmin;
    double nmax = 0.64 * W * T * H / vmin;
    if (rc->t_end > 0) nmax = fmin(nmax, q * T * rc->t_end / vmin);
    SF_CHECK(check_count(c, sec, "w", nmax, "the heap would hold"));
  }
  return SF_OK;
}

/* [output] dir must name a directory (empty would put every file under "/"); dump, thermo and
 * checkpoint are plain file names inside it (sf_path_check_name: no '/', "..", absolute path). */
static sf_status check_output_names(const cfg *c, const sf_run_config *rc) {
  if (!rc->outdir[0]) return cfg_err(c, "output", "dir", "empty directory name (give a directory, e.g. 'out')");
  const char *keys[3] = {"dump", "thermo", "checkpoint"};
  const char *vals[3] = {rc->dump_pattern, rc->thermo_name, rc->checkpoint_name};
  for (int k = 0; k < 3; k++)
    if (sf_path_check_name(vals[k]) != SF_OK) {
      char why[512];
      snprintf(why, sizeof why, "%s", sf_error_message());
      sf_error_clear();
      return cfg_err(c, "output", keys[k], "%s", why);
    }
  return SF_OK;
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
  rc->max_lost = 0.01;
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
        st = cfg_err(cp, sec, NULL, "not allowed together with [heap] (the heap defines its own species, box and walls)");
        goto done;
      }
    }
    TRY(load_heap(cp, sim, rc));
  }
  /* species, in file order */
  for (int s = 0; s < nsec && !is_heap; s++) {
    const char *sec = iniparser_getsecname(d, s);
    if (strncmp(sec, "species.", 8)) continue;
    sf_species sp;
    memset(&sp, 0, sizeof sp);
    if (strlen(sec + 8) >= SF_NAME_LEN) {
      st = cfg_err(cp, sec, NULL, "species name too long (at most %d characters)", SF_NAME_LEN - 1);
      goto done;
    }
    snprintf(sp.name, sizeof sp.name, "%s", sec + 8);
    TRY(need_num(cp, sec, "diameter", R_POS, &sp.diameter));
    TRY(need_num(cp, sec, "density", R_POS, &sp.density));
    TRY(get_num(cp, sec, "spread", R_FRAC, &sp.spread));
    if (sim->nspecies >= SF_MAX_SPECIES) {
      st = cfg_err(cp, sec, NULL, "too many species (at most %d)", SF_MAX_SPECIES);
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
      st = cfg_err(cp, sec, NULL, "expected [contact.SPECIES_A.SPECIES_B]");
      goto done;
    }
    *dot = 0;
    int a = species_index(sim, buf), b = species_index(sim, dot + 1);
    if (a < 0 || b < 0) {
      st = cfg_err(cp, sec, NULL, "unknown species '%s'", a < 0 ? buf : dot + 1);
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
  TRY(get_vec(cp, "domain", "lo", 0, sim->lo));
  TRY(get_vec(cp, "domain", "hi", 0, sim->hi));
  const int have_lo = is_heap || get(cp, "domain", "lo") != NULL, have_hi = is_heap || get(cp, "domain", "hi") != NULL;
  {
    const char *per = get(cp, "domain", "periodic");
    if (per) {
      for (const char *q = per; *q; q++) {
        if (*q == ' ' || *q == ',' || *q == '\t') continue;
        char ch = (char)tolower((unsigned char)*q);
        if (ch < 'x' || ch > 'z') {
          st = cfg_err(cp, "domain", "periodic", "expected a list of axes from x, y, z, got '%s'", per);
          goto done;
        }
        sim->periodic[ch - 'x'] = 1;
      }
    }
  }
  {
    const char *gs = get(cp, "gravity", "g");
    if (gs && !parse_nums(gs, sim->g, 3)) {
      st = cfg_err(cp, "gravity", "g", "expected three numbers 'gx gy gz' in m/s^2, got '%s'", gs);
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
    TRY(get_vec(cp, sec, "point", 1, w.p));
    TRY(get_vec(cp, sec, "normal", 1, w.n));
    if (!(fabs(w.n[0]) + fabs(w.n[1]) + fabs(w.n[2]) > 0)) {
      st = cfg_err(cp, sec, "normal", "must be a non-zero vector");
      goto done;
    }
    const int bu = get(cp, sec, "u") != NULL, bh = get(cp, sec, "half_u") != NULL, bv = get(cp, sec, "half_v") != NULL;
    if (bu || bh || bv) {
      if (!(bu && bh && bv)) {
        st = cfg_err(cp, sec, !bu ? "u" : !bh ? "half_u" : "half_v",
                     "a bounded wall needs all of u, half_u and half_v");
        goto done;
      }
      w.bounded = 1;
      TRY(get_vec(cp, sec, "u", 1, w.u));
      TRY(need_num(cp, sec, "half_u", R_POS, &w.hu));
      TRY(need_num(cp, sec, "half_v", R_POS, &w.hv));
    }
    TRY(get_bool(cp, sec, "sticking", &w.sticking));
    w.contact = sim->contact;
    TRY(read_contact(cp, sec, &w.contact));
    TRY(sf_sim_add_wall(sim, &w, NULL));
  }

  /* run control */
  {
    double v;
    v = 0.0;
    TRY(get_num(cp, "run", "dt", R_POS, &v));
    sim->dt = v;
    if (sim->dt > 0.0) {
      /* the same limit sf_sim_setup applies, reported at the key */
      double tcmin = INFINITY;
      for (int a = 0; a < sim->nspecies; a++)
        for (int b = 0; b < sim->nspecies; b++)
          tcmin = fmin(tcmin, sim->has_pair_contact[a][b] ? sim->pair_contact[a][b].tc : sim->contact.tc);
      for (int w = 0; w < sim->nwalls; w++) tcmin = fmin(tcmin, sim->walls[w].contact.tc);
      if (sim->dt > tcmin / 10.0) {
        st = cfg_err(cp, "run", "dt",
                     "expected at most tc/10 = %g s (smallest collision time %g s; the contact would be "
                     "under-resolved), got %g",
                     tcmin / 10.0, tcmin, sim->dt);
        goto done;
      }
    }
    TRY(get_num(cp, "run", "skin", R_POS, &sim->skin));
    double steps = -1, time = -1;
    TRY(get_num(cp, "run", "steps", R_INT_NONNEG, &steps));
    TRY(get_num(cp, "run", "time", R_NONNEG, &time));
    if (steps >= 0 && time >= 0) {
      st = cfg_err(cp, "run", "time", "give either steps or time, not both");
      goto done;
    }
    if (steps < 0 && time < 0 && !is_heap) {
      st = cfg_err(cp, "run", "steps", "required key is missing (give steps or time)");
      goto done;
    }
    double thr = 0, seed = 1, he = 1000, mo = 0.1;
    TRY(get_num(cp, "run", "threads", R_INT_NONNEG, &thr));
    TRY(get_num(cp, "run", "seed", R_INT_NONNEG, &seed));
    TRY(get_num(cp, "run", "health_every", R_INT_POS, &he));
    TRY(get_num(cp, "run", "max_overlap", R_POS, &mo));
    TRY(get_num(cp, "run", "max_lost", R_NONNEG, &rc->max_lost));
    if (rc->max_lost > 1.0) {
      st = cfg_err(cp, "run", "max_lost", "expected a fraction in [0, 1], got %g", rc->max_lost);
      goto done;
    }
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
    TRY(get_str(cp, "output", "dir", rc->outdir, sizeof rc->outdir));
    TRY(get_str(cp, "output", "dump", rc->dump_pattern, sizeof rc->dump_pattern));
    if (!strchr(rc->dump_pattern, '*')) {
      st = cfg_err(cp, "output", "dump", "file name must contain '*' (replaced by the step number), got '%s'",
                   rc->dump_pattern);
      goto done;
    }
    TRY(get_str(cp, "output", "thermo", rc->thermo_name, sizeof rc->thermo_name));
    double de = -1, di = -1, te = 1000;
    TRY(get_num(cp, "output", "dump_every", R_INT_NONNEG, &de));
    TRY(get_num(cp, "output", "dump_interval", R_NONNEG, &di));
    TRY(get_num(cp, "output", "thermo_every", R_INT_POS, &te));
    if (de >= 0 && di >= 0) {
      st = cfg_err(cp, "output", "dump_interval", "give either dump_every or dump_interval, not both");
      goto done;
    }
    rc->dump_every = de >= 0 ? (int64_t)de : 0;
    if (is_heap && de < 0 && di < 0) di = 0.05; /* the paper's output interval */
    if (di > 0) {
      double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
      rc->dump_every = (int64_t)llround(di / dt);
      if (rc->dump_every < 1) rc->dump_every = 1;
    }
    rc->thermo_every = (int64_t)te;
    TRY(get_bool(cp, "output", "dump_gzip", &rc->dump_gzip));
    TRY(get_str(cp, "output", "checkpoint", rc->checkpoint_name, sizeof rc->checkpoint_name));
    {
      double ce = -1, ci = -1;
      TRY(get_num(cp, "output", "cg_every", R_INT_NONNEG, &ce));
      TRY(get_num(cp, "output", "cg_interval", R_NONNEG, &ci));
      if (ce >= 0 && ci >= 0) {
        st = cfg_err(cp, "output", "cg_interval", "give either cg_every or cg_interval, not both");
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
      TRY(get_num(cp, "output", "vtk_every", R_INT_NONNEG, &ve));
      TRY(get_num(cp, "output", "vtk_interval", R_NONNEG, &vi));
      if (ve >= 0 && vi >= 0) {
        st = cfg_err(cp, "output", "vtk_interval", "give either vtk_every or vtk_interval, not both");
        goto done;
      }
      rc->vtk_every = ve >= 0 ? (int64_t)ve : 0;
      if (vi > 0) {
        double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
        rc->vtk_every = (int64_t)llround(vi / dt);
        if (rc->vtk_every < 1) rc->vtk_every = 1;
      }
    }
    TRY(get_num(cp, "output", "checkpoint_every", R_ANY, &rc->checkpoint_every));
    TRY(check_output_names(cp, rc));
    const char *ds = get(cp, "output", "dump_start");
    if (ds) {
      if (!strcasecmp(ds, "steady")) rc->dump_start_steady = 1;
      else if (strcmp(ds, "0")) {
        st = cfg_err(cp, "output", "dump_start", "expected 0 (from the start) or steady, got '%s'", ds);
        goto done;
      }
    }
  }

  /* particles */
  if (!is_heap) {
    const char *file = get(cp, "particles", "file");
    const char *create = get(cp, "particles", "create");
    double mo = sim->max_initial_overlap;
    TRY(get_num(cp, "particles", "max_overlap", R_POS, &mo));
    sim->max_initial_overlap = mo;
    if (file && create) {
      st = cfg_err(cp, "particles", "create", "give either file or create, not both");
      goto done;
    }
    if (!file && !create) {
      st = cfg_err(cp, "particles", "file", "required key is missing (give file or create)");
      goto done;
    }
    if (create) {
      if (strcasecmp(create, "lattice")) {
        st = cfg_err(cp, "particles", "create", "expected 'lattice', got '%s'", create);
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
      const char *fmt = get(cp, "particles", "format");
      const size_t fl = strlen(file);
      int is_csv = fl > 4 && !strcasecmp(file + fl - 4, ".csv");
      if (fmt) {
        if (!strcasecmp(fmt, "csv")) is_csv = 1;
        else if (!strcasecmp(fmt, "lammps")) is_csv = 0;
        else {
          st = cfg_err(cp, "particles", "format", "expected csv or lammps, got '%s'", fmt);
          goto done;
        }
      }
      if (is_csv) {
        TRY(sf_read_particles_csv(fpath, sim));
        if (have_lo && have_hi) TRY(sf_particles_check_input(sim, 0, fpath, 1));
      } else {
        int map[64], fixed[64];
        for (int t = 0; t < 64; t++) {
          map[t] = t - 1 < sim->nspecies ? t - 1 : -1;
          fixed[t] = 0;
        }
        const char *tm = get(cp, "particles", "type_map");
        if (tm) TRY(parse_type_map(cp, sim, tm, map, fixed, 64));
        double blo[3], bhi[3];
        int have_box = 0;
        TRY(sf_read_lammps_data(fpath, sim, map, fixed, 64, blo, bhi, &have_box));
        for (int k = 0; k < 3; k++) {
          if (!have_lo && have_box) sim->lo[k] = blo[k];
          if (!have_hi && have_box) sim->hi[k] = bhi[k];
        }
        TRY(sf_particles_check_input(sim, 0, fpath, 0));
      }
    }
  }
  if (!is_heap && (!have_lo || !have_hi)) {
    if (!get(cp, "particles", "file") || strstr(get(cp, "particles", "file"), ".csv")) {
      st = cfg_err(cp, "domain", !have_lo ? "lo" : "hi", "required key is missing (three numbers x y z, m)");
      goto done;
    }
  }
#undef TRY
done:
  iniparser_freedict(d);
  return st;
}

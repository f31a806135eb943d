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
/* Schema: the keys each kind of section accepts, with unit, default and range as documented
 * in docs/config.md (tests/unit/config_docs.c checks the two against each other). The
 * [heap] section's schema is the heap's own (src/heap/heap_config.c). */
#define K(key, type, unit, def, range, reason) \
  { key, type, unit, def, range, reason, NAN }
static const sf_ini_key keys_domain[] = {
    K("lo", SF_INI_T_VEC, "m", "from a LAMMPS data file, else required", "x y z", "the box of the particle file"),
    K("hi", SF_INI_T_VEC, "m", "from a LAMMPS data file, else required", "hi > lo", "the box of the particle file"),
    K("periodic", SF_INI_T_STR, "—", "none", "axes from x, y, z", "walls or open sides by default"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
static const sf_ini_key keys_gravity[] = {
    K("g", SF_INI_T_VEC, "m/s²", "0 0 -9.81", "any vector", "standard gravity along -z"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
#define CONTACT_KEYS(d_tc, d_e, d_mu, d_kt, d_gt)                                                               \
  K("tc", SF_INI_T_NUM, "s", d_tc, "> 0", "the paper's soft contacts, t_c = 1 ms"),                             \
      K("e", SF_INI_T_NUM, "—", d_e, "(0, 1]", "glass beads (the paper)"),                                      \
      K("mu", SF_INI_T_NUM, "—", d_mu, ">= 0", "glass beads (the paper)"),                                      \
      K("kt_ratio", SF_INI_T_NUM, "—", d_kt, "> 0", "the tangential period equals the normal one (models.md)"), \
      K("gt_ratio", SF_INI_T_NUM, "—", d_gt, ">= 0", "no tangential damping in the paper")
static const sf_ini_key keys_contact[] = {CONTACT_KEYS("1e-3", "0.8", "0.4", "2/7", "0"),
                                          {NULL, 0, NULL, NULL, NULL, NULL, 0}};
static const sf_ini_key keys_species[] = {K("diameter", SF_INI_T_NUM, "m", "required", "> 0", "no sensible default"),
                                          K("density", SF_INI_T_NUM, "kg/m³", "required", "> 0", "no sensible default"),
                                          K("spread", SF_INI_T_NUM, "—", "0", "[0, 1)", "monodisperse unless asked"),
                                          {NULL, 0, NULL, NULL, NULL, NULL, 0}};
static const sf_ini_key keys_wall[] = {
    K("point", SF_INI_T_VEC, "m", "required", "x y z", "no sensible default"),
    K("normal", SF_INI_T_VEC, "—", "required", "non-zero", "no sensible default"),
    K("u", SF_INI_T_VEC, "—", "—", "not parallel to the normal", "an infinite plane unless bounded"),
    K("half_u", SF_INI_T_NUM, "m", "—", "> 0", "an infinite plane unless bounded"),
    K("half_v", SF_INI_T_NUM, "m", "—", "> 0", "an infinite plane unless bounded"),
    K("sticking", SF_INI_T_BOOL, "bool", "false", "true or false", "an ordinary frictional wall"),
    CONTACT_KEYS("from [contact]", "from [contact]", "from [contact]", "from [contact]", "from [contact]"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
static const sf_ini_key keys_particles[] = {
    K("file", SF_INI_T_STR, "—", "—", "a readable file", "give file or create"),
    K("format", SF_INI_T_WORD, "—", "by extension", "lammps or csv", ".csv is CSV, anything else LAMMPS data"),
    K("type_map", SF_INI_T_STR, "—", "type t → species t−1", "TYPE=SPECIES[:fixed] ...", "LAMMPS type order"),
    K("create", SF_INI_T_WORD, "—", "—", "lattice", "give file or create"),
    K("lo", SF_INI_T_VEC, "m", "required with create", "x y z", "no sensible default"),
    K("hi", SF_INI_T_VEC, "m", "required with create", "x y z", "no sensible default"),
    K("spacing", SF_INI_T_NUM, "m", "required with create", ">= the largest diameter", "no sensible default"),
    K("fraction", SF_INI_T_STR, "—", "first species only", "SPECIES=FRACTION ...", "a single species"),
    K("velocity", SF_INI_T_NUM, "m/s", "0", ">= 0", "particles at rest"),
    K("max_overlap", SF_INI_T_NUM, "—", "0.1", "> 0", "a larger initial overlap is an input error"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
static const sf_ini_key keys_run[] = {
    K("steps", SF_INI_T_INT, "—", "one of steps/time required", "integer >= 0", "no sensible default"),
    K("time", SF_INI_T_NUM, "s", "", ">= 0", "no sensible default (steps = time/dt)"),
    K("dt", SF_INI_T_NUM, "s", "t_c/40", "> 0, <= t_c/10", "restitution error about 0.1 % with the predictor"),
    K("skin", SF_INI_T_NUM, "m", "0.2 × smallest diameter", "> 0", "few rebuilds for few extra list entries"),
    K("fast_skin", SF_INI_T_NUM, "—", "1 (4 in a heap)", "[1, 16]", "the feed stream of a heap sets the rebuild rate"),
    K("fast_steps", SF_INI_T_NUM, "steps", "40", ">= 1", "a flowing layer crosses skin/2 in about as many steps"),
    K("relist", SF_INI_T_INT, "particles", "32", "integer in [0, 64]",
      "a heap's rebuilds are set off by 1-3 splashed grains"),
    K("fuse", SF_INI_T_INT, "—", "1", "0 or 1", "the same bits, one pass over the particles less per step"),
    K("precision", SF_INI_T_WORD, "—", "double", "double or mixed", "bitwise the results of earlier versions"),
    K("threads", SF_INI_T_INT, "—", "OMP_NUM_THREADS", "integer >= 0", "results do not depend on it"),
    K("seed", SF_INI_T_INT, "—", "1", "integer >= 0", "reproducible runs"),
    K("health_every", SF_INI_T_INT, "steps", "1000", "integer >= 1", "cheap compared with 1000 steps"),
    K("max_overlap", SF_INI_T_NUM, "—", "0.1", "> 0", "10 % of the smaller diameter: contacts still resolved"),
    K("max_lost", SF_INI_T_NUM, "—", "0.01", "[0, 1]", "a run that loses more particles is not physical"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
static const sf_ini_key keys_output[] = {
    K("dir", SF_INI_T_STR, "—", "out", "a directory", "next to the working directory"),
    K("dump", SF_INI_T_STR, "—", "dump.*.lammpstrj", "a name with '*'", "LAMMPS's own naming"),
    K("dump_every", SF_INI_T_INT, "steps", "0 (no dumps)", "integer >= 0", "dumps are large"),
    K("dump_interval", SF_INI_T_NUM, "s", "—", ">= 0", "instead of dump_every"),
    K("dump_gzip", SF_INI_T_BOOL, "bool", "false", "true or false", "readable by every tool"),
    K("thermo", SF_INI_T_STR, "—", "thermo.csv", "a file name", "CSV for any tool"),
    K("thermo_every", SF_INI_T_INT, "steps", "1000", "integer >= 1", "a line costs little"),
    K("dump_start", SF_INI_T_WORD, "—", "0", "0 or steady", "from the start"),
    K("vtk_every", SF_INI_T_INT, "steps", "0 (none)", "integer >= 0", "frames are large"),
    K("vtk_interval", SF_INI_T_NUM, "s", "—", ">= 0", "instead of vtk_every"),
    K("cg_every", SF_INI_T_INT, "steps", "0 (none)", "integer >= 0", "coarse-graining costs a pass over particles"),
    K("cg_interval", SF_INI_T_NUM, "s", "—", ">= 0", "instead of cg_every"),
    K("checkpoint", SF_INI_T_STR, "—", "checkpoint.sfck", "a file name", "one checkpoint per output directory"),
    K("checkpoint_every", SF_INI_T_NUM, "s (wall clock)", "600", "any; < 0: only on a signal",
      "lose at most 10 minutes of a long run"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
#undef CONTACT_KEYS
#undef K

const sf_ini_key *sf_config_schema(const char *sec) {
  if (!strcmp(sec, "heap")) return sf_heap_schema();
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
    const sf_ini_key *schema = sf_config_schema(sec);
    if (!schema)
      return sf_ini_errf(c, sec, NULL,
                         "unknown section (expected domain, gravity, contact, contact.A.B, species.NAME, "
                         "wall.NAME, particles, heap, run or output)");
    SF_CHECK(sf_ini_check_section(c, sec, schema));
  }
  return SF_OK;
}

/* One key of a contact law; its range is the DEM's (sf_contact_invalid), checked nowhere else. */
static sf_status contact_key(const cfg *c, const char *sec, const char *key, sf_contact_spec *cs, double *field) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return SF_OK;
  const char *expected = NULL;
  double v = 0.0;
  if (!sf_ini_parse_nums(s, &v, 1)) {
    sf_contact_spec probe = *cs;
    *field = -1.0; /* out of every range: names the expectation */
    sf_contact_invalid(cs, &expected);
    *cs = probe;
    return sf_ini_errf(c, sec, key, "expected %s, got '%s'", expected ? expected : "a number", s);
  }
  *field = v;
  if (sf_contact_invalid(cs, &expected)) return sf_ini_errf(c, sec, key, "expected %s, got %s", expected, s);
  return SF_OK;
}

static sf_status read_contact(const cfg *c, const char *sec, sf_contact_spec *cs) {
  SF_CHECK(contact_key(c, sec, "tc", cs, &cs->tc));
  SF_CHECK(contact_key(c, sec, "e", cs, &cs->e));
  SF_CHECK(contact_key(c, sec, "mu", cs, &cs->mu));
  SF_CHECK(contact_key(c, sec, "kt_ratio", cs, &cs->kt_ratio));
  return contact_key(c, sec, "gt_ratio", cs, &cs->gt_ratio);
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

/* Refuse a run whose particle count would need more memory than the machine has (estimated
 * at SF_BYTES_PER_PARTICLE, an upper bound of particle arrays, lists and history). */
#define SF_BYTES_PER_PARTICLE 1024.0
static sf_status check_count(const cfg *c, const char *sec, const char *key, double n, const char *what) {
  const double mem = sf_phys_mem_bytes(), need = n * SF_BYTES_PER_PARTICLE;
  if (!(n < 2.0e9) || (mem > 0 && need > mem))
    return sf_ini_errf(c, sec, key,
                       "%s up to %.3g particles, about %.3g GiB, more than this machine's %.3g GiB of memory "
                       "(refused: check the sizes and units)",
                       what, n, need / 1073741824.0, mem / 1073741824.0);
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
  /* the lattice must lie in the box (particles outside are not silently dropped at step 0),
   * and its count must fit in memory */
  if (sf_ini_get(c, "domain", "lo") && sf_ini_get(c, "domain", "hi"))
    for (int d = 0; d < 3; d++)
      if (lo[d] < sim->lo[d] || hi[d] > sim->hi[d])
        return sf_ini_errf(c, sec, lo[d] < sim->lo[d] ? "lo" : "hi",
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

/* [species.NAME] in file order, the pair overrides [contact.A.B]. */
static sf_status load_species(const cfg *cp, sf_sim *sim, int is_heap) {
  const int nsec = iniparser_getnsec(cp->d);
  /* species, in file order */
  for (int s = 0; s < nsec && !is_heap; s++) {
    const char *sec = iniparser_getsecname(cp->d, s);
    if (strncmp(sec, "species.", 8)) continue;
    sf_species sp;
    memset(&sp, 0, sizeof sp);
    if (strlen(sec + 8) >= SF_NAME_LEN) {
      return sf_ini_errf(cp, sec, NULL, "species name too long (at most %d characters)", SF_NAME_LEN - 1);
    }
    snprintf(sp.name, sizeof sp.name, "%s", sec + 8);
    SF_CHECK(sf_ini_need_num(cp, sec, "diameter", SF_INI_POS, &sp.diameter));
    SF_CHECK(sf_ini_need_num(cp, sec, "density", SF_INI_POS, &sp.density));
    SF_CHECK(sf_ini_num(cp, sec, "spread", SF_INI_FRAC, &sp.spread));
    if (sim->nspecies >= SF_MAX_SPECIES) {
      return sf_ini_errf(cp, sec, NULL, "too many species (at most %d)", SF_MAX_SPECIES);
    }
    SF_CHECK(sf_sim_add_species(sim, &sp, NULL));
  }
  /* pair overrides [contact.A.B] */
  for (int s = 0; s < nsec; s++) {
    const char *sec = iniparser_getsecname(cp->d, s);
    if (strncmp(sec, "contact.", 8)) continue;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", sec + 8);
    char *dot = strchr(buf, '.');
    if (!dot) {
      return sf_ini_errf(cp, sec, NULL, "expected [contact.SPECIES_A.SPECIES_B]");
    }
    *dot = 0;
    int a = species_index(sim, buf), b = species_index(sim, dot + 1);
    if (a < 0 || b < 0) {
      return sf_ini_errf(cp, sec, NULL, "unknown species '%s'", a < 0 ? buf : dot + 1);
    }
    sf_contact_spec cs = sim->contact;
    SF_CHECK(read_contact(cp, sec, &cs));
    SF_CHECK(sf_sim_set_pair_contact(sim, a, b, &cs));
  }

  if (!is_heap && sim->nspecies == 0) {
    return SF_ERROR(SF_ECONFIG, "%s: no [species.NAME] section: at least one species is required", cp->path);
  }
  return SF_OK;
}

/* [domain] (lo, hi where given; periodic axes) and [gravity]. */
static sf_status load_domain(const cfg *cp, sf_sim *sim) {
  /* domain */
  SF_CHECK(sf_ini_vec(cp, "domain", "lo", 0, sim->lo));
  SF_CHECK(sf_ini_vec(cp, "domain", "hi", 0, sim->hi));
  {
    const char *per = sf_ini_get(cp, "domain", "periodic");
    if (per) {
      for (const char *q = per; *q; q++) {
        if (*q == ' ' || *q == ',' || *q == '\t') continue;
        char ch = (char)tolower((unsigned char)*q);
        if (ch < 'x' || ch > 'z') {
          return sf_ini_errf(cp, "domain", "periodic", "expected a list of axes from x, y, z, got '%s'", per);
        }
        sim->periodic[ch - 'x'] = 1;
      }
    }
  }
  {
    const char *gs = sf_ini_get(cp, "gravity", "g");
    if (gs && !sf_ini_parse_nums(gs, sim->g, 3)) {
      return sf_ini_errf(cp, "gravity", "g", "expected three numbers 'gx gy gz' in m/s^2, got '%s'", gs);
    }
  }
  return SF_OK;
}

/* [wall.NAME]: planes, optionally bounded rectangles and sticking, with their contact law. */
static sf_status load_walls(const cfg *cp, sf_sim *sim) {
  const int nsec = iniparser_getnsec(cp->d);
  /* walls */
  for (int s = 0; s < nsec; s++) {
    const char *sec = iniparser_getsecname(cp->d, s);
    if (strncmp(sec, "wall.", 5)) continue;
    sf_wall w;
    memset(&w, 0, sizeof w);
    snprintf(w.name, sizeof w.name, "%s", sec + 5);
    SF_CHECK(sf_ini_vec(cp, sec, "point", 1, w.p));
    SF_CHECK(sf_ini_vec(cp, sec, "normal", 1, w.n));
    if (!(fabs(w.n[0]) + fabs(w.n[1]) + fabs(w.n[2]) > 0)) {
      return sf_ini_errf(cp, sec, "normal", "must be a non-zero vector");
    }
    const int bu = sf_ini_get(cp, sec, "u") != NULL, bh = sf_ini_get(cp, sec, "half_u") != NULL,
              bv = sf_ini_get(cp, sec, "half_v") != NULL;
    if (bu || bh || bv) {
      if (!(bu && bh && bv)) {
        return sf_ini_errf(cp, sec,
                           !bu   ? "u"
                           : !bh ? "half_u"
                                 : "half_v",
                           "a bounded wall needs all of u, half_u and half_v");
      }
      w.bounded = 1;
      SF_CHECK(sf_ini_vec(cp, sec, "u", 1, w.u));
      SF_CHECK(sf_ini_need_num(cp, sec, "half_u", SF_INI_POS, &w.hu));
      SF_CHECK(sf_ini_need_num(cp, sec, "half_v", SF_INI_POS, &w.hv));
    }
    SF_CHECK(sf_ini_bool(cp, sec, "sticking", &w.sticking));
    w.contact = sim->contact;
    SF_CHECK(read_contact(cp, sec, &w.contact));
    SF_CHECK(sf_sim_add_wall(sim, &w, NULL));
  }
  return SF_OK;
}

/* [run] fast_skin and fast_steps: the adaptive skin (src/nbr/nbr_adaptive.c); relist: the
 * in-place re-listing of a few particles (src/nbr/nbr_relist.c); fuse: the kick-drift done by
 * the force pass before it (src/dem/forces.c). */
static sf_status load_fast_skin(const cfg *cp, sf_sim *sim) {
  double v = sim->fast_skin >= 1.0 ? sim->fast_skin : 1.0; /* a heap sets its own default */
  SF_CHECK(sf_ini_num(cp, "run", "fast_skin", SF_INI_POS, &v));
  if (!(v >= 1.0 && v <= 16.0)) return sf_ini_errf(cp, "run", "fast_skin", "expected a number in [1, 16], got %g", v);
  sim->fast_skin = v;
  v = sim->fast_steps > 0.0 ? sim->fast_steps : 40.0;
  SF_CHECK(sf_ini_num(cp, "run", "fast_steps", SF_INI_POS, &v));
  if (!(v >= 1.0)) return sf_ini_errf(cp, "run", "fast_steps", "expected a number >= 1, got %g", v);
  sim->fast_steps = v;
  long long rl = sim->relist >= 0 ? sim->relist : SF_RELIST_DEFAULT;
  SF_CHECK(sf_ini_int(cp, "run", "relist", 0, SF_RELIST_MAX, &rl));
  sim->relist = (int)rl;
  long long fu = sim->fuse;
  SF_CHECK(sf_ini_int(cp, "run", "fuse", 0, 1, &fu));
  sim->fuse = (int)fu;
  return SF_OK;
}

/* [run] precision: the arithmetic of the particle-particle contact law (docs/precision.md). */
static sf_status load_precision(const cfg *cp, sf_sim *sim) {
  const char *v = sf_ini_get(cp, "run", "precision");
  if (!v || strcmp(v, "double") == 0)
    sim->precision = SF_PRECISION_DOUBLE;
  else if (strcmp(v, "mixed") == 0)
    sim->precision = SF_PRECISION_MIXED;
  else
    return sf_ini_errf(cp, "run", "precision",
                       "expected double (the default) or mixed (a single-precision contact law), got '%s'", v);
  return SF_OK;
}

/* [run]: time step (checked against t_c/10 by the DEM), skin, length, threads, seed, health. */
static sf_status load_run(const cfg *cp, sf_sim *sim, sf_run_config *rc, int is_heap) {
  /* run control */
  {
    double v;
    v = 0.0;
    SF_CHECK(sf_ini_num(cp, "run", "dt", SF_INI_POS, &v));
    sim->dt = v;
    if (sim->dt > 0.0 && sf_sim_check_dt(sim, sim->dt) != SF_OK) {
      /* the limit sf_sim_setup applies (the one place it is checked), reported at the key */
      sf_error_clear();
      const double tcmin = sf_sim_tc_min(sim);
      return sf_ini_errf(cp, "run", "dt",
                         "expected at most tc/10 = %g s (smallest collision time %g s; the contact would be "
                         "under-resolved), got %g",
                         tcmin / 10.0, tcmin, sim->dt);
    }
    SF_CHECK(sf_ini_num(cp, "run", "skin", SF_INI_POS, &sim->skin));
    SF_CHECK(load_fast_skin(cp, sim));
    SF_CHECK(load_precision(cp, sim));
    double steps = -1, time = -1;
    SF_CHECK(sf_ini_num(cp, "run", "steps", SF_INI_INT_NONNEG, &steps));
    SF_CHECK(sf_ini_num(cp, "run", "time", SF_INI_NONNEG, &time));
    if (steps >= 0 && time >= 0) {
      return sf_ini_errf(cp, "run", "time", "give either steps or time, not both");
    }
    if (steps < 0 && time < 0 && !is_heap) {
      return sf_ini_errf(cp, "run", "steps", "required key is missing (give steps or time)");
    }
    double thr = 0, seed = 1, he = 1000, mo = 0.1;
    SF_CHECK(sf_ini_num(cp, "run", "threads", SF_INI_INT_NONNEG, &thr));
    SF_CHECK(sf_ini_num(cp, "run", "seed", SF_INI_INT_NONNEG, &seed));
    SF_CHECK(sf_ini_num(cp, "run", "health_every", SF_INI_INT_POS, &he));
    SF_CHECK(sf_ini_num(cp, "run", "max_overlap", SF_INI_POS, &mo));
    rc->threads = (int)thr;
    rc->seed = (uint64_t)seed;
    rc->health_every = (int64_t)he;
    rc->max_overlap = mo;
    SF_CHECK(sf_ini_num(cp, "run", "max_lost", SF_INI_NONNEG, &rc->max_lost));
    if (rc->max_lost > 1.0)
      return sf_ini_errf(cp, "run", "max_lost", "expected a fraction in [0, 1], got %g", rc->max_lost);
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
  return SF_OK;
}

/* [output]: directory, dumps, thermo, CG and VTK intervals, checkpoints. */
static sf_status load_output(const cfg *cp, const sf_sim *sim, sf_run_config *rc) {
  /* output */
  {
    SF_CHECK(sf_ini_str(cp, "output", "dir", rc->outdir, sizeof rc->outdir));
    SF_CHECK(sf_ini_str(cp, "output", "dump", rc->dump_pattern, sizeof rc->dump_pattern));
    if (!strchr(rc->dump_pattern, '*')) {
      return sf_ini_errf(cp, "output", "dump", "file name must contain '*' (replaced by the step number), got '%s'",
                         rc->dump_pattern);
    }
    SF_CHECK(sf_ini_str(cp, "output", "thermo", rc->thermo_name, sizeof rc->thermo_name));
    double de = -1, di = -1, te = 1000;
    SF_CHECK(sf_ini_num(cp, "output", "dump_every", SF_INI_INT_NONNEG, &de));
    SF_CHECK(sf_ini_num(cp, "output", "dump_interval", SF_INI_NONNEG, &di));
    SF_CHECK(sf_ini_num(cp, "output", "thermo_every", SF_INI_INT_POS, &te));
    if (de >= 0 && di >= 0) {
      return sf_ini_errf(cp, "output", "dump_interval", "give either dump_every or dump_interval, not both");
    }
    rc->dump_every = de >= 0 ? (int64_t)de : 0;
    if (rc->heap && de < 0 && di < 0) di = rc->heap->cfg.dump_interval;
    if (di > 0) {
      double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
      rc->dump_every = (int64_t)llround(di / dt);
      if (rc->dump_every < 1) rc->dump_every = 1;
    }
    rc->thermo_every = (int64_t)te;
    SF_CHECK(sf_ini_bool(cp, "output", "dump_gzip", &rc->dump_gzip));
    SF_CHECK(sf_ini_str(cp, "output", "checkpoint", rc->checkpoint_name, sizeof rc->checkpoint_name));
    {
      double ce = -1, ci = -1;
      SF_CHECK(sf_ini_num(cp, "output", "cg_every", SF_INI_INT_NONNEG, &ce));
      SF_CHECK(sf_ini_num(cp, "output", "cg_interval", SF_INI_NONNEG, &ci));
      if (ce >= 0 && ci >= 0) {
        return sf_ini_errf(cp, "output", "cg_interval", "give either cg_every or cg_interval, not both");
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
      SF_CHECK(sf_ini_num(cp, "output", "vtk_every", SF_INI_INT_NONNEG, &ve));
      SF_CHECK(sf_ini_num(cp, "output", "vtk_interval", SF_INI_NONNEG, &vi));
      if (ve >= 0 && vi >= 0) {
        return sf_ini_errf(cp, "output", "vtk_interval", "give either vtk_every or vtk_interval, not both");
      }
      rc->vtk_every = ve >= 0 ? (int64_t)ve : 0;
      if (vi > 0) {
        double dt = sim->dt > 0 ? sim->dt : sim->contact.tc / 40.0;
        rc->vtk_every = (int64_t)llround(vi / dt);
        if (rc->vtk_every < 1) rc->vtk_every = 1;
      }
    }
    SF_CHECK(sf_ini_num(cp, "output", "checkpoint_every", SF_INI_ANY, &rc->checkpoint_every));
    const char *ds = sf_ini_get(cp, "output", "dump_start");
    if (ds) {
      if (!strcasecmp(ds, "steady"))
        rc->dump_start_steady = 1;
      else if (strcmp(ds, "0")) {
        return sf_ini_errf(cp, "output", "dump_start", "expected 0 (from the start) or steady, got '%s'", ds);
      }
    }
  }
  return SF_OK;
}

/* The output directory and file names stay inside their place: no empty directory, no
 * '/', '.', '..' or control characters in the dump, thermo and checkpoint names. */
static sf_status check_output_names(const cfg *c, const sf_run_config *rc) {
  if (!rc->outdir[0]) return sf_ini_errf(c, "output", "dir", "empty directory name (give a directory, e.g. 'out')");
  const char *keys[3] = {"dump", "thermo", "checkpoint"};
  const char *vals[3] = {rc->dump_pattern, rc->thermo_name, rc->checkpoint_name};
  for (int k = 0; k < 3; k++)
    if (sf_path_check_name(vals[k]) != SF_OK) {
      char why[512];
      snprintf(why, sizeof why, "%s", sf_error_message());
      sf_error_clear();
      return sf_ini_errf(c, "output", keys[k], "%s", why);
    }
  return SF_OK;
}

/* [particles]: a LAMMPS data or CSV file (relative to the configuration) or a lattice; the box
 * from the data file where [domain] gives none. */
static sf_status load_particles(const cfg *cp, sf_sim *sim, const sf_run_config *rc, int is_heap, int have_lo,
                                int have_hi) {
  const char *path = cp->path;
  /* particles */
  if (!is_heap) {
    const char *file = sf_ini_get(cp, "particles", "file");
    const char *create = sf_ini_get(cp, "particles", "create");
    double mo = sim->max_initial_overlap;
    SF_CHECK(sf_ini_num(cp, "particles", "max_overlap", SF_INI_POS, &mo));
    sim->max_initial_overlap = mo;
    if (file && create) {
      return sf_ini_errf(cp, "particles", "create", "give either file or create, not both");
    }
    if (!file && !create) {
      return sf_ini_errf(cp, "particles", "file", "required key is missing (give file or create)");
    }
    if (create) {
      if (strcasecmp(create, "lattice")) {
        return sf_ini_errf(cp, "particles", "create", "expected 'lattice', got '%s'", create);
      }
      SF_CHECK(create_lattice(cp, sim, rc->seed));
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
        if (!strcasecmp(fmt, "csv"))
          is_csv = 1;
        else if (!strcasecmp(fmt, "lammps"))
          is_csv = 0;
        else {
          return sf_ini_errf(cp, "particles", "format", "expected csv or lammps, got '%s'", fmt);
        }
      }
      if (is_csv) {
        SF_CHECK(sf_read_particles_csv(fpath, sim));
        if (have_lo && have_hi) SF_CHECK(sf_particles_check_input(sim, 0, fpath, 1));
      } else {
        int map[64], fixed[64];
        for (int t = 0; t < 64; t++) {
          map[t] = t - 1 < sim->nspecies ? t - 1 : -1;
          fixed[t] = 0;
        }
        const char *tm = sf_ini_get(cp, "particles", "type_map");
        if (tm) SF_CHECK(parse_type_map(cp, sim, tm, map, fixed, 64));
        double blo[3], bhi[3];
        int have_box = 0;
        SF_CHECK(sf_read_lammps_data(fpath, sim, map, fixed, 64, blo, bhi, &have_box));
        for (int k = 0; k < 3; k++) {
          if (!have_lo && have_box) sim->lo[k] = blo[k];
          if (!have_hi && have_box) sim->hi[k] = bhi[k];
        }
        SF_CHECK(sf_particles_check_input(sim, 0, fpath, 0));
      }
    }
  }
  if (!is_heap && (!have_lo || !have_hi)) {
    if (!sf_ini_get(cp, "particles", "file") || strstr(sf_ini_get(cp, "particles", "file"), ".csv")) {
      return sf_ini_errf(cp, "domain", !have_lo ? "lo" : "hi", "required key is missing (three numbers x y z, m)");
    }
  }
  return SF_OK;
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

  cfg c;
  SF_CHECK(sf_ini_open(&c, path));
  const dictionary *d = c.d;
  cfg *cp = &c;
  sf_status st = SF_OK;
#define TRY(expr)                 \
  do {                            \
    if ((st = (expr)) != SF_OK) { \
      goto done;                  \
    }                             \
  } while (0)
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
  TRY(load_species(cp, sim, is_heap));
  TRY(load_domain(cp, sim));
  const int have_lo = is_heap || sf_ini_get(cp, "domain", "lo") != NULL,
            have_hi = is_heap || sf_ini_get(cp, "domain", "hi") != NULL;
  TRY(load_walls(cp, sim));
  TRY(load_run(cp, sim, rc, is_heap));
  TRY(load_output(cp, sim, rc));
  TRY(check_output_names(cp, rc));
  TRY(load_particles(cp, sim, rc, is_heap, have_lo, have_hi));
#undef TRY
done:
  sf_ini_close(&c);
  return st;
}

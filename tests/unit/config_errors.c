/* Every configuration error path of sf_config_load (src/io/config.c), plus the refusals of
 * sf_sim_setup that a configuration can trigger: each case writes a variant of a valid base
 * configuration into a temporary directory, loads it (and sets it up where the error is found
 * at set-up), and checks the message by substring. Located messages have the form
 *   FILE:LINE: [section] key: what was expected
 * and the test checks the complete "FILE:LINE: [section] key:" prefix, so the line number
 * is verified wherever the error names one (a missing key is located at its section
 * header). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/io.h"
#include "sf_test.h"

/* Base configuration, one string per line (line k is base[k - 1]). */
static const char *base[] = {
    "# segflux test configuration",   /* 1 */
    "[domain]",                       /* 2 */
    "lo = 0 0 0",                     /* 3 */
    "hi = 0.02 0.02 0.02",            /* 4 */
    "periodic = x y",                 /* 5 */
    "[gravity]",                      /* 6 */
    "g = 0 0 -9.81",                  /* 7 */
    "[contact]",                      /* 8 */
    "tc = 1e-3",                      /* 9 */
    "e = 0.8",                        /* 10 */
    "mu = 0.4",                       /* 11 */
    "[species.small]",                /* 12 */
    "diameter = 2e-3",                /* 13 */
    "density = 2500",                 /* 14 */
    "[species.large]",                /* 15 */
    "diameter = 3e-3",                /* 16 */
    "density = 2500",                 /* 17 */
    "[wall.floor]",                   /* 18 */
    "point = 0 0 0",                  /* 19 */
    "normal = 0 0 1",                 /* 20 */
    "sticking = false",               /* 21 */
    "[particles]",                    /* 22 */
    "create = lattice",               /* 23 */
    "lo = 0 0 0.001",                 /* 24 */
    "hi = 0.012 0.012 0.008",         /* 25 */
    "spacing = 3.5e-3",               /* 26 */
    "fraction = small=0.5 large=0.5", /* 27 */
    "[run]",                          /* 28 */
    "steps = 10",                     /* 29 */
    "[output]",                       /* 30 */
    "dir = out",                      /* 31 */
    "dump = dump.*.lammpstrj",        /* 32 */
};
#define NBASE ((int)(sizeof base / sizeof base[0]))

/* An edit replaces line `line` (1-based; NBASE + 1 appends) with text, which may hold
 * several lines separated by '\n' (later lines shift) or be "" (line blanked, numbering
 * kept). */
typedef struct edit {
  int line;
  const char *text;
} edit;

static char dir[256];
static int ncase = 0;

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  SF_TEST_REQUIRE(f != NULL, "cannot write %s", path);
  fputs(text, f);
  fclose(f);
}

/* Write the base with the edits applied to a new file; returns its path (static buffer). */
static const char *make_config(const edit *ed, int ned) {
  static char path[512];
  snprintf(path, sizeof path, "%s/case%02d.ini", dir, ++ncase);
  FILE *f = fopen(path, "w");
  SF_TEST_REQUIRE(f != NULL, "cannot write %s", path);
  for (int k = 1; k <= NBASE + 1; k++) {
    const char *t = k <= NBASE ? base[k - 1] : NULL;
    for (int e = 0; e < ned; e++)
      if (ed[e].line == k) t = ed[e].text;
    if (t) fprintf(f, "%s\n", t);
  }
  fclose(f);
  return path;
}

/* Load (and with setup != 0 also set up) the edited configuration; the call must fail and
 * the message contain every non-NULL needle. With line > 0 the first needle is prefixed by
 * "PATH:LINE: ". */
static void expect_error(const char *name, const edit *ed, int ned, int setup, int line, const char *needle,
                         const char *needle2) {
  const char *path = make_config(ed, ned);
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "sf_sim_create");
  sf_run_config rc;
  sf_error_clear();
  sf_status st = sf_config_load(path, sim, &rc);
  if (st == SF_OK && setup) st = sf_sim_setup(sim);
  const char *msg = sf_error_message();
  char want[1024];
  if (line > 0)
    snprintf(want, sizeof want, "%s:%d: %s", path, line, needle);
  else
    snprintf(want, sizeof want, "%s", needle);
  int ok = st != SF_OK && strstr(msg, want) != NULL;
  if (needle2) ok = ok && strstr(msg, needle2) != NULL;
  sf_test(ok, name, "status %d, message '%s', expected '%s'%s%s", st, st == SF_OK ? "(none: accepted)" : msg, want,
          needle2 ? " and '" : "", needle2 ? needle2 : "");
  sf_sim_destroy(&sim);
  sf_error_clear();
}

#define EDITS(...) ((const edit[]){__VA_ARGS__}), (int)(sizeof((const edit[]){__VA_ARGS__}) / sizeof(edit))

int main(void) {
  const char *tmp = getenv("TMPDIR");
  snprintf(dir, sizeof dir, "%s/segflux-config-XXXXXX", tmp && *tmp ? tmp : "/tmp");
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp failed");
  char path[512];
  /* particle files used by some cases */
  snprintf(path, sizeof path, "%s/overlap.csv", dir);
  write_file(path,
             "id,species,x,y,z,radius\n"
             "1,small,0.005,0.005,0.005,0.001\n"
             "2,small,0.006,0.005,0.005,0.001\n");
  snprintf(path, sizeof path, "%s/atoms.data", dir);
  write_file(path,
             "test atoms\n\n2 atoms\n2 atom types\n0 0.02 xlo xhi\n0 0.02 ylo yhi\n0 0.02 zlo zhi\n\nAtoms # sphere\n\n"
             "1 1 0.002 2500 0.005 0.005 0.005\n2 2 0.003 2500 0.010 0.010 0.010\n");

  /* the base itself is valid */
  {
    const char *p = make_config(NULL, 0);
    sf_sim *sim = NULL;
    sf_sim_create(&sim);
    sf_run_config rc;
    sf_error_clear();
    sf_status st = sf_config_load(p, sim, &rc);
    if (st == SF_OK) st = sf_sim_setup(sim);
    sf_test(st == SF_OK, "base configuration loads and sets up", "%s", sf_error_message());
    sf_test(st == SF_OK && sim->nspecies == 2 && sim->nwalls == 1 && sim->p.n == 18 && rc.steps == 10 &&
                sim->periodic[0] && sim->periodic[1] && !sim->periodic[2] && sim->contact.tc == 1e-3 &&
                sim->g[2] == -9.81 && sim->dt == 1e-3 / 40,
            "base configuration values", "nspecies %d nwalls %d n %zu steps %lld", sim->nspecies, sim->nwalls,
            sim->p.n, (long long)rc.steps);
    sf_sim_destroy(&sim);
  }
  /* a configuration file that does not exist */
  {
    sf_sim *sim = NULL;
    sf_sim_create(&sim);
    sf_run_config rc;
    sf_error_clear();
    snprintf(path, sizeof path, "%s/no-such.ini", dir);
    sf_status st = sf_config_load(path, sim, &rc);
    sf_test(st == SF_EIO && strstr(sf_error_message(), "cannot open configuration") &&
                strstr(sf_error_message(), "no-such.ini"),
            "missing configuration file", "%s", sf_error_message());
    sf_sim_destroy(&sim);
  }

  /* schema */
  expect_error("unknown section", EDITS({33, "[bogus]\nx = 1"}), 0, 33, "[bogus]: unknown section", NULL);
  expect_error("unknown key", EDITS({11, "mu = 0.4\nfoo = 1"}), 0, 12,
               "[contact] foo: unknown key (this section accepts: tc, e, mu, kt_ratio, gt_ratio)", NULL);
  expect_error("key outside any section", EDITS({1, "steps = 5"}), 0, 1, "steps: key outside any section", NULL);
  expect_error("duplicate key", EDITS({11, "mu = 0.4\nmu = 0.5"}), 0, 12,
               "[contact] mu: duplicate key (first given at line 11)", NULL);
  expect_error("broken INI syntax (line without '=')", EDITS({5, "periodic x y"}), 0, 0, "not a valid INI file",
               ":5: not a valid INI file: expected 'key = value', got 'periodic x y'");
  expect_error("broken INI syntax (unterminated section)", EDITS({18, "[wall.floor"}), 0, 0, "not a valid INI file",
               ":18: not a valid INI file: expected a section header '[name]', got '[wall.floor'");
  /* missing required keys (located at the section header) */
  expect_error("missing species diameter", EDITS({13, ""}), 0, 12, "[species.small] diameter: required key is missing",
               NULL);
  expect_error("missing species density", EDITS({17, ""}), 0, 15, "[species.large] density: required key is missing",
               NULL);
  expect_error("missing domain lo", EDITS({3, ""}), 0, 2, "[domain] lo: required key is missing", NULL);
  expect_error("missing domain hi", EDITS({4, ""}), 0, 2, "[domain] hi: required key is missing", NULL);
  expect_error("missing run steps", EDITS({29, ""}), 0, 28, "[run] steps: required key is missing (give steps or time)",
               NULL);
  expect_error("missing wall normal", EDITS({20, ""}), 0, 18, "[wall.floor] normal: required key is missing", NULL);
  expect_error("missing lattice spacing", EDITS({26, ""}), 0, 22, "[particles] spacing: required key is missing",
               NULL);
  expect_error("no species section", EDITS({12, ""}, {13, ""}, {14, ""}, {15, ""}, {16, ""}, {17, ""}), 0, 0,
               "no [species.NAME] section", NULL);
  expect_error("neither particle file nor create", EDITS({23, ""}), 0, 22,
               "[particles] file: required key is missing (give file or create)", NULL);
  /* numbers and ranges */
  expect_error("malformed number", EDITS({9, "tc = 1e-3x"}), 0, 9, "[contact] tc: expected a number > 0, got '1e-3x'",
               NULL);
  expect_error("empty value", EDITS({10, "e ="}), 0, 10, "[contact] e: expected a number in (0, 1], got ''", NULL);
  expect_error("e = 0 refused", EDITS({10, "e = 0"}), 0, 10, "[contact] e: expected a number in (0, 1], got 0", NULL);
  expect_error("e = 1.5 refused", EDITS({10, "e = 1.5"}), 0, 10, "[contact] e: expected a number in (0, 1], got 1.5",
               NULL);
  expect_error("tc = 0 refused", EDITS({9, "tc = 0"}), 0, 9, "[contact] tc: expected a number > 0, got 0", NULL);
  expect_error("tc < 0 refused", EDITS({9, "tc = -1e-3"}), 0, 9, "[contact] tc: expected a number > 0, got -1e-3", NULL);
  expect_error("mu < 0 refused", EDITS({11, "mu = -0.1"}), 0, 11, "[contact] mu: expected a number >= 0, got -0.1",
               NULL);
  expect_error("wall e > 1 refused", EDITS({21, "sticking = false\ne = 2"}), 0, 22,
               "[wall.floor] e: expected a number in (0, 1], got 2", NULL);
  expect_error("diameter = 0 refused", EDITS({13, "diameter = 0"}), 0, 13,
               "[species.small] diameter: expected a number > 0, got 0", NULL);
  expect_error("negative density refused", EDITS({17, "density = -2500"}), 0, 17,
               "[species.large] density: expected a number > 0, got -2500", NULL);
  expect_error("spread = 1 refused", EDITS({14, "density = 2500\nspread = 1"}), 0, 15,
               "[species.small] spread: expected a number in [0, 1), got 1", NULL);
  expect_error("non-integer steps", EDITS({29, "steps = 1.5"}), 0, 29, "[run] steps: expected an integer >= 0, got 1.5",
               NULL);
  expect_error("health_every = 0 refused", EDITS({29, "steps = 10\nhealth_every = 0"}), 0, 30,
               "[run] health_every: expected an integer >= 1, got 0", NULL);
  expect_error("dt > tc/10 refused", EDITS({29, "steps = 10\ndt = 2e-4"}), 0, 30, "[run] dt: expected at most tc/10",
               NULL);
  expect_error("dt > tc/10 of a wall contact refused", EDITS({21, "sticking = false\ntc = 1e-4"}, {29, "steps = 10\ndt = 2e-5"}),
               0, 31, "[run] dt: expected at most tc/10", NULL);
  expect_error("both steps and time", EDITS({29, "steps = 10\ntime = 0.01"}), 0, 30,
               "[run] time: give either steps or time, not both", NULL);
  expect_error("both dump_every and dump_interval", EDITS({32, "dump = d.*.txt\ndump_every = 10\ndump_interval = 0.01"}),
               0, 34, "[output] dump_interval: give either dump_every or dump_interval, not both", NULL);
  /* booleans, vectors, lists */
  expect_error("bad boolean", EDITS({21, "sticking = maybe"}), 0, 21,
               "[wall.floor] sticking: expected true or false, got 'maybe'", NULL);
  expect_error("bad vector (two numbers)", EDITS({20, "normal = 0 1"}), 0, 20,
               "[wall.floor] normal: expected three numbers 'x y z', got '0 1'", NULL);
  expect_error("bad vector (four numbers)", EDITS({3, "lo = 0 0 0 0"}), 0, 3,
               "[domain] lo: expected three numbers 'x y z', got '0 0 0 0'", NULL);
  expect_error("bad gravity vector", EDITS({7, "g = 0 0 down"}), 0, 7,
               "[gravity] g: expected three numbers 'gx gy gz' in m/s^2, got '0 0 down'", NULL);
  expect_error("zero wall normal", EDITS({20, "normal = 0 0 0"}), 0, 20, "[wall.floor] normal: must be a non-zero vector",
               NULL);
  expect_error("bounded wall incomplete", EDITS({21, "sticking = false\nu = 1 0 0"}), 0, 18,
               "[wall.floor] half_u: a bounded wall needs all of u, half_u and half_v", NULL);
  expect_error("bad periodic axes", EDITS({5, "periodic = x w"}), 0, 5,
               "[domain] periodic: expected a list of axes from x, y, z, got 'x w'", NULL);
  expect_error("dump name without '*'", EDITS({32, "dump = dump.lammpstrj"}), 0, 32,
               "[output] dump: file name must contain '*' (replaced by the step number), got 'dump.lammpstrj'", NULL);
  {
    char longname[400];
    memset(longname, 'a', 300);
    strcpy(longname + 300, "*.txt");
    char line[420];
    snprintf(line, sizeof line, "dump = %s", longname);
    expect_error("value too long", EDITS({32, line}), 0, 32, "[output] dump: value too long (at most 255 characters)",
                 NULL);
  }
  /* species names and pair sections */
  expect_error("species name too long", EDITS({15, "[species.abcdefghijklmnopqrstuvwxyz0123456789]"}), 0, 15,
               "[species.abcdefghijklmnopqrstuvwxyz0123456789]: species name too long (at most 31 characters)", NULL);
  expect_error("pair section with one species", EDITS({11, "mu = 0.4\n[contact.small]\nmu = 0.2"}), 0, 12,
               "[contact.small]: expected [contact.SPECIES_A.SPECIES_B]", NULL);
  expect_error("pair section with an unknown species", EDITS({11, "mu = 0.4\n[contact.small.medium]\nmu = 0.2"}), 0, 12,
               "[contact.small.medium]: unknown species 'medium'", NULL);
  /* lattice creation */
  expect_error("create is not lattice", EDITS({23, "create = random"}), 0, 23,
               "[particles] create: expected 'lattice', got 'random'", NULL);
  expect_error("spacing below the largest diameter", EDITS({26, "spacing = 2.5e-3"}), 0, 26,
               "[particles] spacing: must be at least the largest diameter 0.003 m", NULL);
  expect_error("fraction of an unknown species", EDITS({27, "fraction = small=0.5 medium=0.5"}), 0, 27,
               "[particles] fraction: unknown species 'medium'", NULL);
  expect_error("malformed fraction", EDITS({27, "fraction = small"}), 0, 27,
               "[particles] fraction: expected entries SPECIES=VOLUME_FRACTION, got 'small'", NULL);
  expect_error("all fractions zero", EDITS({27, "fraction = small=0 large=0"}), 0, 27,
               "[particles] fraction: all fractions are zero", NULL);
  /* particle files */
  expect_error("both file and create", EDITS({23, "create = lattice\nfile = atoms.data"}), 0, 23,
               "[particles] create: give either file or create, not both", NULL);
  expect_error("non-existent particle file", EDITS({23, "file = missing.data"}, {24, ""}, {25, ""}, {26, ""}, {27, ""}), 0,
               0, "cannot open particle file", "missing.data': No such file or directory");
  expect_error("bad particle file format", EDITS({23, "file = atoms.data\nformat = xyz"}, {24, ""}, {25, ""}, {26, ""}, {27, ""}),
               0, 24, "[particles] format: expected csv or lammps, got 'xyz'", NULL);
  expect_error("type_map with an unknown species", EDITS({23, "file = atoms.data"}, {24, "type_map = 1=small 2=medium"},
               {25, ""}, {26, ""}, {27, ""}), 0, 24, "[particles] type_map: unknown species 'medium'", NULL);
  expect_error("type_map entry without '='", EDITS({23, "file = atoms.data"}, {24, "type_map = 1small"}, {25, ""},
               {26, ""}, {27, ""}), 0, 24, "[particles] type_map: expected entries TYPE=SPECIES[:fixed], got '1small'", NULL);
  expect_error("type_map type out of range", EDITS({23, "file = atoms.data"}, {24, "type_map = 0=small"}, {25, ""},
               {26, ""}, {27, ""}), 0, 24, "[particles] type_map: type must be an integer in [1, 63], got '0'", NULL);
  expect_error("type_map bad suffix", EDITS({23, "file = atoms.data"}, {24, "type_map = 1=small:stuck"}, {25, ""},
               {26, ""}, {27, ""}), 0, 24, "[particles] type_map: only ':fixed' may follow a species name, got ':stuck'",
               NULL);
  expect_error("initial overlap beyond the limit", EDITS({23, "file = overlap.csv"}, {24, ""}, {25, ""}, {26, ""}, {27, ""}),
               1, 0, "initial state: particles", "overlap by 0.5 of the smaller diameter at step 0 (limit 0.1)");
  /* the type_map file itself is fine when the map is */
  {
    const char *p = make_config(EDITS({23, "file = atoms.data"}, {24, "type_map = 1=large 2=small:fixed"}, {25, ""},
                                      {26, ""}, {27, ""}));
    sf_sim *sim = NULL;
    sf_sim_create(&sim);
    sf_run_config rc;
    sf_error_clear();
    sf_status st = sf_config_load(p, sim, &rc);
    const long a = st == SF_OK ? sf_sim_find(sim, 1) : -1, b = st == SF_OK ? sf_sim_find(sim, 2) : -1;
    sf_test(st == SF_OK && a >= 0 && b >= 0 && sim->p.species[a] == 1 && sim->p.species[b] == 0 &&
                !(sim->p.flags[a] & SF_PFLAG_FIXED) && (sim->p.flags[b] & SF_PFLAG_FIXED),
            "type_map maps types to species and ':fixed' freezes", "%s", st == SF_OK ? "wrong mapping" : sf_error_message());
    sf_sim_destroy(&sim);
  }
  /* the set-up refusal also applies to API users */
  {
    sf_sim *sim = NULL;
    sf_sim_create(&sim);
    sf_species sp = {.name = "s", .density = 2500, .diameter = 2e-3};
    sf_sim_add_species(sim, &sp, NULL);
    sim->dt = sim->contact.tc / 5;
    sf_error_clear();
    sf_status st = sf_sim_setup(sim);
    sf_test(st != SF_OK && strstr(sf_error_message(), "exceeds tc/10"), "sf_sim_setup refuses dt > tc/10", "%s",
            st == SF_OK ? "accepted" : sf_error_message());
    sf_sim_destroy(&sim);
  }

  /* clean up the temporary directory */
  for (int k = 1; k <= ncase; k++) {
    snprintf(path, sizeof path, "%s/case%02d.ini", dir, k);
    remove(path);
  }
  snprintf(path, sizeof path, "%s/overlap.csv", dir);
  remove(path);
  snprintf(path, sizeof path, "%s/atoms.data", dir);
  remove(path);
  rmdir(dir);
  return sf_test_summary();
}

/* Particle file readers (LAMMPS data, CSV) and the LAMMPS dump writer.
 *
 * Readers: small files written here are read into a simulation and every field is checked
 * (ids, species through type_map or type - 1, radius, mass from the file's density,
 * positions with image flags, velocities matched by id in any order, fixed flags, the box);
 * then each error path is provoked and its message (with line number) checked.
 * Dump writer: a frame with awkward doubles is written, plain and gzipped, read back and
 * compared bit for bit (17 significant digits round-trip every double), with the header
 * lines ITEM: TIME / TIMESTEP / NUMBER OF ATOMS / BOX BOUNDS pp pp ff / ATOMS id type x y z
 * vx vy vz omegax omegay omegaz radius mass; no temporary file may be left behind. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "segflux/io.h"
#include "sf_test.h"

#define PI 3.14159265358979323846

static char dir[256];

static const char *file_in_dir(const char *name) {
  static char buf[4][512];
  static int k = 0;
  k = (k + 1) % 4;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static const char *write_file(const char *name, const char *text) {
  const char *path = file_in_dir(name);
  FILE *f = fopen(path, "w");
  SF_TEST_REQUIRE(f != NULL, "cannot write %s", path);
  fputs(text, f);
  fclose(f);
  return path;
}

static sf_sim *new_sim(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "sf_sim_create");
  sf_species a = {.name = "small", .density = 1000, .diameter = 2e-3};
  sf_species b = {.name = "large", .density = 1000, .diameter = 3e-3};
  sf_sim_add_species(sim, &a, NULL);
  sf_sim_add_species(sim, &b, NULL);
  return sim;
}

static double sphere_mass(double rho, double r) { return rho * 4.0 / 3.0 * PI * r * r * r; }

static void check_particle(const sf_sim *sim, int64_t id, int species, const double x[3], const double v[3],
                           const double w[3], double r, double m, int fixed, const char *what) {
  char name[200];
  const long i = sf_sim_find(sim, id);
  snprintf(name, sizeof name, "%s: particle %lld read", what, (long long)id);
  sf_test(i >= 0, name, "not found");
  if (i < 0) return;
  const sf_particles *p = &sim->p;
  const double got[9] = {p->x[i], p->y[i], p->z[i], p->vx[i], p->vy[i], p->vz[i], p->wx[i], p->wy[i], p->wz[i]};
  const double want[9] = {x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2]};
  int ok = 1;
  for (int k = 0; k < 9; k++) ok &= fabs(got[k] - want[k]) <= 1e-15 * fmax(1.0, fabs(want[k]));
  snprintf(name, sizeof name, "%s: particle %lld position, velocity and spin", what, (long long)id);
  sf_test(ok, name, "x (%g %g %g) v (%g %g %g) w (%g %g %g)", got[0], got[1], got[2], got[3], got[4], got[5], got[6],
          got[7], got[8]);
  snprintf(name, sizeof name, "%s: particle %lld species %d, radius, mass, fixed = %d", what, (long long)id, species,
           fixed);
  sf_test(p->species[i] == species && fabs(p->r[i] - r) <= 1e-15 * r && fabs(p->m[i] - m) <= 1e-14 * m &&
              ((p->flags[i] & SF_PFLAG_FIXED) != 0) == fixed && (fixed ? p->invm[i] == 0.0 : p->invm[i] > 0.0),
          name, "species %d r %.17g m %.17g (want %.17g) flags %d", p->species[i], p->r[i], p->m[i], m, p->flags[i]);
}

static void expect_fail(sf_status st, const char *needle, const char *name) {
  const char *msg = sf_error_message();
  sf_test(st != SF_OK && strstr(msg, needle) != NULL, name, "status %d, message '%s', expected '%s'", st,
          st == SF_OK ? "(accepted)" : msg, needle);
  sf_error_clear();
}

static const char *data_good =
    "LAMMPS data file written by the segflux tests\n"
    "\n"
    "3 atoms\n"
    "2 atom types\n"
    "\n"
    "-0.01 0.01 xlo xhi\n"
    "0 0.02 ylo yhi\n"
    "0 0.03 zlo zhi\n"
    "\n"
    "Atoms # sphere\n"
    "\n"
    "1 1 0.002 2500 0.001 0.002 0.003\n"
    "3 2 0.003 3000 0.004 0.005 0.006 0 0 1\n"
    "2 1 0.0021 2600 -0.005 0.010 0.020   # a comment\n"
    "\n"
    "Velocities\n"
    "\n"
    "3 0.3 0.2 0.1 30 20 10\n"
    "1 0.1 0.2 0.3 1 2 3\n"
    "2 -0.1 -0.2 -0.3 -1 -2 -3\n";

static void test_lammps(void) {
  const char *path = write_file("good.data", data_good);
  /* type_map == NULL: type t is species t - 1 */
  {
    sf_sim *sim = new_sim();
    double lo[3], hi[3];
    int have = 0;
    sf_error_clear();
    sf_status st = sf_read_lammps_data(path, sim, NULL, NULL, 0, lo, hi, &have);
    sf_test(st == SF_OK && sim->p.n == 3, "LAMMPS data: read 3 atoms (type_map NULL)", "status %d: %s, n = %zu", st,
            sf_error_message(), sim->p.n);
    sf_test(have && lo[0] == -0.01 && hi[0] == 0.01 && lo[1] == 0 && hi[1] == 0.02 && lo[2] == 0 && hi[2] == 0.03,
            "LAMMPS data: box bounds", "have %d lo (%g %g %g) hi (%g %g %g)", have, lo[0], lo[1], lo[2], hi[0], hi[1],
            hi[2]);
    check_particle(sim, 1, 0, (double[]){0.001, 0.002, 0.003}, (double[]){0.1, 0.2, 0.3}, (double[]){1, 2, 3}, 0.001,
                   sphere_mass(2500, 0.001), 0, "LAMMPS data");
    check_particle(sim, 2, 0, (double[]){-0.005, 0.010, 0.020}, (double[]){-0.1, -0.2, -0.3}, (double[]){-1, -2, -3},
                   0.00105, sphere_mass(2600, 0.00105), 0, "LAMMPS data");
    /* image flag iz = 1 unwraps z by the box height */
    check_particle(sim, 3, 1, (double[]){0.004, 0.005, 0.036}, (double[]){0.3, 0.2, 0.1}, (double[]){30, 20, 10},
                   0.0015, sphere_mass(3000, 0.0015), 0, "LAMMPS data");
    sf_test(sim->species[0].density == 1000 && sim->species[1].density == 1000,
            "LAMMPS data: species densities are left unchanged", "%g %g", sim->species[0].density,
            sim->species[1].density);
    sf_sim_destroy(&sim);
  }
  /* an explicit map: type 1 -> large, type 2 -> small and frozen (velocities ignored) */
  {
    sf_sim *sim = new_sim();
    int map[4] = {-1, 1, 0, -1}, fixed[4] = {0, 0, 1, 0};
    double lo[3], hi[3];
    int have = 0;
    sf_error_clear();
    sf_status st = sf_read_lammps_data(path, sim, map, fixed, 4, lo, hi, &have);
    sf_test(st == SF_OK && sim->p.n == 3, "LAMMPS data: read with a type_map", "%s", sf_error_message());
    check_particle(sim, 1, 1, (double[]){0.001, 0.002, 0.003}, (double[]){0.1, 0.2, 0.3}, (double[]){1, 2, 3}, 0.001,
                   sphere_mass(2500, 0.001), 0, "LAMMPS data, type_map");
    check_particle(sim, 3, 0, (double[]){0.004, 0.005, 0.036}, (double[]){0, 0, 0}, (double[]){0, 0, 0}, 0.0015,
                   sphere_mass(3000, 0.0015), 1, "LAMMPS data, type_map");
    sf_sim_destroy(&sim);
  }
  /* error paths */
  struct {
    const char *name, *text, *needle;
  } bad[] = {
      {"LAMMPS data: empty file", "", ":1: empty file"},
      {"LAMMPS data: Atoms line with 6 columns", "t\n\n1 atoms\n\nAtoms\n\n1 1 0.002 2500 0 0\n",
       ":7: Atoms line must be 'id type diameter density x y z [ix iy iz]' (7 or 10 columns), got 6"},
      {"LAMMPS data: non-numeric column", "t\n\n1 atoms\n\nAtoms\n\n1 1 0.002 2500 abc 0 0\n",
       ":7: column 5 is not a number: 'abc'"},
      {"LAMMPS data: type without a species", "t\n\n1 atoms\n\nAtoms\n\n1 3 0.002 2500 0 0 0\n",
       ":7: atom type 3 has no species"},
      {"LAMMPS data: non-integer type", "t\n\n1 atoms\n\nAtoms\n\n1 1.5 0.002 2500 0 0 0\n",
       ":7: atom type must be a positive integer, got '1.5'"},
      {"LAMMPS data: non-positive id", "t\n\n1 atoms\n\nAtoms\n\n0 1 0.002 2500 0 0 0\n",
       ":7: atom id must be a positive integer, got '0'"},
      {"LAMMPS data: zero diameter", "t\n\n1 atoms\n\nAtoms\n\n1 1 0 2500 0 0 0\n",
       ":7: diameter and density must be > 0"},
      {"LAMMPS data: atom count mismatch", "t\n\n2 atoms\n\nAtoms\n\n1 1 0.002 2500 0 0 0\n",
       "header says 2 atoms, the Atoms section has 1"},
      {"LAMMPS data: no Atoms section", "t\n\n0 atoms\n", "no Atoms section found"},
      {"LAMMPS data: short Velocities line", "t\n\n1 atoms\n\nAtoms\n\n1 1 0.002 2500 0 0 0\n\nVelocities\n\n1 0 0 0\n",
       ":11: Velocities line must be 'id vx vy vz wx wy wz'"},
      {"LAMMPS data: non-numeric velocity", "t\n\n1 atoms\n\nAtoms\n\n1 1 0.002 2500 0 0 0\n\nVelocities\n\n1 0 0 x 0 0 0\n",
       ":11: Velocities line has a non-numeric value"},
      {"LAMMPS data: velocity of an unknown atom",
       "t\n\n1 atoms\n\nAtoms\n\n1 1 0.002 2500 0 0 0\n\nVelocities\n\n9 0 0 0 0 0 0\n",
       "Velocities names atom 9 that is not in Atoms"},
  };
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    const char *p = write_file("bad.data", bad[k].text);
    sf_sim *sim = new_sim();
    double lo[3], hi[3];
    int have;
    sf_error_clear();
    char needle[512];
    snprintf(needle, sizeof needle, "%s%s", bad[k].needle[0] == ':' ? p : "", bad[k].needle);
    expect_fail(sf_read_lammps_data(p, sim, NULL, NULL, 0, lo, hi, &have), needle, bad[k].name);
    sf_sim_destroy(&sim);
  }
  {
    sf_sim *sim = new_sim();
    double lo[3], hi[3];
    int have;
    sf_error_clear();
    expect_fail(sf_read_lammps_data(file_in_dir("missing.data"), sim, NULL, NULL, 0, lo, hi, &have),
                "cannot open particle file", "LAMMPS data: missing file");
    sf_sim_destroy(&sim);
  }
}

static void test_csv(void) {
  const char *path = write_file("good.csv",
                                "# comment line\n"
                                "id, species, x, y, z, vx, vy, vz, wx, wy, wz, diameter, fixed\n"
                                "5, small, 0.001, 0.002, 0.003, 0.1, 0.2, 0.3, 1, 2, 3, 0.002, 0\n"
                                "\n"
                                "7, 1, 0.004, 0.005, 0.006, 0.5, 0.5, 0.5, 5, 5, 5, 0.003, 1\n");
  {
    sf_sim *sim = new_sim();
    sf_error_clear();
    sf_status st = sf_read_particles_csv(path, sim);
    sf_test(st == SF_OK && sim->p.n == 2, "CSV: read 2 particles", "status %d: %s, n = %zu", st, sf_error_message(),
            sim->p.n);
    check_particle(sim, 5, 0, (double[]){0.001, 0.002, 0.003}, (double[]){0.1, 0.2, 0.3}, (double[]){1, 2, 3}, 0.001,
                   sphere_mass(1000, 0.001), 0, "CSV");
    check_particle(sim, 7, 1, (double[]){0.004, 0.005, 0.006}, (double[]){0, 0, 0}, (double[]){0, 0, 0}, 0.0015,
                   sphere_mass(1000, 0.0015), 1, "CSV");
    sf_sim_destroy(&sim);
  }
  {
    /* minimal columns, radius instead of diameter, ids assigned */
    const char *p = write_file("min.csv", "x,y,z,radius,species\n0.01,0.02,0.03,0.0012,large\n0.02,0.02,0.03,0.001,0\n");
    sf_sim *sim = new_sim();
    sf_error_clear();
    sf_status st = sf_read_particles_csv(p, sim);
    sf_test(st == SF_OK && sim->p.n == 2 && sim->p.id[0] == 1 && sim->p.id[1] == 2, "CSV: minimal columns, ids assigned",
            "status %d: %s", st, sf_error_message());
    check_particle(sim, 1, 1, (double[]){0.01, 0.02, 0.03}, (double[]){0, 0, 0}, (double[]){0, 0, 0}, 0.0012,
                   sphere_mass(1000, 0.0012), 0, "CSV minimal");
    sf_sim_destroy(&sim);
  }
  struct {
    const char *name, *text, *needle;
  } bad[] = {
      {"CSV: header without z", "species,x,y,radius\nsmall,0,0,0.001\n",
       ":1: header must name the columns species, x, y, z and radius (or diameter)"},
      {"CSV: wrong column count", "species,x,y,z,radius\nsmall,0,0,0.001\n", ":2: expected 5 columns, got 4"},
      {"CSV: unknown species", "species,x,y,z,radius\nmedium,0,0,0,0.001\n", ":2: unknown species 'medium'"},
      {"CSV: species index out of range", "species,x,y,z,radius\n2,0,0,0,0.001\n", ":2: unknown species '2'"},
      {"CSV: non-numeric value", "species,x,y,z,radius\nsmall,0,abc,0,0.001\n", ":2: column 'y' is not a number: 'abc'"},
      {"CSV: zero radius", "species,x,y,z,radius\nsmall,0,0,0,0\n", ":2: radius must be > 0, got 0"},
  };
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    const char *p = write_file("bad.csv", bad[k].text);
    sf_sim *sim = new_sim();
    char needle[512];
    snprintf(needle, sizeof needle, "%s%s", p, bad[k].needle);
    sf_error_clear();
    expect_fail(sf_read_particles_csv(p, sim), needle, bad[k].name);
    sf_sim_destroy(&sim);
  }
  {
    sf_sim *sim = new_sim();
    sf_error_clear();
    expect_fail(sf_read_particles_csv(file_in_dir("missing.csv"), sim), "cannot open particle file", "CSV: missing file");
    sf_sim_destroy(&sim);
  }
}

/* Read a whole (possibly gzipped) file into a malloc'd string. */
static char *slurp(const char *path) {
  gzFile g = gzopen(path, "rb");
  if (!g) return NULL;
  size_t cap = 1 << 16, n = 0;
  char *buf = malloc(cap);
  int r;
  while (buf && (r = gzread(g, buf + n, (unsigned)(cap - n - 1))) > 0) {
    n += (size_t)r;
    if (cap - n < 1024) {
      cap *= 2;
      buf = realloc(buf, cap);
    }
  }
  gzclose(g);
  if (buf) buf[n] = 0;
  return buf;
}

static void check_dump_text(const sf_sim *sim, char *text, const char *what) {
  char name[200];
  const char *want_hdr[] = {"ITEM: TIME", NULL, "ITEM: TIMESTEP", NULL, "ITEM: NUMBER OF ATOMS", NULL,
                            "ITEM: BOX BOUNDS pp pp ff", NULL, NULL, NULL,
                            "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass"};
  char *save = NULL;
  char *lines[64];
  int nl = 0;
  for (char *l = strtok_r(text, "\n", &save); l && nl < 64; l = strtok_r(NULL, "\n", &save)) lines[nl++] = l;
  const int nhdr = 11;
  snprintf(name, sizeof name, "%s: %d header lines + %zu atom lines", what, nhdr, sim->p.n);
  sf_test(nl == nhdr + (int)sim->p.n, name, "%d lines", nl);
  if (nl != nhdr + (int)sim->p.n) return;
  int hok = 1;
  for (int k = 0; k < nhdr; k++)
    if (want_hdr[k] && strcmp(lines[k], want_hdr[k])) hok = 0;
  snprintf(name, sizeof name, "%s: ITEM lines (TIME, TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS pp pp ff, ATOMS ...)", what);
  sf_test(hok, name, "header '%s' / '%s' / '%s' / '%s' / '%s'", lines[0], lines[2], lines[4], lines[6], lines[10]);
  snprintf(name, sizeof name, "%s: time and step round-trip", what);
  sf_test(strtod(lines[1], NULL) == sim->time && strtoll(lines[3], NULL, 10) == sim->step &&
              strtoull(lines[5], NULL, 10) == sim->p.n,
          name, "'%s' '%s' '%s'", lines[1], lines[3], lines[5]);
  int bok = 1;
  for (int d = 0; d < 3; d++) {
    char *e;
    const double lo = strtod(lines[7 + d], &e), hi = strtod(e, NULL);
    bok &= lo == sim->lo[d] && hi == sim->hi[d];
  }
  snprintf(name, sizeof name, "%s: box bounds round-trip", what);
  sf_test(bok, name, "'%s' '%s' '%s'", lines[7], lines[8], lines[9]);
  int nbad = 0;
  for (int k = 0; k < (int)sim->p.n; k++) {
    char *e = lines[nhdr + k];
    const long long id = strtoll(e, &e, 10);
    const long type = strtol(e, &e, 10);
    double v[11];
    for (int q = 0; q < 11; q++) v[q] = strtod(e, &e);
    while (*e == ' ') e++;
    const long i = sf_sim_find(sim, id);
    if (i < 0 || *e) {
      nbad++;
      continue;
    }
    const sf_particles *p = &sim->p;
    const double want[11] = {p->x[i],  p->y[i],  p->z[i],  p->vx[i], p->vy[i], p->vz[i],
                             p->wx[i], p->wy[i], p->wz[i], p->r[i],  p->m[i]};
    if (type != p->species[i] + 1 || memcmp(v, want, sizeof v) != 0) {
      nbad++;
      printf("  mismatch on line '%s'\n", lines[nhdr + k]);
    }
  }
  snprintf(name, sizeof name, "%s: every atom field round-trips bit for bit (17 digits), type = species + 1", what);
  sf_test(nbad == 0, name, "%d atom lines differ", nbad);
}

static int leftover_tmp(void) {
  DIR *dd = opendir(dir);
  int n = 0;
  struct dirent *de;
  while (dd && (de = readdir(dd)))
    if (strstr(de->d_name, ".tmp.")) n++;
  if (dd) closedir(dd);
  return n;
}

static void test_dump(void) {
  sf_sim *sim = new_sim();
  sim->periodic[0] = sim->periodic[1] = 1;
  const double lo[3] = {-1.0 / 3.0, 0.1, -2.5e-3}, hi[3] = {2.0 / 3.0, 0.7000000000000001, 1e-2 + 1e-18};
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = lo[d];
    sim->hi[d] = hi[d];
  }
  sim->time = 0.1 + 0.2; /* 0.30000000000000004 */
  sim->step = 123456789012LL;
  const double odd[] = {1.0 / 3.0, -2.0 / 7.0, 1e-300, 6.02214076e23, -0.0, 5e-324, 0.1, 123456.789e-9, PI / 1e3};
  for (int k = 0; k < 5; k++) {
    double x[3], v[3], w[3];
    for (int d = 0; d < 3; d++) {
      x[d] = odd[(k + d) % 9];
      v[d] = odd[(2 * k + d + 1) % 9] * 0.5;
      w[d] = -odd[(3 * k + d + 2) % 9];
    }
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 1000 + 17 * k, k % 2, x, v, w, 1e-3 * (1.0 + 1.0 / (k + 3)), 0) == SF_OK,
                    "%s", sf_error_message());
  }
  const char *path = file_in_dir("dump.123456789012.lammpstrj");
  sf_error_clear();
  sf_status st = sf_dump_write(sim, path, 0);
  sf_test(st == SF_OK, "dump: plain frame written", "%s", sf_error_message());
  char *text = st == SF_OK ? slurp(path) : NULL;
  sf_test(text != NULL, "dump: plain frame readable", "cannot read %s", path);
  char *copy = text ? strdup(text) : NULL;
  if (text) check_dump_text(sim, text, "dump");
  const char *gzpath = file_in_dir("dump.123456789012.lammpstrj.gz");
  st = sf_dump_write(sim, gzpath, 1);
  sf_test(st == SF_OK, "dump: gzip frame written", "%s", sf_error_message());
  char *gz = st == SF_OK ? slurp(gzpath) : NULL;
  {
    FILE *f = fopen(gzpath, "rb");
    unsigned char magic[2] = {0, 0};
    if (f) {
      if (fread(magic, 1, 2, f) != 2) magic[0] = 0;
      fclose(f);
    }
    sf_test(magic[0] == 0x1f && magic[1] == 0x8b, "dump: gzip frame is gzip-compressed", "magic %02x %02x", magic[0],
            magic[1]);
  }
  sf_test(gz && copy && strcmp(gz, copy) == 0, "dump: gzip frame has the same text as the plain one", "differs");
  sf_test(leftover_tmp() == 0, "dump: no temporary file left behind", "%d left", leftover_tmp());
  /* an unwritable path fails cleanly */
  sf_error_clear();
  expect_fail(sf_dump_write(sim, file_in_dir("no/such/dir/dump.0.txt"), 0), "cannot write", "dump: unwritable path");
  free(text);
  free(copy);
  free(gz);
  remove(path);
  remove(gzpath);
  sf_sim_destroy(&sim);
}

int main(void) {
  const char *tmp = getenv("TMPDIR");
  snprintf(dir, sizeof dir, "%s/segflux-io-XXXXXX", tmp && *tmp ? tmp : "/tmp");
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp failed");
  test_lammps();
  test_csv();
  test_dump();
  const char *names[] = {"good.data", "bad.data", "good.csv", "min.csv", "bad.csv"};
  for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) remove(file_in_dir(names[k]));
  rmdir(dir);
  return sf_test_summary();
}

/* `segflux cg` end to end (apps/segflux/cmd_cg.c), run as a child process ($SEGFLUX_BIN).
 *
 * A heap dump is written here: spheres on a cubic lattice (spacing 2.2 mm, radii 0.9 mm for
 * type 1 and 1.05 mm for type 2, alternating in x) below the surface z = 0.12 - tan(22 deg) x
 * in a 0.2 m x 12 mm box, with a streamwise velocity that grows linearly over the top 10 mm,
 * as a numbered series of 3 gzip frames (ITEM: TIME present) and as one multi-frame plain
 * file without TIME. Checks: the run succeeds and writes cg.csv (the schema's 18 metadata
 * lines and header) and cg.vtk; the fitted angle is within 0.5 deg of 22 (a lattice
 * staircase, see tests/cg/surface.c); a quoted pattern is expanded; --t-min leaves out frames;
 * --every; --radius-threshold gives the same result as the types; density mode labels; the
 * usage errors exit 2 and the data errors exit 1 with "segflux cg: error: FILE:LINE: ...". */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include "sf_test.h"

#define PI 3.14159265358979323846

static char dir[64];
static const char *bin;

static void write_heap(const char *path, int gz, int fr0, int nframes, int with_time) {
  gzFile g = gz ? gzopen(path, "wb") : NULL;
  FILE *fp = gz ? NULL : fopen(path, "w");
  SF_TEST_REQUIRE(g || fp, "cannot write %s", path);
  const double t = tan(22.0 * PI / 180.0), a = 2.2e-3;
  char *buf = malloc(1 << 24);
  for (int fr = fr0; fr < fr0 + nframes; fr++) {
    size_t len = 0;
    int n = 0;
    char *atoms = malloc(1 << 23);
    size_t alen = 0;
    for (int i = 0; (i + 0.5) * a < 0.2; i++)
      for (int j = 0; (j + 0.5) * a < 0.012; j++)
        for (int k = 0;; k++) {
          const double x = (i + 0.5) * a, y = (j + 0.5) * a, z = (k + 0.5) * a;
          const double depth = 0.12 - t * x - z;
          if (depth < 0) break;
          const int type = 1 + (i % 2);
          const double u = 20.0 * fmax(0.0, 0.01 - depth) * (1 + 0.01 * fr);
          alen += (size_t)snprintf(atoms + alen, 200, "%d %d %.9g %.9g %.9g %.6g 0 %.6g %.4g %.6g\n", n + 1, type, x, y, z,
                                   u * cos(22 * PI / 180), -u * sin(22 * PI / 180), type == 1 ? 0.9e-3 : 1.05e-3,
                                   2500.0 * 4.0 / 3.0 * PI * pow(type == 1 ? 0.9e-3 : 1.05e-3, 3));
          n++;
        }
    if (with_time) len += (size_t)sprintf(buf + len, "ITEM: TIME\n%.6g\n", 1.0 + 0.05 * fr);
    len += (size_t)sprintf(buf + len,
                           "ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n0 0.2\n0 0.012\n0 "
                           "0.2\nITEM: ATOMS id type x y z vx vy vz radius mass\n",
                           40000 + 2000 * fr, n);
    memcpy(buf + len, atoms, alen);
    len += alen;
    free(atoms);
    if (gz) gzwrite(g, buf, (unsigned)len);
    else fwrite(buf, 1, len, fp);
  }
  free(buf);
  if (gz) gzclose(g);
  else fclose(fp);
}

/* Run "segflux cg ARGS" in dir; returns the exit status, output in *out (malloc'd). */
static int run(const char *args, char **out) {
  char cmd[8192];
  snprintf(cmd, sizeof cmd, "cd '%s' && '%s' cg %s 2>&1", dir, bin, args);
  FILE *p = popen(cmd, "r");
  SF_TEST_REQUIRE(p != NULL, "popen");
  size_t cap = 1 << 16, n = 0;
  char *s = malloc(cap);
  size_t k;
  while ((k = fread(s + n, 1, cap - n - 1, p)) > 0) {
    n += k;
    if (n + 1 >= cap) s = realloc(s, cap *= 2);
  }
  s[n] = 0;
  const int st = pclose(p);
  *out = s;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char *slurp(const char *name) {
  char p[256];
  snprintf(p, sizeof p, "%s/%s", dir, name);
  FILE *fp = fopen(p, "r");
  if (!fp) return NULL;
  fseek(fp, 0, SEEK_END);
  const long n = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  char *s = malloc((size_t)n + 1);
  const size_t got = fread(s, 1, (size_t)n, fp);
  s[got] = 0;
  fclose(fp);
  return s;
}

/* value of "# key = v" in a CSV text */
static double meta(const char *csv, const char *key) {
  char pat[64];
  snprintf(pat, sizeof pat, "# %s = ", key);
  const char *p = csv ? strstr(csv, pat) : NULL;
  return p ? strtod(p + strlen(pat), NULL) : NAN;
}

/* the data rows after the header, as text */
static const char *rows(const char *csv) {
  const char *p = csv ? strstr(csv, "x,z,c1,") : NULL;
  return p ? strchr(p, '\n') + 1 : "";
}

int main(void) {
  bin = getenv("SEGFLUX_BIN");
  SF_TEST_REQUIRE(bin != NULL, "SEGFLUX_BIN is not set");
  snprintf(dir, sizeof dir, "/tmp/sf_cg_cli_XXXXXX");
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp");
  char p[256];
  for (int f = 0; f < 3; f++) {
    snprintf(p, sizeof p, "%s/heap.%d.dump.gz", dir, 40000 + 2000 * f);
    write_heap(p, 1, f, 1, 1);
  }
  snprintf(p, sizeof p, "%s/heap_multi.lammpstrj", dir);
  write_heap(p, 0, 0, 3, 0);
  char *out = NULL;

  int st = run("'heap.*.dump.gz' --out o1 --q 4e-3 --c-inlet 0.5", &out);
  sf_test(st == 0, "a quoted pattern of gzip dumps: exit 0", "status %d: %s", st, out);
  sf_test_str(out, "3 frames averaged (3 read, 0 before t_min) from 3 files", "summary line");
  free(out);
  char *csv = slurp("o1/cg.csv");
  sf_test(csv != NULL, "o1/cg.csv written", "missing");
  sf_test_str(csv, "# segflux-cg 1\n# mode = size\n# species1 = small\n# species2 = large\n# d1 = 0.0018\n# d2 = 0.0021\n",
              "csv metadata: mode, species, measured diameters");
  sf_test_str(csv, "# d_s = 0.0018\n# R = 1.16666666667\n", "csv metadata: d_s, R");
  sf_test_str(csv, "# q = 0.004\n# c_inlet = 0.5\n# bin_dx = 0.0063\n# bin_dz = 0.002625\n",
              "csv metadata: q, c_inlet, bins of 3 d_l x 1.25 d_l");
  sf_test_abs(meta(csv, "rho1"), 2500, 1e-3, "csv metadata: rho1 from the (6-digit) masses");
  sf_test_abs(meta(csv, "R_D"), 1, 1e-5, "csv metadata: R_D = 1 for a size mixture");
  sf_test_abs(meta(csv, "alpha_deg"), 22.0, 0.5, "fitted angle of repose within 0.5 deg");
  sf_test_str(csv, "# frames = 3\n# units = SI (m, s, m/s, 1/s)\nx,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n",
              "csv: frames, units and the header row");
  char *vtk = slurp("o1/cg.vtk");
  sf_test(vtk && !strncmp(vtk, "# vtk DataFile Version 3.0\n", 27), "o1/cg.vtk written (legacy VTK)", "missing");
  free(vtk);
  /* a flowing layer near the surface, the deep heap at rest */
  int nflow = 0, nstill = 0;
  for (const char *r = rows(csv); *r; r = strchr(r, '\n') + 1) {
    double v[18];
    char *s = (char *)r;
    for (int c = 0; c < 18; c++) {
      v[c] = strtod(s, &s);
      if (*s == ',') s++;
    }
    if (v[15] > 0 && v[14] == 1) nflow++;
    if (v[15] > 0 && v[14] == 0 && v[1] < -0.015) nstill++;
    if (!strchr(r, '\n')) break;
  }
  sf_test(nflow > 20 && nstill > 20, "flowing bins near the surface, still bins deep down", "%d flowing, %d still", nflow,
          nstill);

  /* the multi-frame plain file without TIME reads the same fields */
  st = run("heap_multi.lammpstrj --out o2 --q 4e-3 --c-inlet 0.5", &out);
  sf_test(st == 0, "a multi-frame plain dump: exit 0", "status %d: %s", st, out);
  free(out);
  char *csv2 = slurp("o2/cg.csv");
  sf_test(csv2 && !strcmp(rows(csv), rows(csv2)), "multi-frame file = series of gzip files (identical rows)", "differ");
  /* radius threshold instead of types */
  st = run("heap_multi.lammpstrj --out o3 --radius-threshold 0.001 --q 4e-3 --c-inlet 0.5", &out);
  free(out);
  char *csv3 = slurp("o3/cg.csv");
  sf_test(st == 0 && csv3 && csv2 && !strcmp(rows(csv2), rows(csv3)), "--radius-threshold = types 1, 2", "status %d", st);
  free(csv2);
  free(csv3);
  free(csv);
  /* --t-min, --every */
  st = run("'heap.*.dump.gz' --out o4 --t-min 1.04", &out);
  sf_test(st == 0, "--t-min: exit 0", "status %d: %s", st, out);
  sf_test_str(out, "2 frames averaged (3 read, 1 before t_min)", "--t-min: one frame left out");
  free(out);
  st = run("heap_multi.lammpstrj --out o5 --every 2", &out);
  sf_test_str(out, "2 frames averaged (3 read", "--every 2: frames 1 and 3");
  free(out);
  st = run("heap_multi.lammpstrj --out o6 --t-min 1", &out);
  sf_test(st == 1, "--t-min on a dump without TIME: exit 1", "status %d", st);
  sf_test_str(out, "segflux cg: error: heap_multi.lammpstrj:1: --t-min needs frame times",
              "... with a message naming --dt");
  free(out);
  st = run("heap_multi.lammpstrj --out o7 --t-min 1.04 --dt 2.5e-5", &out);
  sf_test(st == 0 && strstr(out, "2 frames averaged (3 read, 1 before t_min)") != NULL,
          "--dt: time = TIMESTEP x dt for dumps without TIME", "status %d: %s", st, out);
  free(out);
  /* density mode: labels */
  st = run("heap_multi.lammpstrj --out o8 --heavy 1 --light 2 --rho1 7500 --rho2 2500", &out);
  free(out);
  csv = slurp("o8/cg.csv");
  sf_test(st == 0 && csv && strstr(csv, "# mode = density\n# species1 = heavy\n# species2 = light\n") &&
              strstr(csv, "# R_D = 3\n"),
          "--heavy/--light: density mode, labels and R_D", "status %d", st);
  free(csv);

  /* usage errors: exit 2 */
  static const char *const usage_cases[][2] = {
      {"heap_multi.lammpstrj", "--out DIR is required"},
      {"--out o9", "no dump files given"},
      {"heap_multi.lammpstrj --out o9 --bogus", "unknown option '--bogus'"},
      {"heap_multi.lammpstrj --out o9 --small 1 --light 2", "not both"},
      {"heap_multi.lammpstrj --out o9 --small 1", "name the types of both species"},
      {"heap_multi.lammpstrj --out o9 --small 1 --large 1", "type 1 is given for both species"},
      {"heap_multi.lammpstrj --out o9 --small 1,x --large 2", "expects a type or a comma-separated list"},
      {"heap_multi.lammpstrj --out o9 --mode sizes", "--mode expects size or density"},
      {"heap_multi.lammpstrj --out o9 --bin-dx abc", "--bin-dx expects a number, got 'abc'"},
      {"'nothing.*.dump' --out o9", "no file matches 'nothing.*.dump'"},
  };
  for (size_t i = 0; i < sizeof usage_cases / sizeof *usage_cases; i++) {
    st = run(usage_cases[i][0], &out);
    char name[256];
    snprintf(name, sizeof name, "usage error (%s): exit 2 and message", usage_cases[i][1]);
    sf_test(st == 2 && strstr(out, usage_cases[i][1]) != NULL, name, "status %d: %s", st, out);
    free(out);
  }
  /* data errors: exit 1 with FILE:LINE */
  snprintf(p, sizeof p, "%s/cut.dump", dir);
  FILE *fp = fopen(p, "w");
  fprintf(fp, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
              "ITEM: ATOMS id type x y z vx vy vz radius\n1 1 0.5 0.5 0.5 0 0 0 0.01\n");
  fclose(fp);
  st = run("cut.dump --out o10", &out);
  sf_test(st == 1, "truncated dump: exit 1", "status %d", st);
  sf_test_str(out, "segflux cg: error: cut.dump:10: file ends after 1 of 3 atoms (truncated)",
              "truncated dump: message");
  free(out);
  snprintf(p, sizeof p, "%s/novel.dump", dir);
  fp = fopen(p, "w");
  fprintf(fp, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id type x y z radius\n1 1 0.5 0.5 0.5 0.01\n");
  fclose(fp);
  st = run("novel.dump --out o11", &out);
  sf_test(st == 1 && strstr(out, "novel.dump:1: the frame has no vx vy vz columns") != NULL,
          "dump without velocities: exit 1, FILE:LINE", "status %d: %s", st, out);
  free(out);
  snprintf(p, sizeof p, "%s/flat.dump", dir);
  fp = fopen(p, "w");
  fprintf(fp, "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z vx vy vz radius\n"
              "1 1 0.5 0.5 0.5 0 0 0 0.01\n2 2 0.1 0.5 0.5 0 0 0 0.01\n");
  fclose(fp);
  st = run("flat.dump --out o12", &out);
  sf_test(st == 1 &&
              strstr(out, "segflux cg: error: flat.dump:1 (frame at step 5): surface: free surface found in only 0") !=
                  NULL,
          "no heap in the frame: exit 1, FILE:LINE and step", "status %d: %s", st, out);
  free(out);
  st = run("--help", &out);
  sf_test(st == 0 && strstr(out, "usage: segflux cg DUMP... --out DIR"), "--help: exit 0 and usage", "status %d", st);
  free(out);
  char cmd[512];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", dir);
  return sf_test_summary();
}

/* `segflux continuum` end to end (the binary from SEGFLUX_BIN on the examples from
 * SEGFLUX_SOURCE_DIR, small grids): the outputs exist and have the documented layout
 * (field.csv, field.vtk, deposition.csv, summary.json, the gnuplot scripts, and the PNGs when
 * gnuplot is installed); a missing gnuplot is a warning, not an error; usage errors exit 2
 * and configuration errors exit 1 with the library's message; --compare writes six runs and
 * the summaries; a DEM profile equal to the model's own deposition differs by zero; the
 * transient mode writes history.csv; --convergence writes its two tables. */
#include "ct_util.h"

#include <sys/stat.h>
#include <sys/wait.h>

#include "sf_test.h"

static const char *bin, *src;
static char dir[128];

static int run(const char *args, const char *tag) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "'%s' %s > '%s/%s.out' 2> '%s/%s.err'", bin, args, dir, tag, dir, tag);
  const int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char *slurp(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  const long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *b = malloc((size_t)n + 1);
  if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
    free(b);
    b = NULL;
  }
  if (b) b[n] = 0;
  fclose(f);
  return b;
}

static char *slurp2(const char *a, const char *b) {
  char p[512];
  snprintf(p, sizeof p, "%s/%s", a, b);
  return slurp(p);
}

static int exists(const char *a, const char *b) {
  char p[512];
  struct stat sb;
  snprintf(p, sizeof p, "%s/%s", a, b);
  return stat(p, &sb) == 0 && sb.st_size > 0;
}

/* data rows (not '#', not the header) */
static int data_rows(const char *text) {
  int n = 0, header = 0;
  for (const char *l = text; l && *l;) {
    const char *e = strchr(l, '\n');
    if (*l != '#' && *l != '\n') {
      if (header) n++;
      else header = 1;
    }
    if (!e) break;
    l = e + 1;
  }
  return n;
}

int main(void) {
  bin = getenv("SEGFLUX_BIN");
  src = getenv("SEGFLUX_SOURCE_DIR");
  SF_TEST_REQUIRE(bin && src, "SEGFLUX_BIN and SEGFLUX_SOURCE_DIR must be set (ctest sets them)");
  char *d = ct_tmpdir();
  SF_TEST_REQUIRE(d != NULL, "mkdtemp");
  snprintf(dir, sizeof dir, "%s", d);
  char args[4096], out[512];
  const int have_gnuplot = system("command -v gnuplot > /dev/null 2>&1") == 0 && !getenv("SEGFLUX_GNUPLOT");

  /* one steady run */
  snprintf(out, sizeof out, "%s/run", dir);
  snprintf(args, sizeof args, "continuum '%s/examples/continuum/heap_size.ini' --out '%s' --nx 40 --nz 16", src, out);
  int rc = run(args, "run");
  sf_test(rc == 0, "steady run exits 0", "exit %d", rc);
  char *t = slurp2(out, "field.csv");
  sf_test(t && strstr(t, "\nx,z,c_s,u,w,gammadot,D,wp_s,wp_l\n") && t[0] == '#', "field.csv: # metadata and header",
          "%.200s", t ? t : "(missing)");
  sf_test(t && data_rows(t) == 40 * 16, "field.csv: one row per cell", "%d rows", t ? data_rows(t) : -1);
  sf_test_str(t, "# heap: L = 0.88 m, delta = 0.02 m, q = 0.004 m2/s", "field.csv metadata: units converted");
  free(t);
  t = slurp2(out, "field.vtk");
  sf_test(t && !strncmp(t, "# vtk DataFile Version 3.0\n", 27), "field.vtk: legacy VTK header", "%.60s", t ? t : "");
  sf_test_str(t, "DATASET STRUCTURED_POINTS\nDIMENSIONS 41 17 1\n", "field.vtk: structured points 41 x 17");
  sf_test_str(t, "CELL_DATA 640\nSCALARS c_s double 1\n", "field.vtk: cell data c_s");
  sf_test_str(t, "VECTORS velocity double\n", "field.vtk: velocity vectors");
  free(t);
  t = slurp2(out, "deposition.csv");
  sf_test(t && strstr(t, "\nx,c_s,flux_s\n") && data_rows(t) == 40, "deposition.csv: header and 40 rows", "%.100s",
          t ? t : "");
  free(t);
  t = slurp2(out, "summary.json");
  sf_test_str(t, "\"mass_rel_err\": ", "summary.json has the balance");
  free(t);
  sf_test(exists(out, "field.gp") && exists(out, "deposition.gp"), "gnuplot scripts written", "%s", "missing");
  if (have_gnuplot) {
    t = slurp2(out, "field.png");
    sf_test(t && !memcmp(t, "\x89PNG", 4), "field.png is a PNG", "%s", "missing or not PNG");
    free(t);
    sf_test(exists(out, "deposition.png"), "deposition.png written", "%s", "missing");
  } else {
    sf_test_note("gnuplot not installed: PNG checks skipped");
  }
  t = slurp2(dir, "run.out");
  sf_test_str(t, "relative balance error", "summary line printed");
  free(t);

  /* gnuplot missing: warning, exit 0, no PNG */
  snprintf(out, sizeof out, "%s/nogp", dir);
  snprintf(args, sizeof args,
           "continuum '%s/examples/continuum/heap_size.ini' --out '%s' --nx 20 --nz 8", src, out);
  {
    char cmd[4600];
    snprintf(cmd, sizeof cmd, "SEGFLUX_GNUPLOT=/nonexistent/gnuplot '%s' %s > '%s/nogp.out' 2> '%s/nogp.err'", bin,
             args, dir, dir);
    const int st = system(cmd);
    rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  sf_test(rc == 0 && !exists(out, "field.png") && exists(out, "field.csv"), "no gnuplot: exit 0, no PNG, data written",
          "exit %d", rc);
  t = slurp2(dir, "nogp.err");
  sf_test_str(t, "warning: gnuplot not found", "no gnuplot: warning printed");
  free(t);

  /* usage and configuration errors */
  snprintf(args, sizeof args, "continuum '%s/examples/continuum/heap_size.ini'", src);
  sf_test(run(args, "u1") == 2, "missing --out exits 2", "%s", "");
  t = slurp2(dir, "u1.err");
  sf_test_str(t, "--out DIR is required", "missing --out message");
  free(t);
  snprintf(args, sizeof args, "continuum '%s/examples/continuum/heap_size.ini' --out '%s/x' --bogus", src, dir);
  sf_test(run(args, "u2") == 2, "unknown option exits 2", "%s", "");
  snprintf(args, sizeof args, "continuum '%s/examples/continuum/heap_size.ini' --out '%s/x' --nx 1", src, dir);
  sf_test(run(args, "u3") == 2, "--nx 1 exits 2", "%s", "");
  snprintf(args, sizeof args, "continuum '%s/examples/continuum/heap_size.ini' --out '%s/x' --compare --convergence",
           src, dir);
  sf_test(run(args, "u4") == 2, "--compare with --convergence exits 2", "%s", "");
  char cfg[512];
  SF_TEST_REQUIRE(ct_write(dir, "bad.ini",
                           "[heap]\nL = 0.88 m\ndelta = 20 mm\nq = 40 cm2/s\n[species]\nd_s = 2 mm\nd_l = 4.4 mm\n"
                           "c_inlet = 2\n",
                           cfg, sizeof cfg),
                  "write bad.ini");
  snprintf(args, sizeof args, "continuum '%s' --out '%s/x'", cfg, dir);
  rc = run(args, "bad");
  sf_test(rc == 1, "configuration error exits 1", "exit %d", rc);
  t = slurp2(dir, "bad.err");
  sf_test_str(t, "segflux continuum: error: ", "configuration error printed by the app");
  sf_test_str(t, "bad.ini:8: [species] c_inlet: expected a number in [0, 1], got '2'",
              "configuration error names file, line, key and range");
  free(t);
  sf_test(run("help continuum", "help") == 0, "segflux help continuum exits 0", "%s", "");
  t = slurp2(dir, "help.out");
  sf_test_str(t, "usage: segflux continuum CONFIG --out DIR", "help text");
  free(t);

  /* DEM overlay: the model's own deposition as the "DEM" profile differs by zero */
  snprintf(args, sizeof args,
           "continuum '%s/examples/continuum/heap_size.ini' --out '%s/dem1' --nx 40 --nz 16 --no-plot --dem "
           "'%s/run/deposition.csv'",
           src, dir, dir);
  rc = run(args, "dem1");
  t = slurp2(dir, "dem1.out");
  sf_test(rc == 0 && t && strstr(t, "against the DEM deposition (40 points): mean |diff| 0.0000, max 0.0000"),
          "--dem with the model's own profile: zero difference", "exit %d: %s", rc, t ? t : "");
  free(t);
  sf_test(exists(dir, "dem1/dem_deposition.csv"), "--dem copies the profile for the plot", "%s", "missing");

  /* --compare */
  snprintf(out, sizeof out, "%s/cmp", dir);
  snprintf(args, sizeof args,
           "continuum '%s/examples/continuum/heap_size.ini' --out '%s' --nx 40 --nz 16 --no-plot --compare --dem "
           "'0.5=%s/run/deposition.csv'",
           src, out, dir);
  rc = run(args, "cmp");
  sf_test(rc == 0, "--compare exits 0", "exit %d", rc);
  t = slurp2(out, "compare_summary.csv");
  sf_test(t && data_rows(t) == 6, "compare_summary.csv: six runs", "%s", t ? t : "(missing)");
  sf_test_str(t, "\n0.5,linear,", "compare_summary.csv: c_inlet 0.5 linear row");
  free(t);
  t = slurp2(out, "compare_summary.csv");
  {
    /* the 0.5 linear run on the same grid as 'run' must match the DEM (= run) exactly */
    const char *r = t ? strstr(t, "\n0.5,linear,") : NULL;
    int commas = 0;
    const char *q = r ? r + 1 : NULL;
    while (q && *q && *q != '\n' && commas < 8)
      if (*q++ == ',') commas++;
    sf_test(q && !strncmp(q, "0.000000,0.000000,", 18), "compare: DEM difference of the identical run is zero",
            "%.120s", r ? r : "(row missing)");
  }
  free(t);
  t = slurp2(out, "compare_deposition.csv");
  sf_test(t && strstr(t, "\nx,c_s_linear_0.2,c_s_quadratic_0.2,c_s_linear_0.5,c_s_quadratic_0.5,c_s_linear_0.8,"
                        "c_s_quadratic_0.8\n") && data_rows(t) == 40,
          "compare_deposition.csv: header and 40 rows", "%.300s", t ? t : "");
  free(t);
  sf_test(exists(out, "cin0.2_linear/field.csv") && exists(out, "cin0.8_quadratic/field.vtk") &&
              exists(out, "compare.gp"),
          "compare: one directory per run and the figure script", "%s", "missing");
  snprintf(args, sizeof args, "continuum '%s/examples/continuum/fan2014.ini' --out '%s/x' --compare --no-plot", src,
           dir);
  rc = run(args, "cmpbad");
  t = slurp2(dir, "cmpbad.err");
  sf_test(rc == 1 && t && strstr(t, "--compare needs the quadratic coefficients"),
          "--compare without A_l, B_l refused", "exit %d: %s", rc, t ? t : "");
  free(t);

  /* transient */
  snprintf(args, sizeof args,
           "continuum '%s/examples/continuum/heap_transient.ini' --out '%s/tr' --nx 30 --nz 12 --no-plot", src, dir);
  rc = run(args, "tr");
  sf_test(rc == 0, "transient run exits 0", "exit %d", rc);
  t = slurp2(dir, "tr/history.csv");
  sf_test(t && strstr(t, "\nt,inventory,fed,deposited,max_change,mass_rel_err\n") && data_rows(t) == 1500,
          "history.csv: header and one row per step", "%d rows", t ? data_rows(t) : -1);
  free(t);

  /* convergence */
  snprintf(args, sizeof args,
           "continuum '%s/examples/continuum/heap_size.ini' --out '%s/cv' --nx 20 --nz 8 --convergence --levels 2",
           src, dir);
  rc = run(args, "cv");
  sf_test(rc == 0 && exists(dir, "cv/convergence_x.csv") && exists(dir, "cv/convergence_z.csv"),
          "--convergence writes convergence_x.csv and convergence_z.csv", "exit %d", rc);
  ct_rm_rf(dir);
  return sf_test_summary();
}

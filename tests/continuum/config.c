/* Configuration of `segflux continuum`: units, defaults and fit.json are read as
 * documented (docs/continuum.md), and every kind of bad configuration is refused with a
 * message naming the file, the line, the section and key, and what was expected.
 *
 * Each bad case writes a small INI file (and fit.json where needed) into a temporary
 * directory and checks sf_ads_config_load's status and message fragments. The example
 * configurations in examples/continuum/ must load. sf_ads_setup refuses bad parameters
 * given through the API. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

static const char *HEAP = "[heap]\nL = 0.88 m\ndelta = 20 mm\nq = 40 cm2/s\n";
static const char *SPECIES = "[species]\nd_s = 2 mm\nd_l = 4.4 mm\nc_inlet = 0.5\n";
static char dir[128];

static sf_status load_text(const char *text, sf_ads_params *p, char *path, size_t n) {
  SF_TEST_REQUIRE(ct_write(dir, "case.ini", text, path, n), "write %s", path);
  sf_error_clear();
  return sf_ads_config_load(path, p);
}

/* text must be refused (SF_ECONFIG unless st_want says otherwise) with every fragment. */
static void refused(const char *name, const char *text, sf_status st_want, const char *f1, const char *f2,
                    const char *f3) {
  sf_ads_params p;
  char path[256];
  const sf_status st = load_text(text, &p, path, sizeof path);
  char nm[320];
  snprintf(nm, sizeof nm, "refused: %s", name);
  sf_test(st == st_want, nm, "status %d (%s), want %d; message '%s'", st, sf_status_name(st), st_want,
          sf_error_message());
  const char *fr[3] = {f1, f2, f3};
  for (int k = 0; k < 3; k++)
    if (fr[k]) {
      snprintf(nm, sizeof nm, "message of '%s' has '%s'", name, fr[k]);
      sf_test_str(sf_error_message(), fr[k], nm);
    }
}

static void cat3(char *buf, size_t n, const char *a, const char *b, const char *c) {
  snprintf(buf, n, "%s%s%s", a, b ? b : "", c ? c : "");
}

int main(void) {
  {
    char *d = ct_tmpdir();
    SF_TEST_REQUIRE(d != NULL, "mkdtemp");
    snprintf(dir, sizeof dir, "%s", d);
  }
  char buf[4096], path[256], where[300];
  sf_ads_params p;

  /* ---- valid: units and defaults ---- */
  cat3(buf, sizeof buf, HEAP, SPECIES, "");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "minimal config: %s", sf_error_message());
  sf_test_rel(p.q, 40e-4, 1e-15, "q = 40 cm2/s is 4e-3 m^2/s");
  sf_test_rel(p.delta, 0.02, 1e-15, "delta = 20 mm is 0.02 m");
  sf_test_rel(p.d_l, 4.4e-3, 1e-15, "d_l = 4.4 mm");
  sf_test_rel(p.k, log(10.0), 1e-15, "default k = ln 10");
  sf_test_rel(p.C_D, 0.042, 1e-15, "default C_D = 0.042");
  sf_test(p.D == 0.0 && p.seg == SF_ADS_SEG_LINEAR && p.C == 0.0 && p.kind == SF_ADS_SIZE,
          "defaults: C_D law, linear model with the default C, size mixture", "D %g seg %d C %g", p.D, p.seg, p.C);
  sf_test(p.nx == 200 && p.nz == 50 && p.xscheme == SF_ADS_X_TVD && p.limiter == SF_ADS_LIM_VANLEER &&
              p.zscheme == SF_ADS_Z_HYBRID && p.mode == SF_ADS_STEADY,
          "default grid 200 x 50, tvd/vanleer, hybrid, steady", "nx %d nz %d", p.nx, p.nz);
  snprintf(buf, sizeof buf,
           "[heap]\nL = 880 mm\ndelta = 2 cm\nq = 4000 mm^2/s\nalpha = 0.5 rad\nk = 3\n"
           "[species]\nkind = density\nd = 3 mm\nrho_L = 2.5 g/cm3\nrho_H = 7500 kg/m3\nc_inlet = 0.25\n"
           "[diffusion]\nD = 0.2 cm2/s\n[grid]\nmode = transient\ndt = 10 ms\nt_end = 2 s\nscheme = upwind\n"
           "zscheme = upwind\nnx = 30\nnz = 12\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "unit config: %s", sf_error_message());
  sf_test(fabs(p.L - 0.88) < 1e-15 && fabs(p.delta - 0.02) < 1e-15 && fabs(p.q - 4e-3) < 1e-18,
          "lengths in mm and cm, q in mm^2/s", "L %g delta %g q %g", p.L, p.delta, p.q);
  sf_test_rel(p.alpha, 0.5, 1e-15, "alpha = 0.5 rad");
  sf_test_rel(p.rho_L, 2500, 1e-15, "rho_L = 2.5 g/cm3");
  sf_test_rel(p.D, 2e-5, 1e-15, "D = 0.2 cm2/s");
  sf_test_rel(p.dt, 0.01, 1e-15, "dt = 10 ms");
  sf_test(p.kind == SF_ADS_DENSITY && p.mode == SF_ADS_TRANSIENT && p.xscheme == SF_ADS_X_UPWIND &&
              p.zscheme == SF_ADS_Z_UPWIND && p.nx == 30 && p.nz == 12,
          "kind, mode, schemes and grid read", "%s", "values differ");
  cat3(buf, sizeof buf, "[heap]\nL = 1\ndelta = 0.02\nq = 0.004\nalpha = 25\n", SPECIES, "");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "%s", sf_error_message());
  sf_test_rel(p.alpha, 25.0 * 3.14159265358979323846 / 180.0, 1e-15, "a bare angle is in degrees");

  /* fit.json */
  SF_TEST_REQUIRE(ct_write(dir, "fit.json",
                           "{\n  \"source\": [\"a.csv\", {\"x\": 1}],\n  \"linear\": {\"S\": 4e-4},\n"
                           "  \"quadratic\": {\"A_s\": -0.07, \"A_l\": 0.29, \"B_l\": -2.2e-1, \"stderr\": {\"A_l\": 0.01}},\n"
                           "  \"ok\": true, \"n\": null\n}\n",
                           path, sizeof path),
                  "write fit.json");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = quadratic\nfit = fit.json\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "fit config: %s", sf_error_message());
  sf_test(p.seg == SF_ADS_SEG_QUADRATIC && p.A_l == 0.29 && p.B_l == -0.22,
          "fit.json quadratic.A_l, B_l read (path relative to the config, other keys ignored)", "A_l %g B_l %g", p.A_l,
          p.B_l);
  {
    double A, B;
    char fp[256];
    snprintf(fp, sizeof fp, "%s/fit.json", dir);
    sf_test(sf_ads_fit_load(fp, &A, &B) == SF_OK && A == 0.29 && B == -0.22, "sf_ads_fit_load", "%s",
            sf_error_message());
  }

  /* the shipped examples load */
  const char *src = getenv("SEGFLUX_SOURCE_DIR");
  static const char *ex[] = {"heap_size", "heap_density", "fan2014", "heap_transient"};
  for (int k = 0; src && k < 4; k++) {
    char ep[1024], nm[128];
    snprintf(ep, sizeof ep, "%s/examples/continuum/%s.ini", src, ex[k]);
    sf_error_clear();
    snprintf(nm, sizeof nm, "examples/continuum/%s.ini loads", ex[k]);
    sf_test(sf_ads_config_load(ep, &p) == SF_OK, nm, "%s", sf_error_message());
  }

  /* ---- refused, with file, line, section, key and the expected range ---- */
  cat3(buf, sizeof buf, HEAP, "foo = 1\n", SPECIES);
  snprintf(where, sizeof where, "%s/case.ini:5: [heap] foo", dir);
  refused("unknown key", buf, SF_ECONFIG, where, "unknown key (this section accepts: L, delta, q, alpha, k, kinematics)", NULL);
  /* issue 13 item 14: the one INI layer refuses a repeated key here as for `segflux run` */
  cat3(buf, sizeof buf, HEAP, "q = 30 cm2/s\n", SPECIES);
  refused("duplicate key", buf, SF_ECONFIG, "case.ini:5: [heap] q: duplicate key (first given at line 4)", NULL, NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nnx = 40\nnx = 80\n");
  refused("duplicate key in a later section", buf, SF_ECONFIG, "case.ini:11: [grid] nx: duplicate key", NULL, NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nnx = 2.5\n");
  refused("non-integer nx", buf, SF_ECONFIG, "case.ini:10: [grid] nx: expected an integer", "got '2.5'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nnx 40\n");
  refused("a line without '='", buf, SF_ECONFIG,
          "case.ini:10: not a valid INI file: expected 'key = value', got 'nx 40'", NULL, NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[output]\ndir = x\n");
  snprintf(where, sizeof where, "case.ini:9: [output]");
  refused("unknown section", buf, SF_ECONFIG, where, "unknown section (expected heap, species, segregation", NULL);
  cat3(buf, sizeof buf, "[heap]\nL = 0.88 m\nq = 40 cm2/s\n", SPECIES, "");
  refused("missing required key", buf, SF_ECONFIG, "case.ini:1: [heap] delta: required key is missing",
          "a length > 0 (unit m, cm, mm or um", NULL);
  cat3(buf, sizeof buf, HEAP, "[species]\nd_s = 2 mm\nd_l = 4.4 mm\nc_inlet = 1.5\n", "");
  refused("c_inlet out of range", buf, SF_ECONFIG, "case.ini:8: [species] c_inlet",
          "expected a number in [0, 1], got '1.5'", NULL);
  cat3(buf, sizeof buf, "[heap]\nL = 0.88 m\ndelta = 20 mm\nq = 40 furlongs\n", SPECIES, "");
  refused("unknown unit", buf, SF_ECONFIG, "case.ini:4: [heap] q", "unknown unit in '40 furlongs'",
          "m2/s, cm2/s or mm2/s");
  cat3(buf, sizeof buf, "[heap]\nL = 0.88 m\ndelta = -20 mm\nq = 40 cm2/s\n", SPECIES, "");
  refused("negative length", buf, SF_ECONFIG, "case.ini:3: [heap] delta", "expected a length > 0", "got '-20 mm'");
  cat3(buf, sizeof buf, "[heap]\nL = 0.88 m\ndelta = 1 m\nq = 40 cm2/s\n", SPECIES, "");
  refused("delta >= L", buf, SF_ECONFIG, "[heap] delta", "smaller than its length L", NULL);
  cat3(buf, sizeof buf, "[heap]\nL = 0.88\ndelta = 0.02\nq = 0.004\nalpha = 95 deg\n", SPECIES, "");
  refused("alpha out of range", buf, SF_ECONFIG, "case.ini:5: [heap] alpha", "an angle in [0, 90) deg", NULL);
  cat3(buf, sizeof buf, HEAP, "[species]\nd_s = 2 mm\nd_l = 1 mm\nc_inlet = 0.5\n", "");
  refused("d_l below d_s", buf, SF_ECONFIG, "case.ini:7: [species] d_l", "must exceed d_s", NULL);
  cat3(buf, sizeof buf, HEAP, "[species]\nkind = density\nd_s = 2 mm\nd = 3 mm\n", "");
  refused("size key with kind = density", buf, SF_ECONFIG, "[species] d_s", "only used with kind = size", NULL);
  cat3(buf, sizeof buf, HEAP, "[species]\nkind = density\nd = 3 mm\nrho_L = 2500\nrho_H = 2000\nc_inlet = 0.5\n", "");
  refused("rho_H below rho_L", buf, SF_ECONFIG, "[species] rho_H", "must exceed rho_L", NULL);
  cat3(buf, sizeof buf, HEAP, "[species]\nkind = sizes\n", "");
  refused("bad kind", buf, SF_ECONFIG, "[species] kind", "expected size or density, got 'sizes'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = cubic\n");
  refused("bad model", buf, SF_ECONFIG, "case.ini:10: [segregation] model",
          "expected none, linear, quadratic or savage-lun, got 'cubic'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = quadratic\n");
  refused("quadratic without coefficients", buf, SF_ECONFIG, "[segregation] A_l: required key is missing",
          "needs A_l and B_l, or fit", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nA_l = 0.29\n");
  refused("A_l without B_l", buf, SF_ECONFIG, "[segregation] B_l", "must be given together", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = quadratic\nA_l = 0.1\nB_l = -0.2\n");
  refused("A_l + B_l < 0", buf, SF_ECONFIG, "case.ini:12: [segregation] B_l", "need A_l + B_l >= 0", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nC = 0.26\nS = 0.4 mm\n");
  refused("C and S", buf, SF_ECONFIG, "[segregation] S", "give either C or S, not both", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nC = 0\n");
  refused("C = 0", buf, SF_ECONFIG, "[segregation] C", "expected a number > 0, got '0'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nfit = fit.json\nA_l = 0.29\nB_l = -0.22\n");
  refused("fit and A_l", buf, SF_ECONFIG, "[segregation] fit", "give either fit or A_l and B_l, not both", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nfit = nothere.json\n");
  refused("missing fit file", buf, SF_EIO, "cannot open fit file", "nothere.json", NULL);
  SF_TEST_REQUIRE(ct_write(dir, "bad.json", "{\"quadratic\": {\"A_l\": 0.29 \"B_l\": 1}}", path, sizeof path), "w");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nfit = bad.json\n");
  refused("malformed fit.json", buf, SF_EFORMAT, "bad.json:1:32: invalid JSON", "'}' expected", NULL);
  SF_TEST_REQUIRE(ct_write(dir, "nob.json", "{\n\"quadratic\":\n {\"A_l\": 0.29}}\n", path, sizeof path), "w");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nfit = nob.json\n");
  refused("fit.json without B_l", buf, SF_EFORMAT, "nob.json: quadratic.B_l is missing", "expected a number", NULL);
  SF_TEST_REQUIRE(ct_write(dir, "str.json", "{\"quadratic\": {\"A_l\": \"0.29\", \"B_l\": 1}}", path, sizeof path), "w");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nfit = str.json\n");
  refused("fit.json with a string coefficient", buf, SF_EFORMAT, "quadratic.A_l must be a finite number", NULL, NULL);
  SF_TEST_REQUIRE(ct_write(dir, "noq.json", "{\"linear\": {\"S\": 1}}", path, sizeof path), "w");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nfit = noq.json\n");
  refused("fit.json without quadratic", buf, SF_EFORMAT, "no \"quadratic\" object", NULL, NULL);
  /* Savage-Lun */
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = savage-lun\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "savage-lun: %s", sf_error_message());
  sf_test(p.seg == SF_ADS_SEG_SL && p.have_sl && p.sl.Ebar == 0.477 && p.sl.MN == 0.781 && p.sl.kav == 0.466 &&
              p.sl.klt == 1.0 && !p.sl.scale_ds,
          "model = savage-lun defaults to the paper's global fit, d_l scale", "Ebar %g MN %g kav %g", p.sl.Ebar, p.sl.MN,
          p.sl.kav);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = savage-lun\nEbar = 0.6\nMN = 1.2\nkav = 0.7\nscale = d_s\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "savage-lun keys: %s", sf_error_message());
  sf_test(p.sl.Ebar == 0.6 && p.sl.MN == 1.2 && p.sl.kav == 0.7 && p.sl.scale_ds, "Savage-Lun keys read", "%g %g %g %d",
          p.sl.Ebar, p.sl.MN, p.sl.kav, p.sl.scale_ds);
  SF_TEST_REQUIRE(ct_write(dir, "sl_fit.json",
                           "{\"scale\": \"d_l\", \"global\": {\"Ebar\": 0.5, \"MN\": 0.9, \"kav\": 0.5, \"klt\": 1},\n"
                           " \"per_ratio\": [{\"R\": 1.5, \"fit\": {\"Ebar\": 0.3}},\n"
                           "   {\"R\": 2.2, \"fit\": {\"Ebar\": 0.55, \"MN\": 1.1, \"kav\": 0.6, \"klt\": 1}}]}\n",
                           path, sizeof path),
                  "w");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nsl_fit = sl_fit.json\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "sl_fit: %s", sf_error_message());
  sf_test(p.have_sl && p.sl.Ebar == 0.55 && p.sl.MN == 1.1 && p.sl.kav == 0.6,
          "sl_fit.json: the per-ratio fit at R = 2.2 is taken", "Ebar %g MN %g", p.sl.Ebar, p.sl.MN);
  cat3(buf, sizeof buf, HEAP, "[species]\nd_s = 2 mm\nd_l = 6 mm\nc_inlet = 0.5\n", "[segregation]\nsl_fit = sl_fit.json\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "sl_fit R=3: %s", sf_error_message());
  sf_test(p.sl.Ebar == 0.5 && p.sl.MN == 0.9, "sl_fit.json: the global fit where no per-ratio fit matches R", "Ebar %g",
          p.sl.Ebar);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nmodel = savage-lun\nEbar = 0.1\n");
  refused("Ebar below E_m", buf, SF_ECONFIG, "case.ini:11: [segregation] Ebar", "expected a value in (E_m, 1]", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nMN = 3\n");
  refused("M/N out of range", buf, SF_ECONFIG, "[segregation] MN", "[0.5, 2], got 3", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nkav = 0.9\n");
  refused("k_av out of range", buf, SF_ECONFIG, "[segregation] kav", "[0.466, 0.765], got 0.9", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nscale = d_x\n");
  refused("bad scale", buf, SF_ECONFIG, "[segregation] scale", "expected d_l or d_s, got 'd_x'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nsl_fit = sl_fit.json\nEbar = 0.5\n");
  refused("sl_fit and Ebar", buf, SF_ECONFIG, "[segregation] Ebar", "either sl_fit or the Savage-Lun parameters", NULL);
  cat3(buf, sizeof buf, HEAP, "[species]\nkind = density\nd = 3 mm\nrho_L = 1000\nrho_H = 3000\nc_inlet = 0.5\n",
       "[segregation]\nmodel = savage-lun\n");
  SF_TEST_REQUIRE(load_text(buf, &p, path, sizeof path) == SF_OK, "density + savage-lun loads: %s", sf_error_message());
  {
    sf_ads *a = NULL;
    SF_TEST_REQUIRE(sf_ads_create(&a) == SF_OK, "create");
    a->par = p;
    sf_test(sf_ads_setup(a) == SF_EINVAL && strstr(sf_error_message(), "kinetic-sieving model for size-bidisperse"),
            "setup refuses Savage-Lun for a density mixture", "%s", sf_error_message());
    sf_ads_destroy(&a);
  }
  SF_TEST_REQUIRE(ct_write(dir, "slbad.json", "{\"scale\": \"d_l\", \"global\": {\"Ebar\": 0.5, \"MN\": 0.9}}", path,
                           sizeof path),
                  "w");
  cat3(buf, sizeof buf, HEAP, SPECIES, "[segregation]\nsl_fit = slbad.json\n");
  refused("sl_fit without kav", buf, SF_EFORMAT, "slbad.json: global.kav is missing", NULL, NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[diffusion]\nC_D = 0.042\nD = 1e-5\n");
  refused("C_D and D", buf, SF_ECONFIG, "case.ini:11: [diffusion] D", "give either C_D or D, not both", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[diffusion]\nD = -1e-5\n");
  refused("negative D", buf, SF_ECONFIG, "[diffusion] D", "> 0 (unit m2/s", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nnx = 1.5\n");
  refused("non-integer nx", buf, SF_ECONFIG, "case.ini:10: [grid] nx", "expected an integer in [2, 1000000], got '1.5'",
          NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nnz = 1\n");
  refused("nz too small", buf, SF_ECONFIG, "[grid] nz", "expected an integer in [2, 100000], got '1'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nnx = 100000\nnz = 1000\n");
  refused("too many cells", buf, SF_ECONFIG, "[grid] nz", "more than 5e7", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nscheme = muscl\n");
  refused("bad scheme", buf, SF_ECONFIG, "[grid] scheme", "expected upwind or tvd, got 'muscl'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nlimiter = minmod\n");
  refused("minmod limiter", buf, SF_ECONFIG, "[grid] limiter", "expected vanleer or vanalbada, got 'minmod'", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nscheme = upwind\nlimiter = vanleer\n");
  refused("limiter without tvd", buf, SF_ECONFIG, "[grid] limiter", "only used with scheme = tvd", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\ndt = 0.1 s\n");
  refused("dt in steady mode", buf, SF_ECONFIG, "case.ini:10: [grid] dt", "only used with mode = transient", NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nmode = transient\ndt = 0.1 s\n");
  refused("transient without t_end", buf, SF_ECONFIG, "[grid] t_end: required key is missing", NULL, NULL);
  cat3(buf, sizeof buf, HEAP, SPECIES, "[grid]\nmode = transient\ndt = 1 ms\nt_end = 1e6 s\n");
  refused("too many steps", buf, SF_ECONFIG, "[grid] dt", "more than 1e8", NULL);
  refused("not an INI file", "garbage line\n[heap]\nL = 1\n", SF_ECONFIG, "not a valid INI file", "case.ini", NULL);
  {
    char np[256];
    snprintf(np, sizeof np, "%s/absent.ini", dir);
    sf_error_clear();
    sf_test(sf_ads_config_load(np, &p) == SF_EIO, "missing configuration refused", "%s", sf_error_message());
    sf_test_str(sf_error_message(), "cannot open configuration", "missing configuration message");
  }

  /* ---- sf_ads_setup validates parameters given through the API ---- */
  {
    sf_ads *a = NULL;
    SF_TEST_REQUIRE(sf_ads_create(&a) == SF_OK, "create");
    ct_heap(&a->par, 1, 10);
    sf_error_clear();
    sf_test(sf_ads_setup(a) == SF_EINVAL, "setup refuses nx = 1", "%s", sf_error_message());
    sf_test_str(sf_error_message(), "[grid] nx must be an integer in [2, 1000000] (got 1)", "setup nx message");
    ct_heap(&a->par, 10, 10);
    a->par.seg = SF_ADS_SEG_QUADRATIC;
    a->par.A_l = NAN;
    sf_error_clear();
    sf_test(sf_ads_setup(a) == SF_EINVAL, "setup refuses quadratic without A_l", "%s", sf_error_message());
    sf_test_str(sf_error_message(), "needs A_l and B_l", "setup quadratic message");
    ct_heap(&a->par, 10, 10);
    a->par.c_inlet = -0.1;
    sf_error_clear();
    sf_test(sf_ads_setup(a) == SF_EINVAL, "setup refuses c_inlet < 0", "%s", sf_error_message());
    ct_heap(&a->par, 10, 10);
    a->par.mode = SF_ADS_TRANSIENT;
    sf_error_clear();
    sf_test(sf_ads_setup(a) == SF_EINVAL, "setup refuses transient without dt", "%s", sf_error_message());
    sf_test_str(sf_error_message(), "[grid] dt must be > 0 s", "setup dt message");
    sf_error_clear();
    sf_ads *b = NULL;
    SF_TEST_REQUIRE(sf_ads_create(&b) == SF_OK, "create");
    sf_test(sf_ads_solve(b, NULL, NULL) == SF_EINVAL, "solve before setup refused", "%s", sf_error_message());
    sf_ads_destroy(&b);
    sf_ads_destroy(&a);
    sf_test(a == NULL, "destroy nulls the pointer", "%s", "not NULL");
    sf_ads_destroy(&a);
  }
  sf_error_clear();
  ct_rm_rf(dir);
  return sf_test_summary();
}

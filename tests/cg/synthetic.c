/* Coarse-graining of synthetic frames whose exact answer is known by construction
 * (src/cg/cg_accumulate.c, cg_fields.c).
 *
 * Packing (built in the surface frame, then rotated into the lab frame by alpha = 22 deg
 * about a surface 0.3 m above x = 0): bins 6 mm x 2.5 mm, 10 columns, rows m = 0..9 below the
 * surface and 2 above. In every bin below the surface: 4 large spheres (r 1 mm) at the bin
 * centre height, m + 1 pairs of small spheres (r 0.5 mm) at +-0.6 mm about it (the prescribed
 * concentration profile), all wholly inside the bin; a large sphere centred on every
 * horizontal bin face (half of it in each bin), a small one on every vertical face (half in
 * each) and a small one on every bin edge (a quarter in each of 4 bins). Symmetry alone gives
 * the exact volumes in every bin, independently of the partial-volume code:
 *   V_large = 5 V_L, V_small = (2 (m + 1) + 2) V_S, and 1/2 V_L, 1/2 V_S in the row above.
 * Velocities: linear shear u = gammadot (zeta - zeta_base), gammadot = 10 1/s, plus normal
 * velocities w = -0.02 m/s (small) and +0.01 m/s (large). Every contribution to a bin is
 * symmetric about its centre height, so the volume-weighted mean u is the value at the
 * centre and the backward difference recovers gammadot exactly; w_p,1 = c_2 (w_1 - w_2).
 * Tolerances: concentrations 1e-12 (the issue asks 1e-6; the volumes are exact to ~1e-13),
 * gammadot 1e-9 relative (asked 1 %), velocities 1e-12 m/s.
 *
 * Also: sum_i c_i w_p,i = 0 to round-off on random frames (random positions, sizes and
 * velocities, 5 frames); bitwise identical results for 1 and 2 threads; time averaging over
 * frames; the density-mode metadata; CSV and VTK output; every error path once. */
#define _POSIX_C_SOURCE 200809L
#include <gsl/gsl_rng.h>
#include <stdint.h>
#include <unistd.h>

#include "cg_synth.h"

/* the shear packing's particles (cg_synth.h has its grid): radii, shear rate, normal velocities */
static const double RL = 1e-3, RS = 0.5e-3, GD = 10.0;
static const double WS = -0.02, WL = 0.01;

static void shear_packing(pbuf *b) {
  for (int k = 0; k < NX; k++)
    for (int m = 0; m < NROW; m++) {
      const double xc = (k + 0.5) * DX, zc = ZB + (m + 0.5) * DZ;
      const double uc = GD * (zc - ZB);
      for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) add_sf(b, xc + (i ? 1.5e-3 : -1.5e-3), j ? 9e-3 : 3e-3, zc, uc, WL, RL, 1);
      const double sx[4] = {-2.2e-3, -0.7e-3, 0.7e-3, 2.2e-3};
      for (int p = 0; p <= m; p++) {
        const double xs = xc + sx[p % 4], ys = 1.5e-3 + 3e-3 * (p / 4);
        add_sf(b, xs, ys, zc + 0.6e-3, GD * (zc + 0.6e-3 - ZB), WS, RS, 0);
        add_sf(b, xs, ys, zc - 0.6e-3, GD * (zc - 0.6e-3 - ZB), WS, RS, 0);
      }
    }
  /* large on horizontal faces, small on vertical faces and on edges */
  for (int k = 0; k < NX; k++)
    for (int j = 0; j <= NROW; j++) {
      const double ze = ZB + j * DZ;
      add_sf(b, (k + 0.5) * DX, 6e-3, ze, GD * (ze - ZB), WL, RL, 1);
    }
  for (int k = 0; k <= NX; k++)
    for (int m = 0; m < NROW; m++) {
      const double zc = ZB + (m + 0.5) * DZ;
      add_sf(b, k * DX, 6e-3, zc, GD * (zc - ZB), WS, RS, 0);
    }
  for (int k = 0; k <= NX; k++)
    for (int j = 0; j <= NROW; j++) {
      const double ze = ZB + j * DZ;
      add_sf(b, k * DX, 6e-3, ze, GD * (ze - ZB), WS, RS, 0);
    }
}

static void test_shear(void) {
  pbuf b = {0};
  shear_packing(&b);
  sf_cg_params p;
  shear_params(&p);
  sf_cg *cg = NULL;
  SF_TEST_REQUIRE(sf_cg_create(&cg, &p) == SF_OK, "create: %s", sf_error_message());
  sf_frame f = frame_of(&b, 1.0);
  /* three identical frames: the time averages must equal the single-frame values */
  for (int t = 0; t < 3; t++) SF_TEST_REQUIRE(sf_cg_add_frame(cg, &f) == SF_OK, "add_frame: %s", sf_error_message());
  sf_cg_grid g;
  SF_TEST_REQUIRE(sf_cg_grid_get(cg, &g) == SF_OK, "grid");
  sf_test(g.nx == NX && g.nz == NROW + 2, "grid: 10 columns, 12 rows", "%d x %d", g.nx, g.nz);
  sf_test_abs(g.zeta0, ZB, 1e-15, "grid: bottom at zeta = -25 mm");
  const double VL = 4.0 / 3.0 * PI * RL * RL * RL, VS = 4.0 / 3.0 * PI * RS * RS * RS;
  double worst_c = 0, worst_u = 0, worst_gd = 0, worst_wp = 0, worst_sum = 0, worst_n = 0, worst_phi = 0;
  int flow_ok = 1, samples_ok = 1;
  for (int k = 0; k < NX; k++)
    for (int m = 0; m < g.nz; m++) {
      sf_cg_bin bin;
      SF_TEST_REQUIRE(sf_cg_bin_get(cg, k, m, &bin) == SF_OK, "bin_get");
      double vs, vl;
      if (m < NROW) {
        vs = (2.0 * (m + 1) + 2.0) * VS;
        vl = 5.0 * VL;
      } else if (m == NROW) {
        vs = 0.5 * VS;
        vl = 0.5 * VL;
      } else {
        samples_ok &= bin.samples == 0 && isnan(bin.c[0]) && bin.flowing == 0;
        continue;
      }
      samples_ok &= bin.samples == 3;
      const double c1 = vs / (vs + vl);
      worst_c = fmax(worst_c, fmax(fabs(bin.c[0] - c1), fabs(bin.c[1] - (1 - c1))));
      worst_phi = fmax(worst_phi, fabs(bin.phi - (vs + vl) / (DX * DZ * 12e-3)) / bin.phi);
      if (m < NROW) {
        const double n1 = 2.0 * (m + 1) + 2.0, n2 = 5.0;
        worst_n = fmax(worst_n, fmax(fabs(bin.n[0] - n1), fabs(bin.n[1] - n2)));
        const double uc = GD * ((m + 0.5) * DZ);
        worst_u = fmax(worst_u, fmax(fabs(bin.u[0] - uc), fmax(fabs(bin.u[1] - uc), fabs(bin.umix - uc))));
        if (m > 0) worst_gd = fmax(worst_gd, fabs(bin.gammadot - GD) / GD);
        else samples_ok &= isnan(bin.gammadot);
        flow_ok &= bin.flowing == (uc > 0.1 * GD * (9.5 * DZ));
      }
      const double wmix = c1 * WS + (1 - c1) * WL;
      worst_wp = fmax(worst_wp, fmax(fabs(bin.wp[0] - (WS - wmix)), fabs(bin.wp[1] - (WL - wmix))));
      worst_wp = fmax(worst_wp, fmax(fabs(bin.w[0] - WS), fabs(bin.w[1] - WL)));
      worst_sum = fmax(worst_sum, fabs(bin.c[0] * bin.wp[0] + bin.c[1] * bin.wp[1]));
    }
  sf_test(worst_c <= 1e-12, "concentration profile recovered exactly (<= 1e-12)", "worst %.3g", worst_c);
  sf_test(worst_phi <= 1e-12, "packing fraction = particle volume / bin volume", "worst relative %.3g", worst_phi);
  sf_test(worst_n <= 1e-12, "mean particle counts (by volume fraction)", "worst %.3g", worst_n);
  sf_test(worst_u <= 1e-12, "species and mixture streamwise velocities at the bin centres", "worst %.3g m/s", worst_u);
  sf_test(worst_gd <= 1e-9, "shear rate recovered (backward difference; <= 1e-9 relative)", "worst %.3g", worst_gd);
  sf_test(worst_wp <= 1e-12, "normal velocities and w_p,i = w_i - w exact", "worst %.3g m/s", worst_wp);
  sf_test(worst_sum <= 1e-15, "sum_i c_i w_p,i = 0 (<= 1e-15 m/s)", "worst %.3g", worst_sum);
  sf_test(samples_ok, "sample counts: 3 frames where particles are, 0 and NaN in the empty row", "mismatch");
  sf_test(flow_ok, "flowing flag: u > 0.1 u(surface bin)", "mismatch");
  {
    /* a grid only 3 rows deep: its bottom row is fast but has no bin below, so no gammadot
     * and not flowing (flowing bins are where w_p / (d_s gammadot) is formed) */
    sf_cg_params p3;
    shear_params(&p3);
    p3.zeta_lo = -3 * DZ;
    sf_cg *c3 = NULL;
    SF_TEST_REQUIRE(sf_cg_create(&c3, &p3) == SF_OK, "create");
    sf_frame f3 = frame_of(&b, 1.0);
    SF_TEST_REQUIRE(sf_cg_add_frame(c3, &f3) == SF_OK, "add_frame: %s", sf_error_message());
    sf_cg_bin b0, b1;
    sf_cg_bin_get(c3, 4, 0, &b0);
    sf_cg_bin_get(c3, 4, 1, &b1);
    sf_test(b0.umix > 0.5 * b1.umix && isnan(b0.gammadot) && !b0.flowing && b1.flowing && isfinite(b1.gammadot),
            "flowing needs a defined gammadot (bottom row of a shallow grid)", "u %g gd %g flowing %d / %d", b0.umix,
            b0.gammadot, b0.flowing, b1.flowing);
    sf_cg_destroy(&c3);
  }
  sf_test_note("shear packing: %zu particles; worst c %.2g, gammadot %.2g rel, wp %.2g m/s", b.n, worst_c, worst_gd,
               worst_wp);

  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  sf_test(info.frames == 3 && info.mode == SF_CG_MODE_SIZE, "info: 3 frames, size mode", "frames %ld mode %d",
          info.frames, (int)info.mode);
  sf_test_rel(info.d[0], 2 * RS, 1e-12, "info: d1 measured = 1 mm");
  sf_test_rel(info.d[1], 2 * RL, 1e-12, "info: d2 measured = 2 mm");
  sf_test_rel(info.R, 2.0, 1e-12, "info: R = 2");
  sf_test_rel(info.rho[0], 7500, 1e-12, "info: rho1 from the masses");
  sf_test_rel(info.alpha_deg, AL, 1e-14, "info: fixed alpha reported");

  /* CSV: metadata, header, and a row that matches bin_get */
  char dir[] = "/tmp/sf_cg_synth_XXXXXX";
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp");
  char path[256];
  snprintf(path, sizeof path, "%s/cg.csv", dir);
  SF_TEST_REQUIRE(sf_cg_write_csv(cg, path) == SF_OK, "write_csv: %s", sf_error_message());
  FILE *fp = fopen(path, "r");
  SF_TEST_REQUIRE(fp != NULL, "open csv");
  static const char *const want[] = {"# segflux-cg 1", "# mode = size", "# species1 = small", "# species2 = large",
                                     "# d1 = 0.001", "# d2 = 0.002", "# rho1 = 7500", "# rho2 = 2500", "# d_s = 0.001",
                                     "# R = 2", "# R_D = 3", "# q = 0.004", "# c_inlet = 0.5", "# bin_dx = 0.006",
                                     "# bin_dz = 0.0025", "# alpha_deg = 22", "# frames = 3",
                                     "# units = SI (m, s, m/s, 1/s)",
                                     "x,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2"};
  char line[4096];
  int hdr_ok = 1;
  for (size_t i = 0; i < sizeof want / sizeof *want; i++) {
    if (!fgets(line, sizeof line, fp)) {
      hdr_ok = 0;
      break;
    }
    line[strcspn(line, "\n")] = 0;
    if (strcmp(line, want[i])) {
      sf_test(0, "csv metadata line", "got '%s', expected '%s'", line, want[i]);
      hdr_ok = 0;
    }
  }
  sf_test(hdr_ok, "csv: the 18 metadata lines and the header row of the schema", "see above");
  int rows = 0, row_ok = 1;
  while (fgets(line, sizeof line, fp)) {
    double v[18];
    char *s = line;
    for (int c = 0; c < 18; c++) {
      v[c] = strtod(s, &s);
      if (*s == ',') s++;
    }
    const int k = rows / g.nz, m = rows % g.nz;
    sf_cg_bin bin;
    sf_cg_bin_get(cg, k, m, &bin);
    const double ref[18] = {bin.x,    bin.z,    bin.c[0],     bin.c[1], bin.u[0],  bin.u[1],
                            bin.w[0], bin.w[1], bin.umix,     bin.wmix, bin.phi,   bin.gammadot,
                            bin.wp[0], bin.wp[1], bin.flowing, (double)bin.samples, bin.n[0], bin.n[1]};
    for (int c = 0; c < 18; c++) {
      const int same = (isnan(ref[c]) && isnan(v[c])) || fabs(v[c] - ref[c]) <= 1e-11 * fmax(1e-300, fabs(ref[c]));
      if (!same) row_ok = 0;
    }
    rows++;
  }
  fclose(fp);
  sf_test(rows == g.nx * g.nz, "csv: one row per bin", "%d rows", rows);
  sf_test(row_ok, "csv rows = bin_get (12 digits, nan where undefined)", "mismatch");

  /* VTK: header and exact size of the binary legacy file */
  snprintf(path, sizeof path, "%s/cg.vtk", dir);
  SF_TEST_REQUIRE(sf_cg_write_vtk(cg, path) == SF_OK, "write_vtk: %s", sf_error_message());
  fp = fopen(path, "rb");
  SF_TEST_REQUIRE(fp != NULL, "open vtk");
  char l1[128] = "", l2[256] = "", l3[64] = "", l4[64] = "", l5[64] = "";
  fgets(l1, sizeof l1, fp);
  fgets(l2, sizeof l2, fp);
  fgets(l3, sizeof l3, fp);
  fgets(l4, sizeof l4, fp);
  fgets(l5, sizeof l5, fp);
  fseek(fp, 0, SEEK_END);
  const long size = ftell(fp);
  fclose(fp);
  sf_test_str(l1, "# vtk DataFile Version 3.0", "vtk: legacy header");
  sf_test(!strcmp(l3, "BINARY\n") && !strcmp(l4, "DATASET STRUCTURED_GRID\n") && !strcmp(l5, "DIMENSIONS 11 2 13\n"),
          "vtk: binary structured grid of 11 x 2 x 13 points", "%s%s%s", l3, l4, l5);
  sf_test(size > (11 * 2 * 13 * 24 + 120 * 14 * 8 + 120 * 2 * 4 + 120 * 24), "vtk: all points and cell arrays written",
          "size %ld", size);
  unlink(path);
  snprintf(path, sizeof path, "%s/cg.csv", dir);
  unlink(path);
  rmdir(dir);
  sf_cg_destroy(&cg);
  sf_test(cg == NULL, "destroy nulls the pointer", "not NULL");
  sf_cg_destroy(&cg);
  pb_free(&b);
}

/* Random frames: positions, sizes and velocities at random, 5 frames, fixed surface. */
static void test_random(void) {
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 4242);
  pbuf b = {0};
  sf_cg_params p;
  shear_params(&p);
  sf_cg *one = NULL, *two = NULL;
  SF_TEST_REQUIRE(sf_cg_create(&one, &p) == SF_OK && sf_cg_create(&two, &p) == SF_OK, "create");
  for (int t = 0; t < 5; t++) {
    random_frame(&b, rng, 20000);
    sf_frame f = frame_of(&b, t * 0.05);
    sf_threads_set(1);
    SF_TEST_REQUIRE(sf_cg_add_frame(one, &f) == SF_OK, "add_frame: %s", sf_error_message());
    sf_threads_set(2);
    SF_TEST_REQUIRE(sf_cg_add_frame(two, &f) == SF_OK, "add_frame: %s", sf_error_message());
  }
  double worst = 0, scale = 0;
  int same = 1;
  sf_cg_grid g;
  sf_cg_grid_get(one, &g);
  for (int k = 0; k < g.nx; k++)
    for (int m = 0; m < g.nz; m++) {
      sf_cg_bin a, c;
      memset(&a, 0, sizeof a); /* padding too, for the bitwise comparison */
      memset(&c, 0, sizeof c);
      sf_cg_bin_get(one, k, m, &a);
      sf_cg_bin_get(two, k, m, &c);
      if (memcmp(&a, &c, sizeof a)) same = 0;
      if (a.samples == 0) continue;
      const double s = a.c[0] * (isfinite(a.wp[0]) ? a.wp[0] : 0) + a.c[1] * (isfinite(a.wp[1]) ? a.wp[1] : 0);
      worst = fmax(worst, fabs(s));
      scale = fmax(scale, fmax(fabs(isfinite(a.wp[0]) ? a.wp[0] : 0), fabs(isfinite(a.wp[1]) ? a.wp[1] : 0)));
    }
  sf_test(scale > 1e-4, "random frames: segregation velocities are not trivially zero", "max |wp| %.3g", scale);
  sf_test(worst <= 1e-15, "random frames: sum_i c_i w_p,i = 0 to round-off (<= 1e-15 m/s)", "worst %.3g (max |wp| %.3g)",
          worst, scale);
  sf_test(same, "random frames: bitwise identical with 1 and 2 threads", "differs");
  sf_test_note("random frames: |sum c_i wp_i| <= %.2g m/s with |wp| up to %.2g m/s", worst, scale);
  sf_cg_destroy(&one);
  sf_cg_destroy(&two);
  pb_free(&b);
  gsl_rng_free(rng);
}

/* Volume conservation: particles wholly inside the grid put exactly their volume into it. */
static void test_volume_sum(void) {
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 7);
  pbuf b = {0};
  for (int i = 0; i < 3000; i++) {
    const double r = 0.4e-3 + 0.8e-3 * gsl_rng_uniform(rng);
    add_sf(&b, 2e-3 + gsl_rng_uniform(rng) * (NX * DX - 4e-3), 2e-3 + 8e-3 * gsl_rng_uniform(rng),
           ZB + 2e-3 + gsl_rng_uniform(rng) * (NROW * DZ - 2e-3), 0, 0, r, i % 2);
  }
  double vtot = 0;
  for (size_t i = 0; i < b.n; i++) vtot += 4.0 / 3.0 * PI * b.r[i] * b.r[i] * b.r[i];
  sf_cg_params p;
  shear_params(&p);
  sf_cg *cg = NULL;
  sf_cg_create(&cg, &p);
  sf_frame f = frame_of(&b, 0);
  SF_TEST_REQUIRE(sf_cg_add_frame(cg, &f) == SF_OK, "add_frame: %s", sf_error_message());
  sf_cg_grid g;
  sf_cg_grid_get(cg, &g);
  double vsum = 0, nsum = 0;
  for (int k = 0; k < g.nx; k++)
    for (int m = 0; m < g.nz; m++) {
      sf_cg_bin bin;
      sf_cg_bin_get(cg, k, m, &bin);
      vsum += bin.phi * g.dx * g.dz * (g.y1 - g.y0);
      nsum += bin.n[0] + bin.n[1];
    }
  sf_test_rel(vsum, vtot, 1e-12, "partial volumes over all bins sum to the particle volume");
  sf_test_rel(nsum, (double)b.n, 1e-12, "fractional counts over all bins sum to the particle number");
  sf_cg_destroy(&cg);
  pb_free(&b);
  gsl_rng_free(rng);
}

/* Density mode: the metadata and labels. */
static void test_density_mode(void) {
  pbuf b = {0};
  shear_packing(&b);
  for (size_t i = 0; i < b.n; i++) b.r[i] = 0.75e-3; /* one size */
  for (size_t i = 0; i < b.n; i++) b.m[i] = (b.sp[i] ? 2500.0 : 7500.0) * 4.0 / 3.0 * PI * pow(0.75e-3, 3);
  sf_cg_params p;
  shear_params(&p);
  sf_cg *cg = NULL;
  sf_cg_create(&cg, &p);
  sf_frame f = frame_of(&b, 0);
  SF_TEST_REQUIRE(sf_cg_add_frame(cg, &f) == SF_OK, "add_frame: %s", sf_error_message());
  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  sf_test(info.mode == SF_CG_MODE_DENSITY, "auto mode: equal sizes, densities 7500/2500 -> density", "mode %d",
          (int)info.mode);
  sf_test_rel(info.R_D, 3.0, 1e-12, "density mode: R_D = rho_h/rho_l = 3");
  char dir[] = "/tmp/sf_cg_dens_XXXXXX", path[256], line[256];
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp");
  snprintf(path, sizeof path, "%s/cg.csv", dir);
  sf_cg_write_csv(cg, path);
  FILE *fp = fopen(path, "r");
  char all[4096] = "";
  for (int i = 0; i < 4 && fp && fgets(line, sizeof line, fp); i++) strncat(all, line, sizeof all - strlen(all) - 1);
  if (fp) fclose(fp);
  sf_test_str(all, "# mode = density\n# species1 = heavy\n# species2 = light\n", "density mode: csv labels");
  unlink(path);
  rmdir(dir);
  sf_cg_destroy(&cg);
  pb_free(&b);
}

static void test_errors(void) {
  sf_cg_params p;
  sf_cg *cg = NULL;
  sf_cg_params_default(&p);
  p.bin_dx = -1;
  sf_error_clear();
  sf_test(sf_cg_create(&cg, &p) == SF_EINVAL && cg == NULL, "create: bin_dx < 0 refused", "accepted");
  sf_test_str(sf_error_message(), "bin_dx must be a positive number", "create: message names bin_dx");
  sf_cg_params_default(&p);
  p.surface_z0 = 0.1;
  sf_error_clear();
  sf_test(sf_cg_create(&cg, &p) == SF_EINVAL, "create: surface_z0 without alpha refused", "accepted");
  sf_test_str(sf_error_message(), "needs a fixed angle", "create: message says why");
  sf_cg_params_default(&p);
  p.zeta_lo = 0.01;
  p.zeta_hi = 0.02;
  sf_error_clear();
  sf_test(sf_cg_create(&cg, &p) == SF_EINVAL, "create: normal range above the surface refused", "accepted");
  sf_test_str(sf_error_message(), "lo < 0 <= hi", "create: message gives the rule");
  sf_cg_params_default(&p);
  p.c_inlet = 1.5;
  sf_error_clear();
  sf_test(sf_cg_create(&cg, &p) == SF_EINVAL, "create: c_inlet = 1.5 refused", "accepted");

  shear_params(&p);
  SF_TEST_REQUIRE(sf_cg_create(&cg, &p) == SF_OK, "create");
  sf_error_clear();
  sf_test(sf_cg_write_csv(cg, "/tmp/never.csv") == SF_EINVAL, "write_csv before any frame refused", "accepted");
  sf_test_str(sf_error_message(), "no frame", "write_csv: message");
  sf_cg_bin bin;
  sf_error_clear();
  sf_test(sf_cg_bin_get(cg, 0, 0, &bin) == SF_EINVAL, "bin_get before any frame refused", "accepted");
  sf_frame f;
  sf_frame_init(&f);
  sf_error_clear();
  sf_test(sf_cg_add_frame(cg, &f) == SF_EINVAL, "add_frame: empty frame refused", "accepted");
  sf_test_str(sf_error_message(), "no particles", "add_frame: message for an empty frame");
  pbuf b = {0};
  shear_packing(&b);
  f = frame_of(&b, 0);
  f.vz = NULL;
  sf_error_clear();
  sf_test(sf_cg_add_frame(cg, &f) == SF_EINVAL, "add_frame: missing array refused", "accepted");
  sf_test_str(sf_error_message(), "lacks", "add_frame: message for a missing array");
  f = frame_of(&b, 0);
  int64_t *ids = malloc(b.n * sizeof *ids);
  for (size_t i = 0; i < b.n; i++) ids[i] = (int64_t)i + 100;
  f.id = ids;
  b.x[5] = NAN;
  sf_error_clear();
  sf_test(sf_cg_add_frame(cg, &f) == SF_EINVAL, "add_frame: NaN position refused", "accepted");
  sf_test_str(sf_error_message(), "particle id 105", "add_frame: message names the particle id");
  b.x[5] = 0.01;
  b.r[7] = 0;
  sf_error_clear();
  sf_test(sf_cg_add_frame(cg, &f) == SF_EINVAL, "add_frame: radius 0 refused", "accepted");
  b.r[7] = RS;
  SF_TEST_REQUIRE(sf_cg_add_frame(cg, &f) == SF_OK, "add_frame: %s", sf_error_message());
  sf_error_clear();
  sf_test(sf_cg_bin_get(cg, 10, 0, &bin) == SF_EINVAL, "bin_get out of range refused", "accepted");
  sf_test_str(sf_error_message(), "outside the 10 x 12 grid", "bin_get: message gives the grid");
  sf_cg_destroy(&cg);
  /* t_min */
  shear_params(&p);
  p.t_min = 1.0;
  sf_cg_create(&cg, &p);
  f.time = 0.5;
  sf_test(sf_cg_add_frame(cg, &f) == SF_OK, "t_min: an early frame is accepted", "%s", sf_error_message());
  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  sf_test(info.frames == 0 && info.skipped == 1, "t_min: ... and skipped, not averaged", "frames %ld skipped %ld",
          info.frames, info.skipped);
  f.time = NAN;
  sf_error_clear();
  sf_test(sf_cg_add_frame(cg, &f) == SF_EINVAL, "t_min: a frame without time refused", "accepted");
  sf_cg_destroy(&cg);
  /* a fitted surface on a frame without a heap */
  sf_cg_params_default(&p);
  sf_cg_create(&cg, &p);
  pbuf one = {0};
  pb_add(&one, 0.0, 0.0, 0.0, 0, 0, 0, 1e-3, 0);
  pb_add(&one, 0.1, 0.01, 0.05, 0, 0, 0, 1e-3, 1);
  f = frame_of(&one, 0);
  sf_error_clear();
  sf_test(sf_cg_add_frame(cg, &f) == SF_ENUMERIC, "add_frame: no free surface -> SF_ENUMERIC", "%s",
          sf_error_message());
  sf_test_str(sf_error_message(), "free surface found in only 0 profile bins", "add_frame: message for no surface");
  sf_cg_destroy(&cg);
  free(ids);
  pb_free(&b);
  pb_free(&one);
}

int main(void) {
  test_shear();
  test_random();
  test_volume_sum();
  test_density_mode();
  test_errors();
  return sf_test_summary();
}

/* Block bootstrap of `segflux fit --bootstrap` (src/analysis/an_bootstrap.c) on synthetic block
 * tables with a known answer.
 *
 * Data: one block table (c_inlet = 0.5) of K = 48 time blocks, each the same 8 x 5 bins: u =
 * 0.5 exp(2.3 z/(5 dz)) m/s (so every bin but the bottom row flows and gammadot, the backward
 * difference, is 2-15 1/s), phi = 0.6, c1 spread over [0.05, 0.95] and the same in every block;
 * the rising species' w_p,2 = d_s gammadot [y(1 - c2) + sigma e], y(x) = (A + B x) x, with
 * sigma = 0.05 and e an AR(1) series over the blocks (rho = 0.3, unit variance), independent
 * between bins, and w_p,1 = -c2 w_p,2 / c1 (sum_i c_i w_p,i = 0 in every block, as the CG
 * gives). Because c and gammadot do not change between blocks, the time average of a resample is
 * the mean of its blocks' w_p, and the fit of the whole table estimates (A, B) without bias.
 * Truths: A = 0.29, B = -0.22 (c_s,peak = 0.3756) for the quadratic quantities; a second table
 * with B = 0, A = 0.25 has S' = 0.25 (the linear law is then exact) for S'.
 *
 * Coverage: for 100 seeds of the data (each with its own bootstrap seed), 90 % percentile
 * intervals from 100 replicates must contain the truth in 77 to 97 of the 100 cases. The
 * circular block bootstrap undercovers slightly for correlated data: with blocks of l units its
 * variance keeps 1 + 2 sum_{k<l} (1 - k/l) rho^k of the long-run 1 + 2 sum rho^k, 84-88 % for
 * rho = 0.3 and the l = 4-6 chosen here (an_bootstrap.c), so the expected coverage is about 87 %
 * (the nominal 90 % interval is then about +-1.55 sigma); a binomial count with p = 0.87 has
 * standard deviation 3.4, so [77, 97] is its 3-sigma band, and intervals far too wide (a broken
 * resampler that inflates the spread) fail at the top. The automatic block length must be > 1.
 * Measured (2026-12-17): A_l 86, B_l 81, c_s,peak 81, S' 88 of 100.
 * Also: a seed gives the same intervals twice, another seed different ones; the combined table
 * of all blocks equals the per-bin mean; the x-column bootstrap of a time-averaged table runs
 * and brackets its estimate; fit.json gets the "bootstrap" object. */
#define _POSIX_C_SOURCE 200809L
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/analysis.h"
#include "sf_test.h"

#define K 48
#define NREP 100
#define NXC 8
#define NZC 5

static const double DS = 0.002, DZ = 0.004;

static double u_of(double z) {
  return 0.5 * exp(2.3 * z / (NZC * DZ));
}

/* Write the block table; blocks = 0 writes the time average (no block column). */
static void write_table(const char *path, double A, double B, double rho, gsl_rng *r, int blocks) {
  FILE *f = fopen(path, "w");
  SF_TEST_REQUIRE(f != NULL, "open %s", path);
  fprintf(f, "# segflux-cg 1\n# mode = size\n# species1 = small\n# species2 = large\n# d_s = %g\n# R = 2.2\n", DS);
  fprintf(f, "# q = 0.004\n# c_inlet = 0.5\n# bin_dx = 0.01\n# bin_dz = %g\n# block_frames = 10\n", DZ);
  fprintf(f, "%sx,z,c1,c2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n", blocks ? "block," : "");
  static double e[NXC * NZC], mean[NXC * NZC];
  for (int n = 0; n < NXC * NZC; n++) e[n] = gsl_ran_gaussian(r, 1.0), mean[n] = 0;
  const int nb = blocks ? K : 1;
  for (int b = 0; b < K; b++) {
    for (int n = 0; n < NXC * NZC; n++) {
      if (b > 0) e[n] = rho * e[n] + sqrt(1 - rho * rho) * gsl_ran_gaussian(r, 1.0);
      mean[n] += e[n] / K;
    }
    if (!blocks && b < K - 1) continue;
    for (int k = 0; k < NXC; k++)
      for (int m = 0; m < NZC; m++) {
        const int n = k * NZC + m;
        const double z = -(NZC - m - 0.5) * DZ, u = u_of(z);
        const double gd = m > 0 ? (u - u_of(z - DZ)) / DZ : NAN;
        const double c1 = 0.05 + 0.9 * ((n * 7) % (NXC * NZC)) / (NXC * NZC - 1.0), c2 = 1 - c1, x = 1 - c2;
        const double noise = blocks ? e[n] : mean[n];
        const double wp2 = m > 0 ? DS * gd * ((A + B * x) * x + 0.05 * noise) : 0.0, wp1 = -c2 * wp2 / c1;
        if (blocks) fprintf(f, "%d,", b);
        fprintf(f, "%.6f,%.6f,%.15g,%.15g,%.15g,0,0.6,", 0.005 + 0.01 * k, z, c1, c2, u);
        if (m > 0)
          fprintf(f, "%.15g,%.15g,%.15g,%d,10,1,1\n", gd, wp1, wp2, 1);
        else
          fprintf(f, "nan,%.15g,%.15g,0,10,1,1\n", wp1, wp2);
      }
  }
  (void)nb;
  fclose(f);
}

static sf_analysis_table *read_t(const char *path) {
  sf_analysis_table *t = NULL;
  if (sf_analysis_table_read(path, &t) != SF_OK) {
    printf("  read: %s\n", sf_error_message());
    sf_error_clear();
  }
  return t;
}

static int boot(const char *path, unsigned long seed, int block, sf_analysis_boot *b) {
  sf_analysis_table *t = read_t(path);
  if (!t) return 0;
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  const sf_analysis_boot_opts bo = {NREP, seed, block, 0.9};
  const sf_analysis_table *tc = t;
  const sf_status st = sf_analysis_bootstrap(&tc, 1, &o, &bo, b);
  if (st != SF_OK) {
    printf("  bootstrap: %s\n", sf_error_message());
    sf_error_clear();
  }
  sf_analysis_table_destroy(&t);
  return st == SF_OK;
}

int main(void) {
  char dir[] = "/tmp/sf_boot_XXXXXX";
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "temporary directory");
  char pq[256], pl[256], pa[256];
  snprintf(pq, sizeof pq, "%s/quad.csv", dir);
  snprintf(pl, sizeof pl, "%s/lin.csv", dir);
  snprintf(pa, sizeof pa, "%s/avg.csv", dir);
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  double cs_true, phi_true;
  sf_analysis_flux_peak(0.29, -0.22, &cs_true, &phi_true);
  int cover[4] = {0}, n = 0, minblock = 1 << 30, maxblock = 0;
  double width_A = 0;
  for (int s = 0; s < 100; s++) {
    gsl_rng_set(r, 1000 + s);
    write_table(pq, 0.29, -0.22, 0.3, r, 1);
    write_table(pl, 0.25, 0.0, 0.3, r, 1);
    sf_analysis_boot bq, bl;
    if (!boot(pq, 77 + s, 0, &bq) || !boot(pl, 177 + s, 0, &bl)) break;
    cover[0] += bq.lo[0] <= 0.29 && 0.29 <= bq.hi[0];
    cover[1] += bq.lo[1] <= -0.22 && -0.22 <= bq.hi[1];
    cover[2] += bq.lo[4] <= cs_true && cs_true <= bq.hi[4];
    cover[3] += bl.lo[6] <= 0.25 && 0.25 <= bl.hi[6];
    width_A += (bq.hi[0] - bq.lo[0]) / 100;
    minblock = bq.block < minblock ? bq.block : minblock;
    maxblock = bq.block > maxblock ? bq.block : maxblock;
    n++;
  }
  SF_TEST_REQUIRE(n == 100, "100 bootstrap runs");
  const char *names[4] = {"A_l", "B_l", "c_s,peak", "S'"};
  for (int q = 0; q < 4; q++) {
    char name[128];
    snprintf(name, sizeof name, "90 %% intervals of %s cover the truth in 77..97 of 100 seeds", names[q]);
    sf_test(cover[q] >= 77 && cover[q] <= 97, name, "%d", cover[q]);
  }
  sf_test_note(
      "coverage A_l %d, B_l %d, c_s,peak %d, S' %d of 100; mean width of the A_l interval %.4f; block length "
      "%d..%d",
      cover[0], cover[1], cover[2], cover[3], width_A, minblock, maxblock);
  sf_test(minblock > 1, "the automatic block length sees the correlation (> 1 block)", "%d", minblock);

  /* reproducible, seed-dependent */
  sf_analysis_boot b1, b2, b3;
  SF_TEST_REQUIRE(boot(pq, 5, 0, &b1) && boot(pq, 5, 0, &b2) && boot(pq, 6, 0, &b3), "bootstraps");
  sf_test(!memcmp(b1.lo, b2.lo, sizeof b1.lo) && !memcmp(b1.hi, b2.hi, sizeof b1.hi), "same seed, same intervals",
          "differ");
  sf_test(b1.lo[0] != b3.lo[0], "another seed, other intervals", "equal");
  sf_test(b1.by_block == 1 && b1.units[0] == K, "block table: time blocks are the units", "%d %d", b1.by_block,
          b1.units[0]);
  SF_TEST_REQUIRE(boot(pq, 5, 4, &b3), "given block length");
  sf_test(b3.block == 4, "--block 4 is used as given", "%d", b3.block);

  /* the combination of all blocks is the per-bin mean (c and gammadot are the same in every block) */
  gsl_rng_set(r, 42);
  write_table(pq, 0.29, -0.22, 0.3, r, 1);
  gsl_rng_set(r, 42);
  write_table(pa, 0.29, -0.22, 0.3, r, 0);
  sf_analysis_table *tb = read_t(pq), *ta = read_t(pa), *all = NULL;
  SF_TEST_REQUIRE(tb && ta, "tables");
  SF_TEST_REQUIRE(sf_analysis_blocks_combine(tb, NULL, 0, &all) == SF_OK, "combine: %s", sf_error_message());
  double worst = 0, worstg = 0;
  int flow_same = all->n == ta->n;
  for (size_t i = 0; i < all->n && flow_same; i++) {
    worst = fmax(worst, fabs(all->v[SF_CGT_WP2][i] - ta->v[SF_CGT_WP2][i]));
    if (isfinite(ta->v[SF_CGT_GD][i])) worstg = fmax(worstg, fabs(all->v[SF_CGT_GD][i] / ta->v[SF_CGT_GD][i] - 1));
    flow_same &= all->v[SF_CGT_FLOWING][i] == ta->v[SF_CGT_FLOWING][i];
  }
  sf_test(flow_same && worst < 1e-15 && worstg < 1e-12, "all blocks combined = the time-averaged table",
          "wp2 %.3g m/s, gammadot %.3g, flowing same %d", worst, worstg, flow_same);
  sf_test(all->meta.frames == 10 * K, "combined frames = block_frames x blocks", "%ld", all->meta.frames);
  sf_analysis_table_destroy(&all);
  sf_analysis_table_destroy(&tb);
  sf_analysis_table_destroy(&ta);

  /* x columns of a time-averaged table */
  sf_analysis_boot bc;
  SF_TEST_REQUIRE(boot(pa, 9, 0, &bc), "x-column bootstrap");
  sf_test(bc.by_block == 0 && bc.units[0] == NXC, "time-averaged table: x columns are the units", "%d %d", bc.by_block,
          bc.units[0]);
  sf_test(bc.lo[0] <= bc.estimate[0] && bc.estimate[0] <= bc.hi[0] && bc.hi[0] > bc.lo[0],
          "x-column interval brackets the estimate", "[%g, %g] %g", bc.lo[0], bc.hi[0], bc.estimate[0]);

  /* fit.json gets the bootstrap object */
  char fj[300];
  snprintf(fj, sizeof fj, "%s/fit.json", dir);
  FILE *f = fopen(fj, "w");
  fputs("{\n  \"segflux_fit\": 1\n}\n", f);
  fclose(f);
  SF_TEST_REQUIRE(sf_analysis_boot_append(fj, &b1) == SF_OK, "append: %s", sf_error_message());
  f = fopen(fj, "r");
  char buf[8192];
  const size_t len = fread(buf, 1, sizeof buf - 1, f);
  buf[len] = 0;
  fclose(f);
  sf_test_str(buf, "\"bootstrap\": {\"replicates\": 100", "fit.json has the bootstrap object");
  sf_test_str(buf, "\"unit\": \"time_block\"", "and its unit");

  /* errors */
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  sf_analysis_table *t = read_t(pa);
  const sf_analysis_table *tc = t;
  sf_analysis_boot_opts bo = {5, 1, 0, 0.9};
  sf_error_clear();
  sf_test(sf_analysis_bootstrap(&tc, 1, &o, &bo, &bc) == SF_EINVAL, "fewer than 20 replicates refused", "%s",
          sf_error_message());
  sf_error_clear();
  sf_analysis_table_destroy(&t);
  gsl_rng_free(r);
  unlink(pq);
  unlink(pl);
  unlink(pa);
  unlink(fj);
  rmdir(dir);
  return sf_test_summary();
}

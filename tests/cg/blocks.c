/* Block tables of the coarse-graining (sf_cg_set_blocks, sf_cg_write_blocks_csv; `segflux cg
 * --block-frames M`), which `segflux fit --bootstrap` resamples in time (docs/analysis.md).
 *
 * Random frames (tests/cg/cg_synth.h's generator: 20000 spheres of two sizes with random
 * positions and velocities in a 10 x 12 bin grid, fixed surface) are averaged by one accumulator
 * with blocks of 2 frames. The combination of all blocks (sf_analysis_blocks_combine, the
 * bootstrap's recombination with every block once) must reproduce the whole average of cg.csv:
 * c_i, u, w, phi, w_p,i, n_i, samples to 1e-9 (relative to the largest value of the column; the
 * tables print 12 significant digits), gammadot to 1e-9 of max|u|/dz (a difference of printed
 * u), and the same flowing flags. With 7 frames the incomplete last block is left out (3 blocks,
 * 6 frames in the metadata). Requests after the first frame, and writing without a complete
 * block, are refused. */
#define _POSIX_C_SOURCE 200809L
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/analysis.h"
#include "cg_synth.h"

static double colmax(const sf_analysis_table *t, int k) {
  double m = 0;
  for (size_t r = 0; r < t->n; r++)
    if (isfinite(t->v[k][r])) m = fmax(m, fabs(t->v[k][r]));
  return m;
}

int main(void) {
  char dir[] = "/tmp/sf_cgblk_XXXXXX";
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "temporary directory");
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 99);
  pbuf b = {0};
  sf_cg_params p;
  shear_params(&p);
  sf_cg *cg = NULL;
  SF_TEST_REQUIRE(sf_cg_create(&cg, &p) == SF_OK, "create");
  SF_TEST_REQUIRE(sf_cg_set_blocks(cg, 2) == SF_OK, "set_blocks: %s", sf_error_message());
  char pa[300], pb[300];
  snprintf(pa, sizeof pa, "%s/cg.csv", dir);
  snprintf(pb, sizeof pb, "%s/cg_blocks.csv", dir);
  sf_error_clear();
  random_frame(&b, rng, 20000);
  sf_frame f = frame_of(&b, 0.0);
  SF_TEST_REQUIRE(sf_cg_add_frame(cg, &f) == SF_OK, "add_frame: %s", sf_error_message());
  sf_test(sf_cg_write_blocks_csv(cg, pb) == SF_EINVAL, "no complete block yet: refused", "%s", sf_error_message());
  sf_error_clear();
  sf_test(sf_cg_set_blocks(cg, 3) == SF_EINVAL, "blocks requested after the first frame: refused", "accepted");
  sf_error_clear();
  for (int t = 1; t < 7; t++) {
    if (t == 6) SF_TEST_REQUIRE(sf_cg_write_csv(cg, pa) == SF_OK, "write cg.csv after 6 frames");
    random_frame(&b, rng, 20000);
    f = frame_of(&b, 0.05 * t);
    SF_TEST_REQUIRE(sf_cg_add_frame(cg, &f) == SF_OK, "add_frame: %s", sf_error_message());
  }
  SF_TEST_REQUIRE(sf_cg_write_blocks_csv(cg, pb) == SF_OK, "write blocks: %s", sf_error_message());
  sf_analysis_table *ta = NULL, *tb = NULL, *all = NULL;
  SF_TEST_REQUIRE(sf_analysis_table_read(pa, &ta) == SF_OK, "read cg.csv: %s", sf_error_message());
  SF_TEST_REQUIRE(sf_analysis_table_read(pb, &tb) == SF_OK, "read cg_blocks.csv: %s", sf_error_message());
  sf_test(tb->n == 3 * ta->n && tb->meta.block_frames == 2 && tb->meta.frames == 6,
          "7 frames, blocks of 2: 3 complete blocks (6 frames)", "rows %zu of %zu, block_frames %g, frames %ld", tb->n,
          ta->n, tb->meta.block_frames, tb->meta.frames);
  SF_TEST_REQUIRE(sf_analysis_blocks_combine(tb, NULL, 0, &all) == SF_OK, "combine: %s", sf_error_message());
  SF_TEST_REQUIRE(all->n == ta->n, "combined rows");
  static const int cols[] = {SF_CGT_C1, SF_CGT_C2, SF_CGT_U,   SF_CGT_W,   SF_CGT_PHI, SF_CGT_U1, SF_CGT_U2,
                             SF_CGT_W1, SF_CGT_W2, SF_CGT_WP1, SF_CGT_WP2, SF_CGT_N1,  SF_CGT_N2, SF_CGT_SAMPLES};
  const double umax = colmax(ta, SF_CGT_U), dz = ta->meta.bin_dz;
  for (size_t q = 0; q < sizeof cols / sizeof cols[0]; q++) {
    const int k = cols[q];
    const double scale = fmax(colmax(ta, k), 1e-300);
    double worst = 0;
    int nan_ok = 1;
    for (size_t r = 0; r < ta->n; r++) {
      const double x = ta->v[k][r], y = all->v[k][r];
      if (isnan(x) || isnan(y))
        nan_ok &= isnan(x) && isnan(y);
      else
        worst = fmax(worst, fabs(x - y) / scale);
    }
    char name[128];
    snprintf(name, sizeof name, "all blocks combined = the whole average: %s", sf_analysis_table_cols[k]);
    sf_test(worst < 1e-9 && nan_ok, name, "worst %.3g of max %.3g, NaN pattern same %d", worst, scale, nan_ok);
  }
  double wg = 0;
  int fl = 1;
  for (size_t r = 0; r < ta->n; r++) {
    const double x = ta->v[SF_CGT_GD][r], y = all->v[SF_CGT_GD][r];
    if (isfinite(x) && isfinite(y)) wg = fmax(wg, fabs(x - y));
    fl &= ta->v[SF_CGT_FLOWING][r] == all->v[SF_CGT_FLOWING][r];
  }
  sf_test(wg < 1e-9 * umax / dz, "all blocks combined: gammadot", "%.3g 1/s", wg);
  sf_test(fl, "all blocks combined: the same flowing bins", "differ");
  sf_analysis_table_destroy(&all);
  sf_analysis_table_destroy(&ta);
  sf_analysis_table_destroy(&tb);
  sf_cg_destroy(&cg);
  pb_free(&b);
  gsl_rng_free(rng);
  unlink(pa);
  unlink(pb);
  rmdir(dir);
  return sf_test_summary();
}

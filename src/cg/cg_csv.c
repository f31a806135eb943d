/* Coarse-graining fields as CSV (docs/cg.md, "CSV schema"): `# key = value` metadata lines,
 * the header row, then one row per bin, x-column by x-column, each from the bottom up.
 * Undefined values (no particles of a species, no bin below) are written as `nan`. Written
 * to a temporary file and renamed (sf_afile), so a reader never sees half a file. This is
 * the format that `segflux fit` (the analysis) reads; change it only with a new version
 * number in the first line. Block tables (sf_cg_set_blocks): the same rows once per complete
 * block of frames, with a leading `block` column; each block's sums are the difference of the
 * cumulative time sums at its two boundaries, and sf_cg_bin_get on a view of the accumulator
 * holding those sums forms the block's fields exactly as the whole average's. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cg_internal.h"

/* %.12g, or nan for anything non-finite (never "-nan" or "inf" in the file). */
static void put(FILE *fp, double v, char sep) {
  if (isfinite(v)) fprintf(fp, "%.12g%c", v, sep);
  else fprintf(fp, "nan%c", sep);
}

static void meta(FILE *fp, const char *key, double v) {
  fprintf(fp, "# %s = ", key);
  put(fp, v, '\n');
}

/* Metadata lines (block_frames > 0: also '# block_frames') and the header row. */
static void write_head(FILE *fp, const sf_cg *cg, long block_frames, long blocks) {
  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  const int dens = info.mode == SF_CG_MODE_DENSITY;
  fprintf(fp, "# segflux-cg 1\n");
  fprintf(fp, "# mode = %s\n", dens ? "density" : "size");
  fprintf(fp, "# species1 = %s\n", dens ? "heavy" : "small");
  fprintf(fp, "# species2 = %s\n", dens ? "light" : "large");
  meta(fp, "d1", info.d[0]);
  meta(fp, "d2", info.d[1]);
  meta(fp, "rho1", info.rho[0]);
  meta(fp, "rho2", info.rho[1]);
  meta(fp, "d_s", info.d_s);
  meta(fp, "R", info.R);
  meta(fp, "R_D", info.R_D);
  meta(fp, "q", cg->par.q);
  meta(fp, "c_inlet", cg->par.c_inlet);
  meta(fp, "bin_dx", cg->g.dx);
  meta(fp, "bin_dz", cg->g.dz);
  meta(fp, "alpha_deg", info.alpha_deg);
  fprintf(fp, "# frames = %ld\n", block_frames > 0 ? block_frames * blocks : info.frames);
  if (block_frames > 0) fprintf(fp, "# block_frames = %ld\n# blocks = %ld\n", block_frames, blocks);
  fprintf(fp, "# units = SI (m, s, m/s, 1/s)\n");
  fprintf(fp, "%sx,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n", block_frames > 0 ? "block," : "");
}

/* One row per bin of cg's averages (block >= 0: with a leading block number). */
void sf_cg_write_rows(FILE *fp, const sf_cg *cg, long block) {
  for (int k = 0; k < cg->g.nx; k++)
    for (int m = 0; m < cg->g.nz; m++) {
      sf_cg_bin b;
      (void)sf_cg_bin_get(cg, k, m, &b); /* k, m in range: cannot fail */
      if (block >= 0) fprintf(fp, "%ld,", block);
      put(fp, b.x, ',');
      put(fp, b.z, ',');
      put(fp, b.c[0], ',');
      put(fp, b.c[1], ',');
      put(fp, b.u[0], ',');
      put(fp, b.u[1], ',');
      put(fp, b.w[0], ',');
      put(fp, b.w[1], ',');
      put(fp, b.umix, ',');
      put(fp, b.wmix, ',');
      put(fp, b.phi, ',');
      put(fp, b.gammadot, ',');
      put(fp, b.wp[0], ',');
      put(fp, b.wp[1], ',');
      fprintf(fp, "%d,%ld,", b.flowing, b.samples);
      put(fp, b.n[0], ',');
      put(fp, b.n[1], '\n');
    }
}

sf_status sf_cg_write_csv(const sf_cg *cg, const char *path) {
  if (!cg || !cg->have_grid || cg->frames == 0)
    return SF_ERROR(SF_EINVAL, "coarse-graining: no frame to write to '%s'", path);
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  write_head(af.fp, cg, 0, 0);
  sf_cg_write_rows(af.fp, cg, -1);
  return sf_afile_commit(&af);
}

sf_status sf_cg_write_blocks_csv(const sf_cg *cg, const char *path) {
  if (!cg || cg->block_frames <= 0)
    return SF_ERROR(SF_EINVAL, "coarse-graining: block averages were not requested (sf_cg_set_blocks)");
  if (!cg->have_grid || cg->nsnap < 2)
    return SF_ERROR(SF_EINVAL, "coarse-graining: no complete block of %ld frames to write to '%s' (%ld frames)",
                    cg->block_frames, path, cg->frames);
  const size_t nbins = (size_t)cg->g.nx * (size_t)cg->g.nz;
  sf_cg blk = *cg; /* a view whose sums are one block's: sf_cg_bin_get forms that block's fields */
  blk.tsum = malloc(nbins * SF_CG_NTIME * sizeof(double));
  blk.samples = malloc(nbins * sizeof(long));
  if (!blk.tsum || !blk.samples) {
    free(blk.tsum);
    free(blk.samples);
    return SF_ERROR(SF_ENOMEM, "out of memory (block averages)");
  }
  blk.frames = cg->block_frames;
  sf_afile af;
  sf_status st = sf_afile_open(&af, path, "w");
  if (st == SF_OK) {
    write_head(af.fp, cg, cg->block_frames, cg->nsnap - 1);
    for (long b = 0; b + 1 < cg->nsnap; b++) {
      const double *t0 = cg->snap_tsum + (size_t)b * nbins * SF_CG_NTIME, *t1 = t0 + nbins * SF_CG_NTIME;
      const long *s0 = cg->snap_samples + (size_t)b * nbins, *s1 = s0 + nbins;
      for (size_t n = 0; n < nbins * SF_CG_NTIME; n++) blk.tsum[n] = t1[n] - t0[n];
      for (size_t n = 0; n < nbins; n++) blk.samples[n] = s1[n] - s0[n];
      sf_cg_write_rows(af.fp, &blk, b);
    }
    st = sf_afile_commit(&af);
  }
  free(blk.tsum);
  free(blk.samples);
  return st;
}

sf_status sf_cg_set_blocks(sf_cg *cg, long block_frames) {
  if (!cg || block_frames < 0) return SF_ERROR(SF_EINVAL, "coarse-graining: block_frames must be >= 0");
  if (cg->frames > 0 || cg->have_grid)
    return SF_ERROR(SF_EINVAL, "coarse-graining: block averages must be requested before the first frame");
  cg->block_frames = block_frames;
  return SF_OK;
}

sf_status sf_cg_block_snapshot(sf_cg *cg) {
  const size_t nbins = (size_t)cg->g.nx * (size_t)cg->g.nz;
  if (cg->nsnap == 0) {
    /* the zero state before the first frame, then this one */
    size_t c1 = 0, c2 = 0;
    SF_CHECK(sf_grow((void **)&cg->snap_tsum, &c1, 8 * nbins * SF_CG_NTIME, sizeof(double)));
    SF_CHECK(sf_grow((void **)&cg->snap_samples, &c2, 8 * nbins, sizeof(long)));
    cg->snap_cap = (long)(c1 / (nbins * SF_CG_NTIME) < c2 / nbins ? c1 / (nbins * SF_CG_NTIME) : c2 / nbins);
    memset(cg->snap_tsum, 0, nbins * SF_CG_NTIME * sizeof(double));
    memset(cg->snap_samples, 0, nbins * sizeof(long));
    cg->nsnap = 1;
  }
  if (cg->nsnap == cg->snap_cap) {
    size_t c1 = (size_t)cg->snap_cap * nbins * SF_CG_NTIME, c2 = (size_t)cg->snap_cap * nbins;
    SF_CHECK(sf_grow((void **)&cg->snap_tsum, &c1, (size_t)(cg->snap_cap + 1) * nbins * SF_CG_NTIME, sizeof(double)));
    SF_CHECK(sf_grow((void **)&cg->snap_samples, &c2, (size_t)(cg->snap_cap + 1) * nbins, sizeof(long)));
    cg->snap_cap = (long)(c1 / (nbins * SF_CG_NTIME) < c2 / nbins ? c1 / (nbins * SF_CG_NTIME) : c2 / nbins);
  }
  memcpy(cg->snap_tsum + (size_t)cg->nsnap * nbins * SF_CG_NTIME, cg->tsum, nbins * SF_CG_NTIME * sizeof(double));
  memcpy(cg->snap_samples + (size_t)cg->nsnap * nbins, cg->samples, nbins * sizeof(long));
  cg->nsnap++;
  return SF_OK;
}

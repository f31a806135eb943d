/* Coarse-graining fields as CSV (docs/cg.md, "CSV schema"): `# key = value` metadata lines,
 * the header row, then one row per bin, x-column by x-column, each from the bottom up.
 * Undefined values (no particles of a species, no bin below) are written as `nan`. Written
 * to a temporary file and renamed (sf_afile), so a reader never sees half a file. This is
 * the format that `segflux fit` (the analysis) reads; change it only with a new version
 * number in the first line. */
#include <math.h>
#include <stdio.h>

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

sf_status sf_cg_write_csv(const sf_cg *cg, const char *path) {
  if (!cg || !cg->have_grid || cg->frames == 0)
    return SF_ERROR(SF_EINVAL, "coarse-graining: no frame to write to '%s'", path);
  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *fp = af.fp;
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
  fprintf(fp, "# frames = %ld\n", info.frames);
  fprintf(fp, "# units = SI (m, s, m/s, 1/s)\n");
  fprintf(fp, "x,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n");
  for (int k = 0; k < cg->g.nx; k++)
    for (int m = 0; m < cg->g.nz; m++) {
      sf_cg_bin b;
      (void)sf_cg_bin_get(cg, k, m, &b); /* k, m in range: cannot fail */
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
  return sf_afile_commit(&af);
}

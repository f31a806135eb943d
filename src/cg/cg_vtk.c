/* Coarse-graining fields as a legacy VTK STRUCTURED_GRID for ParaView: one hexahedral cell
 * per bin, (nx + 1) x 2 x (nz + 1) points. The bins move with the surface, so the grid is
 * drawn where they were on average: rotated by the mean angle alpha about the mean surface
 * height z0 above x = 0 (lab coordinates x = xi cos(alpha) + zeta sin(alpha),
 * z = z0 - xi sin(alpha) + zeta cos(alpha)), spanning y0..y1. Cell data: every CSV column
 * (same names; flowing and samples as int) and the mixture velocity rotated back into the lab
 * frame as the vector "velocity". The file is BINARY (big-endian, as the legacy format
 * requires) so that NaN of empty bins survives; ParaView's legacy reader opens it (tested
 * with pvpython when available). Written atomically (sf_afile). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "cg_internal.h"

static void put_be64(FILE *fp, double v) {
  uint64_t u;
  memcpy(&u, &v, sizeof u);
  unsigned char b[8];
  for (int i = 0; i < 8; i++) b[i] = (unsigned char)(u >> (56 - 8 * i));
  fwrite(b, 1, 8, fp);
}

static void put_be32(FILE *fp, int32_t v) {
  const uint32_t u = (uint32_t)v;
  unsigned char b[4] = {(unsigned char)(u >> 24), (unsigned char)(u >> 16), (unsigned char)(u >> 8), (unsigned char)u};
  fwrite(b, 1, 4, fp);
}

enum { F_C1, F_C2, F_U1, F_U2, F_W1, F_W2, F_U, F_W, F_PHI, F_GD, F_WP1, F_WP2, F_N1, F_N2, NF };
static const char *const fnames[NF] = {"c1", "c2", "u1", "u2", "w1", "w2", "u", "w", "phi", "gammadot", "wp1", "wp2", "n1", "n2"};

static double field(const sf_cg_bin *b, int f) {
  switch (f) {
    case F_C1: return b->c[0];
    case F_C2: return b->c[1];
    case F_U1: return b->u[0];
    case F_U2: return b->u[1];
    case F_W1: return b->w[0];
    case F_W2: return b->w[1];
    case F_U: return b->umix;
    case F_W: return b->wmix;
    case F_PHI: return b->phi;
    case F_GD: return b->gammadot;
    case F_WP1: return b->wp[0];
    case F_WP2: return b->wp[1];
    case F_N1: return b->n[0];
    default: return b->n[1];
  }
}

sf_status sf_cg_write_vtk(const sf_cg *cg, const char *path) {
  if (!cg || !cg->have_grid || cg->frames == 0)
    return SF_ERROR(SF_EINVAL, "coarse-graining: no frame to write to '%s'", path);
  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  const sf_cg_grid *g = &cg->g;
  const double al = info.alpha_deg * SF_CG_PI / 180.0, ca = cos(al), sa = sin(al), z0 = info.z0_mean;
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "wb"));
  FILE *fp = af.fp;
  const long ncell = (long)g->nx * g->nz, npt = (long)(g->nx + 1) * 2 * (g->nz + 1);
  fprintf(fp, "# vtk DataFile Version 3.0\n");
  fprintf(fp, "segflux cg: %ld frames, alpha %.6g deg, bins %.6g x %.6g m (surface frame)\n", info.frames,
          info.alpha_deg, g->dx, g->dz);
  fprintf(fp, "BINARY\nDATASET STRUCTURED_GRID\nDIMENSIONS %d 2 %d\nPOINTS %ld double\n", g->nx + 1, g->nz + 1, npt);
  for (int m = 0; m <= g->nz; m++)
    for (int j = 0; j < 2; j++)
      for (int k = 0; k <= g->nx; k++) {
        const double xi = g->xi0 + k * g->dx, ze = g->zeta0 + m * g->dz;
        put_be64(fp, xi * ca + ze * sa);
        put_be64(fp, j ? g->y1 : g->y0);
        put_be64(fp, z0 - xi * sa + ze * ca);
      }
  fprintf(fp, "\nCELL_DATA %ld\n", ncell);
  for (int f = 0; f < NF; f++) {
    fprintf(fp, "SCALARS %s double 1\nLOOKUP_TABLE default\n", fnames[f]);
    for (int m = 0; m < g->nz; m++)
      for (int k = 0; k < g->nx; k++) {
        sf_cg_bin b;
        (void)sf_cg_bin_get(cg, k, m, &b); /* k, m in range: cannot fail */
        put_be64(fp, field(&b, f));
      }
    fprintf(fp, "\n");
  }
  for (int f = 0; f < 2; f++) {
    fprintf(fp, "SCALARS %s int 1\nLOOKUP_TABLE default\n", f ? "samples" : "flowing");
    for (int m = 0; m < g->nz; m++)
      for (int k = 0; k < g->nx; k++) {
        sf_cg_bin b;
        (void)sf_cg_bin_get(cg, k, m, &b); /* k, m in range: cannot fail */
        put_be32(fp, f ? (int32_t)(b.samples > INT32_MAX ? INT32_MAX : b.samples) : b.flowing);
      }
    fprintf(fp, "\n");
  }
  fprintf(fp, "VECTORS velocity double\n");
  for (int m = 0; m < g->nz; m++)
    for (int k = 0; k < g->nx; k++) {
      sf_cg_bin b;
      (void)sf_cg_bin_get(cg, k, m, &b); /* k, m in range: cannot fail */
      put_be64(fp, b.umix * ca + b.wmix * sa);
      put_be64(fp, 0.0);
      put_be64(fp, -b.umix * sa + b.wmix * ca);
    }
  fprintf(fp, "\n");
  return sf_afile_commit(&af);
}

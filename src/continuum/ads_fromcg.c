/* Kinematics of the continuum model measured from a coarse-graining CSV of a DEM run
 * (`segflux continuum CONFIG --from CG.csv`, and `kinematics = measured`), so that the model
 * uses the flow of the run it is compared with (docs/continuum.md §7).
 *
 * Reading. The table is read by the analysis' reader (sf_analysis_table_read, the one reader
 * of the segflux-cg 1 format: version line, metadata types and ranges, flowing 0/1,
 * concentrations in [0, 1], ...; issue 13 item 9), plus what the continuum needs: the columns
 * x, z, c1, flowing, positive bin_dx and bin_dz, and finite x, z, c1 in every flowing bin.
 *
 * Layer (sf_ads_from_cg): q, alpha and c_inlet from its metadata when given; per x-column the
 * flowing-layer depth (bottom of the lowest flowing bin); L = the extent of the columns that
 * flow (the layer runs from the feed to the end wall); delta = the mean depth over the middle
 * 60 % of L (the ends are thinner: the feed impact and the end wall). The DEM deposition
 * profile is c1 in the lowest flowing bin of each column, at x measured from the start of the
 * flowing layer (x0, the left edge of the first flowing column).
 *
 * Measured kinematics (sf_ads_kin_measured): u and gammadot of every bin with finite values,
 * in solver coordinates (x - x0, z), interpolated linearly: along z within a column between
 * bin values (constant beyond the outermost ones), then along x between the two neighbouring
 * columns (constant beyond the first and last). gammadot of the CG is a backward difference
 * between a bin and the one below (docs/cg.md), second-order accurate at the face between them,
 * so its value is placed at z_m - bin_dz/2, not at the bin centre. Mass consistency: at each
 * x-face of the solver the volume flux sum_j u(x_i, z_j) dz is rescaled to q (1 - x_i/L) (the
 * exponential model's flux, and the steady heap's: material deposits at v_r = q/L), and the
 * same factor scales gammadot of the columns next to it (their mean); w is not interpolated but
 * follows from continuity cell by cell, from w = 0 at the surface down, so the discrete field is
 * divergence-free and leaves through z = -delta at exactly -v_r (the measured w, small and noisy
 * in the frame that rises with the surface, is reported for comparison only). Negative gammadot
 * (near the surface, a noisy difference) is set to 0. An x-face with no measured downstream
 * flow falls back to the exponential profile (counted). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/continuum.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Flowing columns of a table: x centre, bottom bin centre, its c1. */
typedef struct cg_cols {
  size_t n;
  double *x, *zmin, *c;
  double x0, L, delta;
} cg_cols;

static void cols_free(cg_cols *c) {
  free(c->x);
  free(c->zmin);
  free(c->c);
  memset(c, 0, sizeof *c);
}

static sf_status read_table(const char *path, sf_analysis_table **t) {
  SF_CHECK(sf_analysis_table_read(path, t));
  const sf_analysis_table *tb = *t;
  static const int need[] = {SF_CGT_X, SF_CGT_Z, SF_CGT_C1, SF_CGT_FLOWING};
  sf_status st = SF_OK;
  for (size_t k = 0; k < sizeof need / sizeof need[0] && st == SF_OK; k++)
    if (tb->col[need[k]] < 0)
      st = SF_ERROR(SF_EFORMAT, "%s:%ld: not a segflux CG file for the continuum (needs columns x, z, c1, flowing)",
                    path, tb->head_line);
  if (st == SF_OK) st = sf_analysis_table_norows(tb);
  if (st == SF_OK && (!(tb->meta.bin_dx > 0) || !(tb->meta.bin_dz > 0)))
    st = SF_ERROR(SF_EFORMAT, "%s: metadata bin_dx and bin_dz (> 0) are required to measure the kinematics", path);
  if (st == SF_OK && tb->col[SF_CGT_BLOCK] >= 0)
    st = SF_ERROR(SF_EFORMAT, "%s: a block table (column block): give the time-averaged cg.csv", path);
  for (size_t r = 0; r < tb->n && st == SF_OK; r++)
    if (tb->v[SF_CGT_FLOWING][r] == 1.0 &&
        (!isfinite(tb->v[SF_CGT_X][r]) || !isfinite(tb->v[SF_CGT_Z][r]) || !isfinite(tb->v[SF_CGT_C1][r])))
      st = SF_ERROR(SF_EFORMAT, "%s:%ld: non-finite x, z or c1 in a flowing bin", path, tb->line[r]);
  if (st != SF_OK) sf_analysis_table_destroy(t);
  return st;
}

static sf_status find_cols(const sf_analysis_table *t, cg_cols *c) {
  memset(c, 0, sizeof *c);
  size_t cap = 0;
  const double *X = t->v[SF_CGT_X], *Z = t->v[SF_CGT_Z], *C = t->v[SF_CGT_C1], *F = t->v[SF_CGT_FLOWING];
  for (size_t r = 0; r < t->n; r++) {
    if (F[r] != 1.0) continue;
    if (c->n == 0 || c->x[c->n - 1] != X[r]) {
      if (c->n == cap) {
        size_t c1 = cap, c2 = cap, c3 = cap;
        if (sf_grow((void **)&c->x, &c1, c->n + 1, sizeof(double)) != SF_OK ||
            sf_grow((void **)&c->zmin, &c2, c->n + 1, sizeof(double)) != SF_OK ||
            sf_grow((void **)&c->c, &c3, c->n + 1, sizeof(double)) != SF_OK) {
          cols_free(c);
          return SF_ERROR(SF_ENOMEM, "out of memory");
        }
        cap = c1;
      }
      c->x[c->n] = X[r];
      c->zmin[c->n] = Z[r];
      c->c[c->n++] = C[r];
    } else if (Z[r] < c->zmin[c->n - 1]) {
      c->zmin[c->n - 1] = Z[r];
      c->c[c->n - 1] = C[r];
    }
  }
  const double bdx = t->meta.bin_dx, bdz = t->meta.bin_dz;
  if (c->n < 3) {
    cols_free(c);
    return SF_ERROR(SF_EFORMAT, "%s: fewer than 3 flowing columns: cannot measure the kinematics", t->meta.path);
  }
  c->x0 = c->x[0] - 0.5 * bdx;
  c->L = c->x[c->n - 1] + 0.5 * bdx - c->x0;
  double sum = 0.0;
  int n = 0;
  for (size_t k = 0; k < c->n; k++)
    if (c->x[k] >= c->x0 + 0.2 * c->L && c->x[k] <= c->x0 + 0.8 * c->L) {
      sum += -(c->zmin[k] - 0.5 * bdz);
      n++;
    }
  if (n == 0)
    for (size_t k = 0; k < c->n; k++, n++) sum += -(c->zmin[k] - 0.5 * bdz);
  c->delta = sum / n;
  if (!(c->delta > 0)) {
    cols_free(c);
    return SF_ERROR(SF_EFORMAT, "%s: the flowing layer has no depth below the surface (delta = %g m)", t->meta.path,
                    c->delta);
  }
  return SF_OK;
}

sf_status sf_ads_from_cg(const char *path, sf_ads_params *p, sf_ads_profile *dep) {
  sf_analysis_table *t = NULL;
  SF_CHECK(read_table(path, &t));
  cg_cols c;
  sf_status st = find_cols(t, &c);
  if (st == SF_OK) {
    p->L = c.L;
    p->delta = c.delta;
    const sf_analysis_file *m = &t->meta;
    if (isfinite(m->q) && m->q > 0) p->q = m->q;
    if (isfinite(m->alpha_deg) && m->alpha_deg >= 0) p->alpha = m->alpha_deg * M_PI / 180.0;
    if (isfinite(m->c_inlet)) p->c_inlet = m->c_inlet;
  }
  if (st == SF_OK && dep) {
    memset(dep, 0, sizeof *dep);
    dep->x = malloc(c.n * sizeof(double));
    dep->c = malloc(c.n * sizeof(double));
    if (!dep->x || !dep->c) {
      free(dep->x);
      free(dep->c);
      memset(dep, 0, sizeof *dep);
      st = SF_ERROR(SF_ENOMEM, "out of memory");
    } else {
      for (size_t k = 0; k < c.n; k++) {
        dep->x[k] = c.x[k] - c.x0;
        dep->c[k] = c.c[k];
      }
      dep->n = (int)c.n;
      snprintf(dep->path, sizeof dep->path, "%s", path);
    }
  }
  cols_free(&c);
  sf_analysis_table_destroy(&t);
  return st;
}

/* ---- measured kinematics ---- */

/* Columns of (z, value) samples of one field, x in solver coordinates. */
typedef struct field_cols {
  size_t n;
  double *x;     /* column centres */
  size_t *start; /* first sample of column k in z[], v[] */
  size_t *len;
  double *z, *v; /* samples, z ascending within a column */
} field_cols;

static void fcols_free(field_cols *f) {
  free(f->x);
  free(f->start);
  free(f->len);
  free(f->z);
  free(f->v);
  memset(f, 0, sizeof *f);
}

/* Samples of column k (finite values of t->v[k] at z + zoff) grouped by x. */
static sf_status fcols_build(const sf_analysis_table *t, int k, double x0, double zoff, field_cols *f) {
  memset(f, 0, sizeof *f);
  const size_t n = t->n;
  f->x = malloc(n * sizeof *f->x);
  f->start = malloc(n * sizeof *f->start);
  f->len = malloc(n * sizeof *f->len);
  f->z = malloc(n * sizeof *f->z);
  f->v = malloc(n * sizeof *f->v);
  if (!f->x || !f->start || !f->len || !f->z || !f->v) {
    fcols_free(f);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  const double *X = t->v[SF_CGT_X], *Z = t->v[SF_CGT_Z], *V = t->v[k];
  size_t m = 0;
  for (size_t r = 0; r < n; r++) {
    if (!isfinite(V[r]) || !isfinite(X[r]) || !isfinite(Z[r])) continue;
    const double x = X[r] - x0;
    if (f->n == 0 || f->x[f->n - 1] != x) {
      f->x[f->n] = x;
      f->start[f->n] = m;
      f->len[f->n++] = 0;
    }
    if (f->len[f->n - 1] > 0 && !(Z[r] + zoff > f->z[m - 1])) {
      fcols_free(f);
      return SF_ERROR(SF_EFORMAT, "%s:%ld: bins of a column must be listed from the bottom up (as segflux cg writes)",
                      t->meta.path, t->line[r]);
    }
    f->z[m] = Z[r] + zoff;
    f->v[m++] = V[r];
    f->len[f->n - 1]++;
  }
  if (f->n < 2) {
    fcols_free(f);
    return SF_ERROR(SF_EFORMAT, "%s: fewer than 2 columns with a finite %s", t->meta.path, sf_analysis_table_cols[k]);
  }
  return SF_OK;
}

static double col_at(const field_cols *f, size_t k, double z) {
  const double *Z = f->z + f->start[k], *V = f->v + f->start[k];
  const size_t n = f->len[k];
  if (z <= Z[0]) return V[0];
  if (z >= Z[n - 1]) return V[n - 1];
  size_t j = 1;
  while (Z[j] < z) j++;
  const double s = (z - Z[j - 1]) / (Z[j] - Z[j - 1]);
  return V[j - 1] + s * (V[j] - V[j - 1]);
}

static double field_at(const field_cols *f, double x, double z) {
  if (x <= f->x[0]) return col_at(f, 0, z);
  if (x >= f->x[f->n - 1]) return col_at(f, f->n - 1, z);
  size_t k = 1;
  while (f->x[k] < x) k++;
  const double s = (x - f->x[k - 1]) / (f->x[k] - f->x[k - 1]);
  return (1 - s) * col_at(f, k - 1, z) + s * col_at(f, k, z);
}

sf_status sf_ads_kin_measured(const sf_ads_params *p, double *Qx, double *wq, double *gzc, sf_ads_kin_info *info) {
  memset(info, 0, sizeof *info);
  sf_analysis_table *t = NULL;
  SF_CHECK(read_table(p->kin_cg, &t));
  sf_status st = SF_OK;
  if (t->col[SF_CGT_U] < 0 || t->col[SF_CGT_GD] < 0)
    st = SF_ERROR(SF_EFORMAT, "%s: measured kinematics need the columns u and gammadot", p->kin_cg);
  cg_cols c = {0};
  field_cols fu = {0}, fg = {0};
  if (st == SF_OK) st = find_cols(t, &c);
  if (st == SF_OK) st = fcols_build(t, SF_CGT_U, c.x0, 0.0, &fu);
  if (st == SF_OK) st = fcols_build(t, SF_CGT_GD, c.x0, -0.5 * t->meta.bin_dz, &fg);
  const int nx = p->nx, nz = p->nz;
  const double dx = p->L / nx, dz = p->delta / nz, om = -expm1(-p->k);
  double *scale = st == SF_OK ? malloc((size_t)(nx + 1) * sizeof *scale) : NULL;
  if (st == SF_OK && !scale) st = SF_ERROR(SF_ENOMEM, "out of memory");
  for (int i = 0; i <= nx && st == SF_OK; i++) {
    const double x = i * dx, target = p->q * (double)(nx - i) / nx;
    double sum = 0.0;
    for (int j = 0; j < nz; j++) {
      const double u = fmax(field_at(&fu, x, -p->delta + (j + 0.5) * dz), 0.0);
      Qx[(size_t)i * nz + j] = u * dz;
      sum += u * dz;
    }
    scale[i] = sum > 1e-9 * p->q ? target / sum : NAN;
    if (i < nx && !(sum > 1e-9 * p->q)) {
      info->fallback_faces++; /* the exponential profile at this face */
      for (int j = 0; j < nz; j++)
        Qx[(size_t)i * nz + j] =
            target * (exp(-p->k * (double)(nz - j - 1) / nz) - exp(-p->k * (double)(nz - j) / nz)) / om;
      continue;
    }
    for (int j = 0; j < nz; j++) Qx[(size_t)i * nz + j] *= i < nx ? scale[i] : 0.0;
    if (i < nx) {
      info->scale_min = i == 0 ? scale[i] : fmin(info->scale_min, scale[i]);
      info->scale_max = i == 0 ? scale[i] : fmax(info->scale_max, scale[i]);
    }
  }
  for (int i = 0; i < nx && st == SF_OK; i++) {
    /* continuity, top down: w = 0 at the surface */
    double *wc = wq + (size_t)i * (nz + 1);
    wc[nz] = 0.0;
    for (int j = nz - 1; j >= 0; j--) wc[j] = wc[j + 1] - (Qx[(size_t)i * nz + j] - Qx[(size_t)(i + 1) * nz + j]);
    const double s0 = isfinite(scale[i]) ? scale[i] : 1.0;
    const double s1 = i + 1 < nx && isfinite(scale[i + 1]) ? scale[i + 1] : s0;
    const double xc = (i + 0.5) * dx;
    for (int f = 0; f <= nz; f++) {
      const double g = field_at(&fg, xc, -p->delta + f * dz);
      gzc[(size_t)i * (nz + 1) + f] = fmax(g, 0.0) * 0.5 * (s0 + s1);
    }
  }
  info->x0 = c.x0;
  free(scale);
  fcols_free(&fu);
  fcols_free(&fg);
  cols_free(&c);
  sf_analysis_table_destroy(&t);
  return st;
}

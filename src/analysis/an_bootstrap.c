/* Block-bootstrap confidence intervals of the fitted coefficients (`segflux fit --bootstrap N`):
 * A_l, B_l, A_s, B_s, c_s,peak, Phi_max (quadratic fits) and S' (linear fit), docs/analysis.md
 * "Bootstrap".
 *
 * Resampling units. A CG table's bins are not independent: neighbouring bins share particles
 * and flow structures, and successive frames are correlated in time. Two kinds of unit:
 *   - time blocks: a block table (a `block` column; one copy of the bins per block of
 *     `block_frames` consecutive CG frames) is resampled over its blocks, and the resampled
 *     average is formed from the chosen blocks exactly as the CG forms the average over frames
 *     (sf_analysis_blocks_combine; docs/cg.md "Fields"): c_i, u, w and phi weighted by the bin's
 *     particle volume of each block (phi_b), u_i, w_i and w_p,i by the species volume (phi_b
 *     c_i,b), gammadot the backward difference of the combined u, flowing u > 0.1 u_s with
 *     gammadot defined;
 *   - x columns: a time-averaged table (no `block` column, the only kind the CG wrote before
 *     block tables) is resampled over its columns of bins along the heap (all bins of one x
 *     together), the spatial analogue.
 * Each input table is resampled on its own (stratified: each c_inlet keeps its units), with the
 * circular block bootstrap (Politis & Romano 1992): ceil(K / l) blocks of l consecutive units,
 * starting anywhere, wrapping around, cut to K units. Every replicate is fitted as the data
 * (same options); the percentile interval [q_(1-level)/2, q_(1+level)/2] of the replicates and
 * their standard deviation are reported.
 *
 * Block length. Unless given, l is the circular-bootstrap optimum of Politis & White (2004, with
 * the correction of Patton, Politis & White 2009), b = (2 G^2 / D)^(1/3) K^(1/3), D = (4/3) g^2,
 * evaluated for an AR(1) series: with rho the lag-1 autocorrelation of the unit series,
 * G / g = 2 rho / (1 - rho^2), so b = round((1.5 (2 rho / (1 - rho^2))^2)^(1/3) K^(1/3)); that
 * length is MSE-optimal for the variance but biased low by O(1/l) (for rho = 0.3, K = 48 it keeps
 * 79 % of the long-run variance and 90 % intervals cover about 86 %), so l is at least two
 * integrated autocorrelation times, 2 (1 + rho)/(1 - rho) (88 % of the variance for rho = 0.3),
 * and at most K / 3. The unit series is the mean residual of the rising species' quadratic
 * fit over the unit's points (the noise the fit sees), for each table; l is the largest over
 * the tables. Random numbers: GSL's mt19937 seeded with --seed, drawn in a fixed order, so a
 * seed gives the same intervals on every machine. */
#define _POSIX_C_SOURCE 200809L
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"
#include "segflux/analysis.h"

const char *const sf_analysis_boot_names[SF_BOOT_NQ] = {"A_l", "B_l", "A_s", "B_s", "cs_peak", "phi_max", "S_prime"};

/* Rows of block b of t (blocks are contiguous runs of one block number, in the file's order). */
typedef struct unit_index {
  size_t nu;     /* units */
  size_t *start; /* first row of unit k */
  size_t *len;   /* rows of unit k */
} unit_index;

static void units_free(unit_index *u) {
  free(u->start);
  free(u->len);
  memset(u, 0, sizeof *u);
}

/* Units: runs of equal `block` (time blocks) or of equal x (columns). */
static sf_status units_find(const sf_analysis_table *t, int by_block, unit_index *u) {
  memset(u, 0, sizeof *u);
  const double *key = t->v[by_block ? SF_CGT_BLOCK : SF_CGT_X];
  if (!key) return SF_ERROR(SF_EFORMAT, "%s: the bootstrap over x columns needs the column x", t->meta.path);
  u->start = malloc(t->n * sizeof *u->start);
  u->len = malloc(t->n * sizeof *u->len);
  if (!u->start || !u->len) {
    units_free(u);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  for (size_t r = 0; r < t->n; r++) {
    if (r == 0 || key[r] != key[r - 1]) {
      for (size_t k = 0; k < u->nu; k++)
        if (key[u->start[k]] == key[r]) {
          units_free(u);
          return SF_ERROR(SF_EFORMAT, "%s:%ld: %s %g appears again after other %ss (rows of one %s must be together)",
                          t->meta.path, t->line[r], by_block ? "block" : "x", key[r], by_block ? "block" : "column",
                          by_block ? "block" : "column");
        }
      u->start[u->nu] = r;
      u->len[u->nu++] = 0;
    }
    u->len[u->nu - 1]++;
  }
  return SF_OK;
}

static sf_status table_alloc(const sf_analysis_table *like, size_t n, sf_analysis_table **out) {
  sf_analysis_table *t = calloc(1, sizeof *t);
  if (!t) return SF_ERROR(SF_ENOMEM, "out of memory");
  t->meta = like->meta;
  t->seen = like->seen;
  memcpy(t->col, like->col, sizeof t->col);
  t->nhead = like->nhead;
  t->n = t->cap = n;
  t->head_line = like->head_line;
  t->last_line = like->last_line;
  int ok = (t->line = calloc(n ? n : 1, sizeof *t->line)) != NULL;
  for (int k = 0; k < SF_CGT_NCOL && ok; k++)
    if (like->v[k]) ok = (t->v[k] = calloc(n ? n : 1, sizeof(double))) != NULL;
  if (!ok) {
    sf_analysis_table_destroy(&t);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  *out = t;
  return SF_OK;
}

static double nz0(double v) {
  return isfinite(v) ? v : 0.0;
}

/* Fields of one combined bin r of out from the weighted sums (see the file comment). */
static void combine_bin(sf_analysis_table *o, size_t r, const double *s) {
  /* s: 0 V, 1 V1, 2 V2, 3 V u, 4 V w, 5 V1 u1, 6 V2 u2, 7 V1 w1, 8 V2 w2, 9 V1 wp1, 10 V2 wp2,
   *    11 samples, 12 n1, 13 n2, 14 weight (blocks) */
  const double V = s[0];
  double *const *v = o->v;
#define SET(k, val) \
  if (v[k]) v[k][r] = (val)
  SET(SF_CGT_C1, V > 0 ? s[1] / V : NAN);
  SET(SF_CGT_C2, V > 0 ? s[2] / V : NAN);
  SET(SF_CGT_U, V > 0 ? s[3] / V : NAN);
  SET(SF_CGT_W, V > 0 ? s[4] / V : NAN);
  SET(SF_CGT_U1, s[1] > 0 ? s[5] / s[1] : NAN);
  SET(SF_CGT_U2, s[2] > 0 ? s[6] / s[2] : NAN);
  SET(SF_CGT_W1, s[1] > 0 ? s[7] / s[1] : NAN);
  SET(SF_CGT_W2, s[2] > 0 ? s[8] / s[2] : NAN);
  SET(SF_CGT_WP1, s[1] > 0 ? s[9] / s[1] : NAN);
  SET(SF_CGT_WP2, s[2] > 0 ? s[10] / s[2] : NAN);
  SET(SF_CGT_PHI, s[14] > 0 ? V / s[14] : NAN);
  SET(SF_CGT_SAMPLES, s[11]);
  SET(SF_CGT_N1, s[14] > 0 ? s[12] / s[14] : NAN);
  SET(SF_CGT_N2, s[14] > 0 ? s[13] / s[14] : NAN);
#undef SET
}

/* gammadot and flowing of the combined table, column by column (rows from the bottom up). */
static void combine_shear(sf_analysis_table *o, const unit_index *cols, double dz) {
  const double *u = o->v[SF_CGT_U], *z = o->v[SF_CGT_Z];
  for (size_t k = 0; k < cols->nu; k++) {
    const size_t r0 = cols->start[k], n = cols->len[k];
    double us = NAN;
    for (size_t j = 0; j < n; j++)
      if (z[r0 + j] < 0 && z[r0 + j] >= -dz) us = u[r0 + j]; /* the bin just below the surface */
    for (size_t j = 0; j < n; j++) {
      const size_t r = r0 + j;
      double gd = NAN;
      if (j > 0 && isfinite(u[r]) && isfinite(u[r - 1])) gd = (u[r] - u[r - 1]) / dz;
      if (o->v[SF_CGT_GD]) o->v[SF_CGT_GD][r] = gd;
      const int fl = isfinite(u[r]) && isfinite(us) && us > 0 && u[r] > 0.1 * us && isfinite(gd);
      if (o->v[SF_CGT_FLOWING]) o->v[SF_CGT_FLOWING][r] = fl;
    }
  }
}

sf_status sf_analysis_blocks_combine(const sf_analysis_table *t, const int *sel, int nsel, sf_analysis_table **out) {
  *out = NULL;
  if (t->col[SF_CGT_BLOCK] < 0) return SF_ERROR(SF_EINVAL, "%s: not a block table (no column block)", t->meta.path);
  static const int need[] = {SF_CGT_X, SF_CGT_Z, SF_CGT_C1, SF_CGT_C2, SF_CGT_U, SF_CGT_W, SF_CGT_PHI};
  for (size_t k = 0; k < sizeof need / sizeof need[0]; k++)
    if (t->col[need[k]] < 0)
      return SF_ERROR(SF_EFORMAT, "%s: a block table needs the column %s", t->meta.path,
                      sf_analysis_table_cols[need[k]]);
  if (!(t->meta.bin_dz > 0)) return SF_ERROR(SF_EFORMAT, "%s: a block table needs '# bin_dz'", t->meta.path);
  unit_index bl;
  SF_CHECK(units_find(t, 1, &bl));
  const size_t nb = bl.len[0];
  sf_status st = SF_OK;
  for (size_t k = 1; k < bl.nu && st == SF_OK; k++)
    for (size_t j = 0; j < nb && st == SF_OK; j++) {
      const size_t a = bl.start[0] + j, b = bl.start[k] + j;
      if (bl.len[k] != nb || t->v[SF_CGT_X][a] != t->v[SF_CGT_X][b] || t->v[SF_CGT_Z][a] != t->v[SF_CGT_Z][b])
        st = SF_ERROR(SF_EFORMAT, "%s:%ld: block %g does not list the bins of block %g (same x, z, in the same order)",
                      t->meta.path, t->line[bl.start[k]], t->v[SF_CGT_BLOCK][bl.start[k]],
                      t->v[SF_CGT_BLOCK][bl.start[0]]);
    }
  sf_analysis_table *o = NULL;
  if (st == SF_OK) st = table_alloc(t, nb, &o);
  if (st == SF_OK) {
    o->col[SF_CGT_BLOCK] = -1;
    free(o->v[SF_CGT_BLOCK]);
    o->v[SF_CGT_BLOCK] = NULL;
    const int nuse = sel ? nsel : (int)bl.nu;
    for (size_t j = 0; j < nb; j++) {
      double s[15] = {0};
      for (int q = 0; q < nuse; q++) {
        const size_t r = bl.start[sel ? (size_t)sel[q] : (size_t)q] + j;
        const double V = nz0(t->v[SF_CGT_PHI][r]), c1 = nz0(t->v[SF_CGT_C1][r]), c2 = nz0(t->v[SF_CGT_C2][r]);
        const double V1 = V * c1, V2 = V * c2;
        const double *const *v = (const double *const *)t->v;
        s[0] += V, s[1] += V1, s[2] += V2;
        s[3] += V * nz0(v[SF_CGT_U][r]), s[4] += V * nz0(v[SF_CGT_W][r]);
        if (v[SF_CGT_U1]) s[5] += V1 * nz0(v[SF_CGT_U1][r]), s[6] += V2 * nz0(v[SF_CGT_U2][r]);
        if (v[SF_CGT_W1]) s[7] += V1 * nz0(v[SF_CGT_W1][r]), s[8] += V2 * nz0(v[SF_CGT_W2][r]);
        if (v[SF_CGT_WP1]) s[9] += V1 * nz0(v[SF_CGT_WP1][r]), s[10] += V2 * nz0(v[SF_CGT_WP2][r]);
        if (v[SF_CGT_SAMPLES]) s[11] += nz0(v[SF_CGT_SAMPLES][r]);
        if (v[SF_CGT_N1]) s[12] += nz0(v[SF_CGT_N1][r]), s[13] += nz0(v[SF_CGT_N2][r]);
        s[14] += 1.0;
      }
      const size_t r0 = bl.start[0] + j;
      o->v[SF_CGT_X][j] = t->v[SF_CGT_X][r0];
      o->v[SF_CGT_Z][j] = t->v[SF_CGT_Z][r0];
      o->line[j] = t->line[r0];
      combine_bin(o, j, s);
    }
    unit_index cols;
    st = units_find(o, 0, &cols);
    if (st == SF_OK) combine_shear(o, &cols, t->meta.bin_dz);
    units_free(&cols);
    if (isfinite(t->meta.block_frames)) o->meta.frames = (long)(t->meta.block_frames * nuse);
  }
  units_free(&bl);
  if (st != SF_OK) sf_analysis_table_destroy(&o);
  *out = o;
  return st;
}

/* Concatenation of the chosen units (x columns) of t. */
static sf_status columns_pick(const sf_analysis_table *t, const unit_index *u, const int *sel, int nsel,
                              sf_analysis_table **out) {
  size_t n = 0;
  for (int q = 0; q < nsel; q++) n += u->len[sel[q]];
  SF_CHECK(table_alloc(t, n, out));
  size_t r = 0;
  for (int q = 0; q < nsel; q++)
    for (size_t j = 0; j < u->len[sel[q]]; j++, r++) {
      const size_t src = u->start[sel[q]] + j;
      for (int k = 0; k < SF_CGT_NCOL; k++)
        if (t->v[k]) (*out)->v[k][r] = t->v[k][src];
      (*out)->line[r] = t->line[src];
    }
  return SF_OK;
}

/* One resample of one table: the chosen units, combined (blocks) or concatenated (columns). */
static sf_status resample(const sf_analysis_table *t, const unit_index *u, int by_block, const int *sel, int nsel,
                          sf_analysis_table **out) {
  return by_block ? sf_analysis_blocks_combine(t, sel, nsel, out) : columns_pick(t, u, sel, nsel, out);
}

/* Fit a set of tables; q[] receives the SF_BOOT_NQ quantities. */
static sf_status fit_tables(sf_analysis_table *const *tabs, int nt, const sf_analysis_opts *o, double *q) {
  sf_analysis_data *d = NULL;
  SF_CHECK(sf_analysis_data_create(&d));
  sf_status st = SF_OK;
  for (int k = 0; k < nt && st == SF_OK; k++) st = sf_analysis_add_table(d, tabs[k], o);
  sf_analysis_linear lin;
  sf_analysis_quad qd;
  if (st == SF_OK) st = sf_analysis_fit_linear(d, o, &lin);
  if (st == SF_OK) st = sf_analysis_fit_quadratic(d, o, NULL, &qd);
  if (st == SF_OK) {
    const double v[SF_BOOT_NQ] = {qd.A_l, qd.B_l, qd.A_s, qd.B_s, qd.cs_peak, qd.phi_max, lin.S_prime};
    memcpy(q, v, sizeof v);
  }
  sf_analysis_data_destroy(&d);
  return st;
}

/* Lag-1 autocorrelation of the mean rising-species residual per unit (NaN units skipped). */
static double unit_rho(const sf_analysis_table *t, const unit_index *u, double A, double B) {
  double *s = malloc(u->nu * sizeof *s);
  if (!s) return 0.0;
  size_t m = 0;
  const double ds = isfinite(t->meta.d_s) ? t->meta.d_s : fmin(t->meta.d1, t->meta.d2); /* as the fit derives it */
  for (size_t k = 0; k < u->nu; k++) {
    double sum = 0;
    long n = 0;
    for (size_t j = 0; j < u->len[k]; j++) {
      const size_t r = u->start[k] + j;
      const double fl = t->v[SF_CGT_FLOWING][r], c2 = t->v[SF_CGT_C2][r], gd = t->v[SF_CGT_GD][r];
      const double wp = t->v[SF_CGT_WP2][r];
      if (fl != 1.0 || !(gd > 0.1) || !isfinite(wp) || !(c2 > 0)) continue;
      const double x = 1 - c2;
      sum += wp / (ds * gd) - (A + B * x) * x;
      n++;
    }
    if (n > 0) s[m++] = sum / (double)n;
  }
  double mean = 0, c0 = 0, c1 = 0;
  for (size_t k = 0; k < m; k++) mean += s[k] / (double)m;
  for (size_t k = 0; k < m; k++) c0 += (s[k] - mean) * (s[k] - mean);
  for (size_t k = 1; k < m; k++) c1 += (s[k] - mean) * (s[k - 1] - mean);
  free(s);
  return m > 2 && c0 > 0 ? c1 / c0 : 0.0;
}

/* Politis-White circular-bootstrap block length for an AR(1) series of n units. */
static int block_length(double rho, size_t n) {
  rho = fmin(fmax(rho, 0.0), 0.95);
  const double ratio = 2 * rho / (1 - rho * rho);
  int l = (int)lround(cbrt(1.5 * ratio * ratio) * cbrt((double)n));
  const int l2 = (int)lround(2 * (1 + rho) / (1 - rho));
  if (l < l2) l = l2;
  if (l > (int)(n / 3)) l = (int)(n / 3) > 0 ? (int)(n / 3) : 1;
  return l;
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Percentile (linear interpolation between order statistics, p in [0, 1]) of sorted v[0..n). */
static double percentile(const double *v, int n, double p) {
  if (n <= 0) return NAN;
  const double h = p * (n - 1);
  const int i = (int)floor(h);
  return i + 1 < n ? v[i] + (h - i) * (v[i + 1] - v[i]) : v[n - 1];
}

typedef struct boot_in {
  int nt, by_block[SF_BOOT_MAX_TABLES];
  unit_index u[SF_BOOT_MAX_TABLES];
} boot_in;

/* Draw one replicate's units for every table (fixed order of GSL draws). */
static sf_status one_replicate(const sf_analysis_table *const *tabs, boot_in *bi, int L, gsl_rng *rng, int *sel,
                               const sf_analysis_opts *o, double *q) {
  sf_analysis_table *rt[SF_BOOT_MAX_TABLES] = {0};
  sf_status st = SF_OK;
  for (int k = 0; k < bi->nt && st == SF_OK; k++) {
    const int K = (int)bi->u[k].nu;
    int m = 0;
    while (m < K) {
      const int start = (int)gsl_rng_uniform_int(rng, (unsigned long)K);
      for (int j = 0; j < L && m < K; j++) sel[m++] = (start + j) % K;
    }
    st = resample(tabs[k], &bi->u[k], bi->by_block[k], sel, K, &rt[k]);
  }
  if (st == SF_OK) st = fit_tables(rt, bi->nt, o, q);
  for (int k = 0; k < bi->nt; k++) sf_analysis_table_destroy(&rt[k]);
  return st;
}

static sf_status boot_setup(const sf_analysis_table *const *tabs, int nt, const sf_analysis_opts *o,
                            const sf_analysis_boot_opts *bo, boot_in *bi, sf_analysis_boot *res) {
  memset(bi, 0, sizeof *bi);
  bi->nt = nt;
  for (int k = 0; k < nt; k++) {
    bi->by_block[k] = tabs[k]->col[SF_CGT_BLOCK] >= 0;
    SF_CHECK(units_find(tabs[k], bi->by_block[k], &bi->u[k]));
    if (bi->u[k].nu < 4)
      return SF_ERROR(SF_EINVAL, "%s: %zu %s: the bootstrap needs at least 4", tabs[k]->meta.path, bi->u[k].nu,
                      bi->by_block[k] ? "time blocks" : "x columns");
    if (bi->by_block[k] != bi->by_block[0])
      return SF_ERROR(SF_EINVAL, "%s: mixes block tables and time-averaged tables in one bootstrap",
                      tabs[k]->meta.path);
    res->units[k] = (int)bi->u[k].nu;
  }
  res->by_block = bi->by_block[0];
  /* the full-data estimate, then the block length from its residuals */
  sf_analysis_table *full[SF_BOOT_MAX_TABLES] = {0};
  sf_status st = SF_OK;
  for (int k = 0; k < nt && st == SF_OK; k++) {
    if (bi->by_block[k])
      st = sf_analysis_blocks_combine(tabs[k], NULL, 0, &full[k]);
    else
      full[k] = (sf_analysis_table *)tabs[k]; /* read only, not destroyed here */
  }
  if (st == SF_OK) st = fit_tables(full, nt, o, res->estimate);
  res->block = bo->block;
  for (int k = 0; k < nt && st == SF_OK; k++) {
    /* the unit series of table k: per block of the block table, or per column */
    res->rho[k] = unit_rho(tabs[k], &bi->u[k], res->estimate[0], res->estimate[1]);
    const int l = block_length(res->rho[k], bi->u[k].nu);
    if (bo->block <= 0 && l > res->block) res->block = l;
  }
  for (int k = 0; k < nt; k++)
    if (bi->by_block[k]) sf_analysis_table_destroy(&full[k]);
  return st;
}

sf_status sf_analysis_bootstrap(const sf_analysis_table *const *tabs, int nt, const sf_analysis_opts *o,
                                const sf_analysis_boot_opts *bo, sf_analysis_boot *res) {
  memset(res, 0, sizeof *res);
  if (nt < 1 || nt > SF_BOOT_MAX_TABLES)
    return SF_ERROR(SF_EINVAL, "bootstrap: %d tables (1 to %d)", nt, SF_BOOT_MAX_TABLES);
  if (bo->n < 20) return SF_ERROR(SF_EINVAL, "bootstrap: %d replicates, need at least 20", bo->n);
  if (!(bo->level > 0 && bo->level < 1)) return SF_ERROR(SF_EINVAL, "bootstrap: level %g not in (0, 1)", bo->level);
  res->n = bo->n;
  res->level = bo->level;
  res->seed = bo->seed;
  res->ntables = nt;
  boot_in bi;
  sf_status st = boot_setup(tabs, nt, o, bo, &bi, res);
  size_t maxu = 0;
  for (int k = 0; k < nt; k++) maxu = bi.u[k].nu > maxu ? bi.u[k].nu : maxu;
  double *rep = st == SF_OK ? malloc((size_t)bo->n * SF_BOOT_NQ * sizeof *rep) : NULL;
  int *sel = st == SF_OK ? malloc((maxu + 1) * sizeof *sel) : NULL;
  gsl_rng *rng = st == SF_OK ? gsl_rng_alloc(gsl_rng_mt19937) : NULL;
  if (st == SF_OK && (!rep || !sel || !rng)) st = SF_ERROR(SF_ENOMEM, "out of memory");
  if (st == SF_OK) gsl_rng_set(rng, bo->seed);
  int ok = 0;
  for (int b = 0; b < bo->n && st == SF_OK; b++) {
    double q[SF_BOOT_NQ];
    const sf_status s1 = one_replicate(tabs, &bi, res->block, rng, sel, o, q);
    if (s1 == SF_OK) {
      for (int j = 0; j < SF_BOOT_NQ; j++) rep[(size_t)j * bo->n + ok] = q[j];
      ok++;
    } else {
      sf_error_clear(); /* a replicate without enough points: counted, not fatal */
      res->failed++;
    }
  }
  res->ok = ok;
  if (st == SF_OK && ok < bo->n / 2)
    st = SF_ERROR(SF_ENUMERIC, "bootstrap: only %d of %d replicates could be fitted", ok, bo->n);
  for (int j = 0; j < SF_BOOT_NQ && st == SF_OK; j++) {
    double *v = rep + (size_t)j * bo->n;
    qsort(v, (size_t)ok, sizeof *v, cmp_double);
    res->lo[j] = percentile(v, ok, 0.5 * (1 - bo->level));
    res->hi[j] = percentile(v, ok, 0.5 * (1 + bo->level));
    double m = 0, s2 = 0;
    for (int b = 0; b < ok; b++) m += v[b] / ok;
    for (int b = 0; b < ok; b++) s2 += (v[b] - m) * (v[b] - m);
    res->sd[j] = ok > 1 ? sqrt(s2 / (ok - 1)) : NAN;
  }
  for (int k = 0; k < nt; k++) units_free(&bi.u[k]);
  gsl_rng_free(rng);
  free(rep);
  free(sel);
  return st;
}

sf_status sf_analysis_boot_json(const sf_analysis_boot *b, FILE *f) {
  fprintf(f, "{\"replicates\": %d, \"fitted\": %d, \"failed\": %d, \"seed\": %lu, \"level\": ", b->n, b->ok, b->failed,
          b->seed);
  sf_an_json_num(f, b->level);
  fprintf(f, ", \"method\": \"circular block bootstrap, percentile intervals\", \"unit\": \"%s\", \"block_length\": %d",
          b->by_block ? "time_block" : "x_column", b->block);
  fprintf(f, ", \"units\": [");
  for (int k = 0; k < b->ntables; k++) fprintf(f, "%s%d", k ? ", " : "", b->units[k]);
  fprintf(f, "], \"rho_lag1\": [");
  for (int k = 0; k < b->ntables; k++) {
    fprintf(f, "%s", k ? ", " : "");
    sf_an_json_num(f, b->rho[k]);
  }
  fprintf(f, "]");
  for (int j = 0; j < SF_BOOT_NQ; j++) {
    fprintf(f, ", \"%s\": {\"estimate\": ", sf_analysis_boot_names[j]);
    sf_an_json_num(f, b->estimate[j]);
    fprintf(f, ", \"lo\": ");
    sf_an_json_num(f, b->lo[j]);
    fprintf(f, ", \"hi\": ");
    sf_an_json_num(f, b->hi[j]);
    fprintf(f, ", \"sd\": ");
    sf_an_json_num(f, b->sd[j]);
    fprintf(f, "}");
  }
  fprintf(f, "}");
  return ferror(f) ? SF_ERROR(SF_EIO, "write error") : SF_OK;
}

sf_status sf_analysis_boot_append(const char *fit_json, const sf_analysis_boot *b) {
  FILE *f = fopen(fit_json, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open '%s'", fit_json);
  char *text = NULL;
  size_t cap = 0, n = 0;
  sf_status st = SF_OK;
  for (;;) {
    if (n + 4096 > cap && (st = sf_grow((void **)&text, &cap, n + 4096, 1)) != SF_OK) break;
    const size_t r = fread(text + n, 1, cap - n, f);
    n += r;
    if (r == 0) break;
  }
  fclose(f);
  while (st == SF_OK && n > 0 && text[n - 1] != '}') n--;
  if (st == SF_OK && n == 0) st = SF_ERROR(SF_EFORMAT, "%s: not a JSON object", fit_json);
  sf_afile af;
  if (st == SF_OK) st = sf_afile_open(&af, fit_json, "w");
  if (st == SF_OK) {
    size_t m = n - 1; /* the text before the closing brace, without trailing white space */
    while (m > 0 && (text[m - 1] == '\n' || text[m - 1] == ' ' || text[m - 1] == '\r')) m--;
    fwrite(text, 1, m, af.fp);
    fprintf(af.fp, ",\n  \"bootstrap\": ");
    st = sf_analysis_boot_json(b, af.fp);
    fprintf(af.fp, "\n}\n");
    if (st == SF_OK)
      st = sf_afile_commit(&af);
    else
      sf_afile_abort(&af);
  }
  free(text);
  return st;
}

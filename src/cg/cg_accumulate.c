/* Coarse-graining accumulator: bins one frame at a time in surface-following bins and adds it
 * to the time averages (the paper's section II.A, eqs. for c_i and u_i).
 *
 * Per frame:
 *  1. the free surface is found and fitted (cg_surface.c), or taken as fixed: angle alpha
 *     and height z0 above x = 0;
 *  2. every particle centre is rotated into the surface frame,
 *       xi   =  x cos(alpha) - (z - z0) sin(alpha)   (along the surface, from the feed),
 *       zeta =  x sin(alpha) + (z - z0) cos(alpha)   (normal, up, 0 at the surface),
 *     and its velocity likewise (u along, w normal), so the bins rise with the surface;
 *  3. the sphere's exact volume inside every bin it overlaps (cg_volume.c) is added to the
 *     bin's sums V_i, V_i u, V_i w and V_i / V_particle of its species;
 *  4. the frame's sums are added to the time sums, and with them WP_i = V_i (w_i - w), the
 *     segregation velocity formed on this frame (w = sum_i V_i w_i / sum_i V_i).
 * The grid (bin size, range along and normal to the surface, span) is fixed on the first
 * frame. The bins are fixed boxes [xi_k, xi_k+1] x [y0, y1] x [zeta_m, zeta_m+1].
 *
 * Parallel layout: the particles are cut into at most SF_CG_MAX_CHUNKS contiguous chunks,
 * a number that depends only on the particle count; threads take whole chunks and each
 * chunk sums into its own copy of the frame grid, which are then added in chunk order.
 * Results are therefore bitwise the same for any number of threads. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cg_internal.h"

#if SF_HAVE_OPENMP
#include <omp.h>
#endif

/* Most bins of a grid (10 M; the paper's full heap has about 2000). */
#define SF_CG_MAX_BINS 10000000L
/* Memory budget for the per-chunk copies of the frame grid. */
#define SF_CG_CHUNK_BYTES (256L << 20)

sf_status sf_cg_create(sf_cg **out, const sf_cg_params *p) {
  *out = NULL;
  SF_CHECK(sf_cg_params_check(p));
  sf_cg *cg = calloc(1, sizeof *cg);
  if (!cg) return SF_ERROR(SF_ENOMEM, "out of memory (coarse-graining)");
  cg->par = *p;
  cg->t_first = cg->t_last = NAN;
  *out = cg;
  return SF_OK;
}

void sf_cg_destroy(sf_cg **pcg) {
  if (!pcg || !*pcg) return;
  sf_cg *cg = *pcg;
  free(cg->tsum);
  free(cg->samples);
  free(cg->facc);
  free(cg->snap_tsum);
  free(cg->snap_samples);
  free(cg);
  *pcg = NULL;
}

static sf_status check_frame(const sf_frame *f) {
  if (!f) return SF_ERROR(SF_EINVAL, "coarse-graining: no frame");
  if (f->n == 0) return SF_ERROR(SF_EINVAL, "coarse-graining: the frame has no particles");
  if (!f->x || !f->y || !f->z || !f->vx || !f->vy || !f->vz || !f->r || !f->species)
    return SF_ERROR(SF_EINVAL, "coarse-graining: the frame lacks positions, velocities, radii or species");
  for (size_t i = 0; i < f->n; i++) {
    const double s = f->x[i] + f->y[i] + f->z[i] + f->vx[i] + f->vy[i] + f->vz[i];
    const double r3 = f->r[i] * f->r[i] * f->r[i]; /* the volume must be representable */
    if (!isfinite(s) || !(f->r[i] > 0) || !(r3 > 0) || !isfinite(r3)) {
      if (f->id)
        return SF_ERROR(SF_EINVAL, "coarse-graining: particle id %lld (index %zu) has a non-finite value or an invalid radius (%g)",
                        (long long)f->id[i], i, f->r[i]);
      return SF_ERROR(SF_EINVAL, "coarse-graining: particle index %zu has a non-finite value or an invalid radius (%g)", i,
                      f->r[i]);
    }
    if ((f->mass && !(f->mass[i] > 0)) || (f->density && !(f->density[i] > 0)))
      return SF_ERROR(SF_EINVAL, "coarse-graining: particle index %zu has a mass or density <= 0 (%g)", i,
                      f->mass && !(f->mass[i] > 0) ? f->mass[i] : f->density[i]);
  }
  for (int d = 0; d < 3; d++)
    if (isfinite(f->lo[d]) && isfinite(f->hi[d]) && !(f->hi[d] > f->lo[d]))
      return SF_ERROR(SF_EINVAL, "coarse-graining: the box is inverted along %c (lo %g, hi %g)", (char)('x' + d),
                      f->lo[d], f->hi[d]);
  return SF_OK;
}

/* Mean diameter of species sp in the frame (NAN when absent). */
static double mean_diameter(const sf_frame *f, int sp) {
  double s = 0;
  size_t n = 0;
  for (size_t i = 0; i < f->n; i++)
    if (f->species[i] == sp) {
      s += 2.0 * f->r[i];
      n++;
    }
  return n ? s / (double)n : NAN;
}

/* Number of chunks for n particles and a grid of nbins (depends on nothing else). */
static int chunk_count(size_t n, long nbins) {
  long nch = (long)(n / SF_CG_CHUNK_MIN);
  if (nch > SF_CG_MAX_CHUNKS) nch = SF_CG_MAX_CHUNKS;
  const long bytes_per = nbins * SF_CG_NACC * (long)sizeof(double);
  const long cap = SF_CG_CHUNK_BYTES / (bytes_per > 0 ? bytes_per : 1);
  if (nch > cap) nch = cap;
  return nch < 1 ? 1 : (int)nch;
}

/* Fix the grid on the first frame (surface alpha, z0 of that frame). */
static sf_status setup_grid(sf_cg *cg, const sf_frame *f, double alpha, double z0) {
  const sf_cg_params *p = &cg->par;
  sf_cg_grid *g = &cg->g;
  g->dx = isfinite(p->bin_dx) ? p->bin_dx : 3.0 * cg->dl;
  g->dz = isfinite(p->bin_dz) ? p->bin_dz : 1.25 * cg->dl;
  if (isfinite(p->y_lo)) {
    g->y0 = p->y_lo;
    g->y1 = p->y_hi;
  } else if (isfinite(f->lo[1]) && isfinite(f->hi[1]) && f->hi[1] > f->lo[1]) {
    g->y0 = f->lo[1];
    g->y1 = f->hi[1];
  } else {
    g->y0 = INFINITY;
    g->y1 = -INFINITY;
    for (size_t i = 0; i < f->n; i++) {
      g->y0 = fmin(g->y0, f->y[i] - f->r[i]);
      g->y1 = fmax(g->y1, f->y[i] + f->r[i]);
    }
  }
  const double zlo = isfinite(p->zeta_lo) ? p->zeta_lo : -24.0 * g->dz;
  const double zhi = isfinite(p->zeta_hi) ? p->zeta_hi : 2.0 * g->dz;
  const double nbelow = ceil(-zlo / g->dz - 1e-9), nabove = ceil(zhi / g->dz - 1e-9);
  if (!(nbelow >= 1) || !(nabove >= 0) || nbelow + nabove > 1e6)
    return SF_ERROR(SF_EINVAL, "coarse-graining: normal range %g .. %g m gives no usable bins of %g m", zlo, zhi, g->dz);
  g->zeta0 = -nbelow * g->dz;
  g->nz = (int)(nbelow + nabove);
  if (isfinite(p->xi_lo)) {
    g->xi0 = p->xi_lo;
    const double nx = ceil((p->xi_hi - p->xi_lo) / g->dx - 1e-9);
    if (!(nx >= 1 && nx <= 1e7))
      return SF_ERROR(SF_EINVAL, "coarse-graining: range along the surface %g .. %g m gives %.0f bins of %g m", p->xi_lo,
                      p->xi_hi, nx, g->dx);
    g->nx = (int)nx;
  } else {
    /* cover the centres of the first frame's particles that lie in the normal range */
    const double ca = cos(alpha), sa = sin(alpha), ztop = g->zeta0 + g->nz * g->dz;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < f->n; i++) {
      const double xi = f->x[i] * ca - (f->z[i] - z0) * sa, ze = f->x[i] * sa + (f->z[i] - z0) * ca;
      if (ze < g->zeta0 || ze > ztop) continue;
      lo = fmin(lo, xi);
      hi = fmax(hi, xi);
    }
    if (!(hi >= lo))
      return SF_ERROR(SF_EINVAL, "coarse-graining: no particle of the first frame lies within %g .. %g m of the surface",
                      g->zeta0, ztop);
    const double k0 = floor(lo / g->dx), k1 = floor(hi / g->dx) + 1;
    if (!(k1 - k0 <= 1e7))
      return SF_ERROR(SF_EINVAL, "coarse-graining: %.0f bins along the surface is too many", k1 - k0);
    g->xi0 = k0 * g->dx;
    g->nx = (int)(k1 - k0);
  }
  const long nbins = (long)g->nx * g->nz;
  if (nbins > SF_CG_MAX_BINS)
    return SF_ERROR(SF_EINVAL, "coarse-graining: %ld bins (%d x %d) is too many (at most %ld)", nbins, g->nx, g->nz,
                    SF_CG_MAX_BINS);
  cg->tsum = calloc((size_t)nbins * SF_CG_NTIME, sizeof(double));
  cg->samples = calloc((size_t)nbins, sizeof(long));
  if (!cg->tsum || !cg->samples) {
    free(cg->tsum);
    free(cg->samples);
    cg->tsum = NULL;
    cg->samples = NULL;
    return SF_ERROR(SF_ENOMEM, "out of memory (%ld coarse-graining bins)", nbins);
  }
  cg->have_grid = 1;
  return SF_OK;
}

/* Bin the particles [i0, i1) of f into acc (one chunk). */
static void bin_chunk(const sf_cg_grid *g, const sf_frame *f, size_t i0, size_t i1, double ca, double sa, double z0,
                      double *restrict acc, sf_cg_chunk_stats *st) {
  const double *restrict X = f->x, *restrict Y = f->y, *restrict Z = f->z;
  const double *restrict VX = f->vx, *restrict VZ = f->vz, *restrict R = f->r;
  const uint8_t *restrict S = f->species;
  const double idx = 1.0 / g->dx, idz = 1.0 / g->dz;
  const int nx = g->nx, nz = g->nz;
  const double ztop = g->zeta0 + nz * g->dz, xend = g->xi0 + nx * g->dx;
  /* statistics in locals: neighbouring chunks' stats share cache lines */
  sf_cg_chunk_stats loc;
  memset(&loc, 0, sizeof loc);
  for (size_t i = i0; i < i1; i++) {
    const int sp = S[i];
    if (sp > 1) {
      loc.ignored++;
      continue;
    }
    const double r = R[i];
    loc.dsum[sp] += 2.0 * r;
    loc.count[sp]++;
    const double vp = 4.0 / 3.0 * SF_CG_PI * r * r * r;
    if (f->mass) {
      loc.rhosum[sp] += f->mass[i] / vp;
      loc.rhocount[sp]++;
    } else if (f->density) {
      loc.rhosum[sp] += f->density[i];
      loc.rhocount[sp]++;
    }
    const double dz0 = Z[i] - z0;
    const double xi = X[i] * ca - dz0 * sa, ze = X[i] * sa + dz0 * ca;
    if (!isfinite(xi) || !isfinite(ze)) continue; /* only for absurd coordinates (overflow) */
    if (xi + r <= g->xi0 || xi - r >= xend || ze + r <= g->zeta0 || ze - r >= ztop) continue;
    const double ylo = g->y0 - Y[i], yhi = g->y1 - Y[i];
    if (yhi <= -r || ylo >= r) continue;
    const double u = VX[i] * ca - VZ[i] * sa, w = VX[i] * sa + VZ[i] * ca;
    /* bin index ranges, clamped in floating point before conversion */
    const double fk0 = fmax(0.0, floor((xi - r - g->xi0) * idx)), fk1 = fmin(nx - 1.0, floor((xi + r - g->xi0) * idx));
    const double fm0 = fmax(0.0, floor((ze - r - g->zeta0) * idz)), fm1 = fmin(nz - 1.0, floor((ze + r - g->zeta0) * idz));
    const int k0 = (int)fk0, k1 = (int)fk1, m0 = (int)fm0, m1 = (int)fm1;
    const int yin = ylo <= -r && yhi >= r;
    if (k0 == k1 && m0 == m1 && yin) {
      const double bx0 = g->xi0 + k0 * g->dx - xi, bz0 = g->zeta0 + m0 * g->dz - ze;
      double v = vp;
      if (bx0 > -r || bx0 + g->dx < r || bz0 > -r || bz0 + g->dz < r)
        v = sf_cg_ball_box(r, bx0, bx0 + g->dx, ylo, yhi, bz0, bz0 + g->dz);
      double *a = acc + ((size_t)k0 * (size_t)nz + (size_t)m0) * SF_CG_NACC;
      a[SF_CG_A_V + sp] += v;
      a[SF_CG_A_U + sp] += v * u;
      a[SF_CG_A_W + sp] += v * w;
      a[SF_CG_A_N + sp] += v / vp;
      continue;
    }
    for (int k = k0; k <= k1; k++) {
      const double bx0 = g->xi0 + k * g->dx - xi;
      for (int m = m0; m <= m1; m++) {
        const double bz0 = g->zeta0 + m * g->dz - ze;
        const double v = sf_cg_ball_box(r, bx0, bx0 + g->dx, ylo, yhi, bz0, bz0 + g->dz);
        if (!(v > 0)) continue;
        double *a = acc + ((size_t)k * (size_t)nz + (size_t)m) * SF_CG_NACC;
        a[SF_CG_A_V + sp] += v;
        a[SF_CG_A_U + sp] += v * u;
        a[SF_CG_A_W + sp] += v * w;
        a[SF_CG_A_N + sp] += v / vp;
      }
    }
  }
  *st = loc;
}

sf_status sf_cg_add_frame(sf_cg *cg, const sf_frame *f) {
  if (!cg) return SF_ERROR(SF_EINVAL, "coarse-graining: no accumulator");
  SF_CHECK(check_frame(f));
  const sf_cg_params *p = &cg->par;
  if (isfinite(p->t_min)) {
    if (!isfinite(f->time)) return SF_ERROR(SF_EINVAL, "coarse-graining: t_min is set but the frame has no time");
    if (f->time < p->t_min) {
      cg->skipped++;
      return SF_OK;
    }
  }
  if (!cg->have_grid) {
    /* d_l for the defaults: the larger nominal diameter, measured where not given */
    const double d1 = isfinite(p->d1) ? p->d1 : mean_diameter(f, 0);
    const double d2 = isfinite(p->d2) ? p->d2 : mean_diameter(f, 1);
    cg->dl = fmax(isfinite(d1) ? d1 : 0.0, isfinite(d2) ? d2 : 0.0);
    if (!(cg->dl > 0) && (!isfinite(p->bin_dx) || !isfinite(p->bin_dz) || !isfinite(p->surf_dx) || !isfinite(p->surf_dz)))
      return SF_ERROR(SF_EINVAL, "coarse-graining: the first frame has no particle of species 1 or 2 to set the bin sizes");
    cg->surf_dx = isfinite(p->surf_dx) ? p->surf_dx : 2.0 * cg->dl;
    cg->surf_dz = isfinite(p->surf_dz) ? p->surf_dz : 0.5 * cg->dl;
    cg->surf_phi_min = isfinite(p->surf_phi_min) ? p->surf_phi_min : 0.3;
    cg->flow_frac = isfinite(p->flow_frac) ? p->flow_frac : 0.1;
  }
  double alpha, z0;
  if (isfinite(p->surface_z0)) {
    alpha = p->alpha_deg * SF_CG_PI / 180.0;
    z0 = p->surface_z0;
  } else {
    sf_cg_surface_params sp = {cg->surf_dx, cg->surf_dz, cg->dl, cg->surf_phi_min, NAN, NAN, p->fit_x0, p->fit_x1, p->alpha_deg};
    sf_cg_surface s;
    const sf_status st = sf_cg_surface_find(f, &sp, &s);
    sf_cg_surface_free(&s);
    if (st != SF_OK) return st;
    alpha = s.alpha;
    z0 = s.z0;
  }
  if (!cg->have_grid) SF_CHECK(setup_grid(cg, f, alpha, z0));

  const sf_cg_grid *g = &cg->g;
  const long nbins = (long)g->nx * g->nz;
  const int nch = chunk_count(f->n, nbins);
  if (nch > cg->nchunk_cap) {
    free(cg->facc);
    cg->facc = malloc((size_t)nch * (size_t)nbins * SF_CG_NACC * sizeof(double));
    cg->nchunk_cap = cg->facc ? nch : 0;
    if (!cg->facc) return SF_ERROR(SF_ENOMEM, "out of memory (coarse-graining frame sums)");
  }
  sf_cg_chunk_stats stats[SF_CG_MAX_CHUNKS];
  const double ca = cos(alpha), sa = sin(alpha);
  const size_t stride = (size_t)nbins * SF_CG_NACC;
  double *facc = cg->facc;
#pragma omp parallel for schedule(dynamic, 1) if (nch > 1)
  for (int c = 0; c < nch; c++) {
    double *acc = facc + (size_t)c * stride;
    memset(acc, 0, stride * sizeof(double));
    const size_t i0 = f->n * (size_t)c / (size_t)nch, i1 = f->n * (size_t)(c + 1) / (size_t)nch;
    bin_chunk(g, f, i0, i1, ca, sa, z0, acc, &stats[c]);
  }
  /* chunk sums in chunk order, then the frame's contribution to the time sums */
  double *tsum = cg->tsum;
  long *samples = cg->samples;
  double vmax = 0.0; /* the fullest bin of this frame (sf_cg_info; segflux cg refuses a fraction > 1) */
#pragma omp parallel for schedule(static) reduction(max : vmax) if (nbins * nch > 100000)
  for (long b = 0; b < nbins; b++) {
    double a[SF_CG_NACC];
    for (int q = 0; q < SF_CG_NACC; q++) a[q] = facc[(size_t)b * SF_CG_NACC + q];
    for (int c = 1; c < nch; c++)
      for (int q = 0; q < SF_CG_NACC; q++) a[q] += facc[(size_t)c * stride + (size_t)b * SF_CG_NACC + q];
    double *t = tsum + (size_t)b * SF_CG_NTIME;
    for (int q = 0; q < SF_CG_NACC; q++) t[q] += a[q];
    const double V = a[SF_CG_A_V] + a[SF_CG_A_V + 1];
    vmax = fmax(vmax, V);
    if (V > 0) {
      samples[b]++;
      const double w = (a[SF_CG_A_W] + a[SF_CG_A_W + 1]) / V;
      t[SF_CG_T_WP] += a[SF_CG_A_W] - a[SF_CG_A_V] * w;
      t[SF_CG_T_WP + 1] += a[SF_CG_A_W + 1] - a[SF_CG_A_V + 1] * w;
    }
  }
  cg->phi_frame_max = vmax / (g->dx * g->dz * (g->y1 - g->y0));
  for (int c = 0; c < nch; c++) {
    for (int s = 0; s < 2; s++) {
      cg->dsum[s] += stats[c].dsum[s];
      cg->dcount[s] += stats[c].count[s];
      cg->rhosum[s] += stats[c].rhosum[s];
      cg->rhocount[s] += stats[c].rhocount[s];
    }
    cg->ignored += stats[c].ignored;
  }
  cg->frames++;
  const double da = alpha - cg->alpha_mean;
  cg->alpha_mean += da / (double)cg->frames;
  cg->alpha_m2 += da * (alpha - cg->alpha_mean);
  cg->z0_sum += z0;
  if (cg->frames == 1) cg->t_first = f->time;
  cg->t_last = f->time;
  if (cg->block_frames > 0 && cg->frames % cg->block_frames == 0) SF_CHECK(sf_cg_block_snapshot(cg));
  return SF_OK;
}

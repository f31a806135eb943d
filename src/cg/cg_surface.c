/* Free surface of one frame and its fitted line (the coordinate system of the paper's Fig. 1,
 * rotated by the angle of repose alpha).
 *
 * Profile h(x): the solid-fraction criterion of the DEM's surface tracker (src/dem/surface.c),
 * made robust on frames. The x-range is cut into bins of width dx (full span in y) and slices
 * of thickness dz in z; a particle belongs to the bin of its centre and its volume is spread
 * exactly over the slices it overlaps (spherical slab volumes). The solid fraction is then
 * smoothed over a window `smooth` thick (one large diameter): slices thinner than a particle
 * layer would otherwise alternate dense and sparse wherever the packing is layered (near the
 * walls and the base, or on a lattice). Scanning a bin from the top, the surface is in the
 * highest slice whose smoothed solid fraction, and that one window lower, are both at least
 * phi_min (so the dilute feed stream and single bouncing particles do not count); h is where
 * the smoothed solid fraction crosses phi_min, interpolated linearly between slice centres.
 * A sharp surface at height H over a bulk fraction phi_b is thereby found at
 * H + smooth (1/2 - phi_min/phi_b) (= H for phi_b = 0.6): a constant offset, which moves z0
 * but not alpha.
 *
 * Line: least squares h = z0 - tan(alpha) x over the bins whose centres lie in the fit range
 * (by default 15 % to 90 % of the x-extent, which leaves out the feed zone at the left end
 * and the end wall); with a fixed alpha only z0 is fitted (the mean of h + tan(alpha) x).
 *
 * Extents: the frame's box where known (a LAMMPS dump always has one), else the particles'. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cg_internal.h"

/* Largest profile grid (bins x slices): 16 M cells, 128 MB. */
#define SF_CG_SURF_MAXCELLS (1L << 24)

void sf_cg_surface_free(sf_cg_surface *s) {
  if (!s) return;
  free(s->h);
  s->h = NULL;
  s->nbins = 0;
}

/* Extent of the frame along axis d: the box if finite, else the particle centres (pad = 0)
 * or centres +- radius (pad = 1). */
static void extent(const sf_frame *f, int d, int pad, double *lo, double *hi) {
  if (isfinite(f->lo[d]) && isfinite(f->hi[d]) && f->hi[d] > f->lo[d]) {
    *lo = f->lo[d];
    *hi = f->hi[d];
    return;
  }
  const double *c = d == 0 ? f->x : d == 1 ? f->y : f->z;
  double a = INFINITY, b = -INFINITY;
  for (size_t i = 0; i < f->n; i++) {
    const double r = pad ? f->r[i] : 0.0;
    if (c[i] - r < a) a = c[i] - r;
    if (c[i] + r > b) b = c[i] + r;
  }
  *lo = a;
  *hi = b;
}

/* Each particle's volume spread exactly over the slices of its bin's column (vol: nb columns
 * of nz slices from z0): pi [r^2 t - t^3/3] between the slice faces, t measured from the
 * centre. */
static void surface_volumes(const sf_frame *f, const sf_cg_surface_params *p, double x0, double z0, int nb, int nz,
                            double *vol) {
  const double idx = 1.0 / p->dx, idz = 1.0 / p->dz;
  for (size_t i = 0; i < f->n; i++) {
    const double fk = floor((f->x[i] - x0) * idx);
    if (!(fk >= 0 && fk < nb)) continue;
    const double r = f->r[i], zc = f->z[i];
    double *col = vol + (size_t)fk * (size_t)nz;
    const double fz0 = fmax(0.0, floor((zc - r - z0) * idz)), fz1 = fmin(nz - 1.0, floor((zc + r - z0) * idz));
    for (double fz = fz0; fz <= fz1; fz += 1.0) {
      const double ta = fmax(-r, z0 + fz * p->dz - zc), tb = fmin(r, z0 + (fz + 1.0) * p->dz - zc);
      if (tb > ta) col[(size_t)fz] += SF_CG_PI * (r * r * (tb - ta) - (tb * tb * tb - ta * ta * ta) / 3.0);
    }
  }
}

/* The surface height h[k] of each column (NAN where there is none): the solid fraction
 * smoothed over a window of nw slices (one particle diameter), so that the layering of ordered
 * packings (near walls, on a lattice) averages out, scanned from the top. span = y1 - y0. */
static sf_status surface_heights(const double *vol, const sf_cg_surface_params *p, int nb, int nz, double span,
                                 double z0, double *h) {
  const int nw = p->smooth > p->dz ? (int)lround(p->smooth / p->dz) : 1;
  const double inv = 1.0 / (p->dx * span * p->dz * nw);
  double *ps = malloc((size_t)nz * sizeof(double));
  if (!ps) return SF_ERROR(SF_ENOMEM, "out of memory (surface profile)");
  const int lo_off = (nw - 1) / 2, hi_off = nw / 2;
  for (int k = 0; k < nb; k++) {
    const double *col = vol + (size_t)k * (size_t)nz;
    double run = 0;
    for (int j = 0; j < hi_off && j < nz; j++) run += col[j];
    for (int iz = 0; iz < nz; iz++) {
      if (iz + hi_off < nz) run += col[iz + hi_off];
      if (iz - lo_off - 1 >= 0) run -= col[iz - lo_off - 1];
      ps[iz] = run * inv;
    }
    h[k] = NAN;
    for (int iz = nz - 1; iz >= nw; iz--) {
      if (!(ps[iz] >= p->phi_min && ps[iz - nw] >= p->phi_min)) continue;
      /* the crossing of phi_min between this slice's centre and the next one up */
      const double above = iz + 1 < nz ? ps[iz + 1] : 0.0;
      double frac = 1.0;
      if (above < p->phi_min) frac = (ps[iz] - p->phi_min) / (ps[iz] - above);
      h[k] = z0 + (iz + 0.5 + fmin(1.0, fmax(0.0, frac))) * p->dz;
      break;
    }
  }
  free(ps);
  return SF_OK;
}

/* The line h = z0 - tan(alpha) x through the profile's bins in the fit range [x0 + 15 %, x1 -
 * 10 %] by default (least squares, abscissae centred for a well-conditioned fit), or z0 alone
 * for a fixed alpha. */
static sf_status surface_fit_line(const sf_cg_surface_params *p, double x1, sf_cg_surface *s) {
  const double x0 = s->x0, L = x1 - x0, *h = s->h;
  s->fit_x0 = isfinite(p->fit_x0) ? p->fit_x0 : x0 + 0.15 * L;
  s->fit_x1 = isfinite(p->fit_x1) ? p->fit_x1 : x1 - 0.10 * L;
  double sx = 0, sh = 0, sxx = 0, sxh = 0;
  int n = 0;
  const double xm = 0.5 * (s->fit_x0 + s->fit_x1);
  for (int k = 0; k < s->nbins; k++) {
    const double xc = x0 + (k + 0.5) * p->dx;
    if (!isfinite(h[k]) || xc < s->fit_x0 || xc > s->fit_x1) continue;
    const double xr = xc - xm;
    sx += xr;
    sh += h[k];
    sxx += xr * xr;
    sxh += xr * h[k];
    n++;
  }
  s->nfit = n;
  if (isfinite(p->alpha_deg)) {
    if (n < 1)
      return SF_ERROR(SF_ENUMERIC, "surface: no free surface found in the fit range x = %g .. %g m", s->fit_x0,
                      s->fit_x1);
    s->alpha = p->alpha_deg * SF_CG_PI / 180.0;
    const double t = tan(s->alpha);
    /* z0 = h + tan(alpha) x averaged, with x = xr + xm */
    s->z0 = (sh + t * sx) / n + t * xm;
    return SF_OK;
  }
  const double den = n * sxx - sx * sx;
  if (n < 3 || !(den > 0))
    return SF_ERROR(SF_ENUMERIC,
                    "surface: free surface found in only %d profile bins of the fit range x = %g .. %g m (need 3; is "
                    "there a heap in this frame?)",
                    n, s->fit_x0, s->fit_x1);
  const double slope = (n * sxh - sx * sh) / den;
  const double hm = (sh - slope * sx) / n; /* height at xm */
  s->alpha = atan(-slope);
  s->z0 = hm - slope * xm;
  return SF_OK;
}

sf_status sf_cg_surface_find(const sf_frame *f, const sf_cg_surface_params *p, sf_cg_surface *s) {
  memset(s, 0, sizeof *s);
  s->alpha = s->z0 = NAN;
  if (!(p->dx > 0) || !(p->dz > 0) || !isfinite(p->dx) || !isfinite(p->dz))
    return SF_ERROR(SF_EINVAL, "surface: bin width and slice thickness must be positive (got %g, %g)", p->dx, p->dz);
  if (!(p->phi_min > 0 && p->phi_min < 1))
    return SF_ERROR(SF_EINVAL, "surface: phi_min must lie in (0, 1), got %g", p->phi_min);
  if (f->n == 0) return SF_ERROR(SF_EINVAL, "surface: the frame has no particles");
  double x0, x1, y0, y1, z0, z1;
  extent(f, 0, 0, &x0, &x1);
  extent(f, 2, 0, &z0, &z1);
  if (isfinite(p->y0) && isfinite(p->y1)) {
    y0 = p->y0;
    y1 = p->y1;
  } else {
    extent(f, 1, 1, &y0, &y1);
  }
  if (!(x1 > x0) || !(z1 > z0) || !(y1 > y0))
    return SF_ERROR(SF_EINVAL, "surface: the frame has no extent in x, y or z (a single particle, or all in a plane)");
  const double nbd = ceil((x1 - x0) / p->dx), nzd = ceil((z1 - z0) / p->dz) + 1;
  if (!(nbd * nzd <= (double)SF_CG_SURF_MAXCELLS))
    return SF_ERROR(SF_EINVAL,
                    "surface: profile grid of %.0f x %.0f cells is too large (bin %g m, slice %g m over %g m x %g m)",
                    nbd, nzd, p->dx, p->dz, x1 - x0, z1 - z0);
  const int nb = nbd < 1 ? 1 : (int)nbd, nz = (int)nzd;
  double *vol = calloc((size_t)nb * (size_t)nz, sizeof(double));
  double *h = malloc((size_t)nb * sizeof(double));
  if (!vol || !h) {
    free(vol);
    free(h);
    return SF_ERROR(SF_ENOMEM, "out of memory (surface profile)");
  }
  surface_volumes(f, p, x0, z0, nb, nz, vol);
  const sf_status st = surface_heights(vol, p, nb, nz, y1 - y0, z0, h);
  free(vol);
  if (st != SF_OK) {
    free(h);
    return st;
  }
  s->nbins = nb;
  s->x0 = x0;
  s->dx = p->dx;
  s->h = h;
  return surface_fit_line(p, x1, s);
}

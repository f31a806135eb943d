/* Free-surface tracking of the bounded heap and steady-state detection.
 *
 * h(x): the domain is cut into bins along x (full gap in y) and slices of thickness dz in z;
 * each particle's volume goes to the slice holding its centre. Scanning a bin from the top,
 * the surface lies in the highest slice whose solid fraction and that of the slice below are
 * both at least phi_min (so the dilute feed stream and single bouncing particles do not
 * count); within that slice h is interpolated linearly in its solid fraction up to 0.6.
 * Particles at least as fast as vmax (the heap sets the feed's initial speed: every falling
 * particle is faster) are not counted, so a dense feed stream over a narrow feed zone does
 * not read as heap and lift the feed with it (as LIGGGHTS' input re-creates its feed above
 * the slow material only).
 *
 * v_r(x): least-squares slope of h over the last `window` samples of each bin. The heap is
 * declared steady (the paper: "once the rise velocity is constant and spatially uniform")
 * when, over the bins between the feed zone and the end wall, the coefficient of variation
 * of v_r is below tol_x, and the mean v_r differs from its value half a window earlier by
 * less than tol_t relative, for half a window of consecutive samples.
 *
 * alpha: angle of repose from a least-squares line through h(x) over the same bins. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "heap_internal.h"
#include "segflux/heap.h"

sf_status sf_surface_create(sf_surface **out, double x0, double x1, double dx, double dz, double y0, double y1) {
  if (!(dx > 0) || !(dz > 0) || !(x1 > x0)) return SF_ERROR(SF_EINVAL, "surface tracker: invalid bins");
  /* counted in double: a huge domain must not overflow the int */
  const double nbd = ceil((x1 - x0) / dx);
  if (!(nbd <= SF_SURF_MAXBINS))
    return SF_ERROR(SF_EINVAL,
                    "surface tracker: too many bins along x (%.3g, at most %d): is the heap's W (%g m) right?", nbd,
                    SF_SURF_MAXBINS, x1 - x0);
  const int nb = (int)nbd;
  sf_surface *s = calloc(1, sizeof *s);
  if (!s) return SF_ERROR(SF_ENOMEM, "out of memory");
  s->nbins = nb;
  s->x0 = x0;
  s->dx = dx;
  s->dz = dz;
  s->y0 = y0;
  s->y1 = y1;
  s->phi_min = 0.3;
  s->vmax = INFINITY;
  s->kmin = 0;
  s->kmax = nb - 1;
  s->tol_x = 0.2;
  s->tol_t = 0.1;
  s->window = 20;
  s->alpha = NAN;
  s->vr_mean = s->vr_cv = s->vr_prev_mean = NAN;
  for (int k = 0; k < SF_SURF_MAXBINS; k++) s->vr[k] = NAN;
  *out = s;
  return SF_OK;
}

void sf_surface_destroy(sf_surface **ps) {
  if (!ps || !*ps) return;
  free(*ps);
  *ps = NULL;
}

double sf_surface_height(const sf_surface *s, double x) {
  if (s->nsamp == 0) return NAN;
  const double kd = floor((x - s->x0) / s->dx);
  if (!(kd >= 0 && kd < s->nbins)) return NAN;
  const int k = (int)kd;
  const int last = (s->head + SF_SURF_WINDOW - 1) % SF_SURF_WINDOW;
  return s->h[last][k];
}

sf_status sf_surface_sample(sf_surface *s, const sf_sim *sim) {
  const sf_particles *p = &sim->p;
  const double zlo = sim->lo[2];
  const double nzd = ceil((sim->hi[2] - sim->lo[2]) / s->dz) + 1;
  if (!(nzd * s->nbins <= 1e8))
    return SF_ERROR(SF_EINVAL, "surface tracker: %.3g slices of %g m in a box %g m high: too many", nzd, s->dz,
                    sim->hi[2] - sim->lo[2]);
  const int nz = (int)nzd;
  double *vol = calloc((size_t)s->nbins * (size_t)nz, sizeof(double));
  if (!vol) return SF_ERROR(SF_ENOMEM, "out of memory (surface tracker)");
  const double vmax2 = s->vmax * s->vmax;
  for (size_t i = 0; i < p->n; i++) {
    const double kd = floor((p->x[i] - s->x0) / s->dx), izd = floor((p->z[i] - zlo) / s->dz);
    if (!(kd >= 0 && kd < s->nbins && izd >= 0 && izd < nz)) continue;
    if (!(p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i] < vmax2)) continue; /* the feed stream */
    const int k = (int)kd, iz = (int)izd;
    vol[(size_t)k * nz + iz] += 4.0 / 3.0 * M_PI * p->r[i] * p->r[i] * p->r[i];
  }
  const double vslice = s->dx * (s->y1 - s->y0) * s->dz;
  const int slot = s->head;
  s->t[slot] = sim->time;
  for (int k = 0; k < s->nbins; k++) {
    double h = NAN;
    const double *col = vol + (size_t)k * nz;
    for (int iz = nz - 1; iz >= 1; iz--) {
      const double phi = col[iz] / vslice, below = col[iz - 1] / vslice;
      if (phi >= s->phi_min && below >= s->phi_min) {
        h = zlo + iz * s->dz + s->dz * fmin(1.0, phi / 0.6);
        break;
      }
      if (phi < s->phi_min && below >= s->phi_min && iz >= 2 && col[iz - 2] / vslice >= s->phi_min) {
        h = zlo + (iz - 1) * s->dz + s->dz * fmin(1.0, below / 0.6);
        break;
      }
    }
    s->h[slot][k] = h;
  }
  free(vol);
  s->head = (s->head + 1) % SF_SURF_WINDOW;
  s->nsamp++;

  /* rise velocity per bin over the window */
  const int w = s->window < SF_SURF_WINDOW ? s->window : SF_SURF_WINDOW;
  const int m = s->nsamp < w ? s->nsamp : w;
  double sum = 0.0, sum2 = 0.0;
  int cnt = 0;
  for (int k = 0; k < s->nbins; k++) {
    double st = 0, sh = 0, stt = 0, sth = 0;
    int n = 0;
    for (int q = 0; q < m; q++) {
      const int sl = (s->head - 1 - q + 2 * SF_SURF_WINDOW) % SF_SURF_WINDOW;
      const double h = s->h[sl][k];
      if (!isfinite(h)) continue;
      const double t = s->t[sl] - sim->time;
      st += t;
      sh += h;
      stt += t * t;
      sth += t * h;
      n++;
    }
    const double den = n * stt - st * st;
    s->vr[k] = (n >= 3 && den > 0) ? (n * sth - st * sh) / den : NAN;
    if (k >= s->kmin && k <= s->kmax && isfinite(s->vr[k])) {
      sum += s->vr[k];
      sum2 += s->vr[k] * s->vr[k];
      cnt++;
    }
  }
  const double mean = cnt ? sum / cnt : NAN;
  const double var = cnt > 1 ? fmax(0.0, (sum2 - cnt * mean * mean) / (cnt - 1)) : NAN;
  /* keep the mean of half a window ago for the time criterion */
  s->vr_means[(s->nsamp - 1) % SF_SURF_WINDOW] = mean;
  const int half = w / 2 > 0 ? w / 2 : 1;
  s->vr_prev_mean = s->nsamp > half ? s->vr_means[(s->nsamp - 1 - half) % SF_SURF_WINDOW] : NAN;
  s->vr_mean = mean;
  s->vr_cv = (cnt > 1 && mean != 0.0) ? sqrt(var) / fabs(mean) : NAN;

  /* angle of repose from h(x) */
  {
    double sx = 0, sh = 0, sxx = 0, sxh = 0;
    int n = 0;
    const int last = slot;
    for (int k = s->kmin; k <= s->kmax; k++) {
      const double h = s->h[last][k];
      if (!isfinite(h)) continue;
      const double x = s->x0 + (k + 0.5) * s->dx;
      sx += x;
      sh += h;
      sxx += x * x;
      sxh += x * h;
      n++;
    }
    const double den = n * sxx - sx * sx;
    s->alpha = (n >= 3 && den > 0) ? atan(-(n * sxh - sx * sh) / den) : NAN;
  }

  /* steady state */
  if (!s->steady) {
    const int ok = s->nsamp >= w && isfinite(mean) && mean > 0 && isfinite(s->vr_cv) && s->vr_cv < s->tol_x &&
                   isfinite(s->vr_prev_mean) && fabs(mean - s->vr_prev_mean) < s->tol_t * mean;
    s->nsteady_ok = ok ? s->nsteady_ok + 1 : 0;
    if (s->nsteady_ok >= half) {
      s->steady = 1;
      s->t_steady = sim->time;
    }
  }
  return SF_OK;
}

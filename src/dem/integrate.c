/* Velocity Verlet for translation and rotation (spheres: no gyroscopic term).
 *
 * One step is kick(dt/2) - drift(dt) - forces - kick(dt/2). Consecutive steps fuse the second
 * half-kick of one step with the first of the next into one pass over the arrays (applied as
 * two separate additions, so a run split into several sf_sim_run calls is bitwise the same
 * as one call); sf_sim_run applies the final half-kick before returning, so velocities seen
 * outside are always synchronous with positions.
 *
 * The drift also stores the predictor increment p = dt/2 a(t) used by the normal damping
 * (contact_kernel.h), zeroes the force accumulators and tracks, for the rebuild criterion, the
 * largest excess of a particle's squared displacement since the last neighbour build over its
 * squared half-skin (src/nbr/nbr_adaptive.c), with the first SF_RELIST_MAX particles beyond it (in
 * any order: the caller sorts them), and, for the mixed-precision contact law, writes
 * each particle's single-precision operand rows (sf_kin32). Fixed particles are not integrated. Gravity enters as an
 * acceleration here, not as a force. */
#include <math.h>

#include "dem_internal.h"

void sf_integrate_kick_drift(sf_sim *sim, int two_halves) {
  sf_particles *p = &sim->p;
  const size_t n = p->n;
  const double dt = sim->dt, hdt = 0.5 * sim->dt;
  const double gx = sim->g[0], gy = sim->g[1], gz = sim->g[2];
  double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z;
  double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict invm = p->invm, *restrict invI = p->invI;
  const float *restrict x0 = p->x0, *restrict y0 = p->y0, *restrict z0 = p->z0;
  const uint8_t *restrict fl = p->flags;
  const sf_nbr_limits lim = sf_nbr_limits_view(sim->nbr);
  const uint8_t *restrict hq = lim.q;
  const double *restrict lim2 = lim.lim2;
  const size_t nq = lim.n;
  /* the mixed-precision law's operand rows, written here while the values are in registers
   * (the same values kin32_fill in forces.c would write) */
  float *restrict ka = sim->precision == SF_PRECISION_MIXED ? sim->kin32.a : NULL;
  float *restrict kb = sim->kin32.b;
  const double *restrict r = p->r;
  double emax = -HUGE_VAL;
  int64_t nover = 0, nidx = 0;
  int32_t *restrict over_idx = sim->over_idx;
#pragma omp parallel for schedule(static) reduction(max : emax) reduction(+ : nover) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    if (!(fl[i] & SF_PFLAG_FIXED)) {
      const double im = invm[i], iI = invI[i];
      const double ax = fx[i] * im + gx, ay = fy[i] * im + gy, az = fz[i] * im + gz;
      const double ux = hdt * ax, uy = hdt * ay, uz = hdt * az;
      const double qx = hdt * tx[i] * iI, qy = hdt * ty[i] * iI, qz = hdt * tz[i] * iI;
      /* two separate half-kicks when fused: bitwise the same as stopping between steps */
      if (two_halves) {
        vx[i] += ux;
        vy[i] += uy;
        vz[i] += uz;
        wx[i] += qx;
        wy[i] += qy;
        wz[i] += qz;
      }
      vx[i] += ux;
      vy[i] += uy;
      vz[i] += uz;
      wx[i] += qx;
      wy[i] += qy;
      wz[i] += qz;
      x[i] += dt * vx[i];
      y[i] += dt * vy[i];
      z[i] += dt * vz[i];
      px[i] = ux;
      py[i] = uy;
      pz[i] = uz;
      const double ddx = x[i] - x0[i], ddy = y[i] - y0[i], ddz = z[i] - z0[i];
      /* particles added since the build are watched by sf_nbr_added_touch instead */
      const double e = (ddx * ddx + ddy * ddy + ddz * ddz) - (i < nq ? lim2[hq[i]] : HUGE_VAL);
      if (e > emax) emax = e;
      if (e > 0.0) { /* rare: remember it for an in-place re-listing (src/nbr/nbr_relist.c) */
        nover++;
        int64_t slot;
#pragma omp atomic capture
        slot = nidx++;
        if (slot < SF_RELIST_MAX) over_idx[slot] = (int32_t)i;
      }
    }
    fx[i] = fy[i] = fz[i] = 0.0;
    tx[i] = ty[i] = tz[i] = 0.0;
    if (ka)
      sf_kin32_row(ka + 8 * i, kb + 4 * i, vx[i], vy[i], vz[i], px[i], py[i], pz[i], wx[i], wy[i], wz[i], r[i],
                   invm[i]);
  }
  if (ka) sim->kin32.fresh = 1;
  sf_nbr_note_excess(sim->nbr, emax);
  sim->nover = nover;
}

void sf_integrate_kick(sf_sim *sim) {
  const double kick = 0.5 * sim->dt;
  sf_particles *p = &sim->p;
  const size_t n = p->n;
  const double gx = sim->g[0], gy = sim->g[1], gz = sim->g[2];
  double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  const double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  const double *restrict invm = p->invm, *restrict invI = p->invI;
  const uint8_t *restrict fl = p->flags;
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    if (fl[i] & SF_PFLAG_FIXED) continue;
    const double im = invm[i], iI = invI[i];
    vx[i] += kick * (fx[i] * im + gx);
    vy[i] += kick * (fy[i] * im + gy);
    vz[i] += kick * (fz[i] * im + gz);
    wx[i] += kick * tx[i] * iI;
    wy[i] += kick * ty[i] * iI;
    wz[i] += kick * tz[i] * iI;
  }
}

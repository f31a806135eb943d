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
 * acceleration here, not as a force.
 *
 * Within a sf_sim_run call the force pass usually does the next step's kick-drift itself, slab
 * by slab as each slab's forces are complete (forces.c, sf_integrate_kick_drift_part): the
 * same operations on each particle, so the same bits; sf_integrate_kick_drift is the separate
 * pass for the other steps. */
#include <math.h>
#include <omp.h>

#include "dem_internal.h"

/* Particles [i0, i1) of the kick-drift, at most SF_DRIFT_BLOCK of them: integrates the free
 * ones, zeroes every accumulator and stores each particle's excess e (-inf when fixed). Branch
 * free (a fixed particle's values are computed and then not stored: selects), so that GCC
 * vectorises it; a function of its own rather than the body of the OpenMP loop, because GCC
 * drops restrict from the pointers an outlined parallel region captures. The same operations in
 * the same order as one particle at a time, so the same bits. */
#define SF_DRIFT_BLOCK 256
static inline __attribute__((always_inline)) void kick_drift_block(sf_sim *sim, size_t i0, size_t i1,
                                                                   const int two_halves, const int listed,
                                                                   double *restrict eb) {
  sf_particles *p = &sim->p;
  const double dt = sim->dt, hdt = 0.5 * sim->dt;
  const double gx = sim->g[0], gy = sim->g[1], gz = sim->g[2];
  double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z;
  double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict invm = p->invm, *restrict r = p->r;
  const float *restrict x0 = p->x0, *restrict y0 = p->y0, *restrict z0 = p->z0;
  const uint8_t *restrict fl = p->flags;
  const sf_nbr_limits lim = sf_nbr_limits_view(sim->nbr);
  const uint8_t *restrict hq = lim.q;
  const double *restrict lim2 = lim.lim2;
#pragma omp simd
  for (size_t i = i0; i < i1; i++) {
    const int freep = !(fl[i] & (SF_PFLAG_FIXED | SF_PFLAG_DEFER)), keep = (fl[i] & SF_PFLAG_DEFER) != 0;
    const double im = invm[i], iI = sf_inv_inertia(im, r[i]);
    const double ax = fx[i] * im + gx, ay = fy[i] * im + gy, az = fz[i] * im + gz;
    const double ux = hdt * ax, uy = hdt * ay, uz = hdt * az;
    const double qx = hdt * tx[i] * iI, qy = hdt * ty[i] * iI, qz = hdt * tz[i] * iI;
    /* two separate half-kicks when fused: bitwise the same as stopping between steps */
    const double vx1 = two_halves ? vx[i] + ux : vx[i], vy1 = two_halves ? vy[i] + uy : vy[i];
    const double vz1 = two_halves ? vz[i] + uz : vz[i], wx1 = two_halves ? wx[i] + qx : wx[i];
    const double wy1 = two_halves ? wy[i] + qy : wy[i], wz1 = two_halves ? wz[i] + qz : wz[i];
    const double vx2 = vx1 + ux, vy2 = vy1 + uy, vz2 = vz1 + uz;
    const double xn = x[i] + dt * vx2, yn = y[i] + dt * vy2, zn = z[i] + dt * vz2;
    const double ddx = xn - x0[i], ddy = yn - y0[i], ddz = zn - z0[i];
    /* particles added since the build are watched by sf_nbr_added_touch instead */
    const double e = (ddx * ddx + ddy * ddy + ddz * ddz) - (listed ? lim2[hq[i]] : HUGE_VAL);
    vx[i] = freep ? vx2 : vx[i];
    vy[i] = freep ? vy2 : vy[i];
    vz[i] = freep ? vz2 : vz[i];
    wx[i] = freep ? wx1 + qx : wx[i];
    wy[i] = freep ? wy1 + qy : wy[i];
    wz[i] = freep ? wz1 + qz : wz[i];
    x[i] = freep ? xn : x[i];
    y[i] = freep ? yn : y[i];
    z[i] = freep ? zn : z[i];
    px[i] = freep ? ux : px[i];
    py[i] = freep ? uy : py[i];
    pz[i] = freep ? uz : pz[i];
    eb[i - i0] = freep ? e : -HUGE_VAL;
    /* a deferred particle (a fused pass, forces.c) keeps its sums for the forces still to come */
    fx[i] = keep ? fx[i] : 0.0;
    fy[i] = keep ? fy[i] : 0.0;
    fz[i] = keep ? fz[i] : 0.0;
    tx[i] = keep ? tx[i] : 0.0;
    ty[i] = keep ? ty[i] : 0.0;
    tz[i] = keep ? tz[i] : 0.0;
  }
}

/* kick_drift_block on [a, b) with its two flags as constants, so each variant is compiled on its own */
static void kick_drift_span(sf_sim *sim, size_t a, size_t b, int two_halves, int listed, double *restrict eb) {
  if (a >= b) return;
  if (two_halves)
    listed ? kick_drift_block(sim, a, b, 1, 1, eb) : kick_drift_block(sim, a, b, 1, 0, eb);
  else
    listed ? kick_drift_block(sim, a, b, 0, 1, eb) : kick_drift_block(sim, a, b, 0, 0, eb);
}

/* Particles [i0, i1) of the kick-drift in blocks: kick_drift_block, then the largest excess
 * (returned) and the particles beyond their half-skins from the block's excesses (added to
 * *nover_out, the first SF_RELIST_MAX of all threads into over_idx by the shared *nidx), and
 * the mixed-precision law's operand rows. */
static double kick_drift_range(sf_sim *sim, size_t i0, size_t i1, int two_halves, int64_t *nover_out, int64_t *nidx) {
  const sf_particles *p = &sim->p;
  float *ka = sim->precision == SF_PRECISION_MIXED ? sim->kin32.a : NULL;
  const size_t nq = sf_nbr_limits_view(sim->nbr).n;
  double emax = -HUGE_VAL, eb[SF_DRIFT_BLOCK];
  int64_t nover = 0;
  for (size_t b0 = i0; b0 < i1; b0 += SF_DRIFT_BLOCK) {
    const size_t b1 = b0 + SF_DRIFT_BLOCK < i1 ? b0 + SF_DRIFT_BLOCK : i1;
    /* [b0, m) were in the last build; [m, b1) were added since (no budget) */
    const size_t m = nq < b0 ? b0 : (nq > b1 ? b1 : nq);
    kick_drift_span(sim, b0, m, two_halves, 1, eb);
    kick_drift_span(sim, m, b1, two_halves, 0, eb + (m - b0));
    for (size_t i = b0; i < b1; i++) {
      const double e = eb[i - b0];
      if (e > emax) emax = e;
      if (e > 0.0) { /* rare: remember it for an in-place re-listing (src/nbr/nbr_relist.c) */
        nover++;
        int64_t slot;
#pragma omp atomic capture
        slot = (*nidx)++;
        if (slot < SF_RELIST_MAX) sim->over_idx[slot] = (int32_t)i;
      }
    }
    /* the mixed-precision law's operand rows (the same values kin32_fill in forces.c would
     * write), block by block while the block's values are in L1 */
    if (ka)
      for (size_t i = b0; i < b1; i++)
        sf_kin32_row(ka + 8 * i, sim->kin32.b + 4 * i, p->vx[i], p->vy[i], p->vz[i], p->px[i], p->py[i], p->pz[i],
                     p->wx[i], p->wy[i], p->wz[i], p->r[i], p->invm[i]);
  }
  *nover_out += nover;
  return emax;
}

void sf_integrate_kick_drift_part(sf_sim *sim, size_t i0, size_t i1, double *emax, int64_t *nover, int64_t *nidx) {
  const double e = kick_drift_range(sim, i0, i1, 1, nover, nidx);
  if (e > *emax) *emax = e;
}

void sf_integrate_kick_drift(sf_sim *sim, int two_halves) {
  const size_t n = sim->p.n;
  double emax = -HUGE_VAL;
  int64_t nover = 0, nidx = 0;
#pragma omp parallel reduction(max : emax) reduction(+ : nover) if (n >= SF_PAR_MIN)
  {
    const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
    size_t i0 = n * t / nt, i1 = n * (t + 1) / nt, j0 = 0, j1 = 0;
    if (sim->thr_n == (int)nt && sim->thr_part[nt] <= n) {
      /* the particles of its slabs (forces.c), and to the master thread those added since the
       * build: it adds them and watches them (the feed, sf_nbr_added_touch) */
      i0 = sim->thr_part[t];
      i1 = sim->thr_part[t + 1];
      if (t == 0) j0 = sim->thr_part[nt], j1 = n;
    }
    double e = kick_drift_range(sim, i0, i1, two_halves, &nover, &nidx);
    if (j1 > j0) e = fmax(e, kick_drift_range(sim, j0, j1, two_halves, &nover, &nidx));
    if (e > emax) emax = e;
  }
  if (sim->precision == SF_PRECISION_MIXED) sim->kin32.fresh = 1;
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
  const double *restrict invm = p->invm, *restrict r = p->r;
  const uint8_t *restrict fl = p->flags;
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    if (fl[i] & SF_PFLAG_FIXED) continue;
    const double im = invm[i], iI = sf_inv_inertia(im, r[i]);
    vx[i] += kick * (fx[i] * im + gx);
    vy[i] += kick * (fy[i] * im + gy);
    vz[i] += kick * (fz[i] * im + gz);
    wx[i] += kick * tx[i] * iI;
    wy[i] += kick * ty[i] * iI;
    wz[i] += kick * tz[i] * iI;
  }
}

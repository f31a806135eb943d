/* Force evaluation: particle-particle contacts over the half neighbour list and
 * particle-wall contacts over the wall candidate list.
 *
 * Race freedom without atomics or per-thread buffers: the neighbour build cuts x into slabs
 * at least one cutoff wide, so pair (i, j) listed under i in slab s has j in s-1, s or s+1.
 * Three phases process the slabs with s mod 3 = 0, 1, 2; within a phase the slabs write to
 * disjoint particle ranges and run concurrently. Each slab is handled by one thread in index
 * order, and the phase order is fixed, so every particle's force is summed in the same order
 * for any number of threads: results are bitwise independent of the thread count.
 *
 * The contact law itself is sf_contact_eval in contact_kernel.h (shared by all backends). */
#include <math.h>
#include <string.h>

#include "contact_kernel.h"
#include "dem_internal.h"

#define SF_TOUCH_CHUNK 32

static void slab_forces(sf_sim *sim, int s) {
  sf_particles *p = &sim->p;
  sf_nbr *nb = sim->nbr;
  const double dt = sim->dt;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z;
  const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict r = p->r, *restrict invm = p->invm;
  const uint8_t *restrict sp = p->species;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  const int32_t *restrict off = nb->off;
  const uint32_t *restrict jl = nb->jl;
  double *restrict hist = nb->hist;
  const int nspec = sim->nspecies;
  int64_t ncontact = 0;

  const int32_t i0 = nb->slab_start[s], i1 = nb->slab_start[s + 1];
  for (int32_t i = i0; i < i1; i++) {
    const double xi = x[i], yi = y[i], zi = z[i], ri = r[i];
    const double vxi = vx[i], vyi = vy[i], vzi = vz[i];
    const double pxi = px[i], pyi = py[i], pzi = pz[i];
    const double swx = ri * wx[i], swy = ri * wy[i], swz = ri * wz[i];
    const double imi = invm[i];
    const sf_pairp *pprow = sim->pairp[sp[i]];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0, txi = 0.0, tyi = 0.0, tzi = 0.0;
    /* Pass 1 over the entries: which pairs touch. Most listed pairs do not, and whether one
     * does is unpredictable, so the test is branch-free: touching entries are compacted into
     * a small buffer, the springs of the others are cleared. Pass 2 evaluates the contacts. */
    for (int32_t kb = off[i]; kb < off[i + 1]; kb += SF_TOUCH_CHUNK) {
      const int32_t ke = kb + SF_TOUCH_CHUNK < off[i + 1] ? kb + SF_TOUCH_CHUNK : off[i + 1];
      int32_t tk[SF_TOUCH_CHUNK];
      double tr2[SF_TOUCH_CHUNK];
      int nt = 0;
      for (int32_t k = kb; k < ke; k++) {
        const uint32_t e = jl[k];
        const uint32_t j = e & SF_NBR_INDEX_MASK;
        const double *sh = nb->shift[e >> SF_NBR_CODE_SHIFT];
        const double dx = xi - x[j] - sh[0], dy = yi - y[j] - sh[1], dz = zi - z[j] - sh[2];
        const double rs = ri + r[j];
        const double r2 = dx * dx + dy * dy + dz * dz;
        const int touch = r2 < rs * rs;
        const double keep = touch ? 1.0 : 0.0;
        double *h = hist + 3 * (size_t)k;
        h[0] *= keep;
        h[1] *= keep;
        h[2] *= keep;
        tk[nt] = k;
        tr2[nt] = r2;
        nt += touch;
      }
      for (int t = 0; t < nt; t++) {
        const int32_t k = tk[t];
        const uint32_t e = jl[k];
        const uint32_t j = e & SF_NBR_INDEX_MASK;
        const double *sh = nb->shift[e >> SF_NBR_CODE_SHIFT];
        sf_kin kin;
        kin.invm = imi + invm[j];
        if (kin.invm == 0.0) continue; /* two fixed particles */
        kin.dx = xi - x[j] - sh[0];
        kin.dy = yi - y[j] - sh[1];
        kin.dz = zi - z[j] - sh[2];
        const double rj = r[j];
        kin.rsum = ri + rj;
        kin.vx = vxi - vx[j];
        kin.vy = vyi - vy[j];
        kin.vz = vzi - vz[j];
        kin.px = pxi - px[j];
        kin.py = pyi - py[j];
        kin.pz = pzi - pz[j];
        kin.sx = swx + rj * wx[j];
        kin.sy = swy + rj * wy[j];
        kin.sz = swz + rj * wz[j];
        const double rinv = 1.0 / sqrt(tr2[t]);
        const double rr = tr2[t] * rinv;
        double f[3], tq[3];
        sf_contact_eval(&kin, kin.dx * rinv, kin.dy * rinv, kin.dz * rinv, kin.rsum - rr, &pprow[sp[j]], dt,
                        hist + 3 * (size_t)k, f, tq);
        fxi += f[0];
        fyi += f[1];
        fzi += f[2];
        txi += ri * tq[0];
        tyi += ri * tq[1];
        tzi += ri * tq[2];
        fx[j] -= f[0];
        fy[j] -= f[1];
        fz[j] -= f[2];
        tx[j] += rj * tq[0];
        ty[j] += rj * tq[1];
        tz[j] += rj * tq[2];
      }
      ncontact += nt;
    }
    fx[i] += fxi;
    fy[i] += fyi;
    fz[i] += fzi;
    tx[i] += txi;
    ty[i] += tyi;
    tz[i] += tzi;
  }
  nb->slab_contacts[s] = ncontact;
  (void)nspec;

  /* walls: candidates of this slab's particles, in particle order */
  double *wf = nb->slab_wallf + (size_t)s * SF_MAX_WALLS * 3;
  memset(wf, 0, (size_t)sim->nwalls * 3 * sizeof(double));
  int64_t nwc = 0;
  for (int32_t k = nb->wslab_start[s]; k < nb->wslab_start[s + 1]; k++) {
    const int32_t i = nb->wi[k];
    const int w = nb->ww[k];
    const sf_wall *wl = &sim->walls[w];
    double *h = nb->wh + 3 * (size_t)k;
    int inside;
    const double d = sf_wall_distance(wl, x[i], y[i], z[i], &inside);
    const double delta = r[i] - d;
    if (!inside || delta <= 0.0 || invm[i] == 0.0) {
      h[0] = h[1] = h[2] = 0.0;
      continue;
    }
    sf_kin kin;
    kin.dx = kin.dy = kin.dz = 0.0;
    kin.vx = vx[i];
    kin.vy = vy[i];
    kin.vz = vz[i];
    kin.px = px[i];
    kin.py = py[i];
    kin.pz = pz[i];
    kin.sx = r[i] * wx[i];
    kin.sy = r[i] * wy[i];
    kin.sz = r[i] * wz[i];
    kin.rsum = r[i];
    kin.invm = invm[i];
    double f[3], tq[3];
    sf_contact_eval(&kin, wl->n[0], wl->n[1], wl->n[2], delta, &sim->wallp[w], dt, h, f, tq);
    fx[i] += f[0];
    fy[i] += f[1];
    fz[i] += f[2];
    tx[i] += r[i] * tq[0];
    ty[i] += r[i] * tq[1];
    tz[i] += r[i] * tq[2];
    wf[3 * w] -= f[0];
    wf[3 * w + 1] -= f[1];
    wf[3 * w + 2] -= f[2];
    nwc++;
    if (wl->sticking) sf_particle_set_fixed(p, (size_t)i);
  }
  nb->slab_wcontacts[s] = nwc;
}

void sf_forces_compute(sf_sim *sim) {
  sf_nbr *nb = sim->nbr;
  const int nslab = nb->nslab;
  for (int phase = 0; phase < 3; phase++) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int s = phase; s < nslab; s += 3) slab_forces(sim, s);
  }
  int64_t nc = 0, nwc = 0;
  for (int w = 0; w < sim->nwalls; w++) sim->walls[w].force[0] = sim->walls[w].force[1] = sim->walls[w].force[2] = 0.0;
  for (int s = 0; s < nslab; s++) {
    nc += nb->slab_contacts[s];
    nwc += nb->slab_wcontacts[s];
    const double *wf = nb->slab_wallf + (size_t)s * SF_MAX_WALLS * 3;
    for (int w = 0; w < sim->nwalls; w++)
      for (int d = 0; d < 3; d++) sim->walls[w].force[d] += wf[3 * w + d];
  }
  sim->contacts = nc;
  sim->wall_contacts = nwc;
}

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

/* Touching contacts are evaluated in batches: a scan over the list entries finds the touching
 * pairs (branch-free; the springs of the others are cleared), a gather copies their
 * kinematics into struct-of-arrays buffers, one straight-line loop evaluates the contact law
 * for the whole batch (which the compiler vectorises), and a scatter adds the forces and
 * torques in list order. The order of every addition is fixed, so results stay independent of
 * the thread count. */
#define SF_BATCH 64

typedef struct sf_cbatch {
  double dx[SF_BATCH], dy[SF_BATCH], dz[SF_BATCH], r2[SF_BATCH], rsum[SF_BATCH], invm[SF_BATCH];
  double vx[SF_BATCH], vy[SF_BATCH], vz[SF_BATCH], px[SF_BATCH], py[SF_BATCH], pz[SF_BATCH];
  double sx[SF_BATCH], sy[SF_BATCH], sz[SF_BATCH], hx[SF_BATCH], hy[SF_BATCH], hz[SF_BATCH];
  double kfac[SF_BATCH], gfac[SF_BATCH], kt[SF_BATCH], gt[SF_BATCH], mu[SF_BATCH], ikt[SF_BATCH];
  double fx[SF_BATCH], fy[SF_BATCH], fz[SF_BATCH], qx[SF_BATCH], qy[SF_BATCH], qz[SF_BATCH];
  int32_t i[SF_BATCH], k[SF_BATCH];
  uint32_t j[SF_BATCH];
  int n;
} sf_cbatch;

/* The contact law over a batch: every lane runs sf_contact_eval on its own data. */
static void batch_eval(sf_cbatch *restrict b, double dt) {
  const int n = b->n;

  for (int c = 0; c < n; c++) {
    sf_kin kin;
    kin.dx = b->dx[c];
    kin.dy = b->dy[c];
    kin.dz = b->dz[c];
    kin.vx = b->vx[c];
    kin.vy = b->vy[c];
    kin.vz = b->vz[c];
    kin.px = b->px[c];
    kin.py = b->py[c];
    kin.pz = b->pz[c];
    kin.sx = b->sx[c];
    kin.sy = b->sy[c];
    kin.sz = b->sz[c];
    kin.rsum = b->rsum[c];
    kin.invm = b->invm[c];
    sf_pairp pp;
    pp.kfac = b->kfac[c];
    pp.gfac = b->gfac[c];
    pp.kt = b->kt[c];
    pp.gt = b->gt[c];
    pp.mu = b->mu[c];
    pp.ikt = b->ikt[c];
    const double rinv = 1.0 / sqrt(b->r2[c]);
    const double rr = b->r2[c] * rinv;
    double h[3] = {b->hx[c], b->hy[c], b->hz[c]}, f[3], tq[3];
    sf_contact_eval(&kin, kin.dx * rinv, kin.dy * rinv, kin.dz * rinv, kin.rsum - rr, &pp, dt, h, f, tq);
    b->hx[c] = h[0];
    b->hy[c] = h[1];
    b->hz[c] = h[2];
    b->fx[c] = f[0];
    b->fy[c] = f[1];
    b->fz[c] = f[2];
    b->qx[c] = tq[0];
    b->qy[c] = tq[1];
    b->qz[c] = tq[2];
  }
}

/* Gather, evaluate and scatter the batch. */
static void batch_flush(sf_sim *sim, sf_cbatch *restrict b) {
  sf_particles *p = &sim->p;
  sf_nbr *nb = sim->nbr;
  const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict r = p->r, *restrict invm = p->invm;
  const uint8_t *restrict sp = p->species;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  double *restrict hist = nb->hist;
  const int m = b->n;
  for (int c = 0; c < m; c++) {
    const int32_t i = b->i[c], k = b->k[c];
    const uint32_t j = b->j[c];
    const double im = invm[i] + invm[j];
    const double ri = r[i], rj = r[j];
    b->rsum[c] = ri + rj;
    b->vx[c] = vx[i] - vx[j];
    b->vy[c] = vy[i] - vy[j];
    b->vz[c] = vz[i] - vz[j];
    b->px[c] = px[i] - px[j];
    b->py[c] = py[i] - py[j];
    b->pz[c] = pz[i] - pz[j];
    b->sx[c] = ri * wx[i] + rj * wx[j];
    b->sy[c] = ri * wy[i] + rj * wy[j];
    b->sz[c] = ri * wz[i] + rj * wz[j];
    const double *h = hist + 3 * (size_t)k;
    b->hx[c] = h[0];
    b->hy[c] = h[1];
    b->hz[c] = h[2];
    const sf_pairp *pp = &sim->pairp[sp[i]][sp[j]];
    /* two fixed particles (one just stuck): a lane with zero stiffness, damping and friction */
    const int ok = im > 0.0;
    b->invm[c] = ok ? im : 1.0;
    b->kfac[c] = ok ? pp->kfac : 0.0;
    b->gfac[c] = ok ? pp->gfac : 0.0;
    b->kt[c] = pp->kt;
    b->gt[c] = pp->gt;
    b->mu[c] = ok ? pp->mu : 0.0;
    b->ikt[c] = pp->ikt;
  }
  batch_eval(b, sim->dt);
  for (int c = 0; c < m; c++) {
    const int32_t i = b->i[c];
    const uint32_t j = b->j[c];
    const double ri = r[i], rj = r[j];
    fx[i] += b->fx[c];
    fy[i] += b->fy[c];
    fz[i] += b->fz[c];
    fx[j] -= b->fx[c];
    fy[j] -= b->fy[c];
    fz[j] -= b->fz[c];
    tx[i] += ri * b->qx[c];
    ty[i] += ri * b->qy[c];
    tz[i] += ri * b->qz[c];
    tx[j] += rj * b->qx[c];
    ty[j] += rj * b->qy[c];
    tz[j] += rj * b->qz[c];
    double *h = hist + 3 * (size_t)b->k[c];
    h[0] = b->hx[c];
    h[1] = b->hy[c];
    h[2] = b->hz[c];
  }
  b->n = 0;
}

static void slab_forces(sf_sim *sim, int s) {
  sf_particles *p = &sim->p;
  sf_nbr *nb = sim->nbr;
  const double dt = sim->dt;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z;
  const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict r = p->r, *restrict invm = p->invm;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  const int32_t *restrict off = nb->off;
  const uint32_t *restrict jl = nb->jl;
  double *restrict hist = nb->hist;
  uint8_t *restrict tflag = nb->tflag;
  int64_t ncontact = 0;
  sf_cbatch batch;
  sf_cbatch *b = &batch;
  b->n = 0;

  const int32_t i0 = nb->slab_start[s], i1 = nb->slab_start[s + 1];
  for (int32_t i = i0; i < i1; i++) {
    const double xi = x[i], yi = y[i], zi = z[i], ri = r[i];
    for (int32_t k = off[i]; k < off[i + 1]; k++) {
      const uint32_t e = jl[k];
      const uint32_t j = e & SF_NBR_INDEX_MASK;
      const double *sh = nb->shift[e >> SF_NBR_CODE_SHIFT];
      const double dx = xi - x[j] - sh[0], dy = yi - y[j] - sh[1], dz = zi - z[j] - sh[2];
      const double rs = ri + r[j];
      const double r2 = dx * dx + dy * dy + dz * dz;
      const int touch = r2 < rs * rs;
      if (tflag[k] & !touch) { /* the contact ended: clear its spring (rare, predictable) */
        double *h = hist + 3 * (size_t)k;
        h[0] = h[1] = h[2] = 0.0;
      }
      tflag[k] = (uint8_t)touch;
      const int c = b->n;
      b->i[c] = i;
      b->j[c] = j;
      b->k[c] = k;
      b->dx[c] = dx;
      b->dy[c] = dy;
      b->dz[c] = dz;
      b->r2[c] = r2;
      b->n = c + touch;
      ncontact += touch;
      if (b->n == SF_BATCH) batch_flush(sim, b);
    }
  }
  if (b->n > 0) batch_flush(sim, b);
  nb->slab_contacts[s] = ncontact;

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
#pragma omp parallel for schedule(dynamic, 1) if (sim->p.n >= SF_PAR_MIN)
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

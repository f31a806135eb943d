/* The contact law over a batch, as one straight-line loop (included by the sf_forces_eval
 * backends forces_eval_scalar.c and forces_eval_avx512.c; forces_eval_avx2.c takes every
 * contact in whole vectors of a padded batch and uses only the shared declarations). */
#ifndef SEGFLUX_FORCES_EVAL_BODY_H
#define SEGFLUX_FORCES_EVAL_BODY_H

#include <math.h>

#include "contact_kernel.h"
#include "forces_internal.h"

/* Contact c's spring h, force f and torque per unit radius tq into batch b (a pair or a wall
 * batch: the same array names). */
#define SF_BATCH_PUT(b, c, h, f, tq) \
  do {                               \
    (b)->hx[c] = (h)[0];             \
    (b)->hy[c] = (h)[1];             \
    (b)->hz[c] = (h)[2];             \
    (b)->fx[c] = (f)[0];             \
    (b)->fy[c] = (f)[1];             \
    (b)->fz[c] = (f)[2];             \
    (b)->qx[c] = (tq)[0];            \
    (b)->qy[c] = (tq)[1];            \
    (b)->qz[c] = (tq)[2];            \
  } while (0)

/* The contact law over a batch: every lane gathers its pair's kinematics straight from the
 * particle arrays (vector gathers), runs sf_contact_eval and stores force, torque per unit
 * radius and spring into the batch. */
/* uniform (a constant): the parameters are the same for every pair, read once instead of
 * gathered per lane (the same values, so the same bits). */
static inline __attribute__((always_inline)) void sf_forces_eval_body(const sf_sim *restrict sim,
                                                                      const sf_pairtab *restrict pt,
                                                                      sf_cbatch *restrict b, const int uniform) {
  const sf_particles *p = &sim->p;
  const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict r = p->r, *restrict invm = p->invm;
  const sf_spring *restrict hist = b->hist;
  const double dt = sim->dt;
  const int n = b->n;
  /* read before the loop: GCC 12 does not vectorise it when they are loaded inside */
  const double kfac0 = pt->kfac[0], gfac0 = pt->gfac[0], kt0 = pt->kt[0], gt0 = pt->gt[0];
  const double mu0 = pt->mu[0], ikt0 = pt->ikt[0];
  for (int c = 0; c < n; c++) {
    const int32_t i = b->i[c], j = b->j[c], k3 = 3 * b->k[c], q = uniform ? 0 : b->pp[c];
    const double im = invm[i] + invm[j];
    /* two fixed particles (one just stuck): a lane with zero stiffness, damping and friction */
    const int ok = im > 0.0;
    const double ri = r[i], rj = r[j];
    sf_kin kin;
    kin.dx = b->dx[c];
    kin.dy = b->dy[c];
    kin.dz = b->dz[c];
    kin.vx = vx[i] - vx[j];
    kin.vy = vy[i] - vy[j];
    kin.vz = vz[i] - vz[j];
    kin.px = px[i] - px[j];
    kin.py = py[i] - py[j];
    kin.pz = pz[i] - pz[j];
    kin.sx = ri * wx[i] + rj * wx[j];
    kin.sy = ri * wy[i] + rj * wy[j];
    kin.sz = ri * wz[i] + rj * wz[j];
    kin.rsum = ri + rj;
    kin.invm = ok ? im : 1.0;
    sf_pairp pp;
    pp.kfac = ok ? (uniform ? kfac0 : pt->kfac[q]) : 0.0;
    pp.gfac = ok ? (uniform ? gfac0 : pt->gfac[q]) : 0.0;
    pp.kt = uniform ? kt0 : pt->kt[q];
    pp.gt = uniform ? gt0 : pt->gt[q];
    pp.mu = ok ? (uniform ? mu0 : pt->mu[q]) : 0.0;
    pp.ikt = uniform ? ikt0 : pt->ikt[q];
    const double rinv = 1.0 / sqrt(b->r2[c]);
    const double rr = b->r2[c] * rinv;
    double h[3] = {hist[k3], hist[k3 + 1], hist[k3 + 2]}, f[3], tq[3];
    sf_contact_eval(&kin, kin.dx * rinv, kin.dy * rinv, kin.dz * rinv, kin.rsum - rr, &pp, dt, h, f, tq);
    SF_BATCH_PUT(b, c, h, f, tq);
  }
}

/* The mixed-precision law over the batch (sf_forces_eval_mixed): each lane reads its
 * pair's two operand rows (sf_kin32), converts the pair geometry and the spring to single
 * precision, runs sf_contact_eval_f and stores spring, force and torque per unit radius into
 * the batch's single-precision arrays. */
static inline __attribute__((always_inline)) void sf_forces_eval_body_f(const sf_sim *restrict sim,
                                                                        const sf_pairtab *restrict pt,
                                                                        sf_cbatch *restrict b, const int uniform) {
  const float *restrict ka = sim->kin32.a, *restrict kb = sim->kin32.b;
  const sf_spring *restrict hist = b->hist;
  const float dt = (float)sim->dt;
  const int n = b->n;
  for (int c = 0; c < n; c++) {
    const int32_t i = b->i[c], j = b->j[c], k3 = 3 * b->k[c], q = uniform ? 0 : b->pp[c];
    const float *restrict ai = ka + 8 * (size_t)i, *restrict aj = ka + 8 * (size_t)j;
    const float *restrict bi = kb + 4 * (size_t)i, *restrict bj = kb + 4 * (size_t)j;
    const float im = ai[7] + aj[7];
    const int ok = im > 0.0f;
    sf_kin_f kin;
    kin.vx = ai[0] - aj[0];
    kin.vy = ai[1] - aj[1];
    kin.vz = ai[2] - aj[2];
    kin.ux = ai[3] - aj[3];
    kin.uy = ai[4] - aj[4];
    kin.uz = ai[5] - aj[5];
    kin.sx = bi[0] + bj[0];
    kin.sy = bi[1] + bj[1];
    kin.sz = bi[2] + bj[2];
    kin.rsum = ai[6] + aj[6];
    kin.invm = ok ? im : 1.0f;
    sf_pairp_f pp;
    pp.kfac = ok ? pt->kfac_f[q] : 0.0f;
    pp.gfac = ok ? pt->gfac_f[q] : 0.0f;
    pp.kt = pt->kt_f[q];
    pp.gt = pt->gt_f[q];
    pp.mu = ok ? pt->mu_f[q] : 0.0f;
    pp.ikt = pt->ikt_f[q];
    const float r2 = (float)b->r2[c];
    const float rinv = 1.0f / sqrtf(r2);
    const float rr = r2 * rinv;
    const float dx = (float)b->dx[c], dy = (float)b->dy[c], dz = (float)b->dz[c];
    float h[3] = {hist[k3], hist[k3 + 1], hist[k3 + 2]}, f[3], tq[3];
    sf_contact_eval_f(&kin, dx * rinv, dy * rinv, dz * rinv, kin.rsum - rr, &pp, dt, h, f, tq);
    b->hxf[c] = h[0];
    b->hyf[c] = h[1];
    b->hzf[c] = h[2];
    b->fxf[c] = f[0];
    b->fyf[c] = f[1];
    b->fzf[c] = f[2];
    b->qxf[c] = tq[0];
    b->qyf[c] = tq[1];
    b->qzf[c] = tq[2];
  }
}

/* The wall law over the contacts of a wall batch (sf_forces_eval_walls), one at a
 * time: the kinematics of particle i against a wall at rest. */
static inline void sf_forces_eval_walls_body(const sf_sim *restrict sim, const sf_spring *restrict hist,
                                             sf_wbatch *restrict b) {
  const sf_particles *p = &sim->p;
  for (int c = 0; c < b->n; c++) {
    const int32_t i = b->i[c], w = b->w[c], k3 = 3 * b->k[c];
    const sf_wall *wall = &sim->walls[w];
    sf_kin kin;
    kin.dx = kin.dy = kin.dz = 0.0;
    kin.vx = p->vx[i];
    kin.vy = p->vy[i];
    kin.vz = p->vz[i];
    kin.px = p->px[i];
    kin.py = p->py[i];
    kin.pz = p->pz[i];
    kin.sx = p->r[i] * p->wx[i];
    kin.sy = p->r[i] * p->wy[i];
    kin.sz = p->r[i] * p->wz[i];
    kin.rsum = p->r[i];
    kin.invm = p->invm[i];
    double h[3] = {hist[k3], hist[k3 + 1], hist[k3 + 2]}, f[3], tq[3];
    sf_contact_eval(&kin, wall->n[0], wall->n[1], wall->n[2], b->delta[c], &sim->wallp[w], sim->dt, h, f, tq);
    SF_BATCH_PUT(b, c, h, f, tq);
  }
}

#endif

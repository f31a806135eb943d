/* Force evaluation: particle-particle contacts over the half neighbour list and
 * particle-wall contacts over the wall candidate list, then over the extra lists of the
 * particles re-listed since the build (src/nbr/nbr_relist.c), serially.
 *
 * Race freedom without atomics or per-thread buffers: the neighbour build cuts x into slabs
 * at least one cutoff wide, so pair (i, j) listed under i in slab s has j in s-1, s or s+1.
 * Three phases process the slabs with s mod 3 = 0, 1, 2; within a phase the slabs write to
 * disjoint particle ranges and run concurrently. Each slab is handled by one thread in index
 * order, and the phase order is fixed, so every particle's force is summed in the same order
 * for any number of threads: results are bitwise independent of the thread count. The phases
 * need no barrier: a slab waits only for the slabs within two of it of an earlier phase
 * (slab_wait), so the threads move on to the next phase's slabs away from the last ones still
 * running.
 *
 * Which thread takes which slab does not change the bits, but it decides where the data live:
 * each thread keeps a contiguous range of slabs (slab_split) that should take it as long as
 * the others theirs: work (list entries, wall entries, particles) times the thread's measured
 * seconds per unit of work, since the host may slow one vCPU down; the split moves only when
 * the predicted times differ by more than 4 %. The kick-drift (integrate.c) gives each thread
 * the same particles, so from step to step a particle's data stay in the caches of one core
 * (the particles added since the build go to the master thread, which adds and watches them).
 * Slabs claimed from a shared counter, as before, moved about
 * half of all particle data between the cores every step: on a 2-vCPU AMD EPYC VM that made
 * the 2-thread kick-drift slower than the 1-thread one and the force pass only 1.3x faster
 * (bench/README.md, session 14).
 *
 * The contact law itself is sf_contact_eval in contact_kernel.h (shared by all backends). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "contact_kernel.h"
#include "forces_internal.h"

/* Touching contacts are evaluated in batches: a scan over the list entries finds the touching
 * pairs (branch-free; the springs of the others are cleared) and appends them to
 * struct-of-arrays buffers (sf_forces_scan: forces_scan_scalar.c, or forces_scan_avx2.c or
 * forces_scan_avx512.c vectorised by hand, the same operations in the same order), one
 * straight-line loop evaluates the contact law for the whole batch (sf_forces_eval:
 * forces_eval_scalar.c and forces_eval_avx512.c, where the compiler may vectorise the loop of
 * forces_eval_body.h with gathers, or forces_eval_avx2.c, 4 contacts at a time by hand), and
 * a scatter adds the forces and torques in list order. The order of every addition is fixed,
 * so results stay independent of the thread count.
 *
 * The per-species-pair parameters are packed once at setup (sf_forces_setup) into flat
 * tables that the batch loop gathers like the particle data. */

/* The scatter of an evaluated batch in batch order: forces, torques (per unit radius times
 * each particle's radius) and springs. With mixed (a constant), the law's single-precision
 * results are read and widened to double as they are added or stored. */
static inline __attribute__((always_inline)) void scatter(sf_sim *sim, sf_cbatch *restrict b, const int mixed) {
  sf_particles *p = &sim->p;
  const double *restrict r = p->r;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  sf_spring *restrict hist = b->hist;
  const int m = b->n;
  for (int c = 0; c < m; c++) {
    const int32_t i = b->i[c], j = b->j[c];
    const double ri = r[i], rj = r[j];
    const double gx = mixed ? b->fxf[c] : b->fx[c], gy = mixed ? b->fyf[c] : b->fy[c];
    const double gz = mixed ? b->fzf[c] : b->fz[c];
    const double qx = mixed ? b->qxf[c] : b->qx[c], qy = mixed ? b->qyf[c] : b->qy[c];
    const double qz = mixed ? b->qzf[c] : b->qz[c];
    fx[i] += gx;
    fy[i] += gy;
    fz[i] += gz;
    fx[j] -= gx;
    fy[j] -= gy;
    fz[j] -= gz;
    tx[i] += ri * qx;
    ty[i] += ri * qy;
    tz[i] += ri * qz;
    tx[j] += rj * qx;
    ty[j] += rj * qy;
    tz[j] += rj * qz;
    sf_spring *h = hist + 3 * (size_t)b->k[c]; /* rounded once, as stored (sf_spring) */
    h[0] = mixed ? b->hxf[c] : (sf_spring)b->hx[c];
    h[1] = mixed ? b->hyf[c] : (sf_spring)b->hy[c];
    h[2] = mixed ? b->hzf[c] : (sf_spring)b->hz[c];
  }
  b->n = 0;
}

void sf_forces_flush(sf_sim *sim, sf_cbatch *restrict b) {
  if (!sim->pairtab.uniform) { /* the species pairs, for the law's parameter gathers */
    const uint8_t *restrict sp = sim->p.species;
    for (int c = 0; c < b->n; c++) b->pp[c] = SF_MAX_SPECIES * sp[b->i[c]] + sp[b->j[c]];
  }
  if (sim->precision == SF_PRECISION_MIXED) {
    sf_forces_eval_mixed(sim, &sim->pairtab, b);
    scatter(sim, b, 1);
  } else {
    sf_forces_eval(sim, &sim->pairtab, b);
    scatter(sim, b, 0);
  }
}

/* The operand rows of the mixed-precision law (sf_kin32), grown with the particle store. */
sf_status sf_forces_reserve(sf_sim *sim) {
  sf_kin32 *k = &sim->kin32;
  const size_t n = sim->p.n > 0 ? sim->p.n : 1;
  if (k->a && k->cap >= n) return SF_OK;
  const size_t cap = n + n / 2;
  float *a = NULL, *b = NULL;
  if (posix_memalign((void **)&a, 64, cap * 8 * sizeof(float)) != 0 ||
      posix_memalign((void **)&b, 64, cap * 4 * sizeof(float)) != 0) {
    free(a);
    return SF_ERROR(SF_ENOMEM, "out of memory for the single-precision kinematics of %zu particles", cap);
  }
  free(k->a);
  free(k->b);
  k->a = a;
  k->b = b;
  k->cap = cap;
  return SF_OK;
}

void sf_forces_release(sf_sim *sim) {
  free(sim->kin32.a);
  free(sim->kin32.b);
  memset(&sim->kin32, 0, sizeof sim->kin32);
  free(sim->slab_done);
  free(sim->slab_order);
  free(sim->thr_slab);
  free(sim->thr_part);
  free(sim->thr_busy);
  free(sim->thr_rate);
  free(sim->thr_work);
  sim->thr_busy = sim->thr_rate = sim->thr_work = NULL;
  sim->slab_done = NULL;
  sim->slab_order = NULL;
  sim->thr_slab = NULL;
  sim->thr_part = NULL;
  sim->thr_n = sim->thr_cap = 0;
  sim->slab_done_cap = 0;
}

/* Fill the operand rows from the double-precision state (when the drift has not: at set-up
 * and after a rebuild, which reorders the particles). */
static void kin32_fill(sf_sim *sim) {
  const sf_particles *p = &sim->p;
  const size_t n = p->n;
  float *restrict a = sim->kin32.a, *restrict b = sim->kin32.b;
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++)
    sf_kin32_row(a + 8 * i, b + 4 * i, p->vx[i], p->vy[i], p->vz[i], p->px[i], p->py[i], p->pz[i], p->wx[i], p->wy[i],
                 p->wz[i], p->r[i], p->invm[i]);
}

/* The wall contacts of wall entries [k0, k1) in order, the walls' reaction into wf (nwalls x 3,
 * zeroed here); returns how many touch. */
static int64_t wall_forces(sf_sim *sim, const sf_nbr_wlist *wl, int32_t k0, int32_t k1, double *wf) {
  sf_particles *p = &sim->p;
  const double dt = sim->dt;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z;
  const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict r = p->r, *restrict invm = p->invm;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  memset(wf, 0, (size_t)sim->nwalls * 3 * sizeof(double));
  int64_t nwc = 0;
  for (int32_t k = k0; k < k1; k++) {
    const int32_t i = wl->wi[k];
    const int w = wl->ww[k];
    const sf_wall *wall = &sim->walls[w];
    sf_spring *hs = wl->wh + 3 * (size_t)k;
    int inside;
    const double d = sf_wall_distance(wall, x[i], y[i], z[i], &inside);
    const double delta = r[i] - d;
    if (!inside || delta <= 0.0 || invm[i] == 0.0) {
      hs[0] = hs[1] = hs[2] = 0.0f;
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
    double h[3] = {hs[0], hs[1], hs[2]}, f[3], tq[3];
    sf_contact_eval(&kin, wall->n[0], wall->n[1], wall->n[2], delta, &sim->wallp[w], dt, h, f, tq);
    for (int a = 0; a < 3; a++) hs[a] = (sf_spring)h[a];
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
    if (wall->sticking) sf_particle_set_fixed(p, (size_t)i);
  }
  return nwc;
}

int64_t sf_forces_scan_rows(sf_sim *sim, const sf_nbr_list *nl, int32_t i0, int32_t i1, sf_cbatch *restrict b) {
  const int32_t *off = nl->off;
  if (nl->li) return sf_forces_scan(sim, nl, off[i0], off[i1], nl->li + off[i0], b);
  int32_t own[SF_SCAN_BLOCK + 16];
  int64_t nc = 0;
  int32_t i = i0;
  while (i < i1) {
    const int32_t k = off[i];
    if (off[i + 1] - k > SF_SCAN_BLOCK) { /* a row longer than a block: in pieces */
      for (int32_t q = 0; q < SF_SCAN_BLOCK; q++) own[q] = i;
      for (int32_t c = k; c < off[i + 1]; c += SF_SCAN_BLOCK)
        nc += sf_forces_scan(sim, nl, c, off[i + 1] - c < SF_SCAN_BLOCK ? off[i + 1] : c + SF_SCAN_BLOCK, own, b);
      i++;
      continue;
    }
    /* whole rows while they fit: each writes 16 copies of its index at its first entry (two
     * vector stores) and more only when longer, so no branch per row to mispredict; the next
     * row overwrites what overshot, the last row's overshoot lands in the 16 spare slots */
    for (; i < i1 && off[i + 1] - k <= SF_SCAN_BLOCK; i++) {
      int32_t *o = own + (off[i] - k);
      for (int t = 0; t < 16; t++) o[t] = i;
      for (int32_t q = 16; q < off[i + 1] - off[i]; q++) o[q] = i;
    }
    nc += sf_forces_scan(sim, nl, k, off[i], own, b);
  }
  return nc;
}

/* Slab s: its particles' pairs (each batch evaluated and scattered in list order), then its
 * wall contacts. */
static void slab_forces(sf_sim *sim, const sf_nbr_list *nl, const sf_nbr_wlist *wl, const sf_nbr_slabs *sl, int s) {
  sf_cbatch batch;
  batch.n = 0;
  batch.hist = nl->hist;
  const int64_t ncontact = sf_forces_scan_rows(sim, nl, sl->start[s], sl->start[s + 1], &batch);
  if (batch.n > 0) sf_forces_flush(sim, &batch);
  sl->contacts[s] = ncontact;
  sl->wcontacts[s] = wall_forces(sim, wl, sl->wstart[s], sl->wstart[s + 1], sl->wallf + (size_t)s * SF_MAX_WALLS * 3);
}

/* The extra pairs and wall entries of the particles re-listed since the build
 * (src/nbr/nbr_relist.c), serially after the slabs, in list order: every particle's sums
 * keep one order whatever the thread count. Adds to the contact counts and wall forces. */
static void extra_forces(sf_sim *sim, int64_t *nc, int64_t *nwc) {
  const sf_nbr_list xl = sf_nbr_extra_pairs(sim->nbr);
  if (xl.nent > 0) {
    sf_cbatch batch;
    batch.n = 0;
    batch.hist = xl.hist;
    *nc += sf_forces_scan_rows(sim, &xl, 0, 1, &batch);
    if (batch.n > 0) sf_forces_flush(sim, &batch);
  }
  const sf_nbr_wlist xw = sf_nbr_extra_walls(sim->nbr);
  if (xw.n > 0) {
    double wf[SF_MAX_WALLS * 3];
    *nwc += wall_forces(sim, &xw, 0, (int32_t)xw.n, wf);
    for (int w = 0; w < sim->nwalls; w++)
      for (int d = 0; d < 3; d++) sim->walls[w].force[d] += wf[3 * w + d];
  }
}

void sf_forces_setup(sf_sim *sim) {
  sf_pairtab *pt = &sim->pairtab;
  for (int a = 0; a < SF_MAX_SPECIES; a++)
    for (int c = 0; c < SF_MAX_SPECIES; c++) {
      const sf_pairp *q = &sim->pairp[a][c];
      const int k = a * SF_MAX_SPECIES + c;
      pt->kfac[k] = q->kfac;
      pt->gfac[k] = q->gfac;
      pt->kt[k] = q->kt;
      pt->gt[k] = q->gt;
      pt->mu[k] = q->mu;
      pt->ikt[k] = q->ikt;
      pt->kfac_f[k] = (float)q->kfac;
      pt->gfac_f[k] = (float)q->gfac;
      pt->kt_f[k] = (float)q->kt;
      pt->gt_f[k] = (float)q->gt;
      pt->mu_f[k] = (float)q->mu;
      pt->ikt_f[k] = (float)q->ikt;
    }
  pt->uniform = 1;
  for (int a = 0; a < sim->nspecies; a++)
    for (int c = 0; c < sim->nspecies; c++) {
      const int k = a * SF_MAX_SPECIES + c;
      if (pt->kfac[k] != pt->kfac[0] || pt->gfac[k] != pt->gfac[0] || pt->kt[k] != pt->kt[0] ||
          pt->gt[k] != pt->gt[0] || pt->mu[k] != pt->mu[0] || pt->ikt[k] != pt->ikt[0])
        pt->uniform = 0;
    }
}

/* The slab a thread takes t-th in a pass: phase-major (the slabs with s mod 3 = 0 in x order,
 * then 1, then 2). */
static inline int slab_of(int t, int nslab) {
  const int n0 = (nslab + 2) / 3, n1 = (nslab + 1) / 3;
  return t < n0 ? 3 * t : (t < n0 + n1 ? 3 * (t - n0) + 1 : 3 * (t - n0 - n1) + 2);
}

/* Slab s's work for the split: its list entries, wall entries and particles (2 each). */
static double slab_work(const sf_nbr_list *nl, const sf_nbr_slabs *sl, int s) {
  return (double)(nl->off[sl->start[s + 1]] - nl->off[sl->start[s]]) + (double)(sl->wstart[s + 1] - sl->wstart[s]) +
         2.0 * (double)(sl->start[s + 1] - sl->start[s]);
}

/* Room for the per-slab pass stamps and claim order of nslab slabs (fresh stamps hold 0). */
static sf_status slabs_reserve(sf_sim *sim, int nslab) {
  if (nslab <= sim->slab_done_cap) return SF_OK;
  int32_t *d = calloc((size_t)nslab, sizeof *d), *o = calloc((size_t)nslab, sizeof *o);
  if (!d || !o) {
    free(d);
    free(o);
    return SF_ERROR(SF_ENOMEM, "out of memory (%d slabs)", nslab);
  }
  free(sim->slab_done);
  free(sim->slab_order);
  sim->slab_done = d;
  sim->slab_order = o;
  sim->slab_done_cap = nslab;
  return SF_OK;
}

/* Room for the split of nt threads (the rates start unmeasured). */
static sf_status split_reserve(sf_sim *sim, int nt) {
  if (nt + 1 <= sim->thr_cap) return SF_OK;
  const size_t m = (size_t)(nt + 1);
  int *ts = realloc(sim->thr_slab, m * sizeof *ts);
  if (ts) sim->thr_slab = ts;
  size_t *tp = realloc(sim->thr_part, m * sizeof *tp);
  if (tp) sim->thr_part = tp;
  double *tb = realloc(sim->thr_busy, m * sizeof *tb);
  if (tb) sim->thr_busy = tb;
  double *tr = realloc(sim->thr_rate, m * sizeof *tr);
  if (tr) sim->thr_rate = tr;
  double *tw = realloc(sim->thr_work, m * sizeof *tw);
  if (tw) sim->thr_work = tw;
  if (!ts || !tp || !tb || !tr || !tw) return SF_ERROR(SF_ENOMEM, "out of memory (%d threads)", nt);
  for (size_t t = 0; t < m; t++) sim->thr_rate[t] = 0.0;
  sim->thr_cap = nt + 1;
  sim->thr_n = 0;
  return SF_OK;
}

/* Thread t's seconds per unit of work over the team's mean: 1 until every thread is measured. */
static double rel_rate(const sf_sim *sim, int t, int nt) {
  double mean = 0.0;
  for (int u = 0; u < nt; u++) {
    if (!(sim->thr_rate[u] > 0.0)) return 1.0;
    mean += sim->thr_rate[u] / nt;
  }
  return sim->thr_rate[t] / mean;
}

/* After a pass with the split: each thread's seconds per unit of work, smoothed over about
 * twenty passes, so that a core the host slows down gets less work (this VM's two vCPUs were
 * seen to differ for minutes). */
static void rates_update(sf_sim *sim, int nt) {
  for (int t = 0; t < nt; t++) {
    if (!(sim->thr_busy[t] > 0.0) || !(sim->thr_work[t] > 0.0)) continue;
    const double r = sim->thr_busy[t] / sim->thr_work[t];
    sim->thr_rate[t] = sim->thr_rate[t] > 0.0 ? 0.95 * sim->thr_rate[t] + 0.05 * r : r;
  }
}

/* Whether the split of the last pass still holds: the same threads and list, and its threads'
 * predicted times (rate x work) within 4 % of their mean (moving a slab moves its particles'
 * data to the other core: not for noise). */
static int split_holds(const sf_sim *sim, int nt) {
  if (sim->thr_n != nt || sim->thr_build != sim->nrebuild) return 0;
  double tmax = 0.0, tsum = 0.0;
  for (int t = 0; t < nt; t++) {
    const double tt = rel_rate(sim, t, nt) * sim->thr_work[t];
    tmax = tt > tmax ? tt : tmax;
    tsum += tt;
  }
  return tmax <= 1.04 * tsum / nt;
}

/* The split of the slabs among nt threads: contiguous ranges of about equal time (slab work
 * times each thread's rate), so that each thread works on the same particles in the force pass
 * and in the kick-drift (sim->thr_part) from step to step, and their data stay in its core's
 * caches instead of moving between cores as slabs claimed dynamically do. Each thread takes
 * its slabs phase by phase; within a phase it starts at the ends its neighbours wait on (for a
 * thread between two others, or in a periodic box, alternately from both ends). The additions
 * into each particle keep the phase order whatever the split: the same bits for any number of
 * threads. */
static sf_status slab_split(sf_sim *sim, const sf_nbr_list *nl, const sf_nbr_slabs *sl, int nt, int wrap) {
  SF_CHECK(split_reserve(sim, nt));
  if (split_holds(sim, nt)) return SF_OK;
  const int nslab = sl->n;
  double total = 0.0, speed = 0.0;
  for (int s = 0; s < nslab; s++) total += slab_work(nl, sl, s);
  for (int t = 0; t < nt; t++) speed += 1.0 / rel_rate(sim, t, nt);
  const double target = total / speed; /* each thread's time, in units of the mean rate */
  int cut = 0, k = 0;
  for (int t = 0; t < nt; t++) {
    const int c0 = cut;
    const double rt = rel_rate(sim, t, nt);
    double acc = 0.0;
    if (t == nt - 1)
      for (; cut < nslab; cut++) acc += slab_work(nl, sl, cut);
    else
      while (cut < nslab && rt * (acc + 0.5 * slab_work(nl, sl, cut)) < target) acc += slab_work(nl, sl, cut++);
    sim->thr_slab[t] = k;
    sim->thr_part[t] = (size_t)sl->start[c0];
    sim->thr_work[t] = acc;
    const int dir = wrap || (t > 0 && t < nt - 1) ? 0 : (t == 0 && nt > 1 ? -1 : 1);
    for (int ph = 0; ph < 3; ph++) {
      int a = c0 + ((ph - c0 % 3) + 3) % 3, b = a; /* the first and one past the last slab of phase ph */
      while (b < cut) b += 3;
      for (int m = 0; a < b; m++) {
        if (dir > 0 || (dir == 0 && m % 2 == 0)) {
          sim->slab_order[k++] = a;
          a += 3;
        } else {
          b -= 3;
          sim->slab_order[k++] = b;
        }
      }
    }
  }
  sim->thr_slab[nt] = k;
  sim->thr_part[nt] = (size_t)sl->start[nslab];
  sim->thr_n = nt;
  sim->thr_build = sim->nrebuild;
  return SF_OK;
}

/* Before slab s (phase s mod 3) runs: wait until every slab within two of it (the ones that
 * write to the particles it writes to) with a smaller phase has finished this pass. The wait
 * ends: every thread takes its slabs phase after phase (or, in a smaller team, all take them
 * in phase-major order), so of the threads that wait, the one in the lowest phase waits for a
 * slab of a still lower phase, whose thread is not waiting. */
static void slab_wait(const sf_sim *sim, int s, int nslab, int wrap, int32_t pass) {
  const int ph = s % 3;
  if (ph == 0) return;
  for (int d = -2; d <= 2; d++) {
    int q = s + d;
    if (d == 0) continue;
    if (wrap) q = (q + nslab) % nslab;
    if (q < 0 || q >= nslab || q % 3 >= ph) continue;
    while (__atomic_load_n(&sim->slab_done[q], __ATOMIC_ACQUIRE) != pass) sf_cpu_relax();
  }
}

sf_status sf_forces_compute(sf_sim *sim) {
  if (sim->precision == SF_PRECISION_MIXED) {
    SF_CHECK(sf_forces_reserve(sim));
    if (!sim->kin32.fresh) kin32_fill(sim);
    sim->kin32.fresh = 0;
  }
  const sf_nbr_list nl = sf_nbr_pairs(sim->nbr);
  const sf_nbr_wlist wl = sf_nbr_wall_list(sim->nbr);
  const sf_nbr_slabs sl = sf_nbr_slab_view(sim->nbr);
  const int nslab = sl.n;
  SF_CHECK(slabs_reserve(sim, nslab));
  /* a pass number no slab holds yet (slabs of a fresh array hold 0) */
  const int32_t pass = sim->force_pass = sim->force_pass == INT32_MAX ? 1 : sim->force_pass + 1;
  if (pass == 1)
    for (int s = 0; s < sim->slab_done_cap; s++) sim->slab_done[s] = 0;
  const int wrap = sim->periodic[0] && nslab >= 3;
  const int nt = sim->p.n >= SF_PAR_MIN ? omp_get_max_threads() : 1;
  SF_CHECK(slab_split(sim, &nl, &sl, nt, wrap));
  for (int t = 0; t < nt; t++) sim->thr_busy[t] = -1.0; /* a thread of a smaller team measures nothing */
  int next = 0;
  /* each thread takes its own slabs (slab_split); each slab waits only for the slabs that
   * share particles with it and come earlier, not for a whole phase (no barrier between
   * phases). The additions into each particle keep the phase order: the same bits as three
   * phases with barriers, for any number of threads. A team smaller than asked for (the
   * OpenMP runtime may give one) takes the slabs from a shared counter in phase-major order. */
#pragma omp parallel num_threads(nt) if (nt > 1)
  {
    const int t = omp_get_thread_num(), own = omp_get_num_threads() == nt;
    const double t0 = sf_time_now();
    for (int u = own ? sim->thr_slab[t] : 0;; u++) {
      int s;
      if (own) {
        if (u >= sim->thr_slab[t + 1]) break;
        s = sim->slab_order[u];
      } else {
        const int c = __atomic_fetch_add(&next, 1, __ATOMIC_RELAXED);
        if (c >= nslab) break;
        s = slab_of(c, nslab);
      }
      slab_wait(sim, s, nslab, wrap, pass);
      slab_forces(sim, &nl, &wl, &sl, s);
      __atomic_store_n(&sim->slab_done[s], pass, __ATOMIC_RELEASE);
    }
    if (own) sim->thr_busy[t] = sf_time_now() - t0;
  }
  if (nt > 1) rates_update(sim, nt);
  int64_t nc = 0, nwc = 0;
  for (int w = 0; w < sim->nwalls; w++) sim->walls[w].force[0] = sim->walls[w].force[1] = sim->walls[w].force[2] = 0.0;
  for (int s = 0; s < nslab; s++) {
    nc += sl.contacts[s];
    nwc += sl.wcontacts[s];
    const double *wf = sl.wallf + (size_t)s * SF_MAX_WALLS * 3;
    for (int w = 0; w < sim->nwalls; w++)
      for (int d = 0; d < 3; d++) sim->walls[w].force[d] += wf[3 * w + d];
  }
  extra_forces(sim, &nc, &nwc);
  sim->contacts = nc;
  sim->wall_contacts = nwc;
  return SF_OK;
}

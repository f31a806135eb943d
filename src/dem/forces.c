/* Force evaluation: particle-particle contacts over the half neighbour list and
 * particle-wall contacts over the wall candidate list, then over the extra lists of the
 * particles re-listed since the build (src/nbr/nbr_relist.c), serially; and, fused into the
 * same pass, the next step's kick-drift (integrate.c).
 *
 * Race freedom without atomics or per-thread buffers: the neighbour build cuts x into slabs
 * at least one cutoff wide, so pair (i, j) listed under i in slab s has j in s-1, s or s+1.
 * Slab s belongs to phase s mod 3 and waits only for the slabs within two of it of a smaller
 * phase, which write to the particles it writes to (no barrier between phases). Each slab is
 * handled by one thread in index order, so every particle's force is summed in the same order
 * for any number of threads: results are bitwise independent of the thread count. Which thread
 * takes which slab, and in which order, is src/dem/slabs.c: each thread keeps a contiguous
 * range (its particles' data stay in its core's caches from step to step; slabs claimed from a
 * shared counter moved half of all particle data between the cores every step on a 2-vCPU AMD
 * EPYC VM, bench/README.md, session 14) and takes it in a diagonal order.
 *
 * Fused kick-drift (sim->fuse_now, set by sf_sim_run for every step but the last of a call and
 * those after which a pre-step hook needs the state the pass leaves: the heap's freeze). Slab q
 * is complete when q-1, q and q+1 are done: every force on its particles is added and no slab
 * left reads them. Then whichever thread finds it so first (a compare-and-swap on its stamp)
 * kicks and drifts its particles for the next step, one to five slabs after it was computed in
 * the diagonal order, while they are still in the core's caches: one streaming pass over the
 * particle arrays per step less. The same operations on each particle as the separate pass, so
 * the same bits. Three things wait: the look-ahead hook's plan (the heap feed's placement tries
 * for the next step, which read the positions before they move) runs first, on thread 0, and no
 * slab is kicked before it is done; the particles of the extra pairs and wall entries keep
 * SF_PFLAG_DEFER through the pass and are kicked after the extra forces; the particles added
 * since the build (in no slab) are kicked by thread 0 at the end. The particles the next
 * pre-step hook inserts are kicked and drifted by sf_sim_run after it.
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
  if (b->n == 0) return;
  const int np = sf_cbatch_pad(b, 8);
  if (!sim->pairtab.uniform) { /* the species pairs, for the law's parameter gathers */
    const uint8_t *restrict sp = sim->p.species;
    for (int c = 0; c < np; c++) b->pp[c] = SF_MAX_SPECIES * sp[b->i[c]] + sp[b->j[c]];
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
  k->fresh = 0; /* the rows a fused drift wrote are gone with the old arrays: refill */
  return SF_OK;
}

void sf_forces_release(sf_sim *sim) {
  free(sim->kin32.a);
  free(sim->kin32.b);
  memset(&sim->kin32, 0, sizeof sim->kin32);
  free(sim->slab_done);
  free(sim->slab_order);
  free(sim->thr_slab);
  free(sim->thr_cut);
  free(sim->thr_part);
  free(sim->thr_busy);
  free(sim->thr_rate);
  free(sim->thr_work);
  free(sim->thr_did);
  free(sim->thr_head);
  sim->thr_did = NULL;
  sim->thr_head = NULL;
  sim->thr_busy = sim->thr_rate = sim->thr_work = NULL;
  sim->slab_done = NULL;
  sim->slab_order = NULL;
  sim->thr_slab = sim->thr_cut = NULL;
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

/* The wall batch's law, then its forces, torques, springs and the walls' reactions added in
 * batch order; empties the batch. */
static void wall_flush(sf_sim *sim, const sf_nbr_wlist *wl, sf_wbatch *restrict b, double *restrict wf) {
  const int n = b->n;
  if (n == 0) return;
  for (int c = n; c < ((n + 3) & ~3); c++) { /* pads for the vector law: copies of the last */
    b->i[c] = b->i[n - 1];
    b->w[c] = b->w[n - 1];
    b->k[c] = b->k[n - 1];
    b->delta[c] = b->delta[n - 1];
  }
  sf_forces_eval_walls(sim, wl->wh, b);
  sf_particles *p = &sim->p;
  for (int c = 0; c < n; c++) {
    const int32_t i = b->i[c], w = b->w[c];
    sf_spring *hs = wl->wh + 3 * (size_t)b->k[c];
    hs[0] = (sf_spring)b->hx[c];
    hs[1] = (sf_spring)b->hy[c];
    hs[2] = (sf_spring)b->hz[c];
    p->fx[i] += b->fx[c];
    p->fy[i] += b->fy[c];
    p->fz[i] += b->fz[c];
    p->tx[i] += p->r[i] * b->qx[c];
    p->ty[i] += p->r[i] * b->qy[c];
    p->tz[i] += p->r[i] * b->qz[c];
    wf[3 * w] -= b->fx[c];
    wf[3 * w + 1] -= b->fy[c];
    wf[3 * w + 2] -= b->fz[c];
  }
  b->n = 0;
}

/* The wall contacts of wall entries [k0, k1) in order, the walls' reaction into wf (nwalls x 3,
 * zeroed here); returns how many touch. Touching entries go through a wall batch
 * (sf_forces_eval_walls, 4 at a time with AVX2); one with a sticking wall empties the batch
 * first and is added at once, since it fixes its particle, whose later entries then see it
 * fixed, as one entry at a time would. */
static int64_t wall_forces(sf_sim *sim, const sf_nbr_wlist *wl, int32_t k0, int32_t k1, double *wf) {
  sf_particles *p = &sim->p;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z;
  const double *restrict r = p->r, *restrict invm = p->invm;
  memset(wf, 0, (size_t)sim->nwalls * 3 * sizeof(double));
  sf_wbatch b;
  b.n = 0;
  int64_t nwc = 0;
  for (int32_t k = k0; k < k1; k++) {
    const int32_t i = wl->wi[k];
    const int w = wl->ww[k];
    const sf_wall *wall = &sim->walls[w];
    int inside;
    const double d = sf_wall_distance(wall, x[i], y[i], z[i], &inside);
    const double delta = r[i] - d;
    if (!inside || delta <= 0.0 || invm[i] == 0.0) {
      sf_spring *hs = wl->wh + 3 * (size_t)k;
      hs[0] = hs[1] = hs[2] = 0.0f;
      continue;
    }
    if (wall->sticking) wall_flush(sim, wl, &b, wf);
    b.i[b.n] = i;
    b.w[b.n] = w;
    b.k[b.n] = k;
    b.delta[b.n] = delta;
    b.n++;
    nwc++;
    if (wall->sticking) {
      wall_flush(sim, wl, &b, wf);
      sf_particle_set_fixed(p, (size_t)i);
    } else if (b.n == SF_WBATCH) {
      wall_flush(sim, wl, &b, wf);
    }
  }
  wall_flush(sim, wl, &b, wf);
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

/* The state of one force pass shared by its threads. */
typedef struct pass_ctx {
  const sf_nbr_list *nl;
  const sf_nbr_wlist *wl;
  const sf_nbr_slabs *sl;
  int nslab, wrap, nt;
  int32_t pass;
  int fuse;     /* kick and drift each slab's particles in the pass */
  int planned;  /* the look-ahead's plan has run (positions may move) */
  int next;     /* the shared counter of a smaller team */
  int small;    /* a thread found the team smaller than the split's: no kicks in the pass */
  int64_t nidx; /* the shared count of particles beyond their half-skins */
} pass_ctx;

/* Set a slab's stamp to this pass unless it holds it already; 1 for the one thread that set it. */
static int stamp_take(int32_t *stamp, int32_t pass) {
  int32_t old = __atomic_load_n(stamp, __ATOMIC_RELAXED);
  return old != pass && __atomic_compare_exchange_n(stamp, &old, pass, 0, __ATOMIC_ACQ_REL, __ATOMIC_RELAXED);
}

/* Whether slab q's particles may be kicked and drifted: q - 1, q and q + 1 done (every force
 * on them added, and no slab left that reads them). */
static int slab_complete(const sf_sim *sim, const pass_ctx *c, int q) {
  for (int d = -1; d <= 1; d++) {
    int r = q + d;
    if (c->wrap) r = (r + c->nslab) % c->nslab;
    if (r < 0 || r >= c->nslab) continue;
    if (__atomic_load_n(&SF_SLAB_DONE(sim, r), __ATOMIC_SEQ_CST) != c->pass) return 0;
  }
  return 1;
}

/* Kick and drift slab q's particles if it is complete (or, with wait, once it is) and no thread
 * has claimed it yet this pass. */
static void slab_kick(sf_sim *sim, pass_ctx *c, int q, int wait, double *emax, int64_t *nover) {
  if (c->wrap) q = (q + c->nslab) % c->nslab;
  if (q < 0 || q >= c->nslab) return;
  if (__atomic_load_n(&SF_SLAB_KICK(sim, q), __ATOMIC_RELAXED) == c->pass) return;
  while (!slab_complete(sim, c, q)) {
    if (!wait) return;
    sf_cpu_relax();
  }
  if (!stamp_take(&SF_SLAB_KICK(sim, q), c->pass)) return;
  sf_integrate_kick_drift_part(sim, (size_t)c->sl->start[q], (size_t)c->sl->start[q + 1], emax, nover, &c->nidx);
}

/* The kicks of every slab of thread t's range and the two beside it (slab_kick). */
static void kick_range(sf_sim *sim, pass_ctx *c, int t, int wait, double *emax, int64_t *nover) {
  for (int q = sim->thr_cut[t] - 1; q <= sim->thr_cut[t + 1]; q++) slab_kick(sim, c, q, wait, emax, nover);
}

/* The look-ahead's plan for the next step (sf_sim_lookahead), by thread 0 once the slabs other
 * threads wait for are done (plan_due), or first in a smaller team: the particles do not move
 * until it is done. */
static void run_plan(sf_sim *sim, pass_ctx *c) {
  if (sim->lookahead.plan) {
    const double t_next = (double)(sim->step + 1) * sim->dt + sim->dt; /* sf_sim_run's, next step */
    sim->lookahead_st = sim->lookahead.plan(sim, sim->lookahead.ctx, t_next);
  }
  __atomic_store_n(&c->planned, 1, __ATOMIC_RELEASE);
}

/* Whether thread 0 may run the plan now: once the slabs other threads wait for at its upper
 * boundary (the two below thr_cut[1]) are done, so that they do not wait through the plan; at
 * once with one thread or a smaller team. */
static int plan_due(const sf_sim *sim, const pass_ctx *c, int own) {
  if (!own || c->nt == 1) return 1;
  for (int q = sim->thr_cut[1] - 2; q < sim->thr_cut[1]; q++)
    if (q >= 0 && __atomic_load_n(&SF_SLAB_DONE(sim, q), __ATOMIC_ACQUIRE) != c->pass) return 0;
  return 1;
}

/* The kicks of a fused pass after slab s of thread t (s < 0: none): once the plan has run, the
 * complete ones among s and its neighbours, and, the first time the thread sees the plan done,
 * every complete slab of its range (those completed while it ran). */
static void kicks_after(sf_sim *sim, pass_ctx *c, int t, int s, int *seen, double *emax, int64_t *nover) {
  if (!__atomic_load_n(&c->planned, __ATOMIC_ACQUIRE)) return;
  if (!*seen) {
    *seen = 1;
    kick_range(sim, c, t, 0, emax, nover);
  } else if (s >= 0) {
    for (int d = -1; d <= 1; d++) slab_kick(sim, c, s + d, 0, emax, nover);
  }
}

/* The per-thread tallies of a pass. */
typedef struct thread_acc {
  double waited, plan, did; /* seconds waited for other threads, in the plan; work computed */
  double emax;
  int64_t nover;
  int seen; /* the thread has seen the plan done */
} thread_acc;

/* Slab s by thread t: its waits, its forces, its stamp, and in a fused pass the kicks. */
static void slab_run(sf_sim *sim, pass_ctx *c, int t, int own, int s, thread_acc *a) {
  a->waited += sf_slabs_wait(sim, s, c->nslab, c->wrap, c->pass);
  slab_forces(sim, c->nl, c->wl, c->sl, s);
  a->did += sf_slabs_work(c->nl, c->sl, s);
  __atomic_store_n(&SF_SLAB_DONE(sim, s), c->pass, __ATOMIC_SEQ_CST); /* before slab_complete's loads */
  if (c->fuse && own) kicks_after(sim, c, t, s, &a->seen, &a->emax, &a->nover);
}

/* Claim slab s for this pass (0 when another thread has). */
static int slab_claim(sf_sim *sim, const pass_ctx *c, int s) {
  return stamp_take(&SF_SLAB_CLAIM(sim, s), c->pass);
}

/* After its own slabs, thread t takes over the second half of what its partner t ^ 1 has left
 * of its order, in that order (the partner skips what is claimed). Free of deadlocks: the
 * partner's order is one whose waits go to earlier slabs, both threads claim forward, so every
 * slab a thread waits for is done or claimed by a thread that only waits for earlier ones. Which
 * thread computes a slab does not change the bits. */
static void steal(sf_sim *sim, pass_ctx *c, int t, thread_acc *a) {
  const int v = t ^ 1;
  if (v >= c->nt) return;
  const int end = sim->thr_slab[v + 1], head = __atomic_load_n(&SF_THR_HEAD(sim, v), __ATOMIC_ACQUIRE);
  for (int u = head + (end - head + 1) / 2; u < end; u++)
    if (slab_claim(sim, c, sim->slab_order[u])) slab_run(sim, c, t, 1, sim->slab_order[u], a);
}

/* Thread t's slabs in its order (sf_slabs_split), those not taken over (steal), then its share of
 * its partner's. A team smaller than the split's takes the slabs from a shared counter in
 * phase-major order and kicks none. Fused: the look-ahead's plan on thread 0 (plan_due). */
static void pass_slabs(sf_sim *sim, pass_ctx *c, int t, int own, thread_acc *a) {
  int plan = c->fuse && t == 0;
  if (!own) {
    __atomic_store_n(&c->small, 1, __ATOMIC_RELAXED);
    if (plan) run_plan(sim, c);
    for (int k; (k = __atomic_fetch_add(&c->next, 1, __ATOMIC_RELAXED)) < c->nslab;)
      slab_run(sim, c, t, 0, sf_slabs_phase_major(k, c->nslab), a);
    return;
  }
  for (int u = sim->thr_slab[t]; u < sim->thr_slab[t + 1]; u++) {
    if (plan && plan_due(sim, c, own)) {
      const double tp = sf_time_now();
      run_plan(sim, c);
      a->plan += sf_time_now() - tp;
      plan = 0;
    }
    __atomic_store_n(&SF_THR_HEAD(sim, t), u, __ATOMIC_RELEASE);
    if (slab_claim(sim, c, sim->slab_order[u])) slab_run(sim, c, t, 1, sim->slab_order[u], a);
  }
  __atomic_store_n(&SF_THR_HEAD(sim, t), sim->thr_slab[t + 1], __ATOMIC_RELEASE);
  if (plan) run_plan(sim, c); /* thread 0 without slabs */
  steal(sim, c, t, a);
}

/* Thread t's part of the pass: its slabs (pass_slabs); fused, the particles added since the
 * build (thread 0) and at the end every slab of its range and the two beside it, waiting where
 * needed (each slab by whichever thread gets it first). */
static void pass_thread(sf_sim *sim, pass_ctx *c, int t, int own, double *emax, int64_t *nover) {
  const double t0 = sf_time_now();
  thread_acc a = {.emax = -HUGE_VAL};
  pass_slabs(sim, c, t, own, &a);
  if (c->fuse && own) {
    if (!__atomic_load_n(&c->planned, __ATOMIC_ACQUIRE)) { /* a wait for thread 0 */
      const double tw = sf_time_now();
      while (!__atomic_load_n(&c->planned, __ATOMIC_ACQUIRE)) sf_cpu_relax();
      a.waited += sf_time_now() - tw;
    }
    /* the particles added since the build: in no slab, no forces (the master adds them) */
    if (t == 0 && (size_t)c->sl->start[c->nslab] < sim->p.n)
      sf_integrate_kick_drift_part(sim, (size_t)c->sl->start[c->nslab], sim->p.n, &a.emax, &a.nover, &c->nidx);
    kick_range(sim, c, t, 0, &a.emax, &a.nover);
  }
  /* the time the split balances: without the waits for other threads' slabs (which would
   * make a thread that waits look slow, give it fewer slabs, and make it wait longer) */
  if (own) {
    sim->thr_busy[t] = sf_time_now() - t0 - a.waited;
    sim->thr_did[t] = a.did;
  }
  if (t == 0) sim->plan_time = a.plan;
  if (c->fuse && own) kick_range(sim, c, t, 1, &a.emax, &a.nover);
  *emax = a.emax > *emax ? a.emax : *emax;
  *nover += a.nover;
}

/* Mark the particles of the extra pairs and wall entries (the re-listed ones and their
 * partners): a fused pass leaves their kick-drift until after extra_forces. */
static void defer_mark(sf_sim *sim, uint8_t flag) {
  uint8_t *fl = sim->p.flags;
  const sf_nbr_list xl = sf_nbr_extra_pairs(sim->nbr);
  const sf_nbr_wlist xw = sf_nbr_extra_walls(sim->nbr);
  for (size_t k = 0; k < xl.nent; k++) {
    fl[xl.li[k]] |= flag;
    fl[xl.jl[k] & SF_NBR_INDEX_MASK] |= flag;
  }
  for (size_t k = 0; k < xw.n; k++) fl[xw.wi[k]] |= flag;
}

/* The deferred particles' kick-drift (each once: the flag is cleared first). */
static void defer_kick(sf_sim *sim, pass_ctx *c, double *emax, int64_t *nover) {
  uint8_t *fl = sim->p.flags;
  const sf_nbr_list xl = sf_nbr_extra_pairs(sim->nbr);
  const sf_nbr_wlist xw = sf_nbr_extra_walls(sim->nbr);
  for (size_t k = 0; k < 2 * xl.nent + xw.n; k++) {
    const size_t i = k < 2 * xl.nent ? (k % 2 ? xl.jl[k / 2] & SF_NBR_INDEX_MASK : (uint32_t)xl.li[k / 2])
                                     : (size_t)xw.wi[k - 2 * xl.nent];
    if (!(fl[i] & SF_PFLAG_DEFER)) continue;
    fl[i] &= (uint8_t)~SF_PFLAG_DEFER;
    if (!c->small) sf_integrate_kick_drift_part(sim, i, i + 1, emax, nover, &c->nidx);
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
  SF_CHECK(sf_slabs_reserve(sim, nslab));
  /* a pass number no slab holds yet (slabs of a fresh array hold 0) */
  const int32_t pass = sim->force_pass = sim->force_pass == INT32_MAX ? 1 : sim->force_pass + 1;
  if (pass == 1)
    for (int s = 0; s < sim->slab_done_cap; s++)
      SF_SLAB_DONE(sim, s) = SF_SLAB_KICK(sim, s) = SF_SLAB_CLAIM(sim, s) = 0;
  pass_ctx c = {.nl = &nl, .wl = &wl, .sl = &sl, .nslab = nslab, .pass = pass, .fuse = sim->fuse_now};
  c.wrap = sim->periodic[0] && nslab >= 3;
  c.nt = sim->p.n >= SF_PAR_MIN ? omp_get_max_threads() : 1;
  const int nt = c.nt;
  SF_CHECK(sf_slabs_split(sim, &nl, &sl, nt, c.wrap));
  /* a thread of a smaller team measures nothing; steal reads the head of a thread that has
   * not started yet as its first slab (the heads are uninitialised memory before the first pass) */
  for (int t = 0; t < nt; t++) {
    sim->thr_busy[t] = -1.0;
    SF_THR_HEAD(sim, t) = sim->thr_slab[t];
  }
  sim->lookahead_st = SF_OK;
  if (c.fuse) defer_mark(sim, SF_PFLAG_DEFER);
  double emax = -HUGE_VAL;
  int64_t nover = 0;
  /* each thread takes its own slabs (sf_slabs_split); each slab waits only for the slabs that
   * share particles with it and come earlier, not for a whole phase (no barrier between
   * phases). The additions into each particle keep the phase order: the same bits as three
   * phases with barriers, for any number of threads. */
#pragma omp parallel num_threads(nt) if (nt > 1) reduction(max : emax) reduction(+ : nover)
  pass_thread(sim, &c, omp_get_thread_num(), omp_get_num_threads() == nt, &emax, &nover);
  if (nt > 1) sf_slabs_rates_update(sim, nt);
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
  if (c.fuse) {
    defer_kick(sim, &c, &emax, &nover);
    if (c.small) { /* nothing was kicked: the separate pass */
      sf_integrate_kick_drift(sim, 1);
    } else {
      if (sim->precision == SF_PRECISION_MIXED) sim->kin32.fresh = 1;
      sf_nbr_note_excess(sim->nbr, emax);
      sim->nover = nover;
    }
  }
  return sim->lookahead_st;
}

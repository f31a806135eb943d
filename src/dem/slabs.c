/* The schedule of the force pass over the slabs (forces.c): which thread takes which slabs, in
 * which order, what a slab waits for before it starts, and when its particles may be kicked
 * and drifted within the same pass.
 *
 * Slabs. The neighbour build cuts x into slabs at least one cutoff wide, so a pair listed under
 * a particle of slab s has its other particle in s-1, s or s+1 (src/nbr/nbr_cells.c). Slab s
 * belongs to phase s mod 3; a slab waits for every slab within two of it of a smaller phase
 * (sf_slabs_wait): the slabs that write to the particles it writes to. Then every particle's
 * forces are added phase after phase, in the same order for any schedule that respects the
 * waits: the bits do not depend on the thread count.
 *
 * Split. Each thread keeps a contiguous range of slabs of about equal time (slab work times the
 * thread's measured seconds per unit of work, since the host may slow one vCPU down, plus work
 * that does not move with the split: thread 0's look-ahead plan, the heap feed's tries, whose
 * seconds are measured apart; the split moves only when the predicted times differ by more than
 * 4 %), so that from step to step a particle's data stay in one core's caches (bench/README.md,
 * session 14). The times exclude the waits for other threads' slabs: counted in, a thread that
 * waits looks slow, gets fewer slabs and waits longer.
 *
 * Order. Within its range a thread takes the slabs in a diagonal order: ascending, the slabs
 * sorted by s + 2 (s mod 3), the smaller phase first at a tie (0; 3, 1; 6, 4, 2; 9, 7, 5; ...:
 * phase 0 leads, phase 1 follows two slabs behind, phase 2 four behind); descending, sorted by
 * -s + (s mod 3) (..., 3, 4, 5; 0, 1, 2: phase 1 one slab behind, phase 2 two behind). Within a
 * thread every wait then goes to a slab taken earlier, and slab q is complete (q-1, q and q+1
 * done: every force on its particles added, no later slab reads them) at most five slabs after
 * it was computed, so the fused pass kicks and drifts its particles while they are still in
 * the core's caches (forces.c). Threads alternate direction (thread 0 descending, thread 1
 * ascending, ...), so that two neighbours start at the boundary they share and neither waits for
 * the other's last slabs; one thread alone ascends. A schedule is free of deadlocks when the
 * slabs can be finished one after another in each thread's order, every slab after the ones it
 * waits for: sf_slabs_order_ok plays that through. Without periodic x it always holds; with
 * periodic x and threads of one to three slabs it may not, and such a split takes its slabs
 * phase by phase instead (phase-major order, whose waits end: of the waiting threads, the one in
 * the lowest phase waits for a slab of a still lower phase, whose thread is not waiting). */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>

#include "forces_internal.h"

/* The slab a thread takes t-th in a pass of a team smaller than the split's: phase-major (the
 * slabs with s mod 3 = 0 in x order, then 1, then 2). */
int sf_slabs_phase_major(int t, int nslab) {
  const int n0 = (nslab + 2) / 3, n1 = (nslab + 1) / 3;
  return t < n0 ? 3 * t : (t < n0 + n1 ? 3 * (t - n0) + 1 : 3 * (t - n0 - n1) + 2);
}

double sf_slabs_work(const sf_nbr_list *nl, const sf_nbr_slabs *sl, int s) {
  return (double)(nl->off[sl->start[s + 1]] - nl->off[sl->start[s]]) + (double)(sl->wstart[s + 1] - sl->wstart[s]) +
         2.0 * (double)(sl->start[s + 1] - sl->start[s]);
}

sf_status sf_slabs_reserve(sf_sim *sim, int nslab) {
  if (nslab <= sim->slab_done_cap) return SF_OK;
  const size_t bytes = (size_t)nslab * SF_SLAB_STRIDE * sizeof(int32_t);
  int32_t *d = NULL, *o = calloc((size_t)nslab, sizeof *o);
  if (posix_memalign((void **)&d, 64, bytes) != 0) d = NULL;
  if (!d || !o) {
    free(d);
    free(o);
    return SF_ERROR(SF_ENOMEM, "out of memory (%d slabs)", nslab);
  }
  memset(d, 0, bytes);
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
  int ok = 1;
  /* each array grown to count elements, kept as it was when out of memory */
#define REGROW(ptr, count)                              \
  do {                                                  \
    void *q_ = realloc((ptr), (count) * sizeof *(ptr)); \
    if (q_) (ptr) = q_;                                 \
    ok &= q_ != NULL;                                   \
  } while (0)
  REGROW(sim->thr_slab, m);
  REGROW(sim->thr_cut, m);
  REGROW(sim->thr_part, m);
  REGROW(sim->thr_busy, m);
  REGROW(sim->thr_rate, m);
  REGROW(sim->thr_work, m);
  REGROW(sim->thr_did, m);
  REGROW(sim->thr_head, m * SF_SLAB_STRIDE);
#undef REGROW
  if (!ok) return SF_ERROR(SF_ENOMEM, "out of memory (%d threads)", nt);
  for (size_t t = 0; t < m; t++) sim->thr_rate[t] = 0.0;
  sim->thr_cap = nt + 1;
  sim->thr_n = 0;
  return SF_OK;
}

/* The mean of the threads' seconds per unit of work (0 until every thread is measured). */
static double mean_rate(const sf_sim *sim, int nt) {
  double mean = 0.0;
  for (int u = 0; u < nt; u++) {
    if (!(sim->thr_rate[u] > 0.0)) return 0.0;
    mean += sim->thr_rate[u] / nt;
  }
  return mean;
}

/* Thread t's work that does not move with the split, in units of work at the mean rate: thread
 * 0's look-ahead plan (forces.c). */
static double fixed_work(const sf_sim *sim, int t, int nt) {
  const double mean = mean_rate(sim, nt);
  return t == 0 && mean > 0.0 ? sim->plan_mean / mean : 0.0;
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
void sf_slabs_rates_update(sf_sim *sim, int nt) {
  sim->plan_mean = 0.95 * sim->plan_mean + 0.05 * sim->plan_time;
  for (int t = 0; t < nt; t++) {
    const double busy = sim->thr_busy[t] - (t == 0 ? sim->plan_time : 0.0);
    if (!(busy > 0.0) || !(sim->thr_did[t] > 0.0)) continue;
    const double r = busy / sim->thr_did[t];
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
    const double tt = rel_rate(sim, t, nt) * sim->thr_work[t] + fixed_work(sim, t, nt);
    tmax = tt > tmax ? tt : tmax;
    tsum += tt;
  }
  return tmax <= 1.04 * tsum / nt;
}

int sf_slabs_waits(int s, int nslab, int wrap, int q[4]) {
  const int ph = s % 3;
  int n = 0;
  if (ph == 0) return 0;
  for (int d = -2; d <= 2; d++) {
    int r = s + d;
    if (d == 0) continue;
    if (wrap) r = (r + nslab) % nslab;
    if (r < 0 || r >= nslab || r % 3 >= ph) continue;
    q[n++] = r;
  }
  return n;
}

double sf_slabs_wait(const sf_sim *sim, int s, int nslab, int wrap, int32_t pass) {
  int q[4];
  const int n = sf_slabs_waits(s, nslab, wrap, q);
  double t0 = 0.0;
  for (int k = 0; k < n; k++)
    while (__atomic_load_n(&SF_SLAB_DONE(sim, q[k]), __ATOMIC_ACQUIRE) != pass) {
      if (t0 == 0.0) t0 = sf_time_now(); /* the clock only when waiting */
      sf_cpu_relax();
    }
  return t0 == 0.0 ? 0.0 : sf_time_now() - t0;
}

int sf_slabs_diagonal(int a, int b, int ascending, int32_t *out) {
  int k = 0;
  if (a >= b) return 0;
  if (ascending) /* keys s + 2 (s mod 3), all multiples of 3: s = key - 2 ph */
    for (int key = a - a % 3; key <= b + 3; key += 3)
      for (int ph = 0; ph < 3; ph++) {
        const int s = key - 2 * ph;
        if (s >= a && s < b) out[k++] = s;
      }
  else /* keys -(s - ph), s - ph a multiple of 3 taken downwards: s = base + ph */
    for (int base = (b - 1) - (b - 1) % 3; base >= a - 2; base -= 3)
      for (int ph = 0; ph < 3; ph++) {
        const int s = base + ph;
        if (s >= a && s < b) out[k++] = s;
      }
  return k;
}

int sf_slabs_order_ok(int nslab, int wrap, int nt, const int *first, const int32_t *order, int32_t *done, int *head) {
  for (int s = 0; s < nslab; s++) done[s] = 0;
  for (int t = 0; t < nt; t++) head[t] = first[t];
  for (;;) {
    int moved = 0, left = 0;
    for (int t = 0; t < nt; t++) {
      for (; head[t] < first[t + 1]; head[t]++) {
        int q[4];
        const int s = order[head[t]], n = sf_slabs_waits(s, nslab, wrap, q);
        int ready = 1;
        for (int k = 0; k < n; k++) ready &= done[q[k]] != 0;
        if (!ready) break;
        done[s] = 1;
        moved = 1;
      }
      left |= head[t] < first[t + 1];
    }
    if (!left) return 1;
    if (!moved) return 0;
  }
}

/* Thread t's slabs [c0, cut) phase by phase from order[k] on; within a phase it starts at the
 * ends its neighbours wait on (for a thread between two others, or in a periodic box,
 * alternately from both ends). Returns the next k. */
static int order_phase_major(int32_t *order, int k, int c0, int cut, int t, int nt, int wrap) {
  const int dir = wrap || (t > 0 && t < nt - 1) ? 0 : (t == 0 && nt > 1 ? -1 : 1);
  for (int ph = 0; ph < 3; ph++) {
    int a = c0 + ((ph - c0 % 3) + 3) % 3, b = a; /* the first and one past the last slab of phase ph */
    while (b < cut) b += 3;
    for (int m = 0; a < b; m++) {
      if (dir > 0 || (dir == 0 && m % 2 == 0)) {
        order[k++] = a;
        a += 3;
      } else {
        b -= 3;
        order[k++] = b;
      }
    }
  }
  return k;
}

/* The slab orders of the split's ranges (sim->thr_cut): diagonal, or phase-major when the
 * diagonal one could deadlock (periodic x with very short ranges). */
static sf_status order_ranges(sf_sim *sim, int nslab, int nt, int wrap) {
  for (int t = 0, k = 0; t < nt; t++) {
    sim->thr_slab[t] = k;
    k += sf_slabs_diagonal(sim->thr_cut[t], sim->thr_cut[t + 1], nt == 1 || t % 2 == 1, sim->slab_order + k);
  }
  sim->thr_slab[nt] = nslab;
  int32_t *done = malloc((size_t)(nslab > 0 ? nslab : 1) * sizeof *done);
  int *head = malloc((size_t)nt * sizeof *head);
  if (!done || !head) {
    free(done);
    free(head);
    return SF_ERROR(SF_ENOMEM, "out of memory (slab order of %d slabs)", nslab);
  }
  const int ok = sf_slabs_order_ok(nslab, wrap, nt, sim->thr_slab, sim->slab_order, done, head);
  free(done);
  free(head);
  if (!ok)
    for (int t = 0, k = 0; t < nt; t++)
      k = order_phase_major(sim->slab_order, k, sim->thr_cut[t], sim->thr_cut[t + 1], t, nt, wrap);
  sim->thr_diagonal = ok;
  return SF_OK;
}

sf_status sf_slabs_split(sf_sim *sim, const sf_nbr_list *nl, const sf_nbr_slabs *sl, int nt, int wrap) {
  SF_CHECK(split_reserve(sim, nt));
  if (split_holds(sim, nt)) return SF_OK;
  const int nslab = sl->n;
  double total = 0.0, speed = 0.0;
  for (int s = 0; s < nslab; s++) total += sf_slabs_work(nl, sl, s);
  /* each thread's time rate x work + fixed work, in units of the mean rate, made equal */
  for (int t = 0; t < nt; t++) {
    speed += 1.0 / rel_rate(sim, t, nt);
    total += fixed_work(sim, t, nt) / rel_rate(sim, t, nt);
  }
  const double target = total / speed;
  int cut = 0;
  for (int t = 0; t < nt; t++) {
    const int c0 = cut;
    const double rt = rel_rate(sim, t, nt);
    double acc = 0.0;
    if (t == nt - 1)
      for (; cut < nslab; cut++) acc += sf_slabs_work(nl, sl, cut);
    else
      while (cut < nslab && rt * (acc + 0.5 * sf_slabs_work(nl, sl, cut)) + fixed_work(sim, t, nt) < target)
        acc += sf_slabs_work(nl, sl, cut++);
    sim->thr_cut[t] = c0;
    sim->thr_part[t] = (size_t)sl->start[c0];
    sim->thr_work[t] = acc;
  }
  sim->thr_cut[nt] = nslab;
  sim->thr_part[nt] = (size_t)sl->start[nslab];
  SF_CHECK(order_ranges(sim, nslab, nt, wrap));
  sim->thr_n = nt;
  sim->thr_build = sim->nrebuild;
  return SF_OK;
}

/* The force pass's slab schedule (src/dem/slabs.c), checked by brute force.
 *
 * 1. sf_slabs_diagonal gives each range [a, b) as a permutation of its slabs, in which every
 *    slab comes after the slabs of its range it waits for (sf_slabs_waits), and slab q is
 *    complete (q - 1, q, q + 1 done) at most 5 slabs after
 *    q itself: what lets the fused pass kick and drift a slab's particles while they are in the
 *    caches.
 * 2. sf_slabs_order_ok against an independent check: a schedule is free of deadlocks exactly
 *    when the directed graph of "comes after in its thread" and "waits for" has no cycle,
 *    found here by depth-first search. Over random splits of 1..60 slabs among 1..5 threads,
 *    periodic and not, with the directions slabs.c uses (thread 0 descending, 1 ascending, ...;
 *    one thread ascending), both must agree; and every non-periodic split must pass (slabs.c
 *    then never falls back to the phase-major order there).
 * 3. A schedule that deadlocks is recognised: one thread taking slab 1 before slab 0. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dem/forces_internal.h"
#include "sf_test.h"

#define MAXS 64

static uint64_t rng = 12345;
static int rnd(int n) {
  rng = rng * 6364136223846793005ull + 1442695040888963407ull;
  return (int)((rng >> 33) % (uint64_t)n);
}

/* Depth-first search for a cycle through node u (0 unvisited, 1 on the stack, 2 finished). */
static int has_cycle(int u, int nslab, int wrap, const int *prev_in_thread, int *mark) {
  if (mark[u] == 1) return 1;
  if (mark[u] == 2) return 0;
  mark[u] = 1;
  /* u must come after the slab before it in its thread and after the slabs it waits for: edges u -> those */
  int q[4];
  const int n = sf_slabs_waits(u, nslab, wrap, q);
  for (int k = 0; k < n; k++)
    if (has_cycle(q[k], nslab, wrap, prev_in_thread, mark)) return 1;
  if (prev_in_thread[u] >= 0 && has_cycle(prev_in_thread[u], nslab, wrap, prev_in_thread, mark)) return 1;
  mark[u] = 2;
  return 0;
}

static int deadlock_free_dfs(int nslab, int wrap, int nt, const int *first, const int32_t *order) {
  int prev[MAXS], mark[MAXS];
  for (int s = 0; s < nslab; s++) prev[s] = -1, mark[s] = 0;
  for (int t = 0; t < nt; t++)
    for (int u = first[t] + 1; u < first[t + 1]; u++) prev[order[u]] = order[u - 1];
  for (int s = 0; s < nslab; s++)
    if (has_cycle(s, nslab, wrap, prev, mark)) return 0;
  return 1;
}

/* Part 1 for one range: a permutation, own waits earlier, completion lag bounded. */
static int check_range(int a, int b, int asc, int *lag_max) {
  int32_t o[MAXS];
  int pos[MAXS], seen[MAXS] = {0};
  const int n = sf_slabs_diagonal(a, b, asc, o);
  if (n != b - a) return 0;
  for (int k = 0; k < n; k++) {
    if (o[k] < a || o[k] >= b || seen[o[k]]) return 0;
    seen[o[k]] = 1;
    pos[o[k]] = k;
  }
  for (int k = 0; k < n; k++) {
    int q[4];
    const int m = sf_slabs_waits(o[k], MAXS, 0, q);
    for (int w = 0; w < m; w++)
      if (q[w] >= a && q[w] < b && pos[q[w]] > k) return 0;
    int last = k;
    for (int d = -1; d <= 1; d++)
      if (o[k] + d >= a && o[k] + d < b && pos[o[k] + d] > last) last = pos[o[k] + d];
    if (o[k] > a + 1 && o[k] < b - 2 && last - k > *lag_max) *lag_max = last - k; /* inside the range */
  }
  return 1;
}

int main(int argc, char **argv) {
  sf_test_args(argc, argv);
  int ok = 1, lag_asc = 0, lag_desc = 0;
  for (int a = 0; a < 6; a++)
    for (int b = a; b < 40; b++) ok &= check_range(a, b, 1, &lag_asc) && check_range(a, b, 0, &lag_desc);
  sf_test(ok && lag_asc <= 5 && lag_desc <= 5, "diagonal orders: permutations, own waits first, slabs complete soon",
          "ok %d, largest lag %d ascending (<= 5), %d descending (<= 5)", ok, lag_asc, lag_desc);

  int agree = 1, nonper_ok = 1, nper_fail = 0, cases = 0;
  int32_t order[MAXS], done[MAXS];
  int first[8], head[8];
  for (int nslab = 1; nslab <= 60; nslab++)
    for (int wrap = 0; wrap <= 1; wrap++) {
      if (wrap && (nslab < 3 || nslab % 3 != 0)) continue; /* periodic slabs come in threes (nbr_cells.c) */
      for (int nt = 1; nt <= 5 && nt <= nslab; nt++)
        for (int trial = 0; trial < (nt == 1 ? 1 : 40); trial++) {
          int cut[8];
          cut[0] = 0;
          cut[nt] = nslab;
          for (int t = 1; t < nt; t++) cut[t] = cut[t - 1] + 1 + rnd(nslab - cut[t - 1] - (nt - t));
          for (int t = 0, k = 0; t < nt; t++) {
            first[t] = k;
            k += sf_slabs_diagonal(cut[t], cut[t + 1], nt == 1 || t % 2 == 1, order + k);
          }
          first[nt] = nslab;
          const int a = sf_slabs_order_ok(nslab, wrap, nt, first, order, done, head);
          const int b = deadlock_free_dfs(nslab, wrap, nt, first, order);
          agree &= a == b;
          if (!wrap) nonper_ok &= a;
          nper_fail += wrap && !a;
          cases++;
        }
    }
  sf_test(agree, "sf_slabs_order_ok agrees with a cycle search", "%d cases", cases);
  sf_test(nonper_ok, "every non-periodic split is free of deadlocks in the diagonal order", "%d cases", cases);
  sf_test_note("periodic splits that fall back to the phase-major order: %d of %d cases", nper_fail, cases);

  const int32_t bad[2] = {1, 0};
  const int f1[2] = {0, 2};
  sf_test(!sf_slabs_order_ok(2, 0, 1, f1, bad, done, head) && !deadlock_free_dfs(2, 0, 1, f1, bad),
          "a schedule that deadlocks (slab 1 before slab 0 in one thread) is recognised", "%s", "");
  return sf_test_summary();
}

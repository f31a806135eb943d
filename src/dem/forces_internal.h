/* Internal interfaces of the force loop (src/dem/forces*.c, not installed): the contact batch
 * and the pair scan, whose scalar, AVX2 and AVX-512 versions are separate translation units
 * chosen by CMake (forces_scan_scalar.c, forces_scan_avx2.c, forces_scan_avx512.c). */
#ifndef SEGFLUX_FORCES_INTERNAL_H
#define SEGFLUX_FORCES_INTERNAL_H

#include "dem_internal.h"

/* Touching contacts are evaluated in batches of SF_BATCH; SF_BATCH_CAP leaves room for the
 * vector scan, which appends up to 4 entries to a batch of SF_BATCH - 1 (and stores whole
 * 4-lane vectors). */
#define SF_BATCH 256
#define SF_BATCH_CAP (SF_BATCH + 8)

typedef struct sf_cbatch {
  double dx[SF_BATCH_CAP], dy[SF_BATCH_CAP], dz[SF_BATCH_CAP], r2[SF_BATCH_CAP];
  double hx[SF_BATCH_CAP], hy[SF_BATCH_CAP], hz[SF_BATCH_CAP];
  double fx[SF_BATCH_CAP], fy[SF_BATCH_CAP], fz[SF_BATCH_CAP];
  double qx[SF_BATCH_CAP], qy[SF_BATCH_CAP], qz[SF_BATCH_CAP];
  int32_t i[SF_BATCH_CAP], j[SF_BATCH_CAP], k[SF_BATCH_CAP], pp[SF_BATCH_CAP];
  /* the mixed-precision law's results: spring, force, torque per unit radius */
  float hxf[SF_BATCH_CAP] __attribute__((aligned(32))), hyf[SF_BATCH_CAP] __attribute__((aligned(32)));
  float hzf[SF_BATCH_CAP] __attribute__((aligned(32))), fxf[SF_BATCH_CAP] __attribute__((aligned(32)));
  float fyf[SF_BATCH_CAP] __attribute__((aligned(32))), fzf[SF_BATCH_CAP] __attribute__((aligned(32)));
  float qxf[SF_BATCH_CAP] __attribute__((aligned(32))), qyf[SF_BATCH_CAP] __attribute__((aligned(32)));
  float qzf[SF_BATCH_CAP] __attribute__((aligned(32)));
  int n;
  sf_spring *hist; /* the list's springs (entry k: hist[3k..3k+2]) */
} sf_cbatch;

/* Pad the batch's operands (pair, entry, geometry) up to a multiple of mult with copies of its
 * last contact (sf_forces_flush pads to 8 before the law), so that a vector law takes every
 * contact in whole vectors instead of leaving the last n mod 4 or 8 to the scalar loop; b->n
 * stays, so the pads' results are never scattered, and every lane gives its own contact's bits
 * (the lanes do not interact). SF_BATCH_CAP leaves room: a flushed batch holds at most
 * SF_BATCH + 3 contacts. Returns the padded count (n > 0). */
static inline int sf_cbatch_pad(sf_cbatch *b, int mult) {
  const int n = b->n, m = (n + mult - 1) / mult * mult;
  for (int c = n; c < m; c++) {
    b->i[c] = b->i[n - 1];
    b->j[c] = b->j[n - 1];
    b->k[c] = b->k[n - 1];
    b->dx[c] = b->dx[n - 1];
    b->dy[c] = b->dy[n - 1];
    b->dz[c] = b->dz[n - 1];
    b->r2[c] = b->r2[n - 1];
  }
  return m;
}

/* The contact law for every contact of the batch (b->n > 0, padded to a multiple of 8 by
 * sf_cbatch_pad, whose lanes a vector law may evaluate too): force, torque per unit radius and
 * spring into the batch's arrays (forces_eval_scalar.c, forces_eval_avx2.c or forces_eval_avx512.c,
 * chosen by CMake; all give the same bits). */
void sf_forces_eval(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b);

/* The same in mixed precision (sim->precision = SF_PRECISION_MIXED): sf_contact_eval_f over
 * the operand rows of sim->kin32, results into the batch's single-precision arrays (hxf ..
 * qzf). Same backends; all give the same bits. */
void sf_forces_eval_mixed(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b);

/* Wall contacts are evaluated in batches as well (wall_forces in forces.c): the touching
 * entries of a wall list in list order with their overlaps; the law writes force, torque per
 * unit radius and spring into the batch, and wall_forces adds them in batch order. */
#define SF_WBATCH 64
#define SF_WBATCH_CAP (SF_WBATCH + 4)
typedef struct sf_wbatch {
  double delta[SF_WBATCH_CAP];
  double hx[SF_WBATCH_CAP], hy[SF_WBATCH_CAP], hz[SF_WBATCH_CAP];
  double fx[SF_WBATCH_CAP], fy[SF_WBATCH_CAP], fz[SF_WBATCH_CAP];
  double qx[SF_WBATCH_CAP], qy[SF_WBATCH_CAP], qz[SF_WBATCH_CAP];
  int32_t i[SF_WBATCH_CAP], w[SF_WBATCH_CAP], k[SF_WBATCH_CAP];
  int n;
} sf_wbatch;

/* The wall law for the batch's contacts (b->n > 0, padded to a multiple of 4 with copies of
 * the last, which a vector law may evaluate too): sf_contact_eval with particle i's kinematics,
 * wall w's normal and parameters and the spring hist[3 k .. 3 k + 2]. Same backends as
 * sf_forces_eval; all give the same bits. */
void sf_forces_eval_walls(const sf_sim *sim, const sf_spring *hist, sf_wbatch *b);

/* Evaluate the batch's contacts and scatter forces, torques and springs in batch order;
 * empties the batch. */
void sf_forces_flush(sf_sim *sim, sf_cbatch *b);

/* Scan the list entries [k0, k1) in list order, entry k owned by particle own[k - k0]:
 * entries whose pair touches are appended to b (flushed whenever it holds SF_BATCH or more),
 * the contact flags are updated and the springs of contacts that ended are cleared; returns
 * the number of touching pairs. All versions perform the same floating-point operations in
 * the same order. */
int64_t sf_forces_scan(sf_sim *sim, const sf_nbr_list *nl, int32_t k0, int32_t k1, const int32_t *restrict own,
                       sf_cbatch *restrict b);

/* Entries per call of sf_forces_scan at most when the owners come from the list's row
 * offsets (whole rows: the calls' last groups of 4 may be partial; every lane of the vector
 * laws gives the bits of the scalar law, and the scatter follows list order whatever the
 * batches, so the bits are those of one call over the whole range). */
#define SF_SCAN_BLOCK 256

/* sf_forces_scan over the entries of rows [i0, i1) of nl (forces.c). The main list stores no
 * owner per entry (4 bytes per entry less): they are written from its offsets, SF_SCAN_BLOCK
 * at a time, into a buffer on the stack; a view with li (the extra list of the re-listed
 * particles, whose one row holds several owners) passes li. */
int64_t sf_forces_scan_rows(sf_sim *sim, const sf_nbr_list *nl, int32_t i0, int32_t i1, sf_cbatch *restrict b);

/* slabs.c: the schedule of the force pass (see there). Each slab's stamps have a cache line of
 * their own: the threads write them in turn and read their neighbours', and with the stamps of
 * many slabs in one line every store made the other core's next load miss (a handoff between
 * the cores took ~200 ns on the 2-vCPU AMD EPYC host, bench/cpu-probe). */
#define SF_SLAB_STRIDE 16 /* int32 per slab: 64 bytes */
#define SF_SLAB_DONE(sim, s) ((sim)->slab_done[SF_SLAB_STRIDE * (size_t)(s)])
#define SF_SLAB_KICK(sim, s) ((sim)->slab_done[SF_SLAB_STRIDE * (size_t)(s) + 1])
#define SF_SLAB_CLAIM(sim, s) ((sim)->slab_done[SF_SLAB_STRIDE * (size_t)(s) + 2]) /* computed by */
#define SF_THR_HEAD(sim, t) ((sim)->thr_head[SF_SLAB_STRIDE * (size_t)(t)])
/* Slab s's work for the split: its list entries, wall entries and particles (2 each). */
double sf_slabs_work(const sf_nbr_list *nl, const sf_nbr_slabs *sl, int s);
/* Room for the per-slab stamps (done, kicked) and the order of nslab slabs (fresh stamps hold 0). */
sf_status sf_slabs_reserve(sf_sim *sim, int nslab);
/* The split of the slabs among nt threads (sim->thr_cut, thr_part, thr_slab, slab_order) and
 * their order within each range (sim->thr_diagonal: 1 diagonal, 0 phase-major); kept while the
 * threads' predicted times stay within 4 % of one another. */
sf_status sf_slabs_split(sf_sim *sim, const sf_nbr_list *nl, const sf_nbr_slabs *sl, int nt, int wrap);
/* Each thread's seconds per unit of work, from the pass's sim->thr_busy and thr_did. */
void sf_slabs_rates_update(sf_sim *sim, int nt);
/* The slab a team smaller than the split's takes t-th (phase-major). */
int sf_slabs_phase_major(int t, int nslab);
/* The slabs slab s waits for (within two of it, of a smaller phase) into q; returns how many. */
int sf_slabs_waits(int s, int nslab, int wrap, int q[4]);
/* Wait until every slab s waits for holds the stamp pass; returns the seconds waited. */
double sf_slabs_wait(const sf_sim *sim, int s, int nslab, int wrap, int32_t pass);
/* The slabs [a, b) in the diagonal order, ascending or descending, into out; returns b - a. */
int sf_slabs_diagonal(int a, int b, int ascending, int32_t *out);
/* 1 when nt threads, thread t taking order[first[t] .. first[t + 1]), can finish every slab
 * with the waits of sf_slabs_waits (no deadlock); done (nslab) and head (nt) are scratch. */
int sf_slabs_order_ok(int nslab, int wrap, int nt, const int *first, const int32_t *order, int32_t *done, int *head);

#endif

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
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__BMI2__)
#include <immintrin.h>
#endif

#include "contact_kernel.h"
#include "dem_internal.h"

/* Touching contacts are evaluated in batches: a scan over the list entries finds the touching
 * pairs (branch-free; the springs of the others are cleared) and appends them to
 * struct-of-arrays buffers, one straight-line loop evaluates the contact law for the whole
 * batch (which the compiler vectorises, gathering the kinematics), and a scatter adds the
 * forces and torques in list order. The order of every addition is fixed, so results stay
 * independent of the thread count.
 *
 * With AVX-512 (VL, BW) and BMI2 the scan is vectorised by hand: the slab's entries 4 at a
 * time in one flat loop across particles (nbr.h: li, the owner of each entry, and lp, its
 * species pair), the touching ones compressed in registers and stored as whole vectors.
 * It performs the same floating-point operations in the same order as the scalar scan, so
 * both give the same bits. */
#define SF_BATCH 64
/* room for the vector scan, which appends up to 4 entries to a batch of SF_BATCH - 1 (and
 * stores whole 4-lane vectors) */
#define SF_BATCH_CAP (SF_BATCH + 8)

typedef struct sf_cbatch {
  double dx[SF_BATCH_CAP], dy[SF_BATCH_CAP], dz[SF_BATCH_CAP], r2[SF_BATCH_CAP];
  double hx[SF_BATCH_CAP], hy[SF_BATCH_CAP], hz[SF_BATCH_CAP];
  double fx[SF_BATCH_CAP], fy[SF_BATCH_CAP], fz[SF_BATCH_CAP];
  double qx[SF_BATCH_CAP], qy[SF_BATCH_CAP], qz[SF_BATCH_CAP];
  int32_t i[SF_BATCH_CAP], j[SF_BATCH_CAP], k[SF_BATCH_CAP], pp[SF_BATCH_CAP];
  int n;
} sf_cbatch;

/* Per-species-pair parameters as flat tables (index a * SF_MAX_SPECIES + b), so the batch loop
 * can gather them like the particle data. */
typedef struct sf_pairtab {
  double kfac[SF_MAX_SPECIES * SF_MAX_SPECIES], gfac[SF_MAX_SPECIES * SF_MAX_SPECIES];
  double kt[SF_MAX_SPECIES * SF_MAX_SPECIES], gt[SF_MAX_SPECIES * SF_MAX_SPECIES];
  double mu[SF_MAX_SPECIES * SF_MAX_SPECIES], ikt[SF_MAX_SPECIES * SF_MAX_SPECIES];
  int uniform; /* every pair of the species present has the parameters of entry 0 */
} sf_pairtab;

/* The contact law over a batch: every lane gathers its pair's kinematics straight from the
 * particle arrays (vector gathers), runs sf_contact_eval and stores force, torque per unit
 * radius and spring into the batch. */
/* uniform (a constant): the parameters are the same for every pair, read once instead of
 * gathered per lane (the same values, so the same bits). */
static inline __attribute__((always_inline)) void batch_eval_body(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                                  sf_cbatch *restrict b, const int uniform) {
  const sf_particles *p = &sim->p;
  const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
  const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
  const double *restrict px = p->px, *restrict py = p->py, *restrict pz = p->pz;
  const double *restrict r = p->r, *restrict invm = p->invm;
  const double *restrict hist = sim->nbr->hist;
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

/* kept out of line: inlined into the scatter loop, GCC 12 no longer vectorises it */
__attribute__((noinline)) static void batch_eval_pairs(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                       sf_cbatch *restrict b) {
  batch_eval_body(sim, pt, b, 0);
}
__attribute__((noinline)) static void batch_eval_uniform(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                         sf_cbatch *restrict b) {
  batch_eval_body(sim, pt, b, 1);
}

/* Evaluate the batch and scatter forces, torques and springs in list order. */
static void batch_flush(sf_sim *sim, const sf_pairtab *pt, sf_cbatch *restrict b) {
  sf_particles *p = &sim->p;
  const double *restrict r = p->r;
  double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
  double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
  double *restrict hist = sim->nbr->hist;
  const int m = b->n;
  if (pt->uniform)
    batch_eval_uniform(sim, pt, b);
  else
    batch_eval_pairs(sim, pt, b);
  for (int c = 0; c < m; c++) {
    const int32_t i = b->i[c], j = b->j[c];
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

static void slab_forces(sf_sim *sim, const sf_pairtab *pt, int s) {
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
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__BMI2__)
  /* AVX-512VL on 256-bit vectors: the slab's entries 4 at a time, across particle
   * boundaries (li gives each entry's i), so no branch depends on how many neighbours a
   * particle has. The same operations in the same order as the scalar loop below, so both
   * give the same bits; the touching entries are compressed in registers and appended to the
   * batch in list order. */
  const __m128i idxmask = _mm_set1_epi32((int)SF_NBR_INDEX_MASK);
  const __m128i iota = _mm_setr_epi32(0, 1, 2, 3);
  const int32_t *restrict li = nb->li;
  const uint8_t *restrict lp = nb->lp;
  /* shift[26] = (L_x, L_y, L_z): shift[code] = w * L with w in {-1, 0, 1} per axis */
  const __m256d Lx = _mm256_set1_pd(nb->shift[26][0]), Ly = _mm256_set1_pd(nb->shift[26][1]);
  const __m256d Lz = _mm256_set1_pd(nb->shift[26][2]);
  const int32_t kb = off[i0], ke = off[i1];
  for (int32_t k = kb; k < ke; k += 4) {
    const int left = ke - k;
    const __mmask8 m = left >= 4 ? (__mmask8)0xf : (__mmask8)((1u << left) - 1u);
    const __m128i iv = _mm_maskz_loadu_epi32(m, li + k);
    const __m128i e = _mm_maskz_loadu_epi32(m, jl + k);
    const __m128i jv = _mm_and_si128(e, idxmask);
    /* image code (w_x + 1) * 9 + (w_y + 1) * 3 + (w_z + 1) -> shift w * L, as the table */
    const __m128i code = _mm_srli_epi32(e, SF_NBR_CODE_SHIFT);
    const __m128i cx = _mm_srli_epi32(_mm_mullo_epi32(code, _mm_set1_epi32(57)), 9); /* code / 9 */
    const __m128i cyz = _mm_sub_epi32(code, _mm_mullo_epi32(cx, _mm_set1_epi32(9)));
    const __m128i cy = _mm_srli_epi32(_mm_mullo_epi32(cyz, _mm_set1_epi32(11)), 5); /* cyz / 3 */
    const __m128i cz = _mm_sub_epi32(cyz, _mm_mullo_epi32(cy, _mm_set1_epi32(3)));
    const __m128i one = _mm_set1_epi32(1);
    const __m256d sx = _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_sub_epi32(cx, one)), Lx);
    const __m256d sy = _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_sub_epi32(cy, one)), Ly);
    const __m256d sz = _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_sub_epi32(cz, one)), Lz);
    const __m256d zero = _mm256_setzero_pd();
    const __m256d xi = _mm256_mmask_i32gather_pd(zero, m, iv, x, 8);
    const __m256d yi = _mm256_mmask_i32gather_pd(zero, m, iv, y, 8);
    const __m256d zi = _mm256_mmask_i32gather_pd(zero, m, iv, z, 8);
    const __m256d ri = _mm256_mmask_i32gather_pd(zero, m, iv, r, 8);
    const __m256d xj = _mm256_mmask_i32gather_pd(zero, m, jv, x, 8);
    const __m256d yj = _mm256_mmask_i32gather_pd(zero, m, jv, y, 8);
    const __m256d zj = _mm256_mmask_i32gather_pd(zero, m, jv, z, 8);
    const __m256d rj = _mm256_mmask_i32gather_pd(zero, m, jv, r, 8);
    const __m256d dx = _mm256_sub_pd(_mm256_sub_pd(xi, xj), sx);
    const __m256d dy = _mm256_sub_pd(_mm256_sub_pd(yi, yj), sy);
    const __m256d dz = _mm256_sub_pd(_mm256_sub_pd(zi, zj), sz);
    const __m256d rs = _mm256_add_pd(ri, rj);
    const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __mmask8 touch = _mm256_mask_cmp_pd_mask(m, r2, _mm256_mul_pd(rs, rs), _CMP_LT_OQ);
    /* contact flags: 4 bytes per group, disjoint from the previous group's (no stalled
     * store forwarding); a contact that ended has its spring cleared (rare) */
    uint32_t tf = 0;
    if (left >= 4) {
      memcpy(&tf, tflag + k, 4);
    } else {
      for (int l = 0; l < left; l++) tf |= (uint32_t)tflag[k + l] << (8 * l);
    }
    const uint32_t tbits = (uint32_t)_pdep_u32(touch, 0x01010101u);
    const uint32_t ended = tf & ~tbits;
    if (ended) {
      for (int l = 0; l < 4; l++)
        if (ended >> (8 * l) & 1u) {
          double *h = hist + 3 * (size_t)(k + l);
          h[0] = h[1] = h[2] = 0.0;
        }
    }
    if (left >= 4) {
      memcpy(tflag + k, &tbits, 4);
    } else {
      for (int l = 0; l < left; l++) tflag[k + l] = (uint8_t)(tbits >> (8 * l));
    }
    const int c = b->n;
    /* whole-vector stores of the compressed lanes (SF_BATCH_CAP leaves room for them) */
    _mm_storeu_si128((__m128i *)(b->i + c), _mm_maskz_compress_epi32(touch, iv));
    _mm_storeu_si128((__m128i *)(b->j + c), _mm_maskz_compress_epi32(touch, jv));
    _mm_storeu_si128((__m128i *)(b->k + c), _mm_maskz_compress_epi32(touch, _mm_add_epi32(_mm_set1_epi32(k), iota)));
    uint32_t pp4 = 0;
    if (left >= 4) {
      memcpy(&pp4, lp + k, 4);
    } else {
      for (int l = 0; l < left; l++) pp4 |= (uint32_t)lp[k + l] << (8 * l);
    }
    _mm_storeu_si128((__m128i *)(b->pp + c), _mm_maskz_compress_epi32(touch, _mm_cvtepu8_epi32(_mm_cvtsi32_si128((int)pp4))));
    _mm256_storeu_pd(b->dx + c, _mm256_maskz_compress_pd(touch, dx));
    _mm256_storeu_pd(b->dy + c, _mm256_maskz_compress_pd(touch, dy));
    _mm256_storeu_pd(b->dz + c, _mm256_maskz_compress_pd(touch, dz));
    _mm256_storeu_pd(b->r2 + c, _mm256_maskz_compress_pd(touch, r2));
    const int nt = __builtin_popcount(touch);
    b->n = c + nt;
    ncontact += nt;
    if (b->n >= SF_BATCH) batch_flush(sim, pt, b);
  }
#else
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
      b->j[c] = (int32_t)j;
      b->k[c] = k;
      b->pp[c] = nb->lp[k];
      b->dx[c] = dx;
      b->dy[c] = dy;
      b->dz[c] = dz;
      b->r2[c] = r2;
      b->n = c + touch;
      ncontact += touch;
      if (b->n == SF_BATCH) batch_flush(sim, pt, b);
    }
  }
#endif
  if (b->n > 0) batch_flush(sim, pt, b);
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
  sf_pairtab pt;
  for (int a = 0; a < SF_MAX_SPECIES; a++)
    for (int c = 0; c < SF_MAX_SPECIES; c++) {
      const sf_pairp *q = &sim->pairp[a][c];
      const int k = a * SF_MAX_SPECIES + c;
      pt.kfac[k] = q->kfac;
      pt.gfac[k] = q->gfac;
      pt.kt[k] = q->kt;
      pt.gt[k] = q->gt;
      pt.mu[k] = q->mu;
      pt.ikt[k] = q->ikt;
    }
  pt.uniform = 1;
  for (int a = 0; a < sim->nspecies; a++)
    for (int c = 0; c < sim->nspecies; c++) {
      const int k = a * SF_MAX_SPECIES + c;
      if (pt.kfac[k] != pt.kfac[0] || pt.gfac[k] != pt.gfac[0] || pt.kt[k] != pt.kt[0] || pt.gt[k] != pt.gt[0] ||
          pt.mu[k] != pt.mu[0] || pt.ikt[k] != pt.ikt[0])
        pt.uniform = 0;
    }
  for (int phase = 0; phase < 3; phase++) {
#pragma omp parallel for schedule(dynamic, 1) if (sim->p.n >= SF_PAR_MIN)
    for (int s = phase; s < nslab; s += 3) slab_forces(sim, &pt, s);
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

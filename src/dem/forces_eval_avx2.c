/* The contact law over a batch, AVX2 version, chosen by CMake with forces_scan_avx2.c (a CPU
 * with AVX2 and BMI2 but no AVX-512); contract in forces_internal.h.
 *
 * GCC 12 leaves the loop of forces_eval_body.h scalar on AVX2 (its cost model rejects the
 * 22 gathers per contact), and that loop was 41 % of a heap run's samples (perf record, the
 * W = 50 d_l c_inlet 0.2 heap of the scale study at t = 3.6 s, 1 thread). Here 4 contacts go
 * at a time: each lane's particle data is read by scalar loads (vgatherdpd is microcoded on
 * AMD Zen 1 and 2, see forces_scan_avx2.c), and sf_contact_eval's operations are written out
 * as 4-lane intrinsics in exactly its order, with its selects as blends: no FMA (CMake
 * compiles the kernels with -ffp-contract=off), the same correctly rounded sqrt and
 * divisions, negation as a sign flip. So every lane gives the bits of the scalar loop, which
 * does the last n mod 4 contacts (tests/bitwise/compare and the physics tests check it). */
#include <float.h>
#include <immintrin.h>

#include "forces_eval_body.h"

#if !defined(__AVX2__)
#error "forces_eval_avx2.c needs AVX2 (CMake selects it only then)"
#endif

/* a[idx[0..3]] by scalar loads */
static inline __m256d ld4(const double *restrict a, const int32_t *restrict idx) {
  return _mm256_setr_pd(a[idx[0]], a[idx[1]], a[idx[2]], a[idx[3]]);
}

/* a[i] - a[j] per lane */
static inline __m256d diff4(const double *restrict a, const int32_t *restrict i, const int32_t *restrict j) {
  return _mm256_sub_pd(ld4(a, i), ld4(a, j));
}

/* ri a[i] + rj a[j] per lane */
static inline __m256d spin4(const double *restrict a, const int32_t *restrict i, const int32_t *restrict j, __m256d ri,
                            __m256d rj) {
  return _mm256_add_pd(_mm256_mul_pd(ri, ld4(a, i)), _mm256_mul_pd(rj, ld4(a, j)));
}

#define ADD _mm256_add_pd
#define SUB _mm256_sub_pd
#define MUL _mm256_mul_pd

/* a x + b y + c z, left to right as in C */
static inline __m256d dot3(__m256d a, __m256d x, __m256d b, __m256d y, __m256d c, __m256d z) {
  return ADD(ADD(MUL(a, x), MUL(b, y)), MUL(c, z));
}

/* The per-pair parameters of 4 lanes: broadcast (uniform) or read from the tables by the
 * lanes' species pairs. */
typedef struct pp4 {
  __m256d kfac, gfac, kt, gt, mu, ikt;
} pp4;

static inline pp4 params4(const sf_pairtab *restrict pt, const int32_t *restrict q, int uniform) {
  pp4 p;
  if (uniform) {
    p.kfac = _mm256_set1_pd(pt->kfac[0]);
    p.gfac = _mm256_set1_pd(pt->gfac[0]);
    p.kt = _mm256_set1_pd(pt->kt[0]);
    p.gt = _mm256_set1_pd(pt->gt[0]);
    p.mu = _mm256_set1_pd(pt->mu[0]);
    p.ikt = _mm256_set1_pd(pt->ikt[0]);
  } else {
    p.kfac = ld4(pt->kfac, q);
    p.gfac = ld4(pt->gfac, q);
    p.kt = ld4(pt->kt, q);
    p.gt = ld4(pt->gt, q);
    p.mu = ld4(pt->mu, q);
    p.ikt = ld4(pt->ikt, q);
  }
  return p;
}

/* Contacts c .. c + 3 of the batch: sf_forces_eval_body's lane code and sf_contact_eval,
 * operation by operation. */
static inline __attribute__((always_inline)) void eval4(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                        sf_cbatch *restrict b, int c, int uniform) {
  const sf_particles *p = &sim->p;
  const int32_t *restrict i = b->i + c, *restrict j = b->j + c;
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), sign = _mm256_set1_pd(-0.0);
  const __m256d im = ADD(ld4(p->invm, i), ld4(p->invm, j));
  const __m256d ok = _mm256_cmp_pd(im, zero, _CMP_GT_OQ);
  const __m256d ri = ld4(p->r, i), rj = ld4(p->r, j);
  const __m256d dx = _mm256_loadu_pd(b->dx + c), dy = _mm256_loadu_pd(b->dy + c), dz = _mm256_loadu_pd(b->dz + c);
  const __m256d vx = diff4(p->vx, i, j), vy = diff4(p->vy, i, j), vz = diff4(p->vz, i, j);
  const __m256d px = diff4(p->px, i, j), py = diff4(p->py, i, j), pz = diff4(p->pz, i, j);
  const __m256d sx = spin4(p->wx, i, j, ri, rj), sy = spin4(p->wy, i, j, ri, rj), sz = spin4(p->wz, i, j, ri, rj);
  const __m256d rsum = ADD(ri, rj);
  const __m256d invm = _mm256_blendv_pd(one, im, ok);
  const pp4 pp = params4(pt, b->pp + c, uniform);
  const __m256d kfac = _mm256_and_pd(pp.kfac, ok), gfac = _mm256_and_pd(pp.gfac, ok), mu = _mm256_and_pd(pp.mu, ok);
  const __m256d r2 = _mm256_loadu_pd(b->r2 + c);
  const __m256d rinv = _mm256_div_pd(one, _mm256_sqrt_pd(r2));
  const __m256d rr = MUL(r2, rinv);
  const __m256d nx = MUL(dx, rinv), ny = MUL(dy, rinv), nz = MUL(dz, rinv), delta = SUB(rsum, rr);
  int32_t k3[4];
  for (int l = 0; l < 4; l++) k3[l] = 3 * b->k[c + l];
  const double *restrict hist = b->hist;
  const __m256d h0 = _mm256_setr_pd(hist[k3[0]], hist[k3[1]], hist[k3[2]], hist[k3[3]]);
  const __m256d h1 = _mm256_setr_pd(hist[k3[0] + 1], hist[k3[1] + 1], hist[k3[2] + 1], hist[k3[3] + 1]);
  const __m256d h2 = _mm256_setr_pd(hist[k3[0] + 2], hist[k3[1] + 2], hist[k3[2] + 2], hist[k3[3] + 2]);
  /* sf_contact_eval */
  const __m256d meff = _mm256_div_pd(one, invm);
  const __m256d kn = MUL(meff, kfac), gn = MUL(meff, gfac);
  const __m256d vnp = dot3(ADD(vx, px), nx, ADD(vy, py), ny, ADD(vz, pz), nz);
  const __m256d fn = SUB(MUL(kn, delta), MUL(gn, vnp));
  const __m256d vrx = SUB(vx, SUB(MUL(sy, nz), MUL(sz, ny)));
  const __m256d vry = SUB(vy, SUB(MUL(sz, nx), MUL(sx, nz)));
  const __m256d vrz = SUB(vz, SUB(MUL(sx, ny), MUL(sy, nx)));
  const __m256d vrn = dot3(vrx, nx, vry, ny, vrz, nz);
  const __m256d vtx = SUB(vrx, MUL(vrn, nx)), vty = SUB(vry, MUL(vrn, ny)), vtz = SUB(vrz, MUL(vrn, nz));
  const __m256d hn = dot3(h0, nx, h1, ny, h2, nz);
  const __m256d dt = _mm256_set1_pd(sim->dt);
  __m256d hx = ADD(SUB(h0, MUL(hn, nx)), MUL(vtx, dt));
  __m256d hy = ADD(SUB(h1, MUL(hn, ny)), MUL(vty, dt));
  __m256d hz = ADD(SUB(h2, MUL(hn, nz)), MUL(vtz, dt));
  const __m256d kt = MUL(pp.kt, kn), gt = MUL(pp.gt, gn);
  const __m256d mkt = _mm256_xor_pd(kt, sign);
  __m256d ftx = SUB(MUL(mkt, hx), MUL(gt, vtx));
  __m256d fty = SUB(MUL(mkt, hy), MUL(gt, vty));
  __m256d ftz = SUB(MUL(mkt, hz), MUL(gt, vtz));
  const __m256d ft2 = dot3(ftx, ftx, fty, fty, ftz, ftz);
  const __m256d fmax = MUL(mu, _mm256_blendv_pd(zero, fn, _mm256_cmp_pd(fn, zero, _CMP_GT_OQ)));
  const __m256d slide = _mm256_cmp_pd(ft2, MUL(fmax, fmax), _CMP_GT_OQ);
  const __m256d scale =
      _mm256_blendv_pd(one, _mm256_div_pd(fmax, _mm256_sqrt_pd(ADD(ft2, _mm256_set1_pd(DBL_MIN)))), slide);
  ftx = MUL(ftx, scale);
  fty = MUL(fty, scale);
  ftz = MUL(ftz, scale);
  const __m256d ikt = MUL(invm, pp.ikt);
  hx = _mm256_blendv_pd(hx, MUL(_mm256_xor_pd(ADD(ftx, MUL(gt, vtx)), sign), ikt), slide);
  hy = _mm256_blendv_pd(hy, MUL(_mm256_xor_pd(ADD(fty, MUL(gt, vty)), sign), ikt), slide);
  hz = _mm256_blendv_pd(hz, MUL(_mm256_xor_pd(ADD(ftz, MUL(gt, vtz)), sign), ikt), slide);
  _mm256_storeu_pd(b->hx + c, hx);
  _mm256_storeu_pd(b->hy + c, hy);
  _mm256_storeu_pd(b->hz + c, hz);
  _mm256_storeu_pd(b->fx + c, ADD(MUL(fn, nx), ftx));
  _mm256_storeu_pd(b->fy + c, ADD(MUL(fn, ny), fty));
  _mm256_storeu_pd(b->fz + c, ADD(MUL(fn, nz), ftz));
  _mm256_storeu_pd(b->qx + c, _mm256_xor_pd(SUB(MUL(ny, ftz), MUL(nz, fty)), sign));
  _mm256_storeu_pd(b->qy + c, _mm256_xor_pd(SUB(MUL(nz, ftx), MUL(nx, ftz)), sign));
  _mm256_storeu_pd(b->qz + c, _mm256_xor_pd(SUB(MUL(nx, fty), MUL(ny, ftx)), sign));
}

static inline __attribute__((always_inline)) void eval_all(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                           sf_cbatch *restrict b, int uniform) {
  const int n4 = b->n & ~3;
  for (int c = 0; c < n4; c += 4) eval4(sim, pt, b, c, uniform);
  sf_forces_eval_body(sim, pt, b, n4, uniform);
}

void sf_forces_eval(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b) {
  if (pt->uniform)
    eval_all(sim, pt, b, 1);
  else
    eval_all(sim, pt, b, 0);
}

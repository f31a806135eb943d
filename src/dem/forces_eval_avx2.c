/* The contact law over a batch, AVX2 version, chosen by CMake with forces_scan_avx2.c (a CPU
 * with AVX2 and BMI2 but no AVX-512); contract in forces_internal.h.
 *
 * GCC 12 leaves the loop of forces_eval_body.h scalar on AVX2 (its cost model rejects the
 * 22 gathers per contact), and that loop was 41 % of a heap run's samples (perf record, the
 * W = 50 d_l c_inlet 0.2 heap of the scale study at t = 3.6 s, 1 thread). Here 4 contacts go
 * at a time: each lane's particle data is read by scalar loads (vgatherdpd is microcoded on
 * AMD Zen 1 and 2, and slower than lane loads on Zen 5 too, bench/README.md, session 18), the
 * first particle's by one vector load and a permutation when the 4 lanes' first particles are
 * consecutive (forces_avx2_owners.h), and sf_contact_eval's operations are written out as
 * 4-lane intrinsics in exactly its order (law4, shared with the wall law), with its selects as
 * blends: no FMA (CMake compiles the kernels with -ffp-contract=off), the same correctly
 * rounded sqrt and divisions, negation as a sign flip. So every lane gives the bits of the
 * scalar loop (tests/bitwise/compare and the physics tests check it); the batch comes padded to
 * whole vectors (sf_cbatch_pad), so no contact is left to a scalar remainder. */
#include <float.h>
#include <immintrin.h>

#include "forces_avx2_owners.h"
#include "forces_eval_body.h"

#if !defined(__AVX2__)
#error "forces_eval_avx2.c needs AVX2 (CMake selects it only then)"
#endif

/* a[idx[0..3]] by scalar loads */
static inline __m256d ld4(const double *restrict a, const int32_t *restrict idx) {
  return _mm256_setr_pd(a[idx[0]], a[idx[1]], a[idx[2]], a[idx[3]]);
}

/* The lanes' first particles: 4 consecutive ones (forces_avx2_owners.h) or any. */
typedef struct own4 {
  const int32_t *i; /* the lanes' indices */
  int32_t i0;       /* with cons: i[0], and sel the lanes' permutation */
  __m256i sel;
} own4;

/* a[i] per lane for the lanes' first particles o */
static inline __m256d ldi4(const double *restrict a, const own4 *o, const int cons) {
  return cons ? sf_owners4(a, o->i0, o->sel) : ld4(a, o->i);
}

/* a[i] - a[j] per lane */
static inline __m256d diff4(const double *restrict a, const own4 *i, const int32_t *restrict j, const int cons) {
  return _mm256_sub_pd(ldi4(a, i, cons), ld4(a, j));
}

/* ri a[i] + rj a[j] per lane */
static inline __m256d spin4(const double *restrict a, const own4 *i, const int32_t *restrict j, __m256d ri, __m256d rj,
                            const int cons) {
  return _mm256_add_pd(_mm256_mul_pd(ri, ldi4(a, i, cons)), _mm256_mul_pd(rj, ld4(a, j)));
}

/* one spring (3 floats, 4-byte aligned) as the low lanes of a vector, lane 3 zero: an
 * 8-byte and a 4-byte load, never past the spring's end */
static inline __m128 spring_row(const sf_spring *h) {
  return _mm_movelh_ps(_mm_loadl_pi(_mm_setzero_ps(), (const __m64 *)h), _mm_load_ss(h + 2));
}

/* the springs hist[k3[l] .. k3[l] + 2] of 4 lanes, widened to double, one vector per
 * component (exact: every float is a double) */
static inline void springs4(const sf_spring *restrict hist, const int32_t k3[4], __m256d *h0, __m256d *h1,
                            __m256d *h2) {
  __m128 a = spring_row(hist + k3[0]), b = spring_row(hist + k3[1]);
  __m128 c = spring_row(hist + k3[2]), d = spring_row(hist + k3[3]);
  _MM_TRANSPOSE4_PS(a, b, c, d);
  *h0 = _mm256_cvtps_pd(a);
  *h1 = _mm256_cvtps_pd(b);
  *h2 = _mm256_cvtps_pd(c);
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

/* sf_contact_eval on 4 lanes, operation by operation (its inputs as vectors: the pair's
 * relative velocity v, predictor increment difference p, spin sum s, the lanes' 1/m_eff, the
 * parameters, the normal, overlap and spring); shared by the pair law and the wall law. */
typedef struct law4_in {
  __m256d vx, vy, vz, px, py, pz, sx, sy, sz, invm, nx, ny, nz, delta, h0, h1, h2;
  __m256d kfac, gfac, kt, gt, mu, ikt;
} law4_in;
typedef struct law4_out {
  __m256d hx, hy, hz, fx, fy, fz, qx, qy, qz;
} law4_out;

static inline __attribute__((always_inline)) void law4(const law4_in *restrict in, double dt_, law4_out *restrict o) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), sign = _mm256_set1_pd(-0.0);
  const __m256d vx = in->vx, vy = in->vy, vz = in->vz, px = in->px, py = in->py, pz = in->pz;
  const __m256d sx = in->sx, sy = in->sy, sz = in->sz, invm = in->invm, nx = in->nx, ny = in->ny, nz = in->nz;
  const __m256d delta = in->delta, h0 = in->h0, h1 = in->h1, h2 = in->h2, kfac = in->kfac, gfac = in->gfac;
  const __m256d mu = in->mu;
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
  const __m256d dt = _mm256_set1_pd(dt_);
  __m256d hx = ADD(SUB(h0, MUL(hn, nx)), MUL(vtx, dt));
  __m256d hy = ADD(SUB(h1, MUL(hn, ny)), MUL(vty, dt));
  __m256d hz = ADD(SUB(h2, MUL(hn, nz)), MUL(vtz, dt));
  const __m256d kt = MUL(in->kt, kn), gt = MUL(in->gt, gn);
  const __m256d mkt = _mm256_xor_pd(kt, sign);
  __m256d ftx = SUB(MUL(mkt, hx), MUL(gt, vtx));
  __m256d fty = SUB(MUL(mkt, hy), MUL(gt, vty));
  __m256d ftz = SUB(MUL(mkt, hz), MUL(gt, vtz));
  const __m256d ft2 = dot3(ftx, ftx, fty, fty, ftz, ftz);
  const __m256d fmax = MUL(mu, _mm256_blendv_pd(zero, fn, _mm256_cmp_pd(fn, zero, _CMP_GT_OQ)));
  const __m256d slide = _mm256_cmp_pd(ft2, MUL(fmax, fmax), _CMP_GT_OQ);
  /* the Coulomb truncation, blended in where a lane slides; always computed: a branch on
   * whether any lane slides was mispredicted often in a flowing heap (bench/README.md, session
   * 18), and where no lane slides the blends keep every value, so the same bits */
  {
    const __m256d scale =
        _mm256_blendv_pd(one, _mm256_div_pd(fmax, _mm256_sqrt_pd(ADD(ft2, _mm256_set1_pd(DBL_MIN)))), slide);
    ftx = MUL(ftx, scale);
    fty = MUL(fty, scale);
    ftz = MUL(ftz, scale);
    const __m256d ikt = MUL(invm, in->ikt);
    hx = _mm256_blendv_pd(hx, MUL(_mm256_xor_pd(ADD(ftx, MUL(gt, vtx)), sign), ikt), slide);
    hy = _mm256_blendv_pd(hy, MUL(_mm256_xor_pd(ADD(fty, MUL(gt, vty)), sign), ikt), slide);
    hz = _mm256_blendv_pd(hz, MUL(_mm256_xor_pd(ADD(ftz, MUL(gt, vtz)), sign), ikt), slide);
  }
  o->hx = hx;
  o->hy = hy;
  o->hz = hz;
  o->fx = ADD(MUL(fn, nx), ftx);
  o->fy = ADD(MUL(fn, ny), fty);
  o->fz = ADD(MUL(fn, nz), ftz);
  o->qx = _mm256_xor_pd(SUB(MUL(ny, ftz), MUL(nz, fty)), sign);
  o->qy = _mm256_xor_pd(SUB(MUL(nz, ftx), MUL(nx, ftz)), sign);
  o->qz = _mm256_xor_pd(SUB(MUL(nx, fty), MUL(ny, ftx)), sign);
}

/* The law's results at h, f and q (the x, y and z arrays of a pair or wall batch at the
 * group's first contact). */
static inline void law4_store(const law4_out *o, double *hx, double *fx, double *qx, double *hy, double *fy, double *qy,
                              double *hz, double *fz, double *qz) {
  _mm256_storeu_pd(hx, o->hx);
  _mm256_storeu_pd(hy, o->hy);
  _mm256_storeu_pd(hz, o->hz);
  _mm256_storeu_pd(fx, o->fx);
  _mm256_storeu_pd(fy, o->fy);
  _mm256_storeu_pd(fz, o->fz);
  _mm256_storeu_pd(qx, o->qx);
  _mm256_storeu_pd(qy, o->qy);
  _mm256_storeu_pd(qz, o->qz);
}

/* The first particles of the 4 lanes at i (of n particles): *cons is 1 when they are 4
 * consecutive ones (forces_avx2_owners.h), with the lanes' permutation. */
static inline own4 own4_of(const int32_t *i, size_t n, int *cons) {
  own4 o = {.i = i, .i0 = i[0], .sel = _mm256_setzero_si256()};
  const __m128i d = sf_owners_offsets(_mm_loadu_si128((const __m128i *)i), _mm_set1_epi32(-1));
  *cons = sf_owners_ok(d, o.i0, n);
  if (*cons) o.sel = sf_owners_sel(d);
  return o;
}

/* Contacts c .. c + 3 of the batch: sf_forces_eval_body's lane code and sf_contact_eval,
 * operation by operation. */
static inline __attribute__((always_inline)) void eval4(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                        sf_cbatch *restrict b, int c, int uniform, const own4 *i,
                                                        const int cons) {
  const sf_particles *p = &sim->p;
  const int32_t *restrict j = b->j + c;
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d im = ADD(ldi4(p->invm, i, cons), ld4(p->invm, j));
  const __m256d ok = _mm256_cmp_pd(im, zero, _CMP_GT_OQ);
  const __m256d ri = ldi4(p->r, i, cons), rj = ld4(p->r, j);
  const __m256d dx = _mm256_loadu_pd(b->dx + c), dy = _mm256_loadu_pd(b->dy + c), dz = _mm256_loadu_pd(b->dz + c);
  const __m256d vx = diff4(p->vx, i, j, cons), vy = diff4(p->vy, i, j, cons), vz = diff4(p->vz, i, j, cons);
  const __m256d px = diff4(p->px, i, j, cons), py = diff4(p->py, i, j, cons), pz = diff4(p->pz, i, j, cons);
  const __m256d sx = spin4(p->wx, i, j, ri, rj, cons), sy = spin4(p->wy, i, j, ri, rj, cons);
  const __m256d sz = spin4(p->wz, i, j, ri, rj, cons);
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
  __m256d h0, h1, h2;
  springs4(b->hist, k3, &h0, &h1, &h2);
  const law4_in in = {vx, vy,    vz, px, py, pz,   sx,   sy,    sz,    invm, nx,    ny,
                      nz, delta, h0, h1, h2, kfac, gfac, pp.kt, pp.gt, mu,   pp.ikt};
  law4_out o;
  law4(&in, sim->dt, &o);
  law4_store(&o, b->hx + c, b->fx + c, b->qx + c, b->hy + c, b->fy + c, b->qy + c, b->hz + c, b->fz + c, b->qz + c);
}

static inline __attribute__((always_inline)) void eval_all(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                           sf_cbatch *restrict b, int uniform) {
  const int n4 = (b->n + 3) & ~3; /* the pads of sf_forces_flush */
  const size_t n = sim->p.n;
  for (int c = 0; c < n4; c += 4) {
    int cons;
    const own4 o = own4_of(b->i + c, n, &cons);
    if (cons)
      eval4(sim, pt, b, c, uniform, &o, 1);
    else
      eval4(sim, pt, b, c, uniform, &o, 0);
  }
}

void sf_forces_eval(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b) {
  if (pt->uniform)
    eval_all(sim, pt, b, 1);
  else
    eval_all(sim, pt, b, 0);
}

/* Wall contacts c .. c + 3 of a wall batch: sf_forces_eval_walls_body's lane code, particle
 * i against wall w at rest, through law4. */
static inline __attribute__((always_inline)) void walls4(const sf_sim *restrict sim, const sf_spring *restrict hist,
                                                         sf_wbatch *restrict b, int c, const own4 *i, const int cons) {
  const sf_particles *p = &sim->p;
  const int32_t *w = b->w + c;
  const sf_wall *wl[4] = {&sim->walls[w[0]], &sim->walls[w[1]], &sim->walls[w[2]], &sim->walls[w[3]]};
  const sf_pairp *wp[4] = {&sim->wallp[w[0]], &sim->wallp[w[1]], &sim->wallp[w[2]], &sim->wallp[w[3]]};
  const __m256d ri = ldi4(p->r, i, cons);
  law4_in in;
  in.vx = ldi4(p->vx, i, cons);
  in.vy = ldi4(p->vy, i, cons);
  in.vz = ldi4(p->vz, i, cons);
  in.px = ldi4(p->px, i, cons);
  in.py = ldi4(p->py, i, cons);
  in.pz = ldi4(p->pz, i, cons);
  in.sx = MUL(ri, ldi4(p->wx, i, cons));
  in.sy = MUL(ri, ldi4(p->wy, i, cons));
  in.sz = MUL(ri, ldi4(p->wz, i, cons));
  in.invm = ldi4(p->invm, i, cons);
  in.nx = _mm256_setr_pd(wl[0]->n[0], wl[1]->n[0], wl[2]->n[0], wl[3]->n[0]);
  in.ny = _mm256_setr_pd(wl[0]->n[1], wl[1]->n[1], wl[2]->n[1], wl[3]->n[1]);
  in.nz = _mm256_setr_pd(wl[0]->n[2], wl[1]->n[2], wl[2]->n[2], wl[3]->n[2]);
  in.delta = _mm256_loadu_pd(b->delta + c);
  in.kfac = _mm256_setr_pd(wp[0]->kfac, wp[1]->kfac, wp[2]->kfac, wp[3]->kfac);
  in.gfac = _mm256_setr_pd(wp[0]->gfac, wp[1]->gfac, wp[2]->gfac, wp[3]->gfac);
  in.kt = _mm256_setr_pd(wp[0]->kt, wp[1]->kt, wp[2]->kt, wp[3]->kt);
  in.gt = _mm256_setr_pd(wp[0]->gt, wp[1]->gt, wp[2]->gt, wp[3]->gt);
  in.mu = _mm256_setr_pd(wp[0]->mu, wp[1]->mu, wp[2]->mu, wp[3]->mu);
  in.ikt = _mm256_setr_pd(wp[0]->ikt, wp[1]->ikt, wp[2]->ikt, wp[3]->ikt);
  int32_t k3[4];
  for (int l = 0; l < 4; l++) k3[l] = 3 * b->k[c + l];
  springs4(hist, k3, &in.h0, &in.h1, &in.h2);
  law4_out o;
  law4(&in, sim->dt, &o);
  law4_store(&o, b->hx + c, b->fx + c, b->qx + c, b->hy + c, b->fy + c, b->qy + c, b->hz + c, b->fz + c, b->qz + c);
}

void sf_forces_eval_walls(const sf_sim *sim, const sf_spring *hist, sf_wbatch *b) {
  const int n4 = (b->n + 3) & ~3; /* the pads of wall_forces (forces.c) */
  const size_t n = sim->p.n;
  for (int c = 0; c < n4; c += 4) {
    int cons;
    const own4 o = own4_of(b->i + c, n, &cons);
    if (cons)
      walls4(sim, hist, b, c, &o, 1);
    else
      walls4(sim, hist, b, c, &o, 0);
  }
}

/* ---- the mixed-precision law, 8 contacts at a time (sf_forces_eval_mixed) ----
 * Each lane's two operand rows of sim->kin32 come in by one vector load each (32 and 16 bytes)
 * and are transposed into 8-lane vectors; the pair geometry and the spring, stored in double,
 * are converted (cvtpd2ps rounds as the scalar casts do); then sf_contact_eval_f operation by
 * operation, as eval4 does for sf_contact_eval; the batch comes padded to whole vectors. */

#define ADDF _mm256_add_ps
#define SUBF _mm256_sub_ps
#define MULF _mm256_mul_ps

/* rows a + 8 idx[l] (l = 0 .. 7) transposed: out[e] holds element e of the 8 rows */
static inline void rows8(const float *restrict a, const int32_t *restrict idx, __m256 out[8]) {
  __m256 r[8];
  for (int l = 0; l < 8; l++) r[l] = _mm256_load_ps(a + 8 * (size_t)idx[l]);
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  out[0] = _mm256_permute2f128_ps(u0, u4, 0x20);
  out[1] = _mm256_permute2f128_ps(u1, u5, 0x20);
  out[2] = _mm256_permute2f128_ps(u2, u6, 0x20);
  out[3] = _mm256_permute2f128_ps(u3, u7, 0x20);
  out[4] = _mm256_permute2f128_ps(u0, u4, 0x31);
  out[5] = _mm256_permute2f128_ps(u1, u5, 0x31);
  out[6] = _mm256_permute2f128_ps(u2, u6, 0x31);
  out[7] = _mm256_permute2f128_ps(u3, u7, 0x31);
}

/* 8 rows of 4 floats (m[l] for lane l) transposed: out[e] holds element e (e < 3) */
static inline void rows4(const __m128 m[8], __m256 out[3]) {
  const __m256 r0 = _mm256_set_m128(m[4], m[0]), r1 = _mm256_set_m128(m[5], m[1]);
  const __m256 r2 = _mm256_set_m128(m[6], m[2]), r3 = _mm256_set_m128(m[7], m[3]);
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
  out[0] = _mm256_shuffle_ps(t0, t2, 0x44);
  out[1] = _mm256_shuffle_ps(t0, t2, 0xEE);
  out[2] = _mm256_shuffle_ps(t1, t3, 0x44);
}

/* the spin rows r w of sim->kin32.b for the 8 lanes */
static inline void spin8(const float *restrict kb, const int32_t *restrict idx, __m256 out[3]) {
  __m128 m[8];
  for (int l = 0; l < 8; l++) m[l] = _mm_load_ps(kb + 4 * (size_t)idx[l]);
  rows4(m, out);
}

/* the springs hist[3 k .. 3 k + 2] of the 8 lanes */
static inline void springs8(const sf_spring *restrict hist, const int32_t *restrict k, __m256 out[3]) {
  __m128 m[8];
  for (int l = 0; l < 8; l++) m[l] = spring_row(hist + 3 * (size_t)k[l]);
  rows4(m, out);
}

/* a[0 .. 7] converted to single precision */
static inline __m256 cvt8(const double *restrict a) {
  return _mm256_set_m128(_mm256_cvtpd_ps(_mm256_loadu_pd(a + 4)), _mm256_cvtpd_ps(_mm256_loadu_pd(a)));
}

static inline __m256 dot3f(__m256 a, __m256 x, __m256 b, __m256 y, __m256 c, __m256 z) {
  return ADDF(ADDF(MULF(a, x), MULF(b, y)), MULF(c, z));
}

/* a[q[0 .. 7]] by scalar loads */
static inline __m256 ld8f(const float *restrict a, const int32_t *restrict q) {
  return _mm256_setr_ps(a[q[0]], a[q[1]], a[q[2]], a[q[3]], a[q[4]], a[q[5]], a[q[6]], a[q[7]]);
}

typedef struct pp8 {
  __m256 kfac, gfac, kt, gt, mu, ikt;
} pp8;

static inline pp8 params8(const sf_pairtab *restrict pt, const int32_t *restrict q, int uniform) {
  pp8 p;
  if (uniform) {
    p.kfac = _mm256_set1_ps(pt->kfac_f[0]);
    p.gfac = _mm256_set1_ps(pt->gfac_f[0]);
    p.kt = _mm256_set1_ps(pt->kt_f[0]);
    p.gt = _mm256_set1_ps(pt->gt_f[0]);
    p.mu = _mm256_set1_ps(pt->mu_f[0]);
    p.ikt = _mm256_set1_ps(pt->ikt_f[0]);
  } else {
    p.kfac = ld8f(pt->kfac_f, q);
    p.gfac = ld8f(pt->gfac_f, q);
    p.kt = ld8f(pt->kt_f, q);
    p.gt = ld8f(pt->gt_f, q);
    p.mu = ld8f(pt->mu_f, q);
    p.ikt = ld8f(pt->ikt_f, q);
  }
  return p;
}

/* Contacts c .. c + 7: sf_forces_eval_body_f's lane code and sf_contact_eval_f, operation by
 * operation. */
static inline __attribute__((always_inline)) void eval8(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                        sf_cbatch *restrict b, int c, int uniform) {
  const int32_t *restrict i = b->i + c, *restrict j = b->j + c;
  __m256 ai[8], aj[8], si[3], sj[3], hh[3];
  rows8(sim->kin32.a, i, ai);
  rows8(sim->kin32.a, j, aj);
  spin8(sim->kin32.b, i, si);
  spin8(sim->kin32.b, j, sj);
  springs8(b->hist, b->k + c, hh);
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), sign = _mm256_set1_ps(-0.0f);
  const __m256 im = ADDF(ai[7], aj[7]);
  const __m256 ok = _mm256_cmp_ps(im, zero, _CMP_GT_OQ);
  const __m256 vx = SUBF(ai[0], aj[0]), vy = SUBF(ai[1], aj[1]), vz = SUBF(ai[2], aj[2]);
  const __m256 ux = SUBF(ai[3], aj[3]), uy = SUBF(ai[4], aj[4]), uz = SUBF(ai[5], aj[5]);
  const __m256 sx = ADDF(si[0], sj[0]), sy = ADDF(si[1], sj[1]), sz = ADDF(si[2], sj[2]);
  const __m256 rsum = ADDF(ai[6], aj[6]);
  const __m256 invm = _mm256_blendv_ps(one, im, ok);
  const pp8 pp = params8(pt, b->pp + c, uniform);
  const __m256 kfac = _mm256_and_ps(pp.kfac, ok), gfac = _mm256_and_ps(pp.gfac, ok), mu = _mm256_and_ps(pp.mu, ok);
  const __m256 r2 = cvt8(b->r2 + c);
  const __m256 rinv = _mm256_div_ps(one, _mm256_sqrt_ps(r2));
  const __m256 rr = MULF(r2, rinv);
  const __m256 nx = MULF(cvt8(b->dx + c), rinv), ny = MULF(cvt8(b->dy + c), rinv), nz = MULF(cvt8(b->dz + c), rinv);
  const __m256 delta = SUBF(rsum, rr);
  /* sf_contact_eval_f */
  const __m256 meff = _mm256_div_ps(one, invm);
  const __m256 kn = MULF(meff, kfac), gn = MULF(meff, gfac);
  const __m256 vnp = dot3f(ux, nx, uy, ny, uz, nz);
  const __m256 fn = SUBF(MULF(kn, delta), MULF(gn, vnp));
  const __m256 vrx = SUBF(vx, SUBF(MULF(sy, nz), MULF(sz, ny)));
  const __m256 vry = SUBF(vy, SUBF(MULF(sz, nx), MULF(sx, nz)));
  const __m256 vrz = SUBF(vz, SUBF(MULF(sx, ny), MULF(sy, nx)));
  const __m256 vrn = dot3f(vrx, nx, vry, ny, vrz, nz);
  const __m256 vtx = SUBF(vrx, MULF(vrn, nx)), vty = SUBF(vry, MULF(vrn, ny)), vtz = SUBF(vrz, MULF(vrn, nz));
  const __m256 hn = dot3f(hh[0], nx, hh[1], ny, hh[2], nz);
  const __m256 dt = _mm256_set1_ps((float)sim->dt);
  __m256 hx = ADDF(SUBF(hh[0], MULF(hn, nx)), MULF(vtx, dt));
  __m256 hy = ADDF(SUBF(hh[1], MULF(hn, ny)), MULF(vty, dt));
  __m256 hz = ADDF(SUBF(hh[2], MULF(hn, nz)), MULF(vtz, dt));
  const __m256 kt = MULF(pp.kt, kn), gt = MULF(pp.gt, gn);
  const __m256 mkt = _mm256_xor_ps(kt, sign);
  __m256 ftx = SUBF(MULF(mkt, hx), MULF(gt, vtx));
  __m256 fty = SUBF(MULF(mkt, hy), MULF(gt, vty));
  __m256 ftz = SUBF(MULF(mkt, hz), MULF(gt, vtz));
  const __m256 ft2 = dot3f(ftx, ftx, fty, fty, ftz, ftz);
  const __m256 fmax = MULF(mu, _mm256_blendv_ps(zero, fn, _mm256_cmp_ps(fn, zero, _CMP_GT_OQ)));
  const __m256 slide = _mm256_cmp_ps(ft2, MULF(fmax, fmax), _CMP_GT_OQ);
  const __m256 scale =
      _mm256_blendv_ps(one, _mm256_div_ps(fmax, _mm256_sqrt_ps(ADDF(ft2, _mm256_set1_ps(FLT_MIN)))), slide);
  ftx = MULF(ftx, scale);
  fty = MULF(fty, scale);
  ftz = MULF(ftz, scale);
  const __m256 ikt = MULF(invm, pp.ikt);
  hx = _mm256_blendv_ps(hx, MULF(_mm256_xor_ps(ADDF(ftx, MULF(gt, vtx)), sign), ikt), slide);
  hy = _mm256_blendv_ps(hy, MULF(_mm256_xor_ps(ADDF(fty, MULF(gt, vty)), sign), ikt), slide);
  hz = _mm256_blendv_ps(hz, MULF(_mm256_xor_ps(ADDF(ftz, MULF(gt, vtz)), sign), ikt), slide);
  _mm256_storeu_ps(b->hxf + c, hx);
  _mm256_storeu_ps(b->hyf + c, hy);
  _mm256_storeu_ps(b->hzf + c, hz);
  _mm256_storeu_ps(b->fxf + c, ADDF(MULF(fn, nx), ftx));
  _mm256_storeu_ps(b->fyf + c, ADDF(MULF(fn, ny), fty));
  _mm256_storeu_ps(b->fzf + c, ADDF(MULF(fn, nz), ftz));
  _mm256_storeu_ps(b->qxf + c, _mm256_xor_ps(SUBF(MULF(ny, ftz), MULF(nz, fty)), sign));
  _mm256_storeu_ps(b->qyf + c, _mm256_xor_ps(SUBF(MULF(nz, ftx), MULF(nx, ftz)), sign));
  _mm256_storeu_ps(b->qzf + c, _mm256_xor_ps(SUBF(MULF(nx, fty), MULF(ny, ftx)), sign));
}

static inline __attribute__((always_inline)) void eval_all_f(const sf_sim *restrict sim, const sf_pairtab *restrict pt,
                                                             sf_cbatch *restrict b, int uniform) {
  const int n8 = (b->n + 7) & ~7; /* the pads of sf_forces_flush */
  for (int c = 0; c < n8; c += 8) eval8(sim, pt, b, c, uniform);
}

void sf_forces_eval_mixed(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b) {
  if (pt->uniform)
    eval_all_f(sim, pt, b, 1);
  else
    eval_all_f(sim, pt, b, 0);
}

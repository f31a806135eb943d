/* The pair scan of the force loop, AVX2 version, chosen by CMake instead of
 * forces_scan_scalar.c when the build targets a CPU with AVX2 and BMI2 but no AVX-512
 * (SEGFLUX_NATIVE; see CMakeLists.txt); contract in forces_internal.h.
 *
 * The flat loop of forces_scan_avx512.c on AVX2: the entries 4 at a time across particle
 * boundaries (own gives each entry's i), the positions read lane by lane
 * (scalar loads: vgatherdpd measured slower here, see gather4; the owners' by one vector load
 * and a permutation when they are 4 consecutive particles, forces_avx2_owners.h), the same operations in the
 * same order as the scalar scan (no FMA: CMake compiles the kernels with
 * -ffp-contract=off), so both give the same bits. AVX2 has neither mask registers nor
 * compress: the last group's lanes are loaded with _mm_maskload_epi32 (its unused lanes read
 * index 0 and are dropped from the touch mask), the compare becomes a 4-bit movemask, and that
 * mask indexes a 16-entry table of lane permutations that moves the touching lanes to the
 * front (vpermilps on the 4 int32 lanes, vpermps on the 4 doubles as 8 floats); the vectors
 * are then stored whole at the end of the batch (SF_BATCH_CAP leaves room), in list order.
 * The touch bytes of the contact flags come from the mask by a multiply instead of pdep,
 * which is microcoded on AMD Zen 1 and 2. */
#include <immintrin.h>
#include <string.h>

#include "forces_avx2_owners.h"
#include "forces_internal.h"

#if !defined(__AVX2__)
#error "forces_scan_avx2.c needs AVX2 (CMake selects it only then)"
#endif

/* compress4[m]: for the 4-bit mask m, the lanes set in m in increasing order, then zeros */
static const int32_t compress4[16][4] __attribute__((aligned(16))) = {
    {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0}, {1, 2, 0, 0}, {0, 1, 2, 0},
    {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0}, {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
/* compress8[m]: the same for 4 doubles seen as 8 floats (double lane l = floats 2l, 2l + 1) */
static const int32_t compress8[16][8] __attribute__((aligned(32))) = {
    {0, 1, 0, 1, 0, 1, 0, 1}, {0, 1, 0, 1, 0, 1, 0, 1}, {2, 3, 0, 1, 0, 1, 0, 1}, {0, 1, 2, 3, 0, 1, 0, 1},
    {4, 5, 0, 1, 0, 1, 0, 1}, {0, 1, 4, 5, 0, 1, 0, 1}, {2, 3, 4, 5, 0, 1, 0, 1}, {0, 1, 2, 3, 4, 5, 0, 1},
    {6, 7, 0, 1, 0, 1, 0, 1}, {0, 1, 6, 7, 0, 1, 0, 1}, {2, 3, 6, 7, 0, 1, 0, 1}, {0, 1, 2, 3, 6, 7, 0, 1},
    {4, 5, 6, 7, 0, 1, 0, 1}, {0, 1, 4, 5, 6, 7, 0, 1}, {2, 3, 4, 5, 6, 7, 0, 1}, {0, 1, 2, 3, 4, 5, 6, 7}};

static inline __m128i compress_epi32(__m128i v, __m128i sel) {
  return _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(v), sel));
}
static inline __m256d compress_pd(__m256d v, __m256i sel) {
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), sel));
}

/* a[idx[0..3]] by scalar loads: vgatherdpd is microcoded on AMD Zen 1 and 2, and on this
 * machine's EPYC (family 23) a version with it ran the force loop about 10 % slower, this
 * one at most as slow as the scalar scan (a loaded machine: rough numbers) */
static inline __m256d gather4(const double *restrict a, const int32_t idx[4]) {
  return _mm256_setr_pd(a[idx[0]], a[idx[1]], a[idx[2]], a[idx[3]]);
}

/* The scan itself; with per = 0 (no periodic axis: every image code is 13, whose shift is
 * +0.0 on every axis, and x - (+0.0) is x for every x) the codes are not decoded: the same
 * bits. */
static inline __attribute__((always_inline)) int64_t scan(sf_sim *sim, const sf_nbr_list *nl, int32_t k0, int32_t k1,
                                                          const int32_t *restrict own, sf_cbatch *restrict b,
                                                          const int per) {
  const sf_particles *p = &sim->p;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z, *restrict r = p->r;
  const size_t n = p->n;
  const uint32_t *restrict jl = nl->jl;
  sf_spring *restrict hist = nl->hist;
  uint8_t *restrict tflag = nl->tflag;
  int64_t ncontact = 0;
  const __m128i idxmask = _mm_set1_epi32((int)SF_NBR_INDEX_MASK);
  const __m128i iota = _mm_setr_epi32(0, 1, 2, 3);
  /* shift[26] = (L_x, L_y, L_z): shift[code] = w * L with w in {-1, 0, 1} per axis */
  const __m256d Lx = _mm256_set1_pd(nl->shift[26][0]), Ly = _mm256_set1_pd(nl->shift[26][1]);
  const __m256d Lz = _mm256_set1_pd(nl->shift[26][2]);
  for (int32_t k = k0; k < k1; k += 4) {
    const int left = k1 - k;
    __m128i iv, e, valid = _mm_set1_epi32(-1);
    unsigned lanes;
    if (left >= 4) {
      iv = _mm_loadu_si128((const __m128i *)(own + (k - k0)));
      e = _mm_loadu_si128((const __m128i *)(jl + k));
      lanes = 0xfu;
    } else { /* the last group: lanes >= left read nothing and hold index 0 */
      valid = _mm_cmpgt_epi32(_mm_set1_epi32(left), iota);
      iv = _mm_maskload_epi32(own + (k - k0), valid);
      e = _mm_maskload_epi32((const int *)(jl + k), valid);
      lanes = (1u << left) - 1u;
    }
    const __m128i jv = _mm_and_si128(e, idxmask);
    int32_t ia[4], ja[4];
    _mm_storeu_si128((__m128i *)ia, iv);
    _mm_storeu_si128((__m128i *)ja, jv);
    __m256d xi, yi, zi, ri;
    const __m128i d = sf_owners_offsets(iv, valid); /* forces_avx2_owners.h */
    if (sf_owners_ok(d, ia[0], n)) {
      const __m256i sel = sf_owners_sel(d);
      xi = sf_owners4(x, ia[0], sel);
      yi = sf_owners4(y, ia[0], sel);
      zi = sf_owners4(z, ia[0], sel);
      ri = sf_owners4(r, ia[0], sel);
    } else {
      xi = gather4(x, ia);
      yi = gather4(y, ia);
      zi = gather4(z, ia);
      ri = gather4(r, ia);
    }
    const __m256d xj = gather4(x, ja), yj = gather4(y, ja), zj = gather4(z, ja), rj = gather4(r, ja);
    __m256d dx = _mm256_sub_pd(xi, xj), dy = _mm256_sub_pd(yi, yj), dz = _mm256_sub_pd(zi, zj);
    if (per) {
      /* image code (w_x + 1) * 9 + (w_y + 1) * 3 + (w_z + 1) -> shift w * L, as the table */
      const __m128i code = _mm_srli_epi32(e, SF_NBR_CODE_SHIFT);
      const __m128i cx = _mm_srli_epi32(_mm_mullo_epi32(code, _mm_set1_epi32(57)), 9); /* code / 9 */
      const __m128i cyz = _mm_sub_epi32(code, _mm_mullo_epi32(cx, _mm_set1_epi32(9)));
      const __m128i cy = _mm_srli_epi32(_mm_mullo_epi32(cyz, _mm_set1_epi32(11)), 5); /* cyz / 3 */
      const __m128i cz = _mm_sub_epi32(cyz, _mm_mullo_epi32(cy, _mm_set1_epi32(3)));
      const __m128i one = _mm_set1_epi32(1);
      dx = _mm256_sub_pd(dx, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_sub_epi32(cx, one)), Lx));
      dy = _mm256_sub_pd(dy, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_sub_epi32(cy, one)), Ly));
      dz = _mm256_sub_pd(dz, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_sub_epi32(cz, one)), Lz));
    }
    const __m256d rs = _mm256_add_pd(ri, rj);
    const __m256d r2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const unsigned touch = (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(r2, _mm256_mul_pd(rs, rs), _CMP_LT_OQ)) & lanes;
    /* contact flags: 4 bytes per group, disjoint from the previous group's (no stalled
     * store forwarding); a contact that ended has its spring cleared (rare). Bit l of touch
     * goes to bit 8 l: the products touch << 7 m do not overlap, so no carries. */
    uint32_t tf = 0;
    if (left >= 4) {
      memcpy(&tf, tflag + k, 4);
    } else {
      for (int l = 0; l < left; l++) tf |= (uint32_t)tflag[k + l] << (8 * l);
    }
    const uint32_t tbits = (touch * 0x00204081u) & 0x01010101u;
    const uint32_t ended = tf & ~tbits;
    if (ended) {
      for (int l = 0; l < 4; l++)
        if (ended >> (8 * l) & 1u) {
          sf_spring *h = hist + 3 * (size_t)(k + l);
          h[0] = h[1] = h[2] = 0.0f;
        }
    }
    if (left >= 4) {
      memcpy(tflag + k, &tbits, 4);
    } else {
      for (int l = 0; l < left; l++) tflag[k + l] = (uint8_t)(tbits >> (8 * l));
    }
    const int c = b->n;
    /* whole-vector stores of the compressed lanes (SF_BATCH_CAP leaves room for them) */
    const __m128i sel4 = _mm_load_si128((const __m128i *)compress4[touch]);
    const __m256i sel8 = _mm256_load_si256((const __m256i *)compress8[touch]);
    _mm_storeu_si128((__m128i *)(b->i + c), compress_epi32(iv, sel4));
    _mm_storeu_si128((__m128i *)(b->j + c), compress_epi32(jv, sel4));
    _mm_storeu_si128((__m128i *)(b->k + c), compress_epi32(_mm_add_epi32(_mm_set1_epi32(k), iota), sel4));
    _mm256_storeu_pd(b->dx + c, compress_pd(dx, sel8));
    _mm256_storeu_pd(b->dy + c, compress_pd(dy, sel8));
    _mm256_storeu_pd(b->dz + c, compress_pd(dz, sel8));
    _mm256_storeu_pd(b->r2 + c, compress_pd(r2, sel8));
    const int nt = __builtin_popcount(touch);
    b->n = c + nt;
    ncontact += nt;
    if (b->n >= SF_BATCH) sf_forces_flush(sim, b);
  }
  return ncontact;
}

int64_t sf_forces_scan(sf_sim *sim, const sf_nbr_list *nl, int32_t k0, int32_t k1, const int32_t *restrict own,
                       sf_cbatch *restrict b) {
  return nl->periodic ? scan(sim, nl, k0, k1, own, b, 1) : scan(sim, nl, k0, k1, own, b, 0);
}

/* The pair scan of the force loop, AVX-512 (F, VL, BW) + BMI2 version, chosen by CMake
 * instead of forces_scan_scalar.c when the build targets a CPU that has them (SEGFLUX_NATIVE;
 * see CMakeLists.txt); contract in forces_internal.h.
 *
 * AVX-512VL on 256-bit vectors: the entries 4 at a time in one flat loop across particle
 * boundaries (own gives each entry's i), so no branch depends on how many
 * neighbours a particle has. The same operations in the same order as the scalar scan, so
 * both give the same bits; the touching entries are compressed in registers and appended to
 * the batch in list order as whole vectors. */
#include <immintrin.h>
#include <string.h>

#include "forces_internal.h"

#if !(defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__BMI2__))
#error "forces_scan_avx512.c needs AVX-512 F, VL, BW and BMI2 (CMake selects it only then)"
#endif

int64_t sf_forces_scan(sf_sim *sim, const sf_nbr_list *nl, int32_t k0, int32_t k1, const int32_t *restrict own,
                       sf_cbatch *restrict b) {
  const sf_particles *p = &sim->p;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z, *restrict r = p->r;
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
    const __mmask8 m = left >= 4 ? (__mmask8)0xf : (__mmask8)((1u << left) - 1u);
    const __m128i iv = _mm_maskz_loadu_epi32(m, own + (k - k0));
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
    const __m256d r2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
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
    _mm_storeu_si128((__m128i *)(b->i + c), _mm_maskz_compress_epi32(touch, iv));
    _mm_storeu_si128((__m128i *)(b->j + c), _mm_maskz_compress_epi32(touch, jv));
    _mm_storeu_si128((__m128i *)(b->k + c), _mm_maskz_compress_epi32(touch, _mm_add_epi32(_mm_set1_epi32(k), iota)));
    _mm256_storeu_pd(b->dx + c, _mm256_maskz_compress_pd(touch, dx));
    _mm256_storeu_pd(b->dy + c, _mm256_maskz_compress_pd(touch, dy));
    _mm256_storeu_pd(b->dz + c, _mm256_maskz_compress_pd(touch, dz));
    _mm256_storeu_pd(b->r2 + c, _mm256_maskz_compress_pd(touch, r2));
    const int nt = __builtin_popcount(touch);
    b->n = c + nt;
    ncontact += nt;
    if (b->n >= SF_BATCH) sf_forces_flush(sim, b);
  }
  return ncontact;
}

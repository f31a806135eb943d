/* What the machine's cores can do together, for reading the benchmark tables of
 * bench/README.md (bench/cpu-probe compiles and runs it; not part of segflux).
 *
 * Three measurements, each with 1 and with 2 OpenMP threads:
 *  - arithmetic: 12 independent chains of AVX2 multiply-adds per thread (no memory): equal times
 *    for 1 and 2 threads mean two real cores, not two hardware threads of one;
 *  - memory: a triad c = a + 1.5 b over 3 arrays of 128 MiB (3 x 8 bytes per element counted,
 *    no write-allocate): the bandwidth to memory;
 *  - core to core: two threads hand a cache line back and forth (an atomic counter each waits
 *    on to become its turn): the one-way latency of a line the other core has written, which is
 *    what a gather or scatter pays for data last touched by the other core. A few tens of ns
 *    within one L3 (one Zen CCX, one Intel die); hundreds across chiplets or sockets.
 * The segflux force pass keeps each thread on its own particles for this reason
 * (src/dem/forces.c, slab_split). */
#include <immintrin.h>
#include <omp.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>

static double arith(int nt) {
  double tot = 0.0;
  const double t0 = omp_get_wtime();
#pragma omp parallel num_threads(nt) reduction(+ : tot)
  {
    __m256d a[12];
    for (int k = 0; k < 12; k++) a[k] = _mm256_set1_pd(1.0 + k * 1e-3 + omp_get_thread_num() * 1e-9);
    const __m256d m = _mm256_set1_pd(1.0000001), c = _mm256_set1_pd(1e-9);
    for (long i = 0; i < 50000000L; i++)
      for (int k = 0; k < 12; k++) a[k] = _mm256_add_pd(_mm256_mul_pd(a[k], m), c);
    double v[4];
    for (int k = 0; k < 12; k++) {
      _mm256_storeu_pd(v, a[k]);
      tot += v[0] + v[1] + v[2] + v[3];
    }
  }
  const double t = omp_get_wtime() - t0;
  if (tot == 42.0) puts("");
  return t;
}

static double triad(int nt, double *a, double *b, double *c, size_t n) {
  double best = 1e30;
  for (int r = 0; r < 5; r++) {
    const double t0 = omp_get_wtime();
#pragma omp parallel for num_threads(nt) schedule(static)
    for (size_t i = 0; i < n; i++) c[i] = a[i] + 1.5 * b[i];
    const double t = omp_get_wtime() - t0;
    if (t < best) best = t;
  }
  return 3.0 * 8.0 * (double)n / best / 1e9;
}

static double pingpong(void) {
  static _Alignas(64) atomic_long turn;
  const long n = 1000000;
  atomic_store(&turn, 0);
  const double t0 = omp_get_wtime();
#pragma omp parallel num_threads(2)
  {
    const long me = omp_get_thread_num();
    for (long k = 0; k < n; k++) {
      while (atomic_load_explicit(&turn, memory_order_acquire) % 2 != me) _mm_pause();
      atomic_fetch_add_explicit(&turn, 1, memory_order_release);
    }
  }
  return (omp_get_wtime() - t0) / (2.0 * (double)n) * 1e9;
}

int main(void) {
  const size_t n = (size_t)16 << 20; /* 128 MiB per array */
  double *a = aligned_alloc(64, n * 8), *b = aligned_alloc(64, n * 8), *c = aligned_alloc(64, n * 8);
  if (!a || !b || !c) {
    fprintf(stderr, "cpu_probe: out of memory\n");
    return 1;
  }
#pragma omp parallel for schedule(static)
  for (size_t i = 0; i < n; i++) a[i] = 1.0, b[i] = 2.0, c[i] = 0.0;
  const double t1 = arith(1), t2 = arith(2);
  printf("arithmetic, 1 thread %.3f s, 2 threads %.3f s (equal: two real cores)\n", t1, t2);
  printf("memory triad: 1 thread %.1f GB/s, 2 threads %.1f GB/s\n", triad(1, a, b, c, n), triad(2, a, b, c, n));
  printf("core to core: %.0f ns per one-way cache-line handoff\n", pingpong());
  free(a);
  free(b);
  free(c);
  return 0;
}

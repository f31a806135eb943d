/* Coarse-graining benchmark (not a test): one frame of N particles (default 10^6) shaped like
 * the paper's full-scale heap, binned with exact partial volumes, timed on 1 and 2 threads.
 *
 * The frame: the paper's box, W = 200 d_l (0.88 m) by T = 6 d_l, a free surface at 24 deg, and
 * every particle in the 28 d_l below it, inside the bin grid (30 d_l deep), which is the
 * worst case: a real heap of 10^6 particles is deeper, and what lies below the bins costs
 * almost nothing. d_s = 2 mm, d_l = 4.4 mm (+-10 %), 50:50 by volume, random positions, so
 * the particles overlap (a nominal solid fraction of about 2.6): CG does not care, and its
 * work per particle, set by how many bin faces the particle cuts, is that of a packing.
 * Streamwise velocity sheared over the top 10 d_l.
 * Timed: sf_cg_add_frame, which finds and fits the free surface, rotates every particle into
 * the surface frame and adds its exact volume to every bin it overlaps (docs/cg.md), with
 * the paper's bins (3 d_l x 1.25 d_l over the full span). Also, with --read, writing the frame
 * as a dump and reading it back (sf_dumpread), the cost of `segflux cg` per frame beyond CG.
 *
 *   bench/cg-bench [BUILD_DIR] [-- N [REPEATS] [--read]]
 * Prints the minimum and median over REPEATS (default 7) frames after the first, for 1 and 2
 * threads. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/cg.h"
#include "segflux/dumpread.h"

#define PI 3.14159265358979323846

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(void) { /* xorshift64*, deterministic */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

static int cmpd(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  size_t n = 1000000;
  int reps = 7, do_read = 0;
  int pos = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--read")) do_read = 1;
    else if (pos == 0) n = (size_t)atof(argv[i]), pos++;
    else reps = atoi(argv[i]);
  }
  const double ds = 2e-3, dl = 4.4e-3, W = 200 * dl, T = 6 * dl;
  const double ts = tan(24 * PI / 180), ca = cos(24 * PI / 180);
  const double zs0 = W * ts + 30 * dl;  /* surface height above x = 0 */
  const double depth_max = 28 * dl / ca; /* vertical thickness of the layer */
  const double area = W * depth_max;
  double *x = malloc(n * 8), *y = malloc(n * 8), *z = malloc(n * 8), *vx = malloc(n * 8), *vy = calloc(n, 8),
         *vz = malloc(n * 8), *r = malloc(n * 8);
  uint8_t *sp = malloc(n);
  if (!x || !y || !z || !vx || !vy || !vz || !r || !sp) return 1;
  /* 50:50 by volume: number fraction of small = R^3 / (1 + R^3) */
  const double R3 = pow(dl / ds, 3), fs = R3 / (1 + R3);
  double vol = 0;
  for (size_t i = 0; i < n; i++) {
    sp[i] = urand() < fs ? 0 : 1;
    r[i] = 0.5 * (sp[i] ? dl : ds) * (0.9 + 0.2 * urand());
    vol += 4.0 / 3.0 * PI * r[i] * r[i] * r[i];
    const double xx = urand() * W, zz = zs0 - ts * xx - urand() * depth_max;
    x[i] = xx;
    z[i] = zz;
    y[i] = r[i] + urand() * (T - 2 * r[i]);
    const double depth = (zs0 - ts * xx - zz) * cos(24 * PI / 180);
    const double u = depth < 10 * dl ? 0.5 * (1 - depth / (10 * dl)) : 0;
    vx[i] = u * cos(24 * PI / 180);
    vz[i] = -u * sin(24 * PI / 180) + 0.01 * (urand() - 0.5);
  }
  printf("cg_bench: %zu particles (%.0f %% small by number), heap %.3f m x %.4f m, nominal solid fraction %.2f\n", n,
         100 * fs, W, T, vol / (area * T));
  sf_frame f;
  sf_frame_init(&f);
  f.n = n;
  f.x = x, f.y = y, f.z = z, f.vx = vx, f.vy = vy, f.vz = vz, f.r = r, f.species = sp;
  f.lo[0] = 0, f.hi[0] = W, f.lo[1] = 0, f.hi[1] = T, f.lo[2] = 0, f.hi[2] = zs0 + 0.1;
  sf_cg_params p;
  sf_cg_params_default(&p);
  p.d1 = ds;
  p.d2 = dl;
  {
    /* the serial part: finding and fitting the free surface */
    sf_cg_surface_params sp_ = {2 * dl, 0.5 * dl, dl, 0.3, NAN, NAN, NAN, NAN, NAN};
    sf_cg_surface s;
    const double t0 = sf_time_now();
    if (sf_cg_surface_find(&f, &sp_, &s) != SF_OK) return 1;
    printf("  free-surface profile and fit alone (serial): %.3f s\n", sf_time_now() - t0);
    sf_cg_surface_free(&s);
  }
  for (int th = 1; th <= 2; th++) {
    sf_threads_set(th);
    double t[64];
    if (reps > 64) reps = 64;
    sf_cg *cg = NULL;
    if (sf_cg_create(&cg, &p) != SF_OK) return 1;
    /* the first frame also fixes the grid; later frames are the steady (in-situ) cost */
    const double t0 = sf_time_now();
    if (sf_cg_add_frame(cg, &f) != SF_OK) {
      fprintf(stderr, "cg_bench: %s\n", sf_error_message());
      return 1;
    }
    const double tfirst = sf_time_now() - t0;
    for (int k = 0; k < reps; k++) {
      const double t1 = sf_time_now();
      if (sf_cg_add_frame(cg, &f) != SF_OK) return 1;
      t[k] = sf_time_now() - t1;
    }
    qsort(t, (size_t)reps, sizeof *t, cmpd);
    sf_cg_grid g;
    sf_cg_info info;
    sf_cg_grid_get(cg, &g);
    sf_cg_info_get(cg, &info);
    printf("  %d thread%s: sf_cg_add_frame min %.3f s, median %.3f s per frame (%d frames; first frame, which also "
           "fixes the grid, %.3f s; %d x %d bins, alpha %.2f deg)\n",
           th, th > 1 ? "s" : " ", t[0], t[reps / 2], reps, tfirst, g.nx, g.nz, info.alpha_deg);
    sf_cg_destroy(&cg);
  }
  if (do_read) {
    char path[] = "/tmp/cg_bench_XXXXXX";
    const int fd = mkstemp(path);
    FILE *fp = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!fp) return 1;
    fprintf(fp, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS ff ff ff\n0 %.17g\n0 %.17g\n0 %.17g\n", n,
            W, T, zs0 + 0.1);
    fprintf(fp, "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n");
    for (size_t i = 0; i < n; i++)
      fprintf(fp, "%zu %d %.17g %.17g %.17g %.17g %.17g %.17g 0 0 0 %.17g %.17g\n", i + 1, sp[i] + 1, x[i], y[i], z[i],
              vx[i], vy[i], vz[i], r[i], 2500 * 4.0 / 3.0 * PI * r[i] * r[i] * r[i]);
    const long bytes = ftell(fp);
    fclose(fp);
    sf_dumpread *rd = NULL;
    sf_dump_frame df;
    sf_dump_frame_init(&df);
    const char *ps[1] = {path};
    const double t0 = sf_time_now();
    int got = 0;
    if (sf_dumpread_open(&rd, ps, 1) != SF_OK || sf_dumpread_next(rd, &df, &got) != SF_OK || !got) {
      fprintf(stderr, "cg_bench: %s\n", sf_error_message());
      return 1;
    }
    const double tr = sf_time_now() - t0;
    printf("  reading it back as a full-precision dump (%.0f MB): %.2f s (%.0f MB/s)\n", bytes / 1e6, tr, bytes / 1e6 / tr);
    sf_dumpread_close(&rd);
    sf_dump_frame_free(&df);
    unlink(path);
  }
  free(x);
  free(y);
  free(z);
  free(vx);
  free(vy);
  free(vz);
  free(r);
  free(sp);
  return 0;
}

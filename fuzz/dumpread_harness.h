/* One fuzz input through the dump reader and, for every frame it yields, the coarse-graining
 * accumulator: with a fixed surface and a small grid when the first byte is even (so that
 * positions, radii and velocities of any value reach the partial-volume code quickly), with
 * the fitted surface and the default grid when it is odd (the surface profile and the grid
 * set-up from the frame). Shared by the libFuzzer target
 * (fuzz/fuzz_dumpread.c) and the corpus replay test (tests/cg/fuzz_corpus.c). Errors are the
 * expected outcome for most inputs; what must never happen is a crash, a sanitizer report,
 * a hang or an allocation far beyond the input's size. */
#ifndef SEGFLUX_FUZZ_DUMPREAD_HARNESS_H
#define SEGFLUX_FUZZ_DUMPREAD_HARNESS_H

#include <stdint.h>
#include <stdlib.h>

#include "segflux/cg.h"
#include "segflux/dumpread.h"

/* Returns the number of frames read (for the replay test's report). */
static int sf_fuzz_dumpread_one(const uint8_t *data, size_t size) {
  sf_error_clear();
  sf_dumpread *r = NULL;
  if (sf_dumpread_open_mem(&r, (const char *)data, size, "fuzz") != SF_OK) return 0;
  sf_cg_params p;
  sf_cg_params_default(&p);
  if (size == 0 || (data[0] & 1) == 0) {
    p.alpha_deg = 20;
    p.surface_z0 = 0;
    p.bin_dx = p.bin_dz = 0.1;
    p.xi_lo = p.zeta_lo = p.y_lo = -1;
    p.xi_hi = p.zeta_hi = p.y_hi = 1;
  }
  sf_cg *cg = NULL;
  (void)sf_cg_create(&cg, &p);
  sf_dump_frame f;
  sf_dump_frame_init(&f);
  uint8_t *sp = NULL;
  int frames = 0;
  for (;;) {
    int got = 0;
    if (sf_dumpread_next(r, &f, &got) != SF_OK || !got) break;
    frames++;
    if (f.n == 0 || !cg) continue;
    uint8_t *q = realloc(sp, f.n);
    if (!q) break;
    sp = q;
    for (size_t i = 0; i < f.n; i++) sp[i] = (uint8_t)(f.type[i] & 3);
    sf_frame fr;
    sf_frame_init(&fr);
    fr.n = f.n;
    fr.x = f.x, fr.y = f.y, fr.z = f.z;
    fr.vx = f.vx, fr.vy = f.vy, fr.vz = f.vz;
    fr.r = f.radius;
    fr.species = sp;
    fr.mass = f.has_mass ? f.mass : NULL;
    if (f.has_box)
      for (int d = 0; d < 3; d++) fr.lo[d] = f.lo[d], fr.hi[d] = f.hi[d];
    sf_error_clear();
    (void)sf_cg_add_frame(cg, &fr);
  }
  free(sp);
  sf_dump_frame_free(&f);
  sf_dumpread_close(&r);
  sf_cg_destroy(&cg);
  sf_error_clear();
  return frames;
}

#endif

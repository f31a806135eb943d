/* Synthetic frames for the coarse-graining tests (tests/cg/synthetic.c, tests/cg/blocks.c): a
 * growing particle buffer viewed as an sf_frame, the geometry of the shear packing (a surface
 * at alpha = 22 deg, 0.3 m above x = 0; bins 6 mm x 2.5 mm, 10 columns, 10 rows below the
 * surface), particles placed in the surface frame, the CG parameters of that grid, and random
 * frames (random positions, sizes and velocities of two species in it; GSL's generator, so a
 * fixed seed gives the same frames). Functions are static inline: each test uses a part. */
#ifndef CG_SYNTH_H
#define CG_SYNTH_H

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/cg.h"
#include "sf_test.h"

#define PI 3.14159265358979323846

typedef struct pbuf {
  size_t n, cap;
  double *x, *y, *z, *vx, *vy, *vz, *r, *m;
  uint8_t *sp;
} pbuf;

static inline void pb_add(pbuf *b, double x, double y, double z, double vx, double vy, double vz, double r, int sp) {
  if (b->n == b->cap) {
    b->cap = b->cap ? 2 * b->cap : 1024;
    b->x = realloc(b->x, b->cap * sizeof(double));
    b->y = realloc(b->y, b->cap * sizeof(double));
    b->z = realloc(b->z, b->cap * sizeof(double));
    b->vx = realloc(b->vx, b->cap * sizeof(double));
    b->vy = realloc(b->vy, b->cap * sizeof(double));
    b->vz = realloc(b->vz, b->cap * sizeof(double));
    b->r = realloc(b->r, b->cap * sizeof(double));
    b->m = realloc(b->m, b->cap * sizeof(double));
    b->sp = realloc(b->sp, b->cap);
    SF_TEST_REQUIRE(b->x && b->y && b->z && b->vx && b->vy && b->vz && b->r && b->m && b->sp, "out of memory");
  }
  b->x[b->n] = x;
  b->y[b->n] = y;
  b->z[b->n] = z;
  b->vx[b->n] = vx;
  b->vy[b->n] = vy;
  b->vz[b->n] = vz;
  b->r[b->n] = r;
  b->m[b->n] = (sp == 0 ? 7500.0 : 2500.0) * 4.0 / 3.0 * PI * r * r * r;
  b->sp[b->n] = (uint8_t)sp;
  b->n++;
}

static inline void pb_free(pbuf *b) {
  free(b->x);
  free(b->y);
  free(b->z);
  free(b->vx);
  free(b->vy);
  free(b->vz);
  free(b->r);
  free(b->m);
  free(b->sp);
  memset(b, 0, sizeof *b);
}

static inline sf_frame frame_of(const pbuf *b, double t) {
  sf_frame f;
  sf_frame_init(&f);
  f.n = b->n;
  f.time = t;
  f.x = b->x;
  f.y = b->y;
  f.z = b->z;
  f.vx = b->vx;
  f.vy = b->vy;
  f.vz = b->vz;
  f.r = b->r;
  f.species = b->sp;
  f.mass = b->m;
  return f;
}

/* geometry of the shear packing */
static const double AL = 22.0, Z0 = 0.3, DX = 6e-3, DZ = 2.5e-3;
static const double ZB = -25e-3; /* zeta of the grid bottom */
enum { NX = 10, NROW = 10 };

/* Add a particle given in the surface frame (xi, y, zeta) with velocity (u, w). */
static inline void add_sf(pbuf *b, double xi, double y, double ze, double u, double w, double r, int sp) {
  const double a = AL * PI / 180.0, ca = cos(a), sa = sin(a);
  pb_add(b, xi * ca + ze * sa, y, Z0 - xi * sa + ze * ca, u * ca + w * sa, 0.0, -u * sa + w * ca, r, sp);
}

static inline void shear_params(sf_cg_params *p) {
  sf_cg_params_default(p);
  p->alpha_deg = AL;
  p->surface_z0 = Z0;
  p->bin_dx = DX;
  p->bin_dz = DZ;
  p->xi_lo = 0;
  p->xi_hi = NX * DX;
  p->zeta_lo = ZB;
  p->zeta_hi = 2 * DZ;
  p->y_lo = 0;
  p->y_hi = 12e-3;
  p->q = 40e-4;
  p->c_inlet = 0.5;
}

static inline void random_frame(pbuf *b, gsl_rng *rng, size_t n) {
  b->n = 0;
  for (size_t i = 0; i < n; i++) {
    const int sp = gsl_rng_uniform(rng) < 0.4 ? 0 : 1;
    const double r = (sp ? 1.0e-3 : 0.5e-3) * (0.9 + 0.2 * gsl_rng_uniform(rng));
    const double xi = gsl_rng_uniform(rng) * NX * DX, y = gsl_rng_uniform(rng) * 12e-3;
    const double ze = ZB + gsl_rng_uniform(rng) * (NROW + 1) * DZ;
    add_sf(b, xi, y, ze, 0.5 * gsl_rng_uniform(rng), 0.05 * (gsl_rng_uniform(rng) - 0.5), r, sp);
  }
}

#endif

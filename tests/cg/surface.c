/* Free surface of a frame and the surface-following bins (src/cg/cg_surface.c,
 * cg_accumulate.c).
 *
 * A synthetic heap: spheres (r 0.9 mm) on a simple cubic lattice of spacing 2 mm (solid
 * fraction 0.38, above the 0.3 threshold) filling 0 <= z <= z0 - tan(alpha) x over a box
 * 0.2 m long and 12 mm wide, alpha = 24 deg, z0 = 0.15 m, plus a dilute feed stream above the
 * left end and a few loose particles above the surface, which must not count. The lattice
 * makes the surface a staircase: heights are quantised to the 2 mm spacing, and with ~60
 * profile bins the least-squares angle is good to a few tenths of a degree and z0 to about a
 * spacing, hence the tolerances 0.3 deg and 2 mm. The profile slices are one spacing thick
 * (each holds one lattice layer; thinner slices would alternate full and empty, and the
 * method assigns volume by centre).
 *
 * Rising bins: the same heap moved up by exactly one lattice spacing per frame. Relative to
 * the fitted surface nothing changes, so 5 rising frames must average to the single-frame
 * fields (to round-off) although the species are layered; bins fixed in the lab would not. */
#include <stdint.h>

#include "segflux/cg.h"
#include "sf_test.h"

#define PI 3.14159265358979323846

typedef struct heap {
  size_t n;
  double lift;
  double *x, *y, *z, *v0, *vx, *r;
  uint8_t *sp;
} heap;

static const double AL = 24.0, Z0 = 0.15, W = 0.2, T = 12e-3, A = 2e-3, R = 0.9e-3;

static void heap_build(heap *h, double lift, int extras) {
  const double t = tan(AL * PI / 180.0);
  size_t cap = 200000;
  h->x = malloc(cap * sizeof(double));
  h->y = malloc(cap * sizeof(double));
  h->z = malloc(cap * sizeof(double));
  h->v0 = calloc(cap, sizeof(double));
  h->vx = malloc(cap * sizeof(double));
  h->r = malloc(cap * sizeof(double));
  h->sp = malloc(cap);
  SF_TEST_REQUIRE(h->x && h->y && h->z && h->v0 && h->vx && h->r && h->sp, "out of memory");
  h->n = 0;
  h->lift = lift;
  for (int i = 0; (i + 0.5) * A < W; i++)
    for (int j = 0; (j + 0.5) * A < T; j++)
      for (int k = 0;; k++) {
        const double x = (i + 0.5) * A, y = (j + 0.5) * A, z = (k + 0.5) * A;
        const double depth = Z0 - t * x - z;
        if (depth < 0) break;
        SF_TEST_REQUIRE(h->n < cap, "lattice too large");
        h->x[h->n] = x;
        h->y[h->n] = y;
        h->z[h->n] = z + lift;
        h->r[h->n] = R;
        /* layered species: a sinking layer 4..8 mm deep; speed grows towards the surface */
        h->sp[h->n] = (depth > 4e-3 && depth < 8e-3) ? 0 : 1;
        h->vx[h->n] = 0.5 * fmax(0.0, 0.01 - depth);
        h->n++;
      }
  if (extras) {
    /* dilute feed stream over x in [0, 0.02], and loose particles 5 mm above the surface */
    for (int q = 0; q < 40; q++) {
      h->x[h->n] = 0.002 + 0.0004 * q;
      h->y[h->n] = 0.006;
      h->z[h->n] = Z0 + 0.01 + 0.002 * q + lift;
      h->r[h->n] = R;
      h->sp[h->n] = 1;
      h->vx[h->n] = 0;
      h->n++;
    }
    for (int q = 0; q < 10; q++) {
      const double x = 0.05 + 0.012 * q;
      h->x[h->n] = x;
      h->y[h->n] = 0.003 + 0.0005 * q;
      h->z[h->n] = Z0 - t * x + 0.005 + lift;
      h->r[h->n] = R;
      h->sp[h->n] = 0;
      h->vx[h->n] = 0;
      h->n++;
    }
  }
}

static void heap_free(heap *h) {
  free(h->x);
  free(h->y);
  free(h->z);
  free(h->v0);
  free(h->vx);
  free(h->r);
  free(h->sp);
}

static sf_frame heap_frame(const heap *h) {
  sf_frame f;
  sf_frame_init(&f);
  f.n = h->n;
  f.x = h->x;
  f.y = h->y;
  f.z = h->z;
  f.vx = h->vx;
  f.vy = h->v0;
  f.vz = h->v0;
  f.r = h->r;
  f.species = h->sp;
  f.lo[0] = 0;
  f.hi[0] = W;
  f.lo[1] = 0;
  f.hi[1] = T;
  f.lo[2] = h->lift; /* profile slices of one lattice spacing, each holding one layer */
  f.hi[2] = 0.2 + h->lift;
  return f;
}

static void test_fit(void) {
  heap h;
  heap_build(&h, 0.0, 1);
  sf_frame f = heap_frame(&h);
  sf_cg_surface_params p = {4e-3, 1e-3, 2e-3, 0.3, NAN, NAN, NAN, NAN, NAN};
  sf_cg_surface s;
  SF_TEST_REQUIRE(sf_cg_surface_find(&f, &p, &s) == SF_OK, "surface_find: %s", sf_error_message());
  sf_test(s.nbins == 50, "profile: 50 bins of 4 mm over the 0.2 m box", "%d bins", s.nbins);
  sf_test_abs(s.fit_x0, 0.03, 1e-12, "default fit range starts at 15 % of the box");
  sf_test_abs(s.fit_x1, 0.18, 1e-12, "default fit range ends at 90 % of the box");
  sf_test_abs(s.alpha * 180 / PI, AL, 0.3, "fitted angle of repose within 0.3 deg");
  sf_test_abs(s.z0, Z0, 2e-3, "fitted surface height above x = 0 within one spacing");
  int nfin = 0;
  double worst = 0;
  for (int k = 0; k < s.nbins; k++)
    if (isfinite(s.h[k])) {
      nfin++;
      const double xc = (k + 0.5) * 4e-3;
      worst = fmax(worst, fabs(s.h[k] - (Z0 - tan(AL * PI / 180) * xc)));
    }
  sf_test(nfin == 50, "a surface height in every profile bin", "%d", nfin);
  sf_test(worst < 3e-3, "profile within 1.5 spacings of the true surface (loose particles ignored)",
          "worst %.3g m", worst);
  sf_test_note("fitted alpha %.4f deg (true %.1f), z0 %.5f m (true %.3f), %d bins in the fit", s.alpha * 180 / PI, AL,
               s.z0, Z0, s.nfit);
  sf_cg_surface_free(&s);
  /* fixed angle: only the height is fitted */
  p.alpha_deg = AL;
  SF_TEST_REQUIRE(sf_cg_surface_find(&f, &p, &s) == SF_OK, "surface_find: %s", sf_error_message());
  sf_test_abs(s.alpha * 180 / PI, AL, 1e-12, "fixed angle kept");
  sf_test_abs(s.z0, Z0, 2e-3, "fixed angle: height fitted");
  sf_cg_surface_free(&s);
  /* a fit range without surface, and invalid parameters */
  p.alpha_deg = NAN;
  p.fit_x0 = 0.5;
  p.fit_x1 = 0.6;
  sf_error_clear();
  sf_test(sf_cg_surface_find(&f, &p, &s) == SF_ENUMERIC, "fit range beyond the heap: SF_ENUMERIC", "other status");
  sf_test_str(sf_error_message(), "fit range x = 0.5 .. 0.6 m", "message gives the fit range");
  sf_cg_surface_free(&s);
  p.fit_x0 = p.fit_x1 = NAN;
  p.dx = 0;
  sf_error_clear();
  sf_test(sf_cg_surface_find(&f, &p, &s) == SF_EINVAL, "bin width 0 refused", "accepted");
  sf_cg_surface_free(&s);
  heap_free(&h);
}

static void test_rising(void) {
  sf_cg_params p;
  sf_cg_params_default(&p);
  p.bin_dx = 6e-3;
  p.bin_dz = 2.5e-3;
  p.surf_dx = 4e-3;
  p.surf_dz = 1e-3;
  p.zeta_lo = -0.02;
  p.zeta_hi = 0.005;
  p.xi_lo = 0.03;
  p.xi_hi = 0.2;
  sf_cg *one = NULL, *rise = NULL;
  SF_TEST_REQUIRE(sf_cg_create(&one, &p) == SF_OK && sf_cg_create(&rise, &p) == SF_OK, "create");
  heap h;
  heap_build(&h, 0.0, 0);
  sf_frame f = heap_frame(&h);
  SF_TEST_REQUIRE(sf_cg_add_frame(one, &f) == SF_OK, "add_frame: %s", sf_error_message());
  heap_free(&h);
  for (int t = 0; t < 5; t++) {
    heap_build(&h, t * A, 0);
    f = heap_frame(&h);
    SF_TEST_REQUIRE(sf_cg_add_frame(rise, &f) == SF_OK, "add_frame: %s", sf_error_message());
    heap_free(&h);
  }
  sf_cg_grid g;
  sf_cg_grid_get(one, &g);
  double worst = 0, cmin = 1, cmax = 0;
  for (int k = 0; k < g.nx; k++)
    for (int m = 0; m < g.nz; m++) {
      sf_cg_bin a, b;
      sf_cg_bin_get(one, k, m, &a);
      sf_cg_bin_get(rise, k, m, &b);
      if (a.samples == 0 || b.samples == 0) {
        if ((a.samples == 0) != (b.samples == 0)) worst = INFINITY;
        continue;
      }
      worst = fmax(worst, fmax(fabs(a.c[0] - b.c[0]), fabs(a.umix - b.umix)));
      worst = fmax(worst, fabs(a.phi - b.phi));
      cmin = fmin(cmin, a.c[0]);
      cmax = fmax(cmax, a.c[0]);
    }
  sf_test(cmax - cmin > 0.5, "layered heap: concentration varies across the bins", "c1 from %.3g to %.3g", cmin, cmax);
  sf_test(worst <= 1e-9, "bins rise with the surface: 5 rising frames = 1 frame", "worst difference %.3g", worst);
  sf_cg_info info;
  sf_cg_info_get(rise, &info);
  sf_test_abs(info.z0_mean, Z0 + 2 * A, 2e-3, "mean surface height of the rising frames");
  sf_test(info.alpha_sd_deg < 1e-9, "the same angle on every rising frame", "sd %.3g deg", info.alpha_sd_deg);
  sf_cg_destroy(&one);
  sf_cg_destroy(&rise);
}

int main(void) {
  test_fit();
  test_rising();
  return sf_test_summary();
}

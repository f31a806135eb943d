/* Exact sphere-box volumes (src/cg/cg_volume.c) against an independent reference: nested
 * adaptive quadrature (GSL qagp, breakpoints at every kink) of the exact chord length of the
 * sphere along x inside [x0, x1], over y and then z. Cases: spheres cut by one face (checked
 * also against the cap formula), two faces (an edge), three faces (a corner), slabs, boxes
 * inside the sphere and random boxes; partitions of space into bins sum to the full volume.
 *
 * Tolerance: the reference is converged to ~1e-13 r^3 (epsabs 1e-14 at each level; the
 * integrands are piecewise smooth between the given breakpoints) and the closed form is good
 * to a few ulps of r^3 (differences of O(1) terms), so |V - V_ref| <= 2e-11 r^3 leaves a
 * wide margin while any wrong term of the closed form (all O(1e-3) r^3 or more for these
 * cuts) fails by orders of magnitude. */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_rng.h>

#include "segflux/cg.h"
#include "sf_test.h"

typedef struct box {
  double r, x0, x1, y0, y1, z0, z1;
  double z; /* current z for the inner integral */
} box;

static gsl_integration_workspace *w_in, *w_out;
static double ref_worst_err; /* largest error estimate of the reference quadrature (unit ball) */

static double chord(double y, void *ctx) {
  const box *b = ctx;
  const double s2 = b->r * b->r - y * y - b->z * b->z;
  if (s2 <= 0) return 0;
  const double s = sqrt(s2);
  const double lo = fmax(-s, b->x0), hi = fmin(s, b->x1);
  return hi > lo ? hi - lo : 0;
}

static int add_pt(double *pts, int n, double v, double lo, double hi) {
  if (v > lo && v < hi) pts[n++] = v;
  return n;
}

static int cmp(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double integrate_pts(gsl_function *F, double lo, double hi, double *pts, int n,
                            gsl_integration_workspace *w) {
  if (!(hi > lo)) return 0;
  double all[64];
  int m = 0;
  all[m++] = lo;
  qsort(pts, (size_t)n, sizeof *pts, cmp);
  for (int i = 0; i < n; i++)
    if (pts[i] > all[m - 1] + 1e-12 && pts[i] < hi - 1e-12) all[m++] = pts[i]; /* merge near-equal breakpoints */
  all[m++] = hi;
  double res, err;
  gsl_integration_qagp(F, all, (size_t)m, 1e-15, 1e-14, 1000, w, &res, &err);
  if (err > ref_worst_err) ref_worst_err = err;
  return res;
}

static double inner(double z, void *ctx) {
  box *b = ctx;
  b->z = z;
  const double rho2 = b->r * b->r - z * z;
  if (rho2 <= 0) return 0;
  const double rho = sqrt(rho2);
  const double lo = fmax(b->y0, -rho), hi = fmin(b->y1, rho);
  double pts[8];
  int n = 0;
  const double xs[2] = {b->x0, b->x1};
  for (int i = 0; i < 2; i++)
    if (xs[i] * xs[i] < rho2) {
      const double yb = sqrt(rho2 - xs[i] * xs[i]);
      n = add_pt(pts, n, yb, lo, hi);
      n = add_pt(pts, n, -yb, lo, hi);
    }
  gsl_function F = {chord, b};
  return integrate_pts(&F, lo, hi, pts, n, w_in);
}

/* The reference is computed for the unit ball (coordinates divided by r) and scaled by r^3,
 * so the absolute tolerances of the quadrature are relative to the sphere's volume. */
static double reference(double rad, const double lo[3], const double hi[3], const double c[3]) {
  const double s = 1.0 / rad, r = 1.0;
  box b = {r, (lo[0] - c[0]) * s, (hi[0] - c[0]) * s, (lo[1] - c[1]) * s, (hi[1] - c[1]) * s, (lo[2] - c[2]) * s,
           (hi[2] - c[2]) * s, 0};
  const double zl = fmax(b.z0, -r), zh = fmin(b.z1, r);
  double pts[32];
  int n = 0;
  const double xs[2] = {b.x0, b.x1}, ys[2] = {b.y0, b.y1};
  for (int i = 0; i < 2; i++) {
    double v[3] = {xs[i] * xs[i], ys[i] * ys[i], 0};
    for (int k = 0; k < 2; k++)
      if (v[k] < r * r) {
        n = add_pt(pts, n, sqrt(r * r - v[k]), zl, zh);
        n = add_pt(pts, n, -sqrt(r * r - v[k]), zl, zh);
      }
    for (int j = 0; j < 2; j++) {
      const double d2 = xs[i] * xs[i] + ys[j] * ys[j];
      if (d2 < r * r) {
        n = add_pt(pts, n, sqrt(r * r - d2), zl, zh);
        n = add_pt(pts, n, -sqrt(r * r - d2), zl, zh);
      }
    }
  }
  n = add_pt(pts, n, 0.0, zl, zh);
  gsl_function F = {inner, &b};
  return integrate_pts(&F, zl, zh, pts, n, w_out) * rad * rad * rad;
}

static void check_case(const char *name, double r, const double c[3], const double lo[3], const double hi[3]) {
  const double v = sf_cg_sphere_box_volume(c, r, lo, hi);
  const double ref = reference(r, lo, hi, c);
  sf_test(fabs(v - ref) <= 2e-11 * r * r * r, name, "closed form %.17g, quadrature %.17g, diff %.3g r^3", v, ref,
          (v - ref) / (r * r * r));
}

int main(void) {
  gsl_set_error_handler_off();
  w_in = gsl_integration_workspace_alloc(1000);
  w_out = gsl_integration_workspace_alloc(1000);
  const double r = 1.3e-3, V = 4.0 / 3.0 * M_PI * r * r * r;
  const double c[3] = {0.01, -0.02, 0.005};
  const double big = 1.0;
  char name[160];

  /* whole sphere, no cut */
  {
    const double lo[3] = {c[0] - big, c[1] - big, c[2] - big}, hi[3] = {c[0] + big, c[1] + big, c[2] + big};
    sf_test_rel(sf_cg_sphere_box_volume(c, r, lo, hi), V, 1e-15, "uncut sphere: 4/3 pi r^3");
  }
  /* one face, each axis, several depths: against the cap formula and quadrature */
  const double ts[] = {-0.95, -0.6, -0.2, 0.0, 0.3, 0.7, 0.99};
  for (int d = 0; d < 3; d++)
    for (size_t i = 0; i < sizeof ts / sizeof *ts; i++) {
      double lo[3] = {c[0] - big, c[1] - big, c[2] - big}, hi[3] = {c[0] + big, c[1] + big, c[2] + big};
      lo[d] = c[d] + ts[i] * r;
      const double h = (1 - ts[i]) * r; /* cap height */
      const double cap = M_PI * h * h * (3 * r - h) / 3;
      snprintf(name, sizeof name, "one face, axis %d, t = %g: cap formula", d, ts[i]);
      sf_test_abs(sf_cg_sphere_box_volume(c, r, lo, hi), cap, 1e-14 * r * r * r, name);
      snprintf(name, sizeof name, "one face, axis %d, t = %g: quadrature", d, ts[i]);
      check_case(name, r, c, lo, hi);
    }
  /* two faces of one axis (a slab), including a slab thinner than the sphere */
  {
    double lo[3] = {c[0] - big, c[1] - 0.4 * r, c[2] - big}, hi[3] = {c[0] + big, c[1] + 0.7 * r, c[2] + big};
    check_case("slab in y, -0.4 r .. 0.7 r", r, c, lo, hi);
  }
  /* two perpendicular faces (an edge), all sign combinations */
  const double es[] = {-0.7, -0.3, 0.0, 0.2, 0.55};
  for (int p = 0; p < 3; p++)
    for (size_t i = 0; i < sizeof es / sizeof *es; i++)
      for (size_t j = 0; j < sizeof es / sizeof *es; j++) {
        const int a = p, b = (p + 1) % 3;
        double lo[3] = {c[0] - big, c[1] - big, c[2] - big}, hi[3] = {c[0] + big, c[1] + big, c[2] + big};
        lo[a] = c[a] + es[i] * r;
        hi[b] = c[b] + es[j] * r;
        snprintf(name, sizeof name, "two faces (axes %d, %d) at %g r, %g r", a, b, es[i], es[j]);
        check_case(name, r, c, lo, hi);
      }
  /* three faces (a corner) */
  for (size_t i = 0; i < sizeof es / sizeof *es; i++)
    for (size_t j = 0; j < sizeof es / sizeof *es; j += 2)
      for (size_t k = 0; k < sizeof es / sizeof *es; k += 2) {
        double lo[3] = {c[0] + es[i] * r, c[1] - big, c[2] + es[k] * r}, hi[3] = {c[0] + big, c[1] + es[j] * r, c[2] + big};
        snprintf(name, sizeof name, "three faces (corner) at %g r, %g r, %g r", es[i], es[j], es[k]);
        check_case(name, r, c, lo, hi);
      }
  /* the octant of a centred corner is exactly 1/8 */
  {
    const double lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0] + big, c[1] + big, c[2] + big};
    sf_test_rel(sf_cg_sphere_box_volume(c, r, lo, hi), V / 8, 1e-14, "octant: V/8");
    const double lo2[3] = {c[0], c[1] - big, c[2]}, hi2[3] = {c[0] + big, c[1] + big, c[2] + big};
    sf_test_rel(sf_cg_sphere_box_volume(c, r, lo2, hi2), V / 4, 1e-14, "quarter (edge through the centre): V/4");
  }
  /* a box inside the sphere: its own volume; a box far away: 0; an empty box: 0 */
  {
    const double lo[3] = {c[0] - 0.3 * r, c[1] - 0.2 * r, c[2] - 0.1 * r}, hi[3] = {c[0] + 0.4 * r, c[1] + 0.3 * r, c[2] + 0.5 * r};
    sf_test_rel(sf_cg_sphere_box_volume(c, r, lo, hi), 0.7 * 0.5 * 0.6 * r * r * r, 1e-13, "box inside the sphere");
    const double lo2[3] = {c[0] + 2 * r, c[1], c[2]}, hi2[3] = {c[0] + 3 * r, c[1] + r, c[2] + r};
    sf_test_abs(sf_cg_sphere_box_volume(c, r, lo2, hi2), 0.0, 0.0, "box outside the sphere: 0");
    sf_test_abs(sf_cg_sphere_box_volume(c, r, hi, lo), 0.0, 0.0, "empty box (lo > hi): 0");
    const double lo3[3] = {c[0] + 0.6 * r, c[1] + 0.6 * r, c[2] + 0.6 * r}, hi3[3] = {c[0] + r, c[1] + r, c[2] + r};
    sf_test_abs(sf_cg_sphere_box_volume(c, r, lo3, hi3), 0.0, 0.0, "corner beyond the sphere (0.6^2 * 3 > 1): 0");
  }
  /* random boxes cutting 1-3 faces */
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 12345);
  double worst = 0;
  int nrand = 300;
  for (int t = 0; t < nrand; t++) {
    double lo[3], hi[3];
    for (int d = 0; d < 3; d++) {
      double a = c[d] + (gsl_rng_uniform(rng) * 2.4 - 1.2) * r, b = c[d] + (gsl_rng_uniform(rng) * 2.4 - 1.2) * r;
      lo[d] = fmin(a, b);
      hi[d] = fmax(a, b);
    }
    const double v = sf_cg_sphere_box_volume(c, r, lo, hi), ref = reference(r, lo, hi, c);
    worst = fmax(worst, fabs(v - ref) / (r * r * r));
  }
  sf_test(worst <= 2e-11, "300 random boxes: closed form = quadrature", "worst |diff| %.3g r^3", worst);
  sf_test_note("random boxes: worst |closed form - quadrature| = %.3g r^3", worst);
  /* partitions: bins of a grid around random spheres sum to the full volume */
  double worst_sum = 0;
  for (int t = 0; t < 200; t++) {
    const double rr = r * (0.5 + gsl_rng_uniform(rng));
    const double cc[3] = {gsl_rng_uniform(rng) * 4 * r, gsl_rng_uniform(rng) * 4 * r, gsl_rng_uniform(rng) * 4 * r};
    const double h[3] = {0.7 * r, 1.1 * r, 2.3 * r};
    double sum = 0;
    for (int i = -2; i < 10; i++)
      for (int j = -2; j < 8; j++)
        for (int k = -2; k < 6; k++) {
          const double lo[3] = {i * h[0], j * h[1], k * h[2]}, hi[3] = {(i + 1) * h[0], (j + 1) * h[1], (k + 1) * h[2]};
          sum += sf_cg_sphere_box_volume(cc, rr, lo, hi);
        }
    const double vv = 4.0 / 3.0 * M_PI * rr * rr * rr;
    worst_sum = fmax(worst_sum, fabs(sum - vv) / vv);
  }
  sf_test(worst_sum <= 1e-13, "grid partitions sum to the sphere volume", "worst relative %.3g", worst_sum);
  sf_test_note("largest error estimate of the reference quadrature: %.3g (unit ball; pessimistic, the agreement above is the check)",
               ref_worst_err);
  /* degenerate input */
  {
    const double lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
    sf_test_abs(sf_cg_sphere_box_volume(c, 0.0, lo, hi), 0.0, 0.0, "radius 0: volume 0");
    const double nanlo[3] = {NAN, -1, -1};
    sf_test_abs(sf_cg_sphere_box_volume(c, r, nanlo, hi), 0.0, 0.0, "NaN bound: volume 0");
  }
  gsl_rng_free(rng);
  gsl_integration_workspace_free(w_in);
  gsl_integration_workspace_free(w_out);
  return sf_test_summary();
}

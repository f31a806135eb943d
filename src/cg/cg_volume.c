/* Exact volume of a sphere inside a rectangular box (the partial volumes of section II.A:
 * "the partial volumes of particles overlapping bin boundaries are applied to the appropriate
 * bin").
 *
 * Algorithm. Scale to the unit ball and clip each box interval to [-1, 1]; an axis whose
 * interval covers [-1, 1] does not cut the ball. Depending on how many axes cut it:
 *   0: 4 pi / 3;
 *   1: cap(lo) - cap(hi), cap(t) = |ball ∩ {X > t}| = pi (1 - t)^2 (2 + t) / 3;
 *   2: sum over the 4 corners of +- Q2(a, b), Q2(a, b) = |ball ∩ {X > a, Y > b}|;
 *   3: sum over the 8 corners of +- Q3(a, b, c), Q3 = |ball ∩ {X > a, Y > b, Z > c}|.
 * A negative bound is removed by reflection, Q3(a, b, c) = Q2(b, c) - Q3(-a, b, c) (and
 * Q2(a, b) = cap(b) - Q2(-a, b)), so everything reduces to the corner piece S(a, b, c) with
 * a, b, c >= 0, a^2 + b^2 + c^2 < 1, and Q2(a, b) = 2 S(a, b, 0). For S, the area of the
 * disk of radius rho = sqrt(1 - z^2) beyond the corner (a, b) is
 *   A(z) = rho^2/2 [pi/2 - asin(a/rho) - asin(b/rho)] - [a sqrt(rho^2-a^2) + b sqrt(rho^2-b^2)]/2 + a b
 * and S = Phi(z_m) - Phi(c), z_m = sqrt(1 - a^2 - b^2), with the antiderivative
 *   Phi(z) = pi/4 (z - z^3/3) - [I2(a) + I2(b)]/2 - [a I3(a) + b I3(b)]/2 + a b z,
 *   I3(a) = [z q + k^2 asin(z/k)] / 2,  k^2 = 1 - a^2,  q = sqrt(k^2 - z^2),
 *   I2(a) = (z - z^3/3) asin(a/rho) - a (k^2/2 - 2) asin(z/k)/3 + a z q/6 - 2/3 atan(a z/q)
 * (I2 = ∫ rho^2 asin(a/rho) dz by parts; the remaining integrand is a rational function of z
 * over q, whose 1/((1-z^2) q) term gives the arctangent). Phi(0) = 0.
 *
 * Accuracy: a few ulps of r^3 (differences of O(1) terms), checked in tests/cg/volume.c
 * against nested adaptive quadrature of the exact chord length for spheres cut by one, two
 * and three faces. Cost: a cap for most particles in heap bins, a few asin/atan for those on
 * an edge. References: the cap volume; the corner integral follows the derivation above
 * (compare Strobl et al., "Exact calculation of the overlap volume of spheres and mesh
 * elements", J. Comput. Phys. 311 (2016) 158, for the same reduction to wedges). */
#include <math.h>

#include "cg_internal.h"

static inline double cap_gt(double t) {
  /* |unit ball ∩ {X > t}| for t in [-1, 1] */
  const double s = 1.0 - t;
  return SF_CG_PI * s * s * (2.0 + t) / 3.0;
}

/* Parts of Phi that depend on one bound a (>= 0) at height z, given q = sqrt(1 - a^2 - z^2).
 * With rho^2 = 1 - z^2 and k^2 = 1 - a^2: asin(a/rho) = atan2(a, q) and asin(z/k) =
 * atan2(z, q). Passing q (exactly b and a at the top limit z_m) instead of forming it from
 * a difference avoids the square root of round-off that would cost 8 digits there. */
static inline double phi_axis(double a, double z, double q) {
  const double k2 = 1.0 - a * a;
  const double as_z = atan2(z, q);
  const double i2 = (z - z * z * z / 3.0) * atan2(a, q) - a * (0.5 * k2 - 2.0) * as_z / 3.0 + a * z * q / 6.0 -
                    (2.0 / 3.0) * atan2(a * z, q);
  const double i3 = 0.5 * (z * q + k2 * as_z);
  return -0.5 * i2 - 0.5 * a * i3;
}

static inline double phi_corner(double a, double b, double z, double qa, double qb) {
  return 0.25 * SF_CG_PI * (z - z * z * z / 3.0) + phi_axis(a, z, qa) + phi_axis(b, z, qb) + a * b * z;
}

/* S(a, b, c), a, b, c >= 0. */
static double corner(double a, double b, double c) {
  const double r2 = a * a + b * b;
  if (r2 + c * c >= 1.0) return 0.0;
  const double zm = sqrt(1.0 - r2);
  double v = phi_corner(a, b, zm, b, a);
  if (c > 0.0) {
    const double c2 = c * c;
    v -= phi_corner(a, b, c, sqrt(fmax(0.0, 1.0 - a * a - c2)), sqrt(fmax(0.0, 1.0 - b * b - c2)));
  }
  return v > 0.0 ? v : 0.0;
}

/* Q2(a, b) = |ball ∩ {X > a, Y > b}| for a, b in [-1, 1] (-1: no constraint). */
static double q2(double a, double b) {
  if (a >= 1.0 || b >= 1.0) return 0.0;
  if (a <= -1.0) return cap_gt(b);
  if (b <= -1.0) return cap_gt(a);
  if (a < 0.0) return cap_gt(b) - q2(-a, b);
  if (b < 0.0) return cap_gt(a) - q2(a, -b);
  return 2.0 * corner(a, b, 0.0);
}

/* Q3(a, b, c) = |ball ∩ {X > a, Y > b, Z > c}| for a, b, c in [-1, 1]. */
static double q3(double a, double b, double c) {
  if (a >= 1.0 || b >= 1.0 || c >= 1.0) return 0.0;
  if (a <= -1.0) return q2(b, c);
  if (b <= -1.0) return q2(a, c);
  if (c <= -1.0) return q2(a, b);
  if (a < 0.0) return q2(b, c) - q3(-a, b, c);
  if (b < 0.0) return q2(a, c) - q3(a, -b, c);
  if (c < 0.0) return q2(a, b) - q3(a, b, -c);
  return corner(a, b, c);
}

double sf_cg_ball_box(double r, double ax0, double ax1, double ay0, double ay1, double az0, double az1) {
  if (!(r > 0.0)) return 0.0;
  const double ir = 1.0 / r;
  double lo[3] = {ax0 * ir, ay0 * ir, az0 * ir}, hi[3] = {ax1 * ir, ay1 * ir, az1 * ir};
  int cut[3], ncut = 0;
  for (int d = 0; d < 3; d++) {
    if (lo[d] < -1.0) lo[d] = -1.0;
    if (hi[d] > 1.0) hi[d] = 1.0;
    if (!(hi[d] > lo[d])) return 0.0; /* also catches NaN */
    cut[d] = lo[d] > -1.0 || hi[d] < 1.0;
    ncut += cut[d];
  }
  double v;
  if (ncut == 0) {
    v = 4.0 * SF_CG_PI / 3.0;
  } else if (ncut == 1) {
    const int d = cut[0] ? 0 : cut[1] ? 1 : 2;
    v = cap_gt(lo[d]) - cap_gt(hi[d]);
  } else if (ncut == 2) {
    const int i = cut[0] ? 0 : 1, j = cut[2] ? 2 : 1;
    v = q2(lo[i], lo[j]) - q2(hi[i], lo[j]) - q2(lo[i], hi[j]) + q2(hi[i], hi[j]);
  } else {
    v = q3(lo[0], lo[1], lo[2]) - q3(hi[0], lo[1], lo[2]) - q3(lo[0], hi[1], lo[2]) - q3(lo[0], lo[1], hi[2]) +
        q3(hi[0], hi[1], lo[2]) + q3(hi[0], lo[1], hi[2]) + q3(lo[0], hi[1], hi[2]) - q3(hi[0], hi[1], hi[2]);
  }
  if (v < 0.0) v = 0.0;
  return v * r * r * r;
}

double sf_cg_sphere_box_volume(const double c[3], double r, const double lo[3], const double hi[3]) {
  return sf_cg_ball_box(r, lo[0] - c[0], hi[0] - c[0], lo[1] - c[1], hi[1] - c[1], lo[2] - c[2], hi[2] - c[2]);
}

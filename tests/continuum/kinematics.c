/* Kinematics and segregation-velocity identities of the continuum model (models.md §4, §6).
 *
 * With u = (k q/delta)(1 - x/L) e^{kz/delta}/(1 - e^{-k}) and
 * w = (q/L)(e^{kz/delta} - 1)/(1 - e^{-k}):
 *  - the depth-integrated flow rate is q (1 - x/L) (10-point Gauss-Legendre on 8 panels,
 *    exact to ~1e-14 for this smooth integrand);
 *  - du/dx + dw/dz = 0 (central differences with h = 1e-5 of the scale; truncation
 *    O(h^2) ~ 1e-10 relative);
 *  - w(0) = 0, w(-delta) = -v_r = -q/L, u(-delta) = e^{-k} u(0), gammadot = (k/delta) u.
 * Segregation velocities: c wp_sink + (1 - c) wp_rise = 0 (mass conservation); the linear
 * model gives wp_sink = -gammadot S (1 - c) with S = 0.26 d_s ln R; the quadratic model gives
 * wp_rise = d_s gammadot [A_l + B_l (1 - c_l)](1 - c_l) and wp_sink = -d_s gammadot
 * [A_s + B_s (1 - c_s)](1 - c_s) with A_s = A_l + B_l, B_s = -B_l; and the flux
 * c_s (1 - c_s)(0.29 - 0.22 c_s) of the paper's fit peaks at c_s = 0.376 (models.md §4).
 * Tolerances are 1e-12 relative for identities evaluated in closed form. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

static const double gx[10] = {-0.9739065285171717, -0.8650633666889845, -0.6794095682990244, -0.4333953941292472,
                              -0.1488743389816312, 0.1488743389816312,  0.4333953941292472,  0.6794095682990244,
                              0.8650633666889845,  0.9739065285171717};
static const double gw[10] = {0.0666713443086881, 0.1494513491505806, 0.2190863625159820, 0.2692667193099963,
                              0.2955242247147529, 0.2955242247147529, 0.2692667193099963, 0.2190863625159820,
                              0.1494513491505806, 0.0666713443086881};

int main(void) {
  sf_ads_params p;
  ct_heap(&p, 20, 10);
  sf_ads *a = NULL;
  SF_TEST_REQUIRE(sf_ads_create(&a) == SF_OK, "create");
  a->par = p;
  SF_TEST_REQUIRE(sf_ads_setup(a) == SF_OK, "setup: %s", sf_error_message());
  const double L = p.L, dl = p.delta, q = p.q;

  double worst_q = 0.0;
  for (int ix = 0; ix <= 10; ix++) {
    const double x = L * ix / 10.0;
    double s = 0.0;
    const int np = 8;
    for (int k = 0; k < np; k++) {
      const double z0 = -dl + dl * k / np, z1 = -dl + dl * (k + 1) / np;
      for (int g = 0; g < 10; g++)
        s += 0.5 * (z1 - z0) * gw[g] * sf_ads_u(a, x, 0.5 * (z0 + z1) + 0.5 * (z1 - z0) * gx[g]);
    }
    worst_q = fmax(worst_q, fabs(s - q * (1.0 - x / L)) / q);
  }
  sf_test(worst_q < 1e-13, "integral of u over the depth = q (1 - x/L)", "worst relative error %.3g", worst_q);

  double worst_div = 0.0, scale = 0.0;
  for (int ix = 1; ix < 10; ix++)
    for (int iz = 1; iz < 10; iz++) {
      const double x = L * ix / 10.0, z = -dl + dl * iz / 10.0, hx = 1e-5 * L, hz = 1e-5 * dl;
      const double dudx = (sf_ads_u(a, x + hx, z) - sf_ads_u(a, x - hx, z)) / (2 * hx);
      const double dwdz = (sf_ads_w(a, z + hz) - sf_ads_w(a, z - hz)) / (2 * hz);
      worst_div = fmax(worst_div, fabs(dudx + dwdz));
      scale = fmax(scale, fabs(dwdz));
    }
  sf_test(worst_div < 1e-8 * scale, "du/dx + dw/dz = 0", "max |div| %.3g, scale %.3g", worst_div, scale);
  sf_test_abs(sf_ads_w(a, 0.0), 0.0, 1e-18, "w(0) = 0");
  sf_test_rel(sf_ads_w(a, -dl), -q / L, 1e-12, "w(-delta) = -v_r = -q/L");
  sf_test_rel(a->v_r, q / L, 1e-15, "v_r = q/L");
  sf_test_rel(sf_ads_u(a, 0.3, -dl) / sf_ads_u(a, 0.3, 0.0), exp(-p.k), 1e-12, "u(-delta)/u(0) = e^{-k}");
  sf_test_rel(p.k, log(10.0), 1e-15, "default k = ln 10");
  sf_test_abs(sf_ads_u(a, L, -0.005), 0.0, 1e-18, "u(L) = 0");
  sf_test_rel(sf_ads_gammadot(a, 0.2, -0.007), p.k / dl * sf_ads_u(a, 0.2, -0.007), 1e-14,
              "gammadot = du/dz = (k/delta) u");
  {
    const double z = -0.007, h = 1e-6 * dl;
    const double fd = (sf_ads_u(a, 0.2, z + h) - sf_ads_u(a, 0.2, z - h)) / (2 * h);
    sf_test_rel(sf_ads_gammadot(a, 0.2, z), fd, 1e-8, "gammadot matches a finite difference of u");
  }
  /* D law */
  sf_test_rel(sf_ads_diffusivity(a, 10.0, 0.3), 0.042 * 10.0 * pow(0.3 * 2e-3 + 0.7 * 4.4e-3, 2), 1e-14,
              "D = C_D gammadot (c_s d_s + c_l d_l)^2");

  /* linear segregation velocity */
  const double S = 0.26 * 2e-3 * log(2.2);
  sf_test_rel(a->Ssc, S, 1e-14, "linear S = 0.26 d_s ln R");
  double worst_sum = 0.0, worst_lin = 0.0;
  for (int k = 0; k <= 20; k++) {
    const double c = k / 20.0, gd = 7.5;
    double ws, wr;
    sf_ads_wp(a, gd, c, &ws, &wr);
    worst_sum = fmax(worst_sum, fabs(c * ws + (1 - c) * wr));
    worst_lin = fmax(worst_lin, fabs(ws + gd * S * (1 - c)) + fabs(wr - gd * S * c));
  }
  sf_test(worst_sum < 1e-18, "linear: c w_s + c_l w_l = 0", "%.3g", worst_sum);
  sf_test(worst_lin < 1e-15, "linear: w_s = -gammadot S (1 - c_s), w_l = gammadot S (1 - c_l)", "%.3g", worst_lin);
  sf_ads_destroy(&a);

  /* quadratic segregation velocity */
  p.seg = SF_ADS_SEG_QUADRATIC;
  SF_TEST_REQUIRE(sf_ads_create(&a) == SF_OK, "create");
  a->par = p;
  SF_TEST_REQUIRE(sf_ads_setup(a) == SF_OK, "setup: %s", sf_error_message());
  const double Al = 0.29, Bl = -0.22, As = Al + Bl, Bs = -Bl, ds = 2e-3;
  double worst_q2 = 0.0;
  worst_sum = 0.0;
  for (int k = 0; k <= 20; k++) {
    const double cs = k / 20.0, cl = 1 - cs, gd = 3.0;
    double ws, wr;
    sf_ads_wp(a, gd, cs, &ws, &wr);
    const double wl_ref = ds * gd * (Al + Bl * (1 - cl)) * (1 - cl);
    const double ws_ref = -ds * gd * (As + Bs * (1 - cs)) * (1 - cs);
    worst_q2 = fmax(worst_q2, fabs(wr - wl_ref) + fabs(ws - ws_ref));
    worst_sum = fmax(worst_sum, fabs(cs * ws + cl * wr));
  }
  sf_test(worst_q2 < 1e-16, "quadratic: w_l, w_s with A_s = A_l + B_l, B_s = -B_l", "%.3g", worst_q2);
  sf_test(worst_sum < 1e-18, "quadratic: c_s w_s + c_l w_l = 0", "%.3g", worst_sum);
  /* peak of the cubic flux: golden-section search of c (1-c)(A_l + B_l c) */
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 200; it++) {
    const double m1 = lo + 0.382 * (hi - lo), m2 = lo + 0.618 * (hi - lo);
    double ws1, wr1, ws2, wr2;
    sf_ads_wp(a, 1.0, m1, &ws1, &wr1);
    sf_ads_wp(a, 1.0, m2, &ws2, &wr2);
    if ((1 - m1) * wr1 < (1 - m2) * wr2) lo = m1;
    else hi = m2;
  }
  sf_test_abs(0.5 * (lo + hi), 0.376, 5e-4, "quadratic flux peaks at c_s = 0.376 (A_l 0.29, B_l -0.22)");
  sf_ads_destroy(&a);
  return sf_test_summary();
}

/* Without segregation a uniform inlet stays uniform.
 *
 * The face volume fluxes are exact integrals of a divergence-free velocity field, so
 * c = c_inlet everywhere solves the discrete equations up to round-off, whatever the
 * diffusion (it acts on gradients only) and the scheme. Checked for c_inlet = 0.3 with
 * upwind and TVD (both limiters) in x, upwind and hybrid in z, the C_D law and a constant D,
 * size and density mixtures, steady and transient: max |c - c_inlet| and
 * max |c_dep - c_inlet| below 1e-12. With segregation, a pure inlet (c_inlet = 0 or 1)
 * must also stay pure, since the segregation flux vanishes for c (1 - c) = 0. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

static double max_dev(const sf_ads *a, double c0) {
  double m = 0.0;
  for (size_t n = 0; n < (size_t)a->par.nx * a->par.nz; n++) m = fmax(m, fabs(a->c[n] - c0));
  for (int i = 0; i < a->par.nx; i++) m = fmax(m, fabs(a->c_dep[i] - c0));
  return m;
}

int main(void) {
  char name[256];
  for (int xs = 0; xs < 3; xs++)
    for (int zs = 0; zs < 2; zs++)
      for (int dc = 0; dc < 2; dc++)
        for (int mode = 0; mode < 2; mode++) {
          sf_ads_params p;
          ct_heap(&p, 40, 16);
          p.seg = SF_ADS_SEG_NONE;
          p.c_inlet = 0.3;
          p.xscheme = xs ? SF_ADS_X_TVD : SF_ADS_X_UPWIND;
          p.limiter = xs == 2 ? SF_ADS_LIM_VANALBADA : SF_ADS_LIM_VANLEER;
          p.zscheme = zs ? SF_ADS_Z_HYBRID : SF_ADS_Z_UPWIND;
          if (dc) p.D = 3e-5;
          if (mode) {
            p.mode = SF_ADS_TRANSIENT;
            p.dt = 0.05;
            p.t_end = 1.0;
          }
          snprintf(name, sizeof name, "no segregation stays uniform (x %s, z %s, %s, %s)",
                   xs == 0 ? "upwind" : xs == 1 ? "tvd/vanleer" : "tvd/vanalbada", zs ? "hybrid" : "upwind",
                   dc ? "constant D" : "C_D law", mode ? "transient" : "steady");
          sf_ads *a = ct_solve(&p);
          const double dev = a ? max_dev(a, 0.3) : INFINITY;
          sf_test(dev < 1e-12, name, "max |c - c_inlet| = %.3g", dev);
          sf_ads_destroy(&a);
        }
  /* density mixture, no segregation */
  {
    sf_ads_params p;
    ct_heap(&p, 40, 16);
    p.kind = SF_ADS_DENSITY;
    p.d = 3e-3;
    p.rho_L = 2500;
    p.rho_H = 7500;
    p.seg = SF_ADS_SEG_NONE;
    p.c_inlet = 0.3;
    sf_ads *a = ct_solve(&p);
    const double dev = a ? max_dev(a, 0.3) : INFINITY;
    sf_test(dev < 1e-12, "no segregation stays uniform (density mixture, tvd, hybrid)", "max dev %.3g", dev);
    sf_ads_destroy(&a);
  }
  /* pure inlets with segregation */
  for (int m = 0; m < 2; m++)
    for (int pure = 0; pure < 2; pure++) {
      sf_ads_params p;
      ct_heap(&p, 40, 16);
      p.seg = m ? SF_ADS_SEG_QUADRATIC : SF_ADS_SEG_LINEAR;
      p.c_inlet = pure;
      snprintf(name, sizeof name, "pure inlet c_inlet = %d stays pure (%s segregation)", pure, m ? "quadratic" : "linear");
      sf_ads *a = ct_solve(&p);
      const double dev = a ? max_dev(a, pure) : INFINITY;
      sf_test(dev < 1e-12, name, "max dev %.3g", dev);
      sf_ads_destroy(&a);
    }
  return sf_test_summary();
}

/* Observed order of grid convergence on the heap (sf_ads_convergence).
 *
 * Along x (nz = 20 fixed), the paper's heap with the linear w_p, which is smooth in x:
 * upwind must converge at first order (the order between the two finest levels in
 * [0.85, 1.15], against a reference 8 times finer than the finest level) and TVD with either
 * limiter between first and second order ([1.3, 2.2], reference 4 times finer; limiters
 * fall to first order at extrema, so the global order may sit below 2).
 * Along z (nx = 50 fixed), with a constant D = 2e-5 m^2/s so that the cell Peclet number is
 * below 2 at every face from nz = 20 on and zscheme hybrid is central throughout: hybrid in
 * [1.7, 2.3], upwind in [0.8, 1.2]. Errors must also fall monotonically. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

static void check(const char *what, const sf_ads_params *p, char axis, int levels, int ref_extra, double lo, double hi) {
  sf_ads_conv cv;
  const sf_status st = sf_ads_convergence(p, axis, levels, ref_extra, &cv);
  char name[256];
  snprintf(name, sizeof name, "%s: convergence study runs", what);
  sf_test(st == SF_OK, name, "%s", sf_error_message());
  if (st != SF_OK) return;
  char line[512] = "";
  int mono = 1;
  for (int l = 0; l < cv.levels; l++) {
    char b[64];
    snprintf(b, sizeof b, " %d:%.2e", cv.n[l], cv.err_field[l]);
    strncat(line, b, sizeof line - strlen(line) - 1);
    if (l > 0 && !(cv.err_field[l] < cv.err_field[l - 1])) mono = 0;
  }
  const double o = cv.order_field[cv.levels - 1], od = cv.order_dep[cv.levels - 1];
  sf_test_note("%s:%s; orders field %.3f, deposition %.3f", what, line, o, od);
  snprintf(name, sizeof name, "%s: errors fall with refinement", what);
  sf_test(mono, name, "%s", line);
  snprintf(name, sizeof name, "%s: observed order of the field in [%.2f, %.2f]", what, lo, hi);
  sf_test(o >= lo && o <= hi, name, "order %.3f", o);
  snprintf(name, sizeof name, "%s: observed order of the deposition in [%.2f, %.2f]", what, lo, hi);
  sf_test(od >= lo && od <= hi, name, "order %.3f", od);
}

int main(void) {
  sf_ads_params p;
  ct_heap(&p, 25, 20);
  p.xscheme = SF_ADS_X_UPWIND;
  check("x, upwind", &p, 'x', 4, 3, 0.85, 1.15);
  p.xscheme = SF_ADS_X_TVD;
  p.limiter = SF_ADS_LIM_VANLEER;
  check("x, tvd/vanleer", &p, 'x', 4, 2, 1.3, 2.2);
  p.limiter = SF_ADS_LIM_VANALBADA;
  check("x, tvd/vanalbada", &p, 'x', 4, 2, 1.3, 2.2);

  ct_heap(&p, 50, 20);
  p.D = 2e-5;
  p.zscheme = SF_ADS_Z_HYBRID;
  check("z, hybrid (constant D)", &p, 'z', 4, 2, 1.7, 2.3);
  p.zscheme = SF_ADS_Z_UPWIND;
  check("z, upwind (constant D)", &p, 'z', 4, 3, 0.8, 1.2);
  return sf_test_summary();
}

/* Coarse-graining parameters: defaults (NAN = chosen from the frames, see include/segflux/
 * cg.h) and validation, and the empty frame. Validation names the offending field so that
 * the message can be traced to a command-line option or a configuration key. */
#include <math.h>
#include <string.h>

#include "cg_internal.h"

void sf_frame_init(sf_frame *f) {
  memset(f, 0, sizeof *f);
  f->time = NAN;
  f->step = -1;
  for (int d = 0; d < 3; d++) f->lo[d] = f->hi[d] = NAN;
}

void sf_cg_params_default(sf_cg_params *p) {
  p->mode = SF_CG_MODE_AUTO;
  p->d1 = p->d2 = p->rho1 = p->rho2 = p->d_s = NAN;
  p->q = p->c_inlet = NAN;
  p->bin_dx = p->bin_dz = NAN;
  p->xi_lo = p->xi_hi = p->zeta_lo = p->zeta_hi = NAN;
  p->y_lo = p->y_hi = NAN;
  p->fit_x0 = p->fit_x1 = NAN;
  p->alpha_deg = p->surface_z0 = NAN;
  p->surf_dx = p->surf_dz = p->surf_phi_min = NAN;
  p->flow_frac = NAN;
  p->t_min = NAN;
}

static int pos_or_nan(double v) { return isnan(v) || (isfinite(v) && v > 0); }

/* Both NAN, or both finite with lo < hi. */
static int range_ok(double lo, double hi) { return (isnan(lo) && isnan(hi)) || (isfinite(lo) && isfinite(hi) && lo < hi); }

sf_status sf_cg_params_check(const sf_cg_params *p) {
  if (!p) return SF_ERROR(SF_EINVAL, "coarse-graining: no parameters");
  if (p->mode != SF_CG_MODE_AUTO && p->mode != SF_CG_MODE_SIZE && p->mode != SF_CG_MODE_DENSITY)
    return SF_ERROR(SF_EINVAL, "coarse-graining: mode must be auto, size or density");
  const struct {
    const char *name;
    double v;
  } pos[] = {{"d1", p->d1},         {"d2", p->d2},         {"rho1", p->rho1},         {"rho2", p->rho2},
             {"d_s", p->d_s},       {"bin_dx", p->bin_dx}, {"bin_dz", p->bin_dz},     {"surf_dx", p->surf_dx},
             {"surf_dz", p->surf_dz}, {"q", p->q}};
  for (size_t i = 0; i < sizeof pos / sizeof *pos; i++)
    if (!pos_or_nan(pos[i].v))
      return SF_ERROR(SF_EINVAL, "coarse-graining: %s must be a positive number, got %g", pos[i].name, pos[i].v);
  if (!isnan(p->c_inlet) && !(p->c_inlet >= 0 && p->c_inlet <= 1))
    return SF_ERROR(SF_EINVAL, "coarse-graining: c_inlet must lie in [0, 1], got %g", p->c_inlet);
  if (!isnan(p->surf_phi_min) && !(p->surf_phi_min > 0 && p->surf_phi_min < 1))
    return SF_ERROR(SF_EINVAL, "coarse-graining: surf_phi_min must lie in (0, 1), got %g", p->surf_phi_min);
  if (!isnan(p->flow_frac) && !(p->flow_frac >= 0 && p->flow_frac < 1))
    return SF_ERROR(SF_EINVAL, "coarse-graining: flow_frac must lie in [0, 1), got %g", p->flow_frac);
  if (!range_ok(p->xi_lo, p->xi_hi))
    return SF_ERROR(SF_EINVAL, "coarse-graining: xi range must be two finite numbers lo < hi (got %g, %g)", p->xi_lo,
                    p->xi_hi);
  if (!range_ok(p->y_lo, p->y_hi))
    return SF_ERROR(SF_EINVAL, "coarse-graining: y range must be two finite numbers lo < hi (got %g, %g)", p->y_lo,
                    p->y_hi);
  if (!range_ok(p->fit_x0, p->fit_x1))
    return SF_ERROR(SF_EINVAL, "coarse-graining: fit x range must be two finite numbers lo < hi (got %g, %g)",
                    p->fit_x0, p->fit_x1);
  if (!range_ok(p->zeta_lo, p->zeta_hi) || (isfinite(p->zeta_lo) && !(p->zeta_lo < 0 && p->zeta_hi >= 0)))
    return SF_ERROR(SF_EINVAL,
                    "coarse-graining: zeta (normal) range must be two finite numbers lo < 0 <= hi (got %g, %g)",
                    p->zeta_lo, p->zeta_hi);
  if (!isnan(p->alpha_deg) && !(p->alpha_deg > -80 && p->alpha_deg < 80))
    return SF_ERROR(SF_EINVAL, "coarse-graining: alpha must lie in (-80, 80) degrees, got %g", p->alpha_deg);
  if (!isnan(p->surface_z0) && !isfinite(p->surface_z0))
    return SF_ERROR(SF_EINVAL, "coarse-graining: surface_z0 must be finite");
  if (isfinite(p->surface_z0) && isnan(p->alpha_deg))
    return SF_ERROR(SF_EINVAL, "coarse-graining: a fixed surface height (surface_z0) needs a fixed angle (alpha)");
  if (!isnan(p->t_min) && isinf(p->t_min) && p->t_min > 0)
    return SF_ERROR(SF_EINVAL, "coarse-graining: t_min must be finite");
  return SF_OK;
}

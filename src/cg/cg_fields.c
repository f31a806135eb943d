/* Averaged fields of the coarse-graining bins, formed from the time sums (cg_accumulate.c).
 *
 * Time averages weight each frame by the particle volume in the bin, i.e. the numerator and
 * denominator of the paper's eqs. for c_i and u_i are summed over frames before dividing:
 *   c_i   = sum_t V_i,t / sum_t V_t,                 (V_t = V_1,t + V_2,t)
 *   u_i   = sum_t sum_j V_ij u_j / sum_t V_i,t,       w_i likewise,
 *   u     = sum_i c_i u_i = sum_t U_t / sum_t V_t,    w likewise,
 *   w_p,i = sum_t V_i,t (w_i,t - w_t) / sum_t V_i,t   (formed per frame, then averaged),
 * so that sum_i c_i w_p,i = sum_t (W_t - V_t w_t) / sum_t V_t = 0 to round-off, as the
 * per-frame identity requires. For a bin whose volume does not change between frames these
 * are the plain means over frames. phi = sum_t V_t / (frames * bin volume); n_i the mean
 * (volume-fraction) particle count over all frames.
 *
 * Shear rate (the paper's eq. for gammadot): backward difference of the averaged u between
 * the bin and the one below, over the bin height. Flowing layer: u > flow_frac * u_s, with u_s
 * the averaged u of the column's bin just below the surface (zeta in [-dz, 0]) (Fan et al.
 * 2013: the flowing layer ends where u falls to 0.1 u_s), and gammadot defined (not the
 * bottom row, nor a bin above an empty one), since flowing bins are where w_p / (d_s
 * gammadot) is formed. */
#include <math.h>

#include "cg_internal.h"

sf_status sf_cg_grid_get(const sf_cg *cg, sf_cg_grid *g) {
  if (!cg || !cg->have_grid) return SF_ERROR(SF_EINVAL, "coarse-graining: no frame has been added yet");
  *g = cg->g;
  return SF_OK;
}

static const double *bin_sums(const sf_cg *cg, int k, int m) {
  return cg->tsum + ((size_t)k * (size_t)cg->g.nz + (size_t)m) * SF_CG_NTIME;
}

double sf_cg_umix(const sf_cg *cg, int k, int m) {
  const double *t = bin_sums(cg, k, m);
  const double V = t[SF_CG_A_V] + t[SF_CG_A_V + 1];
  return V > 0 ? (t[SF_CG_A_U] + t[SF_CG_A_U + 1]) / V : NAN;
}

sf_status sf_cg_bin_get(const sf_cg *cg, int k, int m, sf_cg_bin *b) {
  if (!cg || !cg->have_grid) return SF_ERROR(SF_EINVAL, "coarse-graining: no frame has been added yet");
  const sf_cg_grid *g = &cg->g;
  if (k < 0 || k >= g->nx || m < 0 || m >= g->nz)
    return SF_ERROR(SF_EINVAL, "coarse-graining: bin (%d, %d) outside the %d x %d grid", k, m, g->nx, g->nz);
  const double *t = bin_sums(cg, k, m);
  const double V = t[SF_CG_A_V] + t[SF_CG_A_V + 1];
  b->x = g->xi0 + (k + 0.5) * g->dx;
  b->z = g->zeta0 + (m + 0.5) * g->dz;
  for (int i = 0; i < 2; i++) {
    const double Vi = t[SF_CG_A_V + i];
    b->c[i] = V > 0 ? Vi / V : NAN;
    b->u[i] = Vi > 0 ? t[SF_CG_A_U + i] / Vi : NAN;
    b->w[i] = Vi > 0 ? t[SF_CG_A_W + i] / Vi : NAN;
    b->wp[i] = Vi > 0 ? t[SF_CG_T_WP + i] / Vi : NAN;
    b->n[i] = cg->frames > 0 ? t[SF_CG_A_N + i] / (double)cg->frames : NAN;
  }
  b->umix = V > 0 ? (t[SF_CG_A_U] + t[SF_CG_A_U + 1]) / V : NAN;
  b->wmix = V > 0 ? (t[SF_CG_A_W] + t[SF_CG_A_W + 1]) / V : NAN;
  const double vbin = g->dx * g->dz * (g->y1 - g->y0);
  b->phi = cg->frames > 0 ? V / ((double)cg->frames * vbin) : NAN;
  b->gammadot = NAN;
  if (m > 0) {
    const double below = sf_cg_umix(cg, k, m - 1);
    if (isfinite(below) && isfinite(b->umix)) b->gammadot = (b->umix - below) / g->dz;
  }
  b->samples = cg->samples[(size_t)k * (size_t)g->nz + (size_t)m];
  /* surface bin: the one whose top is zeta = 0 */
  const int ms = (int)lround(-g->zeta0 / g->dz) - 1;
  const double us = (ms >= 0 && ms < g->nz) ? sf_cg_umix(cg, k, ms) : NAN;
  /* flowing bins are where w_p / (d_s gammadot) is formed, so gammadot must be defined */
  b->flowing = b->samples > 0 && isfinite(b->umix) && isfinite(us) && us > 0 && b->umix > cg->flow_frac * us &&
               isfinite(b->gammadot);
  return SF_OK;
}

void sf_cg_resolve_species(const sf_cg *cg, sf_cg_info *info) {
  const sf_cg_params *p = &cg->par;
  const double dpar[2] = {p->d1, p->d2}, rpar[2] = {p->rho1, p->rho2};
  for (int i = 0; i < 2; i++) {
    info->d[i] = isfinite(dpar[i]) ? dpar[i] : cg->dcount[i] ? cg->dsum[i] / (double)cg->dcount[i] : NAN;
    info->rho[i] = isfinite(rpar[i]) ? rpar[i] : cg->rhocount[i] ? cg->rhosum[i] / (double)cg->rhocount[i] : NAN;
  }
  const double dmin = fmin(info->d[0], info->d[1]), dmax = fmax(info->d[0], info->d[1]);
  info->d_s = isfinite(p->d_s) ? p->d_s : dmin;
  info->R = (isfinite(info->d[0]) && isfinite(info->d[1])) ? dmax / dmin : NAN;
  info->R_D = (isfinite(info->rho[0]) && isfinite(info->rho[1]))
                  ? fmax(info->rho[0], info->rho[1]) / fmin(info->rho[0], info->rho[1])
                  : NAN;
  info->mode = p->mode;
  if (info->mode == SF_CG_MODE_AUTO)
    info->mode = (isfinite(info->R) && info->R < 1.05 && isfinite(info->R_D) && info->R_D > 1.05) ? SF_CG_MODE_DENSITY
                                                                                                  : SF_CG_MODE_SIZE;
}

void sf_cg_info_get(const sf_cg *cg, sf_cg_info *info) {
  sf_cg_resolve_species(cg, info);
  info->frames = cg->frames;
  info->phi_frame_max = cg->phi_frame_max;
  info->skipped = cg->skipped;
  info->ignored = cg->ignored;
  const double n = (double)cg->frames;
  if (cg->frames > 0) {
    const double var = cg->frames > 1 ? cg->alpha_m2 / (n - 1) : 0.0;
    info->alpha_deg = cg->alpha_mean * 180.0 / SF_CG_PI;
    info->alpha_sd_deg = sqrt(var) * 180.0 / SF_CG_PI;
    info->z0_mean = cg->z0_sum / n;
  } else {
    info->alpha_deg = info->alpha_sd_deg = info->z0_mean = NAN;
  }
  info->t_first = cg->t_first;
  info->t_last = cg->t_last;
}

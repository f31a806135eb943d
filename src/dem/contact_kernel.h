/* Contact laws shared by every backend: stateless static inline functions (LAMMPS GRANULAR
 * style), evaluated identically by the serial, OpenMP and any later GPU loops.
 *
 * Normal: linear spring-dashpot with stiffness and damping set from the pair's reduced mass
 *   k_n = m_eff (pi^2 + ln^2 e) / t_c^2,   gamma_n = 2 m_eff (-ln e) / t_c   (models.md s1)
 * so that every pair, whatever its sizes and densities, has collision time t_c and
 * restitution e; m_eff = 1/(1/m_i + 1/m_j), and m_eff = m_i against a wall or a fixed
 * particle (1/m_j = 0). F_n = k_n delta - gamma_n v_n (not clipped, the analytic linear
 * oscillator); the normal relative velocity is the second-order predicted end-of-step value
 * v(t+dt/2) + dt/2 a(t), which makes the restitution error O(dt^2) instead of O(dt).
 *
 * Tangential: linear spring with history xi (the tangential displacement since the contact
 * began), projected onto the current tangent plane every step and incremented by v_t dt;
 * F_t = -k_t xi - gamma_t v_t, k_t = kt_ratio k_n, limited to mu max(F_n, 0) (Coulomb); on
 * sliding the spring is truncated to the limit (xi = -(F_t + gamma_t v_t)/k_t) as in LAMMPS
 * gran/hooke/history. Torques: tau_i = -r_i (n x F_t), tau_j = -r_j (n x F_t).
 *
 * Sign conventions: d = x_i - x_j (plus periodic shift), n = d/|d| points from j to i, the
 * returned force acts on i (j receives the opposite), and tq = -(n x F_t) is the torque per
 * unit radius, the same for both particles. */
#ifndef SEGFLUX_CONTACT_KERNEL_H
#define SEGFLUX_CONTACT_KERNEL_H

#include <float.h>
#include <math.h>

#include "segflux/dem.h"

/* Relative kinematics of a contact, gathered by the caller. */
typedef struct sf_kin {
  double dx, dy, dz;    /* x_i - x_j */
  double vx, vy, vz;    /* v_i - v_j, half-step velocities */
  double px, py, pz;    /* predictor increments p_i - p_j */
  double sx, sy, sz;    /* r_i w_i + r_j w_j */
  double rsum;          /* r_i + r_j (a wall: r_i, with d the signed distance along n) */
  double invm;          /* 1/m_i + 1/m_j */
} sf_kin;

/* Evaluate one contact given n (unit), overlap delta > 0 and the kinematics. Updates the
 * history h[3]; writes the force on i to f[3] and the torque per unit radius to tq[3].
 * Returns the elastic normal force k_n delta (for diagnostics). */
static inline double sf_contact_eval(const sf_kin *restrict k, double nx, double ny, double nz,
                                     double delta, const sf_pairp *restrict pp, double dt,
                                     double *restrict h, double *restrict f, double *restrict tq) {
  const double meff = 1.0 / k->invm;
  /* (k_t = kt kfac m_eff, so 1/k_t = invm / (kt kfac) = invm * pp->ikt: no division) */
  const double kn = meff * pp->kfac;
  const double gn = meff * pp->gfac;
  /* predicted normal relative velocity (negative when approaching) */
  const double vnp = (k->vx + k->px) * nx + (k->vy + k->py) * ny + (k->vz + k->pz) * nz;
  const double fn = kn * delta - gn * vnp;
  /* relative velocity of the contact points: v_i - v_j - (r_i w_i + r_j w_j) x n */
  const double vrx = k->vx - (k->sy * nz - k->sz * ny);
  const double vry = k->vy - (k->sz * nx - k->sx * nz);
  const double vrz = k->vz - (k->sx * ny - k->sy * nx);
  const double vrn = vrx * nx + vry * ny + vrz * nz;
  const double vtx = vrx - vrn * nx, vty = vry - vrn * ny, vtz = vrz - vrn * nz;
  /* history: project onto the tangent plane, then accumulate */
  const double hn = h[0] * nx + h[1] * ny + h[2] * nz;
  double hx = h[0] - hn * nx + vtx * dt;
  double hy = h[1] - hn * ny + vty * dt;
  double hz = h[2] - hn * nz + vtz * dt;
  const double kt = pp->kt * kn, gt = pp->gt * gn;
  double ftx = -kt * hx - gt * vtx;
  double fty = -kt * hy - gt * vty;
  double ftz = -kt * hz - gt * vtz;
  const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
  const double fmax = pp->mu * (fn > 0.0 ? fn : 0.0);
  /* Coulomb limit, branch-free (sliding is common and unpredictable in dense flows): the
   * scale is 1 when sticking; when sliding ft2 > fmax^2 >= 0 so the division is safe. */
  const int slide = ft2 > fmax * fmax;
  const double scale = slide ? fmax / sqrt(ft2 + DBL_MIN) : 1.0; /* DBL_MIN: no 0/0 in unused lanes */
  ftx *= scale;
  fty *= scale;
  ftz *= scale;
  const double ikt = k->invm * pp->ikt; /* 1 / k_t */
  hx = slide ? -(ftx + gt * vtx) * ikt : hx;
  hy = slide ? -(fty + gt * vty) * ikt : hy;
  hz = slide ? -(ftz + gt * vtz) * ikt : hz;
  h[0] = hx;
  h[1] = hy;
  h[2] = hz;
  f[0] = fn * nx + ftx;
  f[1] = fn * ny + fty;
  f[2] = fn * nz + ftz;
  tq[0] = -(ny * ftz - nz * fty);
  tq[1] = -(nz * ftx - nx * ftz);
  tq[2] = -(nx * fty - ny * ftx);
  return kn * delta;
}

/* The mixed-precision law (sim->precision = SF_PRECISION_MIXED, docs/precision.md): the same
 * operations as sf_contact_eval in the same order, in single precision, except that the
 * predicted normal velocity reads u = (v + p)_i - (v + p)_j, formed per particle before the
 * difference. n and delta come from the pair geometry found in double precision. */
typedef struct sf_kin_f {
  float vx, vy, vz; /* v_i - v_j */
  float ux, uy, uz; /* (v + p)_i - (v + p)_j */
  float sx, sy, sz; /* r_i w_i + r_j w_j */
  float rsum;       /* r_i + r_j */
  float invm;       /* 1/m_i + 1/m_j */
} sf_kin_f;

typedef struct sf_pairp_f {
  float kfac, gfac, kt, gt, mu, ikt;
} sf_pairp_f;

static inline void sf_contact_eval_f(const sf_kin_f *restrict k, float nx, float ny, float nz, float delta,
                                     const sf_pairp_f *restrict pp, float dt, float *restrict h, float *restrict f,
                                     float *restrict tq) {
  const float meff = 1.0f / k->invm;
  const float kn = meff * pp->kfac;
  const float gn = meff * pp->gfac;
  const float vnp = k->ux * nx + k->uy * ny + k->uz * nz;
  const float fn = kn * delta - gn * vnp;
  const float vrx = k->vx - (k->sy * nz - k->sz * ny);
  const float vry = k->vy - (k->sz * nx - k->sx * nz);
  const float vrz = k->vz - (k->sx * ny - k->sy * nx);
  const float vrn = vrx * nx + vry * ny + vrz * nz;
  const float vtx = vrx - vrn * nx, vty = vry - vrn * ny, vtz = vrz - vrn * nz;
  const float hn = h[0] * nx + h[1] * ny + h[2] * nz;
  float hx = h[0] - hn * nx + vtx * dt;
  float hy = h[1] - hn * ny + vty * dt;
  float hz = h[2] - hn * nz + vtz * dt;
  const float kt = pp->kt * kn, gt = pp->gt * gn;
  float ftx = -kt * hx - gt * vtx;
  float fty = -kt * hy - gt * vty;
  float ftz = -kt * hz - gt * vtz;
  const float ft2 = ftx * ftx + fty * fty + ftz * ftz;
  const float fmax = pp->mu * (fn > 0.0f ? fn : 0.0f);
  const int slide = ft2 > fmax * fmax;
  const float scale = slide ? fmax / sqrtf(ft2 + FLT_MIN) : 1.0f; /* FLT_MIN: no 0/0 in unused lanes */
  ftx *= scale;
  fty *= scale;
  ftz *= scale;
  const float ikt = k->invm * pp->ikt;
  hx = slide ? -(ftx + gt * vtx) * ikt : hx;
  hy = slide ? -(fty + gt * vty) * ikt : hy;
  hz = slide ? -(ftz + gt * vtz) * ikt : hz;
  h[0] = hx;
  h[1] = hy;
  h[2] = hz;
  f[0] = fn * nx + ftx;
  f[1] = fn * ny + fty;
  f[2] = fn * nz + ftz;
  tq[0] = -(ny * ftz - nz * fty);
  tq[1] = -(nz * ftx - nx * ftz);
  tq[2] = -(nx * fty - ny * ftx);
}

/* Particle-particle contact. Returns 1 when touching (f, tq written), 0 otherwise (history
 * cleared). */
static inline int sf_contact_pair(const sf_kin *restrict k, const sf_pairp *restrict pp, double dt,
                                  double *restrict h, double *restrict f, double *restrict tq) {
  const double r2 = k->dx * k->dx + k->dy * k->dy + k->dz * k->dz;
  if (r2 >= k->rsum * k->rsum || k->invm == 0.0) {
    h[0] = h[1] = h[2] = 0.0;
    return 0;
  }
  const double r = sqrt(r2);
  const double rinv = 1.0 / r;
  sf_contact_eval(k, k->dx * rinv, k->dy * rinv, k->dz * rinv, k->rsum - r, pp, dt, h, f, tq);
  return 1;
}

/* Signed distance of a sphere centre from a wall plane, and whether the contact point lies
 * on the wall (inside the rectangle for bounded walls). */
static inline double sf_wall_distance(const sf_wall *restrict w, double x, double y, double z,
                                      int *restrict inside) {
  const double sx = x - w->p[0], sy = y - w->p[1], sz = z - w->p[2];
  const double d = sx * w->n[0] + sy * w->n[1] + sz * w->n[2];
  int in = 1;
  if (w->bounded) {
    const double su = sx * w->u[0] + sy * w->u[1] + sz * w->u[2];
    const double sv = sx * w->v[0] + sy * w->v[1] + sz * w->v[2];
    in = fabs(su) <= w->hu && fabs(sv) <= w->hv;
  }
  *inside = in;
  return d;
}

#endif

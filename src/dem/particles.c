/* Particle store: struct-of-arrays allocation and growth, adding particles.
 *
 * Every per-particle array is a separate 64-byte aligned block so that the hot loops stream
 * through exactly the fields they use (CoMD, LAMMPS). Arrays grow by 1.5x, keeping contents.
 * A later MPI slab decomposition adds ghost particles at the end of the same arrays and
 * migrates particles by global id; the kernels only ever see index ranges. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem_internal.h"

#define SF_P_DOUBLES 22
static void p_doubles(sf_particles *p, double **arr[SF_P_DOUBLES]) {
  double **a[SF_P_DOUBLES] = {&p->x,  &p->y,  &p->z,  &p->vx, &p->vy, &p->vz, &p->wx, &p->wy,
                              &p->wz, &p->fx, &p->fy, &p->fz, &p->tx, &p->ty, &p->tz, &p->px,
                              &p->py, &p->pz, &p->r,  &p->m,  &p->invm, &p->invI};
  memcpy(arr, a, sizeof a);
}

size_t sf_particles_bytes_per(void) {
  return SF_P_DOUBLES * sizeof(double) + 3 * sizeof(float) + sizeof(int64_t) + 2;
}

sf_status sf_particles_reserve(sf_particles *p, size_t n) {
  if (n <= p->cap && p->x) return SF_OK;
  size_t cap = p->cap ? p->cap : 64;
  while (cap < n) cap += cap / 2;
  double **arr[SF_P_DOUBLES];
  p_doubles(p, arr);
  sf_status st = SF_OK;
  for (int k = 0; k < SF_P_DOUBLES; k++)
    if ((st = sf_grow((void **)arr[k], &(size_t){p->cap}, cap, sizeof(double))) != SF_OK) return st;
  float **fa[3] = {&p->x0, &p->y0, &p->z0};
  for (int k = 0; k < 3; k++)
    if ((st = sf_grow((void **)fa[k], &(size_t){p->cap}, cap, sizeof(float))) != SF_OK) return st;
  if ((st = sf_grow((void **)&p->id, &(size_t){p->cap}, cap, sizeof(int64_t))) != SF_OK) return st;
  if ((st = sf_grow((void **)&p->species, &(size_t){p->cap}, cap, 1)) != SF_OK) return st;
  if ((st = sf_grow((void **)&p->flags, &(size_t){p->cap}, cap, 1)) != SF_OK) return st;
  p->cap = cap;
  return SF_OK;
}

void sf_particles_free(sf_particles *p) {
  double **arr[SF_P_DOUBLES];
  p_doubles(p, arr);
  for (int k = 0; k < SF_P_DOUBLES; k++) sf_free(*arr[k]);
  sf_free(p->x0);
  sf_free(p->y0);
  sf_free(p->z0);
  sf_free(p->id);
  sf_free(p->species);
  sf_free(p->flags);
  memset(p, 0, sizeof *p);
}

void sf_particle_set_fixed(sf_particles *p, size_t i) {
  p->flags[i] |= SF_PFLAG_FIXED;
  p->invm[i] = 0.0;
  p->invI[i] = 0.0;
  p->vx[i] = p->vy[i] = p->vz[i] = 0.0;
  p->wx[i] = p->wy[i] = p->wz[i] = 0.0;
  p->px[i] = p->py[i] = p->pz[i] = 0.0;
}

sf_status sf_sim_add_particle(sf_sim *sim, int64_t id, int species, const double x[3],
                              const double v[3], const double w[3], double radius, int fixed) {
  if (species < 0 || species >= sim->nspecies)
    return SF_ERROR(SF_EINVAL, "particle %lld: species index %d out of range [0, %d)", (long long)id,
                    species, sim->nspecies);
  if (!(radius > 0.0) || !isfinite(radius))
    return SF_ERROR(SF_EINVAL, "particle %lld: radius must be positive, got %g", (long long)id, radius);
  for (int d = 0; d < 3; d++)
    if (!isfinite(x[d]) || (v && !isfinite(v[d])) || (w && !isfinite(w[d])))
      return SF_ERROR(SF_EINVAL, "particle %lld: non-finite position or velocity", (long long)id);
  sf_particles *p = &sim->p;
  if (p->n >= SF_NBR_MAX_PARTICLES) return SF_ERROR(SF_EINVAL, "too many particles");
  SF_CHECK(sf_particles_reserve(p, p->n + 1));
  if (id <= 0) id = sim->next_id;
  if (id >= sim->next_id) sim->next_id = id + 1;
  const size_t i = p->n++;
  const double rho = sim->species[species].density;
  const double m = rho * 4.0 / 3.0 * M_PI * radius * radius * radius;
  p->x[i] = x[0];
  p->y[i] = x[1];
  p->z[i] = x[2];
  p->vx[i] = v ? v[0] : 0.0;
  p->vy[i] = v ? v[1] : 0.0;
  p->vz[i] = v ? v[2] : 0.0;
  p->wx[i] = w ? w[0] : 0.0;
  p->wy[i] = w ? w[1] : 0.0;
  p->wz[i] = w ? w[2] : 0.0;
  p->fx[i] = p->fy[i] = p->fz[i] = 0.0;
  p->tx[i] = p->ty[i] = p->tz[i] = 0.0;
  p->px[i] = p->py[i] = p->pz[i] = 0.0;
  p->r[i] = radius;
  p->m[i] = m;
  p->invm[i] = 1.0 / m;
  p->invI[i] = 1.0 / (0.4 * m * radius * radius);
  p->x0[i] = (float)x[0];
  p->y0[i] = (float)x[1];
  p->z0[i] = (float)x[2];
  p->id[i] = id;
  p->species[i] = (uint8_t)species;
  p->flags[i] = 0;
  if (fixed) sf_particle_set_fixed(p, i);
  sim->need_rebuild = 1;
  return SF_OK;
}

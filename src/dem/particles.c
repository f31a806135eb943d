/* Particle store: struct-of-arrays allocation and growth, adding particles.
 *
 * Every per-particle array is a separate 64-byte aligned block so that the hot loops stream
 * through exactly the fields they use (CoMD, LAMMPS). Arrays grow by 1.5x, keeping contents.
 * A later MPI slab decomposition adds ghost particles at the end of the same arrays and
 * migrates particles by global id; the kernels only ever see index ranges. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem_internal.h"

#define SF_P_DOUBLES 21
static void p_doubles(sf_particles *p, double **arr[SF_P_DOUBLES]) {
  double **a[SF_P_DOUBLES] = {&p->x,  &p->y,  &p->z,  &p->vx, &p->vy, &p->vz, &p->wx, &p->wy, &p->wz, &p->fx,  &p->fy,
                              &p->fz, &p->tx, &p->ty, &p->tz, &p->px, &p->py, &p->pz, &p->r,  &p->m,  &p->invm};
  memcpy(arr, a, sizeof a);
}

size_t sf_particles_bytes_per(void) {
  return SF_P_DOUBLES * sizeof(double) + 3 * sizeof(float) + sizeof(int64_t) + 2;
}

sf_status sf_sim_reserve(sf_sim *sim, size_t n) { return sf_particles_reserve_exact(&sim->p, n); }

sf_status sf_particles_reserve(sf_particles *p, size_t n) {
  if (n <= p->cap && p->x) return SF_OK;
  size_t cap = p->cap ? p->cap : 64;
  while (cap < n) cap += cap / 2;
  return sf_particles_reserve_exact(p, cap);
}

/* All arrays live in one block. Each array starts at its own offset modulo 4 KiB (a stagger
 * of 128 bytes per array): with ~25 arrays streamed together, page-aligned starts would map
 * element i of every array to the same L1 set and thrash it (4K aliasing). */
sf_status sf_particles_reserve_exact(sf_particles *p, size_t cap) {
  if (cap <= p->cap && p->x) return SF_OK;
  double **arr[SF_P_DOUBLES];
  p_doubles(p, arr);
  void **ptrs[SF_P_DOUBLES + 6];
  size_t esz[SF_P_DOUBLES + 6];
  int na = 0;
  for (int k = 0; k < SF_P_DOUBLES; k++) {
    ptrs[na] = (void **)arr[k];
    esz[na++] = sizeof(double);
  }
  void **others[6] = {(void **)&p->x0, (void **)&p->y0, (void **)&p->z0,
                      (void **)&p->id, (void **)&p->species, (void **)&p->flags};
  const size_t osz[6] = {sizeof(float), sizeof(float), sizeof(float), sizeof(int64_t), 1, 1};
  for (int k = 0; k < 6; k++) {
    ptrs[na] = others[k];
    esz[na++] = osz[k];
  }
  size_t offs[SF_P_DOUBLES + 6], total = 0;
  for (int k = 0; k < na; k++) {
    offs[k] = total + (size_t)(k % 32) * 128;
    const size_t bytes = offs[k] - total + cap * esz[k];
    total += (bytes + 4095) & ~(size_t)4095;
  }
  char *blk = NULL;
  if (posix_memalign((void **)&blk, 4096, total) != 0 || !blk)
    return SF_ERROR(SF_ENOMEM, "out of memory for %zu particles (%zu bytes)", cap, total);
  memset(blk, 0, total);
  for (int k = 0; k < na; k++) {
    void *dst = blk + offs[k];
    if (*ptrs[k] && p->n) memcpy(dst, *ptrs[k], p->n * esz[k]);
    *ptrs[k] = dst;
  }
  free(p->block);
  p->block = blk;
  p->cap = cap;
  return SF_OK;
}

void sf_particles_free(sf_particles *p) {
  free(p->block);
  memset(p, 0, sizeof *p);
}

void sf_particle_set_fixed(sf_particles *p, size_t i) {
  p->flags[i] |= SF_PFLAG_FIXED;
  p->invm[i] = 0.0;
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

sf_status sf_sim_insert_particle(sf_sim *sim, int species, const double x[3], const double v[3], double radius) {
  const int had = sim->need_rebuild;
  sf_status st = sf_sim_add_particle(sim, 0, species, x, v, NULL, radius, 0);
  if (sim->is_setup) sim->need_rebuild = had;
  return st;
}

void sf_particles_wrap(sf_particles *p, const double lo[3], const double hi[3], const int periodic[3]) {
  double *pos[3] = {p->x, p->y, p->z};
  const size_t n = p->n;
  for (int d = 0; d < 3; d++) {
    if (!periodic[d]) continue;
    double *q = pos[d];
    const double l = lo[d], h = hi[d], Ld = hi[d] - lo[d];
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
    for (size_t i = 0; i < n; i++) {
      double v = q[i];
      if (v < l || v >= h) {
        v -= Ld * floor((v - l) / Ld);
        if (v >= h) v = l;
        q[i] = v;
      }
    }
  }
}

/* Every array is gathered into the scratch, then copied back, in one parallel region (the
 * static schedule gives every thread the same range in both loops and for every array, so only
 * the gathers need a barrier after them). The force and torque accumulators are dead at a
 * build (zeroed by the drift before it, and by the set-up after the first one): they are
 * zeroed, not permuted. */
static void permute_arrays(sf_particles *p, const int32_t *restrict perm, size_t nnew, void *scratch) {
  double *restrict td = scratch;
  int64_t *restrict ti = scratch;
  uint8_t *restrict tb = scratch;
  double *arrs[] = {p->x,  p->y,  p->z,  p->vx, p->vy, p->vz, p->wx,  p->wy,
                    p->wz, p->px, p->py, p->pz, p->r,  p->m,  p->invm};
  double *zero[] = {p->fx, p->fy, p->fz, p->tx, p->ty, p->tz};
  const int na = (int)(sizeof arrs / sizeof arrs[0]);
#pragma omp parallel if (nnew >= SF_PAR_MIN)
  {
    for (int k = 0; k < na; k++) {
      double *restrict a = arrs[k];
#pragma omp for schedule(static)
      for (size_t i = 0; i < nnew; i++) td[i] = a[perm[i]];
#pragma omp for schedule(static) nowait
      for (size_t i = 0; i < nnew; i++) a[i] = td[i];
    }
#pragma omp for schedule(static)
    for (size_t i = 0; i < nnew; i++) ti[i] = p->id[perm[i]];
    /* (a barrier: the bytes below overlap other threads' ranges of ti) */
#pragma omp for schedule(static)
    for (size_t i = 0; i < nnew; i++) p->id[i] = ti[i];
    /* species and flags side by side in the scratch (8 bytes per particle) */
#pragma omp for schedule(static)
    for (size_t i = 0; i < nnew; i++) {
      tb[i] = p->species[perm[i]];
      tb[nnew + i] = p->flags[perm[i]];
    }
#pragma omp for schedule(static) nowait
    for (size_t i = 0; i < nnew; i++) {
      p->species[i] = tb[i];
      p->flags[i] = tb[nnew + i];
    }
    for (int k = 0; k < 6; k++) {
      double *restrict a = zero[k];
#pragma omp for schedule(static) nowait
      for (size_t i = 0; i < nnew; i++) a[i] = 0.0;
    }
  }
}

/* scratch: NULL, or 8 bytes per particle lent by the neighbour state (sf_nbr_order); else
 * the permutation's own lives only for this call (keeps the rebuild's peak memory down) */
sf_status sf_particles_permute(sf_particles *p, const int32_t *perm, size_t nnew, void *scratch) {
  void *own = NULL;
  if (!scratch) {
    scratch = own = sf_calloc(nnew > 0 ? nnew : 1, 8);
    if (!own) return SF_ERROR(SF_ENOMEM, "out of memory (sort scratch)");
  }
  if (nnew > 0) permute_arrays(p, perm, nnew, scratch);
  sf_free(own);
  p->n = nnew;
  return SF_OK;
}

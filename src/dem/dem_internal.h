/* Internal interfaces shared by the files of src/dem (not installed). */
#ifndef SEGFLUX_DEM_INTERNAL_H
#define SEGFLUX_DEM_INTERNAL_H

#include <string.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* A spin-wait hint (the force loop's slab waits): x86's pause, which also leaves the core's
 * resources to its other hardware thread; nothing on other CPUs. */
#if defined(__x86_64__) || defined(__i386__)
static inline void sf_cpu_relax(void) {
  __builtin_ia32_pause();
}
#else
static inline void sf_cpu_relax(void) {}
#endif

sf_status sf_particles_reserve(sf_particles *p, size_t n);
sf_status sf_particles_reserve_exact(sf_particles *p, size_t cap);
void sf_particles_free(sf_particles *p);
size_t sf_particles_bytes_per(void);
/* Wrap positions on periodic axes into [lo, hi). */
void sf_particles_wrap(sf_particles *p, const double lo[3], const double hi[3], const int periodic[3]);
/* Reorder the particles by perm (new -> old, nnew kept; the others are dropped); force and
 * torque accumulators are zeroed. */
sf_status sf_particles_permute(sf_particles *p, const int32_t *perm, size_t nnew, void *scratch);

/* forces.c: zeroed accumulators in, particle-particle and particle-wall forces out (fails
 * only when the mixed-precision operand rows cannot be allocated);
 * sf_forces_setup packs the resolved pair parameters (sim->pairp) into sim->pairtab. */
void sf_forces_setup(sf_sim *sim);
sf_status sf_forces_compute(sf_sim *sim);
/* frees what sf_forces_compute allocated (the mixed-precision operand rows, the slab stamps) */
void sf_forces_release(sf_sim *sim);
/* 4 doubles and 4 floats as GNU C vectors: the conversion below is one instruction where the
 * target has one (vcvtpd2ps) and rounds as a cast does everywhere */
typedef double sf_v4d __attribute__((vector_size(32), aligned(8)));
typedef float sf_v4f __attribute__((vector_size(16), aligned(4)));

/* One particle's operand rows of the mixed-precision law (sf_kin32), each value rounded once;
 * written by the drift (integrate.c) and after a rebuild by sf_forces_compute. */
static inline void sf_kin32_row(float *restrict a, float *restrict b, double vx, double vy, double vz, double px,
                                double py, double pz, double wx, double wy, double wz, double r, double invm) {
  const sf_v4d d0 = {vx, vy, vz, vx + px}, d1 = {vy + py, vz + pz, r, invm}, d2 = {r * wx, r * wy, r * wz, 0.0};
  const sf_v4f f0 = __builtin_convertvector(d0, sf_v4f), f1 = __builtin_convertvector(d1, sf_v4f);
  const sf_v4f f2 = __builtin_convertvector(d2, sf_v4f);
  memcpy(a, &f0, sizeof f0);
  memcpy(a + 4, &f1, sizeof f1);
  memcpy(b, &f2, sizeof f2);
}

/* forces.c: room for the mixed-precision operand rows of every particle (sf_sim_run calls it
 * before the drift writes them). */
sf_status sf_forces_reserve(sf_sim *sim);

/* integrate.c: velocity Verlet pieces: a half-kick (two when the previous step's closing
 * half-kick is fused in) plus the drift, and a closing half-kick. */
void sf_integrate_kick_drift(sf_sim *sim, int two_halves);
/* The kick-drift (both halves) of particles [i0, i1) only, for the fused force pass: the
 * largest excess into *emax, those beyond their half-skins added to *nover and, the first
 * SF_RELIST_MAX of them, to sim->over_idx through the shared counter *nidx. */
void sf_integrate_kick_drift_part(sf_sim *sim, size_t i0, size_t i1, double *emax, int64_t *nover, int64_t *nidx);
void sf_integrate_kick(sf_sim *sim);

#endif

/* segflux DEM: particles (struct of arrays), species, walls, contact parameters and the
 * simulation driver (velocity Verlet with a linear spring-dashpot and Coulomb friction).
 *
 * Units are SI throughout: metres, seconds, kilograms, newtons, radians.
 * See docs/architecture.md for the flow of a step. */
#ifndef SEGFLUX_DEM_H
#define SEGFLUX_DEM_H

#include <stdint.h>

#include "segflux/core.h"

#define SF_MAX_SPECIES 8
#define SF_MAX_WALLS 32
#define SF_NAME_LEN 32
/* Below this many particles the loops run on one thread: fork/join and barriers would cost
 * more than they save. Results do not depend on it (the force loop is bitwise
 * thread-count independent). */
#define SF_PAR_MIN 4096

/* Particle flags. */
#define SF_PFLAG_FIXED 1u /* not integrated (frozen or stuck to a sticking wall) */
/* internal, only during a fused force pass (src/dem/forces.c): the particle has forces still to
 * come from the extra pairs of the re-listed particles; kicked and drifted after them */
#define SF_PFLAG_DEFER 2u

/* Particle store, struct of arrays. Arrays are 64-byte aligned and hold cap elements.
 * Index order changes at every neighbour rebuild (particles are sorted by cell); use id to
 * follow a particle. Positions on periodic axes are wrapped into [lo, hi) at rebuilds only,
 * so between rebuilds they may lie up to their half-skin outside the box. */
typedef struct sf_particles {
  size_t n, cap;
  double *x, *y, *z;    /* position, m */
  double *vx, *vy, *vz; /* velocity, m/s */
  double *wx, *wy, *wz; /* angular velocity, rad/s */
  double *fx, *fy, *fz; /* force accumulator, N */
  double *tx, *ty, *tz; /* torque accumulator, N m */
  double *px, *py, *pz; /* velocity predictor increment dt/2 * a(t) for the normal damping, m/s */
  double *r;            /* radius, m */
  double *m;            /* mass, kg */
  double *invm;         /* 1/m, 0 for fixed particles, 1/kg; 1/I = sf_inv_inertia(invm, r) */
  float *x0, *y0, *z0;  /* position at the last neighbour build */
  int64_t *id;          /* global id, unique, > 0 */
  uint8_t *species;     /* species index */
  uint8_t *flags;       /* SF_PFLAG_* */
  void *block;          /* the single allocation holding every array above */
} sf_particles;

/* 1/I of a solid sphere, I = (2/5) m r^2, from 1/m and r (0 for a fixed particle): computed
 * where it is needed rather than stored (8 bytes per particle less). */
static inline double sf_inv_inertia(double invm, double r) {
  return 2.5 * invm / (r * r);
}

typedef struct sf_species {
  char name[SF_NAME_LEN];
  double density;  /* kg/m^3 */
  double diameter; /* nominal (mean) diameter, m */
  double spread;   /* diameters uniform in [(1-spread) d, (1+spread) d] when generated */
} sf_species;

/* Contact law parameters for one pair of materials (models.md section 1). */
typedef struct sf_contact_spec {
  double tc;       /* binary collision time, s */
  double e;        /* normal restitution coefficient, (0, 1] */
  double mu;       /* Coulomb friction coefficient, >= 0 */
  double kt_ratio; /* tangential stiffness / normal stiffness (default 2/7) */
  double gt_ratio; /* tangential damping / normal damping (default 0) */
} sf_contact_spec;

/* Resolved per-pair parameters used by the kernels: k_n = m_eff * kfac, gamma_n = m_eff *
 * gfac, k_t = kt * k_n, gamma_t = gt * gamma_n. */
typedef struct sf_pairp {
  double kfac; /* (pi^2 + ln^2 e) / tc^2, 1/s^2 */
  double gfac; /* -2 ln e / tc, 1/s */
  double kt;   /* kt_ratio */
  double gt;   /* gt_ratio */
  double mu;
  double ikt;  /* 1 / (kt kfac): 1/k_t = (1/m_eff) ikt */
} sf_pairp;

/* The same per-pair parameters as flat tables (index a * SF_MAX_SPECIES + b), so the force
 * kernels' batch loop can gather them like the particle data; packed once at setup. */
typedef struct sf_pairtab {
  double kfac[SF_MAX_SPECIES * SF_MAX_SPECIES], gfac[SF_MAX_SPECIES * SF_MAX_SPECIES];
  double kt[SF_MAX_SPECIES * SF_MAX_SPECIES], gt[SF_MAX_SPECIES * SF_MAX_SPECIES];
  double mu[SF_MAX_SPECIES * SF_MAX_SPECIES], ikt[SF_MAX_SPECIES * SF_MAX_SPECIES];
  /* the same in single precision, for the mixed-precision contact law */
  float kfac_f[SF_MAX_SPECIES * SF_MAX_SPECIES], gfac_f[SF_MAX_SPECIES * SF_MAX_SPECIES];
  float kt_f[SF_MAX_SPECIES * SF_MAX_SPECIES], gt_f[SF_MAX_SPECIES * SF_MAX_SPECIES];
  float mu_f[SF_MAX_SPECIES * SF_MAX_SPECIES], ikt_f[SF_MAX_SPECIES * SF_MAX_SPECIES];
  int uniform; /* every pair of the species present has the parameters of entry 0 */
} sf_pairtab;

/* Arithmetic of the particle-particle contact law (docs/precision.md). */
typedef enum sf_precision {
  SF_PRECISION_DOUBLE = 0, /* everything in double precision (the default) */
  SF_PRECISION_MIXED = 1   /* pair geometry found in double; the law in single precision over
                              single-precision copies of the kinematics; sums, positions,
                              velocities and springs stored in double */
} sf_precision;

/* The single-precision copies of the per-particle kinematics that the mixed-precision law
 * reads, refilled from the double arrays before every force pass: one 32-byte row
 * (v_x, v_y, v_z, v_x + p_x, v_y + p_y, v_z + p_z, r, 1/m) and one 16-byte row
 * (r w_x, r w_y, r w_z, 0) per particle, so that a vector load brings a particle's operands. */
typedef struct sf_kin32 {
  float *a; /* 8 per particle, 32-byte aligned */
  float *b; /* 4 per particle, 16-byte aligned */
  size_t cap;
  int fresh; /* written by the drift since the last rebuild; else the force pass refills them */
} sf_kin32;

/* A plane wall. Particles on the side the normal points to are pushed out; a bounded wall
 * acts only where the contact point lies inside the rectangle |s.u| <= hu, |s.v| <= hv with
 * s the offset from point and v = n x u. A sticking wall fixes every particle that touches it. */
typedef struct sf_wall {
  char name[SF_NAME_LEN];
  double p[3];  /* a point on the plane (rectangle centre when bounded), m */
  double n[3];  /* unit normal into the domain */
  int bounded;  /* 0: infinite plane, 1: rectangle */
  double u[3];  /* unit in-plane axis (bounded walls) */
  double v[3];  /* n x u (derived at setup) */
  double hu, hv; /* half extents, m */
  int sticking;
  sf_contact_spec contact; /* particle-wall law (m_eff = m_i) */
  double force[3];         /* total force on the wall from particles in the last step, N */
} sf_wall;

typedef struct sf_nbr sf_nbr;
typedef struct sf_sim sf_sim;

/* Pre-step hook: called by sf_sim_run before each step's kick with the time at the end of the
 * step, e.g. an inserter that adds particles with sf_sim_insert_particle (a scenario's inflow).
 * The simulation owns ctx: free_ctx(ctx) runs in sf_sim_destroy. */
typedef sf_status (*sf_sim_prestep_fn)(sf_sim *sim, void *ctx, double t_next);
typedef struct sf_sim_hook {
  sf_sim_prestep_fn fn;
  void *ctx;
  void (*free_ctx)(void *ctx);
} sf_sim_hook;

/* Look-ahead hook (sf_sim_set_lookahead), which lets sf_sim_run fuse the next step's kick-drift
 * into a force pass although a pre-step hook is installed: ready(sim, ctx) says whether the
 * next step's pre-step hook (at sim->step + 1) only needs what plan prepares; plan(sim, ctx,
 * t_next) then runs at the start of the force pass, before any particle moves, by one thread
 * while the others compute forces: it may read the particles' positions and radii and the
 * neighbour lists, and must change neither (the heap feed's placement tries, src/heap/feed.c);
 * the next pre-step hook applies what it prepared. */
typedef struct sf_sim_lookahead {
  int (*ready)(const sf_sim *sim, void *ctx);
  sf_sim_prestep_fn plan;
  void *ctx; /* not owned (the pre-step hook's, typically) */
} sf_sim_lookahead;

/* Per-phase timers (seconds, cumulative). */
typedef struct sf_timers {
  double force, integrate, rebuild, other;
} sf_timers;

/* What triggered the neighbour rebuilds of sf_sim_run (counted since the sim was created, not
 * checkpointed, like the timers): a particle beyond its half-skin, with at most
 * SF_REBUILD_FEW particles beyond theirs at that step or more; a particle added since the last
 * build coming close to another or a wall (sf_nbr_added_touch); a rebuild requested
 * (need_rebuild: sf_sim_add_particle, a heap's deposit freeze). */
#define SF_REBUILD_FEW 8
typedef struct sf_rebuild_causes {
  int64_t few, many, added, requested;
  int64_t relists, relisted; /* steps that re-listed particles in place instead, and how many */
} sf_rebuild_causes;

/* In-place re-listing ([run] relist, src/nbr/nbr_relist.c): a step whose drift left at most
 * sim->relist (<= SF_RELIST_MAX) particles beyond their half-skins re-lists those instead of
 * rebuilding. */
#define SF_RELIST_MAX 64
#define SF_RELIST_DEFAULT 32

struct sf_sim {
  sf_particles p;
  int nspecies;
  sf_species species[SF_MAX_SPECIES];
  sf_contact_spec contact; /* default particle-particle law */
  int has_pair_contact[SF_MAX_SPECIES][SF_MAX_SPECIES];
  sf_contact_spec pair_contact[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* overrides, symmetric */
  sf_pairp pairp[SF_MAX_SPECIES][SF_MAX_SPECIES];              /* resolved at setup */
  sf_pairtab pairtab;                                          /* pairp packed for the kernels */
  int nwalls;
  sf_wall walls[SF_MAX_WALLS];
  sf_pairp wallp[SF_MAX_WALLS];
  double lo[3], hi[3]; /* domain box, m */
  int periodic[3];
  double g[3];         /* gravity, m/s^2 */
  double dt;           /* time step, s (0: tc/40 chosen at setup) */
  double skin;         /* neighbour skin, m (0: 0.2 x smallest diameter) */
  double fast_skin;    /* adaptive skin: largest per-particle skin / skin (0 or 1: off) */
  double fast_steps;   /* a particle is fast when it would cross skin/2 in fewer steps (0: 40) */
  double max_initial_overlap; /* refuse initial overlaps above this fraction of the smaller diameter */
  sf_precision precision;     /* of the particle-particle contact law */
  int fuse;                   /* 1 (default): a step's kick-drift fused into the force pass before it */
  int fuse_now;               /* set by sf_sim_run for the force pass that does so */
  int64_t fused_steps;        /* steps whose kick-drift a force pass did (not checkpointed) */
  sf_kin32 kin32;             /* its operands (SF_PRECISION_MIXED only) */
  /* per slab, one cache line each (SF_SLAB_DONE, SF_SLAB_KICK in src/dem/forces_internal.h):
   * the force pass that last finished it, and that last kicked and drifted its particles */
  int32_t *slab_done;
  int slab_done_cap;
  int32_t *slab_order; /* the slabs each thread takes, thread after thread (forces.c) */
  int *thr_slab;       /* thread t takes slab_order[thr_slab[t] .. thr_slab[t + 1]) */
  int *thr_cut;        /* which are the slabs [thr_cut[t], thr_cut[t + 1]) (src/dem/slabs.c) */
  int thr_diagonal;    /* 1: in the diagonal order; 0: phase by phase */
  size_t *thr_part;    /* its slabs' particles [thr_part[t], thr_part[t + 1]) (the kick-drift's) */
  double *thr_busy;    /* each thread's seconds in the last force pass */
  double *thr_rate;    /* and its smoothed seconds per unit of slab work (0: unmeasured) */
  double *thr_work;    /* the work of its slabs in the split */
  double *thr_did;     /* the work of the slabs it computed in the last pass (some taken over) */
  int *thr_head;       /* where it is in its slab order during a pass (16 ints per thread) */
  double plan_time;    /* thread 0's seconds in the look-ahead's plan, last pass and smoothed */
  double plan_mean;
  int64_t thr_build;   /* the rebuild count at the split */
  int thr_n;           /* threads of that split (0: none yet) */
  int thr_cap;
  int32_t force_pass; /* force passes so far (wraps) */
  double time;
  int64_t step;
  int64_t next_id;     /* id given to the next added particle without one */
  int64_t nlost;       /* particles removed because they left a non-periodic side of the box */
  int64_t nlost_species[SF_MAX_SPECIES];
  int64_t nrebuild;
  int64_t contacts;    /* touching particle-particle pairs at the last force evaluation */
  int64_t wall_contacts;
  int is_setup;
  int half_pending;    /* velocities lag by half a kick (fused kick-drift in progress) */
  int need_rebuild;
  sf_nbr *nbr;
  sf_sim_hook prestep; /* optional (sf_sim_set_prestep) */
  sf_sim_lookahead lookahead; /* optional (sf_sim_set_lookahead) */
  sf_status lookahead_st;     /* what its plan returned in the last force pass */
  sf_timers timers;
  sf_rebuild_causes causes;
  int64_t nover; /* particles beyond their half-skin after the last drift */
  int relist;    /* re-list up to this many such particles in place (0: always rebuild); -1: default */
  int32_t over_idx[SF_RELIST_MAX]; /* the first of them the drift found (any order) */
};

sf_status sf_sim_create(sf_sim **out);
void sf_sim_destroy(sf_sim **sim);

/* Fix particle i where it is (the sticking base, the heap's deposit freeze): flag
 * SF_PFLAG_FIXED, infinite mass and inertia, zero velocity, spin and predictor. The caller
 * asks for a list rebuild (sim->need_rebuild) so that its pairs with fixed particles go. */
void sf_particle_set_fixed(sf_particles *p, size_t i);

/* Install the pre-step hook (replacing and freeing any earlier one). */
void sf_sim_set_prestep(sf_sim *sim, sf_sim_prestep_fn fn, void *ctx, void (*free_ctx)(void *ctx));
/* Install the look-ahead hook (sf_sim_lookahead); without one, a step after which a pre-step
 * hook runs is not fused. */
void sf_sim_set_lookahead(sf_sim *sim, int (*ready)(const sf_sim *sim, void *ctx), sf_sim_prestep_fn plan, void *ctx);
/* Add a species; returns its index in *idx. */
sf_status sf_sim_add_species(sf_sim *sim, const sf_species *sp, int *idx);
/* Override the contact law for one species pair (symmetric). */
sf_status sf_sim_set_pair_contact(sf_sim *sim, int a, int b, const sf_contact_spec *c);
/* Add a wall (normal normalised here; v derived at setup). */
sf_status sf_sim_add_wall(sf_sim *sim, const sf_wall *w, int *idx);
/* Add a particle. id <= 0 assigns the next free id. Allowed before and after setup; after
 * setup the particle enters the neighbour lists at the next step. */
sf_status sf_sim_add_particle(sf_sim *sim, int64_t id, int species, const double x[3],
                              const double v[3], const double w[3], double radius, int fixed);
/* Insert a particle during a run without forcing a neighbour rebuild: it joins the lists at
 * the next rebuild, and until then every step checks whether it touches anything and rebuilds
 * first if it does (sf_nbr_added_touch). The caller should leave a small gap (sf_nbr_is_free)
 * so that such forced rebuilds stay rare. */
sf_status sf_sim_insert_particle(sf_sim *sim, int species, const double x[3], const double v[3], double radius);
/* Reserve room for n particles in all (so a known count is allocated exactly once). */
sf_status sf_sim_reserve(sf_sim *sim, size_t n);
/* Validate everything, resolve contact parameters, choose dt and skin, check initial
 * overlaps, build neighbour lists and compute the initial forces. */
sf_status sf_sim_setup(sf_sim *sim);
/* The validation and parameter resolution part of sf_sim_setup (no neighbour build, no
 * forces): used when the state comes from a checkpoint. */
sf_status sf_sim_setup_params(sf_sim *sim);
/* Advance nsteps steps (velocities are synchronised on return). */
sf_status sf_sim_run(sf_sim *sim, int64_t nsteps);
/* Rebuild the neighbour lists now (wrap periodic positions, sort by cell, drop particles
 * that left the box, list pairs and wall candidates); sf_sim_run calls it when needed. */
sf_status sf_sim_rebuild(sf_sim *sim);
/* Check finiteness and overlaps (beyond max_overlap x smaller diameter). */
sf_status sf_sim_health(sf_sim *sim, double max_overlap);

/* Check that the clock is finite and that at most max_lost (a fraction; < 0: no limit) of
 * all particles ever present have left the box (SF_EPHYSICS otherwise). */
sf_status sf_sim_health_run(const sf_sim *sim, double max_lost);

/* Diagnostics. */
void sf_sim_energy(const sf_sim *sim, double *ke_trans, double *ke_rot);
double sf_sim_potential_gravity(const sf_sim *sim);  /* sum m (-g.x), J */
double sf_sim_elastic_energy(const sf_sim *sim);     /* sum 1/2 k_n delta^2 over contacts, J */
size_t sf_sim_bytes(const sf_sim *sim);              /* bytes allocated for particles and lists */
/* Find a particle index by id (linear search), -1 if absent. */
long sf_sim_find(const sf_sim *sim, int64_t id);
/* The ranges of a contact law, checked here and nowhere else: NULL when c is valid, else the
 * name of the first invalid field (tc, e, mu, kt_ratio, gt_ratio) with *expected set to its
 * range in words ("a number in (0, 1]"). */
const char *sf_contact_invalid(const sf_contact_spec *c, const char **expected);
/* The smallest collision time over every species pair and wall, s. */
double sf_sim_tc_min(const sf_sim *sim);
/* Refuse dt > tc/10 of the smallest collision time (the one place this limit lives). */
sf_status sf_sim_check_dt(const sf_sim *sim, double dt);
/* Resolve (tc, e, mu, ...) into kernel parameters. */
sf_status sf_contact_resolve(const sf_contact_spec *c, sf_pairp *out);

#endif

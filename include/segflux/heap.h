/* segflux bounded heap (the paper's Fig. 1), src/heap: geometry, feed at a 2D flow rate q with
 * inlet concentration c_inlet by volume, free-surface tracking with steady-state detection,
 * its [heap] configuration section, its run logic (sampling, steady state, end of the run)
 * and its checkpoint section. The DEM core knows nothing of it: the feed runs as the
 * simulation's pre-step hook (sf_sim_set_prestep). Units SI; see docs/heap.md. */
#ifndef SEGFLUX_HEAP_H
#define SEGFLUX_HEAP_H

#include <stdint.h>
#include <stdio.h>

#include "segflux/checkpoint.h"
#include "segflux/dem.h"
#include "segflux/ini.h"

#include <gsl/gsl_rng.h>

/* Feed: particles created above the heap's left end without overlaps, so that the fed volume
 * tracks q T t within one particle and the fed volume of species[0] tracks c_inlet times the
 * fed volume within one particle of the largest species. */
#define SF_FEED_MAXBINS 256
typedef struct sf_feed {
  double q;        /* 2D volume flow rate q = mdot / (rho T), m^2/s */
  double T;        /* spanwise gap, m */
  double c_inlet;  /* volume fraction of species[0] in the feed */
  double x0, x1;   /* feed zone along x, m */
  double y0, y1;   /* spanwise extent of the zone, m */
  double drop;     /* height of the zone's bottom above the surface below it, m */
  double band;     /* vertical thickness of the insertion zone, m */
  double vin;      /* downward inlet speed, m/s */
  double t0;       /* time the feed started, s */
  int species[2];  /* species[0] is the one c_inlet refers to */
  double z_surface; /* surface height under the feed where no profile is known, m */
  /* surface height under the zone, in bins [zs_x0 + k zs_dx, ...) (from the surface tracker):
   * each particle starts `drop` above the surface right below it */
  int zs_n;
  double zs_x0, zs_dx;
  double zs[SF_FEED_MAXBINS];
  /* bookkeeping (checkpointed) */
  double vol_fed, vol_sp[2];
  int64_t n_fed, n_sp[2], blocked;
  int next_sp;       /* 0 or 1: index into species[] of the next particle */
  double next_d;     /* its diameter */
  gsl_rng *rng;
  struct sf_nbr_region *region; /* the zone's free-space queries of one step (scratch) */
  /* the next step's placements, prepared during the force pass (sf_feed_plan): the feed's
   * state after them (rng in prng) and the particles to insert, valid for plan_t only */
  struct sf_feed_plan *plan;
} sf_feed;

sf_status sf_feed_create(sf_feed **out, uint64_t seed);
void sf_feed_destroy(sf_feed **f);
/* Insert every particle due by time t_next (the heap's pre-step hook runs it before each step). */
sf_status sf_feed_step(sf_sim *sim, sf_feed *f, double t_next);
/* The placements sf_feed_step(sim, f, t_next) would make, prepared without changing the
 * particles or the feed (the DEM's look-ahead hook runs it during the force pass of the step
 * before); the sf_feed_step with that t_next then inserts them and takes the feed's state after
 * them: the same particles and the same state as without the plan. */
sf_status sf_feed_plan(const sf_sim *sim, sf_feed *f, double t_next);
/* Requested fed volume at time t. */
double sf_feed_target(const sf_feed *f, double t);

/* Free-surface tracker: height h(x) in bins along x, sampled in time, with the rise velocity
 * v_r(x) from a linear fit of h over a sliding window. */
#define SF_SURF_MAXBINS 4096
#define SF_SURF_WINDOW 64
typedef struct sf_surface {
  int nbins;
  double x0, dx;          /* bins [x0 + k dx, x0 + (k+1) dx) */
  double dz;              /* vertical slice thickness for the solid-fraction profile, m */
  double phi_min;         /* solid fraction that counts as heap (default 0.3) */
  double vmax;            /* only particles slower than this count, m/s (the feed speed; inf: all) */
  double y0, y1;          /* spanwise extent (the gap), m */
  int kmin, kmax;         /* bins used for v_r statistics (outside the feed zone and end wall) */
  /* history ring (checkpointed) */
  int nsamp, head;
  double t[SF_SURF_WINDOW];
  double h[SF_SURF_WINDOW][SF_SURF_MAXBINS];
  /* latest results */
  double vr[SF_SURF_MAXBINS];
  double vr_mean, vr_cv;   /* mean and coefficient of variation over bins kmin..kmax */
  double vr_prev_mean;     /* mean half a window earlier, for the time criterion */
  double vr_means[SF_SURF_WINDOW]; /* history of the mean, by sample */
  double alpha;            /* fitted angle of repose, rad */
  int steady;              /* steady state declared */
  double t_steady;         /* when, s */
  int nsteady_ok;          /* consecutive windows meeting the criteria */
  double tol_x, tol_t;     /* tolerances: CV of v_r along x, relative change in time */
  int window;              /* samples in the fit window */
} sf_surface;

sf_status sf_surface_create(sf_surface **out, double x0, double x1, double dx, double dz, double y0, double y1);
void sf_surface_destroy(sf_surface **s);
/* Sample h(x) from the particles at the simulation's time and update v_r and steadiness. */
sf_status sf_surface_sample(sf_surface *s, const sf_sim *sim);
/* Latest height in the bin containing x (NAN when none). */
double sf_surface_height(const sf_surface *s, double x);

/* The [heap] section (docs/heap.md): every default, with its unit and reason, is in the one
 * table of src/heap/heap_config.c. Lengths in m, angles in rad, rates in m^2/s. */
typedef struct sf_heap_config {
  int density_mode;       /* 0: size bidisperse (small, large), 1: density (heavy, light) */
  double d_s, d_l, rho;   /* size mode: diameters, m; density, kg/m^3 */
  double d, rho_l, rho_h; /* density mode: diameter, m; densities, kg/m^3 */
  double spread;          /* relative half-width of the diameter distribution */
  double d_ref;           /* d_l (size) or d (density): the unit `dl` */
  double W, T, H;         /* box length, gap, height, m */
  double slope;           /* base slope, rad */
  double q, c_inlet;      /* 2D volume flow rate, m^2/s; inlet volume concentration of species 1 */
  double feed_x, feed_width, drop, band, feed_velocity; /* feed zone, m; inlet speed, m/s */
  double t_end;                                         /* s, < 0: none */
  double t_after_steady;                                /* s after steady state, < 0: none */
  double surface_interval;                              /* s */
  double surface_bin;                                   /* m */
  double steady_tol_x, steady_tol_t;
  double freeze_depth;  /* m below the surface from which slow particles are fixed; 0: off */
  double freeze_speed;  /* m/s: only particles slower than this are fixed */
  uint64_t seed;        /* feed random seed */
  double skin;          /* default neighbour skin for a heap, m ([run] skin overrides) */
  double fast_skin;     /* default adaptive skin factor for a heap ([run] fast_skin overrides) */
  double dump_interval; /* default dump interval, s ([output] dump_every/dump_interval override) */
} sf_heap_config;

/* The schema of [heap]: every key with its unit, documented default, range and reason. */
const sf_ini_key *sf_heap_schema(void);
/* Read [heap] from an open configuration into hc (defaults for what is absent). */
sf_status sf_heap_config_read(const sf_ini *ini, sf_heap_config *hc);

/* A heap attached to a simulation: its configuration, feed and surface tracker, and the run
 * logic's state. */
typedef struct sf_heap {
  sf_heap_config cfg;
  sf_feed *feed;
  sf_surface *surf;
  int64_t surf_every; /* steps between surface samples (set by sf_heap_setup) */
  int64_t end_steady; /* the step t_after_steady after the steady state (INT64_MAX until then);
                         checkpointed, so that a run resumed after its steady state ends there */
  int64_t frozen;     /* particles fixed by the deposit freeze (src/heap/freeze.c) so far */
} sf_heap;

/* Build the heap into a created simulation: its two species, box, five walls and feed. The
 * simulation owns the heap (its pre-step hook; destroyed with it); *out borrows it. */
sf_status sf_heap_create(sf_heap **out, const sf_heap_config *hc, sf_sim *sim);
/* After the simulation's set-up (dt known): the surface sampling interval. */
sf_status sf_heap_setup(sf_heap *h, const sf_sim *sim);
void sf_heap_destroy(sf_heap **h);
/* The run's last step: the t_end step when no step count is given (steps < 0), else end;
 * no later than t_after_steady after the steady state once it was reached (also when that
 * happened before a resume). */
int64_t sf_heap_end_step(const sf_heap *h, const sf_sim *sim, int64_t steps, int64_t end);
/* At a multiple of surf_every: sample the surface, hand its height under the feed zone to the
 * feed, and on the transition to steady state set *became_steady and lower *end to
 * t_after_steady later. */
sf_status sf_heap_sample(sf_heap *h, const sf_sim *sim, int64_t *end, int *became_steady);
int sf_heap_is_steady(const sf_heap *h);
/* The deposit freeze (opt-in, [heap] freeze_depth; src/heap/freeze.c): at a multiple of
 * surf_every after the first surface sample, fix every free particle whose top lies more than
 * freeze_depth below the sampled surface at its x and whose speed is below freeze_speed; asks
 * for a list rebuild when any was fixed. */
sf_status sf_heap_freeze(sf_heap *h, sf_sim *sim);
/* Fed and requested volumes (m^3) for the thermo log. */
void sf_heap_volumes(const sf_heap *h, double t, double *fed, double *fed0, double *requested);
/* run.json members ("feed", "heap", "surface"), each preceded by ",\n". */
void sf_heap_write_json(const sf_heap *h, const sf_sim *sim, FILE *f);
/* The summary lines of `segflux run` and the progress line's suffix. */
void sf_heap_print_summary(const sf_heap *h, const sf_sim *sim, FILE *f);
void sf_heap_progress(const sf_heap *h, const sf_sim *sim, char *buf, size_t n);
void sf_heap_print_steady(const sf_heap *h, const sf_sim *sim, FILE *f);

/* Checkpoint section (feed bookkeeping and random state, surface history), written field by
 * field with its own version. */
sf_status sf_heap_checkpoint_write(sf_ckw *w, const void *heap);
sf_status sf_heap_checkpoint_read(sf_ckr *r, void *heap);

#endif

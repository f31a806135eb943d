/* segflux bounded heap (the paper's Fig. 1): geometry, feed at a 2D flow rate q with inlet
 * concentration c_inlet by volume, and free-surface tracking with steady-state detection.
 * Units SI; see docs/heap.md. */
#ifndef SEGFLUX_HEAP_H
#define SEGFLUX_HEAP_H

#include <stdint.h>

#include "segflux/dem.h"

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
} sf_feed;

sf_status sf_feed_create(sf_feed **out, uint64_t seed);
void sf_feed_destroy(sf_feed **f);
/* Insert every particle due by time t_next (called by sf_sim_run before each step). */
sf_status sf_feed_step(sf_sim *sim, sf_feed *f, double t_next);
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

#endif

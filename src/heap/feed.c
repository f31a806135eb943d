/* Feed of the bounded heap: particles appear above the heap's left end at the 2D volume flow
 * rate q and inlet volume concentration c_inlet.
 *
 * Algorithm. The requested volume at time t is V(t) = q T (t - t0). The next particle (its
 * species and diameter) is drawn in advance; it is inserted as soon as V_fed + V_next/2 <=
 * V(t + dt), so |V_fed - V(t)| stays within one particle volume at every step, independently
 * of dt. The species is chosen greedily by volume deficit: species[0] when c_inlet V_fed -
 * V_fed,0 > 0 after counting the new particle's half, else species[1]; the cumulative fed
 * concentration is then within one large-particle volume of c_inlet at every moment.
 * Diameters are uniform in [(1 - spread) d, (1 + spread) d] (GSL mt19937).
 *
 * Placement: random points in the feed zone (x0..x1 along x, the full gap along y, a band of
 * height `band` starting `drop` above the heap surface right below the point, as last measured
 * by the surface tracker), accepted only when no
 * particle and no wall lies within a quarter of the neighbour skin of the new sphere
 * (sf_nbr_is_free). The particle joins the lists at the next rebuild without forcing one;
 * until then the DEM checks every step whether it touches anything, and rebuilds first if it
 * does (sf_nbr_added_touch), so no contact is missed. The small clearance only makes such a
 * forced rebuild rare; LIGGGHTS' insert/rate/region asks for no overlap alone. A blocked attempt is
 * retried elsewhere (up to SF_FEED_TRIES tries per step); what could not be placed is placed on the
 * following steps and counted in `blocked`. Beyond the first SF_FEED_DIRECT tries of a step,
 * the tries ask a snapshot of the particles around the zone (sf_nbr_region,
 * src/nbr/nbr_region.c), which gives the answers of sf_nbr_is_free at a fraction of the cost
 * (the particles placed by the earlier tries are in it). */
#include <math.h>
#include <stdlib.h>

#include <gsl/gsl_rng.h>

#include "heap_internal.h"
#include "segflux/heap.h"
#include "segflux/nbr.h"

/* Placement attempts per step. A dense stream over a narrow feed zone (bench/heap.ini: 3 d_l)
 * blocks most random points; with 64 per step the feed there fell 6 % behind q. */
#define SF_FEED_TRIES 512
/* Tries of a step asked of the neighbour grids directly; the later ones ask a snapshot of the
 * zone (sf_nbr_region), which costs about as much as a dozen direct tries to take. The
 * paper's wide feed zone needs ~4 tries per step, bench/heap.ini's narrow one ~220. */
#define SF_FEED_DIRECT 16

sf_status sf_feed_create(sf_feed **out, uint64_t seed) {
  sf_feed *f = calloc(1, sizeof *f);
  if (!f) return SF_ERROR(SF_ENOMEM, "out of memory");
  f->rng = gsl_rng_alloc(gsl_rng_mt19937);
  if (!f->rng) {
    free(f);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  gsl_rng_set(f->rng, (unsigned long)seed);
  sf_status st = sf_nbr_region_create(&f->region);
  if (st != SF_OK) {
    gsl_rng_free(f->rng);
    free(f);
    return st;
  }
  f->next_sp = -1;
  *out = f;
  return SF_OK;
}

static void plan_free(struct sf_feed_plan *pl);

void sf_feed_destroy(sf_feed **pf) {
  if (!pf || !*pf) return;
  plan_free((*pf)->plan);
  gsl_rng_free((*pf)->rng);
  sf_nbr_region_destroy(&(*pf)->region);
  free(*pf);
  *pf = NULL;
}

double sf_feed_target(const sf_feed *f, double t) {
  return t > f->t0 ? f->q * f->T * (t - f->t0) : 0.0;
}

static double sphere_volume(double d) {
  return M_PI / 6.0 * d * d * d;
}

/* Draw the next particle: species by volume deficit, diameter from the species' spread. */
static void draw_next(const sf_sim *sim, sf_feed *f) {
  const sf_species *s0 = &sim->species[f->species[0]];
  const double v0 = sphere_volume(s0->diameter);
  /* deficit of species[0] if the next one were of the other species */
  const double deficit = f->c_inlet * (f->vol_fed + 0.5 * v0) - f->vol_sp[0];
  f->next_sp = (f->c_inlet >= 1.0 || (f->c_inlet > 0.0 && deficit > 0.0)) ? 0 : 1;
  const sf_species *sp = &sim->species[f->species[f->next_sp]];
  const double u = gsl_rng_uniform(f->rng);
  f->next_d = sp->diameter * (1.0 + sp->spread * (2.0 * u - 1.0));
}

/* Surface height right below x: the tracker's bin when known, else the fallback. */
static double feed_floor(const sf_feed *f, double x) {
  if (f->zs_n > 0) {
    int k = (int)floor((x - f->zs_x0) / f->zs_dx);
    if (k < 0) k = 0;
    if (k >= f->zs_n) k = f->zs_n - 1;
    if (isfinite(f->zs[k])) return f->zs[k];
  }
  return f->z_surface;
}

/* The box of every placement try of this step (centres: x, y inside the zone, z from `drop`
 * above the lowest floor to `band` + rmax above the highest) and the largest radius. */
static void zone_box(const sf_sim *sim, const sf_feed *f, double lo[3], double hi[3], double *rmax) {
  *rmax = 0.0;
  for (int s = 0; s < 2; s++) {
    const sf_species *sp = &sim->species[f->species[s]];
    *rmax = fmax(*rmax, 0.5 * sp->diameter * (1.0 + sp->spread));
  }
  double zmin = HUGE_VAL, zmax = -HUGE_VAL;
  int fallback = f->zs_n == 0;
  for (int k = 0; k < f->zs_n; k++) {
    if (!isfinite(f->zs[k])) {
      fallback = 1;
      continue;
    }
    zmin = fmin(zmin, f->zs[k]);
    zmax = fmax(zmax, f->zs[k]);
  }
  if (fallback) {
    zmin = fmin(zmin, f->z_surface);
    zmax = fmax(zmax, f->z_surface);
  }
  lo[0] = f->x0;
  hi[0] = f->x1;
  lo[1] = f->y0;
  hi[1] = f->y1;
  lo[2] = zmin + f->drop;
  hi[2] = zmax + f->drop + 2.0 * *rmax + f->band;
}

/* The placements of one step, prepared ahead (sf_feed_plan): the bookkeeping and the
 * generator's state after them, and the particles (x, y, z, r and species). */
typedef struct sf_feed_plan {
  int valid;
  int64_t step; /* the step whose pre-step hook may use it */
  double t;     /* and its t_next */
  gsl_rng *rng;
  sf_feed after; /* the bookkeeping after the tries (feed_counts_copy; not its pointers) */
  size_t n, cap;
  double *xr; /* 4 per particle */
  int *sp;
} feed_plan;

/* The bookkeeping the placement tries change (what was fed, the next particle drawn), from src
 * to dst; the generator's state goes separately. */
static void feed_counts_copy(sf_feed *dst, const sf_feed *src) {
  dst->vol_fed = src->vol_fed;
  dst->vol_sp[0] = src->vol_sp[0];
  dst->vol_sp[1] = src->vol_sp[1];
  dst->n_fed = src->n_fed;
  dst->n_sp[0] = src->n_sp[0];
  dst->n_sp[1] = src->n_sp[1];
  dst->blocked = src->blocked;
  dst->next_sp = src->next_sp;
  dst->next_d = src->next_d;
}

/* 1 when none of the planned spheres is within cut + r_j of x: the arithmetic of `within` in
 * nbr_adaptive.c (a non-periodic box), so the same booleans as with the particles inserted. */
static int plan_clear(const feed_plan *pl, const double x[3], double cut) {
  if (!pl) return 1;
  for (size_t k = 0; k < pl->n; k++) {
    const double *q = pl->xr + 4 * k;
    const double dx = x[0] - q[0], dy = x[1] - q[1], dz = x[2] - q[2];
    const double c = cut + q[3];
    if (dx * dx + dy * dy + dz * dz < c * c) return 0;
  }
  return 1;
}

static sf_status plan_push(feed_plan *pl, const double x[3], double r, int sp) {
  if (pl->n == pl->cap) {
    const size_t cap = 2 * pl->cap + 16;
    double *xr = realloc(pl->xr, 4 * cap * sizeof *xr);
    if (!xr) return SF_ERROR(SF_ENOMEM, "out of memory (feed plan)");
    pl->xr = xr;
    int *s = realloc(pl->sp, cap * sizeof *s);
    if (!s) return SF_ERROR(SF_ENOMEM, "out of memory (feed plan)");
    pl->sp = s;
    pl->cap = cap;
  }
  double *q = pl->xr + 4 * pl->n;
  q[0] = x[0];
  q[1] = x[1];
  q[2] = x[2];
  q[3] = r;
  pl->sp[pl->n++] = sp;
  return SF_OK;
}

/* The placement tries of one step on feed state f: each accepted particle is inserted into
 * msim, or, with msim NULL, appended to the plan pl (and then blocks the later tries as an
 * inserted one would). */
static sf_status feed_tries(const sf_sim *sim, sf_sim *msim, sf_feed *f, double t_next, feed_plan *pl) {
  if (f->next_sp < 0) draw_next(sim, f);
  const double target = sf_feed_target(f, t_next);
  const double clearance = 0.25 * sim->skin; /* fewer rebuilds forced by sf_nbr_added_touch */
  int tries = 0, snapshot = 0;
  while (f->vol_fed + 0.5 * sphere_volume(f->next_d) <= target && tries < SF_FEED_TRIES) {
    const double r = 0.5 * f->next_d;
    const double xa = f->x0 + r + clearance, xb = f->x1 - r - clearance;
    const double ya = f->y0 + r + clearance, yb = f->y1 - r - clearance;
    if (!(xb > xa) || !(yb > ya))
      return SF_ERROR(SF_EINVAL, "feed zone too small for a particle of diameter %g m", f->next_d);
    double x[3];
    x[0] = xa + (xb - xa) * gsl_rng_uniform(f->rng);
    x[1] = ya + (yb - ya) * gsl_rng_uniform(f->rng);
    const double za = feed_floor(f, x[0]) + f->drop + r;
    x[2] = za + f->band * gsl_rng_uniform(f->rng);
    tries++;
    if (x[2] + r > sim->hi[2])
      return SF_ERROR(SF_EINVAL, "feed zone reaches the top of the box (z = %g m): the heap is full", sim->hi[2]);
    if (tries > SF_FEED_DIRECT && !snapshot) {
      /* a crowded zone: the particles that can block a try, gathered once (the same answers) */
      double lo[3], hi[3], rmax;
      zone_box(sim, f, lo, hi, &rmax);
      SF_CHECK(sf_nbr_region_setup(f->region, sim, lo, hi, rmax + clearance));
      snapshot = 1;
    }
    if (!(snapshot ? sf_nbr_region_is_free(f->region, sim, x, r, clearance) : sf_nbr_is_free(sim, x, r, clearance)) ||
        !plan_clear(msim ? NULL : pl, x, r + clearance)) {
      f->blocked++;
      continue;
    }
    if (msim) {
      const double v[3] = {0.0, 0.0, -f->vin};
      SF_CHECK(sf_sim_insert_particle(msim, f->species[f->next_sp], x, v, r));
    } else {
      SF_CHECK(plan_push(pl, x, r, f->species[f->next_sp]));
    }
    const double vol = sphere_volume(f->next_d);
    f->vol_fed += vol;
    f->vol_sp[f->next_sp] += vol;
    f->n_fed++;
    f->n_sp[f->next_sp]++;
    draw_next(sim, f);
  }
  return SF_OK;
}

sf_status sf_feed_plan(const sf_sim *sim, sf_feed *f, double t_next) {
  if (!f->plan) {
    f->plan = calloc(1, sizeof *f->plan);
    if (!f->plan) return SF_ERROR(SF_ENOMEM, "out of memory (feed plan)");
  }
  feed_plan *pl = f->plan;
  pl->valid = 0;
  if (!pl->rng) {
    pl->rng = gsl_rng_clone(f->rng);
    if (!pl->rng) return SF_ERROR(SF_ENOMEM, "out of memory (feed plan)");
  } else {
    gsl_rng_memcpy(pl->rng, f->rng);
  }
  sf_feed g = *f; /* the tries run on a copy: f is left as it was */
  g.rng = pl->rng;
  pl->n = 0;
  SF_CHECK(feed_tries(sim, NULL, &g, t_next, pl));
  feed_counts_copy(&pl->after, &g);
  pl->step = sim->step + 1;
  pl->t = t_next;
  pl->valid = 1;
  return SF_OK;
}

/* The planned particles inserted and the plan's state taken. */
static sf_status plan_commit(sf_sim *sim, sf_feed *f) {
  feed_plan *pl = f->plan;
  pl->valid = 0;
  const double v[3] = {0.0, 0.0, -f->vin};
  for (size_t k = 0; k < pl->n; k++)
    SF_CHECK(sf_sim_insert_particle(sim, pl->sp[k], pl->xr + 4 * k, v, pl->xr[4 * k + 3]));
  gsl_rng_memcpy(f->rng, pl->rng);
  feed_counts_copy(f, &pl->after);
  return SF_OK;
}

sf_status sf_feed_step(sf_sim *sim, sf_feed *f, double t_next) {
  if (f->plan && f->plan->valid) {
    if (f->plan->step == sim->step && f->plan->t == t_next) return plan_commit(sim, f);
    f->plan->valid = 0; /* not this step's */
  }
  return feed_tries(sim, sim, f, t_next, NULL);
}

static void plan_free(feed_plan *pl) {
  if (!pl) return;
  if (pl->rng) gsl_rng_free(pl->rng);
  free(pl->xr);
  free(pl->sp);
  free(pl);
}

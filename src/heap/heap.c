/* The bounded heap as a scenario of the DEM core: it builds its species, box and walls into a
 * simulation, installs its feed as the simulation's pre-step hook, and carries the run logic
 * of `segflux run` for a heap: the surface samples (whose height under the feed zone tells
 * the feed where to place particles), the steady state, and the end of the run (t_end, or
 * t_after_steady once steady). See docs/heap.md.
 *
 * Geometry: box [0, W] x [0, T] x [0, H]; walls front (y = 0), back (y = T), left (x = 0),
 * right (x = W) and the sticking base through (W, 0, 0) rising to the left at the slope,
 * z = (W - x) tan(slope). Species 1 (type 1) is the one c_inlet refers to: small or heavy. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "heap_internal.h"

static sf_status heap_prestep(sf_sim *sim, void *ctx, double t_next) {
  sf_heap *h = ctx;
  SF_CHECK(sf_heap_freeze(h, sim));
  return sf_feed_step(sim, h->feed, t_next);
}

/* The look-ahead hook (sf_sim_lookahead): the next step's pre-step hook needs only the feed's
 * placements, prepared during this step's force pass, unless the deposit freeze runs then (it
 * reads the velocities and flags as they are after the force pass). */
static int heap_ready(const sf_sim *sim, void *ctx) {
  const sf_heap *h = ctx;
  return !(h->cfg.freeze_depth > 0 && h->surf_every > 0 && (sim->step + 1) % h->surf_every == 0);
}

static sf_status heap_plan(sf_sim *sim, void *ctx, double t_next) {
  sf_heap *h = ctx;
  return sf_feed_plan(sim, h->feed, t_next);
}

static void heap_free(void *ctx) {
  sf_heap *h = ctx;
  sf_feed_destroy(&h->feed);
  sf_surface_destroy(&h->surf);
  free(h);
}

void sf_heap_destroy(sf_heap **ph) {
  if (!ph || !*ph) return;
  heap_free(*ph);
  *ph = NULL;
}

static sf_status add_species_walls(const sf_heap_config *hc, sf_sim *sim) {
  sf_species s0, s1;
  memset(&s0, 0, sizeof s0);
  memset(&s1, 0, sizeof s1);
  s0.spread = s1.spread = hc->spread;
  if (!hc->density_mode) {
    snprintf(s0.name, sizeof s0.name, "small");
    snprintf(s1.name, sizeof s1.name, "large");
    s0.diameter = hc->d_s;
    s1.diameter = hc->d_l;
    s0.density = s1.density = hc->rho;
  } else {
    snprintf(s0.name, sizeof s0.name, "heavy");
    snprintf(s1.name, sizeof s1.name, "light");
    s0.diameter = s1.diameter = hc->d;
    s0.density = hc->rho_h;
    s1.density = hc->rho_l;
  }
  SF_CHECK(sf_sim_add_species(sim, &s0, NULL));
  SF_CHECK(sf_sim_add_species(sim, &s1, NULL));
  sim->skin = hc->skin;
  sim->fast_skin = hc->fast_skin;
  sim->lo[0] = sim->lo[1] = sim->lo[2] = 0.0;
  sim->hi[0] = hc->W;
  sim->hi[1] = hc->T;
  sim->hi[2] = hc->H;
  sim->periodic[0] = sim->periodic[1] = sim->periodic[2] = 0;
  const double W = hc->W, T = hc->T, th = hc->slope;
  const struct {
    const char *name;
    double p[3], n[3];
    int sticking;
  } walls[5] = {
      {"front", {0, 0, 0}, {0, 1, 0}, 0},
      {"back", {0, T, 0}, {0, -1, 0}, 0},
      {"left", {0, 0, 0}, {1, 0, 0}, 0},
      {"right", {W, 0, 0}, {-1, 0, 0}, 0},
      {"base", {W, 0, 0}, {sin(th), 0, cos(th)}, 1},
  };
  for (int k = 0; k < 5; k++) {
    sf_wall w;
    memset(&w, 0, sizeof w);
    snprintf(w.name, sizeof w.name, "%s", walls[k].name);
    memcpy(w.p, walls[k].p, sizeof w.p);
    memcpy(w.n, walls[k].n, sizeof w.n);
    w.sticking = walls[k].sticking;
    w.contact = sim->contact;
    SF_CHECK(sf_sim_add_wall(sim, &w, NULL));
  }
  return SF_OK;
}

sf_status sf_heap_create(sf_heap **out, const sf_heap_config *hc, sf_sim *sim) {
  *out = NULL;
  SF_CHECK(add_species_walls(hc, sim));
  sf_heap *h = calloc(1, sizeof *h);
  if (!h) return SF_ERROR(SF_ENOMEM, "out of memory");
  h->cfg = *hc;
  h->end_steady = INT64_MAX;
  sf_status st = sf_feed_create(&h->feed, hc->seed);
  if (st != SF_OK) {
    heap_free(h);
    return st;
  }
  sf_feed *f = h->feed;
  f->q = hc->q;
  f->T = hc->T;
  f->c_inlet = hc->c_inlet;
  f->x0 = hc->feed_x;
  f->x1 = hc->feed_x + hc->feed_width;
  f->y0 = 0.0;
  f->y1 = hc->T;
  f->drop = hc->drop;
  f->band = hc->band;
  f->vin = hc->feed_velocity;
  f->species[0] = 0;
  f->species[1] = 1;
  f->z_surface = (hc->W - f->x1) * tan(hc->slope);
  st = sf_surface_create(&h->surf, 0.0, hc->W, hc->surface_bin, 0.5 * hc->d_ref, 0.0, hc->T);
  if (st != SF_OK) {
    heap_free(h);
    return st;
  }
  sf_surface *s = h->surf;
  s->vmax = hc->feed_velocity > 0.0 ? hc->feed_velocity : INFINITY;
  /* v_r statistics between the feed zone and the end wall */
  s->kmin = (int)ceil(f->x1 / hc->surface_bin) + 1;
  s->kmax = s->nbins - 2;
  s->tol_x = hc->steady_tol_x;
  s->tol_t = hc->steady_tol_t;
  s->window = (int)fmin(SF_SURF_WINDOW, fmax(4.0, round(1.0 / hc->surface_interval)));
  sf_sim_set_prestep(sim, heap_prestep, h, heap_free);
  sf_sim_set_lookahead(sim, heap_ready, heap_plan, h);
  *out = h;
  return SF_OK;
}

sf_status sf_heap_setup(sf_heap *h, const sf_sim *sim) {
  if (!(sim->dt > 0)) return SF_ERROR(SF_EINVAL, "sf_heap_setup called before the simulation's set-up");
  h->surf_every = (int64_t)fmax(1.0, llround(h->cfg.surface_interval / sim->dt));
  return SF_OK;
}

int64_t sf_heap_end_step(const sf_heap *h, const sf_sim *sim, int64_t steps, int64_t end) {
  if (steps < 0 && h->cfg.t_end > 0) end = (int64_t)llround(h->cfg.t_end / sim->dt);
  return h->end_steady < end ? h->end_steady : end;
}

int sf_heap_is_steady(const sf_heap *h) {
  return h->surf->steady;
}

/* The surface under the feed zone, bin by bin (the base where no heap is yet). */
static void feed_floor_update(sf_heap *h) {
  sf_feed *f = h->feed;
  const sf_surface *surf = h->surf;
  const int last = (surf->head + SF_SURF_WINDOW - 1) % SF_SURF_WINDOW;
  const int k0 = (int)floor(f->x0 / surf->dx), k1 = (int)ceil(f->x1 / surf->dx);
  f->zs_n = 0;
  f->zs_x0 = k0 * surf->dx;
  f->zs_dx = surf->dx;
  for (int k = k0; k < k1 && k < surf->nbins && f->zs_n < SF_FEED_MAXBINS; k++) {
    const double xc = (k + 0.5) * surf->dx;
    const double hh = surf->h[last][k];
    f->zs[f->zs_n++] = isfinite(hh) ? fmax(hh, sf_heap_base_height(&h->cfg, xc)) : sf_heap_base_height(&h->cfg, xc);
  }
  f->z_surface = sf_heap_base_height(&h->cfg, f->x1);
}

sf_status sf_heap_sample(sf_heap *h, const sf_sim *sim, int64_t *end, int *became_steady) {
  *became_steady = 0;
  if (h->surf_every <= 0 || sim->step % h->surf_every != 0) return SF_OK;
  const int was_steady = h->surf->steady;
  SF_CHECK(sf_surface_sample(h->surf, sim));
  feed_floor_update(h);
  if (h->surf->steady && !was_steady) {
    *became_steady = 1;
    if (h->cfg.t_after_steady >= 0) h->end_steady = sim->step + (int64_t)llround(h->cfg.t_after_steady / sim->dt);
  }
  if (h->end_steady < *end) *end = h->end_steady;
  return SF_OK;
}

void sf_heap_volumes(const sf_heap *h, double t, double *fed, double *fed0, double *requested) {
  *fed = h->feed->vol_fed;
  *fed0 = h->feed->vol_sp[0];
  *requested = sf_feed_target(h->feed, t);
}

void sf_heap_write_json(const sf_heap *h, const sf_sim *sim, FILE *f) {
  const sf_feed *fd = h->feed;
  const sf_surface *surf = h->surf;
  const sf_heap_config *hc = &h->cfg;
  fprintf(f,
          ",\n  \"feed\": {\"q\": %.10g, \"c_inlet\": %.10g, \"fed_volume\": %.10g, \"requested_volume\": %.10g, "
          "\"c_inlet_fed\": %.10g, \"n_fed\": %lld}",
          fd->q, fd->c_inlet, fd->vol_fed, sf_feed_target(fd, sim->time),
          fd->vol_fed > 0 ? fd->vol_sp[0] / fd->vol_fed : 0.0, (long long)fd->n_fed);
  fprintf(f, ",\n  \"heap\": {\"W\": %.10g, \"T\": %.10g, \"slope_deg\": %.10g, \"d_ref\": %.10g}", hc->W, hc->T,
          hc->slope * 180.0 / M_PI, hc->d_ref);
  if (hc->freeze_depth > 0)
    fprintf(f, ",\n  \"freeze\": {\"depth\": %.10g, \"speed\": %.10g, \"frozen\": %lld}", hc->freeze_depth,
            hc->freeze_speed, (long long)h->frozen);
  fprintf(f, ",\n  \"surface\": {\"steady\": %s, \"t_steady\": ", surf->steady ? "true" : "false");
  if (surf->steady)
    fprintf(f, "%.10g", surf->t_steady);
  else
    fputs("null", f);
  fprintf(f, ", \"v_r\": %.10g, \"v_r_cv\": %.10g, \"alpha_deg\": %.10g}",
          isfinite(surf->vr_mean) ? surf->vr_mean : 0.0, isfinite(surf->vr_cv) ? surf->vr_cv : 0.0,
          isfinite(surf->alpha) ? surf->alpha * 180.0 / M_PI : 0.0);
}

void sf_heap_print_summary(const sf_heap *h, const sf_sim *sim, FILE *out) {
  const sf_feed *f = h->feed;
  const sf_surface *surf = h->surf;
  const double req = sf_feed_target(f, sim->time);
  fprintf(out,
          "segflux run: fed %lld particles, %.6g m^3 of %.6g m^3 requested (%+.3g largest-particle volumes), "
          "c_inlet fed %.4f (requested %.4f), %lld placements retried\n",
          (long long)f->n_fed, f->vol_fed, req,
          (f->vol_fed - req) / (M_PI / 6 * pow(fmax(sim->species[0].diameter, sim->species[1].diameter), 3)),
          f->vol_fed > 0 ? f->vol_sp[0] / f->vol_fed : 0.0, f->c_inlet, (long long)f->blocked);
  if (h->cfg.freeze_depth > 0)
    fprintf(out, "segflux run: deposit freeze: %lld particle(s) fixed deeper than %.3g m below the surface\n",
            (long long)h->frozen, h->cfg.freeze_depth);
  fprintf(out, "segflux run: surface: v_r = %.4g m/s (CV along x %.3f), alpha = %.2f deg, %s\n", surf->vr_mean,
          surf->vr_cv, surf->alpha * 180.0 / M_PI, surf->steady ? "steady" : "not steady");
}

void sf_heap_progress(const sf_heap *h, const sf_sim *sim, char *buf, size_t n) {
  snprintf(buf, n, " fed %.3g/%.3g m^3%s", h->feed->vol_fed, sf_feed_target(h->feed, sim->time),
           h->surf->steady ? " steady" : "");
}

void sf_heap_print_steady(const sf_heap *h, const sf_sim *sim, FILE *out) {
  const sf_surface *surf = h->surf;
  fprintf(out, "segflux run: steady state at t = %.3f s: v_r = %.4g m/s (CV along x %.3f), alpha = %.2f deg\n",
          sim->time, surf->vr_mean, surf->vr_cv, surf->alpha * 180.0 / M_PI);
}

/* Simulation driver: set-up and validation, parameter resolution per species pair, the step
 * loop, health checks and energy diagnostics.
 *
 * Step (velocity Verlet, see integrate.c): kick + drift, neighbour rebuild when a particle has
 * moved more than its half-skin since the last build (skin/2, more for fast particles with
 * the adaptive skin, src/nbr/nbr_adaptive.c), when a particle added since touches anything
 * (sf_nbr_added_touch), or when particles were added with a forced rebuild, forces
 * (forces.c), and the closing half-kick before sf_sim_run returns.
 *
 * Contact parameters (models.md s1): per pair k_n = m_eff (pi^2 + ln^2 e)/t_c^2 and
 * gamma_n = -2 m_eff ln(e)/t_c, resolved here into mass-free factors so the kernel only
 * multiplies by the pair's m_eff. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "contact_kernel.h"
#include "dem_internal.h"

const char *sf_contact_invalid(const sf_contact_spec *c, const char **expected) {
  const char *bad = NULL, *exp = NULL;
  if (!(c->tc > 0.0) || !isfinite(c->tc))
    bad = "tc", exp = "a number > 0";
  else if (!(c->e > 0.0 && c->e <= 1.0))
    bad = "e", exp = "a number in (0, 1]";
  else if (!(c->mu >= 0.0) || !isfinite(c->mu))
    bad = "mu", exp = "a number >= 0";
  else if (!(c->kt_ratio > 0.0) || !isfinite(c->kt_ratio))
    bad = "kt_ratio", exp = "a number > 0";
  else if (!(c->gt_ratio >= 0.0) || !isfinite(c->gt_ratio))
    bad = "gt_ratio", exp = "a number >= 0";
  if (expected) *expected = exp;
  return bad;
}

sf_status sf_contact_resolve(const sf_contact_spec *c, sf_pairp *out) {
  const char *exp = NULL, *bad = sf_contact_invalid(c, &exp);
  if (bad) {
    const double v = !strcmp(bad, "tc")         ? c->tc
                     : !strcmp(bad, "e")        ? c->e
                     : !strcmp(bad, "mu")       ? c->mu
                     : !strcmp(bad, "kt_ratio") ? c->kt_ratio
                                                : c->gt_ratio;
    return SF_ERROR(SF_EINVAL, "contact law: %s must be %s, got %g", bad, exp, v);
  }
  const double le = log(c->e);
  out->kfac = (M_PI * M_PI + le * le) / (c->tc * c->tc);
  out->gfac = -2.0 * le / c->tc;
  out->kt = c->kt_ratio;
  out->gt = c->gt_ratio;
  out->mu = c->mu;
  out->ikt = 1.0 / (c->kt_ratio * out->kfac);
  return SF_OK;
}

sf_status sf_sim_create(sf_sim **out) {
  sf_sim *sim = calloc(1, sizeof *sim);
  if (!sim) return SF_ERROR(SF_ENOMEM, "out of memory");
  sim->contact.tc = 1e-3;
  sim->contact.e = 0.8;
  sim->contact.mu = 0.4;
  sim->contact.kt_ratio = 2.0 / 7.0;
  sim->contact.gt_ratio = 0.0;
  sim->g[2] = -9.81;
  sim->max_initial_overlap = 0.1;
  sim->next_id = 1;
  sim->relist = -1;
  sim->fuse = 1;
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = 1.0;
  }
  *out = sim;
  return SF_OK;
}

void sf_sim_destroy(sf_sim **psim) {
  if (!psim || !*psim) return;
  sf_sim *sim = *psim;
  sf_particles_free(&sim->p);
  sf_forces_release(sim);
  sf_nbr_destroy(&sim->nbr);
  if (sim->prestep.free_ctx) sim->prestep.free_ctx(sim->prestep.ctx);
  free(sim);
  *psim = NULL;
}

void sf_sim_set_lookahead(sf_sim *sim, int (*ready)(const sf_sim *sim, void *ctx), sf_sim_prestep_fn plan, void *ctx) {
  sim->lookahead.ready = ready;
  sim->lookahead.plan = plan;
  sim->lookahead.ctx = ctx;
}

void sf_sim_set_prestep(sf_sim *sim, sf_sim_prestep_fn fn, void *ctx, void (*free_ctx)(void *ctx)) {
  if (sim->prestep.free_ctx && sim->prestep.ctx != ctx) sim->prestep.free_ctx(sim->prestep.ctx);
  sim->prestep.fn = fn;
  sim->prestep.ctx = ctx;
  sim->prestep.free_ctx = free_ctx;
  memset(&sim->lookahead, 0, sizeof sim->lookahead); /* it served the hook replaced */
}

sf_status sf_sim_add_species(sf_sim *sim, const sf_species *sp, int *idx) {
  if (sim->nspecies >= SF_MAX_SPECIES)
    return SF_ERROR(SF_EINVAL, "too many species (at most %d)", SF_MAX_SPECIES);
  if (!(sp->density > 0.0) || !isfinite(sp->density))
    return SF_ERROR(SF_EINVAL, "species '%s': density must be > 0, got %g", sp->name, sp->density);
  if (!(sp->diameter > 0.0) || !isfinite(sp->diameter))
    return SF_ERROR(SF_EINVAL, "species '%s': diameter must be > 0, got %g", sp->name, sp->diameter);
  if (!(sp->spread >= 0.0 && sp->spread < 1.0))
    return SF_ERROR(SF_EINVAL, "species '%s': spread must be in [0, 1), got %g", sp->name, sp->spread);
  sim->species[sim->nspecies] = *sp;
  if (idx) *idx = sim->nspecies;
  sim->nspecies++;
  return SF_OK;
}

sf_status sf_sim_set_pair_contact(sf_sim *sim, int a, int b, const sf_contact_spec *c) {
  if (a < 0 || b < 0 || a >= sim->nspecies || b >= sim->nspecies)
    return SF_ERROR(SF_EINVAL, "species pair (%d, %d) out of range", a, b);
  sim->pair_contact[a][b] = sim->pair_contact[b][a] = *c;
  sim->has_pair_contact[a][b] = sim->has_pair_contact[b][a] = 1;
  return SF_OK;
}

static void normalize3(double v[3]) {
  const double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  v[0] /= n;
  v[1] /= n;
  v[2] /= n;
}

sf_status sf_sim_add_wall(sf_sim *sim, const sf_wall *w, int *idx) {
  if (sim->nwalls >= SF_MAX_WALLS) return SF_ERROR(SF_EINVAL, "too many walls (at most %d)", SF_MAX_WALLS);
  sf_wall c = *w;
  const double nn = sqrt(c.n[0] * c.n[0] + c.n[1] * c.n[1] + c.n[2] * c.n[2]);
  if (!(nn > 0.0) || !isfinite(nn)) return SF_ERROR(SF_EINVAL, "wall '%s': normal must be a non-zero vector", c.name);
  normalize3(c.n);
  if (c.bounded) {
    const double un = c.u[0] * c.n[0] + c.u[1] * c.n[1] + c.u[2] * c.n[2];
    for (int d = 0; d < 3; d++) c.u[d] -= un * c.n[d];
    const double uu = sqrt(c.u[0] * c.u[0] + c.u[1] * c.u[1] + c.u[2] * c.u[2]);
    if (!(uu > 1e-12)) return SF_ERROR(SF_EINVAL, "wall '%s': axis u must not be parallel to the normal", c.name);
    normalize3(c.u);
    c.v[0] = c.n[1] * c.u[2] - c.n[2] * c.u[1];
    c.v[1] = c.n[2] * c.u[0] - c.n[0] * c.u[2];
    c.v[2] = c.n[0] * c.u[1] - c.n[1] * c.u[0];
    if (!(c.hu > 0.0) || !(c.hv > 0.0))
      return SF_ERROR(SF_EINVAL, "wall '%s': half extents must be > 0", c.name);
  }
  if (c.contact.tc == 0.0) c.contact = sim->contact;
  c.force[0] = c.force[1] = c.force[2] = 0.0;
  sim->walls[sim->nwalls] = c;
  if (idx) *idx = sim->nwalls;
  sim->nwalls++;
  return SF_OK;
}

long sf_sim_find(const sf_sim *sim, int64_t id) {
  for (size_t i = 0; i < sim->p.n; i++)
    if (sim->p.id[i] == id) return (long)i;
  return -1;
}

/* The overlap of the pair of list entry k (owner i), m; its partner in *jout. */
static double entry_overlap(const sf_particles *p, const sf_nbr_list *nl, size_t k, int32_t i, uint32_t *jout) {
  const uint32_t j = nl->jl[k] & SF_NBR_INDEX_MASK;
  const double *sh = nl->shift[nl->jl[k] >> SF_NBR_CODE_SHIFT];
  const double dx = p->x[i] - p->x[j] - sh[0], dy = p->y[i] - p->y[j] - sh[1], dz = p->z[i] - p->z[j] - sh[2];
  *jout = j;
  return p->r[i] + p->r[j] - sqrt(dx * dx + dy * dy + dz * dz);
}

/* The list covers the particles present at the last build (and those re-listed since, in the
 * extra lists); particles inserted since (an inserter places them where nothing is near) have
 * no entries until the next one. */
static sf_status check_overlaps(sf_sim *sim, double limit, const char *what) {
  const sf_particles *p = &sim->p;
  for (int x = 0; x < 2; x++) {
    const sf_nbr_list nl = x ? sf_nbr_extra_pairs(sim->nbr) : sf_nbr_pairs(sim->nbr);
    size_t row = 0;
    for (size_t k = 0; k < nl.nent; k++) {
      uint32_t j;
      const int32_t i = sf_nbr_owner(&nl, k, &row);
      const double delta = entry_overlap(p, &nl, k, i, &j);
      const double dmin = 2.0 * fmin(p->r[i], p->r[j]);
      if (delta > limit * dmin)
        return SF_ERROR(SF_EPHYSICS,
                        "%s: particles %lld and %lld overlap by %.3g of the smaller diameter at "
                        "step %lld (limit %.3g)",
                        what, (long long)p->id[i], (long long)p->id[j], delta / dmin, (long long)sim->step, limit);
    }
    const sf_nbr_wlist wl = x ? sf_nbr_extra_walls(sim->nbr) : sf_nbr_wall_list(sim->nbr);
    for (size_t k = 0; k < wl.n; k++) {
      const int32_t i = wl.wi[k];
      int inside;
      const double d = sf_wall_distance(&sim->walls[wl.ww[k]], p->x[i], p->y[i], p->z[i], &inside);
      const double delta = p->r[i] - d;
      if (inside && delta > limit * 2.0 * p->r[i])
        return SF_ERROR(
            SF_EPHYSICS, "%s: particle %lld overlaps wall '%s' by %.3g of its diameter at step %lld (limit %.3g)", what,
            (long long)p->id[i], sim->walls[wl.ww[k]].name, delta / (2.0 * p->r[i]), (long long)sim->step, limit);
    }
  }
  return SF_OK;
}

sf_status sf_sim_health(sf_sim *sim, double max_overlap) {
  const sf_particles *p = &sim->p;
  for (size_t i = 0; i < p->n; i++) {
    if (!isfinite(p->x[i]) || !isfinite(p->y[i]) || !isfinite(p->z[i]) || !isfinite(p->vx[i]) ||
        !isfinite(p->vy[i]) || !isfinite(p->vz[i]) || !isfinite(p->wx[i]) || !isfinite(p->wy[i]) ||
        !isfinite(p->wz[i]))
      return SF_ERROR(SF_EPHYSICS, "particle %lld has a non-finite position or velocity at step %lld",
                      (long long)p->id[i], (long long)sim->step);
  }
  return check_overlaps(sim, max_overlap, "health check");
}

static int cmp_i32(const void *a, const void *b) {
  const int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
  return (x > y) - (x < y);
}

/* A neighbour rebuild: the particle store wraps periodic positions, the neighbour search
 * sorts by cell, the store follows the permutation (dropping particles that left a
 * non-periodic side), the lists are built, and the displacement reference is reset. */
sf_status sf_sim_rebuild(sf_sim *sim) {
  sf_particles *p = &sim->p;
  const sf_nbr_box box = sf_nbr_box_of(sim);
  if (p->n > SF_NBR_MAX_PARTICLES)
    return SF_ERROR(SF_EINVAL, "too many particles (%zu, at most %zu)", p->n, SF_NBR_MAX_PARTICLES);
  sf_particles_wrap(p, sim->lo, sim->hi, sim->periodic);
  sf_nbr_order ord;
  SF_CHECK(sf_nbr_sort(sim->nbr, p, &box, &ord));
  if (ord.nlost > 0) {
    sim->nlost += (int64_t)ord.nlost;
    for (int a = 0; a < SF_MAX_SPECIES; a++) sim->nlost_species[a] += ord.lost_species[a];
    sf_log(SF_LOG_WARN, "step %lld: %zu particle(s) left the box and were removed (%lld in all)",
           (long long)sim->step, ord.nlost, (long long)sim->nlost);
  }
  SF_CHECK(sf_particles_permute(p, ord.perm, ord.n, ord.scratch));
  sim->kin32.fresh = 0; /* reordered: the force pass refills the operand rows */
  SF_CHECK(sf_nbr_build(sim->nbr, p, &box, sim->walls, sim->nwalls));
  /* reference positions for the displacement criterion */
  const size_t n = p->n;
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    p->x0[i] = (float)p->x[i];
    p->y0[i] = (float)p->y[i];
    p->z0[i] = (float)p->z[i];
  }
  sim->nrebuild++;
  return SF_OK;
}

sf_status sf_sim_health_run(const sf_sim *sim, double max_lost) {
  if (!isfinite(sim->time) || !isfinite(sim->dt))
    return SF_ERROR(SF_EPHYSICS,
                    "the simulated time is not finite at step %lld (dt = %g s): the time step or the "
                    "collision time is absurd",
                    (long long)sim->step, sim->dt);
  const double total = (double)sim->p.n + (double)sim->nlost;
  if (max_lost >= 0 && total > 0 && (double)sim->nlost > max_lost * total)
    return SF_ERROR(SF_EPHYSICS,
                    "%lld of %.0f particles (%.3g %%) left the box by step %lld, more than [run] max_lost = %g %%: "
                    "the run is not physical (check e, tc, dt and the walls)",
                    (long long)sim->nlost, total, 100.0 * (double)sim->nlost / total, (long long)sim->step,
                    100.0 * max_lost);
  return SF_OK;
}

sf_status sf_sim_setup(sf_sim *sim) {
  SF_CHECK(sf_sim_setup_params(sim));
  SF_CHECK(sf_sim_rebuild(sim));
  sim->need_rebuild = 0;
  SF_CHECK(check_overlaps(sim, sim->max_initial_overlap, "initial state"));
  for (size_t i = 0; i < sim->p.n; i++) {
    sim->p.fx[i] = sim->p.fy[i] = sim->p.fz[i] = 0.0;
    sim->p.tx[i] = sim->p.ty[i] = sim->p.tz[i] = 0.0;
    sim->p.px[i] = sim->p.py[i] = sim->p.pz[i] = 0.0;
  }
  SF_CHECK(sf_forces_compute(sim));
  sim->half_pending = 0;
  sim->is_setup = 1;
  return SF_OK;
}

double sf_sim_tc_min(const sf_sim *sim) {
  double tcmin = INFINITY;
  for (int a = 0; a < sim->nspecies; a++)
    for (int b = 0; b < sim->nspecies; b++)
      tcmin = fmin(tcmin, sim->has_pair_contact[a][b] ? sim->pair_contact[a][b].tc : sim->contact.tc);
  for (int w = 0; w < sim->nwalls; w++) tcmin = fmin(tcmin, sim->walls[w].contact.tc);
  return tcmin;
}

sf_status sf_sim_check_dt(const sf_sim *sim, double dt) {
  const double tcmin = sf_sim_tc_min(sim);
  if (dt > tcmin / 10.0)
    return SF_ERROR(SF_EINVAL,
                    "time step dt = %g s exceeds tc/10 = %g s (refused: the contact would be under-resolved)", dt,
                    tcmin / 10.0);
  return SF_OK;
}

/* The adaptive skin (src/nbr/nbr_adaptive.c): a particle faster than skin / (2 fast_steps dt)
 * at a build, which would cross its skin/2 in fewer than fast_steps steps, gets a half-skin
 * growing with its speed, up to fast_skin x skin/2. */
static sf_status setup_fast_skin(sf_sim *sim) {
  if (sim->fast_skin == 0.0) sim->fast_skin = 1.0;
  if (sim->fast_steps == 0.0) sim->fast_steps = 40.0;
  if (!(sim->fast_skin >= 1.0 && sim->fast_skin <= 16.0))
    return SF_ERROR(SF_EINVAL, "fast_skin must be in [1, 16] (1: one skin for all), got %g", sim->fast_skin);
  if (!(sim->fast_steps >= 1.0) || !isfinite(sim->fast_steps))
    return SF_ERROR(SF_EINVAL, "fast_steps must be >= 1, got %g", sim->fast_steps);
  sf_nbr_set_fast(sim->nbr, 0.5 * sim->skin / (sim->fast_steps * sim->dt), sim->fast_skin);
  return SF_OK;
}

sf_status sf_sim_setup_params(sf_sim *sim) {
  if (sim->nspecies == 0) return SF_ERROR(SF_EINVAL, "no species defined");
  for (int d = 0; d < 3; d++)
    if (!(sim->hi[d] > sim->lo[d]))
      return SF_ERROR(SF_EINVAL, "domain: hi must exceed lo along %c (%g <= %g)", "xyz"[d], sim->hi[d], sim->lo[d]);
  double tcmin = INFINITY;
  for (int a = 0; a < sim->nspecies; a++)
    for (int b = 0; b < sim->nspecies; b++) {
      const sf_contact_spec *c = sim->has_pair_contact[a][b] ? &sim->pair_contact[a][b] : &sim->contact;
      sf_status st = sf_contact_resolve(c, &sim->pairp[a][b]);
      if (st != SF_OK) return st;
      tcmin = fmin(tcmin, c->tc);
    }
  for (int w = 0; w < sim->nwalls; w++) {
    sf_status st = sf_contact_resolve(&sim->walls[w].contact, &sim->wallp[w]);
    if (st != SF_OK) return st;
    tcmin = fmin(tcmin, sim->walls[w].contact.tc);
  }
  if (sim->dt == 0.0) sim->dt = tcmin / 40.0;
  if (!(sim->dt > 0.0)) return SF_ERROR(SF_EINVAL, "time step dt must be > 0, got %g", sim->dt);
  SF_CHECK(sf_sim_check_dt(sim, sim->dt));
  double rmin = INFINITY;
  for (size_t i = 0; i < sim->p.n; i++) rmin = fmin(rmin, sim->p.r[i]);
  if (!isfinite(rmin)) {
    for (int a = 0; a < sim->nspecies; a++) rmin = fmin(rmin, 0.5 * sim->species[a].diameter * (1.0 - sim->species[a].spread));
  }
  if (sim->skin == 0.0) sim->skin = 0.2 * 2.0 * rmin;
  if (!(sim->skin > 0.0)) return SF_ERROR(SF_EINVAL, "neighbour skin must be > 0, got %g", sim->skin);
  if (!sim->nbr) SF_CHECK(sf_nbr_create(&sim->nbr, sim->skin));
  sf_nbr_set_skin(sim->nbr, sim->skin);
  SF_CHECK(setup_fast_skin(sim));
  sf_forces_setup(sim);
  return SF_OK;
}

/* The cause of the rebuild about to happen (sf_rebuild_causes), in the order of the test. */
static void count_cause(sf_sim *sim) {
  sf_rebuild_causes *c = &sim->causes;
  if (sim->need_rebuild)
    c->requested++;
  else if (sf_nbr_expired(sim->nbr))
    *(sim->nover <= SF_REBUILD_FEW ? &c->few : &c->many) += 1;
  else
    c->added++;
}

/* The neighbour lists after a drift: the particles beyond their half-skins re-listed in place
 * when they are few (src/nbr/nbr_relist.c), else, or when a particle added since the build
 * touches something, or on request, a rebuild. */
static sf_status update_lists(sf_sim *sim) {
  const int relist = sim->relist < 0 ? SF_RELIST_DEFAULT : sim->relist;
  int done = 0;
  if (!sim->need_rebuild && sf_nbr_expired(sim->nbr) && sim->nover <= relist) {
    qsort(sim->over_idx, (size_t)sim->nover, sizeof sim->over_idx[0], cmp_i32);
    const sf_nbr_box box = sf_nbr_box_of(sim);
    SF_CHECK(sf_nbr_relist(sim->nbr, &sim->p, &box, sim->walls, sim->nwalls, sim->over_idx, (size_t)sim->nover, &done));
    if (done) {
      sim->causes.relists++;
      sim->causes.relisted += sim->nover;
    }
  }
  if (sim->need_rebuild || sf_nbr_expired(sim->nbr) || sf_nbr_added_touch(sim)) {
    count_cause(sim);
    SF_CHECK(sf_sim_rebuild(sim));
    sim->need_rebuild = 0;
  }
  return SF_OK;
}

/* Whether the force pass of this step, the k-th of nsteps, may do the next step's kick-drift:
 * the next step is in this call, no rebuild is asked for before it, and its pre-step hook, if
 * any, only needs what the look-ahead hook prepares during the pass (sf_sim_lookahead). */
static int fuse_next(const sf_sim *sim, int64_t k, int64_t nsteps) {
  if (!sim->fuse || k + 1 >= nsteps || sim->need_rebuild) return 0;
  if (!sim->prestep.fn) return 1;
  return sim->lookahead.ready && sim->lookahead.ready(sim, sim->lookahead.ctx);
}

sf_status sf_sim_run(sf_sim *sim, int64_t nsteps) {
  if (!sim->is_setup) return SF_ERROR(SF_EINVAL, "sf_sim_run called before sf_sim_setup");
  int fused = 0; /* the last force pass did this step's kick-drift */
  for (int64_t k = 0; k < nsteps; k++) {
    double t0 = sf_time_now();
    if (sim->need_rebuild && sim->half_pending) {
      /* particles were added: bring velocities in step before they join */
      sf_integrate_kick(sim);
      sim->half_pending = 0;
    }
    const size_t n0 = sim->p.n;
    if (sim->prestep.fn) SF_CHECK(sim->prestep.fn(sim, sim->prestep.ctx, sim->time + sim->dt));
    if (sim->precision == SF_PRECISION_MIXED) SF_CHECK(sf_forces_reserve(sim));
    if (fused) { /* only the particles the pre-step hook inserted are left (no excess: unlisted) */
      sim->fused_steps++;
      double e = -HUGE_VAL;
      int64_t no = 0, ni = 0;
      if (sim->p.n > n0) sf_integrate_kick_drift_part(sim, n0, sim->p.n, &e, &no, &ni);
    } else {
      sf_integrate_kick_drift(sim, sim->half_pending);
    }
    double t1 = sf_time_now();
    sim->timers.integrate += t1 - t0;
    SF_CHECK(update_lists(sim));
    double t2 = sf_time_now();
    sim->timers.rebuild += t2 - t1;
    /* after this pass half_pending is 1: a fused kick-drift takes both halves */
    sim->fuse_now = fuse_next(sim, k, nsteps);
    sf_status st = sf_forces_compute(sim);
    fused = sim->fuse_now;
    sim->fuse_now = 0;
    SF_CHECK(st);
    sim->timers.force += sf_time_now() - t2;
    sim->half_pending = 1;
    sim->step++;
    sim->time = (double)sim->step * sim->dt; /* not accumulated: no drift over 10^7 steps */
  }
  if (sim->half_pending) {
    double t0 = sf_time_now();
    sf_integrate_kick(sim);
    sim->half_pending = 0;
    sim->timers.integrate += sf_time_now() - t0;
  }
  return SF_OK;
}

void sf_sim_energy(const sf_sim *sim, double *ke_trans, double *ke_rot) {
  const sf_particles *p = &sim->p;
  double kt = 0.0, kr = 0.0;
  for (size_t i = 0; i < p->n; i++) {
    if (p->flags[i] & SF_PFLAG_FIXED) continue;
    kt += 0.5 * p->m[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i]);
    kr += 0.5 * 0.4 * p->m[i] * p->r[i] * p->r[i] *
          (p->wx[i] * p->wx[i] + p->wy[i] * p->wy[i] + p->wz[i] * p->wz[i]);
  }
  if (ke_trans) *ke_trans = kt;
  if (ke_rot) *ke_rot = kr;
}

double sf_sim_potential_gravity(const sf_sim *sim) {
  const sf_particles *p = &sim->p;
  double u = 0.0;
  for (size_t i = 0; i < p->n; i++)
    if (!(p->flags[i] & SF_PFLAG_FIXED))
      u -= p->m[i] * (sim->g[0] * p->x[i] + sim->g[1] * p->y[i] + sim->g[2] * p->z[i]);
  return u;
}

double sf_sim_elastic_energy(const sf_sim *sim) {
  const sf_particles *p = &sim->p;
  double u = 0.0;
  for (int x = 0; x < 2; x++) {
    const sf_nbr_list nl = x ? sf_nbr_extra_pairs(sim->nbr) : sf_nbr_pairs(sim->nbr);
    size_t row = 0;
    for (size_t k = 0; k < nl.nent; k++) {
      uint32_t j;
      const int32_t i = sf_nbr_owner(&nl, k, &row);
      const double delta = entry_overlap(p, &nl, k, i, &j);
      const double im = p->invm[i] + p->invm[j];
      if (delta <= 0.0 || im == 0.0) continue;
      const sf_pairp *pp = &sim->pairp[p->species[i]][p->species[j]];
      const double kn = pp->kfac / im;
      const sf_spring *h = nl.hist + 3 * k;
      u += 0.5 * kn * delta * delta +
           0.5 * pp->kt * kn * ((double)h[0] * h[0] + (double)h[1] * h[1] + (double)h[2] * h[2]);
    }
    const sf_nbr_wlist wl = x ? sf_nbr_extra_walls(sim->nbr) : sf_nbr_wall_list(sim->nbr);
    for (size_t k = 0; k < wl.n; k++) {
      const int32_t i = wl.wi[k];
      int inside;
      const double d = sf_wall_distance(&sim->walls[wl.ww[k]], p->x[i], p->y[i], p->z[i], &inside);
      const double delta = p->r[i] - d;
      if (!inside || delta <= 0.0 || p->invm[i] == 0.0) continue;
      const sf_pairp *pp = &sim->wallp[wl.ww[k]];
      const double kn = pp->kfac * p->m[i];
      const sf_spring *h = wl.wh + 3 * k;
      u += 0.5 * kn * delta * delta +
           0.5 * pp->kt * kn * ((double)h[0] * h[0] + (double)h[1] * h[1] + (double)h[2] * h[2]);
    }
  }
  return u;
}

size_t sf_sim_bytes(const sf_sim *sim) {
  return sim->p.cap * sf_particles_bytes_per() + sf_nbr_bytes(sim->nbr) + sim->kin32.cap * 12 * sizeof(float);
}

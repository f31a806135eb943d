/* Freezing the deep deposit of a bounded heap (opt-in: [heap] freeze_depth; docs/heap.md
 * "Freezing the deposit").
 *
 * In a bounded heap only a layer of a few delta below the free surface flows; the deposit under
 * it grows at the rise velocity and, below a few delta, barely creeps (the streamwise velocity
 * decays as 10^(-z/delta) with depth in the flowing layer, the paper's exponential profile with
 * k = ln 10, and creep below it decays further). Yet every particle of the deposit costs its
 * contacts' force evaluations each step, and at the paper's W = 200 d_l the deposit holds most
 * of the particles. Freezing fixes such particles as the sticking base fixes the first layer:
 * they keep their place, become infinitely heavy, and their pairs with one another leave the
 * neighbour list; a moving particle still feels them as rough fixed spheres. This changes the
 * physics below the freeze depth (no creep there), nothing in the flowing layer when the depth is
 * a few delta: that is what docs/validation.md checks against unfrozen runs.
 *
 * Algorithm: at each surface sample (every surf_every steps), for every free particle i with
 * a sampled surface height h(x_i) (bins where the tracker found none are skipped): frozen when
 * z_i + r_i < h(x_i) - freeze_depth and |v_i| < freeze_speed. The decision depends on the
 * particles and the checkpointed surface history only, so a run is still bitwise independent of
 * the thread count and of restarts. A frozen particle is never released (the heap only grows
 * above it). */
#include <math.h>

#include "heap_internal.h"

sf_status sf_heap_freeze(sf_heap *h, sf_sim *sim) {
  const sf_heap_config *hc = &h->cfg;
  if (!(hc->freeze_depth > 0) || h->surf_every <= 0 || sim->step % h->surf_every != 0) return SF_OK;
  if (h->surf->nsamp == 0) return SF_OK;
  sf_particles *p = &sim->p;
  const double v2max = hc->freeze_speed * hc->freeze_speed;
  int64_t nf = 0;
  for (size_t i = 0; i < p->n; i++) {
    if (p->flags[i] & SF_PFLAG_FIXED) continue;
    const double hs = sf_surface_height(h->surf, p->x[i]);
    if (!(p->z[i] + p->r[i] < hs - hc->freeze_depth)) continue; /* also false for NaN: no surface there */
    if (!(p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i] < v2max)) continue;
    sf_particle_set_fixed(p, i);
    nf++;
  }
  if (nf > 0) {
    h->frozen += nf;
    sim->need_rebuild = 1;
  }
  return SF_OK;
}

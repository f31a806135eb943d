/* segflux neighbour search: linked cells with per-species stencils, a half Verlet list with
 * a skin, contact history carried across rebuilds, and the slab decomposition that makes the
 * OpenMP force loop race-free and independent of the thread count. See src/nbr/nbr.c.
 *
 * The neighbour state (struct sf_nbr) is private to src/nbr; the force loop and diagnostics
 * read it through the views below (sf_nbr_pairs, sf_nbr_wall_list, sf_nbr_slab_view), which
 * point into the state and stay valid until the next build. A rebuild is two calls around
 * the particle store's own permutation (src/dem/sim.c, sf_sim_rebuild):
 *   sf_nbr_sort(nb, p, box, &ord);              (grids, stencils, the cell order)
 *   sf_particles_permute(p, ord.perm, ord.n);   (dem: particles in cell order, lost dropped)
 *   sf_nbr_build(nb, p, box, walls, nwalls);    (cell lists, slabs, pair and wall lists) */
#ifndef SEGFLUX_NBR_H
#define SEGFLUX_NBR_H

#include <stdint.h>

#include "segflux/dem.h"

#define SF_NBR_CODE_SHIFT 27
#define SF_NBR_INDEX_MASK ((1u << SF_NBR_CODE_SHIFT) - 1u)
#define SF_NBR_MAX_PARTICLES ((size_t)SF_NBR_INDEX_MASK)

/* One component of a tangential spring as the lists, tables and checkpoints store it: single
 * precision (docs/precision.md). The contact laws read it, compute in double (single with
 * precision = mixed) and round the new spring once as they store it. 12 bytes per list entry
 * instead of 24: the largest item of the memory per particle after the particles themselves. */
typedef float sf_spring;

/* The simulation box as the neighbour search sees it, and the number of species. */
typedef struct sf_nbr_box {
  double lo[3], hi[3]; /* m */
  int periodic[3];
  int nspecies; /* species defined (some may have no particles yet) */
} sf_nbr_box;

/* The cell order of a sort: new index -> old index for the n particles kept; the particles
 * outside a non-periodic side of the box (or not finite) are dropped and counted. */
typedef struct sf_nbr_order {
  const int32_t *perm; /* n entries, owned by the neighbour state */
  size_t n;            /* particles kept */
  size_t nlost;        /* particles dropped */
  int64_t lost_species[SF_MAX_SPECIES];
  void *scratch; /* NULL, or room for 8 bytes per kept particle that the caller may use
                    until sf_nbr_build (the old spring array, dead in between) */
} sf_nbr_order;

/* The half pair list: entries of particle i < n are [off[i], off[i+1]); entry k packs the
 * neighbour index (jl[k] & SF_NBR_INDEX_MASK) and the periodic image code (jl[k] >>
 * SF_NBR_CODE_SHIFT), d = x_i - x_j - shift[code]; hist holds the tangential spring (3 per entry)
 * and tflag whether the pair touched at the last force evaluation (0 implies a zero spring).
 * The owner i of entry k is its row (sf_nbr_owner); li is NULL there. The extra list of the
 * re-listed particles (sf_nbr_extra_pairs) is one row with several owners, in li[k]. */
typedef struct sf_nbr_list {
  size_t n;    /* particles covered: those present at the last build */
  size_t nent; /* entries */
  const int32_t *off;
  const uint32_t *jl;
  const int32_t *li;
  sf_spring *hist;
  uint8_t *tflag;
  const double (*shift)[3]; /* 27 image offsets, m */
  int periodic;             /* 0: no periodic axis, every image code is 13 (no shift) */
} sf_nbr_list;

/* The owner of entry k of a view: li[k] when the view has li, else the row of k, searched
 * from *row on (visit the entries in increasing order, *row starting at 0). */
static inline int32_t sf_nbr_owner(const sf_nbr_list *nl, size_t k, size_t *row) {
  if (nl->li) return nl->li[k];
  while ((size_t)nl->off[*row + 1] <= k) (*row)++;
  return (int32_t)*row;
}

/* The wall candidate list, sorted by particle: particle wi[k] and wall ww[k], spring wh. */
typedef struct sf_nbr_wlist {
  size_t n;
  const int32_t *wi;
  const uint8_t *ww;
  sf_spring *wh;
} sf_nbr_wlist;

/* The x-slabs of the race-free force loop: slab s holds particles [start[s], start[s+1]) and
 * wall entries [wstart[s], wstart[s+1]); contacts, wcontacts (one per slab) and wallf
 * (SF_MAX_WALLS x 3 per slab) are the force loop's per-slab results. */
typedef struct sf_nbr_slabs {
  int n;
  const int32_t *start, *wstart;
  int64_t *contacts, *wcontacts;
  double *wallf;
} sf_nbr_slabs;

sf_status sf_nbr_create(sf_nbr **out, double skin);
void sf_nbr_destroy(sf_nbr **nb);
void sf_nbr_set_skin(sf_nbr *nb, double skin);
/* Phase 1 of a rebuild: compact the contact history, choose the grids and stencils from the
 * particles' radii and extent, and sort the particles by cell (x-major). Positions on periodic
 * axes must already be wrapped into [lo, hi). */
sf_status sf_nbr_sort(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, sf_nbr_order *ord);
/* Phase 2: with the particles permuted into the order of the last sf_nbr_sort, build the
 * per-species cell lists, the slabs, the half list and the wall list, carrying every spring
 * over through the sort permutation, and reset the displacement tracker. */
sf_status sf_nbr_build(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls);

/* Views for the force loop and diagnostics (valid until the next build). */
sf_nbr_list sf_nbr_pairs(sf_nbr *nb);
sf_nbr_wlist sf_nbr_wall_list(sf_nbr *nb);
sf_nbr_slabs sf_nbr_slab_view(sf_nbr *nb);
size_t sf_nbr_nbuilt(const sf_nbr *nb);  /* particles covered by the lists */
size_t sf_nbr_entries(const sf_nbr *nb); /* pair list entries */
/* The rebuild criterion (adaptive skin, src/nbr/nbr_adaptive.c): particle i < n of the last
 * build may move sqrt(lim2[q[i]]) from its position then, a particle added since sqrt(lim2[0])
 * (lim2[0] = (skin/2)^2). Each step notes the largest |x - x0|^2 - lim2 (sf_nbr_note_excess);
 * sf_nbr_expired says whether it went above 0, i.e. the lists must be rebuilt. */
typedef struct sf_nbr_limits {
  size_t n;
  const uint8_t *q;
  const double *lim2; /* 256 entries, m^2 */
} sf_nbr_limits;
sf_nbr_limits sf_nbr_limits_view(const sf_nbr *nb);
void sf_nbr_note_excess(sf_nbr *nb, double e);
int sf_nbr_expired(const sf_nbr *nb);
/* In-place re-listing (src/nbr/nbr_relist.c): particles who[0..n) (ascending, each beyond its
 * half-skin after a drift, all from the last build) get a new reference position and half-skin
 * and their missing pairs and wall candidates, in extra lists; *done = 0 (state to be discarded
 * by a rebuild, which the caller then does) when those lists are full. On success every
 * particle is within its budget again (sf_nbr_expired is 0). The extra lists' views cover
 * the same entries as sf_nbr_pairs and sf_nbr_wall_list do (extra pairs: one row, owners in
 * li); they are emptied by the next build. */
sf_status sf_nbr_relist(sf_nbr *nb, sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls,
                        const int32_t *who, size_t n, int *done);
sf_nbr_list sf_nbr_extra_pairs(sf_nbr *nb);
sf_nbr_wlist sf_nbr_extra_walls(sf_nbr *nb);
size_t sf_nbr_relisted_count(const sf_nbr *nb); /* particles re-listed since the last build */
/* Adaptive skin: a particle faster than fast_v (m/s) at a build gets a half-skin that grows
 * with its speed, up to hmax_factor x skin/2; hmax_factor <= 1 or fast_v <= 0: off, one skin
 * for all (the default). Call after sf_nbr_set_skin. */
void sf_nbr_set_fast(sf_nbr *nb, double fast_v, double hmax_factor);
double sf_nbr_fast_reach(const sf_nbr *nb); /* the largest per-particle skin, m */
size_t sf_nbr_nfast(const sf_nbr *nb);      /* fast particles at the last build */
size_t sf_nbr_bytes(const sf_nbr *nb);

/* 1 when a sphere of radius r at x keeps at least `clearance` from every particle and wall
 * (current positions; the cell grids of the last build, its fast particles and the particles
 * added since). */
int sf_nbr_is_clear(const sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls,
                    const double x[3], double r, double clearance);
/* The neighbour search's view of a simulation's box (bounds, periodic axes, species). */
sf_nbr_box sf_nbr_box_of(const sf_sim *sim);
/* The same for a simulation (its box, walls and particles). */
int sf_nbr_is_free(const sf_sim *sim, const double x[3], double r, double clearance);
/* Many free-space queries inside one box over one step (src/nbr/nbr_region.c: the heap feed's
 * placement tries): setup gathers, from the current positions, every particle that could keep
 * a sphere of cut r + clearance <= cutmax centred in [lo, hi] from being free; is_free then
 * answers as sf_nbr_is_free does (the same boolean), also for particles inserted since the
 * setup, and passes queries outside the box, or with a larger cut, to sf_nbr_is_free. Set up
 * again after anything but insertions changed the particles. */
typedef struct sf_nbr_region sf_nbr_region;
sf_status sf_nbr_region_create(sf_nbr_region **out);
void sf_nbr_region_destroy(sf_nbr_region **rg);
sf_status sf_nbr_region_setup(sf_nbr_region *rg, const sf_sim *sim, const double lo[3], const double hi[3],
                              double cutmax);
int sf_nbr_region_is_free(const sf_nbr_region *rg, const sf_sim *sim, const double x[3], double r, double clearance);
/* 1 when a particle added since the last build (not yet in any list) touches a particle or a
 * wall: the lists must then be rebuilt before the forces. Added particles have no
 * displacement limit; this test, run every step, is what keeps their contacts exact. */
int sf_nbr_added_touch(const sf_sim *sim);

/* Checkpoint section: the state of the last build (lists, springs, slabs, cell grids), as
 * length-prefixed blocks through put (which receives every byte in order). read_state parses
 * the same bytes from buf (len bytes available), validates every index against p, nspecies
 * and nwalls, and reports in *used how many it consumed; SF_EFORMAT when damaged. version is
 * the checkpoint file's format (4 to 6). */
sf_status sf_nbr_write_state(const sf_nbr *nb, void (*put)(void *ctx, const void *data, size_t n), void *ctx);
sf_status sf_nbr_read_state(sf_nbr *nb, const sf_particles *p, int nspecies, int nwalls, unsigned version,
                            const void *buf, size_t len, size_t *used);

#endif

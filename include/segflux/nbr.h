/* segflux neighbour search: linked cells with per-species stencils, a half Verlet list with
 * a skin, contact history carried across rebuilds, and the slab decomposition that makes the
 * OpenMP force loop race-free and independent of the thread count. See src/nbr/nbr.c. */
#ifndef SEGFLUX_NBR_H
#define SEGFLUX_NBR_H

#include <stdint.h>

#include "segflux/dem.h"

#define SF_NBR_CODE_SHIFT 27
#define SF_NBR_INDEX_MASK ((1u << SF_NBR_CODE_SHIFT) - 1u)
#define SF_NBR_MAX_PARTICLES ((size_t)SF_NBR_INDEX_MASK)

/* Cell grid of one species: cell edge at least 2 r_max + skin of that species. */
typedef struct sf_sgrid {
  int nc[3];
  double h[3], invh[3];
  int32_t *start; /* ncell + 1 offsets into idx */
  size_t startcap;
  int32_t *idx;   /* particle indices sorted by cell (points into sf_nbr.sidx) */
  float *pos;     /* their x, y, z, r at the build, packed (points into sf_nbr.spos) */
} sf_sgrid;

/* Per-chunk list buffer of the one-pass build (SF_NBR_CHUNK particles per chunk). */
#define SF_NBR_CHUNK 2048
typedef struct sf_nbr_chunk {
  uint32_t *j;
  size_t n, cap;
} sf_nbr_chunk;

struct sf_nbr {
  double skin;
  double h, inv_h;     /* cell edge, m */
  int nc[3];           /* cells per axis */
  double glo[3];       /* grid origin (box on periodic axes, particle extent on the others) */
  int nspec;
  size_t nkeys, keycap; /* cells x species */
  int32_t *cell_start; /* nkeys + 1 prefix over keys (cell-major, species-minor) */
  uint32_t *key;       /* per-particle sort key (scratch) */
  int32_t *perm;       /* new index -> old index after the last sort */
  void *scratch;       /* permutation scratch, 8 bytes per particle */
  size_t pcap;         /* capacity of key, perm, scratch */
  double rmax[SF_MAX_SPECIES];
  int reach[SF_MAX_SPECIES][SF_MAX_SPECIES];
  int search[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* species a lists pairs with b from its side */
  sf_sgrid sg[SF_MAX_SPECIES];
  int32_t *sidx;
  float *spos;    /* 4 floats per particle, in sidx order, during a build only */
  int spos_owned; /* 0 when spos borrows the (dead) spring array */
  double fmargin; /* cutoff margin covering the float rounding of spos */
  size_t sidxcap;
  int nst[SF_MAX_SPECIES][SF_MAX_SPECIES];
  int16_t *st[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* stencil offsets, 3 per cell */
  int nrow[SF_MAX_SPECIES][SF_MAX_SPECIES];
  int16_t *row[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* the stencil as z-rows: ox, oy, oz_lo, oz_hi */
  /* half neighbour list: entries of particle i are off[i] .. off[i+1]-1; each entry packs the
   * neighbour index (low 27 bits) and the periodic image code (high 5 bits); hist holds the
   * tangential spring, 3 doubles per entry. */
  int32_t *off;
  size_t offcap;
  uint32_t *jl;
  int32_t *li;    /* the particle i of each entry (the flat force scan runs across particles) */
  uint8_t *lp;    /* the entry's species pair, SF_MAX_SPECIES * species[i] + species[j] */
  double *hist;
  uint8_t *tflag; /* 1 when the pair touched at the last force evaluation; 0 implies hist = 0,
                   * so the force loop clears a spring only when a contact ends */
  size_t nent, entcap;
  double shift[27][3]; /* image offsets: d = x_i - x_j - shift[code] */
  /* slabs along x: particles [slab_start[s], slab_start[s+1]) */
  int nslab;
  int32_t *slab_start, *wslab_start;
  int slabcap;
  int64_t *slab_contacts, *slab_wcontacts;
  double *slab_wallf; /* nslab x SF_MAX_WALLS x 3 */
  /* wall candidate list, sorted by particle */
  int32_t *wi;
  uint8_t *ww;
  double *wh;
  size_t nw, wcap;
  sf_nbr_chunk *chunks;
  size_t nchunkcap;
  /* statistics */
  size_t nbuilt;    /* particles covered by off[] since the last build */
  double max_disp2; /* largest squared displacement since the build (updated by integrate) */
};

sf_status sf_nbr_create(sf_nbr **out, double skin);
void sf_nbr_destroy(sf_nbr **nb);
/* Wrap periodic positions, drop particles outside the box, sort by cell, rebuild the lists
 * and carry the contact history over. */
sf_status sf_nbr_build(sf_sim *sim);
/* Recompute the per-entry owners and species pairs (li, lp) from off, jl and the species,
 * after the list was restored from a checkpoint. */
sf_status sf_nbr_fill_owners(sf_sim *sim);
size_t sf_nbr_bytes(const sf_nbr *nb);
/* 1 when a sphere of radius r at x keeps at least `clearance` from every particle and wall
 * (current positions; uses the cell grids of the last build plus the particles added since). */
int sf_nbr_is_free(const sf_sim *sim, const double x[3], double r, double clearance);

#endif

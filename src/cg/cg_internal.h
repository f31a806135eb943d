/* Private to src/cg: the accumulator behind sf_cg and what its files share.
 *
 * Layout: per bin and per frame, NACC sums (species volumes, volume-weighted velocities and
 * fractional counts), accumulated in `nchunk` fixed particle chunks so that the sums do not
 * depend on the number of threads; per bin and over frames, NTIME sums from which every
 * averaged field is formed (cg_fields.c). */
#ifndef SEGFLUX_CG_INTERNAL_H
#define SEGFLUX_CG_INTERNAL_H

#include <stdio.h>

#include "segflux/cg.h"

#define SF_CG_PI 3.14159265358979323846

/* Per-frame sums of one bin, species i = 0, 1: V_i = sum_j V_ij, U_i = sum_j V_ij u_j,
 * W_i = sum_j V_ij w_j, N_i = sum_j V_ij / V_j. */
enum { SF_CG_A_V = 0, SF_CG_A_U = 2, SF_CG_A_W = 4, SF_CG_A_N = 6, SF_CG_NACC = 8 };
/* Sums over frames: the per-frame sums above, then WP_i = sum_t V_i,t (w_i,t - w_t). */
enum { SF_CG_T_WP = 8, SF_CG_NTIME = 10 };

/* Most particle chunks per frame (the accumulation's unit of parallel work). */
#define SF_CG_MAX_CHUNKS 64
/* Smallest chunk: below this many particles per chunk a frame uses fewer chunks. */
#define SF_CG_CHUNK_MIN 2048

typedef struct sf_cg_chunk_stats {
  double dsum[2];   /* sum of diameters per species */
  double rhosum[2]; /* sum of densities per species (where known) */
  long count[2], rhocount[2], ignored;
} sf_cg_chunk_stats;

struct sf_cg {
  sf_cg_params par;
  int have_grid;
  sf_cg_grid g;
  double dl;                /* d_l that set the defaults, m */
  double surf_dx, surf_dz, surf_phi_min, flow_frac;
  double phi_frame_max;     /* largest bin solid fraction of the last frame added */
  double *tsum;             /* nbins x SF_CG_NTIME */
  long *samples;            /* nbins */
  double *facc;             /* nchunk_cap x nbins x SF_CG_NACC, per-frame scratch */
  int nchunk_cap;
  long frames, skipped, ignored;
  double alpha_mean, alpha_m2, z0_sum; /* over frames (Welford mean and sum of squared deviations), rad, m */
  double dsum[2], rhosum[2];
  long dcount[2], rhocount[2];
  double t_first, t_last;
  /* block averages (sf_cg_set_blocks): cumulative tsum and samples at every block boundary */
  long block_frames;        /* 0: off */
  long nsnap, snap_cap;     /* snapshots taken (the first is all zeros, before any frame) */
  double *snap_tsum;        /* nsnap x nbins x SF_CG_NTIME */
  long *snap_samples;       /* nsnap x nbins */
};

/* Append the current time sums to the block snapshots (cg_blocks.c). */
sf_status sf_cg_block_snapshot(sf_cg *cg);
/* One CSV row per bin of cg's current sums (block >= 0: with a leading block column). */
void sf_cg_write_rows(FILE *fp, const sf_cg *cg, long block);
/* Validate parameters (SF_EINVAL naming the field). */
sf_status sf_cg_params_check(const sf_cg_params *p);
/* Metadata and resolved species description (mode, d, rho, d_s, R, R_D). */
void sf_cg_resolve_species(const sf_cg *cg, sf_cg_info *info);
/* Averaged mixture streamwise velocity of bin (k, m), NAN when empty. */
double sf_cg_umix(const sf_cg *cg, int k, int m);

#endif

/* segflux coarse-graining (the paper's section II.A; models.md section 3): particle frames
 * of a bounded heap are binned in quadrilateral bins that follow the free surface (x along
 * the fitted surface from the feed, z normal to it, z = 0 at the surface, the bins rising
 * with it), each particle contributing the exact part of its volume inside each bin. Per bin
 * and averaged over frames: volume concentrations c_i, volume-weighted species velocities
 * (u_i streamwise, w_i normal), the mixture velocity, the packing fraction, the shear rate by
 * backward difference and the segregation velocities w_p,i = w_i - w formed per frame.
 *
 * The input is a frame: the arrays of one instant, borrowed, never copied. In-situ the DEM's
 * particle arrays are pointed at directly; offline `segflux cg` fills frames from dump files
 * (include/segflux/dumpread.h). Nothing here depends on the DEM. Units SI; docs/cg.md. */
#ifndef SEGFLUX_CG_H
#define SEGFLUX_CG_H

#include <stddef.h>
#include <stdint.h>

#include "segflux/core.h"

/* One instant of a particle system, struct of arrays. The pointers are borrowed for the
 * duration of the call that receives the frame. Coordinates are those of the heap (docs/
 * heap.md): x along the box from the feed at x = 0, y spanwise, z up (gravity along -z). */
typedef struct sf_frame {
  size_t n;                   /* number of particles */
  double time;                /* s (NAN: unknown) */
  int64_t step;               /* time step (-1: unknown) */
  const double *x, *y, *z;    /* centres, m */
  const double *vx, *vy, *vz; /* velocities, m/s */
  const double *r;            /* radii, m */
  const uint8_t *species;     /* 0 = species 1 (the sinking one: small or heavy), 1 = species
                                 2; any other value leaves the particle out */
  const int64_t *id;          /* optional (NULL) */
  const double *mass;         /* optional (NULL), kg: gives the species densities */
  const double *density;      /* optional (NULL), kg/m^3: used when mass is NULL */
  double lo[3], hi[3];        /* box bounds, m (NAN: unknown; then particle extents are used) */
} sf_frame;

/* Empty frame: no particles, NULL arrays, time and box unknown. */
void sf_frame_init(sf_frame *f);

typedef enum sf_cg_mode {
  SF_CG_MODE_AUTO = 0, /* size unless the diameters agree within 5 % and the densities differ */
  SF_CG_MODE_SIZE,     /* species 1 small, species 2 large */
  SF_CG_MODE_DENSITY   /* species 1 heavy, species 2 light */
} sf_cg_mode;

/* Parameters. NAN means "choose": the defaults are stated at each field. */
typedef struct sf_cg_params {
  sf_cg_mode mode;
  double d1, d2;           /* mean diameters of species 1 and 2, m (NAN: measured) */
  double rho1, rho2;       /* densities, kg/m^3 (NAN: from mass or density, else unknown) */
  double d_s;              /* the smaller diameter written to the output (NAN: min(d1, d2)) */
  double q, c_inlet;       /* metadata only: 2D flow rate m^2/s, inlet concentration (NAN) */
  double bin_dx, bin_dz;   /* bin size along and normal to the surface (NAN: 3 d_l, 1.25 d_l,
                              d_l the larger of d1, d2, measured on the first frame if NAN) */
  double xi_lo, xi_hi;     /* bin range along the surface, m (NAN: covering the particles of
                              the first frame, edges at multiples of bin_dx) */
  double zeta_lo, zeta_hi; /* bin range normal to the surface, m, rounded outward to multiples
                              of bin_dz; zeta_lo <= -bin_dz, zeta_hi >= 0 (NAN: -24 bin_dz
                              (30 d_l), +2 bin_dz) */
  double y_lo, y_hi;       /* spanwise extent of the bins, m (NAN: the frame's box, else the
                              particles' extent) */
  double fit_x0, fit_x1;   /* lab x range of the fit of alpha, m (NAN: 15 % to 90 % of the box
                              or particle extent, leaving out the feed zone and the end wall) */
  double alpha_deg;        /* surface angle, degrees (NAN: fitted on every frame) */
  double surface_z0;       /* surface height above x = 0, m (NAN: fitted on every frame; a
                              finite value needs alpha_deg and fixes the frame completely) */
  double surf_dx;          /* surface profile bin width along x (NAN: 2 d_l) */
  double surf_dz;          /* slice thickness of the solid-fraction profile (NAN: 0.5 d_l) */
  double surf_phi_min;     /* solid fraction that counts as heap (NAN: 0.3) */
  double flow_frac;        /* flowing where u > flow_frac u_surface (NAN: 0.1) */
  double t_min;            /* frames with time < t_min are skipped (NAN: none) */
} sf_cg_params;

void sf_cg_params_default(sf_cg_params *p);

typedef struct sf_cg sf_cg;

/* Create a coarse-graining accumulator: validates p (SF_EINVAL with a message naming the
 * field), allocates nothing that depends on the frames (the grid is fixed by the first
 * frame). */
sf_status sf_cg_create(sf_cg **out, const sf_cg_params *p);
void sf_cg_destroy(sf_cg **cg);
/* Bin one frame and add it to the time averages. Fails (SF_EINVAL) on a frame without
 * particles, missing arrays, non-finite values or radii <= 0, and (SF_ENUMERIC) when the
 * free surface cannot be fitted; the averages are then unchanged. A frame before t_min is
 * skipped and counted. Uses the OpenMP threads; results do not depend on their number. */
sf_status sf_cg_add_frame(sf_cg *cg, const sf_frame *f);
/* Write the averaged fields as CSV (docs/cg.md: metadata lines, header, one row per bin),
 * atomically. Needs at least one frame. */
sf_status sf_cg_write_csv(const sf_cg *cg, const char *path);
/* Block averages for the bootstrap of `segflux fit --bootstrap` (docs/analysis.md): before the
 * first frame, ask for averages over every block_frames consecutive frames (0: off); then
 * sf_cg_write_blocks_csv writes the block table (the CSV schema with a leading `block` column and
 * `# block_frames`, one copy of the bins per complete block; an incomplete last block is left
 * out). SF_EINVAL after the first frame, or when no block is complete. */
sf_status sf_cg_set_blocks(sf_cg *cg, long block_frames);
sf_status sf_cg_write_blocks_csv(const sf_cg *cg, const char *path);
/* Write the fields as a legacy VTK STRUCTURED_GRID (binary), one cell per bin, placed in the
 * lab frame at the mean surface of the frames, atomically. */
sf_status sf_cg_write_vtk(const sf_cg *cg, const char *path);
/* The accumulator's whole state, tagged with the DEM step it belongs to (src/cg/cg_state.c):
 * written next to a run's checkpoint, read back on --resume into a fresh accumulator made
 * with the same parameters; a state of another step or layout is refused. */
sf_status sf_cg_state_write(const sf_cg *cg, const char *path, int64_t step);
sf_status sf_cg_state_read(sf_cg *cg, const char *path, int64_t step);

/* The bin grid (after the first frame): bin (k, m), k = 0..nx-1 along the surface, m =
 * 0..nz-1 upward, covers [xi0 + k dx, xi0 + (k+1) dx] x [y0, y1] x [zeta0 + m dz, ...]. */
typedef struct sf_cg_grid {
  int nx, nz;
  double xi0, zeta0, dx, dz, y0, y1;
} sf_cg_grid;

/* The averaged fields of one bin (the CSV row). NAN where undefined (no particles of the
 * species, or no bin below for gammadot). */
typedef struct sf_cg_bin {
  double x, z;          /* bin centre in the surface frame, m */
  double c[2];          /* volume concentrations */
  double u[2], w[2];    /* species velocities along / normal to the surface, m/s */
  double umix, wmix;    /* mixture velocity u = sum c_i u_i, w = sum c_i w_i, m/s */
  double phi;           /* packing fraction (particle volume / bin volume, mean over frames) */
  double gammadot;      /* du/dz by backward difference, 1/s */
  double wp[2];         /* segregation velocities w_p,i = w_i - w formed per frame, m/s */
  int flowing;          /* 1 where u > flow_frac times the column's surface velocity */
  long samples;         /* frames with particle volume in the bin */
  double n[2];          /* mean number of particles (each counted by its volume fraction) */
} sf_cg_bin;

/* Summary of what was accumulated. */
typedef struct sf_cg_info {
  long frames;          /* frames averaged */
  long skipped;         /* frames before t_min */
  long ignored;         /* particles (summed over frames) with a species other than 0 or 1 */
  sf_cg_mode mode;      /* resolved (never AUTO once a frame was added) */
  double d[2], rho[2];  /* diameters and densities used for the metadata (NAN: unknown) */
  double d_s, R, R_D;   /* smaller diameter, d_l/d_s, rho_h/rho_l */
  double alpha_deg;     /* mean surface angle over the frames */
  double alpha_sd_deg;  /* its standard deviation over the frames */
  double z0_mean;       /* mean surface height above x = 0, m */
  double t_first, t_last; /* times of the first and last frame averaged (NAN: unknown) */
  double phi_frame_max;   /* largest bin solid fraction of the last frame added (> 1: implausible data) */
} sf_cg_info;

sf_status sf_cg_grid_get(const sf_cg *cg, sf_cg_grid *g);           /* SF_EINVAL before a frame */
sf_status sf_cg_bin_get(const sf_cg *cg, int k, int m, sf_cg_bin *b); /* SF_EINVAL out of range */
void sf_cg_info_get(const sf_cg *cg, sf_cg_info *info);

/* Exact volume of the sphere of centre c and radius r inside the box lo..hi (closed form:
 * inclusion-exclusion over the box faces down to the volume of a ball corner cut by three
 * perpendicular planes; docs/cg.md). 0 for an empty box. */
double sf_cg_sphere_box_volume(const double c[3], double r, const double lo[3], const double hi[3]);

/* The same with the box given relative to the centre: [ax0, ax1] x [ay0, ay1] x [az0, az1]. */
double sf_cg_ball_box(double r, double ax0, double ax1, double ay0, double ay1, double az0, double az1);

/* Free surface of one frame: height profile h(x) in bins along x and the least-squares line
 * h = z0 - tan(alpha) x over the fit range. */
typedef struct sf_cg_surface_params {
  double dx, dz;        /* profile bin width and slice thickness, m (> 0) */
  double smooth;        /* thickness of the window the solid fraction is averaged over, m
                           (one large diameter; <= dz: none) */
  double phi_min;       /* solid fraction that counts as heap, (0, 1) */
  double y0, y1;        /* spanwise extent for the solid fraction (NAN: box, else particles) */
  double fit_x0, fit_x1; /* fit range (NAN: 15 % to 90 % of the extent) */
  double alpha_deg;     /* NAN: fit the slope; else only z0 is fitted */
} sf_cg_surface_params;

typedef struct sf_cg_surface {
  int nbins;            /* profile bins [x0 + k dx, x0 + (k+1) dx) */
  double x0, dx;
  double *h;            /* heights, m (NAN where no surface was found); owned */
  int nfit;             /* bins used by the fit */
  double fit_x0, fit_x1; /* the fit range used */
  double alpha;         /* surface angle, rad (positive: falling along +x) */
  double z0;            /* height of the fitted line at x = 0, m */
} sf_cg_surface;

/* Find the profile and fit the line; s is overwritten (free it with sf_cg_surface_free).
 * Species values are not used: every particle counts. SF_ENUMERIC when fewer than 3 bins
 * (1 with a fixed angle) of the fit range have a surface. */
sf_status sf_cg_surface_find(const sf_frame *f, const sf_cg_surface_params *p, sf_cg_surface *s);
void sf_cg_surface_free(sf_cg_surface *s);

#endif

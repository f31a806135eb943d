/* segflux continuum: the advection–diffusion–segregation (ADS) model of the bounded heap
 * (models.md sections 4 and 6; the paper's supplementary section; docs/continuum.md).
 *
 * One species concentration c is solved: the sinking species (small for size-bidisperse,
 * heavy for density-bidisperse mixtures), c_s or c_H; the rising species has 1 - c. In the
 * frame that rises with the heap, over the flowing layer 0 <= x <= L, -delta <= z <= 0,
 *
 *   dc/dt + d(u c)/dx + d(w c)/dz + d(Phi(c))/dz = d/dz (D dc/dz),
 *   Phi = c w_p = -gammadot Ssc c (1 - c) h(c)     (flux of the sinking species)
 *
 * with the exponential kinematics of Fan et al. (2013, 2014) (sf_ads_u, sf_ads_w) and
 * Ssc, h from the linear (Ssc = S, h = 1), quadratic (Ssc = d_s, h = A_l + B_l c) or
 * Savage-Lun (Ssc = d_s, h = R (w*_s - w*_l) of the paper's eqs. 1-3) segregation velocity. Units are SI throughout: m, s, kg; angles in radians.
 *
 * Lifecycle: sf_ads_create (defaults) -> fill par (or sf_ads_config_load) -> sf_ads_setup
 * (validates, allocates, precomputes) -> sf_ads_solve -> outputs -> sf_ads_destroy. */
#ifndef SEGFLUX_CONTINUUM_H
#define SEGFLUX_CONTINUUM_H

#include <stdio.h>

#include "segflux/analysis.h"
#include "segflux/core.h"

#define SF_ADS_PATH_LEN 4096

typedef enum { SF_ADS_SIZE = 0, SF_ADS_DENSITY = 1 } sf_ads_kind;
typedef enum { SF_ADS_SEG_NONE = 0, SF_ADS_SEG_LINEAR = 1, SF_ADS_SEG_QUADRATIC = 2, SF_ADS_SEG_SL = 3 } sf_ads_seg;
typedef enum { SF_ADS_X_UPWIND = 0, SF_ADS_X_TVD = 1 } sf_ads_xscheme;
typedef enum { SF_ADS_LIM_VANLEER = 0, SF_ADS_LIM_VANALBADA = 1 } sf_ads_limiter;
typedef enum { SF_ADS_Z_UPWIND = 0, SF_ADS_Z_HYBRID = 1 } sf_ads_zscheme;
typedef enum { SF_ADS_STEADY = 0, SF_ADS_TRANSIENT = 1 } sf_ads_mode;
/* Kinematics: the exponential profiles of Fan et al., or u and gammadot measured in a CG table
 * (kin_cg), made mass-consistent, w from continuity (src/continuum/ads_fromcg.c). */
typedef enum { SF_ADS_KIN_EXP = 0, SF_ADS_KIN_MEASURED = 1 } sf_ads_kin;

/* Model and grid parameters (docs/continuum.md lists each with its INI key and default). */
typedef struct sf_ads_params {
  /* heap kinematics */
  double L;       /* flowing-layer length, m */
  double delta;   /* flowing-layer depth, m */
  double q;       /* 2D volume feed rate, m^2/s */
  double alpha;   /* repose angle, rad: recorded in the outputs, not used by the equations */
  double k;       /* profile constant: u(-delta) = e^{-k} u(0); default ln 10 */
  sf_ads_kin kin; /* SF_ADS_KIN_EXP (default) or SF_ADS_KIN_MEASURED from kin_cg */
  char kin_cg[SF_ADS_PATH_LEN]; /* CG table of the measured kinematics (its L, delta are the layer's) */
  /* species */
  sf_ads_kind kind;
  double d_s, d_l;      /* size-bidisperse: small and large diameters, m */
  double d;             /* density-bidisperse: the common diameter, m */
  double rho_L, rho_H;  /* density-bidisperse: light and heavy densities, kg/m^3 */
  double c_inlet;       /* inlet concentration of the sinking species, [0, 1] */
  /* segregation velocity */
  sf_ads_seg seg;
  double C;             /* linear: S = C d ln R; 0 selects the default (0.26 size, 0.081 density) */
  double S;             /* linear: S in m, overrides C when > 0 */
  double A_l, B_l;      /* quadratic: coefficients of the rising species (large or light) */
  sf_sl_params sl;      /* Savage-Lun (size only): Ebar, M/N, k_av, k_LT, scale; default the paper's fit */
  int have_sl;          /* sl was given (keys or sl_fit): --compare adds Savage-Lun runs */
  /* diffusion */
  double C_D;           /* D = C_D gammadot dbar^2 (used when D == 0), default 0.042 */
  double D;             /* constant diffusion coefficient, m^2/s; 0 selects the C_D law */
  /* numerics */
  int nx, nz;           /* cells along x and z */
  sf_ads_xscheme xscheme;
  sf_ads_limiter limiter;
  sf_ads_zscheme zscheme;
  sf_ads_mode mode;
  double dt, t_end;     /* transient mode: time step and end time, s */
  double tol;           /* TVD sweeps: stop when max |change of c| < tol */
  int max_sweeps;
  char source[SF_ADS_PATH_LEN]; /* configuration file (metadata), "" when built in code */
} sf_ads_params;

struct sf_ads_work;

/* Diagnostics of measured kinematics: x0 of the layer in the CG's x, the range over the x-faces
 * of the factor that made the measured flux q (1 - x/L), faces that fell back to the
 * exponential profile. */
typedef struct sf_ads_kin_info {
  double x0, scale_min, scale_max;
  int fallback_faces;
} sf_ads_kin_info;

/* The solver and its results. Fields below par are written by setup and solve; read them,
 * do not change them. */
typedef struct sf_ads {
  sf_ads_params par;
  int ready;            /* setup done */
  /* derived at setup */
  double dx, dz;        /* cell sizes, m */
  double v_r;           /* rise velocity q/L, m/s */
  double R;             /* size ratio d_l/d_s or density ratio rho_H/rho_L */
  double dref;          /* d_s (size) or d (density), m */
  double Ssc;           /* segregation length: S (linear) or dref (quadratic), m; 0 for none */
  double A, B;          /* flux shape h = A + B c (linear: 1, 0; Savage-Lun: NAN, h tabulated) */
  double C_used;        /* the C actually used by the linear model */
  double Lambda, Pe;    /* S L/delta^2 and 2 q delta/(Dbar L) (docs/continuum.md) */
  sf_ads_kin_info kin;  /* measured kinematics only */
  /* solution: c[i*nz + j] is the cell average in column i (x), row j (j = 0 at z = -delta) */
  double *c;
  double *c_dep;        /* nx: deposited concentration, the outflow value at z = -delta */
  /* diagnostics of the last solve */
  double fed;           /* sinking-species volume flux fed at x = 0, m^2/s */
  double deposited;     /* sinking-species volume flux leaving through z = -delta, m^2/s */
  double out_end;       /* flux through x = L (zero: u = 0 there), m^2/s */
  double inventory;     /* sinking-species volume in the layer (per unit span), m^2 */
  double mass_rel_err;  /* steady: |fed - deposited - out_end| / fed; transient: the time-integrated balance */
  double c_min, c_max;
  int sweeps;           /* x-marching sweeps (steady) */
  double last_change;   /* max |change of c| in the last sweep or step */
  long steps;           /* transient steps taken */
  double t;             /* transient: time reached, s */
  long newton_its;      /* Newton iterations over all column solves */
  double solve_seconds;
  struct sf_ads_work *w;
} sf_ads;

/* Called after every transient step (may be NULL); a non-OK return stops the solve. */
typedef sf_status (*sf_ads_step_fn)(const sf_ads *a, void *ctx);

void sf_ads_params_default(sf_ads_params *p);
sf_status sf_ads_create(sf_ads **out);
sf_status sf_ads_setup(sf_ads *a);
/* Steady (marching in x) or transient (backward Euler in pseudo-time) as par.mode says. */
sf_status sf_ads_solve(sf_ads *a, sf_ads_step_fn fn, void *ctx);
sf_status sf_ads_solve_steady(sf_ads *a);
sf_status sf_ads_solve_transient(sf_ads *a, sf_ads_step_fn fn, void *ctx);
void sf_ads_destroy(sf_ads **pa);

/* Kinematics (models.md section 6), valid after setup. */
double sf_ads_u(const sf_ads *a, double x, double z);
double sf_ads_w(const sf_ads *a, double z);
double sf_ads_gammadot(const sf_ads *a, double x, double z);
/* D at shear rate gammadot and concentration c of the sinking species, m^2/s. */
double sf_ads_diffusivity(const sf_ads *a, double gammadot, double c);
/* Segregation velocities of the sinking (negative) and rising (positive) species, m/s. */
void sf_ads_wp(const sf_ads *a, double gammadot, double c, double *wp_sink, double *wp_rise);

/* Closed 1D column of depth h under a uniform shear rate: zero flux at both ends, mean
 * concentration c_mean, the same z discretisation as the heap (par.zscheme, par.seg,
 * diffusion law). nsteps == 0: the steady profile (Newton with the mass constraint);
 * nsteps > 0: backward Euler from the uniform state for nsteps steps of dt. c has nz cells,
 * c[0] at the bottom. par needs only the species, segregation, diffusion and zscheme. */
sf_status sf_ads_column_solve(const sf_ads_params *par, int nz, double h, double gammadot, double c_mean,
                              double dt, long nsteps, double *c);

/* INI configuration (docs/continuum.md). Errors name the file, line, section and key and
 * the accepted range. Starts from sf_ads_params_default. */
sf_status sf_ads_config_load(const char *path, sf_ads_params *p);
/* Quadratic coefficients from a fit.json ({"quadratic": {"A_l": .., "B_l": ..}}). */
sf_status sf_ads_fit_load(const char *path, double *A_l, double *B_l);
/* Savage-Lun parameters from an sl_fit.json (`segflux sl --fit`): the per-ratio fit at R when
 * the file has one (*R_used = that R), else the global fit (*R_used = NAN). */
sf_status sf_ads_slfit_load(const char *path, double R, sf_sl_params *p, double *R_used);

/* A deposition profile c(x) (for example from DEM): CSV with '#' comments, a header naming
 * the columns x and one of c_s, c_H, c_dep or c. */
typedef struct sf_ads_profile {
  int n;
  double *x, *c;
  char path[SF_ADS_PATH_LEN];
} sf_ads_profile;
sf_status sf_ads_profile_read(const char *path, sf_ads_profile *p);
void sf_ads_profile_free(sf_ads_profile *p);
/* Kinematics measured from a coarse-graining CSV of a DEM run (src/continuum/ads_fromcg.c):
 * sets L, delta and, where the file gives them, q, alpha and c_inlet; dep (may be NULL)
 * receives the DEM deposition profile (c1 at the bottom of the flowing layer). */
sf_status sf_ads_from_cg(const char *path, sf_ads_params *p, sf_ads_profile *dep);
/* Measured kinematics from p->kin_cg on p's grid: Qx ((nx+1) x nz x-face volume fluxes), wq
 * (nx x (nz+1): w dx at the z-faces of each column), gzc (nx x (nz+1): gammadot there). */
sf_status sf_ads_kin_measured(const sf_ads_params *p, double *Qx, double *wq, double *gzc, sf_ads_kin_info *info);
/* Cell-centre u, w, gammadot of cell (i, j) of the kinematics the solver uses (either kind). */
void sf_ads_cell_kin(const sf_ads *a, int i, int j, double *u, double *w, double *gd);
/* Difference between the model's deposition (linearly interpolated at the profile's x in
 * [dx/2, L - dx/2]) and the profile: mean and max absolute difference over n_used points. */
sf_status sf_ads_profile_diff(const sf_ads *a, const sf_ads_profile *p, double *l1, double *linf, int *n_used);

/* Outputs (all written atomically). name_c is "c_s" or "c_H". */
const char *sf_ads_cname(const sf_ads *a);
sf_status sf_ads_write_field_csv(const sf_ads *a, const char *path);
sf_status sf_ads_write_vtk(const sf_ads *a, const char *path);
sf_status sf_ads_write_deposition_csv(const sf_ads *a, const char *path);
sf_status sf_ads_write_summary_json(const sf_ads *a, const char *path);
/* Field CSV, VTK, deposition CSV, summary.json and, when plot != 0, gnuplot scripts and
 * PNGs (field.png, deposition.png) in dir; dem may be NULL. */
sf_status sf_ads_write_outputs(const sf_ads *a, const char *dir, int plot, const sf_ads_profile *dem);
/* Run gnuplot on script (a file name inside dir) with dir as working directory. When
 * gnuplot is missing (or SEGFLUX_GNUPLOT names a missing program) warn, set *ran = 0 and
 * return SF_OK. */
sf_status sf_ads_gnuplot(const char *dir, const char *script, int *ran);

/* The paper's comparison: c_inlet 0.2, 0.5, 0.8, each with the linear and the quadratic
 * segregation velocity (steady), and Savage-Lun too when base->have_sl. base must have A_l
 * and B_l set (model quadratic or the keys given). Writes dir/cin<c>_<model>/ outputs,
 * dir/compare_deposition.csv, dir/compare_summary.csv and the figure compare.png. dem[k]
 * (k = 0, 1, 2 for 0.2, 0.5, 0.8) may be NULL; when given, the model-to-DEM differences are
 * added. rows receives *nrows (6 or 9) rows, c_inlet-major. */
#define SF_ADS_COMPARE_MAX 9
typedef struct sf_ads_compare_row {
  double c_inlet;
  int model;             /* SF_ADS_SEG_LINEAR, SF_ADS_SEG_QUADRATIC or SF_ADS_SEG_SL */
  double mass_rel_err, c_dep_mean, c_dep_min, c_dep_max;
  double l1_vs_other, linf_vs_other; /* against the linear model at the same c_inlet (the linear
                                        row: against the quadratic) */
  double l1_vs_dem, linf_vs_dem;     /* NAN without DEM */
  double seconds;
} sf_ads_compare_row;
sf_status sf_ads_compare(const sf_ads_params *base, const char *dir, const sf_ads_profile *const dem[3], int plot,
                         sf_ads_compare_row rows[SF_ADS_COMPARE_MAX], int *nrows);

/* Grid convergence: refine along 'x' (nz fixed) or 'z' (nx fixed) from base's grid by
 * factors 2^l, l = 0..levels-1, against a reference refined by 2^(levels-1+ref_extra).
 * Errors are mean absolute differences of the field (reference cell-averaged onto each
 * grid) and of the deposition profile; order[l] = log2(err[l-1]/err[l]) (order[0] = NAN). */
#define SF_ADS_CONV_MAX 8
typedef struct sf_ads_conv {
  char axis;
  int levels, ref_n;
  int n[SF_ADS_CONV_MAX];
  double err_field[SF_ADS_CONV_MAX], err_dep[SF_ADS_CONV_MAX];
  double order_field[SF_ADS_CONV_MAX], order_dep[SF_ADS_CONV_MAX];
  double mass_rel_err[SF_ADS_CONV_MAX], seconds[SF_ADS_CONV_MAX];
} sf_ads_conv;
sf_status sf_ads_convergence(const sf_ads_params *base, char axis, int levels, int ref_extra, sf_ads_conv *out);
sf_status sf_ads_write_convergence_csv(const sf_ads_conv *cv, const sf_ads_params *base, const char *path);

#endif

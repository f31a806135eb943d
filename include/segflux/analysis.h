/* segflux analysis: segregation velocity and flux from coarse-graining CSV files (issue 5).
 *
 * Reads the CSV tables written by `segflux cg` (or by any tool that writes the same schema,
 * docs/analysis.md), keeps the flowing-layer bins, and fits the segregation velocity
 *
 *   linear     (Fan et al. 2014)   w_p,i / (d_s gammadot) = +- S' (1 - c_i),       S = S' d_s
 *   quadratic  (the paper, WPoly)  w_p,i / (d_s gammadot) = +- [A_i + B_i (1 - c_i)] (1 - c_i)
 *
 * by bisquare-robust least squares, derives the cubic fluxes Phi_i = w_p,i c_i, the peak
 * concentration c_s,peak and the Gajjar-Gray parameters, and evaluates and fits the
 * Savage-Lun kinetic-sieving model (the paper's eqs. 1-3). Nothing here depends on the DEM.
 *
 * Species and signs. Species 1 is the sinking one (small in size-bidisperse mixtures, heavy in
 * density-bidisperse ones), species 2 the rising one (large, light). Measured velocities keep
 * their sign (species 2 up, +; species 1 down, -); the fitted coefficients are magnitudes:
 * w_p,2 = + d_s gammadot [A_l + B_l (1 - c_2)](1 - c_2), w_p,1 = - d_s gammadot [A_s + B_s
 * (1 - c_1)](1 - c_1). The subscripts l and s are kept in density mode (l = light, s = heavy),
 * so the continuum solver reads "quadratic": {"A_l", "B_l"} whatever the mode.
 *
 * Units: SI throughout (m, s, m/s, 1/s); every w_p is reported divided by d_s gammadot and
 * every flux divided by d_s gammadot, so both are dimensionless. */
#ifndef SEGFLUX_ANALYSIS_H
#define SEGFLUX_ANALYSIS_H

#include <stddef.h>
#include <stdio.h>

#include "segflux/core.h"

#define SF_ANALYSIS_PATH_LEN 1024
#define SF_ANALYSIS_MAX_BINS 1000 /* concentration bins: width >= 0.001 */

/* Smallest number of usable points per species for a fit (quadratic: 2 parameters). */
#define SF_ANALYSIS_MIN_POINTS 8

/* Linear reference coefficients: S = C d_s ln R (Schlick et al. 2015, C = 0.26, the paper's
 * supplement) and S_D = C_D d ln R_D (Xiao et al. 2016, C_D = 0.081, recalled: see
 * docs/analysis.md). */
#define SF_ANALYSIS_C_SIZE 0.26
#define SF_ANALYSIS_C_DENSITY 0.081

typedef enum sf_analysis_mode { SF_ANALYSIS_SIZE = 0, SF_ANALYSIS_DENSITY = 1 } sf_analysis_mode;

/* Regression weight of one bin (the paper's "representative data weighting", docs/analysis.md). */
typedef enum sf_analysis_weights {
  SF_ANALYSIS_W_UNIT = 0, /* every flowing bin counts once (default) */
  SF_ANALYSIS_W_COUNT,    /* the species' particle count in the bin, columns n1 / n2 */
  SF_ANALYSIS_W_SAMPLES   /* the bin's number of averaged samples, column samples */
} sf_analysis_weights;

typedef struct sf_analysis_opts {
  double gammadot_min;         /* 1/s: bins with gammadot <= gammadot_min are dropped (0.1) */
  double gammadot_rel;         /* also drop bins with gammadot <= gammadot_rel x their column's largest (0: off) */
  sf_analysis_weights weights; /* SF_ANALYSIS_W_UNIT */
  int skip_nan;                /* 0: NaN in a used column of a flowing bin is an error; 1: skip, count */
  double bin_width;            /* width of the 1 - c_i averaging bins (0.02) */
  int linear_all;              /* 0: linear fit on c_inlet = 0.5 inputs only (the paper); 1: all data */
  double tune;                 /* bisquare tuning constant (4.685, 95 % efficiency) */
  double c_min;                /* a species with c_i <= c_min in a bin is treated as absent there (0) */
} sf_analysis_opts;

void sf_analysis_opts_default(sf_analysis_opts *o);

/* Why the default shear-rate threshold is what it is (recorded in fit.json; the evidence is the
 * threshold study in docs/analysis.md, examples/analysis/threshold.sh). */
#define SF_ANALYSIS_GAMMADOT_CHOICE                                                                              \
  "gammadot_min = 0.1 1/s (default: the paper's lowest shear rate), no relative threshold: raising either "  \
  "to 2 1/s or 0.1 of the column's largest moves A_l, B_l, S' and c_s,peak by less than one standard error "  \
  "and only drops bins; bins with large |w_p/(d_s gammadot)| get small bisquare weights "  \
  "(threshold study in docs/analysis.md, examples/analysis/threshold.sh)"


/* Metadata and bookkeeping of one CG file. */
typedef struct sf_analysis_file {
  char path[SF_ANALYSIS_PATH_LEN];
  sf_analysis_mode mode;
  char species1[16], species2[16]; /* "small"/"large" or "heavy"/"light" */
  double d1, d2, rho1, rho2;       /* m, kg/m^3 (NaN when not given) */
  double d_s;                      /* m: the smaller diameter, scale of w_p and Phi */
  double R, R_D;                   /* d_l/d_s and rho_h/rho_l */
  double q;                        /* m^2/s (NaN when not given) */
  double c_inlet;                  /* inlet concentration of species 1 (NaN when not given) */
  double bin_dx, bin_dz, alpha_deg;
  double block_frames;   /* frames per block of a block table (NaN: not given) */
  long frames;
  long rows;             /* data rows */
  long flowing;          /* rows with flowing = 1 */
  long kept;             /* flowing rows kept (gammadot above the threshold, finite values) */
  long skipped_gammadot; /* flowing rows with gammadot <= gammadot_min */
  long skipped_nan;      /* flowing rows with NaN in a used column (only with skip_nan) */
  long absent1, absent2; /* kept rows without species 1 (c1 = 0) or species 2 (c2 = 0) */
} sf_analysis_file;

/* ---- the CG table: one reader for the segflux-cg 1 format (src/analysis/an_table.c) ---- */
/* Known columns; a table holds those its header names (v[k] == NULL for the others). `block`
 * (optional) numbers the time blocks of a block table (one copy of the bins per block of
 * frames, docs/analysis.md "Bootstrap"). */
enum {
  SF_CGT_X, SF_CGT_Z, SF_CGT_C1, SF_CGT_C2, SF_CGT_U1, SF_CGT_U2, SF_CGT_W1, SF_CGT_W2, SF_CGT_U, SF_CGT_W,
  SF_CGT_PHI, SF_CGT_GD, SF_CGT_WP1, SF_CGT_WP2, SF_CGT_FLOWING, SF_CGT_SAMPLES, SF_CGT_N1, SF_CGT_N2,
  SF_CGT_BLOCK, SF_CGT_NCOL
};
extern const char *const sf_analysis_table_cols[SF_CGT_NCOL];
typedef struct sf_analysis_seen {
  int mode, d1, d2, d_s, R, R_D, rho1, rho2;
} sf_analysis_seen;
typedef struct sf_analysis_table {
  sf_analysis_file meta; /* metadata (rows = n; the counts of the fit are not filled here) */
  sf_analysis_seen seen; /* metadata keys present */
  size_t n, cap;         /* rows */
  int col[SF_CGT_NCOL];  /* field index in the header, -1 when absent */
  int nhead;             /* header fields */
  double *v[SF_CGT_NCOL];/* per row, NULL for absent columns */
  long *line;            /* source line of each row */
  long head_line, last_line;
} sf_analysis_table;
/* Read and check a whole CG table (version line, metadata types and ranges, header, every row:
 * numbers, flowing 0/1, concentrations in [0, 1] summing to 1, non-negative counts). Errors name
 * the file and line. A table without rows is returned with n = 0 (see sf_analysis_table_norows). */
sf_status sf_analysis_table_read(const char *path, sf_analysis_table **t);
void sf_analysis_table_destroy(sf_analysis_table **t);
/* SF_OK when t has rows, else the "no data rows" error naming the file and line. */
sf_status sf_analysis_table_norows(const sf_analysis_table *t);
/* strtod of a whole field: empty is NaN; returns 0 when the field is not a number. */
int sf_analysis_parse_number(const char *s, double *v);

/* Points of one analysis: one per kept flowing bin (struct of arrays). */
typedef struct sf_analysis_data {
  sf_analysis_mode mode;
  int nfiles, cap_files;
  sf_analysis_file *files;
  size_t n, cap;
  int *file;        /* index into files */
  int *group;       /* c_inlet group (0.. ngroups-1), files with equal c_inlet share one */
  double *ratio;    /* R (size) or R_D (density) of the point's file */
  double *c1;       /* concentration of species 1 (c_s or c_H); c_2 = 1 - c1 */
  double *gammadot; /* 1/s */
  double *y1, *y2;  /* w_p,1 / (d_s gammadot) (<= 0 for sinking), w_p,2 / (d_s gammadot); NaN if absent */
  double *wt1, *wt2;/* regression weights (0 when the species is absent) */
  double *x, *z;    /* bin centre (m), NaN when the file has no such column */
  int ngroups;
  double group_cin[64]; /* c_inlet of each group (NaN: not given) */
} sf_analysis_data;

sf_status sf_analysis_data_create(sf_analysis_data **d);
void sf_analysis_data_destroy(sf_analysis_data **d);

/* Read one CG CSV file and append its kept flowing bins to d. Columns are found by name
 * (extra columns are ignored); a missing column, a malformed number, NaN in a used column of a
 * flowing bin (unless o->skip_nan), an empty file, a file without data rows or without one
 * usable flowing bin are errors whose message names the file and line. The mode must match the
 * files already read. */
sf_status sf_analysis_read_cg(sf_analysis_data *d, const char *path, const sf_analysis_opts *o);
/* The same from a table already read (t->meta.path names it in messages). */
sf_status sf_analysis_add_table(sf_analysis_data *d, const sf_analysis_table *t, const sf_analysis_opts *o);

/* Copy the points whose ratio lies within rel_tol of ratio into a new data set (files kept). */
sf_status sf_analysis_data_subset(const sf_analysis_data *d, double ratio, double rel_tol, sf_analysis_data **out);

/* Distinct ratios (R or R_D) of d, sorted, equal within rel_tol; returns the count (<= max). */
int sf_analysis_data_ratios(const sf_analysis_data *d, double rel_tol, double *out, int max);

/* ---- block bootstrap (src/analysis/an_bootstrap.c, docs/analysis.md "Bootstrap") ---- */
/* Combine blocks sel[0..nsel) (repeats allowed; sel == NULL: every block once) of a block table
 * into one time-averaged table, as the CG averages frames. */
sf_status sf_analysis_blocks_combine(const sf_analysis_table *t, const int *sel, int nsel, sf_analysis_table **out);
#define SF_BOOT_NQ 7 /* A_l, B_l, A_s, B_s, cs_peak, phi_max, S_prime */
#define SF_BOOT_MAX_TABLES 64
extern const char *const sf_analysis_boot_names[SF_BOOT_NQ];
typedef struct sf_analysis_boot_opts {
  int n;              /* replicates (>= 20) */
  unsigned long seed; /* GSL mt19937 seed */
  int block;          /* block length in units; <= 0: automatic (Politis-White, AR(1) plug-in) */
  double level;       /* interval level, e.g. 0.9 */
} sf_analysis_boot_opts;
typedef struct sf_analysis_boot {
  int n, ok, failed, ntables, block, by_block; /* by_block: 1 time blocks, 0 x columns */
  unsigned long seed;
  double level;
  int units[SF_BOOT_MAX_TABLES];   /* resampling units per table */
  double rho[SF_BOOT_MAX_TABLES];  /* lag-1 autocorrelation of each table's unit series */
  double estimate[SF_BOOT_NQ], lo[SF_BOOT_NQ], hi[SF_BOOT_NQ], sd[SF_BOOT_NQ];
} sf_analysis_boot;
/* Circular block bootstrap of the fits of tabs[0..nt) (each resampled on its own). */
sf_status sf_analysis_bootstrap(const sf_analysis_table *const *tabs, int nt, const sf_analysis_opts *o,
                                const sf_analysis_boot_opts *bo, sf_analysis_boot *res);
/* The result as a JSON object; appended to an existing fit.json as "bootstrap". */
sf_status sf_analysis_boot_json(const sf_analysis_boot *b, FILE *f);
sf_status sf_analysis_boot_append(const char *fit_json, const sf_analysis_boot *b);

/* ---- averages in bins of 1 - c_i ---- */
typedef struct sf_analysis_bins {
  int nb;
  double width;
  /* species k = 0 (sinking), 1 (rising), bin b of 1 - c_i: [b w, (b + 1) w) */
  long *n[2];
  double *omc[2];      /* mean 1 - c_i of the points in the bin */
  double *y[2], *y_sem[2];     /* mean w_p,i/(d_s gammadot) (signed) and its standard error */
  double *phi[2], *phi_sem[2]; /* mean c_i w_p,i/(d_s gammadot) (signed) */
  /* sum of both species' fluxes in bins of c_1 (bins where both species are present) */
  long *nsum;
  double *c1sum, *sum, *sum_sem;
} sf_analysis_bins;

sf_status sf_analysis_bins_compute(const sf_analysis_data *d, double width, sf_analysis_bins *b);
void sf_analysis_bins_free(sf_analysis_bins *b);

/* ---- fit diagnostics ---- */

/* What a fit's result can be trusted for, worst first in the enum's order of severity:
 * converged inside its bounds and within SF_FIT_POOR_RATIO of the quadratic fit's residuals
 * (ok); residuals much larger than the quadratic's (poor: the model does not describe the data);
 * a parameter on a bound (at_bound: the optimum lies outside the allowed box, the values are
 * the box's edge, not a measurement); coefficients that make a species segregate the wrong way
 * somewhere in (0, 1) (unphysical); the iteration limit reached (not_converged). */
typedef enum sf_fit_state {
  SF_FIT_OK = 0,
  SF_FIT_POOR = 1,
  SF_FIT_AT_BOUND = 2,
  SF_FIT_UNPHYSICAL = 3,
  SF_FIT_NOT_CONVERGED = 4
} sf_fit_state;

#define SF_FIT_POOR_RATIO 1.5 /* rms (or median |residual|) over the quadratic fit's */

typedef struct sf_fit_check {
  sf_fit_state state;        /* the worst condition found */
  int converged;             /* 1 when every iteration of the fit ended before its limit */
  int n_at_bound;            /* parameters on a bound */
  double rms, mad;           /* rms and median |residual| of this model over all rows (plain) */
  double rms_quad, mad_quad; /* the same for the quadratic fit on the same rows */
  double rms_ratio, mad_ratio;
  char reason[400]; /* every condition found, in words ("" when ok) */
} sf_fit_check;

/* "ok", "poor", "at_bound", "unphysical", "not_converged" */
const char *sf_fit_state_name(sf_fit_state s);

/* Raise c->state to s (never lowers it) and append a sentence to c->reason. */
void sf_fit_check_add(sf_fit_check *c, sf_fit_state s, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* Fill the residual fields and flag SF_FIT_POOR when rms / rms_quad or mad / mad_quad exceeds
 * SF_FIT_POOR_RATIO. */
void sf_fit_check_residuals(sf_fit_check *c, double rms, double mad, double rms_quad, double mad_quad);

/* ---- regressions ---- */

/* One (robust) linear regression y = X c, p <= 3 coefficients. */
typedef struct sf_analysis_reg {
  int p;
  size_t n;           /* points */
  double c[3];        /* coefficients */
  double se[3];       /* standard errors, sqrt(diag cov) */
  double cov[3][3];   /* covariance (gsl_multifit_robust: sigma^2 (X^T W X)^-1) */
  double sigma;       /* robust residual scale */
  double rmse;        /* weighted root-mean-square residual */
  double rsq;         /* coefficient of determination */
  int iterations;     /* robust iterations */
  int converged;      /* 0 when the iteration limit was reached (estimate still returned) */
  long downweighted;  /* points whose final bisquare weight is below 0.5 */
  double ols_c[3], ols_se[3]; /* ordinary least squares on the same rows, for comparison */
} sf_analysis_reg;

/* Robust (bisquare, tuning constant tune) least squares of y against the columns of X
 * (row-major, n x p), rows scaled by sqrt(w) (w = NULL: unit weights). Also fills the OLS
 * coefficients. gsl_multifit_robust with gsl_multifit_robust_bisquare. */
sf_status sf_analysis_regress(const double *X, const double *y, const double *w, size_t n, int p, double tune,
                              sf_analysis_reg *out);

typedef struct sf_analysis_linear {
  int all;          /* 1: all inputs were used; 0: only c_inlet = 0.5 inputs */
  size_t n;         /* points (both species) */
  double S_prime, S_prime_se; /* S' of both species together */
  double S_prime_rise, S_prime_rise_se, S_prime_sink, S_prime_sink_se;
  double S, S_se;   /* S = S' d_s (m); d_s of the inputs (their mean if they differ) */
  double S_ref;     /* C d_s ln R (size) or C_D d ln R_D (density), m */
  double C_ref;     /* C used for S_ref */
  double C;         /* S' / ln(ratio): the measured coefficient */
  sf_analysis_reg reg;
  sf_fit_check check; /* filled by sf_analysis_fit_assess */
} sf_analysis_linear;

typedef struct sf_analysis_quad {
  sf_analysis_reg rise, sink; /* per species: c[0] = A, c[1] = B (magnitudes) */
  sf_analysis_reg joint;      /* both species with A_s = A_l + B_l, B_s = -B_l imposed */
  double A_l, B_l, A_s, B_s;  /* = rise.c[0], rise.c[1], sink.c[0], sink.c[1] */
  double A_s_pred, B_s_pred;  /* from the rising species: A_l + B_l, -B_l */
  double dA, dB, dA_se, dB_se;/* A_s - A_s_pred, B_s - B_s_pred and their standard errors */
  double cs_peak, phi_max;    /* maximiser and maximum of Phi_l(c_s) = c_s (1 - c_s)(A_l + B_l c_s) */
  double cs_peak_se, phi_max_se;
  double phi_half;            /* Phi_l at c_s = 0.5 */
  double cs_peak_sink, phi_max_sink; /* the same from the sinking species' coefficients */
  double beta, kappa, kappa_se;      /* Gajjar-Gray: beta/(d_s gammadot) = A_l, kappa = -B_l/A_l */
  double sum_max_abs, sum_rms;       /* measured Phi_1 + Phi_2 in c_1 bins: max |mean|, rms of means */
  sf_fit_check check;                /* convergence and sign (filled by sf_analysis_fit_quadratic) */
} sf_analysis_quad;

/* Linear fit on the c_inlet = 0.5 inputs (or all of d when o->linear_all or when no input has
 * c_inlet = 0.5; then lin->all = 1). */
sf_status sf_analysis_fit_linear(const sf_analysis_data *d, const sf_analysis_opts *o, sf_analysis_linear *lin);

/* Quadratic fits of both species on all of d; b (may be NULL) supplies the measured flux sum. */
sf_status sf_analysis_fit_quadratic(const sf_analysis_data *d, const sf_analysis_opts *o, const sf_analysis_bins *b,
                                    sf_analysis_quad *q);

/* Residuals of a quadratic (q) or linear (S', lin != NULL) model over every row of d, both
 * species, data weights: weighted rms and median |residual|. */
sf_status sf_analysis_residuals(const sf_analysis_data *d, const sf_analysis_quad *q, const sf_analysis_linear *lin,
                                double *rms, double *mad);

/* Compare the linear fit with the quadratic on all rows of d (lin->check), and log one warning
 * per fit whose state is not ok (the quadratic's check was filled by the fit itself). */
sf_status sf_analysis_fit_assess(const sf_analysis_data *d, sf_analysis_linear *lin, sf_analysis_quad *q);

/* Maximiser on [0, 1] of Phi(c) = c (1 - c)(A + B c), in closed form: the root in [0, 1] of
 * Phi'(c) = A + 2 (B - A) c - 3 B c^2 (c = 1/2 when B = 0). When Phi < 0 somewhere and > 0
 * nowhere, the maximiser of |Phi| is returned. */
void sf_analysis_flux_peak(double A, double B, double *c_peak, double *phi_max);

/* ---- Savage-Lun kinetic sieving model (the paper's eqs. 1-3) ---- */

#define SF_SL_EM 0.15470053837925153 /* E_m = 2/sqrt(3) - 1 */

typedef struct sf_sl_params {
  double Ebar;  /* mean void diameter ratio, (E_m, 1] */
  double MN;    /* M/N, [0.5, 2] */
  double kav;   /* k_av, [0.466, 0.765] */
  double klt;   /* k_LT (1) */
  int scale_ds; /* 0: w_p = d_l gammadot (...) as eq. (1) prints it; 1: d_s gammadot */
} sf_sl_params;

/* The paper's fit to all size ratios: Ebar = 0.477, M/N = 0.781, k_av = 0.466, k_LT = 1. */
void sf_sl_params_paper(sf_sl_params *p);
/* Savage and Lun's consistent set for five particles around a void: 0.701, 0.6, 0.712, 1. */
void sf_sl_params_sl88(sf_sl_params *p);
/* Bounds: Ebar in (E_m, 1], M/N in [0.5, 2], k_av in [0.466, 0.765]. */
sf_status sf_sl_params_check(const sf_sl_params *p);

typedef struct sf_sl_point {
  double eta;          /* number ratio small/large, (c_s/c_l) R^3 (inf at c_s = 1) */
  double G;            /* eq. (3) */
  double ws_star, wl_star; /* eq. (2) */
  double f;            /* w*_s - w*_l */
  double fac_s, fac_l; /* bracketed factors of eq. (1): -1/(1 + eta r^3), eta r^3/(1 + eta r^3) */
  double wp_s, wp_l;   /* w_p,i / (d_s gammadot) (signed: small down) */
  double phi_s, phi_l; /* c_i w_p,i / (d_s gammadot) */
} sf_sl_point;

/* Evaluate eqs. (1)-(3) at small-particle concentration cs in [0, 1] and size ratio R >= 1. The
 * terms are computed in terms of c_s and c_l (multiplying through by c_l), so c_s = 1 is finite. */
void sf_sl_eval(const sf_sl_params *p, double cs, double R, sf_sl_point *out);

/* Large-particle flux maximum over c_s in [0, 1] (grid of 400 intervals, then Brent). */
sf_status sf_sl_peak(const sf_sl_params *p, double R, double *cs_peak, double *phi_max);

/* Range of c_s,peak and Phi_max over the paper's parameter box (Ebar on ne points in
 * (E_m, 1], M/N on nm points in [0.5, 2], k_av on nk points in [0.466, 0.765]), k_LT = p->klt. */
typedef struct sf_sl_box {
  double cs_peak_min, cs_peak_max, phi_max_min, phi_max_max;
  sf_sl_params at_cs_min, at_cs_max, at_phi_min, at_phi_max;
} sf_sl_box;
sf_status sf_sl_box_scan(const sf_sl_params *p, double R, int ne, int nm, int nk, sf_sl_box *box);

typedef struct sf_sl_fit {
  sf_sl_params p;
  double se_Ebar, se_MN, se_kav; /* NaN when the parameter sits on a bound */
  int at_bound[3];               /* -1 lower, +1 upper, 0 inside */
  double cov[3][3];              /* covariance of (Ebar, M/N, k_av), delta method through the map */
  size_t n;                      /* points */
  double chisq, rmse;            /* weighted sum of squared residuals, sqrt(chisq / sum w) */
  int iterations, starts, robust;
  int status;                    /* GSL status of the best start */
  int irls_converged;            /* robust: the bisquare weights settled within 30 rounds (1 when plain) */
  sf_fit_check check;            /* convergence and bounds; residuals filled by sf_sl_write_fit */
} sf_sl_fit;

/* Fit {Ebar, M/N, k_av} (k_LT = p0->klt, scale as p0) to the points of d (both species, the
 * point's own ratio as R) by bounded nonlinear least squares (gsl_multifit_nlinear, trust
 * region Levenberg-Marquardt; the bounds through a logistic map of unbounded variables), from
 * several starts, keeping the best. robust = 1 iterates bisquare weights (IRLS). */
sf_status sf_sl_fit_data(const sf_analysis_data *d, const sf_analysis_opts *o, const sf_sl_params *p0, int robust,
                         sf_sl_fit *fit);

/* ---- output ---- */

/* Write DIR/fit.json, DIR/points.csv, DIR/binned.csv, DIR/binned_sum.csv, DIR/curves.csv and the
 * gnuplot scripts (run when plot != 0 and gnuplot is installed; a missing gnuplot is a
 * warning). DIR is created. */
sf_status sf_analysis_write_fit(const char *dir, const sf_analysis_data *d, const sf_analysis_opts *o,
                                const sf_analysis_bins *b, const sf_analysis_linear *lin, const sf_analysis_quad *q,
                                int plot);

/* Aggregate several fit directories (their fit.json) into DIR/aggregate.csv, aggregate.json,
 * flux_surface.csv and figures (A, B, c_s,peak against R; flux surface over (c, R)). */
sf_status sf_analysis_aggregate(const char *out, const char *const *dirs, int ndirs, int plot);

/* `segflux sl`: evaluate the model on a grid of c_s (nc points) and R (R_min..R_max, nR points)
 * and write DIR/sl_grid.csv, DIR/sl_peaks.csv (with the parameter-box ranges), sl.json, figures. */
sf_status sf_sl_write_grid(const char *dir, const sf_sl_params *p, double R_min, double R_max, int nR, int nc,
                           int plot);

/* `segflux sl --fit`: fit to all size ratios together and to each one, with the quadratic fit
 * of each ratio for comparison; writes DIR/sl_fit.json, sl_fit_curves.csv, sl_fit_binned.csv,
 * the grid of the global fit and figures. */
sf_status sf_sl_write_fit(const char *dir, const sf_analysis_data *d, const sf_analysis_opts *o,
                          const sf_sl_params *p0, int robust, int per_ratio, int plot);

/* Run gnuplot on DIR/SCRIPT ($SEGFLUX_GNUPLOT or gnuplot on PATH); missing or failing gnuplot is
 * a warning (*ran = 0), never an error. */
sf_status sf_analysis_gnuplot(const char *dir, const char *script, int *ran);

/* ---- A scale study's table (src/analysis/an_scale.c, issue 14 item 5) ----
 * results/scale-R2.2/table.csv (written by results/scale-R2.2/analyse): one row per heap length
 * W with the trio's fitted values and standard errors. sf_analysis_scale_offset fits each
 * quantity over the complete rows (all three c_inlet) as v = a + b/W, weighted by 1/se^2 with
 * the covariance scaled by max(1, chi^2/dof), the extrapolation of the analyse script, and says
 * how far the value at a heap length W is expected to lie from the value at W_ref (the paper's
 * 200 d_l): b (1/W - 1/W_ref) with its standard error. */
#define SF_ANALYSIS_SCALE_MAX_ROWS 64
#define SF_ANALYSIS_SCALE_MIN_W 3 /* complete heap lengths needed for the extrapolation */
typedef enum sf_analysis_scale_q {
  SF_SCALE_S_PRIME = 0,
  SF_SCALE_A_L,
  SF_SCALE_B_L,
  SF_SCALE_CS_PEAK,
  SF_SCALE_NQ
} sf_analysis_scale_q;
extern const char *const sf_analysis_scale_names[SF_SCALE_NQ]; /* the CSV column names */

typedef struct sf_analysis_scale {
  int n;
  double W[SF_ANALYSIS_SCALE_MAX_ROWS]; /* heap length in d_l */
  int cases[SF_ANALYSIS_SCALE_MAX_ROWS];
  double v[SF_ANALYSIS_SCALE_MAX_ROWS][SF_SCALE_NQ], se[SF_ANALYSIS_SCALE_MAX_ROWS][SF_SCALE_NQ];
} sf_analysis_scale;

typedef struct sf_analysis_scale_est {
  int row;            /* the row at W (within 1e-6), -1 when the study has none */
  double at_W, at_W_se; /* the study's value there (NaN without a row) */
  int nW;             /* complete heap lengths with a finite value */
  int ok;             /* 1 when the extrapolation was possible (nW >= SF_ANALYSIS_SCALE_MIN_W) */
  double at_ref, at_ref_se;  /* a + b/W_ref and its standard error */
  double offset, offset_se;  /* b (1/W - 1/W_ref): expected value at W minus value at W_ref */
} sf_analysis_scale_est;

/* Reads a scale study's table.csv: the columns W_dl, cases and, for each quantity, NAME and
 * NAME_se (nan allowed); rows whose W_dl is not a number (the "200 (extrapolated)" row) are
 * skipped. Errors name the file and line. */
sf_status sf_analysis_scale_read(const char *path, sf_analysis_scale *t);
sf_status sf_analysis_scale_offset(const sf_analysis_scale *t, sf_analysis_scale_q q, double W, double W_ref,
                                   sf_analysis_scale_est *e);

#endif

/* Continuum model analysis: grid-convergence studies and comparison of deposition profiles
 * (model against model, model against a DEM profile read from CSV).
 *
 * Convergence: the steady problem is solved on grids refined by 2 along one axis and on a
 * finer reference grid; since every refinement is by a power of two, the reference field is
 * restricted to each coarse grid by averaging the fine cells inside each coarse cell (exact
 * for finite-volume cell averages). Errors are mean absolute differences; the observed order
 * between two levels is log2 of the error ratio (Roache, Verification and Validation in
 * Computational Science and Engineering, 1998).
 *
 * Profiles: a CSV with '#' comment lines and a header row; the x column and one of c_s, c_H,
 * c_dep or c are used. The model's deposition (cell centres) is interpolated linearly at the
 * profile's positions inside [dx/2, L - dx/2]. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "segflux/continuum.h"

typedef struct conv_run {
  int nx, nz;
  double *c, *c_dep;
  double mass_rel_err, seconds;
} conv_run;

static sf_status run_grid(const sf_ads_params *base, int nx, int nz, conv_run *r) {
  sf_ads *a = NULL;
  SF_CHECK(sf_ads_create(&a));
  a->par = *base;
  a->par.nx = nx;
  a->par.nz = nz;
  a->par.mode = SF_ADS_STEADY;
  sf_status st = sf_ads_setup(a);
  if (st == SF_OK) st = sf_ads_solve_steady(a);
  if (st == SF_OK) {
    r->nx = nx;
    r->nz = nz;
    r->c = a->c;
    r->c_dep = a->c_dep;
    a->c = a->c_dep = NULL; /* keep the arrays */
    r->mass_rel_err = a->mass_rel_err;
    r->seconds = a->solve_seconds;
  }
  sf_ads_destroy(&a);
  return st;
}

sf_status sf_ads_convergence(const sf_ads_params *base, char axis, int levels, int ref_extra, sf_ads_conv *out) {
  memset(out, 0, sizeof *out);
  if (axis != 'x' && axis != 'z') return SF_ERROR(SF_EINVAL, "continuum: convergence axis must be 'x' or 'z'");
  if (levels < 2 || levels > SF_ADS_CONV_MAX || ref_extra < 1 || ref_extra > 4)
    return SF_ERROR(SF_EINVAL, "continuum: convergence needs 2..%d levels and a reference 1..4 refinements finer",
                    SF_ADS_CONV_MAX);
  const int n0 = axis == 'x' ? base->nx : base->nz;
  const long nref = (long)n0 << (levels - 1 + ref_extra);
  if (nref > (axis == 'x' ? 1000000L : 100000L))
    return SF_ERROR(SF_EINVAL, "continuum: convergence reference grid too fine (%ld cells along %c)", nref, axis);
  out->axis = axis;
  out->levels = levels;
  out->ref_n = (int)nref;
  conv_run ref = {0};
  sf_status st =
      run_grid(base, axis == 'x' ? (int)nref : base->nx, axis == 'z' ? (int)nref : base->nz, &ref);
  for (int l = 0; l < levels && st == SF_OK; l++) {
    const int n = n0 << l;
    conv_run r = {0};
    st = run_grid(base, axis == 'x' ? n : base->nx, axis == 'z' ? n : base->nz, &r);
    if (st != SF_OK) break;
    const int f = (int)(nref / n);
    double ef = 0.0, ed = 0.0;
    for (int i = 0; i < r.nx; i++) {
      for (int j = 0; j < r.nz; j++) {
        double s = 0.0;
        for (int m = 0; m < f; m++) {
          const int ii = axis == 'x' ? i * f + m : i, jj = axis == 'z' ? j * f + m : j;
          s += ref.c[(size_t)ii * ref.nz + jj];
        }
        ef += fabs(r.c[(size_t)i * r.nz + j] - s / f);
      }
      double sd = 0.0;
      if (axis == 'x') {
        for (int m = 0; m < f; m++) sd += ref.c_dep[i * f + m];
        sd /= f;
      } else {
        sd = ref.c_dep[i];
      }
      ed += fabs(r.c_dep[i] - sd);
    }
    out->n[l] = n;
    out->err_field[l] = ef / ((double)r.nx * r.nz);
    out->err_dep[l] = ed / r.nx;
    out->mass_rel_err[l] = r.mass_rel_err;
    out->seconds[l] = r.seconds;
    out->order_field[l] = l > 0 ? log2(out->err_field[l - 1] / out->err_field[l]) : NAN;
    out->order_dep[l] = l > 0 ? log2(out->err_dep[l - 1] / out->err_dep[l]) : NAN;
    sf_free(r.c);
    sf_free(r.c_dep);
  }
  sf_free(ref.c);
  sf_free(ref.c_dep);
  return st;
}

sf_status sf_ads_write_convergence_csv(const sf_ads_conv *cv, const sf_ads_params *base, const char *path) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f, "# segflux continuum grid convergence along %c (the other axis fixed at %d cells)\n", cv->axis,
          cv->axis == 'x' ? base->nz : base->nx);
  fprintf(f, "# reference: %d cells along %c; errors: mean |c - c_ref| (reference cell-averaged onto each grid)\n",
          cv->ref_n, cv->axis);
  fprintf(f, "# scheme x = %s%s, z = %s\n", base->xscheme == SF_ADS_X_TVD ? "tvd" : "upwind",
          base->xscheme == SF_ADS_X_TVD ? (base->limiter == SF_ADS_LIM_VANALBADA ? " (vanalbada)" : " (vanleer)") : "",
          base->zscheme == SF_ADS_Z_HYBRID ? "hybrid" : "upwind");
  fprintf(f, "n,err_field,order_field,err_deposition,order_deposition,mass_rel_err,solve_s\n");
  for (int l = 0; l < cv->levels; l++)
    fprintf(f, "%d,%.6e,%.4f,%.6e,%.4f,%.3e,%.4f\n", cv->n[l], cv->err_field[l], cv->order_field[l], cv->err_dep[l],
            cv->order_dep[l], cv->mass_rel_err[l], cv->seconds[l]);
  return sf_afile_commit(&af);
}

/* ---- deposition profiles ---- */

void sf_ads_profile_free(sf_ads_profile *p) {
  if (!p) return;
  free(p->x);
  free(p->c);
  p->x = p->c = NULL;
  p->n = 0;
}

static char *trim(char *s) {
  while (isspace((unsigned char)*s)) s++;
  size_t n = strlen(s);
  while (n > 0 && isspace((unsigned char)s[n - 1])) s[--n] = 0;
  return s;
}

sf_status sf_ads_profile_read(const char *path, sf_ads_profile *p) {
  memset(p, 0, sizeof *p);
  snprintf(p->path, sizeof p->path, "%s", path);
  FILE *f = fopen(path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open profile '%s': %s", path, strerror(errno));
  char line[8192];
  int ln = 0, have_header = 0, ix = -1, ic = -1, ncol = 0, prio = 99;
  size_t cap = 0;
  sf_status st = SF_OK;
  static const char *cnames[] = {"c_s", "c_h", "c_dep", "c"};
  while (fgets(line, sizeof line, f)) {
    ln++;
    char *s = trim(line);
    if (!*s || *s == '#') continue;
    if (!have_header) {
      have_header = 1;
      char *save = NULL;
      for (char *tok = strtok_r(s, ",", &save); tok; tok = strtok_r(NULL, ",", &save), ncol++) {
        char *t = trim(tok);
        if (!strcasecmp(t, "x")) ix = ncol;
        for (int k = 0; k < 4; k++)
          if (!strcasecmp(t, cnames[k]) && k < prio) {
            prio = k;
            ic = ncol;
          }
      }
      if (ix < 0 || ic < 0) {
        st = SF_ERROR(SF_EFORMAT, "%s:%d: the header must name the columns x and one of c_s, c_H, c_dep, c", path, ln);
        break;
      }
      continue;
    }
    double vx = NAN, vc = NAN;
    int col = 0;
    char *q = s;
    for (;;) {
      char *e;
      errno = 0;
      const double v = strtod(q, &e);
      if (e == q || errno == ERANGE) {
        st = SF_ERROR(SF_EFORMAT, "%s:%d: column %d is not a number", path, ln, col + 1);
        break;
      }
      if (col == ix) vx = v;
      if (col == ic) vc = v;
      q = e;
      while (*q == ' ' || *q == '\t') q++;
      col++;
      if (*q == ',') {
        q++;
        continue;
      }
      if (*q) st = SF_ERROR(SF_EFORMAT, "%s:%d: unexpected '%c' after column %d", path, ln, *q, col);
      break;
    }
    if (st != SF_OK) break;
    if (col != ncol) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: %d columns, the header has %d", path, ln, col, ncol);
      break;
    }
    if (!isfinite(vx) || !isfinite(vc)) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: x and c must be finite", path, ln);
      break;
    }
    if ((size_t)p->n >= cap) {
      cap = cap ? 2 * cap : 64;
      double *nx_ = realloc(p->x, cap * sizeof(double)), *nc_ = nx_ ? realloc(p->c, cap * sizeof(double)) : NULL;
      if (nx_) p->x = nx_;
      if (!nx_ || !nc_) {
        st = SF_ERROR(SF_ENOMEM, "out of memory reading '%s'", path);
        break;
      }
      p->c = nc_;
    }
    p->x[p->n] = vx;
    p->c[p->n] = vc;
    p->n++;
  }
  fclose(f);
  if (st == SF_OK && !have_header) st = SF_ERROR(SF_EFORMAT, "%s: empty profile (no header row)", path);
  if (st == SF_OK && p->n == 0) st = SF_ERROR(SF_EFORMAT, "%s: the profile has no data rows", path);
  if (st != SF_OK) sf_ads_profile_free(p);
  return st;
}

sf_status sf_ads_profile_diff(const sf_ads *a, const sf_ads_profile *p, double *l1, double *linf, int *n_used) {
  const int nx = a->par.nx;
  double s = 0.0, m = 0.0;
  int n = 0;
  for (int k = 0; k < p->n; k++) {
    const double t = p->x[k] / a->dx - 0.5; /* position in cell-centre index units */
    if (!(t >= 0.0 && t <= nx - 1)) continue;
    int i = (int)floor(t);
    if (i >= nx - 1) i = nx - 2;
    const double fr = t - i;
    const double cm = (1.0 - fr) * a->c_dep[i] + fr * a->c_dep[i + 1];
    const double d = fabs(cm - p->c[k]);
    s += d;
    m = fmax(m, d);
    n++;
  }
  *n_used = n;
  if (n == 0)
    return SF_ERROR(SF_EINVAL, "%s: no profile point lies inside the flowing layer [%g, %g] m", p->path, 0.5 * a->dx,
                    a->par.L - 0.5 * a->dx);
  *l1 = s / n;
  *linf = m;
  return SF_OK;
}

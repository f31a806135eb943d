/* Segregation-velocity parameters for the continuum model from the analysis' JSON outputs:
 *
 *   fit.json    (`segflux fit`):       {"quadratic": {"A_l": 0.29, "B_l": -0.22, ...}, ...}
 *   sl_fit.json (`segflux sl --fit`):  {"scale": "d_l", "global": {"Ebar": .., "MN": .., "kav": ..,
 *                                       "klt": .., ...}, "per_ratio": [{"R": .., "fit": {...}}]}
 *
 * A_l and B_l are the coefficients of the rising species (large, or light) in
 * w_p,l = d_s gammadot [A_l + B_l (1 - c_l)](1 - c_l). Other keys are ignored. Parsing is
 * jansson's (src/io/json.c): syntax errors carry FILE:LINE:COLUMN; jansson keeps no positions
 * for values, so a missing or mistyped value is named by its path (quadratic.B_l). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "segflux/analysis.h"
#include "segflux/continuum.h"
#include "segflux/json.h"

static sf_status open_fit(const char *path, const char *what, sf_json **j) {
  FILE *f = fopen(path, "rb");
  if (!f) return SF_ERROR(SF_EIO, "cannot open %s '%s'", what, path);
  fclose(f);
  return sf_json_load(path, j);
}

/* A required finite number at path (prefix.key). */
static sf_status need_num(const sf_json *j, const char *prefix, const char *key, double *v) {
  char p[128];
  snprintf(p, sizeof p, "%s%s%s", prefix, *prefix ? "." : "", key);
  if (!sf_json_has(j, p)) return SF_ERROR(SF_EFORMAT, "%s: %s is missing (expected a number)", sf_json_path(j), p);
  if (!sf_json_number(j, p, v) || !isfinite(*v))
    return SF_ERROR(SF_EFORMAT, "%s: %s must be a finite number", sf_json_path(j), p);
  return SF_OK;
}

sf_status sf_ads_fit_load(const char *path, double *A_l, double *B_l) {
  sf_json *j = NULL;
  SF_CHECK(open_fit(path, "fit file", &j));
  sf_status st = SF_OK;
  if (!sf_json_has(j, "quadratic"))
    st = SF_ERROR(SF_EFORMAT, "%s: no \"quadratic\" object (expected {\"quadratic\": {\"A_l\": .., \"B_l\": ..}}, "
                              "as `segflux fit` writes)",
                  path);
  double A = NAN, B = NAN;
  if (st == SF_OK) st = need_num(j, "quadratic", "A_l", &A);
  if (st == SF_OK) st = need_num(j, "quadratic", "B_l", &B);
  sf_json_destroy(&j);
  if (st != SF_OK) return st;
  *A_l = A;
  *B_l = B;
  return SF_OK;
}

sf_status sf_ads_slfit_load(const char *path, double R, sf_sl_params *p, double *R_used) {
  sf_json *j = NULL;
  SF_CHECK(open_fit(path, "Savage-Lun fit file", &j));
  sf_status st = SF_OK;
  const char *scale = NULL;
  if (!sf_json_has(j, "global"))
    st = SF_ERROR(SF_EFORMAT, "%s: no \"global\" object (expected the sl_fit.json of `segflux sl --fit`)", path);
  else if (!sf_json_string(j, "scale", &scale) || (strcmp(scale, "d_l") && strcmp(scale, "d_s")))
    st = SF_ERROR(SF_EFORMAT, "%s: scale must be the string \"d_l\" or \"d_s\"", path);
  /* the per-ratio fit at R when there is one (within 1e-6 relative), else the global fit */
  char pre[64] = "global";
  *R_used = NAN;
  const long nr = st == SF_OK ? sf_json_array_size(j, "per_ratio") : -1;
  for (long i = 0; i < nr; i++) {
    char k[64];
    double Ri;
    snprintf(k, sizeof k, "per_ratio[%ld].R", i);
    if (!sf_json_number(j, k, &Ri) || !(fabs(Ri - R) <= 1e-6 * R)) continue;
    snprintf(k, sizeof k, "per_ratio[%ld].fit.Ebar", i);
    double v;
    if (!sf_json_number(j, k, &v) || !isfinite(v)) continue;
    snprintf(pre, sizeof pre, "per_ratio[%ld].fit", i);
    *R_used = Ri;
    break;
  }
  sf_sl_params q;
  sf_sl_params_paper(&q);
  if (st == SF_OK) st = need_num(j, pre, "Ebar", &q.Ebar);
  if (st == SF_OK) st = need_num(j, pre, "MN", &q.MN);
  if (st == SF_OK) st = need_num(j, pre, "kav", &q.kav);
  if (st == SF_OK) st = need_num(j, pre, "klt", &q.klt);
  if (st == SF_OK) q.scale_ds = !strcmp(scale, "d_s");
  if (st == SF_OK && sf_sl_params_check(&q) != SF_OK)
    st = SF_ERROR(SF_EFORMAT, "%s: %s: %s", path, pre, sf_error_message());
  sf_json_destroy(&j);
  if (st == SF_OK) *p = q;
  return st;
}

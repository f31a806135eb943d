/* INI configuration of `segflux continuum` (docs/continuum.md lists every key, its unit, range
 * and default), parsed with iniparser like src/io/config.c.
 *
 * Sections [heap] [species] [segregation] [diffusion] [grid]. Read through segflux's one INI
 * layer (src/io/ini.c: file and line in every message, units, duplicate keys and stray lines
 * refused). Every key is checked against a schema; unknown sections and keys, missing
 * required keys, malformed numbers, unknown units and out-of-range values are refused with
 * "FILE:LINE: [section] key: message". iniparser lowercases keys; messages use the
 * documented spelling (rho_L, A_l, C_D).
 *
 * Quantities may carry a unit after the number: lengths m, cm, mm, um; the feed rate and D
 * m2/s, cm2/s, mm2/s (also written m^2/s); angles deg (default) or rad; times s or ms;
 * densities kg/m3 or g/cm3. A bare number is in the SI unit (degrees for angles). */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <iniparser.h>

#include "segflux/ini.h"

#include "segflux/continuum.h"

typedef sf_ini acfg;
#define cerr sf_ini_errf
#define get sf_ini_get

/* ---- quantities with units ---- */

typedef enum { Q_NONE, Q_LENGTH, Q_AREARATE, Q_ANGLE, Q_TIME, Q_DENSITY, Q_INT } qkind;

static int has_units(qkind k) {
  return k != Q_NONE && k != Q_INT;
}

static const char *unit_list(qkind k) {
  switch (k) {
    case Q_LENGTH: return "m, cm, mm or um";
    case Q_AREARATE: return "m2/s, cm2/s or mm2/s";
    case Q_ANGLE: return "deg or rad";
    case Q_TIME: return "s or ms";
    case Q_DENSITY: return "kg/m3 or g/cm3";
    default: return "";
  }
}

static const char *si_unit(qkind k) {
  switch (k) {
    case Q_LENGTH:
      return "m";
    case Q_AREARATE:
      return "m2/s";
    case Q_ANGLE:
      return "deg";
    case Q_TIME:
      return "s";
    default:
      return "kg/m3";
  }
}

/* Parse "number [unit]" into SI (src/io/ini.c); 0 on a malformed number, -1 on an unknown unit. */
static int parse_quantity(const acfg *c, const char *s, qkind k, double *out) {
  static const sf_ini_qty map[] = {[Q_LENGTH] = SF_INI_Q_LENGTH,
                                   [Q_AREARATE] = SF_INI_Q_RATE,
                                   [Q_ANGLE] = SF_INI_Q_ANGLE,
                                   [Q_TIME] = SF_INI_Q_TIME,
                                   [Q_DENSITY] = SF_INI_Q_DENSITY};
  if (!has_units(k)) {
    char *e;
    errno = 0;
    const double v = strtod(s, &e);
    while (*e == ' ' || *e == '\t') e++;
    if (e == s || *e || errno == ERANGE || !isfinite(v)) return 0;
    *out = v;
    return 1;
  }
  return sf_ini_parse_qty(c, s, map[k], out);
}

/* Range codes. */
enum { R_ANY, R_POS, R_NONNEG, R_UNIT, R_ANGLE, R_KPROF };

static int in_range(double v, int r) {
  switch (r) {
    case R_POS: return v > 0.0;
    case R_NONNEG: return v >= 0.0;
    case R_UNIT: return v >= 0.0 && v <= 1.0;
    case R_ANGLE: return v >= 0.0 && v < 0.5 * 3.14159265358979323846;
    case R_KPROF: return v > 0.0 && v <= 50.0;
    default: return 1;
  }
}

static const char *qname(qkind k) {
  switch (k) {
    case Q_LENGTH: return "a length";
    case Q_AREARATE: return "a flow rate per unit width (area per time)";
    case Q_ANGLE: return "an angle";
    case Q_TIME: return "a time";
    case Q_DENSITY: return "a density";
    default: return "a number";
  }
}

static void range_text(qkind k, int r, char *buf, size_t n) {
  const char *rt = "";
  switch (r) {
    case R_POS: rt = " > 0"; break;
    case R_NONNEG: rt = " >= 0"; break;
    case R_UNIT: rt = " in [0, 1]"; break;
    case R_ANGLE: rt = " in [0, 90) deg"; break;
    case R_KPROF: rt = " in (0, 50]"; break;
    default: break;
  }
  if (has_units(k))
    snprintf(buf, n, "%s%s (unit %s; a bare number is in %s)", qname(k), rt, unit_list(k), si_unit(k));
  else
    snprintf(buf, n, "%s%s", qname(k), rt);
}

/* Optional quantity: *out keeps its value when the key is absent; *given set when present. */
static sf_status get_q(const acfg *c, const char *sec, const char *key, qkind k, int r, double *out, int *given) {
  const char *s = get(c, sec, key);
  if (given) *given = s != NULL;
  if (!s) return SF_OK;
  char rt[256];
  range_text(k, r, rt, sizeof rt);
  double v;
  const int ok = parse_quantity(c, s, k, &v);
  if (ok == -1) return cerr(c, sec, key, "unknown unit in '%s' (expected %s)", s, rt);
  if (ok == 0) return cerr(c, sec, key, "expected %s, got '%s'", rt, s);
  if (!in_range(v, r)) return cerr(c, sec, key, "expected %s, got '%s'", rt, s);
  *out = v;
  return SF_OK;
}

static sf_status need_q(const acfg *c, const char *sec, const char *key, qkind k, int r, double *out) {
  int given = 0;
  SF_CHECK(get_q(c, sec, key, k, r, out, &given));
  if (!given) {
    char rt[256];
    range_text(k, r, rt, sizeof rt);
    return cerr(c, sec, key, "required key is missing (%s)", rt);
  }
  return SF_OK;
}

static sf_status get_int(const acfg *c, const char *sec, const char *key, long lo, long hi, int *out) {
  long long v = *out;
  SF_CHECK(sf_ini_int(c, sec, key, lo, hi, &v));
  *out = (int)v;
  return SF_OK;
}

/* One of a list of words; *out = index. */
static sf_status get_word(const acfg *c, const char *sec, const char *key, const char *const *words, int *out) {
  const char *s = get(c, sec, key);
  if (!s) return SF_OK;
  for (int i = 0; words[i]; i++)
    if (!strcasecmp(s, words[i])) {
      *out = i;
      return SF_OK;
    }
  char list[256] = "";
  for (int i = 0; words[i]; i++) {
    if (i) strncat(list, words[i + 1] ? ", " : " or ", sizeof list - strlen(list) - 1);
    strncat(list, words[i], sizeof list - strlen(list) - 1);
  }
  return cerr(c, sec, key, "expected %s, got '%s'", list, s);
}

/* ---- schema ---- */

static const char *keys_heap[] = {"L", "delta", "q", "alpha", "k", "kinematics", NULL};
static const char *keys_species[] = {"kind", "d_s", "d_l", "d", "rho_L", "rho_H", "c_inlet", NULL};
static const char *keys_seg[] = {"model", "C", "S", "A_l", "B_l", "fit", "Ebar", "MN", "kav", "klt", "scale", "sl_fit",
                                  NULL};
static const char *keys_diff[] = {"C_D", "D", NULL};
static const char *keys_grid[] = {"nx",  "nz", "scheme", "limiter",    "zscheme", "mode",
                                  "dt",  "t_end", "tol", "max_sweeps", NULL};

static const char **schema_for(const char *sec) {
  if (!strcmp(sec, "heap")) return keys_heap;
  if (!strcmp(sec, "species")) return keys_species;
  if (!strcmp(sec, "segregation")) return keys_seg;
  if (!strcmp(sec, "diffusion")) return keys_diff;
  if (!strcmp(sec, "grid")) return keys_grid;
  return NULL;
}

static sf_status check_schema(const acfg *c) {
  const int nsec = iniparser_getnsec(c->d);
  for (int s = 0; s < nsec; s++) {
    const char *sec = iniparser_getsecname(c->d, s);
    const char **schema = schema_for(sec);
    if (!schema) return cerr(c, sec, NULL, "unknown section (expected heap, species, segregation, diffusion or grid)");
    SF_CHECK(sf_ini_check_keys(c->d, c->path, sec, schema));
  }
  return SF_OK;
}

/* The path of a file named in the configuration, relative to the configuration's directory. */
static void relative_path(const char *cfg, const char *file, char *out, size_t n) {
  const char *slash = strrchr(cfg, '/');
  if (file[0] != '/' && slash) snprintf(out, n, "%.*s/%s", (int)(slash - cfg), cfg, file);
  else snprintf(out, n, "%s", file);
}

/* Savage-Lun parameters: sl_fit (an sl_fit.json; the per-ratio fit at this R if it has
 * one) or the keys Ebar, MN, kav, klt, scale, each defaulting to the paper's global fit. */
static sf_status load_sl(const acfg *c, sf_ads_params *p) {
  static const char *keys[] = {"Ebar", "MN", "kav", "klt", "scale", NULL};
  const char *slfit = get(c, "segregation", "sl_fit");
  int any = 0;
  for (const char **k = keys; *k; k++)
    if (get(c, "segregation", *k)) {
      if (slfit) return cerr(c, "segregation", *k, "give either sl_fit or the Savage-Lun parameters, not both");
      any = 1;
    }
  if (slfit) {
    if (p->kind != SF_ADS_SIZE) return cerr(c, "segregation", "sl_fit", "Savage-Lun is for kind = size only");
    if (!*slfit) return cerr(c, "segregation", "sl_fit", "expected the path of an sl_fit.json file");
    char fpath[SF_ADS_PATH_LEN + 64];
    relative_path(c->path, slfit, fpath, sizeof fpath);
    double Ru;
    SF_CHECK(sf_ads_slfit_load(fpath, p->d_l / p->d_s, &p->sl, &Ru));
    p->have_sl = 1;
    return SF_OK;
  }
  if (any && p->kind != SF_ADS_SIZE)
    return cerr(c, "segregation", "Ebar", "Savage-Lun parameters are for kind = size only");
  SF_CHECK(get_q(c, "segregation", "Ebar", Q_NONE, R_ANY, &p->sl.Ebar, NULL));
  SF_CHECK(get_q(c, "segregation", "MN", Q_NONE, R_ANY, &p->sl.MN, NULL));
  SF_CHECK(get_q(c, "segregation", "kav", Q_NONE, R_ANY, &p->sl.kav, NULL));
  SF_CHECK(get_q(c, "segregation", "klt", Q_NONE, R_POS, &p->sl.klt, NULL));
  if (!(p->sl.Ebar > SF_SL_EM && p->sl.Ebar <= 1.0))
    return cerr(c, "segregation", "Ebar", "expected a value in (E_m, 1] = (%.6f, 1], got %g", SF_SL_EM, p->sl.Ebar);
  if (!(p->sl.MN >= 0.5 && p->sl.MN <= 2.0))
    return cerr(c, "segregation", "MN", "expected a value in [0.5, 2], got %g", p->sl.MN);
  if (!(p->sl.kav >= 0.466 && p->sl.kav <= 0.765))
    return cerr(c, "segregation", "kav", "expected a value in [0.466, 0.765], got %g", p->sl.kav);
  static const char *scales[] = {"d_l", "d_s", NULL};
  int sc = p->sl.scale_ds;
  SF_CHECK(get_word(c, "segregation", "scale", scales, &sc));
  p->sl.scale_ds = sc;
  p->have_sl = any || p->seg == SF_ADS_SEG_SL;
  return SF_OK;
}

/* [heap]: the flowing layer's length L, depth delta, flow rate q, angle, profile shape k and
 * kinematics. */
static sf_status load_heap(const acfg *c, sf_ads_params *p) {
  SF_CHECK(need_q(c, "heap", "L", Q_LENGTH, R_POS, &p->L));
  SF_CHECK(need_q(c, "heap", "delta", Q_LENGTH, R_POS, &p->delta));
  if (!(p->delta < p->L))
    return cerr(c, "heap", "delta", "the layer depth must be smaller than its length L = %g m, got %g m", p->L,
                p->delta);
  SF_CHECK(need_q(c, "heap", "q", Q_AREARATE, R_POS, &p->q));
  SF_CHECK(get_q(c, "heap", "alpha", Q_ANGLE, R_ANGLE, &p->alpha, NULL));
  SF_CHECK(get_q(c, "heap", "k", Q_NONE, R_KPROF, &p->k, NULL));
  /* exponential profiles, or measured from the CG table given with --from */
  static const char *kins[] = {"exponential", "measured", NULL};
  int kin = (int)p->kin;
  SF_CHECK(get_word(c, "heap", "kinematics", kins, &kin));
  p->kin = (sf_ads_kin)kin;
  return SF_OK;
}

/* [species]: size (d_s, d_l) or density (d, rho_L, rho_H) bidisperse, and c_inlet. */
static sf_status load_species(const acfg *c, sf_ads_params *p) {
  static const char *kinds[] = {"size", "density", NULL};
  int kind = 0;
  SF_CHECK(get_word(c, "species", "kind", kinds, &kind));
  p->kind = kind ? SF_ADS_DENSITY : SF_ADS_SIZE;
  if (p->kind == SF_ADS_SIZE) {
    static const char *other[] = {"d", "rho_L", "rho_H", NULL};
    for (const char **o = other; *o; o++)
      if (get(c, "species", *o)) return cerr(c, "species", *o, "only used with kind = density");
    SF_CHECK(need_q(c, "species", "d_s", Q_LENGTH, R_POS, &p->d_s));
    SF_CHECK(need_q(c, "species", "d_l", Q_LENGTH, R_POS, &p->d_l));
    if (!(p->d_l > p->d_s))
      return cerr(c, "species", "d_l", "the large diameter must exceed d_s = %g m, got %g m", p->d_s, p->d_l);
  } else {
    static const char *other[] = {"d_s", "d_l", NULL};
    for (const char **o = other; *o; o++)
      if (get(c, "species", *o)) return cerr(c, "species", *o, "only used with kind = size (give d for kind = density)");
    SF_CHECK(need_q(c, "species", "d", Q_LENGTH, R_POS, &p->d));
    SF_CHECK(need_q(c, "species", "rho_L", Q_DENSITY, R_POS, &p->rho_L));
    SF_CHECK(need_q(c, "species", "rho_H", Q_DENSITY, R_POS, &p->rho_H));
    if (!(p->rho_H > p->rho_L))
      return cerr(c, "species", "rho_H", "the heavy density must exceed rho_L = %g kg/m3, got %g kg/m3", p->rho_L,
                  p->rho_H);
  }
  SF_CHECK(need_q(c, "species", "c_inlet", Q_NONE, R_UNIT, &p->c_inlet));
  return SF_OK;
}

/* [segregation]: the w_p model and its coefficients (C or S; A_l and B_l or a fit.json; the
 * Savage-Lun parameters). */
static sf_status load_segregation(const acfg *c, sf_ads_params *p) {
  static const char *models[] = {"none", "linear", "quadratic", "savage-lun", NULL};
  int model = 1;
  SF_CHECK(get_word(c, "segregation", "model", models, &model));
  static const sf_ads_seg segs[] = {SF_ADS_SEG_NONE, SF_ADS_SEG_LINEAR, SF_ADS_SEG_QUADRATIC, SF_ADS_SEG_SL};
  p->seg = segs[model];
  int hc = 0, hs = 0, ha = 0, hb = 0;
  SF_CHECK(get_q(c, "segregation", "C", Q_NONE, R_POS, &p->C, &hc));
  SF_CHECK(get_q(c, "segregation", "S", Q_LENGTH, R_POS, &p->S, &hs));
  if (hc && hs) return cerr(c, "segregation", "S", "give either C or S, not both");
  double A = NAN, B = NAN;
  SF_CHECK(get_q(c, "segregation", "A_l", Q_NONE, R_ANY, &A, &ha));
  SF_CHECK(get_q(c, "segregation", "B_l", Q_NONE, R_ANY, &B, &hb));
  const char *fit = get(c, "segregation", "fit");
  if (fit && (ha || hb)) return cerr(c, "segregation", "fit", "give either fit or A_l and B_l, not both");
  if (ha != hb) return cerr(c, "segregation", ha ? "B_l" : "A_l", "A_l and B_l must be given together");
  if (fit) {
    if (!*fit) return cerr(c, "segregation", "fit", "expected the path of a fit.json file");
    char fpath[SF_ADS_PATH_LEN + 64];
    relative_path(c->path, fit, fpath, sizeof fpath);
    SF_CHECK(sf_ads_fit_load(fpath, &A, &B));
    ha = hb = 1;
  }
  if (ha) {
    if (!(A >= 0.0)) return cerr(c, "segregation", fit ? "fit" : "A_l", "A_l must be >= 0, got %g", A);
    if (!(A + B >= 0.0))
      return cerr(c, "segregation", fit ? "fit" : "B_l",
                  "need A_l + B_l >= 0 (A_s = A_l + B_l, the sinking species must not rise), got A_l = %g, B_l = %g", A,
                  B);
    p->A_l = A;
    p->B_l = B;
  }
  if (p->seg == SF_ADS_SEG_QUADRATIC && !ha)
    return cerr(c, "segregation", "A_l", "required key is missing (model = quadratic needs A_l and B_l, or fit)");
  SF_CHECK(load_sl(c, p));
  return SF_OK;
}

/* [diffusion]: C_D or a constant D. */
static sf_status load_diffusion(const acfg *c, sf_ads_params *p) {
  int hcd = 0, hd = 0;
  SF_CHECK(get_q(c, "diffusion", "C_D", Q_NONE, R_POS, &p->C_D, &hcd));
  SF_CHECK(get_q(c, "diffusion", "D", Q_AREARATE, R_POS, &p->D, &hd));
  if (hcd && hd) return cerr(c, "diffusion", "D", "give either C_D or D, not both");
  return SF_OK;
}

/* [grid]: cells, schemes, steady or transient (dt, t_end), tolerance. */
static sf_status load_grid(const acfg *c, sf_ads_params *p) {
  SF_CHECK(get_int(c, "grid", "nx", 2, 1000000, &p->nx));
  SF_CHECK(get_int(c, "grid", "nz", 2, 100000, &p->nz));
  if ((double)p->nx * (double)p->nz > 5e7)
    return cerr(c, "grid", "nz", "nx * nz = %.0f cells is more than 5e7", (double)p->nx * (double)p->nz);
  static const char *schemes[] = {"upwind", "tvd", NULL};
  static const char *limiters[] = {"vanleer", "vanalbada", NULL};
  static const char *zschemes[] = {"upwind", "hybrid", NULL};
  static const char *modes[] = {"steady", "transient", NULL};
  int v = p->xscheme;
  SF_CHECK(get_word(c, "grid", "scheme", schemes, &v));
  p->xscheme = v ? SF_ADS_X_TVD : SF_ADS_X_UPWIND;
  v = p->limiter;
  SF_CHECK(get_word(c, "grid", "limiter", limiters, &v));
  p->limiter = v ? SF_ADS_LIM_VANALBADA : SF_ADS_LIM_VANLEER;
  if (get(c, "grid", "limiter") && p->xscheme != SF_ADS_X_TVD)
    return cerr(c, "grid", "limiter", "only used with scheme = tvd");
  v = p->zscheme;
  SF_CHECK(get_word(c, "grid", "zscheme", zschemes, &v));
  p->zscheme = v ? SF_ADS_Z_HYBRID : SF_ADS_Z_UPWIND;
  v = p->mode;
  SF_CHECK(get_word(c, "grid", "mode", modes, &v));
  p->mode = v ? SF_ADS_TRANSIENT : SF_ADS_STEADY;
  int hdt = 0, hte = 0;
  SF_CHECK(get_q(c, "grid", "dt", Q_TIME, R_POS, &p->dt, &hdt));
  SF_CHECK(get_q(c, "grid", "t_end", Q_TIME, R_POS, &p->t_end, &hte));
  if (p->mode == SF_ADS_TRANSIENT) {
    if (!hdt) return cerr(c, "grid", "dt", "required key is missing (mode = transient needs dt and t_end, s)");
    if (!hte) return cerr(c, "grid", "t_end", "required key is missing (mode = transient needs dt and t_end, s)");
    if (p->t_end / p->dt > 1e8)
      return cerr(c, "grid", "dt", "t_end/dt = %g steps is more than 1e8", p->t_end / p->dt);
  } else {
    if (hdt) return cerr(c, "grid", "dt", "only used with mode = transient");
    if (hte) return cerr(c, "grid", "t_end", "only used with mode = transient");
  }
  SF_CHECK(get_q(c, "grid", "tol", Q_NONE, R_POS, &p->tol, NULL));
  SF_CHECK(get_int(c, "grid", "max_sweeps", 1, 100000, &p->max_sweeps));
  return SF_OK;
}

static sf_status load(const acfg *c, sf_ads_params *p) {
  SF_CHECK(load_heap(c, p));
  SF_CHECK(load_species(c, p));
  SF_CHECK(load_segregation(c, p));
  SF_CHECK(load_diffusion(c, p));
  SF_CHECK(load_grid(c, p));
  return SF_OK;
}

sf_status sf_ads_config_load(const char *path, sf_ads_params *p) {
  sf_ads_params_default(p);
  snprintf(p->source, sizeof p->source, "%s", path);
  acfg c;
  SF_CHECK(sf_ini_open(&c, path));
  sf_status st = check_schema(&c);
  if (st == SF_OK) st = load(&c, p);
  sf_ini_close(&c);
  return st;
}

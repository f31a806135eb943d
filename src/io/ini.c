/* The INI layer shared by every segflux configuration reader (src/io/config.c and the scenario
 * sections such as src/heap/heap_config.c for `segflux run`, src/continuum/ads_config.c for
 * `segflux continuum`, apps/segflux/cmd_sweep.c for `segflux sweep`): typed getters with
 * ranges and units (lengths m, cm, mm, d_l; 2D flow rates m2/s, cm2/s, mm2/s) and errors of
 * the form "FILE:LINE: [section] key: expected ..., got ...".
 *
 * iniparser keeps no line numbers, so an error message locates the key itself: the file is
 * scanned for the "[section]" header and then for the "key =" (or "key :") line inside that
 * section. */
#define _POSIX_C_SOURCE 200809L
#include "segflux/ini.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

int sf_ini_locate(const char *path, const char *sec, const char *key) {
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  char line[4096];
  int ln = 0, in = 0, found = 0;
  const size_t klen = key ? strlen(key) : 0;
  while (fgets(line, sizeof line, f)) {
    ln++;
    char *s = line;
    while (isspace((unsigned char)*s)) s++;
    if (*s == '[') {
      char *e = strchr(s, ']');
      if (!e) continue;
      *e = 0;
      char *name = s + 1;
      while (isspace((unsigned char)*name)) name++;
      size_t nl = strlen(name);
      while (nl > 0 && isspace((unsigned char)name[nl - 1])) name[--nl] = 0;
      in = strcasecmp(name, sec) == 0;
      if (in && !key) {
        found = ln;
        break;
      }
      continue;
    }
    if (!in || !key) continue;
    if (strncasecmp(s, key, klen) == 0) {
      const char *t = s + klen;
      while (*t == ' ' || *t == '\t') t++;
      if (*t == '=' || *t == ':') {
        found = ln;
        break;
      }
    }
  }
  fclose(f);
  return found;
}

sf_status sf_ini_error(const char *path, const char *sec, const char *key, const char *msg) {
  int ln = sf_ini_locate(path, sec, key);
  if (!ln && key) ln = sf_ini_locate(path, sec, NULL);
  char where[32] = "";
  if (ln) snprintf(where, sizeof where, ":%d", ln);
  if (key) return SF_ERROR(SF_ECONFIG, "%s%s: [%s] %s: %s", path, where, sec, key, msg);
  return SF_ERROR(SF_ECONFIG, "%s%s: [%s]: %s", path, where, sec, msg);
}

sf_status sf_ini_check_keys(const dictionary *d, const char *path, const char *sec, const char *const *schema) {
  const int nk = iniparser_getsecnkeys(d, sec);
  const char **keys = calloc((size_t)nk + 1, sizeof *keys);
  if (!keys) return SF_ERROR(SF_ENOMEM, "out of memory");
  iniparser_getseckeys(d, sec, keys);
  sf_status st = SF_OK;
  for (int k = 0; k < nk && st == SF_OK; k++) {
    const char *key = strchr(keys[k], ':');
    key = key ? key + 1 : keys[k];
    int ok = 0;
    for (const char *const *q = schema; *q; q++)
      if (!strcasecmp(*q, key)) ok = 1;
    if (ok) continue;
    char msg[768] = "unknown key (this section accepts: ";
    for (const char *const *q = schema; *q; q++) {
      strncat(msg, *q, sizeof msg - strlen(msg) - 4);
      if (q[1]) strncat(msg, ", ", sizeof msg - strlen(msg) - 2);
    }
    strncat(msg, ")", sizeof msg - strlen(msg) - 1);
    char kc[256];
    snprintf(kc, sizeof kc, "%s", key);
    st = sf_ini_error(path, sec, kc, msg);
  }
  free(keys);
  return st;
}

sf_status sf_ini_errf(const sf_ini *c, const char *sec, const char *key, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  return sf_ini_error(c->path, sec, key, msg);
}

const char *sf_ini_get(const sf_ini *c, const char *sec, const char *key) {
  char full[512];
  int n = snprintf(full, sizeof full, "%s:%s", sec, key);
  if (n < 0 || (size_t)n >= sizeof full) return NULL;
  for (char *q = full; *q; q++) *q = (char)tolower((unsigned char)*q);
  return iniparser_getstring(c->d, full, NULL);
}

int sf_ini_parse_nums(const char *s, double *v, int n) {
  const char *p = s;
  for (int k = 0; k < n; k++) {
    while (*p == ' ' || *p == '\t' || *p == ',') p++;
    char *e;
    errno = 0;
    v[k] = strtod(p, &e);
    if (e == p || errno == ERANGE || !isfinite(v[k])) return 0;
    p = e;
  }
  while (*p == ' ' || *p == '\t' || *p == ',') p++;
  return *p == 0;
}

static const char *range_text(sf_ini_range r) {
  switch (r) {
    case SF_INI_POS:
      return "a number > 0";
    case SF_INI_NONNEG:
      return "a number >= 0";
    case SF_INI_UNIT_OC:
      return "a number in (0, 1]";
    case SF_INI_FRAC:
      return "a number in [0, 1)";
    case SF_INI_INT_POS:
      return "an integer >= 1";
    case SF_INI_INT_NONNEG:
      return "an integer >= 0";
    default:
      return "a finite number";
  }
}

static int in_range(double v, sf_ini_range r) {
  switch (r) {
    case SF_INI_POS:
      return v > 0.0;
    case SF_INI_NONNEG:
      return v >= 0.0;
    case SF_INI_UNIT_OC:
      return v > 0.0 && v <= 1.0;
    case SF_INI_FRAC:
      return v >= 0.0 && v < 1.0;
    case SF_INI_INT_POS:
      return v >= 1.0 && v == floor(v) && v < 9.2e18;
    case SF_INI_INT_NONNEG:
      return v >= 0.0 && v == floor(v) && v < 9.2e18;
    default:
      return 1;
  }
}

sf_status sf_ini_num(const sf_ini *c, const char *sec, const char *key, sf_ini_range r, double *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return SF_OK;
  double v;
  if (!sf_ini_parse_nums(s, &v, 1)) return sf_ini_errf(c, sec, key, "expected %s, got '%s'", range_text(r), s);
  if (!in_range(v, r)) return sf_ini_errf(c, sec, key, "expected %s, got %s", range_text(r), s);
  *out = v;
  return SF_OK;
}

sf_status sf_ini_need_num(const sf_ini *c, const char *sec, const char *key, sf_ini_range r, double *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s || !*s) return sf_ini_errf(c, sec, key, "required key is missing");
  return sf_ini_num(c, sec, key, r, out);
}

sf_status sf_ini_vec(const sf_ini *c, const char *sec, const char *key, int required, double v[3]) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return required ? sf_ini_errf(c, sec, key, "required key is missing (three numbers x y z)") : SF_OK;
  if (!sf_ini_parse_nums(s, v, 3)) return sf_ini_errf(c, sec, key, "expected three numbers 'x y z', got '%s'", s);
  return SF_OK;
}

sf_status sf_ini_bool(const sf_ini *c, const char *sec, const char *key, int *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return SF_OK;
  if (!strcasecmp(s, "true") || !strcasecmp(s, "yes") || !strcmp(s, "1") || !strcasecmp(s, "on"))
    *out = 1;
  else if (!strcasecmp(s, "false") || !strcasecmp(s, "no") || !strcmp(s, "0") || !strcasecmp(s, "off"))
    *out = 0;
  else
    return sf_ini_errf(c, sec, key, "expected true or false, got '%s'", s);
  return SF_OK;
}

sf_status sf_ini_str(const sf_ini *c, const char *sec, const char *key, char *out, size_t n) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return SF_OK;
  if (strlen(s) >= n) return sf_ini_errf(c, sec, key, "value too long (at most %zu characters)", n - 1);
  strcpy(out, s);
  return SF_OK;
}

sf_status sf_ini_len(const sf_ini *c, const char *sec, const char *key, double dref, int required, double *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s)
    return required ? sf_ini_errf(c, sec, key, "required key is missing (a length, e.g. '200 dl' or '0.88 m')") : SF_OK;
  char *e;
  errno = 0;
  double v = strtod(s, &e);
  if (e == s || errno == ERANGE || !isfinite(v))
    return sf_ini_errf(c, sec, key, "expected a length like '200 dl' or '0.88 m', got '%s'", s);
  while (*e == ' ') e++;
  double f = 1.0;
  if (!*e || !strcmp(e, "m"))
    f = 1.0;
  else if (!strcmp(e, "cm"))
    f = 1e-2;
  else if (!strcmp(e, "mm"))
    f = 1e-3;
  else if (!strcasecmp(e, "dl") || !strcasecmp(e, "d"))
    f = dref;
  else
    return sf_ini_errf(c, sec, key, "unknown length unit '%s' (use m, cm, mm or dl)", e);
  if (!(v > 0)) return sf_ini_errf(c, sec, key, "expected a length > 0, got '%s'", s);
  *out = v * f;
  return SF_OK;
}

sf_status sf_ini_rate(const sf_ini *c, const char *sec, const char *key, double *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return sf_ini_errf(c, sec, key, "required key is missing (a 2D flow rate, e.g. '40 cm2/s')");
  char *e;
  errno = 0;
  double v = strtod(s, &e);
  if (e == s || errno == ERANGE || !isfinite(v))
    return sf_ini_errf(c, sec, key, "expected a flow rate like '40 cm2/s', got '%s'", s);
  while (*e == ' ') e++;
  double f = 1.0;
  if (!*e || !strcmp(e, "m2/s"))
    f = 1.0;
  else if (!strcmp(e, "cm2/s"))
    f = 1e-4;
  else if (!strcmp(e, "mm2/s"))
    f = 1e-6;
  else
    return sf_ini_errf(c, sec, key, "unknown flow-rate unit '%s' (use m2/s, cm2/s or mm2/s)", e);
  if (!(v > 0)) return sf_ini_errf(c, sec, key, "expected a flow rate > 0, got '%s'", s);
  *out = v * f;
  return SF_OK;
}

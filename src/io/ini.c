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
    char *s = line + (sf_ini_skip_bom(line, ln) - line);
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

typedef struct unit {
  const char *name;
  double factor; /* to SI; 0 for the particle-diameter units, resolved per reader */
} unit;
static const unit u_length[] = {{"m", 1.0}, {"cm", 1e-2}, {"mm", 1e-3}, {"um", 1e-6}, {"d_l", 0},
                                {"dl", 0},  {"d", 0},     {"d_s", 0},   {NULL, 0}};
static const unit u_rate[] = {{"m2/s", 1.0},   {"m^2/s", 1.0},   {"cm2/s", 1e-4}, {"cm^2/s", 1e-4},
                              {"mm2/s", 1e-6}, {"mm^2/s", 1e-6}, {NULL, 0}};
static const unit u_angle[] = {{"deg", 3.14159265358979323846 / 180.0}, {"rad", 1.0}, {NULL, 0}};
static const unit u_time[] = {{"s", 1.0}, {"ms", 1e-3}, {NULL, 0}};
static const unit u_density[] = {{"kg/m3", 1.0}, {"kg/m^3", 1.0}, {"g/cm3", 1e3}, {"g/cm^3", 1e3}, {NULL, 0}};

static const unit *units_of(sf_ini_qty k) {
  switch (k) {
    case SF_INI_Q_LENGTH:
      return u_length;
    case SF_INI_Q_RATE:
      return u_rate;
    case SF_INI_Q_ANGLE:
      return u_angle;
    case SF_INI_Q_TIME:
      return u_time;
    default:
      return u_density;
  }
}

const char *sf_ini_qty_units(sf_ini_qty k) {
  switch (k) {
    case SF_INI_Q_LENGTH:
      return "m, cm, mm, um, d_l or d_s";
    case SF_INI_Q_RATE:
      return "m2/s, cm2/s or mm2/s";
    case SF_INI_Q_ANGLE:
      return "deg or rad";
    case SF_INI_Q_TIME:
      return "s or ms";
    default:
      return "kg/m3 or g/cm3";
  }
}

int sf_ini_parse_qty(const sf_ini *c, const char *s, sf_ini_qty k, double *out) {
  char *e;
  errno = 0;
  const double v = strtod(s, &e);
  if (e == s || errno == ERANGE || !isfinite(v)) return 0;
  while (*e == ' ' || *e == '\t') e++;
  const unit *us = units_of(k);
  if (!*e) {
    *out = v * us[0].factor;
    return 1;
  }
  char u[32];
  size_t n = strlen(e);
  while (n > 0 && isspace((unsigned char)e[n - 1])) n--;
  if (n >= sizeof u) return -1;
  memcpy(u, e, n);
  u[n] = 0;
  for (const unit *x = us; x->name; x++) {
    if (strcasecmp(u, x->name) != 0) continue;
    double f = x->factor;
    if (f == 0.0) f = !strcasecmp(u, "d_s") ? c->d_s : c->d_l;
    if (!(f > 0.0)) return -1; /* a particle-diameter unit where the reader has none */
    *out = v * f;
    return 1;
  }
  return -1;
}

sf_status sf_ini_len(const sf_ini *c, const char *sec, const char *key, int required, double *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s)
    return required ? sf_ini_errf(c, sec, key, "required key is missing (a length, e.g. '200 dl' or '0.88 m')") : SF_OK;
  double v;
  const int ok = sf_ini_parse_qty(c, s, SF_INI_Q_LENGTH, &v);
  if (ok == 0) return sf_ini_errf(c, sec, key, "expected a length like '200 dl' or '0.88 m', got '%s'", s);
  if (ok < 0)
    return sf_ini_errf(c, sec, key, "unknown length unit in '%s' (use m, cm, mm, um%s)", s,
                       c->d_l > 0 ? (c->d_s > 0 ? ", d_l or d_s" : " or d_l") : "");
  if (!(v > 0)) return sf_ini_errf(c, sec, key, "expected a length > 0, got '%s'", s);
  *out = v;
  return SF_OK;
}

sf_status sf_ini_rate(const sf_ini *c, const char *sec, const char *key, double *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return sf_ini_errf(c, sec, key, "required key is missing (a 2D flow rate, e.g. '40 cm2/s')");
  double v;
  const int ok = sf_ini_parse_qty(c, s, SF_INI_Q_RATE, &v);
  if (ok == 0) return sf_ini_errf(c, sec, key, "expected a flow rate like '40 cm2/s', got '%s'", s);
  if (ok < 0) return sf_ini_errf(c, sec, key, "unknown flow-rate unit in '%s' (use m2/s, cm2/s or mm2/s)", s);
  if (!(v > 0)) return sf_ini_errf(c, sec, key, "expected a flow rate > 0, got '%s'", s);
  *out = v;
  return SF_OK;
}

sf_status sf_ini_int(const sf_ini *c, const char *sec, const char *key, long long lo, long long hi, long long *out) {
  const char *s = sf_ini_get(c, sec, key);
  if (!s) return SF_OK;
  char *e;
  errno = 0;
  const long long v = strtoll(s, &e, 10);
  while (*e == ' ' || *e == '\t') e++;
  if (e == s || *e || errno == ERANGE || v < lo || v > hi)
    return sf_ini_errf(c, sec, key, "expected an integer in [%lld, %lld], got '%s'", lo, hi, s);
  *out = v;
  return SF_OK;
}

const sf_ini_key *sf_ini_schema_find(const sf_ini_key *schema, const char *key) {
  for (const sf_ini_key *k = schema; k->key; k++)
    if (!strcasecmp(k->key, key)) return k;
  return NULL;
}

sf_status sf_ini_check_section(const sf_ini *c, const char *sec, const sf_ini_key *schema) {
  const char *names[128];
  int n = 0;
  for (const sf_ini_key *k = schema; k->key && n < 127; k++) names[n++] = k->key;
  names[n] = NULL;
  return sf_ini_check_keys(c->d, c->path, sec, names);
}

/* A line for a message: at most 60 characters, control bytes escaped. */
static void show_line(const char *s, char *out, size_t n) {
  size_t k = 0;
  for (; *s && k + 5 < n && k < 60; s++) {
    const unsigned char ch = (unsigned char)*s;
    if (ch < 0x20 || ch == 0x7f)
      k += (size_t)snprintf(out + k, n - k, "\\x%02x", ch);
    else
      out[k++] = (char)ch;
  }
  out[k] = 0;
}

/* iniparser silently drops keys given before any [section], lets a repeated key overwrite
 * the first and reports syntax errors on stderr without the file: scan the file the way
 * iniparser splits it (comments '#'/';', "\" continuation lines, sections and keys
 * lower-cased) and refuse all three with line numbers. */
static sf_status check_lines(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open configuration '%s': %s", path, strerror(errno));
  typedef struct seen {
    char key[320];
    int line;
  } seen;
  seen *tab = NULL;
  size_t n = 0, cap = 0;
  char line[4096], sec[256] = "";
  int ln = 0, cont = 0, insec = 0;
  sf_status st = SF_OK;
  while (st == SF_OK && fgets(line, sizeof line, f)) {
    ln++;
    size_t len = strlen(line);
    while (len > 0 && isspace((unsigned char)line[len - 1])) line[--len] = 0;
    const int was_cont = cont;
    cont = len > 0 && line[len - 1] == '\\';
    if (was_cont) continue; /* the rest of a value continued from the previous line */
    char *s = line + (sf_ini_skip_bom(line, ln) - line);
    while (isspace((unsigned char)*s)) s++;
    if (!*s || *s == '#' || *s == ';') continue;
    if (*s == '[') {
      char *e = strrchr(s, ']');
      if (!e) {
        char shown[320];
        show_line(s, shown, sizeof shown);
        st = SF_ERROR(SF_ECONFIG, "%s:%d: not a valid INI file: expected a section header '[name]', got '%s'", path, ln,
                      shown);
        break;
      }
      *e = 0;
      s++;
      while (isspace((unsigned char)*s)) s++;
      size_t k = strlen(s);
      while (k > 0 && isspace((unsigned char)s[k - 1])) s[--k] = 0;
      snprintf(sec, sizeof sec, "%s", s);
      for (char *q = sec; *q; q++) *q = (char)tolower((unsigned char)*q);
      insec = 1;
      continue;
    }
    char *eq = strchr(s, '=');
    if (!eq) {
      char shown[320];
      show_line(s, shown, sizeof shown);
      st = SF_ERROR(SF_ECONFIG, "%s:%d: not a valid INI file: expected 'key = value', got '%s'", path, ln, shown);
      break;
    }
    *eq = 0;
    size_t k = strlen(s);
    while (k > 0 && isspace((unsigned char)s[k - 1])) s[--k] = 0;
    for (char *q = s; *q; q++) *q = (char)tolower((unsigned char)*q);
    if (!insec) {
      st = SF_ERROR(SF_ECONFIG, "%s:%d: %s: key outside any section (put it under its [section] header)", path, ln, s);
      break;
    }
    char full[320];
    snprintf(full, sizeof full, "%.200s:%.100s", sec, s);
    for (size_t q = 0; q < n; q++)
      if (!strcmp(tab[q].key, full)) {
        st = SF_ERROR(SF_ECONFIG, "%s:%d: [%s] %s: duplicate key (first given at line %d)", path, ln, sec, s,
                      tab[q].line);
        break;
      }
    if (st != SF_OK) break;
    if (n == cap) {
      cap = cap ? 2 * cap : 64;
      seen *t = realloc(tab, cap * sizeof *tab);
      if (!t) {
        st = SF_ERROR(SF_ENOMEM, "out of memory");
        break;
      }
      tab = t;
    }
    snprintf(tab[n].key, sizeof tab[n].key, "%s", full);
    tab[n].line = ln;
    n++;
  }
  free(tab);
  fclose(f);
  return st;
}

sf_status sf_ini_open(sf_ini *c, const char *path) {
  memset(c, 0, sizeof *c);
  c->path = path;
  SF_CHECK(sf_ini_precheck(path, NULL)); /* a directory, a NUL byte (src/io/ini_input.c) */
  SF_CHECK(check_lines(path));
  return sf_ini_load(path, &c->d); /* iniparser without a UTF-8 BOM, its messages escaped */
}

void sf_ini_close(sf_ini *c) {
  if (!c) return;
  if (c->d) iniparser_freedict(c->d);
  c->d = NULL;
}

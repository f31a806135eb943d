/* The one reader of the segflux-cg 1 table (docs/cg.md "CSV schema", docs/analysis.md "Input"):
 * `segflux fit`, `segflux sl --fit`, the bootstrap and `segflux continuum --from` all read CG
 * tables through sf_analysis_table_read, so a table is accepted or refused the same way
 * everywhere (issue 13 item 9).
 *
 * Algorithm: one pass. The first non-blank line must be "# segflux-cg 1" (other versions are
 * refused); the '#' lines before the header are "key = value" metadata, numeric keys must hold a
 * number (or nan) inside their range (diameters, densities, d_s, R, R_D, bin_dx, bin_dz > 0;
 * q >= 0; c_inlet in [0, 1]; frames a non-negative integer), and `mode` is required. The first
 * other line is the header: known names locate the columns (extra columns are kept out of the
 * way, a repeated known name is refused); every later line is one bin, whose known columns must
 * be numbers (empty or nan reads NaN), `flowing` 0 or 1, finite concentrations in [0, 1] with
 * c1 + c2 = 1 (1e-3), `samples`, `n1`, `n2` non-negative, `block` a non-negative integer. A
 * repeated header line among the rows is refused as a row whose fields are not numbers. Every
 * error names the file and the line. A table without data rows is returned (n = 0): the caller
 * says what it needed first (sf_analysis_table_norows gives the message).
 *
 * Data layout: one double array per present column (NULL when absent), row-major order of the
 * file, and the source line of every row for later messages. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/analysis.h"

const char *const sf_analysis_table_cols[SF_CGT_NCOL] = {"x",       "z",       "c1", "c2",  "u1",       "u2",  "w1",
                                                         "w2",      "u",       "w",  "phi", "gammadot", "wp1", "wp2",
                                                         "flowing", "samples", "n1", "n2",  "block"};

static char *trim(char *s) {
  while (*s && isspace((unsigned char)*s)) s++;
  char *e = s + strlen(s);
  while (e > s && isspace((unsigned char)e[-1])) *--e = 0;
  return s;
}

/* Number from a field: empty -> NaN; "nan", "inf" accepted; anything else malformed (0). */
int sf_analysis_parse_number(const char *s, double *v) {
  while (*s && isspace((unsigned char)*s)) s++;
  if (!*s) {
    *v = NAN;
    return 1;
  }
  char *e;
  errno = 0;
  *v = strtod(s, &e);
  while (*e && isspace((unsigned char)*e)) e++;
  return e != s && *e == 0;
}

/* Split line at commas in place; returns the number of fields (at most max stored). */
static int split(char *line, char **f, int max) {
  int n = 0;
  char *p = line;
  for (;;) {
    if (n < max) f[n] = p;
    n++;
    char *c = strchr(p, ',');
    if (!c) break;
    *c = 0;
    p = c + 1;
  }
  return n;
}

/* A numeric metadata key: its field and its admissible range (NaN always admissible). */
typedef struct meta_key {
  const char *name;
  size_t off;
  double lo, hi;
  int lo_open;
  int *seen;
} meta_key;

static sf_status parse_meta(sf_analysis_table *t, char *text, const char *path, long line) {
  sf_analysis_file *fm = &t->meta;
  char *s = trim(text + 1);
  if (!strncmp(s, "segflux-cg", 10) && (s[10] == 0 || isspace((unsigned char)s[10]))) {
    char *v = trim(s + 10);
    if (strcmp(v, "1") != 0)
      return SF_ERROR(SF_EFORMAT, "%s:%ld: unsupported segflux-cg format version '%s' (this reader knows 1)", path,
                      line, v);
    return SF_OK;
  }
  char *eq = strchr(s, '=');
  if (!eq) return SF_OK; /* a free comment */
  *eq = 0;
  char *key = trim(s), *val = trim(eq + 1);
  double v;
  const int isnum = sf_analysis_parse_number(val, &v);
  if (!strcmp(key, "mode")) {
    if (!strcmp(val, "size"))
      fm->mode = SF_ANALYSIS_SIZE;
    else if (!strcmp(val, "density"))
      fm->mode = SF_ANALYSIS_DENSITY;
    else
      return SF_ERROR(SF_EFORMAT, "%s:%ld: mode must be 'size' or 'density', got '%s'", path, line, val);
    t->seen.mode = 1;
    return SF_OK;
  }
  if (!strcmp(key, "species1") || !strcmp(key, "species2")) {
    snprintf(key[7] == '1' ? fm->species1 : fm->species2, sizeof fm->species1, "%s", val);
    return SF_OK;
  }
  const meta_key keys[] = {
      {"d1", offsetof(sf_analysis_file, d1), 0, INFINITY, 1, &t->seen.d1},
      {"d2", offsetof(sf_analysis_file, d2), 0, INFINITY, 1, &t->seen.d2},
      {"rho1", offsetof(sf_analysis_file, rho1), 0, INFINITY, 1, &t->seen.rho1},
      {"rho2", offsetof(sf_analysis_file, rho2), 0, INFINITY, 1, &t->seen.rho2},
      {"d_s", offsetof(sf_analysis_file, d_s), 0, INFINITY, 1, &t->seen.d_s},
      {"R", offsetof(sf_analysis_file, R), 0, INFINITY, 1, &t->seen.R},
      {"R_D", offsetof(sf_analysis_file, R_D), 0, INFINITY, 1, &t->seen.R_D},
      {"q", offsetof(sf_analysis_file, q), 0, INFINITY, 0, NULL},
      {"c_inlet", offsetof(sf_analysis_file, c_inlet), 0, 1, 0, NULL},
      {"bin_dx", offsetof(sf_analysis_file, bin_dx), 0, INFINITY, 1, NULL},
      {"bin_dz", offsetof(sf_analysis_file, bin_dz), 0, INFINITY, 1, NULL},
      {"alpha_deg", offsetof(sf_analysis_file, alpha_deg), -90, 90, 0, NULL},
      {"block_frames", offsetof(sf_analysis_file, block_frames), 0, INFINITY, 1, NULL},
  };
  for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
    if (strcmp(key, keys[k].name)) continue;
    if (!isnum) return SF_ERROR(SF_EFORMAT, "%s:%ld: metadata '%s' is not a number: '%s'", path, line, key, val);
    const int below = keys[k].lo_open ? !(v > keys[k].lo) : !(v >= keys[k].lo);
    if (!isnan(v) && (below || !(v <= keys[k].hi)))
      return SF_ERROR(SF_EFORMAT, "%s:%ld: metadata '%s' = %g is outside its range (%s%g, %g]", path, line, key, v,
                      keys[k].lo_open ? "" : "=", keys[k].lo, keys[k].hi);
    *(double *)((char *)fm + keys[k].off) = v;
    if (keys[k].seen) *keys[k].seen = 1;
    return SF_OK;
  }
  if (!strcmp(key, "frames")) {
    if (!isnum || (!isnan(v) && !(v >= 0 && v == floor(v) && v < 1e15)))
      return SF_ERROR(SF_EFORMAT, "%s:%ld: metadata 'frames' is not a non-negative integer: '%s'", path, line, val);
    fm->frames = isfinite(v) ? (long)v : -1;
    return SF_OK;
  }
  return SF_OK; /* unknown keys (units, tool versions) are kept out of the way */
}

static sf_status table_header(sf_analysis_table *t, char **fields, int nf, const char *path, long lineno) {
  if (!t->seen.mode) return SF_ERROR(SF_EFORMAT, "%s: metadata line '# mode = size|density' missing", path);
  for (int k = 0; k < SF_CGT_NCOL; k++) t->col[k] = -1;
  for (int i = 0; i < nf; i++) {
    const char *name = trim(fields[i]);
    for (int k = 0; k < SF_CGT_NCOL; k++)
      if (!strcmp(name, sf_analysis_table_cols[k])) {
        if (t->col[k] >= 0)
          return SF_ERROR(SF_EFORMAT, "%s:%ld: column '%s' appears twice in the header", path, lineno, name);
        t->col[k] = i;
      }
  }
  t->nhead = nf;
  return SF_OK;
}

static sf_status table_push(sf_analysis_table *t, const double *v, long lineno) {
  if (t->n == t->cap) {
    size_t cap = t->cap;
    for (int k = 0; k < SF_CGT_NCOL; k++) {
      if (t->col[k] < 0) continue;
      size_t c = t->cap;
      SF_CHECK(sf_grow((void **)&t->v[k], &c, t->n + 1, sizeof(double)));
      cap = c;
    }
    size_t c = t->cap;
    SF_CHECK(sf_grow((void **)&t->line, &c, cap, sizeof(long)));
    t->cap = cap;
  }
  for (int k = 0; k < SF_CGT_NCOL; k++)
    if (t->col[k] >= 0) t->v[k][t->n] = v[k];
  t->line[t->n++] = lineno;
  return SF_OK;
}

/* Parse and check one data row. */
static sf_status table_row(sf_analysis_table *t, char **fields, int nf, const char *path, long lineno) {
  if (nf != t->nhead)
    return SF_ERROR(SF_EFORMAT, "%s:%ld: %d fields, but the header has %d", path, lineno, nf, t->nhead);
  double v[SF_CGT_NCOL];
  for (int k = 0; k < SF_CGT_NCOL; k++) {
    v[k] = NAN;
    if (t->col[k] < 0) continue;
    if (!sf_analysis_parse_number(fields[t->col[k]], &v[k]))
      return SF_ERROR(SF_EFORMAT, "%s:%ld: column %s: '%s' is not a number", path, lineno, sf_analysis_table_cols[k],
                      trim(fields[t->col[k]]));
  }
  if (t->col[SF_CGT_FLOWING] >= 0) {
    if (isnan(v[SF_CGT_FLOWING]))
      return SF_ERROR(SF_EFORMAT, "%s:%ld: column flowing is NaN (must be 0 or 1)", path, lineno);
    if (v[SF_CGT_FLOWING] != 0.0 && v[SF_CGT_FLOWING] != 1.0)
      return SF_ERROR(SF_EFORMAT, "%s:%ld: column flowing is %g (must be 0 or 1)", path, lineno, v[SF_CGT_FLOWING]);
  }
  const double c1 = v[SF_CGT_C1], c2 = v[SF_CGT_C2];
  const int f1 = !isnan(c1), f2 = !isnan(c2);
  if ((f1 && !(c1 >= -1e-6 && c1 <= 1 + 1e-6)) || (f2 && !(c2 >= -1e-6 && c2 <= 1 + 1e-6)) ||
      (f1 && f2 && fabs(c1 + c2 - 1.0) > 1e-3) || (t->col[SF_CGT_C2] >= 0 && f1 != f2))
    return SF_ERROR(SF_EFORMAT, "%s:%ld: concentrations c1 = %g, c2 = %g (need 0 <= c_i <= 1 and c1 + c2 = 1)", path,
                    lineno, c1, c2);
  static const int nonneg[] = {SF_CGT_SAMPLES, SF_CGT_N1, SF_CGT_N2, SF_CGT_PHI};
  for (size_t k = 0; k < sizeof nonneg / sizeof nonneg[0]; k++)
    if (v[nonneg[k]] < 0 || isinf(v[nonneg[k]]))
      return SF_ERROR(SF_EFORMAT, "%s:%ld: column %s is %g (must be finite and >= 0)", path, lineno,
                      sf_analysis_table_cols[nonneg[k]], v[nonneg[k]]);
  const double b = v[SF_CGT_BLOCK];
  if (t->col[SF_CGT_BLOCK] >= 0 && !(b >= 0 && b == floor(b) && b < 1e9))
    return SF_ERROR(SF_EFORMAT, "%s:%ld: column block is %g (must be an integer >= 0)", path, lineno, b);
  return table_push(t, v, lineno);
}

static sf_status table_parse(sf_analysis_table *t, FILE *fp, const char *path) {
  sf_status st = SF_OK;
  char *line = NULL, **fields = NULL;
  size_t lcap = 0;
  long lineno = 0;
  int have_header = 0, any_text = 0, fcap = 0;
  ssize_t len;
  while (st == SF_OK && (len = getline(&line, &lcap, fp)) >= 0) {
    lineno++;
    if (memchr(line, 0, (size_t)len)) {
      st = SF_ERROR(SF_EFORMAT, "%s:%ld: NUL byte in the line", path, lineno);
      break;
    }
    while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r')) line[--len] = 0;
    char *s = trim(line);
    if (!*s) continue;
    if (!any_text) {
      any_text = 1;
      if (s[0] != '#' || strncmp(trim(s + 1), "segflux-cg", 10) != 0) {
        st = SF_ERROR(SF_EFORMAT, "%s:%ld: not a segflux-cg table (the first line must be '# segflux-cg 1')", path,
                      lineno);
        break;
      }
    }
    if (s[0] == '#') {
      if (!have_header) st = parse_meta(t, s, path, lineno);
      continue;
    }
    int nf = 1;
    for (const char *c = s; *c; c++) nf += *c == ',';
    if (nf > fcap) {
      free(fields);
      fcap = nf + 16;
      fields = malloc((size_t)fcap * sizeof *fields);
      if (!fields) {
        st = SF_ERROR(SF_ENOMEM, "out of memory");
        break;
      }
    }
    nf = split(s, fields, fcap);
    if (!have_header) {
      st = table_header(t, fields, nf, path, lineno);
      have_header = 1;
      t->head_line = lineno;
    } else {
      st = table_row(t, fields, nf, path, lineno);
    }
  }
  if (st == SF_OK && ferror(fp)) st = SF_ERROR(SF_EIO, "%s: read error", path);
  free(line);
  free(fields);
  if (st == SF_OK) {
    if (!any_text)
      st = SF_ERROR(SF_EFORMAT, "%s: empty file (expected a segflux-cg table)", path);
    else if (!have_header)
      st = SF_ERROR(SF_EFORMAT, "%s:%ld: no header row after the metadata", path, lineno);
  }
  t->meta.rows = (long)t->n;
  t->last_line = lineno;
  return st;
}

sf_status sf_analysis_table_read(const char *path, sf_analysis_table **out) {
  *out = NULL;
  sf_analysis_table *t = calloc(1, sizeof *t);
  if (!t) return SF_ERROR(SF_ENOMEM, "out of memory");
  sf_analysis_file *fm = &t->meta;
  snprintf(fm->path, sizeof fm->path, "%s", path);
  fm->d1 = fm->d2 = fm->rho1 = fm->rho2 = fm->d_s = fm->R = fm->R_D = fm->q = fm->c_inlet = NAN;
  fm->bin_dx = fm->bin_dz = fm->alpha_deg = fm->block_frames = NAN;
  fm->frames = -1;
  for (int k = 0; k < SF_CGT_NCOL; k++) t->col[k] = -1;
  FILE *fp = fopen(path, "r");
  if (!fp) {
    free(t);
    return SF_ERROR(SF_EIO, "cannot open '%s': %s", path, strerror(errno));
  }
  const sf_status st = table_parse(t, fp, path);
  fclose(fp);
  if (st != SF_OK) {
    sf_analysis_table_destroy(&t);
    return st;
  }
  *out = t;
  return SF_OK;
}

void sf_analysis_table_destroy(sf_analysis_table **t) {
  if (!t || !*t) return;
  for (int k = 0; k < SF_CGT_NCOL; k++) free((*t)->v[k]);
  free((*t)->line);
  free(*t);
  *t = NULL;
}

sf_status sf_analysis_table_norows(const sf_analysis_table *t) {
  if (t->n > 0) return SF_OK;
  return SF_ERROR(SF_EFORMAT, "%s:%ld: no data rows after the header", t->meta.path, t->last_line);
}

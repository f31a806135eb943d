/* Reader for the quadratic segregation-velocity coefficients in a fit.json (the output of
 * `segflux fit`, issue 5). Minimal schema (docs/continuum.md):
 *
 *   {"quadratic": {"A_l": 0.29, "B_l": -0.22}}
 *
 * A_l and B_l are the coefficients of the rising species (large, or light) in
 * w_p,l = d_s gammadot [A_l + B_l (1 - c_l)](1 - c_l). Other keys, at any level, are
 * ignored, so the fit may record more (standard errors, the sinking species, Savage-Lun).
 *
 * Algorithm: a recursive-descent parser of RFC 8259 JSON that keeps the path of object keys
 * from the root and records the numbers found at quadratic.A_l and quadratic.B_l. Syntax
 * errors are reported as FILE:LINE:COLUMN. Nesting is limited to 64 levels. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/continuum.h"

typedef struct jp {
  const char *path;
  const char *s, *p;
  int depth;
  const char *key[64]; /* path of keys (pointers into kbuf) */
  char kbuf[64][64];
  double A, B;
  int hasA, hasB, quad_obj, quad_line;
} jp;

static void where(const jp *j, int *line, int *col) {
  *line = 1;
  *col = 1;
  for (const char *q = j->s; q < j->p; q++) {
    if (*q == '\n') {
      (*line)++;
      *col = 1;
    } else {
      (*col)++;
    }
  }
}

static sf_status jerr(const jp *j, const char *what) {
  int line, col;
  where(j, &line, &col);
  return SF_ERROR(SF_EFORMAT, "%s:%d:%d: invalid JSON: %s", j->path, line, col, what);
}

static void ws(jp *j) {
  while (*j->p == ' ' || *j->p == '\t' || *j->p == '\n' || *j->p == '\r') j->p++;
}

/* String into out (truncated to n-1 bytes; escapes decoded, \u kept as '?'). */
static sf_status jstring(jp *j, char *out, size_t n) {
  if (*j->p != '"') return jerr(j, "expected a string");
  j->p++;
  size_t k = 0;
  for (;;) {
    char ch = *j->p;
    if (!ch) return jerr(j, "unterminated string");
    if ((unsigned char)ch < 0x20) return jerr(j, "control character in a string");
    j->p++;
    if (ch == '"') break;
    if (ch == '\\') {
      const char e = *j->p++;
      switch (e) {
        case '"': ch = '"'; break;
        case '\\': ch = '\\'; break;
        case '/': ch = '/'; break;
        case 'b': ch = '\b'; break;
        case 'f': ch = '\f'; break;
        case 'n': ch = '\n'; break;
        case 'r': ch = '\r'; break;
        case 't': ch = '\t'; break;
        case 'u':
          for (int h = 0; h < 4; h++) {
            const char x = *j->p;
            if (!((x >= '0' && x <= '9') || (x >= 'a' && x <= 'f') || (x >= 'A' && x <= 'F')))
              return jerr(j, "bad \\u escape");
            j->p++;
          }
          ch = '?';
          break;
        default: j->p--; return jerr(j, "bad escape in a string");
      }
    }
    if (out && k + 1 < n) out[k++] = ch;
  }
  if (out) out[k] = 0;
  return SF_OK;
}

static sf_status jnumber(jp *j, double *v) {
  const char *q = j->p;
  if (*q == '-') q++;
  if (!(*q >= '0' && *q <= '9')) return jerr(j, "expected a value");
  char *e;
  errno = 0;
  *v = strtod(j->p, &e);
  if (e == j->p || errno == ERANGE || !isfinite(*v)) return jerr(j, "bad number");
  j->p = e;
  return SF_OK;
}

static sf_status jvalue(jp *j) {
  ws(j);
  const char ch = *j->p;
  if (ch == '{') {
    if (j->depth >= 63) return jerr(j, "nested too deeply");
    if (j->depth == 1 && !strcmp(j->key[0], "quadratic")) {
      j->quad_obj = 1;
      int col;
      where(j, &j->quad_line, &col);
    }
    j->p++;
    ws(j);
    if (*j->p == '}') {
      j->p++;
      return SF_OK;
    }
    for (;;) {
      ws(j);
      SF_CHECK(jstring(j, j->kbuf[j->depth], sizeof j->kbuf[j->depth]));
      j->key[j->depth] = j->kbuf[j->depth];
      ws(j);
      if (*j->p != ':') return jerr(j, "expected ':' after a key");
      j->p++;
      j->depth++;
      ws(j);
      /* numbers at quadratic.A_l / quadratic.B_l */
      const int isA = j->depth == 2 && !strcmp(j->key[0], "quadratic") && !strcmp(j->key[1], "A_l");
      const int isB = j->depth == 2 && !strcmp(j->key[0], "quadratic") && !strcmp(j->key[1], "B_l");
      if (isA || isB) {
        double v;
        if (*j->p == '"' || *j->p == '{' || *j->p == '[' || *j->p == 't' || *j->p == 'f' || *j->p == 'n') {
          char what[64];
          snprintf(what, sizeof what, "quadratic.%s must be a number", isA ? "A_l" : "B_l");
          return jerr(j, what);
        }
        SF_CHECK(jnumber(j, &v));
        if (isA) {
          j->A = v;
          j->hasA = 1;
        } else {
          j->B = v;
          j->hasB = 1;
        }
      } else {
        SF_CHECK(jvalue(j));
      }
      j->depth--;
      ws(j);
      if (*j->p == ',') {
        j->p++;
        continue;
      }
      if (*j->p == '}') {
        j->p++;
        return SF_OK;
      }
      return jerr(j, "expected ',' or '}'");
    }
  }
  if (ch == '[') {
    if (j->depth >= 63) return jerr(j, "nested too deeply");
    j->p++;
    ws(j);
    if (*j->p == ']') {
      j->p++;
      return SF_OK;
    }
    /* array elements get an empty key so the object path does not match inside arrays */
    j->kbuf[j->depth][0] = 0;
    j->key[j->depth] = j->kbuf[j->depth];
    j->depth++;
    for (;;) {
      SF_CHECK(jvalue(j));
      ws(j);
      if (*j->p == ',') {
        j->p++;
        continue;
      }
      if (*j->p == ']') {
        j->p++;
        break;
      }
      return jerr(j, "expected ',' or ']'");
    }
    j->depth--;
    return SF_OK;
  }
  if (ch == '"') return jstring(j, NULL, 0);
  if (!strncmp(j->p, "true", 4) || !strncmp(j->p, "null", 4)) {
    j->p += 4;
    return SF_OK;
  }
  if (!strncmp(j->p, "false", 5)) {
    j->p += 5;
    return SF_OK;
  }
  double v;
  return jnumber(j, &v);
}

sf_status sf_ads_fit_load(const char *path, double *A_l, double *B_l) {
  FILE *f = fopen(path, "rb");
  if (!f) return SF_ERROR(SF_EIO, "cannot open fit file '%s': %s", path, strerror(errno));
  size_t cap = 4096, n = 0;
  char *buf = malloc(cap);
  if (!buf) {
    fclose(f);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  for (;;) {
    if (n + 1 >= cap) {
      if (cap > (64u << 20)) {
        free(buf);
        fclose(f);
        return SF_ERROR(SF_EFORMAT, "%s: fit file larger than 64 MiB", path);
      }
      char *nb = realloc(buf, cap * 2);
      if (!nb) {
        free(buf);
        fclose(f);
        return SF_ERROR(SF_ENOMEM, "out of memory");
      }
      buf = nb;
      cap *= 2;
    }
    const size_t r = fread(buf + n, 1, cap - n - 1, f);
    n += r;
    if (r == 0) break;
  }
  const int rerr = ferror(f);
  fclose(f);
  if (rerr) {
    free(buf);
    return SF_ERROR(SF_EIO, "read error on '%s'", path);
  }
  buf[n] = 0;
  if (strlen(buf) != n) {
    free(buf);
    return SF_ERROR(SF_EFORMAT, "%s: NUL byte in the fit file", path);
  }
  jp j;
  memset(&j, 0, sizeof j);
  j.path = path;
  j.s = j.p = buf;
  sf_status st = SF_OK;
  ws(&j);
  if (*j.p != '{') st = jerr(&j, "the top level must be an object");
  if (st == SF_OK) st = jvalue(&j);
  if (st == SF_OK) {
    ws(&j);
    if (*j.p) st = jerr(&j, "unexpected text after the top-level object");
  }
  if (st == SF_OK) {
    if (!j.quad_obj)
      st = SF_ERROR(SF_EFORMAT, "%s: no \"quadratic\" object (expected {\"quadratic\": {\"A_l\": .., \"B_l\": ..}})",
                    path);
    else if (!j.hasA || !j.hasB)
      st = SF_ERROR(SF_EFORMAT, "%s:%d: the \"quadratic\" object needs the numbers \"A_l\" and \"B_l\"%s", path,
                    j.quad_line, j.hasA ? " (B_l missing)" : j.hasB ? " (A_l missing)" : "");
  }
  free(buf);
  if (st != SF_OK) return st;
  *A_l = j.A;
  *B_l = j.B;
  return SF_OK;
}

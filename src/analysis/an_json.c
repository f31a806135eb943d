/* JSON for the analysis: number and string output, and a minimal reader for the aggregate step
 * (it reads the fit.json files that `segflux fit` wrote).
 *
 * Reader algorithm: recursive descent over RFC 8259 JSON, flattening every scalar into an
 * entry keyed by its path ("quadratic.A_l", "inputs[0].path"); lookups scan the entries.
 * Errors give FILE:LINE:COLUMN. Nesting is limited to 32 levels, paths to 256 bytes.
 *
 * Also the small output helpers shared by the writers (paths, CSV numbers, gnuplot
 * terminals, labels). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

void sf_an_json_num(FILE *f, double v) {
  if (isfinite(v)) fprintf(f, "%.10g", v);
  else fputs("null", f);
}

void sf_an_json_str(FILE *f, const char *s) {
  fputc('"', f);
  for (; *s; s++) {
    const unsigned char c = (unsigned char)*s;
    if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
    else if (c == '\n') fputs("\\n", f);
    else if (c == '\t') fputs("\\t", f);
    else if (c < 0x20) fprintf(f, "\\u%04x", c);
    else fputc(c, f);
  }
  fputc('"', f);
}

void sf_an_csv_num(FILE *f, double v) {
  if (isnan(v)) fputs("nan", f);
  else fprintf(f, "%.10g", v);
}

sf_status sf_an_path(char *buf, size_t n, const char *dir, const char *name) {
  const int k = snprintf(buf, n, "%s/%s", dir, name);
  if (k < 0 || (size_t)k >= n) return SF_ERROR(SF_EINVAL, "path too long: %s/%s", dir, name);
  return SF_OK;
}

void sf_an_gp_begin(FILE *f, const char *base, double w, double h) {
  fprintf(f,
          "set encoding utf8\n"
          "do for [sf_term = 1:2] {\n"
          "  if (sf_term == 1) {\n"
          "    if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
          "      set terminal pngcairo enhanced size %d,%d font 'Sans,17' linewidth 2\n"
          "    } else {\n"
          "      set terminal png enhanced size %d,%d font ',14'\n"
          "    }\n"
          "    set output '%s.png'\n"
          "  } else {\n"
          "    if (strstrt(GPVAL_TERMINALS, 'pdfcairo') > 0) {\n"
          "      set terminal pdfcairo enhanced size %.2fin,%.2fin font 'Sans,11' linewidth 1.5\n"
          "      set output '%s.pdf'\n"
          "    } else {\n"
          "      set terminal svg enhanced size %d,%d font 'Sans,17' linewidth 2\n"
          "      set output '%s.svg'\n"
          "    }\n"
          "  }\n",
          (int)(w * 150), (int)(h * 150), (int)(w * 150), (int)(h * 150), base, w, h, base, (int)(w * 150),
          (int)(h * 150), base);
}

void sf_an_gp_end(FILE *f) { fputs("  set output\n}\n", f); }

void sf_an_labels_get(sf_analysis_mode mode, sf_an_labels *l) {
  if (mode == SF_ANALYSIS_SIZE) {
    l->c1 = "c_s";
    l->c1_peak = "c_{s,peak}";
    l->ratio = "R";
    l->s1 = "s";
    l->s2 = "l";
    l->n1 = "small";
    l->n2 = "large";
    l->cin = "c_{s,inlet}";
  } else {
    l->c1 = "c_H";
    l->c1_peak = "c_{H,peak}";
    l->ratio = "R_D";
    l->s1 = "H";
    l->s2 = "L";
    l->n1 = "heavy";
    l->n2 = "light";
    l->cin = "c_{H,inlet}";
  }
}

/* ---- reader ---- */

enum { J_NUM, J_STR, J_BOOL, J_NULL };

typedef struct jent {
  char *path;
  int type;
  double num;
  char *str;
} jent;

struct sf_analysis_json {
  jent *e;
  size_t n, cap;
};

typedef struct jp {
  const char *file, *s, *p;
  sf_analysis_json *j;
  int depth;
} jp;

static sf_status jerr(const jp *j, const char *what) {
  int line = 1, col = 1;
  for (const char *q = j->s; q < j->p; q++) {
    if (*q == '\n') {
      line++;
      col = 1;
    } else {
      col++;
    }
  }
  return SF_ERROR(SF_EFORMAT, "%s:%d:%d: invalid JSON: %s", j->file, line, col, what);
}

static void ws(jp *j) {
  while (*j->p == ' ' || *j->p == '\t' || *j->p == '\n' || *j->p == '\r') j->p++;
}

static sf_status add(jp *j, const char *path, int type, double num, const char *str) {
  sf_analysis_json *J = j->j;
  if (J->n == J->cap) {
    const size_t nc = J->cap ? 2 * J->cap : 64;
    jent *e = realloc(J->e, nc * sizeof *e);
    if (!e) return SF_ERROR(SF_ENOMEM, "out of memory");
    J->e = e;
    J->cap = nc;
  }
  jent *e = &J->e[J->n];
  e->path = strdup(path);
  e->str = str ? strdup(str) : NULL;
  e->type = type;
  e->num = num;
  if (!e->path || (str && !e->str)) {
    free(e->path);
    free(e->str);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  J->n++;
  return SF_OK;
}

static sf_status jstring(jp *j, char *out, size_t n) {
  if (*j->p != '"') return jerr(j, "expected a string");
  j->p++;
  size_t k = 0;
  for (;;) {
    char c = *j->p;
    if (c == 0) return jerr(j, "unterminated string");
    j->p++;
    if (c == '"') break;
    if (c == '\\') {
      const char e = *j->p++;
      switch (e) {
        case 'n': c = '\n'; break;
        case 't': c = '\t'; break;
        case 'r': c = '\r'; break;
        case 'b': c = '\b'; break;
        case 'f': c = '\f'; break;
        case '/': c = '/'; break;
        case '\\': c = '\\'; break;
        case '"': c = '"'; break;
        case 'u':
          for (int h = 0; h < 4; h++)
            if (!*j->p++) return jerr(j, "bad \\u escape");
          c = '?';
          break;
        default: return jerr(j, "bad escape");
      }
    }
    if (k + 1 < n) out[k++] = c;
  }
  out[k] = 0;
  return SF_OK;
}

static sf_status jvalue(jp *j, const char *path) {
  if (++j->depth > 32) return jerr(j, "nesting deeper than 32 levels");
  ws(j);
  sf_status st = SF_OK;
  const char c = *j->p;
  char sub[256];
  if (c == '{') {
    j->p++;
    ws(j);
    if (*j->p == '}') {
      j->p++;
    } else {
      for (;;) {
        ws(j);
        char key[128];
        SF_CHECK(jstring(j, key, sizeof key));
        ws(j);
        if (*j->p != ':') return jerr(j, "expected ':'");
        j->p++;
        snprintf(sub, sizeof sub, "%s%s%s", path, *path ? "." : "", key);
        SF_CHECK(jvalue(j, sub));
        ws(j);
        if (*j->p == ',') {
          j->p++;
          continue;
        }
        if (*j->p == '}') {
          j->p++;
          break;
        }
        return jerr(j, "expected ',' or '}'");
      }
    }
  } else if (c == '[') {
    j->p++;
    ws(j);
    if (*j->p == ']') {
      j->p++;
    } else {
      for (int i = 0;; i++) {
        snprintf(sub, sizeof sub, "%s[%d]", path, i);
        SF_CHECK(jvalue(j, sub));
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
    }
  } else if (c == '"') {
    char buf[2048];
    SF_CHECK(jstring(j, buf, sizeof buf));
    st = add(j, path, J_STR, NAN, buf);
  } else if (!strncmp(j->p, "true", 4) || !strncmp(j->p, "false", 5)) {
    const int t = j->p[0] == 't';
    j->p += t ? 4 : 5;
    st = add(j, path, J_BOOL, t, NULL);
  } else if (!strncmp(j->p, "null", 4)) {
    j->p += 4;
    st = add(j, path, J_NULL, NAN, NULL);
  } else if (c == '-' || (c >= '0' && c <= '9')) {
    char *e;
    errno = 0;
    const double v = strtod(j->p, &e);
    if (e == j->p) return jerr(j, "bad number");
    j->p = e;
    st = add(j, path, J_NUM, v, NULL);
  } else {
    return jerr(j, "unexpected character");
  }
  j->depth--;
  return st;
}

void sf_analysis_json_destroy(sf_analysis_json **j) {
  if (!j || !*j) return;
  for (size_t i = 0; i < (*j)->n; i++) {
    free((*j)->e[i].path);
    free((*j)->e[i].str);
  }
  free((*j)->e);
  free(*j);
  *j = NULL;
}

sf_status sf_analysis_json_load(const char *path, sf_analysis_json **out) {
  *out = NULL;
  FILE *f = fopen(path, "rb");
  if (!f) return SF_ERROR(SF_EIO, "cannot open '%s': %s", path, strerror(errno));
  size_t cap = 1 << 16, n = 0;
  char *buf = malloc(cap + 1);
  if (!buf) {
    fclose(f);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  size_t k;
  while ((k = fread(buf + n, 1, cap - n, f)) > 0) {
    n += k;
    if (n == cap) {
      char *nb = realloc(buf, 2 * cap + 1);
      if (!nb) {
        free(buf);
        fclose(f);
        return SF_ERROR(SF_ENOMEM, "out of memory");
      }
      buf = nb;
      cap *= 2;
    }
  }
  fclose(f);
  buf[n] = 0;
  sf_analysis_json *J = calloc(1, sizeof *J);
  if (!J) {
    free(buf);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  jp j = {.file = path, .s = buf, .p = buf, .j = J, .depth = 0};
  ws(&j);
  sf_status st = *j.p ? jvalue(&j, "") : SF_ERROR(SF_EFORMAT, "%s: empty file (expected JSON)", path);
  if (st == SF_OK) {
    ws(&j);
    if (*j.p) st = jerr(&j, "trailing characters after the value");
  }
  free(buf);
  if (st != SF_OK) {
    sf_analysis_json_destroy(&J);
    return st;
  }
  *out = J;
  return SF_OK;
}

static const jent *find(const sf_analysis_json *j, const char *path) {
  for (size_t i = 0; i < j->n; i++)
    if (!strcmp(j->e[i].path, path)) return &j->e[i];
  return NULL;
}

int sf_analysis_json_number(const sf_analysis_json *j, const char *path, double *v) {
  const jent *e = find(j, path);
  if (!e || (e->type != J_NUM && e->type != J_NULL && e->type != J_BOOL)) return 0;
  *v = e->num;
  return 1;
}

int sf_analysis_json_string(const sf_analysis_json *j, const char *path, const char **s) {
  const jent *e = find(j, path);
  if (!e || e->type != J_STR) return 0;
  *s = e->str;
  return 1;
}

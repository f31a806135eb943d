/* JSON reading for segflux's own result files, on jansson (Debian libjansson-dev).
 *
 * sf_json_load parses a file with json_load_file (jansson reports line and column of syntax
 * errors); lookups walk a path "key.key[index].key" from the root object one segment at a
 * time with json_object_get / json_array_get. Writing JSON stays with each writer (fprintf
 * of numbers with a fixed format and null for non-finite values, sf_json_put_number). */
#define _POSIX_C_SOURCE 200809L
#include "segflux/json.h"

#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct sf_json {
  json_t *root;
  char *path;
};

sf_status sf_json_load(const char *path, sf_json **out) {
  *out = NULL;
  json_error_t e;
  json_t *root = json_load_file(path, JSON_DECODE_ANY, &e);
  if (!root) {
    if (e.line < 0) return SF_ERROR(SF_EIO, "%s: cannot read JSON: %s", path, e.text);
    return SF_ERROR(SF_EFORMAT, "%s:%d:%d: invalid JSON: %s", path, e.line, e.column, e.text);
  }
  sf_json *j = calloc(1, sizeof *j);
  if (!j || !(j->path = strdup(path))) {
    free(j);
    json_decref(root);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  j->root = root;
  *out = j;
  return SF_OK;
}

void sf_json_destroy(sf_json **pj) {
  if (!pj || !*pj) return;
  json_decref((*pj)->root);
  free((*pj)->path);
  free(*pj);
  *pj = NULL;
}

const char *sf_json_path(const sf_json *j) { return j->path; }

/* Walk "a.b[2].c" from the root; NULL when any segment is missing or malformed. */
static json_t *lookup(const sf_json *j, const char *path) {
  json_t *v = j->root;
  const char *p = path;
  char key[256];
  while (*p && v) {
    if (*p == '[') {
      char *end;
      const long i = strtol(p + 1, &end, 10);
      if (end == p + 1 || *end != ']' || i < 0 || !json_is_array(v)) return NULL;
      v = json_array_get(v, (size_t)i);
      p = end + 1;
    } else {
      if (*p == '.') p++;
      const size_t n = strcspn(p, ".[");
      if (n == 0 || n >= sizeof key || !json_is_object(v)) return NULL;
      memcpy(key, p, n);
      key[n] = 0;
      v = json_object_get(v, key);
      p += n;
    }
  }
  return v;
}

int sf_json_has(const sf_json *j, const char *path) { return lookup(j, path) != NULL; }

int sf_json_number(const sf_json *j, const char *path, double *v) {
  const json_t *x = lookup(j, path);
  if (!x) return 0;
  if (json_is_number(x)) *v = json_number_value(x);
  else if (json_is_null(x)) *v = NAN;
  else if (json_is_boolean(x)) *v = json_is_true(x) ? 1.0 : 0.0;
  else return 0;
  return 1;
}

int sf_json_string(const sf_json *j, const char *path, const char **s) {
  const json_t *x = lookup(j, path);
  if (!x || !json_is_string(x)) return 0;
  *s = json_string_value(x);
  return 1;
}

long sf_json_array_size(const sf_json *j, const char *path) {
  const json_t *x = lookup(j, path);
  return x && json_is_array(x) ? (long)json_array_size(x) : -1;
}

int sf_json_put_number(FILE *f, int prec, double v) {
  if (!isfinite(v)) {
    fputs("null", f);
    return 1;
  }
  fprintf(f, "%.*g", prec, v);
  return 0;
}

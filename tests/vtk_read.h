/* Test-side reader for the VTK XML files segflux writes (raw appended data, UInt64 headers):
 * loads a file, splits it into the XML part and the appended block, finds a DataArray by its
 * Name and returns its declared type, components, offset, the UInt64 byte count stored at
 * that offset and a pointer to its bytes. Independent of src/io/vtk.c on purpose: it parses
 * what is on disk, so the tests check the file, not the writer's own bookkeeping.
 * Header-only, for tests/unit/vtk_output.c and tests/paraview/write_sample.c. */
#ifndef SF_VTK_READ_H
#define SF_VTK_READ_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define VTKR_FN static __attribute__((unused))

typedef struct vtkr_file {
  unsigned char *buf; /* whole file, NUL-terminated */
  size_t len;
  char *xml;                 /* NUL-terminated copy of everything before <AppendedData */
  const unsigned char *app;  /* first byte after the '_' (NULL: no appended block) */
  size_t applen;             /* bytes from app to the end of the file */
} vtkr_file;

typedef struct vtkr_array {
  char type[16];
  int ncomp;
  uint64_t offset;
  uint64_t nbytes; /* the UInt64 stored at app + offset */
  const unsigned char *data;
} vtkr_array;

VTKR_FN const unsigned char *vtkr_memfind(const unsigned char *h, size_t hn, const char *needle) {
  const size_t nn = strlen(needle);
  for (size_t i = 0; i + nn <= hn; i++)
    if (memcmp(h + i, needle, nn) == 0) return h + i;
  return NULL;
}

/* 0 on success. */
VTKR_FN int vtkr_load(const char *path, vtkr_file *f) {
  memset(f, 0, sizeof *f);
  FILE *fp = fopen(path, "rb");
  if (!fp) return -1;
  fseek(fp, 0, SEEK_END);
  const long sz = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  if (sz < 0) {
    fclose(fp);
    return -1;
  }
  f->buf = malloc((size_t)sz + 1);
  if (!f->buf || fread(f->buf, 1, (size_t)sz, fp) != (size_t)sz) {
    fclose(fp);
    free(f->buf);
    f->buf = NULL;
    return -1;
  }
  fclose(fp);
  f->buf[sz] = 0;
  f->len = (size_t)sz;
  const unsigned char *ad = vtkr_memfind(f->buf, f->len, "<AppendedData encoding=\"raw\">");
  const size_t xlen = ad ? (size_t)(ad - f->buf) : f->len;
  f->xml = malloc(xlen + 1);
  if (!f->xml) return -1;
  memcpy(f->xml, f->buf, xlen);
  f->xml[xlen] = 0;
  if (ad) {
    const unsigned char *u = memchr(ad, '_', f->len - (size_t)(ad - f->buf));
    if (!u) return -1;
    f->app = u + 1;
    f->applen = f->len - (size_t)(f->app - f->buf);
  }
  return 0;
}

VTKR_FN void vtkr_free(vtkr_file *f) {
  free(f->buf);
  free(f->xml);
  memset(f, 0, sizeof *f);
}

/* Value of attr="..." in the first element of the XML part that has it, as a long; -1 absent. */
VTKR_FN long vtkr_attr_long(const vtkr_file *f, const char *attr) {
  char key[64];
  snprintf(key, sizeof key, " %s=\"", attr);
  const char *s = strstr(f->xml, key);
  return s ? strtol(s + strlen(key), NULL, 10) : -1;
}

/* Copy attribute attr of the element [el, end) into out; 0 found. */
VTKR_FN int vtkr_el_attr(const char *el, const char *end, const char *attr, char *out, size_t cap) {
  char key[64];
  snprintf(key, sizeof key, " %s=\"", attr);
  const char *s = strstr(el, key);
  if (!s || s >= end) return -1;
  s += strlen(key);
  const char *q = strchr(s, '"');
  if (!q || q > end || (size_t)(q - s) >= cap) return -1;
  memcpy(out, s, (size_t)(q - s));
  out[q - s] = 0;
  return 0;
}

/* Find the appended DataArray called name; 0 found (and its byte count lies inside the file). */
VTKR_FN int vtkr_find(const vtkr_file *f, const char *name, vtkr_array *a) {
  memset(a, 0, sizeof *a);
  char key[80];
  snprintf(key, sizeof key, " Name=\"%s\"", name);
  const char *s = strstr(f->xml, key);
  if (!s || !f->app) return -1;
  const char *el = s;
  while (el > f->xml && strncmp(el, "<DataArray", 10) != 0) el--;
  const char *end = strchr(s, '>');
  char comp[16], off[32], fmt[16];
  if (!end || vtkr_el_attr(el, end, "type", a->type, sizeof a->type) != 0 ||
      vtkr_el_attr(el, end, "NumberOfComponents", comp, sizeof comp) != 0 ||
      vtkr_el_attr(el, end, "offset", off, sizeof off) != 0 || vtkr_el_attr(el, end, "format", fmt, sizeof fmt) != 0 ||
      strcmp(fmt, "appended") != 0)
    return -1;
  a->ncomp = atoi(comp);
  a->offset = strtoull(off, NULL, 10);
  if (a->offset + 8 > f->applen) return -1;
  memcpy(&a->nbytes, f->app + a->offset, 8);
  if (a->offset + 8 + a->nbytes > f->applen) return -1;
  a->data = f->app + a->offset + 8;
  return 0;
}

/* Total bytes of the appended block if the appended DataArrays, in offset order, tile it
 * exactly from offset 0 without gaps or overlaps; (uint64_t)-1 otherwise. */
VTKR_FN uint64_t vtkr_tiling(const vtkr_file *f) {
  uint64_t offs[64];
  int n = 0;
  for (const char *s = strstr(f->xml, "format=\"appended\" offset=\""); s && n < 64;
       s = strstr(s + 1, "format=\"appended\" offset=\""))
    offs[n++] = strtoull(s + strlen("format=\"appended\" offset=\""), NULL, 10);
  for (int i = 1; i < n; i++)
    for (int j = i; j > 0 && offs[j] < offs[j - 1]; j--) {
      const uint64_t t = offs[j];
      offs[j] = offs[j - 1];
      offs[j - 1] = t;
    }
  uint64_t pos = 0;
  for (int i = 0; i < n; i++) {
    if (offs[i] != pos || pos + 8 > f->applen) return (uint64_t)-1;
    uint64_t nb;
    memcpy(&nb, f->app + pos, 8);
    pos += 8 + nb;
  }
  return pos <= f->applen ? pos : (uint64_t)-1;
}

#endif

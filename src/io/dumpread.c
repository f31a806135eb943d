/* Reader for LAMMPS / LIGGGHTS "dump custom" text (include/segflux/dumpread.h).
 *
 * Format (one frame; blocks in any order, ATOMS last):
 *   ITEM: TIME                      (optional, LAMMPS "dump_modify time yes", segflux)
 *   ITEM: TIMESTEP
 *   ITEM: NUMBER OF ATOMS
 *   ITEM: BOX BOUNDS [xy xz yz] xx yy zz   then 3 lines "lo hi [tilt]"
 *   ITEM: ATOMS col1 col2 ...        then one line of values per atom
 * Any other "ITEM: ..." block is skipped up to the next "ITEM:" line.
 *
 * Input goes through one line source: zlib's gzread (which reads plain files transparently,
 * so gzip is recognised from the content) or a memory buffer, in 256 KiB blocks, lines of at
 * most 1 MiB. Each atom line is split into whitespace tokens and only the mapped columns are
 * converted (strtod / strtoll, whole token, finite). Arrays grow geometrically with the atoms
 * actually read, never with the declared count, so a corrupt count cannot exhaust memory.
 * Every error names the file and line (SF_EFORMAT; SF_EIO for open and read errors). At the
 * end of every file gzerror and gzeof must report a clean end: a gzip stream without its
 * trailer is refused, even when it was cut at a frame boundary. Implausible frames are
 * refused too: inverted box bounds, radius, mass or density <= 0.
 *
 * Scaled coordinates: x = xlo + xs lx (+ ys xy + zs xz for a triclinic box, whose bounds
 * lines hold xlo_bound, xhi_bound, tilt as LAMMPS documents for dump files: xlo = xlo_bound -
 * min(0, xy, xz, xy + xz), xhi = xhi_bound - max(0, xy, xz, xy + xz), ylo = ylo_bound -
 * min(0, yz), yhi = yhi_bound - max(0, yz)). Reference: LAMMPS manual, "dump" command. */
#define _POSIX_C_SOURCE 200809L
#include "segflux/dumpread.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#define DR_BUF (256u * 1024u)
#define DR_LINE_MAX (1u << 20)
#define DR_MAX_COLS 4096
#define DR_FIRST_RESERVE 65536

enum { R_ID, R_TYPE, R_X, R_Y, R_Z, R_VX, R_VY, R_VZ, R_RAD, R_MASS, R_DENS, R_N };

struct sf_dumpread {
  char **paths;
  size_t npaths, ipath; /* ipath: index of the open file */
  gzFile gz;
  const char *mem;
  size_t memlen, mempos;
  int is_mem, open, eof;
  char name[512];
  long line; /* number of the line last returned */
  char *buf;
  size_t blen, bpos;
  char *ln;
  size_t lncap, lnlen;
  int pushed;
  /* token pointers of the current atom line */
  char **tok;
};

void sf_dump_frame_init(sf_dump_frame *f) {
  memset(f, 0, sizeof *f);
  f->step = -1;
  f->time = NAN;
  for (int d = 0; d < 3; d++) f->lo[d] = f->hi[d] = NAN;
}

void sf_dump_frame_free(sf_dump_frame *f) {
  if (!f) return;
  free(f->id);
  free(f->type);
  free(f->x);
  free(f->y);
  free(f->z);
  free(f->vx);
  free(f->vy);
  free(f->vz);
  free(f->radius);
  free(f->mass);
  free(f->density);
  sf_dump_frame_init(f);
}

static void set_name(sf_dumpread *r, const char *name) {
  snprintf(r->name, sizeof r->name, "%s", name);
}

static sf_status open_file(sf_dumpread *r, size_t i) {
  const char *path = r->paths[i];
  set_name(r, path);
  r->line = 0;
  r->eof = 0;
  r->blen = r->bpos = 0;
  r->pushed = 0;
  errno = 0;
  r->gz = gzopen(path, "rb");
  if (!r->gz) return SF_ERROR(SF_EIO, "cannot open dump file '%s': %s", path, errno ? strerror(errno) : "gzopen failed");
  gzbuffer(r->gz, DR_BUF);
  r->ipath = i;
  r->open = 1;
  return SF_OK;
}

static void close_file(sf_dumpread *r) {
  if (r->gz) gzclose(r->gz);
  r->gz = NULL;
  r->open = 0;
}

static sf_status alloc_common(sf_dumpread *r) {
  r->buf = malloc(DR_BUF);
  r->lncap = 4096;
  r->ln = malloc(r->lncap);
  r->tok = malloc(sizeof(char *) * (DR_MAX_COLS + 1));
  if (!r->buf || !r->ln || !r->tok) return SF_ERROR(SF_ENOMEM, "out of memory (dump reader)");
  return SF_OK;
}

sf_status sf_dumpread_open(sf_dumpread **out, const char *const *paths, size_t npaths) {
  *out = NULL;
  if (npaths == 0) return SF_ERROR(SF_EINVAL, "no dump files given");
  sf_dumpread *r = calloc(1, sizeof *r);
  if (!r) return SF_ERROR(SF_ENOMEM, "out of memory (dump reader)");
  r->paths = calloc(npaths, sizeof(char *));
  sf_status st = r->paths ? alloc_common(r) : SF_ERROR(SF_ENOMEM, "out of memory (dump reader)");
  for (size_t i = 0; st == SF_OK && i < npaths; i++) {
    r->paths[i] = malloc(strlen(paths[i]) + 1);
    if (!r->paths[i]) st = SF_ERROR(SF_ENOMEM, "out of memory (dump reader)");
    else strcpy(r->paths[i], paths[i]);
  }
  r->npaths = npaths;
  if (st == SF_OK) st = open_file(r, 0);
  if (st != SF_OK) {
    sf_dumpread_close(&r);
    return st;
  }
  *out = r;
  return SF_OK;
}

sf_status sf_dumpread_open_mem(sf_dumpread **out, const char *data, size_t len, const char *name) {
  *out = NULL;
  sf_dumpread *r = calloc(1, sizeof *r);
  if (!r) return SF_ERROR(SF_ENOMEM, "out of memory (dump reader)");
  const sf_status st = alloc_common(r);
  if (st != SF_OK) {
    sf_dumpread_close(&r);
    return st;
  }
  r->is_mem = 1;
  r->mem = data;
  r->memlen = len;
  r->open = 1;
  r->npaths = 1;
  set_name(r, name ? name : "(memory)");
  *out = r;
  return SF_OK;
}

void sf_dumpread_close(sf_dumpread **pr) {
  if (!pr || !*pr) return;
  sf_dumpread *r = *pr;
  close_file(r);
  for (size_t i = 0; r->paths && i < r->npaths; i++) free(r->paths[i]);
  free(r->paths);
  free(r->buf);
  free(r->ln);
  free(r->tok);
  free(r);
  *pr = NULL;
}

/* Refill the block buffer from the file; 0 at the end, -1 on error (recorded). */
static int fill(sf_dumpread *r) {
  const int k = gzread(r->gz, r->buf, DR_BUF);
  if (k < 0) {
    int zerr = 0;
    const char *msg = gzerror(r->gz, &zerr);
    SF_ERROR(SF_EIO, "%s:%ld: read error (%s)", r->name, r->line + 1,
             zerr == Z_BUF_ERROR ? "gzip data truncated" : msg ? msg : "unknown");
    return -1;
  }
  if (k == 0) {
    /* the end of the input: a gzip stream cut short (inside a member or before its trailer)
     * ends with Z_BUF_ERROR instead of an error from gzread */
    int zerr = Z_OK;
    gzerror(r->gz, &zerr);
    if (zerr != Z_OK || !gzeof(r->gz)) {
      SF_ERROR(SF_EFORMAT,
               "%s:%ld: gzip data truncated (the file ends inside its compressed stream or lacks the "
               "gzip trailer: an interrupted copy or write?)",
               r->name, r->line + 1);
      return -1;
    }
  }
  r->blen = (size_t)k;
  r->bpos = 0;
  return k > 0;
}

static int append(sf_dumpread *r, const char *s, size_t n) {
  if (r->lnlen + n + 1 > r->lncap) {
    if (r->lnlen + n + 1 > DR_LINE_MAX) {
      SF_ERROR(SF_EFORMAT, "%s:%ld: line longer than %u bytes (not a dump file?)", r->name, r->line + 1, DR_LINE_MAX);
      return -1;
    }
    size_t nc = r->lncap * 2;
    while (nc < r->lnlen + n + 1) nc *= 2;
    if (nc > DR_LINE_MAX) nc = DR_LINE_MAX;
    char *p = realloc(r->ln, nc);
    if (!p) {
      SF_ERROR(SF_ENOMEM, "out of memory (dump reader line)");
      return -1;
    }
    r->ln = p;
    r->lncap = nc;
  }
  memcpy(r->ln + r->lnlen, s, n);
  r->lnlen += n;
  return 0;
}

/* Next line into r->ln (NUL-terminated, without "\r\n"): 1, 0 at the end of the current
 * source, -1 on error (recorded). */
static int get_line(sf_dumpread *r) {
  if (r->pushed) {
    r->pushed = 0;
    r->line++;
    return 1;
  }
  if (r->eof) return 0;
  r->lnlen = 0;
  int any = 0;
  for (;;) {
    const char *base;
    size_t avail;
    if (r->is_mem) {
      base = r->mem + r->mempos;
      avail = r->memlen - r->mempos;
    } else {
      if (r->bpos >= r->blen) {
        const int k = fill(r);
        if (k < 0) return -1;
        if (k == 0) avail = 0, base = r->buf;
        else base = r->buf, avail = r->blen;
      } else {
        base = r->buf + r->bpos;
        avail = r->blen - r->bpos;
      }
    }
    if (avail == 0) {
      r->eof = 1;
      if (!any) return 0;
      break;
    }
    any = 1;
    const char *nl = memchr(base, '\n', avail);
    const size_t n = nl ? (size_t)(nl - base) : avail;
    if (append(r, base, n) < 0) return -1;
    const size_t used = n + (nl ? 1 : 0);
    if (r->is_mem) r->mempos += used;
    else r->bpos += used;
    if (nl) break;
  }
  r->line++;
  if (r->lnlen > 0 && r->ln[r->lnlen - 1] == '\r') r->lnlen--;
  r->ln[r->lnlen] = 0;
  if (memchr(r->ln, 0, r->lnlen)) {
    SF_ERROR(SF_EFORMAT, "%s:%ld: NUL byte in the text (binary or damaged file)", r->name, r->line);
    return -1;
  }
  return 1;
}

static void push_back(sf_dumpread *r) {
  r->pushed = 1;
  r->line--;
}

static int blank(const char *s) {
  while (*s && isspace((unsigned char)*s)) s++;
  return *s == 0;
}

/* Split s in place into at most max tokens; returns the count, or max + 1 when there are
 * more. */
static int split(char *s, char **tok, int max) {
  int n = 0;
  for (;;) {
    while (*s == ' ' || *s == '\t' || *s == '\v' || *s == '\f' || *s == '\r') s++;
    if (!*s) return n;
    if (n == max) return max + 1;
    tok[n++] = s;
    while (*s && !(*s == ' ' || *s == '\t' || *s == '\v' || *s == '\f' || *s == '\r')) s++;
    if (*s) *s++ = 0;
  }
}

static int to_double(const char *s, double *v) {
  char *e;
  *v = strtod(s, &e);
  return e != s && *e == 0 && isfinite(*v);
}

static int to_int64(const char *s, int64_t *v) {
  char *e;
  errno = 0;
  const long long x = strtoll(s, &e, 10);
  if (e != s && *e == 0 && errno == 0) {
    *v = x;
    return 1;
  }
  double d;
  if (to_double(s, &d) && d == floor(d) && fabs(d) < 9.0e15) { /* e.g. "1e3" or "2.0" */
    *v = (int64_t)d;
    return 1;
  }
  return 0;
}

/* The value line after an ITEM: header. */
static sf_status value_line(sf_dumpread *r, const char *item) {
  const int k = get_line(r);
  if (k < 0) return SF_EFORMAT;
  if (k == 0) return SF_ERROR(SF_EFORMAT, "%s:%ld: file ends after 'ITEM: %s' (truncated)", r->name, r->line, item);
  return SF_OK;
}

static sf_status grow_frame(sf_dump_frame *f, size_t need, size_t declared) {
  if (need <= f->cap) return SF_OK;
  size_t nc = f->cap ? f->cap + f->cap / 2 : (declared < DR_FIRST_RESERVE ? declared : DR_FIRST_RESERVE);
  if (nc < need) nc = need;
  if (nc > declared && declared >= need) nc = declared;
#define DR_GROW(arr, T)                                  \
  do {                                                   \
    T *p_ = realloc(f->arr, nc * sizeof(T));             \
    if (!p_) return SF_ERROR(SF_ENOMEM, "out of memory reading a dump frame of %zu atoms", nc); \
    f->arr = p_;                                         \
  } while (0)
  DR_GROW(id, int64_t);
  DR_GROW(type, int);
  DR_GROW(x, double);
  DR_GROW(y, double);
  DR_GROW(z, double);
  DR_GROW(vx, double);
  DR_GROW(vy, double);
  DR_GROW(vz, double);
  DR_GROW(radius, double);
  DR_GROW(mass, double);
  DR_GROW(density, double);
#undef DR_GROW
  f->cap = nc;
  return SF_OK;
}

/* Column roles from the ATOMS header tokens. kind[] records the variant: for x, y, z 0 = plain,
 * 1 = unwrapped (xu), 2 = scaled (xs), 3 = scaled unwrapped (xsu); for the radius 0 = radius,
 * 1 = diameter. Among variants the lower kind wins; among duplicates the first column. */
static void map_columns(char **tok, int ncols, int col[R_N], int kind[R_N], char names[R_N][16]) {
  for (int i = 0; i < R_N; i++) col[i] = -1, kind[i] = 99;
  static const char *const axes[3] = {"x", "y", "z"};
  for (int c = 0; c < ncols; c++) {
    const char *t = tok[c];
    int role = -1, kd = 0;
    if (!strcmp(t, "id")) role = R_ID;
    else if (!strcmp(t, "type")) role = R_TYPE;
    else if (!strcmp(t, "vx")) role = R_VX;
    else if (!strcmp(t, "vy")) role = R_VY;
    else if (!strcmp(t, "vz")) role = R_VZ;
    else if (!strcmp(t, "radius")) role = R_RAD, kd = 0;
    else if (!strcmp(t, "diameter")) role = R_RAD, kd = 1;
    else if (!strcmp(t, "mass")) role = R_MASS;
    else if (!strcmp(t, "density")) role = R_DENS;
    else
      for (int a = 0; a < 3; a++) {
        if (t[0] != axes[a][0]) continue;
        if (!t[1]) role = R_X + a, kd = 0;
        else if (!strcmp(t + 1, "u")) role = R_X + a, kd = 1;
        else if (!strcmp(t + 1, "s")) role = R_X + a, kd = 2;
        else if (!strcmp(t + 1, "su")) role = R_X + a, kd = 3;
      }
    if (role >= 0 && kd < kind[role]) {
      col[role] = c;
      kind[role] = kd;
      snprintf(names[role], 16, "%s", t);
    }
  }
}

static sf_status read_box(sf_dumpread *r, sf_dump_frame *f, char *spec) {
  char *tok[16];
  const int nt = split(spec, tok, 15);
  int tric = 0;
  for (int i = 0; i < nt && i < 15; i++) {
    if (!strcmp(tok[i], "xy")) tric = 1;
    if (!strcmp(tok[i], "abc"))
      return SF_ERROR(SF_EFORMAT, "%s:%ld: general triclinic boxes (BOX BOUNDS abc origin) are not supported", r->name,
                      r->line);
  }
  double b[3][3] = {{0}};
  for (int d = 0; d < 3; d++) {
    SF_CHECK(value_line(r, "BOX BOUNDS"));
    char *v[8];
    const int nv = split(r->ln, v, 7);
    const int want = tric ? 3 : 2;
    if (nv != want)
      return SF_ERROR(SF_EFORMAT, "%s:%ld: box bounds: expected %d numbers, found %d", r->name, r->line, want,
                      nv > 7 ? 8 : nv);
    for (int i = 0; i < want; i++)
      if (!to_double(v[i], &b[d][i]))
        return SF_ERROR(SF_EFORMAT, "%s:%ld: box bounds: '%.40s' is not a finite number", r->name, r->line, v[i]);
  }
  f->triclinic = tric;
  if (tric) {
    const double xy = b[0][2], xz = b[1][2], yz = b[2][2];
    f->tilt[0] = xy;
    f->tilt[1] = xz;
    f->tilt[2] = yz;
    f->lo[0] = b[0][0] - fmin(fmin(0.0, xy), fmin(xz, xy + xz));
    f->hi[0] = b[0][1] - fmax(fmax(0.0, xy), fmax(xz, xy + xz));
    f->lo[1] = b[1][0] - fmin(0.0, yz);
    f->hi[1] = b[1][1] - fmax(0.0, yz);
    f->lo[2] = b[2][0];
    f->hi[2] = b[2][1];
  } else {
    f->tilt[0] = f->tilt[1] = f->tilt[2] = 0;
    for (int d = 0; d < 3; d++) {
      f->lo[d] = b[d][0];
      f->hi[d] = b[d][1];
    }
  }
  for (int d = 0; d < 3; d++)
    if (!(f->hi[d] > f->lo[d]))
      return SF_ERROR(SF_EFORMAT,
                      "%s:%ld: box bounds along %c are inverted or empty (lo %g, hi %g) in the frame of line %ld",
                      r->name, r->line, (char)('x' + d), f->lo[d], f->hi[d], f->line);
  f->has_box = 1;
  return SF_OK;
}

static sf_status read_atoms(sf_dumpread *r, sf_dump_frame *f, char *header, int64_t natoms) {
  char **tok = r->tok;
  const int ncols = split(header, tok, DR_MAX_COLS);
  if (ncols > DR_MAX_COLS)
    return SF_ERROR(SF_EFORMAT, "%s:%ld: more than %d columns in ITEM: ATOMS", r->name, r->line, DR_MAX_COLS);
  if (ncols == 0) return SF_ERROR(SF_EFORMAT, "%s:%ld: ITEM: ATOMS names no columns", r->name, r->line);
  int col[R_N], kind[R_N];
  char names[R_N][16]; /* header names of the mapped columns, for messages */
  map_columns(tok, ncols, col, kind, names);
  const char *missing = col[R_TYPE] < 0 ? "type" : col[R_X] < 0 ? "x (or xu, xs, xsu)" : col[R_Y] < 0 ? "y (or yu, ys, ysu)"
                        : col[R_Z] < 0 ? "z (or zu, zs, zsu)" : col[R_RAD] < 0 ? "radius (or diameter)" : NULL;
  if (missing) return SF_ERROR(SF_EFORMAT, "%s:%ld: ITEM: ATOMS has no column %s", r->name, r->line, missing);
  int scaled[3], nscaled = 0;
  for (int a = 0; a < 3; a++) nscaled += scaled[a] = kind[R_X + a] >= 2;
  if (nscaled && !f->has_box)
    return SF_ERROR(SF_EFORMAT, "%s:%ld: scaled coordinates need ITEM: BOX BOUNDS before ITEM: ATOMS", r->name,
                    r->line);
  if (f->triclinic && nscaled && nscaled != 3)
    return SF_ERROR(SF_EFORMAT, "%s:%ld: a triclinic box needs all three coordinates scaled or none", r->name, r->line);
  /* role of each column, -1 for skipped ones */
  int role[DR_MAX_COLS];
  for (int c = 0; c < ncols; c++) role[c] = -1;
  for (int i = 0; i < R_N; i++)
    if (col[i] >= 0) role[col[i]] = i;
  f->has_id = col[R_ID] >= 0;
  f->has_v = col[R_VX] >= 0 && col[R_VY] >= 0 && col[R_VZ] >= 0;
  f->has_mass = col[R_MASS] >= 0;
  f->has_density = col[R_DENS] >= 0;
  const double rad_scale = kind[R_RAD] == 1 ? 0.5 : 1.0;
  const double L[3] = {f->hi[0] - f->lo[0], f->hi[1] - f->lo[1], f->hi[2] - f->lo[2]};
  f->n = 0;
  for (int64_t i = 0; i < natoms; i++) {
    const int k = get_line(r);
    if (k < 0) return SF_EFORMAT;
    if (k == 0)
      return SF_ERROR(SF_EFORMAT, "%s:%ld: file ends after %lld of %lld atoms (truncated)", r->name, r->line,
                      (long long)i, (long long)natoms);
    SF_CHECK(grow_frame(f, (size_t)i + 1, (size_t)natoms));
    const int nt = split(r->ln, tok, ncols);
    if (nt != ncols) {
      if (nt > 0 && !strcmp(tok[0], "ITEM:"))
        return SF_ERROR(SF_EFORMAT, "%s:%ld: 'ITEM:' after %lld of %lld atoms (truncated frame)", r->name, r->line,
                        (long long)i, (long long)natoms);
      return SF_ERROR(SF_EFORMAT, "%s:%ld: expected %d values (the columns of ITEM: ATOMS), found %s%d", r->name,
                      r->line, ncols, nt > ncols ? "more than " : "", nt > ncols ? ncols : nt);
    }
    double v[R_N];
    int64_t id = 0, type = 0;
    for (int q = 0; q < R_N; q++) v[q] = NAN;
    for (int c = 0; c < ncols; c++) {
      const int ro = role[c];
      if (ro < 0) continue;
      int ok;
      if (ro == R_ID) ok = to_int64(tok[c], &id);
      else if (ro == R_TYPE) ok = to_int64(tok[c], &type) && type >= INT_MIN && type <= INT_MAX;
      else ok = to_double(tok[c], &v[ro]);
      if (!ok)
        return SF_ERROR(SF_EFORMAT, "%s:%ld: column %d (%s): '%.40s' is not a%s", r->name, r->line, c + 1, names[ro],
                        tok[c], ro == R_ID || ro == R_TYPE ? "n integer" : " finite number");
    }
    const size_t j = (size_t)i;
    double x = v[R_X], y = v[R_Y], z = v[R_Z];
    if (f->triclinic && nscaled == 3) {
      x = f->lo[0] + v[R_X] * L[0] + v[R_Y] * f->tilt[0] + v[R_Z] * f->tilt[1];
      y = f->lo[1] + v[R_Y] * L[1] + v[R_Z] * f->tilt[2];
      z = f->lo[2] + v[R_Z] * L[2];
    } else {
      if (scaled[0]) x = f->lo[0] + v[R_X] * L[0];
      if (scaled[1]) y = f->lo[1] + v[R_Y] * L[1];
      if (scaled[2]) z = f->lo[2] + v[R_Z] * L[2];
    }
    f->id[j] = id;
    f->type[j] = (int)type;
    f->x[j] = x;
    f->y[j] = y;
    f->z[j] = z;
    f->vx[j] = f->has_v ? v[R_VX] : 0.0;
    f->vy[j] = f->has_v ? v[R_VY] : 0.0;
    f->vz[j] = f->has_v ? v[R_VZ] : 0.0;
    f->radius[j] = v[R_RAD] * rad_scale;
    f->mass[j] = v[R_MASS];
    f->density[j] = v[R_DENS];
    const int bad = !(f->radius[j] > 0)                        ? R_RAD
                    : (f->has_mass && !(f->mass[j] > 0))       ? R_MASS
                    : (f->has_density && !(f->density[j] > 0)) ? R_DENS
                                                               : -1;
    if (bad >= 0)
      return SF_ERROR(SF_EFORMAT, "%s:%ld: column %d (%s) must be > 0, got %g (the frame of line %ld)", r->name,
                      r->line, col[bad] + 1, names[bad], v[bad], f->line);
    f->n = j + 1;
  }
  return SF_OK;
}

sf_status sf_dumpread_next(sf_dumpread *r, sf_dump_frame *f, int *got) {
  *got = 0;
  if (!r->open) return SF_OK;
  int started = 0;
  int64_t natoms = -1;
  f->step = -1;
  f->time = NAN;
  f->has_box = f->triclinic = 0;
  for (int d = 0; d < 3; d++) f->lo[d] = f->hi[d] = NAN, f->tilt[d] = 0;
  f->n = 0;
  for (;;) {
    const int k = get_line(r);
    if (k < 0) return SF_EFORMAT;
    if (k == 0) {
      if (started)
        return SF_ERROR(SF_EFORMAT, "%s:%ld: file ends before ITEM: ATOMS of the frame that began on line %ld (truncated)",
                        r->name, r->line, f->line);
      if (r->is_mem || r->ipath + 1 >= r->npaths) {
        close_file(r);
        return SF_OK;
      }
      close_file(r);
      SF_CHECK(open_file(r, r->ipath + 1));
      continue;
    }
    if (!started && blank(r->ln)) continue;
    char *s = r->ln;
    while (*s == ' ' || *s == '\t') s++;
    if (strncmp(s, "ITEM:", 5) != 0) {
      if (blank(s)) continue;
      return SF_ERROR(SF_EFORMAT, "%s:%ld: expected 'ITEM:', found '%.40s'%s", r->name, r->line, s,
                      started ? "" : " (more atom lines than NUMBER OF ATOMS, or not a dump file)");
    }
    if (!started) {
      started = 1;
      snprintf(f->file, sizeof f->file, "%s", r->name);
      f->line = r->line;
    }
    char *item = s + 5;
    while (*item == ' ' || *item == '\t') item++;
    if (!strncmp(item, "TIMESTEP", 8) && blank(item + 8)) {
      SF_CHECK(value_line(r, "TIMESTEP"));
      char *t[2];
      int64_t step;
      if (split(r->ln, t, 1) != 1 || !to_int64(t[0], &step))
        return SF_ERROR(SF_EFORMAT, "%s:%ld: TIMESTEP: expected one integer, found '%.40s'", r->name, r->line, r->ln);
      f->step = step;
    } else if (!strncmp(item, "TIME", 4) && blank(item + 4)) {
      SF_CHECK(value_line(r, "TIME"));
      char *t[2];
      double tv;
      if (split(r->ln, t, 1) != 1 || !to_double(t[0], &tv))
        return SF_ERROR(SF_EFORMAT, "%s:%ld: TIME: expected one number, found '%.40s'", r->name, r->line, r->ln);
      f->time = tv;
    } else if (!strncmp(item, "NUMBER OF ATOMS", 15) && blank(item + 15)) {
      SF_CHECK(value_line(r, "NUMBER OF ATOMS"));
      char *t[2];
      int64_t n;
      if (split(r->ln, t, 1) != 1 || !to_int64(t[0], &n) || n < 0)
        return SF_ERROR(SF_EFORMAT, "%s:%ld: NUMBER OF ATOMS: expected one integer >= 0, found '%.40s'", r->name,
                        r->line, r->ln);
      natoms = n;
    } else if (!strncmp(item, "BOX BOUNDS", 10)) {
      SF_CHECK(read_box(r, f, item + 10));
    } else if (!strncmp(item, "ATOMS", 5) && (item[5] == 0 || item[5] == ' ' || item[5] == '\t')) {
      if (natoms < 0)
        return SF_ERROR(SF_EFORMAT, "%s:%ld: ITEM: ATOMS without a preceding ITEM: NUMBER OF ATOMS", r->name, r->line);
      SF_CHECK(read_atoms(r, f, item + 5, natoms));
      *got = 1;
      return SF_OK;
    } else {
      /* unknown block: skip to the next ITEM: line */
      for (;;) {
        const int kk = get_line(r);
        if (kk < 0) return SF_EFORMAT;
        if (kk == 0) break;
        const char *q = r->ln;
        while (*q == ' ' || *q == '\t') q++;
        if (!strncmp(q, "ITEM:", 5)) {
          push_back(r);
          break;
        }
      }
    }
  }
}

/* Natural order: runs of digits compare as numbers (leading zeros ignored), the rest
 * byte by byte. */
static int natcmp(const char *a, const char *b) {
  while (*a && *b) {
    if (isdigit((unsigned char)*a) && isdigit((unsigned char)*b)) {
      while (*a == '0') a++;
      while (*b == '0') b++;
      size_t la = 0, lb = 0;
      while (isdigit((unsigned char)a[la])) la++;
      while (isdigit((unsigned char)b[lb])) lb++;
      if (la != lb) return la < lb ? -1 : 1;
      const int c = strncmp(a, b, la);
      if (c) return c;
      a += la;
      b += lb;
    } else {
      if (*a != *b) return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
      a++;
      b++;
    }
  }
  return (unsigned char)*a - (unsigned char)*b;
}

static int natcmp_q(const void *x, const void *y) {
  const int c = natcmp(*(char *const *)x, *(char *const *)y);
  return c ? c : strcmp(*(char *const *)x, *(char *const *)y);
}

void sf_dumpread_sort_paths(char **paths, size_t n) {
  if (n > 1) qsort(paths, n, sizeof *paths, natcmp_q);
}

/* Initial particle files: LAMMPS data files (atom_style sphere/granular: "id type diameter
 * density x y z [ix iy iz]" in Atoms, "id vx vy vz wx wy wz" in Velocities, box from the
 * "lo hi" header lines) and CSV with a header row naming the columns.
 *
 * Errors give the file and line. Image flags, when present, are applied to unwrap. Only
 * regular files are read (a device such as /dev/zero or a FIFO would never end) and lines are
 * at most 4095 bytes. sf_particles_check_input refuses duplicate ids and particles outside the
 * box once the box is known, finding the offending particle's line by counting data lines
 * again (an error path only). */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "segflux/io.h"

static char *trim(char *s) {
  while (isspace((unsigned char)*s)) s++;
  size_t n = strlen(s);
  while (n > 0 && isspace((unsigned char)s[n - 1])) s[--n] = 0;
  return s;
}

static int split_ws(char *s, char **tok, int max) {
  int n = 0;
  char *save = NULL;
  for (char *t = strtok_r(s, " \t\r\n", &save); t && n < max; t = strtok_r(NULL, " \t\r\n", &save)) tok[n++] = t;
  return n;
}

static int to_d(const char *s, double *v) {
  char *e;
  errno = 0;
  *v = strtod(s, &e);
  return e != s && *e == 0 && errno != ERANGE && isfinite(*v);
}

/* fopen for reading, refused unless the path is a regular file. */
static sf_status open_regular(const char *path, FILE **out) {
  *out = NULL;
  FILE *f = fopen(path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open particle file '%s': %s", path, strerror(errno));
  struct stat sb;
  if (fstat(fileno(f), &sb) != 0 || !S_ISREG(sb.st_mode)) {
    fclose(f);
    return SF_ERROR(SF_EIO, "particle file '%s' is not a regular file (a directory, device or pipe)", path);
  }
  *out = f;
  return SF_OK;
}

/* A line that filled the buffer without its newline (and not at the end of the file). */
static int too_long(const char *line, size_t cap, FILE *f) {
  const size_t n = strlen(line);
  return n == cap - 1 && line[n - 1] != '\n' && !feof(f);
}

typedef struct vrow {
  int64_t id;
  double v[6];
} vrow;

/* A LAMMPS data file being read: where, what the header said, what was read. */
typedef struct lmp_reader {
  const char *path;
  int ln, nbox; /* the line; the box bounds found in the header (3: all) */
  long natoms, nread;
  vrow *vel;
  size_t nvel, vcap;
} lmp_reader;

/* The header's "N atoms" and "lo hi xlo xhi" lines. */
static void lmp_header_line(lmp_reader *r, char **tok, int nt, double box_lo[3], double box_hi[3]) {
  if (nt == 2 && !strcmp(tok[1], "atoms")) r->natoms = strtol(tok[0], NULL, 10);
  if (nt == 4 && tok[2][1] == 'l' && !strncmp(tok[2] + 1, "lo", 2) && tok[3][0] == tok[2][0]) {
    int d = tok[2][0] - 'x';
    if (d >= 0 && d < 3 && to_d(tok[0], &box_lo[d]) && to_d(tok[1], &box_hi[d])) r->nbox++;
  }
}

/* The types of the data file mapped to species and fixed flags (io.h). */
typedef struct lmp_types {
  const int *map, *fixed;
  int n;
} lmp_types;

/* An Atoms line "id type diameter density x y z [ix iy iz]": the particle added, unwrapped
 * with its image flags when the box is known. */
static sf_status lmp_atom_line(lmp_reader *r, sf_sim *sim, char **tok, int nt, const lmp_types *ty,
                               const double box_lo[3], const double box_hi[3]) {
  const char *path = r->path;
  const int ln = r->ln;
  if (nt != 7 && nt != 10)
    return SF_ERROR(SF_EFORMAT,
                    "%s:%d: Atoms line must be 'id type diameter density x y z [ix iy iz]' (7 or 10 columns), got %d",
                    path, ln, nt);
  double v[10];
  for (int k = 0; k < nt; k++)
    if (!to_d(tok[k], &v[k]))
      return SF_ERROR(SF_EFORMAT, "%s:%d: column %d is not a number: '%s'", path, ln, k + 1, tok[k]);
  if (!(v[0] >= 1 && v[0] == floor(v[0]) && v[0] < 9e18))
    return SF_ERROR(SF_EFORMAT, "%s:%d: atom id must be a positive integer, got '%s'", path, ln, tok[0]);
  if (!(v[1] >= 1 && v[1] == floor(v[1]) && v[1] < 1e9))
    return SF_ERROR(SF_EFORMAT, "%s:%d: atom type must be a positive integer, got '%s'", path, ln, tok[1]);
  const int type = (int)v[1];
  /* type_map == NULL maps type t to species t - 1 (io.h) */
  const int a = ty->map ? (type < ty->n ? ty->map[type] : -1) : type - 1;
  const int fixed = ty->fixed && type < ty->n ? ty->fixed[type] : 0;
  if (a < 0 || a >= sim->nspecies)
    return SF_ERROR(SF_EFORMAT, "%s:%d: atom type %d has no species (map it with [particles] type_map)", path, ln,
                    type);
  if (!(v[2] > 0) || !(v[3] > 0)) return SF_ERROR(SF_EFORMAT, "%s:%d: diameter and density must be > 0", path, ln);
  double x[3] = {v[4], v[5], v[6]};
  if (nt == 10 && r->nbox == 3)
    for (int d = 0; d < 3; d++) x[d] += v[7 + d] * (box_hi[d] - box_lo[d]);
  /* the data file's density wins over the species density for this particle's mass */
  const double rho_sp = sim->species[a].density;
  sim->species[a].density = v[3];
  const sf_status st = sf_sim_add_particle(sim, (int64_t)v[0], a, x, NULL, NULL, 0.5 * v[2], fixed);
  sim->species[a].density = rho_sp;
  if (st != SF_OK) {
    sf_error_clear();
    return SF_ERROR(SF_EFORMAT, "%s:%d: invalid atom", path, ln);
  }
  r->nread++;
  return SF_OK;
}

/* A Velocities line "id vx vy vz wx wy wz", kept until the Atoms are all read. */
static sf_status lmp_velocity_line(lmp_reader *r, char **tok, int nt) {
  if (nt < 7) return SF_ERROR(SF_EFORMAT, "%s:%d: Velocities line must be 'id vx vy vz wx wy wz'", r->path, r->ln);
  vrow row;
  double idd;
  int ok = to_d(tok[0], &idd);
  for (int k = 0; k < 6; k++) ok = ok && to_d(tok[k + 1], &row.v[k]);
  if (!ok) return SF_ERROR(SF_EFORMAT, "%s:%d: Velocities line has a non-numeric value", r->path, r->ln);
  row.id = (int64_t)idd;
  SF_CHECK(sf_grow((void **)&r->vel, &r->vcap, r->nvel + 1, sizeof(vrow)));
  r->vel[r->nvel++] = row;
  return SF_OK;
}

/* The velocities given to the particles read (from index first on), fixed ones left at rest;
 * ids are usually 1..N in order, with a search otherwise. */
static sf_status lmp_apply_velocities(const lmp_reader *r, sf_sim *sim, size_t first) {
  sf_particles *p = &sim->p;
  for (size_t k = 0; k < r->nvel; k++) {
    const vrow *vk = &r->vel[k];
    size_t i = first + k;
    if (!(i < p->n && p->id[i] == vk->id)) {
      long idx = -1;
      for (size_t q = first; q < p->n; q++)
        if (p->id[q] == vk->id) {
          idx = (long)q;
          break;
        }
      if (idx < 0)
        return SF_ERROR(SF_EFORMAT, "%s: Velocities names atom %lld that is not in Atoms", r->path, (long long)vk->id);
      i = (size_t)idx;
    }
    if (p->flags[i] & SF_PFLAG_FIXED) continue;
    p->vx[i] = vk->v[0];
    p->vy[i] = vk->v[1];
    p->vz[i] = vk->v[2];
    p->wx[i] = vk->v[3];
    p->wy[i] = vk->v[4];
    p->wz[i] = vk->v[5];
  }
  return SF_OK;
}

/* The lines after the title, section by section (0 header, 1 Atoms, 2 Velocities, 3 other). */
static sf_status lmp_read_lines(lmp_reader *r, FILE *f, sf_sim *sim, const lmp_types *ty, double box_lo[3],
                                double box_hi[3]) {
  char line[4096];
  int section = 0;
  while (fgets(line, sizeof line, f)) {
    r->ln++;
    if (too_long(line, sizeof line, f))
      return SF_ERROR(SF_EFORMAT, "%s:%d: line longer than %zu bytes (not a LAMMPS data file?)", r->path, r->ln,
                      sizeof line - 1);
    char *hash = strchr(line, '#');
    if (hash) *hash = 0;
    char *s = trim(line);
    if (!*s) continue;
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", s);
    char *tok[16];
    int nt = split_ws(buf, tok, 16);
    if (isalpha((unsigned char)s[0])) {
      if (!strcmp(tok[0], "Atoms")) {
        section = 1;
        if (r->natoms > 0) SF_CHECK(sf_sim_reserve(sim, sim->p.n + (size_t)r->natoms));
      } else if (!strcmp(tok[0], "Velocities"))
        section = 2;
      else section = 3;
      continue;
    }
    if (section == 0)
      lmp_header_line(r, tok, nt, box_lo, box_hi);
    else if (section == 1)
      SF_CHECK(lmp_atom_line(r, sim, tok, nt, ty, box_lo, box_hi));
    else if (section == 2)
      SF_CHECK(lmp_velocity_line(r, tok, nt));
  }
  return SF_OK;
}

sf_status sf_read_lammps_data(const char *path, sf_sim *sim, const int *type_map, const int *type_fixed, int ntypes,
                              double box_lo[3], double box_hi[3], int *have_box) {
  SF_CHECK(sf_input_check(path, "particle file"));
  FILE *f;
  SF_CHECK(open_regular(path, &f));
  char line[4096];
  const size_t first = sim->p.n;
  *have_box = 0;
  /* the first line is a title */
  if (!fgets(line, sizeof line, f)) {
    fclose(f);
    return SF_ERROR(SF_EFORMAT, "%s:1: empty file (expected a LAMMPS data file)", path);
  }
  lmp_reader r = {.path = path, .ln = 1, .natoms = -1};
  const lmp_types ty = {type_map, type_fixed, ntypes};
  sf_status st = lmp_read_lines(&r, f, sim, &ty, box_lo, box_hi);
  if (st == SF_OK && r.natoms >= 0 && r.nread != r.natoms)
    st = SF_ERROR(SF_EFORMAT, "%s: header says %ld atoms, the Atoms section has %ld", path, r.natoms, r.nread);
  if (st == SF_OK && r.nread == 0) st = SF_ERROR(SF_EFORMAT, "%s: no Atoms section found", path);
  if (st == SF_OK) {
    *have_box = r.nbox == 3;
    st = lmp_apply_velocities(&r, sim, first);
  }
  sf_free(r.vel);
  fclose(f);
  return st;
}

/* CSV: header names the columns; required species (index or name), x, y, z and radius or
 * diameter; optional id, vx, vy, vz, wx, wy, wz, fixed. */
sf_status sf_read_particles_csv(const char *path, sf_sim *sim) {
  SF_CHECK(sf_input_check(path, "particle file"));
  FILE *f;
  SF_CHECK(open_regular(path, &f));
  enum { C_ID, C_SP, C_X, C_Y, C_Z, C_VX, C_VY, C_VZ, C_WX, C_WY, C_WZ, C_R, C_D, C_FIX, C_N };
  static const char *names[C_N] = {"id", "species", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius", "diameter", "fixed"};
  int col[C_N];
  for (int k = 0; k < C_N; k++) col[k] = -1;
  char line[4096];
  int ln = 0, ncol = 0;
  sf_status st = SF_OK;
  while (fgets(line, sizeof line, f)) {
    ln++;
    if (too_long(line, sizeof line, f)) break;
    char *s = trim(line);
    if (!*s || *s == '#') continue;
    char *save = NULL;
    for (char *t = strtok_r(s, ",", &save); t; t = strtok_r(NULL, ",", &save), ncol++) {
      t = trim(t);
      for (int k = 0; k < C_N; k++)
        if (!strcasecmp(t, names[k])) col[k] = ncol;
    }
    break;
  }
  if (col[C_SP] < 0 || col[C_X] < 0 || col[C_Y] < 0 || col[C_Z] < 0 || (col[C_R] < 0 && col[C_D] < 0)) {
    fclose(f);
    return SF_ERROR(SF_EFORMAT, "%s:%d: header must name the columns species, x, y, z and radius (or diameter)", path, ln);
  }
  while (fgets(line, sizeof line, f)) {
    ln++;
    if (too_long(line, sizeof line, f)) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: line longer than %zu bytes", path, ln, sizeof line - 1);
      break;
    }
    char *s = trim(line);
    if (!*s || *s == '#') continue;
    char *tok[64];
    int nt = 0;
    char *p = s;
    while (nt < 64) {
      tok[nt++] = p;
      char *c = strchr(p, ',');
      if (!c) break;
      *c = 0;
      p = c + 1;
    }
    if (nt != ncol) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: expected %d columns, got %d", path, ln, ncol, nt);
      break;
    }
    double v[C_N] = {0};
    int species = -1;
    for (int k = 0; k < C_N; k++) {
      if (col[k] < 0) continue;
      char *t = trim(tok[col[k]]);
      if (k == C_SP) {
        for (int a = 0; a < sim->nspecies; a++)
          if (!strcasecmp(sim->species[a].name, t)) species = a;
        double dv;
        if (species < 0 && to_d(t, &dv) && dv == floor(dv)) species = (int)dv;
        if (species < 0 || species >= sim->nspecies) {
          st = SF_ERROR(SF_EFORMAT, "%s:%d: unknown species '%s'", path, ln, t);
          goto done;
        }
        continue;
      }
      if (!to_d(t, &v[k])) {
        st = SF_ERROR(SF_EFORMAT, "%s:%d: column '%s' is not a number: '%s'", path, ln, names[k], t);
        goto done;
      }
    }
    const double r = col[C_R] >= 0 ? v[C_R] : 0.5 * v[C_D];
    double x[3] = {v[C_X], v[C_Y], v[C_Z]}, vel[3] = {v[C_VX], v[C_VY], v[C_VZ]}, w[3] = {v[C_WX], v[C_WY], v[C_WZ]};
    if (!(r > 0)) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: radius must be > 0, got %g", path, ln, r);
      break;
    }
    if ((st = sf_sim_add_particle(sim, (int64_t)v[C_ID], species, x, vel, w, r, v[C_FIX] != 0.0)) != SF_OK) {
      sf_error_clear();
      st = SF_ERROR(SF_EFORMAT, "%s:%d: invalid particle", path, ln);
      break;
    }
  }
done:
  fclose(f);
  return st;
}

/* The line of the k-th particle of a file read by the readers above (0 when not found):
 * the k-th data row after the header (CSV) or the k-th line of the Atoms section. */
static int particle_line(const char *path, int is_csv, size_t k) {
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  char line[4096];
  int ln = 0, found = 0, section = is_csv ? -1 : 0; /* CSV: -1 before the header, 1 after */
  size_t seen = 0;
  if (!is_csv && fgets(line, sizeof line, f)) ln = 1; /* the title */
  while (!found && fgets(line, sizeof line, f)) {
    ln++;
    if (!is_csv) {
      char *hash = strchr(line, '#');
      if (hash) *hash = 0;
    }
    const char *s = trim(line);
    if (!*s || (is_csv && *s == '#')) continue;
    if (is_csv && section < 0) {
      section = 1;
      continue;
    }
    if (!is_csv && isalpha((unsigned char)s[0])) {
      section = !strncmp(s, "Atoms", 5) && (s[5] == 0 || isspace((unsigned char)s[5])) ? 1 : 2;
      continue;
    }
    if (section == 1 && seen++ == k) found = ln;
  }
  fclose(f);
  return found;
}

typedef struct id_at {
  int64_t id;
  size_t i;
} id_at;

static int id_cmp(const void *a, const void *b) {
  const id_at *x = a, *y = b;
  if (x->id != y->id) return x->id < y->id ? -1 : 1;
  return x->i < y->i ? -1 : x->i > y->i;
}

sf_status sf_particles_check_input(const sf_sim *sim, size_t first, const char *path, int is_csv) {
  const sf_particles *p = &sim->p;
  if (p->n <= first) return SF_OK;
  const double *pos[3] = {p->x, p->y, p->z};
  for (size_t i = first; i < p->n; i++)
    for (int d = 0; d < 3; d++) {
      const double v = pos[d][i];
      if (!sim->periodic[d] && !(v >= sim->lo[d] && v <= sim->hi[d]))
        return SF_ERROR(SF_EFORMAT,
                        "%s:%d: particle %lld lies outside the box: %c = %g is not in [%g, %g] (fix the file or "
                        "[domain] lo, hi)",
                        path, particle_line(path, is_csv, i - first), (long long)p->id[i], (char)('x' + d), v,
                        sim->lo[d], sim->hi[d]);
    }
  const size_t n = p->n - first;
  id_at *t = malloc(n * sizeof *t);
  if (!t) return SF_ERROR(SF_ENOMEM, "out of memory checking particle ids");
  for (size_t k = 0; k < n; k++) t[k] = (id_at){p->id[first + k], k};
  qsort(t, n, sizeof *t, id_cmp);
  sf_status st = SF_OK;
  for (size_t k = 1; k < n && st == SF_OK; k++)
    if (t[k].id == t[k - 1].id)
      st = SF_ERROR(SF_EFORMAT, "%s:%d: particle id %lld is given twice (first on line %d)", path,
                    particle_line(path, is_csv, t[k].i), (long long)t[k].id, particle_line(path, is_csv, t[k - 1].i));
  free(t);
  return st;
}

/* VTK XML output for ParaView: particles (.vtu), walls (.vtp) and collections (.pvd).
 *
 * Format (VTK file formats, "XML File Formats", docs.vtk.org/en/latest/vtk_file_formats/
 * vtkxml_file_format.html; the "VTK XML Formats" wiki page for the appended section):
 *   <VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian"
 *            header_type="UInt64">
 *     <UnstructuredGrid> <FieldData> TimeValue, Step (ascii) </FieldData>
 *       <Piece NumberOfPoints="N" NumberOfCells="N"> PointData, Points, Cells: every
 *         DataArray format="appended" offset="o" </Piece> </UnstructuredGrid>
 *     <AppendedData encoding="raw"> _ [UInt64 nbytes][nbytes raw] [UInt64 nbytes]... </AppendedData>
 *   </VTKFile>
 * An offset counts bytes from the first byte after the '_' to the array's UInt64 byte count;
 * arrays follow each other without padding. Numbers are written in the host's byte order and
 * byte_order says which it is (checked at run time). Every array is first described in a
 * table (name, type, components, tuples, a gather function), so the offsets in the XML and
 * the bytes appended come from the same numbers; the gather functions copy chunks of the
 * struct-of-arrays particle store into a 64 KiB buffer (interleaving x, y, z for vectors).
 *
 * Point data follow LIGGGHTS' dump custom/vtk names (id, type, radius, mass, density, v,
 * omega) so ParaView states made for LIGGGHTS output work unchanged. Walls: a bounded wall is
 * its rectangle; an infinite plane n.(x - p) = 0 is clipped to the domain box by intersecting
 * it with the 12 box edges (plus the corners lying on it), then ordering the points by their
 * angle about the centroid in the plane, which gives the convex cut polygon (3 to 6 sides).
 * The .pvd is ParaView's collection format: <DataSet timestep="t" part="0" file="f"/>. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/vtk.h"

/* ------------------------------------------------------------------------------------------
 * Array tables and the appended-data writer */

typedef void (*vtk_gather_fn)(const void *ctx, size_t i0, size_t cnt, void *out);

typedef enum { G_FIELD_NONE = 0, G_POINTDATA, G_CELLDATA, G_POINTS, G_CELLS, G_POLYS } vtk_group;

typedef struct vtk_array {
  vtk_group group;
  const char *name;
  const char *type; /* VTK scalar type name */
  int ncomp;
  size_t elsize;    /* bytes per component */
  size_t ntuples;
  vtk_gather_fn gather;
  uint64_t offset;  /* filled by assign_offsets */
} vtk_array;

#define VTK_CHUNK_BYTES 65536

static const char *host_byte_order(void) {
  const uint16_t one = 1;
  uint8_t first;
  memcpy(&first, &one, 1);
  return first ? "LittleEndian" : "BigEndian";
}

static uint64_t array_bytes(const vtk_array *a) { return (uint64_t)a->ntuples * (uint64_t)a->ncomp * a->elsize; }

static void assign_offsets(vtk_array *a, int na) {
  uint64_t off = 0;
  for (int k = 0; k < na; k++) {
    a[k].offset = off;
    off += sizeof(uint64_t) + array_bytes(&a[k]);
  }
}

static int print_arrays(FILE *fp, const vtk_array *a, int na, vtk_group g, const char *indent) {
  int bad = 0;
  for (int k = 0; k < na; k++)
    if (a[k].group == g)
      bad |= fprintf(fp, "%s<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"appended\" offset=\"%llu\"/>\n",
                     indent, a[k].type, a[k].name, a[k].ncomp, (unsigned long long)a[k].offset) < 0;
  return bad;
}

/* Write the appended block: '_' then, per array, its UInt64 byte count and its bytes. */
static int write_appended(FILE *fp, const vtk_array *a, int na, const void *ctx) {
  unsigned char *buf = malloc(VTK_CHUNK_BYTES);
  if (!buf) return -1;
  int bad = fputs("  <AppendedData encoding=\"raw\">\n   _", fp) < 0;
  for (int k = 0; k < na && !bad; k++) {
    const uint64_t nbytes = array_bytes(&a[k]);
    bad |= fwrite(&nbytes, sizeof nbytes, 1, fp) != 1;
    const size_t tuple = (size_t)a[k].ncomp * a[k].elsize;
    const size_t per = VTK_CHUNK_BYTES / tuple;
    for (size_t i0 = 0; i0 < a[k].ntuples && !bad; i0 += per) {
      const size_t cnt = a[k].ntuples - i0 < per ? a[k].ntuples - i0 : per;
      a[k].gather(ctx, i0, cnt, buf);
      bad |= fwrite(buf, tuple, cnt, fp) != cnt;
    }
  }
  bad |= fputs("\n  </AppendedData>\n</VTKFile>\n", fp) < 0;
  free(buf);
  return bad ? -1 : 0;
}

static int print_field_data(FILE *fp, const sf_sim *sim) {
  return fprintf(fp,
                 "    <FieldData>\n"
                 "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">%.17g</DataArray>\n"
                 "      <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">%lld</DataArray>\n"
                 "    </FieldData>\n",
                 sim->time, (long long)sim->step) < 0;
}

/* Finish a file whose XML part has been printed (bad != 0: something already failed). */
static sf_status finish(sf_afile *af, int bad, const vtk_array *a, int na, const void *ctx, const char *path) {
  if (!bad && write_appended(af->fp, a, na, ctx) != 0) bad = 1;
  if (bad) {
    sf_afile_abort(af);
    return SF_ERROR(SF_EIO, "write error on '%s'", path);
  }
  return sf_afile_commit(af);
}

/* ------------------------------------------------------------------------------------------
 * Particles (.vtu) */

static void g_points(const void *ctx, size_t i0, size_t cnt, void *out) {
  const sf_particles *p = &((const sf_sim *)ctx)->p;
  double *o = out;
  for (size_t k = 0; k < cnt; k++) {
    o[3 * k] = p->x[i0 + k];
    o[3 * k + 1] = p->y[i0 + k];
    o[3 * k + 2] = p->z[i0 + k];
  }
}
static void g_id(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const sf_sim *)ctx)->p.id + i0, cnt * sizeof(int64_t));
}
static void g_type(const void *ctx, size_t i0, size_t cnt, void *out) {
  const sf_particles *p = &((const sf_sim *)ctx)->p;
  int32_t *o = out;
  for (size_t k = 0; k < cnt; k++) o[k] = (int32_t)p->species[i0 + k] + 1;
}
static void g_radius(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const sf_sim *)ctx)->p.r + i0, cnt * sizeof(double));
}
static void g_mass(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const sf_sim *)ctx)->p.m + i0, cnt * sizeof(double));
}
static void g_density(const void *ctx, size_t i0, size_t cnt, void *out) {
  const sf_sim *sim = ctx;
  double *o = out;
  for (size_t k = 0; k < cnt; k++) o[k] = sim->species[sim->p.species[i0 + k]].density;
}
static void g_v(const void *ctx, size_t i0, size_t cnt, void *out) {
  const sf_particles *p = &((const sf_sim *)ctx)->p;
  double *o = out;
  for (size_t k = 0; k < cnt; k++) {
    o[3 * k] = p->vx[i0 + k];
    o[3 * k + 1] = p->vy[i0 + k];
    o[3 * k + 2] = p->vz[i0 + k];
  }
}
static void g_omega(const void *ctx, size_t i0, size_t cnt, void *out) {
  const sf_particles *p = &((const sf_sim *)ctx)->p;
  double *o = out;
  for (size_t k = 0; k < cnt; k++) {
    o[3 * k] = p->wx[i0 + k];
    o[3 * k + 1] = p->wy[i0 + k];
    o[3 * k + 2] = p->wz[i0 + k];
  }
}
static void g_fixed(const void *ctx, size_t i0, size_t cnt, void *out) {
  const sf_particles *p = &((const sf_sim *)ctx)->p;
  uint8_t *o = out;
  for (size_t k = 0; k < cnt; k++) o[k] = (p->flags[i0 + k] & SF_PFLAG_FIXED) ? 1 : 0;
}
static void g_conn(const void *ctx, size_t i0, size_t cnt, void *out) {
  int64_t *o = out;
  for (size_t k = 0; k < cnt; k++) o[k] = (int64_t)(i0 + k);
}
static void g_offs(const void *ctx, size_t i0, size_t cnt, void *out) {
  int64_t *o = out;
  for (size_t k = 0; k < cnt; k++) o[k] = (int64_t)(i0 + k + 1);
}
static void g_vertex(const void *ctx, size_t i0, size_t cnt, void *out) {
  memset(out, 1, cnt); /* VTK_VERTEX = 1 */
}

sf_status sf_vtk_write_particles(const sf_sim *sim, const char *path) {
  const size_t n = sim->p.n;
  for (size_t i = 0; i < n; i++)
    if (sim->p.species[i] >= sim->nspecies)
      return SF_ERROR(SF_EINVAL, "particle %lld: species %d out of range writing '%s'", (long long)sim->p.id[i],
                      sim->p.species[i], path);
  vtk_array a[] = {
      {G_POINTDATA, "id", "Int64", 1, 8, n, g_id, 0},
      {G_POINTDATA, "type", "Int32", 1, 4, n, g_type, 0},
      {G_POINTDATA, "radius", "Float64", 1, 8, n, g_radius, 0},
      {G_POINTDATA, "mass", "Float64", 1, 8, n, g_mass, 0},
      {G_POINTDATA, "density", "Float64", 1, 8, n, g_density, 0},
      {G_POINTDATA, "v", "Float64", 3, 8, n, g_v, 0},
      {G_POINTDATA, "omega", "Float64", 3, 8, n, g_omega, 0},
      {G_POINTDATA, "fixed", "UInt8", 1, 1, n, g_fixed, 0},
      {G_POINTS, "Points", "Float64", 3, 8, n, g_points, 0},
      {G_CELLS, "connectivity", "Int64", 1, 8, n, g_conn, 0},
      {G_CELLS, "offsets", "Int64", 1, 8, n, g_offs, 0},
      {G_CELLS, "types", "UInt8", 1, 1, n, g_vertex, 0},
  };
  const int na = (int)(sizeof a / sizeof a[0]);
  assign_offsets(a, na);

  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "wb"));
  FILE *fp = af.fp;
  int bad = 0;
  bad |= fprintf(fp,
                 "<?xml version=\"1.0\"?>\n"
                 "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n"
                 "  <UnstructuredGrid>\n",
                 host_byte_order()) < 0;
  bad |= print_field_data(fp, sim);
  bad |= fprintf(fp, "    <Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n", n, n) < 0;
  bad |= fputs("      <PointData Scalars=\"radius\" Vectors=\"v\">\n", fp) < 0;
  bad |= print_arrays(fp, a, na, G_POINTDATA, "        ");
  bad |= fputs("      </PointData>\n      <Points>\n", fp) < 0;
  bad |= print_arrays(fp, a, na, G_POINTS, "        ");
  bad |= fputs("      </Points>\n      <Cells>\n", fp) < 0;
  bad |= print_arrays(fp, a, na, G_CELLS, "        ");
  bad |= fputs("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n", fp) < 0;
  return finish(&af, bad, a, na, sim, path);
}

/* ------------------------------------------------------------------------------------------
 * Wall polygons */

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross3(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

int sf_vtk_wall_polygon(const sf_wall *w, const double lo[3], const double hi[3], double pts[SF_VTK_MAX_POLY][3]) {
  const double *n = w->n;
  if (w->bounded) {
    double v[3];
    cross3(n, w->u, v);
    static const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
    for (int k = 0; k < 4; k++)
      for (int d = 0; d < 3; d++) pts[k][d] = w->p[d] + su[k] * w->hu * w->u[d] + sv[k] * w->hv * v[d];
    return 4;
  }
  /* Corners c_b, b = 4 bz + 2 by + bx, and their signed distances from the plane. A corner
   * within eps of the plane is on it; an edge contributes a point only when its ends lie
   * strictly on opposite sides, so no point is found twice. */
  double c[8][3], dist[8];
  const double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
  const double eps = 1e-12 * diag;
  for (int b = 0; b < 8; b++) {
    c[b][0] = (b & 1) ? hi[0] : lo[0];
    c[b][1] = (b & 2) ? hi[1] : lo[1];
    c[b][2] = (b & 4) ? hi[2] : lo[2];
    const double s[3] = {c[b][0] - w->p[0], c[b][1] - w->p[1], c[b][2] - w->p[2]};
    dist[b] = dot3(n, s);
    if (fabs(dist[b]) <= eps) dist[b] = 0.0;
  }
  double q[20][3];
  int nq = 0;
  for (int b = 0; b < 8; b++)
    if (dist[b] == 0.0) memcpy(q[nq++], c[b], sizeof q[0]);
  for (int b = 0; b < 8; b++)
    for (int axis = 0; axis < 3; axis++) {
      const int e = b | (1 << axis); /* edge from b along axis, each edge once */
      if (e == b) continue;
      if (!((dist[b] < 0.0 && dist[e] > 0.0) || (dist[b] > 0.0 && dist[e] < 0.0))) continue;
      const double t = dist[b] / (dist[b] - dist[e]);
      for (int d = 0; d < 3; d++) q[nq][d] = c[b][d] + t * (c[e][d] - c[b][d]); /* exact off axis */
      nq++;
    }
  if (nq < 3) return 0;
  /* In-plane basis e1, e2 = n x e1 (so e1 x e2 = n) from the axis least aligned with n. */
  int ax = 0;
  for (int d = 1; d < 3; d++)
    if (fabs(n[d]) < fabs(n[ax])) ax = d;
  double unit[3] = {0, 0, 0}, e1[3], e2[3];
  unit[ax] = 1.0;
  cross3(n, unit, e1);
  const double l1 = sqrt(dot3(e1, e1));
  for (int d = 0; d < 3; d++) e1[d] /= l1;
  cross3(n, e1, e2);
  double cen[3] = {0, 0, 0};
  for (int k = 0; k < nq; k++)
    for (int d = 0; d < 3; d++) cen[d] += q[k][d] / nq;
  double ang[20];
  for (int k = 0; k < nq; k++) {
    const double s[3] = {q[k][0] - cen[0], q[k][1] - cen[1], q[k][2] - cen[2]};
    ang[k] = atan2(dot3(s, e2), dot3(s, e1));
  }
  for (int k = 1; k < nq; k++) /* insertion sort by angle: counter-clockwise about n */
    for (int j = k; j > 0 && ang[j] < ang[j - 1]; j--) {
      const double ta = ang[j];
      ang[j] = ang[j - 1];
      ang[j - 1] = ta;
      double tq[3];
      memcpy(tq, q[j], sizeof tq);
      memcpy(q[j], q[j - 1], sizeof tq);
      memcpy(q[j - 1], tq, sizeof tq);
    }
  int np = 0;
  for (int k = 0; k < nq && np < SF_VTK_MAX_POLY; k++) {
    if (np > 0) {
      const double s[3] = {q[k][0] - pts[np - 1][0], q[k][1] - pts[np - 1][1], q[k][2] - pts[np - 1][2]};
      if (sqrt(dot3(s, s)) <= eps) continue;
    }
    memcpy(pts[np++], q[k], sizeof q[0]);
  }
  if (np > 1) {
    const double s[3] = {pts[0][0] - pts[np - 1][0], pts[0][1] - pts[np - 1][1], pts[0][2] - pts[np - 1][2]};
    if (sqrt(dot3(s, s)) <= eps) np--;
  }
  return np >= 3 ? np : 0;
}

/* ------------------------------------------------------------------------------------------
 * Walls (.vtp) */

typedef struct wall_geom {
  size_t npts, npoly;
  double pts[SF_MAX_WALLS * SF_VTK_MAX_POLY][3];
  int64_t offs[SF_MAX_WALLS]; /* end of each polygon's vertex list */
  int32_t wall[SF_MAX_WALLS];
  uint8_t sticking[SF_MAX_WALLS], bounded[SF_MAX_WALLS];
  double normal[SF_MAX_WALLS][3], force[SF_MAX_WALLS][3];
} wall_geom;

static void gw_points(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->pts[i0], cnt * 3 * sizeof(double));
}
static void gw_offs(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->offs + i0, cnt * sizeof(int64_t));
}
static void gw_wall(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->wall + i0, cnt * sizeof(int32_t));
}
static void gw_sticking(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->sticking + i0, cnt);
}
static void gw_bounded(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->bounded + i0, cnt);
}
static void gw_normal(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->normal[i0], cnt * 3 * sizeof(double));
}
static void gw_force(const void *ctx, size_t i0, size_t cnt, void *out) {
  memcpy(out, ((const wall_geom *)ctx)->force[i0], cnt * 3 * sizeof(double));
}

/* Write XML-safe text for a comment: letters, digits and a few marks; anything else '_'. */
static int print_comment_name(FILE *fp, const char *s) {
  char buf[SF_NAME_LEN];
  size_t k = 0;
  for (; s[k] && k + 1 < sizeof buf; k++)
    buf[k] = (isalnum((unsigned char)s[k]) || strchr("_.+:/", s[k])) ? s[k] : '_';
  buf[k] = 0;
  return fputs(buf, fp) < 0;
}

sf_status sf_vtk_write_walls(const sf_sim *sim, const char *path) {
  wall_geom *g = calloc(1, sizeof *g);
  if (!g) return SF_ERROR(SF_ENOMEM, "out of memory writing '%s'", path);
  for (int k = 0; k < sim->nwalls; k++) {
    const sf_wall *w = &sim->walls[k];
    const int np = sf_vtk_wall_polygon(w, sim->lo, sim->hi, g->pts + g->npts);
    if (np == 0) continue;
    g->npts += (size_t)np;
    g->offs[g->npoly] = (int64_t)g->npts;
    g->wall[g->npoly] = k;
    g->sticking[g->npoly] = w->sticking ? 1 : 0;
    g->bounded[g->npoly] = w->bounded ? 1 : 0;
    memcpy(g->normal[g->npoly], w->n, sizeof w->n);
    memcpy(g->force[g->npoly], w->force, sizeof w->force);
    g->npoly++;
  }
  vtk_array a[] = {
      {G_CELLDATA, "wall", "Int32", 1, 4, g->npoly, gw_wall, 0},
      {G_CELLDATA, "sticking", "UInt8", 1, 1, g->npoly, gw_sticking, 0},
      {G_CELLDATA, "bounded", "UInt8", 1, 1, g->npoly, gw_bounded, 0},
      {G_CELLDATA, "normal", "Float64", 3, 8, g->npoly, gw_normal, 0},
      {G_CELLDATA, "force", "Float64", 3, 8, g->npoly, gw_force, 0},
      {G_POINTS, "Points", "Float64", 3, 8, g->npts, gw_points, 0},
      {G_POLYS, "connectivity", "Int64", 1, 8, g->npts, g_conn, 0},
      {G_POLYS, "offsets", "Int64", 1, 8, g->npoly, gw_offs, 0},
  };
  const int na = (int)(sizeof a / sizeof a[0]);
  assign_offsets(a, na);

  sf_afile af;
  sf_status st = sf_afile_open(&af, path, "wb");
  if (st != SF_OK) {
    free(g);
    return st;
  }
  FILE *fp = af.fp;
  int bad = 0;
  bad |= fprintf(fp,
                 "<?xml version=\"1.0\"?>\n"
                 "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n",
                 host_byte_order()) < 0;
  for (size_t c = 0; c < g->npoly; c++) {
    bad |= fprintf(fp, "  <!-- polygon %zu: wall %d ", c, g->wall[c]) < 0;
    bad |= print_comment_name(fp, sim->walls[g->wall[c]].name);
    bad |= fputs(" -->\n", fp) < 0;
  }
  bad |= fputs("  <PolyData>\n", fp) < 0;
  bad |= print_field_data(fp, sim);
  bad |= fprintf(fp,
                 "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
                 "NumberOfPolys=\"%zu\">\n",
                 g->npts, g->npoly) < 0;
  bad |= fputs("      <CellData Scalars=\"wall\" Normals=\"normal\">\n", fp) < 0;
  bad |= print_arrays(fp, a, na, G_CELLDATA, "        ");
  bad |= fputs("      </CellData>\n      <Points>\n", fp) < 0;
  bad |= print_arrays(fp, a, na, G_POINTS, "        ");
  bad |= fputs("      </Points>\n      <Polys>\n", fp) < 0;
  bad |= print_arrays(fp, a, na, G_POLYS, "        ");
  bad |= fputs("      </Polys>\n    </Piece>\n  </PolyData>\n", fp) < 0;
  st = finish(&af, bad, a, na, g, path);
  free(g);
  return st;
}

/* ------------------------------------------------------------------------------------------
 * Collections (.pvd) */

typedef struct pvd_entry {
  double time;
  char *file;
} pvd_entry;

struct sf_pvd {
  char *path; /* rewritten at every add; NULL: only on sf_pvd_write */
  pvd_entry *e;
  size_t n, cap;
};

static char *dup_str(const char *s) {
  const size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

sf_status sf_pvd_create(sf_pvd **out, const char *path) {
  *out = NULL;
  sf_pvd *pvd = calloc(1, sizeof *pvd);
  if (!pvd) return SF_ERROR(SF_ENOMEM, "out of memory");
  if (path && !(pvd->path = dup_str(path))) {
    free(pvd);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  *out = pvd;
  return SF_OK;
}

void sf_pvd_destroy(sf_pvd **ppvd) {
  if (!ppvd || !*ppvd) return;
  sf_pvd *pvd = *ppvd;
  for (size_t k = 0; k < pvd->n; k++) free(pvd->e[k].file);
  free(pvd->e);
  free(pvd->path);
  free(pvd);
  *ppvd = NULL;
}

size_t sf_pvd_count(const sf_pvd *pvd) { return pvd->n; }

void sf_pvd_entry(const sf_pvd *pvd, size_t k, double *time, const char **file) {
  if (time) *time = pvd->e[k].time;
  if (file) *file = pvd->e[k].file;
}

/* Add or replace without writing. */
static sf_status pvd_insert(sf_pvd *pvd, double time, const char *file) {
  if (!file || !file[0]) return SF_ERROR(SF_EINVAL, "collection entry at time %g: empty file name", time);
  if (!isfinite(time)) return SF_ERROR(SF_EINVAL, "collection entry '%s': time must be finite, got %g", file, time);
  char *f = dup_str(file);
  if (!f) return SF_ERROR(SF_ENOMEM, "out of memory");
  for (size_t k = 0; k < pvd->n; k++)
    if (pvd->e[k].time == time) {
      free(pvd->e[k].file);
      pvd->e[k].file = f;
      return SF_OK;
    }
  if (pvd->n == pvd->cap) {
    const size_t cap = pvd->cap ? 2 * pvd->cap : 64;
    pvd_entry *e = realloc(pvd->e, cap * sizeof *e);
    if (!e) {
      free(f);
      return SF_ERROR(SF_ENOMEM, "out of memory");
    }
    pvd->e = e;
    pvd->cap = cap;
  }
  pvd->e[pvd->n].time = time;
  pvd->e[pvd->n].file = f;
  pvd->n++;
  return SF_OK;
}

sf_status sf_pvd_add(sf_pvd *pvd, double time, const char *relative_file) {
  SF_CHECK(pvd_insert(pvd, time, relative_file));
  if (pvd->path) SF_CHECK(sf_pvd_write(pvd, pvd->path));
  return SF_OK;
}

static int print_xml_attr(FILE *fp, const char *s) {
  int bad = 0;
  for (; *s && !bad; s++) {
    switch (*s) {
      case '&': bad = fputs("&amp;", fp) < 0; break;
      case '<': bad = fputs("&lt;", fp) < 0; break;
      case '>': bad = fputs("&gt;", fp) < 0; break;
      case '"': bad = fputs("&quot;", fp) < 0; break;
      case '\'': bad = fputs("&apos;", fp) < 0; break;
      default: bad = fputc(*s, fp) == EOF;
    }
  }
  return bad;
}

sf_status sf_pvd_write(const sf_pvd *pvd, const char *path) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "wb"));
  FILE *fp = af.fp;
  int bad = fprintf(fp,
                    "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n"
                    "  <Collection>\n",
                    host_byte_order()) < 0;
  for (size_t k = 0; k < pvd->n && !bad; k++) {
    bad |= fprintf(fp, "    <DataSet timestep=\"%.17g\" group=\"\" part=\"0\" file=\"", pvd->e[k].time) < 0;
    bad |= print_xml_attr(fp, pvd->e[k].file);
    bad |= fputs("\"/>\n", fp) < 0;
  }
  bad |= fputs("  </Collection>\n</VTKFile>\n", fp) < 0;
  if (bad) {
    sf_afile_abort(&af);
    return SF_ERROR(SF_EIO, "write error on '%s'", path);
  }
  return sf_afile_commit(&af);
}

/* The value of attribute name="..." inside the tag [tag, end), unescaped into out. 0: found. */
static int tag_attr(const char *tag, const char *end, const char *name, char *out, size_t cap) {
  const size_t ln = strlen(name);
  for (const char *s = tag + 1; s + ln + 2 <= end; s++) {
    if (strncmp(s, name, ln) != 0 || s[ln] != '=' || s[ln + 1] != '"' || !isspace((unsigned char)s[-1])) continue;
    const char *v = s + ln + 2;
    size_t k = 0;
    while (v < end && *v != '"') {
      char ch = *v++;
      if (ch == '&') {
        static const char *const ent[] = {"amp;", "lt;", "gt;", "quot;", "apos;"};
        static const char rep[] = "&<>\"'";
        int hit = -1;
        for (int j = 0; j < 5 && hit < 0; j++)
          if ((size_t)(end - v) >= strlen(ent[j]) && strncmp(v, ent[j], strlen(ent[j])) == 0) hit = j;
        if (hit < 0) return -1;
        v += strlen(ent[hit]);
        ch = rep[hit];
      }
      if (k + 1 >= cap) return -1;
      out[k++] = ch;
    }
    if (v >= end) return -1;
    out[k] = 0;
    return 0;
  }
  return -1;
}

sf_status sf_pvd_load(sf_pvd *pvd, const char *path, double tmax) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return SF_ERROR(SF_EIO, "cannot read collection '%s'", path);
  size_t cap = 1 << 16, len = 0;
  char *buf = malloc(cap);
  int bad = !buf;
  while (!bad) {
    if (len + 1 >= cap) {
      char *nb = realloc(buf, cap * 2);
      if (!nb) {
        bad = 1;
        break;
      }
      buf = nb;
      cap *= 2;
    }
    const size_t got = fread(buf + len, 1, cap - 1 - len, fp);
    len += got;
    if (got == 0) break;
  }
  const int rerr = ferror(fp);
  fclose(fp);
  if (bad) {
    free(buf);
    return SF_ERROR(SF_ENOMEM, "out of memory reading '%s'", path);
  }
  if (rerr) {
    free(buf);
    return SF_ERROR(SF_EIO, "read error on '%s'", path);
  }
  buf[len] = 0;
  if (strlen(buf) != len || !strstr(buf, "<VTKFile type=\"Collection\"") || !strstr(buf, "</Collection>")) {
    free(buf);
    return SF_ERROR(SF_EFORMAT, "'%s' is not a complete ParaView collection (.pvd)", path);
  }
  sf_status st = SF_OK;
  int line = 1;
  const char *lp = buf;
  for (const char *s = strstr(buf, "<DataSet"); s && st == SF_OK; s = strstr(s + 1, "<DataSet")) {
    for (; lp < s; lp++) line += *lp == '\n';
    const char *end = strstr(s, "/>");
    char ts[64], file[4096];
    char *tail = NULL;
    if (!end || tag_attr(s, end, "timestep", ts, sizeof ts) != 0 || tag_attr(s, end, "file", file, sizeof file) != 0) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: DataSet without timestep and file attributes", path, line);
      break;
    }
    const double t = strtod(ts, &tail);
    if (tail == ts || *tail != 0 || !isfinite(t)) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: timestep '%s' is not a number", path, line, ts);
      break;
    }
    if (t <= tmax) st = pvd_insert(pvd, t, file);
  }
  free(buf);
  return st;
}

/* VTK output (src/io/vtk.c): .vtu particles, .vtp walls, .pvd collections, read back from disk.
 *
 * A small heap-like box (40 x 10 x 30 mm, two species, 24 particles with distinct ids, one of
 * them fixed, five walls of which one lies outside the box) is set up and written. The files
 * are parsed by tests/vtk_read.h, independently of the writer:
 *  - .vtu: the XML declaration and VTKFile header (UnstructuredGrid, version 1.0, the host's
 *    byte order, header_type UInt64), NumberOfPoints/Cells, TimeValue and Step field data;
 *    every array (LIGGGHTS names id, type, radius, mass, density, v, omega, plus fixed, Points,
 *    connectivity, offsets, types) with its type and components, its UInt64 byte count equal
 *    to N x components x size, the arrays tiling the appended block exactly and the file
 *    ending right after it; values bitwise equal to the particle arrays; n = 0, and n = 6000
 *    (several 64 KiB gather chunks per array).
 *  - wall polygons (sf_vtk_wall_polygon): face planes give the face, a tilted plane a
 *    rectangle of area W T / cos(theta), the cube's (1,1,1) mid-plane a hexagon of area
 *    3 sqrt(3)/4 a^2, a corner cut a triangle of area sqrt(3)/8 a^2, x + y + 3z = 3.5 a
 *    pentagon, a diagonal plane the a x sqrt(2) a rectangle; planes that only touch a
 *    corner or an edge, or miss the box, give nothing. Every polygon is convex, wound
 *    counter-clockwise about the normal, with its vertices on the plane and the box surface.
 *  - .vtp: one polygon per wall that cuts the box, points bitwise equal to the polygons,
 *    offsets, connectivity and the wall/sticking/bounded/normal cell data.
 *  - .pvd: rewritten at each add (read back each time, times round-trip exactly, names
 *    XML-escaped), same-time entries replaced, sf_pvd_load with a tmax filter.
 *  - error paths: unwritable paths, bad species, non-finite time, empty name, missing,
 *    truncated and malformed collections; no temporary files left behind. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/vtk.h"
#include "sf_test.h"
#include "vtk_read.h"

#define W 0.04
#define T 0.01
#define H 0.03
#define NP 24
#define SF_PI 3.14159265358979323846

static char dir[256];

static const char *in_dir(const char *name) {
  static char buf[4][512];
  static int k = 0;
  k = (k + 1) % 4;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static const char *host_order(void) {
  const uint16_t one = 1;
  uint8_t b;
  memcpy(&b, &one, 1);
  return b ? "LittleEndian" : "BigEndian";
}

static sf_sim *make_sim(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
  const double hi[3] = {W, T, H};
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = hi[d];
  }
  const sf_species small = {.name = "small", .density = 2500.0, .diameter = 0.002, .spread = 0.1};
  const sf_species large = {.name = "large", .density = 1250.0, .diameter = 0.004, .spread = 0.1};
  int s0 = -1, s1 = -1;
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &small, &s0) == SF_OK, "%s", sf_error_message());
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &large, &s1) == SF_OK, "%s", sf_error_message());
  const double th = 5.0 * SF_PI / 180.0;
  const sf_wall walls[] = {
      {.name = "base", .p = {0, 0, 0}, .n = {0, 0, 1}, .sticking = 1},
      {.name = "front", .p = {0, 0, 0}, .n = {0, 1, 0}},
      {.name = "back", .p = {0, T, 0}, .n = {0, -1, 0}},
      {.name = "slope", .p = {0.02, 0.005, 0.001}, .n = {-sin(th), 0, cos(th)}, .sticking = 1},
      {.name = "outside", .p = {0, 0, 0.05}, .n = {0, 0, -1}},
      {.name = "gate", .p = {0.035, 0.005, 0.02}, .n = {-1, 0, 0}, .bounded = 1, .u = {0, 1, 0}, .hu = 0.004,
       .hv = 0.009},
  };
  for (size_t k = 0; k < sizeof walls / sizeof walls[0]; k++)
    SF_TEST_REQUIRE(sf_sim_add_wall(sim, &walls[k], NULL) == SF_OK, "%s", sf_error_message());
  for (int k = 0; k < NP; k++) {
    const int ix = k % 4, iy = (k / 4) % 2, iz = k / 8;
    const int sp = (k % 3 == 0) ? s1 : s0;
    const double d = sim->species[sp].diameter;
    const double r = 0.5 * d * (1.0 + 0.05 * (k % 3 - 1));
    const double x[3] = {0.004 + 0.006 * ix, 0.0025 + 0.005 * iy, 0.008 + 0.006 * iz};
    const double v[3] = {0.1 * sin(k + 0.1), 0.01 * cos(3.0 * k), -0.05 * k / NP};
    const double w[3] = {10.0 * cos(k), -3.0 * sin(2.0 * k), 1e-3 * k};
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 1000 + 7 * k, sp, x, v, w, r, k == 5) == SF_OK, "%s",
                    sf_error_message());
  }
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "%s", sf_error_message());
  sim->time = 1.2345678901234567;
  sim->step = 987654321;
  return sim;
}

/* Check one array's declaration and byte count; returns its data or NULL. */
static const unsigned char *check_array(const vtkr_file *f, const char *file, const char *name, const char *type,
                                        int ncomp, size_t elsize, size_t ntuples) {
  vtkr_array a;
  char label[128];
  if (vtkr_find(f, name, &a) != 0) {
    snprintf(label, sizeof label, "%s: array %s", file, name);
    sf_test(0, label, "not found, or its byte count runs past the end of the file");
    return NULL;
  }
  const int ok = strcmp(a.type, type) == 0 && a.ncomp == ncomp && a.nbytes == (uint64_t)ntuples * ncomp * elsize;
  snprintf(label, sizeof label, "%s: %s is %s x %d, %zu bytes", file, name, type, ncomp, ntuples * ncomp * elsize);
  sf_test(ok, label, "declared %s x %d, %llu bytes", a.type, a.ncomp, (unsigned long long)a.nbytes);
  return ok ? a.data : NULL;
}

static int leftover_tmp(void) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  int n = 0;
  for (struct dirent *e = readdir(d); e; e = readdir(d))
    if (strstr(e->d_name, ".tmp.")) n++;
  closedir(d);
  return n;
}

static void test_particles(const sf_sim *sim) {
  const char *path = in_dir("particles.vtu");
  sf_test(sf_vtk_write_particles(sim, path) == SF_OK, "vtu: write", "%s", sf_error_message());
  vtkr_file f;
  SF_TEST_REQUIRE(vtkr_load(path, &f) == 0, "cannot read back %s", path);
  const sf_particles *p = &sim->p;
  const size_t n = p->n;
  char head[256];
  snprintf(head, sizeof head,
           "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"%s\" "
           "header_type=\"UInt64\">\n",
           host_order());
  sf_test(strncmp(f.xml, head, strlen(head)) == 0, "vtu: XML declaration and VTKFile header", "starts '%.120s'", f.xml);
  sf_test(vtkr_attr_long(&f, "NumberOfPoints") == (long)n && vtkr_attr_long(&f, "NumberOfCells") == (long)n,
          "vtu: NumberOfPoints = NumberOfCells = N", "got %ld, %ld", vtkr_attr_long(&f, "NumberOfPoints"),
          vtkr_attr_long(&f, "NumberOfCells"));
  sf_test_str(f.xml, "Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">1.2345678901234567</DataArray>",
              "vtu: TimeValue field data");
  sf_test_str(f.xml, "Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">987654321</DataArray>", "vtu: Step field data");
  sf_test(f.app != NULL, "vtu: raw appended block", "no <AppendedData encoding=\"raw\"> _");

  const unsigned char *pts = check_array(&f, "vtu", "Points", "Float64", 3, 8, n);
  const unsigned char *id = check_array(&f, "vtu", "id", "Int64", 1, 8, n);
  const unsigned char *type = check_array(&f, "vtu", "type", "Int32", 1, 4, n);
  const unsigned char *rad = check_array(&f, "vtu", "radius", "Float64", 1, 8, n);
  const unsigned char *mass = check_array(&f, "vtu", "mass", "Float64", 1, 8, n);
  const unsigned char *dens = check_array(&f, "vtu", "density", "Float64", 1, 8, n);
  const unsigned char *vel = check_array(&f, "vtu", "v", "Float64", 3, 8, n);
  const unsigned char *om = check_array(&f, "vtu", "omega", "Float64", 3, 8, n);
  const unsigned char *fix = check_array(&f, "vtu", "fixed", "UInt8", 1, 1, n);
  const unsigned char *conn = check_array(&f, "vtu", "connectivity", "Int64", 1, 8, n);
  const unsigned char *offs = check_array(&f, "vtu", "offsets", "Int64", 1, 8, n);
  const unsigned char *types = check_array(&f, "vtu", "types", "UInt8", 1, 1, n);

  const uint64_t total = vtkr_tiling(&f);
  const char *trailer = "\n  </AppendedData>\n</VTKFile>\n";
  sf_test(total == (uint64_t)12 * 8 + n * (8 * (3 + 1 + 1 + 1 + 1 + 3 + 3 + 1 + 1) + 4 + 1 + 1),
          "vtu: 12 arrays tile the appended block exactly", "tiling total %llu", (unsigned long long)total);
  sf_test(total != (uint64_t)-1 && f.applen == total + strlen(trailer) && memcmp(f.app + total, trailer, strlen(trailer)) == 0,
          "vtu: file ends right after the appended block", "applen %zu, total %llu", f.applen, (unsigned long long)total);

  int bad_pts = 0, bad_id = 0, bad_type = 0, bad_scal = 0, bad_vec = 0, bad_fix = 0, bad_cells = 0, nfixed = 0;
  for (size_t i = 0; i < n; i++) {
    double xyz[3], v3[3], w3[3], r, m, rho;
    int64_t i64;
    int32_t t32;
    if (pts) {
      memcpy(xyz, pts + 24 * i, 24);
      bad_pts |= memcmp(&xyz[0], &p->x[i], 8) | memcmp(&xyz[1], &p->y[i], 8) | memcmp(&xyz[2], &p->z[i], 8);
    }
    if (id) {
      memcpy(&i64, id + 8 * i, 8);
      bad_id |= i64 != p->id[i];
    }
    if (type) {
      memcpy(&t32, type + 4 * i, 4);
      bad_type |= t32 != p->species[i] + 1;
    }
    if (rad && mass && dens) {
      memcpy(&r, rad + 8 * i, 8);
      memcpy(&m, mass + 8 * i, 8);
      memcpy(&rho, dens + 8 * i, 8);
      bad_scal |= memcmp(&r, &p->r[i], 8) | memcmp(&m, &p->m[i], 8) |
                  (rho != sim->species[p->species[i]].density);
    }
    if (vel && om) {
      memcpy(v3, vel + 24 * i, 24);
      memcpy(w3, om + 24 * i, 24);
      bad_vec |= v3[0] != p->vx[i] || v3[1] != p->vy[i] || v3[2] != p->vz[i];
      bad_vec |= w3[0] != p->wx[i] || w3[1] != p->wy[i] || w3[2] != p->wz[i];
    }
    if (fix) {
      bad_fix |= fix[i] != ((p->flags[i] & SF_PFLAG_FIXED) ? 1 : 0);
      nfixed += fix[i];
    }
    if (conn && offs && types) {
      int64_t c, o;
      memcpy(&c, conn + 8 * i, 8);
      memcpy(&o, offs + 8 * i, 8);
      bad_cells |= c != (int64_t)i || o != (int64_t)i + 1 || types[i] != 1;
    }
  }
  sf_test(pts && !bad_pts, "vtu: positions read back bitwise", "mismatch");
  sf_test(id && !bad_id, "vtu: id equals p.id", "mismatch");
  sf_test(type && !bad_type, "vtu: type equals species + 1", "mismatch");
  sf_test(rad && !bad_scal, "vtu: radius, mass bitwise, density of the species", "mismatch");
  sf_test(vel && om && !bad_vec, "vtu: v and omega read back exactly", "mismatch");
  sf_test(fix && !bad_fix && nfixed == 1, "vtu: fixed flag (one fixed particle)", "nfixed %d", nfixed);
  sf_test(conn && !bad_cells, "vtu: VTK_VERTEX cells, connectivity i, offsets i + 1", "mismatch");
  sf_test(leftover_tmp() == 0, "vtu: no temporary file left", "%d left", leftover_tmp());
  vtkr_free(&f);
}

/* 6000 particles: more than one 64 KiB gather chunk (2730 tuples of 3 doubles) per array. */
static void test_many(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
  const sf_species s = {.name = "s", .density = 2500.0, .diameter = 0.002};
  sf_sim_add_species(sim, &s, NULL);
  sf_sim_add_species(sim, &s, NULL);
  const size_t n = 6000;
  SF_TEST_REQUIRE(sf_sim_reserve(sim, n) == SF_OK, "%s", sf_error_message());
  for (size_t k = 0; k < n; k++) {
    const double x[3] = {1e-4 * (double)(k % 97), 1e-4 * (double)((k / 97) % 89) + 1e-9 * k, 0.5 * sin((double)k)};
    const double v[3] = {cos((double)k), -(double)k, 1.0 / (1.0 + k)};
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 0, (int)(k % 2), x, v, NULL, 0.001 + 1e-7 * (double)(k % 13), 0) == SF_OK,
                    "%s", sf_error_message());
  }
  const char *path = in_dir("many.vtu");
  sf_test(sf_vtk_write_particles(sim, path) == SF_OK, "vtu n=6000: write", "%s", sf_error_message());
  vtkr_file f;
  SF_TEST_REQUIRE(vtkr_load(path, &f) == 0, "cannot read back %s", path);
  vtkr_array pa, va, ia, ta, oa;
  int ok = vtkr_find(&f, "Points", &pa) == 0 && vtkr_find(&f, "v", &va) == 0 && vtkr_find(&f, "id", &ia) == 0 &&
           vtkr_find(&f, "type", &ta) == 0 && vtkr_find(&f, "offsets", &oa) == 0 && pa.nbytes == 24 * n &&
           va.nbytes == 24 * n && ia.nbytes == 8 * n;
  const sf_particles *p = &sim->p;
  for (size_t i = 0; ok && i < n; i++) {
    double xyz[3], v3[3];
    int64_t id, off;
    int32_t t;
    memcpy(xyz, pa.data + 24 * i, 24);
    memcpy(v3, va.data + 24 * i, 24);
    memcpy(&id, ia.data + 8 * i, 8);
    memcpy(&t, ta.data + 4 * i, 4);
    memcpy(&off, oa.data + 8 * i, 8);
    ok = memcmp(&xyz[0], &p->x[i], 8) == 0 && memcmp(&xyz[1], &p->y[i], 8) == 0 && memcmp(&xyz[2], &p->z[i], 8) == 0 &&
         v3[0] == p->vx[i] && v3[1] == p->vy[i] && v3[2] == p->vz[i] && id == p->id[i] && t == p->species[i] + 1 &&
         off == (int64_t)i + 1;
  }
  sf_test(ok, "vtu n=6000: points, v, id, type, offsets across gather chunks", "mismatch");
  sf_test(vtkr_tiling(&f) == (uint64_t)12 * 8 + n * 126, "vtu n=6000: 126 bytes per particle, arrays tile the block",
          "total %llu", (unsigned long long)vtkr_tiling(&f));
  vtkr_free(&f);
  sf_sim_destroy(&sim);
}

static void test_empty(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
  const sf_species s = {.name = "s", .density = 2500.0, .diameter = 0.002};
  sf_sim_add_species(sim, &s, NULL);
  const char *path = in_dir("empty.vtu");
  sf_test(sf_vtk_write_particles(sim, path) == SF_OK, "vtu n=0: write", "%s", sf_error_message());
  vtkr_file f;
  SF_TEST_REQUIRE(vtkr_load(path, &f) == 0, "cannot read back %s", path);
  sf_test(vtkr_attr_long(&f, "NumberOfPoints") == 0 && vtkr_attr_long(&f, "NumberOfCells") == 0,
          "vtu n=0: NumberOfPoints = NumberOfCells = 0", "got %ld", vtkr_attr_long(&f, "NumberOfPoints"));
  int allzero = 1;
  const char *names[] = {"id", "type", "radius", "mass", "density", "v", "omega", "fixed", "Points", "connectivity",
                         "offsets", "types"};
  for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
    vtkr_array a;
    allzero &= vtkr_find(&f, names[k], &a) == 0 && a.nbytes == 0;
  }
  sf_test(allzero, "vtu n=0: all 12 arrays present with byte count 0", "an array is missing or non-empty");
  sf_test(vtkr_tiling(&f) == 12 * 8, "vtu n=0: appended block is 12 headers", "total %llu",
          (unsigned long long)vtkr_tiling(&f));
  vtkr_free(&f);
  sf_sim_destroy(&sim);
}

/* Polygon properties: vertices on the plane and on the box surface, convex, counter-clockwise
 * about n. Returns the area (or -1 when a property fails; why goes into *why). */
static double poly_check(const sf_wall *w, const double lo[3], const double hi[3], double pts[][3], int np,
                         const char **why) {
  const double L = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                        (hi[2] - lo[2]) * (hi[2] - lo[2]));
  const double tol = 1e-12 * L;
  double area2[3] = {0, 0, 0};
  for (int k = 0; k < np; k++) {
    const double *a = pts[k], *b = pts[(k + 1) % np], *c = pts[(k + 2) % np];
    const double d = w->n[0] * (a[0] - w->p[0]) + w->n[1] * (a[1] - w->p[1]) + w->n[2] * (a[2] - w->p[2]);
    if (fabs(d) > tol) {
      *why = "vertex off the plane";
      return -1;
    }
    if (!w->bounded) {
      int on_face = 0, inside = 1;
      for (int ax = 0; ax < 3; ax++) {
        on_face |= fabs(a[ax] - lo[ax]) <= tol || fabs(a[ax] - hi[ax]) <= tol;
        inside &= a[ax] >= lo[ax] - tol && a[ax] <= hi[ax] + tol;
      }
      if (!on_face || !inside) {
        *why = "vertex not on the box surface";
        return -1;
      }
    }
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - b[0], c[1] - b[1], c[2] - b[2]};
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    if (cr[0] * w->n[0] + cr[1] * w->n[1] + cr[2] * w->n[2] <= 0.0) {
      *why = "not convex and counter-clockwise about n";
      return -1;
    }
    area2[0] += a[1] * b[2] - a[2] * b[1];
    area2[1] += a[2] * b[0] - a[0] * b[2];
    area2[2] += a[0] * b[1] - a[1] * b[0];
  }
  return 0.5 * (area2[0] * w->n[0] + area2[1] * w->n[1] + area2[2] * w->n[2]);
}

static void poly_case(const char *name, sf_wall w, const double lo[3], const double hi[3], int want_np,
                      double want_area) {
  const double nn = sqrt(w.n[0] * w.n[0] + w.n[1] * w.n[1] + w.n[2] * w.n[2]);
  for (int d = 0; d < 3; d++) w.n[d] /= nn;
  double pts[SF_VTK_MAX_POLY][3];
  const int np = sf_vtk_wall_polygon(&w, lo, hi, pts);
  char label[160];
  snprintf(label, sizeof label, "polygon %s: %d vertices", name, want_np);
  sf_test(np == want_np, label, "got %d", np);
  if (np != want_np || np == 0) return;
  const char *why = "";
  const double area = poly_check(&w, lo, hi, pts, np, &why);
  snprintf(label, sizeof label, "polygon %s: on plane and box, convex, counter-clockwise", name);
  sf_test(area >= 0, label, "%s", why);
  if (want_area > 0) {
    snprintf(label, sizeof label, "polygon %s: area", name);
    sf_test_rel(area, want_area, 1e-12, label);
  }
}

static void test_polygons(void) {
  const double lo[3] = {0, 0, 0}, hi[3] = {W, T, H};
  const double cu0[3] = {-1, -1, -1}, cu1[3] = {1, 1, 1}; /* a = 2 */
  const double a = 2.0;
  poly_case("base face z = 0", (sf_wall){.p = {0, 0, 0}, .n = {0, 0, 1}}, lo, hi, 4, W * T);
  poly_case("back face y = T", (sf_wall){.p = {0, T, 0}, .n = {0, -1, 0}}, lo, hi, 4, W * H);
  const double th = 20.0 * SF_PI / 180.0; /* rises tan(20) W = 14.6 mm over W: stays inside 30 mm */
  poly_case("tilted base", (sf_wall){.p = {W / 2, 0, H / 2}, .n = {-sin(th), 0, cos(th)}}, lo, hi, 4,
            W * T / cos(th));
  poly_case("cube mid-plane (1,1,1)", (sf_wall){.p = {0, 0, 0}, .n = {1, 1, 1}}, cu0, cu1, 6,
            3.0 * sqrt(3.0) / 4.0 * a * a);
  poly_case("cube corner cut", (sf_wall){.p = {-1, -1, 0}, .n = {1, 1, 1}}, cu0, cu1, 3,
            sqrt(3.0) / 8.0 * a * a);
  poly_case("pentagon x+y+3z=3.5", (sf_wall){.p = {0, 0, 3.5 / 3.0}, .n = {1, 1, 3}}, (const double[3]){0, 0, 0},
            (const double[3]){1, 1, 1}, 5, -1);
  poly_case("cube diagonal plane", (sf_wall){.p = {0, 0, 0}, .n = {1, -1, 0}}, cu0, cu1, 4, a * a * sqrt(2.0));
  poly_case("touches one corner", (sf_wall){.p = {-1, -1, -1}, .n = {1, 1, 1}}, cu0, cu1, 0, 0);
  poly_case("touches one edge", (sf_wall){.p = {-1, -1, 0}, .n = {1, 1, 0}}, cu0, cu1, 0, 0);
  poly_case("misses the box", (sf_wall){.p = {0, 0, 2 * H}, .n = {0, 0, -1}}, lo, hi, 0, 0);
  poly_case("bounded rectangle",
            (sf_wall){.p = {0.01, 0.02, 0.03}, .n = {-1, 0, 0}, .bounded = 1, .u = {0, 1, 0}, .hu = 0.004, .hv = 0.009},
            lo, hi, 4, 4 * 0.004 * 0.009);
}

static void test_walls(const sf_sim *sim) {
  const char *path = in_dir("walls.vtp");
  sf_test(sf_vtk_write_walls(sim, path) == SF_OK, "vtp: write", "%s", sf_error_message());
  double want[SF_MAX_WALLS * SF_VTK_MAX_POLY][3];
  int64_t woffs[SF_MAX_WALLS];
  int32_t wid[SF_MAX_WALLS];
  size_t npts = 0, npoly = 0;
  for (int k = 0; k < sim->nwalls; k++) {
    const int np = sf_vtk_wall_polygon(&sim->walls[k], sim->lo, sim->hi, want + npts);
    if (np == 0) continue;
    npts += (size_t)np;
    woffs[npoly] = (int64_t)npts;
    wid[npoly++] = k;
  }
  sf_test(npoly == 5 && npts == 20, "vtp: 5 of 6 walls cut the box, 20 vertices", "%zu polygons, %zu vertices", npoly,
          npts);
  vtkr_file f;
  SF_TEST_REQUIRE(vtkr_load(path, &f) == 0, "cannot read back %s", path);
  char head[256];
  snprintf(head, sizeof head,
           "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n",
           host_order());
  sf_test(strncmp(f.xml, head, strlen(head)) == 0, "vtp: XML declaration and VTKFile header", "starts '%.120s'", f.xml);
  sf_test(vtkr_attr_long(&f, "NumberOfPoints") == (long)npts && vtkr_attr_long(&f, "NumberOfPolys") == (long)npoly,
          "vtp: NumberOfPoints, NumberOfPolys", "got %ld, %ld", vtkr_attr_long(&f, "NumberOfPoints"),
          vtkr_attr_long(&f, "NumberOfPolys"));
  sf_test_str(f.xml, "<!-- polygon 4: wall 5 gate -->", "vtp: comment names the walls");
  const unsigned char *pts = check_array(&f, "vtp", "Points", "Float64", 3, 8, npts);
  const unsigned char *conn = check_array(&f, "vtp", "connectivity", "Int64", 1, 8, npts);
  const unsigned char *offs = check_array(&f, "vtp", "offsets", "Int64", 1, 8, npoly);
  const unsigned char *wall = check_array(&f, "vtp", "wall", "Int32", 1, 4, npoly);
  const unsigned char *stick = check_array(&f, "vtp", "sticking", "UInt8", 1, 1, npoly);
  const unsigned char *bnd = check_array(&f, "vtp", "bounded", "UInt8", 1, 1, npoly);
  const unsigned char *nrm = check_array(&f, "vtp", "normal", "Float64", 3, 8, npoly);
  check_array(&f, "vtp", "force", "Float64", 3, 8, npoly);
  const uint64_t total = vtkr_tiling(&f);
  sf_test(total == 8 * 8 + npts * (24 + 8) + npoly * (4 + 1 + 1 + 24 + 24 + 8), "vtp: 8 arrays tile the appended block",
          "total %llu", (unsigned long long)total);
  sf_test(pts && memcmp(pts, want, npts * 24) == 0, "vtp: points are the wall polygons, bitwise", "mismatch");
  int bad_c = 0, bad_cd = 0;
  for (size_t k = 0; conn && k < npts; k++) {
    int64_t c;
    memcpy(&c, conn + 8 * k, 8);
    bad_c |= c != (int64_t)k;
  }
  for (size_t c = 0; offs && wall && stick && bnd && nrm && c < npoly; c++) {
    int64_t o;
    int32_t wi;
    double nv[3];
    memcpy(&o, offs + 8 * c, 8);
    memcpy(&wi, wall + 4 * c, 4);
    memcpy(nv, nrm + 24 * c, 24);
    const sf_wall *w = &sim->walls[wid[c]];
    bad_c |= o != woffs[c];
    bad_cd |= wi != wid[c] || stick[c] != (w->sticking != 0) || bnd[c] != (w->bounded != 0) ||
              memcmp(nv, w->n, 24) != 0;
  }
  sf_test(conn && offs && !bad_c, "vtp: connectivity and polygon offsets", "mismatch");
  sf_test(wall && !bad_cd, "vtp: cell data wall, sticking, bounded, normal", "mismatch");
  int stuck = 0;
  for (size_t c = 0; stick && c < npoly; c++) stuck += stick[c];
  sf_test(stuck == 2, "vtp: base and slope are the sticking walls", "%d sticking", stuck);
  vtkr_free(&f);
}

static size_t count_datasets(const char *path) {
  vtkr_file f;
  if (vtkr_load(path, &f) != 0) return (size_t)-1;
  size_t n = 0;
  for (const char *s = strstr(f.xml, "<DataSet "); s; s = strstr(s + 1, "<DataSet ")) n++;
  vtkr_free(&f);
  return n;
}

static void test_pvd(void) {
  const char *path = in_dir("run.pvd");
  sf_pvd *pvd = NULL;
  SF_TEST_REQUIRE(sf_pvd_create(&pvd, path) == SF_OK, "%s", sf_error_message());
  const double dt = 0.05;
  const double times[3] = {0.0, dt, 2 * dt + 1e-17};
  const char *files[3] = {"frames/particles_000000.vtu", "frames/particles_000001.vtu", "frames/p&<2>\".vtu"};
  int each_ok = 1;
  for (int k = 0; k < 3; k++) {
    each_ok &= sf_pvd_add(pvd, times[k], files[k]) == SF_OK;
    each_ok &= count_datasets(path) == (size_t)(k + 1);
  }
  sf_test(each_ok && sf_pvd_count(pvd) == 3, "pvd: rewritten after every add (1, 2, 3 entries on disk)", "%s",
          sf_error_message());
  vtkr_file f;
  SF_TEST_REQUIRE(vtkr_load(path, &f) == 0, "cannot read back %s", path);
  char head[256];
  snprintf(head, sizeof head, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n",
           host_order());
  sf_test(strncmp(f.xml, head, strlen(head)) == 0, "pvd: XML declaration and Collection header", "starts '%.100s'", f.xml);
  sf_test_str(f.xml, "<DataSet timestep=\"0.050000000000000003\" group=\"\" part=\"0\" file=\"frames/particles_000001.vtu\"/>",
              "pvd: DataSet line with 17-digit time");
  sf_test_str(f.xml, "file=\"frames/p&amp;&lt;2&gt;&quot;.vtu\"", "pvd: file name XML-escaped");
  sf_test_str(f.xml, "  </Collection>\n</VTKFile>\n", "pvd: closed");
  vtkr_free(&f);

  sf_pvd *back = NULL;
  SF_TEST_REQUIRE(sf_pvd_create(&back, NULL) == SF_OK, "%s", sf_error_message());
  sf_test(sf_pvd_load(back, path, INFINITY) == SF_OK && sf_pvd_count(back) == 3, "pvd: load reads 3 entries", "%s",
          sf_error_message());
  int same = sf_pvd_count(back) == 3;
  for (size_t k = 0; same && k < 3; k++) {
    double t;
    const char *fn;
    sf_pvd_entry(back, k, &t, &fn);
    same &= t == times[k] && strcmp(fn, files[k]) == 0;
  }
  sf_test(same, "pvd: times round-trip exactly, names unescaped", "mismatch");
  sf_pvd_destroy(&back);
  sf_test(back == NULL, "pvd: destroy nulls the pointer", "not NULL");

  SF_TEST_REQUIRE(sf_pvd_add(pvd, dt, "frames/again.vtu") == SF_OK, "%s", sf_error_message());
  SF_TEST_REQUIRE(sf_pvd_create(&back, NULL) == SF_OK, "%s", sf_error_message());
  sf_test(sf_pvd_load(back, path, dt) == SF_OK && sf_pvd_count(back) == 2, "pvd: same time replaces; load tmax keeps 2",
          "count %zu", sf_pvd_count(back));
  const char *fn = "";
  if (sf_pvd_count(back) == 2) sf_pvd_entry(back, 1, NULL, &fn);
  sf_test(strcmp(fn, "frames/again.vtu") == 0 && sf_pvd_count(pvd) == 3, "pvd: replaced entry on disk", "'%s'", fn);
  sf_pvd_destroy(&back);
  sf_test(leftover_tmp() == 0, "pvd: no temporary file left", "%d left", leftover_tmp());

  /* sf_pvd_write to another path: same text as the collection kept by add. */
  const char *copy = in_dir("copy.pvd");
  sf_test(sf_pvd_write(pvd, copy) == SF_OK && count_datasets(copy) == 3, "pvd: sf_pvd_write", "%s", sf_error_message());
  sf_pvd_destroy(&pvd);
  sf_pvd_destroy(&pvd); /* NULL-safe */
}

static void write_text(const char *path, const char *text) {
  FILE *fp = fopen(path, "wb");
  SF_TEST_REQUIRE(fp != NULL, "cannot write %s", path);
  fputs(text, fp);
  fclose(fp);
}

static void expect_error(sf_status got, sf_status want, const char *needle, const char *name) {
  char label[160];
  snprintf(label, sizeof label, "error: %s gives %s", name, sf_status_name(want));
  sf_test(got == want, label, "got %s: %s", sf_status_name(got), sf_error_message());
  snprintf(label, sizeof label, "error: %s message", name);
  sf_test_str(sf_error_message(), needle, label);
  sf_error_clear();
}

static void test_errors(sf_sim *sim) {
  sf_error_clear();
  expect_error(sf_vtk_write_particles(sim, "/nonexistent-dir/p.vtu"), SF_EIO, "cannot write '/nonexistent-dir/p.vtu'",
               "vtu to a missing directory");
  expect_error(sf_vtk_write_walls(sim, "/nonexistent-dir/w.vtp"), SF_EIO, "cannot write '/nonexistent-dir/w.vtp'",
               "vtp to a missing directory");
  const uint8_t keep = sim->p.species[3];
  sim->p.species[3] = 7;
  expect_error(sf_vtk_write_particles(sim, in_dir("bad.vtu")), SF_EINVAL, "species 7 out of range", "bad species");
  sim->p.species[3] = keep;
  sf_test(access(in_dir("bad.vtu"), F_OK) != 0, "error: bad species writes no file", "file exists");

  sf_pvd *pvd = NULL;
  SF_TEST_REQUIRE(sf_pvd_create(&pvd, "/nonexistent-dir/run.pvd") == SF_OK, "%s", sf_error_message());
  expect_error(sf_pvd_add(pvd, NAN, "a.vtu"), SF_EINVAL, "time must be finite", "pvd non-finite time");
  expect_error(sf_pvd_add(pvd, 0.0, ""), SF_EINVAL, "empty file name", "pvd empty file name");
  expect_error(sf_pvd_add(pvd, 0.0, "a.vtu"), SF_EIO, "cannot write '/nonexistent-dir/run.pvd'", "pvd unwritable");
  sf_test(sf_pvd_count(pvd) == 1, "error: entry kept after a failed write (next add retries)", "count %zu",
          sf_pvd_count(pvd));
  expect_error(sf_pvd_write(pvd, "/nonexistent-dir/x.pvd"), SF_EIO, "cannot write", "pvd_write unwritable");
  expect_error(sf_pvd_load(pvd, in_dir("missing.pvd"), INFINITY), SF_EIO, "cannot read collection", "pvd load missing");
  write_text(in_dir("trunc.pvd"),
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "  <Collection>\n    <DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"a.vtu\"/>\n");
  expect_error(sf_pvd_load(pvd, in_dir("trunc.pvd"), INFINITY), SF_EFORMAT, "not a complete ParaView collection",
               "pvd load truncated");
  write_text(in_dir("badtime.pvd"),
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "  <Collection>\n    <DataSet timestep=\"0\" file=\"a.vtu\"/>\n"
             "    <DataSet timestep=\"0.1x\" file=\"b.vtu\"/>\n  </Collection>\n</VTKFile>\n");
  expect_error(sf_pvd_load(pvd, in_dir("badtime.pvd"), INFINITY), SF_EFORMAT, "badtime.pvd:5: timestep '0.1x' is not a number",
               "pvd load bad timestep");
  write_text(in_dir("nofile.pvd"),
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "  <Collection>\n    <DataSet timestep=\"0\"/>\n  </Collection>\n</VTKFile>\n");
  expect_error(sf_pvd_load(pvd, in_dir("nofile.pvd"), INFINITY), SF_EFORMAT, "nofile.pvd:4: DataSet without",
               "pvd load DataSet without file");
  sf_pvd_destroy(&pvd);
}

static void cleanup(void) {
  DIR *d = opendir(dir);
  if (!d) return;
  for (struct dirent *e = readdir(d); e; e = readdir(d))
    if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) remove(in_dir(e->d_name));
  closedir(d);
  rmdir(dir);
}

int main(void) {
  const char *tmp = getenv("TMPDIR");
  snprintf(dir, sizeof dir, "%s/sf_vtk_XXXXXX", tmp && tmp[0] ? tmp : "/tmp");
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "cannot create a temporary directory under %s", tmp ? tmp : "/tmp");
  sf_sim *sim = make_sim();
  test_particles(sim);
  test_empty();
  test_many();
  test_polygons();
  test_walls(sim);
  test_pvd();
  test_errors(sim);
  sf_sim_destroy(&sim);
  cleanup();
  return sf_test_summary();
}

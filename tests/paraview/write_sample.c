/* Writes a small ParaView sample run and checks it on disk: the input of
 * tests/paraview/pvd_paraview.sh, which opens the same files in ParaView's pvpython.
 *
 * A 30 x 6 x 30 mm box with a sticking base, flat front, back and end walls, a sloped
 * infinite wall and a bounded plate; two species (2 and 3 mm). Particles are dropped in
 * layers: frame k (k = 0..3) adds a layer of 8 at the top and then writes
 *   frames/particles_000k.vtu   (sf_vtk_write_particles)
 *   frames/particles_000k.csv   id,type,x,y,z,vx,vy,vz,radius in the same order, %.17g
 * and adds the .vtu to run.pvd (sf_pvd_add rewrites it each time); between frames the
 * simulation runs 2000 steps (50 ms: a layer falls about 17 mm before the next comes), so the frames differ in N, positions and time. walls.vtp holds
 * the walls, empty.vtu a frame without particles. frames.txt lists "time vtu csv" per frame.
 *
 * Checks here (tests/vtk_read.h): each .vtu declares N points and its positions read back
 * bitwise; run.pvd reloads (sf_pvd_load) with the frame times and names; walls.vtp has one
 * polygon per wall inside the box. Usage: paraview_write_sample [DIR] (default: a fresh
 * temporary directory, removed afterwards). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/vtk.h"
#include "sf_test.h"
#include "vtk_read.h"

#define NFRAMES 4
#define LAYER 8
#define SF_PI 3.14159265358979323846

static char dir[512];

static const char *in_dir(const char *name) {
  static char buf[4][1024];
  static int k = 0;
  k = (k + 1) % 4;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static sf_sim *make_sim(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
  const double hi[3] = {0.03, 0.006, 0.03};
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = hi[d];
  }
  const sf_species s = {.name = "small", .density = 2500.0, .diameter = 0.002, .spread = 0.1};
  const sf_species l = {.name = "large", .density = 2500.0, .diameter = 0.003, .spread = 0.1};
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &s, NULL) == SF_OK, "%s", sf_error_message());
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &l, NULL) == SF_OK, "%s", sf_error_message());
  const double th = 10.0 * SF_PI / 180.0;
  const sf_wall walls[] = {
      {.name = "base", .p = {0, 0, 0}, .n = {0, 0, 1}, .sticking = 1},
      {.name = "front", .p = {0, 0, 0}, .n = {0, 1, 0}},
      {.name = "back", .p = {0, 0.006, 0}, .n = {0, -1, 0}},
      {.name = "left", .p = {0, 0, 0}, .n = {1, 0, 0}},
      {.name = "right", .p = {0.03, 0, 0}, .n = {-1, 0, 0}},
      {.name = "slope", .p = {0.015, 0, 0.002}, .n = {-sin(th), 0, cos(th)}, .sticking = 1},
      {.name = "plate", .p = {0.02, 0.003, 0.028}, .n = {0, 0, -1}, .bounded = 1, .u = {1, 0, 0}, .hu = 0.004,
       .hv = 0.0025},
  };
  for (size_t k = 0; k < sizeof walls / sizeof walls[0]; k++)
    SF_TEST_REQUIRE(sf_sim_add_wall(sim, &walls[k], NULL) == SF_OK, "%s", sf_error_message());
  return sim;
}

/* A layer of LAYER particles at height z, alternating species, slightly jittered. */
static void add_layer(sf_sim *sim, int layer, double z) {
  for (int k = 0; k < LAYER; k++) {
    const int sp = (k + layer) % 2;
    const double r = 0.5 * sim->species[sp].diameter * (1.0 + 0.04 * sin(3.0 * k + layer));
    const double x[3] = {0.0025 + 0.0035 * k, 0.003 + 0.0004 * cos(k + 2.0 * layer), z};
    const double v[3] = {0.02 * sin(k + 1.0), 0.0, -0.1};
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 0, sp, x, v, NULL, r, 0) == SF_OK, "%s", sf_error_message());
  }
}

static void write_csv(const sf_sim *sim, const char *path) {
  FILE *fp = fopen(path, "w");
  SF_TEST_REQUIRE(fp != NULL, "cannot write %s", path);
  const sf_particles *p = &sim->p;
  fprintf(fp, "id,type,x,y,z,vx,vy,vz,radius\n");
  for (size_t i = 0; i < p->n; i++)
    fprintf(fp, "%lld,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", (long long)p->id[i], p->species[i] + 1, p->x[i],
            p->y[i], p->z[i], p->vx[i], p->vy[i], p->vz[i], p->r[i]);
  fclose(fp);
}

static void check_vtu(const sf_sim *sim, const char *path, const char *name) {
  vtkr_file f;
  vtkr_array a;
  char label[160];
  snprintf(label, sizeof label, "%s: %zu points, positions bitwise", name, sim->p.n);
  if (vtkr_load(path, &f) != 0) {
    sf_test(0, label, "cannot read %s", path);
    return;
  }
  int ok = vtkr_attr_long(&f, "NumberOfPoints") == (long)sim->p.n && vtkr_find(&f, "Points", &a) == 0 &&
           a.nbytes == 24 * sim->p.n;
  for (size_t i = 0; ok && i < sim->p.n; i++) {
    double xyz[3];
    memcpy(xyz, a.data + 24 * i, 24);
    ok = memcmp(&xyz[0], &sim->p.x[i], 8) == 0 && memcmp(&xyz[1], &sim->p.y[i], 8) == 0 &&
         memcmp(&xyz[2], &sim->p.z[i], 8) == 0;
  }
  sf_test(ok, label, "declared %ld points", vtkr_attr_long(&f, "NumberOfPoints"));
  vtkr_free(&f);
}

static void cleanup(void) {
  const char *sub[] = {"frames", ""};
  for (int s = 0; s < 2; s++) {
    char d[1024];
    snprintf(d, sizeof d, "%s/%s", dir, sub[s]);
    DIR *dp = opendir(d);
    if (!dp) continue;
    for (struct dirent *e = readdir(dp); e; e = readdir(dp)) {
      if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
      char f[2048];
      snprintf(f, sizeof f, "%s/%s", d, e->d_name);
      remove(f);
    }
    closedir(dp);
    rmdir(d);
  }
}

int main(int argc, char **argv) {
  int keep = argc > 1;
  if (keep) {
    snprintf(dir, sizeof dir, "%s", argv[1]);
  } else {
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/sf_pvsample_XXXXXX", tmp && tmp[0] ? tmp : "/tmp");
    SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "cannot create a temporary directory");
  }
  SF_TEST_REQUIRE(sf_mkdir_p(in_dir("frames")) == SF_OK, "%s", sf_error_message());
  sf_sim *sim = make_sim();
  add_layer(sim, 0, 0.012);
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "%s", sf_error_message());

  sf_pvd *pvd = NULL;
  SF_TEST_REQUIRE(sf_pvd_create(&pvd, in_dir("run.pvd")) == SF_OK, "%s", sf_error_message());
  FILE *list = fopen(in_dir("frames.txt"), "w");
  SF_TEST_REQUIRE(list != NULL, "cannot write frames.txt");
  double times[NFRAMES];
  int ok_write = 1;
  for (int k = 0; k < NFRAMES; k++) {
    if (k > 0) {
      add_layer(sim, k, 0.024);
      SF_TEST_REQUIRE(sf_sim_run(sim, 2000) == SF_OK, "%s", sf_error_message());
    }
    char vtu[64], csv[64];
    snprintf(vtu, sizeof vtu, "frames/particles_%06d.vtu", k);
    snprintf(csv, sizeof csv, "frames/particles_%06d.csv", k);
    ok_write &= sf_vtk_write_particles(sim, in_dir(vtu)) == SF_OK;
    ok_write &= sf_pvd_add(pvd, sim->time, vtu) == SF_OK;
    write_csv(sim, in_dir(csv));
    fprintf(list, "%.17g %s %s\n", sim->time, vtu, csv);
    times[k] = sim->time;
    check_vtu(sim, in_dir(vtu), vtu);
  }
  fclose(list);
  sf_test(ok_write, "frames and run.pvd written", "%s", sf_error_message());
  sf_test(sim->p.n == NFRAMES * LAYER, "all particles still in the box", "n = %zu", sim->p.n);

  sf_pvd *back = NULL;
  SF_TEST_REQUIRE(sf_pvd_create(&back, NULL) == SF_OK, "%s", sf_error_message());
  int ok_pvd = sf_pvd_load(back, in_dir("run.pvd"), INFINITY) == SF_OK && sf_pvd_count(back) == NFRAMES;
  for (size_t k = 0; ok_pvd && k < NFRAMES; k++) {
    double t;
    const char *fn;
    char want[64];
    snprintf(want, sizeof want, "frames/particles_%06zu.vtu", k);
    sf_pvd_entry(back, k, &t, &fn);
    ok_pvd = t == times[k] && strcmp(fn, want) == 0 && (k == 0 || times[k] > times[k - 1]);
  }
  sf_test(ok_pvd, "run.pvd: 4 increasing times, frame names", "%s", sf_error_message());
  sf_pvd_destroy(&back);
  sf_pvd_destroy(&pvd);

  sf_test(sf_vtk_write_walls(sim, in_dir("walls.vtp")) == SF_OK, "walls.vtp written", "%s", sf_error_message());
  vtkr_file f;
  const int got = vtkr_load(in_dir("walls.vtp"), &f) == 0;
  sf_test(got && vtkr_attr_long(&f, "NumberOfPolys") == 7 && vtkr_tiling(&f) != (uint64_t)-1,
          "walls.vtp: 7 polygons, appended block consistent", "NumberOfPolys %ld", got ? vtkr_attr_long(&f, "NumberOfPolys") : -1);
  if (got) vtkr_free(&f);

  sf_sim *empty = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&empty) == SF_OK, "%s", sf_error_message());
  const sf_species one = {.name = "one", .density = 2500.0, .diameter = 0.002};
  SF_TEST_REQUIRE(sf_sim_add_species(empty, &one, NULL) == SF_OK, "%s", sf_error_message());
  sf_test(sf_vtk_write_particles(empty, in_dir("empty.vtu")) == SF_OK, "empty.vtu written", "%s", sf_error_message());
  sf_sim_destroy(&empty);
  sf_sim_destroy(&sim);
  if (!keep) cleanup();
  return sf_test_summary();
}

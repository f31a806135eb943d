/* Dump reader (src/io/dumpread.c): LAMMPS / LIGGGHTS / segflux "dump custom" text.
 *
 * A reference system of random particles is written (1) as segflux writes dumps (ITEM: TIME,
 * full precision, two frames with different atom counts in one file), (2) as a LAMMPS user
 * might: no TIME, %g values (6 digits), columns shuffled, extra columns (fx, c_foo), a
 * duplicated x column holding garbage (the first wins), an unknown ITEM: UNITS block, CRLF
 * line ends and blank lines; (3) gzip-compressed; (4) as a numbered series given out of
 * order; (5) with scaled coordinates and diameters; (6) in a triclinic box. Each must read
 * back the reference: exactly for (1), (3), (4); within 6e-6 relative for %g (a 6-digit
 * decimal is within 5e-6 of the value); and the coarse-grained fields of (1) and (2) agree
 * within 1e-3 (see there). Then every malformed input gives SF_EFORMAT (SF_EIO for files) with
 * "FILE:LINE:" in the message. */
#define _POSIX_C_SOURCE 200809L
#include <gsl/gsl_rng.h>
#include <stdint.h>
#include <unistd.h>
#include <zlib.h>

#include "segflux/cg.h"
#include "segflux/dumpread.h"
#include "sf_test.h"

#define N1 300
#define N2 257
static double X[N1], Y[N1], Z[N1], VX[N1], VY[N1], VZ[N1], RAD[N1], MASS[N1];
static int TYPE[N1];
static char dir[64];

static void reference(void) {
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 99);
  for (int i = 0; i < N1; i++) {
    TYPE[i] = 1 + (gsl_rng_uniform(rng) < 0.5);
    RAD[i] = (TYPE[i] == 1 ? 1e-3 : 2.2e-3) * (0.9 + 0.2 * gsl_rng_uniform(rng));
    X[i] = 0.2 * gsl_rng_uniform(rng);
    Y[i] = 0.012 * gsl_rng_uniform(rng);
    Z[i] = 0.05 * gsl_rng_uniform(rng);
    VX[i] = gsl_rng_uniform(rng) - 0.5;
    VY[i] = 0.1 * (gsl_rng_uniform(rng) - 0.5);
    VZ[i] = 0.3 * (gsl_rng_uniform(rng) - 0.5);
    MASS[i] = 2500.0 * 4.0 / 3.0 * 3.14159265358979323846 * RAD[i] * RAD[i] * RAD[i];
  }
  gsl_rng_free(rng);
}

static void path_of(char *p, size_t n, const char *name) { snprintf(p, n, "%s/%s", dir, name); }

/* segflux layout, frames of N1 and N2 atoms. */
static void write_full(const char *name, int gz) {
  char p[256];
  path_of(p, sizeof p, name);
  FILE *fp = gz ? NULL : fopen(p, "w");
  gzFile g = gz ? gzopen(p, "wb") : NULL;
  char buf[512];
  for (int fr = 0; fr < 2; fr++) {
    const int n = fr ? N2 : N1;
    int len = snprintf(buf, sizeof buf,
                       "ITEM: TIME\n%.17g\nITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n0 0.2\n0 "
                       "0.012\n0 0.05\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n",
                       0.05 * (fr + 1), 2000 * (fr + 1), n);
    if (gz) gzwrite(g, buf, (unsigned)len);
    else fputs(buf, fp);
    for (int i = 0; i < n; i++) {
      len = snprintf(buf, sizeof buf, "%d %d %.17g %.17g %.17g %.17g %.17g %.17g 0 0 0 %.17g %.17g\n", i + 1, TYPE[i], X[i],
                     Y[i], Z[i], VX[i], VY[i], VZ[i], RAD[i], MASS[i]);
      if (gz) gzwrite(g, buf, (unsigned)len);
      else fputs(buf, fp);
    }
  }
  if (gz) gzclose(g);
  else fclose(fp);
}

/* LAMMPS-user layout: shuffled, extra and duplicated columns, %g, no TIME, unknown block. */
static void write_g(const char *name) {
  char p[256];
  path_of(p, sizeof p, name);
  FILE *fp = fopen(p, "w");
  for (int fr = 0; fr < 2; fr++) {
    const int n = fr ? N2 : N1;
    fprintf(fp, "ITEM: TIMESTEP\r\n%d\r\nITEM: UNITS\nsi\nITEM: NUMBER OF ATOMS\n%d\n", 2000 * (fr + 1), n);
    fprintf(fp, "ITEM: BOX BOUNDS pp pp ff\n0 0.2\n0 0.012\n0 0.05\n");
    fprintf(fp, "ITEM: ATOMS vz type fx x radius id y vx z c_foo vy x mass\n");
    for (int i = 0; i < n; i++)
      fprintf(fp, "%g %d 1.5e-3 %g %g %d %g %g %g nan %g 999 %g%s\n", VZ[i], TYPE[i], X[i], RAD[i], i + 1, Y[i], VX[i],
              Z[i], VY[i], MASS[i], i % 7 == 0 ? "\r" : "");
  }
  fprintf(fp, "\n\n");
  fclose(fp);
}

static int read_all(const char *const *paths, size_t np, sf_dump_frame fr[3], int *nframes) {
  sf_dumpread *r = NULL;
  *nframes = 0;
  if (sf_dumpread_open(&r, paths, np) != SF_OK) return 0;
  for (;;) {
    int got = 0;
    if (*nframes >= 3) break;
    if (sf_dumpread_next(r, &fr[*nframes], &got) != SF_OK) {
      sf_dumpread_close(&r);
      return 0;
    }
    if (!got) break;
    (*nframes)++;
  }
  sf_dumpread_close(&r);
  return 1;
}

/* Largest relative difference (scaled by the field's magnitude) between frame f and the
 * reference. */
static double frame_diff(const sf_dump_frame *f, int n) {
  double worst = 0;
  if ((int)f->n != n) return INFINITY;
  for (int i = 0; i < n; i++) {
    if (f->type[i] != TYPE[i] || f->id[i] != i + 1) return INFINITY;
    const double d[] = {fabs(f->x[i] - X[i]) / 0.2,          fabs(f->y[i] - Y[i]) / 0.012,
                        fabs(f->z[i] - Z[i]) / 0.05,         fabs(f->vx[i] - VX[i]) / fmax(fabs(VX[i]), 1e-300),
                        fabs(f->vy[i] - VY[i]) / fmax(fabs(VY[i]), 1e-300), fabs(f->vz[i] - VZ[i]) / fmax(fabs(VZ[i]), 1e-300),
                        fabs(f->radius[i] - RAD[i]) / RAD[i], fabs(f->mass[i] - MASS[i]) / MASS[i]};
    for (size_t q = 0; q < sizeof d / sizeof *d; q++) worst = fmax(worst, d[q]);
  }
  return worst;
}

static void test_formats(void) {
  write_full("full.dump", 0);
  write_full("full.dump.gz", 1);
  write_g("g.lammpstrj");
  char p1[256], p2[256], p3[256];
  path_of(p1, sizeof p1, "full.dump");
  path_of(p2, sizeof p2, "g.lammpstrj");
  path_of(p3, sizeof p3, "full.dump.gz");
  sf_dump_frame a[3], b[3], c[3];
  for (int i = 0; i < 3; i++) sf_dump_frame_init(&a[i]), sf_dump_frame_init(&b[i]), sf_dump_frame_init(&c[i]);
  int na, nb, nc;
  const char *pa[1] = {p1}, *pb[1] = {p2}, *pc[1] = {p3};
  SF_TEST_REQUIRE(read_all(pa, 1, a, &na), "read full: %s", sf_error_message());
  SF_TEST_REQUIRE(read_all(pb, 1, b, &nb), "read %%g: %s", sf_error_message());
  SF_TEST_REQUIRE(read_all(pc, 1, c, &nc), "read gz: %s", sf_error_message());
  sf_test(na == 2 && nb == 2 && nc == 2, "two frames from each file", "%d %d %d", na, nb, nc);
  sf_test(a[0].n == N1 && a[1].n == N2, "atom count varies between frames (300, 257)", "%zu %zu", a[0].n, a[1].n);
  sf_test(frame_diff(&a[0], N1) == 0 && frame_diff(&a[1], N2) == 0, "full precision: bitwise the values written",
          "diff %.3g", fmax(frame_diff(&a[0], N1), frame_diff(&a[1], N2)));
  sf_test(a[0].time == 0.05 && a[1].time == 0.1 && a[0].step == 2000 && a[1].step == 4000, "TIME and TIMESTEP read",
          "%g %g %lld", a[0].time, a[1].time, (long long)a[1].step);
  sf_test(a[0].has_box && a[0].hi[0] == 0.2 && a[0].hi[1] == 0.012 && a[0].lo[2] == 0, "box bounds read", "box");
  sf_test(a[0].has_v && a[0].has_id && a[0].has_mass && !a[0].has_density, "column flags", "flags");
  const double dg = fmax(frame_diff(&b[0], N1), frame_diff(&b[1], N2));
  sf_test(dg <= 6e-6, "shuffled, extra and duplicated columns with %g values = full precision within 6e-6", "worst %.3g",
          dg);
  sf_test(isnan(b[0].time) && b[1].step == 4000, "no ITEM: TIME: time NAN, TIMESTEP read; ITEM: UNITS skipped", "time %g",
          b[0].time);
  sf_test(frame_diff(&c[0], N1) == 0 && frame_diff(&c[1], N2) == 0, "gzip: bitwise the same as plain text", "differs");

  /* coarse-graining both gives the same fields */
  sf_cg_params par;
  sf_cg_params_default(&par);
  par.alpha_deg = 10;
  par.surface_z0 = 0.05;
  par.bin_dx = 0.02;
  par.bin_dz = 0.01;
  sf_cg *ca = NULL, *cb = NULL;
  sf_cg_create(&ca, &par);
  sf_cg_create(&cb, &par);
  for (int k = 0; k < 2; k++) {
    sf_dump_frame *fs[2] = {&a[k], &b[k]};
    for (int q = 0; q < 2; q++) {
      uint8_t sp[N1];
      for (size_t i = 0; i < fs[q]->n; i++) sp[i] = (uint8_t)(fs[q]->type[i] - 1);
      sf_frame f;
      sf_frame_init(&f);
      f.n = fs[q]->n;
      f.x = fs[q]->x, f.y = fs[q]->y, f.z = fs[q]->z;
      f.vx = fs[q]->vx, f.vy = fs[q]->vy, f.vz = fs[q]->vz;
      f.r = fs[q]->radius;
      f.species = sp;
      for (int d = 0; d < 3; d++) f.lo[d] = fs[q]->lo[d], f.hi[d] = fs[q]->hi[d];
      SF_TEST_REQUIRE(sf_cg_add_frame(q ? cb : ca, &f) == SF_OK, "cg: %s", sf_error_message());
    }
  }
  sf_cg_grid g;
  sf_cg_grid_get(ca, &g);
  double worst = 0;
  int nb_used = 0;
  for (int k = 0; k < g.nx; k++)
    for (int m = 0; m < g.nz; m++) {
      sf_cg_bin x, y;
      sf_cg_bin_get(ca, k, m, &x);
      sf_cg_bin_get(cb, k, m, &y);
      if (x.samples != y.samples) worst = INFINITY;
      if (!x.samples) continue;
      nb_used++;
      worst = fmax(worst, fmax(fabs(x.c[0] - y.c[0]), fabs(x.umix - y.umix)));
      worst = fmax(worst, fabs(x.phi - y.phi));
    }
  /* 6 digits move a particle by <= 5e-7 m, which changes a cut particle's partial volume by
   * <= pi r^2 5e-7 m ~ 2e-4 of its volume; with ~5 particles per bin the fields move by a few
   * 1e-4 */
  sf_test(nb_used > 10 && worst <= 1e-3, "coarse-grained fields of the %g dump = full precision within 1e-3",
          "worst %.3g over %d bins", worst, nb_used);
  sf_cg_destroy(&ca);
  sf_cg_destroy(&cb);
  for (int i = 0; i < 3; i++) sf_dump_frame_free(&a[i]), sf_dump_frame_free(&b[i]), sf_dump_frame_free(&c[i]);
}

static void test_series_scaled(void) {
  /* numbered series, one frame per file, given out of order */
  const int steps[3] = {1000, 200, 30};
  char names[3][256];
  for (int s = 0; s < 3; s++) {
    char nm[64];
    snprintf(nm, sizeof nm, "dump.%d.lammpstrj", steps[s]);
    path_of(names[s], sizeof names[s], nm);
    FILE *fp = fopen(names[s], "w");
    fprintf(fp, "ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n0 2\n0 4\n", steps[s]);
    /* scaled coordinates and diameters */
    fprintf(fp, "ITEM: ATOMS id type xs ys zs vx vy vz diameter\n1 1 0.5 0.25 0.125 0 0 0 0.002\n2 2 0 1 0.5 1 2 3 4e-3\n");
    fclose(fp);
  }
  char *paths[3] = {names[0], names[1], names[2]};
  sf_dumpread_sort_paths(paths, 3);
  sf_test(strstr(paths[0], "dump.30.") && strstr(paths[1], "dump.200.") && strstr(paths[2], "dump.1000."),
          "natural order of a numbered series (30, 200, 1000)", "%s %s %s", paths[0], paths[1], paths[2]);
  sf_dump_frame fr[3];
  for (int i = 0; i < 3; i++) sf_dump_frame_init(&fr[i]);
  int n;
  SF_TEST_REQUIRE(read_all((const char *const *)paths, 3, fr, &n), "series: %s", sf_error_message());
  sf_test(n == 3 && fr[0].step == 30 && fr[1].step == 200 && fr[2].step == 1000, "series: three frames in order",
          "n %d", n);
  sf_test(fr[0].x[0] == 0.0 && fr[0].y[0] == 0.5 && fr[0].z[0] == 0.5 && fr[0].x[1] == -1.0 && fr[0].y[1] == 2.0 &&
              fr[0].z[1] == 2.0,
          "scaled coordinates xs ys zs unscaled by the box", "x %g y %g z %g", fr[0].x[0], fr[0].y[0], fr[0].z[0]);
  sf_test(fr[0].radius[0] == 0.001 && fr[0].radius[1] == 0.002, "diameter column halved", "%g", fr[0].radius[0]);
  sf_test(!fr[0].has_id == 0 && !fr[0].has_mass && isnan(fr[0].mass[0]), "no mass column: NAN", "mass");
  for (int i = 0; i < 3; i++) sf_dump_frame_free(&fr[i]);

  /* triclinic box, scaled: x = xlo + xs lx + ys xy + zs xz */
  const char *tri = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n"
                    "-0.5 2.5 0.5\n0 2 -0.5\n0 3 0.25\nITEM: ATOMS id type xs ys zs vx vy vz radius\n"
                    "1 1 0.5 0.5 0.5 0 0 0 0.1\n";
  sf_dumpread *r = NULL;
  sf_dump_frame f;
  sf_dump_frame_init(&f);
  int got = 0;
  SF_TEST_REQUIRE(sf_dumpread_open_mem(&r, tri, strlen(tri), "tri") == SF_OK && sf_dumpread_next(r, &f, &got) == SF_OK,
                  "triclinic: %s", sf_error_message());
  /* xy 0.5, xz -0.5: xlo = -0.5 - min(0, .5, -.5, 0) = 0, xhi = 2.5 - max(0, .5, -.5, 0) = 2;
   * yz 0.25: ylo = 0, yhi = 2 - 0.25 = 1.75; x = 0 + 0.5*2 + 0.5*0.5 + 0.5*(-0.5) = 1;
   * y = 0 + 0.5*1.75 + 0.5*0.25 = 1; z = 1.5 */
  sf_test(got && f.triclinic && fabs(f.x[0] - 1.0) < 1e-15 && fabs(f.y[0] - 1.0) < 1e-15 && fabs(f.z[0] - 1.5) < 1e-15,
          "triclinic box: scaled coordinates with tilts", "x %g y %g z %g", f.x[0], f.y[0], f.z[0]);
  sf_dumpread_close(&r);
  sf_dump_frame_free(&f);
}

/* Read text from memory to the end; returns the status of the first failure. */
static sf_status read_text(const char *text, size_t len, const char *name) {
  sf_dumpread *r = NULL;
  sf_dump_frame f;
  sf_dump_frame_init(&f);
  sf_error_clear();
  sf_status st = sf_dumpread_open_mem(&r, text, len, name);
  for (int got = 1; st == SF_OK && got;) st = sf_dumpread_next(r, &f, &got);
  sf_dumpread_close(&r);
  sf_dump_frame_free(&f);
  return st;
}

static void bad(const char *text, const char *want, const char *name) {
  const sf_status st = read_text(text, strlen(text), "bad.dump");
  char label[160];
  snprintf(label, sizeof label, "%s: SF_EFORMAT", name);
  sf_test(st == SF_EFORMAT, label, "status %d (%s)", (int)st, sf_error_message());
  snprintf(label, sizeof label, "%s: message", name);
  sf_test_str(sf_error_message(), want, label);
}

static void test_errors(void) {
  const char *head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
                     "ITEM: ATOMS id type x y z vx vy vz radius\n";
  char buf[4096];
  snprintf(buf, sizeof buf, "%s1 1 0.1 0.1 0.1 0 0 0 0.01\n2 1 0.2 0.2 0.2 0 0 0 0.01\n", head);
  bad(buf, "bad.dump:11: file ends after 2 of 3 atoms (truncated)", "truncated atoms");
  snprintf(buf, sizeof buf, "%s1 1 0.1 0.1 0.1 0 0 0 0.01\n2 1 1.2.3 0.2 0.2 0 0 0 0.01\n3 1 0 0 0 0 0 0 1\n", head);
  bad(buf, "bad.dump:11: column 3 (x): '1.2.3' is not a finite number", "garbled number");
  snprintf(buf, sizeof buf, "%s1 1 0.1 0.1 0.1 0 0 0 0.01\n2 1 0.2 0.2 0.2 0 0 0\n3 1 0 0 0 0 0 0 1\n", head);
  bad(buf, "bad.dump:11: expected 9 values (the columns of ITEM: ATOMS), found 8", "missing value");
  snprintf(buf, sizeof buf, "%s1 1 0.1 0.1 0.1 0 0 0 0.01 7\n", head);
  bad(buf, "bad.dump:10: expected 9 values (the columns of ITEM: ATOMS), found more than 9", "extra value");
  snprintf(buf, sizeof buf, "%s1 1 0.1 0.1 0.1 0 0 0 0.01\nITEM: TIMESTEP\n", head);
  bad(buf, "bad.dump:11: 'ITEM:' after 1 of 3 atoms (truncated frame)", "next frame too early");
  snprintf(buf, sizeof buf, "%s1 x 0.1 0.1 0.1 0 0 0 0.01\n", head);
  bad(buf, "bad.dump:10: column 2 (type): 'x' is not an integer", "non-integer type");
  snprintf(buf, sizeof buf, "%s1 1 nan 0.1 0.1 0 0 0 0.01\n", head);
  bad(buf, "is not a finite number", "NaN value");
  bad("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n-5\n", "bad.dump:4: NUMBER OF ATOMS: expected one integer >= 0, found '-5'",
      "negative atom count");
  bad("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\nmany\n", "bad.dump:4: NUMBER OF ATOMS", "garbled atom count");
  bad("ITEM: TIMESTEP\nzero\n", "bad.dump:2: TIMESTEP: expected one integer, found 'zero'", "garbled timestep");
  bad("ITEM: TIMESTEP\n", "bad.dump:1: file ends after 'ITEM: TIMESTEP' (truncated)", "file ends after an ITEM");
  bad("ITEM: TIMESTEP\n0\nITEM: ATOMS id type x y z radius\n", "bad.dump:3: ITEM: ATOMS without a preceding ITEM: NUMBER OF ATOMS",
      "ATOMS before NUMBER OF ATOMS");
  bad("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\n", "bad.dump:4: file ends before ITEM: ATOMS of the frame that began on line 1",
      "frame without atoms");
  bad("ITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id type x y z vx vy vz\n1 1 0 0 0 0 0 0\n",
      "bad.dump:3: ITEM: ATOMS has no column radius (or diameter)", "missing radius column");
  bad("ITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id type xs y z radius\n1 1 0 0 0 1\n",
      "bad.dump:3: scaled coordinates need ITEM: BOX BOUNDS", "scaled without box");
  bad("ITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 x\n", "bad.dump:5: box bounds: 'x' is not a finite number",
      "garbled box");
  bad("ITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1 2\n", "bad.dump:5: box bounds: expected 2 numbers, found 3",
      "box line with 3 numbers");
  bad("hello world\n", "bad.dump:1: expected 'ITEM:', found 'hello world'", "not a dump file");
  bad("ITEM: NUMBER OF ATOMS\n1000000000000\nITEM: ATOMS id type x y z radius\n1 1 0 0 0 1\n",
      "bad.dump:4: file ends after 1 of 1000000000000 atoms (truncated)", "huge declared count, one atom");
  {
    const char nul[] = "ITEM: TIMESTEP\n0\0\nITEM:";
    const sf_status st = read_text(nul, sizeof nul - 1, "bad.dump");
    sf_test(st == SF_EFORMAT, "NUL byte: SF_EFORMAT", "status %d", (int)st);
    sf_test_str(sf_error_message(), "bad.dump:2: NUL byte", "NUL byte: message");
  }
  /* a line of 2 MB */
  {
    const size_t n = 2u << 20;
    char *big = malloc(n + 1);
    memset(big, 'a', n);
    big[n] = 0;
    const sf_status st = read_text(big, n, "bad.dump");
    sf_test(st == SF_EFORMAT, "2 MB line: SF_EFORMAT", "status %d", (int)st);
    sf_test_str(sf_error_message(), "bad.dump:1: line longer than", "2 MB line: message");
    free(big);
  }
  /* files: missing, and a truncated gzip stream */
  {
    char p[256], q[256];
    path_of(p, sizeof p, "missing.dump");
    const char *ps[1] = {p};
    sf_dumpread *r = NULL;
    sf_error_clear();
    sf_test(sf_dumpread_open(&r, ps, 1) == SF_EIO && r == NULL, "missing file: SF_EIO", "status");
    sf_test_str(sf_error_message(), "cannot open dump file", "missing file: message");
    path_of(p, sizeof p, "full.dump.gz");
    path_of(q, sizeof q, "cut.dump.gz");
    FILE *in = fopen(p, "rb"), *out = fopen(q, "wb");
    char block[4096];
    size_t got = fread(block, 1, sizeof block, in);
    fwrite(block, 1, got / 2, out);
    fclose(in);
    fclose(out);
    ps[0] = q;
    sf_dump_frame f;
    sf_dump_frame_init(&f);
    sf_error_clear();
    sf_status st = sf_dumpread_open(&r, ps, 1);
    for (int g = 1; st == SF_OK && g;) st = sf_dumpread_next(r, &f, &g);
    sf_test(st == SF_EIO || st == SF_EFORMAT, "truncated gzip: an error, not a crash", "status %d", (int)st);
    sf_test_str(sf_error_message(), "cut.dump.gz:", "truncated gzip: message names the file");
    sf_dumpread_close(&r);
    sf_dump_frame_free(&f);
    unlink(q);
  }
  /* a series whose second file is missing */
  {
    char p[256], q[256];
    path_of(p, sizeof p, "full.dump");
    path_of(q, sizeof q, "gone.dump");
    const char *ps[2] = {p, q};
    sf_dumpread *r = NULL;
    sf_dump_frame f;
    sf_dump_frame_init(&f);
    sf_error_clear();
    sf_status st = sf_dumpread_open(&r, ps, 2);
    int frames = 0;
    for (int g = 1; st == SF_OK && g;) {
      st = sf_dumpread_next(r, &f, &g);
      frames += st == SF_OK && g;
    }
    sf_test(st == SF_EIO && frames == 2, "series with a missing file: frames of the first, then SF_EIO",
            "status %d frames %d", (int)st, frames);
    sf_test_str(sf_error_message(), "gone.dump", "missing file of a series: message");
    sf_dumpread_close(&r);
    sf_dump_frame_free(&f);
  }
  /* empty input and an empty frame are fine */
  sf_test(read_text("", 0, "empty") == SF_OK, "empty input: no frames, no error", "%s", sf_error_message());
  sf_test(read_text("ITEM: NUMBER OF ATOMS\n0\nITEM: ATOMS id type x y z radius\n", 56, "zero") == SF_OK,
          "a frame of zero atoms reads", "%s", sf_error_message());
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/sf_dumpread_XXXXXX");
  SF_TEST_REQUIRE(mkdtemp(dir) != NULL, "mkdtemp");
  reference();
  test_formats();
  test_series_scaled();
  test_errors();
  const char *files[] = {"full.dump", "full.dump.gz", "g.lammpstrj", "dump.30.lammpstrj", "dump.200.lammpstrj",
                         "dump.1000.lammpstrj"};
  for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
    char p[256];
    path_of(p, sizeof p, files[i]);
    unlink(p);
  }
  rmdir(dir);
  return sf_test_summary();
}

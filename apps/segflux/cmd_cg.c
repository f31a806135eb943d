/* `segflux cg DUMP... --out DIR`: coarse-graining of LAMMPS / LIGGGHTS / segflux dump files
 * (docs/cg.md). Reads the frames one at a time (include/segflux/dumpread.h), maps atom types
 * (or radii) to the two species, bins every frame in surface-following bins with exact
 * partial volumes (include/segflux/cg.h) and writes DIR/cg.csv and DIR/cg.vtk. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "commands.h"
#include "segflux/cg.h"
#include "segflux/dumpread.h"

#define CG_MAX_TYPES 64

static void usage(FILE *out) {
  fprintf(out,
          "usage: segflux cg DUMP... --out DIR [options]\n\n"
          "Coarse-grains LAMMPS/LIGGGHTS 'dump custom' files (plain or gzip; one or many frames each;\n"
          "columns id type x|xu|xs y.. z.. vx vy vz radius|diameter [mass] [density] matched by name) in\n"
          "bins that follow the free surface of a bounded heap, with exact partial volumes, and writes\n"
          "DIR/cg.csv (one row per bin) and DIR/cg.vtk (ParaView). See docs/cg.md.\n\n"
          "  DUMP...               dump files, read in natural order (dump.200 before dump.1000); a quoted\n"
          "                        pattern such as 'dump.*.gz' is expanded here\n"
          "  --out DIR             output directory (created)\n"
          "species (default: type 1 is species 1, type 2 species 2, other types are left out):\n"
          "  --small T --large T   types of the small (species 1) and large (species 2) particles; T is a\n"
          "                        type or a comma-separated list (size mode)\n"
          "  --heavy T --light T   the same for a density mixture (density mode)\n"
          "  --radius-threshold R  radius < R is species 1 (small), the rest species 2, whatever the type\n"
          "  --mode size|density   how the species differ (default: from the options above, else measured)\n"
          "  --d-s D, --d1 D, --d2 D, --rho1 RHO, --rho2 RHO\n"
          "                        metadata: smaller diameter, species diameters and densities (default:\n"
          "                        measured from radius and mass or density columns)\n"
          "  --q Q, --c-inlet C    metadata: 2D flow rate (m2/s) and inlet concentration\n"
          "bins:\n"
          "  --bin-dx DX, --bin-dz DZ  bin size along and normal to the surface (default 3 d_l, 1.25 d_l)\n"
          "  --grid-x A B          bin range along the surface, m (default: the first frame's particles)\n"
          "  --grid-z A B          bin range normal to the surface, m, A < 0 <= B (default -30 d_l, 2.5 d_l)\n"
          "  --y-range A B         spanwise range, m (default: the box)\n"
          "surface:\n"
          "  --x-range A B         lab x range of the fit of the angle alpha (default 15 %% to 90 %% of the box)\n"
          "  --alpha DEG           fixed angle: only the surface height is fitted per frame\n"
          "  --surface-z0 Z        fixed surface height above x = 0 as well (needs --alpha)\n"
          "  --surface-bin DX      bin width of the surface profile (default 2 d_l)\n"
          "frames:\n"
          "  --t-min T             leave out frames before time T, s\n"
          "  --dt DT               time step for dumps without ITEM: TIME (time = TIMESTEP x DT)\n"
          "  --every N             use every N-th frame\n"
          "  --threads N           OpenMP threads\n"
          "  --quiet               print errors only\n");
}

static int fail_usage(const char *fmt, const char *a) {
  fprintf(stderr, "segflux cg: error: ");
  fprintf(stderr, fmt, a);
  fprintf(stderr, " (try 'segflux cg --help')\n");
  return 2;
}

static int parse_num(const char *s, double *v) {
  char *e;
  errno = 0;
  *v = strtod(s, &e);
  return e != s && *e == 0 && errno == 0 && isfinite(*v);
}

static int parse_types(const char *s, int *types, int *n) {
  *n = 0;
  const char *p = s;
  while (*p) {
    char *e;
    errno = 0;
    const long t = strtol(p, &e, 10);
    if (e == p || errno || t < -1000000000L || t > 1000000000L || *n >= CG_MAX_TYPES) return 0;
    types[(*n)++] = (int)t;
    if (*e == ',') p = e + 1;
    else if (*e == 0) p = e;
    else return 0;
  }
  return *n > 0;
}

static int in_list(int t, const int *list, int n) {
  for (int i = 0; i < n; i++)
    if (list[i] == t) return 1;
  return 0;
}

/* Add the files named by arg: the file itself, or the matches of a pattern. */
static int add_paths(const char *arg, char ***paths, size_t *n, size_t *cap) {
  struct stat sb;
  glob_t g;
  memset(&g, 0, sizeof g);
  const char *const *list = &arg;
  size_t cnt = 1;
  int globbed = 0;
  if (strpbrk(arg, "*?[") && stat(arg, &sb) != 0) {
    if (glob(arg, 0, NULL, &g) != 0 || g.gl_pathc == 0) {
      globfree(&g);
      fprintf(stderr, "segflux cg: error: no file matches '%s'\n", arg);
      return 0;
    }
    list = (const char *const *)g.gl_pathv;
    cnt = g.gl_pathc;
    globbed = 1;
  }
  for (size_t i = 0; i < cnt; i++) {
    if (*n == *cap) {
      const size_t nc = *cap ? *cap * 2 : 16;
      char **p = realloc(*paths, nc * sizeof *p);
      if (!p) break;
      *paths = p;
      *cap = nc;
    }
    (*paths)[*n] = malloc(strlen(list[i]) + 1);
    if (!(*paths)[*n]) break;
    strcpy((*paths)[*n], list[i]);
    (*n)++;
  }
  if (globbed) globfree(&g);
  return 1;
}

int sf_cmd_cg(int argc, char **argv) {
  sf_cg_params par;
  sf_cg_params_default(&par);
  const char *out = NULL;
  char **paths = NULL;
  size_t npaths = 0, pcap = 0;
  int t1[CG_MAX_TYPES], t2[CG_MAX_TYPES], n1 = 0, n2 = 0, quiet = 0, threads = 0;
  int size_opts = 0, dens_opts = 0;
  long every = 1;
  double rthr = NAN, dt = NAN;
  int rc = 2;
  for (int i = 1; i < argc; i++) {
    const char *o = argv[i];
    const int has1 = i + 1 < argc, has2 = i + 2 < argc;
    double v, w;
    if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
      usage(stdout);
      rc = 0;
      goto done;
    } else if (!strcmp(o, "--out") && has1) {
      out = argv[++i];
    } else if ((!strcmp(o, "--small") || !strcmp(o, "--large") || !strcmp(o, "--heavy") || !strcmp(o, "--light")) && has1) {
      const int first = !strcmp(o, "--small") || !strcmp(o, "--heavy");
      if (!strcmp(o, "--small") || !strcmp(o, "--large")) size_opts = 1;
      else dens_opts = 1;
      if (!parse_types(argv[++i], first ? t1 : t2, first ? &n1 : &n2)) {
        rc = fail_usage("expected a type or a comma-separated list of types, got '%s'", argv[i]);
        goto done;
      }
    } else if (!strcmp(o, "--radius-threshold") && has1) {
      if (!parse_num(argv[++i], &rthr) || !(rthr > 0)) {
        rc = fail_usage("--radius-threshold expects a positive radius in m, got '%s'", argv[i]);
        goto done;
      }
      size_opts = 1;
    } else if (!strcmp(o, "--mode") && has1) {
      const char *m = argv[++i];
      if (!strcmp(m, "size")) par.mode = SF_CG_MODE_SIZE;
      else if (!strcmp(m, "density")) par.mode = SF_CG_MODE_DENSITY;
      else {
        rc = fail_usage("--mode expects size or density, got '%s'", m);
        goto done;
      }
    } else if ((!strcmp(o, "--d-s") || !strcmp(o, "--d1") || !strcmp(o, "--d2") || !strcmp(o, "--rho1") ||
                !strcmp(o, "--rho2") || !strcmp(o, "--q") || !strcmp(o, "--c-inlet") || !strcmp(o, "--bin-dx") ||
                !strcmp(o, "--bin-dz") || !strcmp(o, "--alpha") || !strcmp(o, "--surface-z0") ||
                !strcmp(o, "--surface-bin") || !strcmp(o, "--t-min") || !strcmp(o, "--dt")) &&
               has1) {
      if (!parse_num(argv[++i], &v)) {
        fprintf(stderr, "segflux cg: error: %s expects a number, got '%s'\n", o, argv[i]);
        goto done;
      }
      if (!strcmp(o, "--d-s")) par.d_s = v;
      else if (!strcmp(o, "--d1")) par.d1 = v;
      else if (!strcmp(o, "--d2")) par.d2 = v;
      else if (!strcmp(o, "--rho1")) par.rho1 = v;
      else if (!strcmp(o, "--rho2")) par.rho2 = v;
      else if (!strcmp(o, "--q")) par.q = v;
      else if (!strcmp(o, "--c-inlet")) par.c_inlet = v;
      else if (!strcmp(o, "--bin-dx")) par.bin_dx = v;
      else if (!strcmp(o, "--bin-dz")) par.bin_dz = v;
      else if (!strcmp(o, "--alpha")) par.alpha_deg = v;
      else if (!strcmp(o, "--surface-z0")) par.surface_z0 = v;
      else if (!strcmp(o, "--surface-bin")) par.surf_dx = v;
      else if (!strcmp(o, "--t-min")) par.t_min = v;
      else if (!strcmp(o, "--dt")) {
        if (!(v > 0)) {
          fprintf(stderr, "segflux cg: error: --dt expects a positive time step, got '%s'\n", argv[i]);
          goto done;
        }
        dt = v;
      }
    } else if ((!strcmp(o, "--grid-x") || !strcmp(o, "--grid-z") || !strcmp(o, "--y-range") ||
                !strcmp(o, "--x-range")) &&
               has2) {
      if (!parse_num(argv[i + 1], &v) || !parse_num(argv[i + 2], &w)) {
        fprintf(stderr, "segflux cg: error: %s expects two numbers, got '%s %s'\n", o, argv[i + 1], argv[i + 2]);
        goto done;
      }
      i += 2;
      if (!strcmp(o, "--grid-x")) par.xi_lo = v, par.xi_hi = w;
      else if (!strcmp(o, "--grid-z")) par.zeta_lo = v, par.zeta_hi = w;
      else if (!strcmp(o, "--y-range")) par.y_lo = v, par.y_hi = w;
      else par.fit_x0 = v, par.fit_x1 = w;
    } else if (!strcmp(o, "--every") && has1) {
      char *e;
      every = strtol(argv[++i], &e, 10);
      if (*e || every < 1) {
        rc = fail_usage("--every expects a positive integer, got '%s'", argv[i]);
        goto done;
      }
    } else if (!strcmp(o, "--threads") && has1) {
      char *e;
      threads = (int)strtol(argv[++i], &e, 10);
      if (*e || threads < 1 || threads > 4096) {
        rc = fail_usage("--threads expects a positive integer, got '%s'", argv[i]);
        goto done;
      }
    } else if (!strcmp(o, "--quiet")) {
      quiet = 1;
    } else if (o[0] == '-' && o[1]) {
      rc = fail_usage("unknown option or missing value: '%s'", o);
      goto done;
    } else if (!add_paths(o, &paths, &npaths, &pcap)) {
      goto done;
    }
  }
  if (!npaths || !out) {
    fprintf(stderr, "segflux cg: error: %s\n", !npaths ? "no dump files given" : "--out DIR is required");
    usage(stderr);
    goto done;
  }
  if (size_opts && dens_opts) {
    fprintf(stderr, "segflux cg: error: give --small/--large (or --radius-threshold) or --heavy/--light, not both\n");
    goto done;
  }
  if (isfinite(rthr) && (n1 || n2)) {
    fprintf(stderr, "segflux cg: error: give species by type (--small/--large) or by --radius-threshold, not both\n");
    goto done;
  }
  if ((n1 > 0) != (n2 > 0)) {
    fprintf(stderr, "segflux cg: error: name the types of both species (%s)\n",
            dens_opts ? "--heavy and --light" : "--small and --large");
    goto done;
  }
  for (int i = 0; i < n1; i++)
    if (in_list(t1[i], t2, n2)) {
      fprintf(stderr, "segflux cg: error: type %d is given for both species\n", t1[i]);
      goto done;
    }
  if (par.mode == SF_CG_MODE_AUTO) par.mode = dens_opts ? SF_CG_MODE_DENSITY : size_opts ? SF_CG_MODE_SIZE : par.mode;
  if ((par.mode == SF_CG_MODE_DENSITY && size_opts) || (par.mode == SF_CG_MODE_SIZE && dens_opts)) {
    fprintf(stderr, "segflux cg: error: --mode contradicts the species options\n");
    goto done;
  }
  if (!n1 && !isfinite(rthr)) {
    t1[0] = 1;
    t2[0] = 2;
    n1 = n2 = 1;
  }
  if (quiet) sf_log_set_level(SF_LOG_WARN);
  if (threads) sf_threads_set(threads);
  sf_dumpread_sort_paths(paths, npaths);

  rc = 1;
  sf_cg *cg = NULL;
  sf_dumpread *rd = NULL;
  sf_dump_frame df;
  sf_dump_frame_init(&df);
  uint8_t *species = NULL;
  size_t scap = 0;
  long nread = 0, nempty = 0;
  char path[8192];
  const double t0 = sf_time_now();
  if (sf_cg_create(&cg, &par) != SF_OK || sf_dumpread_open(&rd, (const char *const *)paths, npaths) != SF_OK) goto fail;
  for (;;) {
    int got = 0;
    if (sf_dumpread_next(rd, &df, &got) != SF_OK) goto fail;
    if (!got) break;
    if ((nread++) % every != 0) continue;
    if (!df.has_v) {
      SF_ERROR(SF_EFORMAT, "%s:%ld: the frame has no vx vy vz columns (needed for velocities)", df.file, df.line);
      goto fail;
    }
    if (df.n == 0) {
      nempty++;
      continue;
    }
    if (df.n > scap) {
      free(species);
      species = malloc(df.n);
      scap = species ? df.n : 0;
      if (!species) {
        SF_ERROR(SF_ENOMEM, "out of memory");
        goto fail;
      }
    }
    for (size_t i = 0; i < df.n; i++) {
      if (isfinite(rthr)) species[i] = df.radius[i] < rthr ? 0 : 1;
      else species[i] = in_list(df.type[i], t1, n1) ? 0 : in_list(df.type[i], t2, n2) ? 1 : 255;
    }
    sf_frame f;
    sf_frame_init(&f);
    f.n = df.n;
    f.time = isfinite(df.time) ? df.time : (isfinite(dt) && df.step >= 0) ? (double)df.step * dt : NAN;
    f.step = df.step;
    f.x = df.x;
    f.y = df.y;
    f.z = df.z;
    f.vx = df.vx;
    f.vy = df.vy;
    f.vz = df.vz;
    f.r = df.radius;
    f.species = species;
    f.id = df.has_id ? df.id : NULL;
    f.mass = df.has_mass ? df.mass : NULL;
    f.density = df.has_density ? df.density : NULL;
    if (df.has_box)
      for (int d = 0; d < 3; d++) f.lo[d] = df.lo[d], f.hi[d] = df.hi[d];
    if (isfinite(par.t_min) && !isfinite(f.time)) {
      SF_ERROR(SF_EINVAL, "%s:%ld: --t-min needs frame times: the dump has no ITEM: TIME; give --dt", df.file, df.line);
      goto fail;
    }
    const sf_status st = sf_cg_add_frame(cg, &f);
    if (st != SF_OK) {
      char msg[2200];
      snprintf(msg, sizeof msg, "%s", sf_error_message());
      sf_error_clear();
      SF_ERROR(st, "%s:%ld (frame at step %lld): %s", df.file, df.line, (long long)df.step, msg);
      goto fail;
    }
    sf_cg_info fi;
    sf_cg_info_get(cg, &fi);
    if (fi.phi_frame_max > 1.0 + 1e-6) { /* beyond round-off: radii too large for the positions */
      SF_ERROR(SF_EFORMAT,
               "%s:%ld (frame at step %lld): a bin holds a solid fraction of %.4g > 1 (radii or positions are wrong, "
               "or particles overlap heavily)",
               df.file, df.line, (long long)df.step, fi.phi_frame_max);
      goto fail;
    }
  }
  sf_cg_info info;
  sf_cg_info_get(cg, &info);
  if (info.frames == 0) {
    SF_ERROR(SF_EINVAL, "no frame to average (%ld read, %ld before --t-min, %ld without atoms)", nread, info.skipped,
             nempty);
    goto fail;
  }
  if (sf_mkdir_p(out) != SF_OK) goto fail;
  snprintf(path, sizeof path, "%s/cg.csv", out);
  if (sf_cg_write_csv(cg, path) != SF_OK) goto fail;
  snprintf(path, sizeof path, "%s/cg.vtk", out);
  if (sf_cg_write_vtk(cg, path) != SF_OK) goto fail;
  if (!quiet) {
    sf_cg_grid g;
    (void)sf_cg_grid_get(cg, &g);
    printf("segflux cg: %ld frames averaged (%ld read, %ld before t_min) from %zu file%s in %.2f s\n", info.frames, nread,
           info.skipped, npaths, npaths == 1 ? "" : "s", sf_time_now() - t0);
    printf("  %s mode: d1 = %.4g m, d2 = %.4g m, rho1 = %.4g, rho2 = %.4g kg/m3 (R = %.4g, R_D = %.4g)\n",
           info.mode == SF_CG_MODE_DENSITY ? "density" : "size", info.d[0], info.d[1], info.rho[0], info.rho[1], info.R,
           info.R_D);
    printf("  surface angle alpha = %.3f deg (sd %.3f over frames), height above x = 0: %.5g m\n", info.alpha_deg,
           info.alpha_sd_deg, info.z0_mean);
    printf("  %d x %d bins of %.4g x %.4g m (along x from %.4g m, normal from %.4g m), span %.4g .. %.4g m\n", g.nx,
           g.nz, g.dx, g.dz, g.xi0, g.zeta0, g.y0, g.y1);
    if (nempty) printf("  %ld frame%s without atoms left out\n", nempty, nempty == 1 ? "" : "s");
    if (info.ignored) printf("  %ld particle-frames of other types left out\n", info.ignored);
    printf("  wrote %s/cg.csv and %s/cg.vtk\n", out, out);
  }
  rc = 0;
  goto cleanup;
fail:
  rc = sf_app_fail();
cleanup:
  sf_dumpread_close(&rd);
  sf_dump_frame_free(&df);
  sf_cg_destroy(&cg);
  free(species);
done:
  for (size_t i = 0; i < npaths; i++) free(paths[i]);
  free(paths);
  return rc;
}

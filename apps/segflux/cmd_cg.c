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
#include "options.h"
#include "segflux/cg.h"
#include "segflux/dumpread.h"

#define CG_MAX_TYPES 64

typedef struct cg_types {
  int t[CG_MAX_TYPES];
  int n;
} cg_types;

/* "T" or "T1,T2,...": atom types (an option-table converter). */
static int parse_types(const char *s, void *target) {
  cg_types *tl = target;
  int *types = tl->t, *n = &tl->n;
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
      sf_app_error(2, "no file matches '%s'", arg);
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

/* The options of `segflux cg`, their usage and the checks between them; SF_OPT_CONTINUE, or
 * the exit status. Longer than the house limit only through its option table (one entry per
 * option, 34 of them: data, not logic). */
typedef struct cg_args {
  const char *out;
  cg_types small, large;
  int size_opts, dens_opts, quiet, threads, mode;
  long long every;
  long long block_frames; /* --block-frames M: also cg_blocks.csv (0: none) */
  double rthr, dt, gx[2], gz[2], yr[2], xr[2];
  int has_gx, has_gz, has_yr, has_xr;
} cg_args;

#define CG_TYPES "a type or a comma-separated list of types"

/* The options of `segflux cg` up to its bins: output, species, metadata: appended to o; returns how many. */
static int cg_opts_species(sf_opt *o, sf_cg_params *par, cg_args *ca) {
  const sf_opt t[] = {
      {.name = "--out", .kind = SF_OPT_STR, .target = &ca->out, .arg = "DIR", .help = "output directory (created)"},
      {.name = "species (default: type 1 is species 1, type 2 species 2, other types are left out):",
       .kind = SF_OPT_HEADING},
      {.name = "--small",
       .kind = SF_OPT_FUNC,
       .target = &ca->small,
       .fn = parse_types,
       .expects = CG_TYPES,
       .seen = &ca->size_opts,
       .label = "--small T --large T",
       .help = "types of the small (species 1) and large (species 2) particles; T is a\ntype or a comma-separated list "
               "(size mode)"},
      {.name = "--large",
       .kind = SF_OPT_FUNC,
       .target = &ca->large,
       .arg = "T",
       .fn = parse_types,
       .expects = CG_TYPES,
       .seen = &ca->size_opts},
      {.name = "--heavy",
       .kind = SF_OPT_FUNC,
       .target = &ca->small,
       .fn = parse_types,
       .expects = CG_TYPES,
       .seen = &ca->dens_opts,
       .label = "--heavy T --light T",
       .help = "the same for a density mixture (density mode)"},
      {.name = "--light",
       .kind = SF_OPT_FUNC,
       .target = &ca->large,
       .arg = "T",
       .fn = parse_types,
       .expects = CG_TYPES,
       .seen = &ca->dens_opts},
      {.name = "--radius-threshold",
       .kind = SF_OPT_NUM,
       .target = &ca->rthr,
       .arg = "R",
       .lo = 0,
       .hi = INFINITY,
       .open = SF_OPT_OPEN_LO,
       .expects = "a positive radius in m",
       .seen = &ca->size_opts,
       .help = "radius < R is species 1 (small), the rest species 2, whatever the type"},
      {.name = "--mode",
       .kind = SF_OPT_CHOICE,
       .target = &ca->mode,
       .arg = "size|density",
       .choices = "size|density",
       .help = "how the species differ (default: from the options above, else measured)"},
      {.name = "--d-s",
       .kind = SF_OPT_NUM,
       .target = &par->d_s,
       .label = "--d-s D, --d1 D, --d2 D, --rho1 RHO, --rho2 RHO",
       .help = "metadata: smaller diameter, species diameters and densities (default:\nmeasured from radius and mass "
               "or density columns)"},
      {.name = "--d1", .kind = SF_OPT_NUM, .target = &par->d1, .arg = "D"},
      {.name = "--d2", .kind = SF_OPT_NUM, .target = &par->d2, .arg = "D"},
      {.name = "--rho1", .kind = SF_OPT_NUM, .target = &par->rho1, .arg = "RHO"},
      {.name = "--rho2", .kind = SF_OPT_NUM, .target = &par->rho2, .arg = "RHO"},
      {.name = "--q",
       .kind = SF_OPT_NUM,
       .target = &par->q,
       .label = "--q Q, --c-inlet C",
       .help = "metadata: 2D flow rate (m2/s) and inlet concentration"},
      {.name = "--c-inlet", .kind = SF_OPT_NUM, .target = &par->c_inlet, .arg = "C"},
  };
  memcpy(o, t, sizeof t);
  return (int)(sizeof t / sizeof t[0]);
}

/* Its bins and surface options: appended to o; returns how many. */
static int cg_opts_bins(sf_opt *o, sf_cg_params *par, cg_args *ca) {
  const sf_opt t[] = {
      {.name = "bins:", .kind = SF_OPT_HEADING},
      {.name = "--bin-dx",
       .kind = SF_OPT_NUM,
       .target = &par->bin_dx,
       .label = "--bin-dx DX, --bin-dz DZ",
       .help = "bin size along and normal to the surface (default 3 d_l, 1.25 d_l)"},
      {.name = "--bin-dz", .kind = SF_OPT_NUM, .target = &par->bin_dz, .arg = "DZ"},
      {.name = "--grid-x",
       .kind = SF_OPT_NUM2,
       .target = ca->gx,
       .arg = "A B",
       .seen = &ca->has_gx,
       .help = "bin range along the surface, m (default: the first frame's particles)"},
      {.name = "--grid-z",
       .kind = SF_OPT_NUM2,
       .target = ca->gz,
       .arg = "A B",
       .seen = &ca->has_gz,
       .help = "bin range normal to the surface, m, A < 0 <= B (default -30 d_l, 2.5 d_l)"},
      {.name = "--y-range",
       .kind = SF_OPT_NUM2,
       .target = ca->yr,
       .arg = "A B",
       .seen = &ca->has_yr,
       .help = "spanwise range, m (default: the box)"},
      {.name = "surface:", .kind = SF_OPT_HEADING},
      {.name = "--x-range",
       .kind = SF_OPT_NUM2,
       .target = ca->xr,
       .arg = "A B",
       .seen = &ca->has_xr,
       .help = "lab x range of the fit of the angle alpha (default 15 % to 90 % of the box)"},
      {.name = "--alpha",
       .kind = SF_OPT_NUM,
       .target = &par->alpha_deg,
       .arg = "DEG",
       .help = "fixed angle: only the surface height is fitted per frame"},
      {.name = "--surface-z0",
       .kind = SF_OPT_NUM,
       .target = &par->surface_z0,
       .arg = "Z",
       .help = "fixed surface height above x = 0 as well (needs --alpha)"},
      {.name = "--surface-bin",
       .kind = SF_OPT_NUM,
       .target = &par->surf_dx,
       .arg = "DX",
       .help = "bin width of the surface profile (default 2 d_l)"},
  };
  memcpy(o, t, sizeof t);
  return (int)(sizeof t / sizeof t[0]);
}

/* Its frame selection and run options: appended to o; returns how many. */
static int cg_opts_frames(sf_opt *o, sf_cg_params *par, cg_args *ca) {
  const sf_opt t[] = {
      {.name = "frames:", .kind = SF_OPT_HEADING},
      {.name = "--t-min",
       .kind = SF_OPT_NUM,
       .target = &par->t_min,
       .arg = "T",
       .help = "leave out frames before time T, s"},
      {.name = "--dt",
       .kind = SF_OPT_NUM,
       .target = &ca->dt,
       .arg = "DT",
       .lo = 0,
       .hi = INFINITY,
       .open = SF_OPT_OPEN_LO,
       .expects = "a positive time step",
       .help = "time step for dumps without ITEM: TIME (time = TIMESTEP x DT)"},
      {.name = "--every",
       .kind = SF_OPT_LLONG,
       .target = &ca->every,
       .arg = "N",
       .lo = 1,
       .hi = 1e15,
       .expects = "a positive integer",
       .help = "use every N-th frame"},
      {.name = "--block-frames",
       .kind = SF_OPT_LLONG,
       .target = &ca->block_frames,
       .arg = "M",
       .lo = 1,
       .hi = 1e9,
       .help = "also write DIR/cg_blocks.csv, averages over blocks of M frames (for\n`segflux fit --bootstrap`, "
               "docs/analysis.md)"},
      {.name = "--threads",
       .kind = SF_OPT_INT,
       .target = &ca->threads,
       .arg = "N",
       .lo = 1,
       .hi = 4096,
       .help = "OpenMP threads"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = &ca->quiet, .help = "print errors only"},
  };
  memcpy(o, t, sizeof t);
  return (int)(sizeof t / sizeof t[0]);
}

/* The parsed ranges and mode into the coarse-graining parameters. */
static void cg_apply(sf_cg_params *par, const cg_args *ca) {
  if (ca->mode >= 0) par->mode = ca->mode ? SF_CG_MODE_DENSITY : SF_CG_MODE_SIZE;
  if (ca->has_gx) par->xi_lo = ca->gx[0], par->xi_hi = ca->gx[1];
  if (ca->has_gz) par->zeta_lo = ca->gz[0], par->zeta_hi = ca->gz[1];
  if (ca->has_yr) par->y_lo = ca->yr[0], par->y_hi = ca->yr[1];
  if (ca->has_xr) par->fit_x0 = ca->xr[0], par->fit_x1 = ca->xr[1];
}

static int cg_parse(int argc, char **argv, sf_cg_params *par, cg_args *ca, const char **pos, int *npos) {
  sf_opt opts[64]; /* the three sections hold 33 entries */
  int n = cg_opts_species(opts, par, ca);
  n += cg_opts_bins(opts + n, par, ca);
  n += cg_opts_frames(opts + n, par, ca);
  opts[n] = (sf_opt){.kind = SF_OPT_END};
  const sf_opt_cmd cmd = {
      .name = "cg",
      .synopsis = "usage: segflux cg DUMP... --out DIR [options]\n",
      .description =
          "Coarse-grains LAMMPS/LIGGGHTS 'dump custom' files (plain or gzip; one or many frames each;\n"
          "columns id type x|xu|xs y.. z.. vx vy vz radius|diameter [mass] [density] matched by name) in\n"
          "bins that follow the free surface of a bounded heap, with exact partial volumes, and writes\n"
          "DIR/cg.csv (one row per bin) and DIR/cg.vtk (ParaView). See docs/cg.md.\n\n"
          "  DUMP...               dump files, read in natural order (dump.200 before dump.1000); a quoted\n"
          "                        pattern such as 'dump.*.gz' is expanded here\n",
      .width = 20,
      .max_pos = -1,
      .opts = opts};
  const int st = sf_opt_parse(&cmd, argc, argv, pos, npos);
  if (st != SF_OPT_CONTINUE) return st;
  cg_apply(par, ca);
  if (!*npos || !ca->out) {
    sf_app_error(2, "%s", !*npos ? "no dump files given" : "--out DIR is required");
    sf_opt_usage(&cmd, stderr);
    return 2;
  }
  return SF_OPT_CONTINUE;
}

/* Checks between the species options; SF_OPT_CONTINUE or exit status 2. */
static int cg_check_species(sf_cg_params *par, cg_args *ca) {
  const int n1 = ca->small.n, n2 = ca->large.n;
  if (ca->size_opts && ca->dens_opts)
    return sf_app_error(2, "give --small/--large (or --radius-threshold) or --heavy/--light, not both");
  if (isfinite(ca->rthr) && (n1 || n2))
    return sf_app_error(2, "give species by type (--small/--large) or by --radius-threshold, not both");
  if ((n1 > 0) != (n2 > 0))
    return sf_app_error(2, "name the types of both species (%s)",
                        ca->dens_opts ? "--heavy and --light" : "--small and --large");
  for (int i = 0; i < n1; i++)
    if (in_list(ca->small.t[i], ca->large.t, n2))
      return sf_app_error(2, "type %d is given for both species", ca->small.t[i]);
  if (par->mode == SF_CG_MODE_AUTO)
    par->mode = ca->dens_opts ? SF_CG_MODE_DENSITY : ca->size_opts ? SF_CG_MODE_SIZE : par->mode;
  if ((par->mode == SF_CG_MODE_DENSITY && ca->size_opts) || (par->mode == SF_CG_MODE_SIZE && ca->dens_opts))
    return sf_app_error(2, "--mode contradicts the species options");
  if (!n1 && !isfinite(ca->rthr)) {
    ca->small.t[0] = 1;
    ca->large.t[0] = 2;
    ca->small.n = ca->large.n = 1;
  }
  return SF_OPT_CONTINUE;
}

/* The species of each particle of a frame: by --radius-threshold, else by type (255: neither
 * species); *species grows to the frame's size. */
static sf_status cg_species(const sf_dump_frame *df, const cg_args *ca, uint8_t **species, size_t *scap) {
  if (df->n > *scap) {
    free(*species);
    *species = malloc(df->n);
    *scap = *species ? df->n : 0;
    if (!*species) return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  uint8_t *sp = *species;
  for (size_t i = 0; i < df->n; i++) {
    if (isfinite(ca->rthr))
      sp[i] = df->radius[i] < ca->rthr ? 0 : 1;
    else
      sp[i] = in_list(df->type[i], ca->small.t, ca->small.n)   ? 0
              : in_list(df->type[i], ca->large.t, ca->large.n) ? 1
                                                               : 255;
  }
  return SF_OK;
}

/* The CG frame that views the dump frame's arrays; its time from ITEM: TIME, else TIMESTEP x
 * --dt. */
static void cg_frame_view(const sf_dump_frame *df, const uint8_t *species, double dt, sf_frame *f) {
  sf_frame_init(f);
  f->n = df->n;
  f->time = isfinite(df->time) ? df->time : (isfinite(dt) && df->step >= 0) ? (double)df->step * dt : NAN;
  f->step = df->step;
  f->x = df->x;
  f->y = df->y;
  f->z = df->z;
  f->vx = df->vx;
  f->vy = df->vy;
  f->vz = df->vz;
  f->r = df->radius;
  f->species = species;
  f->id = df->has_id ? df->id : NULL;
  f->mass = df->has_mass ? df->mass : NULL;
  f->density = df->has_density ? df->density : NULL;
  if (df->has_box)
    for (int d = 0; d < 3; d++) f->lo[d] = df->lo[d], f->hi[d] = df->hi[d];
}

/* Adds one frame to the average; errors name the dump file and line. A solid fraction above 1
 * (beyond round-off) means radii too large for the positions. */
static sf_status cg_add_dump_frame(sf_cg *cg, const sf_dump_frame *df, const sf_frame *f, const sf_cg_params *par) {
  if (isfinite(par->t_min) && !isfinite(f->time))
    return SF_ERROR(SF_EINVAL, "%s:%ld: --t-min needs frame times: the dump has no ITEM: TIME; give --dt", df->file,
                    df->line);
  const sf_status st = sf_cg_add_frame(cg, f);
  if (st != SF_OK) {
    char msg[2200];
    snprintf(msg, sizeof msg, "%s", sf_error_message());
    sf_error_clear();
    return SF_ERROR(st, "%s:%ld (frame at step %lld): %s", df->file, df->line, (long long)df->step, msg);
  }
  sf_cg_info fi;
  sf_cg_info_get(cg, &fi);
  if (fi.phi_frame_max > 1.0 + 1e-6)
    return SF_ERROR(SF_EFORMAT,
                    "%s:%ld (frame at step %lld): a bin holds a solid fraction of %.4g > 1 (radii or positions are "
                    "wrong, or particles overlap heavily)",
                    df->file, df->line, (long long)df->step, fi.phi_frame_max);
  return SF_OK;
}

/* Reads every frame of the dumps (every --every-th one is used) into the average; *nread
 * frames read, *nempty of the used ones without atoms. */
static sf_status cg_read_frames(sf_cg *cg, char **paths, size_t npaths, const cg_args *ca, const sf_cg_params *par,
                                long *nread, long *nempty) {
  sf_dumpread *rd = NULL;
  sf_dump_frame df;
  sf_dump_frame_init(&df);
  uint8_t *species = NULL;
  size_t scap = 0;
  sf_status st = sf_dumpread_open(&rd, (const char *const *)paths, npaths);
  while (st == SF_OK) {
    int got = 0;
    st = sf_dumpread_next(rd, &df, &got);
    if (st != SF_OK || !got) break;
    if (((*nread)++) % ca->every != 0) continue;
    if (!df.has_v) {
      st = SF_ERROR(SF_EFORMAT, "%s:%ld: the frame has no vx vy vz columns (needed for velocities)", df.file, df.line);
      break;
    }
    if (df.n == 0) {
      (*nempty)++;
      continue;
    }
    st = cg_species(&df, ca, &species, &scap);
    if (st != SF_OK) break;
    sf_frame f;
    cg_frame_view(&df, species, ca->dt, &f);
    st = cg_add_dump_frame(cg, &df, &f, par);
  }
  sf_dumpread_close(&rd);
  sf_dump_frame_free(&df);
  free(species);
  return st;
}

/* DIR/cg.csv, cg.vtk and (--block-frames) cg_blocks.csv. */
static sf_status cg_write_outputs(const sf_cg *cg, const char *out, long long block_frames) {
  char path[8192];
  SF_CHECK(sf_mkdir_p(out));
  snprintf(path, sizeof path, "%s/cg.csv", out);
  SF_CHECK(sf_cg_write_csv(cg, path));
  snprintf(path, sizeof path, "%s/cg.vtk", out);
  SF_CHECK(sf_cg_write_vtk(cg, path));
  if (block_frames > 0) {
    snprintf(path, sizeof path, "%s/cg_blocks.csv", out);
    SF_CHECK(sf_cg_write_blocks_csv(cg, path));
  }
  return SF_OK;
}

static void cg_print_summary(const sf_cg *cg, const sf_cg_info *info, const char *out, long nread, long nempty,
                             size_t npaths, double t0) {
  sf_cg_grid g;
  (void)sf_cg_grid_get(cg, &g);
  printf("segflux cg: %ld frames averaged (%ld read, %ld before t_min) from %zu file%s in %.2f s\n", info->frames,
         nread, info->skipped, npaths, npaths == 1 ? "" : "s", sf_time_now() - t0);
  printf("  %s mode: d1 = %.4g m, d2 = %.4g m, rho1 = %.4g, rho2 = %.4g kg/m3 (R = %.4g, R_D = %.4g)\n",
         info->mode == SF_CG_MODE_DENSITY ? "density" : "size", info->d[0], info->d[1], info->rho[0], info->rho[1],
         info->R, info->R_D);
  printf("  surface angle alpha = %.3f deg (sd %.3f over frames), height above x = 0: %.5g m\n", info->alpha_deg,
         info->alpha_sd_deg, info->z0_mean);
  printf("  %d x %d bins of %.4g x %.4g m (along x from %.4g m, normal from %.4g m), span %.4g .. %.4g m\n", g.nx, g.nz,
         g.dx, g.dz, g.xi0, g.zeta0, g.y0, g.y1);
  if (nempty) printf("  %ld frame%s without atoms left out\n", nempty, nempty == 1 ? "" : "s");
  if (info->ignored) printf("  %ld particle-frames of other types left out\n", info->ignored);
  printf("  wrote %s/cg.csv and %s/cg.vtk\n", out, out);
}

/* The coarse-graining of the dumps in paths with the checked options. */
static sf_status cg_run(char **paths, size_t npaths, const cg_args *ca, const sf_cg_params *par) {
  sf_cg *cg = NULL;
  long nread = 0, nempty = 0;
  const double t0 = sf_time_now();
  sf_status st = sf_cg_create(&cg, par);
  if (st == SF_OK) st = sf_cg_set_blocks(cg, ca->block_frames);
  if (st == SF_OK) st = cg_read_frames(cg, paths, npaths, ca, par, &nread, &nempty);
  sf_cg_info info;
  if (st == SF_OK) {
    sf_cg_info_get(cg, &info);
    if (info.frames == 0)
      st = SF_ERROR(SF_EINVAL, "no frame to average (%ld read, %ld before --t-min, %ld without atoms)", nread,
                    info.skipped, nempty);
  }
  if (st == SF_OK) st = cg_write_outputs(cg, ca->out, ca->block_frames);
  if (st == SF_OK && !ca->quiet) cg_print_summary(cg, &info, ca->out, nread, nempty, npaths, t0);
  sf_cg_destroy(&cg);
  return st;
}

int sf_cmd_cg(int argc, char **argv) {
  sf_cg_params par;
  sf_cg_params_default(&par);
  cg_args ca;
  memset(&ca, 0, sizeof ca);
  ca.mode = -1;
  ca.every = 1;
  ca.rthr = ca.dt = NAN;
  char **paths = NULL;
  size_t npaths = 0, pcap = 0;
  int rc = 2, npos = 0;
  const char **pos = calloc((size_t)argc + 1, sizeof *pos);
  if (!pos) return sf_app_error(1, "out of memory");
  rc = cg_parse(argc, argv, &par, &ca, pos, &npos);
  for (int k = 0; k < npos && rc == SF_OPT_CONTINUE; k++)
    if (!add_paths(pos[k], &paths, &npaths, &pcap)) rc = 2;
  free(pos);
  if (rc == SF_OPT_CONTINUE) rc = cg_check_species(&par, &ca);
  if (rc == SF_OPT_CONTINUE) {
    if (ca.quiet) sf_log_set_level(SF_LOG_WARN);
    if (ca.threads) sf_threads_set(ca.threads);
    sf_dumpread_sort_paths(paths, npaths);
    rc = cg_run(paths, npaths, &ca, &par) == SF_OK ? 0 : sf_app_fail();
  }
  for (size_t i = 0; i < npaths; i++) free(paths[i]);
  free(paths);
  return rc;
}

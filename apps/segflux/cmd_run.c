/* `segflux run CONFIG [--resume]`: load the configuration, set up the DEM (or a scenario: the
 * bounded heap of src/heap, whose run logic samples the surface, detects the steady state and
 * ends the run), run it with thermo output, dumps, periodic health checks, checkpoints and a
 * progress line, and print a summary with the particle-timesteps per second (PTPS).
 *
 * Events are scheduled by step number (thermo, dumps, health, surface samples) or by wall
 * clock (checkpoints, progress). None of them changes the dynamics, so a run that is stopped
 * (SIGINT/SIGTERM write a checkpoint) and resumed is bitwise identical to one that was not.
 *
 * Checkpoints: the thermo log is published before the checkpoint is renamed, so a kill
 * between the two leaves the log ahead of the checkpoint (the resume cuts it back), never
 * behind. The checkpoint holds no wall-clock value (two identical runs write identical
 * files) and the physically meaningful configuration with its hash: a resume with another
 * one is refused, naming the keys, unless --resume-force.
 *
 * Fault injection for tests: SEGFLUX_FAULT=kill-after-checkpoint:N makes the run kill itself
 * with SIGKILL right after its N-th periodic checkpoint is renamed (docs/heap.md). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
#include "options.h"
#include "segflux/cg.h"
#include "segflux/checkpoint.h"
#include "segflux/dem.h"
#include "segflux/heap.h"
#include "segflux/io.h"
#include "segflux/json.h"
#include "segflux/nbr.h"
#include "segflux/version.h"
#include "segflux/vtk.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

/* Loop state stored in checkpoints (section "run"); no wall-clock value, so that two
 * identical runs write identical checkpoints. */
typedef struct run_state {
  int64_t start_step;
} run_state;

static sf_status run_state_write(sf_ckw *w, const void *ctx) {
  const run_state *rs = ctx;
  sf_ckw_i64(w, rs->start_step);
  return SF_OK;
}

static sf_status run_state_read(sf_ckr *r, void *ctx) {
  run_state *rs = ctx;
  rs->start_step = sf_ckr_i64(r);
  return SF_OK;
}

/* The physics of the configuration (section "config"): this run's text and, after a read,
 * the checkpoint's. */
typedef struct run_physics {
  char *now;   /* sf_config_physics of this run's configuration */
  char *saved; /* read from the checkpoint (allocated) */
  uint64_t saved_hash;
  const char *ckpath;
  int force; /* --resume-force */
} run_physics;

static sf_status physics_check(const run_physics *ph);

static sf_status physics_write(sf_ckw *w, const void *ctx) {
  const run_physics *ph = ctx;
  sf_ckw_u64(w, sf_config_hash(ph->now));
  const size_t n = strlen(ph->now);
  sf_ckw_u64(w, n);
  sf_ckw_bytes(w, ph->now, n);
  return SF_OK;
}

static sf_status physics_read(sf_ckr *r, void *ctx) {
  run_physics *ph = ctx;
  ph->saved_hash = sf_ckr_u64(r);
  const uint64_t n = sf_ckr_u64(r);
  if (sf_ckr_bad(r) || n > (1u << 24)) {
    sf_ckr_fail(r);
    return SF_OK;
  }
  free(ph->saved);
  ph->saved = calloc((size_t)n + 1, 1);
  if (!ph->saved) return SF_ERROR(SF_ENOMEM, "out of memory");
  sf_ckr_bytes(r, ph->saved, (size_t)n);
  return sf_ckr_bad(r) ? SF_OK : physics_check(ph);
}

/* On resume, before anything is restored: refuse a configuration whose physics differs from
 * the checkpoint's (a changed box or feed would continue from a state that does not fit). */
static sf_status physics_check(const run_physics *ph) {
  const char *ckpath = ph->ckpath;
  const int force = ph->force;
  if (ph->saved_hash == sf_config_hash(ph->now) && !strcmp(ph->saved, ph->now)) return SF_OK;
  char diff[2048];
  const int n = sf_config_physics_diff(ph->saved, ph->now, diff, sizeof diff);
  if (force) {
    sf_log(SF_LOG_WARN, "resuming from '%s' with a changed configuration (--resume-force): %s", ckpath,
           n ? diff : "(the text differs)");
    return SF_OK;
  }
  return SF_ERROR(SF_EINVAL,
                  "checkpoint '%s' was written with another configuration: %s differ%s: refused (--resume-force "
                  "resumes anyway)",
                  ckpath, n ? diff : "the physics keys", n == 1 ? "s" : "");
}

/* The checkpoint's sections after the DEM state: the configuration's physics, the
 * scenario's, then the loop's. */
static int ck_sections(sf_ck_section sec[3], run_physics *ph, sf_heap *heap, run_state *rs) {
  int n = 0;
  sec[n++] = (sf_ck_section){"config", physics_write, physics_read, ph, 1};
  if (heap) sec[n++] = (sf_ck_section){"heap", sf_heap_checkpoint_write, sf_heap_checkpoint_read, heap, 0};
  sec[n++] = (sf_ck_section){"run", run_state_write, run_state_read, rs, 0};
  return n;
}

/* SEGFLUX_FAULT=kill-after-checkpoint:N: SIGKILL right after the N-th periodic checkpoint. */
static void fault_after_checkpoint(void) {
  static long count = 0;
  const char *f = getenv("SEGFLUX_FAULT");
  const char *tag = "kill-after-checkpoint:";
  if (!f || strncmp(f, tag, strlen(tag)) != 0) return;
  if (++count == atol(f + strlen(tag))) raise(SIGKILL);
}

static sf_status write_dump(const sf_sim *sim, const sf_run_config *rc) {
  char name[SF_PATH_LEN], path[2 * SF_PATH_LEN];
  const char *star = strchr(rc->dump_pattern, '*');
  snprintf(name, sizeof name, "%.*s%lld%s%s", (int)(star - rc->dump_pattern), rc->dump_pattern,
           (long long)sim->step, star + 1, rc->dump_gzip ? ".gz" : "");
  snprintf(path, sizeof path, "%s/%s", rc->outdir, name);
  return sf_dump_write(sim, path, rc->dump_gzip);
}

/* Copy the thermo log written so far to its final name (atomically). */
static sf_status publish_file(FILE *src, const char *dst) {
  if (fflush(src) != 0) return SF_ERROR(SF_EIO, "write error on the thermo log");
  long pos = ftell(src);
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, dst, "w"));
  if (fseek(src, 0, SEEK_SET) != 0) {
    sf_afile_abort(&af);
    return SF_ERROR(SF_EIO, "cannot read back the thermo log");
  }
  char buf[65536];
  size_t n;
  long left = pos;
  while (left > 0 && (n = fread(buf, 1, (size_t)(left < (long)sizeof buf ? left : (long)sizeof buf), src)) > 0) {
    fwrite(buf, 1, n, af.fp);
    left -= (long)n;
  }
  fseek(src, pos, SEEK_SET);
  return sf_afile_commit(&af);
}

/* ParaView frame: vtk/particles_STEP.vtu, listed in particles.pvd (rewritten atomically). */
static sf_status write_vtk(const sf_sim *sim, const sf_run_config *rc, sf_pvd *pvd) {
  char rel[256], path[2 * SF_PATH_LEN], pvdpath[2 * SF_PATH_LEN];
  snprintf(rel, sizeof rel, "vtk/particles_%lld.vtu", (long long)sim->step);
  snprintf(path, sizeof path, "%s/%s", rc->outdir, rel);
  SF_CHECK(sf_vtk_write_particles(sim, path));
  SF_CHECK(sf_pvd_add(pvd, sim->time, rel));
  snprintf(pvdpath, sizeof pvdpath, "%s/particles.pvd", rc->outdir);
  return sf_pvd_write(pvd, pvdpath);
}

/* In-situ coarse-graining: the current particles as a frame (nothing copied). */
static sf_status cg_add(sf_cg *cg, const sf_sim *sim) {
  sf_frame f;
  sf_frame_init(&f);
  f.n = sim->p.n;
  f.time = sim->time;
  f.step = sim->step;
  f.x = sim->p.x;
  f.y = sim->p.y;
  f.z = sim->p.z;
  f.vx = sim->p.vx;
  f.vy = sim->p.vy;
  f.vz = sim->p.vz;
  f.r = sim->p.r;
  f.species = sim->p.species;
  f.id = sim->p.id;
  f.mass = sim->p.m;
  for (int d = 0; d < 3; d++) {
    f.lo[d] = sim->lo[d];
    f.hi[d] = sim->hi[d];
  }
  return sf_cg_add_frame(cg, &f);
}

static sf_status cg_write(const sf_cg *cg, const sf_run_config *rc) {
  char dir[2 * SF_PATH_LEN], path[3 * SF_PATH_LEN];
  snprintf(dir, sizeof dir, "%s/cg", rc->outdir);
  SF_CHECK(sf_mkdir_p(dir));
  snprintf(path, sizeof path, "%s/cg.csv", dir);
  SF_CHECK(sf_cg_write_csv(cg, path));
  snprintf(path, sizeof path, "%s/cg.vtk", dir);
  return sf_cg_write_vtk(cg, path);
}

/* The characters of a JSON string (quotes and backslashes escaped, control characters left out). */
static void put_json_text(FILE *f, const char *s) {
  for (const char *c = s; *c; c++) {
    if (*c == '"' || *c == '\\') fputc('\\', f);
    if ((unsigned char)*c >= 0x20) fputc(*c, f);
  }
}

/* OUTDIR/run.json: what the run did, for scripts, `segflux demo` and `segflux sweep` (a run
 * that reached its end has "completed": true; one stopped by a signal false). A run that
 * failed its final health check (health != NULL) or produced a non-finite number has
 * "completed": false and "health": the reason; non-finite numbers are written as null. */
static sf_status write_run_json(const sf_sim *sim, const sf_heap *heap, const sf_run_config *rc, const char *config,
                                int completed, double wall, double ptps, double particle_steps, long long cg_frames,
                                const char *health) {
  char path[2 * SF_PATH_LEN];
  snprintf(path, sizeof path, "%s/run.json", rc->outdir);
  const double nums[] = {sim->time, sim->dt, wall, ptps, particle_steps};
  int nonfinite = 0;
  for (size_t k = 0; k < sizeof nums / sizeof nums[0]; k++) nonfinite += !isfinite(nums[k]);
  if (nonfinite && !health) health = "non-finite values (written as null)";
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f, "{\n  \"segflux_run\": 1,\n  \"version\": \"%s\",\n  \"config\": \"", SF_VERSION_STRING);
  put_json_text(f, config);
  fprintf(f, "\",\n  \"completed\": %s,\n", completed && !health ? "true" : "false");
  if (health) {
    fputs("  \"health\": \"", f);
    put_json_text(f, health);
    fputs("\",\n", f);
  }
  fprintf(f, "  \"step\": %lld,\n  \"time\": ", (long long)sim->step);
  sf_json_put_number(f, 10, sim->time);
  fputs(",\n  \"dt\": ", f);
  sf_json_put_number(f, 10, sim->dt);
  fprintf(f, ",\n  \"n\": %zu,\n  \"wall_s\": ", sim->p.n);
  sf_json_put_number(f, 6, wall);
  fputs(",\n  \"ptps\": ", f);
  sf_json_put_number(f, 6, ptps);
  fputs(",\n  \"particle_steps\": ", f);
  sf_json_put_number(f, 6, particle_steps);
  fprintf(f, ",\n  \"threads\": %d,\n  \"precision\": \"%s\",\n  \"lost\": %lld,\n", sf_threads_get(),
          sim->precision == SF_PRECISION_MIXED ? "mixed" : "double", (long long)sim->nlost);
  const sf_rebuild_causes *c = &sim->causes;
  fprintf(f, "  \"rebuild_causes\": {\"skin_few\": %lld, \"skin_many\": %lld, \"added\": %lld, \"requested\": %lld},\n",
          (long long)c->few, (long long)c->many, (long long)c->added, (long long)c->requested);
  fprintf(f, "  \"relists\": {\"limit\": %d, \"steps\": %lld, \"particles\": %lld},\n",
          sim->relist < 0 ? SF_RELIST_DEFAULT : sim->relist, (long long)c->relists, (long long)c->relisted);
  fprintf(f, "  \"cg_frames\": %lld", cg_frames);
  if (heap) sf_heap_write_json(heap, sim, f);
  fputs("\n}\n", f);
  return sf_afile_commit(&af);
}

/* One run per output directory (the lock is held until the process ends), then remove the
 * temporaries that a killed earlier run left there (docs/reliability.md). */
static sf_status lock_outdir(const sf_run_config *rc, int *fd) {
  SF_CHECK(sf_dir_lock(rc->outdir, fd));
  char sub[2 * SF_PATH_LEN];
  int n = 0, k = 0;
  SF_CHECK(sf_afile_clean_dir(rc->outdir, &n));
  snprintf(sub, sizeof sub, "%s/vtk", rc->outdir);
  SF_CHECK(sf_afile_clean_dir(sub, &k));
  n += k;
  snprintf(sub, sizeof sub, "%s/cg", rc->outdir);
  SF_CHECK(sf_afile_clean_dir(sub, &k));
  n += k;
  if (n > 0)
    sf_log(SF_LOG_INFO, "removed %d temporary file(s) left in %s by an earlier run that was killed", n, rc->outdir);
  return SF_OK;
}

/* One thermo row (and, echo set, its terminal line under a header printed once). */
static void thermo_row(FILE *th, const sf_sim *sim, const sf_heap *heap, double ptps, int echo, int *printed_header) {
  double ket, ker;
  sf_sim_energy(sim, &ket, &ker);
  double fed = 0.0, req = 0.0, fed0 = 0.0;
  if (heap) sf_heap_volumes(heap, sim->time, &fed, &fed0, &req);
  fprintf(th, "%lld,%.10g,%zu,%.10g,%.10g,%lld,%lld,%lld,%lld,%.10g,%.10g,%.10g,%.6g\n", (long long)sim->step,
          sim->time, sim->p.n, ket, ker, (long long)sim->contacts, (long long)sim->wall_contacts,
          (long long)sim->nrebuild, (long long)sim->nlost, fed, fed0, req, ptps);
  fflush(th); /* the in-progress log (thermo.csv.tmp.PID) can be followed with tail -f */
  if (!echo) return;
  if (!*printed_header) {
    printf("%10s %12s %9s %13s %9s %11s\n", "step", "time(s)", "N", "KE(J)", "contacts", "PTPS");
    *printed_header = 1;
  }
  printf("%10lld %12.6g %9zu %13.6g %9lld %11.4g\n", (long long)sim->step, sim->time, sim->p.n, ket + ker,
         (long long)sim->contacts, ptps);
  fflush(stdout);
}

/* `segflux run` options; steps_override < 0 and threads < 1 mean "as configured". */
static int run_args(int argc, char **argv, const char **config, int *threads, int *quiet, int *resume,
                    int *force, long long *steps_override) {
  const sf_opt opts[] = {
      {.name = "--resume",
       .kind = SF_OPT_FLAG,
       .target = resume,
       .help = "continue from the checkpoint in the output directory"},
      {.name = "--resume-force",
       .kind = SF_OPT_FLAG,
       .target = force,
       .help = "the same, even if the configuration's physics changed since the checkpoint"},
      {.name = "--threads",
       .kind = SF_OPT_INT,
       .target = threads,
       .arg = "N",
       .lo = 1,
       .hi = 4096,
       .help = "OpenMP threads (default: [run] threads, else OMP_NUM_THREADS)"},
      {.name = "--steps",
       .kind = SF_OPT_LLONG,
       .target = steps_override,
       .arg = "N",
       .lo = 0,
       .hi = 1e15,
       .help = "override [run] steps/time"},
      {.name = "--quiet", .kind = SF_OPT_FLAG, .target = quiet, .help = "no progress or thermo lines on the terminal"},
      {.kind = SF_OPT_END}};
  const sf_opt_cmd cmd = {
      .name = "run",
      .synopsis = "usage: segflux run CONFIG [--resume | --resume-force] [--threads N] [--steps N] [--quiet]\n",
      .description = "Runs the DEM simulation described by the INI file CONFIG (see docs/config.md).\n",
      .footer = "SIGINT or SIGTERM writes a checkpoint and stops; --resume continues bitwise identically.\n",
      .width = 11,
      .max_pos = 1,
      .pos_name = "CONFIG",
      .opts = opts};
  const char *pos[1] = {NULL};
  int npos = 0;
  const int st = sf_opt_parse(&cmd, argc, argv, pos, &npos);
  if (st != SF_OPT_CONTINUE) return st;
  if (npos == 0) {
    sf_app_usage_error("no CONFIG given");
    sf_opt_usage(&cmd, stderr);
    return 2;
  }
  *config = pos[0];
  if (*force) *resume = 1;
  return SF_OPT_CONTINUE;
}

/* The closing lines of a run: steps, time and PTPS, list statistics, the heap's feed and surface. */
static void print_summary(const sf_sim *sim, const sf_heap *heap, const sf_run_config *rc, int64_t steps, double wall,
                          double ptps, double particle_steps) {
  printf(
      "segflux run: %lld steps in %.3f s, %.4g PTPS over %.4g particle-steps (force %.2f s, integrate %.2f s, "
      "rebuild %.2f s, %lld rebuilds)\n",
      (long long)steps, wall, ptps, particle_steps, sim->timers.force, sim->timers.integrate, sim->timers.rebuild,
      (long long)sim->nrebuild);
  if (sim->fused_steps > 0)
    printf(
        "segflux run: the force pass did the kick-drift of %lld of these steps (its time is in 'force'; [run] fuse "
        "= 0 does it as a pass of its own)\n",
        (long long)sim->fused_steps);
  const sf_rebuild_causes *c = &sim->causes;
  printf(
      "segflux run: this run's rebuilds were triggered by: a particle beyond its half-skin %lld times (%lld of them "
      "with at most %d particles beyond), particles added since the build %lld, requests %lld\n",
      (long long)(c->few + c->many), (long long)c->few, SF_REBUILD_FEW, (long long)c->added, (long long)c->requested);
  printf("segflux run: %lld steps re-listed %lld particles in place instead of rebuilding ([run] relist = %d)\n",
         (long long)c->relists, (long long)c->relisted, sim->relist < 0 ? SF_RELIST_DEFAULT : sim->relist);
  if (sim->precision == SF_PRECISION_MIXED)
    printf("segflux run: particle-particle contact law in mixed precision ([run] precision = mixed)\n");
  printf("segflux run: %.2f neighbour-list entries and %.2f touching pairs per particle, %.0f bytes per particle\n",
         sim->p.n ? (double)sf_nbr_entries(sim->nbr) / (double)sim->p.n : 0.0,
         sim->p.n ? (double)sim->contacts / (double)sim->p.n : 0.0,
         sim->p.n ? (double)sf_sim_bytes(sim) / (double)sim->p.n : 0.0);
  if (heap) sf_heap_print_summary(heap, sim, stdout);
  printf("segflux run: %lld particle(s) left the box, outputs in %s\n", (long long)sim->nlost, rc->outdir);
}

/* A run's state, shared by the set-up, the event loop and the summary. */
typedef struct run_ctx {
  const char *config;
  int quiet, resume, tty;
  sf_sim *sim;
  sf_heap *heap;
  sf_ck_section cks[3];
  int ncks;
  run_physics phys;
  sf_pvd *pvd;
  sf_cg *cg;
  int64_t cg_frames;
  sf_run_config *rc; /* apart from the paths built from it (snprintf must not read what it writes) */
  run_state rs;
  FILE *th; /* the thermo log (thf's stream) while it is open */
  sf_afile thf;
  int lockfd;
  char health[1024]; /* the end-of-run health message, reported after run.json */
  char ckpath[2 * SF_PATH_LEN], thpath[2 * SF_PATH_LEN], cgstate[2 * SF_PATH_LEN];
  int64_t surf_every; /* the heap's surface sampling interval (steps), 0 without a heap */
  int64_t end;        /* the last step: steps, or for the heap a time and/or steady state plus an averaging time */
  /* the loop's clocks and counters */
  double t_start, t_last, t_ck, t_prog, particle_steps;
  int64_t s_last, s_session;
  int printed_header;
} run_ctx;

static const char thermo_header[] =
    "step,time,n,ke_trans,ke_rot,contacts,wall_contacts,rebuilds,lost,fed_volume,fed_volume_0,requested_volume,ptps\n";

/* The in-situ coarse-graining accumulator ([output] cg_interval), with the species' diameters
 * and densities and, for a heap, its q and c_inlet. */
static sf_status run_open_cg(run_ctx *c) {
  const sf_sim *sim = c->sim;
  sf_cg_params par;
  sf_cg_params_default(&par);
  par.d1 = sim->species[0].diameter;
  par.d2 = sim->nspecies > 1 ? sim->species[1].diameter : sim->species[0].diameter;
  par.rho1 = sim->species[0].density;
  par.rho2 = sim->nspecies > 1 ? sim->species[1].density : sim->species[0].density;
  if (c->heap) {
    par.q = c->heap->cfg.q;
    par.c_inlet = c->heap->cfg.c_inlet;
  }
  return sf_cg_create(&c->cg, &par);
}

/* On --resume: the simulation from its checkpoint, the CG average from its saved state (or a
 * warning that it restarts), the ParaView series up to the checkpoint's time. */
static sf_status run_restore(run_ctx *c) {
  sf_sim *sim = c->sim;
  SF_CHECK(sf_sim_setup_params(sim));
  SF_CHECK(sf_checkpoint_read(c->ckpath, sim, c->cks, c->ncks));
  if (c->cg) {
    if (access(c->cgstate, F_OK) == 0 && sf_cg_state_read(c->cg, c->cgstate, sim->step) == SF_OK) {
      sf_cg_info ci;
      sf_cg_info_get(c->cg, &ci);
      c->cg_frames = ci.frames;
    } else {
      sf_log(SF_LOG_WARN,
             "in-situ coarse-graining restarts at this resume (step %lld)%s%s: for the average over the whole run "
             "use 'segflux cg' on the dumps",
             (long long)sim->step, access(c->cgstate, F_OK) == 0 ? ": " : " (no saved state)",
             access(c->cgstate, F_OK) == 0 ? sf_error_message() : "");
      sf_error_clear();
    }
  }
  if (c->pvd) {
    char pvdpath[2 * SF_PATH_LEN];
    snprintf(pvdpath, sizeof pvdpath, "%s/particles.pvd", c->rc->outdir);
    if (access(pvdpath, F_OK) == 0) SF_CHECK(sf_pvd_load(c->pvd, pvdpath, sim->time));
  }
  return SF_OK;
}

/* The thermo log, written to a temporary file; on --resume it starts with the old log's lines
 * up to the checkpoint's step. */
static sf_status run_open_thermo(run_ctx *c) {
  SF_CHECK(sf_afile_open(&c->thf, c->thpath, "w+"));
  c->th = c->thf.fp;
  if (!c->resume) {
    fputs(thermo_header, c->th);
    return SF_OK;
  }
  FILE *old = fopen(c->thpath, "r");
  char line[4096];
  int first = 1;
  while (old && fgets(line, sizeof line, old)) {
    if (!first && atoll(line) > c->sim->step) break;
    fputs(line, c->th);
    first = 0;
  }
  if (old) fclose(old);
  if (first) fputs(thermo_header, c->th);
  return SF_OK;
}

/* Configuration, output directory (locked), CG and VTK outputs, the simulation set up or
 * restored, the heap, the thermo log. */
static sf_status run_setup(run_ctx *c, int threads, long long steps_override, int force) {
  sf_run_config *rc = c->rc;
  SF_CHECK(sf_config_load(c->config, c->sim, rc));
  if (steps_override >= 0) rc->steps = steps_override;
  if (threads > 0) rc->threads = threads;
  if (rc->threads > 0) sf_threads_set(rc->threads);
  snprintf(c->ckpath, sizeof c->ckpath, "%s/%s", rc->outdir, rc->checkpoint_name);
  snprintf(c->thpath, sizeof c->thpath, "%s/%s", rc->outdir, rc->thermo_name);
  snprintf(c->cgstate, sizeof c->cgstate, "%s/%s.cg", rc->outdir, rc->checkpoint_name);
  c->heap = rc->heap;
  SF_CHECK(sf_config_physics(c->config, &c->phys.now));
  c->phys.ckpath = c->ckpath;
  c->phys.force = force;
  c->ncks = ck_sections(c->cks, &c->phys, c->heap, &c->rs);
  SF_CHECK(sf_mkdir_p(rc->outdir));
  SF_CHECK(lock_outdir(rc, &c->lockfd));
  if (rc->cg_every > 0) SF_CHECK(run_open_cg(c));
  if (rc->vtk_every > 0) {
    char vdir[2 * SF_PATH_LEN], pvdpath[2 * SF_PATH_LEN];
    snprintf(vdir, sizeof vdir, "%s/vtk", rc->outdir);
    snprintf(pvdpath, sizeof pvdpath, "%s/particles.pvd", rc->outdir);
    SF_CHECK(sf_mkdir_p(vdir));
    SF_CHECK(sf_pvd_create(&c->pvd, pvdpath));
  }
  if (c->resume) {
    SF_CHECK(run_restore(c));
  } else {
    SF_CHECK(sf_sim_setup(c->sim));
    c->rs.start_step = c->sim->step;
  }
  if (c->heap) SF_CHECK(sf_heap_setup(c->heap, c->sim));
  return run_open_thermo(c);
}

/* The end step, the opening line, the signal handlers and the outputs of step 0. */
static sf_status run_start(run_ctx *c) {
  const sf_sim *sim = c->sim;
  const sf_run_config *rc = c->rc;
  c->tty = isatty(STDOUT_FILENO);
  c->surf_every = c->heap ? c->heap->surf_every : 0;
  c->end = rc->steps >= 0 ? c->rs.start_step + rc->steps : INT64_MAX;
  if (c->resume && rc->steps >= 0) c->end = c->rs.start_step + rc->steps;
  if (c->heap) c->end = sf_heap_end_step(c->heap, sim, rc->steps, c->end);
  if (!c->quiet) {
    printf("segflux run: %s%zu particles, %d species, %d walls, dt = %.4g s, skin = %.4g m, %d thread(s)",
           c->resume ? "resumed with " : "", sim->p.n, sim->nspecies, sim->nwalls, sim->dt, sim->skin,
           sf_threads_get());
    if (c->resume) printf(" (step %lld, t = %.4g s)", (long long)sim->step, sim->time);
    if (c->end != INT64_MAX) printf(", until step %lld (t = %.4g s)", (long long)c->end, (double)c->end * sim->dt);
    printf("\n");
  }
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  if (!c->resume && rc->dump_every > 0 && !rc->dump_start_steady) SF_CHECK(write_dump(sim, rc));
  if (!c->resume && c->pvd) {
    char wpath[2 * SF_PATH_LEN];
    snprintf(wpath, sizeof wpath, "%s/walls.vtp", rc->outdir);
    if (sim->nwalls > 0) SF_CHECK(sf_vtk_write_walls(sim, wpath));
    if (!rc->dump_start_steady) SF_CHECK(write_vtk(sim, rc, c->pvd));
  }
  c->t_start = sf_time_now();
  c->t_last = c->t_ck = c->t_prog = c->t_start;
  c->s_last = c->s_session = sim->step;
  return SF_OK;
}

/* Steps up to the next event (at most ~0.25 s of work, to keep progress and signals
 * responsive), counting the particle-steps done, then the health check when one is due. */
static sf_status run_advance(run_ctx *c) {
  sf_sim *sim = c->sim;
  const sf_run_config *rc = c->rc;
  int64_t next = c->end;
  const int64_t ev[6] = {rc->thermo_every, rc->dump_every, rc->health_every,
                         c->surf_every,    rc->vtk_every,  rc->cg_every};
  for (int k = 0; k < 6; k++)
    if (ev[k] > 0) {
      int64_t t = (sim->step / ev[k] + 1) * ev[k];
      if (t < next) next = t;
    }
  const int64_t chunk = (int64_t)fmax(1.0, 2.5e6 / fmax(1.0, (double)sim->p.n));
  if (next - sim->step > chunk) next = sim->step + chunk;
  const double n_before = (double)sim->p.n;
  const int64_t s_before = sim->step;
  SF_CHECK(sf_sim_run(sim, next - sim->step));
  /* particle-steps actually done (the number of particles changes with a feed) */
  c->particle_steps += 0.5 * (n_before + (double)sim->p.n) * (double)(sim->step - s_before);
  if (rc->health_every > 0 && sim->step % rc->health_every == 0) {
    sf_status st = sf_sim_health(sim, rc->max_overlap);
    if (st == SF_OK) st = sf_sim_health_run(sim, rc->max_lost);
    if (st != SF_OK) {
      sf_log(SF_LOG_ERROR, "run stopped at step %lld; the last good checkpoint (if any) is %s", (long long)sim->step,
             c->ckpath);
      return st;
    }
  }
  return SF_OK;
}

/* The heap's run logic after a chunk of steps: its surface sample (which may move the end
 * step) and, when it became steady, its message and first dump. */
static sf_status run_heap_sample(run_ctx *c) {
  const sf_run_config *rc = c->rc;
  int became_steady = 0;
  SF_CHECK(sf_heap_sample(c->heap, c->sim, &c->end, &became_steady));
  if (!became_steady) return SF_OK;
  if (!c->quiet) {
    if (c->tty) printf("\n");
    sf_heap_print_steady(c->heap, c->sim, stdout);
  }
  if (rc->dump_every > 0 && rc->dump_start_steady) SF_CHECK(write_dump(c->sim, rc));
  return SF_OK;
}

/* The step's outputs: the thermo row, dumps, in-situ CG, VTK frames. */
static sf_status run_outputs(run_ctx *c, double now) {
  sf_sim *sim = c->sim;
  const sf_run_config *rc = c->rc;
  const sf_heap *heap = c->heap;
  if (sim->step % rc->thermo_every == 0 || sim->step == c->end) {
    const double ptps = now > c->t_last ? (double)sim->p.n * (double)(sim->step - c->s_last) / (now - c->t_last) : 0.0;
    thermo_row(c->th, sim, heap, ptps, !c->quiet && !c->tty, &c->printed_header);
    c->t_last = now;
    c->s_last = sim->step;
  }
  const int started = !rc->dump_start_steady || (heap && sf_heap_is_steady(heap));
  if (rc->dump_every > 0 && sim->step % rc->dump_every == 0 && started) SF_CHECK(write_dump(sim, rc));
  /* in-situ coarse-graining: heaps from steady state on (the paper's averaging), else always */
  if (c->cg && sim->step % rc->cg_every == 0 && (!heap || sf_heap_is_steady(heap))) {
    SF_CHECK(cg_add(c->cg, sim));
    c->cg_frames++;
  }
  if (c->pvd && sim->step % rc->vtk_every == 0 && started) SF_CHECK(write_vtk(sim, rc, c->pvd));
  return SF_OK;
}

/* One updating line on a terminal: simulated time, % of the end, ETA, N, PTPS. */
static void run_progress(run_ctx *c, double now) {
  const sf_sim *sim = c->sim;
  const double el = now - c->t_start;
  const double rate = el > 0 ? (double)(sim->step - c->s_session) / el : 0.0;
  const double frac = c->end != INT64_MAX ? (double)sim->step / (double)c->end : NAN;
  const double eta = (c->end != INT64_MAX && rate > 0) ? (double)(c->end - sim->step) / rate : NAN;
  char extra[160] = "";
  if (c->heap) sf_heap_progress(c->heap, sim, extra, sizeof extra);
  printf("\r t = %.4f s  %5.1f%%  ETA %6.0f s  N = %zu  %.3g PTPS%s   ", sim->time, 100.0 * frac, eta, sim->p.n,
         el > 0 ? (double)sim->p.n * rate : 0.0, extra);
  fflush(stdout);
  c->t_prog = now;
}

/* The thermo log published, then the checkpoint and the CG state: a kill before the
 * checkpoint's rename leaves the log ahead, never behind. */
static sf_status run_checkpoint(run_ctx *c, int periodic) {
  SF_CHECK(publish_file(c->th, c->thpath));
  SF_CHECK(sf_checkpoint_write(c->ckpath, c->sim, c->cks, c->ncks));
  if (periodic) fault_after_checkpoint();
  if (c->cg) SF_CHECK(sf_cg_state_write(c->cg, c->cgstate, c->sim->step));
  return SF_OK;
}

/* The event loop, until the end step or a signal. */
static sf_status run_loop(run_ctx *c) {
  const sf_run_config *rc = c->rc;
  while (c->sim->step < c->end && !stop_requested) {
    SF_CHECK(run_advance(c));
    if (c->heap) SF_CHECK(run_heap_sample(c));
    const double now = sf_time_now();
    SF_CHECK(run_outputs(c, now));
    if (!c->quiet && c->tty && now - c->t_prog > 0.5) run_progress(c, now);
    if (rc->checkpoint_every > 0 && now - c->t_ck > rc->checkpoint_every) {
      SF_CHECK(run_checkpoint(c, 1));
      if (c->cg && c->cg_frames > 0) SF_CHECK(cg_write(c->cg, rc));
      c->t_ck = now;
    }
  }
  if (!c->quiet && c->tty) printf("\n");
  return SF_OK;
}

/* After the loop: the final checkpoint and CG table, the summary, the thermo log committed,
 * run.json; a failed end-of-run health check is reported last. */
static sf_status run_finish(run_ctx *c) {
  sf_sim *sim = c->sim;
  const sf_run_config *rc = c->rc;
  if (sf_sim_health_run(sim, rc->max_lost) != SF_OK) { /* reported after run.json is written */
    snprintf(c->health, sizeof c->health, "%s", sf_error_message());
    sf_error_clear();
  }
  double wall = sf_time_now() - c->t_start;
  const double ptps = wall > 0 ? c->particle_steps / wall : 0.0;
  /* the final state, for a later --resume with more steps */
  if (stop_requested || rc->checkpoint_every >= 0) SF_CHECK(run_checkpoint(c, 0));
  if (c->cg && c->cg_frames > 0) {
    SF_CHECK(cg_write(c->cg, rc));
    if (!c->quiet)
      printf("segflux run: coarse-grained %lld frames in situ into %s/cg/cg.csv\n", (long long)c->cg_frames,
             rc->outdir);
  }
  if (stop_requested)
    fprintf(stderr,
            "segflux run: stopped by signal at step %lld (t = %.6g s); checkpoint written to %s; continue with "
            "--resume\n",
            (long long)sim->step, sim->time, c->ckpath);
  if (!c->quiet) print_summary(sim, c->heap, rc, sim->step - c->s_session, wall, ptps, c->particle_steps);
  c->th = NULL;
  SF_CHECK(sf_afile_commit(&c->thf));
  wall = sf_time_now() - c->t_start;
  SF_CHECK(write_run_json(sim, c->heap, rc, c->config, !stop_requested, wall, wall > 0 ? c->particle_steps / wall : 0.0,
                          c->particle_steps, (long long)c->cg_frames, c->health[0] ? c->health : NULL));
  if (c->health[0]) return SF_ERROR(SF_EPHYSICS, "%s: %s (run.json says \"completed\": false)", c->config, c->health);
  return SF_OK;
}

int sf_cmd_run(int argc, char **argv) {
  const char *config = NULL;
  int threads = -1, quiet = 0, resume = 0, force = 0;
  long long steps_override = -1;
  const int arc = run_args(argc, argv, &config, &threads, &quiet, &resume, &force, &steps_override);
  if (arc != SF_OPT_CONTINUE) return arc;
  run_ctx c; /* its checkpoint sections point into it: it stays here */
  memset(&c, 0, sizeof c);
  sf_run_config rcfg;
  memset(&rcfg, 0, sizeof rcfg);
  c.rc = &rcfg;
  c.config = config;
  c.quiet = quiet;
  c.resume = resume;
  c.lockfd = -1;
  if (sf_sim_create(&c.sim) != SF_OK) return sf_app_fail();
  sf_status st = run_setup(&c, threads, steps_override, force);
  if (st == SF_OK) st = run_start(&c);
  if (st == SF_OK) st = run_loop(&c);
  if (st == SF_OK) st = run_finish(&c);
  const int rcode = st == SF_OK ? (stop_requested ? 130 : 0) : sf_app_fail();
  sf_dir_unlock(&c.lockfd);
  if (st != SF_OK && c.th) {
    publish_file(c.th, c.thpath);
    sf_afile_abort(&c.thf);
  }
  sf_cg_destroy(&c.cg);
  sf_pvd_destroy(&c.pvd);
  sf_sim_destroy(&c.sim);
  free(c.phys.now);
  free(c.phys.saved);
  return rcode;
}

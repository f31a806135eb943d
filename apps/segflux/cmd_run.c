/* `segflux run CONFIG [--resume]`: load the configuration, set up the DEM (or the bounded
 * heap), run it with thermo output, dumps, surface tracking and steady-state detection,
 * periodic health checks, checkpoints and a progress line, and print a summary with the
 * particle-timesteps per second (PTPS).
 *
 * Events are scheduled by step number (thermo, dumps, health, surface samples) or by wall
 * clock (checkpoints, progress). None of them changes the dynamics, so a run that is stopped
 * (SIGINT/SIGTERM write a checkpoint) and resumed is bitwise identical to one that was not. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"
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

static void run_usage(FILE *out) {
  fprintf(out,
          "usage: segflux run CONFIG [--resume] [--threads N] [--steps N] [--quiet]\n\n"
          "Runs the DEM simulation described by the INI file CONFIG (see docs/config.md).\n"
          "  --resume     continue from the checkpoint in the output directory\n"
          "  --threads N  OpenMP threads (default: [run] threads, else OMP_NUM_THREADS)\n"
          "  --steps N    override [run] steps/time\n"
          "  --quiet      no progress or thermo lines on the terminal\n"
          "SIGINT or SIGTERM writes a checkpoint and stops; --resume continues bitwise identically.\n");
}

/* Loop state stored in checkpoints. */
typedef struct run_state {
  int64_t start_step;
  double wall_used; /* wall seconds of earlier sessions */
} run_state;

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
static sf_status write_run_json(const sf_sim *sim, const sf_surface *surf, const sf_run_config *rc, const char *config,
                                int completed, double wall, double ptps, double particle_steps, long long cg_frames,
                                const char *health) {
  char path[2 * SF_PATH_LEN];
  snprintf(path, sizeof path, "%s/run.json", rc->outdir);
  const sf_feed *fd = sim->feed;
  const double fed_c = fd && fd->vol_fed > 0 ? fd->vol_sp[0] / fd->vol_fed : 0.0;
  const double nums[] = {
      sim->time, sim->dt, wall, ptps, particle_steps, fd ? fd->vol_fed : 0.0, fd ? sf_feed_target(fd, sim->time) : 0.0,
      fed_c};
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
  fprintf(f, ",\n  \"threads\": %d,\n  \"lost\": %lld,\n", sf_threads_get(), (long long)sim->nlost);
  fprintf(f, "  \"cg_frames\": %lld", cg_frames);
  if (fd) {
    fprintf(f, ",\n  \"feed\": {\"q\": %.10g, \"c_inlet\": %.10g, \"fed_volume\": ", fd->q, fd->c_inlet);
    sf_json_put_number(f, 10, fd->vol_fed);
    fputs(", \"requested_volume\": ", f);
    sf_json_put_number(f, 10, sf_feed_target(fd, sim->time));
    fputs(", \"c_inlet_fed\": ", f);
    sf_json_put_number(f, 10, fed_c);
    fprintf(f, ", \"n_fed\": %lld}", (long long)fd->n_fed);
  }
  if (rc->is_heap)
    fprintf(f, ",\n  \"heap\": {\"W\": %.10g, \"T\": %.10g, \"slope_deg\": %.10g, \"d_ref\": %.10g}", rc->heap_W, rc->heap_T,
            rc->heap_slope * 180.0 / M_PI, rc->heap_dref);
  if (surf) {
    fprintf(f, ",\n  \"surface\": {\"steady\": %s, \"t_steady\": ", surf->steady ? "true" : "false");
    if (surf->steady) fprintf(f, "%.10g", surf->t_steady);
    else fputs("null", f);
    fprintf(f, ", \"v_r\": %.10g, \"v_r_cv\": %.10g, \"alpha_deg\": %.10g}", isfinite(surf->vr_mean) ? surf->vr_mean : 0.0,
            isfinite(surf->vr_cv) ? surf->vr_cv : 0.0, isfinite(surf->alpha) ? surf->alpha * 180.0 / M_PI : 0.0);
  }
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

static double base_height(const sf_run_config *rc, double x) { return (rc->heap_W - x) * tan(rc->heap_slope); }

int sf_cmd_run(int argc, char **argv) {
  const char *config = NULL;
  int threads = -1, quiet = 0, resume = 0;
  long long steps_override = -1;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      run_usage(stdout);
      return 0;
    } else if (!strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads = atoi(argv[++i]);
    } else if (!strcmp(argv[i], "--steps") && i + 1 < argc) {
      steps_override = atoll(argv[++i]);
    } else if (!strcmp(argv[i], "--quiet")) {
      quiet = 1;
    } else if (!strcmp(argv[i], "--resume")) {
      resume = 1;
    } else if (argv[i][0] == '-') {
      fprintf(stderr, "segflux run: error: unknown option '%s'\n", argv[i]);
      run_usage(stderr);
      return 2;
    } else if (!config) {
      config = argv[i];
    } else {
      fprintf(stderr, "segflux run: error: more than one CONFIG given\n");
      return 2;
    }
  }
  if (!config) {
    run_usage(stderr);
    return 2;
  }
  sf_sim *sim = NULL;
  sf_surface *surf = NULL;
  sf_pvd *pvd = NULL;
  sf_cg *cg = NULL;
  int64_t cg_frames = 0;
  sf_run_config rc;
  run_state rs = {0, 0.0};
  FILE *th = NULL;
  sf_afile thf = {0};
  int rcode = 1, lockfd = -1;
  char health[1024] = "";
  char ckpath[2 * SF_PATH_LEN], thpath[2 * SF_PATH_LEN], cgstate[2 * SF_PATH_LEN];
  if (sf_sim_create(&sim) != SF_OK) return sf_app_fail();
  if (sf_config_load(config, sim, &rc) != SF_OK) goto fail;
  if (steps_override >= 0) rc.steps = steps_override;
  if (threads > 0) rc.threads = threads;
  if (rc.threads > 0) sf_threads_set(rc.threads);
  snprintf(ckpath, sizeof ckpath, "%s/%s", rc.outdir, rc.checkpoint_name);
  snprintf(thpath, sizeof thpath, "%s/%s", rc.outdir, rc.thermo_name);
  snprintf(cgstate, sizeof cgstate, "%s/%s.cg", rc.outdir, rc.checkpoint_name);
  if (rc.is_heap) {
    if (sf_surface_create(&surf, 0.0, rc.heap_W, rc.surface_bin, 0.5 * rc.heap_dref, 0.0, rc.heap_T) != SF_OK) goto fail;
    /* v_r statistics between the feed zone and the end wall */
    surf->kmin = (int)ceil(sim->feed->x1 / rc.surface_bin) + 1;
    surf->kmax = surf->nbins - 2;
    surf->tol_x = rc.steady_tol_x;
    surf->tol_t = rc.steady_tol_t;
    surf->window = (int)fmin(SF_SURF_WINDOW, fmax(4.0, round(1.0 / rc.surface_interval)));
  }
  if (sf_mkdir_p(rc.outdir) != SF_OK || lock_outdir(&rc, &lockfd) != SF_OK) goto fail;
  if (rc.cg_every > 0) {
    sf_cg_params par;
    sf_cg_params_default(&par);
    par.d1 = sim->species[0].diameter;
    par.d2 = sim->nspecies > 1 ? sim->species[1].diameter : sim->species[0].diameter;
    par.rho1 = sim->species[0].density;
    par.rho2 = sim->nspecies > 1 ? sim->species[1].density : sim->species[0].density;
    if (sim->feed) {
      par.q = sim->feed->q;
      par.c_inlet = sim->feed->c_inlet;
    }
    if (sf_cg_create(&cg, &par) != SF_OK) goto fail;
  }
  if (rc.vtk_every > 0) {
    char vdir[2 * SF_PATH_LEN], pvdpath[2 * SF_PATH_LEN];
    snprintf(vdir, sizeof vdir, "%s/vtk", rc.outdir);
    snprintf(pvdpath, sizeof pvdpath, "%s/particles.pvd", rc.outdir);
    if (sf_mkdir_p(vdir) != SF_OK || sf_pvd_create(&pvd, pvdpath) != SF_OK) goto fail;
  }
  if (resume) {
    if (sf_sim_setup_params(sim) != SF_OK) goto fail;
    if (sf_checkpoint_read(ckpath, sim, surf, &rs, sizeof rs) != SF_OK) goto fail;
    if (cg) {
      if (access(cgstate, F_OK) == 0 && sf_cg_state_read(cg, cgstate, sim->step) == SF_OK) {
        sf_cg_info ci;
        sf_cg_info_get(cg, &ci);
        cg_frames = ci.frames;
      } else {
        sf_log(SF_LOG_WARN,
               "in-situ coarse-graining restarts at this resume (step %lld)%s%s: for the average over the whole run "
               "use 'segflux cg' on the dumps",
               (long long)sim->step, access(cgstate, F_OK) == 0 ? ": " : " (no saved state)",
               access(cgstate, F_OK) == 0 ? sf_error_message() : "");
        sf_error_clear();
      }
    }
    if (pvd) {
      char pvdpath[2 * SF_PATH_LEN];
      snprintf(pvdpath, sizeof pvdpath, "%s/particles.pvd", rc.outdir);
      if (access(pvdpath, F_OK) == 0 && sf_pvd_load(pvd, pvdpath, sim->time) != SF_OK) goto fail;
    }
  } else {
    if (sf_sim_setup(sim) != SF_OK) goto fail;
    rs.start_step = sim->step;
  }
  if (sf_afile_open(&thf, thpath, "w+") != SF_OK) goto fail;
  th = thf.fp;
  if (resume) {
    /* keep the log up to the checkpoint */
    FILE *old = fopen(thpath, "r");
    char line[4096];
    int first = 1;
    while (old && fgets(line, sizeof line, old)) {
      if (!first && atoll(line) > sim->step) break;
      fputs(line, th);
      first = 0;
    }
    if (old) fclose(old);
    if (first) fprintf(th, "step,time,n,ke_trans,ke_rot,contacts,wall_contacts,rebuilds,lost,fed_volume,fed_volume_0,requested_volume,ptps\n");
  } else {
    fprintf(th, "step,time,n,ke_trans,ke_rot,contacts,wall_contacts,rebuilds,lost,fed_volume,fed_volume_0,requested_volume,ptps\n");
  }
  const int tty = isatty(STDOUT_FILENO);
  /* the end: steps, or for the heap a time and/or steady state plus an averaging time */
  int64_t end = rc.steps >= 0 ? rs.start_step + rc.steps : INT64_MAX;
  if (resume && rc.steps >= 0) end = rs.start_step + rc.steps;
  if (rc.is_heap && rc.steps < 0 && rc.t_end > 0) end = (int64_t)llround(rc.t_end / sim->dt);
  if (!quiet) {
    printf("segflux run: %s%zu particles, %d species, %d walls, dt = %.4g s, skin = %.4g m, %d thread(s)",
           resume ? "resumed at step " : "", sim->p.n, sim->nspecies, sim->nwalls, sim->dt, sim->skin, sf_threads_get());
    if (resume) printf(" (step %lld, t = %.4g s)", (long long)sim->step, sim->time);
    if (end != INT64_MAX) printf(", until step %lld (t = %.4g s)", (long long)end, (double)end * sim->dt);
    printf("\n");
  }
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  const int64_t surf_every = rc.is_heap ? (int64_t)fmax(1.0, llround(rc.surface_interval / sim->dt)) : 0;
  if (!resume && rc.dump_every > 0 && !rc.dump_start_steady && write_dump(sim, &rc) != SF_OK) goto fail;
  if (!resume && pvd) {
    char wpath[2 * SF_PATH_LEN];
    snprintf(wpath, sizeof wpath, "%s/walls.vtp", rc.outdir);
    if (sim->nwalls > 0 && sf_vtk_write_walls(sim, wpath) != SF_OK) goto fail;
    if (!rc.dump_start_steady && write_vtk(sim, &rc, pvd) != SF_OK) goto fail;
  }
  const double t_start = sf_time_now();
  double t_last = t_start, t_ck = t_start, t_prog = t_start;
  int64_t s_last = sim->step;
  const int64_t s_session = sim->step;
  int printed_header = 0;
  double particle_steps = 0.0;
  while (sim->step < end && !stop_requested) {
    int64_t next = end;
    const int64_t ev[6] = {rc.thermo_every, rc.dump_every, rc.health_every, surf_every, rc.vtk_every, rc.cg_every};
    for (int k = 0; k < 6; k++)
      if (ev[k] > 0) {
        int64_t t = (sim->step / ev[k] + 1) * ev[k];
        if (t < next) next = t;
      }
    /* keep progress and signals responsive: at most ~0.25 s of work per call */
    const int64_t chunk = (int64_t)fmax(1.0, 2.5e6 / fmax(1.0, (double)sim->p.n));
    if (next - sim->step > chunk) next = sim->step + chunk;
    const double n_before = (double)sim->p.n;
    const int64_t s_before = sim->step;
    if (sf_sim_run(sim, next - sim->step) != SF_OK) goto fail;
    /* particle-steps actually done (the number of particles changes with a feed) */
    particle_steps += 0.5 * (n_before + (double)sim->p.n) * (double)(sim->step - s_before);
    if (rc.health_every > 0 && sim->step % rc.health_every == 0 &&
        (sf_sim_health(sim, rc.max_overlap) != SF_OK || sf_sim_health_run(sim, rc.max_lost) != SF_OK)) {
      sf_log(SF_LOG_ERROR, "run stopped at step %lld; the last good checkpoint (if any) is %s", (long long)sim->step, ckpath);
      goto fail;
    }
    if (surf && sim->step % surf_every == 0) {
      const int was_steady = surf->steady;
      if (sf_surface_sample(surf, sim) != SF_OK) goto fail;
      /* the surface under the feed zone, bin by bin (the base where no heap is yet) */
      {
        sf_feed *f = sim->feed;
        const int last = (surf->head + SF_SURF_WINDOW - 1) % SF_SURF_WINDOW;
        const int k0 = (int)floor(f->x0 / surf->dx), k1 = (int)ceil(f->x1 / surf->dx);
        f->zs_n = 0;
        f->zs_x0 = k0 * surf->dx;
        f->zs_dx = surf->dx;
        for (int k = k0; k < k1 && k < surf->nbins && f->zs_n < SF_FEED_MAXBINS; k++) {
          const double xc = (k + 0.5) * surf->dx;
          const double h = surf->h[last][k];
          f->zs[f->zs_n++] = isfinite(h) ? fmax(h, base_height(&rc, xc)) : base_height(&rc, xc);
        }
        f->z_surface = base_height(&rc, f->x1);
      }
      if (surf->steady && !was_steady) {
        if (!quiet) {
          if (tty) printf("\n");
          printf("segflux run: steady state at t = %.3f s: v_r = %.4g m/s (CV along x %.3f), alpha = %.2f deg\n",
                 sim->time, surf->vr_mean, surf->vr_cv, surf->alpha * 180.0 / M_PI);
        }
        if (rc.t_after_steady >= 0) {
          int64_t e2 = sim->step + (int64_t)llround(rc.t_after_steady / sim->dt);
          if (e2 < end) end = e2;
        }
        if (rc.dump_every > 0 && rc.dump_start_steady && write_dump(sim, &rc) != SF_OK) goto fail;
      }
    }
    const double now = sf_time_now();
    if (sim->step % rc.thermo_every == 0 || sim->step == end) {
      double ket, ker;
      sf_sim_energy(sim, &ket, &ker);
      const double ptps = now > t_last ? (double)sim->p.n * (double)(sim->step - s_last) / (now - t_last) : 0.0;
      const double fed = sim->feed ? sim->feed->vol_fed : 0.0;
      const double req = sim->feed ? sf_feed_target(sim->feed, sim->time) : 0.0;
      const double fed0 = sim->feed ? sim->feed->vol_sp[0] : 0.0;
      fprintf(th, "%lld,%.10g,%zu,%.10g,%.10g,%lld,%lld,%lld,%lld,%.10g,%.10g,%.10g,%.6g\n", (long long)sim->step,
              sim->time, sim->p.n, ket, ker, (long long)sim->contacts, (long long)sim->wall_contacts,
              (long long)sim->nrebuild, (long long)sim->nlost, fed, fed0, req, ptps);
      fflush(th); /* the in-progress log (thermo.csv.tmp.PID) can be followed with tail -f */
      if (!quiet && !tty) {
        if (!printed_header) {
          printf("%10s %12s %9s %13s %9s %11s\n", "step", "time(s)", "N", "KE(J)", "contacts", "PTPS");
          printed_header = 1;
        }
        printf("%10lld %12.6g %9zu %13.6g %9lld %11.4g\n", (long long)sim->step, sim->time, sim->p.n, ket + ker,
               (long long)sim->contacts, ptps);
        fflush(stdout);
      }
      t_last = now;
      s_last = sim->step;
    }
    if (rc.dump_every > 0 && sim->step % rc.dump_every == 0 && (!rc.dump_start_steady || (surf && surf->steady)) &&
        write_dump(sim, &rc) != SF_OK)
      goto fail;
    /* in-situ coarse-graining: heaps from steady state on (the paper's averaging), else always */
    if (cg && sim->step % rc.cg_every == 0 && (!surf || surf->steady)) {
      if (cg_add(cg, sim) != SF_OK) goto fail;
      cg_frames++;
    }
    if (pvd && sim->step % rc.vtk_every == 0 && (!rc.dump_start_steady || (surf && surf->steady)) &&
        write_vtk(sim, &rc, pvd) != SF_OK)
      goto fail;
    if (!quiet && tty && now - t_prog > 0.5) {
      /* one updating line: simulated time, % of the end, ETA, N, PTPS */
      const double el = now - t_start;
      const double rate = el > 0 ? (double)(sim->step - s_session) / el : 0.0;
      const double frac = end != INT64_MAX ? (double)sim->step / (double)end : NAN;
      const double eta = (end != INT64_MAX && rate > 0) ? (double)(end - sim->step) / rate : NAN;
      char extra[160] = "";
      if (surf && sim->feed)
        snprintf(extra, sizeof extra, " fed %.3g/%.3g m^3%s", sim->feed->vol_fed, sf_feed_target(sim->feed, sim->time),
                 surf->steady ? " steady" : "");
      printf("\r t = %.4f s  %5.1f%%  ETA %6.0f s  N = %zu  %.3g PTPS%s   ", sim->time, 100.0 * frac, eta, sim->p.n,
             el > 0 ? (double)sim->p.n * rate : 0.0, extra);
      fflush(stdout);
      t_prog = now;
    }
    if (rc.checkpoint_every > 0 && now - t_ck > rc.checkpoint_every) {
      rs.wall_used += now - t_ck;
      if (sf_checkpoint_write(ckpath, sim, surf, &rs, sizeof rs) != SF_OK) goto fail;
      if (cg && sf_cg_state_write(cg, cgstate, sim->step) != SF_OK) goto fail;
      if (publish_file(th, thpath) != SF_OK) goto fail;
      if (cg && cg_frames > 0 && cg_write(cg, &rc) != SF_OK) goto fail;
      t_ck = now;
    }
  }
  if (!quiet && tty) printf("\n");
  if (sf_sim_health_run(sim, rc.max_lost) != SF_OK) { /* reported after run.json is written */
    snprintf(health, sizeof health, "%s", sf_error_message());
    sf_error_clear();
  }
  {
    const double wall = sf_time_now() - t_start;
    const double ptps = wall > 0 ? particle_steps / wall : 0.0;
    if (stop_requested || rc.checkpoint_every >= 0) { /* the final state, for a later --resume with more steps */
      if (sf_checkpoint_write(ckpath, sim, surf, &rs, sizeof rs) != SF_OK) goto fail;
      if (cg && sf_cg_state_write(cg, cgstate, sim->step) != SF_OK) goto fail;
    }
    if (cg && cg_frames > 0) {
      if (cg_write(cg, &rc) != SF_OK) goto fail;
      if (!quiet) printf("segflux run: coarse-grained %lld frames in situ into %s/cg/cg.csv\n", (long long)cg_frames, rc.outdir);
    }
    if (stop_requested)
      fprintf(stderr, "segflux run: stopped by signal at step %lld (t = %.6g s); checkpoint written to %s; continue with --resume\n",
              (long long)sim->step, sim->time, ckpath);
    if (!quiet) {
      printf("segflux run: %lld steps in %.3f s, %.4g PTPS over %.4g particle-steps (force %.2f s, integrate %.2f s, "
             "rebuild %.2f s, %lld rebuilds)\n",
             (long long)(sim->step - s_session), wall, ptps, particle_steps, sim->timers.force, sim->timers.integrate,
             sim->timers.rebuild, (long long)sim->nrebuild);
      printf("segflux run: %.2f neighbour-list entries and %.2f touching pairs per particle, %.0f bytes per particle\n",
             sim->p.n ? (double)sim->nbr->nent / (double)sim->p.n : 0.0,
             sim->p.n ? (double)sim->contacts / (double)sim->p.n : 0.0,
             sim->p.n ? (double)sf_sim_bytes(sim) / (double)sim->p.n : 0.0);
      if (sim->feed) {
        const sf_feed *f = sim->feed;
        const double req = sf_feed_target(f, sim->time);
        printf("segflux run: fed %lld particles, %.6g m^3 of %.6g m^3 requested (%+.3g largest-particle volumes), "
               "c_inlet fed %.4f (requested %.4f), %lld placements retried\n",
               (long long)f->n_fed, f->vol_fed, req,
               (f->vol_fed - req) / (M_PI / 6 * pow(fmax(sim->species[0].diameter, sim->species[1].diameter), 3)),
               f->vol_fed > 0 ? f->vol_sp[0] / f->vol_fed : 0.0, f->c_inlet, (long long)f->blocked);
      }
      if (surf)
        printf("segflux run: surface: v_r = %.4g m/s (CV along x %.3f), alpha = %.2f deg, %s\n", surf->vr_mean, surf->vr_cv,
               surf->alpha * 180.0 / M_PI, surf->steady ? "steady" : "not steady");
      printf("segflux run: %lld particle(s) left the box, outputs in %s\n", (long long)sim->nlost, rc.outdir);
    }
  }
  th = NULL;
  if (sf_afile_commit(&thf) != SF_OK) goto fail;
  {
    const double wall = sf_time_now() - t_start;
    if (write_run_json(sim, surf, &rc, config, !stop_requested, wall, wall > 0 ? particle_steps / wall : 0.0,
                       particle_steps, (long long)cg_frames, health[0] ? health : NULL) != SF_OK)
      goto fail;
  }
  if (health[0]) {
    SF_ERROR(SF_EPHYSICS, "%s: %s (run.json says \"completed\": false)", config, health);
    goto fail;
  }
  rcode = stop_requested ? 130 : 0;
  sf_dir_unlock(&lockfd);
  sf_cg_destroy(&cg);
  sf_pvd_destroy(&pvd);
  sf_surface_destroy(&surf);
  sf_sim_destroy(&sim);
  return rcode;
fail:
  rcode = sf_app_fail();
  sf_dir_unlock(&lockfd);
  if (th) {
    publish_file(th, thpath);
    sf_afile_abort(&thf);
  }
  sf_cg_destroy(&cg);
  sf_pvd_destroy(&pvd);
  sf_surface_destroy(&surf);
  sf_sim_destroy(&sim);
  return rcode;
}

/* `segflux run CONFIG`: load the configuration, set up the DEM, run it with thermo output,
 * dumps and periodic health checks, and print a summary with the particle-timesteps per
 * second (PTPS). */
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "segflux/dem.h"
#include "segflux/io.h"
#include "segflux/nbr.h"

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

static void run_usage(FILE *out) {
  fprintf(out,
          "usage: segflux run CONFIG [--threads N] [--steps N] [--quiet]\n\n"
          "Runs the DEM simulation described by the INI file CONFIG (see docs/config.md).\n"
          "  --threads N  OpenMP threads (default: [run] threads, else OMP_NUM_THREADS)\n"
          "  --steps N    override [run] steps/time\n"
          "  --quiet      no thermo lines on the terminal\n");
}

static sf_status write_dump(const sf_sim *sim, const sf_run_config *rc) {
  char name[SF_PATH_LEN], path[2 * SF_PATH_LEN];
  const char *star = strchr(rc->dump_pattern, '*');
  snprintf(name, sizeof name, "%.*s%lld%s%s", (int)(star - rc->dump_pattern), rc->dump_pattern,
           (long long)sim->step, star + 1, rc->dump_gzip ? ".gz" : "");
  snprintf(path, sizeof path, "%s/%s", rc->outdir, name);
  return sf_dump_write(sim, path, rc->dump_gzip);
}

int sf_cmd_run(int argc, char **argv) {
  const char *config = NULL;
  int threads = -1, quiet = 0;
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
  sf_run_config rc;
  FILE *th = NULL;
  sf_afile thf = {0};
  int rcode = 1;
  if (sf_sim_create(&sim) != SF_OK) return sf_app_fail();
  if (sf_config_load(config, sim, &rc) != SF_OK) goto fail;
  if (steps_override >= 0) rc.steps = steps_override;
  if (threads > 0) rc.threads = threads;
  if (rc.threads > 0) sf_threads_set(rc.threads);
  if (sf_sim_setup(sim) != SF_OK) goto fail;
  if (sf_mkdir_p(rc.outdir) != SF_OK) goto fail;
  char thpath[2 * SF_PATH_LEN];
  snprintf(thpath, sizeof thpath, "%s/%s", rc.outdir, rc.thermo_name);
  if (sf_afile_open(&thf, thpath, "w") != SF_OK) goto fail;
  th = thf.fp;
  fprintf(th, "step,time,n,ke_trans,ke_rot,contacts,wall_contacts,rebuilds,lost,ptps\n");
  if (!quiet)
    printf("segflux run: %zu particles, %d species, %d walls, dt = %.4g s, skin = %.4g m, %d thread(s), %lld steps\n",
           sim->p.n, sim->nspecies, sim->nwalls, sim->dt, sim->skin, sf_threads_get(), (long long)rc.steps);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  if (rc.dump_every > 0 && write_dump(sim, &rc) != SF_OK) goto fail;
  const int64_t start = sim->step, end = sim->step + rc.steps;
  double t_start = sf_time_now(), t_last = t_start;
  int64_t s_last = sim->step;
  if (!quiet) printf("%10s %12s %9s %13s %9s %11s\n", "step", "time(s)", "N", "KE(J)", "contacts", "PTPS");
  while (sim->step < end && !stop_requested) {
    int64_t next = end;
    const int64_t ev[3] = {rc.thermo_every, rc.dump_every, rc.health_every};
    for (int k = 0; k < 3; k++)
      if (ev[k] > 0) {
        int64_t t = (sim->step / ev[k] + 1) * ev[k];
        if (t < next) next = t;
      }
    if (sf_sim_run(sim, next - sim->step) != SF_OK) goto fail;
    if (rc.health_every > 0 && sim->step % rc.health_every == 0 && sf_sim_health(sim, rc.max_overlap) != SF_OK) goto fail;
    if (sim->step % rc.thermo_every == 0 || sim->step == end) {
      double now = sf_time_now(), ket, ker;
      sf_sim_energy(sim, &ket, &ker);
      const double ptps = now > t_last ? (double)sim->p.n * (double)(sim->step - s_last) / (now - t_last) : 0.0;
      fprintf(th, "%lld,%.10g,%zu,%.10g,%.10g,%lld,%lld,%lld,%lld,%.6g\n", (long long)sim->step, sim->time, sim->p.n, ket,
              ker, (long long)sim->contacts, (long long)sim->wall_contacts, (long long)sim->nrebuild,
              (long long)sim->nlost, ptps);
      if (!quiet)
        printf("%10lld %12.6g %9zu %13.6g %9lld %11.4g\n", (long long)sim->step, sim->time, sim->p.n, ket + ker,
               (long long)sim->contacts, ptps);
      fflush(stdout);
      t_last = now;
      s_last = sim->step;
    }
    if (rc.dump_every > 0 && sim->step % rc.dump_every == 0 && write_dump(sim, &rc) != SF_OK) goto fail;
  }
  {
    const double wall = sf_time_now() - t_start;
    const double ptps = wall > 0 ? (double)sim->p.n * (double)(sim->step - start) / wall : 0.0;
    if (stop_requested) fprintf(stderr, "segflux run: stopped by signal at step %lld\n", (long long)sim->step);
    if (!quiet) {
      printf("segflux run: %lld steps in %.3f s, %.4g PTPS (force %.2f s, integrate %.2f s, rebuild %.2f s, %lld rebuilds)\n",
             (long long)(sim->step - start), wall, ptps, sim->timers.force, sim->timers.integrate, sim->timers.rebuild,
             (long long)sim->nrebuild);
      printf("segflux run: %.2f neighbour-list entries and %.2f touching pairs per particle, %.0f bytes per particle\n",
             sim->p.n ? (double)sim->nbr->nent / (double)sim->p.n : 0.0,
             sim->p.n ? (double)sim->contacts / (double)sim->p.n : 0.0,
             sim->p.n ? (double)sf_sim_bytes(sim) / (double)sim->p.n : 0.0);
      printf("segflux run: %lld particle(s) lost, outputs in %s\n", (long long)sim->nlost, rc.outdir);
    }
  }
  th = NULL;
  if (sf_afile_commit(&thf) != SF_OK) goto fail;
  rcode = stop_requested ? 130 : 0;
  sf_sim_destroy(&sim);
  return rcode;
fail:
  rcode = sf_app_fail();
  if (th) sf_afile_abort(&thf);
  sf_sim_destroy(&sim);
  return rcode;
}

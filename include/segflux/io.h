/* segflux input and output: INI configuration (iniparser), particle files (CSV, LAMMPS data),
 * LAMMPS/LIGGGHTS-compatible dump custom frames, thermo log. All outputs are written to a
 * temporary file and renamed (sf_afile). */
#ifndef SEGFLUX_IO_H
#define SEGFLUX_IO_H

#include <stdint.h>
#include <stdio.h>

#include "segflux/dem.h"

#define SF_PATH_LEN 4096

/* Run control read from [run] and [output]. */
typedef struct sf_run_config {
  char path[SF_PATH_LEN];       /* the configuration file */
  int64_t steps;                /* number of steps to run */
  int threads;                  /* 0: OpenMP default */
  uint64_t seed;
  int64_t health_every;         /* steps between health checks */
  double max_overlap;           /* health limit, fraction of the smaller diameter */
  double max_lost;              /* health limit: fraction of all particles that may leave the box */
  char outdir[SF_PATH_LEN];
  char dump_pattern[256];       /* file name in outdir, '*' replaced by the step */
  int64_t dump_every;           /* steps, 0 = no dumps */
  int dump_gzip;
  int64_t thermo_every;         /* steps */
  char thermo_name[256];
  char checkpoint_name[256];    /* in outdir */
  double checkpoint_every;      /* wall-clock seconds between checkpoints; < 0: only on a signal */
  int dump_start_steady;        /* dumps (and VTK frames) begin once the heap is steady */
  int64_t cg_every;             /* steps between in-situ coarse-graining frames (cg/cg.csv), 0 = none */
  int64_t vtk_every;            /* steps between ParaView frames (vtk/particles_STEP.vtu), 0 = none */
  /* a scenario section ([heap]): owned by the simulation (its pre-step hook), NULL if none */
  struct sf_heap *heap;
} sf_run_config;

/* Load CONFIG into a created (not yet set up) simulation. Errors name the file, the line
 * (found by locating the key in its section), the section and key, and the expected value. */
sf_status sf_config_load(const char *path, sf_sim *sim, sf_run_config *rc);

/* The schema of a [section] of `segflux run` (the heap's for [heap]), NULL for an unknown one. */
const struct sf_ini_key *sf_config_schema(const char *sec);

/* The physically meaningful part of CONFIG (src/io/config_hash.c: every key but those of run
 * length and output) as "section:key = value" lines, in a new allocation the caller frees;
 * its 64-bit FNV-1a hash; and the keys that differ between two such texts, in words
 * ("[heap] w (was '20 dl', now '25 dl'), ..."), with their count returned. */
sf_status sf_config_physics(const char *path, char **text);
uint64_t sf_config_hash(const char *text);
int sf_config_physics_diff(const char *saved, const char *now, char *msg, size_t n);

/* Particle files. type_map[t] gives the species of LAMMPS type t (1-based) and
 * type_fixed[t] whether it is frozen; NULL maps type t to species t-1. */
sf_status sf_read_lammps_data(const char *path, sf_sim *sim, const int *type_map,
                              const int *type_fixed, int ntypes, double box_lo[3], double box_hi[3],
                              int *have_box);
sf_status sf_read_particles_csv(const char *path, sf_sim *sim);
/* Refuse particles of a file (indices first..n-1, in file order) that share an id or lie
 * outside the box on a non-periodic axis, naming path and the particle's line. is_csv selects
 * how lines are counted. Call once the box is final. */
sf_status sf_particles_check_input(const sf_sim *sim, size_t first, const char *path, int is_csv);

/* Write one LAMMPS dump custom frame (id type x y z vx vy vz omegax omegay omegaz radius
 * mass, 17 significant digits) to path, atomically; gzip when gz != 0. */
sf_status sf_dump_write(const sf_sim *sim, const char *path, int gz);

#endif

/* segflux command-line entry point: dispatches to the subcommands listed below. This is the
 * only code in segflux that prints final errors and calls exit. */
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "segflux/core.h"
#include "segflux/ini.h"
#include "segflux/version.h"

static const sf_command commands[] = {
    {"demo", "the whole system on a reduced bounded heap study (R = 2.2), with a report", sf_cmd_demo},
    {"sweep", "a study over R (or R_D), c_inlet and size/flow sets, here or on a SLURM cluster; collect", sf_cmd_sweep},
    {"run", "run a DEM simulation from an INI configuration", sf_cmd_run},
    {"continuum", "continuum advection-diffusion-segregation model of the bounded heap", sf_cmd_continuum},
    {"cg", "coarse-grain dump files: concentration, velocities, shear rate, segregation velocity", sf_cmd_cg},
    {"fit", "segregation-velocity fits (linear, robust quadratic), fluxes, c_s,peak; --aggregate over R", sf_cmd_fit},
    {"sl", "Savage-Lun kinetic-sieving model: evaluate on a (c_s, R) grid, or --fit to CG tables", sf_cmd_sl},
};
static const int ncommands = (int)(sizeof commands / sizeof commands[0]);

static void usage(FILE *out) {
  fprintf(out,
          "segflux %s - granular segregation toolkit (DEM, coarse-graining, analysis, continuum)\n\n"
          "usage: segflux <command> [options]\n\ncommands:\n",
          SF_VERSION_STRING);
  for (int i = 0; i < ncommands; i++) fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
  fprintf(out, "  %-10s %s\n", "help", "show this help, or 'segflux help <command>'");
  fprintf(out, "\noptions:\n  --version  print the version\n  --help     show this help\n");
}

int main(int argc, char **argv) {
  /* Large arrays (particle blocks, lists, the springs' compact table rebuilt every few steps)
   * always come from mmap and go back to the system when freed: glibc's adaptive threshold
   * would otherwise move them to the heap after the first free and fragment it, inflating the
   * peak memory by tens of bytes per particle. */
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  sf_ini_install_error_printer(); /* iniparser's messages quote input lines: escaped */
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const char *cmd = argv[1];
  if (!strcmp(cmd, "--version") || !strcmp(cmd, "version")) {
    printf("segflux %s\n", SF_VERSION_STRING);
    return 0;
  }
  if (!strcmp(cmd, "help") || !strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
    if (argc >= 3) {
      for (int i = 0; i < ncommands; i++)
        if (!strcmp(argv[2], commands[i].name)) {
          char *hargv[] = {argv[2], "--help", NULL};
          return commands[i].run(2, hargv);
        }
      return sf_app_error(2, "unknown command '%s'", argv[2]);
    }
    usage(stdout);
    return 0;
  }
  for (int i = 0; i < ncommands; i++)
    if (!strcmp(cmd, commands[i].name)) return commands[i].run(argc - 1, argv + 1);
  return sf_app_error(2, "unknown command '%s' (try 'segflux help')", cmd);
}

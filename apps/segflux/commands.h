/* Subcommands of the segflux program. Each returns the process exit status; only this
 * directory prints final errors and exits. */
#ifndef SEGFLUX_APP_COMMANDS_H
#define SEGFLUX_APP_COMMANDS_H

#include <stdarg.h>

typedef struct sf_command {
  const char *name;
  const char *summary;
  int (*run)(int argc, char **argv); /* argv[0] is the subcommand name */
} sf_command;

int sf_cmd_run(int argc, char **argv);
int sf_cmd_continuum(int argc, char **argv);
int sf_cmd_cg(int argc, char **argv);
int sf_cmd_fit(int argc, char **argv);
int sf_cmd_sl(int argc, char **argv);
int sf_cmd_demo(int argc, char **argv);
int sf_cmd_sweep(int argc, char **argv);

/* Print the library's last error as "segflux: error: ..." and return exit status 1 (2 for
 * usage errors). */
int sf_app_fail(void);

/* Print "[WHO HH:MM:SS] message" on stdout and flush (apps/segflux/app_util.c). */
void sf_app_vstamp(const char *who, const char *fmt, va_list ap);

#endif

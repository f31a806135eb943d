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

/* The one way an error reaches the user (apps/segflux/app_util.c): "segflux CMD: error: ..."
 * on stderr, CMD the command whose arguments were parsed last (sf_opt_parse sets it; a
 * command that calls another in-process restores its own name afterwards), control bytes
 * escaped. sf_app_fail prints the library's last error and returns exit status 1;
 * sf_app_error prints a message and returns status; sf_app_usage_error adds "(try 'segflux
 * CMD --help')" and returns 2. */
int sf_app_fail(void);
int sf_app_error(int status, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int sf_app_usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void sf_app_set_command(const char *name);
const char *sf_app_command(void);

/* Print "[WHO HH:MM:SS] message" on stdout and flush (apps/segflux/app_util.c). */
void sf_app_vstamp(const char *who, const char *fmt, va_list ap);

#endif

/* Small helpers shared by the subcommands: the one way an error reaches the user
 * ("segflux CMD: error: ...", control bytes escaped), and time-stamped progress lines. */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "commands.h"
#include "segflux/core.h"

static const char *app_command = NULL;

void sf_app_set_command(const char *name) {
  app_command = name;
}
const char *sf_app_command(void) {
  return app_command;
}

/* "segflux CMD: error: MSG[SUFFIX]" on stderr, the message escaped. */
static void print_error(const char *msg, const char *suffix) {
  char esc[4096];
  sf_str_escape(esc, sizeof esc, msg);
  if (app_command)
    fprintf(stderr, "segflux %s: error: %s%s\n", app_command, esc, suffix);
  else
    fprintf(stderr, "segflux: error: %s%s\n", esc, suffix);
}

int sf_app_fail(void) {
  print_error(sf_error_message(), "");
  if (getenv("SEGFLUX_DEBUG")) fprintf(stderr, "segflux: (recorded at %s)\n", sf_error_where());
  return 1;
}

int sf_app_error(int status, const char *fmt, ...) {
  char msg[4096];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  print_error(msg, "");
  return status;
}

int sf_app_usage_error(const char *fmt, ...) {
  char msg[4096], hint[128];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  snprintf(hint, sizeof hint, " (try 'segflux %s --help')", app_command ? app_command : "help");
  print_error(msg, hint);
  return 2;
}

void sf_app_vstamp(const char *who, const char *fmt, va_list ap) {
  char buf[2048];
  vsnprintf(buf, sizeof buf, fmt, ap);
  const time_t t = time(NULL);
  struct tm tm;
  localtime_r(&t, &tm);
  printf("[%s %02d:%02d:%02d] %s\n", who, tm.tm_hour, tm.tm_min, tm.tm_sec, buf);
  fflush(stdout);
}

/* Small helpers shared by the subcommands: time-stamped progress lines. */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <time.h>

#include "commands.h"

void sf_app_vstamp(const char *who, const char *fmt, va_list ap) {
  char buf[2048];
  vsnprintf(buf, sizeof buf, fmt, ap);
  const time_t t = time(NULL);
  struct tm tm;
  localtime_r(&t, &tm);
  printf("[%s %02d:%02d:%02d] %s\n", who, tm.tm_hour, tm.tm_min, tm.tm_sec, buf);
  fflush(stdout);
}

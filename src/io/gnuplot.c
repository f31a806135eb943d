/* gnuplot runner shared by the analysis figures and the continuum plots: find the program
 * ($SEGFLUX_GNUPLOT or PATH), fork, chdir into the output directory, exec gnuplot on the
 * script with stdout/stderr appended to gnuplot.log, wait. Figures are optional, so every
 * failure is a warning. */
#define _POSIX_C_SOURCE 200809L
#include "segflux/gnuplot.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static int find_gnuplot(char *out, size_t n) {
  const char *env = getenv("SEGFLUX_GNUPLOT");
  if (env && *env && strchr(env, '/')) {
    snprintf(out, n, "%s", env);
    return access(out, X_OK) == 0;
  }
  const char *prog = env && *env ? env : "gnuplot";
  const char *path = getenv("PATH");
  if (!path) return 0;
  char buf[8192];
  snprintf(buf, sizeof buf, "%s", path);
  char *save = NULL;
  for (char *d = strtok_r(buf, ":", &save); d; d = strtok_r(NULL, ":", &save)) {
    snprintf(out, n, "%s/%s", *d ? d : ".", prog);
    if (access(out, X_OK) == 0) return 1;
  }
  return 0;
}

sf_status sf_gnuplot_run(const char *dir, const char *script, const char *what, int *ran) {
  *ran = 0;
  char prog[4096];
  if (!find_gnuplot(prog, sizeof prog)) {
    sf_log(SF_LOG_WARN, "gnuplot not found (install gnuplot-nox, or set SEGFLUX_GNUPLOT): %s %s/%s skipped", what,
           dir, script);
    return SF_OK;
  }
  fflush(NULL);
  const pid_t pid = fork();
  if (pid < 0) {
    sf_log(SF_LOG_WARN, "cannot start gnuplot (%s): %s %s/%s skipped", strerror(errno), what, dir, script);
    return SF_OK;
  }
  if (pid == 0) {
    if (chdir(dir) != 0) _exit(126);
    const int fd = open("gnuplot.log", O_WRONLY | O_CREAT | O_APPEND, 0666);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    execl(prog, prog, script, (char *)NULL);
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      sf_log(SF_LOG_WARN, "waiting for gnuplot: %s", strerror(errno));
      return SF_OK;
    }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    sf_log(SF_LOG_WARN, "gnuplot failed on %s/%s (exit %d; see %s/gnuplot.log): %s skipped", dir, script,
           WIFEXITED(status) ? WEXITSTATUS(status) : -1, dir, what);
    return SF_OK;
  }
  *ran = 1;
  return SF_OK;
}

/* File-system safety: checks of output file names, shell quoting for generated scripts, the
 * run lock of an output directory and the removal of temporaries left by a killed run.
 *
 * Output names ([output] dump, thermo, checkpoint) are plain file names inside the output
 * directory: no '/', not empty, not "." or "..", no control characters. Shell words are
 * single-quoted, a ' inside written as '\'' (POSIX sh, bash), so nothing in a path is ever
 * expanded. The lock is flock(2) on OUTDIR/.segflux.lock, held until the process ends (the
 * kernel releases it when the process dies, even by SIGKILL), so two runs never share one
 * output directory; `segflux sweep` asks whether a case's directory is locked by taking and
 * dropping a shared lock (sf_dir_lock_held). Temporaries are sf_afile's NAME.tmp.PID.SEQ
 * (util.c); those whose PID is no running process are removed at the start of the next run in
 * the same directory. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "segflux/core.h"

sf_status sf_path_check_name(const char *name) {
  if (!name || !*name) return SF_ERROR(SF_EINVAL, "empty file name");
  if (!strcmp(name, ".") || !strcmp(name, ".."))
    return SF_ERROR(SF_EINVAL, "'%s' is a directory, not a file name", name);
  for (const char *c = name; *c; c++) {
    if (*c == '/')
      return SF_ERROR(SF_EINVAL,
                      "'%s': a plain file name inside the output directory is expected (no '/', no "
                      "absolute path, no '..')",
                      name);
    if (iscntrl((unsigned char)*c)) return SF_ERROR(SF_EINVAL, "the file name holds a control character");
  }
  return SF_OK;
}

sf_status sf_shell_quote(const char *s, char *out, size_t n) {
  size_t k = 0;
  if (n < 3) return SF_ERROR(SF_EINVAL, "no room to quote a shell word");
  out[k++] = '\'';
  for (const char *c = s; *c; c++) {
    const char *piece = *c == '\'' ? "'\\''" : NULL;
    const size_t len = piece ? 4 : 1;
    if (k + len + 2 > n) return SF_ERROR(SF_EINVAL, "path too long to quote for the shell: %.80s...", s);
    if (piece)
      memcpy(out + k, piece, len);
    else
      out[k] = *c;
    k += len;
  }
  out[k++] = '\'';
  out[k] = 0;
  return SF_OK;
}

/* DIR/.segflux.lock into path (n bytes); 0 when it does not fit. */
static int lock_path(char *path, size_t n, const char *dir) {
  return snprintf(path, n, "%s/.segflux.lock", dir) < (int)n;
}

/* The pid a run wrote into its lock file, 0 if none can be read. */
static long lock_pid(int fd) {
  char buf[32] = "";
  const ssize_t r = pread(fd, buf, sizeof buf - 1, 0);
  buf[r > 0 ? r : 0] = 0;
  return strtol(buf, NULL, 10);
}

sf_status sf_dir_lock(const char *dir, int *fd_out) {
  char path[4200];
  *fd_out = -1;
  if (!lock_path(path, sizeof path, dir)) return SF_ERROR(SF_EINVAL, "output directory path too long: %.80s...", dir);
  const int fd = open(path, O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return SF_ERROR(SF_EIO, "cannot open the lock file '%s': %s", path, strerror(errno));
  /* a few tries: sf_dir_lock_held (segflux sweep status) takes a shared lock for a moment */
  int locked = flock(fd, LOCK_EX | LOCK_NB) == 0;
  for (int k = 0; k < 10 && !locked && errno == EWOULDBLOCK; k++) {
    const struct timespec ts = {0, 20000000L};
    nanosleep(&ts, NULL);
    locked = flock(fd, LOCK_EX | LOCK_NB) == 0;
  }
  if (!locked) {
    const int err = errno;
    const long pid = err == EWOULDBLOCK ? lock_pid(fd) : 0;
    close(fd);
    if (err == EWOULDBLOCK) {
      char who[48] = "";
      if (pid > 0) snprintf(who, sizeof who, " (pid %ld)", pid);
      return SF_ERROR(SF_EIO,
                      "output directory '%s' is in use by another segflux run%s (lock %s); two runs must not share "
                      "one output directory: wait for it to end or stop it first",
                      dir, who, path);
    }
    return SF_ERROR(SF_EIO, "cannot lock '%s': %s", path, strerror(err));
  }
  char pid[32];
  const int len = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
  if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t)len, 0) != len) {
    /* the pid is only for the message of a refused second run; the lock itself holds */
  }
  *fd_out = fd;
  return SF_OK;
}

/* The probe takes and drops a shared lock: flock(2) has no test-only operation. A run that
 * tries its exclusive lock in that moment retries (sf_dir_lock). */
int sf_dir_lock_held(const char *dir, long *pid) {
  char path[4200];
  if (pid) *pid = 0;
  if (!lock_path(path, sizeof path, dir)) return 0;
  const int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return 0;
  /* a shared lock is granted unless a run holds the exclusive one; closing releases it */
  const int held = flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  if (held && pid) *pid = lock_pid(fd);
  close(fd);
  return held;
}

void sf_dir_unlock(int *fd) {
  if (*fd >= 0) close(*fd);
  *fd = -1;
}

/* NAME.tmp.PID.SEQ with PID and SEQ decimal: the PID, else 0. */
static long temp_pid(const char *name) {
  const char *t = NULL;
  for (const char *p = strstr(name, ".tmp."); p; p = strstr(p + 1, ".tmp.")) t = p;
  if (!t || t == name) return 0;
  const char *s = t + 5;
  char *e;
  errno = 0;
  const long pid = strtol(s, &e, 10);
  if (e == s || *e != '.' || pid <= 0 || errno) return 0;
  s = e + 1;
  if (!isdigit((unsigned char)*s)) return 0;
  while (isdigit((unsigned char)*s)) s++;
  return *s ? 0 : pid;
}

sf_status sf_afile_clean_dir(const char *dir, int *nremoved) {
  if (nremoved) *nremoved = 0;
  DIR *d = opendir(dir);
  if (!d) return errno == ENOENT ? SF_OK : SF_ERROR(SF_EIO, "cannot read directory '%s': %s", dir, strerror(errno));
  struct dirent *e;
  char path[8192];
  while ((e = readdir(d))) {
    const long pid = temp_pid(e->d_name);
    if (pid <= 0 || pid == (long)getpid()) continue;
    if (kill((pid_t)pid, 0) == 0 || errno == EPERM) continue; /* a live process may still write it */
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    struct stat sb;
    /* regular files and symbolic links only (unlink removes a link, never its target) */
    if (lstat(path, &sb) != 0 || !(S_ISREG(sb.st_mode) || S_ISLNK(sb.st_mode))) continue;
    if (unlink(path) == 0 && nremoved) (*nremoved)++;
  }
  closedir(d);
  return SF_OK;
}

double sf_phys_mem_bytes(void) {
  const long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
  return pages > 0 && psz > 0 ? (double)pages * (double)psz : 0.0;
}

/* Core utilities: aligned zeroed allocation, growth of arrays, logging, monotonic timer,
 * thread count, atomic file output (temporary file + fsync + rename, so a reader never
 * sees a half-written file and an interrupted run loses nothing already committed). The
 * temporary is created with O_CREAT | O_EXCL | O_NOFOLLOW: a file or link planted at its
 * name is never written through (src/core/fsafe.c removes leftovers of killed runs). */
#define _POSIX_C_SOURCE 200809L
#include "segflux/core.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#if SF_HAVE_OPENMP
#include <omp.h>
#endif

void *sf_calloc(size_t n, size_t size) {
  if (n == 0 || size == 0) n = size = 1;
  if (n > SIZE_MAX / size) return NULL;
  size_t bytes = n * size;
  bytes = (bytes + 63) & ~(size_t)63;
  void *p = NULL;
  if (posix_memalign(&p, 64, bytes) != 0) return NULL;
  memset(p, 0, bytes);
  return p;
}

void sf_free(void *p) { free(p); }

sf_status sf_grow(void **p, size_t *cap, size_t n, size_t size) {
  if (n <= *cap && *p) return SF_OK;
  size_t nc = *cap ? *cap : 16;
  while (nc < n) nc += nc / 2 + 16;
  void *q = sf_calloc(nc, size);
  if (!q) return SF_ERROR(SF_ENOMEM, "out of memory growing an array to %zu elements", nc);
  if (*p && *cap) memcpy(q, *p, *cap * size);
  free(*p);
  *p = q;
  *cap = nc;
  return SF_OK;
}

static sf_log_level sf_level = SF_LOG_INFO;
void sf_log_set_level(sf_log_level lvl) { sf_level = lvl; }
sf_log_level sf_log_get_level(void) { return sf_level; }
void sf_log(sf_log_level lvl, const char *fmt, ...) {
  if (lvl > sf_level) return;
  static const char *pre[] = {"error: ", "warning: ", "", "debug: "};
  char raw[2048], msg[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(raw, sizeof raw, fmt, ap);
  va_end(ap);
  sf_str_escape(msg, sizeof msg, raw); /* warnings quote input too */
  fprintf(stderr, "segflux: %s%s\n", pre[lvl], msg);
}

double sf_time_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int sf_threads_get(void) {
#if SF_HAVE_OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

void sf_threads_set(int n) {
#if SF_HAVE_OPENMP
  if (n > 0) omp_set_num_threads(n);
#else
  (void)n;
#endif
}

static char *sf_strdup(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

sf_status sf_afile_open(sf_afile *af, const char *path, const char *mode) {
  memset(af, 0, sizeof *af);
  af->path = sf_strdup(path);
  size_t n = strlen(path) + 48;
  af->tmp = malloc(n);
  if (!af->path || !af->tmp) {
    free(af->path);
    free(af->tmp);
    memset(af, 0, sizeof *af);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  /* unique per open: two files for the same path may be in flight (a log being written and
   * a published copy of it). Created new and not through a symbolic link, so a name planted
   * in advance (PIDs are predictable) is skipped, never followed or overwritten. */
  static _Atomic unsigned long seq = 0;
  const int rw = strchr(mode, '+') != NULL;
  int fd = -1, err = 0;
  for (int tries = 0; tries < 100 && fd < 0; tries++) {
    snprintf(af->tmp, n, "%s.tmp.%ld.%lu", path, (long)getpid(), ++seq);
    fd = open(af->tmp, (rw ? O_RDWR : O_WRONLY) | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    err = errno;
    if (fd < 0 && err != EEXIST && err != ELOOP) break;
    if (fd < 0) { /* taken (planted?): jump ahead by a clock-derived amount, not to the next number */
      struct timespec ts;
      clock_gettime(CLOCK_REALTIME, &ts);
      seq += 1 + (unsigned long)ts.tv_nsec % 1000003ul;
    }
  }
  if (fd >= 0 && !(af->fp = fdopen(fd, mode))) {
    err = errno;
    close(fd);
    unlink(af->tmp);
  }
  if (!af->fp) {
    free(af->tmp);
    af->tmp = NULL; /* nothing of ours to remove */
    sf_afile_abort(af);
    return SF_ERROR(SF_EIO, "cannot write '%s': %s", path, strerror(err));
  }
  return SF_OK;
}

sf_status sf_afile_commit(sf_afile *af) {
  sf_status st = SF_OK;
  if (!af->fp) return SF_ERROR(SF_EIO, "file not open");
  if (fflush(af->fp) != 0 || ferror(af->fp)) st = SF_ERROR(SF_EIO, "write error on '%s'", af->path);
  if (st == SF_OK) fsync(fileno(af->fp));
  if (fclose(af->fp) != 0 && st == SF_OK) st = SF_ERROR(SF_EIO, "close failed on '%s'", af->path);
  af->fp = NULL;
  if (st == SF_OK && rename(af->tmp, af->path) != 0)
    st = SF_ERROR(SF_EIO, "cannot rename '%s' to '%s': %s", af->tmp, af->path, strerror(errno));
  if (st != SF_OK) remove(af->tmp);
  free(af->path);
  free(af->tmp);
  af->path = af->tmp = NULL;
  return st;
}

void sf_afile_abort(sf_afile *af) {
  if (af->fp) fclose(af->fp);
  if (af->tmp) remove(af->tmp);
  free(af->path);
  free(af->tmp);
  memset(af, 0, sizeof *af);
}

sf_status sf_mkdir_p(const char *path) {
  char buf[4096];
  size_t n = strlen(path);
  if (n == 0) return SF_OK;
  if (n >= sizeof buf) return SF_ERROR(SF_EINVAL, "path too long: %s", path);
  memcpy(buf, path, n + 1);
  for (size_t i = 1; i <= n; i++) {
    if (buf[i] == '/' || buf[i] == 0) {
      char c = buf[i];
      buf[i] = 0;
      if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return SF_ERROR(SF_EIO, "cannot create directory '%s': %s", buf, strerror(errno));
      buf[i] = c;
    }
  }
  return SF_OK;
}

/* segflux core: status codes and error recording, logging, timers, atomic file output.
 *
 * Every fallible function returns an sf_status. On failure it records a message (with the
 * source file and line of the place that detected it) through SF_ERROR; callers propagate
 * with SF_CHECK. Only apps/ prints the final message and exits. */
#ifndef SEGFLUX_CORE_H
#define SEGFLUX_CORE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef enum sf_status {
  SF_OK = 0,
  SF_ENOMEM,     /* allocation failed */
  SF_EINVAL,     /* invalid argument or value */
  SF_ECONFIG,    /* configuration file error */
  SF_EIO,        /* file could not be read or written */
  SF_EFORMAT,    /* malformed input file */
  SF_EPHYSICS,   /* health check failed: non-finite value, excessive overlap */
  SF_EINTERRUPT, /* stopped by a signal */
  SF_ENUMERIC    /* a numerical method failed */
} sf_status;

/* Record an error message (printf-style) and return st. Thread-safe: the message is kept in
 * thread-local storage; the first error of a chain is kept unless sf_error_clear is called. */
sf_status sf_error_set(sf_status st, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
const char *sf_error_message(void);  /* user-facing text of the last error */
const char *sf_error_where(void);    /* "file.c:123" where it was recorded */
void sf_error_clear(void);
const char *sf_status_name(sf_status st);

#define SF_ERROR(st, ...) sf_error_set((st), __FILE__, __LINE__, __VA_ARGS__)
#define SF_CHECK(expr)                   \
  do {                                   \
    sf_status sf_check_st_ = (expr);     \
    if (sf_check_st_ != SF_OK) return sf_check_st_; \
  } while (0)

/* Allocation helpers: 64-byte aligned, zero-filled; NULL on failure (caller reports). */
void *sf_calloc(size_t n, size_t size);
void sf_free(void *p);
/* Grow *p (aligned, contents kept, new part zeroed) to hold n elements of size; *cap updated. */
sf_status sf_grow(void **p, size_t *cap, size_t n, size_t size);

/* Logging: messages go to stderr with a level prefix; SF_LOG_QUIET silences info. */
typedef enum { SF_LOG_ERROR = 0, SF_LOG_WARN = 1, SF_LOG_INFO = 2, SF_LOG_DEBUG = 3 } sf_log_level;
void sf_log_set_level(sf_log_level lvl);
sf_log_level sf_log_get_level(void);
void sf_log(sf_log_level lvl, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Wall-clock seconds (monotonic). */
double sf_time_now(void);

/* Threads: number of OpenMP threads used by segflux kernels (1 without OpenMP). */
int sf_threads_get(void);
void sf_threads_set(int n);

/* Atomic output: write to PATH.tmp.<pid>.<seq>, created new (O_EXCL | O_NOFOLLOW, so a file or
 * symbolic link planted at that name is never followed or overwritten), then renamed onto PATH
 * on commit. */
typedef struct sf_afile {
  FILE *fp;
  char *path;
  char *tmp;
} sf_afile;
sf_status sf_afile_open(sf_afile *af, const char *path, const char *mode);
sf_status sf_afile_commit(sf_afile *af);  /* flush, fsync, close, rename */
void sf_afile_abort(sf_afile *af);        /* close and remove the temporary */

/* Create a directory and its parents (like mkdir -p). */
sf_status sf_mkdir_p(const char *path);

/* Input hygiene (src/core/input.c). sf_str_escape copies src into dst (n bytes, always
 * terminated) with control characters, C1 controls and invalid UTF-8 escaped as \n, \r, \t or
 * \xNN, so that text quoted from an input file cannot drive the terminal; it returns the
 * length written. sf_str_needs_escape says whether it would change src. sf_input_check
 * records SF_EIO "cannot read WHAT 'PATH': is a directory" for a directory, else SF_OK. */
size_t sf_str_escape(char *dst, size_t n, const char *src);
int sf_str_needs_escape(const char *src);
sf_status sf_input_check(const char *path, const char *what);
/* File-system safety (src/core/fsafe.c). */
/* A plain file name for the output directory: not empty, ".", ".."; no '/', no control
 * characters. The message says what is wrong (callers add the file and line). */
sf_status sf_path_check_name(const char *name);
/* s as one single-quoted shell word ('\'' for a quote) into out (n bytes). */
sf_status sf_shell_quote(const char *s, char *out, size_t n);
/* Take the exclusive lock DIR/.segflux.lock (flock, non-blocking): refused with a message
 * when another process holds it. *fd holds it until sf_dir_unlock or the process ends. */
sf_status sf_dir_lock(const char *dir, int *fd);
void sf_dir_unlock(int *fd);
/* 1 when another process holds DIR/.segflux.lock (a run is writing DIR now); *pid (may be
 * NULL) is then the pid it recorded, 0 if unknown. 0 when DIR has no lock file or it is free. */
int sf_dir_lock_held(const char *dir, long *pid);
/* Remove the temporaries NAME.tmp.PID.SEQ in DIR (not below) whose PID is no live process:
 * the leftovers of a killed run. *nremoved (may be NULL) counts them. */
sf_status sf_afile_clean_dir(const char *dir, int *nremoved);
/* Physical memory of the machine in bytes (0 when unknown). */
double sf_phys_mem_bytes(void);

#endif

/* What every INI reader checks before iniparser sees the file (issue 13 item 15), kept apart
 * from the readers so that it survives a change of INI layer:
 *   - a directory is refused as such (fopen succeeds on one and iniparser then returns an
 *     empty dictionary: "no [species] section" and the like);
 *   - a NUL byte is refused with its line (iniparser stops at it and reports "line too
 *     long");
 *   - a UTF-8 byte-order mark at the start of the file (written by some Windows editors) is
 *     skipped: iniparser 4.1 takes it as part of the first line and refuses that line.
 * sf_ini_load runs these checks, hands iniparser a BOM-less copy when needed (an unnamed
 * temporary file, read through /proc/self/fd) and collects iniparser's own messages, with
 * the temporary's name replaced by the real path. sf_ini_install_error_printer makes iniparser
 * print its messages with control bytes escaped for the readers that call it directly. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "segflux/ini.h"

static const char bom[3] = {'\xef', '\xbb', '\xbf'};

sf_status sf_ini_precheck(const char *path, int *has_bom) {
  if (has_bom) *has_bom = 0;
  SF_CHECK(sf_input_check(path, "configuration"));
  FILE *f = fopen(path, "rb");
  if (!f) return SF_ERROR(SF_EIO, "cannot open configuration '%s': %s", path, strerror(errno));
  char buf[65536];
  size_t n, total = 0;
  long line = 1;
  sf_status st = SF_OK;
  while (st == SF_OK && (n = fread(buf, 1, sizeof buf, f)) > 0) {
    if (total == 0 && n >= 3 && !memcmp(buf, bom, 3) && has_bom) *has_bom = 1;
    for (size_t k = 0; k < n; k++) {
      if (buf[k] == '\n')
        line++;
      else if (buf[k] == 0) {
        st = SF_ERROR(SF_ECONFIG, "%s:%ld: NUL byte in the file (a binary file, or text saved as UTF-16?)", path, line);
        break;
      }
    }
    total += n;
  }
  if (st == SF_OK && ferror(f)) st = SF_ERROR(SF_EIO, "cannot read configuration '%s': %s", path, strerror(errno));
  fclose(f);
  return st;
}

const char *sf_ini_skip_bom(const char *line, int lineno) {
  return lineno == 1 && !memcmp(line, bom, 3) ? line + 3 : line;
}

/* iniparser reports through one process-wide callback that takes no context. The messages of
 * one sf_ini_load go into that call's own buffer, which the callback reaches through a
 * thread-local pointer (set for the duration of the call, so loads on different threads, or a
 * load inside another's error path, do not mix their messages); outside sf_ini_load the
 * callback prints them on stderr as iniparser does, but with the quoted line escaped (for a
 * reader that calls iniparser_load itself). */
#define INI_MSGS_LEN 1024
typedef struct ini_sink {
  char msgs[INI_MSGS_LEN];
} ini_sink;
static _Thread_local ini_sink *ini_current = NULL;

static void ini_vprint_escaped(const char *fmt, va_list ap) {
  char raw[2048], esc[2048];
  vsnprintf(raw, sizeof raw, fmt, ap);
  size_t n = strlen(raw);
  while (n > 0 && raw[n - 1] == '\n') raw[--n] = 0;
  for (char *q = raw; *q; q++)
    if (*q == '\n') *q = ' ';
  sf_str_escape(esc, sizeof esc, raw);
  fprintf(stderr, "%s\n", esc);
}

static int ini_callback(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  ini_sink *sink = ini_current;
  if (sink) {
    const size_t n = strlen(sink->msgs);
    if (n < sizeof sink->msgs - 1) vsnprintf(sink->msgs + n, sizeof sink->msgs - n, fmt, ap);
  } else {
    ini_vprint_escaped(fmt, ap);
  }
  va_end(ap);
  return 0;
}

void sf_ini_install_error_printer(void) {
  iniparser_set_error_callback(ini_callback);
}

/* A copy of path without its first three bytes (the BOM), as an unlinked temporary file. */
static FILE *copy_without_bom(const char *path) {
  FILE *in = fopen(path, "rb"), *out = tmpfile();
  if (!in || !out) {
    if (in) fclose(in);
    if (out) fclose(out);
    return NULL;
  }
  char buf[65536];
  size_t n;
  int ok = fseek(in, 3, SEEK_SET) == 0;
  while (ok && (n = fread(buf, 1, sizeof buf, in)) > 0) ok = fwrite(buf, 1, n, out) == n;
  ok = ok && !ferror(in) && fflush(out) == 0;
  fclose(in);
  if (!ok) {
    fclose(out);
    return NULL;
  }
  return out;
}

/* Replace every occurrence of from in s (capacity n) by to. */
static void replace_all(char *s, size_t n, const char *from, const char *to) {
  char out[INI_MSGS_LEN * 2];
  size_t o = 0;
  const size_t fl = strlen(from), tl = strlen(to);
  for (const char *p = s; *p && o + 1 < sizeof out;) {
    if (fl && !strncmp(p, from, fl) && o + tl + 1 < sizeof out) {
      memcpy(out + o, to, tl);
      o += tl;
      p += fl;
    } else {
      out[o++] = *p++;
    }
  }
  out[o] = 0;
  snprintf(s, n, "%s", out);
}

sf_status sf_ini_load(const char *path, dictionary **d) {
  *d = NULL;
  int has_bom = 0;
  SF_CHECK(sf_ini_precheck(path, &has_bom));
  FILE *copy = NULL;
  char name[64];
  const char *load = path;
  if (has_bom) {
    copy = copy_without_bom(path);
    if (!copy) return SF_ERROR(SF_EIO, "cannot read configuration '%s': %s", path, strerror(errno));
    snprintf(name, sizeof name, "/proc/self/fd/%d", fileno(copy));
    load = name;
  }
  ini_sink sink;
  sink.msgs[0] = 0;
  ini_sink *outer = ini_current;
  ini_current = &sink;
  iniparser_set_error_callback(ini_callback);
  *d = iniparser_load(load);
  ini_current = outer;
  if (copy) fclose(copy);
  if (*d) return SF_OK;
  char msg[INI_MSGS_LEN * 2];
  snprintf(msg, sizeof msg, "%s", sink.msgs);
  if (copy) replace_all(msg, sizeof msg, name, path);
  size_t n = strlen(msg);
  while (n > 0 && (msg[n - 1] == '\n' || msg[n - 1] == ' ')) msg[--n] = 0;
  for (char *q = msg; *q; q++)
    if (*q == '\n') *q = ' ';
  return SF_ERROR(SF_ECONFIG, "%s: not a valid INI file: %s", path, msg[0] ? msg : "parse error");
}

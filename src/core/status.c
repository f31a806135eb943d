/* Error recording for segflux (GSL_ERROR-style): a status code plus a thread-local message
 * and the source location that detected the error. The first message of a failure chain is
 * kept, so the root cause reaches the user, not a caller's generic wrapper. Messages quote
 * input (values, keys, paths), so they are stored with control bytes escaped
 * (sf_str_escape): whoever prints them cannot echo an ESC sequence to a terminal. */
#include "segflux/core.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static _Thread_local char sf_err_msg[2048];
static _Thread_local char sf_err_where[256];
static _Thread_local int sf_err_set;

sf_status sf_error_set(sf_status st, const char *file, int line, const char *fmt, ...) {
  if (sf_err_set) return st;
  char raw[sizeof sf_err_msg];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(raw, sizeof raw, fmt, ap);
  va_end(ap);
  sf_str_escape(sf_err_msg, sizeof sf_err_msg, raw);
  const char *base = strrchr(file, '/');
  snprintf(sf_err_where, sizeof sf_err_where, "%s:%d", base ? base + 1 : file, line);
  sf_err_set = 1;
  return st;
}

const char *sf_error_message(void) { return sf_err_set ? sf_err_msg : "no error"; }
const char *sf_error_where(void) { return sf_err_set ? sf_err_where : ""; }
void sf_error_clear(void) {
  sf_err_set = 0;
  sf_err_msg[0] = 0;
  sf_err_where[0] = 0;
}

const char *sf_status_name(sf_status st) {
  switch (st) {
    case SF_OK: return "ok";
    case SF_ENOMEM: return "out of memory";
    case SF_EINVAL: return "invalid value";
    case SF_ECONFIG: return "configuration error";
    case SF_EIO: return "i/o error";
    case SF_EFORMAT: return "format error";
    case SF_EPHYSICS: return "health check failed";
    case SF_EINTERRUPT: return "interrupted";
    case SF_ENUMERIC: return "numerical failure";
  }
  return "unknown";
}

/* Input hygiene shared by every reader and by the final error message (issue 13 item 15).
 *
 * sf_str_escape copies a message with the bytes a terminal would interpret escaped: control
 * characters (C0, DEL and the C1 range U+0080..U+009F) and bytes that are not valid UTF-8
 * become \n, \r, \t or \xNN, so an ESC sequence quoted from a hostile file is shown, not
 * executed. Valid UTF-8 text (units such as "µm", "°") passes unchanged.
 *
 * sf_input_check refuses a directory given where a file is read (fopen succeeds on one, and
 * the reader then fails with a misleading message such as "no [species] section" or "out of
 * memory"). A missing file is left to the caller's fopen and its strerror. */
#define _POSIX_C_SOURCE 200809L
#include "segflux/core.h"

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

/* Length of the valid UTF-8 sequence at s (2 to 4), 0 if there is none. Overlong forms,
 * surrogates and code points above U+10FFFF are not valid. */
static size_t utf8_len(const unsigned char *s) {
  const unsigned char c = s[0];
  size_t n;
  unsigned cp;
  if (c >= 0xc2 && c <= 0xdf)
    n = 2, cp = c & 0x1fu;
  else if (c >= 0xe0 && c <= 0xef)
    n = 3, cp = c & 0x0fu;
  else if (c >= 0xf0 && c <= 0xf4)
    n = 4, cp = c & 0x07u;
  else
    return 0;
  for (size_t k = 1; k < n; k++) {
    if ((s[k] & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (s[k] & 0x3fu);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10ffff)) || (cp >= 0xd800 && cp <= 0xdfff)) return 0;
  if (cp >= 0x80 && cp <= 0x9f) return 0; /* C1 controls (CSI is U+009B) */
  return n;
}

size_t sf_str_escape(char *dst, size_t n, const char *src) {
  size_t o = 0;
  const unsigned char *s = (const unsigned char *)src;
  if (n == 0) return 0;
  while (*s) {
    char tmp[8];
    size_t len;
    const char *piece;
    size_t u;
    if (*s >= 0x20 && *s < 0x7f) {
      tmp[0] = (char)*s, tmp[1] = 0, piece = tmp, len = 1, u = 1;
    } else if (*s >= 0x80 && (u = utf8_len(s)) > 0) {
      piece = (const char *)s, len = u;
    } else {
      if (*s == '\n')
        snprintf(tmp, sizeof tmp, "\\n");
      else if (*s == '\r')
        snprintf(tmp, sizeof tmp, "\\r");
      else if (*s == '\t')
        snprintf(tmp, sizeof tmp, "\\t");
      else
        snprintf(tmp, sizeof tmp, "\\x%02x", (unsigned)*s);
      piece = tmp, len = strlen(tmp), u = 1;
    }
    if (o + len >= n) break; /* truncated at a whole character or escape */
    memcpy(dst + o, piece, len);
    o += len;
    s += u;
  }
  dst[o] = 0;
  return o;
}

int sf_str_needs_escape(const char *src) {
  for (const unsigned char *s = (const unsigned char *)src; *s;) {
    size_t u;
    if (*s >= 0x20 && *s < 0x7f)
      s++;
    else if (*s >= 0x80 && (u = utf8_len(s)) > 0)
      s += u;
    else
      return 1;
  }
  return 0;
}

sf_status sf_input_check(const char *path, const char *what) {
  struct stat sb;
  if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode))
    return SF_ERROR(SF_EIO, "cannot read %s '%s': is a directory", what, path);
  return SF_OK;
}

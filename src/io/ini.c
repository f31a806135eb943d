/* INI helpers shared by every segflux configuration reader (src/io/config.c for `segflux run`,
 * src/continuum/ads_config.c for `segflux continuum`). iniparser keeps no line numbers, so an
 * error message locates the key itself: the file is scanned for the "[section]" header and
 * then for the "key =" (or "key :") line inside that section. */
#define _POSIX_C_SOURCE 200809L
#include "segflux/ini.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

int sf_ini_locate(const char *path, const char *sec, const char *key) {
  FILE *f = fopen(path, "r");
  if (!f) return 0;
  char line[4096];
  int ln = 0, in = 0, found = 0;
  const size_t klen = key ? strlen(key) : 0;
  while (fgets(line, sizeof line, f)) {
    ln++;
    char *s = line + (sf_ini_skip_bom(line, ln) - line);
    while (isspace((unsigned char)*s)) s++;
    if (*s == '[') {
      char *e = strchr(s, ']');
      if (!e) continue;
      *e = 0;
      char *name = s + 1;
      while (isspace((unsigned char)*name)) name++;
      size_t nl = strlen(name);
      while (nl > 0 && isspace((unsigned char)name[nl - 1])) name[--nl] = 0;
      in = strcasecmp(name, sec) == 0;
      if (in && !key) {
        found = ln;
        break;
      }
      continue;
    }
    if (!in || !key) continue;
    if (strncasecmp(s, key, klen) == 0) {
      const char *t = s + klen;
      while (*t == ' ' || *t == '\t') t++;
      if (*t == '=' || *t == ':') {
        found = ln;
        break;
      }
    }
  }
  fclose(f);
  return found;
}

sf_status sf_ini_error(const char *path, const char *sec, const char *key, const char *msg) {
  int ln = sf_ini_locate(path, sec, key);
  if (!ln && key) ln = sf_ini_locate(path, sec, NULL);
  char where[32] = "";
  if (ln) snprintf(where, sizeof where, ":%d", ln);
  if (key) return SF_ERROR(SF_ECONFIG, "%s%s: [%s] %s: %s", path, where, sec, key, msg);
  return SF_ERROR(SF_ECONFIG, "%s%s: [%s]: %s", path, where, sec, msg);
}

sf_status sf_ini_check_keys(const dictionary *d, const char *path, const char *sec, const char *const *schema) {
  const int nk = iniparser_getsecnkeys(d, sec);
  const char **keys = calloc((size_t)nk + 1, sizeof *keys);
  if (!keys) return SF_ERROR(SF_ENOMEM, "out of memory");
  iniparser_getseckeys(d, sec, keys);
  sf_status st = SF_OK;
  for (int k = 0; k < nk && st == SF_OK; k++) {
    const char *key = strchr(keys[k], ':');
    key = key ? key + 1 : keys[k];
    int ok = 0;
    for (const char *const *q = schema; *q; q++)
      if (!strcasecmp(*q, key)) ok = 1;
    if (ok) continue;
    char msg[768] = "unknown key (this section accepts: ";
    for (const char *const *q = schema; *q; q++) {
      strncat(msg, *q, sizeof msg - strlen(msg) - 4);
      if (q[1]) strncat(msg, ", ", sizeof msg - strlen(msg) - 2);
    }
    strncat(msg, ")", sizeof msg - strlen(msg) - 1);
    char kc[256];
    snprintf(kc, sizeof kc, "%s", key);
    st = sf_ini_error(path, sec, kc, msg);
  }
  free(keys);
  return st;
}

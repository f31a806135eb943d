/* The physically meaningful part of a `segflux run` configuration, for the checkpoint: a run
 * resumed with a changed box, species, contact law, feed or time step would continue
 * silently from a state that no longer matches it (particles outside a narrower box, a feed
 * at another rate), so the checkpoint stores this text with its hash and a resume compares.
 *
 * The text is every "section:key = value" line of the configuration in file order (iniparser
 * lower-cases names and trims values), except the keys that only say how long to run or what
 * to write or how to schedule the same arithmetic: all of [output], [run] steps, time, threads,
 * fuse (the same bits either way), health_every and max_overlap, and [heap] t_end and
 * t_after_steady (a resumed run may be given more time). The hash is 64-bit
 * FNV-1a of the text. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>

#include "segflux/ini.h"
#include "segflux/io.h"

static int run_length_key(const char *sec, const char *key) {
  static const char *const run_keys[] = {"steps", "time", "threads", "fuse", "health_every", "max_overlap", NULL};
  if (!strcmp(sec, "output")) return 1;
  if (!strcmp(sec, "run"))
    for (const char *const *k = run_keys; *k; k++)
      if (!strcmp(key, *k)) return 1;
  if (!strcmp(sec, "heap") && (!strcmp(key, "t_end") || !strcmp(key, "t_after_steady"))) return 1;
  return 0;
}

sf_status sf_config_physics(const char *path, char **out) {
  *out = NULL;
  sf_ini c;
  SF_CHECK(sf_ini_open(&c, path));
  size_t cap = 4096, len = 0;
  char *text = malloc(cap);
  sf_status st = text ? SF_OK : SF_ERROR(SF_ENOMEM, "out of memory");
  if (text) text[0] = 0;
  const int nsec = iniparser_getnsec(c.d);
  for (int s = 0; s < nsec && st == SF_OK; s++) {
    const char *sec = iniparser_getsecname(c.d, s);
    const int nk = iniparser_getsecnkeys(c.d, sec);
    const char **keys = calloc((size_t)nk + 1, sizeof *keys);
    if (!keys) {
      st = SF_ERROR(SF_ENOMEM, "out of memory");
      break;
    }
    iniparser_getseckeys(c.d, sec, keys);
    for (int k = 0; k < nk && st == SF_OK; k++) {
      const char *key = strchr(keys[k], ':');
      key = key ? key + 1 : keys[k];
      if (run_length_key(sec, key)) continue;
      const char *v = iniparser_getstring(c.d, keys[k], "");
      const size_t need = strlen(keys[k]) + strlen(v) + 8;
      if (len + need >= cap) {
        while (len + need >= cap) cap *= 2;
        char *t = realloc(text, cap);
        if (!t) {
          st = SF_ERROR(SF_ENOMEM, "out of memory");
          break;
        }
        text = t;
      }
      len += (size_t)snprintf(text + len, cap - len, "%s = %s\n", keys[k], v);
    }
    free(keys);
  }
  sf_ini_close(&c);
  if (st != SF_OK) {
    free(text);
    return st;
  }
  *out = text;
  return SF_OK;
}

uint64_t sf_config_hash(const char *text) {
  uint64_t h = 1469598103934665603ull;
  for (const unsigned char *p = (const unsigned char *)text; *p; p++) {
    h ^= *p;
    h *= 1099511628211ull;
  }
  return h;
}

/* The value of "name = " in a physics text, NULL when absent; *len its length. */
static const char *lookup(const char *text, const char *name, size_t nlen, size_t *len) {
  for (const char *l = text; *l;) {
    const char *e = strchr(l, '\n');
    const size_t ll = e ? (size_t)(e - l) : strlen(l);
    if (ll > nlen + 3 && !strncmp(l, name, nlen) && !strncmp(l + nlen, " = ", 3)) {
      *len = ll - nlen - 3;
      return l + nlen + 3;
    }
    l += ll + (e ? 1 : 0);
  }
  return NULL;
}

/* Append "[sec] key (was 'a', now 'b')" for every key of `from` that differs in `to`. */
static void diff_into(const char *from, const char *to, int reverse, char *msg, size_t n, int *count) {
  for (const char *l = from; *l;) {
    const char *e = strchr(l, '\n');
    const size_t ll = e ? (size_t)(e - l) : strlen(l);
    const char *eq = strstr(l, " = ");
    if (eq && (size_t)(eq - l) < ll) {
      const size_t nlen = (size_t)(eq - l);
      const char *v = eq + 3;
      const size_t vlen = ll - nlen - 3;
      size_t olen = 0;
      const char *o = lookup(to, l, nlen, &olen);
      const int differs = !o || olen != vlen || strncmp(o, v, vlen) != 0;
      if (differs && !(reverse && o)) { /* changed keys are listed once, from the old side */
        const char *colon = memchr(l, ':', nlen);
        const size_t sl = colon ? (size_t)(colon - l) : 0;
        const size_t used = strlen(msg);
        const char *was = reverse ? "(absent)" : NULL;
        if (used + 1 < n) {
          if (reverse)
            snprintf(msg + used, n - used, "%s[%.*s] %.*s (was %s, now '%.*s')", *count ? ", " : "", (int)sl, l,
                     (int)(nlen - sl - 1), l + sl + 1, was, (int)vlen, v);
          else if (o)
            snprintf(msg + used, n - used, "%s[%.*s] %.*s (was '%.*s', now '%.*s')", *count ? ", " : "", (int)sl, l,
                     (int)(nlen - sl - 1), l + sl + 1, (int)vlen, v, (int)olen, o);
          else
            snprintf(msg + used, n - used, "%s[%.*s] %.*s (was '%.*s', now absent)", *count ? ", " : "", (int)sl, l,
                     (int)(nlen - sl - 1), l + sl + 1, (int)vlen, v);
        }
        (*count)++;
      }
    }
    l += ll + (e ? 1 : 0);
  }
}

int sf_config_physics_diff(const char *saved, const char *now, char *msg, size_t n) {
  int count = 0;
  if (n) msg[0] = 0;
  diff_into(saved, now, 0, msg, n, &count);
  diff_into(now, saved, 1, msg, n, &count);
  return count;
}

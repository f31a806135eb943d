/* segflux's one INI layer (src/io/ini.c), used by every configuration reader: `segflux run`
 * (src/io/config.c and the scenario sections such as src/heap/heap_config.c), `segflux
 * continuum` (src/continuum/ads_config.c) and `segflux sweep` (apps/segflux/cmd_sweep.c).
 *
 * iniparser keeps no line numbers, so an error locates its key in the file itself. Every
 * error reads "FILE:LINE: [section] key: expected ..., got ...". */
#ifndef SEGFLUX_INI_H
#define SEGFLUX_INI_H

#include <stddef.h>

#include <iniparser.h>

#include "segflux/core.h"

/* An open configuration: its path (for messages) and iniparser's dictionary. */
typedef struct sf_ini {
  const char *path;
  dictionary *d;
} sf_ini;

/* Line of "key = ..." inside "[sec]" of the file (case-insensitive); with key NULL the line
 * of the section header; 0 when not found. */
int sf_ini_locate(const char *path, const char *sec, const char *key);
/* Record SF_ECONFIG "PATH:LINE: [sec] key: msg" (or "PATH:LINE: [sec]: msg" without a key);
 * the line is located with sf_ini_locate, falling back to the section header. */
sf_status sf_ini_error(const char *path, const char *sec, const char *key, const char *msg);
/* The same with a printf format. */
sf_status sf_ini_errf(const sf_ini *c, const char *sec, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* Check every key of section sec against the NULL-terminated list (case-insensitive);
 * an unknown key is an SF_ECONFIG error naming the file, line, key and the accepted keys. */
sf_status sf_ini_check_keys(const dictionary *d, const char *path, const char *sec, const char *const *schema);

/* The raw value of sec:key (key matched case-insensitively), NULL when absent. */
const char *sf_ini_get(const sf_ini *c, const char *sec, const char *key);
/* Parse n numbers separated by spaces or commas; 1 on success. */
int sf_ini_parse_nums(const char *s, double *v, int n);

/* Value ranges of sf_ini_num. */
typedef enum sf_ini_range {
  SF_INI_ANY,        /* any finite number */
  SF_INI_POS,        /* > 0 */
  SF_INI_NONNEG,     /* >= 0 */
  SF_INI_UNIT_OC,    /* (0, 1] */
  SF_INI_FRAC,       /* [0, 1) */
  SF_INI_INT_POS,    /* integer >= 1 */
  SF_INI_INT_NONNEG, /* integer >= 0 */
} sf_ini_range;

/* Optional number in range r: *out keeps its default when the key is absent. */
sf_status sf_ini_num(const sf_ini *c, const char *sec, const char *key, sf_ini_range r, double *out);
/* Required number in range r. */
sf_status sf_ini_need_num(const sf_ini *c, const char *sec, const char *key, sf_ini_range r, double *out);
/* Three numbers "x y z"; required or optional. */
sf_status sf_ini_vec(const sf_ini *c, const char *sec, const char *key, int required, double v[3]);
/* true/yes/on/1 or false/no/off/0. */
sf_status sf_ini_bool(const sf_ini *c, const char *sec, const char *key, int *out);
/* A string of at most n-1 characters. */
sf_status sf_ini_str(const sf_ini *c, const char *sec, const char *key, char *out, size_t n);
/* A length > 0 with an optional unit: m (bare number), cm, mm, or dl / d (multiples of dref). */
sf_status sf_ini_len(const sf_ini *c, const char *sec, const char *key, double dref, int required, double *out);
/* A required 2D flow rate > 0: m2/s (bare number), cm2/s or mm2/s. */
sf_status sf_ini_rate(const sf_ini *c, const char *sec, const char *key, double *out);

#endif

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

/* An open configuration: its path (for messages), iniparser's dictionary, and the scales of
 * the length units d_l (also written dl or d) and d_s, 0 where a reader has none. */
typedef struct sf_ini {
  const char *path;
  dictionary *d;
  double d_l, d_s;
} sf_ini;

/* Open and parse a configuration. Beyond iniparser it refuses, with FILE:LINE, a key given
 * twice in one section, a key before any [section] and a line that is neither a comment, a
 * [section] nor "key = value". sf_ini_close frees it (NULL-safe). */
sf_status sf_ini_open(sf_ini *c, const char *path);
void sf_ini_close(sf_ini *c);

/* Schema of one kind of section: its keys with type, unit, default and range as documented
 * (docs/config.md and the pages it links; a test checks them against each other) and the
 * reason for the default. A table ends with key NULL. */
typedef enum sf_ini_type {
  SF_INI_T_NUM,  /* number */
  SF_INI_T_INT,  /* integer */
  SF_INI_T_LEN,  /* length with a unit */
  SF_INI_T_RATE, /* 2D flow rate with a unit */
  SF_INI_T_BOOL,
  SF_INI_T_STR,
  SF_INI_T_VEC,  /* three numbers */
  SF_INI_T_WORD, /* one of a list of words */
  SF_INI_T_LIST, /* a list of values */
} sf_ini_type;
typedef struct sf_ini_key {
  const char *key;
  sf_ini_type type;
  const char *unit;   /* as documented, "—" for none */
  const char *def;    /* the default as documented */
  const char *range;  /* the accepted values, in words */
  const char *reason; /* why this default */
  double value;       /* the numeric default in the unit above where a reader uses the table, else NAN */
} sf_ini_key;

/* Refuse any key of section sec that the schema does not list (naming the accepted keys). */
sf_status sf_ini_check_section(const sf_ini *c, const char *sec, const sf_ini_key *schema);
/* The schema entry of key, NULL when absent. */
const sf_ini_key *sf_ini_schema_find(const sf_ini_key *schema, const char *key);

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

/* Input checks before parsing (src/io/ini_input.c). sf_ini_precheck refuses a directory ("is
 * a directory") and a NUL byte (with its line); *has_bom (may be NULL) is set when the file
 * starts with a UTF-8 byte-order mark. sf_ini_load runs the checks and iniparser_load with the
 * BOM skipped; on failure *d is NULL and the message names the file and iniparser's reason.
 * sf_ini_skip_bom returns line past a BOM when lineno is 1, for readers that scan lines. */
sf_status sf_ini_precheck(const char *path, int *has_bom);
sf_status sf_ini_load(const char *path, dictionary **d);
const char *sf_ini_skip_bom(const char *line, int lineno);
/* Make iniparser print its own messages (for readers that call iniparser_load directly) on
 * stderr with control bytes escaped; sf_ini_load puts this printer back after its call. */
void sf_ini_install_error_printer(void);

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
/* An integer in [lo, hi] (checked conversion: "2.5", "1e3" and "abc" are refused). */
sf_status sf_ini_int(const sf_ini *c, const char *sec, const char *key, long long lo, long long hi, long long *out);

/* Quantities "number [unit]" (a bare number is in the first unit listed). */
typedef enum sf_ini_qty {
  SF_INI_Q_LENGTH,  /* m, cm, mm, um, d_l (dl, d), d_s: the last two where the reader has them */
  SF_INI_Q_RATE,    /* 2D flow rate or diffusivity: m2/s, cm2/s, mm2/s (also m^2/s ...) */
  SF_INI_Q_ANGLE,   /* deg, rad (a bare number is in degrees) */
  SF_INI_Q_TIME,    /* s, ms */
  SF_INI_Q_DENSITY, /* kg/m3, g/cm3 (also kg/m^3 ...) */
} sf_ini_qty;
/* Parse s as a quantity of kind k into SI: 1, 0 for a malformed number, -1 for an unknown unit. */
int sf_ini_parse_qty(const sf_ini *c, const char *s, sf_ini_qty k, double *out);
/* The units of k in words ("m, cm, mm or um"). */
const char *sf_ini_qty_units(sf_ini_qty k);

/* A length > 0 (SF_INI_Q_LENGTH), optional unless required. */
sf_status sf_ini_len(const sf_ini *c, const char *sec, const char *key, int required, double *out);
/* A required 2D flow rate > 0 (SF_INI_Q_RATE). */
sf_status sf_ini_rate(const sf_ini *c, const char *sec, const char *key, double *out);

#endif

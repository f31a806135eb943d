/* The option table of a subcommand: one entry per option (name, argument kind, target, help),
 * from which both the parser and the usage text are made, so that the two cannot drift
 * (apps/segflux/options.c). Numbers are converted with full checks: the whole argument must
 * be a number of the expected kind within the entry's range. */
#ifndef SEGFLUX_APP_OPTIONS_H
#define SEGFLUX_APP_OPTIONS_H

#include <stddef.h>
#include <stdio.h>

typedef enum sf_opt_kind {
  SF_OPT_END = 0, /* terminates the table */
  SF_OPT_FLAG,    /* int target set to 1 */
  SF_OPT_CLEAR,   /* int target set to 0 (--no-plot) */
  SF_OPT_STR,     /* const char * target: the argument */
  SF_OPT_INT,     /* int target: a decimal integer in [lo, hi] */
  SF_OPT_LLONG,   /* long long target: a decimal integer in [lo, hi] */
  SF_OPT_NUM,     /* double target: a finite number, in [lo, hi] unless lo == hi == 0 */
  SF_OPT_NUM2,    /* double[2] target: two finite numbers (two arguments) */
  SF_OPT_CHOICE,  /* int target: the index of the argument in choices ("size|density") */
  SF_OPT_FUNC,    /* fn converts the argument into target; 0 refuses it (expects says with what) */
  SF_OPT_HEADING  /* no option: a heading line of the usage text (name is the text) */
} sf_opt_kind;

enum { SF_OPT_OPEN_LO = 1, SF_OPT_OPEN_HI = 2 }; /* open ends of an SF_OPT_NUM range */

typedef int (*sf_opt_fn)(const char *arg, void *target);

typedef struct sf_opt {
  const char *name; /* "--steps" (SF_OPT_HEADING: the heading) */
  sf_opt_kind kind;
  void *target;
  const char *arg;     /* the argument in the usage ("N"); NULL for flags */
  const char *help;    /* usage text ('\n' continues it); NULL: listed in an earlier entry's label */
  const char *label;   /* usage label when not "NAME ARG" (several options on one line) */
  double lo, hi;       /* range of INT, LLONG and NUM */
  int open;            /* SF_OPT_OPEN_* for NUM */
  const char *choices; /* CHOICE: alternatives separated by '|' */
  sf_opt_fn fn;        /* FUNC */
  const char *expects; /* what a refused argument should have been; NULL: made from kind and range */
  int *seen;           /* set to 1 when the option is given (may be NULL) */
} sf_opt;

typedef struct sf_opt_cmd {
  const char *name;        /* "run", "sweep": errors read "segflux NAME: error: ..." */
  const char *synopsis;    /* the "usage: ..." lines */
  const char *description; /* the paragraph after them (may be NULL) */
  const char *footer;      /* text after the options (may be NULL) */
  int width;               /* width of the label column */
  int max_pos;             /* most positional arguments (< 0: any number) */
  const char *pos_name;    /* what they are, for "more than one CONFIG given" */
  const sf_opt *opts;
} sf_opt_cmd;

#define SF_OPT_CONTINUE (-1)

/* Parse argv[1..argc-1] (argv[0] is the subcommand) against the table: options set their
 * targets, the other arguments (and a lone "-") are stored in pos (room for argc entries) and
 * counted in *npos. --help and -h print the usage on stdout and return 0; an unknown option,
 * a missing or malformed value or too many positional arguments print one error line and
 * return 2. SF_OPT_CONTINUE when the command should go on. Makes c->name the command that
 * sf_app_fail reports. */
int sf_opt_parse(const sf_opt_cmd *c, int argc, char **argv, const char **pos, int *npos);

/* The usage text made from the table. */
void sf_opt_usage(const sf_opt_cmd *c, FILE *out);

#endif

/* Option tables of the subcommands (options.h): the one parser of `segflux CMD ARGS` and the
 * usage text made from the same table.
 *
 * Parsing walks argv once, left to right. An argument that starts with '-' (other than "-"
 * alone) must name an entry of the table; its value, if it takes one, is the next argument
 * (two for SF_OPT_NUM2) and is converted with strtol/strtod, refused unless the whole text is
 * one number of the right kind and inside the entry's range (so "--steps 1e3", "--steps abc",
 * "--threads -1" and "--threads 99999999999" are errors, not 1, 0, -1 and a wrapped int).
 * Every error is one line "segflux CMD: error: ... (try 'segflux CMD --help')", exit status 2.
 *
 * The usage is the synopsis, the description, then one line per entry: "  LABEL  HELP" with the
 * help in a column after labels c->width wide, continued lines indented to it, a label wider
 * than the column on a line of its own, headings as they are. */
#include "options.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"

/* The text after "expects" when an argument is refused. */
static void expects_text(const sf_opt *o, char *buf, size_t n) {
  if (o->expects) {
    snprintf(buf, n, "%s", o->expects);
    return;
  }
  switch (o->kind) {
    case SF_OPT_INT:
    case SF_OPT_LLONG:
      if (o->hi >= 1e12)
        snprintf(buf, n, "an integer >= %.0f", o->lo); /* a bound nobody reaches */
      else
        snprintf(buf, n, "an integer in [%.0f, %.0f]", o->lo, o->hi);
      return;
    case SF_OPT_NUM:
      if (o->lo == 0 && o->hi == 0)
        snprintf(buf, n, "a number");
      else if (isinf(o->hi))
        snprintf(buf, n, "a number %s %g", o->open & SF_OPT_OPEN_LO ? ">" : ">=", o->lo);
      else
        snprintf(buf, n, "a number in %c%g, %g%c", o->open & SF_OPT_OPEN_LO ? '(' : '[', o->lo, o->hi,
                 o->open & SF_OPT_OPEN_HI ? ')' : ']');
      return;
    case SF_OPT_NUM2:
      snprintf(buf, n, "two numbers");
      return;
    case SF_OPT_CHOICE: {
      /* "a|b|c" -> "a, b or c" */
      size_t o2 = 0;
      const char *s = o->choices;
      int left = 1;
      for (const char *p = s; *p; p++) left += *p == '|';
      for (const char *p = s; *p && o2 + 8 < n; p++) {
        if (*p != '|') {
          buf[o2++] = *p;
          continue;
        }
        left--;
        const char *sep = left == 1 ? " or " : ", ";
        for (const char *q = sep; *q && o2 + 1 < n; q++) buf[o2++] = *q;
      }
      buf[o2] = 0;
      return;
    }
    default:
      snprintf(buf, n, "a value");
      return;
  }
}

static int parse_ll(const char *s, long long lo, long long hi, long long *v) {
  char *e;
  errno = 0;
  if (!*s || *s == ' ' || *s == '\t') return 0;
  const long long x = strtoll(s, &e, 10);
  if (e == s || *e || errno == ERANGE || x < lo || x > hi) return 0;
  *v = x;
  return 1;
}

static int parse_dbl(const char *s, double *v) {
  char *e;
  errno = 0;
  if (!*s || *s == ' ' || *s == '\t') return 0;
  const double x = strtod(s, &e);
  if (e == s || *e || errno == ERANGE || !isfinite(x)) return 0;
  *v = x;
  return 1;
}

static int in_range(const sf_opt *o, double v) {
  if (o->lo == 0 && o->hi == 0) return 1;
  const int lo_ok = o->open & SF_OPT_OPEN_LO ? v > o->lo : v >= o->lo;
  const int hi_ok = o->open & SF_OPT_OPEN_HI ? v < o->hi : v <= o->hi;
  return lo_ok && hi_ok;
}

static int choice_index(const char *choices, const char *arg) {
  const size_t al = strlen(arg);
  int k = 0;
  for (const char *p = choices; p; k++) {
    const char *bar = strchr(p, '|');
    const size_t len = bar ? (size_t)(bar - p) : strlen(p);
    if (len == al && !strncmp(p, arg, len)) return k;
    p = bar ? bar + 1 : NULL;
  }
  return -1;
}

/* Convert the value(s) of o; 1 on success. */
static int convert(const sf_opt *o, char **val) {
  long long ll;
  double d, d2;
  switch (o->kind) {
    case SF_OPT_STR:
      *(const char **)o->target = val[0];
      return 1;
    case SF_OPT_INT:
      if (!parse_ll(val[0], (long long)o->lo, (long long)o->hi, &ll)) return 0;
      *(int *)o->target = (int)ll;
      return 1;
    case SF_OPT_LLONG:
      if (!parse_ll(val[0], (long long)o->lo, (long long)o->hi, &ll)) return 0;
      *(long long *)o->target = ll;
      return 1;
    case SF_OPT_NUM:
      if (!parse_dbl(val[0], &d) || !in_range(o, d)) return 0;
      *(double *)o->target = d;
      return 1;
    case SF_OPT_NUM2:
      if (!parse_dbl(val[0], &d) || !parse_dbl(val[1], &d2)) return 0;
      ((double *)o->target)[0] = d;
      ((double *)o->target)[1] = d2;
      return 1;
    case SF_OPT_CHOICE: {
      const int k = choice_index(o->choices, val[0]);
      if (k < 0) return 0;
      *(int *)o->target = k;
      return 1;
    }
    case SF_OPT_FUNC:
      return o->fn(val[0], o->target);
    default:
      return 0;
  }
}

static int nvalues(const sf_opt *o) {
  return o->kind == SF_OPT_FLAG || o->kind == SF_OPT_CLEAR ? 0 : o->kind == SF_OPT_NUM2 ? 2 : 1;
}

static const sf_opt *find(const sf_opt_cmd *c, const char *name) {
  for (const sf_opt *o = c->opts; o->kind != SF_OPT_END; o++)
    if (o->kind != SF_OPT_HEADING && !strcmp(o->name, name)) return o;
  return NULL;
}

int sf_opt_parse(const sf_opt_cmd *c, int argc, char **argv, const char **pos, int *npos) {
  sf_app_set_command(c->name);
  *npos = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (a[0] != '-' || !a[1]) {
      if (c->max_pos == 0) return sf_app_usage_error("unexpected argument '%s'", a);
      if (c->max_pos > 0 && *npos >= c->max_pos)
        return sf_app_usage_error("more than one %s given ('%s')", c->pos_name ? c->pos_name : "argument", a);
      pos[(*npos)++] = a;
      continue;
    }
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      sf_opt_usage(c, stdout);
      return 0;
    }
    const sf_opt *o = find(c, a);
    if (!o) return sf_app_usage_error("unknown option '%s'", a);
    const int nv = nvalues(o);
    if (i + nv >= argc) {
      if (nv == 2) return sf_app_usage_error("%s needs two values (%s)", a, o->arg ? o->arg : "A B");
      return sf_app_usage_error("%s needs a value (%s)", a, o->arg ? o->arg : "VALUE");
    }
    if (o->kind == SF_OPT_FLAG)
      *(int *)o->target = 1;
    else if (o->kind == SF_OPT_CLEAR)
      *(int *)o->target = 0;
    else if (!convert(o, argv + i + 1)) {
      char want[256];
      expects_text(o, want, sizeof want);
      if (nv == 2) return sf_app_usage_error("%s expects %s, got '%s %s'", a, want, argv[i + 1], argv[i + 2]);
      return sf_app_usage_error("%s expects %s, got '%s'", a, want, argv[i + 1]);
    }
    if (o->seen) *o->seen = 1;
    i += nv;
  }
  return SF_OPT_CONTINUE;
}

/* One entry of the usage: the label, then the help in its column, continued lines indented. */
static void usage_entry(const sf_opt_cmd *c, const sf_opt *o, FILE *out) {
  char label[256];
  if (o->label)
    snprintf(label, sizeof label, "%s", o->label);
  else if (o->arg)
    snprintf(label, sizeof label, "%s %s", o->name, o->arg);
  else
    snprintf(label, sizeof label, "%s", o->name);
  const int w = c->width;
  if ((int)strlen(label) > w)
    fprintf(out, "  %s\n%*s", label, w + 4, "");
  else
    fprintf(out, "  %-*s  ", w, label);
  for (const char *p = o->help; *p; p++) {
    fputc(*p, out);
    if (*p == '\n' && p[1]) fprintf(out, "%*s", w + 4, "");
  }
  fputc('\n', out);
}

void sf_opt_usage(const sf_opt_cmd *c, FILE *out) {
  fputs(c->synopsis, out);
  if (c->description) fprintf(out, "\n%s", c->description);
  fputc('\n', out);
  for (const sf_opt *o = c->opts; o->kind != SF_OPT_END; o++) {
    if (o->kind == SF_OPT_HEADING)
      fprintf(out, "%s\n", o->name);
    else if (o->help)
      usage_entry(c, o, out);
  }
  if (c->footer) fputs(c->footer, out);
}

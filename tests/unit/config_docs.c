/* docs/config.md and docs/heap.md against the configuration schema (src/io/config.c,
 * src/heap/heap_config.c): every key a section accepts is documented in that section's
 * table and every documented key is accepted, with the same default (issue 11 item 2).
 *
 * A table row "| a, b | unit | d1, d2 | ..." documents keys a and b with defaults d1 and d2
 * (or one default for all of them when the cell has no matching list). */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "segflux/heap.h"
#include "segflux/ini.h"
#include "segflux/io.h"
#include "sf_test.h"

#define MAXDOC 64
typedef struct doc_key {
  char key[64], def[256];
} doc_key;

static void trim(char *s) {
  size_t n = strlen(s);
  while (n > 0 && isspace((unsigned char)s[n - 1])) s[--n] = 0;
  size_t k = 0;
  while (isspace((unsigned char)s[k])) k++;
  memmove(s, s + k, strlen(s + k) + 1);
}

/* Split s at ", " into at most max parts (in place). */
static int split(char *s, char **part, int max) {
  int n = 0;
  char *p = s;
  while (n < max) {
    part[n++] = p;
    char *c = strstr(p, ", ");
    if (!c) break;
    *c = 0;
    p = c + 2;
  }
  for (int k = 0; k < n; k++) trim(part[k]);
  return n;
}

/* The keys of the first table after the heading that starts with `heading`. */
static int read_table(const char *path, const char *heading, doc_key *out) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  char line[2048];
  int in = 0, n = 0, rows = 0;
  while (fgets(line, sizeof line, f)) {
    if (!strncmp(line, "## ", 3)) {
      if (in) break;
      in = !strncmp(line + 3, heading, strlen(heading));
      continue;
    }
    if (!in || line[0] != '|') {
      if (in && rows > 0) break; /* the table ended */
      continue;
    }
    rows++;
    if (rows <= 2) continue; /* header and |---| */
    char *cell[8];
    int nc = 0;
    for (char *p = line + 1; nc < 8;) {
      char *bar = strchr(p, '|');
      if (!bar) break;
      *bar = 0;
      cell[nc++] = p;
      p = bar + 1;
    }
    if (nc < 3) continue;
    trim(cell[0]);
    trim(cell[2]);
    char *keys[8], *defs[8];
    const int nk = split(cell[0], keys, 8);
    const int nd = nk > 1 ? split(cell[2], defs, 8) : 1;
    if (nk == 1) defs[0] = cell[2];
    for (int k = 0; k < nk && n < MAXDOC; k++) {
      snprintf(out[n].key, sizeof out[n].key, "%s", keys[k]);
      snprintf(out[n].def, sizeof out[n].def, "%s", nd == nk ? defs[k] : defs[0]);
      n++;
    }
  }
  fclose(f);
  return n;
}

static void check_section(const char *doc, const char *heading, const char *name, const sf_ini_key *schema) {
  doc_key dk[MAXDOC];
  const int n = read_table(doc, heading, dk);
  char nm[512];
  snprintf(nm, sizeof nm, "%s: the table of '%s' is found", name, heading);
  sf_test(n > 0, nm, "%d rows in %s", n, doc);
  for (const sf_ini_key *k = schema; k->key; k++) {
    int found = -1;
    for (int i = 0; i < n; i++)
      if (!strcasecmp(dk[i].key, k->key)) found = i;
    snprintf(nm, sizeof nm, "[%s] %s is documented", name, k->key);
    sf_test(found >= 0, nm, "not in the table of '%s' in %s", heading, doc);
    if (found < 0) continue;
    snprintf(nm, sizeof nm, "[%s] %s: the documented default is the schema's", name, k->key);
    sf_test(!strcmp(dk[found].def, k->def), nm, "docs '%s', schema '%s'", dk[found].def, k->def);
  }
  for (int i = 0; i < n; i++) {
    snprintf(nm, sizeof nm, "[%s] documented key %.64s is accepted", name, dk[i].key);
    sf_test(sf_ini_schema_find(schema, dk[i].key) != NULL, nm, "not in the schema");
  }
}

int main(void) {
  const char *src = getenv("SEGFLUX_SOURCE_DIR");
  SF_TEST_REQUIRE(src != NULL, "SEGFLUX_SOURCE_DIR is set");
  char config[1024], heap[1024];
  snprintf(config, sizeof config, "%s/docs/config.md", src);
  snprintf(heap, sizeof heap, "%s/docs/heap.md", src);
  const struct {
    const char *heading, *sec;
  } secs[] = {{"[domain]", "domain"},     {"[gravity]", "gravity"}, {"[contact] ", "contact"},
              {"[species.", "species.x"}, {"[wall.", "wall.x"},     {"[particles]", "particles"},
              {"[run]", "run"},           {"[output]", "output"}};
  for (size_t k = 0; k < sizeof secs / sizeof secs[0]; k++)
    check_section(config, secs[k].heading, secs[k].sec, sf_config_schema(secs[k].sec));
  check_section(heap, "Keys", "heap", sf_heap_schema());
  sf_test(sf_config_schema("heap") == sf_heap_schema(), "[heap] of `segflux run` is the heap's own schema", "%s", "");
  sf_test(sf_config_schema("nosuch") == NULL, "an unknown section has no schema", "%s", "");
  return sf_test_summary();
}

/* Kinematics of the continuum model measured from a coarse-graining CSV of a DEM run
 * (`segflux continuum CONFIG --from CG.csv`), so that the model uses the flow of the run it is
 * compared with (docs/continuum.md).
 *
 * From the CG file (docs/cg.md schema): q, alpha and c_inlet from its metadata when given;
 * per x-column the flowing-layer depth (bottom of the lowest flowing bin); L = the extent of
 * the columns that flow (the layer runs from the feed to the end wall); delta = the mean depth
 * over the middle 60 % of L (the ends are thinner: the feed impact and the end wall). The DEM
 * deposition profile is c1 in the lowest flowing bin of each column, at x measured from the
 * start of the flowing layer. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/continuum.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define MAXCOL 64

static int split_csv(char *s, char **tok, int max) {
  int n = 0;
  char *p = s;
  while (n < max) {
    tok[n++] = p;
    char *c = strchr(p, ',');
    if (!c) break;
    *c = 0;
    p = c + 1;
  }
  return n;
}

static double meta(const char *line, const char *key) {
  /* "# key = value" */
  size_t k = strlen(key);
  const char *s = line + 1;
  while (*s == ' ') s++;
  if (strncmp(s, key, k) || (s[k] != ' ' && s[k] != '=')) return NAN;
  const char *eq = strchr(s, '=');
  return eq ? strtod(eq + 1, NULL) : NAN;
}

sf_status sf_ads_from_cg(const char *path, sf_ads_params *p, sf_ads_profile *dep) {
  FILE *f = fopen(path, "r");
  if (!f) return SF_ERROR(SF_EIO, "cannot open CG file '%s': %s", path, strerror(errno));
  char line[8192];
  int ln = 0, ncol = 0, cx = -1, cz = -1, cc = -1, cf = -1;
  double q = NAN, alpha = NAN, cin = NAN, bdx = NAN, bdz = NAN;
  size_t cap = 0, nc = 0;
  double *colx = NULL, *colzmin = NULL, *colc = NULL;
  sf_status st = SF_OK;
  while (fgets(line, sizeof line, f)) {
    ln++;
    if (line[0] == '#') {
      double v;
      if (isfinite(v = meta(line, "q"))) q = v;
      if (isfinite(v = meta(line, "alpha_deg"))) alpha = v;
      if (isfinite(v = meta(line, "c_inlet"))) cin = v;
      if (isfinite(v = meta(line, "bin_dx"))) bdx = v;
      if (isfinite(v = meta(line, "bin_dz"))) bdz = v;
      continue;
    }
    line[strcspn(line, "\r\n")] = 0;
    char *tok[MAXCOL];
    if (ncol == 0) {
      ncol = split_csv(line, tok, MAXCOL);
      for (int k = 0; k < ncol; k++) {
        if (!strcmp(tok[k], "x")) cx = k;
        if (!strcmp(tok[k], "z")) cz = k;
        if (!strcmp(tok[k], "c1")) cc = k;
        if (!strcmp(tok[k], "flowing")) cf = k;
      }
      if (cx < 0 || cz < 0 || cc < 0 || cf < 0) {
        st = SF_ERROR(SF_EFORMAT, "%s:%d: not a segflux CG file (needs columns x, z, c1, flowing)", path, ln);
        goto out;
      }
      continue;
    }
    if (!line[0]) continue;
    if (split_csv(line, tok, MAXCOL) != ncol) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: expected %d columns", path, ln, ncol);
      goto out;
    }
    if (strtol(tok[cf], NULL, 10) != 1) continue;
    const double x = strtod(tok[cx], NULL), z = strtod(tok[cz], NULL), c = strtod(tok[cc], NULL);
    if (!isfinite(x) || !isfinite(z)) {
      st = SF_ERROR(SF_EFORMAT, "%s:%d: non-finite x or z in a flowing bin", path, ln);
      goto out;
    }
    if (nc == 0 || colx[nc - 1] != x) {
      if (nc == cap) {
        cap = cap ? 2 * cap : 64;
        double *a = realloc(colx, cap * sizeof *a), *b = a ? realloc(colzmin, cap * sizeof *b) : NULL,
               *d = b ? realloc(colc, cap * sizeof *d) : NULL;
        if (a) colx = a;
        if (b) colzmin = b;
        if (d) colc = d;
        if (!a || !b || !d) {
          st = SF_ERROR(SF_ENOMEM, "out of memory");
          goto out;
        }
      }
      colx[nc] = x;
      colzmin[nc] = z;
      colc[nc] = c;
      nc++;
    } else if (z < colzmin[nc - 1]) {
      colzmin[nc - 1] = z;
      colc[nc - 1] = c;
    }
  }
  if (nc < 3 || !isfinite(bdx) || !isfinite(bdz)) {
    st = SF_ERROR(SF_EFORMAT, "%s: fewer than 3 flowing columns (or no bin_dx/bin_dz metadata): cannot measure the kinematics",
                  path);
    goto out;
  }
  {
    const double x0 = colx[0] - 0.5 * bdx, L = colx[nc - 1] + 0.5 * bdx - x0;
    double sum = 0.0;
    int n = 0;
    for (size_t k = 0; k < nc; k++)
      if (colx[k] >= x0 + 0.2 * L && colx[k] <= x0 + 0.8 * L) {
        sum += -(colzmin[k] - 0.5 * bdz);
        n++;
      }
    if (n == 0)
      for (size_t k = 0; k < nc; k++, n++) sum += -(colzmin[k] - 0.5 * bdz);
    p->L = L;
    p->delta = sum / n;
    if (isfinite(q) && q > 0) p->q = q;
    if (isfinite(alpha)) p->alpha = alpha * M_PI / 180.0;
    if (isfinite(cin) && cin >= 0 && cin <= 1) p->c_inlet = cin;
    if (dep) {
      memset(dep, 0, sizeof *dep);
      dep->x = malloc(nc * sizeof(double));
      dep->c = malloc(nc * sizeof(double));
      if (!dep->x || !dep->c) {
        free(dep->x);
        free(dep->c);
        memset(dep, 0, sizeof *dep);
        st = SF_ERROR(SF_ENOMEM, "out of memory");
        goto out;
      }
      for (size_t k = 0; k < nc; k++) {
        dep->x[k] = colx[k] - x0;
        dep->c[k] = colc[k];
      }
      dep->n = (int)nc;
      snprintf(dep->path, sizeof dep->path, "%s", path);
    }
  }
out:
  free(colx);
  free(colzmin);
  free(colc);
  fclose(f);
  return st;
}

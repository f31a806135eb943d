/* Helpers shared by the continuum tests: a reference heap (the paper's R = 2.2 case at a
 * small grid), temporary directories and files, and recursive removal. Header-only. */
#ifndef SF_CT_UTIL_H
#define SF_CT_UTIL_H

#ifndef _XOPEN_SOURCE
#define _XOPEN_SOURCE 700 /* mkdtemp, nftw: include this header first */
#endif
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/continuum.h"

#define CT_FN static __attribute__((unused))

/* The paper's size-bidisperse heap (models.md sections 2 and 6): R = 2.2, d_s = 2 mm,
 * q = 40 cm^2/s, L = 0.88 m, delta = 20 mm; linear w_p, C_D law; a small grid. */
CT_FN void ct_heap(sf_ads_params *p, int nx, int nz) {
  sf_ads_params_default(p);
  p->L = 0.88;
  p->delta = 0.02;
  p->q = 40e-4;
  p->d_s = 2e-3;
  p->d_l = 4.4e-3;
  p->c_inlet = 0.5;
  p->A_l = 0.29;
  p->B_l = -0.22;
  p->nx = nx;
  p->nz = nz;
}

/* Solve a copy of p (steady or as p->mode says); returns NULL (and prints why) on failure. */
CT_FN sf_ads *ct_solve(const sf_ads_params *p) {
  sf_ads *a = NULL;
  if (sf_ads_create(&a) != SF_OK) return NULL;
  a->par = *p;
  if (sf_ads_setup(a) != SF_OK || sf_ads_solve(a, NULL, NULL) != SF_OK) {
    printf("  solve failed: %s\n", sf_error_message());
    sf_error_clear();
    sf_ads_destroy(&a);
    return NULL;
  }
  return a;
}

CT_FN char *ct_tmpdir(void) {
  static char buf[64];
  const char *base = getenv("TMPDIR");
  snprintf(buf, sizeof buf, "%s/sf_cont_XXXXXX", base && strlen(base) < 32 ? base : "/tmp");
  return mkdtemp(buf);
}

CT_FN int ct_write(const char *dir, const char *name, const char *text, char *path, size_t n) {
  snprintf(path, n, "%s/%s", dir, name);
  FILE *f = fopen(path, "w");
  if (!f) return 0;
  fputs(text, f);
  return fclose(f) == 0;
}

CT_FN int ct_rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw) {
  (void)sb;
  (void)flag;
  (void)ftw;
  return remove(path);
}

CT_FN void ct_rm_rf(const char *dir) {
  if (dir && *dir) nftw(dir, ct_rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

#endif

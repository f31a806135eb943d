/* Synthetic coarse-graining tables for the analysis tests, in the exact schema of `segflux cg`
 * (docs/analysis.md). Each bin gets c_1 from a range that depends on c_inlet (as in a bounded
 * heap, where the inlet concentration sets which concentrations the flowing layer visits),
 * gammadot uniform in [0.5, 20] 1/s, and a relative velocity
 *
 *   v = (w_2 - w_1)/(d_s gammadot) = A + B c_1 + noise,  noise = sigma sqrt(0.25/c_1 + 0.25/c_2) N(0, 1)
 *
 * (the scatter of a species mean grows as its particles in the bin get fewer), so that
 * w_p,2/(d_s gammadot) = c_1 v = A c_1 + B c_1^2 + ... and w_p,1/(d_s gammadot) = -c_2 v: the
 * quadratic model with A_l = A, B_l = B, A_s = A + B, B_s = -B, and c_1 w_p,1 + c_2 w_p,2 = 0
 * exactly, as the coarse-graining guarantees. A fraction of bins are gross outliers with
 * v += U(1, 2) (one-sided, so they bias ordinary least squares). Some rows are not flowing
 * (NaN velocities), some have gammadot below 0.1 1/s, and a few have c_1 = 0 or 1 (the absent
 * species' velocity is NaN). An extra column "T" checks that unknown columns are ignored.
 * Deterministic: GSL's mt19937 with a fixed seed. */
#ifndef AN_SYNTH_H
#define AN_SYNTH_H

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>

typedef struct synth {
  const char *mode; /* "size" or "density" */
  double R, R_D, d_s, c_inlet, q;
  double A, B;          /* truth (rising species) */
  double sigma;         /* noise scale of v */
  double outliers;      /* fraction of gross outliers */
  int nbins;            /* flowing bins */
  unsigned long seed;
  int sl;               /* 1: v from the Savage-Lun model instead of A + B c (sl_p, scale R) */
  double sl_E, sl_MN, sl_kav;
} synth;

/* Optional model hook for Savage-Lun data (set by tests that include analysis.h). */
typedef double (*synth_vfun)(const synth *s, double c1);

static int synth_write(const char *path, const synth *s, synth_vfun vf) {
  FILE *f = fopen(path, "w");
  if (!f) return 0;
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, s->seed);
  const int dens = s->mode[0] == 'd';
  const double d1 = s->d_s, d2 = dens ? s->d_s : s->d_s * s->R;
  fprintf(f, "# segflux-cg 1\n# mode = %s\n# species1 = %s\n# species2 = %s\n", s->mode, dens ? "heavy" : "small",
          dens ? "light" : "large");
  fprintf(f, "# d1 = %.6g\n# d2 = %.6g\n# rho1 = %.6g\n# rho2 = 2500\n# d_s = %.6g\n# R = %.6g\n# R_D = %.6g\n",
          d1, d2, dens ? 2500 * s->R_D : 2500.0, s->d_s, dens ? 1.0 : s->R, dens ? s->R_D : 1.0);
  fprintf(f, "# q = %.6g\n# c_inlet = %.6g\n# bin_dx = %.6g\n# bin_dz = %.6g\n# alpha_deg = 24.5\n# frames = 200\n",
          s->q, s->c_inlet, 3 * d2, 1.25 * d2);
  fprintf(f, "# units = SI (m, s, m/s, 1/s)\n");
  fprintf(f, "x,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2,T\n");
  const double lo = s->c_inlet < 0.35 ? 0.03 : s->c_inlet < 0.65 ? 0.25 : 0.55;
  const double hi = s->c_inlet < 0.35 ? 0.45 : s->c_inlet < 0.65 ? 0.75 : 0.97;
  for (int i = 0; i < s->nbins + s->nbins / 10; i++) {
    const double x = 0.01 * (i % 50), z = -0.002 * (i / 50);
    if (i % 11 == 10) { /* not flowing: velocities undefined */
      fprintf(f, "%.6g,%.6g,0.5,0.5,nan,nan,nan,nan,0,0,0.6,nan,nan,nan,0,200,10,10,1\n", x, z);
      continue;
    }
    double c1 = lo + (hi - lo) * gsl_rng_uniform(r);
    if (i % 97 == 5) c1 = s->c_inlet < 0.5 ? 0.0 : 1.0; /* one species absent */
    const double c2 = 1.0 - c1;
    double gd = 0.5 + 19.5 * gsl_rng_uniform(r);
    if (i % 53 == 7) gd = 0.05; /* below the default threshold */
    const double vt = vf ? vf(s, c1) : s->A + s->B * c1;
    double v = vt;
    if (c1 > 0 && c2 > 0) v += s->sigma * sqrt(0.25 / c1 + 0.25 / c2) * gsl_ran_gaussian(r, 1.0);
    if (gsl_rng_uniform(r) < s->outliers) v += 1.0 + gsl_rng_uniform(r);
    const double sc = s->d_s * gd;
    const double wp2 = c1 > 0 ? c1 * v * sc : 0.0, wp1 = c2 > 0 ? -c2 * v * sc : 0.0;
    const double w = -0.001 * gsl_rng_uniform(r);
    const double u = 0.1 + 0.2 * gsl_rng_uniform(r);
    const int n1 = (int)lround(40 * c1), n2 = (int)lround(40 * c2 / (dens ? 1.0 : s->R * s->R * s->R)) + 1;
    char w1s[32], w2s[32], wp1s[32], wp2s[32];
    if (c1 > 0) {
      snprintf(w1s, sizeof w1s, "%.9g", w + wp1);
      snprintf(wp1s, sizeof wp1s, "%.9g", wp1);
    } else {
      snprintf(w1s, sizeof w1s, "nan");
      snprintf(wp1s, sizeof wp1s, "nan");
    }
    if (c2 > 0) {
      snprintf(w2s, sizeof w2s, "%.9g", w + wp2);
      snprintf(wp2s, sizeof wp2s, "%.9g", wp2);
    } else {
      snprintf(w2s, sizeof w2s, "nan");
      snprintf(wp2s, sizeof wp2s, "nan");
    }
    fprintf(f, "%.6g,%.6g,%.9g,%.9g,%.6g,%.6g,%s,%s,%.6g,%.9g,0.6,%.9g,%s,%s,1,200,%d,%d,1\n", x, z, c1, c2, u, u,
            w1s, w2s, u, w, gd, wp1s, wp2s, n1, n2);
  }
  gsl_rng_free(r);
  return fclose(f) == 0;
}

#endif

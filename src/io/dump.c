/* LAMMPS/LIGGGHTS-compatible "dump custom" frames:
 *   ITEM: TIME / ITEM: TIMESTEP / ITEM: NUMBER OF ATOMS / ITEM: BOX BOUNDS xx yy zz /
 *   ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass
 * with 17 significant digits so a frame round-trips doubles exactly. type = species + 1.
 * Boundary flags are "pp" for periodic axes and "ff" otherwise. One frame per file (the
 * LAMMPS "dump.*.lammpstrj" convention), written to a temporary name and renamed; gzip via
 * zlib when asked. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "segflux/io.h"

typedef struct sink {
  FILE *fp;
  gzFile gz;
} sink;

static int sink_printf(sink *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#include <stdarg.h>
static int sink_printf(sink *s, const char *fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n < 0) return -1;
  if (s->gz) return gzwrite(s->gz, buf, (unsigned)n) == n ? n : -1;
  return fputs(buf, s->fp) >= 0 ? n : -1;
}

sf_status sf_dump_write(const sf_sim *sim, const char *path, int gz) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "wb"));
  sink s = {af.fp, NULL};
  if (gz) {
    s.gz = gzdopen(dup(fileno(af.fp)), "wb6");
    if (!s.gz) {
      sf_afile_abort(&af);
      return SF_ERROR(SF_EIO, "cannot start gzip stream for '%s'", path);
    }
  }
  const sf_particles *p = &sim->p;
  int bad = 0;
  bad |= sink_printf(&s, "ITEM: TIME\n%.17g\nITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%zu\n", sim->time,
                     (long long)sim->step, p->n) < 0;
  bad |= sink_printf(&s, "ITEM: BOX BOUNDS %s %s %s\n", sim->periodic[0] ? "pp" : "ff", sim->periodic[1] ? "pp" : "ff",
                     sim->periodic[2] ? "pp" : "ff") < 0;
  for (int d = 0; d < 3; d++) bad |= sink_printf(&s, "%.17g %.17g\n", sim->lo[d], sim->hi[d]) < 0;
  bad |= sink_printf(&s, "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n") < 0;
  for (size_t i = 0; i < p->n && !bad; i++)
    bad |= sink_printf(&s, "%lld %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
                       (long long)p->id[i], p->species[i] + 1, p->x[i], p->y[i], p->z[i], p->vx[i], p->vy[i],
                       p->vz[i], p->wx[i], p->wy[i], p->wz[i], p->r[i], p->m[i]) < 0;
  if (s.gz && gzclose(s.gz) != Z_OK) bad = 1;
  if (bad) {
    sf_afile_abort(&af);
    return SF_ERROR(SF_EIO, "write error on '%s'", path);
  }
  return sf_afile_commit(&af);
}

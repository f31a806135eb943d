/* Save and restore the in-situ coarse-graining accumulator (`segflux run` with [output]
 * cg_interval), so that a run resumed from its checkpoint goes on averaging where it stopped
 * instead of restarting the average.
 *
 * Format: "SFCGST1\n", the DEM step the state belongs to (int64), the sizes of the grid and
 * of the time-sum record, every scalar of the accumulator, the grid, tsum and samples, then
 * the CRC-32 (zlib) of everything before it and "END\n". Written through sf_afile (temporary
 * file, fsync, rename). A state whose step is not the checkpoint's, whose grid sizes do not
 * match, or whose CRC fails is refused, never half-applied. */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "cg_internal.h"

static const char MAGIC[8] = {'S', 'F', 'C', 'G', 'S', 'T', '1', '\n'};

typedef struct wbuf {
  FILE *f;
  uLong crc;
  int err;
} wbuf;

static void put(wbuf *w, const void *p, size_t n) {
  if (n && fwrite(p, 1, n, w->f) != n) w->err = 1;
  w->crc = crc32(w->crc, p, (uInt)n);
}

typedef struct scal {
  int64_t step;
  int32_t have_grid, ntime;
  sf_cg_grid g;
  double dl, surf_dx, surf_dz, surf_phi_min, flow_frac;
  long frames, skipped, ignored;
  double alpha_mean, alpha_m2, z0_sum, dsum[2], rhosum[2];
  long dcount[2], rhocount[2];
  double t_first, t_last;
} scal;

static void fill(const sf_cg *cg, int64_t step, scal *s) {
  memset(s, 0, sizeof *s);
  s->step = step;
  s->have_grid = cg->have_grid;
  s->ntime = SF_CG_NTIME;
  s->g = cg->g;
  s->dl = cg->dl;
  s->surf_dx = cg->surf_dx;
  s->surf_dz = cg->surf_dz;
  s->surf_phi_min = cg->surf_phi_min;
  s->flow_frac = cg->flow_frac;
  s->frames = cg->frames;
  s->skipped = cg->skipped;
  s->ignored = cg->ignored;
  s->alpha_mean = cg->alpha_mean;
  s->alpha_m2 = cg->alpha_m2;
  s->z0_sum = cg->z0_sum;
  for (int k = 0; k < 2; k++) {
    s->dsum[k] = cg->dsum[k];
    s->rhosum[k] = cg->rhosum[k];
    s->dcount[k] = cg->dcount[k];
    s->rhocount[k] = cg->rhocount[k];
  }
  s->t_first = cg->t_first;
  s->t_last = cg->t_last;
}

sf_status sf_cg_state_write(const sf_cg *cg, const char *path, int64_t step) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "wb"));
  wbuf w = {af.fp, crc32(0L, Z_NULL, 0), 0};
  scal s;
  fill(cg, step, &s);
  put(&w, MAGIC, sizeof MAGIC);
  put(&w, &s, sizeof s);
  if (cg->have_grid) {
    const size_t nb = (size_t)cg->g.nx * (size_t)cg->g.nz;
    put(&w, cg->tsum, nb * SF_CG_NTIME * sizeof(double));
    put(&w, cg->samples, nb * sizeof(long));
  }
  const uint32_t crc = (uint32_t)w.crc;
  if (fwrite(&crc, sizeof crc, 1, af.fp) != 1 || fwrite("END\n", 1, 4, af.fp) != 4) w.err = 1;
  if (w.err) {
    sf_afile_abort(&af);
    return SF_ERROR(SF_EIO, "cannot write the coarse-graining state '%s'", path);
  }
  return sf_afile_commit(&af);
}

sf_status sf_cg_state_read(sf_cg *cg, const char *path, int64_t step) {
  FILE *f = fopen(path, "rb");
  if (!f) return SF_ERROR(SF_EIO, "cannot open the coarse-graining state '%s'", path);
  fseek(f, 0, SEEK_END);
  const long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *buf = len > 0 ? malloc((size_t)len) : NULL;
  sf_status st = SF_OK;
  if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len) st = SF_ERROR(SF_EIO, "cannot read '%s'", path);
  fclose(f);
  const size_t head = sizeof MAGIC + sizeof(scal);
  scal s;
  if (st == SF_OK && ((size_t)len < head + 8 || memcmp(buf, MAGIC, sizeof MAGIC)))
    st = SF_ERROR(SF_EFORMAT, "%s: not a segflux coarse-graining state", path);
  if (st == SF_OK) {
    uint32_t crc;
    memcpy(&crc, buf + len - 8, sizeof crc);
    if (memcmp(buf + len - 4, "END\n", 4) || crc != (uint32_t)crc32(crc32(0L, Z_NULL, 0), buf, (uInt)(len - 8)))
      st = SF_ERROR(SF_EFORMAT, "%s: coarse-graining state truncated or corrupted (CRC mismatch)", path);
  }
  if (st == SF_OK) {
    memcpy(&s, buf + sizeof MAGIC, sizeof s);
    const size_t nb = s.have_grid ? (size_t)s.g.nx * (size_t)s.g.nz : 0;
    if (s.step != step)
      st = SF_ERROR(SF_EFORMAT, "%s: coarse-graining state of step %lld, the checkpoint is at step %lld", path,
                    (long long)s.step, (long long)step);
    else if (s.ntime != SF_CG_NTIME || (size_t)len != head + nb * (SF_CG_NTIME * sizeof(double) + sizeof(long)) + 8)
      st = SF_ERROR(SF_EFORMAT, "%s: coarse-graining state of another layout or size", path);
    else if (cg->have_grid)
      st = SF_ERROR(SF_EINVAL, "coarse-graining state: the accumulator already has frames");
    if (st == SF_OK && nb) {
      double *ts = calloc(nb * SF_CG_NTIME, sizeof(double));
      long *sm = calloc(nb, sizeof(long));
      if (!ts || !sm) {
        free(ts);
        free(sm);
        st = SF_ERROR(SF_ENOMEM, "out of memory");
      } else {
        memcpy(ts, buf + head, nb * SF_CG_NTIME * sizeof(double));
        memcpy(sm, buf + head + nb * SF_CG_NTIME * sizeof(double), nb * sizeof(long));
        cg->tsum = ts;
        cg->samples = sm;
      }
    }
  }
  if (st == SF_OK) {
    cg->have_grid = s.have_grid;
    cg->g = s.g;
    cg->dl = s.dl;
    cg->surf_dx = s.surf_dx;
    cg->surf_dz = s.surf_dz;
    cg->surf_phi_min = s.surf_phi_min;
    cg->flow_frac = s.flow_frac;
    cg->frames = s.frames;
    cg->skipped = s.skipped;
    cg->ignored = s.ignored;
    cg->alpha_mean = s.alpha_mean;
    cg->alpha_m2 = s.alpha_m2;
    cg->z0_sum = s.z0_sum;
    for (int k = 0; k < 2; k++) {
      cg->dsum[k] = s.dsum[k];
      cg->rhosum[k] = s.rhosum[k];
      cg->dcount[k] = s.dcount[k];
      cg->rhocount[k] = s.rhocount[k];
    }
    cg->t_first = s.t_first;
    cg->t_last = s.t_last;
  }
  free(buf);
  return st;
}

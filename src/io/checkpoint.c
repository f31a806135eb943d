/* Checkpoint and restart of a DEM run.
 *
 * A checkpoint holds everything the next steps depend on, so that a resumed run continues
 * bitwise identically to an uninterrupted one: time and counters, the particle arrays in their
 * current (sorted) order including forces and predictor increments, the neighbour and wall
 * lists with their tangential springs and contact flags, the slabs and cell grids of the last
 * build, then the sections of the scenario and the run loop (the heap's feed and surface
 * tracker, src/heap/heap_checkpoint.c), each tagged and written field by field by its owner
 * with the sf_ckw_* primitives below. Parameters (species, contact laws, walls, box) come from the configuration, which
 * the resumed run reads again; the checkpoint records the time step and skin and refuses a
 * configuration that changed them. Format 7 stores the tangential springs in single
 * precision, as they are kept (src/nbr/nbr_checkpoint.c), and no 1/I (computed from 1/m and
 * r); formats 4-6 are still read (their 1/I skipped, their springs rounded to single).
 *
 * Format: the magic "SEGFLUX-CKPT\n", a format version, then length-prefixed blocks; the file
 * ends with the CRC-32 (zlib) of everything before it and the magic "END\n". It is written to
 * a temporary file and renamed, so a crash mid-write leaves the previous checkpoint intact.
 * A truncated or corrupted file fails the CRC or a length check and is refused. */
#define _POSIX_C_SOURCE 200809L
#include "segflux/checkpoint.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "segflux/nbr.h"

#define CK_MAGIC "SEGFLUX-CKPT\n"
#define CK_VERSION 7u
#define CK_VERSION_OLDEST 4u /* format 4: one neighbour skin for all particles */

typedef struct sf_ckw {
  FILE *fp;
  uLong crc;
  int bad;
} ckw;

static void wr(ckw *w, const void *p, size_t n) {
  if (w->bad || n == 0) return;
  if (fwrite(p, 1, n, w->fp) != n) w->bad = 1;
  w->crc = crc32(w->crc, p, (uInt)n);
}
static void wr_u64(ckw *w, uint64_t v) { wr(w, &v, sizeof v); }
static void ck_put(void *w, const void *p, size_t n) { wr(w, p, n); }
static void wr_blk(ckw *w, const void *p, size_t n) {
  wr_u64(w, (uint64_t)n);
  wr(w, p, n);
}

typedef struct sf_ckr {
  const unsigned char *buf;
  size_t n, pos;
  int bad;
} ckr;

static void rd(ckr *r, void *p, size_t n) {
  if (r->bad || n > r->n - r->pos) {
    r->bad = 1;
    memset(p, 0, n);
    return;
  }
  memcpy(p, r->buf + r->pos, n);
  r->pos += n;
}
static uint64_t rd_u64(ckr *r) {
  uint64_t v = 0;
  rd(r, &v, sizeof v);
  return v;
}
/* A block of exactly n bytes into p. */
static void rd_blk(ckr *r, void *p, size_t n) {
  const uint64_t len = rd_u64(r);
  if (len != n) {
    r->bad = 1;
    return;
  }
  rd(r, p, n);
}
void sf_ckw_bytes(sf_ckw *w, const void *p, size_t n) {
  wr(w, p, n);
}
void sf_ckw_u64(sf_ckw *w, uint64_t v) {
  wr_u64(w, v);
}
void sf_ckw_i64(sf_ckw *w, int64_t v) {
  wr(w, &v, sizeof v);
}
void sf_ckw_f64(sf_ckw *w, double v) {
  wr(w, &v, sizeof v);
}
void sf_ckw_blk(sf_ckw *w, const void *p, size_t n) {
  wr_blk(w, p, n);
}
uint64_t sf_ckr_u64(sf_ckr *r) {
  return rd_u64(r);
}
int64_t sf_ckr_i64(sf_ckr *r) {
  int64_t v = 0;
  rd(r, &v, sizeof v);
  return v;
}
double sf_ckr_f64(sf_ckr *r) {
  double v = 0.0;
  rd(r, &v, sizeof v);
  return v;
}
void sf_ckr_blk(sf_ckr *r, void *p, size_t n) {
  rd_blk(r, p, n);
}
void sf_ckr_bytes(sf_ckr *r, void *p, size_t n) {
  rd(r, p, n);
}
void sf_ckr_fail(sf_ckr *r) {
  r->bad = 1;
}
int sf_ckr_bad(const sf_ckr *r) {
  return r->bad;
}

/* Sections: the tag as a block, then the owner's fields. */
static sf_status write_sections(ckw *w, const sf_ck_section *sec, int nsec, int early) {
  for (int k = 0; k < nsec; k++) {
    if (!sec[k].early != !early) continue;
    wr_blk(w, sec[k].tag, strlen(sec[k].tag));
    SF_CHECK(sec[k].write(w, sec[k].ctx));
  }
  return SF_OK;
}

static sf_status read_sections(ckr *r, const sf_ck_section *sec, int nsec, int early) {
  for (int k = 0; k < nsec && !r->bad; k++) {
    if (!sec[k].early != !early) continue;
    char tag[64];
    const size_t n = strlen(sec[k].tag);
    if (n >= sizeof tag) return SF_ERROR(SF_EINVAL, "checkpoint section tag too long");
    rd_blk(r, tag, n);
    if (r->bad || memcmp(tag, sec[k].tag, n) != 0) {
      r->bad = 1;
      break;
    }
    SF_CHECK(sec[k].read(r, sec[k].ctx));
  }
  return SF_OK;
}

static void particle_arrays(sf_particles *p, void **ptr[28], size_t esz[28], int *na) {
  void **a[] = {(void **)&p->x,       (void **)&p->y,    (void **)&p->z,  (void **)&p->vx, (void **)&p->vy,
                (void **)&p->vz,      (void **)&p->wx,   (void **)&p->wy, (void **)&p->wz, (void **)&p->fx,
                (void **)&p->fy,      (void **)&p->fz,   (void **)&p->tx, (void **)&p->ty, (void **)&p->tz,
                (void **)&p->px,      (void **)&p->py,   (void **)&p->pz, (void **)&p->r,  (void **)&p->m,
                (void **)&p->invm,    (void **)&p->x0,   (void **)&p->y0, (void **)&p->z0, (void **)&p->id,
                (void **)&p->species, (void **)&p->flags};
  const size_t s[] = {8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 4, 4, 4, 8, 1, 1};
  *na = (int)(sizeof s / sizeof s[0]);
  for (int k = 0; k < *na; k++) {
    ptr[k] = a[k];
    esz[k] = s[k];
  }
}

sf_status sf_checkpoint_write(const char *path, const sf_sim *sim, const sf_ck_section *sec, int nsec) {
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "wb"));
  ckw w = {af.fp, crc32(0L, Z_NULL, 0), 0};
  wr(&w, CK_MAGIC, strlen(CK_MAGIC));
  const uint32_t ver = CK_VERSION;
  wr(&w, &ver, sizeof ver);
  /* early sections (a check of the configuration) */
  const sf_status est = write_sections(&w, sec, nsec, 1);
  if (est != SF_OK) {
    sf_afile_abort(&af);
    return est;
  }
  /* scalars */
  const double sc[4] = {sim->time, sim->dt, sim->skin, 0.0};
  wr_blk(&w, sc, sizeof sc);
  const int64_t ic[6] = {sim->step, sim->next_id, sim->nlost, sim->nrebuild, sim->need_rebuild, sim->nspecies};
  wr_blk(&w, ic, sizeof ic);
  wr_blk(&w, sim->nlost_species, sizeof sim->nlost_species);
  wr_blk(&w, &sim->nwalls, sizeof sim->nwalls);
  /* particles */
  sf_particles *p = (sf_particles *)&sim->p;
  wr_u64(&w, p->n);
  void **ptr[28];
  size_t esz[28];
  int na;
  particle_arrays(p, ptr, esz, &na);
  for (int k = 0; k < na; k++) wr_blk(&w, *ptr[k], p->n * esz[k]);
  /* neighbour structures of the last build (their own section, src/nbr/nbr_checkpoint.c) */
  sf_nbr_write_state(sim->nbr, ck_put, &w);
  /* the scenario's and the run loop's sections */
  const sf_status sst = write_sections(&w, sec, nsec, 0);
  if (sst != SF_OK) {
    sf_afile_abort(&af);
    return sst;
  }
  const uint32_t crc = (uint32_t)w.crc;
  if (!w.bad && fwrite(&crc, sizeof crc, 1, af.fp) != 1) w.bad = 1;
  if (!w.bad && fwrite("END\n", 1, 4, af.fp) != 4) w.bad = 1;
  if (w.bad) {
    sf_afile_abort(&af);
    return SF_ERROR(SF_EIO, "write error on checkpoint '%s'", path);
  }
  return sf_afile_commit(&af);
}

sf_status sf_checkpoint_read(const char *path, sf_sim *sim, const sf_ck_section *sec, int nsec) {
  SF_CHECK(sf_input_check(path, "checkpoint"));
  FILE *fp = fopen(path, "rb");
  if (!fp) return SF_ERROR(SF_EIO, "cannot open checkpoint '%s': %s", path, strerror(errno));
  fseek(fp, 0, SEEK_END);
  const long flen = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  const size_t mlen = strlen(CK_MAGIC);
  if (flen < (long)(mlen + 8 + 4)) {
    fclose(fp);
    return SF_ERROR(SF_EFORMAT, "checkpoint '%s' is truncated (%ld bytes): refused", path, flen);
  }
  unsigned char *buf = malloc((size_t)flen);
  if (!buf) {
    fclose(fp);
    return SF_ERROR(SF_ENOMEM, "out of memory reading checkpoint '%s'", path);
  }
  const size_t got = fread(buf, 1, (size_t)flen, fp);
  fclose(fp);
  sf_status st = SF_OK;
  if (got != (size_t)flen || memcmp(buf, CK_MAGIC, mlen) != 0) {
    free(buf);
    return SF_ERROR(SF_EFORMAT, "'%s' is not a segflux checkpoint: refused", path);
  }
  if (memcmp(buf + flen - 4, "END\n", 4) != 0) {
    free(buf);
    return SF_ERROR(SF_EFORMAT, "checkpoint '%s' is truncated (no end marker): refused", path);
  }
  uint32_t crc_file;
  memcpy(&crc_file, buf + flen - 8, 4);
  const uint32_t crc = (uint32_t)crc32(crc32(0L, Z_NULL, 0), buf, (uInt)(flen - 8));
  if (crc != crc_file) {
    free(buf);
    return SF_ERROR(SF_EFORMAT, "checkpoint '%s' is corrupt (CRC mismatch): refused", path);
  }
  ckr r = {buf, (size_t)flen - 8, mlen, 0};
  uint32_t ver = 0;
  rd(&r, &ver, sizeof ver);
  if (ver < CK_VERSION_OLDEST || ver > CK_VERSION) {
    free(buf);
    return SF_ERROR(SF_EFORMAT,
                    "checkpoint '%s' has format version %u, this segflux reads %u to %u: refused (start the run "
                    "again without --resume, or resume it with the segflux that wrote it)",
                    path, ver, CK_VERSION_OLDEST, CK_VERSION);
  }
  if ((st = read_sections(&r, sec, nsec, 1)) != SF_OK || r.bad) {
    free(buf);
    return st != SF_OK ? st : SF_ERROR(SF_EFORMAT, "checkpoint '%s' is damaged: refused", path);
  }
  double sc[4];
  int64_t ic[6];
  rd_blk(&r, sc, sizeof sc);
  rd_blk(&r, ic, sizeof ic);
  if (r.bad) goto bad;
  if (sc[1] != sim->dt || sc[2] != sim->skin || ic[5] != sim->nspecies) {
    free(buf);
    return SF_ERROR(SF_EINVAL,
                    "checkpoint '%s' was written with dt = %g s, skin = %g m, %lld species; the configuration "
                    "now gives dt = %g s, skin = %g m, %d species: refused",
                    path, sc[1], sc[2], (long long)ic[5], sim->dt, sim->skin, sim->nspecies);
  }
  sim->time = sc[0];
  sim->step = ic[0];
  sim->next_id = ic[1];
  sim->nlost = ic[2];
  sim->nrebuild = ic[3];
  sim->need_rebuild = (int)ic[4];
  rd_blk(&r, sim->nlost_species, sizeof sim->nlost_species);
  int nwalls = 0;
  rd_blk(&r, &nwalls, sizeof nwalls);
  if (r.bad) goto bad;
  if (nwalls != sim->nwalls) {
    free(buf);
    return SF_ERROR(SF_EINVAL, "checkpoint '%s' has %d walls, the configuration %d: refused", path, nwalls, sim->nwalls);
  }
  {
    sf_particles *p = &sim->p;
    const uint64_t n = rd_u64(&r);
    if (r.bad || n > SF_NBR_MAX_PARTICLES) goto bad;
    if ((st = sf_sim_reserve(sim, (size_t)n + 1)) != SF_OK) goto out;
    p->n = (size_t)n;
    void **ptr[28];
    size_t esz[28];
    int na;
    particle_arrays(p, ptr, esz, &na);
    for (int k = 0; k < na; k++) {
      rd_blk(&r, *ptr[k], p->n * esz[k]);
      if (ver < 7 && ptr[k] == (void **)&p->invm) { /* formats 4-6 stored 1/I after 1/m: skipped */
        if (rd_u64(&r) != p->n * sizeof(double) || r.n - r.pos < p->n * sizeof(double))
          r.bad = 1;
        else
          r.pos += p->n * sizeof(double);
      }
    }
    if (r.bad) goto bad;
  }
  {
    /* the neighbour state's section validates itself against the particles, species, walls */
    size_t used = 0;
    st = sf_nbr_read_state(sim->nbr, &sim->p, sim->nspecies, sim->nwalls, ver, r.buf + r.pos, r.n - r.pos, &used);
    if (st == SF_EFORMAT) goto bad;
    if (st != SF_OK) goto out;
    r.pos += used;
  }
  if ((st = read_sections(&r, sec, nsec, 0)) != SF_OK) goto out;
  if (r.bad || r.pos != r.n) goto bad;
  sim->half_pending = 0;
  sim->is_setup = 1;
  goto out;
bad:
  st = SF_ERROR(SF_EFORMAT, "checkpoint '%s' is inconsistent with this configuration or damaged: refused", path);
out:
  free(buf);
  return st;
}

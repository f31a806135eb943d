/* Checkpoint and restart (src/io/checkpoint.c): the complete dynamic state of a run, so that
 * a resumed run is bitwise identical to an uninterrupted one. The DEM state is written here;
 * a scenario (src/heap) or the run loop adds its own sections through sf_ck_section, writing
 * and reading them field by field with the sf_ckw_* / sf_ckr_* primitives. */
#ifndef SEGFLUX_CHECKPOINT_H
#define SEGFLUX_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "segflux/dem.h"

typedef struct sf_ckw sf_ckw; /* a checkpoint being written (CRC kept) */
typedef struct sf_ckr sf_ckr; /* a checkpoint being read (bounds checked) */

void sf_ckw_bytes(sf_ckw *w, const void *p, size_t n);
void sf_ckw_u64(sf_ckw *w, uint64_t v);
void sf_ckw_i64(sf_ckw *w, int64_t v);
void sf_ckw_f64(sf_ckw *w, double v);
/* A length-prefixed block. */
void sf_ckw_blk(sf_ckw *w, const void *p, size_t n);

/* Readers: on a short or malformed file they return 0 and mark the reader bad. */
uint64_t sf_ckr_u64(sf_ckr *r);
int64_t sf_ckr_i64(sf_ckr *r);
double sf_ckr_f64(sf_ckr *r);
/* A block of exactly n bytes; n raw bytes (no length prefix). */
void sf_ckr_blk(sf_ckr *r, void *p, size_t n);
void sf_ckr_bytes(sf_ckr *r, void *p, size_t n);
/* Mark the reader bad (a value out of its range); whether it is. */
void sf_ckr_fail(sf_ckr *r);
int sf_ckr_bad(const sf_ckr *r);

/* A named section: tag (checked on reading), and its writer and reader. An early section is
 * written before the DEM state and read first, so that its reader can refuse a checkpoint
 * (returning an error) before anything is restored; the others follow the DEM state. */
typedef struct sf_ck_section {
  const char *tag;
  sf_status (*write)(sf_ckw *w, const void *ctx);
  sf_status (*read)(sf_ckr *r, void *ctx);
  void *ctx;
  int early;
} sf_ck_section;

/* Write atomically (temporary file + rename) with a CRC-32: the DEM state, then nsec sections. */
sf_status sf_checkpoint_write(const char *path, const sf_sim *sim, const sf_ck_section *sec, int nsec);
/* Restore into a simulation configured from the same file and prepared with
 * sf_sim_setup_params (not sf_sim_setup), then the sections in the order written.
 * Truncated, corrupt or mismatching files are refused. */
sf_status sf_checkpoint_read(const char *path, sf_sim *sim, const sf_ck_section *sec, int nsec);

#endif

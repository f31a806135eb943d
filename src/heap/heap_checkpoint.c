/* The heap's checkpoint section: the feed's bookkeeping and random generator state, and the
 * surface tracker's history and steady-state status, written field by field (no struct is
 * written as a blob, so padding and layout never reach the file). Parameters (zone, bins,
 * tolerances) come from the configuration, which a resumed run reads again; the bin count is
 * stored and checked.
 *
 * Layout (version 2): u64 version; i64 end_steady (the end step set at the steady state, so a
 * run resumed after it ends where the uninterrupted one does); feed: f64 vol_fed, vol_sp[0], vol_sp[1], next_d,
 * z_surface, i64 n_fed, n_sp[0], n_sp[1], blocked, next_sp, block rng state, i64 zs_n, f64 zs_x0, zs_dx, zs[zs_n];
 * surface: i64 nbins, nsamp, head, steady, nsteady_ok, f64 t_steady, vr_mean, vr_cv, vr_prev_mean, alpha, t[window],
 * vr_means[window], vr[nbins], h[window][nbins]; version 3 adds i64 frozen at the end (the deposit
 * freeze's count), written only when the freeze is on, so that runs without it write the
 * version 2 bytes they always did (a version 2 file reads frozen = 0). */
#include <gsl/gsl_rng.h>

#include "heap_internal.h"

#define HEAP_CK_VERSION 3u

static void write_feed(sf_ckw *w, const sf_feed *f) {
  const double fd[5] = {f->vol_fed, f->vol_sp[0], f->vol_sp[1], f->next_d, f->z_surface};
  for (int k = 0; k < 5; k++) sf_ckw_f64(w, fd[k]);
  const int64_t fi[5] = {f->n_fed, f->n_sp[0], f->n_sp[1], f->blocked, f->next_sp};
  for (int k = 0; k < 5; k++) sf_ckw_i64(w, fi[k]);
  sf_ckw_blk(w, gsl_rng_state(f->rng), gsl_rng_size(f->rng));
  sf_ckw_i64(w, f->zs_n);
  sf_ckw_f64(w, f->zs_x0);
  sf_ckw_f64(w, f->zs_dx);
  for (int k = 0; k < f->zs_n; k++) sf_ckw_f64(w, f->zs[k]);
}

static void read_feed(sf_ckr *r, sf_feed *f) {
  f->vol_fed = sf_ckr_f64(r);
  f->vol_sp[0] = sf_ckr_f64(r);
  f->vol_sp[1] = sf_ckr_f64(r);
  f->next_d = sf_ckr_f64(r);
  f->z_surface = sf_ckr_f64(r);
  f->n_fed = sf_ckr_i64(r);
  f->n_sp[0] = sf_ckr_i64(r);
  f->n_sp[1] = sf_ckr_i64(r);
  f->blocked = sf_ckr_i64(r);
  const int64_t next_sp = sf_ckr_i64(r);
  sf_ckr_blk(r, gsl_rng_state(f->rng), gsl_rng_size(f->rng));
  const int64_t zsn = sf_ckr_i64(r);
  if (next_sp < -1 || next_sp > 1 || zsn < 0 || zsn > SF_FEED_MAXBINS) {
    sf_ckr_fail(r);
    return;
  }
  f->next_sp = (int)next_sp;
  f->zs_n = (int)zsn;
  f->zs_x0 = sf_ckr_f64(r);
  f->zs_dx = sf_ckr_f64(r);
  for (int k = 0; k < f->zs_n; k++) f->zs[k] = sf_ckr_f64(r);
}

static void write_surface(sf_ckw *w, const sf_surface *s) {
  const int64_t si[5] = {s->nbins, s->nsamp, s->head, s->steady, s->nsteady_ok};
  for (int k = 0; k < 5; k++) sf_ckw_i64(w, si[k]);
  const double sd[5] = {s->t_steady, s->vr_mean, s->vr_cv, s->vr_prev_mean, s->alpha};
  for (int k = 0; k < 5; k++) sf_ckw_f64(w, sd[k]);
  for (int q = 0; q < SF_SURF_WINDOW; q++) sf_ckw_f64(w, s->t[q]);
  for (int q = 0; q < SF_SURF_WINDOW; q++) sf_ckw_f64(w, s->vr_means[q]);
  for (int k = 0; k < s->nbins; k++) sf_ckw_f64(w, s->vr[k]);
  for (int q = 0; q < SF_SURF_WINDOW; q++)
    for (int k = 0; k < s->nbins; k++) sf_ckw_f64(w, s->h[q][k]);
}

static void read_surface(sf_ckr *r, sf_surface *s) {
  const int64_t nbins = sf_ckr_i64(r), nsamp = sf_ckr_i64(r), head = sf_ckr_i64(r), steady = sf_ckr_i64(r),
                nok = sf_ckr_i64(r);
  if (nbins != s->nbins || nsamp < 0 || nsamp > INT32_MAX || head < 0 || head >= SF_SURF_WINDOW || steady < 0 ||
      steady > 1 || nok < 0 || nok > INT32_MAX) {
    sf_ckr_fail(r);
    return;
  }
  s->nsamp = (int)nsamp;
  s->head = (int)head;
  s->steady = (int)steady;
  s->nsteady_ok = (int)nok;
  s->t_steady = sf_ckr_f64(r);
  s->vr_mean = sf_ckr_f64(r);
  s->vr_cv = sf_ckr_f64(r);
  s->vr_prev_mean = sf_ckr_f64(r);
  s->alpha = sf_ckr_f64(r);
  for (int q = 0; q < SF_SURF_WINDOW; q++) s->t[q] = sf_ckr_f64(r);
  for (int q = 0; q < SF_SURF_WINDOW; q++) s->vr_means[q] = sf_ckr_f64(r);
  for (int k = 0; k < s->nbins; k++) s->vr[k] = sf_ckr_f64(r);
  for (int q = 0; q < SF_SURF_WINDOW; q++)
    for (int k = 0; k < s->nbins; k++) s->h[q][k] = sf_ckr_f64(r);
}

sf_status sf_heap_checkpoint_write(sf_ckw *w, const void *heap) {
  const sf_heap *h = heap;
  const int v3 = h->cfg.freeze_depth > 0; /* without the freeze, the version 2 bytes of earlier runs */
  sf_ckw_u64(w, v3 ? HEAP_CK_VERSION : 2u);
  sf_ckw_i64(w, h->end_steady);
  write_feed(w, h->feed);
  write_surface(w, h->surf);
  if (v3) sf_ckw_i64(w, h->frozen);
  return SF_OK;
}

sf_status sf_heap_checkpoint_read(sf_ckr *r, void *heap) {
  sf_heap *h = heap;
  const uint64_t ver = sf_ckr_u64(r);
  if (sf_ckr_bad(r)) return SF_OK;
  if (ver != HEAP_CK_VERSION && ver != 2u)
    return SF_ERROR(SF_EFORMAT, "checkpoint: heap section version %llu, this segflux reads 2 and %u: refused",
                    (unsigned long long)ver, HEAP_CK_VERSION);
  h->end_steady = sf_ckr_i64(r);
  if (h->end_steady < 0) sf_ckr_fail(r);
  read_feed(r, h->feed);
  read_surface(r, h->surf);
  h->frozen = ver >= 3u ? sf_ckr_i64(r) : 0;
  return SF_OK;
}

/* Checkpoint and restart (src/io/checkpoint.c): the complete dynamic state of a run, so that
 * a resumed run is bitwise identical to an uninterrupted one. */
#ifndef SEGFLUX_CHECKPOINT_H
#define SEGFLUX_CHECKPOINT_H

#include <stddef.h>

#include "segflux/dem.h"
#include "segflux/heap.h"

/* Write atomically (temporary file + rename) with a CRC-32. surf may be NULL; extra is an
 * opaque block of the caller's loop state. */
sf_status sf_checkpoint_write(const char *path, const sf_sim *sim, const sf_surface *surf,
                              const void *extra, size_t extra_len);
/* Restore into a simulation configured from the same file and prepared with
 * sf_sim_setup_params (not sf_sim_setup). Truncated, corrupt or mismatching files are refused. */
sf_status sf_checkpoint_read(const char *path, sf_sim *sim, sf_surface *surf, void *extra, size_t extra_len);

#endif

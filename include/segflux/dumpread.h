/* segflux reader for LAMMPS / LIGGGHTS "dump custom" text files, plain or gzip-compressed
 * (zlib; detected from the content, not the name), one file with many frames or a series of
 * files read one after the other. Columns are matched by name:
 *   id; type; x|xu|xs|xsu (and y, z alike; xs scaled by the box, triclinic boxes included);
 *   vx vy vz; radius|diameter; mass; density
 * the first occurrence of a duplicated name wins, unknown columns are skipped, values may
 * be written in any printf format (%g, %e, integers). ITEM: TIME is optional, the atom count
 * may change from frame to frame, and unknown ITEM: blocks (e.g. ITEM: UNITS) are skipped.
 * Malformed or truncated input is SF_EFORMAT with "FILE:LINE: what" in the message; nothing
 * in the input can make the reader crash or allocate more than about 1.5 times what the
 * atoms it actually read need (fuzzed: fuzz/). Units are those of the file (SI for segflux
 * and LIGGGHTS "units si"). */
#ifndef SEGFLUX_DUMPREAD_H
#define SEGFLUX_DUMPREAD_H

#include <stddef.h>
#include <stdint.h>

#include "segflux/core.h"

/* One frame. Arrays hold n values (cap allocated) and are reused by the next read. */
typedef struct sf_dump_frame {
  size_t n, cap;
  int64_t step;          /* ITEM: TIMESTEP (-1 when absent) */
  double time;           /* ITEM: TIME (NAN when absent) */
  int has_box, triclinic;
  double lo[3], hi[3];   /* box bounds (orthogonal part; NAN when absent) */
  double tilt[3];        /* xy xz yz of a triclinic box, else 0 */
  int has_id, has_v, has_mass, has_density;
  int64_t *id;           /* 0 when absent */
  int *type;
  double *x, *y, *z;     /* unscaled positions */
  double *vx, *vy, *vz;  /* 0 when absent */
  double *radius;        /* radius, or diameter / 2 */
  double *mass, *density; /* NAN when absent */
  char file[512];        /* where the frame came from (truncated to fit) */
  long line;             /* line of its first ITEM: */
} sf_dump_frame;

void sf_dump_frame_init(sf_dump_frame *f);
void sf_dump_frame_free(sf_dump_frame *f);

typedef struct sf_dumpread sf_dumpread;

/* Read the files paths[0..npaths-1] in the given order (copied). Fails (SF_EIO) only when
 * the first file cannot be opened; later files are opened as they are reached. */
sf_status sf_dumpread_open(sf_dumpread **out, const char *const *paths, size_t npaths);
/* Read from memory (plain text only; for tests and the fuzzer). data must stay valid. */
sf_status sf_dumpread_open_mem(sf_dumpread **out, const char *data, size_t len, const char *name);
/* Next frame into f; *got = 1 with a frame, 0 at the end of the last file. */
sf_status sf_dumpread_next(sf_dumpread *r, sf_dump_frame *f, int *got);
void sf_dumpread_close(sf_dumpread **r);

/* Sort file names in natural order (digit runs compared as numbers), so that the shell's
 * dump.*.lammpstrj (dump.1000 before dump.200) comes out in time order. */
void sf_dumpread_sort_paths(char **paths, size_t n);

#endif

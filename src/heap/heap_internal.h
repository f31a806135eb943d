/* Internal interfaces shared by the files of src/heap (not installed). */
#ifndef SEGFLUX_HEAP_INTERNAL_H
#define SEGFLUX_HEAP_INTERNAL_H

#include <math.h>

#include "segflux/heap.h"
#include "segflux/nbr.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Base height z = (W - x) tan(slope) of the sloped base at x, m. */
static inline double sf_heap_base_height(const sf_heap_config *hc, double x) {
  return (hc->W - x) * tan(hc->slope);
}

#endif

/* The [heap] section of `segflux run` (docs/heap.md): the bounded heap of the paper's Fig. 1.
 *
 * Every key's default sits in one table below with its unit and the reason for it (the paper
 * gives no feed parameters; the choices are explained there). Two defaults are derived from
 * other keys: the box height H = 1.5 W tan(slope) + 40 d_ref + 0.1 m (room for the heap, the
 * feed and its drop) and the feed zone width max(4 d_ref, q / (0.15 feed_velocity)) (the inlet
 * stream's solid fraction q / (width v) at most 0.15, so random placement with clearance keeps
 * up with q). Lengths take a unit (m, cm, mm, or dl: multiples of d_ref = d_l in size mode,
 * d in density mode); the diameters themselves are in m, cm or mm.
 *
 * Keys are read in a fixed order so that the derived defaults see the keys they depend on;
 * errors are "FILE:LINE: [heap] key: expected ..., got ..." (src/io/ini.c). */
#include <math.h>
#include <stddef.h>
#include <string.h>
#include <strings.h>

#include "heap_internal.h"

/* How a table default scales: as given, or in multiples of d_ref. */
enum { PER_1, PER_DREF, DERIVED, NONE };

typedef struct heap_default {
  const char *key;
  double value;
  int per;
  const char *unit;
  const char *reason;
} heap_default;

/* The defaults of [heap], in reading order. */
enum {
  K_SPREAD,
  K_DS,
  K_DL,
  K_RHO,
  K_D,
  K_RHOL,
  K_RHOH,
  K_W,
  K_T,
  K_SLOPE,
  K_H,
  K_CIN,
  K_VIN,
  K_FX,
  K_FW,
  K_DROP,
  K_BAND,
  K_SEED,
  K_SINT,
  K_SBIN,
  K_TOLX,
  K_TOLT,
  K_SKIN,
  K_DUMPI,
  K_COUNT
};
static const heap_default defaults[K_COUNT] = {
    [K_SPREAD] = {"spread", 0.1, PER_1, "-", "the paper's +-10 % size spread"},
    [K_DS] = {"d_s", 2e-3, PER_1, "m", "the paper's small glass beads, 2 mm"},
    [K_DL] = {"d_l", 4.4e-3, PER_1, "m", "R = 2.2, the paper's reference size ratio"},
    [K_RHO] = {"rho", 2500.0, PER_1, "kg/m^3", "glass"},
    [K_D] = {"d", 3e-3, PER_1, "m", "the paper's density-bidisperse beads, 3 mm"},
    [K_RHOL] = {"rho_l", 2500.0, PER_1, "kg/m^3", "glass"},
    [K_RHOH] = {"rho_h", 7500.0, PER_1, "kg/m^3", "R_D = 3 (steel-like heavy beads)"},
    [K_W] = {"W", 200.0, PER_DREF, "dl", "the paper's heap length, 200 d_l"},
    [K_T] = {"T", 6.0, PER_DREF, "dl", "the paper's gap, 6 d_l (quasi-2D)"},
    [K_SLOPE] = {"slope", 25.0, PER_1, "deg", "2 deg below the measured angle of repose (27.1 deg at R = 2.2)"},
    [K_H] = {"H", 0.0, DERIVED, "m", "1.5 W tan(slope) + 40 d_ref + 0.1 m: room for the heap, the feed and its drop"},
    [K_CIN] = {"c_inlet", 0.5, PER_1, "-", "an equal-volume mixture"},
    [K_VIN] = {"feed_velocity", 0.5, PER_1, "m/s", "models.md: the inlet stream's speed"},
    [K_FX] = {"feed_x", 0.0, PER_1, "m", "the feed at the left end wall"},
    [K_FW] = {"feed_width", 0.0, DERIVED, "m", "max(4 d_ref, q / (0.15 feed_velocity)): inlet solid fraction <= 0.15"},
    [K_DROP] = {"drop", 0.01, PER_1, "m", "1 cm fall onto the heap: impacts at about 0.8 m/s"},
    [K_BAND] = {"band", 2.0, PER_DREF, "dl", "room for random placement without overlaps"},
    [K_SEED] = {"seed", 1.0, PER_1, "-", "a fixed seed: runs are reproducible ([run] seed is not used by the feed)"},
    [K_SINT] = {"surface_interval", 0.05, PER_1, "s", "the paper's output interval"},
    [K_SBIN] = {"surface_bin", 2.0, PER_DREF, "dl", "resolves h(x) while holding enough particles per bin"},
    [K_TOLX] = {"steady_tol_x", 0.2, PER_1, "-", "CV of v_r along x: uniform rise"},
    [K_TOLT] = {"steady_tol_t", 0.1, PER_1, "-", "relative change of mean v_r over half a second: constant rise"},
    [K_SKIN] = {"skin", 0.4, PER_1, "d_s",
                "([run] skin) the fast feed stream would rebuild the lists every few steps at 0.2 d_s"},
    [K_DUMPI] = {"dump_interval", 0.05, PER_1, "s", "([output] dump_interval) the paper's output interval"},
};

static double def(int k, double dref) {
  return defaults[k].per == PER_DREF ? defaults[k].value * dref : defaults[k].value;
}

static sf_status read_species(const sf_ini *c, sf_heap_config *hc) {
  const char *sec = "heap";
  const char *mode = sf_ini_get(c, sec, "mode");
  hc->density_mode = 0;
  if (mode && !strcasecmp(mode, "density"))
    hc->density_mode = 1;
  else if (mode && strcasecmp(mode, "size"))
    return sf_ini_errf(c, sec, "mode", "expected size or density, got '%s'", mode);
  hc->spread = def(K_SPREAD, 1.0);
  SF_CHECK(sf_ini_num(c, sec, "spread", SF_INI_FRAC, &hc->spread));
  hc->d_s = def(K_DS, 1.0);
  hc->d_l = def(K_DL, 1.0);
  hc->rho = def(K_RHO, 1.0);
  hc->d = def(K_D, 1.0);
  hc->rho_l = def(K_RHOL, 1.0);
  hc->rho_h = def(K_RHOH, 1.0);
  if (!hc->density_mode) {
    SF_CHECK(sf_ini_len(c, sec, "d_s", 1.0, 0, &hc->d_s));
    SF_CHECK(sf_ini_len(c, sec, "d_l", 1.0, 0, &hc->d_l));
    SF_CHECK(sf_ini_num(c, sec, "rho", SF_INI_POS, &hc->rho));
    if (!(hc->d_l >= hc->d_s))
      return sf_ini_errf(c, sec, "d_l", "expected d_l >= d_s (%g m), got %g m", hc->d_s, hc->d_l);
    hc->d_ref = hc->d_l;
  } else {
    SF_CHECK(sf_ini_len(c, sec, "d", 1.0, 0, &hc->d));
    SF_CHECK(sf_ini_num(c, sec, "rho_l", SF_INI_POS, &hc->rho_l));
    SF_CHECK(sf_ini_num(c, sec, "rho_h", SF_INI_POS, &hc->rho_h));
    if (!(hc->rho_h >= hc->rho_l))
      return sf_ini_errf(c, sec, "rho_h", "expected rho_h >= rho_l (%g kg/m^3), got %g", hc->rho_l, hc->rho_h);
    hc->d_ref = hc->d;
  }
  const double dmin = hc->density_mode ? hc->d : fmin(hc->d_s, hc->d_l);
  hc->skin = def(K_SKIN, 1.0) * dmin;
  return SF_OK;
}

static sf_status read_geometry_feed(const sf_ini *c, sf_heap_config *hc) {
  const char *sec = "heap";
  const double dref = hc->d_ref;
  hc->W = def(K_W, dref);
  hc->T = def(K_T, dref);
  double slope = def(K_SLOPE, dref);
  SF_CHECK(sf_ini_len(c, sec, "w", dref, 0, &hc->W));
  SF_CHECK(sf_ini_len(c, sec, "t", dref, 0, &hc->T));
  SF_CHECK(sf_ini_num(c, sec, "slope", SF_INI_NONNEG, &slope));
  if (slope >= 60.0) return sf_ini_errf(c, sec, "slope", "expected a base slope in [0, 60) degrees, got %g", slope);
  hc->slope = slope * M_PI / 180.0;
  const double zbase_left = hc->W * tan(hc->slope);
  hc->H = zbase_left + 0.5 * hc->W * tan(hc->slope) + 40 * dref + 0.1;
  SF_CHECK(sf_ini_len(c, sec, "h", dref, 0, &hc->H));
  SF_CHECK(sf_ini_rate(c, sec, "q", &hc->q));
  hc->c_inlet = def(K_CIN, dref);
  SF_CHECK(sf_ini_num(c, sec, "c_inlet", SF_INI_NONNEG, &hc->c_inlet));
  if (hc->c_inlet > 1.0)
    return sf_ini_errf(c, sec, "c_inlet", "expected a volume concentration in [0, 1], got %g", hc->c_inlet);
  hc->feed_x = def(K_FX, dref);
  hc->drop = def(K_DROP, dref);
  hc->band = def(K_BAND, dref);
  hc->feed_velocity = def(K_VIN, dref);
  SF_CHECK(sf_ini_num(c, sec, "feed_velocity", SF_INI_POS, &hc->feed_velocity));
  hc->feed_width = fmax(4 * dref, hc->q / (0.15 * hc->feed_velocity));
  const char *fxs = sf_ini_get(c, sec, "feed_x");
  if (fxs) { /* a bare number may be 0 (a length with a unit must be > 0) */
    double v;
    if (!sf_ini_parse_nums(fxs, &v, 1) || v < 0)
      SF_CHECK(sf_ini_len(c, sec, "feed_x", dref, 0, &hc->feed_x));
    else
      hc->feed_x = v;
  }
  SF_CHECK(sf_ini_len(c, sec, "feed_width", dref, 0, &hc->feed_width));
  SF_CHECK(sf_ini_len(c, sec, "drop", dref, 0, &hc->drop));
  SF_CHECK(sf_ini_len(c, sec, "band", dref, 0, &hc->band));
  if (hc->feed_x + hc->feed_width > hc->W)
    return sf_ini_errf(c, sec, "feed_width", "the feed zone (feed_x + feed_width = %g m) must fit in W = %g m",
                       hc->feed_x + hc->feed_width, hc->W);
  double seed = def(K_SEED, dref);
  SF_CHECK(sf_ini_num(c, sec, "seed", SF_INI_INT_NONNEG, &seed));
  hc->seed = (uint64_t)seed;
  return SF_OK;
}

static sf_status read_run(const sf_ini *c, sf_heap_config *hc) {
  const char *sec = "heap";
  const double dref = hc->d_ref;
  hc->t_end = -1;
  hc->t_after_steady = -1;
  SF_CHECK(sf_ini_num(c, sec, "t_end", SF_INI_POS, &hc->t_end));
  SF_CHECK(sf_ini_num(c, sec, "t_after_steady", SF_INI_NONNEG, &hc->t_after_steady));
  hc->surface_interval = def(K_SINT, dref);
  hc->surface_bin = def(K_SBIN, dref);
  hc->steady_tol_x = def(K_TOLX, dref);
  hc->steady_tol_t = def(K_TOLT, dref);
  SF_CHECK(sf_ini_num(c, sec, "surface_interval", SF_INI_POS, &hc->surface_interval));
  SF_CHECK(sf_ini_len(c, sec, "surface_bin", dref, 0, &hc->surface_bin));
  SF_CHECK(sf_ini_num(c, sec, "steady_tol_x", SF_INI_POS, &hc->steady_tol_x));
  SF_CHECK(sf_ini_num(c, sec, "steady_tol_t", SF_INI_POS, &hc->steady_tol_t));
  if (hc->t_end < 0 && hc->t_after_steady < 0)
    return sf_ini_errf(c, sec, "t_end", "required key is missing (give t_end, t_after_steady, or both)");
  hc->dump_interval = def(K_DUMPI, dref);
  return SF_OK;
}

sf_status sf_heap_config_read(const sf_ini *c, sf_heap_config *hc) {
  memset(hc, 0, sizeof *hc);
  SF_CHECK(read_species(c, hc));
  SF_CHECK(read_geometry_feed(c, hc));
  return read_run(c, hc);
}

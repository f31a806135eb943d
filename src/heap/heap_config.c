/* The [heap] section of `segflux run` (docs/heap.md): the bounded heap of the paper's Fig. 1.
 *
 * Every key's default sits in one table below with its unit and the reason for it (the paper
 * gives no feed parameters; the choices are explained there). Two defaults are derived from
 * other keys: the box height H = 1.5 W tan(slope) + 40 d_ref + 0.1 m (room for the heap, the
 * feed and its drop) and the feed zone width max(4 d_ref, q / (0.15 feed_velocity)) (the inlet
 * stream's solid fraction q / (width v) at most 0.15, so random placement with clearance keeps
 * up with q). Lengths take a unit (m, cm, mm, um, or d_l / dl / d: multiples of d_ref = d_l
 * in size mode, d in density mode, and d_s); the diameters themselves are in m, cm, mm or um.
 *
 * Keys are read in a fixed order so that the derived defaults see the keys they depend on;
 * errors are "FILE:LINE: [heap] key: expected ..., got ..." (src/io/ini.c). */
#include <math.h>
#include <stddef.h>
#include <string.h>
#include <strings.h>

#include "heap_internal.h"

/* The schema and defaults of [heap], as docs/heap.md lists them (tests/unit/config_docs.c
 * checks the two against each other). value is the numeric default in the unit given (dl:
 * multiples of d_ref); NAN where the default is derived, required or absent. */
#define K(key, type, unit, def, range, value, reason) \
  { key, type, unit, def, range, reason, value }
static const sf_ini_key heap_keys[] = {
    K("mode", SF_INI_T_WORD, "—", "size", "size or density", NAN, "the paper's main study is size segregation"),
    K("d_s", SF_INI_T_LEN, "m", "2 mm", "> 0", 2e-3, "the paper's small glass beads"),
    K("d_l", SF_INI_T_LEN, "m", "4.4 mm", ">= d_s", 4.4e-3, "R = 2.2, the paper's reference size ratio"),
    K("rho", SF_INI_T_NUM, "kg/m³", "2500", "> 0", 2500.0, "glass"),
    K("d", SF_INI_T_LEN, "m", "3 mm", "> 0", 3e-3, "the paper's density-bidisperse beads"),
    K("rho_l", SF_INI_T_NUM, "kg/m³", "2500", "> 0", 2500.0, "glass"),
    K("rho_h", SF_INI_T_NUM, "kg/m³", "7500", ">= rho_l", 7500.0, "R_D = 3"),
    K("spread", SF_INI_T_NUM, "—", "0.1", "[0, 1)", 0.1, "the paper's +-10 % size spread"),
    K("W", SF_INI_T_LEN, "dl", "200 dl", "> 0", 200.0, "the paper's heap length"),
    K("T", SF_INI_T_LEN, "dl", "6 dl", "> 0", 6.0, "the paper's gap (quasi-2D)"),
    K("H", SF_INI_T_LEN, "m", "see above", "> 0", NAN,
      "1.5 W tan(slope) + 40 d_ref + 0.1 m: room for the heap, the feed and its drop"),
    K("slope", SF_INI_T_NUM, "deg", "25", "[0, 60)", 25.0, "2 deg below the measured angle of repose (27.1 deg)"),
    K("q", SF_INI_T_RATE, "m2/s", "required", "> 0", NAN, "the paper varies it: no default"),
    K("c_inlet", SF_INI_T_NUM, "—", "0.5", "[0, 1]", 0.5, "an equal-volume mixture"),
    K("feed_x", SF_INI_T_LEN, "m", "0", ">= 0", 0.0, "the feed at the left end wall"),
    K("feed_width", SF_INI_T_LEN, "m", "see above", "> 0", NAN,
      "max(4 d_ref, q / (0.15 feed_velocity)): inlet solid fraction at most 0.15"),
    K("drop", SF_INI_T_LEN, "m", "1 cm", "> 0", 0.01, "a short fall: impacts at about 0.8 m/s"),
    K("band", SF_INI_T_LEN, "dl", "2 dl", "> 0", 2.0, "room for random placement without overlaps"),
    K("feed_velocity", SF_INI_T_NUM, "m/s", "0.5", "> 0", 0.5, "models.md: the inlet stream's speed"),
    K("t_end", SF_INI_T_NUM, "s", "—", "> 0", NAN, "at least one of t_end, t_after_steady"),
    K("t_after_steady", SF_INI_T_NUM, "s", "—", ">= 0", NAN, "the averaging time after steady state"),
    K("surface_interval", SF_INI_T_NUM, "s", "0.05", "> 0", 0.05, "the paper's output interval"),
    K("surface_bin", SF_INI_T_LEN, "dl", "2 dl", "> 0", 2.0, "resolves h(x) with enough particles per bin"),
    K("steady_tol_x", SF_INI_T_NUM, "—", "0.2", "> 0", 0.2, "CV of v_r along x: a uniform rise"),
    K("steady_tol_t", SF_INI_T_NUM, "—", "0.1", "> 0", 0.1, "relative change of the mean v_r: a constant rise"),
    K("freeze_depth", SF_INI_T_LEN, "dl", "— (off)", "> 0", NAN,
      "opt-in: particles this far below the surface and slower than freeze_speed are fixed (src/heap/freeze.c)"),
    K("freeze_speed", SF_INI_T_NUM, "m/s", "0.005", "> 0", 0.005,
      "the deposit's creep well below the flowing layer is slower (u decays as 10^(-z/delta))"),
    K("seed", SF_INI_T_INT, "—", "1", "integer >= 0", 1.0, "reproducible runs ([run] seed is not used by the feed)"),
    {NULL, 0, NULL, NULL, NULL, NULL, 0}};
#undef K

/* Defaults that are not keys of [heap] but that a heap changes. */
static const double heap_skin_per_ds = 0.4;    /* [run] skin = 0.4 d_s: the fast feed stream would
                                                  rebuild the lists every few steps at 0.2 d_s */
static const double heap_fast_skin = 4.0;      /* [run] fast_skin: the falling feed stream (1-2 m/s) gets
                                                  up to 4 skins, the flowing layer keeps one
                                                  (src/nbr/nbr_adaptive.c) */
static const double heap_dump_interval = 0.05; /* [output] dump_interval: the paper's output interval */

const sf_ini_key *sf_heap_schema(void) {
  return heap_keys;
}

/* The default of key: its value, in multiples of dref where its unit is dl. */
static double def(const char *key, double dref) {
  const sf_ini_key *k = sf_ini_schema_find(heap_keys, key);
  return !strcmp(k->unit, "dl") ? k->value * dref : k->value;
}

static sf_status read_species(const sf_ini *c, sf_heap_config *hc) {
  const char *sec = "heap";
  const char *mode = sf_ini_get(c, sec, "mode");
  hc->density_mode = 0;
  if (mode && !strcasecmp(mode, "density"))
    hc->density_mode = 1;
  else if (mode && strcasecmp(mode, "size"))
    return sf_ini_errf(c, sec, "mode", "expected size or density, got '%s'", mode);
  hc->spread = def("spread", 1.0);
  SF_CHECK(sf_ini_num(c, sec, "spread", SF_INI_FRAC, &hc->spread));
  hc->d_s = def("d_s", 1.0);
  hc->d_l = def("d_l", 1.0);
  hc->rho = def("rho", 1.0);
  hc->d = def("d", 1.0);
  hc->rho_l = def("rho_l", 1.0);
  hc->rho_h = def("rho_h", 1.0);
  if (!hc->density_mode) {
    SF_CHECK(sf_ini_len(c, sec, "d_s", 0, &hc->d_s));
    SF_CHECK(sf_ini_len(c, sec, "d_l", 0, &hc->d_l));
    SF_CHECK(sf_ini_num(c, sec, "rho", SF_INI_POS, &hc->rho));
    if (!(hc->d_l >= hc->d_s))
      return sf_ini_errf(c, sec, "d_l", "expected d_l >= d_s (%g m), got %g m", hc->d_s, hc->d_l);
    hc->d_ref = hc->d_l;
  } else {
    SF_CHECK(sf_ini_len(c, sec, "d", 0, &hc->d));
    SF_CHECK(sf_ini_num(c, sec, "rho_l", SF_INI_POS, &hc->rho_l));
    SF_CHECK(sf_ini_num(c, sec, "rho_h", SF_INI_POS, &hc->rho_h));
    if (!(hc->rho_h >= hc->rho_l))
      return sf_ini_errf(c, sec, "rho_h", "expected rho_h >= rho_l (%g kg/m^3), got %g", hc->rho_l, hc->rho_h);
    hc->d_ref = hc->d;
  }
  const double dmin = hc->density_mode ? hc->d : fmin(hc->d_s, hc->d_l);
  hc->skin = heap_skin_per_ds * dmin;
  hc->fast_skin = heap_fast_skin;
  return SF_OK;
}

static sf_status read_geometry_feed(const sf_ini *ci, sf_heap_config *hc) {
  const char *sec = "heap";
  const double dref = hc->d_ref;
  sf_ini scaled = *ci; /* lengths may be given in d_l (dl, d) and d_s from here on */
  scaled.d_l = dref;
  scaled.d_s = hc->density_mode ? hc->d : hc->d_s;
  const sf_ini *c = &scaled;
  hc->W = def("W", dref);
  hc->T = def("T", dref);
  double slope = def("slope", dref);
  SF_CHECK(sf_ini_len(c, sec, "w", 0, &hc->W));
  SF_CHECK(sf_ini_len(c, sec, "t", 0, &hc->T));
  SF_CHECK(sf_ini_num(c, sec, "slope", SF_INI_NONNEG, &slope));
  if (slope >= 60.0) return sf_ini_errf(c, sec, "slope", "expected a base slope in [0, 60) degrees, got %g", slope);
  hc->slope = slope * M_PI / 180.0;
  const double zbase_left = hc->W * tan(hc->slope);
  hc->H = zbase_left + 0.5 * hc->W * tan(hc->slope) + 40 * dref + 0.1;
  SF_CHECK(sf_ini_len(c, sec, "h", 0, &hc->H));
  SF_CHECK(sf_ini_rate(c, sec, "q", &hc->q));
  hc->c_inlet = def("c_inlet", dref);
  SF_CHECK(sf_ini_num(c, sec, "c_inlet", SF_INI_NONNEG, &hc->c_inlet));
  if (hc->c_inlet > 1.0)
    return sf_ini_errf(c, sec, "c_inlet", "expected a volume concentration in [0, 1], got %g", hc->c_inlet);
  hc->feed_x = def("feed_x", dref);
  hc->drop = def("drop", dref);
  hc->band = def("band", dref);
  hc->feed_velocity = def("feed_velocity", dref);
  SF_CHECK(sf_ini_num(c, sec, "feed_velocity", SF_INI_POS, &hc->feed_velocity));
  hc->feed_width = fmax(4 * dref, hc->q / (0.15 * hc->feed_velocity));
  const char *fxs = sf_ini_get(c, sec, "feed_x");
  if (fxs) { /* a bare number may be 0 (a length with a unit must be > 0) */
    double v;
    if (!sf_ini_parse_nums(fxs, &v, 1) || v < 0)
      SF_CHECK(sf_ini_len(c, sec, "feed_x", 0, &hc->feed_x));
    else
      hc->feed_x = v;
  }
  SF_CHECK(sf_ini_len(c, sec, "feed_width", 0, &hc->feed_width));
  SF_CHECK(sf_ini_len(c, sec, "drop", 0, &hc->drop));
  SF_CHECK(sf_ini_len(c, sec, "band", 0, &hc->band));
  if (hc->feed_x + hc->feed_width > hc->W) {
    /* without a feed_width key the width is derived from q: name q's line, not the header's */
    if (sf_ini_get(c, sec, "feed_width"))
      return sf_ini_errf(c, sec, "feed_width", "the feed zone (feed_x + feed_width = %g m) must fit in W = %g m",
                         hc->feed_x + hc->feed_width, hc->W);
    return sf_ini_errf(c, sec, "q",
                       "the feed zone derived from q (feed_width = max(4 d_ref, q / (0.15 feed_velocity)) = %g m, from "
                       "feed_x = %g m) must fit in W = %g m: lower q, or give feed_width",
                       hc->feed_width, hc->feed_x, hc->W);
  }
  hc->freeze_depth = 0.0; /* off */
  SF_CHECK(sf_ini_len(c, sec, "freeze_depth", 0, &hc->freeze_depth));
  hc->freeze_speed = def("freeze_speed", dref);
  SF_CHECK(sf_ini_num(c, sec, "freeze_speed", SF_INI_POS, &hc->freeze_speed));
  double seed = def("seed", dref);
  SF_CHECK(sf_ini_num(c, sec, "seed", SF_INI_INT_NONNEG, &seed));
  hc->seed = (uint64_t)seed;
  return SF_OK;
}

static sf_status read_run(const sf_ini *ci, sf_heap_config *hc) {
  const char *sec = "heap";
  const double dref = hc->d_ref;
  sf_ini scaled = *ci;
  scaled.d_l = dref;
  scaled.d_s = hc->density_mode ? hc->d : hc->d_s;
  const sf_ini *c = &scaled;
  hc->t_end = -1;
  hc->t_after_steady = -1;
  SF_CHECK(sf_ini_num(c, sec, "t_end", SF_INI_POS, &hc->t_end));
  SF_CHECK(sf_ini_num(c, sec, "t_after_steady", SF_INI_NONNEG, &hc->t_after_steady));
  hc->surface_interval = def("surface_interval", dref);
  hc->surface_bin = def("surface_bin", dref);
  hc->steady_tol_x = def("steady_tol_x", dref);
  hc->steady_tol_t = def("steady_tol_t", dref);
  SF_CHECK(sf_ini_num(c, sec, "surface_interval", SF_INI_POS, &hc->surface_interval));
  SF_CHECK(sf_ini_len(c, sec, "surface_bin", 0, &hc->surface_bin));
  SF_CHECK(sf_ini_num(c, sec, "steady_tol_x", SF_INI_POS, &hc->steady_tol_x));
  SF_CHECK(sf_ini_num(c, sec, "steady_tol_t", SF_INI_POS, &hc->steady_tol_t));
  if (!(hc->W / hc->surface_bin <= SF_SURF_MAXBINS))
    return sf_ini_errf(
        c, sec, "w",
        "W = %g m is %.3g surface bins of %g m, more than the surface tracker's %d (check the value and its unit)",
        hc->W, hc->W / hc->surface_bin, hc->surface_bin, SF_SURF_MAXBINS);
  if (hc->t_end < 0 && hc->t_after_steady < 0)
    return sf_ini_errf(c, sec, "t_end", "required key is missing (give t_end, t_after_steady, or both)");
  hc->dump_interval = heap_dump_interval;
  return SF_OK;
}

sf_status sf_heap_config_read(const sf_ini *c, sf_heap_config *hc) {
  memset(hc, 0, sizeof *hc);
  SF_CHECK(read_species(c, hc));
  SF_CHECK(read_geometry_feed(c, hc));
  return read_run(c, hc);
}

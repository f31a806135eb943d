/* Outputs of the continuum model: the concentration field as CSV (with '#' metadata lines
 * and a header row) and as a legacy VTK structured-points file (cell data, readable by
 * ParaView and VisIt), the deposition profile c(x) at z = -delta as CSV, a summary.json of
 * the parameters and diagnostics, and gnuplot scripts with their PNGs (a heat map of the
 * field like the paper's supplementary figure, and the deposition profile).
 *
 * Every file is written to a temporary name and renamed (sf_afile). gnuplot runs as a child
 * process (fork and exec) in the output directory, so the scripts left there can be re-run
 * by hand; when gnuplot is not installed the PNGs are skipped with a warning. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "segflux/gnuplot.h"
#include "segflux/continuum.h"
#include "segflux/version.h"

const char *sf_ads_cname(const sf_ads *a) { return a->par.kind == SF_ADS_SIZE ? "c_s" : "c_H"; }
static const char *sink_name(const sf_ads *a) { return a->par.kind == SF_ADS_SIZE ? "s" : "H"; }
static const char *rise_name(const sf_ads *a) { return a->par.kind == SF_ADS_SIZE ? "l" : "L"; }

static const char *seg_name(sf_ads_seg s) {
  return s == SF_ADS_SEG_LINEAR ? "linear" : s == SF_ADS_SEG_QUADRATIC ? "quadratic" : s == SF_ADS_SEG_SL ? "savage-lun" : "none";
}

static void write_meta(FILE *f, const sf_ads *a) {
  const sf_ads_params *p = &a->par;
  fprintf(f, "# segflux %s continuum (advection-diffusion-segregation model of the bounded heap)\n", SF_VERSION_STRING);
  if (p->source[0]) fprintf(f, "# config: %s\n", p->source);
  if (p->kind == SF_ADS_SIZE)
    fprintf(f, "# species: size-bidisperse, d_s = %.6g m, d_l = %.6g m, R = %.6g, c_s,inlet = %.6g\n", p->d_s, p->d_l,
            a->R, p->c_inlet);
  else
    fprintf(f, "# species: density-bidisperse, d = %.6g m, rho_L = %.6g kg/m3, rho_H = %.6g kg/m3, R_D = %.6g, "
               "c_H,inlet = %.6g\n",
            p->d, p->rho_L, p->rho_H, a->R, p->c_inlet);
  fprintf(f, "# heap: L = %.6g m, delta = %.6g m, q = %.6g m2/s, alpha = %.6g deg, k = %.6g, v_r = %.6g m/s\n", p->L,
          p->delta, p->q, p->alpha * 180.0 / 3.14159265358979323846, p->k, a->v_r);
  if (p->seg == SF_ADS_SEG_LINEAR)
    fprintf(f, "# segregation: linear, S = %.6g m%s\n", a->Ssc, p->S > 0 ? " (given)" : "");
  else if (p->seg == SF_ADS_SEG_QUADRATIC)
    fprintf(f, "# segregation: quadratic, A_%s = %.6g, B_%s = %.6g (A_%s = %.6g, B_%s = %.6g), scale d = %.6g m\n",
            rise_name(a), p->A_l, rise_name(a), p->B_l, sink_name(a), p->A_l + p->B_l, sink_name(a), -p->B_l, a->dref);
  else if (p->seg == SF_ADS_SEG_SL)
    fprintf(f, "# segregation: Savage-Lun, Ebar = %.6g, M/N = %.6g, k_av = %.6g, k_LT = %.6g, w_p scaled by %s gammadot\n",
            p->sl.Ebar, p->sl.MN, p->sl.kav, p->sl.klt, p->sl.scale_ds ? "d_s" : "d_l");
  else
    fprintf(f, "# segregation: none\n");
  if (p->D > 0) fprintf(f, "# diffusion: constant D = %.6g m2/s\n", p->D);
  else fprintf(f, "# diffusion: D = C_D gammadot dbar^2, C_D = %.6g\n", p->C_D);
  fprintf(f, "# grid: nx = %d, nz = %d, dx = %.6g m, dz = %.6g m, x scheme %s%s, z scheme %s, mode %s\n", p->nx, p->nz,
          a->dx, a->dz, p->xscheme == SF_ADS_X_TVD ? "tvd" : "upwind",
          p->xscheme == SF_ADS_X_TVD ? (p->limiter == SF_ADS_LIM_VANALBADA ? " (vanalbada)" : " (vanleer)") : "",
          p->zscheme == SF_ADS_Z_HYBRID ? "hybrid" : "upwind", p->mode == SF_ADS_TRANSIENT ? "transient" : "steady");
  if (p->mode == SF_ADS_TRANSIENT) fprintf(f, "# time: t = %.6g s, dt = %.6g s, steps = %ld\n", a->t, p->dt, a->steps);
  fprintf(f, "# groups: Lambda = S L/delta^2 = %.6g, Pe = 2 q delta/(D L) = %.6g\n", a->Lambda, a->Pe);
  fprintf(f, "# balance: fed = %.10g m2/s, deposited = %.10g m2/s, relative error %.3e\n", a->fed, a->deposited,
          a->mass_rel_err);
}

/* u, w, gammadot of cell (i, j) at centre (x, z): the exponential profiles at the centre, or
 * the cell values of measured kinematics. */
static void kin_at(const sf_ads *a, int i, int j, double x, double z, double *u, double *w, double *gd) {
  if (a->par.kin == SF_ADS_KIN_MEASURED) {
    sf_ads_cell_kin(a, i, j, u, w, gd);
    return;
  }
  *u = sf_ads_u(a, x, z);
  *w = sf_ads_w(a, z);
  *gd = sf_ads_gammadot(a, x, z);
}

sf_status sf_ads_write_field_csv(const sf_ads *a, const char *path) {
  const sf_ads_params *p = &a->par;
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  write_meta(f, a);
  fprintf(f, "# one row per cell (centre x, z), x fastest; units: m, m/s, 1/s, m2/s\n");
  fprintf(f, "x,z,%s,u,w,gammadot,D,wp_%s,wp_%s\n", sf_ads_cname(a), sink_name(a), rise_name(a));
  for (int j = 0; j < p->nz; j++) {
    const double z = -p->delta + (j + 0.5) * a->dz;
    for (int i = 0; i < p->nx; i++) {
      const double x = (i + 0.5) * a->dx, c = a->c[(size_t)i * p->nz + j];
      double u, w, gd, ws, wr;
      kin_at(a, i, j, x, z, &u, &w, &gd);
      sf_ads_wp(a, gd, c, &ws, &wr);
      fprintf(f, "%.8g,%.8g,%.10g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g\n", x, z, c, u, w, gd, sf_ads_diffusivity(a, gd, c), ws,
              wr);
    }
  }
  return sf_afile_commit(&af);
}

static void vtk_scalars(FILE *f, const sf_ads *a, const char *name, int what) {
  const sf_ads_params *p = &a->par;
  fprintf(f, "SCALARS %s double 1\nLOOKUP_TABLE default\n", name);
  for (int j = 0; j < p->nz; j++) {
    const double z = -p->delta + (j + 0.5) * a->dz;
    for (int i = 0; i < p->nx; i++) {
      const double x = (i + 0.5) * a->dx, c = a->c[(size_t)i * p->nz + j];
      double u, w, gd, v = c, ws, wr;
      kin_at(a, i, j, x, z, &u, &w, &gd);
      sf_ads_wp(a, gd, c, &ws, &wr);
      switch (what) {
        case 1: v = gd; break;
        case 2: v = sf_ads_diffusivity(a, gd, c); break;
        case 3: v = ws; break;
        case 4: v = wr; break;
        default: break;
      }
      fprintf(f, "%.10g\n", v);
    }
  }
}

sf_status sf_ads_write_vtk(const sf_ads *a, const char *path) {
  const sf_ads_params *p = &a->par;
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f, "# vtk DataFile Version 3.0\n");
  fprintf(f, "segflux continuum %s field: x along the free surface, y = z normal to it (m), cell data\n",
          sf_ads_cname(a));
  fprintf(f, "ASCII\nDATASET STRUCTURED_POINTS\n");
  fprintf(f, "DIMENSIONS %d %d 1\nORIGIN 0 %.10g 0\nSPACING %.10g %.10g 1\n", p->nx + 1, p->nz + 1, -p->delta, a->dx,
          a->dz);
  fprintf(f, "CELL_DATA %zu\n", (size_t)p->nx * p->nz);
  char name[32];
  vtk_scalars(f, a, sf_ads_cname(a), 0);
  vtk_scalars(f, a, "gammadot", 1);
  vtk_scalars(f, a, "D", 2);
  snprintf(name, sizeof name, "wp_%s", sink_name(a));
  vtk_scalars(f, a, name, 3);
  snprintf(name, sizeof name, "wp_%s", rise_name(a));
  vtk_scalars(f, a, name, 4);
  fprintf(f, "VECTORS velocity double\n");
  for (int j = 0; j < p->nz; j++) {
    const double z = -p->delta + (j + 0.5) * a->dz;
    for (int i = 0; i < p->nx; i++) {
      const double x = (i + 0.5) * a->dx;
      double u, w, gd;
      kin_at(a, i, j, x, z, &u, &w, &gd);
      fprintf(f, "%.10g %.10g 0\n", u, w);
    }
  }
  return sf_afile_commit(&af);
}

sf_status sf_ads_write_deposition_csv(const sf_ads *a, const char *path) {
  const sf_ads_params *p = &a->par;
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  write_meta(f, a);
  fprintf(f, "# deposition at z = -delta: %s is the concentration of the material leaving the layer (the outflow "
             "face value), flux_%s = v_r %s its volume flux per unit area (m/s)\n",
          sf_ads_cname(a), sink_name(a), sf_ads_cname(a));
  fprintf(f, "x,%s,flux_%s\n", sf_ads_cname(a), sink_name(a));
  for (int i = 0; i < p->nx; i++)
    fprintf(f, "%.8g,%.10g,%.8g\n", (i + 0.5) * a->dx, a->c_dep[i], a->v_r * a->c_dep[i]);
  return sf_afile_commit(&af);
}

static void json_str(FILE *f, const char *s) {
  fputc('"', f);
  for (; *s; s++) {
    if (*s == '"' || *s == '\\') fprintf(f, "\\%c", *s);
    else if ((unsigned char)*s < 0x20) fprintf(f, "\\u%04x", (unsigned char)*s);
    else fputc(*s, f);
  }
  fputc('"', f);
}

static void json_num(FILE *f, double v) {
  if (isfinite(v)) fprintf(f, "%.10g", v);
  else fprintf(f, "null");
}

sf_status sf_ads_write_summary_json(const sf_ads *a, const char *path) {
  const sf_ads_params *p = &a->par;
  sf_afile af;
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f, "{\n  \"segflux\": ");
  json_str(f, SF_VERSION_STRING);
  fprintf(f, ",\n  \"config\": ");
  json_str(f, p->source);
  fprintf(f, ",\n  \"species\": {\"kind\": \"%s\", ", p->kind == SF_ADS_SIZE ? "size" : "density");
  if (p->kind == SF_ADS_SIZE) fprintf(f, "\"d_s\": %.10g, \"d_l\": %.10g, ", p->d_s, p->d_l);
  else fprintf(f, "\"d\": %.10g, \"rho_L\": %.10g, \"rho_H\": %.10g, ", p->d, p->rho_L, p->rho_H);
  fprintf(f, "\"R\": %.10g, \"c_inlet\": %.10g},\n", a->R, p->c_inlet);
  fprintf(f, "  \"heap\": {\"L\": %.10g, \"delta\": %.10g, \"q\": %.10g, \"alpha_deg\": %.10g, \"k\": %.10g, "
             "\"v_r\": %.10g},\n",
          p->L, p->delta, p->q, p->alpha * 180.0 / 3.14159265358979323846, p->k, a->v_r);
  fprintf(f, "  \"segregation\": {\"model\": \"%s\", \"S\": ", seg_name(p->seg));
  json_num(f, p->seg == SF_ADS_SEG_LINEAR ? a->Ssc : NAN);
  fprintf(f, ", \"C\": ");
  json_num(f, p->seg == SF_ADS_SEG_LINEAR && !(p->S > 0) ? a->C_used : NAN);
  fprintf(f, ", \"A_l\": ");
  json_num(f, p->A_l);
  fprintf(f, ", \"B_l\": ");
  json_num(f, p->B_l);
  if (p->seg == SF_ADS_SEG_SL)
    fprintf(f, ", \"Ebar\": %.10g, \"MN\": %.10g, \"kav\": %.10g, \"klt\": %.10g, \"scale\": \"%s\"", p->sl.Ebar,
            p->sl.MN, p->sl.kav, p->sl.klt, p->sl.scale_ds ? "d_s" : "d_l");
  fprintf(f, "},\n  \"diffusion\": {\"C_D\": ");
  json_num(f, p->D > 0 ? NAN : p->C_D);
  fprintf(f, ", \"D\": ");
  json_num(f, p->D > 0 ? p->D : NAN);
  fprintf(f, "},\n  \"grid\": {\"nx\": %d, \"nz\": %d, \"scheme\": \"%s\", \"limiter\": \"%s\", \"zscheme\": \"%s\", "
             "\"mode\": \"%s\"},\n",
          p->nx, p->nz, p->xscheme == SF_ADS_X_TVD ? "tvd" : "upwind",
          p->limiter == SF_ADS_LIM_VANALBADA ? "vanalbada" : "vanleer",
          p->zscheme == SF_ADS_Z_HYBRID ? "hybrid" : "upwind", p->mode == SF_ADS_TRANSIENT ? "transient" : "steady");
  fprintf(f, "  \"groups\": {\"Lambda\": ");
  json_num(f, a->Lambda);
  fprintf(f, ", \"Pe\": ");
  json_num(f, a->Pe);
  fprintf(f, "},\n  \"result\": {\"fed\": %.12g, \"deposited\": %.12g, \"out_end\": %.12g, \"inventory\": %.12g, "
             "\"mass_rel_err\": %.3e, \"c_min\": %.12g, \"c_max\": %.12g, \"sweeps\": %d, \"last_change\": ",
          a->fed, a->deposited, a->out_end, a->inventory, a->mass_rel_err, a->c_min, a->c_max, a->sweeps);
  json_num(f, a->last_change);
  fprintf(f, ", \"newton_iterations\": %ld, \"steps\": %ld, \"t\": %.10g, \"solve_seconds\": %.6f}\n}\n", a->newton_its,
          a->steps, a->t, a->solve_seconds);
  return sf_afile_commit(&af);
}

/* ---- gnuplot ---- */

sf_status sf_ads_gnuplot(const char *dir, const char *script, int *ran) {
  return sf_gnuplot_run(dir, script, "PNG", ran);
}

/* The terminal lines shared by every script: pngcairo when available, else png. */
static void gp_terminal(FILE *f, int w, int h, const char *png) {
  fprintf(f, "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size %d,%d font ',11'\n} else {\n"
             "  set terminal png size %d,%d\n}\n",
          w, h, w, h);
  fprintf(f, "set output '%s'\nset datafile separator ','\n", png);
}

/* Jet-like palette, as in the paper's supplementary figure. */
static void gp_palette(FILE *f) {
  fprintf(f, "set palette defined (0 '#00008f', 0.125 '#0000ff', 0.375 '#00ffff', 0.625 '#ffff00', 0.875 '#ff0000', 1 "
             "'#800000')\n");
}

static sf_status write_plot_scripts(const sf_ads *a, const char *dir, const sf_ads_profile *dem) {
  const sf_ads_params *p = &a->par;
  char path[SF_ADS_PATH_LEN + 64];
  const char *cn = sf_ads_cname(a);
  const char *cl = p->kind == SF_ADS_SIZE ? "c_s" : "c_H";
  sf_afile af;
  snprintf(path, sizeof path, "%s/field.gp", dir);
  SF_CHECK(sf_afile_open(&af, path, "w"));
  FILE *f = af.fp;
  fprintf(f, "# segflux continuum: heat map of %s(x, z); run with 'gnuplot field.gp' in this directory\n", cn);
  gp_terminal(f, 1400, 430, "field.png");
  gp_palette(f);
  fprintf(f, "set key autotitle columnhead\nset xlabel 'x (m)'\nset ylabel 'z (m)'\nset cblabel '%s'\n", cl);
  fprintf(f, "set xrange [0:%.10g]\nset yrange [%.10g:0]\nset cbrange [0:1]\n", p->L, -p->delta);
  fprintf(f, "set title '%s, %s segregation velocity, %s_{,inlet} = %.3g'\n", cn, seg_name(p->seg), cl, p->c_inlet);
  fprintf(f, "plot 'field.csv' using 1:2:3 with image notitle\n");
  SF_CHECK(sf_afile_commit(&af));

  if (dem) {
    snprintf(path, sizeof path, "%s/dem_deposition.csv", dir);
    SF_CHECK(sf_afile_open(&af, path, "w"));
    fprintf(af.fp, "# DEM deposition profile copied from %s\nx,%s\n", dem->path, cn);
    for (int k = 0; k < dem->n; k++) fprintf(af.fp, "%.10g,%.10g\n", dem->x[k], dem->c[k]);
    SF_CHECK(sf_afile_commit(&af));
  }
  snprintf(path, sizeof path, "%s/deposition.gp", dir);
  SF_CHECK(sf_afile_open(&af, path, "w"));
  f = af.fp;
  fprintf(f, "# segflux continuum: deposited %s(x) at z = -delta; run with 'gnuplot deposition.gp' here\n", cn);
  gp_terminal(f, 900, 500, "deposition.png");
  fprintf(f, "set key autotitle columnhead\nset xlabel 'x (m)'\nset ylabel 'deposited %s'\n", cl);
  fprintf(f, "set xrange [0:%.10g]\nset yrange [0:1]\nset grid\nset key top right\n", p->L);
  fprintf(f, "plot 'deposition.csv' using 1:2 with lines lw 2 lc rgb '#c00000' title 'model (%s)', \\\n",
          seg_name(p->seg));
  if (dem) fprintf(f, "     'dem_deposition.csv' using 1:2 with linespoints lw 1.5 lc rgb '#0040c0' title 'DEM', \\\n");
  fprintf(f, "     %.10g with lines dt 2 lc rgb '#606060' title '%s_{,inlet}'\n", p->c_inlet, cl);
  return sf_afile_commit(&af);
}

sf_status sf_ads_write_outputs(const sf_ads *a, const char *dir, int plot, const sf_ads_profile *dem) {
  char path[SF_ADS_PATH_LEN + 64];
  SF_CHECK(sf_mkdir_p(dir));
  snprintf(path, sizeof path, "%s/field.csv", dir);
  SF_CHECK(sf_ads_write_field_csv(a, path));
  snprintf(path, sizeof path, "%s/field.vtk", dir);
  SF_CHECK(sf_ads_write_vtk(a, path));
  snprintf(path, sizeof path, "%s/deposition.csv", dir);
  SF_CHECK(sf_ads_write_deposition_csv(a, path));
  snprintf(path, sizeof path, "%s/summary.json", dir);
  SF_CHECK(sf_ads_write_summary_json(a, path));
  SF_CHECK(write_plot_scripts(a, dir, dem));
  if (plot) {
    int ran;
    SF_CHECK(sf_ads_gnuplot(dir, "field.gp", &ran));
    if (ran) SF_CHECK(sf_ads_gnuplot(dir, "deposition.gp", &ran));
  }
  return SF_OK;
}

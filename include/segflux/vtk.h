/* segflux VTK output for ParaView: particles as a VTK XML UnstructuredGrid (.vtu), walls as a
 * VTK XML PolyData (.vtp), and a ParaView collection (.pvd) that strings the frames of a run
 * into a time series. Binary data are raw appended (header_type UInt64, host byte order);
 * every file is written to a temporary name and renamed (sf_afile), so ParaView never sees a
 * half-written frame. The layout is described in docs/output.md. */
#ifndef SEGFLUX_VTK_H
#define SEGFLUX_VTK_H

#include <stddef.h>

#include "segflux/dem.h"

/* Largest number of vertices of a wall polygon: a plane cuts a box in at most a hexagon. */
#define SF_VTK_MAX_POLY 6

/* Write the particles of sim to path (.vtu): one VTK_VERTEX per particle, points = positions,
 * point data named as LIGGGHTS' dump custom/vtk does: id (Int64), type (Int32, species + 1),
 * radius, mass, density (Float64; density of the species), v and omega (Float64 x 3), fixed
 * (UInt8, 1 for frozen or stuck particles). Field data: TimeValue (s) and Step. Works for
 * sim->p.n == 0, and before or after sf_sim_setup. */
sf_status sf_vtk_write_particles(const sf_sim *sim, const char *path);

/* Write the walls of sim to path (.vtp), one polygon per wall: a bounded wall as its
 * rectangle p +- hu u +- hv v, an infinite wall as its intersection with the domain box
 * sim->lo..hi. Walls that do not cut the box are left out; the cell data say which wall
 * each polygon is: wall (Int32 index into sim->walls), sticking and bounded (UInt8), normal
 * and force (Float64 x 3). Polygons are wound counter-clockwise about the wall normal. */
sf_status sf_vtk_write_walls(const sf_sim *sim, const char *path);

/* The polygon drawn for wall w in the box lo..hi: writes its vertices (counter-clockwise
 * about w->n) to pts and returns their number, 4 for a bounded wall, 3 to 6 for an infinite
 * plane that cuts the box, 0 when it does not (or only touches an edge or a corner). w must
 * have a unit normal and, when bounded, a unit axis u normal to it (as sf_sim_add_wall
 * leaves them). */
int sf_vtk_wall_polygon(const sf_wall *w, const double lo[3], const double hi[3],
                        double pts[SF_VTK_MAX_POLY][3]);

/* A ParaView collection (.pvd): a list of (time, file) entries, file names relative to the
 * directory of the .pvd. */
typedef struct sf_pvd sf_pvd;

/* Create an empty collection. With path != NULL every sf_pvd_add rewrites path (atomically),
 * so the collection on disk is complete after each frame; with NULL nothing is written until
 * sf_pvd_write. */
sf_status sf_pvd_create(sf_pvd **out, const char *path);
void sf_pvd_destroy(sf_pvd **pvd);
/* Add the entry (time, relative_file); an entry with the same time is replaced (a frame
 * written again after a restart). time must be finite, relative_file non-empty. */
sf_status sf_pvd_add(sf_pvd *pvd, double time, const char *relative_file);
/* Write the collection to path, atomically, entries in the order they were added. */
sf_status sf_pvd_write(const sf_pvd *pvd, const char *path);
/* Append the entries of the collection file path whose time is <= tmax (for resuming a run
 * from a checkpoint at tmax: later frames will be written again). The file is not rewritten
 * here. A missing file is SF_EIO, one that is not a collection written by sf_pvd_write is
 * SF_EFORMAT. */
sf_status sf_pvd_load(sf_pvd *pvd, const char *path, double tmax);
size_t sf_pvd_count(const sf_pvd *pvd);
/* Entry k (k < sf_pvd_count): its time and file (owned by pvd). */
void sf_pvd_entry(const sf_pvd *pvd, size_t k, double *time, const char **file);

#endif

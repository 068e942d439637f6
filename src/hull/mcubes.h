/* Marching cubes over the interval grid (src/hull/grid.h). Crossings on
 * the ray axis sit at the exact interval ends; across rays (no samples in
 * between) at the midpoint. The case table is generated, not typed in: on
 * every cube face each "entering" crossing is joined to the next
 * "leaving" one counter-clockwise, which keeps diagonal inside corners
 * apart on every face. Both cubes sharing a face take the same decision,
 * so the mesh is closed; the face loops are oriented, so it is
 * consistently oriented, counter-clockwise seen from outside. */
#ifndef HC_HULL_MCUBES_H
#define HC_HULL_MCUBES_H

#include "grid.h"
#include "mesh.h"

/* Appends the surface of g to m (world coordinates). */
hc_status hc_mcubes(const hc_hull_grid *g, hc_mesh *m);
/* The same on `threads` threads: slabs of cell rows (along w) with about
 * equal numbers of intervals, each with its own vertices; the vertices on
 * a slab's first row are taken from the slab below and the others
 * numbered in scan order, so the mesh is the single-threaded one, vertex
 * for vertex and triangle for triangle. */
hc_status hc_mcubes_threads(const hc_hull_grid *g, int threads, hc_mesh *m);

/* Triangles of case `mask` (bit c = corner c inside; corner bits: 1 = +u,
 * 2 = +w, 4 = +axis) as edge indices; returns the count. Edge e joins
 * corners hc_mc_edge[e][0] and hc_mc_edge[e][1]. For tests. */
int hc_mc_case(int mask, int tri[12][3]);
extern const int hc_mc_edge[12][2];

#endif

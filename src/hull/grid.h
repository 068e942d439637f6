/* The interval grid: the hull as exact inside intervals along rays.
 *
 * Nodes (i, j, k) sit at origin + (i, j, k) * voxel. Rays run along one
 * world axis (`axis`) through every node of the other two; a column is
 * one ray, indexed c = iw * n[u] + iu with u = (axis + 1) % 3 fastest and
 * w = (axis + 2) % 3. A column's intervals [s, e] (node units along the
 * axis, sorted, disjoint) say node k is inside when s <= k <= e. The grid
 * spans the box plus one voxel on each side and its outermost nodes are
 * always outside, so the surface is closed. */
#ifndef HC_HULL_GRID_H
#define HC_HULL_GRID_H

#include "../core/status.h"

typedef struct hc_hull_grid {
  int axis, u, w;
  int n[3];
  double origin[3], voxel;
  int ncols;
  int *col;   /* ncols + 1 offsets (in intervals) */
  float *end; /* 2 floats per interval: s, e */
} hc_hull_grid;

/* Grid over the box lo..hi: voxel > 0 sets the edge, else cells = the
 * number of cells on the longest side. Rays run along the axis with the
 * most nodes (fewest rays). No intervals yet. */
hc_status hc_grid_setup(hc_hull_grid *g, const double lo[3], const double hi[3],
                        int cells, double voxel);
void hc_grid_release(hc_hull_grid *g);
/* The box the grid's nodes span: lo = origin, hi = origin + (n - 1) voxel
 * (the requested box plus the grid's padding). */
void hc_grid_extent(const hc_hull_grid *g, double lo[3], double hi[3]);
/* World position of node (iu, iw) of the column plane and k on the axis. */
void hc_grid_node(const hc_hull_grid *g, int iu, int iw, double k, double X[3]);
/* Node occupancy (0 outside the grid). */
int hc_grid_inside(const hc_hull_grid *g, int iu, int iw, int k);
/* Occupancy at a world point: nearest column, exact along the axis. */
int hc_grid_inside_point(const hc_hull_grid *g, const double X[3]);
/* Number of inside nodes. */
long hc_grid_count(const hc_hull_grid *g);

/* Collects intervals column by column (any column order, each column's
 * intervals in order), then builds g->col / g->end. */
typedef struct hc_grid_builder {
  int *cols;
  float *se;
  long n, cap;
} hc_grid_builder;
hc_status hc_grid_builder_add(hc_grid_builder *b, int col, float s, float e);
/* Merges builders (e.g. one per thread) into g; frees them. */
hc_status hc_grid_finish(hc_hull_grid *g, hc_grid_builder *b, int nb);
void hc_grid_builder_free(hc_grid_builder *b);

#endif

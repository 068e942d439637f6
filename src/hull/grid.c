#include "grid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

hc_status hc_grid_setup(hc_hull_grid *g, const double lo[3], const double hi[3],
                        int cells, double voxel) {
  memset(g, 0, sizeof *g);
  double ext[3], longest = 0;
  for (int d = 0; d < 3; d++) {
    ext[d] = hi[d] - lo[d];
    if (!(ext[d] >= 0) || !isfinite(ext[d]))
      return hc_fail(HC_E_INVAL, "bounding box: axis %d from %g to %g", d,
                     lo[d], hi[d]);
    longest = fmax(longest, ext[d]);
  }
  if (!(voxel > 0)) {
    if (cells < 2 || cells > 4096)
      return hc_fail(HC_E_INVAL, "grid %d: need 2..4096 cells", cells);
    voxel = longest / cells;
  }
  if (!(voxel > 0) || !isfinite(voxel))
    return hc_fail(HC_E_INVAL, "voxel %g for a box of side %g", voxel, longest);
  double total = 1;
  int best = 0;
  for (int d = 0; d < 3; d++) {
    double c = ceil(ext[d] / voxel - 1e-9);
    if (c > 8192)
      return hc_fail(HC_E_INVAL, "voxel %g: %g cells on axis %d (max 8192)",
                     voxel, c, d);
    g->n[d] = (int)c + 3; /* one padding node each side, outside always */
    g->origin[d] = 0.5 * (lo[d] + hi[d]) - 0.5 * (g->n[d] - 1) * voxel;
    total *= g->n[d];
    if (g->n[d] > g->n[best])
      best = d;
  }
  if (total > 2e9)
    return hc_fail(HC_E_INVAL, "grid of %.3g nodes is too large", total);
  g->voxel = voxel;
  g->axis = best;
  g->u = (best + 1) % 3;
  g->w = (best + 2) % 3;
  g->ncols = g->n[g->u] * g->n[g->w];
  g->col = calloc((size_t)g->ncols + 1, sizeof *g->col);
  if (!g->col)
    return hc_fail(HC_E_NOMEM, "grid columns");
  return HC_OK;
}

void hc_grid_release(hc_hull_grid *g) {
  free(g->col);
  free(g->end);
  memset(g, 0, sizeof *g);
}

void hc_grid_extent(const hc_hull_grid *g, double lo[3], double hi[3]) {
  for (int d = 0; d < 3; d++) {
    lo[d] = g->origin[d];
    hi[d] = g->origin[d] + (g->n[d] - 1) * g->voxel;
  }
}

void hc_grid_node(const hc_hull_grid *g, int iu, int iw, double k,
                  double X[3]) {
  X[g->u] = g->origin[g->u] + iu * g->voxel;
  X[g->w] = g->origin[g->w] + iw * g->voxel;
  X[g->axis] = g->origin[g->axis] + k * g->voxel;
}

static int column_inside(const hc_hull_grid *g, int c, double k) {
  for (int i = g->col[c]; i < g->col[c + 1]; i++)
    if (g->end[2 * i] <= k && k <= g->end[2 * i + 1])
      return 1;
  return 0;
}

int hc_grid_inside(const hc_hull_grid *g, int iu, int iw, int k) {
  if (iu < 0 || iw < 0 || iu >= g->n[g->u] || iw >= g->n[g->w] || k < 0 ||
      k >= g->n[g->axis])
    return 0;
  return column_inside(g, iw * g->n[g->u] + iu, k);
}

int hc_grid_inside_point(const hc_hull_grid *g, const double X[3]) {
  int iu = (int)floor((X[g->u] - g->origin[g->u]) / g->voxel + 0.5);
  int iw = (int)floor((X[g->w] - g->origin[g->w]) / g->voxel + 0.5);
  double k = (X[g->axis] - g->origin[g->axis]) / g->voxel;
  if (iu < 0 || iw < 0 || iu >= g->n[g->u] || iw >= g->n[g->w])
    return 0;
  return column_inside(g, iw * g->n[g->u] + iu, k);
}

long hc_grid_count(const hc_hull_grid *g) {
  long n = 0;
  for (int c = 0; c < g->ncols; c++)
    for (int i = g->col[c]; i < g->col[c + 1]; i++)
      n += (long)floor(g->end[2 * i + 1]) - (long)ceil(g->end[2 * i]) + 1;
  return n;
}

hc_status hc_grid_builder_add(hc_grid_builder *b, int col, float s, float e) {
  if (b->n == b->cap) {
    long cap = b->cap ? 2 * b->cap : 4096;
    int *c = realloc(b->cols, (size_t)cap * sizeof *c);
    if (c)
      b->cols = c;
    float *se = realloc(b->se, (size_t)cap * 2 * sizeof *se);
    if (se)
      b->se = se;
    if (!c || !se)
      return hc_fail(HC_E_NOMEM, "hull intervals");
    b->cap = cap;
  }
  b->cols[b->n] = col;
  b->se[2 * b->n] = s;
  b->se[2 * b->n + 1] = e;
  b->n++;
  return HC_OK;
}

void hc_grid_builder_free(hc_grid_builder *b) {
  free(b->cols);
  free(b->se);
  memset(b, 0, sizeof *b);
}

/* Counting sort by column; within a column the builders' order is kept
 * (one builder per column, intervals added in order). */
hc_status hc_grid_finish(hc_hull_grid *g, hc_grid_builder *b, int nb) {
  long total = 0;
  memset(g->col, 0, ((size_t)g->ncols + 1) * sizeof *g->col);
  for (int j = 0; j < nb; j++) {
    total += b[j].n;
    for (long i = 0; i < b[j].n; i++)
      g->col[b[j].cols[i] + 1]++;
  }
  hc_status s = HC_OK;
  free(g->end);
  g->end = malloc((size_t)(total ? total : 1) * 2 * sizeof *g->end);
  int *fill = malloc(((size_t)g->ncols + 1) * sizeof *fill);
  if (!g->end || !fill || total > 0x7fffffff)
    s = hc_fail(HC_E_NOMEM, "hull grid: %ld intervals", total);
  for (int c = 0; s == HC_OK && c < g->ncols; c++)
    g->col[c + 1] += g->col[c];
  if (s == HC_OK)
    memcpy(fill, g->col, ((size_t)g->ncols + 1) * sizeof *fill);
  for (int j = 0; j < nb; j++) {
    for (long i = 0; s == HC_OK && i < b[j].n; i++) {
      int k = fill[b[j].cols[i]]++;
      g->end[2 * k] = b[j].se[2 * i];
      g->end[2 * k + 1] = b[j].se[2 * i + 1];
    }
    hc_grid_builder_free(&b[j]);
  }
  free(fill);
  return s;
}

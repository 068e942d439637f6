#include "mcubes.h"

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../core/parallel.h"

/* Edges as corner pairs: 0-3 along u, 4-7 along w, 8-11 along the axis. */
const int hc_mc_edge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                               {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

static signed char mc_tri[256][12][3];
static unsigned char mc_ntri[256];
static pthread_once_t mc_once = PTHREAD_ONCE_INIT;

static int edge_of(int a, int b) {
  for (int e = 0; e < 12; e++)
    if ((hc_mc_edge[e][0] == a && hc_mc_edge[e][1] == b) ||
        (hc_mc_edge[e][0] == b && hc_mc_edge[e][1] == a))
      return e;
  return -1;
}

/* Corners of face (axis f, side s) counter-clockwise seen from outside:
 * with (f, p, q) cyclic, (p, q) = (0,0) (1,0) (1,1) (0,1) is
 * counter-clockwise seen from +f; the -f face runs the other way. */
static void face_corners(int f, int s, int q[4]) {
  static const int pq[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  int p = (f + 1) % 3, qq = (f + 2) % 3;
  for (int i = 0; i < 4; i++) {
    int j = s ? i : 3 - i;
    q[i] = s << f | pq[j][0] << p | pq[j][1] << qq;
  }
}

/* next[e]: the crossing that follows e along the surface's boundary. */
static void case_links(int mask, int next[12]) {
  for (int e = 0; e < 12; e++)
    next[e] = -1;
  for (int f = 0; f < 3; f++)
    for (int s = 0; s < 2; s++) {
      int q[4], in[4];
      face_corners(f, s, q);
      for (int i = 0; i < 4; i++)
        in[i] = mask >> q[i] & 1;
      for (int i = 0; i < 4; i++) {
        if (in[i] || !in[(i + 1) % 4])
          continue; /* not entering: out -> in at edge i */
        for (int j = 1; j < 4; j++) {
          int a = (i + j) % 4, b = (i + j + 1) % 4;
          if (in[a] && !in[b]) {
            next[edge_of(q[i], q[(i + 1) % 4])] = edge_of(q[a], q[b]);
            break;
          }
        }
      }
    }
}

/* Do edges a and b lie on a common cube face? */
static int same_face(int a, int b) {
  int ca = hc_mc_edge[a][0] & hc_mc_edge[a][1],
      cb = hc_mc_edge[b][0] & hc_mc_edge[b][1];
  int oa = hc_mc_edge[a][0] | hc_mc_edge[a][1],
      ob = hc_mc_edge[b][0] | hc_mc_edge[b][1];
  for (int f = 0; f < 3; f++) /* both on the side s of axis f */
    for (int sd = 0; sd < 2; sd++) {
      int in_a = sd ? (ca >> f & 1) : !(oa >> f & 1);
      int in_b = sd ? (cb >> f & 1) : !(ob >> f & 1);
      if (in_a && in_b)
        return 1;
    }
  return 0;
}

/* Fan origin whose diagonals never join two points of one cube face: such
 * a diagonal could be taken by the neighbouring cube too (an edge of four
 * triangles). */
static int fan_start(const int *loop, int n) {
  for (int s = 0; s < n; s++) {
    int ok = 1;
    for (int i = 2; i + 1 < n && ok; i++)
      ok = !same_face(loop[s], loop[(s + i) % n]);
    if (ok)
      return s;
  }
  return 0;
}

static void build_table(void) {
  for (int mask = 0; mask < 256; mask++) {
    int next[12], used[12] = {0}, nt = 0;
    case_links(mask, next);
    for (int e0 = 0; e0 < 12; e0++) {
      if (next[e0] < 0 || used[e0])
        continue;
      int loop[12], rot[12] = {0}, n = 0;
      for (int e = e0; !used[e]; e = next[e]) {
        used[e] = 1;
        loop[n++] = e;
      }
      int s0 = fan_start(loop, n);
      for (int i = 0; i < n; i++)
        rot[i] = loop[(s0 + i) % n];
      memcpy(loop, rot, sizeof rot);
      /* Each face segment has the inside corner on its right seen from
       * outside the cube, so the loop runs counter-clockwise seen from
       * outside the surface: fan it in its own order. */
      for (int i = 1; i + 1 < n; i++) {
        mc_tri[mask][nt][0] = (signed char)loop[0];
        mc_tri[mask][nt][1] = (signed char)loop[i];
        mc_tri[mask][nt][2] = (signed char)loop[i + 1];
        nt++;
      }
    }
    mc_ntri[mask] = (unsigned char)nt;
  }
}

int hc_mc_case(int mask, int tri[12][3]) {
  pthread_once(&mc_once, build_table);
  int n = mc_ntri[mask & 255];
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 3; k++)
      tri[i][k] = mc_tri[mask & 255][i][k];
  return n;
}

/* Cross-ray edge vertices by direct address (the grid is regular): an
 * edge along u or w is (column, node k); one slot per (column of the
 * edge's row, k), tagged with its row + 1 so a row's array is reused two
 * rows later without clearing. Edges along u at row r serve cell rows
 * r - 1 and r (two arrays, by parity); edges along w only cell row r. */
typedef struct {
  int tag, vid;
} mc_slot;

/* One slab of cell rows iw0 .. iw1 - 1, meshed on its own thread. */
typedef struct {
  const hc_hull_grid *g;
  hc_mesh *m;
  int *end_vid;     /* vertex of each interval end, -1 before use */
  mc_slot *urow[2]; /* edges along u, row parity */
  mc_slot *wrow;    /* edges along w of the current row */
  int na;           /* nodes along the axis */
  int iw0, iw1;
  int cur[4]; /* per corner column: first interval with e >= k */
  /* Vertices on row iw0 (shared with the slab below): local id, then
   * 2 * slot (edge along u) or 2 * interval end + 1. */
  int *shared, nshared, cap_shared;
  hc_status s;
  hc_error_note note; /* s with its message, for the joining thread */
} mc_state;

static int col_inside(const hc_hull_grid *g, int c, int k, int *cur) {
  while (*cur < g->col[c + 1] && g->end[2 * *cur + 1] < k)
    (*cur)++;
  return *cur < g->col[c + 1] && g->end[2 * *cur] <= k;
}

static hc_status note_shared(mc_state *st, int vid, int code) {
  if (st->nshared + 2 > st->cap_shared) {
    int cap = st->cap_shared ? 2 * st->cap_shared : 1024;
    int *p = realloc(st->shared, (size_t)cap * sizeof *p);
    if (!p)
      return hc_fail(HC_E_NOMEM, "marching cubes: shared vertices");
    st->shared = p;
    st->cap_shared = cap;
  }
  st->shared[st->nshared++] = vid;
  st->shared[st->nshared++] = code;
  return HC_OK;
}

/* Vertex of the crossing on edge e of cell (iu, iw, k). */
static hc_status edge_vertex(mc_state *st, int iu, int iw, int k, int e,
                             const int *in, int *vid) {
  const hc_hull_grid *g = st->g;
  int a = hc_mc_edge[e][0];
  int du = a & 1, dw = a >> 1 & 1, dk = a >> 2 & 1;
  double X[3];
  if (e >= 8) { /* along the ray: the exact interval end */
    int cur = st->cur[a & 3];
    int idx = in[a] ? 2 * cur + 1 : 2 * cur;
    if (st->end_vid[idx] < 0) {
      hc_grid_node(g, iu + du, iw + dw, g->end[idx], X);
      HC_TRY(hc_mesh_add_vertex(st->m, X[0], X[1], X[2], &st->end_vid[idx]));
      if (st->iw0 > 0 && iw + dw == st->iw0)
        HC_TRY(note_shared(st, st->end_vid[idx], 2 * idx + 1));
    }
    *vid = st->end_vid[idx];
    return HC_OK;
  }
  int row = iw + dw, slot = (iu + du) * st->na + k + dk;
  mc_slot *p = e < 4 ? &st->urow[row & 1][slot] : &st->wrow[slot];
  if (p->tag != row + 1) {
    double fu = e < 4 ? 0.5 : 0, fw = e < 4 ? 0 : 0.5;
    X[g->u] = g->origin[g->u] + (iu + du + fu) * g->voxel;
    X[g->w] = g->origin[g->w] + (iw + dw + fw) * g->voxel;
    X[g->axis] = g->origin[g->axis] + (k + dk) * g->voxel;
    HC_TRY(hc_mesh_add_vertex(st->m, X[0], X[1], X[2], &p->vid));
    p->tag = row + 1;
    if (e < 4 && st->iw0 > 0 && row == st->iw0)
      HC_TRY(note_shared(st, p->vid, 2 * slot));
  }
  *vid = p->vid;
  return HC_OK;
}

/* Cell (iu, iw, k); in0: the four columns' states at node k (from
 * uniform_until), so only node k + 1 is looked up here. */
static hc_status cell(mc_state *st, int iu, int iw, int k, const int *cols,
                      const int *in0) {
  const hc_hull_grid *g = st->g;
  int in[8], mask = 0;
  for (int q = 0; q < 4; q++) {
    in[q] = in0[q];
    int ahead = st->cur[q]; /* the cursor stays at node k for edge_vertex */
    in[q + 4] = col_inside(g, cols[q], k + 1, &ahead);
  }
  for (int c = 0; c < 8; c++)
    mask |= in[c] << c;
  if (mask == 0 || mask == 255)
    return HC_OK;
  int n = mc_ntri[mask], vid[12];
  for (int e = 0; e < 12; e++)
    vid[e] = -1;
  for (int t = 0; t < n; t++) {
    int v3[3];
    for (int j = 0; j < 3; j++) {
      int e = mc_tri[mask][t][j];
      if (vid[e] < 0)
        HC_TRY(edge_vertex(st, iu, iw, k, e, in, &vid[e]));
      v3[j] = vid[e];
    }
    HC_TRY(hc_mesh_add_face(st->m, v3[0], v3[1], v3[2]));
  }
  return HC_OK;
}

/* Where the four columns agree at node k and none changes before node
 * k1 + 1, the cells k .. k1 - 1 are all inside or all outside: returns
 * the first cell that may be mixed (k when they disagree). Most of a
 * column's cells lie deep inside or outside. in: the states at node k. */
static int uniform_until(mc_state *st, const int *cols, int k, int *in) {
  const hc_hull_grid *g = st->g;
  int next = INT32_MAX, mixed = 0;
  for (int q = 0; q < 4; q++) {
    in[q] = col_inside(g, cols[q], k, &st->cur[q]);
    int cur = st->cur[q], ch;
    mixed |= in[q] != in[0];
    if (cur >= g->col[cols[q] + 1])
      ch = INT32_MAX; /* no interval left: outside to the end */
    else if (in[q])
      ch = (int)floor(g->end[2 * cur + 1]) + 1; /* first node outside */
    else
      ch = (int)ceil(g->end[2 * cur]); /* first node inside */
    next = ch < next ? ch : next;
  }
  return mixed ? k : (next - 1 > k ? next - 1 : k);
}

static hc_status cell_column(mc_state *st, int iu, int iw) {
  const hc_hull_grid *g = st->g;
  int nu = g->n[g->u], cols[4], k0 = INT32_MAX, k1 = -1;
  for (int q = 0; q < 4; q++) {
    cols[q] = (iw + (q >> 1)) * nu + iu + (q & 1);
    int lo = g->col[cols[q]], hi = g->col[cols[q] + 1];
    st->cur[q] = lo;
    if (lo == hi)
      continue;
    int s = (int)ceil(g->end[2 * lo]) - 1, e = (int)floor(g->end[2 * hi - 1]);
    k0 = s < k0 ? s : k0;
    k1 = e > k1 ? e : k1;
  }
  for (int k = k0 < 0 ? 0 : k0; k <= k1 && k + 1 < g->n[g->axis]; k++) {
    int in0[4], k2 = uniform_until(st, cols, k, in0);
    if (k2 > k) { /* skipped: the states at the new node are still needed */
      k = k2;
      if (k > k1 || k + 1 >= g->n[g->axis])
        break;
      for (int q = 0; q < 4; q++)
        in0[q] = col_inside(g, cols[q], k, &st->cur[q]);
    }
    HC_TRY(cell(st, iu, iw, k, cols, in0));
  }
  return HC_OK;
}

static void *slab_run(void *arg) {
  mc_state *st = arg;
  const hc_hull_grid *g = st->g;
  for (int iw = st->iw0; st->s == HC_OK && iw < st->iw1; iw++)
    for (int iu = 0; st->s == HC_OK && iu + 1 < g->n[g->u]; iu++)
      st->s = cell_column(st, iu, iw);
  hc_note_keep(&st->note, st->s);
  return NULL;
}

static hc_status slab_init(mc_state *st, const hc_hull_grid *g, hc_mesh *m,
                           int iw0, int iw1) {
  size_t nends = 2 * (size_t)g->col[g->ncols] + 1;
  size_t nslot = (size_t)g->n[g->u] * (size_t)g->n[g->axis];
  *st = (mc_state){.g = g, .m = m, .na = g->n[g->axis], .iw0 = iw0, .iw1 = iw1};
  st->end_vid = malloc(nends * sizeof *st->end_vid);
  /* calloc: tag 0 is no row; untouched pages are never faulted in */
  st->urow[0] = calloc(nslot, sizeof(mc_slot));
  st->urow[1] = calloc(nslot, sizeof(mc_slot));
  st->wrow = calloc(nslot, sizeof(mc_slot));
  if (!st->end_vid || !st->urow[0] || !st->urow[1] || !st->wrow)
    return hc_fail(HC_E_NOMEM, "marching cubes: %zu edge slots", nslot);
  memset(st->end_vid, 0xff, nends * sizeof *st->end_vid);
  return HC_OK;
}

static void slab_free(mc_state *st) {
  free(st->end_vid);
  free(st->urow[0]);
  free(st->urow[1]);
  free(st->wrow);
  free(st->shared);
  if (st->iw0 > 0)
    hc_mesh_release(st->m);
}

/* Inside length of column c (node units). */
static double col_length(const hc_hull_grid *g, int c) {
  double l = 0;
  for (int i = g->col[c]; i < g->col[c + 1]; i++)
    l += g->end[2 * i + 1] - g->end[2 * i];
  return l;
}

/* Work of cell row iw, roughly its mixed cells: the caps (interval ends)
 * and the side walls, where a column's inside length differs from its
 * neighbours' (along u and to the next row). */
static double row_work(const hc_hull_grid *g, int iw, double *len) {
  int nu = g->n[g->u];
  double w = 2.0 * (g->col[(iw + 1) * nu] - g->col[iw * nu]);
  for (int iu = 0; iu < nu; iu++) {
    double next = col_length(g, (iw + 1) * nu + iu);
    w += fabs(next - len[iu]);
    if (iu > 0)
      w += fabs(len[iu] - len[iu - 1]);
    len[iu] = next; /* row iw + 1, for the next call */
  }
  return w;
}

/* Split cell rows into slabs of about equal work; returns the number of
 * slabs (fewer when rows are few). */
static hc_status split_rows(const hc_hull_grid *g, int threads, int *iw0,
                            int *t) {
  int nu = g->n[g->u], rows = g->n[g->w] - 1;
  *t = 1;
  iw0[0] = 0;
  iw0[1] = rows > 0 ? rows : 0;
  if (threads < 2 || rows < 2)
    return HC_OK;
  double *work = malloc((size_t)rows * sizeof *work);
  double *len = malloc((size_t)nu * sizeof *len), total = 0, acc = 0;
  if (!work || !len) {
    free(work);
    free(len);
    return hc_fail(HC_E_NOMEM, "marching cubes: %d rows", rows);
  }
  for (int iu = 0; iu < nu; iu++)
    len[iu] = col_length(g, iu);
  for (int iw = 0; iw < rows; iw++)
    total += work[iw] = row_work(g, iw, len);
  for (int iw = 0; iw + 1 < rows && *t < threads; iw++) {
    acc += work[iw];
    if (acc * threads >= total * *t)
      iw0[(*t)++] = iw + 1;
  }
  iw0[*t] = rows;
  free(work);
  free(len);
  return HC_OK;
}

/* Final id of a shared vertex of slab s from slab s - 1 (-1: not there). */
static int shared_id(const mc_state *prev, const int *prev_map, int code) {
  int vid = -1;
  if (code & 1)
    vid = prev->end_vid[code >> 1];
  else {
    const mc_slot *p = &prev->urow[prev->iw1 & 1][code >> 1];
    vid = p->tag == prev->iw1 + 1 ? p->vid : -1;
  }
  return vid < 0 || !prev_map ? vid : prev_map[vid];
}

/* Appends slab s to m: shared vertices take slab s - 1's ids, the others
 * follow in the slab's own order, which is the order one thread would
 * have made them in; map gets the slab's final ids. */
static hc_status merge_slab(hc_mesh *m, const mc_state *st,
                            const mc_state *prev, const int *prev_map,
                            int *map) {
  const hc_mesh *ms = st->m;
  for (int i = 0; i < ms->nv; i++)
    map[i] = -1;
  for (int i = 0; i < st->nshared; i += 2)
    map[st->shared[i]] = shared_id(prev, prev_map, st->shared[i + 1]);
  for (int i = 0; i < ms->nv; i++)
    if (map[i] < 0) {
      const float *p = ms->v + 3 * (size_t)i;
      HC_TRY(hc_mesh_add_vertex(m, p[0], p[1], p[2], &map[i]));
    }
  for (int i = 0; i < ms->nf; i++) {
    const int *f = ms->f + 3 * (size_t)i;
    HC_TRY(hc_mesh_add_face(m, map[f[0]], map[f[1]], map[f[2]]));
  }
  return HC_OK;
}

#define MC_MAX_THREADS 16

static hc_status merge_all(hc_mesh *m, mc_state *st, int t) {
  int *map[MC_MAX_THREADS] = {0};
  hc_status s = HC_OK;
  for (int i = 1; i < t && s == HC_OK; i++) {
    map[i] = malloc((size_t)(st[i].m->nv ? st[i].m->nv : 1) * sizeof(int));
    s = map[i] ? merge_slab(m, &st[i], &st[i - 1], map[i - 1], map[i])
               : hc_fail(HC_E_NOMEM, "marching cubes: vertex map");
  }
  for (int i = 1; i < t; i++)
    free(map[i]);
  return s;
}

hc_status hc_mcubes_threads(const hc_hull_grid *g, int threads, hc_mesh *m) {
  pthread_once(&mc_once, build_table);
  int iw0[MC_MAX_THREADS + 1];
  threads = hc_threads_clamp(threads, MC_MAX_THREADS);
  int t = 1;
  HC_TRY(split_rows(g, threads, iw0, &t));
  mc_state st[MC_MAX_THREADS] = {0};
  hc_mesh part[MC_MAX_THREADS];
  memset(part, 0, sizeof part);
  int ready = 0;
  hc_status s = HC_OK;
  for (; ready < t && s == HC_OK; ready++)
    s = slab_init(&st[ready], g, ready ? &part[ready] : m, iw0[ready],
                  iw0[ready + 1]);
  if (s == HC_OK)
    hc_parallel(slab_run, st, sizeof *st, t);
  for (int i = 0; i < ready && s == HC_OK; i++)
    s = hc_note_raise(&st[i].note);
  if (s == HC_OK)
    s = merge_all(m, st, t);
  for (int i = 0; i < ready; i++)
    slab_free(&st[i]);
  return s;
}

hc_status hc_mcubes(const hc_hull_grid *g, hc_mesh *m) {
  return hc_mcubes_threads(g, 1, m);
}

#include "mcubes.h"

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Edges as corner pairs: 0-3 along u, 4-7 along w, 8-11 along the axis. */
const int hc_mc_edge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7},
                               {0, 2}, {1, 3}, {4, 6}, {5, 7},
                               {0, 4}, {1, 5}, {2, 6}, {3, 7}};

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
  int ca = hc_mc_edge[a][0] & hc_mc_edge[a][1], cb = hc_mc_edge[b][0] & hc_mc_edge[b][1];
  int oa = hc_mc_edge[a][0] | hc_mc_edge[a][1], ob = hc_mc_edge[b][0] | hc_mc_edge[b][1];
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
      int loop[12], rot[12], n = 0;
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

/* Open-addressing map from a cross-ray edge key to its vertex. */
typedef struct {
  uint64_t *key;
  int *val;
  size_t cap, n;
} edge_map;

static int map_grow(edge_map *m) {
  size_t cap = m->cap ? 2 * m->cap : 1 << 14;
  uint64_t *k = calloc(cap, sizeof *k);
  int *v = malloc(cap * sizeof *v);
  if (!k || !v) {
    free(k);
    free(v);
    return 0;
  }
  for (size_t i = 0; i < m->cap; i++)
    if (m->key[i]) {
      size_t h = (m->key[i] * 0x9E3779B97F4A7C15ull) >> 20 & (cap - 1);
      while (k[h])
        h = (h + 1) & (cap - 1);
      k[h] = m->key[i];
      v[h] = m->val[i];
    }
  free(m->key);
  free(m->val);
  m->key = k;
  m->val = v;
  m->cap = cap;
  return 1;
}

/* Slot of key (found or empty), growing first when half full. */
static int *map_slot(edge_map *m, uint64_t key, int *fresh) {
  if (2 * (m->n + 1) > m->cap && !map_grow(m))
    return NULL;
  size_t h = (key * 0x9E3779B97F4A7C15ull) >> 20 & (m->cap - 1);
  while (m->key[h] && m->key[h] != key)
    h = (h + 1) & (m->cap - 1);
  *fresh = !m->key[h];
  if (*fresh) {
    m->key[h] = key;
    m->n++;
  }
  return &m->val[h];
}

typedef struct {
  const hc_hull_grid *g;
  hc_mesh *m;
  int *end_vid; /* vertex of each interval end, -1 before use */
  edge_map map;
  int cur[4];   /* per corner column: first interval with e >= k */
} mc_state;

static int col_inside(const hc_hull_grid *g, int c, int k, int *cur) {
  while (*cur < g->col[c + 1] && g->end[2 * *cur + 1] < k)
    (*cur)++;
  return *cur < g->col[c + 1] && g->end[2 * *cur] <= k;
}

/* Vertex of the crossing on edge e of cell (iu, iw, k). */
static hc_status edge_vertex(mc_state *st, int iu, int iw, int k, int e,
                             const int *cols, const int *in, int *vid) {
  const hc_hull_grid *g = st->g;
  int a = hc_mc_edge[e][0], b = hc_mc_edge[e][1];
  double X[3];
  if (e >= 8) { /* along the ray: the exact interval end */
    int c = cols[a & 3], cur = st->cur[a & 3];
    int idx = in[a] ? 2 * cur + 1 : 2 * cur;
    if (st->end_vid[idx] < 0) {
      hc_grid_node(g, iu + (a & 1), iw + (a >> 1 & 1), g->end[idx], X);
      HC_TRY(hc_mesh_add_vertex(st->m, X[0], X[1], X[2], &st->end_vid[idx]));
    }
    (void)c;
    *vid = st->end_vid[idx];
    return HC_OK;
  }
  int du = a & 1, dw = a >> 1 & 1, dk = a >> 2 & 1;
  int c = (iw + dw) * g->n[g->u] + iu + du;
  uint64_t key = (((uint64_t)c * (uint64_t)g->n[g->axis] + (uint64_t)(k + dk))
                  << 1 | (uint64_t)(e >= 4)) + 1;
  int fresh;
  int *slot = map_slot(&st->map, key, &fresh);
  if (!slot)
    return hc_fail(HC_E_NOMEM, "marching cubes: edge map");
  if (fresh) {
    double fu = e < 4 ? 0.5 : 0, fw = e < 4 ? 0 : 0.5;
    X[g->u] = g->origin[g->u] + (iu + du + fu) * g->voxel;
    X[g->w] = g->origin[g->w] + (iw + dw + fw) * g->voxel;
    X[g->axis] = g->origin[g->axis] + (k + dk) * g->voxel;
    HC_TRY(hc_mesh_add_vertex(st->m, X[0], X[1], X[2], slot));
  }
  (void)b;
  *vid = *slot;
  return HC_OK;
}

static hc_status cell(mc_state *st, int iu, int iw, int k, const int *cols) {
  const hc_hull_grid *g = st->g;
  int in[8], mask = 0;
  for (int q = 0; q < 4; q++) {
    in[q] = col_inside(g, cols[q], k, &st->cur[q]);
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
        HC_TRY(edge_vertex(st, iu, iw, k, e, cols, in, &vid[e]));
      v3[j] = vid[e];
    }
    HC_TRY(hc_mesh_add_face(st->m, v3[0], v3[1], v3[2]));
  }
  return HC_OK;
}

/* Where the four columns agree at node k and none changes before node
 * k1 + 1, the cells k .. k1 - 1 are all inside or all outside: returns
 * the first cell that may be mixed (k when they disagree). Most of a
 * column's cells lie deep inside or outside. */
static int uniform_until(mc_state *st, const int *cols, int k) {
  const hc_hull_grid *g = st->g;
  int state = -1, next = INT32_MAX;
  for (int q = 0; q < 4; q++) {
    int in = col_inside(g, cols[q], k, &st->cur[q]), cur = st->cur[q], ch;
    if (state >= 0 && in != state)
      return k;
    state = in;
    if (cur >= g->col[cols[q] + 1])
      ch = INT32_MAX; /* no interval left: outside to the end */
    else if (in)
      ch = (int)floor(g->end[2 * cur + 1]) + 1; /* first node outside */
    else
      ch = (int)ceil(g->end[2 * cur]); /* first node inside */
    next = ch < next ? ch : next;
  }
  return next - 1 > k ? next - 1 : k;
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
    k = uniform_until(st, cols, k);
    if (k > k1 || k + 1 >= g->n[g->axis])
      break;
    HC_TRY(cell(st, iu, iw, k, cols));
  }
  return HC_OK;
}

hc_status hc_mcubes(const hc_hull_grid *g, hc_mesh *m) {
  pthread_once(&mc_once, build_table);
  mc_state st = {.g = g, .m = m};
  int nends = 2 * g->col[g->ncols];
  st.end_vid = malloc((size_t)(nends ? nends : 1) * sizeof *st.end_vid);
  if (!st.end_vid)
    return hc_fail(HC_E_NOMEM, "marching cubes: %d interval ends", nends);
  memset(st.end_vid, 0xff, (size_t)(nends ? nends : 1) * sizeof *st.end_vid);
  hc_status s = HC_OK;
  for (int iw = 0; s == HC_OK && iw + 1 < g->n[g->w]; iw++)
    for (int iu = 0; s == HC_OK && iu + 1 < g->n[g->u]; iu++)
      s = cell_column(&st, iu, iw);
  free(st.end_vid);
  free(st.map.key);
  free(st.map.val);
  return s;
}

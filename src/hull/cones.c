#include "cones.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Depth slabs per cone plane (see loop_triangles). */
#ifndef HC_CONE_SLABS
#define HC_CONE_SLABS 4
#endif

static const int dir_x[4] = {1, 0, -1, 0}, dir_y[4] = {0, 1, 0, -1};

void hc_loops_release(hc_loops *l) {
  free(l->pts);
  free(l->loop_end);
  memset(l, 0, sizeof *l);
}

static hc_status loops_point(hc_loops *l, double x, double y) {
  if (l->npts == l->cap_pts) {
    int cap = l->cap_pts ? 2 * l->cap_pts : 4096;
    double *p = realloc(l->pts, (size_t)cap * 2 * sizeof *p);
    if (!p)
      return hc_fail(HC_E_NOMEM, "silhouette loops");
    l->pts = p;
    l->cap_pts = cap;
  }
  l->pts[2 * l->npts] = x;
  l->pts[2 * l->npts + 1] = y;
  l->npts++;
  return HC_OK;
}

static hc_status loops_close(hc_loops *l) {
  if (l->nloops == l->cap_loops) {
    int cap = l->cap_loops ? 2 * l->cap_loops : 64;
    int *p = realloc(l->loop_end, (size_t)cap * sizeof *p);
    if (!p)
      return hc_fail(HC_E_NOMEM, "silhouette loops");
    l->loop_end = p;
    l->cap_loops = cap;
  }
  l->loop_end[l->nloops++] = l->npts;
  return HC_OK;
}

static uint64_t load8(const uint8_t *p) {
  uint64_t v;
  memcpy(&v, p, 8);
  return v;
}

/* The rectangle traced, rc = x0 y0 x1 y1 (inclusive): the kept pixels'
 * bounding box plus one carved pixel where the image allows. Outside it
 * everything is carved, so only the image-border loop runs there (see
 * border_snap). No kept pixel: pixel (0, 0) alone. */
static void trace_rect(const hc_image *m, const int *fg, int rc[4]) {
  int r[4];
  if (fg)
    memcpy(r, fg, sizeof r);
  if (fg ? fg[1] < fg[0] : !hc_image_value_rect(m, HC_FG, r)) {
    rc[0] = rc[1] = rc[2] = rc[3] = 0;
    return;
  }
  rc[0] = r[0] > 0 ? r[0] - 1 : 0, rc[1] = r[2] > 0 ? r[2] - 1 : 0;
  rc[2] = r[1] < m->width - 1 ? r[1] + 1 : r[1];
  rc[3] = r[3] < m->height - 1 ? r[3] + 1 : r[3];
}

/* Carved (background) pixels of the rectangle as 1 in a copy padded by
 * one kept pixel on every side: the border needs no special case. */
static uint8_t *carved_padded(const hc_image *m, const int rc[4], int W,
                              int H) {
  uint8_t *b = calloc((size_t)W * H + 16, 1);
  if (!b)
    return NULL;
  int w = rc[2] - rc[0] + 1;
  for (int y = rc[1]; y <= rc[3]; y++) {
    const uint8_t *r = hc_image_row(m, y) + rc[0];
    uint8_t *o = b + (size_t)(y - rc[1] + 1) * W + 1;
    int x = 0;
    for (; x + 8 <= w; x += 8) { /* 8 at once: byte != 255 -> 1 */
      uint64_t t = ~load8(r + x), lo7 = 0x7f7f7f7f7f7f7f7full;
      t = (((t & lo7) + lo7) | t) >> 7 & 0x0101010101010101ull;
      memcpy(o + x, &t, 8);
    }
    for (; x < w; x++)
      o[x] = r[x] != HC_FG;
  }
  return b;
}

/* Outgoing crack edges per corner (bit d: direction d), carved pixel on
 * the left of each: corner (X, Y) is the top-left of padded pixel (X, Y). */
static void emit_edges(const uint8_t *b, int W, int H, uint8_t *out,
                       int *starts, int *nstarts) {
  int n = 0;
  for (int y = 1; y < H - 1; y++) {
    const uint8_t *r = b + (size_t)y * W, *up = r - W, *dn = r + W;
    for (int x0 = 0; x0 < W; x0 += 8) {
      if (x0 + 9 < W && x0 > 0) {
        uint64_t c = load8(r + x0);
        if (c == load8(up + x0) && c == load8(dn + x0) &&
            c == load8(r + x0 - 1) && c == load8(r + x0 + 1))
          continue;
      }
      for (int x = x0 < 1 ? 1 : x0; x < x0 + 8 && x < W - 1; x++) {
        if (!r[x])
          continue;
        size_t c00 = (size_t)y * (W + 1) + x, c10 = c00 + 1, c01 = c00 + W + 1,
               c11 = c01 + 1;
        int any = 0;
        if (!up[x])
          out[c00] |= 1, any = 1; /* top: (x,y) -> (x+1,y), right */
        if (!r[x + 1])
          out[c10] |= 2, any = 1; /* right side, down */
        if (!dn[x])
          out[c11] |= 4, any = 1; /* bottom, left */
        if (!r[x - 1])
          out[c01] |= 8, any = 1; /* left side, up */
        if (any)
          starts[n++] = (int)c00;
      }
    }
  }
  *nstarts = n;
}

/* Where the traced rectangle's corners land in the image: side lines
 * x = lx, rx and y = ty, by, each moved out to the image's own side when
 * it is not one (border_snap); iw, ih: the image's size. */
typedef struct {
  int x0, y0; /* the rectangle's top-left pixel */
  double lx, rx, ty, by, iw, ih;
} trace_frame;

/* Pixel corner -> its place on the image: a corner on a side of the
 * rectangle that is not an image side lies on the image-border loop
 * (everything beyond is carved), so it moves out to the image side. */
static void border_snap(const trace_frame *f, double *x, double *y) {
  if (*x == f->lx && f->x0 > 0)
    *x = -0.5;
  else if (*x == f->rx && f->rx < f->iw - 0.5)
    *x = f->iw - 0.5;
  if (*y == f->ty && f->y0 > 0)
    *y = -0.5;
  else if (*y == f->by && f->by < f->ih - 0.5)
    *y = f->ih - 0.5;
}

/* A run along the image border longer than 16 px (one that snapping
 * stretched) gets a point every 16 px, as the walk gives inside. */
static hc_status border_fill(hc_loops *l, const trace_frame *f, double px,
                             double py, double x, double y) {
  int on_x = px == x && (x == -0.5 || x == f->iw - 0.5);
  int on_y = py == y && (y == -0.5 || y == f->ih - 0.5);
  double d = on_x ? y - py : (on_y ? x - px : 0);
  for (double k = 16; k < fabs(d); k += 16)
    HC_TRY(loops_point(l, on_x ? x : px + copysign(k, d),
                       on_x ? py + copysign(k, d) : y));
  return HC_OK;
}

static hc_status frame_point(hc_loops *l, const trace_frame *f, int first,
                             double x, double y) {
  border_snap(f, &x, &y);
  if (l->npts > first)
    HC_TRY(border_fill(l, f, l->pts[2 * l->npts - 2], l->pts[2 * l->npts - 1],
                       x, y));
  return loops_point(l, x, y);
}

/* Walks one closed loop from corner c; a point at every turn and every 16
 * pixels of a straight run (distortion bends long runs). */
static hc_status walk(hc_loops *l, const trace_frame *f, uint8_t *out, int W1,
                      int c) {
  int d = -1, run = 0, first = l->npts;
  for (;;) {
    uint8_t o = out[c];
    if (!o)
      break;
    int nd = -1;
    if (d < 0)
      nd = __builtin_ctz(o);
    else /* at a saddle prefer turning right, then straight, then left */
      for (int k = 1; k >= -1 && nd < 0; k--)
        if (o >> ((d + k + 4) & 3) & 1)
          nd = (d + k + 4) & 3;
    if (nd < 0)
      nd = __builtin_ctz(o);
    out[c] = (uint8_t)(o & ~(1u << nd));
    if (nd != d || run >= 16) {
      int X = c % W1, Y = c / W1; /* padded corner -> pixel coordinates */
      HC_TRY(frame_point(l, f, first, X - 1.5 + f->x0, Y - 1.5 + f->y0));
      run = 0;
    }
    run++;
    d = nd;
    c += dir_x[d] + dir_y[d] * W1;
  }
  if (l->npts > first) /* the closing run, last point to first */
    HC_TRY(border_fill(l, f, l->pts[2 * l->npts - 2], l->pts[2 * l->npts - 1],
                       l->pts[2 * first], l->pts[2 * first + 1]));
  return loops_close(l);
}

/* Traces only the rectangle around the kept pixels (trace_rect): at
 * 1024x768 a person covers a tenth of the image, and the scans, not the
 * walks, were the cost. */
hc_status hc_trace_loops(const hc_image *mask, hc_loops *l) {
  return hc_trace_loops_in(mask, NULL, l);
}

hc_status hc_trace_loops_in(const hc_image *mask, const int *rect,
                            hc_loops *l) {
  memset(l, 0, sizeof *l);
  int rc[4];
  trace_rect(mask, rect, rc);
  int W = rc[2] - rc[0] + 3, H = rc[3] - rc[1] + 3;
  trace_frame f = {rc[0],       rc[1],       rc[0] - 0.5, rc[2] + 0.5,
                   rc[1] - 0.5, rc[3] + 0.5, mask->width, mask->height};
  uint8_t *b = carved_padded(mask, rc, W, H);
  uint8_t *out = calloc((size_t)(W + 1) * (H + 1), 1);
  int *starts = malloc((size_t)W * H * sizeof *starts);
  hc_status s = HC_OK;
  if (!b || !out || !starts)
    s = hc_fail(HC_E_NOMEM, "silhouette tracing %dx%d", W, H);
  int ns = 0;
  if (s == HC_OK)
    emit_edges(b, W, H, out, starts, &ns);
  for (int i = 0; s == HC_OK && i < ns; i++) {
    int c = starts[i];
    while (s == HC_OK && out[c]) {
      int before = l->npts;
      s = walk(l, &f, out, W + 1, c);
      if (s == HC_OK && l->npts - before < 2) /* degenerate: drop */
        l->npts = before, l->nloops--;
    }
  }
  free(b);
  free(out);
  free(starts);
  if (s != HC_OK)
    hc_loops_release(l);
  return s;
}

double hc_loops_area(const hc_loops *l) {
  double a = 0;
  for (int i = 0, p0 = 0; i < l->nloops; p0 = l->loop_end[i++])
    for (int p = p0; p < l->loop_end[i]; p++) {
      int q = p + 1 < l->loop_end[i] ? p + 1 : p0;
      a +=
          l->pts[2 * p] * l->pts[2 * q + 1] - l->pts[2 * q] * l->pts[2 * p + 1];
    }
  return a / 2; /* positive: carved on the left in the y-down frame */
}

/* Douglas-Peucker on the open chain p[i0..i1] (2 doubles per point):
 * marks kept points. */
static void dp_chain(const double *p, int i0, int i1, double tol2,
                     uint8_t *keep, int *stack) {
  int top = 0;
  stack[top++] = i0;
  stack[top++] = i1;
  while (top) {
    int b = stack[--top], a = stack[--top];
    double ax = p[2 * a], ay = p[2 * a + 1];
    double dx = p[2 * b] - ax, dy = p[2 * b + 1] - ay, L2 = dx * dx + dy * dy;
    double worst = -1;
    int wi = -1;
    for (int i = a + 1; i < b; i++) {
      double ex = p[2 * i] - ax, ey = p[2 * i + 1] - ay, d2;
      if (L2 > 0) {
        double cr = ex * dy - ey * dx;
        d2 = cr * cr / L2;
      } else
        d2 = ex * ex + ey * ey;
      if (d2 > worst)
        worst = d2, wi = i;
    }
    if (wi >= 0 && worst > tol2) {
      keep[wi] = 1;
      stack[top++] = a;
      stack[top++] = wi;
      stack[top++] = wi;
      stack[top++] = b;
    }
  }
}

void hc_cone_release(hc_cone *c) {
  free(c->vtx);
  free(c->idx);
  free(c->normal);
  free(c->seg);
  free(c->band_start);
  free(c->band_seg);
  memset(c, 0, sizeof *c);
}

/* Buckets the 2D edges by the horizontal bands their y range meets (about
 * one band per 4 edges, at most 4096): a point test reads one band. */
static hc_status build_bands(hc_cone *c) {
  if (c->nseg == 0)
    return HC_OK;
  double y0 = INFINITY, y1 = -INFINITY;
  for (int i = 0; i < c->nseg; i++) {
    const double *e = c->seg + 4 * (size_t)i;
    y0 = fmin(y0, fmin(e[1], e[3]));
    y1 = fmax(y1, fmax(e[1], e[3]));
  }
  int nb = c->nseg / 4 + 1;
  nb = nb > 4096 ? 4096 : nb;
  c->nband = nb, c->band_y0 = y0;
  c->band_h = (y1 - y0) / nb > 0 ? (y1 - y0) / nb : 1;
  c->band_start = calloc((size_t)nb + 2, sizeof *c->band_start);
  if (!c->band_start)
    return hc_fail(HC_E_NOMEM, "cone bands");
  for (int pass = 0; pass < 2; pass++) { /* count, then fill */
    for (int i = 0; i < c->nseg; i++) {
      const double *e = c->seg + 4 * (size_t)i;
      int b0 = (int)((fmin(e[1], e[3]) - y0) / c->band_h);
      int b1 = (int)((fmax(e[1], e[3]) - y0) / c->band_h);
      for (int b = b0; b <= (b1 < nb ? b1 : nb - 1); b++)
        if (pass == 0)
          c->band_start[b + 2]++;
        else
          c->band_seg[c->band_start[b + 1]++] = i;
    }
    if (pass == 0) {
      for (int b = 0; b < nb; b++)
        c->band_start[b + 2] += c->band_start[b + 1];
      c->band_seg =
          malloc(((size_t)c->band_start[nb + 1] + 1) * sizeof *c->band_seg);
      if (!c->band_seg)
        return hc_fail(HC_E_NOMEM, "cone bands");
    }
  }
  return HC_OK;
}

int hc_cone_keeps(const hc_cone *c, const hc_view *v, const double X[3]) {
  if (!c->sees || c->nseg == 0)
    return 1;
  double Xc[3];
  hc_pose_to_cam(v->R, v->t, X, Xc);
  if (!(Xc[2] > 0))
    return 1; /* not in front: no vote */
  double x = Xc[0] / Xc[2], y = Xc[1] / Xc[2];
  int b = (int)floor((y - c->band_y0) / c->band_h);
  if (b < 0 || b >= c->nband)
    return 1;
  int odd = 0; /* crossings of the half-line to +x, even-odd rule */
  for (int k = c->band_start[b]; k < c->band_start[b + 1]; k++) {
    const double *e = c->seg + 4 * (size_t)c->band_seg[k];
    if ((e[1] > y) != (e[3] > y) &&
        e[0] + (y - e[1]) / (e[3] - e[1]) * (e[2] - e[0]) > x)
      odd ^= 1;
  }
  return !odd;
}

/* Even-odd test of point p against seg[e0 .. e1) (half-line to +x). */
static int inside_segs(const hc_cone *c, int e0, int e1, const double p[2]) {
  int odd = 0;
  for (int k = e0; k < e1; k++) {
    const double *e = c->seg + 4 * (size_t)k;
    if ((e[1] > p[1]) != (e[3] > p[1]) &&
        e[0] + (p[1] - e[1]) / (e[3] - e[1]) * (e[2] - e[0]) > p[0])
      odd ^= 1;
  }
  return odd;
}

int hc_cone_outline_carves(const hc_cone *c, double x, double y) {
  const double p[2] = {x, y};
  return inside_segs(c, 0, c->nseg, p);
}

/* Do segments a-b and e (x0 y0 x1 y1) meet? Touching counts. */
static int segs_meet(const double a[2], const double b[2], const double *e) {
  double d1 = (b[0] - a[0]) * (e[1] - a[1]) - (b[1] - a[1]) * (e[0] - a[0]);
  double d2 = (b[0] - a[0]) * (e[3] - a[1]) - (b[1] - a[1]) * (e[2] - a[0]);
  double d3 = (e[2] - e[0]) * (a[1] - e[1]) - (e[3] - e[1]) * (a[0] - e[0]);
  double d4 = (e[2] - e[0]) * (b[1] - e[1]) - (e[3] - e[1]) * (b[0] - e[0]);
  return d1 * d2 <= 0 && d3 * d4 <= 0;
}

int hc_cone_box_in_view(const hc_cone *c, const hc_view *v, const double lo[3],
                        const double hi[3]) {
  if (!c->sees || c->border1 <= c->border0)
    return 0;
  double p[8][2];
  for (int i = 0; i < 8; i++) {
    double X[3] = {i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1],
                   i & 4 ? hi[2] : lo[2]},
           Xc[3];
    hc_pose_to_cam(v->R, v->t, X, Xc);
    if (!(Xc[2] > 0))
      return 0;
    p[i][0] = Xc[0] / Xc[2], p[i][1] = Xc[1] / Xc[2];
    if (!inside_segs(c, c->border0, c->border1, p[i]))
      return 0;
  }
  /* The box's outline is among the corner-to-corner segments: none may
   * meet the border (the undistorted border need not be convex). */
  for (int i = 0; i < 8; i++)
    for (int j = i + 1; j < 8; j++)
      for (int k = c->border0; k < c->border1; k++)
        if (segs_meet(p[i], p[j], c->seg + 4 * (size_t)k))
          return 0;
  return 1;
}

/* Depth range of the box in the camera: the smallest and largest z_cam of
 * its corners, with margin. */
static void depth_range(const hc_view *v, const double lo[3],
                        const double hi[3], double *zn, double *zf) {
  double zmin = INFINITY, zmax = -INFINITY;
  for (int i = 0; i < 8; i++) {
    double X[3] = {i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1],
                   i & 4 ? hi[2] : lo[2]};
    double Xc[3];
    hc_pose_to_cam(v->R, v->t, X, Xc);
    zmin = fmin(zmin, Xc[2]);
    zmax = fmax(zmax, Xc[2]);
  }
  *zf = zmax * 1.05;
  *zn = zmin * 0.95;
}

typedef struct {
  double *xy; /* undistorted normalised points of one loop */
  uint8_t *keep;
  int *stack;
} loop_work;

/* Normal (world) of the cone plane through the camera rays pa, pb (camera
 * frame), signed towards the carved side: carved on the left of the loop,
 * rot90(q - p) = (-dy, dx). */
static void edge_normal(const hc_view *v, const double pa[2],
                        const double pb[2], float out[3]) {
  double n[3] = {pa[1] - pb[1], pb[0] - pa[0],
                 pa[0] * pb[1] - pa[1] * pb[0]}; /* (pa,1) x (pb,1) */
  double side = -n[0] * (pb[1] - pa[1]) + n[1] * (pb[0] - pa[0]);
  double sg = side < 0 ? -1 : 1;
  for (int k = 0; k < 3; k++) /* rotate only: R^T n */
    out[k] = (float)(sg * (v->R[k] * n[0] + v->R[3 + k] * n[1] +
                           v->R[6 + k] * n[2]));
}

/* Vertex of ray (x, y) at depth z (camera frame) into c. */
static void ray_vertex(hc_cone *c, const hc_view *v, double x, double y,
                       double z) {
  double dc[3] = {x * z, y * z, z}, X[3];
  hc_pose_to_world(v->R, v->t, dc, X);
  float *o = c->vtx + 3 * (size_t)c->nvtx++;
  for (int k = 0; k < 3; k++)
    o[k] = (float)(X[k] - c->org[k]);
}

/* Triangles of one simplified loop (points xy[0..n), kept ones marked).
 * With the box in front (zn > 0) each loop edge's plane is clipped to the
 * box's depth range and cut into `seg` slabs of two triangles: short,
 * compact triangles give Embree a tight BVH, where one long sliver from
 * the centre to the far plane overlaps every ray's path. Otherwise a fan
 * from the centre (vertex 0). */
static void loop_triangles(hc_cone *c, const hc_view *v, const loop_work *w,
                           int n, double zn, double zf, int seg) {
  const double *xy = w->xy;
  int m = 0, *kept = w->stack; /* free again after simplification */
  for (int i = 0; i < n; i++)
    if (w->keep[i])
      kept[m++] = i;
  if (m < 3)
    return;
  int first = c->nvtx, d1 = zn > 0 ? seg + 1 : 1;
  for (int j = 0; seg > 0 && j < m; j++)
    for (int d = 0; d < d1; d++)
      ray_vertex(c, v, xy[2 * kept[j]], xy[2 * kept[j] + 1],
                 d1 > 1 ? zn + (zf - zn) * d / seg : zf);
  for (int j = 0; j < m; j++) {
    int jb = (j + 1) % m;
    double *e = c->seg + 4 * (size_t)c->nseg++;
    memcpy(e, &xy[2 * kept[j]], 2 * sizeof *e);
    memcpy(e + 2, &xy[2 * kept[jb]], 2 * sizeof *e);
    if (seg == 0)
      continue; /* the outline only */
    float nw[3];
    edge_normal(v, &xy[2 * kept[j]], &xy[2 * kept[jb]], nw);
    unsigned a = (unsigned)(first + j * d1), b = (unsigned)(first + jb * d1);
    int ntri = d1 > 1 ? 2 * seg : 1;
    for (int t = 0; t < ntri; t++) {
      unsigned *o = c->idx + 3 * (size_t)(c->ntri + t);
      unsigned d = (unsigned)(t / 2);
      if (d1 == 1)
        o[0] = 0, o[1] = a, o[2] = b;
      else if (t % 2 == 0)
        o[0] = a + d, o[1] = a + d + 1, o[2] = b + d + 1;
      else
        o[0] = a + d, o[1] = b + d + 1, o[2] = b + d;
      memcpy(c->normal + 3 * (size_t)(c->ntri + t), nw, sizeof nw);
    }
    c->ntri += ntri;
  }
}

/* Do all n points (pixel coordinates) lie on the image border? */
static int on_border(const hc_view *v, const double *p, int n) {
  double r = v->width - 0.5, b = v->height - 0.5;
  for (int i = 0; i < n; i++) {
    double x = p[2 * i], y = p[2 * i + 1];
    if (x != -0.5 && x != r && y != -0.5 && y != b)
      return 0;
  }
  return 1;
}

static hc_status cone_loops(hc_cone *c, const hc_view *v, const hc_loops *l,
                            double tol_px, double zn, double zf, int seg) {
  size_t np = (size_t)l->npts + 1;
  if (seg > 0) {
    c->vtx = malloc((np * (size_t)(seg + 1) + 1) * 3 * sizeof *c->vtx);
    c->idx = malloc(np * 2 * (size_t)seg * 3 * sizeof *c->idx);
    c->normal = malloc(np * 2 * (size_t)seg * 3 * sizeof *c->normal);
  }
  c->seg = malloc(np * 4 * sizeof *c->seg);
  loop_work w = {malloc(((size_t)l->npts + 1) * 2 * sizeof(double)),
                 malloc((size_t)l->npts + 1),
                 malloc(((size_t)l->npts + 1) * 4 * sizeof(int))};
  hc_status s = HC_OK;
  if ((seg > 0 && (!c->vtx || !c->idx || !c->normal)) || !c->seg || !w.xy ||
      !w.keep || !w.stack)
    s = hc_fail(HC_E_NOMEM, "camera %d: cone of %d points", v->id, l->npts);
  if (s == HC_OK && seg > 0) {
    for (int k = 0; k < 3; k++)
      c->vtx[k] = (float)(v->C[k] - c->org[k]);
    c->nvtx = 1;
  }
  double f = fmin(v->K[0], v->K[4]), tol = tol_px / f;
  for (int i = 0, p0 = 0; s == HC_OK && i < l->nloops; p0 = l->loop_end[i++]) {
    int n = l->loop_end[i] - p0;
    if (n < 3)
      continue;
    for (int p = 0; s == HC_OK && p < n; p++)
      s = hc_view_undistort(v, l->pts[2 * (p0 + p)], l->pts[2 * (p0 + p) + 1],
                            &w.xy[2 * p], &w.xy[2 * p + 1]);
    if (s != HC_OK)
      break;
    /* Closed loop: split at point 0 and the point farthest from it. */
    int far = 0;
    double best = -1;
    for (int p = 1; p < n; p++) {
      double dx = w.xy[2 * p] - w.xy[0], dy = w.xy[2 * p + 1] - w.xy[1];
      if (dx * dx + dy * dy > best)
        best = dx * dx + dy * dy, far = p;
    }
    memset(w.keep, 0, (size_t)n);
    w.keep[0] = w.keep[far] = 1;
    memcpy(&w.xy[2 * n], &w.xy[0], 2 * sizeof(double)); /* wrap point */
    dp_chain(w.xy, 0, far, tol * tol, w.keep, w.stack);
    dp_chain(w.xy, far, n, tol * tol, w.keep, w.stack);
    int seg0 = c->nseg;
    loop_triangles(c, v, &w, n, zn, zf, seg);
    if (on_border(v, l->pts + 2 * (size_t)p0, n))
      c->border0 = seg0, c->border1 = c->nseg;
  }
  if (s == HC_OK && seg > 0)
    s = build_bands(c);
  free(w.xy);
  free(w.keep);
  free(w.stack);
  return s;
}

hc_status hc_cone_build_from(hc_cone *c, const hc_view *v, const int *rect,
                             const double lo[3], const double hi[3],
                             double tol_px, int parts) {
  memset(c, 0, sizeof *c);
  for (int k = 0; k < 3; k++)
    c->org[k] = 0.5 * (lo[k] + hi[k]);
  if (!(tol_px > 0 && tol_px < 1))
    return hc_fail(HC_E_INVAL, "cone tolerance %g px: need (0, 1)", tol_px);
  if (!v->mask)
    return HC_OK; /* no silhouette: the camera carves nothing */
  double zn, zf;
  depth_range(v, lo, hi, &zn, &zf);
  if (!(zf > 0))
    return HC_OK; /* the box is behind the camera: no vote anywhere */
  c->sees = 1;
  hc_loops l;
  HC_TRY(hc_trace_loops_in(v->mask, rect, &l));
  c->loops = l.nloops;
  c->raw_points = l.npts;
  if (l.npts > HC_CONE_MAX_POINTS || l.nloops > HC_CONE_MAX_LOOPS) {
    hc_loops_release(&l); /* before the cores spend memory on it */
    c->sees = 0;
    return hc_fail(HC_E_INVAL,
                   "camera %d: silhouette outline of %d points in %d loops "
                   "(at most %d points, %d loops): a noisy mask?",
                   v->id, c->raw_points, c->loops, HC_CONE_MAX_POINTS,
                   HC_CONE_MAX_LOOPS);
  }
  hc_status s = cone_loops(c, v, &l, tol_px, zn, zf,
                           parts & HC_CONE_TRIANGLES ? HC_CONE_SLABS : 0);
  hc_loops_release(&l);
  if (s != HC_OK)
    hc_cone_release(c);
  return s;
}

hc_status hc_cone_build(hc_cone *c, const hc_view *v, const double lo[3],
                        const double hi[3], double tol_px) {
  return hc_cone_build_from(c, v, NULL, lo, hi, tol_px, HC_CONE_TRIANGLES);
}

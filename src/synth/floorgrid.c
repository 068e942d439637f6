#include "floorgrid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MARGIN 1e-4 /* metres, far above float rounding in the ray tests */
#define CELL 0.02   /* cell edge in metres */
#define MAX_CELLS (1 << 19)

/* A solid as the beam tests see it: an enclosing capsule (CLEAR test),
 * its height range, and what proves a beam inside it (BLOCKED test). */
typedef struct hc_pbound {
  double a[3], b[3], r; /* enclosing capsule */
  double zlo, zhi;      /* axis-aligned bounds in z */
  int kind;             /* hc_prim_type; boxes never prove BLOCKED */
  double c[3], m[3][3]; /* ellipsoid: centre, rows ax[i] / half[i] */
  double minhalf;
  double rect[4]; /* conservative footprint on the floor */
} pbound;

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* An ellipsoid with radii h0 >= h1 >= h2 lies inside the capsule along
 * its longest axis from -(h0 - h1) to +(h0 - h1) with radius h1 (the
 * ellipse's curvature never exceeds the cap's); a box inside its
 * circumscribed sphere. */
static void pbound_init(pbound *q, const hc_prim *p) {
  float lo[3], hi[3];
  hc_prim_bounds(p, lo, hi);
  memset(q, 0, sizeof *q);
  q->zlo = lo[2];
  q->zhi = hi[2];
  q->kind = p->type;
  if (p->type == HC_PRIM_CAPSULE) {
    for (int i = 0; i < 3; i++) {
      q->a[i] = p->a[i];
      q->b[i] = p->b[i];
    }
    q->r = p->r;
    return;
  }
  int m = 0;
  double h2 = 0, big = 0;
  for (int i = 0; i < 3; i++) {
    q->c[i] = p->a[i];
    m = p->half[i] > p->half[m] ? i : m;
    h2 += (double)p->half[i] * p->half[i];
  }
  for (int i = 0; i < 3; i++)
    if (i != m && p->half[i] > big)
      big = p->half[i];
  double e = p->type == HC_PRIM_BOX ? 0 : p->half[m] - big;
  q->r = p->type == HC_PRIM_BOX ? sqrt(h2) : big;
  q->minhalf = INFINITY;
  for (int i = 0; i < 3; i++) {
    q->a[i] = q->c[i] - e * p->ax[m][i];
    q->b[i] = q->c[i] + e * p->ax[m][i];
    q->minhalf = fmin(q->minhalf, p->half[i]);
    for (int j = 0; j < 3; j++)
      q->m[i][j] = p->ax[i][j] / (double)p->half[i];
  }
}

/* Closest points of segments p0-p1 and q0-q1 (Ericson, Real-Time
 * Collision Detection 5.1.9): parameters *s, *t in [0, 1], distance. */
static double clamp01(double v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }

static double seg_seg(const double p0[3], const double p1[3],
                      const double q0[3], const double q1[3], double *s,
                      double *t) {
  double d1[3], d2[3], r[3];
  for (int i = 0; i < 3; i++) {
    d1[i] = p1[i] - p0[i];
    d2[i] = q1[i] - q0[i];
    r[i] = p0[i] - q0[i];
  }
  double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
  const double eps = 1e-18;
  *s = *t = 0;
  if (a <= eps && e > eps) {
    *t = clamp01(f / e);
  } else if (a > eps) {
    double c = dot3(d1, r);
    if (e <= eps) {
      *s = clamp01(-c / a);
    } else {
      double b = dot3(d1, d2), den = a * e - b * b;
      *s = den > 0 ? clamp01((b * f - c * e) / den) : 0;
      *t = (b * *s + f) / e;
      if (*t < 0) {
        *t = 0;
        *s = clamp01(-c / a);
      } else if (*t > 1) {
        *t = 1;
        *s = clamp01((b - c) / a);
      }
    }
  }
  double w = 0;
  for (int i = 0; i < 3; i++) {
    double v = r[i] + *s * d1[i] - *t * d2[i];
    w += v * v;
  }
  return sqrt(w);
}

/* Beam from the cell centre pc along u (s in [0, smax]) with radius
 * hc + s k, against one solid. */
typedef struct beam {
  double pc[3], u[3], hc, k, smax, sblock;
} beam;

/* The beam in the ellipsoid's unit-sphere frame: centre line m0 + s m1,
 * radius at most (hc + s k) / minhalf. Returns 1 when the beam's
 * cross-section at some s lies inside (BLOCKED), -1 when the whole beam
 * on [s0, s1] stays outside (CLEAR), 0 otherwise. */
static int ellipsoid_beam(const pbound *q, const beam *bm, double s0,
                          double s1) {
  double m0[3], m1[3], d[3];
  for (int i = 0; i < 3; i++)
    d[i] = bm->pc[i] - q->c[i];
  for (int i = 0; i < 3; i++) {
    m0[i] = dot3(q->m[i], d);
    m1[i] = dot3(q->m[i], bm->u);
  }
  double mm = dot3(m1, m1);
  double s = mm > 0 ? -dot3(m0, m1) / mm : s0;
  s = s < s0 ? s0 : (s > s1 ? s1 : s);
  double x[3] = {m0[0] + s * m1[0], m0[1] + s * m1[1], m0[2] + s * m1[2]};
  double dist = sqrt(dot3(x, x)); /* nearest approach on [s0, s1] */
  /* the local map stretches lengths by at most 1 / minhalf */
  if (dist > 1 + (bm->hc + s1 * bm->k + MARGIN) / q->minhalf)
    return -1;
  return s < bm->sblock &&
         dist + (bm->hc + s * bm->k + MARGIN) / q->minhalf <= 1;
}

/* The beam's parameter range [*s0, *s1] within the solid's height range:
 * HC_VIS_MIXED when the beam does not rise, HC_VIS_CLEAR when the range
 * is empty, else -1. */
static int beam_span(const pbound *q, const beam *bm, double *s0_out,
                     double *s1_out) {
  double uz = bm->u[2], z = bm->pc[2];
  if (!(uz > 0))
    return HC_VIS_MIXED;
  /* fmax and fmin inline (they are library calls): the numerators end
   * in a subtraction or addition of MARGIN, never -0, and nothing here is
   * NaN, so these give the same values */
  double s0 = (q->zlo - z - bm->hc - MARGIN) / (uz + bm->k);
  double s1 =
      uz > bm->k ? (q->zhi - z + bm->hc + MARGIN) / (uz - bm->k) : bm->smax;
  s0 = s0 > 0 ? s0 : 0;
  s1 = s1 < bm->smax ? s1 : bm->smax;
  *s0_out = s0;
  *s1_out = s1;
  /* an empty range: the beam passes below or above the solid */
  return s0 > s1 ? HC_VIS_CLEAR : -1;
}

/* beam_class past beam_span, on the range [s0, s1]. */
static int beam_class_in(const pbound *q, const beam *bm, double s0,
                         double s1) {
  double z = bm->pc[2];
  double p0[3], p1[3], sg, tg;
  for (int i = 0; i < 3; i++) {
    p0[i] = bm->pc[i] + s0 * bm->u[i];
    p1[i] = bm->pc[i] + s1 * bm->u[i];
  }
  double d = seg_seg(p0, p1, q->a, q->b, &sg, &tg);
  if (d > q->r + bm->hc + s1 * bm->k + MARGIN)
    return HC_VIS_CLEAR;
  int e = q->kind == HC_PRIM_ELLIPSOID ? ellipsoid_beam(q, bm, s0, s1) : 0;
  if (e < 0)
    return HC_VIS_CLEAR;
  if (q->zlo <= z + MARGIN) /* rays could start inside: prove nothing */
    return HC_VIS_MIXED;
  if (q->kind == HC_PRIM_CAPSULE) {
    double s = s0 + sg * (s1 - s0);
    if (s < bm->sblock && d + bm->hc + s * bm->k + MARGIN <= q->r)
      return HC_VIS_BLOCKED;
  }
  return e > 0 ? HC_VIS_BLOCKED : HC_VIS_MIXED;
}

static void beam_at(beam *bm, const hc_beam_light *L, double x, double y) {
  bm->pc[0] = x;
  bm->pc[1] = y;
  for (int k = 0; k < 3; k++)
    bm->u[k] = L->directional ? L->c[k] : L->c[k] - bm->pc[k];
}

/* The beam under light L from (x, y) on the floor z0, of half-width hc
 * there (a grid cell's). */
static void point_beam(beam *bm, const hc_beam_light *L, double z0, double hc,
                       double x, double y) {
  beam b = {{0, 0, z0},
            {0, 0, 0},
            hc,
            L->k,
            L->directional ? 1e9 : 1,
            L->directional ? 1e9 : 1 - 1e-3};
  *bm = b;
  beam_at(bm, L, x, y);
}

/* Corners of the light's bounding square (disk) or of the cone's bounding
 * pyramid (sun directions); 0 when the light is not above the solids. */
static int light_corners(const hc_beam_light *L, double zhi, double c[4][3]) {
  double e1[3] = {L->c[1], -L->c[0], 0}, e2[3];
  double len = sqrt(e1[0] * e1[0] + e1[1] * e1[1]);
  if (len < 1e-9) {
    e1[0] = 1;
    e1[1] = 0;
    len = 1;
  }
  for (int i = 0; i < 3; i++)
    e1[i] /= len;
  e2[0] = L->c[1] * e1[2] - L->c[2] * e1[1];
  e2[1] = L->c[2] * e1[0] - L->c[0] * e1[2];
  e2[2] = L->c[0] * e1[1] - L->c[1] * e1[0];
  for (int k = 0; k < 4; k++) {
    double u = (k & 1) ? 1 : -1, v = (k & 2) ? 1 : -1;
    for (int i = 0; i < 3; i++)
      c[k][i] = L->directional
                    ? L->c[i] + L->k * (u * e1[i] + v * e2[i])
                    : L->c[i] + (i == 0 ? u : (i == 1 ? v : 0)) * L->k;
    if (L->directional ? !(c[k][2] > 1e-4) : !(c[k][2] > zhi + 1e-3))
      return 0;
  }
  return 1;
}

/* Footprint of the solid's box: its corners projected from the corners
 * (the projection is affine in a disk point, central in a direction, so
 * the corners' images bound the whole light's). */
static void footprint(pbound *q, const hc_prim *p, const double c[4][3],
                      int dir, double z0) {
  float lo[3], hi[3];
  hc_prim_bounds(p, lo, hi);
  double *r = q->rect;
  r[0] = r[1] = INFINITY;
  r[2] = r[3] = -INFINITY;
  for (int n = 0; n < 8; n++) {
    double x[3] = {(n & 1) ? hi[0] : lo[0], (n & 2) ? hi[1] : lo[1],
                   (n & 4) ? hi[2] : lo[2]},
           f[2];
    for (int k = 0; k < 4; k++) {
      double m =
          dir ? (x[2] - z0) / c[k][2] : (c[k][2] - z0) / (c[k][2] - x[2]);
      for (int i = 0; i < 2; i++) {
        f[i] = dir ? x[i] - m * c[k][i] : c[k][i] + m * (x[i] - c[k][i]);
        r[i] = fmin(r[i], f[i]);
        r[2 + i] = fmax(r[2 + i], f[i]);
      }
    }
  }
  double m =
      MARGIN + 1e-9 * (fabs(r[0]) + fabs(r[1]) + fabs(r[2]) + fabs(r[3]));
  r[0] -= m;
  r[1] -= m;
  r[2] += m;
  r[3] += m;
}

static hc_status grid_alloc(hc_floor_grid *g, const double u[4]) {
  g->cs = CELL;
  for (;;) {
    double nx = ceil((u[2] - u[0]) / g->cs) + 2,
           ny = ceil((u[3] - u[1]) / g->cs) + 2;
    if (nx * ny <= MAX_CELLS) {
      g->nx = (int)nx;
      g->ny = (int)ny;
      break;
    }
    g->cs *= 1.5;
  }
  g->inv = 1 / g->cs;
  g->x0 = u[0] - g->cs;
  g->y0 = u[1] - g->cs;
  size_t n = (size_t)g->nx * (size_t)g->ny;
  if (n > g->cap) {
    free(g->cls);
    free(g->who);
    g->cls = malloc(n);
    g->who = malloc(n * sizeof *g->who);
    g->cap = g->cls && g->who ? n : 0;
    if (!g->cap) {
      g->nx = g->ny = 0;
      return hc_fail(HC_E_NOMEM, "render: no memory for a floor grid");
    }
  }
  memset(g->cls, HC_VIS_CLEAR, n);
  memset(g->who, 0, n * sizeof *g->who);
  return HC_OK;
}

static void grid_mark(hc_floor_grid *g, const hc_beam_light *L, int id,
                      const pbound *q, double z0) {
  beam bm;
  point_beam(&bm, L, z0, g->cs * 0.7072 + 1e-6, g->x0, g->y0);
  /* the span along the beam depends on its rise, floor height and widths
   * only, the same for every cell: worked out once */
  double s0 = 0, s1 = 0;
  int span = beam_span(q, &bm, &s0, &s1);
  int i0 = (int)fmax(0, floor((q->rect[0] - g->x0) * g->inv));
  int j0 = (int)fmax(0, floor((q->rect[1] - g->y0) * g->inv));
  int i1 = (int)fmin(g->nx - 1, floor((q->rect[2] - g->x0) * g->inv));
  int j1 = (int)fmin(g->ny - 1, floor((q->rect[3] - g->y0) * g->inv));
  for (int j = j0; j <= j1; j++)
    for (int i = i0; i <= i1; i++) {
      uint8_t *c = &g->cls[(size_t)j * (size_t)g->nx + (size_t)i];
      if (*c == HC_VIS_BLOCKED)
        continue;
      beam_at(&bm, L, g->x0 + (i + 0.5) * g->cs, g->y0 + (j + 0.5) * g->cs);
      int v = span >= 0 ? span : beam_class_in(q, &bm, s0, s1);
      *c = (uint8_t)(v > *c ? v : *c);
      if (v == HC_VIS_MIXED)
        g->who[(size_t)j * (size_t)g->nx + (size_t)i] |= 1ull << id;
    }
}

hc_status hc_floor_grid_build(hc_floor_grid *g, const hc_beam_light *L,
                              const hc_prim *p, int n, double z0) {
  g->nx = g->ny = 0;
  if (n <= 0 || n > 64)
    return HC_OK;
  if (!g->pb && !(g->pb = malloc(64 * sizeof *g->pb)))
    return hc_fail(HC_E_NOMEM, "render: no memory for a floor grid");
  pbound *q = g->pb;
  double zhi = -INFINITY, u[4] = {INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (int i = 0; i < n; i++) {
    pbound_init(&q[i], &p[i]);
    zhi = fmax(zhi, q[i].zhi);
    if (!(q[i].zlo > z0 + MARGIN))
      return HC_OK; /* a solid touches the floor: no proofs */
  }
  double c[4][3];
  if (!light_corners(L, zhi, c))
    return HC_OK;
  for (int i = 0; i < n; i++) {
    footprint(&q[i], &p[i], c, L->directional, z0);
    for (int k = 0; k < 2; k++) {
      u[k] = fmin(u[k], q[i].rect[k]);
      u[2 + k] = fmax(u[2 + k], q[i].rect[2 + k]);
    }
  }
  if (!(u[2] - u[0] < 1e4 && u[3] - u[1] < 1e4))
    return HC_OK; /* grazing light: footprints too long to grid */
  HC_TRY(grid_alloc(g, u));
  for (int i = 0; i < n; i++)
    grid_mark(g, L, i, &q[i], z0);
  return HC_OK;
}

int hc_floor_grid_class(const hc_floor_grid *g, float x, float y,
                        uint64_t *who) {
  *who = 0;
  if (g->nx <= 0)
    return -1;
  double fx = ((double)x - g->x0) * g->inv, fy = ((double)y - g->y0) * g->inv;
  if (!(fx >= 0 && fy >= 0 && fx < g->nx && fy < g->ny))
    return HC_VIS_CLEAR;
  size_t c = (size_t)fy * (size_t)g->nx + (size_t)fx;
  if (g->cls[c] == HC_VIS_MIXED)
    *who = g->who[c];
  return g->cls[c];
}

int hc_floor_grid_clear(const hc_floor_grid *g, double x0, double y0, double x1,
                        double y1) {
  /* the same cell formula as a point lookup, so the range holds every
   * point of the box */
  double i0 = floor((x0 - g->x0) * g->inv), i1 = floor((x1 - g->x0) * g->inv);
  double j0 = floor((y0 - g->y0) * g->inv), j1 = floor((y1 - g->y0) * g->inv);
  if (isnan(i0 + i1 + j0 + j1))
    return 0;
  if (i1 < 0 || j1 < 0 || i0 >= g->nx || j0 >= g->ny)
    return 1; /* outside the grid */
  int a0 = i0 < 0 ? 0 : (int)i0, a1 = i1 >= g->nx ? g->nx - 1 : (int)i1;
  int b0 = j0 < 0 ? 0 : (int)j0, b1 = j1 >= g->ny ? g->ny - 1 : (int)j1;
  for (int j = b0; j <= b1; j++) {
    const uint8_t *c = g->cls + (size_t)j * (size_t)g->nx;
    for (int i = a0; i <= a1; i++)
      if (c[i] != HC_VIS_CLEAR)
        return 0;
  }
  return 1;
}

void hc_floor_grid_free(hc_floor_grid *g) {
  free(g->cls);
  free(g->who);
  free(g->pb);
  memset(g, 0, sizeof *g);
}

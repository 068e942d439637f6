#include "render.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "../core/parallel.h"
#include "floorgrid.h"
#include "lanes.h"
#include "noise.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define HC_HAVE_AVX2 1 /* chosen at run time (hc_renderer.avx2) */
#endif

#define EPS 1e-3f /* shadow-ray origin offset from a surface, metres */
#define MAX_OCC (HC_MAX_PEOPLE + HC_MAX_STATIC)
#define FAR 1e30f

/* A run of 16 pixels of one row: the cone of its rays and the ball around
 * its shadow-ray origins, for tests that skip whole runs. */
typedef struct chunk_info {
  float axis[3], cos_a, sin_a; /* ray cone */
  float c[3], rad;             /* shadow-ray origins; rad < 0: all sky */
  int floor;                   /* every pixel of the run sees the floor */
  int sky;                     /* some pixel of the run sees the sky */
} chunk_info;

struct hc_renderer {
  hc_rt *rt;
  hc_world w;
  hc_synth_view v;
  int threads, width, height;
  size_t n;
  float org[3];
  float *dir, *bgt, *nrm, *alb, *base, *vig;
  uint8_t *surf;
  hc_rt_scene stat;
  hc_aabb sbox[HC_MAX_STATIC];
  hc_lighting base_light;
  float disk[HC_SHADOW_SAMPLES][2];
  float dord[2][HC_SHADOW_SAMPLES]; /* disk's x and y in sample_order */
  double disk_r;                    /* largest radius of the pattern (0.75) */
  uint8_t lut[4096];
  int avx2;   /* the sensor runs may use AVX2 */
  int scalar; /* tests: the scalar code wherever lanes stand in for it */
#ifdef HC_HAVE_AVX2
  uint32_t lut32[4096]; /* lut widened for AVX2 gathers */
#endif
  double *colx;      /* pinhole without distortion: (x - cx) / fx per column,
                      * padded to 16; NULL otherwise */
  float *dn, *sig;   /* counts and noise spread of the cached colour */
  hc_sensor dn_for;  /* the sensor they were computed for */
  chunk_info *chunk; /* per 16-pixel run of a row */
  atomic_int failed;
  /* per traced scene and light, rebuilt every frame (buffers reused) */
  hc_floor_grid grid[HC_MAX_BLUR + 1][HC_MAX_LIGHTS];
};

/* ---- occluder sets: which shadow rays can possibly be blocked --------- */

/* Boxes that may block light, with, per light, a conservative rectangle on
 * the plane z = EPS (where floor shadow rays start) outside which no ray
 * from the floor towards any point of that light meets the box. */
typedef struct occ_set {
  int nb;
  hc_aabb box[MAX_OCC];
  float rect[HC_MAX_LIGHTS][MAX_OCC][4];
  uint8_t has_rect[HC_MAX_LIGHTS][MAX_OCC];
} occ_set;

typedef struct light_aux {
  float e1[3], e2[3], tanr; /* sun: basis of the cone's cross-section */
} light_aux;

static void light_aux_init(const hc_lighting *lt, light_aux *aux) {
  for (int l = 0; l < lt->n; l++) {
    const float *s = lt->l[l].pos;
    float e1[3] = {s[1], -s[0], 0}; /* s x z */
    float len = sqrtf(e1[0] * e1[0] + e1[1] * e1[1]);
    if (len < 1e-6f) {
      e1[0] = 1;
      e1[1] = 0;
      len = 1;
    }
    for (int i = 0; i < 3; i++)
      aux[l].e1[i] = e1[i] / len;
    const float *a = aux[l].e1;
    aux[l].e2[0] = s[1] * a[2] - s[2] * a[1];
    aux[l].e2[1] = s[2] * a[0] - s[0] * a[2];
    aux[l].e2[2] = s[0] * a[1] - s[1] * a[0];
    aux[l].tanr = tanf(lt->l[l].radius);
  }
}

/* Projects box corner x (z >= EPS) from light point c, or along sun
 * direction c, onto the plane z = EPS and grows rect r. */
static void rect_add(float r[4], const float x[3], const float c[3], int dir) {
  float p[2];
  if (dir) {
    float k = (x[2] - EPS) / c[2];
    p[0] = x[0] - k * c[0];
    p[1] = x[1] - k * c[1];
  } else {
    float k = (c[2] - EPS) / (c[2] - x[2]);
    p[0] = c[0] + k * (x[0] - c[0]);
    p[1] = c[1] + k * (x[1] - c[1]);
  }
  r[0] = fminf(r[0], p[0]);
  r[1] = fminf(r[1], p[1]);
  r[2] = fmaxf(r[2], p[0]);
  r[3] = fmaxf(r[3], p[1]);
}

/* The shadow of a box from a disk light (or a sun cone) on a plane is the
 * union over light points; the projection is affine in the disk point (a
 * central projection for sun directions), so projecting the corners from
 * the 4 corners of the disk's bounding square (the cone's bounding
 * pyramid) bounds it. */
static int occ_rect(const hc_light *L, const light_aux *a, const hc_aabb *b,
                    float r[4]) {
  float lo2 = fmaxf(b->lo[2], EPS);
  if (b->hi[2] <= EPS) {
    r[0] = r[1] = INFINITY; /* nothing above the plane: empty rectangle */
    r[2] = r[3] = -INFINITY;
    return 1;
  }
  float c[4][3];
  for (int k = 0; k < 4; k++) {
    float u = (k & 1) ? 1.0f : -1.0f, v = (k & 2) ? 1.0f : -1.0f;
    for (int i = 0; i < 3; i++)
      c[k][i] = L->directional
                    ? L->pos[i] + a->tanr * (u * a->e1[i] + v * a->e2[i])
                    : L->pos[i] + (i == 0 ? u : (i == 1 ? v : 0)) * L->radius;
    if (L->directional ? !(c[k][2] > 1e-4f) : !(c[k][2] > b->hi[2] + 1e-4f))
      return 0; /* light not above the box: use the segment test */
  }
  r[0] = r[1] = INFINITY;
  r[2] = r[3] = -INFINITY;
  for (int q = 0; q < 8; q++) {
    float x[3] = {(q & 1) ? b->hi[0] : b->lo[0], (q & 2) ? b->hi[1] : b->lo[1],
                  (q & 4) ? b->hi[2] : lo2};
    for (int k = 0; k < 4; k++)
      rect_add(r, x, c[k], L->directional);
  }
  float m =
      1e-4f + 1e-6f * (fabsf(r[0]) + fabsf(r[1]) + fabsf(r[2]) + fabsf(r[3]));
  r[0] -= m;
  r[1] -= m;
  r[2] += m;
  r[3] += m;
  return 1;
}

static void occ_finish(occ_set *o, const hc_lighting *lt, const light_aux *a) {
  for (int l = 0; l < lt->n; l++)
    for (int b = 0; b < o->nb; b++)
      o->has_rect[l][b] =
          (uint8_t)occ_rect(&lt->l[l], &a[l], &o->box[b], o->rect[l][b]);
}

static void occ_add_prims(occ_set *o, const hc_prim *p, int n) {
  hc_aabb own[HC_MAX_PEOPLE];
  int used[HC_MAX_PEOPLE] = {0};
  for (int i = 0; i < n; i++) {
    int k = p[i].owner >= 0 ? p[i].owner % HC_MAX_PEOPLE : 0;
    float lo[3], hi[3];
    hc_prim_bounds(&p[i], lo, hi);
    if (!used[k])
      hc_aabb_empty(&own[k]);
    used[k] = 1;
    hc_aabb_grow(&own[k], lo, hi);
  }
  for (int k = 0; k < HC_MAX_PEOPLE; k++)
    if (used[k] && o->nb < MAX_OCC)
      o->box[o->nb++] = own[k];
}

/* Any point of the light seen from o can be hidden by box b? Segment test
 * against the box grown by the largest deviation of a sample ray from the
 * centre ray: the disk radius, or distance x tan(cone radius). */
static int seg_blockable(const hc_light *L, const light_aux *a,
                         const float o[3], const hc_aabb *b) {
  hc_aabb g = *b;
  float d[3], tmax;
  if (L->directional) {
    float c2 = 0, h2 = 0;
    for (int i = 0; i < 3; i++) {
      float c = 0.5f * (b->lo[i] + b->hi[i]) - o[i], h = b->hi[i] - b->lo[i];
      c2 += c * c;
      h2 += h * h;
    }
    tmax = sqrtf(c2) + 0.5f * sqrtf(h2);
    float e = tmax * a->tanr * 1.01f + 1e-4f;
    for (int i = 0; i < 3; i++) {
      g.lo[i] -= e;
      g.hi[i] += e;
      d[i] = L->pos[i];
    }
    tmax += 2 * e;
  } else {
    for (int i = 0; i < 3; i++) {
      g.lo[i] -= L->radius + 1e-4f;
      g.hi[i] += L->radius + 1e-4f;
      d[i] = L->pos[i] - o[i];
    }
    tmax = 1;
  }
  return hc_aabb_hit(&g, o, d, 0, tmax);
}

static int occ_candidate(const occ_set *o, int l, const hc_light *L,
                         const light_aux *a, const float org[3], int floor) {
  for (int b = 0; b < o->nb; b++) {
    if (floor && o->has_rect[l][b]) {
      const float *r = o->rect[l][b];
      if (org[0] >= r[0] && org[0] <= r[2] && org[1] >= r[1] && org[1] <= r[3])
        return 1;
    } else if (seg_blockable(L, a, org, &o->box[b])) {
      return 1;
    }
  }
  return 0;
}

/* ---- shading ---------------------------------------------------------- */

/* 16 points in the unit disk: a 4x4 stratified grid, concentric map. */
static void disk_pattern(float p[HC_SHADOW_SAMPLES][2]) {
  for (int k = 0; k < HC_SHADOW_SAMPLES; k++) {
    float a = ((float)(k % 4) + 0.5f) / 2.0f - 1.0f;
    float b = ((float)(k / 4) + 0.5f) / 2.0f - 1.0f, r, phi;
    if (fabsf(a) > fabsf(b)) {
      r = a;
      phi = (float)M_PI / 4 * (b / a);
    } else {
      r = b;
      phi = (float)M_PI / 2 - (float)M_PI / 4 * (a / b);
    }
    p[k][0] = r * cosf(phi);
    p[k][1] = r * sinf(phi);
  }
}

/* Direction of sample k of light L seen from o; the pattern turns by
 * (ca, sa), a per-pixel angle. */
static void sample_dir(const hc_renderer *r, const hc_light *L,
                       const light_aux *a, const float o[3], int k, float ca,
                       float sa, float d[3]) {
  float u = ca * r->disk[k][0] - sa * r->disk[k][1];
  float v = sa * r->disk[k][0] + ca * r->disk[k][1];
  for (int i = 0; i < 3; i++)
    d[i] = L->directional
               ? L->pos[i] + a->tanr * (u * a->e1[i] + v * a->e2[i])
               : L->pos[i] + L->radius * (i == 0 ? u : (i == 1 ? v : 0)) - o[i];
}

/* The solids that alone can block a sample ray (floorgrid.h), with
 * their terms for one origin. */
typedef struct occ_list {
  int n, ready; /* q[0..ready) set up: a solid's terms when first tested */
  const hc_prim *p[64];
  hc_occ_origin q[64];
} occ_list;

/* The adaptive order: the first 4 are a stratified rook pattern of the
 * 4x4 grid (one per row, column and quadrant), then the other 12. */
static const int sample_order[HC_SHADOW_SAMPLES] = {
    4, 13, 2, 11, 0, 1, 3, 5, 6, 7, 8, 9, 10, 12, 14, 15};

/* sample_dir of samples q..q+3 of the adaptive order, in lanes: the
 * same operations per lane (the disk lies in dord in that order). */
static void sample_dirs4(const hc_renderer *r, const hc_light *L,
                         const light_aux *a, const float o[3], int q, float ca,
                         float sa, float d[3][4]) {
  v4f x, y, dv[3], zero = {0, 0, 0, 0};
  memcpy(&x, r->dord[0] + q, sizeof x);
  memcpy(&y, r->dord[1] + q, sizeof y);
  v4f u = ca * x - sa * y, v = sa * x + ca * y;
  for (int i = 0; i < 3; i++)
    dv[i] =
        L->directional
            ? L->pos[i] + a->tanr * (u * a->e1[i] + v * a->e2[i])
            : L->pos[i] + L->radius * (i == 0 ? u : (i == 1 ? v : zero)) - o[i];
  memcpy(d, dv, sizeof dv);
}

/* vis_count against the solids of ol alone, 4 samples at a time (k1 - k0
 * a multiple of 4): a sample is blocked when any solid blocks it. */
static int vis_direct(const hc_renderer *r, const hc_light *L,
                      const light_aux *a, const float o[3], occ_list *ol,
                      float ca, float sa, int k0, int k1, float tfar) {
  int seen = 0;
  for (int q = k0; q < k1; q += 4) {
    float d[3][4];
    if (!r->scalar)
      sample_dirs4(r, L, a, o, q, ca, sa, d);
    for (int i = 0; i < 4 && r->scalar; i++) {
      float di[3];
      sample_dir(r, L, a, o, sample_order[q + i], ca, sa, di);
      for (int c = 0; c < 3; c++)
        d[c][i] = di[c];
    }
    int hit = 0;
    for (int b = 0; b < ol->n && hit != 15; b++) {
      if (b == ol->ready) /* most points stop at the first solid */
        hc_occ_origin_init(&ol->q[ol->ready++], ol->p[b], o);
      hit |= hc_occ_test4(&ol->q[b], d, 0, tfar);
    }
    seen += 4 - ((hit & 1) + ((hit >> 1) & 1) + ((hit >> 2) & 1) + (hit >> 3));
  }
  return seen;
}

/* Samples k in [k0, k1) of the adaptive order (above) that see light L
 * from o: one rtcOccluded16 packet against scene sc, or, when sc is
 * NULL, direct tests against the solids of ol; the same analytic tests
 * Embree's callbacks run, without the traversal. */
static int vis_count(const hc_renderer *r, const hc_light *L,
                     const light_aux *a, const float o[3],
                     const hc_rt_scene *sc, occ_list *ol, float ca, float sa,
                     int k0, int k1) {
  _Alignas(64) struct RTCRay16 ray;
  _Alignas(64) int valid[16] = {0};
  float tfar = L->directional ? INFINITY : 1.0f - 1e-4f;
  int seen = 0;
  if (!sc)
    return vis_direct(r, L, a, o, ol, ca, sa, k0, k1, tfar);
  for (int q = k0; q < k1; q++) {
    float d[3];
    int k = sample_order[q];
    sample_dir(r, L, a, o, k, ca, sa, d);
    ray.org_x[k] = o[0];
    ray.org_y[k] = o[1];
    ray.org_z[k] = o[2];
    ray.dir_x[k] = d[0];
    ray.dir_y[k] = d[1];
    ray.dir_z[k] = d[2];
    ray.tnear[k] = 0;
    ray.tfar[k] = tfar;
    ray.time[k] = 0;
    ray.mask[k] = 0xffffffffu;
    ray.id[k] = (unsigned)k;
    ray.flags[k] = 0;
    valid[k] = -1;
  }
  if (!sc)
    return seen;
  hc_rt_occluded16(sc, valid, &ray);
  for (int k = 0; k < HC_SHADOW_SAMPLES; k++)
    seen += valid[k] && ray.tfar[k] >= 0;
  return seen;
}

/* Fraction of the light's 16 samples visible from o, adaptively: 4
 * stratified samples first; when they agree (all lit or all blocked) the
 * point is taken as fully lit or dark, else the other 12 are traced too.
 * A penumbra narrower than the rook pattern's spacing can be missed; the
 * labels never use these rays (bg_label casts the centre ray). */
static float soft_vis(const hc_renderer *r, const hc_light *L,
                      const light_aux *a, const float o[3],
                      const hc_rt_scene *sc, const hc_prim *prims, uint64_t who,
                      uint64_t ph) {
  float ang = 6.2831853f * hc_unit(ph), ca = cosf(ang), sa = sinf(ang);
  occ_list ol;
  ol.n = ol.ready = 0;
  for (uint64_t m = sc ? 0 : who; m; m &= m - 1)
    ol.p[ol.n++] = &prims[__builtin_ctzll(m)];
  int seen = vis_count(r, L, a, o, sc, &ol, ca, sa, 0, 4);
  if (seen == 0 || seen == 4)
    return (float)seen / 4;
  seen += vis_count(r, L, a, o, sc, &ol, ca, sa, 4, HC_SHADOW_SAMPLES);
  return (float)seen / HC_SHADOW_SAMPLES;
}

/* fmaxf(0, x) inline (fmaxf is a library call here): the same value for
 * every x, NaN included, up to the sign of a zero. */
static inline float pos0(float x) { return x > 0 ? x : 0; }

/* Irradiance from light L at p with normal n (without visibility):
 * L->rgb times this factor. The callers multiply, so the three values
 * stay in registers (read back from memory right after their stores,
 * they waited on them). */
static inline float light_k(const hc_light *L, const float p[3],
                            const float n[3]) {
  if (L->directional)
    return pos0(n[0] * L->pos[0] + n[1] * L->pos[1] + n[2] * L->pos[2]);
  float w[3] = {L->pos[0] - p[0], L->pos[1] - p[1], L->pos[2] - p[2]};
  float d2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2], d = sqrtf(d2);
  float cr = pos0((n[0] * w[0] + n[1] * w[1] + n[2] * w[2]) / d);
  float ce = pos0(w[2] / d); /* the lamp faces down */
  return cr * ce / d2;
}

typedef struct shade_ctx {
  const hc_lighting *lt;
  const light_aux *aux;
  const occ_set *occ;
  const hc_rt_scene *sc;
} shade_ctx;

/* What the moving solids do to each light at one point (floorgrid.h):
 * cls, and for MIXED with direct[l] the solids prims[b], b in who[l],
 * that alone can block a sample ray. */
typedef struct vis_hint {
  int cls[HC_MAX_LIGHTS], direct[HC_MAX_LIGHTS];
  uint64_t who[HC_MAX_LIGHTS];
  const hc_prim *prims;
} vis_hint;

static inline void surface_point(const hc_renderer *r, size_t i, float p[3],
                                 float o[3]) {
  const float *d = r->dir + 3 * i, *n = r->nrm + 3 * i;
  float t = r->bgt[i]; /* read once: the stores below may alias it */
  int floor = r->surf[i] == HC_SURF_FLOOR;
  for (int k = 0; k < 3; k++) { /* floor rays start exactly at z = EPS */
    p[k] = r->org[k] + t * d[k];
    o[k] = floor ? (k == 2 ? EPS : p[k]) : p[k] + EPS * n[k];
  }
}

/* h: what the moving solids do (then c->occ holds the static solids
 * only), or NULL: c->occ decides which points trace rays. */
static void bg_shade(const hc_renderer *r, const shade_ctx *c, size_t i,
                     const vis_hint *h, float out[3]) {
  float p[3], o[3], irr[3];
  const float *n = r->nrm + 3 * i;
  surface_point(r, i, p, o);
  float amb = 0.75f + 0.25f * n[2];
  for (int k = 0; k < 3; k++)
    irr[k] = c->lt->ambient[k] * amb;
  for (int l = 0; l < c->lt->n; l++) {
    const hc_light *L = &c->lt->l[l];
    float kl = light_k(L, p, n), vis = 1;
    float e[3] = {L->rgb[0] * kl, L->rgb[1] * kl, L->rgb[2] * kl};
    if (e[0] + e[1] + e[2] <= 0)
      continue;
    int floor = r->surf[i] == HC_SURF_FLOOR, cls = h ? h->cls[l] : 0;
    int stat = occ_candidate(c->occ, l, L, &c->aux[l], o, floor);
    /* the pattern's per-pixel turn, hashed only where rays are cast */
    uint64_t ph = cls == HC_VIS_MIXED || stat
                      ? hc_mix64(0x5bd1e995u ^ (uint64_t)i) + (uint64_t)l
                      : 0;
    if (cls == HC_VIS_BLOCKED)
      vis = 0;
    else if (cls == HC_VIS_MIXED && h->direct[l] && !stat)
      vis = soft_vis(r, L, &c->aux[l], o, NULL, h->prims, h->who[l], ph);
    else if (cls == HC_VIS_MIXED || stat)
      vis = soft_vis(r, L, &c->aux[l], o, c->sc, NULL, 0, ph);
    for (int k = 0; k < 3; k++)
      irr[k] += vis * e[k];
  }
  for (int k = 0; k < 3; k++)
    out[k] = r->alb[3 * i + k] * irr[k];
}

/* Lanes of 4 pixels from i0 (lanes past nl repeat pixel i0): surface
 * point p and normal n as surface_point and bg_shade read them. */
static void run_points(const hc_renderer *r, size_t i0, int nl, v4f p[3],
                       v4f n[3]) {
  v4f d[3], t;
  if (nl >= 4) {
    v4_load3(r->dir + 3 * i0, d);
    v4_load3(r->nrm + 3 * i0, n);
    memcpy(&t, r->bgt + i0, sizeof t);
  } else { /* the row's tail, lane by lane */
    t = (v4f){0, 0, 0, 0};
    for (int k = 0; k < 4; k++) {
      size_t i = i0 + (size_t)(k < nl ? k : 0);
      for (int q = 0; q < 3; q++) {
        d[q][k] = r->dir[3 * i + q];
        n[q][k] = r->nrm[3 * i + q];
      }
      t[k] = r->bgt[i];
    }
  }
  for (int q = 0; q < 3; q++)
    p[q] = r->org[q] + t * d[q];
}

/* light_k per lane. */
static void light_k4(const hc_light *L, const v4f p[3], const v4f n[3],
                     v4f *k) {
  if (L->directional) {
    v4f c = n[0] * L->pos[0] + n[1] * L->pos[1] + n[2] * L->pos[2];
    *k = V4_POS0(c);
    return;
  }
  v4f w[3] = {L->pos[0] - p[0], L->pos[1] - p[1], L->pos[2] - p[2]};
  v4f d2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2], d = d2;
  v4_sqrtf(&d);
  v4f cr = (n[0] * w[0] + n[1] * w[1] + n[2] * w[2]) / d, ce = w[2] / d;
  cr = V4_POS0(cr);
  ce = V4_POS0(ce);
  *k = cr * ce / d2;
}

/* bg_shade of 4 pixels from i0 where nothing can block a light (the
 * cache of a world without static solids), as lanes: the same values.
 * Writes base for the lanes < nl that are not sky. */
static void shade_run4(hc_renderer *r, const hc_lighting *lt, size_t i0,
                       int nl) {
  v4f p[3], n[3], irr[3];
  run_points(r, i0, nl, p, n);
  v4f amb = 0.75f + 0.25f * n[2];
  for (int k = 0; k < 3; k++)
    irr[k] = lt->ambient[k] * amb;
  for (int l = 0; l < lt->n; l++) {
    const hc_light *L = &lt->l[l];
    v4f kl, e[3];
    light_k4(L, p, n, &kl);
    for (int k = 0; k < 3; k++)
      e[k] = L->rgb[k] * kl;
    v4i lit = ~(e[0] + e[1] + e[2] <= 0.0f); /* bg_shade's skip */
    for (int k = 0; k < 3; k++)
      irr[k] = V4_SEL(lit, irr[k] + 1.0f * e[k], irr[k]);
  }
  if (nl >= 4) { /* alb x irr, pixel by pixel; sky keeps its 0 */
    v4f c[3], a[3];
    v4_store3((float *)c, irr);
    memcpy(a, r->alb + 3 * i0, sizeof a);
    for (int q = 0; q < 3; q++)
      c[q] = a[q] * c[q];
    memcpy(r->base + 3 * i0, c, sizeof c);
    for (int k = 0; k < 4; k++)
      if (r->surf[i0 + (size_t)k] == HC_SURF_SKY)
        memset(r->base + 3 * (i0 + (size_t)k), 0, 3 * sizeof(float));
    return;
  }
  for (int k = 0; k < nl; k++) {
    size_t i = i0 + (size_t)k;
    if (r->surf[i] == HC_SURF_SKY)
      continue;
    for (int q = 0; q < 3; q++)
      r->base[3 * i + q] = r->alb[3 * i + q] * irr[q][k];
  }
}

/* Is the ray o + t w, t in (0, tfar), blocked in scene sc? With who
 * (not NULL), only the solids sc->prims[b], b in who, can block it: the
 * analytic tests Embree's callback runs, without the traversal. */
static int ray_blocked(const hc_rt_scene *sc, const uint64_t *who,
                       const float o[3], const float w[3], float tfar) {
  if (!who)
    return hc_rt_occluded1(sc, o, w, 0, tfar);
  for (uint64_t m = *who; m; m &= m - 1)
    if (hc_prim_occludes(&sc->prims[__builtin_ctzll(m)], o, w, 0, tfar))
      return 1;
  return 0;
}

/* An actor point: hard self-shadows (one ray per light), the floor's
 * bounce light on lower sides, and the environment's spill reflected at
 * grazing angles (green edges in the studio). who: per light, the solids
 * that can block the point's ray (NULL: ask Embree). */
static void actor_shade(const hc_lighting *lt, const hc_rt_scene *sc,
                        const uint64_t *who, const hc_prim *pr,
                        const float p[3], const float n[3], const float d[3],
                        float out[3]) {
  float irr[3], o[3], up = n[2];
  for (int k = 0; k < 3; k++) {
    irr[k] = lt->ambient[k] * (0.75f + 0.25f * up) + lt->bounce[k] * pos0(-up);
    o[k] = p[k] + EPS * n[k];
  }
  for (int l = 0; l < lt->n; l++) {
    const hc_light *L = &lt->l[l];
    float kl = light_k(L, p, n), w[3];
    float e[3] = {L->rgb[0] * kl, L->rgb[1] * kl, L->rgb[2] * kl};
    if (e[0] + e[1] + e[2] <= 0)
      continue;
    for (int k = 0; k < 3; k++)
      w[k] = L->directional ? L->pos[k] : L->pos[k] - o[k];
    if (ray_blocked(sc, who ? &who[l] : NULL, o, w,
                    L->directional ? INFINITY : 1 - 1e-4f))
      continue;
    for (int k = 0; k < 3; k++)
      irr[k] += e[k];
  }
  float dn = fabsf(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]);
  float g = 1 - dn, rim = 0.5f * g * g * g;
  for (int k = 0; k < 3; k++)
    out[k] = pr->rgb[k] * irr[k] + lt->spill[k] * rim;
}

/* ---- sensor ----------------------------------------------------------- */

static void make_lut(uint8_t lut[4096]) {
  for (int q = 0; q < 4096; q++) /* display gamma 1/2.2 */
    lut[q] = (uint8_t)lrintf(255.0f * powf((float)q / 4095.0f, 1 / 2.2f));
}

/* Linear value (after vignetting) -> 12-bit count, and the spread of shot
 * plus read noise at that count (0.5 DN per DN of shot noise variance,
 * 2.5 DN read noise). */
static float sensor_dn(const hc_sensor *s, float v) {
  return v * s->exposure * 4095.0f;
}
static float sensor_sigma(const hc_sensor *s, float dn) {
  return s->noise * sqrtf(0.5f * pos0(dn) + 6.25f);
}

/* Sensor noise is drawn per value (pixel i, channel c: counter 3 i + c)
 * from a 32-bit counter-based hash that vectorises (lowbias32, with the
 * frame's key between the counter's spread and the mix); a deviate is
 * the Irwin-Hall sum of its four bytes scaled to unit variance
 * (sd sqrt(4 (256^2 - 1) / 12) = 147.80), bounded at +-3.45: harmless
 * for sensor noise. */
static inline uint32_t noise_hash(uint32_t key, uint32_t n) {
  uint32_t x = (n * 0x9e3779b9u) ^ key;
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  return x ^ (x >> 16);
}

/* Count (before the display LUT) of one value: noisy, rounded, clamped.
 * Clamping before truncation gives the same counts as rounding first. */
static inline int sensor_count(float dn, float sig, uint32_t key, uint32_t n) {
  uint32_t h = noise_hash(key, n);
  int b =
      (int)((h & 255u) + ((h >> 8) & 255u) + ((h >> 16) & 255u) + (h >> 24));
  float v = dn + sig * ((float)(b - 510) * (1.0f / 147.80054f)) + 0.5f;
  v = v > 0.0f ? v : 0.0f;
  v = v < 4095.0f ? v : 4095.0f;
  return (int)v;
}

static void sensor_out(const hc_renderer *r, const float dn[3],
                       const float sig[3], uint32_t key, size_t i,
                       uint8_t *px) {
  for (int k = 0; k < 3; k++)
    px[k] =
        r->lut[sensor_count(dn[k], sig[k], key, (uint32_t)(3 * i + (size_t)k))];
}

/* A full run of 16 pixels from cached counts (dn, sig: 48 values from
 * pixel i): a fixed trip count the compiler vectorises; the same values
 * as sensor_out pixel by pixel. */
static void sensor_run16_any(const uint8_t *lut, const float *dn,
                             const float *sig, uint32_t key, size_t i,
                             uint8_t *px) {
  int q[48];
  uint32_t n0 = (uint32_t)(3 * i);
  for (int k = 0; k < 48; k++)
    q[k] = sensor_count(dn[k], sig[k], key, n0 + (uint32_t)k);
  for (int k = 0; k < 48; k++)
    px[k] = lut[q[k]];
}

#ifdef HC_HAVE_AVX2
/* The same loop for AVX2 cores: 8 values per step and a native 32-bit
 * multiply (SSE2 emulates it); no FMA, so the same bytes. With sig NULL
 * the spread is worked out from dn as sensor_sigma does (noise x
 * sqrt(0.5 pos0(dn) + 6.25), the same operations): the cached runs then
 * read half the bytes. */
__attribute__((target("avx2"))) static void
sensor_run16_avx2(const uint32_t *lut32, const float *dn, const float *sig,
                  float noise, uint32_t key, size_t i, uint8_t *px) {
  _Alignas(32) int q[48];
  uint32_t n0 = (uint32_t)(3 * i);
  /* sensor_count 8 values a step, written out: the Irwin-Hall byte sum
   * as two multiply-adds by 1 instead of shifts and masks */
  const __m256i step = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i ones8 = _mm256_set1_epi8(1), ones16 = _mm256_set1_epi16(1);
  const __m256 scale = _mm256_set1_ps(1.0f / 147.80054f);
  for (int k = 0; k < 48; k += 8) {
    __m256i x =
        _mm256_add_epi32(_mm256_set1_epi32((int)(n0 + (uint32_t)k)), step);
    x = _mm256_mullo_epi32(x, _mm256_set1_epi32((int)0x9e3779b9u));
    x = _mm256_xor_si256(x, _mm256_set1_epi32((int)key));
    x = _mm256_xor_si256(x, _mm256_srli_epi32(x, 16));
    x = _mm256_mullo_epi32(x, _mm256_set1_epi32(0x7feb352d));
    x = _mm256_xor_si256(x, _mm256_srli_epi32(x, 15));
    x = _mm256_mullo_epi32(x, _mm256_set1_epi32((int)0x846ca68bu));
    x = _mm256_xor_si256(x, _mm256_srli_epi32(x, 16));
    __m256i b = _mm256_madd_epi16(_mm256_maddubs_epi16(x, ones8), ones16);
    __m256 t = _mm256_mul_ps(
        _mm256_cvtepi32_ps(_mm256_sub_epi32(b, _mm256_set1_epi32(510))), scale);
    __m256 d = _mm256_loadu_ps(dn + k), sg;
    if (sig)
      sg = _mm256_loadu_ps(sig + k);
    else
      sg = _mm256_mul_ps(
          _mm256_set1_ps(noise),
          _mm256_sqrt_ps(_mm256_add_ps(
              _mm256_mul_ps(_mm256_set1_ps(0.5f),
                            _mm256_max_ps(d, _mm256_setzero_ps())),
              _mm256_set1_ps(6.25f))));
    __m256 v = _mm256_add_ps(d, _mm256_mul_ps(sg, t));
    v = _mm256_add_ps(v, _mm256_set1_ps(0.5f));
    v = _mm256_max_ps(v, _mm256_setzero_ps());
    v = _mm256_min_ps(v, _mm256_set1_ps(4095.0f));
    _mm256_store_si256((void *)(q + k), _mm256_cvttps_epi32(v));
  }
  /* the display LUT by 8-wide gathers; byte 0 of each word, in order */
  const __m256i pick = _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1,
                                        -1, -1, -1, -1, -1, 0, 4, 8, 12, -1, -1,
                                        -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m256i join = _mm256_setr_epi32(0, 4, 0, 0, 0, 0, 0, 0);
  for (int k = 0; k < 48; k += 8) {
    __m256i v = _mm256_i32gather_epi32(
        (const int *)lut32, _mm256_load_si256((const void *)(q + k)), 4);
    v = _mm256_permutevar8x32_epi32(_mm256_shuffle_epi8(v, pick), join);
    _mm_storel_epi64((void *)(px + k), _mm256_castsi256_si128(v));
  }
}
#endif

static void sensor_run16(const hc_renderer *r, const float *dn,
                         const float *sig, uint32_t key, size_t i,
                         uint8_t *px) {
  if (r->scalar) {
    for (int k = 0; k < 16; k++)
      sensor_out(r, dn + 3 * k, sig + 3 * k, key, i + (size_t)k, px + 3 * k);
    return;
  }
#ifdef HC_HAVE_AVX2
  if (r->avx2) {
    sensor_run16_avx2(r->lut32, dn, sig, 0, key, i, px);
    return;
  }
#endif
  sensor_run16_any(r->lut, dn, sig, key, i, px);
}

static uint32_t noise_key32(uint64_t key) {
  return (uint32_t)(key ^ (key >> 32));
}

/* 1 when sensor_run16_counts works the spread out from the counts. */
static int spread_from_counts(const hc_renderer *r) {
#ifdef HC_HAVE_AVX2
  return r->avx2 && !r->scalar;
#else
  (void)r;
  return 0;
#endif
}

/* sensor_run16 of 16 pixels' counts dn whose spreads are their
 * sensor_sigma (the cached ones, and every lane counts16 or
 * sensor_counts fills): with AVX2 the spread comes from the counts (the
 * same operations) instead of from sig, which is then not read. */
static void sensor_run16_counts(const hc_renderer *r, const hc_sensor *s,
                                const float *dn, const float *sig, uint32_t key,
                                size_t i0, uint8_t *px) {
#ifdef HC_HAVE_AVX2
  if (spread_from_counts(r)) {
    sensor_run16_avx2(r->lut32, dn, NULL, s->noise, key, i0, px);
    return;
  }
#endif
  sensor_run16(r, dn, sig, key, i0, px);
}

/* Counts and noise spread of colour c at pixel i (after vignetting). */
static void sensor_counts(const hc_renderer *r, const hc_sensor *s, size_t i,
                          const float c[3], float dn[3], float sig[3]) {
  float g = r->vig[i];
  for (int k = 0; k < 3; k++) {
    dn[k] = sensor_dn(s, c[k] * g);
    sig[k] = sensor_sigma(s, dn[k]);
  }
}

/* sensor_counts of the 16 pixels from i0 (colours col, 48 values), 16
 * values per step: sensor_dn and sensor_sigma in their operation order. */
static inline void sensor_counts16(const hc_renderer *r, const hc_sensor *s,
                                   size_t i0, const float *col, float *dn,
                                   float *sig) {
  float g[48];
  for (int k = 0; k < 16; k++)
    g[3 * k] = g[3 * k + 1] = g[3 * k + 2] = r->vig[i0 + (size_t)k];
  for (int q = 0; q < 48; q += 16) {
    v16f c, v, vd, vs;
    memcpy(&c, col + q, sizeof c);
    memcpy(&v, g + q, sizeof v);
    vd = c * v * s->exposure * 4095.0f;
    vs = 0.5f * V16_POS0(vd) + 6.25f;
    v16_sqrt(&vs);
    vs = s->noise * vs;
    memcpy(dn + q, &vd, sizeof vd);
    memcpy(sig + q, &vs, sizeof vs);
  }
}

/* ---- per-camera cache ------------------------------------------------- */

typedef struct cache_job {
  hc_renderer *r;
  shade_ctx sc;
} cache_job;

static int pixel_ray(const hc_renderer *r, int x, int y, float d[3],
                     float *vig) {
  double dd[3];
  *vig = 1;
  if (r->v.model == HC_CAM_EQUIRECT) {
    hc_equirect_ray(&r->v.eq, x + 0.5, y + 0.5, dd);
  } else {
    if (hc_pinhole_unproject(&r->v.pin, x, y, dd) != HC_OK)
      return 0;
    const double *f = r->v.pin.R + 6; /* optical axis */
    double c = dd[0] * f[0] + dd[1] * f[1] + dd[2] * f[2];
    *vig = (float)(1 - r->v.vignetting * (1 - c * c * c * c));
  }
  for (int k = 0; k < 3; k++)
    d[k] = (float)dd[k];
  return 1;
}

/* The rays of the 16 pixels from column x0 of row y of a pinhole without
 * distortion, 4 lanes at a time, and the vignetting of pixel_ray:
 * hc_pinhole_unproject's arithmetic (with every coefficient 0 its Newton
 * iteration returns its start, the normalised coordinates). */
static void pinhole_rays16(hc_renderer *r, int y, int x0, int nl) {
  const hc_pinhole *c = &r->v.pin;
  const double *R = c->R, *f = c->R + 6, vg = r->v.vignetting;
  const double dy = ((double)y - c->cy) / c->fy;
  size_t i0 = (size_t)y * r->width + (size_t)x0;
  for (int g = 0; g < nl; g += 4) {
    v4d u, v = {dy, dy, dy, dy}, one = {1, 1, 1, 1}, dd[3];
    memcpy(&u, r->colx + x0 + g, sizeof u);
    v4d n = u * u + v * v + one * one;
    v4_sqrt(&n);
    for (int q = 0; q < 3; q++)
      dd[q] = (R[q] * u + R[3 + q] * v + R[6 + q] * one) / n;
    v4d cs = dd[0] * f[0] + dd[1] * f[1] + dd[2] * f[2];
    v4d vig = 1 - vg * (1 - cs * cs * cs * cs);
    v4f df[3], vf = __builtin_convertvector(vig, v4f); /* (float) per lane */
    for (int q = 0; q < 3; q++)
      df[q] = __builtin_convertvector(dd[q], v4f);
    if (nl - g >= 4) {
      v4_store3(r->dir + 3 * (i0 + (size_t)g), df);
      memcpy(r->vig + i0 + g, &vf, sizeof vf);
      continue;
    }
    for (int k = 0; k < 4 && g + k < nl; k++) {
      size_t i = i0 + (size_t)(g + k);
      for (int q = 0; q < 3; q++)
        r->dir[3 * i + q] = df[q][k];
      r->vig[i] = vf[k];
    }
  }
}

static void run_rays(hc_renderer *r, int y, int x0, int nl) {
  size_t i0 = (size_t)y * r->width + (size_t)x0;
  if (r->colx && !r->scalar) {
    pinhole_rays16(r, y, x0, nl);
    return;
  }
  for (int k = 0; k < nl; k++)
    if (!pixel_ray(r, x0 + k, y, r->dir + 3 * (i0 + k), &r->vig[i0 + k]))
      atomic_store(&r->failed, 1);
}

static chunk_info *chunk_at(const hc_renderer *r, int y, int x0) {
  return &r->chunk[(size_t)y * (size_t)((r->width + 15) / 16) + x0 / 16];
}

/* Cone around the run's rays; ball around its shadow-ray origins. Each
 * origin is computed once; min and max inline (the NaN-free values here
 * give what fminf and fmaxf give) and one square root of the largest
 * squared distance (sqrt is monotonic). */
static void chunk_setup(hc_renderer *r, int y, int x0, int nl) {
  chunk_info *ch = chunk_at(r, y, x0);
  size_t i0 = (size_t)y * r->width + x0;
  float a[3] = {0, 0, 0}, c[3] = {0, 0, 0}, len = 0, cmin = 1, e2 = 0;
  float o[16][3];
  int nb = 0, bg[16];
  for (int k = 0; k < nl; k++) {
    const float *d = r->dir + 3 * (i0 + k);
    float p[3];
    for (int q = 0; q < 3; q++)
      a[q] += d[q];
    bg[k] = r->surf[i0 + k] != HC_SURF_SKY;
    if (!bg[k])
      continue;
    surface_point(r, i0 + k, p, o[k]);
    for (int q = 0; q < 3; q++)
      c[q] += o[k][q];
    nb++;
  }
  for (int q = 0; q < 3; q++)
    len += a[q] * a[q];
  len = sqrtf(len);
  for (int q = 0; q < 3; q++) {
    ch->axis[q] = a[q] / len;
    ch->c[q] = nb ? c[q] / (float)nb : 0;
  }
  for (int k = 0; k < nl; k++) {
    const float *d = r->dir + 3 * (i0 + k);
    float dot = d[0] * ch->axis[0] + d[1] * ch->axis[1] + d[2] * ch->axis[2];
    cmin = dot < cmin ? dot : cmin;
    if (!bg[k])
      continue;
    float e = 0;
    for (int q = 0; q < 3; q++)
      e += (o[k][q] - ch->c[q]) * (o[k][q] - ch->c[q]);
    e2 = e > e2 ? e : e2;
  }
  cmin = fminf(1, cmin) * (1 - 1e-5f) - 1e-6f; /* rounding margin */
  ch->cos_a = cmin;
  ch->sin_a = sqrtf(fmaxf(0, 1 - cmin * cmin));
  ch->rad = nb ? sqrtf(e2) * 1.0001f + 1e-5f : -1;
  ch->floor = 1;
  ch->sky = 0;
  for (int k = 0; k < nl; k++) {
    ch->floor &= r->surf[i0 + k] == HC_SURF_FLOOR;
    ch->sky |= r->surf[i0 + k] == HC_SURF_SKY;
  }
}

/* Static solids in front of the run's background hits. */
static void cache_statics(hc_renderer *r, size_t i0, int nl) {
  _Alignas(64) struct RTCRayHit16 rh;
  _Alignas(64) int valid[16] = {0};
  for (int k = 0; k < nl; k++) {
    float t = r->bgt[i0 + k];
    hc_ray16_set(&rh, k, r->org, r->dir + 3 * (i0 + k), 0, isinf(t) ? FAR : t);
    valid[k] = -1;
  }
  hc_rt_intersect16(&r->stat, valid, &rh, 1);
  for (int k = 0; k < nl; k++) {
    size_t i = i0 + (size_t)k;
    if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID)
      continue;
    const hc_prim *p = &r->w.statics[rh.hit.primID[k]];
    float n[3] = {rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]};
    r->bgt[i] = rh.ray.tfar[k];
    r->surf[i] = HC_SURF_OBJECT;
    memcpy(r->nrm + 3 * i, n, sizeof n);
    memcpy(r->alb + 3 * i, p->rgb, sizeof p->rgb);
  }
}

static void cache_row(void *arg, int y) {
  cache_job *j = arg;
  hc_renderer *r = j->r;
  for (int x0 = 0; x0 < r->width; x0 += 16) {
    int nl = r->width - x0 < 16 ? r->width - x0 : 16, ok[16];
    hc_bg_hit hs[16];
    size_t i0 = (size_t)y * r->width + x0;
    run_rays(r, y, x0, nl);
    memset(hs, 0, sizeof hs);
    int lanes = r->w.hit16 && !r->scalar;
    if (lanes) /* the run at once: its textures vectorise */
      r->w.hit16(r->w.ctx, r->org, r->dir + 3 * i0, nl, hs, ok);
    for (int k = 0; k < nl && !lanes; k++)
      ok[k] = r->w.hit(r->w.ctx, r->org, r->dir + 3 * (i0 + k), &hs[k]);
    for (int k = 0; k < nl; k++) {
      size_t i = i0 + k;
      const hc_bg_hit *h = &hs[k];
      r->bgt[i] = ok[k] ? h->t : INFINITY;
      r->surf[i] = (uint8_t)(ok[k] ? h->surf : HC_SURF_SKY);
      memcpy(r->nrm + 3 * i, h->n, sizeof h->n);
      memcpy(r->alb + 3 * i, h->albedo, sizeof h->albedo);
    }
    if (r->w.nstatic > 0)
      cache_statics(r, i0, nl);
    chunk_setup(r, y, x0, nl);
    if (!r->base)
      continue;
    if (j->sc.occ->nb == 0 && !r->scalar) { /* no shadows: 4 lanes a step */
      for (int g = 0; g < nl; g += 4)
        shade_run4(r, j->sc.lt, i0 + (size_t)g, nl - g);
      continue;
    }
    for (int k = 0; k < nl; k++) {
      size_t i = i0 + (size_t)k;
      if (r->surf[i] != HC_SURF_SKY)
        bg_shade(r, &j->sc, i, NULL, r->base + 3 * i);
    }
  }
}

void hc_renderer_free(hc_renderer *r) {
  if (!r)
    return;
  hc_rt_scene_release(&r->stat);
  free(r->dir);
  free(r->bgt);
  free(r->nrm);
  free(r->alb);
  free(r->base);
  free(r->vig);
  free(r->surf);
  free(r->dn);
  free(r->sig);
  free(r->chunk);
  free(r->colx);
  for (int s = 0; s <= HC_MAX_BLUR; s++)
    for (int l = 0; l < HC_MAX_LIGHTS; l++)
      hc_floor_grid_free(&r->grid[s][l]);
  free(r);
}

static hc_status check_lighting(const hc_lighting *l) {
  if (l->n < 0 || l->n > HC_MAX_LIGHTS)
    return hc_fail(HC_E_INVAL, "render: %d lights (0..%d)", l->n,
                   HC_MAX_LIGHTS);
  return HC_OK;
}

static hc_status alloc_cache(hc_renderer *r, int with_base) {
  size_t n = r->n;
  r->dir = malloc(n * 3 * sizeof(float));
  r->nrm = malloc(n * 3 * sizeof(float));
  r->alb = malloc(n * 3 * sizeof(float));
  r->bgt = malloc(n * sizeof(float));
  r->vig = malloc(n * sizeof(float));
  r->surf = malloc(n);
  r->base = with_base ? calloc(n * 3, sizeof(float)) : NULL;
  r->dn = with_base ? malloc(n * 3 * sizeof(float)) : NULL;
  r->sig = with_base ? malloc(n * 3 * sizeof(float)) : NULL;
  r->chunk = malloc((size_t)r->height * (size_t)((r->width + 15) / 16) *
                    sizeof *r->chunk);
  size_t ncol = ((size_t)r->width + 15) / 16 * 16;
  const hc_pinhole *pin = &r->v.pin;
  int nodist = r->v.model == HC_CAM_PINHOLE && pin->k1 == 0 && pin->k2 == 0 &&
               pin->p1 == 0 && pin->p2 == 0;
  r->colx = nodist ? calloc(ncol, sizeof(double)) : NULL;
  for (int x = 0; x < r->width && r->colx; x++)
    r->colx[x] = ((double)x - r->v.pin.cx) / r->v.pin.fx;
  if (!r->dir || !r->nrm || !r->alb || !r->bgt || !r->vig || !r->surf ||
      !r->chunk || (with_base && (!r->base || !r->dn || !r->sig)) ||
      (nodist && !r->colx))
    return hc_fail(HC_E_NOMEM, "render: no memory for a %dx%d camera cache",
                   r->width, r->height);
  return HC_OK;
}

static hc_status view_setup(hc_renderer *r, const hc_synth_view *v) {
  double c[3];
  if (v->model == HC_CAM_EQUIRECT) {
    r->width = v->eq.width;
    r->height = v->eq.height;
    hc_pose_center(v->eq.R, v->eq.t, c);
  } else {
    r->width = v->pin.width;
    r->height = v->pin.height;
    hc_pose_center(v->pin.R, v->pin.t, c);
  }
  if (r->width < 1 || r->height < 1 || r->width > HC_IMAGE_MAX_SIDE ||
      r->height > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_INVAL, "render: image size %dx%d out of range",
                   r->width, r->height);
  for (int k = 0; k < 3; k++)
    r->org[k] = (float)c[k];
  r->n = (size_t)r->width * (size_t)r->height;
  return HC_OK;
}

static hc_status distortion_failure(const hc_pinhole *p) {
  return hc_fail(HC_E_INVAL,
                 "the lens distortion (%g, %g, %g, %g) cannot be inverted "
                 "over the whole %dx%d image; use smaller coefficients or a "
                 "smaller --fov",
                 p->k1, p->k2, p->p1, p->p2, p->width, p->height);
}

/* The per-camera cache under the plate's lighting (again after a change
 * of code path); the sensor counts follow on the next frame. */
static hc_status build_cache(hc_renderer *r) {
  light_aux aux[HC_MAX_LIGHTS];
  occ_set occ = {0};
  light_aux_init(&r->base_light, aux);
  for (int i = 0; i < r->w.nstatic; i++) {
    hc_prim_bounds(&r->w.statics[i], r->sbox[i].lo, r->sbox[i].hi);
    occ.box[occ.nb++] = r->sbox[i];
  }
  occ_finish(&occ, &r->base_light, aux);
  cache_job j = {r, {&r->base_light, aux, &occ, &r->stat}};
  atomic_store(&r->failed, 0);
  hc_parallel_rows(r->threads, r->height, cache_row, &j);
  r->dn_for.exposure = 0; /* the cached counts are stale */
  if (atomic_load(&r->failed))
    return distortion_failure(&r->v.pin);
  return HC_OK;
}

hc_status hc_synth_view_check(const hc_synth_view *v) {
  const hc_pinhole *p = &v->pin;
  if (v->model != HC_CAM_PINHOLE ||
      (p->k1 == 0 && p->k2 == 0 && p->p1 == 0 && p->p2 == 0))
    return HC_OK; /* rays in closed form: they cannot fail */
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++) {
      double d[3]; /* the pixels and the call of pixel_ray */
      if (hc_pinhole_unproject(p, x, y, d) != HC_OK)
        return distortion_failure(p);
    }
  return HC_OK;
}

hc_status hc_renderer_new(hc_renderer **out, hc_rt *rt, const hc_world *w,
                          const hc_synth_view *v, const hc_lighting *light,
                          int threads) {
  *out = NULL;
  if (!w->hit || w->nstatic < 0 || w->nstatic > HC_MAX_STATIC)
    return hc_fail(HC_E_INVAL, "render: bad world (%d static solids)",
                   w->nstatic);
  HC_TRY(check_lighting(light));
  hc_renderer *r = calloc(1, sizeof *r);
  if (!r)
    return hc_fail(HC_E_NOMEM, "render: no memory");
  r->rt = rt;
  r->w = *w;
  r->v = *v;
  r->threads = threads < 1 ? 1 : threads;
  r->base_light = *light;
  disk_pattern(r->disk);
  for (int q = 0; q < HC_SHADOW_SAMPLES; q++)
    for (int c = 0; c < 2; c++)
      r->dord[c][q] = r->disk[sample_order[q]][c];
  for (int k = 0; k < HC_SHADOW_SAMPLES; k++)
    r->disk_r = fmax(r->disk_r, hypot(r->disk[k][0], r->disk[k][1]));
  make_lut(r->lut);
#ifdef HC_HAVE_AVX2
  r->avx2 = __builtin_cpu_supports("avx2");
  for (int q = 0; q < 4096; q++)
    r->lut32[q] = r->lut[q];
#endif
  hc_status s = view_setup(r, v);
  if (s == HC_OK)
    s = alloc_cache(r, w->static_light);
  if (s == HC_OK)
    s = hc_rt_scene_build(rt, &r->stat, w->statics, w->nstatic);
  if (s == HC_OK)
    s = build_cache(r);
  if (s != HC_OK) {
    hc_renderer_free(r);
    return s;
  }
  *out = r;
  return HC_OK;
}

hc_status hc_renderer_force_scalar(hc_renderer *r, int on) {
  r->scalar = on != 0;
  return build_cache(r); /* the cache's runs take the chosen code too */
}

/* ---- frames ----------------------------------------------------------- */

/* A moving solid's box as the camera sees it: the direction and distance
 * of its sphere's centre and the sine and cosine of the sphere's angular
 * radius, per frame (the runs' tests need only the cone). */
typedef struct box_view {
  float w[3], dist, sb, cb;
  int inside; /* the camera lies in the sphere */
} box_view;

typedef struct frame_job {
  hc_renderer *r;
  const hc_frame *f;
  const hc_sensor *sen;
  uint32_t key;
  int ns;       /* traced scenes: samples, plus the instant when separate */
  int gt_scene; /* index of the scene that gives the labels */
  hc_rt_scene dyn[HC_MAX_BLUR + 1], all[HC_MAX_BLUR];
  hc_prim *all_prims[HC_MAX_BLUR];
  occ_set occ_dyn[HC_MAX_BLUR + 1];
  occ_set occ_stat; /* the static solids alone, under this frame's light */
  box_view bview[HC_MAX_BLUR + 1][MAX_OCC]; /* occ_dyn's boxes */
  light_aux aux[HC_MAX_LIGHTS];
  hc_aabb reach; /* every moving solid at every sample */
  /* boxes of all[s]'s solids when they fit a mask (pbox_n[s] > 0) */
  hc_aabb pbox[HC_MAX_BLUR][64];
  int pbox_n[HC_MAX_BLUR];
  hc_image *rgb, *gt;
} frame_job;

typedef struct lane_hit {
  int prim; /* -1: background */
  float t, n[3];
} lane_hit;

static void trace_primary(const frame_job *j, int sc, size_t i0, int nl,
                          const int cand[16], lane_hit hit[16]) {
  const hc_renderer *r = j->r;
  _Alignas(64) struct RTCRayHit16 rh;
  _Alignas(64) int valid[16] = {0};
  for (int k = 0; k < nl; k++) {
    hit[k].prim = -1;
    if (!cand[k])
      continue;
    float tb = r->bgt[i0 + k];
    hc_ray16_set(&rh, k, r->org, r->dir + 3 * (i0 + k), 0,
                 isinf(tb) ? FAR : tb);
    valid[k] = -1;
  }
  hc_rt_intersect16(&j->dyn[sc], valid, &rh, 1);
  for (int k = 0; k < nl; k++) {
    if (!cand[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID)
      continue;
    hit[k].prim = (int)rh.hit.primID[k];
    hit[k].t = rh.ray.tfar[k];
    hit[k].n[0] = rh.hit.Ng_x[k];
    hit[k].n[1] = rh.hit.Ng_y[k];
    hit[k].n[2] = rh.hit.Ng_z[k];
  }
}

/* The moving solids of traced scene s. */
static const hc_prim *scene_prims(const frame_job *j, int s) {
  return s < j->f->nsamples ? j->f->prims[s] : j->f->gt;
}

/* What the moving solids of scene s do to light l at shadow-ray origin o:
 * the floor grid's class where there is one, else the box tests. */
static int dyn_class(const frame_job *j, int s, int l, const float o[3],
                     int floor, uint64_t *who) {
  *who = 0;
  if (floor) {
    int c = hc_floor_grid_class(&j->r->grid[s][l], o[0], o[1], who);
    if (c >= 0)
      return c;
  }
  const hc_light *L = &j->f->light.l[l];
  return occ_candidate(&j->occ_dyn[s], l, L, &j->aux[l], o, floor)
             ? HC_VIS_MIXED
             : HC_VIS_CLEAR;
}

/* Background colour under sample s: the cached colour unless a moving
 * solid may shadow the point (or the lighting changes every frame). */
/* Sample s's hint goes to *keep when not NULL (the labels reuse it).
 * Returns 1 when out is the cached colour. */
static int bg_colour(const frame_job *j, int s, size_t i, float out[3],
                     vis_hint *keep) {
  const hc_renderer *r = j->r;
  const hc_lighting *lt = &j->f->light;
  if (r->surf[i] == HC_SURF_SKY) {
    out[0] = out[1] = out[2] = 0;
    if (r->w.sky)
      r->w.sky(r->w.ctx, lt, r->dir + 3 * i, out);
    return 0;
  }
  float p[3], o[3];
  int floor = r->surf[i] == HC_SURF_FLOOR, any = 0;
  vis_hint tmp = {0}, *h = keep ? keep : &tmp;
  h->prims = scene_prims(j, s);
  surface_point(r, i, p, o);
  for (int l = 0; l < lt->n; l++) {
    h->cls[l] = dyn_class(j, s, l, o, floor, &h->who[l]);
    h->direct[l] = floor && j->r->grid[s][l].nx > 0;
    any |= h->cls[l] != HC_VIS_CLEAR;
  }
  if (r->base && !any) {
    memcpy(out, r->base + 3 * i, 3 * sizeof(float));
    return 1;
  }
  shade_ctx c = {lt, j->aux, &j->occ_stat, &j->all[s]};
  bg_shade(r, &c, i, h, out);
  return 0;
}

/* Label of a background pixel: a floor pixel whose ray to a light's
 * centre is blocked by an actor at the frame's instant (the masks mark
 * cast shadows on the floor only; walls and objects stay 0). h: the
 * classes for the label's scene when already known. */
static int bg_label(const frame_job *j, size_t i, const vis_hint *h) {
  const hc_renderer *r = j->r;
  const hc_lighting *lt = &j->f->light;
  if (r->surf[i] != HC_SURF_FLOOR)
    return HC_BG;
  float p[3], o[3], w[3];
  surface_point(r, i, p, o);
  for (int l = 0; l < lt->n; l++) {
    const hc_light *L = &lt->l[l];
    uint64_t who = h ? h->who[l] : 0;
    int c = h ? h->cls[l] : dyn_class(j, j->gt_scene, l, o, 1, &who);
    if (c == HC_VIS_BLOCKED)
      return HC_SHADOW; /* the centre ray is one of the beam's */
    if (c == HC_VIS_CLEAR)
      continue;
    float tfar = L->directional ? INFINITY : 1 - 1e-4f;
    for (int k = 0; k < 3; k++)
      w[k] = L->directional ? L->pos[k] : L->pos[k] - o[k];
    if (j->r->grid[j->gt_scene][l].nx > 0) {
      /* only the solids in who can block it: test them directly */
      for (; who; who &= who - 1)
        if (hc_prim_occludes(&scene_prims(j, j->gt_scene)[__builtin_ctzll(who)],
                             o, w, 0, tfar))
          return HC_SHADOW;
    } else if (hc_rt_occluded1(&j->dyn[j->gt_scene], o, w, 0, tfar)) {
      return HC_SHADOW;
    }
  }
  return HC_BG;
}

static void box_view_init(box_view *v, const float org[3], const hc_aabb *b) {
  float d2 = 0, r2 = 0;
  for (int q = 0; q < 3; q++) {
    v->w[q] = 0.5f * (b->lo[q] + b->hi[q]) - org[q];
    float h = 0.5f * (b->hi[q] - b->lo[q]);
    d2 += v->w[q] * v->w[q];
    r2 += h * h;
  }
  v->inside = d2 <= r2;
  v->dist = v->sb = v->cb = 0;
  if (v->inside)
    return;
  v->dist = sqrtf(d2);
  v->sb = sqrtf(r2) / v->dist;
  v->cb = sqrtf(1 - v->sb * v->sb);
}

/* Can any ray of the run reach the box? Cone against the box's sphere. */
static int chunk_sees(const chunk_info *ch, const box_view *v) {
  if (v->inside || ch->cos_a <= 0)
    return 1;
  float cphi =
      (v->w[0] * ch->axis[0] + v->w[1] * ch->axis[1] + v->w[2] * ch->axis[2]) /
      v->dist;
  return cphi >= ch->cos_a * v->cb - ch->sin_a * v->sb - 1e-5f;
}

/* Can a shadow ray from any origin of the run towards any point of light
 * L meet box b? Every such ray stays within max(rad, disk radius) of the
 * centre segment from the ball's centre (rad + distance x tan(cone) for
 * the sun), so one segment test against the grown box decides. */
static int chunk_blockable(const chunk_info *ch, const hc_light *L,
                           const light_aux *a, const hc_aabb *b) {
  if (ch->rad < 0)
    return 0;
  hc_aabb g = *b;
  float d[3], tmax = 1, e;
  if (L->directional) {
    float c2 = 0, h2 = 0;
    for (int q = 0; q < 3; q++) {
      float c = 0.5f * (b->lo[q] + b->hi[q]) - ch->c[q],
            h = b->hi[q] - b->lo[q];
      c2 += c * c;
      h2 += h * h;
      d[q] = L->pos[q];
    }
    float smax = ch->rad + sqrtf(c2) + 0.5f * sqrtf(h2);
    e = ch->rad + smax * a->tanr * 1.01f + 1e-4f;
    tmax = smax + 2 * e;
  } else {
    e = fmaxf(ch->rad, L->radius) + 1e-4f;
    for (int q = 0; q < 3; q++)
      d[q] = L->pos[q] - ch->c[q];
  }
  for (int q = 0; q < 3; q++) {
    g.lo[q] -= e;
    g.hi[q] += e;
  }
  return hc_aabb_hit(&g, ch->c, d, 0, tmax);
}

/* A run on the floor: every origin lies in the ball's square, so the
 * grids' cells there decide (1: some light may be shadowed). -1 when a
 * light has no grid. */
static int chunk_grid(const chunk_info *ch, const hc_floor_grid *g, int n) {
  if (!ch->floor)
    return -1;
  for (int l = 0; l < n; l++) {
    if (g[l].nx <= 0)
      return -1;
    if (!hc_floor_grid_clear(&g[l], ch->c[0] - ch->rad, ch->c[1] - ch->rad,
                             ch->c[0] + ch->rad, ch->c[1] + ch->rad))
      return 1;
  }
  return 0;
}

static int chunk_shadowed(const frame_job *j, const chunk_info *ch, int s) {
  const occ_set *o = &j->occ_dyn[s];
  const hc_lighting *lt = &j->f->light;
  const light_aux *a = j->aux;
  int g = chunk_grid(ch, j->r->grid[s], lt->n);
  if (g >= 0)
    return g;
  for (int l = 0; l < lt->n; l++)
    for (int b = 0; b < o->nb; b++)
      if (chunk_blockable(ch, &lt->l[l], &a[l], &o->box[b]))
        return 1;
  return 0;
}

/* hc_aabb_hit(reach, org, ray, 0, bgt) for the 4 pixels from i0, in
 * lanes: the same slab tests; an interval once empty stays empty, so
 * one test at the end answers as the scalar early exit. */
static void reach_hit4(const frame_job *j, size_t i0, int *cand) {
  const hc_renderer *r = j->r;
  v4f d[3], tmin = {0, 0, 0, 0}, tmax;
  v4_load3(r->dir + 3 * i0, d);
  memcpy(&tmax, r->bgt + i0, sizeof tmax);
  for (int i = 0; i < 3; i++) {
    v4f inv = 1.0f / d[i];
    float lo = j->reach.lo[i] - r->org[i], hi = j->reach.hi[i] - r->org[i];
    v4f t0 = lo * inv, t1 = hi * inv;
    v4i sw = t0 > t1;
    v4f a = V4_SEL(sw, t1, t0), b = V4_SEL(sw, t0, t1);
    tmin = V4_SEL(a > tmin, a, tmin);
    tmax = V4_SEL(b < tmax, b, tmax);
  }
  v4i hit = ~(tmin > tmax);
  for (int k = 0; k < 4; k++)
    cand[k] = hit[k] != 0;
}

/* Primary rays of one run: which may reach a moving solid, then the
 * packets. Returns 0 when none can; hit is then left as it was (most
 * such runs never read it: no_hits fills it for those that do). */
static int run_primary(const frame_job *j, const chunk_info *ch, size_t i0,
                       int nl, lane_hit hit[][16]) {
  const hc_renderer *r = j->r;
  int cand[16] = {0}, any = 0, near = 0;
  for (int sc = 0; sc < j->ns && !near; sc++)
    for (int b = 0; b < j->occ_dyn[sc].nb && !near; b++)
      near = chunk_sees(ch, &j->bview[sc][b]);
  if (!near)
    return 0;
  int k4 = !r->scalar ? nl / 4 * 4 : 0; /* 4 lanes, then the tail */
  for (int k = 0; k < k4; k += 4)
    reach_hit4(j, i0 + (size_t)k, cand + k);
  for (int k = k4; k < nl; k++)
    cand[k] = hc_aabb_hit(&j->reach, r->org, r->dir + 3 * (i0 + k), 0,
                          r->bgt[i0 + k]);
  for (int k = 0; k < nl; k++)
    any |= cand[k];
  for (int sc = 0; sc < j->ns && any; sc++)
    trace_primary(j, sc, i0, nl, cand, hit[sc]);
  return any;
}

/* The hits of a run no primary ray of which can meet a moving solid. */
static void no_hits(const frame_job *j, int nl, lane_hit hit[][16]) {
  for (int sc = 0; sc < j->ns; sc++)
    for (int k = 0; k < nl; k++)
      hit[sc][k].prim = -1;
}

/* Per light, the solids of scene s that can block the light ray of an
 * actor point of the run (bits of all[s]'s solids). Every such ray stays
 * within rad of the centre ray from c, the centre of the points' ball,
 * so a segment test against each solid's box grown by rad decides (the
 * margin is far above float rounding). */
static void actor_occ(const frame_job *j, const lane_hit *hs, size_t i0, int nl,
                      int s, uint64_t who[HC_MAX_LIGHTS]) {
  const hc_renderer *r = j->r;
  const hc_lighting *lt = &j->f->light;
  float o[16][3], c[3] = {0, 0, 0}, rad = 0;
  int n = 0;
  for (int k = 0; k < nl; k++) {
    const float *d = r->dir + 3 * (i0 + (size_t)k);
    if (hs[k].prim < 0)
      continue;
    for (int q = 0; q < 3; q++) { /* actor_shade's origin */
      o[n][q] = r->org[q] + hs[k].t * d[q] + EPS * hs[k].n[q];
      c[q] += o[n][q];
    }
    n++;
  }
  for (int q = 0; q < 3 && n; q++)
    c[q] /= (float)n;
  for (int k = 0; k < n; k++) {
    float e2 = 0;
    for (int q = 0; q < 3; q++)
      e2 += (o[k][q] - c[q]) * (o[k][q] - c[q]);
    rad = fmaxf(rad, sqrtf(e2));
  }
  float e = rad * 1.0001f + 1e-4f;
  for (int l = 0; l < lt->n; l++) {
    const hc_light *L = &lt->l[l];
    float d[3];
    who[l] = 0;
    for (int q = 0; q < 3; q++)
      d[q] = L->directional ? L->pos[q] : L->pos[q] - c[q];
    for (int b = 0; b < j->pbox_n[s] && n; b++) {
      hc_aabb g = j->pbox[s][b];
      for (int q = 0; q < 3; q++) {
        g.lo[q] -= e;
        g.hi[q] += e;
      }
      if (hc_aabb_hit(&g, c, d, 0, L->directional ? INFINITY : 1))
        who[l] |= 1ull << b;
    }
  }
}

/* The lane's colour, the average of its samples; returns 1 when it is
 * the cached colour itself (one sample, cached: 0 + c, / 1 keep c). */
static int lane_colour(const frame_job *j, const lane_hit hit[][16],
                       const uint64_t (*aw)[HC_MAX_LIGHTS], int k, size_t i,
                       float acc[3], vis_hint *h0, int *have) {
  const hc_renderer *r = j->r;
  const float *d = r->dir + 3 * i;
  const int S = j->f->nsamples;
  float c[3];
  int cached = S == 1;
  acc[0] = acc[1] = acc[2] = 0;
  for (int s = 0; s < S; s++) {
    const lane_hit *h = &hit[s][k];
    if (h->prim < 0) {
      cached &= bg_colour(j, s, i, c, s == 0 ? h0 : NULL);
      *have |= s == 0;
    } else {
      float p[3] = {r->org[0] + h->t * d[0], r->org[1] + h->t * d[1],
                    r->org[2] + h->t * d[2]};
      actor_shade(&j->f->light, &j->all[s], j->pbox_n[s] > 0 ? aw[s] : NULL,
                  &j->f->prims[s][h->prim], p, h->n, d, c);
      cached = 0;
    }
    for (int q = 0; q < 3; q++)
      acc[q] += c[q];
  }
  for (int q = 0; q < 3 && S > 1; q++) /* x / 1 is x */
    acc[q] /= (float)S;
  return cached;
}

/* Labels of a run no primary ray of which can meet an actor: only the
 * shadow test is left, and only where a moving solid can shadow it. */
static void quick_labels(const frame_job *j, size_t i0, uint8_t *g, int label) {
  if (!label) {
    memset(g, HC_BG, 16);
    return;
  }
  for (int k = 0; k < 16; k++)
    g[k] = (uint8_t)bg_label(j, i0 + (size_t)k, NULL);
}

/* sensor_counts16 of the lanes in lit of a full run from pixel i0 (sig
 * NULL: the counts alone). */
static void counts16(const hc_renderer *r, const hc_sensor *s, size_t i0,
                     const float col[48], unsigned lit, float dn[48],
                     float *sig) {
  float d[48], e[48];
  sensor_counts16(r, s, i0, col, d, e);
  for (; lit; lit &= lit - 1) {
    int k = __builtin_ctz(lit);
    memcpy(dn + 3 * k, d + 3 * k, 3 * sizeof(float));
    if (sig)
      memcpy(sig + 3 * k, e + 3 * k, 3 * sizeof(float));
  }
}

/* A run some actor may touch, lane by lane: each lane's counts and noise
 * spread (the cached ones where untouched), its label; then the noise of
 * a full run 16 pixels at a time, the same values as pixel by pixel. */
static void run_lanes(const frame_job *j, const lane_hit hit[][16], int any,
                      int shade, int label, size_t i0, int nl, int x0, int y) {
  const hc_renderer *r = j->r;
  const int S = j->f->nsamples;
  uint64_t aw[HC_MAX_BLUR][HC_MAX_LIGHTS];
  float dn[48], sig[48], col[48] = {0};
  unsigned lit = 0; /* lanes whose colour col holds, to count */
  for (int s = 0; s < S && any; s++)
    actor_occ(j, hit[s], i0, nl, s, aw[s]);
  /* the cached counts for every lane, in whole blocks (lane by lane, the
   * 12-byte copies held up the noise's wider reads); the lanes with a
   * colour of their own replace theirs. No cache: every lane has one.
   * The spreads only where the noise reads them. */
  int own_sig = nl < 16 || !spread_from_counts(r);
  if (r->base)
    memcpy(dn, r->dn + 3 * i0, 3 * (size_t)nl * sizeof(float));
  if (r->base && own_sig)
    memcpy(sig, r->sig + 3 * i0, 3 * (size_t)nl * sizeof(float));
  for (int k = 0; k < nl; k++) {
    size_t i = i0 + (size_t)k;
    int bg = 1, have = 0;
    vis_hint h0;
    float acc[3];
    for (int s = 0; s < S && any; s++)
      bg &= hit[s][k].prim < 0;
    /* untouched by the actors, or the cached colour itself (the same
     * values): the cached counts */
    int cached = bg && !shade && r->surf[i] != HC_SURF_SKY;
    if (!cached && !lane_colour(j, hit, aw, k, i, acc, &h0, &have)) {
      if (nl == 16 && !r->scalar) { /* counted below, 16 a step */
        memcpy(col + 3 * k, acc, sizeof acc);
        lit |= 1u << k;
      } else {
        sensor_counts(r, j->sen, i, acc, dn + 3 * k, sig + 3 * k);
      }
    }
    if (j->gt)
      *hc_image_px(j->gt, x0 + k, y) =
          (uint8_t)(hit[j->gt_scene][k].prim >= 0
                        ? HC_FG
                        : (label
                               ? bg_label(j, i,
                                          have && j->gt_scene == 0 ? &h0 : NULL)
                               : HC_BG));
  }
  if (lit)
    counts16(r, j->sen, i0, col, lit, dn, own_sig ? sig : NULL);
  uint8_t *px = hc_image_px(j->rgb, x0, y);
  if (nl == 16)
    sensor_run16_counts(r, j->sen, dn, sig, j->key, i0, px);
  for (int k = 0; k < nl && nl < 16; k++)
    sensor_out(r, dn + 3 * k, sig + 3 * k, j->key, i0 + (size_t)k, px + 3 * k);
}

static void frame_row(void *arg, int y) {
  frame_job *j = arg;
  const hc_renderer *r = j->r;
  const int S = j->f->nsamples;
  for (int x0 = 0; x0 < r->width; x0 += 16) {
    int nl = r->width - x0 < 16 ? r->width - x0 : 16, shade = !r->base;
    size_t i0 = (size_t)y * r->width + x0;
    const chunk_info *ch = chunk_at(r, y, x0);
    lane_hit hit[HC_MAX_BLUR + 1][16];
    int any = run_primary(j, ch, i0, nl, hit);
    for (int s = 0; s < S && !shade; s++)
      shade = chunk_shadowed(j, ch, s);
    /* one sample that is also the labels' scene: its answer is known */
    int same = S == 1 && j->gt_scene == 0 && r->base;
    int label = j->gt && (same ? shade : chunk_shadowed(j, ch, j->gt_scene));
    int quick = !any && !shade && nl == 16 && !ch->sky;
    if (quick) { /* the whole run untouched: its counts, 16 at a time */
      sensor_run16_counts(r, j->sen, r->dn + 3 * i0, r->sig + 3 * i0, j->key,
                          i0, hc_image_px(j->rgb, x0, y));
      if (j->gt)
        quick_labels(j, i0, hc_image_px(j->gt, x0, y), label);
      continue;
    }
    if (!any)
      no_hits(j, nl, hit);
    run_lanes(j, hit, any, shade, label, i0, nl, x0, y);
  }
}

/* Counts and noise spread of the cached colour, for this sensor. */
typedef struct dn_job {
  hc_renderer *r;
  const hc_sensor *s;
} dn_job;

static void dn_row(void *arg, int y) {
  dn_job *j = arg;
  hc_renderer *r = j->r;
  size_t i = (size_t)y * r->width, end = i + (size_t)r->width;
  for (; i + 16 <= end && !r->scalar; i += 16)
    sensor_counts16(r, j->s, i, r->base + 3 * i, r->dn + 3 * i, r->sig + 3 * i);
  for (; i < end; i++)
    sensor_counts(r, j->s, i, r->base + 3 * i, r->dn + 3 * i, r->sig + 3 * i);
}

static void ensure_dn(hc_renderer *r, const hc_sensor *s) {
  if (!r->base || (r->dn_for.exposure == s->exposure &&
                   r->dn_for.noise == s->noise && r->dn_for.exposure > 0))
    return;
  dn_job j = {r, s};
  hc_parallel_rows(r->threads, r->height, dn_row, &j);
  r->dn_for = *s;
}

static void job_release(frame_job *j) {
  for (int s = 0; s < j->ns; s++)
    hc_rt_scene_release(&j->dyn[s]);
  for (int s = 0; s < HC_MAX_BLUR; s++) {
    if (j->all_prims[s])
      hc_rt_scene_release(&j->all[s]);
    free(j->all_prims[s]);
  }
}

/* Boxes of the solids that can shadow sample s's actor points. */
static hc_status job_boxes(frame_job *j, int s) {
  const hc_rt_scene *sc = &j->all[s];
  j->pbox_n[s] = sc->n <= 64 ? sc->n : 0;
  for (int b = 0; b < j->pbox_n[s]; b++)
    hc_prim_bounds(&sc->prims[b], j->pbox[s][b].lo, j->pbox[s][b].hi);
  return HC_OK;
}

/* Scenes and occluder sets of one sample: the moving solids alone (labels,
 * quick tests) and with the static ones (shadows for shading). */
static hc_status job_sample(frame_job *j, int s, const hc_prim *p) {
  const hc_renderer *r = j->r;
  int n = j->f->nprims;
  HC_TRY(hc_rt_scene_build(r->rt, &j->dyn[s], p, n));
  occ_add_prims(&j->occ_dyn[s], p, n);
  occ_finish(&j->occ_dyn[s], &j->f->light, j->aux);
  for (int b = 0; b < j->occ_dyn[s].nb; b++)
    box_view_init(&j->bview[s][b], r->org, &j->occ_dyn[s].box[b]);
  for (int b = 0; b < j->occ_dyn[s].nb; b++)
    hc_aabb_grow(&j->reach, j->occ_dyn[s].box[b].lo, j->occ_dyn[s].box[b].hi);
  if (s >= j->f->nsamples)
    return HC_OK;
  if (r->w.nstatic == 0) {
    j->all[s] = j->dyn[s];
    return job_boxes(j, s);
  }
  j->all_prims[s] = malloc((size_t)(n + r->w.nstatic) * sizeof(hc_prim));
  if (!j->all_prims[s])
    return hc_fail(HC_E_NOMEM, "render: no memory for a scene");
  if (n > 0)
    memcpy(j->all_prims[s], p, (size_t)n * sizeof(hc_prim));
  memcpy(j->all_prims[s] + n, r->w.statics,
         (size_t)r->w.nstatic * sizeof(hc_prim));
  HC_TRY(
      hc_rt_scene_build(r->rt, &j->all[s], j->all_prims[s], n + r->w.nstatic));
  return job_boxes(j, s);
}

/* The floor grid of sample s (solids p) and light l. */
static hc_status grid_build(frame_job *j, int s, int l, const hc_prim *p) {
  const hc_light *L = &j->f->light.l[l];
  /* only the sample rays matter: they stay within disk_r of the centre
   * (the per-pixel turn keeps the radius) */
  double k = j->r->disk_r * (L->directional ? j->aux[l].tanr : L->radius);
  hc_beam_light b = {
      L->directional, {L->pos[0], L->pos[1], L->pos[2]}, k * 1.001 + 1e-9};
  return hc_floor_grid_build(&j->r->grid[s][l], &b, p, j->f->nprims, EPS);
}

typedef struct grid_job {
  frame_job *j;
  const hc_prim *p[HC_MAX_BLUR + 1];
  hc_error_note note[(HC_MAX_BLUR + 1) * HC_MAX_LIGHTS];
} grid_job;

static void grid_task(void *arg, int t) {
  grid_job *g = arg;
  int nl = g->j->f->light.n;
  hc_note_keep(&g->note[t], grid_build(g->j, t / nl, t % nl, g->p[t / nl]));
}

/* Every sample's and light's grid, spread over the threads (the other
 * core would wait otherwise); a failure is raised here with its own
 * message. */
static hc_status job_grids(frame_job *j) {
  grid_job g = {.j = j};
  int nl = j->f->light.n, n = j->ns * nl;
  for (int s = 0; s < j->ns; s++)
    g.p[s] = s < j->f->nsamples ? j->f->prims[s] : j->f->gt;
  hc_parallel_rows(n > 1 ? j->r->threads : 1, n, grid_task, &g);
  for (int t = 0; t < n; t++)
    HC_TRY(hc_note_raise(&g.note[t]));
  return HC_OK;
}

static hc_status check_frame(const hc_frame *f) {
  if (f->nsamples < 1 || f->nsamples > HC_MAX_BLUR)
    return hc_fail(HC_E_INVAL, "render: %d motion samples (1..%d)", f->nsamples,
                   HC_MAX_BLUR);
  if (f->nprims < 0)
    return hc_fail(HC_E_INVAL, "render: negative primitive count");
  for (int s = 0; s < f->nsamples && f->nprims > 0; s++)
    if (!f->prims[s])
      return hc_fail(HC_E_INVAL, "render: motion sample %d has no solids", s);
  return check_lighting(&f->light);
}

hc_status hc_render(hc_renderer *r, const hc_frame *f, const hc_sensor *sen,
                    uint64_t key, hc_image *rgb, hc_image *gt) {
  HC_TRY(check_frame(f));
  frame_job *j = calloc(1, sizeof *j);
  if (!j)
    return hc_fail(HC_E_NOMEM, "render: no memory");
  j->r = r;
  j->f = f;
  j->sen = sen;
  j->key = noise_key32(hc_mix64(key));
  j->rgb = rgb;
  j->gt = gt;
  light_aux_init(&f->light, j->aux);
  for (int i = 0; i < r->w.nstatic; i++)
    j->occ_stat.box[j->occ_stat.nb++] = r->sbox[i];
  occ_finish(&j->occ_stat, &f->light, j->aux);
  hc_aabb_empty(&j->reach);
  int sep = f->nprims > 0 && f->gt && (f->nsamples > 1 || f->gt != f->prims[0]);
  j->ns = f->nsamples + sep;
  j->gt_scene = sep ? f->nsamples : 0;
  hc_status s = HC_OK;
  for (int k = 0; k < j->ns && s == HC_OK; k++)
    s = job_sample(j, k, k < f->nsamples ? f->prims[k] : f->gt);
  if (s == HC_OK)
    s = job_grids(j);
  if (s == HC_OK)
    s = hc_image_new(rgb, r->width, r->height, 3);
  if (s == HC_OK && gt)
    s = hc_image_new(gt, r->width, r->height, 1);
  if (s == HC_OK) {
    ensure_dn(r, sen);
    hc_parallel_rows(r->threads, r->height, frame_row, j);
  }
  job_release(j);
  free(j);
  if (s != HC_OK) {
    hc_image_release(rgb);
    if (gt)
      hc_image_release(gt);
  }
  return s;
}

/* Solid primitives of the synthetic scenes: capsules, ellipsoids and
 * oriented boxes. Exact (analytic) ray intersection and inside tests, so
 * the rendered masks, shadow labels and occupancy grids agree with one
 * another up to float rounding. World frame: metres, z up. */
#ifndef HC_SYNTH_PRIM_H
#define HC_SYNTH_PRIM_H

typedef enum { HC_PRIM_CAPSULE, HC_PRIM_ELLIPSOID, HC_PRIM_BOX } hc_prim_type;

typedef struct hc_prim {
  int type;       /* hc_prim_type */
  float a[3];     /* capsule: first end; ellipsoid/box: centre */
  float b[3];     /* capsule: second end */
  float r;        /* capsule radius */
  float ax[3][3]; /* ellipsoid/box: orthonormal local axes (rows) */
  float half[3];  /* ellipsoid radii / box half sizes along ax[i] */
  float rgb[3];   /* linear albedo */
  int owner;      /* person index >= 0 (moving actor), -1 static object */
  int part;       /* body part (hc_part) or object number */
} hc_prim;

/* Capsule from a to b, radius r. */
void hc_prim_capsule(hc_prim *p, const float a[3], const float b[3], float r);
/* Ellipsoid / box with centre c, axes given as rows (orthonormal). */
void hc_prim_ellipsoid(hc_prim *p, const float c[3], const float ax[3][3],
                       const float radii[3]);
void hc_prim_box(hc_prim *p, const float c[3], const float ax[3][3],
                 const float half[3]);

/* Entry point of the ray o + t d (d need not be unit) with t in
 * (tmin, tmax); returns 1 and the distance and unit outward normal on a
 * hit. A ray starting inside the solid reports no hit (only entries count:
 * every ray the renderer casts starts outside all solids). */
int hc_prim_intersect(const hc_prim *p, const float o[3], const float d[3],
                      float tmin, float tmax, float *t, float n[3]);
/* hc_prim_intersect's answer alone (shadow rays): no normal computed. */
int hc_prim_occludes(const hc_prim *p, const float o[3], const float d[3],
                     float tmin, float tmax);
/* One solid against many shadow rays from one origin (soft-shadow
 * samples): the terms that depend on the origin alone, worked out once;
 * hc_occ_test4 gives hc_prim_occludes's answer bit for bit. */
typedef struct hc_occ_origin {
  const hc_prim *p;
  float o[3], oa[3], ob[3];
  float ba[3], baba, baoa, qc, ca, cb; /* capsule */
  float lo[3], inv[3], c;              /* ellipsoid */
} hc_occ_origin;
void hc_occ_origin_init(hc_occ_origin *q, const hc_prim *p, const float o[3]);
/* 4 directions (d[axis][ray]) at once: bit i for ray i. */
int hc_occ_test4(const hc_occ_origin *q, const float d[3][4], float tmin,
                 float tmax);
/* hc_prim_intersect's hits of 4 directions from q's origin, each ray
 * with its own range (tmin[i], tmax[i]): bit i for ray i, its distance in
 * t[i] (undefined where it misses). */
int hc_occ_hit4(const hc_occ_origin *q, const float d[3][4],
                const float tmin[4], const float tmax[4], float t[4]);
/* hc_prim_intersect's normal for the ray o + t d that enters p at t. */
void hc_prim_normal(const hc_prim *p, const float o[3], const float d[3],
                    float t, float n[3]);
/* 1 when x lies inside or on the solid (double precision). */
int hc_prim_inside(const hc_prim *p, const double x[3]);
/* Axis-aligned bounds. */
void hc_prim_bounds(const hc_prim *p, float lo[3], float hi[3]);
/* Translates the solid by v. */
void hc_prim_translate(hc_prim *p, const float v[3]);

/* Axis-aligned box helpers. */
typedef struct hc_aabb {
  float lo[3], hi[3];
} hc_aabb;
void hc_aabb_empty(hc_aabb *b);
void hc_aabb_grow(hc_aabb *b, const float lo[3], const float hi[3]);
/* Bounds of n primitives (empty box when n == 0). */
void hc_aabb_of_prims(hc_aabb *b, const hc_prim *p, int n);
/* 1 when the segment o + t d, t in [tmin, tmax], meets the box. */
int hc_aabb_hit(const hc_aabb *b, const float o[3], const float d[3],
                float tmin, float tmax);

#endif

/* The outdoor take: levelled equirectangular cameras over a textured
 * ground plane with a few static objects, capsule people walking at
 * different distances, a sun with a sky term that drifts slowly and
 * changes suddenly when a cloud passes (intensity drop, bluer light). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "noise.h"
#include "take.h"
#include "truth.h"

#define DEG (M_PI / 180)

static float smooth01(float a, float b, float x) {
  float t = (x - a) / (b - a);
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  return t * t * (3 - 2 * t);
}

/* Paving with grass patches and fine grain. */
static void ground_albedo(const hc_ground *g, float x, float y, float a[3]) {
  static const float pave[3] = {0.24f, 0.23f, 0.21f};
  static const float grass[3] = {0.09f, 0.15f, 0.05f};
  float m = smooth01(0.15f, 0.45f, hc_fbm2(g->key, x / 9, y / 9, 2));
  float v = 1 + 0.25f * hc_fbm2(g->key + 3, x * 0.5f, y * 0.5f, 3) +
            0.10f * hc_value_noise2(g->key + 7, x * 4, y * 4);
  for (int i = 0; i < 3; i++)
    a[i] = v * (pave[i] + m * (grass[i] - pave[i]));
}

static int ground_hit(const void *ctx, const float o[3], const float d[3],
                      hc_bg_hit *h) {
  const hc_ground *g = ctx;
  if (!(d[2] < 0))
    return 0;
  float t = -o[2] / d[2];
  if (!(t > 0 && t < g->range))
    return 0;
  h->t = t;
  h->surf = HC_SURF_FLOOR;
  h->n[0] = h->n[1] = 0;
  h->n[2] = 1;
  ground_albedo(g, o[0] + t * d[0], o[1] + t * d[1], h->albedo);
  return 1;
}

/* Sky: horizon-to-zenith blend, the sun's disk and its glow. */
static void sky(const void *ctx, const hc_lighting *l, const float d[3],
                float rgb[3]) {
  (void)ctx;
  float e = d[2] > 0 ? sqrtf(d[2]) : 0;
  const hc_light *sun = &l->l[0];
  float c = d[0] * sun->pos[0] + d[1] * sun->pos[1] + d[2] * sun->pos[2];
  float glow = c > 0 ? c * c : 0;
  glow *= glow;
  glow *= glow; /* c^8 */
  float disk = c > cosf(sun->radius) ? 40.0f : 0;
  for (int i = 0; i < 3; i++)
    rgb[i] = l->sky[1][i] + e * (l->sky[0][i] - l->sky[1][i]) +
             sun->rgb[i] * (0.08f * glow + disk);
}

static void place_statics(hc_take *t, hc_rng *rng) {
  static const float size[4][3] = {
      {0.4f, 0.4f, 0.4f}, {0.8f, 0.22f, 0.23f}, {1.0f, 0.75f, 1.2f}, {0}};
  static const float rgb[4][3] = {{0.30f, 0.20f, 0.10f},
                                  {0.25f, 0.25f, 0.27f},
                                  {0.15f, 0.25f, 0.45f},
                                  {0.35f, 0.35f, 0.33f}};
  t->nstatic = 4;
  for (int k = 0; k < 4; k++) {
    float az = (float)((205 + 38 * k + hc_rng_uniform(rng, -8, 8)) * DEG);
    float dist = hc_rng_uniform(rng, 4, 11), yaw = hc_rng_uniform(rng, 0, 3);
    float c[3] = {dist * cosf(az), dist * sinf(az), size[k][2]};
    hc_prim *p = &t->statics[k];
    if (k == 3) { /* a lamp post */
      float a[3] = {c[0], c[1], 0.06f}, b[3] = {c[0], c[1], 3.2f};
      hc_prim_capsule(p, a, b, 0.06f);
    } else {
      float ax[3][3] = {
          {cosf(yaw), sinf(yaw), 0}, {-sinf(yaw), cosf(yaw), 0}, {0, 0, 1}};
      hc_prim_box(p, c, ax, size[k]);
    }
    memcpy(p->rgb, rgb[k], sizeof p->rgb);
    p->owner = -1;
    p->part = k;
  }
}

static void outdoor_cameras(hc_take *t) {
  for (int c = 0; c < t->ncam; c++) {
    hc_synth_view *v = &t->views[c];
    hc_equirect *e = &v->eq;
    v->model = HC_CAM_EQUIRECT;
    e->width = t->o.width;
    e->height = t->o.height;
    e->height_m = t->o.cam_height;
    e->R[0] = e->R[4] = e->R[8] = 1;
    e->t[0] = -1.5 * c; /* a row along x, 1.5 m apart */
    e->t[1] = 0;
    e->t[2] = -t->o.cam_height;
  }
}

/* Walkers on lines y = d in front of camera 0, alternating directions. */
typedef struct walker {
  float dist, dir, speed, height, xmid, phase0;
} walker;

double hc_outdoor_walk_x(double x0, double v, double tt, int *dir) {
  double u = x0 + v * tt, L = HC_WALK_TURN;
  *dir = v < 0 ? -1 : 1;
  if (fabs(u) <= L)
    return u;
  double m = fmod(u + L, 4 * L); /* position on the back-and-forth loop */
  m = m < 0 ? m + 4 * L : m;
  if (m <= 2 * L)
    return m - L;
  *dir = -*dir;
  return 3 * L - m;
}

static void people_frames(hc_take *t, const walker *w) {
  static const int outfit[3] = {HC_OUTFIT_DEFAULT, HC_OUTFIT_DARK,
                                HC_OUTFIT_BRIGHT};
  double T = t->nframes / t->o.fps;
  for (int f = 0; f < t->nframes; f++)
    for (int s = 0; s <= t->nsamples; s++) {
      double dt = s < t->nsamples ? ((s + 0.5) / t->nsamples - 0.5) *
                                        t->o.shutter / t->o.fps
                                  : 0;
      double tt = f / t->o.fps + dt - T / 2;
      hc_prim *p = t->prims + ((size_t)f * (t->nsamples + 1) + s) * t->nprims;
      for (int i = 0; i < t->npeople; i++) {
        hc_figure_pose ps = {{0}, 0, 0, 0, 0, 0};
        int dir;
        double x =
            hc_outdoor_walk_x(w[i].xmid, w[i].dir * w[i].speed, tt, &dir);
        ps.root[0] = (float)x;
        ps.root[1] = w[i].dist;
        ps.heading = dir > 0 ? 0 : (float)M_PI;
        ps.height = w[i].height;
        ps.walk = 1;
        double stride = 1.4 * w[i].height / 1.75; /* metres per gait cycle */
        ps.walk_phase = (float)fmod(
            w[i].phase0 + 2 * M_PI * w[i].speed * (tt + T) / stride, 2 * M_PI);
        hc_figure_build(&ps, outfit[i % 3], i, p + i * HC_PART_COUNT);
      }
    }
}

double hc_outdoor_sun_elevation(double e0, int f) {
  double span = e0 - HC_SUN_MIN_ELEVATION, d = 0.01 * f;
  if (!(span > 0))
    return e0;
  /* fmod is exact: below the first turn this is e0 - 0.01 f, as before */
  double m = fmod(d, 2 * span);
  return e0 - (m <= span ? m : 2 * span - m);
}

/* Slow drift of the sun; frames in [cloud_start, cloud_end) are clouded:
 * the direct light drops to a quarter and the light turns bluer. */
static void sun_frames(hc_take *t, hc_rng *rng) {
  double e0 = hc_rng_uniform(rng, 28, 45), a0 = hc_rng_uniform(rng, 0, 360);
  for (int f = 0; f < t->nframes; f++) {
    hc_lighting *L = &t->light[f];
    int cloud = f >= t->o.cloud_start && f < t->o.cloud_end;
    double e = hc_outdoor_sun_elevation(e0, f) * DEG, a = (a0 + 0.03 * f) * DEG;
    float s = (float)(2.4 * (1 + 0.05 * sin(2 * M_PI * f / 120.0)));
    static const float warm[3] = {1.0f, 0.93f, 0.82f};
    static const float cool[3] = {0.85f, 0.93f, 1.10f};
    memset(L, 0, sizeof *L);
    L->n = 1;
    hc_light *sun = &L->l[0];
    sun->directional = 1;
    sun->pos[0] = (float)(cos(e) * cos(a));
    sun->pos[1] = (float)(cos(e) * sin(a));
    sun->pos[2] = (float)sin(e);
    sun->radius = 0.01f;
    t->sun_scale[f] = cloud ? 0.25f * s : s;
    for (int i = 0; i < 3; i++) {
      sun->rgb[i] = t->sun_scale[f] * (cloud ? cool[i] : warm[i]);
      L->ambient[i] =
          cloud ? 0.33f + 0.04f * i : 0.30f + 0.06f * i + 0.03f * (i == 2);
      L->sky[0][i] =
          cloud ? 0.30f + 0.03f * i : 0.18f + 0.14f * i + 0.12f * (i == 2);
      L->sky[1][i] = cloud ? 0.36f + 0.025f * i : 0.60f + 0.08f * i;
      L->spill[i] = 0.3f * L->sky[1][i];
      L->bounce[i] = 0.07f * (sun->rgb[i] * sun->pos[2] + L->ambient[i]);
    }
  }
}

hc_status hc_outdoor_setup(hc_take *t) {
  hc_rng rng;
  hc_rng_init(&rng, t->o.seed, 11);
  t->ncam = t->o.cameras;
  t->views = calloc((size_t)t->ncam, sizeof *t->views);
  if (!t->views)
    return hc_fail(HC_E_NOMEM, "outdoor: no memory for cameras");
  outdoor_cameras(t);
  t->ground.key = hc_hash2(t->o.seed, 12);
  t->ground.range = 300;
  place_statics(t, &rng);
  t->npeople = t->o.people;
  t->nprims = t->npeople * HC_PART_COUNT;
  walker w[3];
  for (int i = 0; i < t->npeople; i++) {
    w[i].dist = 3.0f + 3.5f * i + hc_rng_uniform(&rng, -0.4f, 0.4f);
    w[i].dir = i % 2 ? -1.0f : 1.0f;
    w[i].speed = hc_rng_uniform(&rng, 1.0f, 1.4f);
    w[i].height = hc_rng_uniform(&rng, 1.60f, 1.90f);
    w[i].xmid = hc_rng_uniform(&rng, -2.5f, 2.5f);
    w[i].phase0 = hc_rng_uniform(&rng, 0, 6.2831853f);
  }
  t->world =
      (hc_world){ground_hit, sky, &t->ground, t->statics, t->nstatic, 0, NULL};
  t->sensor.exposure = 0.45f;
  t->sensor.noise = (float)t->o.noise;
  HC_TRY(hc_take_alloc_frames(t));
  sun_frames(t, &rng);
  t->plate_light = t->light[0];
  people_frames(t, w);
  return HC_OK;
}

static void json_dvec(FILE *f, const double *v) {
  fprintf(f, "[%.6f, %.6f, %.6f]", v[0], v[1], v[2]);
}

/* Ground truth of person i at the frame's instant. */
typedef struct person_truth {
  double foot[3], head[3], shadow[3], height;
} person_truth;

static void person_truth_of(const hc_prim *p, const hc_light *sun,
                            person_truth *q) {
  const hc_prim *fl = &p[HC_PART_FOOT_L], *fr = &p[HC_PART_FOOT_R];
  hc_aabb b;
  hc_aabb_of_prims(&b, p, HC_PART_COUNT);
  for (int i = 0; i < 2; i++) /* between the two feet, on the ground */
    q->foot[i] = 0.25 * ((double)fl->a[i] + fl->b[i] + fr->a[i] + fr->b[i]);
  q->foot[2] = 0;
  q->height = b.hi[2];
  float lo[3], hi[3];
  hc_prim_bounds(&p[HC_PART_HEAD], lo, hi);
  q->head[0] = p[HC_PART_HEAD].a[0];
  q->head[1] = p[HC_PART_HEAD].a[1];
  q->head[2] = hi[2];
  double k = q->head[2] / sun->pos[2]; /* along -sun down to z = 0 */
  for (int i = 0; i < 3; i++)
    q->shadow[i] = q->head[i] - k * sun->pos[i];
  q->shadow[2] = 0;
}

static void json_pixel(FILE *f, const hc_equirect *e, const double X[3]) {
  double x, y;
  hc_equirect_project(e, X, &x, &y);
  fprintf(f, "[%.3f, %.3f]", x, y);
}

static void json_person(FILE *f, const hc_take *t, int i, const hc_prim *p,
                        const hc_light *sun) {
  person_truth q;
  person_truth_of(p, sun, &q);
  fprintf(f, "    {\"id\": %d, \"foot\": ", i);
  json_dvec(f, q.foot);
  fprintf(f, ", \"height\": %.6f, \"head_top\": ", q.height);
  json_dvec(f, q.head);
  fprintf(f, ", \"head_shadow\": ");
  json_dvec(f, q.shadow);
  fprintf(f, ",\n     \"cameras\": [");
  for (int c = 0; c < t->ncam; c++) {
    const hc_equirect *e = &t->views[c].eq;
    double C[3];
    hc_pose_center(e->R, e->t, C);
    fprintf(f,
            "%s\n       {\"camera\": %d, \"ground_distance\": %.6f, "
            "\"foot_px\": ",
            c ? "," : "", c, hypot(q.foot[0] - C[0], q.foot[1] - C[1]));
    json_pixel(f, e, q.foot);
    fprintf(f, ", \"head_px\": ");
    json_pixel(f, e, q.head);
    fprintf(f, ", \"head_shadow_px\": ");
    json_pixel(f, e, q.shadow);
    fprintf(f, "}");
  }
  fprintf(f, "]}");
}

hc_status hc_outdoor_truth(const hc_take *t, int fr, const char *dir) {
  char path[4200];
  snprintf(path, sizeof path, "%s/%06d.json", dir, fr);
  const hc_light *sun = &t->light[fr].l[0];
  if (!(sun->pos[2] > 0)) /* no head shadow on the ground to write */
    return hc_fail(HC_E_INVAL, "frame %d: the sun is not above the horizon",
                   fr);
  FILE *f = fopen(path, "w");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  errno = 0; /* what a failed write leaves is the reason */
  int cloud = fr >= t->o.cloud_start && fr < t->o.cloud_end;
  fprintf(f, "{\n  \"take\": \"outdoor\", \"frame\": %d, \"time\": %.6f,\n", fr,
          fr / t->o.fps);
  fprintf(f,
          "  \"sun\": {\"direction\": [%.6f, %.6f, %.6f], "
          "\"elevation_deg\": %.4f, \"azimuth_deg\": %.4f,\n"
          "          \"irradiance\": [%.4f, %.4f, %.4f], \"cloud\": %s},\n",
          sun->pos[0], sun->pos[1], sun->pos[2], asin(sun->pos[2]) / DEG,
          fmod(atan2(sun->pos[1], sun->pos[0]) / DEG + 360, 360), sun->rgb[0],
          sun->rgb[1], sun->rgb[2], cloud ? "true" : "false");
  fprintf(f, "  \"camera_height\": %.6f,\n  \"people\": [\n", t->o.cam_height);
  const hc_prim *p = hc_take_prims(t, fr);
  for (int i = 0; i < t->npeople; i++) {
    json_person(f, t, i, p + i * HC_PART_COUNT, sun);
    fprintf(f, i + 1 < t->npeople ? ",\n" : "\n");
  }
  fprintf(f, "  ]\n}\n");
  return hc_truth_close(f, path);
}

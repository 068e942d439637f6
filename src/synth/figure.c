#include "figure.h"

#include <math.h>
#include <string.h>

static const char *const outfit_names[HC_OUTFIT_COUNT] = {"default", "dark",
                                                          "greenish", "bright"};
static const char *const motion_names[HC_MOTION_COUNT] = {"walk", "arms"};

/* Linear albedos: skin, shirt, trousers, shoes. */
static const float outfit_rgb[HC_OUTFIT_COUNT][4][3] = {
    {{0.55f, 0.36f, 0.26f},
     {0.50f, 0.07f, 0.06f},
     {0.06f, 0.09f, 0.28f},
     {0.04f, 0.035f, 0.03f}},
    {{0.45f, 0.29f, 0.20f},
     {0.025f, 0.025f, 0.03f},
     {0.02f, 0.02f, 0.025f},
     {0.015f, 0.015f, 0.015f}},
    {{0.55f, 0.36f, 0.26f},
     {0.14f, 0.34f, 0.12f},
     {0.18f, 0.18f, 0.19f},
     {0.05f, 0.04f, 0.03f}},
    {{0.60f, 0.42f, 0.31f},
     {0.80f, 0.80f, 0.78f},
     {0.55f, 0.45f, 0.30f},
     {0.30f, 0.20f, 0.12f}},
};

const char *hc_outfit_name(int o) {
  return o >= 0 && o < HC_OUTFIT_COUNT ? outfit_names[o] : "?";
}
const char *hc_motion_name(int m) {
  return m >= 0 && m < HC_MOTION_COUNT ? motion_names[m] : "?";
}
static int parse_name(const char *s, const char *const *names, int n) {
  for (int i = 0; s && i < n; i++)
    if (strcmp(s, names[i]) == 0)
      return i;
  return -1;
}
int hc_outfit_parse(const char *s) {
  return parse_name(s, outfit_names, HC_OUTFIT_COUNT);
}
int hc_motion_parse(const char *s) {
  return parse_name(s, motion_names, HC_MOTION_COUNT);
}

/* Body frame: lateral (right), forward, up, scaled to the figure's height;
 * a point (l, f, u) in a 1.75 m body maps to world coordinates. */
typedef struct body {
  float o[3], right[3], fwd[3], s;
} body;

static void body_pt(const body *b, float l, float f, float u, float w[3]) {
  for (int i = 0; i < 3; i++)
    w[i] = b->o[i] + b->s * (l * b->right[i] + f * b->fwd[i]) +
           (i == 2 ? b->s * u : 0);
}
static void body_dir(const body *b, const float v[3], float w[3]) {
  for (int i = 0; i < 3; i++)
    w[i] = v[0] * b->right[i] + v[1] * b->fwd[i] + (i == 2 ? v[2] : 0);
}
/* Limb direction in the body frame: down, abducted by beta on side
 * (+1 right, -1 left), then flexed forward by theta (rotation about the
 * lateral axis). */
static void limb_dir(float side, float beta, float theta, float v[3]) {
  float x = side * sinf(beta), z = -cosf(beta);
  v[0] = x;
  v[1] = -z * sinf(theta);
  v[2] = z * cosf(theta);
}

/* Ellipsoid aligned with the body frame. */
static void body_ellipsoid(const body *b, hc_prim *p, float l, float f, float u,
                           float rl, float rf, float ru) {
  float c[3], ax[3][3] = {{0}}, rad[3] = {rl * b->s, rf * b->s, ru * b->s};
  body_pt(b, l, f, u, c);
  memcpy(ax[0], b->right, sizeof ax[0]);
  memcpy(ax[1], b->fwd, sizeof ax[1]);
  ax[2][2] = 1;
  hc_prim_ellipsoid(p, c, ax, rad);
}

/* Capsule from joint j along body-frame direction v for length len. */
static void limb(const body *b, hc_prim *p, const float j[3], const float v[3],
                 float len, float r, float end[3]) {
  float w[3];
  body_dir(b, v, w);
  for (int i = 0; i < 3; i++)
    end[i] = j[i] + b->s * len * w[i];
  hc_prim_capsule(p, j, end, r * b->s);
}

static void build_arm(const body *b, const hc_figure_pose *ps, float side,
                      hc_prim *p) {
  float sw = ps->walk * 0.35f * sinf(ps->walk_phase) * side; /* opposite leg */
  float beta = 0.10f + ps->arm_raise, v[3], sh[3], el[3], wr[3], tip[3];
  body_pt(b, side * 0.20f, 0, 1.42f, sh);
  limb_dir(side, beta, sw, v);
  limb(b, &p[0], sh, v, 0.29f, 0.048f, el);
  limb_dir(side, beta, sw + 0.25f + 0.15f * ps->walk, v);
  limb(b, &p[1], el, v, 0.26f, 0.040f, wr);
  limb(b, &p[2], wr, v, 0.09f, 0.036f, tip);
}

static void build_leg(const body *b, const hc_figure_pose *ps, float side,
                      hc_prim *p) {
  float ph = ps->walk_phase + (side > 0 ? (float)M_PI : 0);
  float th = ps->walk * 0.42f * sinf(ph);                     /* hip flexion */
  float kn = ps->walk * (0.10f + 0.50f * fmaxf(0, cosf(ph))); /* swing knee */
  float v[3], hip[3], knee[3], ank[3], a[3], e[3];
  body_pt(b, side * 0.09f, 0, 0.90f, hip);
  limb_dir(side, 0.02f, th, v);
  limb(b, &p[0], hip, v, 0.43f, 0.075f, knee);
  limb_dir(side, 0.02f, th - kn, v);
  limb(b, &p[1], knee, v, 0.40f, 0.050f, ank);
  for (int i = 0; i < 3; i++) { /* foot: horizontal, pointing forward */
    a[i] = ank[i] + b->s * (-0.03f * b->fwd[i] - (i == 2 ? 0.035f : 0));
    e[i] = ank[i] + b->s * (0.14f * b->fwd[i] - (i == 2 ? 0.035f : 0));
  }
  hc_prim_capsule(&p[2], a, e, 0.035f * b->s);
}

static float prim_min_z(const hc_prim *p) {
  float lo[3], hi[3];
  hc_prim_bounds(p, lo, hi);
  return lo[2];
}

void hc_figure_build(const hc_figure_pose *ps, hc_outfit outfit, int owner,
                     hc_prim out[HC_PART_COUNT]) {
  body b;
  memcpy(b.o, ps->root, sizeof b.o);
  b.fwd[0] = cosf(ps->heading);
  b.fwd[1] = sinf(ps->heading);
  b.fwd[2] = 0;
  b.right[0] = b.fwd[1]; /* forward x up */
  b.right[1] = -b.fwd[0];
  b.right[2] = 0;
  b.s = ps->height / 1.75f;
  float bob = 0.02f * ps->walk * cosf(2 * ps->walk_phase); /* lean, sway */
  body_ellipsoid(&b, &out[HC_PART_PELVIS], 0, 0, 0.95f, 0.16f, 0.11f, 0.10f);
  body_ellipsoid(&b, &out[HC_PART_TORSO], 0, bob, 1.23f, 0.18f, 0.11f, 0.27f);
  float n0[3], n1[3];
  body_pt(&b, 0, bob, 1.44f, n0);
  body_pt(&b, 0, bob, 1.54f, n1);
  hc_prim_capsule(&out[HC_PART_NECK], n0, n1, 0.05f * b.s);
  body_ellipsoid(&b, &out[HC_PART_HEAD], 0, 0.01f + bob, 1.638f, 0.08f, 0.095f,
                 0.112f);
  build_arm(&b, ps, -1, &out[HC_PART_UARM_L]);
  build_arm(&b, ps, 1, &out[HC_PART_UARM_R]);
  build_leg(&b, ps, -1, &out[HC_PART_ULEG_L]);
  build_leg(&b, ps, 1, &out[HC_PART_ULEG_R]);
  float minz = INFINITY;
  for (int i = 0; i < HC_PART_COUNT; i++)
    minz = fminf(minz, prim_min_z(&out[i]));
  float lift[3] = {0, 0, 0.002f - minz};
  static const int cloth[HC_PART_COUNT] = {2, 1, 0, 0, 1, 1, 0, 1,
                                           1, 0, 2, 2, 3, 2, 2, 3};
  for (int i = 0; i < HC_PART_COUNT; i++) {
    hc_prim_translate(&out[i], lift);
    memcpy(out[i].rgb, outfit_rgb[outfit][cloth[i]], sizeof out[i].rgb);
    out[i].owner = owner;
    out[i].part = i;
  }
}

void hc_figure_studio_pose(hc_motion m, double t, float height,
                           hc_figure_pose *ps) {
  memset(ps, 0, sizeof *ps);
  ps->height = height;
  if (m == HC_MOTION_WALK) {
    double w = 0.6 / 0.7, a = w * t; /* 0.6 m/s on a 0.7 m circle */
    ps->root[0] = (float)(0.7 * cos(a));
    ps->root[1] = (float)(0.7 * sin(a));
    ps->heading = (float)(a + M_PI / 2); /* tangent, counter-clockwise */
    ps->walk = 1;
    ps->walk_phase = (float)fmod(2 * M_PI * 0.9 * t, 2 * M_PI);
    return;
  }
  ps->root[0] = 0.1f;
  ps->root[1] = -0.05f;
  ps->heading = 0.6f;
  ps->arm_raise = (float)(1.3 * (1 - cos(2 * M_PI * t / 3.0)));
}

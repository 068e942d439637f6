/* The studio take: a green box room (walls and floor of cloth with folds),
 * lamps casting soft shadows, a ring of pinhole cameras at two heights
 * looking at the centre, one articulated actor. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lanes.h"
#include "noise.h"
#include "take.h"
#include "truth.h"

static const float screen_green[3] = {0.05f, 0.40f, 0.08f}; /* linear */

/* The cloth's noise tables by number: 0 floor height, 1 floor shade,
 * 2 + w and 6 + w wall w's folds and shade. */
static const hc_noise_tab *cloth_tab(const hc_room *rm, int b) {
  if (b < 2)
    return b ? &rm->floor_s : &rm->floor_h;
  return b < 6 ? &rm->wall_n[b - 2] : &rm->wall_s[b - 6];
}

/* The noise lookups of the cloth at exit point p of face f (0-3 walls,
 * 4 floor, 5 ceiling): tables and points; returns how many. */
static int cloth_lookups(int f, const float p[3], int tab[4], float x[4],
                         float y[4]) {
  if (f == 4) {
    float e = 0.02f; /* floor: height at p and e along x and y, shade */
    const float px[4] = {p[0] * 2.0f, (p[0] + e) * 2.0f, p[0] * 2.0f,
                         p[0] * 0.7f};
    const float py[4] = {p[1] * 2.0f, p[1] * 2.0f, (p[1] + e) * 2.0f,
                         p[1] * 0.7f};
    for (int q = 0; q < 4; q++) {
      tab[q] = q < 3 ? 0 : 1;
      x[q] = px[q];
      y[q] = py[q];
    }
    return 4;
  }
  if (f == 5)
    return 0;
  float u = f < 2 ? p[1] : p[0], v = p[2];
  tab[0] = 2 + f;
  x[0] = u * 1.5f;
  y[0] = v * 0.3f;
  tab[1] = 6 + f;
  x[1] = u * 0.6f;
  y[1] = v * 0.6f;
  return 2;
}

/* Hanging cloth: vertical folds, stronger towards the top. From the noise
 * n (folds) and s (shade), the height field's slope along the wall and an
 * albedo factor. */
static void wall_cloth(const hc_room *rm, int w, float u, float v, float n,
                       float s, float *slope, float *shade) {
  const float *ph = rm->phase[w];
  float k1 = 6.2831853f / 0.9f, k2 = 6.2831853f / 0.37f;
  float amp = 0.35f + 0.65f * (v / rm->hz);
  float h = 0.6f * sinf(k1 * u + ph[0]) + 0.3f * sinf(k2 * u + ph[1]);
  float dh =
      0.6f * k1 * cosf(k1 * u + ph[0]) + 0.3f * k2 * cosf(k2 * u + ph[1]);
  *slope = 0.025f * amp * (dh * (0.7f + 0.3f * n));
  *shade = 1 + 0.05f * amp * h + 0.07f * s;
}

/* Floor cloth from its noise f: heights at p, p + e x, p + e y, shade. */
static void floor_cloth(const float f[4], float n[3], float *shade) {
  float e = 0.02f, s = 0.004f / e; /* shallow wrinkles */
  n[0] = -(f[1] - f[0]) * s;
  n[1] = -(f[2] - f[0]) * s;
  n[2] = 1;
  float len = sqrtf(n[0] * n[0] + n[1] * n[1] + 1);
  for (int i = 0; i < 3; i++)
    n[i] /= len;
  *shade = 1 + 0.06f * f[3] + 0.03f * f[0];
}

/* Where a ray from inside leaves the room: distance, point, face (as in
 * cloth_lookups); -1: nowhere. */
static int room_exit(const hc_room *rm, const float o[3], const float d[3],
                     float *t, float p[3]) {
  const float lo[3] = {-rm->hx, -rm->hy, 0}, hi[3] = {rm->hx, rm->hy, rm->hz};
  float best = INFINITY;
  int axis = -1;
  for (int a = 0; a < 3; a++) {
    float ta = d[a] > 0 ? (hi[a] - o[a]) / d[a]
                        : (d[a] < 0 ? (lo[a] - o[a]) / d[a] : INFINITY);
    if (ta < best) {
      best = ta;
      axis = a;
    }
  }
  if (axis < 0 || !(best > 0))
    return -1;
  for (int k = 0; k < 3; k++)
    p[k] = o[k] + best * d[k];
  *t = best;
  return axis * 2 + (d[axis] > 0);
}

/* The hit at exit point p of face f, given the cloth's noise there. */
static void room_shade(const hc_room *rm, int f, const float p[3],
                       const float nv[4], hc_bg_hit *h) {
  float shade = 1;
  memset(h->n, 0, sizeof h->n);
  if (f == 4) {
    h->surf = HC_SURF_FLOOR;
    floor_cloth(nv, h->n, &shade);
  } else if (f == 5) {
    h->surf = HC_SURF_CEILING; /* dark lighting grid */
    h->n[2] = -1;
    for (int i = 0; i < 3; i++)
      h->albedo[i] = 0.03f;
    return;
  } else {
    int axis = f / 2;
    float u = axis == 0 ? p[1] : p[0], slope;
    wall_cloth(rm, f, u, p[2], nv[0], nv[1], &slope, &shade);
    float sign = f & 1 ? -1.0f : 1.0f; /* inward normal */
    h->surf = HC_SURF_WALL;
    h->n[axis] = sign;
    h->n[1 - axis] = -slope; /* tilt along the wall (u axis) */
    float len = sqrtf(1 + slope * slope);
    h->n[axis] /= len;
    h->n[1 - axis] /= len;
  }
  for (int i = 0; i < 3; i++)
    h->albedo[i] = screen_green[i] * shade;
}

/* Exit point of a ray leaving the room from inside. */
static int room_hit(const void *ctx, const float o[3], const float d[3],
                    hc_bg_hit *h) {
  const hc_room *rm = ctx;
  float p[3], x[4], y[4], nv[4];
  int tab[4], f = room_exit(rm, o, d, &h->t, p);
  if (f < 0)
    return 0;
  int nq = cloth_lookups(f, p, tab, x, y);
  for (int q = 0; q < nq; q++)
    nv[q] = hc_fbm2_tab(cloth_tab(rm, tab[q]), x[q], y[q]);
  room_shade(rm, f, p, nv, h);
  return 1;
}

/* room_exit for the 4 rays d + 3 k, k < n, from o as lanes (lanes past
 * n repeat ray 0): the same distances, points and faces (all 4 lanes
 * of t and p written). */
static void room_exit4(const hc_room *rm, const float o[3], const float *d,
                       int n, float *t, float (*p)[3], int *face) {
  const float lo[3] = {-rm->hx, -rm->hy, 0}, hi[3] = {rm->hx, rm->hy, rm->hz};
  const v4f inf = {INFINITY, INFINITY, INFINITY, INFINITY};
  v4f dv[3], best = inf, pv[3];
  v4i axis = {-1, -1, -1, -1}, up = {0, 0, 0, 0};
  if (n >= 4)
    v4_load3(d, dv);
  for (int k = 0; k < 4 && n < 4; k++)
    for (int a = 0; a < 3; a++)
      dv[a][k] = d[3 * (k < n ? k : 0) + a];
  for (int a = 0; a < 3; a++) {
    v4i pos = dv[a] > 0.0f, neg = dv[a] < 0.0f;
    float h = hi[a] - o[a], l = lo[a] - o[a];
    v4f num = V4_SEL(pos, ((v4f){h, h, h, h}), ((v4f){l, l, l, l}));
    v4f ta = V4_SEL(pos | neg, num / dv[a], inf);
    v4i m = ta < best; /* the first smallest, as the scalar loop */
    best = V4_SEL(m, ta, best);
    axis = (m & a) | (~m & axis);
  }
  for (int a = 0; a < 3; a++) {
    up |= (axis == a) & (dv[a] > 0.0f);
    pv[a] = o[a] + best * dv[a];
  }
  v4i f = (axis * 2 + (up & 1)) | ((axis < 0) | ~(best > 0.0f));
  memcpy(t, &best, sizeof best);
  v4_store3(&p[0][0], pv);
  for (int k = 0; k < n && k < 4; k++)
    face[k] = f[k]; /* -1 for a miss */
}

/* floor_cloth and room_shade's floor for 4 points as lanes (noise f[q]
 * per lane; lanes past n unused): the same normals and albedo. */
static void floor_shade4(const v4f f[4], int n, hc_bg_hit *h) {
  float e = 0.02f, s = 0.004f / e;
  v4f n0 = -(f[1] - f[0]) * s, n1 = -(f[2] - f[0]) * s;
  v4f len = n0 * n0 + n1 * n1 + 1;
  v4_sqrtf(&len);
  n0 /= len;
  n1 /= len;
  v4f n2 = 1 / len, shade = 1 + 0.06f * f[3] + 0.03f * f[0];
  for (int k = 0; k < n && k < 4; k++) {
    h[k].surf = HC_SURF_FLOOR;
    h[k].n[0] = n0[k];
    h[k].n[1] = n1[k];
    h[k].n[2] = n2[k];
    for (int i = 0; i < 3; i++)
      h[k].albedo[i] = screen_green[i] * shade[k];
  }
}

/* The floor rays idx[0..m) of a run: their cloth noise together (3
 * height lookups and a shade lookup each, cloth_lookups' points), then
 * the shading in lanes. */
static void room_floor16(const hc_room *rm, const float (*p)[3], const int *idx,
                         int m, hc_bg_hit *h) {
  /* initialised for the compiler, which cannot see the loop fill them */
  float hx[48] = {0}, hy[48] = {0}, hv[48], sx[16] = {0}, sy[16] = {0}, sv[16];
  for (int j = 0; j < m; j++) {
    float x[4] = {0}, y[4] = {0};
    int tab[4];
    cloth_lookups(4, p[idx[j]], tab, x, y);
    for (int q = 0; q < 3; q++) {
      hx[3 * j + q] = x[q];
      hy[3 * j + q] = y[q];
    }
    sx[j] = x[3];
    sy[j] = y[3];
  }
  hc_fbm2_tab_n(&rm->floor_h, hx, hy, hv, 3 * m);
  hc_fbm2_tab_n(&rm->floor_s, sx, sy, sv, m);
  for (int j0 = 0; j0 < m; j0 += 4) {
    v4f f[4];
    hc_bg_hit out[4];
    for (int k = 0; k < 4; k++) {
      int j = j0 + k < m ? j0 + k : j0;
      for (int q = 0; q < 3; q++)
        f[q][k] = hv[3 * j + q];
      f[3][k] = sv[j];
    }
    floor_shade4(f, m - j0, out);
    for (int k = 0; k < 4 && j0 + k < m; k++) {
      hc_bg_hit *o = &h[idx[j0 + k]];
      o->surf = out[k].surf;
      memcpy(o->n, out[k].n, sizeof o->n);
      memcpy(o->albedo, out[k].albedo, sizeof o->albedo);
    }
  }
}

/* The rays idx[0..m) of a run that leave through wall f: both noise
 * lookups of each together, then room_shade. */
static void room_wall16(const hc_room *rm, int f, const float (*p)[3],
                        const int *idx, int m, hc_bg_hit *h) {
  float x[2][16] = {{0}}, y[2][16] = {{0}}, v[2][16];
  int tab[4] = {0}; /* the same two tables for every ray of face f */
  for (int j = 0; j < m; j++) {
    float xq[4] = {0}, yq[4] = {0};
    cloth_lookups(f, p[idx[j]], tab, xq, yq);
    for (int q = 0; q < 2; q++) {
      x[q][j] = xq[q];
      y[q][j] = yq[q];
    }
  }
  for (int q = 0; q < 2; q++)
    hc_fbm2_tab_n(cloth_tab(rm, tab[q]), x[q], y[q], v[q], m);
  for (int j = 0; j < m; j++) {
    const float nv[4] = {v[0][j], v[1][j], 0, 0};
    room_shade(rm, f, p[idx[j]], nv, &h[idx[j]]);
  }
}

/* room_hit for n <= 16 rays (directions d + 3 k): exits in lanes, the
 * rays grouped by face so that each face's noise lookups are evaluated
 * together; the same values. */
static void room_hit16(const void *ctx, const float o[3], const float *d, int n,
                       hc_bg_hit *h, int *ok) {
  const hc_room *rm = ctx;
  float p[16][3], t[16];
  int face[16], idx[6][16], cnt[6] = {0};
  for (int k = 0; k < n; k += 4)
    room_exit4(rm, o, d + 3 * k, n - k, t + k, p + k, face + k);
  for (int k = 0; k < n; k++) {
    ok[k] = face[k] >= 0;
    if (ok[k]) {
      h[k].t = t[k];
      idx[face[k]][cnt[face[k]]++] = k;
    }
  }
  if (cnt[4])
    room_floor16(rm, (const float(*)[3])p, idx[4], cnt[4], h);
  for (int f = 0; f < 4; f++)
    if (cnt[f])
      room_wall16(rm, f, (const float(*)[3])p, idx[f], cnt[f], h);
  for (int j = 0; j < cnt[5]; j++)
    room_shade(rm, 5, p[idx[5][j]], NULL, &h[idx[5][j]]);
}

/* Lattice tables over the cloth's extent (keys and scales of floor_cloth
 * and wall_cloth). */
static hc_status room_tables(hc_room *rm) {
  uint64_t k = rm->key + 31;
  float h = fmaxf(rm->hx, rm->hy) + 0.1f;
  HC_TRY(hc_noise_tab_init(&rm->floor_h, k, 2, -2 * h, -2 * h, 2 * h, 2 * h));
  HC_TRY(hc_noise_tab_init(&rm->floor_s, k + 5, 2, -0.7f * h, -0.7f * h,
                           0.7f * h, 0.7f * h));
  for (int w = 0; w < 4; w++) {
    HC_TRY(hc_noise_tab_init(&rm->wall_n[w], rm->key + (uint64_t)w, 3,
                             -1.5f * h, -0.1f, 1.5f * h, 0.3f * rm->hz + 0.1f));
    HC_TRY(hc_noise_tab_init(&rm->wall_s[w], rm->key + 17 + (uint64_t)w, 2,
                             -0.6f * h, -0.1f, 0.6f * h, 0.6f * rm->hz + 0.1f));
  }
  return HC_OK;
}

static hc_status studio_cameras(hc_take *t) {
  const hc_synth_opts *o = &t->o;
  t->ncam = o->cameras;
  t->views = calloc((size_t)t->ncam, sizeof *t->views);
  if (!t->views)
    return hc_fail(HC_E_NOMEM, "studio: no memory for cameras");
  double fy = 0.5 * o->height / tan(0.5 * o->fov * M_PI / 180);
  for (int c = 0; c < t->ncam; c++) {
    hc_synth_view *v = &t->views[c];
    hc_pinhole *p = &v->pin;
    double az = 2 * M_PI * c / t->ncam + 0.3, r = 3.4;
    double h = t->ncam == 1 ? 1.6 : (c % 2 ? 2.3 : 1.0); /* two heights */
    double eye[3] = {r * cos(az), r * sin(az), h}, at[3] = {0, 0, 0.9};
    double up[3] = {0, 0, 1};
    v->model = HC_CAM_PINHOLE;
    v->vignetting = (float)o->vignetting;
    p->width = o->width;
    p->height = o->height;
    p->fx = p->fy = fy;
    p->cx = 0.5 * (o->width - 1);
    p->cy = 0.5 * (o->height - 1);
    p->k1 = o->dist[0];
    p->k2 = o->dist[1];
    p->p1 = o->dist[2];
    p->p2 = o->dist[3];
    HC_TRY(hc_pose_look_at(p->R, p->t, eye, at, up));
  }
  return HC_OK;
}

static void studio_lights(hc_take *t) {
  hc_lighting *L = &t->plate_light;
  memset(L, 0, sizeof *L);
  L->n = t->o.lights;
  for (int l = 0; l < L->n; l++) {
    double az = 2 * M_PI * l / L->n + 0.4;
    hc_light *q = &L->l[l];
    q->pos[0] = (float)(1.8 * cos(az));
    q->pos[1] = (float)(1.8 * sin(az));
    q->pos[2] = 3.1f;
    q->radius = 0.15f;
    float i = 1.5f / 0.0585f / (float)L->n; /* ~1.5 on the floor in total */
    q->rgb[0] = i;
    q->rgb[1] = 0.97f * i;
    q->rgb[2] = 0.92f * i;
  }
  for (int k = 0; k < 3; k++) {
    L->ambient[k] = 0.25f;
    L->spill[k] = screen_green[k] * 1.6f; /* the lit screen, reflected */
    L->bounce[k] = screen_green[k] * 0.9f;
  }
}

static void studio_frames(hc_take *t) {
  const hc_synth_opts *o = &t->o;
  for (int f = 0; f < t->nframes; f++) {
    t->light[f] = t->plate_light;
    for (int s = 0; s <= t->nsamples; s++) {
      double dt = s < t->nsamples
                      ? ((s + 0.5) / t->nsamples - 0.5) * o->shutter / o->fps
                      : 0;
      hc_figure_pose ps;
      hc_figure_studio_pose(o->motion, f / o->fps + dt, 1.75f, &ps);
      hc_figure_build(&ps, o->outfit, 0,
                      t->prims +
                          ((size_t)f * (t->nsamples + 1) + s) * t->nprims);
    }
  }
}

hc_status hc_studio_setup(hc_take *t) {
  hc_rng rng;
  hc_rng_init(&rng, t->o.seed, 1);
  t->room.hx = t->room.hy = 4.2f;
  t->room.hz = 3.5f;
  t->room.key = hc_hash2(t->o.seed, 2);
  for (int w = 0; w < 6; w++)
    for (int k = 0; k < 4; k++)
      t->room.phase[w][k] = hc_rng_uniform(&rng, 0, 6.2831853f);
  HC_TRY(room_tables(&t->room));
  HC_TRY(studio_cameras(t));
  studio_lights(t);
  t->npeople = 1;
  t->nprims = HC_PART_COUNT;
  t->nstatic = 0;
  t->world = (hc_world){room_hit, NULL, &t->room, t->statics, 0, 1, room_hit16};
  t->sensor.exposure = 0.8f;
  t->sensor.noise = (float)t->o.noise;
  HC_TRY(hc_take_alloc_frames(t));
  studio_frames(t);
  return HC_OK;
}

static const char *const part_names[HC_PART_COUNT] = {
    "pelvis",      "torso",       "neck",        "head",
    "upper_arm_l", "lower_arm_l", "hand_l",      "upper_arm_r",
    "lower_arm_r", "hand_r",      "upper_leg_l", "lower_leg_l",
    "foot_l",      "upper_leg_r", "lower_leg_r", "foot_r"};

static void json_vec(FILE *f, const float *v) {
  fprintf(f, "[%.6f, %.6f, %.6f]", v[0], v[1], v[2]);
}

static void json_solid(FILE *f, const hc_prim *p) {
  fprintf(f, "    {\"part\": \"%s\", \"type\": ", part_names[p->part]);
  if (p->type == HC_PRIM_CAPSULE) {
    fprintf(f, "\"capsule\", \"a\": ");
    json_vec(f, p->a);
    fprintf(f, ", \"b\": ");
    json_vec(f, p->b);
    fprintf(f, ", \"radius\": %.6f}", p->r);
    return;
  }
  fprintf(f, "\"%s\", \"centre\": ",
          p->type == HC_PRIM_ELLIPSOID ? "ellipsoid" : "box");
  json_vec(f, p->a);
  fprintf(f, ", \"axes\": [");
  for (int i = 0; i < 3; i++) {
    json_vec(f, p->ax[i]);
    fprintf(f, i < 2 ? ", " : "], \"radii\": ");
  }
  json_vec(f, p->half);
  fprintf(f, "}");
}

static hc_status studio_json(const hc_take *t, int fr, const char *path) {
  FILE *f = fopen(path, "w");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot create: %s", path, strerror(errno));
  errno = 0; /* what a failed write leaves is the reason */
  const hc_prim *p = hc_take_prims(t, fr);
  const hc_lighting *L = &t->light[fr];
  hc_aabb b;
  hc_aabb_of_prims(&b, p, t->nprims);
  fprintf(f, "{\n  \"take\": \"studio\", \"frame\": %d, \"time\": %.6f,\n", fr,
          fr / t->o.fps);
  fprintf(f, "  \"outfit\": \"%s\", \"motion\": \"%s\",\n",
          hc_outfit_name(t->o.outfit), hc_motion_name(t->o.motion));
  fprintf(f, "  \"room\": [%.3f, %.3f, %.3f],\n  \"lights\": [", t->room.hx,
          t->room.hy, t->room.hz);
  for (int l = 0; l < L->n; l++) {
    fprintf(f, "%s{\"centre\": ", l ? ", " : "");
    json_vec(f, L->l[l].pos);
    fprintf(f, ", \"radius\": %.3f}", L->l[l].radius);
  }
  fprintf(f, "],\n  \"actor_min\": ");
  json_vec(f, b.lo);
  fprintf(f, ", \"actor_max\": ");
  json_vec(f, b.hi);
  fprintf(f, ",\n  \"solids\": [\n");
  for (int i = 0; i < t->nprims; i++) {
    json_solid(f, &p[i]);
    fprintf(f, i + 1 < t->nprims ? ",\n" : "\n");
  }
  fprintf(f, "  ]\n}\n");
  return hc_truth_close(f, path);
}

hc_status hc_studio_truth(const hc_take *t, int f, const char *dir) {
  char path[4200];
  const hc_prim *p = hc_take_prims(t, f);
  snprintf(path, sizeof path, "%s/%06d.json", dir, f);
  HC_TRY(studio_json(t, f, path));
  snprintf(path, sizeof path, "%s/%06d.ply", dir, f);
  HC_TRY(hc_mesh_write_ply(path, p, t->nprims, 24));
  hc_occ g;
  HC_TRY(hc_occ_build(&g, p, t->nprims, t->o.voxel));
  snprintf(path, sizeof path, "%s/%06d.occ", dir, f);
  hc_status s = hc_occ_write(&g, path);
  hc_occ_release(&g);
  return s;
}

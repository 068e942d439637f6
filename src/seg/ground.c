#include "ground.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The seed colour is the mean of this window (channel sums, weight 25). */
#define GROUND_SEED_R 2
#define GROUND_SEED_W 25

/* aux_d layout: the seed colour (4 ints), then the changed flag. */
#define GROUND_AUX_CHANGED 16

hc_hsvq hc_ground_hsvq(int r, int g, int b, int w) {
  hc_hsvq c;
  c.max = r > g ? (r > b ? r : b) : (g > b ? g : b);
  c.min = r < g ? (r < b ? r : b) : (g < b ? g : b);
  c.w = w;
  /* The largest channel picks the sextant pair; ties go to R, then G. */
  if (r >= g && r >= b) {
    c.sextant = 0;
    c.num = g - b;
  } else if (g >= b) {
    c.sextant = 2;
    c.num = b - r;
  } else {
    c.sextant = 4;
    c.num = r - g;
  }
  return c;
}

hc_ground_tol hc_ground_step_tol(const hc_ground_params *g) {
  return (hc_ground_tol){g->step_hue / 60.0f, g->step_sat, g->step_val,
                         g->sat_for_hue};
}

hc_ground_tol hc_ground_seed_tol(const hc_ground_params *g) {
  return (hc_ground_tol){g->seed_hue / 60.0f, g->seed_sat, g->seed_val,
                         g->sat_for_hue};
}

/* Every comparison is cross-multiplied: integers stay below 2^24 (sums of
 * 25 pixels times a pixel value), so their float conversions are exact and
 * each side is one correctly rounded multiplication. kernels/ground.cl
 * (ground_close8) computes the same expressions. */
int hc_ground_close(const hc_hsvq *a, const hc_hsvq *b,
                    const hc_ground_tol *t) {
  /* |max_a / wa - max_b / wb| <= val */
  int dv = abs(a->max * b->w - b->max * a->w);
  if (!((float)dv <= t->val * (float)(a->w * b->w)))
    return 0;
  /* |da / ma - db / mb| <= sat, S = 0 for black (max 0) */
  int da = a->max - a->min, db = b->max - b->min;
  int ma = a->max > 0 ? a->max : 1, mb = b->max > 0 ? b->max : 1;
  int ds = abs(da * mb - db * ma);
  if (!((float)ds <= t->sat * (float)(ma * mb)))
    return 0;
  int hue_a = (float)da > t->sat_for_hue * (float)a->max;
  int hue_b = (float)db > t->sat_for_hue * (float)b->max;
  if (!hue_a || !hue_b)
    return 1;
  /* Hue difference in sextants times da * db; the circle is 6 sextants,
   * and |difference| <= 6 since each hue lies in [-1, 5] sextants. */
  int dd = da * db;
  int dh = abs((a->sextant - b->sextant) * dd + a->num * db - b->num * da);
  int circ = dh < 6 * dd - dh ? dh : 6 * dd - dh;
  return (float)circ <= t->hue6 * (float)dd;
}

static int in_range(float v, float lo, float hi) { return v >= lo && v <= hi; }

hc_status hc_ground_check(const hc_ground_params *g) {
  if (g->seed_x < -1 || g->seed_y < -1)
    return hc_fail(HC_E_INVAL, "ground seed (%d, %d): -1 or a pixel", g->seed_x,
                   g->seed_y);
  if (!in_range(g->step_hue, 0, 180) || !in_range(g->seed_hue, 0, 180))
    return hc_fail(HC_E_INVAL, "ground hue tolerances %g / %g outside 0..180",
                   g->step_hue, g->seed_hue);
  if (!in_range(g->step_sat, 0, 1) || !in_range(g->seed_sat, 0, 1))
    return hc_fail(HC_E_INVAL,
                   "ground saturation tolerances %g / %g outside 0..1",
                   g->step_sat, g->seed_sat);
  if (!in_range(g->step_val, 0, 255) || !in_range(g->seed_val, 0, 255))
    return hc_fail(HC_E_INVAL, "ground value tolerances %g / %g outside 0..255",
                   g->step_val, g->seed_val);
  if (!in_range(g->sat_for_hue, 0, 1))
    return hc_fail(HC_E_INVAL, "ground sat_for_hue %g outside 0..1",
                   g->sat_for_hue);
  return HC_OK;
}

hc_status hc_ground_seed_xy(const hc_ground_params *g, int w, int h, int *x,
                            int *y) {
  HC_TRY(hc_ground_check(g));
  if (w <= 0 || h <= 0)
    return hc_fail(HC_E_INVAL, "ground region of an empty %dx%d image", w, h);
  *x = g->seed_x == -1 ? w / 2 : g->seed_x;
  *y = g->seed_y == -1 ? h - 1 - h / 20 : g->seed_y;
  if (*x < 0 || *x >= w || *y < 0 || *y >= h)
    return hc_fail(HC_E_INVAL, "ground seed (%d, %d) outside the %dx%d image",
                   g->seed_x, g->seed_y, w, h);
  return HC_OK;
}

static hc_hsvq pixel_hsvq(const hc_image *im, int x, int y) {
  const uint8_t *q = hc_image_px(im, x, y);
  return hc_ground_hsvq(q[0], q[1], q[2], 1);
}

/* HSV of the 5x5 mean: HSV is scale invariant but for V, so the channel
 * sums with weight 25 stand for the mean exactly. */
static hc_hsvq seed_colour(const hc_image *plate, int sx, int sy) {
  int s[3] = {0, 0, 0};
  for (int dy = -GROUND_SEED_R; dy <= GROUND_SEED_R; dy++)
    for (int dx = -GROUND_SEED_R; dx <= GROUND_SEED_R; dx++) {
      const uint8_t *q = hc_image_px_clamped(plate, sx + dx, sy + dy);
      for (int c = 0; c < 3; c++)
        s[c] += q[c];
    }
  return hc_ground_hsvq(s[0], s[1], s[2], GROUND_SEED_W);
}

/* Breadth-first growth from the seed with an explicit queue. */
static void grow_ref(hc_planes *p, int32_t *queue, int sx, int sy,
                     const hc_hsvq *seed, const hc_ground_tol *step,
                     const hc_ground_tol *st) {
  static const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  int w = p->width, h = p->height;
  size_t head = 0, tail = 0;
  *hc_image_px(&p->ground, sx, sy) = 255;
  queue[tail++] = (int32_t)sy * w + sx;
  while (head < tail) {
    int x = queue[head] % w, y = queue[head] / w;
    head++;
    hc_hsvq a = pixel_hsvq(&p->plate, x, y);
    for (int k = 0; k < 4; k++) {
      int nx = x + dx[k], ny = y + dy[k];
      if (nx < 0 || nx >= w || ny < 0 || ny >= h ||
          *hc_image_px(&p->ground, nx, ny))
        continue;
      hc_hsvq b = pixel_hsvq(&p->plate, nx, ny);
      if (hc_ground_close(&b, seed, st) && hc_ground_close(&a, &b, step)) {
        *hc_image_px(&p->ground, nx, ny) = 255;
        queue[tail++] = (int32_t)ny * w + nx;
      }
    }
  }
}

hc_status hc_ground_ref(hc_planes *p, const hc_ground_params *g) {
  HC_TRY(hc_planes_check_owner(p, "ground region"));
  int sx, sy;
  HC_TRY(hc_ground_seed_xy(g, p->width, p->height, &sx, &sy));
  int32_t *queue = malloc((size_t)p->width * (size_t)p->height * sizeof *queue);
  if (!queue)
    return hc_fail(HC_E_NOMEM, "ground region queue for %dx%d", p->width,
                   p->height);
  for (int y = 0; y < p->height; y++)
    memset(hc_image_row(&p->ground, y), 0, (size_t)p->width);
  hc_hsvq seed = seed_colour(&p->plate, sx, sy);
  hc_ground_tol step = hc_ground_step_tol(g), st = hc_ground_seed_tol(g);
  grow_ref(p, queue, sx, sy, &seed, &step, &st);
  free(queue);
  return HC_OK;
}

/* Seed colour into aux_d, graph flags into scratch_d, region = seed only. */
static hc_status prepare_cl(hc_planes *p, const hc_ground_params *g, int sx,
                            int sy) {
  hc_cl *cl = p->cl;
  cl_kernel ks = hc_cl_kernel(cl, "ground_seed");
  cl_kernel kf = hc_cl_kernel(cl, "ground_flags");
  cl_kernel ki = hc_cl_kernel(cl, "ground_init");
  if (!ks || !kf || !ki)
    return HC_E_CL;
  size_t gx = (size_t)p->pitch / HC_PPW, gy = (size_t)p->height;
  HC_TRY(hc_cl_args(ks, sizeof(cl_mem), &p->plate_d, sizeof(cl_mem), &p->aux_d,
                    sizeof(int), &sx, sizeof(int), &sy, sizeof(int), &p->width,
                    sizeof(int), &p->height, sizeof(int), &p->pitch,
                    (size_t)0));
  HC_TRY(hc_cl_run2d(cl, ks, 1, 1, "ground"));
  hc_ground_tol step = hc_ground_step_tol(g), st = hc_ground_seed_tol(g);
  HC_TRY(hc_cl_args(kf, sizeof(cl_mem), &p->plate_d, sizeof(cl_mem),
                    &p->scratch_d, sizeof(cl_mem), &p->aux_d, sizeof(int),
                    &p->width, sizeof(int), &p->height, sizeof(int), &p->pitch,
                    sizeof(hc_ground_tol), &step, sizeof(hc_ground_tol), &st,
                    (size_t)0));
  HC_TRY(hc_cl_run2d(cl, kf, gx, gy, "ground"));
  HC_TRY(hc_cl_args(ki, sizeof(cl_mem), &p->ground_d, sizeof(int), &p->pitch,
                    sizeof(int), &sx, sizeof(int), &sy, (size_t)0));
  return hc_cl_run2d(cl, ki, gx, gy, "ground");
}

/* Row sweeps then column sweeps until neither adds a pixel: a fixed point
 * of the joining rule, hence the seed's connected component. */
static hc_status grow_cl(hc_planes *p) {
  hc_cl *cl = p->cl;
  cl_kernel kr = hc_cl_kernel(cl, "ground_rows");
  cl_kernel kc = hc_cl_kernel(cl, "ground_cols");
  if (!kr || !kc)
    return HC_E_CL;
  HC_TRY(hc_cl_args(kr, sizeof(cl_mem), &p->scratch_d, sizeof(cl_mem),
                    &p->ground_d, sizeof(cl_mem), &p->aux_d, sizeof(int),
                    &p->width, sizeof(int), &p->pitch, (size_t)0));
  HC_TRY(hc_cl_args(kc, sizeof(cl_mem), &p->scratch_d, sizeof(cl_mem),
                    &p->ground_d, sizeof(cl_mem), &p->aux_d, sizeof(int),
                    &p->height, sizeof(int), &p->pitch, (size_t)0));
  for (;;) {
    int changed = 0;
    HC_TRY(hc_cl_write(cl, p->aux_d, GROUND_AUX_CHANGED, sizeof changed,
                       &changed));
    HC_TRY(hc_cl_run2d(cl, kr, 1, (size_t)p->height, "ground"));
    HC_TRY(hc_cl_run2d(cl, kc, (size_t)p->pitch / HC_PPW, 1, "ground"));
    HC_TRY(
        hc_cl_read(cl, p->aux_d, GROUND_AUX_CHANGED, sizeof changed, &changed));
    if (!changed)
      return HC_OK;
  }
}

hc_status hc_ground_cl(hc_planes *p, const hc_ground_params *g) {
  HC_TRY(hc_planes_check_owner(p, "ground region"));
  int sx, sy;
  HC_TRY(hc_ground_seed_xy(g, p->width, p->height, &sx, &sy));
  HC_TRY(prepare_cl(p, g, sx, sy));
  return grow_cl(p);
}

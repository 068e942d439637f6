#include "cleanplate.h"

#include "plate_cache.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* 16384 px halves to 1 in 14 steps; level 0 is the full resolution. */
#define CP_MAX_LEVELS 16

hc_status hc_cleanplate_check(const hc_cleanplate_params *c) {
  if (!c)
    return hc_fail(HC_E_INVAL, "clean-plate parameters missing");
  /* Written as !(in range) so that NaN is rejected too. */
  if (!(c->key_ratio >= 1.0f && c->key_ratio < 4.0f))
    return hc_fail(HC_E_INVAL, "clean-plate key_ratio %g outside [1, 4)",
                   (double)c->key_ratio);
  if (!(c->key_min_g >= 0.0f && c->key_min_g <= 255.0f))
    return hc_fail(HC_E_INVAL, "clean-plate key_min_g %g outside [0, 255]",
                   (double)c->key_min_g);
  if (c->grow < 0 || c->grow > HC_CLEANPLATE_MAX_GROW)
    return hc_fail(HC_E_INVAL, "clean-plate grow %d outside 0..%d", c->grow,
                   HC_CLEANPLATE_MAX_GROW);
  return HC_OK;
}

/* The C path reads the host frame, the OpenCL path the device frame. */
static hc_status check_planes(const hc_planes *p, int host) {
  if (!p || p->width < 1 || p->height < 1)
    return hc_fail(HC_E_INVAL, "clean plate needs allocated planes");
  return host ? hc_planes_need_host_frame(p, "clean plate") : HC_OK;
}

static hc_status fail_empty(void) {
  return hc_fail(HC_E_EMPTY,
                 "no screen-coloured pixels to build a plate from (after "
                 "keying and growing the actor area)");
}

/* ---- key mask ---------------------------------------------------------- */

/* Screen colour test; the kernel makes the same float comparisons. */
static int is_screen(const uint8_t *px, const hc_cleanplate_params *c) {
  float r = px[0], g = px[1], b = px[2];
  return g > c->key_ratio * fmaxf(r, b) && g >= c->key_min_g;
}

/* 1-D erosion of a 0/255 mask along x or y: 255 where every pixel within
 * +-g is 255. Clamped coordinates clip the window at the border. Two passes
 * make the square window, i.e. the actor area grown by g (step b). */
static void erode_1d(const hc_image *in, hc_image *out, int g, int along_x) {
  for (int y = 0; y < in->height; y++) {
    uint8_t *o = hc_image_row(out, y);
    for (int x = 0; x < in->width; x++) {
      uint8_t v = 255;
      for (int d = -g; d <= g; d++)
        v &= along_x ? *hc_image_px_clamped(in, x + d, y)
                     : *hc_image_px_clamped(in, x, y + d);
      o[x] = v;
    }
  }
}

hc_status hc_cleanplate_key_ref(const hc_image *rgba, hc_image *screen,
                                const hc_cleanplate_params *c) {
  HC_TRY(hc_cleanplate_check(c));
  if (!rgba || !rgba->data || rgba->channels < 3)
    return hc_fail(HC_E_FORMAT, "clean-plate key needs an RGB/RGBA image");
  hc_image key, rows;
  HC_TRY(hc_image_new(&key, rgba->width, rgba->height, 1));
  hc_status s = hc_image_new(&rows, rgba->width, rgba->height, 1);
  if (s == HC_OK)
    s = hc_image_new(screen, rgba->width, rgba->height, 1);
  if (s == HC_OK) {
    for (int y = 0; y < rgba->height; y++)
      for (int x = 0; x < rgba->width; x++)
        *hc_image_px(&key, x, y) =
            is_screen(hc_image_px(rgba, x, y), c) ? 255 : 0;
    erode_1d(&key, &rows, c->grow, 1);
    erode_1d(&rows, screen, c->grow, 0);
  }
  hc_image_release(&key);
  hc_image_release(&rows);
  return s;
}

/* ---- pyramid, shared arithmetic ----------------------------------------- */

/* Levels from w x h down to 1 x 1, level 0 included. */
static int level_count(int w, int h) {
  int n = 1;
  while (w > 1 || h > 1) {
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    n++;
  }
  return n;
}

/* Mean of n known children from their sum t (1/256 grey level), rounded
 * half up: floor((2t + n) / 2n). n is 0..4; 0 means no known child. The
 * kernel computes the same quotient with shifts and a multiply-high. */
static uint16_t mean_round(uint32_t t, uint32_t n) {
  return n ? (uint16_t)((2 * t + n) / (2 * n)) : 0;
}

/* Column/row of the coarse neighbour a bilinear 2x upsampling mixes in
 * with weight 1/4: fine 2j sits at coarse j - 1/4, fine 2j+1 at j + 1/4. */
static int up_neighbour(int x, int coarse_n) {
  int j = x >> 1;
  if (x & 1)
    return j + 1 < coarse_n ? j + 1 : coarse_n - 1;
  return j > 0 ? j - 1 : 0;
}

/* ---- C reference -------------------------------------------------------- */

/* Host pyramid level: 4 x uint16 per pixel, r g b in 1/256 grey level and
 * a known flag (0/1), the same data as a device level. */
typedef struct cp_level {
  int w, h;
  uint16_t *px;
} cp_level;

static uint16_t *lv_px(const cp_level *l, int x, int y) {
  return l->px + ((size_t)y * (size_t)l->w + (size_t)x) * 4;
}

static hc_status lv_new(cp_level *l, int w, int h) {
  l->w = w;
  l->h = h;
  l->px = calloc((size_t)w * (size_t)h, 4 * sizeof *l->px);
  return l->px ? HC_OK
               : hc_fail(HC_E_NOMEM, "cannot allocate %dx%d plate level", w, h);
}

/* Level 0: usable screen samples, colour scaled to 1/256 grey level. */
static void lv_from_frame(cp_level *l, const hc_image *frame,
                          const hc_image *screen) {
  for (int y = 0; y < l->h; y++)
    for (int x = 0; x < l->w; x++) {
      const uint8_t *f = hc_image_px(frame, x, y);
      uint16_t *q = lv_px(l, x, y);
      int known = *hc_image_px(screen, x, y) != 0;
      for (int ch = 0; ch < 3; ch++)
        q[ch] = known ? (uint16_t)(f[ch] << 8) : 0;
      q[3] = (uint16_t)known;
    }
}

/* Push: each coarse pixel is the mean of its known 2x2 children (children
 * past an odd edge do not exist); known when any child is. */
static void lv_push(const cp_level *f, cp_level *c) {
  for (int y = 0; y < c->h; y++)
    for (int x = 0; x < c->w; x++) {
      uint32_t t[3] = {0, 0, 0}, n = 0;
      for (int dy = 0; dy < 2; dy++)
        for (int dx = 0; dx < 2; dx++) {
          int xs = 2 * x + dx, ys = 2 * y + dy;
          if (xs >= f->w || ys >= f->h || !lv_px(f, xs, ys)[3])
            continue;
          const uint16_t *q = lv_px(f, xs, ys);
          for (int ch = 0; ch < 3; ch++)
            t[ch] += q[ch];
          n++;
        }
      uint16_t *o = lv_px(c, x, y);
      for (int ch = 0; ch < 3; ch++)
        o[ch] = mean_round(t[ch], n);
      o[3] = n > 0;
    }
}

/* Bilinear 2x upsampling of channel ch of the (complete) coarse level at
 * fine pixel (x, y), in units of 1/16 of the coarse values: weights 3/4 and
 * 1/4 along x, then along y. */
static uint32_t lv_up(const cp_level *c, int x, int y, int ch) {
  int jx = x >> 1, jy = y >> 1;
  int nx = up_neighbour(x, c->w), ny = up_neighbour(y, c->h);
  uint32_t fp = lv_px(c, jx, jy)[ch], fn = lv_px(c, nx, jy)[ch];
  uint32_t gp = lv_px(c, jx, ny)[ch], gn = lv_px(c, nx, ny)[ch];
  return 3 * (3 * fp + fn) + (3 * gp + gn);
}

/* Pull: unknown pixels of f take the upsampled coarse level. */
static void lv_pull(cp_level *f, const cp_level *c) {
  for (int y = 0; y < f->h; y++)
    for (int x = 0; x < f->w; x++) {
      uint16_t *o = lv_px(f, x, y);
      if (o[3])
        continue;
      for (int ch = 0; ch < 3; ch++)
        o[ch] = (uint16_t)((lv_up(c, x, y, ch) + 8) >> 4);
      o[3] = 1;
    }
}

/* Last pull, into the 8-bit plate: one rounding from 1/4096 grey level. */
static void pull_to_plate(hc_planes *p, const cp_level *l0, const cp_level *c) {
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++) {
      const uint8_t *f = hc_image_px(&p->frame, x, y);
      uint8_t *o = hc_image_px(&p->plate, x, y);
      int known = lv_px(l0, x, y)[3] != 0;
      for (int ch = 0; ch < 3; ch++)
        o[ch] = known ? f[ch] : (uint8_t)((lv_up(c, x, y, ch) + 2048) >> 12);
      o[3] = 255;
    }
}

static hc_status ref_pyramid(hc_planes *p, const hc_image *screen, cp_level *lv,
                             int n) {
  HC_TRY(lv_new(&lv[0], p->width, p->height));
  lv_from_frame(&lv[0], &p->frame, screen);
  for (int k = 1; k < n; k++) {
    HC_TRY(lv_new(&lv[k], (lv[k - 1].w + 1) / 2, (lv[k - 1].h + 1) / 2));
    lv_push(&lv[k - 1], &lv[k]);
  }
  /* The 1x1 top is known iff any full-resolution sample is. */
  if (!lv_px(&lv[n - 1], 0, 0)[3])
    return fail_empty();
  for (int k = n - 2; k >= 1; k--)
    lv_pull(&lv[k], &lv[k + 1]);
  if (n > 1)
    pull_to_plate(p, &lv[0], &lv[1]);
  else
    pull_to_plate(p, &lv[0], &lv[0]); /* 1x1 and known: nothing to fill */
  return HC_OK;
}

hc_status hc_cleanplate_ref(hc_planes *p, const hc_cleanplate_params *c) {
  HC_TRY(hc_planes_check_owner(p, "clean plate"));
  HC_TRY(check_planes(p, 1));
  hc_image screen;
  HC_TRY(hc_cleanplate_key_ref(&p->frame, &screen, c));
  cp_level lv[CP_MAX_LEVELS];
  memset(lv, 0, sizeof lv);
  int n = level_count(p->width, p->height);
  hc_status s = ref_pyramid(p, &screen, lv, n);
  for (int k = 0; k < n; k++)
    free(lv[k].px);
  hc_image_release(&screen);
  return s;
}

/* ---- OpenCL path -------------------------------------------------------- */

/* Device level k >= 1: ushort4 per pixel (as cp_level), rows of `pitch`
 * pixels, at pixel offset `off` of `buf`. Level 1 is written 4 pixels per
 * work-item, so its rows are pitch/2 long; coarser levels are packed. */
typedef struct cp_dlevel {
  int w, h, pitch, off;
  cl_mem buf;
} cp_dlevel;

/* Sizes of levels 1..n-1 (index 0 unused); returns the byte total. */
static size_t plan_levels(int width, int height, int pitch, cp_dlevel *lv,
                          int n) {
  size_t total = 0;
  int w = width, h = height;
  for (int k = 1; k < n; k++) {
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    lv[k] = (cp_dlevel){w, h, k == 1 ? pitch / 2 : w, 0, NULL};
    total += (size_t)lv[k].pitch * (size_t)h * 8;
  }
  return total;
}

size_t hc_cleanplate_pyramid_bytes(int width, int height) {
  if (width < 1 || height < 1 || width > HC_IMAGE_MAX_SIDE ||
      height > HC_IMAGE_MAX_SIDE)
    return 0;
  cp_dlevel lv[CP_MAX_LEVELS];
  int pitch = (int)hc_cl_round_up((size_t)width, HC_PPW);
  return plan_levels(width, height, pitch, lv, level_count(width, height));
}

/* Levels go into scratch in order; once one does not fit, it and the
 * coarser ones go into aux. The pyramid needs about 2.7 of scratch's 4
 * bytes per padded pixel; 1-row frames, where every level is as wide as
 * half the one before, fit the scratch floor (HC_PLANES_SCRATCH_MIN) up
 * to 16384 x 1 and spill their coarse tail into aux beyond. */
static hc_status place_levels(const hc_planes *p, cp_dlevel *lv, int n) {
  plan_levels(p->width, p->height, p->pitch, lv, n);
  size_t used = 0, aux_used = 0;
  int in_aux = 0;
  for (int k = 1; k < n; k++) {
    size_t bytes = (size_t)lv[k].pitch * (size_t)lv[k].h * 8;
    if (!in_aux && used + bytes <= p->scratch_bytes) {
      lv[k].buf = p->scratch_d;
      lv[k].off = (int)(used / 8);
      used += bytes;
      continue;
    }
    in_aux = 1;
    if (aux_used + bytes > HC_PLANES_AUX_BYTES)
      return hc_fail(HC_E_UNSUPPORTED,
                     "clean-plate pyramid of %dx%d does not fit the scratch "
                     "planes",
                     p->width, p->height);
    lv[k].buf = p->aux_d;
    lv[k].off = (int)(aux_used / 8);
    aux_used += bytes;
  }
  return HC_OK;
}

/* Steps (a) and (b): key into scratch, grow the actor area along rows into
 * scratch, then along columns into the plate's alpha (255 = usable sample),
 * RGB copied from the frame: the plate plane is pyramid level 0. */
static hc_status cl_key(hc_planes *p, const hc_cleanplate_params *c) {
  hc_cl *cl = p->cl;
  cl_kernel kk = hc_cl_kernel(cl, "cleanplate_key");
  cl_kernel kh = hc_cl_kernel(cl, "cleanplate_erode_h");
  cl_kernel kv = hc_cl_kernel(cl, "cleanplate_erode_v");
  if (!kk || !kh || !kv)
    return HC_E_CL;
  size_t gx = (size_t)p->pitch / HC_PPW, gy = (size_t)p->height;
  int plane = p->pitch * p->height, key_off = 0, row_off = plane;
  float ratio = c->key_ratio, min_g = c->key_min_g;
  HC_TRY(hc_cl_args(kk, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem),
                    &p->scratch_d, sizeof(int), &key_off, sizeof(int),
                    &p->width, sizeof(int), &p->pitch, sizeof(float), &ratio,
                    sizeof(float), &min_g, (size_t)0));
  HC_TRY(hc_cl_run2d(cl, kk, gx, gy, "cleanplate"));
  if (c->grow == 0)
    row_off = key_off; /* nothing to grow along rows */
  else {
    HC_TRY(hc_cl_args(kh, sizeof(cl_mem), &p->scratch_d, sizeof(int), &key_off,
                      sizeof(int), &row_off, sizeof(int), &p->width,
                      sizeof(int), &p->pitch, sizeof(int), &c->grow,
                      (size_t)0));
    HC_TRY(hc_cl_run2d(cl, kh, gx, gy, "cleanplate"));
  }
  HC_TRY(hc_cl_args(kv, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem),
                    &p->scratch_d, sizeof(int), &row_off, sizeof(cl_mem),
                    &p->plate_d, sizeof(int), &p->width, sizeof(int),
                    &p->height, sizeof(int), &p->pitch, sizeof(int), &c->grow,
                    (size_t)0));
  return hc_cl_run2d(cl, kv, gx, gy, "cleanplate");
}

/* Push from the plate (level 0) down to 1 x 1. */
static hc_status cl_push(hc_planes *p, const cp_dlevel *lv, int n) {
  hc_cl *cl = p->cl;
  cl_kernel k0 = hc_cl_kernel(cl, "cleanplate_push0");
  cl_kernel kc = hc_cl_kernel(cl, "cleanplate_push");
  if (!k0 || !kc)
    return HC_E_CL;
  HC_TRY(hc_cl_args(k0, sizeof(cl_mem), &p->plate_d, sizeof(int), &p->width,
                    sizeof(int), &p->height, sizeof(int), &p->pitch,
                    sizeof(cl_mem), &lv[1].buf, sizeof(int), &lv[1].off,
                    sizeof(int), &lv[1].pitch, (size_t)0));
  HC_TRY(hc_cl_run2d(cl, k0, (size_t)p->pitch / HC_PPW, (size_t)lv[1].h,
                     "cleanplate"));
  for (int k = 1; k + 1 < n; k++) {
    const cp_dlevel *f = &lv[k], *c = &lv[k + 1];
    HC_TRY(hc_cl_args(kc, sizeof(cl_mem), &f->buf, sizeof(int), &f->off,
                      sizeof(int), &f->w, sizeof(int), &f->h, sizeof(int),
                      &f->pitch, sizeof(cl_mem), &c->buf, sizeof(int), &c->off,
                      sizeof(int), &c->pitch, (size_t)0));
    HC_TRY(hc_cl_run2d(cl, kc, (size_t)c->w, (size_t)c->h, "cleanplate"));
  }
  return HC_OK;
}

/* Pull from 1 x 1 up into the plate. */
static hc_status cl_pull(hc_planes *p, const cp_dlevel *lv, int n) {
  hc_cl *cl = p->cl;
  cl_kernel k0 = hc_cl_kernel(cl, "cleanplate_pull0");
  cl_kernel kc = hc_cl_kernel(cl, "cleanplate_pull");
  if (!k0 || !kc)
    return HC_E_CL;
  for (int k = n - 2; k >= 1; k--) {
    const cp_dlevel *f = &lv[k], *c = &lv[k + 1];
    HC_TRY(hc_cl_args(kc, sizeof(cl_mem), &f->buf, sizeof(int), &f->off,
                      sizeof(int), &f->pitch, sizeof(cl_mem), &c->buf,
                      sizeof(int), &c->off, sizeof(int), &c->w, sizeof(int),
                      &c->h, sizeof(int), &c->pitch, (size_t)0));
    HC_TRY(hc_cl_run2d(cl, kc, (size_t)f->w, (size_t)f->h, "cleanplate"));
  }
  HC_TRY(hc_cl_args(k0, sizeof(cl_mem), &p->plate_d, sizeof(int), &p->pitch,
                    sizeof(cl_mem), &lv[1].buf, sizeof(int), &lv[1].off,
                    sizeof(int), &lv[1].w, sizeof(int), &lv[1].h, sizeof(int),
                    &lv[1].pitch, (size_t)0));
  return hc_cl_run2d(cl, k0, (size_t)p->pitch / HC_PPW, (size_t)p->height,
                     "cleanplate");
}

/* Known flag of the 1 x 1 top level (one small blocking read). */
static hc_status cl_top_known(hc_planes *p, const cp_dlevel *lv, int n,
                              int *known) {
  uint16_t q[4];
  if (n == 1) { /* 1x1 frame: the plate pixel itself, flag in alpha */
    uint8_t px[4];
    HC_TRY(hc_cl_read(p->cl, p->plate_d, 0, sizeof px, px));
    *known = px[3] != 0;
    return HC_OK;
  }
  const cp_dlevel *t = &lv[n - 1];
  HC_TRY(hc_cl_read(p->cl, t->buf, (size_t)t->off * 8, sizeof q, q));
  *known = q[3] != 0;
  return HC_OK;
}

hc_status hc_cleanplate_cl(hc_planes *p, const hc_cleanplate_params *c) {
  HC_TRY(hc_planes_check_owner(p, "clean plate"));
  HC_TRY(check_planes(p, 0));
  HC_TRY(hc_cleanplate_check(c));
  if (!p->cl)
    return hc_fail(HC_E_INVAL, "clean plate on OpenCL needs device planes");
  cp_dlevel lv[CP_MAX_LEVELS];
  int n = level_count(p->width, p->height), known = 0;
  HC_TRY(place_levels(p, lv, n));
  hc_plate_cache_drop(p); /* the device plate is rewritten from here on */
  HC_TRY(cl_key(p, c));
  if (n > 1)
    HC_TRY(cl_push(p, lv, n));
  HC_TRY(cl_top_known(p, lv, n, &known));
  if (!known)
    return fail_empty();
  /* A known 1x1 plate is the frame pixel with alpha 255 already. */
  return n > 1 ? cl_pull(p, lv, n) : HC_OK;
}

/* ---- stage -------------------------------------------------------------- */

static int cleanplate_enabled(const hc_seg_config *c) {
  (void)c;
  return 0; /* run on request (hc_pipeline_estimate_plate), not per frame */
}
static hc_status cleanplate_process(hc_planes *p, const hc_seg_config *c) {
  return hc_cleanplate_ref(p, &c->cleanplate);
}
static hc_status cleanplate_process_cl(hc_planes *p, const hc_seg_config *c) {
  return hc_cleanplate_cl(p, &c->cleanplate);
}

const hc_stage hc_stage_cleanplate = {"cleanplate", cleanplate_enabled,
                                      cleanplate_process,
                                      cleanplate_process_cl};

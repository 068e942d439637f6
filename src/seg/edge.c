#include "edge.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

void hc_edge_thresholds(const hc_edge_params *e, long long *alpha_milli,
                        long long *contrast_sq) {
  *alpha_milli = llround((double)e->alpha * 1000.0);
  *contrast_sq = llround((double)e->contrast * (double)e->contrast);
}

hc_status hc_edge_check(const hc_edge_params *e) {
  if (e->window < 1 || e->window > HC_EDGE_MAX_WINDOW)
    return hc_fail(HC_E_INVAL, "edge window %d outside 1..%d", e->window,
                   HC_EDGE_MAX_WINDOW);
  /* alpha is applied in steps of 0.001 (edge.h): a smaller nonzero one
   * would switch the stage on with a threshold of 0 */
  if (!(e->alpha == 0 || (e->alpha >= 0.001f && e->alpha < 1)) ||
      !(e->contrast >= 0 && e->contrast <= 255))
    return hc_fail(HC_E_INVAL,
                   "edge alpha %g / contrast %g outside 0 or [0.001, 1) / "
                   "0..255",
                   e->alpha, e->contrast);
  return HC_OK;
}

static hc_status check_edge(const hc_planes *p, const hc_edge_params *e) {
  HC_TRY(hc_edge_check(e));
  if (p->width <= 0 || p->height <= 0)
    return hc_fail(HC_E_INVAL, "edge refinement on an empty %dx%d image",
                   p->width, p->height);
  return HC_OK;
}

/* What the 3x3 neighbourhood inside the image holds: bit 0 foreground,
 * bit 1 other pixels (3: a band pixel; 1 at a foreground pixel: solid). */
static int mix3(const uint8_t *fg, int w, int h, int x, int y) {
  int m = 0;
  for (int yy = y - 1; yy <= y + 1; yy++)
    for (int xx = x - 1; xx <= x + 1; xx++)
      if (xx >= 0 && xx < w && yy >= 0 && yy < h)
        m |= fg[(size_t)yy * w + xx] ? 1 : 2;
  return m;
}

/* 1 foreground, 0 background, -1 keep the label (edge.h). */
static int decide(const hc_planes *p, const uint8_t *fg, int x, int y, int r,
                  long long alpha_milli, long long contrast_sq) {
  int w = p->width, h = p->height;
  long long n = 0, s[3] = {0, 0, 0};
  for (int yy = y - r; yy <= y + r; yy++)
    for (int xx = x - r; xx <= x + r; xx++) {
      if (xx < 0 || xx >= w || yy < 0 || yy >= h || mix3(fg, w, h, xx, yy) != 1)
        continue;
      const uint8_t *q = hc_image_px(&p->frame, xx, yy);
      n++;
      for (int k = 0; k < 3; k++)
        s[k] += q[k];
    }
  if (n == 0)
    return -1;
  const uint8_t *c = hc_image_px(&p->frame, x, y);
  const uint8_t *b = hc_image_px(&p->plate, x, y);
  long long dd = 0, ed = 0;
  for (int k = 0; k < 3; k++) {
    long long d = s[k] - n * b[k], e = n * ((long long)c[k] - b[k]);
    dd += d * d;
    ed += e * d;
  }
  if (dd == 0 || dd < contrast_sq * n * n) /* dd = 0: no alpha at all */
    return -1;
  return 1000 * ed > alpha_milli * dd;
}

hc_status hc_edge_ref(hc_planes *p, const hc_edge_params *e) {
  HC_TRY(check_edge(p, e));
  HC_TRY(hc_planes_need_host_frame(p, "edge"));
  int w = p->width, h = p->height;
  uint8_t *fg = malloc((size_t)w * (size_t)h);
  if (!fg)
    return hc_fail(HC_E_NOMEM, "edge refinement plane for %dx%d", w, h);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      fg[(size_t)y * w + x] = *hc_image_px(&p->label, x, y) == HC_FG;
  long long am, cs;
  hc_edge_thresholds(e, &am, &cs);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      if (mix3(fg, w, h, x, y) != 3)
        continue;
      uint8_t *l = hc_image_px(&p->label, x, y);
      if (*l == HC_SHADOW) /* the shadow stage's call */
        continue;
      int v = decide(p, fg, x, y, e->window, am, cs);
      if (v >= 0 && v != fg[(size_t)y * w + x])
        *l = v ? HC_FG : HC_BG;
    }
  free(fg);
  return HC_OK;
}

/* The kernels read a copy of the label in scratch (with the list of the
 * 8-pixel blocks near the outline behind it) and write the label where a
 * pixel changes. */
hc_status hc_edge_cl(hc_planes *p, const hc_edge_params *e) {
  HC_TRY(check_edge(p, e));
  hc_cl *cl = p->cl;
  if (!cl)
    return hc_fail(HC_E_INVAL, "edge refinement on OpenCL needs device planes");
  p->flags_valid = 0; /* it may add foreground the flags do not show */
  size_t bytes = hc_planes_bytes(p, 1), gx = (size_t)(p->pitch / HC_PPW);
  if (p->height > 65535 || gx > 65535) /* the list's 16-bit fields */
    return hc_fail(HC_E_INVAL,
                   "edge refinement: %dx%d is too large for its "
                   "block list",
                   p->width, p->height);
  /* edge_near_outline and edge_row_bits read up to 32 bytes past it */
  size_t list_at = hc_cl_round_up(bytes + 64, 64);
  if (list_at + gx * (size_t)p->height * 4 > p->scratch_bytes ||
      list_at > INT32_MAX)
    return hc_fail(HC_E_INVAL, "edge label copy for %dx%d exceeds scratch",
                   p->width, p->height);
  cl_kernel find = hc_cl_kernel(cl, "edge_find");
  cl_kernel refine = hc_cl_kernel(cl, "edge_refine");
  if (!find || !refine)
    return HC_E_CL;
  int at = (int)list_at;
  HC_TRY(hc_cl_copy(cl, p->label_d, p->scratch_d, bytes));
  HC_TRY(hc_cl_fill(cl, p->aux_d, 0, sizeof(cl_uint)));
  HC_TRY(hc_cl_args(find, sizeof(cl_mem), &p->scratch_d, sizeof(cl_mem),
                    &p->aux_d, sizeof(int), &p->width, sizeof(int), &p->height,
                    sizeof(int), &p->pitch, sizeof(int), &at, (size_t)0));
  HC_TRY(hc_cl_run2d(cl, find, gx, (size_t)p->height, "edge"));
  cl_uint n = 0;
  HC_TRY(hc_cl_read(cl, p->aux_d, 0, sizeof n, &n));
  if (n == 0)
    return HC_OK;
  long long am, cs;
  hc_edge_thresholds(e, &am, &cs);
  cl_long alpha_milli = am, contrast_sq = cs;
  int count = (int)n;
  HC_TRY(hc_cl_args(
      refine, sizeof(cl_mem), &p->scratch_d, sizeof(int), &at, sizeof(int),
      &count, sizeof(cl_mem), &p->label_d, sizeof(cl_mem), &p->frame_d,
      sizeof(cl_mem), &p->plate_d, sizeof(int), &p->width, sizeof(int),
      &p->height, sizeof(int), &p->pitch, sizeof(int), &e->window,
      sizeof(cl_long), &alpha_milli, sizeof(cl_long), &contrast_sq, (size_t)0));
  /* A round global size: for a prime n PoCL would run n groups of one. */
  return hc_cl_run2d_local(cl, refine, hc_cl_round_up(n, 16), 1, 16, 1, "edge");
}

static int edge_enabled(const hc_seg_config *c) { return c->edge.alpha > 0; }
static hc_status edge_process(hc_planes *p, const hc_seg_config *c) {
  return hc_edge_ref(p, &c->edge);
}
static hc_status edge_process_cl(hc_planes *p, const hc_seg_config *c) {
  return hc_edge_cl(p, &c->edge);
}

const hc_stage hc_stage_edge = {"edge", edge_enabled, edge_process,
                                edge_process_cl};

#include "bgsub.h"

#include <math.h>

/* d = sin(angle) * conf + wb * |nf - nb| / (nb + 16) over one division:
 * sin = |F x B| / (nf nb) (the cross product of whole channel values is
 * exact in float, unlike 1 - cos^2 near parallel colours), conf = m / (m +
 * dark_weight); the kernel (bgsub_diff8) does the same operations in the
 * same order. */
float hc_bgsub_parts(const uint8_t *f, const uint8_t *b, float wb,
                     float dark_weight, float *den) {
  float fr = f[0], fg = f[1], fb = f[2], br = b[0], bg = b[1], bb = b[2];
  float ff = fr * fr + fg * fg + fb * fb;
  float pp = br * br + bg * bg + bb * bb;
  float cx = fg * bb - fb * bg, cy = fb * br - fr * bb, cz = fr * bg - fg * br;
  float cr = sqrtf(cx * cx + cy * cy + cz * cz);
  float nf = sqrtf(ff), nb = sqrtf(pp);
  float q = nf * nb;
  q = q > 0.0f ? q : 1.0f; /* a black pixel has no direction: cr = 0 */
  /* Sensor noise turns the direction of near-black colours at random: the
   * angle counts in proportion m / (m + dark_weight), m the darker norm. */
  float m = fminf(nf, nb);
  float cn = dark_weight > 0.0f ? m : 1.0f;
  float cd = dark_weight > 0.0f ? m + dark_weight : 1.0f;
  float nb16 = nb + 16.0f;
  float num = cr * cn * nb16 + wb * fabsf(nf - nb) * q * cd;
  *den = q * cd * nb16;
  return num;
}

float hc_bgsub_diff(const uint8_t *f, const uint8_t *b, float wb,
                    float dark_weight) {
  float den, num = hc_bgsub_parts(f, b, wb, dark_weight, &den);
  return num / den;
}

int hc_bgsub_bin(float d) {
  int bin = (int)(d * HC_BGSUB_BIN_SCALE);
  return bin < 0 ? 0 : (bin >= HC_BGSUB_BINS ? HC_BGSUB_BINS - 1 : bin);
}

int hc_bgsub_threshold_bin(const uint32_t hist[HC_BGSUB_BINS],
                           const hc_bgsub_params *p) {
  uint64_t cum[HC_BGSUB_BINS], n = 0;
  for (int i = 0; i < HC_BGSUB_BINS; i++)
    cum[i] = (n += hist[i]);
  uint64_t half = (n + 1) / 2;
  int m = 0;
  while (m < HC_BGSUB_BINS - 1 && cum[m] < half)
    m++;
  /* MAD: smallest delta with half of the pixels within m +- delta. */
  int mad = 0;
  for (; mad < HC_BGSUB_BINS; mad++) {
    int hi = m + mad < HC_BGSUB_BINS ? m + mad : HC_BGSUB_BINS - 1;
    uint64_t below = m - mad - 1 >= 0 ? cum[m - mad - 1] : 0;
    if (cum[hi] - below >= half)
      break;
  }
  float t = (float)m + p->k * 1.4826f * (float)mad;
  float floor_t = p->min_threshold * HC_BGSUB_BIN_SCALE;
  return (int)floorf(t > floor_t ? t : floor_t);
}

hc_status hc_bgsub_ref(hc_planes *p, const hc_bgsub_params *prm,
                       float *threshold) {
  HC_TRY(hc_planes_need_host_frame(p, "bgsub"));
  uint32_t hist[HC_BGSUB_BINS] = {0};
  /* Written for clarity: the difference is computed twice, once for the
   * histogram and once for the decision. The decision takes the sampled
   * rows' bins, as the kernel does, and the other rows' difference without
   * its division (hc_bgsub_above). */
  int step = hc_bgsub_row_step(p->width, p->height);
  for (int y = 0; y < p->height; y += step)
    for (int x = 0; x < p->width; x++) {
      float d = hc_bgsub_diff(hc_image_px(&p->frame, x, y),
                              hc_image_px(&p->plate, x, y),
                              prm->brightness_weight, prm->dark_weight);
      hist[hc_bgsub_bin(d)]++;
    }
  int tb = hc_bgsub_threshold_bin(hist, prm);
  p->flags_valid = 0; /* the device's block flags are not this label's */
  for (int y = 0; y < p->height; y++) {
    uint8_t *out = hc_image_row(&p->label, y);
    for (int x = 0; x < p->width; x++) {
      const uint8_t *f = hc_image_px(&p->frame, x, y);
      const uint8_t *b = hc_image_px(&p->plate, x, y);
      int local = *hc_image_px(&p->spread, x, y); /* per-pixel floor */
      int t = tb > local ? tb : local, fg;
      float den, num = hc_bgsub_parts(f, b, prm->brightness_weight,
                                      prm->dark_weight, &den);
      if (y % step == 0)
        fg = hc_bgsub_bin(num / den) > t;
      else
        fg = hc_bgsub_above(num, den, t);
      out[x] = fg ? HC_FG : HC_BG;
    }
  }
  if (threshold)
    *threshold = (float)(tb + 1) / HC_BGSUB_BIN_SCALE;
  return HC_OK;
}

/* Bins of the sampled rows into scratch (bgsub_bins, which bgsub_label
 * reads again), then their histogram (bgsub_hist). */
static hc_status bgsub_cl_hist(hc_planes *p, const hc_bgsub_params *prm,
                               size_t rows, int step,
                               uint32_t hist[HC_BGSUB_BINS]) {
  hc_cl *cl = p->cl;
  cl_kernel kb = hc_cl_kernel(cl, "bgsub_bins");
  cl_kernel kh = hc_cl_kernel(cl, "bgsub_hist");
  if (!kb || !kh)
    return HC_E_CL;
  float wb = prm->brightness_weight, dw = prm->dark_weight;
  int nrows = (int)rows;
  HC_TRY(hc_cl_args(kb, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem),
                    &p->plate_d, sizeof(cl_mem), &p->scratch_d, sizeof(int),
                    &p->pitch, sizeof(int), &step, sizeof(float), &wb,
                    sizeof(float), &dw, (size_t)0));
  size_t gx = ((size_t)p->pitch + HC_BGSUB_COLS - 1) / HC_BGSUB_COLS;
  HC_TRY(hc_cl_run2d(cl, kb, gx, rows, "bgsub"));
  HC_TRY(hc_cl_fill(cl, p->aux_d, 0, HC_BGSUB_BINS * sizeof(uint32_t)));
  HC_TRY(hc_cl_args(kh, sizeof(cl_mem), &p->scratch_d, sizeof(cl_mem),
                    &p->aux_d, sizeof(int), &p->width, sizeof(int), &nrows,
                    sizeof(int), &p->pitch, (size_t)0));
  /* Groups of one work-item: each counts in its own local histogram. */
  HC_TRY(hc_cl_run2d_local(cl, kh, HC_BGSUB_GROUPS, 1, 1, 1, "bgsub"));
  return hc_cl_read(cl, p->aux_d, 0, HC_BGSUB_BINS * sizeof(uint32_t), hist);
}

hc_status hc_bgsub_cl(hc_planes *p, const hc_bgsub_params *prm,
                      float *threshold) {
  hc_cl *cl = p->cl;
  cl_kernel k = hc_cl_kernel(cl, "bgsub_label");
  if (!k)
    return HC_E_CL;
  int step = hc_bgsub_row_step(p->width, p->height);
  size_t rows = (size_t)(p->height + step - 1) / (size_t)step;
  if (rows * (size_t)p->pitch * sizeof(uint16_t) > p->scratch_bytes)
    return hc_fail(HC_E_SIZE, "bgsub: scratch too small for %zu bin rows",
                   rows);
  uint32_t hist[HC_BGSUB_BINS];
  HC_TRY(bgsub_cl_hist(p, prm, rows, step, hist));
  int tb = hc_bgsub_threshold_bin(hist, prm);
  float wb = prm->brightness_weight, dw = prm->dark_weight;
  p->flags_valid = 0;
  HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem), &p->plate_d,
                    sizeof(cl_mem), &p->scratch_d, sizeof(cl_mem), &p->spread_d,
                    sizeof(cl_mem), &p->label_d, sizeof(cl_mem), &p->flags_d,
                    sizeof(int), &p->width, sizeof(int), &p->height,
                    sizeof(int), &p->pitch, sizeof(int), &step, sizeof(int),
                    &tb, sizeof(float), &wb, sizeof(float), &dw, sizeof(int),
                    &p->spread_any, (size_t)0));
  size_t gx = ((size_t)p->pitch + HC_BGSUB_COLS - 1) / HC_BGSUB_COLS;
  HC_TRY(hc_cl_run2d(cl, k, gx, (size_t)p->height, "bgsub"));
  p->flags_valid = 1;
  if (threshold)
    *threshold = (float)(tb + 1) / HC_BGSUB_BIN_SCALE;
  return HC_OK;
}

static int bgsub_enabled(const hc_seg_config *c) { return c->bgsub.enabled; }
static hc_status bgsub_process(hc_planes *p, const hc_seg_config *c) {
  return hc_bgsub_ref(p, &c->bgsub, NULL);
}
static hc_status bgsub_process_cl(hc_planes *p, const hc_seg_config *c) {
  return hc_bgsub_cl(p, &c->bgsub, NULL);
}

const hc_stage hc_stage_bgsub = {"bgsub", bgsub_enabled, bgsub_process,
                                 bgsub_process_cl};

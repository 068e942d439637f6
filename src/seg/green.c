#include "green.h"

#include "plate_cache.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Eq. 2 with +1 on both sides (green.h). A quotient a/b of integers in
 * 1..256 is never a midpoint between two halves and never closer to one
 * than 1/(b * 4096) >= 2^-20 (relative), far more than the 2.5 ulp
 * (2^-21.7) OpenCL allows a division to be off: every device rounds it to
 * the half of the exact quotient. */
float hc_green_factor(uint8_t g, uint8_t c) {
  return hc_half_round(((float)g + 1.0f) / ((float)c + 1.0f));
}

int hc_green_bgf_pixel(const uint8_t *f, float tau1, float tau2) {
  float r = f[0], g = f[1], b = f[2];
  return g - r > tau1 && g - b > tau2; /* eq. 1 */
}

int hc_green_agf_factor(float phi_f, float phi_b, float alpha, float t) {
  /* Eq. 4 times phi_f (> 0): no division, the same on the device. */
  float lo = (1.0f - t * phi_b) * phi_f;
  float hi = (1.0f + t * phi_b) * phi_f;
  return phi_b > alpha && phi_f > alpha && lo < phi_b && phi_b < hi;
}

/* Negated tests also catch NaN. */
/* Every parameter, whichever mode uses it: a bad value is an error when
 * it is set, not when a later mode would read it. */
hc_status hc_green_check(const hc_green_params *g) {
  if (g->mode != HC_GREEN_NONE && g->mode != HC_GREEN_BGF &&
      g->mode != HC_GREEN_AGF)
    return hc_fail(HC_E_INVAL, "green mode %d unknown", (int)g->mode);
  if (!(g->tau1 >= -255 && g->tau1 <= 255 && g->tau2 >= -255 && g->tau2 <= 255))
    return hc_fail(HC_E_INVAL, "bgf thresholds %g, %g outside -255..255",
                   g->tau1, g->tau2);
  if (!(g->alpha1 > 0 && g->alpha2 > 0 && isfinite(g->alpha1) &&
        isfinite(g->alpha2)))
    return hc_fail(HC_E_INVAL, "agf alpha %g, %g must be finite and positive",
                   g->alpha1, g->alpha2);
  if (!(g->t > 0 && g->t < 4))
    return hc_fail(HC_E_INVAL, "agf tolerance t %g outside (0, 4)", g->t);
  return HC_OK;
}

static void bgf_ref(hc_planes *p, const hc_green_params *g) {
  for (int y = 0; y < p->height; y++) {
    uint8_t *lab = hc_image_row(&p->label, y);
    for (int x = 0; x < p->width; x++)
      if (lab[x] == HC_FG &&
          hc_green_bgf_pixel(hc_image_px(&p->frame, x, y), g->tau1, g->tau2))
        lab[x] = HC_BG;
  }
}

/* The factor planes phi1, phi2 of an RGBA image, w*h each, at fac and
 * fac + w*h (the device works out the same per window row, green_agf). */
static void agf_factors_of(const hc_image *im, float *fac) {
  size_t n = (size_t)im->width * (size_t)im->height;
  for (int y = 0; y < im->height; y++)
    for (int x = 0; x < im->width; x++) {
      const uint8_t *c = hc_image_px(im, x, y);
      size_t i = (size_t)y * (size_t)im->width + (size_t)x;
      fac[i] = hc_green_factor(c[1], c[0]);
      fac[n + i] = hc_green_factor(c[1], c[2]);
    }
}

/* The factor planes of the given images (each 2 w*h floats), in order,
 * in one allocation. */
static hc_status agf_factors(const hc_planes *p, const hc_image *const *im,
                             int nim, float **fac) {
  size_t n = (size_t)p->width * (size_t)p->height;
  float *f = malloc(2 * (size_t)nim * n * sizeof *f);
  if (!f)
    return hc_fail(HC_E_NOMEM, "green factors of %dx%d", p->width, p->height);
  for (int k = 0; k < nim; k++)
    agf_factors_of(im[k], f + 2 * (size_t)k * n);
  *fac = f;
  return HC_OK;
}

static int clampi(int v, int hi) { return v < 0 ? 0 : (v > hi ? hi : v); }

/* 5x5 mean with replicated border: each column summed top to bottom, the
 * five column sums added left to right, times 0.04f; the kernel adds in
 * this order (it shares the column sums of 16 neighbouring pixels). For a
 * uniform window the sum 25v is exact and 25v * 0.04f rounds back to v:
 * 0.04f is 1/25 within 2.3e-8 relative, less than half an ulp. */
static float agf_mean5(const float *pl, int w, int h, int x, int y) {
  float s = 0.0f;
  for (int dx = -2; dx <= 2; dx++) {
    const float *col = pl + clampi(x + dx, w - 1);
    float cs = 0.0f;
    for (int dy = -2; dy <= 2; dy++)
      cs += col[(size_t)clampi(y + dy, h - 1) * (size_t)w];
    s += cs;
  }
  return s * 0.04f;
}

static hc_status agf_ref(hc_planes *p, const hc_green_params *g) {
  int w = p->width, h = p->height;
  size_t n = (size_t)w * (size_t)h;
  float *fac;
  const hc_image *im[2] = {&p->frame, &p->plate};
  HC_TRY(agf_factors(p, im, 2, &fac));
  for (int y = 0; y < h; y++) {
    uint8_t *lab = hc_image_row(&p->label, y);
    for (int x = 0; x < w; x++) {
      if (lab[x] != HC_FG)
        continue;
      float f1 = agf_mean5(fac, w, h, x, y);
      float f2 = agf_mean5(fac + n, w, h, x, y);
      float b1 = agf_mean5(fac + 2 * n, w, h, x, y);
      float b2 = agf_mean5(fac + 3 * n, w, h, x, y);
      if (hc_green_agf_factor(f1, b1, g->alpha1, g->t) &&
          hc_green_agf_factor(f2, b2, g->alpha2, g->t))
        lab[x] = HC_BG; /* eqs. 3-4 hold for i = 1 and 2 */
    }
  }
  free(fac);
  return HC_OK;
}

hc_status hc_green_plate_pass_ref(const hc_planes *p, float alpha1,
                                  float alpha2, uint8_t *bits) {
  int w = p->width, h = p->height;
  size_t n = (size_t)w * (size_t)h;
  float *fac; /* the plate alone: the frame plane may not even exist */
  const hc_image *plate = &p->plate;
  HC_TRY(agf_factors(p, &plate, 1, &fac));
  memset(bits, 0, hc_planes_bytes(p, 1) / 8);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      size_t i = (size_t)y * (size_t)p->pitch + (size_t)x;
      if (agf_mean5(fac, w, h, x, y) > alpha1 &&
          agf_mean5(fac + n, w, h, x, y) > alpha2)
        bits[i / 8] |= (uint8_t)(1u << (i % 8));
    }
  free(fac);
  return HC_OK;
}

hc_status hc_green_ref(hc_planes *p, const hc_green_params *g) {
  HC_TRY(hc_green_check(g));
  if (g->mode != HC_GREEN_NONE)
    HC_TRY(hc_planes_need_host_frame(p, "green"));
  if (g->mode == HC_GREEN_BGF)
    bgf_ref(p, g);
  else if (g->mode == HC_GREEN_AGF)
    return agf_ref(p, g);
  return HC_OK;
}

static cl_kernel green_kernel(hc_planes *p, const char *name) {
  cl_kernel k = hc_cl_kernel(p->cl, name);
  if (!k)
    hc_fail(HC_E_CL, "kernel %s missing from the program", name);
  return k;
}

static hc_status bgf_cl(hc_planes *p, const hc_green_params *g) {
  cl_kernel k = green_kernel(p, "green_bgf");
  if (!k)
    return HC_E_CL;
  HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem), &p->label_d,
                    sizeof(int), &p->width, sizeof(int), &p->pitch,
                    sizeof(float), &g->tau1, sizeof(float), &g->tau2,
                    (size_t)0));
  return hc_cl_run2d(p->cl, k, (size_t)p->pitch / HC_PPW, (size_t)p->height,
                     "green");
}

/* green_agf and green_plate_pass: HC_GREEN_COLS x HC_GREEN_ROWS pixels per
 * work-item (kernels/shared.h); 16 pixels share more of their window
 * columns than 8 (24 factor lanes for 16 pixels instead of 16 for 8). */

/* Builds the plate pass mask of the cache for the alphas of g. */
static hc_status agf_build_pass(hc_planes *p, hc_plate_cache *c,
                                const hc_green_params *g) {
  cl_kernel k = green_kernel(p, "green_plate_pass");
  if (!k)
    return HC_E_CL;
  if (!c->green_pass_d)
    HC_TRY(
        hc_cl_buffer(p->cl, hc_plate_cache_green_bytes(p), &c->green_pass_d));
  if (!c->green_means_d)
    HC_TRY(
        hc_cl_buffer(p->cl, hc_plate_cache_means_bytes(p), &c->green_means_d));
  HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->plate_d, sizeof(cl_mem),
                    &c->green_pass_d, sizeof(cl_mem), &c->green_means_d,
                    sizeof(int), &p->width, sizeof(int), &p->height,
                    sizeof(int), &p->pitch, sizeof(float), &g->alpha1,
                    sizeof(float), &g->alpha2, (size_t)0));
  size_t gx = ((size_t)p->pitch + HC_GREEN_COLS - 1) / HC_GREEN_COLS;
  size_t gy = ((size_t)p->height + HC_GREEN_ROWS - 1) / HC_GREEN_ROWS;
  HC_TRY(hc_cl_run2d(p->cl, k, gx, gy, "green"));
  c->green_valid = 1;
  return HC_OK;
}

/* The plate pass mask for this frame in *pass, or *use_pass = 0 to run
 * without it. The mask costs the plate's half of AGF on every pixel, a
 * few frames' worth of AGF on sparse foreground, so it is built on the
 * second frame with the same plate and alphas: a plate estimated per frame
 * (hc_cleanplate) never pays for it. */
static hc_status agf_plate_pass(hc_planes *p, const hc_green_params *g,
                                cl_mem *pass, cl_mem *means, int *use_pass) {
  hc_plate_cache *c = p->plate_cache;
  if (p->lender) { /* the lender's cache, as it is: lanes only read it */
    *use_pass = c && c->green_valid && c->green_alpha1 == g->alpha1 &&
                c->green_alpha2 == g->alpha2;
    *pass = *use_pass ? c->green_pass_d : p->label_d;
    *means = *use_pass ? c->green_means_d : p->scratch_d;
    return HC_OK;
  }
  HC_TRY(hc_plate_cache_get(p, &c));
  if (c->green_alpha1 != g->alpha1 || c->green_alpha2 != g->alpha2) {
    c->green_valid = 0;
    c->green_frames = 0;
    c->green_alpha1 = g->alpha1;
    c->green_alpha2 = g->alpha2;
  }
  if (!c->green_valid && c->green_frames++ >= 1)
    HC_TRY(agf_build_pass(p, c, g));
  *use_pass = c->green_valid;
  /* Without a mask the kernel never reads it: any buffer will do. */
  *pass = c->green_valid ? c->green_pass_d : p->label_d;
  *means = c->green_valid ? c->green_means_d : p->scratch_d;
  return HC_OK;
}

/* One pass: each work-item owns HC_GREEN_COLS pixels of HC_GREEN_ROWS rows
 * and works out the factors of its windows from the frame where a window
 * holds a foreground pixel that the plate pass mask lets through, the
 * plate's means coming from the plate cache (from the plate itself on a
 * plate's first frame); no frame factor planes, no scratch. */
static hc_status agf_cl(hc_planes *p, const hc_green_params *g) {
  cl_kernel k = green_kernel(p, "green_agf");
  if (!k)
    return HC_E_CL;
  cl_mem pass, means;
  int use_pass;
  HC_TRY(agf_plate_pass(p, g, &pass, &means, &use_pass));
  size_t gx = ((size_t)p->pitch + HC_GREEN_COLS - 1) / HC_GREEN_COLS;
  size_t gy = ((size_t)p->height + HC_GREEN_ROWS - 1) / HC_GREEN_ROWS;
  HC_TRY(hc_cl_args(
      k, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem), &p->plate_d,
      sizeof(cl_mem), &pass, sizeof(cl_mem), &means, sizeof(cl_mem),
      &p->label_d, sizeof(cl_mem), &p->flags_d, sizeof(int), &p->width,
      sizeof(int), &p->height, sizeof(int), &p->pitch, sizeof(float),
      &g->alpha1, sizeof(float), &g->alpha2, sizeof(float), &g->t, sizeof(int),
      &use_pass, sizeof(int), &p->flags_valid, (size_t)0));
  return hc_cl_run2d(p->cl, k, gx, gy, "green");
}

hc_status hc_green_prepare(hc_planes *p, const hc_green_params *g) {
  HC_TRY(hc_green_check(g));
  if (!p->cl || p->lender || g->mode != HC_GREEN_AGF)
    return HC_OK;
  hc_plate_cache *c;
  HC_TRY(hc_plate_cache_get(p, &c));
  if (c->green_valid && c->green_alpha1 == g->alpha1 &&
      c->green_alpha2 == g->alpha2)
    return HC_OK;
  c->green_valid = 0; /* until the build below has been queued */
  c->green_frames = 0;
  c->green_alpha1 = g->alpha1;
  c->green_alpha2 = g->alpha2;
  return agf_build_pass(p, c, g);
}

hc_status hc_green_cl(hc_planes *p, const hc_green_params *g) {
  HC_TRY(hc_green_check(g));
  if (!p->cl)
    return hc_fail(HC_E_INVAL, "green: planes have no OpenCL device");
  if (g->mode == HC_GREEN_BGF)
    return bgf_cl(p, g);
  if (g->mode == HC_GREEN_AGF)
    return agf_cl(p, g);
  return HC_OK;
}

static int green_enabled(const hc_seg_config *c) {
  return c->green.mode != HC_GREEN_NONE;
}
static hc_status green_process(hc_planes *p, const hc_seg_config *c) {
  return hc_green_ref(p, &c->green);
}
static hc_status green_process_cl(hc_planes *p, const hc_seg_config *c) {
  return hc_green_cl(p, &c->green);
}

const hc_stage hc_stage_green = {"green", green_enabled, green_process,
                                 green_process_cl};

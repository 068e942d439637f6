#include "shadow.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define SH_PI_4 0.78539816339744830962f
#define SH_PI_2 1.57079632679489661923f

/* ---- per-pixel quantities (kernels/shadow.cl computes the same) ---- */

float hc_shadow_factor(float f, float b) { return (f + 1.0f) / (b + 1.0f); }

/* Cephes atanf on [0, 1]: above tan(pi/8) reduce by atan(t) = pi/4 +
 * atan((t - 1) / (t + 1)); then an odd polynomial, error ~1e-7. */
static float atan01(float t) {
  float x = t, y0 = 0.0f;
  if (t > 0.41421356f) {
    x = (t - 1.0f) / (t + 1.0f);
    y0 = SH_PI_4;
  }
  float z = x * x;
  float p =
      (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) *
           z -
       3.33329491539e-1f) *
          z * x +
      x;
  return y0 + p;
}

float hc_shadow_atan_ratio(float n, float d) {
  /* Channels are whole numbers, so max(., 1) only changes a 0/0. */
  float lo = fminf(n, d), hi = fmaxf(fmaxf(n, d), 1.0f);
  float a = atan01(lo / hi);
  return n > d ? SH_PI_2 - a : a; /* atan(n/d) = pi/2 - atan(d/n) */
}

void hc_shadow_hsv(const uint8_t *px, float hsv[3]) {
  float r = px[0], g = px[1], b = px[2];
  float mx = fmaxf(r, fmaxf(g, b)), mn = fminf(r, fminf(g, b)), d = mx - mn;
  float h = 0.0f;
  if (d > 0.0f) {
    if (mx == r)
      h = 60.0f * (g - b) / d;
    else if (mx == g)
      h = 60.0f * (b - r) / d + 120.0f;
    else
      h = 60.0f * (r - g) / d + 240.0f;
    if (h < 0.0f)
      h += 360.0f;
  }
  hsv[0] = h;
  hsv[1] = mx > 0.0f ? d / mx : 0.0f;
  hsv[2] = mx;
}

float hc_shadow_hue_diff(float h1, float h2) {
  float d = fabsf(h1 - h2);
  return d > 180.0f ? 360.0f - d : d;
}

void hc_shadow_c1c2c3(const uint8_t *px, float c[3]) {
  float r = px[0], g = px[1], b = px[2];
  c[0] = hc_shadow_atan_ratio(r, fmaxf(g, b));
  c[1] = hc_shadow_atan_ratio(g, fmaxf(r, b));
  c[2] = hc_shadow_atan_ratio(b, fmaxf(r, g));
}

void hc_shadow_nrgb(const uint8_t *px, float *r, float *b) {
  /* Black has no chromaticity; max(sum, 1) gives it (0, 0), which never
   * decides anything: eq. 9 rejects a black plate, `dark` a black frame. */
  float n = fmaxf((float)px[0] + (float)px[1] + (float)px[2], 1.0f);
  *r = (float)px[0] / n;
  *b = (float)px[2] / n;
}

/* ---- colour tests ---- */

int hc_shadow_candidate(const uint8_t *f, const uint8_t *b,
                        const hc_shadow_params *s) {
  for (int k = 0; k < 3; k++) {
    float c = hc_shadow_factor(f[k], b[k]);
    if (!(c >= s->ratio_lo && c < s->tau_cand))
      return 0;
  }
  return 1;
}

int hc_shadow_hsv_fits(const uint8_t *f, const uint8_t *b,
                       const hc_shadow_params *s) {
  float hf[3], hb[3];
  hc_shadow_hsv(f, hf);
  hc_shadow_hsv(b, hb);
  /* Eq. 8; beta1 is this model's lower bound on the darkening. */
  float ratio = hc_shadow_factor(hf[2], hb[2]);
  int v_ok = ratio >= s->beta1 && ratio <= s->beta2;
  int s_ok = hf[1] - hb[1] <= s->tau_S;
  int h_ok = hf[1] < HC_SHADOW_SAT_FOR_HUE || hb[1] < HC_SHADOW_SAT_FOR_HUE ||
             hc_shadow_hue_diff(hf[0], hb[0]) <= s->tau_H;
  return v_ok && s_ok && h_ok;
}

int hc_shadow_nrgb_fits(const uint8_t *f, const uint8_t *b,
                        const hc_shadow_params *s) {
  float rf, bf, rb, bb;
  hc_shadow_nrgb(f, &rf, &bf);
  hc_shadow_nrgb(b, &rb, &bb);
  return hc_shadow_candidate(f, b, s) && fabsf(rf - rb) < s->tau_r &&
         fabsf(bf - bb) < s->tau_b; /* eqs. 9, 11 */
}

/* Eq. 7 on the 5x5 mean factors m, which must also say "darker, not
 * absurdly dark": ratio_lo <= m^k < ratio_hi (c in [0, 1], section 4;
 * ratio_hi 1 is the paper's rule, lower keeps grey objects that are only a
 * little darker than the ground, such as cars on a road). */
static int rgb_fits(const float m[3], const hc_shadow_params *s) {
  for (int k = 0; k < 3; k++)
    if (!(m[k] >= s->ratio_lo && m[k] < s->ratio_hi))
      return 0;
  return fabsf(m[0] - m[1]) < s->tau_C && fabsf(m[0] - m[2]) < s->tau_C &&
         fabsf(m[1] - m[2]) < s->tau_C;
}

/* Eq. 10 on the 5x5 mean differences m; eq. 9 on the pixel itself. */
static int c1c2c3_fits(const float m[3], const uint8_t *f, const uint8_t *b,
                       const hc_shadow_params *s) {
  return hc_shadow_candidate(f, b, s) && m[0] < s->tau_c1c2c3 &&
         m[1] < s->tau_c1c2c3 && m[2] < s->tau_c1c2c3;
}

/* ---- parameters and eligibility ---- */

#define SH_CHECK(cond, ...)                                                    \
  do {                                                                         \
    if (!(cond))                                                               \
      return hc_fail(HC_E_INVAL, __VA_ARGS__);                                 \
  } while (0)

/* Each parameter in its own range, whichever model uses it (a NaN or a
 * typo is an error when it is set); the relations between parameters only
 * for the model that reads them, so that e.g. --shadow rgb with a high
 * --ratio-lo is not refused over nrgb's tau_cand. */
static hc_status validate_ranges(const hc_shadow_params *s) {
  SH_CHECK(s->reach >= 0 && s->reach <= HC_SHADOW_REACH_MAX,
           "shadow reach %d outside 0..%d", s->reach, HC_SHADOW_REACH_MAX);
  SH_CHECK(s->reach_top >= -1 && s->reach_top <= HC_SHADOW_REACH_MAX,
           "shadow reach at the top %d outside -1..%d", s->reach_top,
           HC_SHADOW_REACH_MAX);
  SH_CHECK(s->gap >= 1 && s->gap <= HC_SHADOW_REACH_MAX,
           "shadow gap %d outside 1..%d", s->gap, HC_SHADOW_REACH_MAX);
  SH_CHECK((int)s->side >= HC_SHADOW_SIDE_DOWN &&
               (int)s->side <= HC_SHADOW_SIDE_RIGHT,
           "shadow side %d unknown", (int)s->side);
  SH_CHECK(s->dark >= 0 && s->dark <= 255, "shadow dark %g outside 0..255",
           s->dark);
  SH_CHECK(s->ratio_lo >= 0 && s->ratio_lo < 1,
           "shadow ratio_lo %g outside [0, 1)", s->ratio_lo);
  SH_CHECK(s->ratio_hi > 0 && s->ratio_hi <= 1,
           "shadow ratio_hi %g outside (0, 1]", s->ratio_hi);
  SH_CHECK(s->tau_cand > 0 && s->tau_cand <= 1,
           "shadow tau_cand %g outside (0, 1]", s->tau_cand);
  SH_CHECK(s->tau_C > 0 && s->tau_C < 1, "shadow tau_C %g outside (0, 1)",
           s->tau_C);
  SH_CHECK(s->beta1 >= 0 && s->beta1 <= 1.5f && s->beta2 >= 0 &&
               s->beta2 <= 1.5f,
           "shadow beta1 %g / beta2 %g outside 0..1.5", s->beta1, s->beta2);
  SH_CHECK(s->tau_S >= -1 && s->tau_S <= 1, "shadow tau_S %g outside -1..1",
           s->tau_S);
  SH_CHECK(s->tau_H >= 0 && s->tau_H <= 180,
           "shadow tau_H %g outside 0..180 degrees", s->tau_H);
  SH_CHECK(s->tau_c1c2c3 > 0 && s->tau_c1c2c3 <= SH_PI_2,
           "shadow tau_c1c2c3 %g outside (0, pi/2]", s->tau_c1c2c3);
  SH_CHECK(s->tau_r > 0 && s->tau_r <= 1 && s->tau_b > 0 && s->tau_b <= 1,
           "shadow tau_r/tau_b outside (0, 1]");
  return HC_OK;
}

hc_status hc_shadow_validate(const hc_shadow_params *s) {
  SH_CHECK(s, "shadow: no parameters");
  int m = (int)s->model;
  SH_CHECK(m >= HC_SHADOW_NONE && m <= HC_SHADOW_NRGB,
           "shadow model %d unknown", m);
  HC_TRY(validate_ranges(s));
  if (m == HC_SHADOW_RGB)
    SH_CHECK(s->ratio_hi > s->ratio_lo,
             "shadow ratio_hi %g must be above ratio_lo %g (rgb)", s->ratio_hi,
             s->ratio_lo);
  if (m == HC_SHADOW_HSV)
    SH_CHECK(s->beta1 <= s->beta2, "shadow beta1 %g above beta2 %g (hsv)",
             s->beta1, s->beta2);
  if (m == HC_SHADOW_C1C2C3 || m == HC_SHADOW_NRGB)
    SH_CHECK(s->tau_cand > s->ratio_lo,
             "shadow tau_cand %g must be above ratio_lo %g (eq. 9)",
             s->tau_cand, s->ratio_lo);
  return HC_OK;
}

static hc_status check_args(const hc_planes *p, const hc_shadow_params *s) {
  SH_CHECK(p, "shadow: no planes");
  HC_TRY(hc_shadow_validate(s));
  SH_CHECK(p->width > 0 && p->height > 0 && p->label.data && p->ground.data &&
               p->plate.data,
           "shadow: empty planes");
  return HC_OK;
}

/* Foreground, in the ground region (unless disabled), not too dark. */
static int eligible(const hc_planes *p, const hc_shadow_params *s, int x,
                    int y) {
  if (*hc_image_px(&p->label, x, y) != HC_FG)
    return 0;
  if (s->inside_ground && *hc_image_px(&p->ground, x, y) != 255)
    return 0;
  const uint8_t *f = hc_image_px(&p->frame, x, y);
  return fmaxf(f[0], fmaxf(f[1], f[2])) >= s->dark;
}

/* ---- C reference ---- */

static hc_status ref_per_pixel(hc_planes *p, const hc_shadow_params *s) {
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++) {
      if (!eligible(p, s, x, y))
        continue;
      const uint8_t *f = hc_image_px(&p->frame, x, y);
      const uint8_t *b = hc_image_px(&p->plate, x, y);
      int fits = s->model == HC_SHADOW_HSV ? hc_shadow_hsv_fits(f, b, s)
                                           : hc_shadow_nrgb_fits(f, b, s);
      if (fits)
        *hc_image_px(&p->label, x, y) = HC_SHADOW;
    }
  return HC_OK;
}

/* The three windowed quantities of every pixel, rounded to half (the
 * kernels round each the same way): rgb factors (eq. 6) or c1c2c3
 * differences (eq. 10). */
static void window_inputs(const hc_planes *p, hc_shadow_model model,
                          float *q[3]) {
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++) {
      const uint8_t *f = hc_image_px(&p->frame, x, y);
      const uint8_t *b = hc_image_px(&p->plate, x, y);
      size_t i = (size_t)y * (size_t)p->width + (size_t)x;
      float v[3], cf[3], cb[3];
      if (model == HC_SHADOW_RGB) {
        for (int k = 0; k < 3; k++)
          v[k] = hc_shadow_factor(f[k], b[k]);
      } else {
        hc_shadow_c1c2c3(f, cf);
        hc_shadow_c1c2c3(b, cb);
        for (int k = 0; k < 3; k++)
          v[k] = fabsf(cf[k] - cb[k]);
      }
      for (int k = 0; k < 3; k++)
        q[k][i] = hc_half_round(v[k]);
    }
}

static int clampi(int v, int lo, int hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

/* 5x5 mean, replicated border; rows summed left to right, then rows top
 * to bottom, the order the kernel uses. */
static float window_mean(const float *q, int w, int h, int x, int y) {
  float sum = 0.0f;
  for (int dy = -2; dy <= 2; dy++) {
    const float *row = q + (size_t)clampi(y + dy, 0, h - 1) * (size_t)w;
    float r = row[clampi(x - 2, 0, w - 1)];
    for (int dx = -1; dx <= 2; dx++)
      r += row[clampi(x + dx, 0, w - 1)];
    sum += r;
  }
  return sum / 25.0f;
}

static hc_status ref_windowed(hc_planes *p, const hc_shadow_params *s) {
  size_t n = (size_t)p->width * (size_t)p->height;
  float *buf = malloc(3 * n * sizeof *buf);
  if (!buf)
    return hc_fail(HC_E_NOMEM, "shadow: %zu window values", 3 * n);
  float *q[3] = {buf, buf + n, buf + 2 * n};
  window_inputs(p, s->model, q);
  for (int y = 0; y < p->height; y++)
    for (int x = 0; x < p->width; x++) {
      if (!eligible(p, s, x, y))
        continue;
      float m[3];
      for (int k = 0; k < 3; k++)
        m[k] = window_mean(q[k], p->width, p->height, x, y);
      int fits = s->model == HC_SHADOW_RGB
                     ? rgb_fits(m, s)
                     : c1c2c3_fits(m, hc_image_px(&p->frame, x, y),
                                   hc_image_px(&p->plate, x, y), s);
      if (fits)
        *hc_image_px(&p->label, x, y) = HC_SHADOW;
    }
  free(buf);
  return HC_OK;
}

/* ---- edge band (both paths run the same scan) ---- */

/* One line of the label, walked from the shadow side inwards: d counts the
 * pixels since the blob's edge, the end of the last run of at least `gap`
 * background pixels (shorter runs are holes in the blob and count as
 * distance); -1 before the first such run, since at the image border the
 * blob may go on. A shadow pixel farther than reach from the edge goes back
 * to foreground. */
static void band_line(uint8_t *first, ptrdiff_t step, int n, int y0, int dy,
                      int h, const hc_shadow_params *s) {
  int d = -1, run = 0;
  for (int i = 0; i < n; i++) {
    uint8_t *l = first + step * i;
    int bg = *l != HC_SHADOW && *l != HC_FG;
    run = bg ? run + 1 : 0;
    d = run >= s->gap ? 0 : (d >= 0 ? d + 1 : -1);
    if (*l == HC_SHADOW &&
        (d < 0 ||
         d > hc_shadow_band_reach(s->reach, s->reach_top, y0 + dy * i, h)))
      *l = HC_FG;
  }
}

void hc_shadow_band_ref(hc_image *label, const hc_shadow_params *s) {
  int w = label->width, h = label->height;
  ptrdiff_t row = (ptrdiff_t)label->stride;
  if (s->side == HC_SHADOW_SIDE_DOWN || s->side == HC_SHADOW_SIDE_UP) {
    int down = s->side == HC_SHADOW_SIDE_DOWN;
    for (int x = 0; x < w; x++)
      band_line(hc_image_px(label, x, down ? h - 1 : 0), down ? -row : row, h,
                down ? h - 1 : 0, down ? -1 : 1, h, s);
  } else {
    int right = s->side == HC_SHADOW_SIDE_RIGHT;
    for (int y = 0; y < h; y++)
      band_line(hc_image_px(label, right ? w - 1 : 0, y), right ? -1 : 1, w, y,
                0, h, s);
  }
}

static hc_status colour_ref(hc_planes *p, const hc_shadow_params *s) {
  switch (s->model) {
  case HC_SHADOW_HSV:
  case HC_SHADOW_NRGB:
    return ref_per_pixel(p, s);
  case HC_SHADOW_RGB:
  case HC_SHADOW_C1C2C3:
    return ref_windowed(p, s);
  default:
    return HC_OK; /* HC_SHADOW_NONE */
  }
}

hc_status hc_shadow_ref(hc_planes *p, const hc_shadow_params *s) {
  HC_TRY(check_args(p, s));
  HC_TRY(hc_planes_need_host_frame(p, "shadow"));
  HC_TRY(colour_ref(p, s));
  if (s->model != HC_SHADOW_NONE && s->reach > 0)
    hc_shadow_band_ref(&p->label, s);
  return HC_OK;
}

/* ---- OpenCL path ---- */

/* The one pass; every decision kernel takes the same arguments, the
 * model's thresholds packed into t. The windowed models compute their 5x5
 * window inputs on the fly, only for blocks with an eligible pixel. */
static hc_status cl_decide(hc_planes *p, const hc_shadow_params *s,
                           const char *name, const cl_float8 *t) {
  cl_kernel k = hc_cl_kernel(p->cl, name);
  if (!k)
    return HC_E_CL;
  HC_TRY(hc_cl_args(
      k, sizeof(cl_mem), &p->frame_d, sizeof(cl_mem), &p->plate_d,
      sizeof(cl_mem), &p->label_d, sizeof(cl_mem), &p->ground_d, sizeof(int),
      &p->width, sizeof(int), &p->height, sizeof(int), &p->pitch, sizeof(int),
      &s->inside_ground, sizeof(float), &s->dark, sizeof(cl_float8), t,
      sizeof(cl_mem), &p->flags_d, sizeof(int), &p->flags_valid, (size_t)0));
  size_t blocks = (size_t)p->pitch / HC_PPW, h = (size_t)p->height;
  if (s->model == HC_SHADOW_RGB || s->model == HC_SHADOW_C1C2C3)
    return hc_cl_run2d(p->cl, k, blocks,
                       (h + HC_SHADOW_ROWS - 1) / HC_SHADOW_ROWS, "shadow");
  return hc_cl_run2d(p->cl, k,
                     (blocks + HC_SHADOW_BLOCKS - 1) / HC_SHADOW_BLOCKS, h,
                     "shadow");
}

/* The edge band: one work-item per 8 columns (down, up) or per row (left,
 * right) scans its lines alone, so the scan may relabel in place. */
static hc_status cl_band(hc_planes *p, const hc_shadow_params *s) {
  int vertical = s->side == HC_SHADOW_SIDE_DOWN || s->side == HC_SHADOW_SIDE_UP;
  cl_kernel k = hc_cl_kernel(p->cl, vertical ? "shadow_band_columns"
                                             : "shadow_band_rows");
  if (!k)
    return HC_E_CL;
  int side = (int)s->side;
  HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->label_d, sizeof(int), &p->width,
                    sizeof(int), &p->height, sizeof(int), &p->pitch,
                    sizeof(int), &s->reach, sizeof(int), &s->reach_top,
                    sizeof(int), &s->gap, sizeof(int), &side, (size_t)0));
  size_t n = vertical ? (size_t)p->pitch / HC_PPW : (size_t)p->height;
  return hc_cl_run2d(p->cl, k, n, 1, "shadow band");
}

static hc_status colour_cl(hc_planes *p, const hc_shadow_params *s) {
  cl_float8 t = {{0}};
  switch (s->model) {
  case HC_SHADOW_RGB:
    t = (cl_float8){{s->ratio_lo, s->tau_C, s->ratio_hi}};
    return cl_decide(p, s, "shadow_rgb_decide", &t);
  case HC_SHADOW_HSV:
    t = (cl_float8){
        {s->beta1, s->beta2, s->tau_S, s->tau_H, HC_SHADOW_SAT_FOR_HUE}};
    return cl_decide(p, s, "shadow_hsv_decide", &t);
  case HC_SHADOW_C1C2C3:
    t = (cl_float8){{s->ratio_lo, s->tau_cand, s->tau_c1c2c3}};
    return cl_decide(p, s, "shadow_c123_decide", &t);
  case HC_SHADOW_NRGB:
    t = (cl_float8){{s->ratio_lo, s->tau_cand, s->tau_r, s->tau_b}};
    return cl_decide(p, s, "shadow_nrgb_decide", &t);
  default:
    return HC_OK; /* HC_SHADOW_NONE */
  }
}

hc_status hc_shadow_cl(hc_planes *p, const hc_shadow_params *s) {
  HC_TRY(check_args(p, s));
  SH_CHECK(p->cl, "shadow: OpenCL path without device planes");
  HC_TRY(colour_cl(p, s));
  if (s->model != HC_SHADOW_NONE && s->reach > 0)
    HC_TRY(cl_band(p, s));
  return HC_OK;
}

static int shadow_enabled(const hc_seg_config *c) {
  return c->shadow.model != HC_SHADOW_NONE;
}
static hc_status shadow_process(hc_planes *p, const hc_seg_config *c) {
  return hc_shadow_ref(p, &c->shadow);
}
static hc_status shadow_process_cl(hc_planes *p, const hc_seg_config *c) {
  return hc_shadow_cl(p, &c->shadow);
}

const hc_stage hc_stage_shadow = {"shadow", shadow_enabled, shadow_process,
                                  shadow_process_cl};

/* Cast-shadow removal (studio paper, section 4, eqs. 6-11): foreground pixels
 * inside the ground region, not too dark, whose colour against the empty
 * plate fits a shadow model become HC_SHADOW. Four models:
 *   rgb     eq. 7 on shadow factors c^k = F^k / B^k (eq. 6), 5x5 means;
 *   hsv     eq. 8 per pixel;
 *   c1c2c3  eq. 9 candidates, eq. 10 on 5x5 means of |c_i^F - c_i^B|;
 *   nrgb    eq. 9 candidates, eq. 11 per pixel.
 * With reach > 0 an edge band test follows: shadow must lie in a band along
 * the blob's edge on the side the shadows fall on (hc_shadow_band_ref).
 * Windows use the replicated border. Windowed quantities are rounded to half
 * precision before they are averaged, on both paths alike, so both give the
 * same mask. */
#ifndef HC_SEG_SHADOW_H
#define HC_SEG_SHADOW_H

#include <stdint.h>

#include "../core/half.h"
#include "stage.h"

/* Below this saturation (either image) hue is noise: eq. 8 skips the hue
 * test then. At S = 0.1 and V = 100 one unit of channel noise moves the
 * hue by 6 degrees; at S < 0.1 by more, a third of tau_H and rising. */
#define HC_SHADOW_SAT_FOR_HUE 0.1f

/* Eq. 6, guarded: (F + 1) / (B + 1). A black plate channel then gives a
 * finite factor >= 1 (never shadow) instead of a division by zero; the bias
 * is below 1 % for channels above 100. */
float hc_shadow_factor(float f, float b);

/* atan(n / d) for n, d >= 0 whole channel values, in [0, pi/2], by one
 * fixed polynomial (Cephes atanf) so that host and device agree to the bit;
 * d = 0 gives pi/2 (0 when n = 0 too). */
float hc_shadow_atan_ratio(float n, float d);

/* Standard HSV of one RGB pixel: hue in degrees [0, 360) (0 for greys),
 * saturation (max - min) / max (0 for black), value = max channel. */
void hc_shadow_hsv(const uint8_t *px, float hsv[3]);
/* Circular hue distance in degrees, [0, 180]. */
float hc_shadow_hue_diff(float h1, float h2);
/* c1 = atan(R / max(G, B)), c2 = atan(G / max(R, B)), c3 = atan(B / max(R, G)).
 */
void hc_shadow_c1c2c3(const uint8_t *px, float c[3]);
/* Normalised r = R / (R + G + B) and b = B / (R + G + B); 0 for black. */
void hc_shadow_nrgb(const uint8_t *px, float *r, float *b);

/* Eq. 9 (with the lower bound of section 4): ratio_lo <= c^k < tau_cand for
 * k = R, G, B, on the pixel's own factors. */
int hc_shadow_candidate(const uint8_t *f, const uint8_t *b,
                        const hc_shadow_params *s);
/* Per-pixel colour tests of the hsv (eq. 8) and nrgb (eqs. 9, 11) models. */
int hc_shadow_hsv_fits(const uint8_t *f, const uint8_t *b,
                       const hc_shadow_params *s);
int hc_shadow_nrgb_fits(const uint8_t *f, const uint8_t *b,
                        const hc_shadow_params *s);

/* Largest edge band (hc_shadow_params.reach, .gap) in pixels. */
#define HC_SHADOW_REACH_MAX 255

/* The edge band test on a label plane (0, 50, 255), in place: walking each
 * line from the `side` border inwards, a shadow pixel stays shadow only
 * when it lies at most `reach` pixels (counting itself) past the blob's
 * edge, the end of the last run of at least `gap` background pixels;
 * otherwise it becomes foreground again. Shorter background runs are holes
 * in the blob. The image border is not an edge (the blob may go on). */
void hc_shadow_band_ref(hc_image *label, const hc_shadow_params *s);

/* The band's reach on row y of h: reach_top at the top, reach at the
 * bottom, linear between (integer division, as kernels/shadow.cl);
 * reach_top < 0: reach on every row. */
static inline int hc_shadow_band_reach(int reach, int reach_top, int y, int h) {
  if (reach_top < 0 || h < 2)
    return reach;
  return reach_top + (reach - reach_top) * y / (h - 1);
}

/* Rejects an unknown model or absurd thresholds of the chosen model. */
hc_status hc_shadow_validate(const hc_shadow_params *s);

/* Both relabel p->label (255 -> HC_SHADOW) in place; other pixels are left
 * alone. HC_SHADOW_NONE changes nothing. The OpenCL path works on the
 * device planes in one pass and needs no scratch: the windowed models
 * compute their 5x5 means from frame and plate, only around eligible
 * pixels. */
hc_status hc_shadow_ref(hc_planes *p, const hc_shadow_params *s);
hc_status hc_shadow_cl(hc_planes *p, const hc_shadow_params *s);

extern const hc_stage hc_stage_shadow;

#endif

/* Background subtraction in the spherical colour representation (studio
 * paper, section 2.2): per pixel the difference between frame F and plate B
 * is the sine of the angle between the colour vectors (the cross product's
 * length over the norms, no trigonometry) plus a brightness term; foreground
 * pixels are the outliers of that distribution, background being the majority.
 * Where the plate was learned from frames, a pixel must also exceed its own
 * spread (planes.spread, in bins; see hc_plate_spread), so that moving
 * background such as leaves needs a larger difference than still background. */
#ifndef HC_SEG_BGSUB_H
#define HC_SEG_BGSUB_H

#include <stdint.h>

#include "stage.h"

#include "../../kernels/shared.h" /* HC_BGSUB_BINS */

#define HC_BGSUB_BIN_SCALE 512.0f /* bin = floor(d * 512), d in [0, 2) */
/* The robust statistics use every step-th row: 4, doubled (up to 16)
 * while the doubled step still samples HC_BGSUB_MIN_SAMPLES pixels
 * (1080p: 8, 259k samples; 4K: 16; lkB's 1024x768 and smaller: 4). The median
 * and MAD of that many are as good as of all, and the serial histogram pass
 * costs an eighth of a full one. */
#define HC_BGSUB_MIN_SAMPLES 250000
static inline int hc_bgsub_row_step(int width, int height) {
  int step = 4;
  while (step < 16 &&
         (double)(height / (2 * step)) * width >= HC_BGSUB_MIN_SAMPLES)
    step *= 2;
  return step;
}
/* The OpenCL histogram pass runs this many work-groups of one work-item,
 * each over every 16th sampled row: enough for 2-16 compute units. */
#define HC_BGSUB_GROUPS 16

/* Difference of one pixel (0..255 channels): hc_bgsub_parts' num / den. */
float hc_bgsub_diff(const uint8_t *f, const uint8_t *b, float brightness_weight,
                    float dark_weight);
/* Numerator of the difference; its denominator (> 0) in *den. */
float hc_bgsub_parts(const uint8_t *f, const uint8_t *b,
                     float brightness_weight, float dark_weight, float *den);
int hc_bgsub_bin(float d);
/* bin(num / den) > t without the division: num * 512 >= (t + 1) * den,
 * which differs from the binned form only where the two round apart. */
static inline int hc_bgsub_above(float num, float den, int t) {
  return t < HC_BGSUB_BINS - 1 &&
         num * HC_BGSUB_BIN_SCALE >= (float)(t + 1) * den;
}
/* Robust rule: median m and MAD of the binned differences; foreground is
 * bin > floor(max(m + k * 1.4826 * MAD, min_threshold * 512)). Returns that
 * floor (the last background bin). */
int hc_bgsub_threshold_bin(const uint32_t hist[HC_BGSUB_BINS],
                           const hc_bgsub_params *p);

/* Both write the label plane (255 foreground, 0 background) and, when
 * threshold is not NULL, the threshold used (in units of d). */
hc_status hc_bgsub_ref(hc_planes *p, const hc_bgsub_params *prm,
                       float *threshold);
hc_status hc_bgsub_cl(hc_planes *p, const hc_bgsub_params *prm,
                      float *threshold);

extern const hc_stage hc_stage_bgsub;

#endif

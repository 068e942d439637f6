/* Green filtering (studio paper, section 3): foreground pixels left by
 * background subtraction that are really green screen become background.
 * Basic filtering (BGF, eq. 1) thresholds G-R and G-B of the frame; adaptive
 * filtering (AGF, eqs. 2-4) compares 5x5 mean green factors of the frame
 * with those of the plate, so it adapts to the local screen colour.
 *
 * Only label == HC_FG (255) pixels can change (to HC_BG); 0 and 50 stay.
 *
 * Green factors are (G+1)/(R+1) and (G+1)/(B+1), not the paper's G/R and
 * G/B: the +1 keeps them finite on black channels and moves dark pixels
 * towards 1 (not green), where the ratio of two noisy small numbers means
 * nothing. Per-pixel factors are rounded to half precision on both paths:
 * OpenCL lets a division be 2.5 ulp off, but every device rounds the
 * quotient to the same half (green.c), so the masks match the reference on
 * any device; the 5x5 means are then summed in float in the same order.
 *
 * t: the paper's section 3 gives 0.2-0.3 and section 5.1 prints t = 2.5.
 * With 2.5 and any green plate (phi^B > 1.1) the lower bound of eq. 4 is
 * negative and the upper bound above 3.75, so eq. 4 would accept nearly
 * every pixel and AGF would reduce to eq. 3: 2.5 reads as a misprint of
 * 0.25, the middle of the stated range, which is the default. */
#ifndef HC_SEG_GREEN_H
#define HC_SEG_GREEN_H

#include <stdint.h>

#include "../core/half.h"
#include "stage.h"

/* Green factor (g+1)/(c+1) of one pixel (eq. 2), half-rounded. */
float hc_green_factor(uint8_t g, uint8_t c);

/* Eq. 1 on one RGB(A) pixel: nonzero when it is green background. */
int hc_green_bgf_pixel(const uint8_t *f, float tau1, float tau2);

/* Eqs. 3-4 for one factor i, given the 5x5 means of the frame (phi_f) and
 * plate (phi_b): nonzero when both hold. Eq. 4 is evaluated without the
 * division, as (1 - t*phi_b)*phi_f < phi_b < (1 + t*phi_b)*phi_f, which is
 * equivalent because factors are positive. */
int hc_green_agf_factor(float phi_f, float phi_b, float alpha, float t);

/* Rejects unknown modes and absurd thresholds (HC_E_INVAL). */
hc_status hc_green_check(const hc_green_params *g);

/* Both update the label plane in place; mode HC_GREEN_NONE does nothing. */
hc_status hc_green_ref(hc_planes *p, const hc_green_params *g);
/* C reference of the device's plate pass mask (plate_cache.h): bit
 * (y * pitch + x) set where the plate's 5x5 means pass eq. 3 for both
 * factors; bits holds hc_planes_bytes(p, 1) / 8 bytes. */
hc_status hc_green_plate_pass_ref(const hc_planes *p, float alpha1,
                                  float alpha2, uint8_t *bits);
hc_status hc_green_cl(hc_planes *p, const hc_green_params *g);
/* Builds AGF's plate cache now (it is otherwise built on a plate's second
 * frame), so that lane planes (hc_planes_new_lane) find it; a no-op
 * without a device, on lane planes, for other modes and once built. */
hc_status hc_green_prepare(hc_planes *p, const hc_green_params *g);

extern const hc_stage hc_stage_green;

#endif

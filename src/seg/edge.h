/* Edge refinement: the pixels on the silhouette's outline are decided again
 * as a difference keyer decides them. A pixel the outline runs through mixes
 * the actor and the background, c = a F + (1 - a) B (the compositing
 * equation); with B the plate at the pixel and F the mean frame colour of
 * the solid foreground nearby, a = (c - B).(F - B) / |F - B|^2, and the pixel
 * is foreground when a > alpha. Per-pixel keys and the morphology put the
 * outline a pixel out or in, in runs along it; on green-screen takes this is
 * most of what is left wrong.
 *
 * Band: pixels whose 3x3 neighbourhood (inside the image) holds foreground
 * (label 255) and other pixels. Solid foreground: foreground pixels whose
 * 3x3 neighbourhood inside the image is all foreground. F is the mean over
 * the solid foreground in the (2 window + 1)^2 square around the pixel.
 * A band pixel without solid foreground there, or with |F - B| < contrast,
 * keeps its label. Every decision reads the label as it was before the
 * stage. A pixel that becomes foreground becomes 255, one that stops being
 * foreground 0. Shadow (50) is left alone: it is the shadow stage's call,
 * and an outline test would hand the shadow's own edge back to the actor.
 *
 * In integers, so that both paths agree bit for bit: with n solid pixels of
 * colour sum S, D = S - n B and E = n (c - B), the pixel is foreground when
 * 1000 E.D > round(1000 alpha) |D|^2 (alpha in steps of 0.001), and keeps
 * its label when |D|^2 < round(contrast^2) n^2 or D = 0 (no alpha). */
#ifndef HC_SEG_EDGE_H
#define HC_SEG_EDGE_H

#include "../../kernels/shared.h" /* HC_EDGE_MAX_WINDOW */
#include "stage.h"

/* Rejects parameters outside their ranges (config validation uses it). */
hc_status hc_edge_check(const hc_edge_params *e);
/* The integer thresholds above, from the parameters. */
void hc_edge_thresholds(const hc_edge_params *e, long long *alpha_milli,
                        long long *contrast_sq);

/* Both need the frame and the plate planes (host / device). */
hc_status hc_edge_ref(hc_planes *p, const hc_edge_params *e);
/* Uses one byte of scratch per padded pixel (a copy of the label to read
 * from). */
hc_status hc_edge_cl(hc_planes *p, const hc_edge_params *e);

extern const hc_stage hc_stage_edge;

#endif

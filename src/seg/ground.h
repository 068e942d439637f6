/* Ground region of the studio (paper section 2: "simple single seeded
 * region growing in the HSV colour space"), computed once per camera on
 * the plate; shadow removal then looks only inside it.
 *
 * Rule: the seed pixel belongs to the region; a pixel joins when it is
 * 4-connected to a region pixel, HSV-close to that neighbour (step
 * tolerances) and HSV-close to the seed colour, the HSV of the 5x5 mean of
 * the plate around the seed, replicated border (seed tolerances). Hue is
 * compared (circularly) only where both saturations exceed sat_for_hue.
 * The step predicate is symmetric and the seed predicate is per pixel, so
 * the region is the connected component of the seed in a fixed graph:
 * breadth-first search (reference) and iterated row/column propagation
 * (device) give the same set.
 *
 * HSV is compared without divisions, in integers cross-multiplied by the
 * denominators (hc_hsvq), so both paths decide identically on any device
 * whatever its division accuracy. */
#ifndef HC_SEG_GROUND_H
#define HC_SEG_GROUND_H

#include "stage.h"

/* HSV of a colour given as channel sums over w pixels (w = 1 for a pixel,
 * 25 for the seed window): V = max / w, S = (max - min) / max (0 when max
 * is 0), H = 60 * (sextant + num / (max - min)) degrees, sextant 0 / 2 / 4
 * when R / G / B is the largest channel (ties: R, then G). */
typedef struct hc_hsvq {
  int max, min, sextant, num, w;
} hc_hsvq;

hc_hsvq hc_ground_hsvq(int r, int g, int b, int w);

/* Tolerances of one HSV closeness test; hue6 is in sextants (degrees / 60). */
typedef struct hc_ground_tol {
  float hue6, sat, val, sat_for_hue;
} hc_ground_tol;

hc_ground_tol hc_ground_step_tol(const hc_ground_params *g);
hc_ground_tol hc_ground_seed_tol(const hc_ground_params *g);

/* 1 when |Va - Vb| <= val, |Sa - Sb| <= sat and, where both saturations
 * exceed sat_for_hue, the circular hue difference <= hue6 sextants. */
int hc_ground_close(const hc_hsvq *a, const hc_hsvq *b, const hc_ground_tol *t);

/* The tolerances in range and the seed -1 (bottom-centre) or >= 0; where
 * the seed lies in the image is checked with the image. */
hc_status hc_ground_check(const hc_ground_params *g);
/* Checks the tolerances and resolves the seed position on a w x h image
 * (-1, -1: bottom-centre). HC_E_INVAL with a message when the seed lies
 * outside the image or a tolerance is absurd. */
hc_status hc_ground_seed_xy(const hc_ground_params *g, int w, int h, int *x,
                            int *y);

/* p->ground (host) / p->ground_d (device) = 255 in the region, else 0,
 * from p->plate / p->plate_d. The device path uses p->scratch_d and
 * p->aux_d. */
hc_status hc_ground_ref(hc_planes *p, const hc_ground_params *g);
hc_status hc_ground_cl(hc_planes *p, const hc_ground_params *g);

#endif

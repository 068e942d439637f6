/* Plates built from frames, and the overlay images of the paper's figures. */
#ifndef HC_SEG_PLATE_H
#define HC_SEG_PLATE_H

#include "../core/image.h"

/* Most frames a plate and its spread are learned from. */
#define HC_PLATE_MAX_FRAMES 65535

/* Per-pixel, per-channel median of n (1..HC_PLATE_MAX_FRAMES) same-sized
 * colour frames (RGB or RGBA) into out (RGBA). For even n the lower
 * median. */
hc_status hc_plate_median(const hc_image *frames, int n, hc_image *out);

/* Per-pixel spread of the background around a plate, from the frames it
 * was learned from: spread = min(255, floor(k * d)) where d is the lower
 * q-quantile (rank floor(q (n - 1)) of n, 1..HC_PLATE_MAX_FRAMES) of the
 * pixel's binned spherical differences (bgsub.h) to the plate over the n
 * frames. With q = 0.75 a foreground object crossing a pixel in fewer than a
 * quarter of the frames does not raise it; leaves that move all the time do.
 * Where traffic stands still in many plate frames, a lower q (0.5) keeps it
 * out. k = 0 gives an all-zero plane. out is allocated. */
#include "config.h"
hc_status hc_plate_spread(const hc_image *frames, int n, const hc_image *plate,
                          const hc_bgsub_params *bg, float k, float q,
                          hc_image *out);

/* Overlay coloured like the studio paper's figures: foreground blue, shadow
 * grey, ground region red, pixels removed by the green filter green, over a
 * darkened grey copy of the frame. Any of ground / green_removed may be NULL.
 * out is allocated RGB. */
hc_status hc_overlay(const hc_image *frame, const hc_image *label,
                     const hc_image *ground, const hc_image *green_removed,
                     hc_image *out);

#endif

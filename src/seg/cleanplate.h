/* Estimated clean plate for green-screen takes shot without an empty-studio
 * plate, built the way compositing keyers build one: key the screen colour,
 * keep the actor and a safety margin around it out of the samples (spill and
 * edges), and fill that area from the surrounding screen with a push-pull
 * pyramid (Gortler et al., "The Lumigraph", 1996). The result stands in for
 * the plate B of the studio paper's background subtraction (section 2.2).
 *
 * Push: level k+1 pixel = mean of its known 2x2 children at level k; its
 * weight is min(1, number of known children). With 0/1 weights at full
 * resolution every weight stays 0 or 1, so no pixel is ever partly known and
 * the pull only fills unknown pixels.
 * Pull: from the coarsest level down, an unknown pixel takes the bilinear
 * interpolation (weights 3/4, 1/4 per axis, replicated border) of the level
 * above, which is already complete.
 * Levels below full resolution hold colour in 8.8 fixed point (1/256 grey
 * level) with round-half-up integer arithmetic, so the C reference and the
 * OpenCL path agree bit for bit on any device. */
#ifndef HC_SEG_CLEANPLATE_H
#define HC_SEG_CLEANPLATE_H

#include <stddef.h>

#include "stage.h"

/* Rejects key_ratio outside [1, 4), key_min_g outside [0, 255], grow
 * outside [0, 64] (and NaN) with a message naming the parameter. */
hc_status hc_cleanplate_check(const hc_cleanplate_params *c);

/* Usable screen samples of an RGB/RGBA image: 255 where the pixel is screen
 * (G > key_ratio * max(R, B) and G >= key_min_g) and no non-screen pixel
 * lies within `grow` pixels (square window, clipped at the image border),
 * else 0. Allocates `screen` (width x height, 1 channel); the caller
 * releases it. */
hc_status hc_cleanplate_key_ref(const hc_image *rgba, hc_image *screen,
                                const hc_cleanplate_params *c);

/* Both read the frame plane and write the plate plane (RGBA, A = 255):
 * usable screen pixels keep their colour, all others are filled.
 * HC_E_EMPTY when no pixel is usable screen; the host plate is then left
 * as it was, the device plate holds intermediate data. */
hc_status hc_cleanplate_ref(hc_planes *p, const hc_cleanplate_params *c);
hc_status hc_cleanplate_cl(hc_planes *p, const hc_cleanplate_params *c);

/* Device bytes the OpenCL path's pyramid (levels below full resolution,
 * 8 bytes per pixel) occupies for a width x height frame; the full level is
 * the plate plane itself. The key masks (2 bytes per padded pixel) use the
 * same scratch space before the pyramid does. */
size_t hc_cleanplate_pyramid_bytes(int width, int height);

/* Not switched by the configuration: a pipeline runs it when a take comes
 * without a captured plate. */
extern const hc_stage hc_stage_cleanplate;

#endif

#include "half.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* Float -> half -> float, round to nearest even, as vstore_half_rte does.
 * Normal halves keep 11 significant bits: round away the low 13 mantissa
 * bits of the float (a carry into the exponent is the right result).
 * Subnormal halves are multiples of 2^-24. */
float hc_half_round(float x) {
  if (!isfinite(x))
    return x;
  float a = fabsf(x);
  if (a >= 65520.0f) /* half of the way from 65504 (max half) to 2^16 */
    return copysignf(INFINITY, x);
  if (a < 0x1p-14f)
    return copysignf(nearbyintf(a * 0x1p24f) * 0x1p-24f, x);
  uint32_t u;
  memcpy(&u, &a, sizeof u);
  u += 0x0FFFu + ((u >> 13) & 1u);
  u &= ~0x1FFFu;
  memcpy(&a, &u, sizeof a);
  return copysignf(a, x);
}

/* Half-precision rounding on the host, matching the device's
 * vstore_half_rte + vload_half, so that stages which keep intermediate
 * planes as halves give the same masks on both paths. */
#ifndef HC_HALF_H
#define HC_HALF_H

/* x rounded to the nearest half-precision value (ties to even), as float. */
float hc_half_round(float x);

#endif

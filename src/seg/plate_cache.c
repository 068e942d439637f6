#include "plate_cache.h"

#include <stdlib.h>

hc_status hc_plate_cache_get(hc_planes *p, hc_plate_cache **out) {
  *out = NULL;
  if (!p->cl)
    return hc_fail(HC_E_INVAL, "plate cache: planes have no OpenCL device");
  if (!p->plate_cache) {
    p->plate_cache = calloc(1, sizeof *p->plate_cache);
    if (!p->plate_cache)
      return hc_fail(HC_E_NOMEM, "plate cache");
  }
  *out = p->plate_cache;
  return HC_OK;
}

void hc_plate_cache_drop(hc_planes *p) {
  hc_plate_cache *c = p->plate_cache;
  if (!c || p->lender) /* lane planes borrow their lender's */
    return;
  /* OpenCL keeps a buffer alive for kernels queued earlier. */
  hc_cl_buffer_release(p->cl, &c->green_pass_d, hc_plate_cache_green_bytes(p));
  hc_cl_buffer_release(p->cl, &c->green_means_d, hc_plate_cache_means_bytes(p));
  free(c);
  p->plate_cache = NULL;
}

#include "frame.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/timing.h"
#include "carve.h"
#include "mcubes.h"

static double ms_since(uint64_t t0) { return (double)(hc_now_ns() - t0) / 1e6; }

void hc_frame_result_release(hc_frame_result *r) {
  hc_mesh_release(&r->mesh);
  memset(r, 0, sizeof *r);
}

static hc_status carve_frame(const hc_view *v, int n, const hc_hull_opts *o,
                             hc_hull_grid *g, hc_hull_stats *st) {
  double lo[3], hi[3];
  uint64_t t0 = hc_now_ns();
  memset(st, 0, sizeof *st);
  if (o->have_box) {
    memcpy(lo, o->lo, sizeof lo);
    memcpy(hi, o->hi, sizeof hi);
  } else {
    hc_status s = hc_hull_common_view(v, n, lo, hi);
    if (s == HC_E_EMPTY) {
      double z[3] = {0, 0, 0};
      return hc_grid_setup(g, z, z, 2, 1);
    }
    HC_TRY(s);
  }
  HC_TRY(hc_grid_setup(g, lo, hi, o->cells, o->voxel));
  st->box_ms = ms_since(t0);
  t0 = hc_now_ns();
  hc_status s = hc_carve(v, n, g, o->threads);
  st->cast_ms = ms_since(t0);
  for (int c = 0; c < n; c++)
    st->cameras += v[c].mask != NULL;
  if (s != HC_OK)
    hc_grid_release(g);
  return s;
}

hc_status hc_hull_frame(hc_hull *h, const hc_rig_camera *cams,
                        const hc_image *masks, int n, const hc_hull_opts *o,
                        hc_frame_result *r) {
  memset(r, 0, sizeof *r);
  uint64_t t0 = hc_now_ns();
  hc_view *v = calloc((size_t)(n > 0 ? n : 1), sizeof *v);
  if (!v)
    return hc_fail(HC_E_NOMEM, "views");
  hc_status s = HC_OK;
  int used = 0;
  for (int i = 0; i < n && s == HC_OK; i++) {
    const hc_image *m = masks && masks[i].data ? &masks[i] : NULL;
    if (!m)
      continue; /* a camera without a mask does not vote */
    s = hc_view_from_rig(&v[used++], &cams[i], m);
  }
  r->cameras = used;
  if (s == HC_OK && used < 1)
    s = hc_fail(HC_E_EMPTY, "no camera delivered a mask");
  hc_hull_grid g = {0};
  if (s == HC_OK)
    s = o->core == HC_CORE_CARVE
            ? carve_frame(v, used, o, &g, &r->stats)
            : hc_hull_compute(h, v, used, o, &g, &r->stats);
  uint64_t t1 = hc_now_ns();
  if (s == HC_OK)
    s = hc_mcubes_threads(&g, o->threads, &r->mesh);
  r->mesh_ms = ms_since(t1);
  hc_grid_release(&g);
  free(v);
  r->total_ms = ms_since(t0);
  if (s != HC_OK)
    hc_mesh_release(&r->mesh);
  return s;
}

#include "carve.h"

#include <string.h>

#include "../core/parallel.h"

typedef struct {
  const hc_view *views;
  int n, part, parts;
  const hc_hull_grid *g;
  hc_grid_builder b;
  hc_status s;
  hc_error_note note; /* s with its message, for the joining thread */
} carve_job;

static int node_kept(const carve_job *j, const double X[3], int *last) {
  /* Start with the camera that carved the previous node: neighbours are
   * usually carved by the same one. */
  if (!hc_view_vote(&j->views[*last], X))
    return 0;
  for (int c = 0; c < j->n; c++)
    if (c != *last && !hc_view_vote(&j->views[c], X)) {
      *last = c;
      return 0;
    }
  return 1;
}

static void *carve_part(void *arg) {
  carve_job *j = arg;
  const hc_hull_grid *g = j->g;
  int nu = g->n[g->u], nw = g->n[g->w], nk = g->n[g->axis], last = 0;
  for (int iw = 1 + j->part; iw < nw - 1; iw += j->parts)
    for (int iu = 1; iu < nu - 1; iu++) {
      int c = iw * nu + iu, run = -1;
      for (int k = 1; k < nk - 1 && j->s == HC_OK; k++) {
        double X[3];
        hc_grid_node(g, iu, iw, k, X);
        int in = node_kept(j, X, &last);
        if (in && run < 0)
          run = k;
        if (!in && run >= 0) {
          j->s = hc_grid_builder_add(&j->b, c, run - 0.5f, k - 0.5f);
          run = -1;
        }
      }
      if (run >= 0 && j->s == HC_OK)
        j->s = hc_grid_builder_add(&j->b, c, run - 0.5f, nk - 1.5f);
    }
  hc_note_keep(&j->note, j->s);
  return NULL;
}

hc_status hc_carve(const hc_view *views, int n, hc_hull_grid *g, int threads) {
  if (n < 1)
    return hc_fail(HC_E_INVAL, "carving: no cameras");
  threads = hc_threads_clamp(threads, HC_PARALLEL_MAX);
  carve_job jobs[HC_PARALLEL_MAX];
  for (int t = 0; t < threads; t++)
    jobs[t] = (carve_job){
        .views = views, .n = n, .part = t, .parts = threads, .g = g};
  hc_parallel(carve_part, jobs, sizeof *jobs, threads);
  hc_grid_builder b[HC_PARALLEL_MAX];
  hc_status s = HC_OK;
  for (int t = 0; t < threads; t++) {
    if (s == HC_OK)
      s = hc_note_raise(&jobs[t].note);
    b[t] = jobs[t].b;
  }
  if (s != HC_OK) {
    for (int t = 0; t < threads; t++)
      hc_grid_builder_free(&b[t]);
    return s;
  }
  return hc_grid_finish(g, b, threads);
}

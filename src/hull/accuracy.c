#include "accuracy.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double min3(double a, double b, double c) { return fmin(a, fmin(b, c)); }
static double max3(double a, double b, double c) { return fmax(a, fmax(b, c)); }

/* Fills a triangle: pixel (i, j) when its centre lies inside or on it.
 * The box is clamped to the image in double before it becomes int: a
 * vertex near a camera plane projects to +-1e14, which no int holds. */
static void fill_tri(hc_image *im, const double *a, const double *b,
                     const double *c) {
  double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  if (!(area != 0))
    return;
  double bx0 = fmax(ceil(min3(a[0], b[0], c[0])), 0);
  double bx1 = fmin(floor(max3(a[0], b[0], c[0])), im->width - 1);
  double by0 = fmax(ceil(min3(a[1], b[1], c[1])), 0);
  double by1 = fmin(floor(max3(a[1], b[1], c[1])), im->height - 1);
  if (!(bx0 <= bx1 && by0 <= by1))
    return;
  int x0 = (int)bx0, x1 = (int)bx1, y0 = (int)by0, y1 = (int)by1;
  double s = area > 0 ? 1 : -1;
  for (int y = y0; y <= y1; y++)
    for (int x = x0; x <= x1; x++) {
      double w0 = s * ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]));
      double w1 = s * ((c[0] - b[0]) * (y - b[1]) - (c[1] - b[1]) * (x - b[0]));
      double w2 = s * ((a[0] - c[0]) * (y - c[1]) - (a[1] - c[1]) * (x - c[0]));
      if (w0 >= 0 && w1 >= 0 && w2 >= 0)
        *hc_image_px(im, x, y) = HC_FG;
    }
}

hc_status hc_accuracy_raster(const hc_mesh *m, const hc_view *v, hc_image *im) {
  HC_TRY(hc_image_new(im, v->width, v->height, 1));
  for (int y = 0; y < im->height; y++)
    memset(hc_image_row(im, y), 0, (size_t)im->width);
  double *uv = malloc(((size_t)m->nv + 1) * 2 * sizeof *uv);
  uint8_t *ok = malloc((size_t)m->nv + 1);
  if (!uv || !ok) {
    free(uv);
    free(ok);
    hc_image_release(im);
    return hc_fail(HC_E_NOMEM, "accuracy: %d vertices", m->nv);
  }
  for (int i = 0; i < m->nv; i++) {
    double X[3] = {m->v[3 * i], m->v[3 * i + 1], m->v[3 * i + 2]};
    double *p = &uv[2 * i];
    ok[i] =
        hc_view_project(v, X, &p[0], &p[1]) && isfinite(p[0]) && isfinite(p[1]);
  }
  for (int f = 0; f < m->nf; f++) {
    const int *t = m->f + 3 * (size_t)f;
    if (ok[t[0]] && ok[t[1]] && ok[t[2]])
      fill_tri(im, &uv[2 * t[0]], &uv[2 * t[1]], &uv[2 * t[2]]);
  }
  free(uv);
  free(ok);
  return HC_OK;
}

/* Any foreground pixel within radius of (u, v)? */
static int near_fg(const hc_image *mask, double u, double v, double r) {
  int ri = (int)ceil(r);
  int cu = (int)floor(u + 0.5), cv = (int)floor(v + 0.5);
  for (int y = cv - ri; y <= cv + ri; y++)
    for (int x = cu - ri; x <= cu + ri; x++) {
      if (x < 0 || y < 0 || x >= mask->width || y >= mask->height)
        continue;
      double dx = x - u, dy = y - v;
      if (dx * dx + dy * dy <= r * r && *hc_image_px(mask, x, y) == HC_FG)
        return 1;
    }
  return 0;
}

/* Projected inside the image; NaN (from an infinite vertex) is not. */
static int seen(const hc_view *v, const double X[3], double *u, double *w) {
  return hc_view_project(v, X, u, w) && *u >= -0.5 && *w >= -0.5 &&
         *u < v->width - 0.5 && *w < v->height - 0.5;
}

hc_status hc_accuracy_views(const hc_mesh *m, const hc_view *v, int n,
                            double radius, hc_view_accuracy *out) {
  if (!(radius >= 0 && radius <= HC_ACCURACY_MAX_RADIUS))
    return hc_fail(HC_E_INVAL, "accuracy: radius %g px outside 0..%d", radius,
                   HC_ACCURACY_MAX_RADIUS);
  for (int c = 0; c < n; c++) {
    hc_view_accuracy *a = &out[c];
    memset(a, 0, sizeof *a);
    a->id = v[c].id;
    if (!v[c].mask)
      continue;
    hc_image im;
    HC_TRY(hc_accuracy_raster(m, &v[c], &im));
    for (int y = 0; y < im.height; y++)
      for (int x = 0; x < im.width; x++) {
        int p = *hc_image_px(&im, x, y) == HC_FG;
        int q = *hc_image_px(v[c].mask, x, y) == HC_FG;
        a->mesh_px += p, a->mask_px += q, a->both_px += p && q;
      }
    hc_image_release(&im);
    long uni = a->mesh_px + a->mask_px - a->both_px;
    a->iou = uni ? (double)a->both_px / (double)uni : 1;
    for (int i = 0; i < m->nv; i++) {
      double X[3] = {m->v[3 * i], m->v[3 * i + 1], m->v[3 * i + 2]}, u, w;
      if (!seen(&v[c], X, &u, &w))
        continue; /* not seen: this camera does not vote (view.h) */
      a->vertices++;
      a->vertices_in += near_fg(v[c].mask, u, w, radius);
    }
  }
  return HC_OK;
}

#include "view.h"

#include <math.h>
#include <string.h>

hc_status hc_view_from_rig(hc_view *v, const hc_rig_camera *rc,
                           const hc_image *mask) {
  memset(v, 0, sizeof *v);
  if (rc->model != HC_CAM_PINHOLE)
    return hc_fail(HC_E_UNSUPPORTED,
                   "camera %d: the hull needs pinhole cameras", rc->id);
  if (mask && (mask->channels != 1 || mask->width != rc->width ||
               mask->height != rc->height))
    return hc_fail(HC_E_SIZE, "camera %d: mask %dx%dx%d, rig says %dx%d",
                   rc->id, mask->width, mask->height, mask->channels, rc->width,
                   rc->height);
  v->id = rc->id;
  v->width = rc->width;
  v->height = rc->height;
  memcpy(v->K, rc->K, sizeof v->K);
  memcpy(v->dist, rc->dist, sizeof v->dist);
  memcpy(v->R, rc->R, sizeof v->R);
  memcpy(v->t, rc->t, sizeof v->t);
  hc_pose_center(v->R, v->t, v->C);
  v->fold_r2 = hc_view_fold_r2(v->dist);
  v->mask = mask;
  return HC_OK;
}

/* d r_d / d r = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3, s = r^2. */
static double drd(const double *k, double s) {
  return 1 + s * (3 * k[0] + s * (5 * k[1] + s * 7 * k[4]));
}

/* The positive roots of a + b s + c s^2 (the critical points of drd),
 * ascending, into r; returns their count. */
static int pos_roots2(double a, double b, double c, double r[2]) {
  int n = 0;
  if (c == 0) {
    if (b != 0 && -a / b > 0)
      r[n++] = -a / b;
    return n;
  }
  double disc = b * b - 4 * a * c;
  if (disc < 0)
    return 0;
  double q = -0.5 * (b + copysign(sqrt(disc), b)); /* no cancellation */
  double s[2] = {q / c, q != 0 ? a / q : 0};
  if (s[0] > s[1])
    q = s[0], s[0] = s[1], s[1] = q;
  for (int i = 0; i < 2; i++)
    if (s[i] > 0)
      r[n++] = s[i];
  return n;
}

double hc_view_fold_r2(const double *k) {
  if (!(isfinite(k[0]) && isfinite(k[1]) && isfinite(k[4])))
    return 0;
  /* drd is monotone between its critical points: the first of 0, those
   * and a far end where it is not positive brackets the first root
   * exactly (a narrow dip between steps of a scan is not missed). */
  double e[4], far = 1e8;
  int n = pos_roots2(3 * k[0], 10 * k[1], 21 * k[4], e), i = 0;
  e[n++] = far;
  double a = 0;
  while (i < n && drd(k, e[i]) > 0)
    a = e[i++];
  if (i == n)
    return INFINITY; /* never folds within 89.99 degrees */
  double b = e[i];
  for (int it = 0; it < 200 && a < b; it++) {
    double m = 0.5 * (a + b);
    if (m <= a || m >= b)
      break;
    if (drd(k, m) > 0)
      a = m;
    else
      b = m;
  }
  return a;
}

static void distort(const double *k, double x, double y, double *xd,
                    double *yd) {
  double r2 = x * x + y * y;
  double rad = 1 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  *xd = x * rad + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
  *yd = y * rad + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
}

void hc_view_to_pixel(const hc_view *v, double x, double y, double *u,
                      double *pv) {
  double xd, yd;
  distort(v->dist, x, y, &xd, &yd);
  *u = v->K[0] * xd + v->K[1] * yd + v->K[2];
  *pv = v->K[4] * yd + v->K[5];
}

/* v's fold radius: the one hc_view_from_rig stored, else found now. */
static double view_fold(const hc_view *v) {
  return v->fold_r2 > 0 ? v->fold_r2 : hc_view_fold_r2(v->dist);
}

/* The distortion's Jacobian determinant at (x, y) (radial and
 * tangential), and its entries a b / b d for Newton. */
static double jacobian(const double *k, double x, double y, double *a,
                       double *b, double *d) {
  double r2 = x * x + y * y;
  double rad = 1 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  double g = 2 * (k[0] + r2 * (2 * k[1] + 3 * r2 * k[4]));
  *a = rad + g * x * x + 2 * k[2] * y + 6 * k[3] * x;
  *b = g * x * y + 2 * k[2] * x + 2 * k[3] * y;
  *d = rad + g * y * y + 6 * k[2] * y + 2 * k[3] * x;
  return *a * *d - *b * *b;
}

/* Is (x, y) where the lens maps one to one: inside the radial fold, and
 * the full model (tangential too) not turned over? Past a tangential
 * fold a point far off the axis lands back in the image (p1 = 0.01: 88
 * degrees off it, at the centre); beyond a second fold the quadratic
 * tangential terms put it far outside the image. */
static int in_field(const hc_view *v, double x, double y) {
  double fold = view_fold(v);
  double a, b, d;
  return x * x + y * y < fold && jacobian(v->dist, x, y, &a, &b, &d) > 0 &&
         a > 0 && d > 0;
}

int hc_view_project(const hc_view *v, const double X[3], double *u,
                    double *pv) {
  double Xc[3];
  hc_pose_to_cam(v->R, v->t, X, Xc);
  if (!(Xc[2] > 0))
    return 0;
  double x = Xc[0] / Xc[2], y = Xc[1] / Xc[2];
  if (!in_field(v, x, y))
    return 0;
  hc_view_to_pixel(v, x, y, u, pv);
  return 1;
}

/* Newton for distort(x, y) = (xd, yd) from (*x, *y); 1 when it converges
 * to a point of the lens's field. */
static int newton(const hc_view *v, double xd, double yd, double *x,
                  double *y) {
  const double *k = v->dist;
  double ux = *x, uy = *y;
  for (int it = 0; it < 30; it++) {
    double fx, fy, a, b, d;
    distort(k, ux, uy, &fx, &fy);
    fx -= xd;
    fy -= yd;
    if (fabs(fx) + fabs(fy) < 1e-13 * (1 + fabs(xd) + fabs(yd))) {
      *x = ux, *y = uy;
      return in_field(v, ux, uy);
    }
    double det = jacobian(k, ux, uy, &a, &b, &d);
    if (!(det > 1e-9))
      return 0;
    ux -= (d * fx - b * fy) / det;
    uy -= (a * fy - b * fx) / det;
  }
  return 0;
}

hc_status hc_view_undistort(const hc_view *v, double u, double pv, double *x,
                            double *y) {
  double yd = (pv - v->K[5]) / v->K[4];
  double xd = (u - v->K[2] - v->K[1] * yd) / v->K[0];
  const double *k = v->dist;
  /* Beyond the fold nothing maps there (hc_view_project): a point of the
   * outline out there (the image's corners under strong barrel
   * distortion) moves in to just inside the fold's image radius. */
  double fold = view_fold(v);
  if (isfinite(fold)) {
    double rf = sqrt(fold), s = fold;
    double rdmax = 0.999 * rf * (1 + s * (k[0] + s * (k[1] + s * k[4])));
    double rd = hypot(xd, yd);
    if (rd > rdmax)
      xd *= rdmax / rd, yd *= rdmax / rd;
  }
  double ux = xd, uy = yd;
  if (newton(v, xd, yd, &ux, &uy)) {
    *x = ux, *y = uy;
    return HC_OK;
  }
  /* Tangential terms bend the fold's image off the circle: move in along
   * the ray to the principal point, to the farthest scale that inverts
   * (the centre always does). */
  double lo = 0, hi = 1, bx = 0, by = 0;
  for (int it = 0; it < 40; it++) {
    double m = 0.5 * (lo + hi), tx = bx, ty = by;
    if (newton(v, m * xd, m * yd, &tx, &ty))
      lo = m, bx = tx, by = ty;
    else
      hi = m;
  }
  if (lo > 0.5) {
    *x = bx, *y = by;
    return HC_OK;
  }
  return hc_fail(HC_E_INVAL,
                 "camera %d: distortion cannot be inverted at "
                 "pixel (%g, %g)",
                 v->id, u, pv);
}

int hc_view_vote(const hc_view *v, const double X[3]) {
  double u, pv;
  if (!v->mask || !hc_view_project(v, X, &u, &pv))
    return 1;
  double fu = floor(u + 0.5), fv = floor(pv + 0.5);
  if (!(fu >= 0 && fu < v->width && fv >= 0 && fv < v->height))
    return 1; /* outside the image: no vote */
  return *hc_image_px(v->mask, (int)fu, (int)fv) == HC_FG;
}

#include "camera.h"

#include <math.h>

static void cross3(const double a[3], const double b[3], double o[3]) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

static double norm3(const double a[3]) {
  return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

hc_status hc_pose_look_at(double R[9], double t[3], const double eye[3],
                          const double target[3], const double world_up[3]) {
  double f[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
  double nf = norm3(f);
  if (!(nf > 1e-12))
    return hc_fail(HC_E_INVAL, "look-at: eye and target coincide");
  double x[3], y[3];
  cross3(f, world_up, x); /* right = forward x up, as y_cam points down */
  double nx = norm3(x);
  if (!(nx > 1e-9 * nf))
    return hc_fail(HC_E_INVAL, "look-at: view direction parallel to up");
  for (int i = 0; i < 3; i++) {
    f[i] /= nf;
    x[i] /= nx;
  }
  cross3(f, x, y); /* y_cam = z_cam x x_cam: down in the image */
  for (int i = 0; i < 3; i++) {
    R[i] = x[i];
    R[3 + i] = y[i];
    R[6 + i] = f[i];
  }
  for (int r = 0; r < 3; r++)
    t[r] = -(R[3 * r] * eye[0] + R[3 * r + 1] * eye[1] + R[3 * r + 2] * eye[2]);
  return HC_OK;
}

void hc_pose_to_cam(const double R[9], const double t[3], const double X[3],
                    double Xc[3]) {
  for (int r = 0; r < 3; r++)
    Xc[r] = R[3 * r] * X[0] + R[3 * r + 1] * X[1] + R[3 * r + 2] * X[2] + t[r];
}

void hc_pose_to_world(const double R[9], const double t[3], const double Xc[3],
                      double X[3]) {
  double d[3] = {Xc[0] - t[0], Xc[1] - t[1], Xc[2] - t[2]};
  for (int c = 0; c < 3; c++) /* R^T (Xc - t) */
    X[c] = R[c] * d[0] + R[3 + c] * d[1] + R[6 + c] * d[2];
}

void hc_pose_center(const double R[9], const double t[3], double C[3]) {
  const double zero[3] = {0, 0, 0};
  hc_pose_to_world(R, t, zero, C);
}

void hc_pinhole_distort(const hc_pinhole *c, double x, double y, double *xd,
                        double *yd) {
  double r2 = x * x + y * y;
  double rad = 1 + c->k1 * r2 + c->k2 * r2 * r2;
  *xd = x * rad + 2 * c->p1 * x * y + c->p2 * (r2 + 2 * x * x);
  *yd = y * rad + c->p1 * (r2 + 2 * y * y) + 2 * c->p2 * x * y;
}

/* Jacobian of hc_pinhole_distort at (x, y): [a b; e d]. */
static void distort_jacobian(const hc_pinhole *c, double x, double y,
                             double J[4]) {
  double r2 = x * x + y * y;
  double rad = 1 + c->k1 * r2 + c->k2 * r2 * r2;
  double g = 2 * (c->k1 + 2 * c->k2 * r2); /* d rad / d(x,y) = g (x, y) */
  J[0] = rad + g * x * x + 2 * c->p1 * y + 6 * c->p2 * x;
  J[1] = g * x * y + 2 * c->p1 * x + 2 * c->p2 * y;
  J[2] = g * x * y + 2 * c->p1 * x + 2 * c->p2 * y;
  J[3] = rad + g * y * y + 6 * c->p1 * y + 2 * c->p2 * x;
}

hc_status hc_pinhole_undistort(const hc_pinhole *c, double xd, double yd,
                               double *x, double *y) {
  double ux = xd, uy = yd;
  for (int it = 0; it < 60; it++) {
    double fx, fy, J[4];
    hc_pinhole_distort(c, ux, uy, &fx, &fy);
    fx -= xd;
    fy -= yd;
    distort_jacobian(c, ux, uy, J);
    double det = J[0] * J[3] - J[1] * J[2];
    if (!(det > 1e-9)) /* folded or degenerate: no unique inverse */
      break;
    if (fabs(fx) + fabs(fy) < 1e-15 * (1 + fabs(xd) + fabs(yd))) {
      *x = ux;
      *y = uy;
      return HC_OK;
    }
    ux -= (J[3] * fx - J[1] * fy) / det;
    uy -= (J[0] * fy - J[2] * fx) / det;
  }
  double fx, fy;
  hc_pinhole_distort(c, ux, uy, &fx, &fy);
  if (fabs(fx - xd) + fabs(fy - yd) < 1e-12 * (1 + fabs(xd) + fabs(yd))) {
    *x = ux; /* converged to rounding, just not below the strict bound */
    *y = uy;
    return HC_OK;
  }
  return hc_fail(HC_E_INVAL,
                 "distortion (k1 %g, k2 %g, p1 %g, p2 %g) cannot be inverted "
                 "at (%g, %g)",
                 c->k1, c->k2, c->p1, c->p2, xd, yd);
}

int hc_pinhole_project(const hc_pinhole *c, const double X[3], double *u,
                       double *v) {
  double Xc[3], xd, yd;
  hc_pose_to_cam(c->R, c->t, X, Xc);
  if (!(Xc[2] > 0))
    return 0;
  hc_pinhole_distort(c, Xc[0] / Xc[2], Xc[1] / Xc[2], &xd, &yd);
  *u = c->fx * xd + c->cx;
  *v = c->fy * yd + c->cy;
  return 1;
}

hc_status hc_pinhole_unproject(const hc_pinhole *c, double u, double v,
                               double dir[3]) {
  double x, y;
  HC_TRY(hc_pinhole_undistort(c, (u - c->cx) / c->fx, (v - c->cy) / c->fy, &x,
                              &y));
  double dc[3] = {x, y, 1}, n = norm3(dc);
  for (int i = 0; i < 3; i++) /* rotate only: R^T dc */
    dir[i] = (c->R[i] * dc[0] + c->R[3 + i] * dc[1] + c->R[6 + i] * dc[2]) / n;
  return HC_OK;
}

void hc_equirect_ray(const hc_equirect *c, double x, double y, double dir[3]) {
  double alpha = M_PI * (c->height - y) / c->height;
  double theta = 2 * M_PI * (c->width - x) / c->width;
  double dc[3] = {sin(alpha) * cos(theta), sin(alpha) * sin(theta),
                  -cos(alpha)};
  for (int i = 0; i < 3; i++)
    dir[i] = c->R[i] * dc[0] + c->R[3 + i] * dc[1] + c->R[6 + i] * dc[2];
}

void hc_equirect_pixel(const hc_equirect *c, const double dir[3], double *x,
                       double *y) {
  double d[3];
  for (int r = 0; r < 3; r++)
    d[r] = c->R[3 * r] * dir[0] + c->R[3 * r + 1] * dir[1] +
           c->R[3 * r + 2] * dir[2];
  /* atan2 forms stay accurate near the poles, unlike acos. */
  double alpha = atan2(sqrt(d[0] * d[0] + d[1] * d[1]), -d[2]);
  double theta = atan2(d[1], d[0]); /* (-pi, pi] */
  if (theta <= 0)
    theta += 2 * M_PI; /* (0, 2 pi]: x = W (1 - theta / 2 pi) in [0, W) */
  *x = c->width * (1 - theta / (2 * M_PI));
  if (*x >= c->width)
    *x = 0;
  *y = c->height * (1 - alpha / M_PI);
}

int hc_equirect_project(const hc_equirect *c, const double X[3], double *x,
                        double *y) {
  double C[3];
  hc_pose_center(c->R, c->t, C);
  double d[3] = {X[0] - C[0], X[1] - C[1], X[2] - C[2]};
  if (!(norm3(d) > 0))
    return 0;
  hc_equirect_pixel(c, d, x, y);
  return 1;
}

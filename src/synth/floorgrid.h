/* Which floor points can the moving solids shadow from a light, decided
 * per frame on a grid over the floor plane before any shadow ray is cast.
 *
 * Every shadow ray from a floor point o (at z = z0) towards a point of an
 * area light (horizontal disk, radius rho) or of the sun's cone (angular
 * radius a) stays, at ray parameter s, within hc + s k of the centre ray
 * from the cell's centre, where hc bounds |o - cell centre| and k = rho
 * (disk, rays o + s (q - o), s in [0, 1]) or tan a (sun, unit centre
 * direction). A cell is
 *   CLEAR    when that beam misses every solid by a margin: each of the
 *            light's rays from the cell is unblocked, so the visibility is
 *            exactly 1 and the label ray is clear;
 *   BLOCKED  when the whole cross-section of the beam at some s lies
 *            inside one solid (with a margin): every ray from the cell
 *            enters it, visibility exactly 0, the label ray is blocked;
 *   MIXED    otherwise: trace the rays.
 * The margins (0.1 mm) are far above float rounding in the ray tests, so
 * the image and labels are the same as with every ray traced. */
#ifndef HC_SYNTH_FLOORGRID_H
#define HC_SYNTH_FLOORGRID_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"
#include "prim.h"

enum { HC_VIS_CLEAR, HC_VIS_MIXED, HC_VIS_BLOCKED };

/* A light as the beam tests see it. */
typedef struct hc_beam_light {
  int directional;
  double c[3]; /* disk centre, or unit direction towards the sun */
  double k;    /* disk radius, or tan(cone radius) */
} hc_beam_light;

typedef struct hc_floor_grid {
  int nx, ny;           /* 0: no grid (light not above the solids) */
  double x0, y0;        /* corner of cell (0, 0) */
  double cs, inv;       /* cell edge and its inverse */
  uint8_t *cls;         /* nx * ny classes, x fastest */
  uint64_t *who;        /* per MIXED cell: the solids that made it so */
  size_t cap;           /* allocated cells, reused from frame to frame */
  struct hc_pbound *pb; /* the build's solids as the beam tests see them */
} hc_floor_grid;

/* Classifies the floor z = z0 under light L for the n <= 64 solids p (all
 * of them must lie above z0). Leaves nx = 0 when the light is not above
 * them all. Only HC_E_NOMEM fails. */
hc_status hc_floor_grid_build(hc_floor_grid *g, const hc_beam_light *L,
                              const hc_prim *p, int n, double z0);
void hc_floor_grid_free(hc_floor_grid *g);

/* Class of the floor point (x, y): its cell's. For MIXED, *who gets the
 * solids (bits = indices into the build's p) that made the cell MIXED: no
 * other solid can block a ray of the beam. The point's own beam is not
 * tested: about three quarters of such tests stayed MIXED, and the rays
 * decide the rest as the proofs would (a CLEAR beam's rays all see the
 * light, a BLOCKED one's none), at less cost than the tests. -1 when g
 * has no grid; points outside the grid are CLEAR. */
int hc_floor_grid_class(const hc_floor_grid *g, float x, float y,
                        uint64_t *who);
/* 1 when every cell meeting the box [x0, x1] x [y0, y1] is CLEAR (g must
 * have a grid). */
int hc_floor_grid_clear(const hc_floor_grid *g, double x0, double y0, double x1,
                        double y1);

#endif

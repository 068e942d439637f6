/* A synthetic take: cameras, a static world, the actors' solids and the
 * lighting of every frame, rendered camera by camera. The studio and
 * outdoor takes (studio.c, outdoor.c) fill one of these; everything else
 * (rendering, output files) is shared.
 *
 * Output layout under o.out (docs/synth.md):
 *   rig.yml                    cameras, OpenCV FileStorage YAML
 *   cam%02d/plate.png          empty scene, same sensor model
 *   cam%02d/%06d.png           frame
 *   cam%02d/gt%06d.png         labels: 255 actor, 50 actor's shadow on the
 *                              floor, 0 other
 *   truth/%06d.json            per frame: time, lights, people
 *   truth/%06d.ply, .occ       studio: actor mesh and occupancy grid */
#ifndef HC_SYNTH_TAKE_H
#define HC_SYNTH_TAKE_H

#include "../core/image.h"
#include "figure.h"
#include "noise.h"
#include "options.h"
#include "render.h"

/* Studio room: the box [-hx, hx] x [-hy, hy] x [0, hz]. */
typedef struct hc_room {
  float hx, hy, hz;
  uint64_t key; /* cloth texture seed */
  float phase[6][4];
  /* lattice tables of the cloth's noise (same values, fewer hashes) */
  hc_noise_tab floor_h, floor_s, wall_n[4], wall_s[4];
} hc_room;

/* Outdoor ground plane z = 0, visible up to `range` metres. */
typedef struct hc_ground {
  uint64_t key;
  float range;
} hc_ground;

typedef struct hc_take {
  hc_synth_opts o;
  hc_rt rt;
  int ncam;
  hc_synth_view *views;
  hc_world world;
  hc_room room;
  hc_ground ground;
  hc_prim statics[HC_MAX_STATIC];
  int nstatic;
  int npeople;
  /* Per frame f: nsamples motion samples then the instant, nprims each:
   * prims + (f * (nsamples + 1) + s) * nprims; s = nsamples is the instant. */
  int nframes, nsamples, nprims;
  hc_prim *prims;
  hc_lighting *light; /* per frame */
  hc_lighting plate_light;
  float *sun_scale; /* outdoor: sun intensity factor per frame */
  hc_sensor sensor;
  /* the camera whose cache is built */
  hc_renderer *cur;
  int cur_cam;
} hc_take;

/* Sets the take up; refuses options whose occupancy grids would be too
 * large (hc_take_write checks the cameras before it writes). */
hc_status hc_take_new(hc_take **out, const hc_synth_opts *o);
void hc_take_free(hc_take *t);

/* The solids at the instant of frame f (labels, truth). */
const hc_prim *hc_take_prims(const hc_take *t, int f);
/* Frame description for the renderer (pointers into t). */
void hc_take_frame(const hc_take *t, int f, hc_frame *fr);
/* Renders frame f of camera cam (f = -1: the plate, gt untouched). rgb and
 * gt are allocated by the call. */
hc_status hc_take_render(hc_take *t, int cam, int f, hc_image *rgb,
                         hc_image *gt);

/* Progress callback: done of total images, and a short note. */
typedef void (*hc_progress_fn)(void *ctx, int done, int total,
                               const char *note);
/* Writes the whole take (layout above). An output folder that already
 * holds a take (rig.yml, a cam%02d folder or truth/) is refused unless
 * o.overwrite; then the files of the layout are removed first, and
 * nothing else (a folder left holding other files is kept, with a
 * warning). Before anything is removed or written, camera 0's cache is
 * built and every camera's rays checked (a lens distortion that cannot
 * be inverted), so that such a failure leaves the folder as it was. */
hc_status hc_take_write(hc_take *t, hc_progress_fn progress, void *ctx);

/* Allocates prims, light and sun_scale for nframes x nsamples (set-up). */
hc_status hc_take_alloc_frames(hc_take *t);
/* Set-up of the two takes (called by hc_take_new). */
hc_status hc_studio_setup(hc_take *t);
hc_status hc_outdoor_setup(hc_take *t);
/* Per-frame truth files other than images. */
hc_status hc_studio_truth(const hc_take *t, int f, const char *dir);
hc_status hc_outdoor_truth(const hc_take *t, int f, const char *dir);

/* The outdoor sun's elevation in degrees at frame f, from e0 (28..45):
 * down 0.01 degree a frame to HC_SUN_MIN_ELEVATION, then back up to e0
 * and down again (a triangle wave), so that no take's sun nears the
 * horizon, whatever its length. */
#define HC_SUN_MIN_ELEVATION 10.0
double hc_outdoor_sun_elevation(double e0, int f);

/* A walker's x at time tt when walking x0 + v * tt (v signed) without
 * limit would leave |x| <= HC_WALK_TURN: there it turns and walks back (a
 * triangle wave), so that no take's people leave the ground plane or
 * shrink to a pixel, whatever its length. *dir gets the walking
 * direction, +1 or -1. Within the limit it is x0 + v * tt exactly. */
#define HC_WALK_TURN 20.0
double hc_outdoor_walk_x(double x0, double v, double tt, int *dir);

#endif

/* The renderer shared by both takes: one camera at a time, a per-camera
 * cache of the static background (ray directions, background hits,
 * albedo, normals and, when the lighting never changes, the lit colour),
 * then per frame only what the moving actors touch is traced again with
 * Embree: primary rays that can reach an actor's box (16-wide packets)
 * and shadow rays of surface points whose path to a light can cross one.
 * Floor points first ask a per-frame grid (floorgrid.h) that proves most
 * of them fully lit or fully shadowed for every sample ray, so only the
 * penumbra traces rays: 4 stratified ones, and the other 12 of the 16
 * only where those 4 disagree.
 * Rows are split over threads; every random number comes from a hash of
 * (seed, camera, frame, pixel), so the bytes never depend on the thread
 * count or schedule.
 *
 * Ground-truth labels (CDnet codes) at the frame's instant:
 *   255  the primary ray hits an actor (owner >= 0);
 *    50  it hits the floor (the ground) and the ray from that point to the
 *        centre of at least one light is blocked by an actor;
 *     0  everything else (walls and static objects in an actor's shadow,
 *        and the static objects' own shadows, included). */
#ifndef HC_SYNTH_RENDER_H
#define HC_SYNTH_RENDER_H

#include <stdint.h>

#include "../core/image.h"
#include "../geom/camera.h"
#include "../geom/rig.h"
#include "prim.h"
#include "scene.h"

#define HC_MAX_LIGHTS 4
#define HC_MAX_BLUR 8
#define HC_MAX_PEOPLE 4
#define HC_MAX_STATIC 16
#define HC_SHADOW_SAMPLES 16 /* soft-shadow rays per light (4 first) */

/* A light. Area lights are horizontal disks facing down (studio lamps);
 * a directional light is the sun, a cone of angular radius `radius`. */
typedef struct hc_light {
  int directional;
  float pos[3]; /* disk centre, or unit direction towards the sun */
  float radius; /* disk radius in m, or angular radius in radians */
  float rgb[3]; /* disk: irradiance at 1 m head-on; sun: irradiance */
} hc_light;

typedef struct hc_lighting {
  int n;
  hc_light l[HC_MAX_LIGHTS];
  float ambient[3]; /* fill light / sky irradiance on an upward surface */
  float spill[3];   /* what actors reflect at grazing angles (screen, sky) */
  float bounce[3];  /* light from the floor onto actors' lower sides */
  float sky[2][3];  /* zenith and horizon radiance, for a world's sky */
} hc_lighting;

enum {
  HC_SURF_SKY,
  HC_SURF_FLOOR,
  HC_SURF_WALL,
  HC_SURF_CEILING,
  HC_SURF_OBJECT
};

/* A background hit: distance, shading normal, albedo, surface kind.
 * HC_SURF_FLOOR means the plane z = 0 with geometric normal +z. */
typedef struct hc_bg_hit {
  float t, n[3], albedo[3];
  int surf;
} hc_bg_hit;

/* The static world: an analytic background (room or ground plane), an
 * optional sky, and static solids (owner -1) traced with Embree. */
typedef struct hc_world {
  int (*hit)(const void *ctx, const float o[3], const float d[3],
             hc_bg_hit *h); /* 0: nothing (sky) */
  void (*sky)(const void *ctx, const hc_lighting *l, const float d[3],
              float rgb[3]); /* NULL: black */
  const void *ctx;
  const hc_prim *statics;
  int nstatic;
  int static_light; /* lighting identical in every frame: cache it */
  /* optional: hit for n <= 16 rays from o (directions d + 3 k, hits h[k]
   * zeroed by the caller, ok[k] hit's return value), the same results */
  void (*hit16)(const void *ctx, const float o[3], const float *d, int n,
                hc_bg_hit *h, int *ok);
} hc_world;

typedef struct hc_synth_view {
  hc_cam_model model;
  hc_pinhole pin;   /* model == HC_CAM_PINHOLE */
  hc_equirect eq;   /* model == HC_CAM_EQUIRECT */
  float vignetting; /* 0..1: weight of the cos^4 fall-off (pinhole) */
} hc_synth_view;

typedef struct hc_sensor {
  float exposure; /* linear radiance 1/exposure reaches full scale */
  float noise;    /* multiplier on the noise model; 0: noise-free */
} hc_sensor;

/* One frame: the moving solids at each motion-blur sample (nsamples >= 1,
 * equal counts) and at the frame's instant (labels), and the lighting. */
typedef struct hc_frame {
  int nsamples, nprims;
  const hc_prim *prims[HC_MAX_BLUR];
  const hc_prim *gt;
  hc_lighting light;
} hc_frame;

typedef struct hc_renderer hc_renderer;

/* HC_E_INVAL when some pixel's ray cannot be computed (a lens distortion
 * that cannot be inverted over the image): what hc_renderer_new would
 * find, without the cache (about 0.3 s for a distorted 1080p camera). */
hc_status hc_synth_view_check(const hc_synth_view *v);

/* Builds the camera's cache; `light` is the lighting of the static cache
 * (used when w->static_light). threads >= 1. */
hc_status hc_renderer_new(hc_renderer **out, hc_rt *rt, const hc_world *w,
                          const hc_synth_view *v, const hc_lighting *light,
                          int threads);
void hc_renderer_free(hc_renderer *r);

/* For tests: on = 1 sends every run of pixels down the scalar code that
 * its lanes (4- and 16-wide paths) must match byte for byte; 0 back to
 * the lanes. Rebuilds the camera's cache. */
hc_status hc_renderer_force_scalar(hc_renderer *r, int on);

/* Renders f (nprims 0: the empty plate) into rgb (3 channels, allocated
 * here) and, when gt is not NULL, the labels (1 channel). noise_key
 * selects the sensor-noise realisation. */
hc_status hc_render(hc_renderer *r, const hc_frame *f, const hc_sensor *s,
                    uint64_t noise_key, hc_image *rgb, hc_image *gt);

#endif

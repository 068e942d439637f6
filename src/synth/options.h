/* Options of hullcast-synth, parsed here so that tests can check them. */
#ifndef HC_SYNTH_OPTIONS_H
#define HC_SYNTH_OPTIONS_H

#include <stdint.h>

#include "../core/status.h"

typedef enum { HC_TAKE_STUDIO, HC_TAKE_OUTDOOR } hc_take_kind;

typedef struct hc_synth_opts {
  int take;          /* hc_take_kind */
  int frames;        /* 10 */
  int cameras;       /* studio 13, outdoor 1 */
  int width, height; /* studio 1280x720, outdoor 2048x1024 */
  uint64_t seed;     /* 1 */
  const char *out;   /* output directory (required) */
  int threads;       /* 2 */
  double fps;        /* 25: frame interval of the animation */
  int blur;          /* motion-blur samples, 1 = off */
  double shutter;    /* exposure as a fraction of the interval, 0.5 */
  double noise;      /* sensor-noise multiplier, 1; 0 = none */
  int quiet;         /* no progress lines */
  int render_only;   /* render but write only rig and truth (benchmark) */
  int overwrite;     /* out may hold a take: its files are removed first */
  /* How plates and frames are compressed: HC_PNG_HUFFMAN (-1; the default
   * when there is sensor noise), 0 stored, 1..12 deflate (1 without noise,
   * where literals alone cannot go below a bit a pixel) */
  int png_level;
  /* studio */
  double dist[4];    /* k1 k2 p1 p2, 0 */
  double fov;        /* vertical field of view, degrees, 50 */
  double vignetting; /* 0.35 */
  int lights;        /* 2 */
  int outfit;        /* hc_outfit */
  int motion;        /* hc_motion */
  double voxel;      /* occupancy voxel edge, metres, 0.01 */
  /* outdoor */
  int people;                 /* 2 */
  double cam_height;          /* 1.6 */
  int cloud_start, cloud_end; /* frames [start, end) under the cloud;
                                 default frames/3 .. 2 frames/3; -1 none */
} hc_synth_opts;

/* Parses `argv[1]` = studio | outdoor and the options that follow into o
 * (defaults filled in first). *help is set for --help (o untouched then).
 * Errors are HC_E_INVAL with a message naming the option. */
hc_status hc_synth_parse(int argc, char **argv, hc_synth_opts *o, int *help);
/* The --help text. */
const char *hc_synth_usage(void);

#endif

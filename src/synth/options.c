#include "options.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "../core/image.h"
#include "../core/png.h"
#include "figure.h"
#include "render.h"

static const char usage[] =
    "usage: hullcast-synth studio|outdoor --out DIR [options]\n"
    "Renders a synthetic take with exact ground truth (see docs/synth.md).\n"
    "\n"
    "common options:\n"
    "  --out DIR            output directory (created; one that holds a\n"
    "                       take is refused unless --overwrite)\n"
    "  --overwrite          replace the take in --out: its files are\n"
    "                       removed first (only those of the take layout)\n"
    "  --frames N           frames to render (10)\n"
    "  --cameras K          cameras (studio 13, outdoor 1)\n"
    "  --size WxH           image size (studio 1280x720, outdoor 2048x1024)\n"
    "  --seed S             seed of everything random (1)\n"
    "  --threads T          rendering threads (2)\n"
    "  --fps F              frame rate of the animation (25)\n"
    "  --blur S             motion-blur samples per frame, 1 = off (1..8)\n"
    "  --shutter F          exposure time as a fraction of a frame (0.5)\n"
    "  --noise X            sensor-noise multiplier, 0 = none (1)\n"
    "  --render-only        render, but write only rig.yml and truth/\n"
    "  --png-level L        how plates and frames are compressed: huff\n"
    "                       (literals only, a Huffman code per strip:\n"
    "                       as fast as 0 and smaller than 1 on noisy\n"
    "                       frames), 0 (stored, about twice the size)\n"
    "                       or a deflate level 1..12 (huff; 1 with\n"
    "                       --noise 0)\n"
    "  --quiet              no progress on stderr\n"
    "studio options (errors in an outdoor take):\n"
    "  --distortion K1[,K2[,P1,P2]]  lens distortion, OpenCV model (0)\n"
    "  --fov DEG            vertical field of view (50)\n"
    "  --vignetting V       cos^4 fall-off weight, 0..1 (0.35)\n"
    "  --lights N           lamps casting soft shadows, 1..4 (2)\n"
    "  --outfit NAME        default | dark | greenish | bright (default)\n"
    "  --motion NAME        walk | arms (walk)\n"
    "  --voxel M            occupancy-grid voxel edge in metres (0.01)\n"
    "outdoor options (errors in a studio take):\n"
    "  --people N           walking people, 1..3 (2)\n"
    "  --cam-height H       camera height above the ground, m (1.6)\n"
    "  --cloud A[,B]|none   frames [A, B) under a passing cloud, whole\n"
    "                       numbers, A < frames (frames/3 .. 2*frames/3)\n"
    "  --help               this text\n";

const char *hc_synth_usage(void) { return usage; }

static void defaults(hc_synth_opts *o) {
  memset(o, 0, sizeof *o);
  o->frames = 10;
  o->cameras = -1;
  o->seed = 1;
  o->threads = 2;
  o->fps = 25;
  o->blur = 1;
  o->shutter = 0.5;
  o->noise = 1;
  o->fov = 50;
  o->vignetting = 0.35;
  o->lights = 2;
  o->outfit = HC_OUTFIT_DEFAULT;
  o->motion = HC_MOTION_WALK;
  o->voxel = 0.01;
  o->png_level = -2; /* by the noise, in resolve() */
  o->people = 2;
  o->cam_height = 1.6;
  o->cloud_start = o->cloud_end = -2; /* -2: default, -1: none */
}

static hc_status parse_int(const char *opt, const char *v, long lo, long hi,
                           int *out) {
  char *end;
  errno = 0;
  long x = strtol(v, &end, 10);
  if (errno || end == v || *end || x < lo || x > hi)
    return hc_fail(HC_E_INVAL, "%s: '%s' is not an integer in %ld..%ld", opt, v,
                   lo, hi);
  *out = (int)x;
  return HC_OK;
}

static hc_status parse_real(const char *opt, const char *v, double lo,
                            double hi, double *out) {
  char *end;
  errno = 0;
  double x = strtod(v, &end);
  if (errno || end == v || *end || !(x >= lo && x <= hi))
    return hc_fail(HC_E_INVAL, "%s: '%s' is not a number in %g..%g", opt, v, lo,
                   hi);
  *out = x;
  return HC_OK;
}

static hc_status parse_size(const char *v, int *w, int *h) {
  char *end;
  errno = 0;
  long a = strtol(v, &end, 10);
  if (errno || end == v || (*end != 'x' && *end != 'X'))
    return hc_fail(HC_E_INVAL, "--size: '%s' is not WxH", v);
  const char *p = end + 1;
  long b = strtol(p, &end, 10);
  if (errno || end == p || *end)
    return hc_fail(HC_E_INVAL, "--size: '%s' is not WxH", v);
  if (a < 1 || b < 1 || a > HC_IMAGE_MAX_SIDE || b > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_INVAL, "--size: %ldx%ld out of range (1..%d per side)",
                   a, b, HC_IMAGE_MAX_SIDE);
  *w = (int)a;
  *h = (int)b;
  return HC_OK;
}

/* Up to n comma-separated numbers. */
static hc_status parse_list(const char *opt, const char *v, double *out, int n,
                            int *count) {
  const char *p = v;
  for (*count = 0; *count < n;) {
    char *end;
    errno = 0;
    double x = strtod(p, &end);
    if (errno || end == p || (*end && *end != ','))
      return hc_fail(HC_E_INVAL, "%s: bad list '%s'", opt, v);
    out[(*count)++] = x;
    if (!*end)
      return HC_OK;
    p = end + 1;
  }
  return hc_fail(HC_E_INVAL, "%s: at most %d values in '%s'", opt, n, v);
}

static hc_status parse_distortion(const char *v, hc_synth_opts *o) {
  double d[4] = {0, 0, 0, 0};
  int n;
  HC_TRY(parse_list("--distortion", v, d, 4, &n));
  if (n == 3)
    return hc_fail(HC_E_INVAL, "--distortion: give K1[,K2[,P1,P2]]");
  if (!(d[0] >= -1 && d[0] <= 1 && d[1] >= -1 && d[1] <= 1 && d[2] >= -0.1 &&
        d[2] <= 0.1 && d[3] >= -0.1 && d[3] <= 0.1))
    return hc_fail(HC_E_INVAL,
                   "--distortion: |k1|, |k2| <= 1 and |p1|, |p2| <= 0.1");
  memcpy(o->dist, d, sizeof d);
  return HC_OK;
}

/* A frame number of --cloud: decimal digits only (strtod would take NaN,
 * fractions and hex). */
static int frame_number(const char *s, const char **end, int *out) {
  if (!isdigit((unsigned char)*s))
    return 0;
  char *e;
  errno = 0;
  long x = strtol(s, &e, 10);
  if (errno || x > 1000000)
    return 0;
  *out = (int)x;
  *end = e;
  return 1;
}

/* The range only; resolve() checks it against --frames. */
static hc_status parse_cloud(const char *v, hc_synth_opts *o) {
  if (strcmp(v, "none") == 0) {
    o->cloud_start = o->cloud_end = -1;
    return HC_OK;
  }
  int a, b = -3; /* -3: until the end */
  const char *p;
  if (!frame_number(v, &p, &a) || (*p && *p != ',') ||
      (*p == ',' && (!frame_number(p + 1, &p, &b) || *p)))
    return hc_fail(HC_E_INVAL,
                   "--cloud: '%s' is not A or A,B (frame numbers 0..1000000) "
                   "or none",
                   v);
  if (b != -3 && b <= a)
    return hc_fail(HC_E_INVAL, "--cloud: '%s' is an empty range (need A < B)",
                   v);
  o->cloud_start = a;
  o->cloud_end = b;
  return HC_OK;
}

static hc_status parse_name(const char *opt, const char *v, int k, int *out) {
  *out = k ? hc_outfit_parse(v) : hc_motion_parse(v);
  if (*out < 0)
    return hc_fail(HC_E_INVAL, "%s: unknown name '%s'%s", opt, v,
                   k ? " (default, dark, greenish, bright)" : " (walk, arms)");
  return HC_OK;
}

/* Options that only one take reads: given to the other one they would be
 * ignored without a word, so they are errors. */
static hc_status check_take_option(const char *k, int take) {
  static const char *const studio[] = {
      "--distortion", "--fov",    "--vignetting", "--lights",
      "--outfit",     "--motion", "--voxel"};
  static const char *const outdoor[] = {"--people", "--cam-height", "--cloud"};
  const char *const *other = take == HC_TAKE_STUDIO ? outdoor : studio;
  size_t n = take == HC_TAKE_STUDIO ? sizeof outdoor / sizeof *outdoor
                                    : sizeof studio / sizeof *studio;
  for (size_t i = 0; i < n; i++)
    if (!strcmp(k, other[i]))
      return hc_fail(HC_E_INVAL, "%s is %s option (this is %s take)", k,
                     take == HC_TAKE_STUDIO ? "an outdoor" : "a studio",
                     take == HC_TAKE_STUDIO ? "a studio" : "an outdoor");
  return HC_OK;
}

/* One option with its value. */
static hc_status parse_opt(const char *k, const char *v, hc_synth_opts *o) {
  HC_TRY(check_take_option(k, o->take));
  if (!strcmp(k, "--frames"))
    return parse_int(k, v, 1, 1000000, &o->frames);
  if (!strcmp(k, "--cameras"))
    return parse_int(k, v, 1, 64, &o->cameras);
  if (!strcmp(k, "--size"))
    return parse_size(v, &o->width, &o->height);
  if (!strcmp(k, "--seed")) {
    char *end;
    errno = 0;
    unsigned long long s = strtoull(v, &end, 10);
    if (errno || end == v || *end || v[0] == '-')
      return hc_fail(HC_E_INVAL, "--seed: '%s' is not a non-negative integer",
                     v);
    o->seed = s;
    return HC_OK;
  }
  if (!strcmp(k, "--out")) {
    if (!*v)
      return hc_fail(HC_E_INVAL, "--out: empty directory name");
    o->out = v;
    return HC_OK;
  }
  if (!strcmp(k, "--threads"))
    return parse_int(k, v, 1, 64, &o->threads);
  if (!strcmp(k, "--fps"))
    return parse_real(k, v, 0.1, 10000, &o->fps);
  if (!strcmp(k, "--blur"))
    return parse_int(k, v, 1, HC_MAX_BLUR, &o->blur);
  if (!strcmp(k, "--shutter"))
    return parse_real(k, v, 0, 1, &o->shutter);
  if (!strcmp(k, "--noise"))
    return parse_real(k, v, 0, 20, &o->noise);
  if (!strcmp(k, "--png-level")) {
    if (!strcmp(v, "huff")) {
      o->png_level = HC_PNG_HUFFMAN;
      return HC_OK;
    }
    if (parse_int(k, v, 0, 12, &o->png_level) != HC_OK)
      return hc_fail(HC_E_INVAL, "--png-level: '%s' is not huff, 0 or 1..12",
                     v);
    return HC_OK;
  }
  if (!strcmp(k, "--distortion"))
    return parse_distortion(v, o);
  if (!strcmp(k, "--fov"))
    return parse_real(k, v, 10, 150, &o->fov);
  if (!strcmp(k, "--vignetting"))
    return parse_real(k, v, 0, 1, &o->vignetting);
  if (!strcmp(k, "--lights"))
    return parse_int(k, v, 1, HC_MAX_LIGHTS, &o->lights);
  if (!strcmp(k, "--outfit"))
    return parse_name(k, v, 1, &o->outfit);
  if (!strcmp(k, "--motion"))
    return parse_name(k, v, 0, &o->motion);
  if (!strcmp(k, "--voxel"))
    return parse_real(k, v, 0.001, 0.5, &o->voxel);
  if (!strcmp(k, "--people"))
    return parse_int(k, v, 1, 3, &o->people);
  if (!strcmp(k, "--cam-height"))
    return parse_real(k, v, 0.2, 20, &o->cam_height);
  if (!strcmp(k, "--cloud"))
    return parse_cloud(v, o);
  return hc_fail(HC_E_INVAL, "unknown option '%s' (see --help)", k);
}

/* An explicit cloud must darken at least one frame and, where the take
 * has two or more, leave one clear: the take promises a sudden change. */
static hc_status check_cloud(const hc_synth_opts *o) {
  if (o->cloud_start < 0)
    return HC_OK;
  if (o->cloud_start >= o->frames)
    return hc_fail(HC_E_INVAL,
                   "--cloud: starts at frame %d but the take has %d frames "
                   "(0..%d); --cloud none for no cloud",
                   o->cloud_start, o->frames, o->frames - 1);
  if (o->frames >= 2 && o->cloud_start == 0 && o->cloud_end >= o->frames)
    return hc_fail(HC_E_INVAL,
                   "--cloud: covers all %d frames, so the light never "
                   "changes; --cloud none for no cloud",
                   o->frames);
  return HC_OK;
}

static hc_status resolve(hc_synth_opts *o) {
  int studio = o->take == HC_TAKE_STUDIO;
  if (o->cameras < 0)
    o->cameras = studio ? 13 : 1;
  if (o->width == 0) {
    o->width = studio ? 1280 : 2048;
    o->height = studio ? 720 : 1024;
  }
  if (o->cloud_start == -2) {
    o->cloud_start = o->frames >= 2 ? o->frames / 3 : -1;
    o->cloud_end = o->frames >= 2 ? (2 * o->frames) / 3 : -1;
    if (o->cloud_end <= o->cloud_start)
      o->cloud_end = o->cloud_start + 1;
  } else if (o->cloud_end == -3) {
    o->cloud_end = o->frames;
  }
  if (o->png_level == -2)
    o->png_level = o->noise > 0 ? HC_PNG_HUFFMAN : HC_PNG_LEVEL_FAST;
  return studio ? HC_OK : check_cloud(o);
}

static int is_flag(const char *k, hc_synth_opts *o) {
  if (!strcmp(k, "--quiet"))
    return o->quiet = 1;
  if (!strcmp(k, "--render-only"))
    return o->render_only = 1;
  if (!strcmp(k, "--overwrite"))
    return o->overwrite = 1;
  return 0;
}

hc_status hc_synth_parse(int argc, char **argv, hc_synth_opts *out, int *help) {
  hc_synth_opts o;
  defaults(&o);
  *help = 0;
  for (int i = 1; i < argc; i++)
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
      return *help = 1, HC_OK;
  if (argc < 2)
    return hc_fail(HC_E_INVAL, "missing take: studio or outdoor (see --help)");
  if (!strcmp(argv[1], "studio"))
    o.take = HC_TAKE_STUDIO;
  else if (!strcmp(argv[1], "outdoor"))
    o.take = HC_TAKE_OUTDOOR;
  else
    return hc_fail(HC_E_INVAL, "unknown take '%s' (studio or outdoor)",
                   argv[1]);
  for (int i = 2; i < argc; i++) {
    char key[64];
    const char *k = argv[i], *eq = strchr(k, '='), *v;
    if (strncmp(k, "--", 2) != 0)
      return hc_fail(HC_E_INVAL, "unexpected argument '%s'", k);
    if (is_flag(k, &o))
      continue;
    if (eq) {
      size_t n =
          (size_t)(eq - k) < sizeof key - 1 ? (size_t)(eq - k) : sizeof key - 1;
      memcpy(key, k, n);
      key[n] = 0;
      k = key;
      v = eq + 1;
    } else {
      if (i + 1 >= argc)
        return hc_fail(HC_E_INVAL, "%s needs a value", k);
      v = argv[++i];
    }
    HC_TRY(parse_opt(k, v, &o));
  }
  if (!o.out)
    return hc_fail(HC_E_INVAL, "--out DIR is required");
  HC_TRY(resolve(&o));
  *out = o;
  return HC_OK;
}

/* hullcast-seg: segments image sequences or videos offline with the studio
 * pipeline. Option parsing and wiring only; the algorithms are in src/seg. */
#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <libgen.h>
#include <limits.h>
#include <stddef.h>
#include <stdarg.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/capture/frames.h"
#include "../src/capture/prefetch.h"
#include "../src/core/fsutil.h"
#include "../src/core/json.h"
#include "../src/core/log.h"
#include "../src/core/nameset.h"
#include "../src/core/timing.h"
#include "../src/seg/ground.h"
#include "../src/seg/options.h"
#include "../src/seg/pipeline.h"
#include "../src/seg/plate.h"
#include "../src/shim/opencv_shim.h"
#include "../src/core/heap.h"

enum {
  O_PROFILE = 256,
  O_PLATE,
  O_PLATE_FRAMES,
  O_ESTIMATE,
  O_OVERLAY,
  O_JSON,
  O_OUT,
  O_DEVICE,
  O_PLATFORM,
  O_CPU,
  O_CPU_FALLBACK,
  O_TIMES,
  O_QUIET,
  O_SPREAD,
  O_SPREAD_Q,
  O_HELP,
  O_SEG /* + index into the shared segmentation table */
};

typedef struct {
  const char *plate, *overlay, *out, *device, *platform;
  int plate_frames, estimate, json, cpu, cpu_fallback, times, quiet;
  float spread_k, spread_q;
  hc_seg_config cfg;
} seg_args;

static void usage(FILE *to) {
  fprintf(
      to,
      "usage: hullcast-seg [--profile studio] (--plate FILE | "
      "--plate-from-frames N | --estimate-plate)\n"
      "         [--green agf|bgf|none] [--shadow rgb|hsv|c1c2c3|nrgb|none]\n"
      "         [--shadow-label] [--overlay DIR] [--json] --out DIR "
      "INPUT...\n\n"
      "INPUT: image files, directories of images, or video files.\n"
      "Writes one 8-bit PNG mask per frame (input base name): 0 background,\n"
      "255 foreground, 50 removed shadow with --shadow-label.\n\n"
      "  --plate FILE            empty-studio plate image\n"
      "  --plate-from-frames N   plate = per-pixel median of the first N "
      "inputs\n"
      "  --spread-k K            with --plate-from-frames: each pixel must "
      "also differ\n"
      "                          by K x its own --spread-q quantile difference "
      "over those\n"
      "                          frames (moving leaves, water); 0 off (default "
      "2)\n"
      "  --spread-q Q            the quantile of those differences used, 0..1 "
      "(default\n"
      "                          0.75; 0.5 where traffic stands still in many "
      "frames)\n"
      "  --estimate-plate        estimate a clean plate from each frame (green "
      "screen)\n"
      "  --overlay DIR           write figure-style overlays (fg blue, shadow "
      "grey,\n"
      "                          ground red, removed by the green filter "
      "green)\n"
      "  --json                  per-frame and summary lines as JSON on "
      "stdout\n"
      "  --platform P --device D OpenCL choice (index or name, device also "
      "cpu|gpu; env\n"
      "                          HC_CL_PLATFORM, HC_CL_DEVICE); default: "
      "PoCL's CPU device\n"
      "  --cpu                   run the C reference path, no OpenCL\n"
      "  --cpu-fallback          use the C reference path if no OpenCL "
      "platform or device\n"
      "                          exists (a choice that matches none is still "
      "refused)\n"
      "  --times                 per-stage times at the end\n"
      "  --quiet                 no progress on stderr\n\nSegmentation:\n");
  hc_seg_options_usage(to);
}

__attribute__((format(printf, 1, 2))) static int bad(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "hullcast-seg: ");
  vfprintf(stderr, fmt, ap);
  fprintf(stderr, " (see --help)\n");
  va_end(ap);
  return 2;
}

/* A number in lo..hi for option name, else the usage error. */
static int parse_float(const char *name, const char *arg, float lo, float hi,
                       float *out) {
  char *end;
  float v = strtof(arg, &end);
  if (end == arg || *end || !(v >= lo && v <= hi))
    return bad("%s needs a number in %g..%g, got '%s'", name, (double)lo,
               (double)hi, arg);
  *out = v;
  return 0;
}

static int parse_flag(seg_args *a, int c, const char *arg) {
  switch (c) {
  case O_PROFILE:
    if (strcmp(arg, "studio") != 0)
      return bad("profile '%s' is not available yet (only 'studio')", arg);
    return 0;
  case O_PLATE:
    a->plate = arg;
    return 0;
  case O_PLATE_FRAMES: {
    char *end;
    errno = 0;
    long n = strtol(arg, &end, 10);
    if (errno || !isdigit((unsigned char)arg[0]) || *end || n < 1 ||
        n > HC_PLATE_MAX_FRAMES)
      return bad("--plate-from-frames needs N in 1..%d, got '%s'",
                 HC_PLATE_MAX_FRAMES, arg);
    a->plate_frames = (int)n;
    return 0;
  }
  case O_ESTIMATE:
    a->estimate = 1;
    return 0;
  case O_OVERLAY:
    a->overlay = arg;
    return 0;
  case O_JSON:
    a->json = 1;
    return 0;
  case O_OUT:
    a->out = arg;
    return 0;
  case O_DEVICE:
    a->device = arg;
    return 0;
  case O_PLATFORM:
    a->platform = arg;
    return 0;
  case O_CPU:
    a->cpu = 1;
    return 0;
  case O_CPU_FALLBACK:
    a->cpu_fallback = 1;
    return 0;
  case O_TIMES:
    a->times = 1;
    return 0;
  case O_QUIET:
    a->quiet = 1;
    return 0;
  case O_SPREAD:
    return parse_float("--spread-k", arg, 0, 64, &a->spread_k);
  case O_SPREAD_Q:
    return parse_float("--spread-q", arg, 0, 1, &a->spread_q);
  default:
    break;
  }
  if (c >= O_SEG) {
    if (hc_seg_option_apply(&a->cfg, c - O_SEG, arg) != HC_OK)
      return bad("%s", hc_last_error());
    return 0;
  }
  return bad("%s", "unknown option");
}

static int parse_args(int argc, char **argv, seg_args *a) {
  static const struct option fixed[] = {
      {"profile", 1, 0, O_PROFILE},
      {"plate", 1, 0, O_PLATE},
      {"plate-from-frames", 1, 0, O_PLATE_FRAMES},
      {"estimate-plate", 0, 0, O_ESTIMATE},
      {"overlay", 1, 0, O_OVERLAY},
      {"json", 0, 0, O_JSON},
      {"out", 1, 0, O_OUT},
      {"device", 1, 0, O_DEVICE},
      {"platform", 1, 0, O_PLATFORM},
      {"cpu", 0, 0, O_CPU},
      {"cpu-fallback", 0, 0, O_CPU_FALLBACK},
      {"times", 0, 0, O_TIMES},
      {"quiet", 0, 0, O_QUIET},
      {"spread-k", 1, 0, O_SPREAD},
      {"spread-q", 1, 0, O_SPREAD_Q},
      {"help", 0, 0, O_HELP},
  };
  enum { NFIXED = sizeof fixed / sizeof fixed[0] };
  const hc_seg_option *t;
  int nseg = hc_seg_options(&t);
  struct option longopts[NFIXED + 64 + 1];
  if (nseg > 64)
    return bad("%s", "segmentation option table too large");
  memcpy(longopts, fixed, sizeof fixed);
  for (int i = 0; i < nseg; i++)
    longopts[NFIXED + i] =
        (struct option){t[i].name, t[i].has_arg, 0, O_SEG + i};
  longopts[NFIXED + nseg] = (struct option){0, 0, 0, 0};
  int c;
  while ((c = getopt_long(argc, argv, "ho:", longopts, NULL)) != -1) {
    if (c == 'h' || c == O_HELP) {
      usage(stdout);
      exit(0);
    }
    if (c == '?')
      return 2;
    int rc = parse_flag(a, c == 'o' ? O_OUT : c, optarg);
    if (rc)
      return rc;
  }
  int plates = (a->plate != NULL) + (a->plate_frames > 0) + a->estimate;
  if (plates != 1)
    return bad(
        "%s",
        "give exactly one of --plate, --plate-from-frames, --estimate-plate");
  if (!a->out || !*a->out)
    return bad("%s", a->out ? "--out: an empty folder name"
                            : "--out DIR is required");
  if (a->overlay && !*a->overlay)
    return bad("%s", "--overlay: an empty folder name");
  if (optind >= argc)
    return bad("%s", "no INPUT given");
  return 0;
}

static int make_dir(const char *dir) {
  if (hc_make_dirs(dir) == HC_OK)
    return 0;
  fprintf(stderr, "hullcast-seg: %s\n", hc_last_error());
  return -1;
}

/* The folders an input's frames live in: the input itself for a
 * directory; else the file's folder, and the folder of the file a link
 * points to (resolved; returns how many could be). */
static int input_folders(const char *in, char out[2][PATH_MAX]) {
  struct stat st;
  char copy[PATH_MAX], real[PATH_MAX];
  if (stat(in, &st) == 0 && S_ISDIR(st.st_mode))
    return realpath(in, out[0]) != NULL;
  int n = 0;
  snprintf(copy, sizeof copy, "%s", in);
  if (realpath(dirname(copy), out[n]))
    n++;
  if (realpath(in, real) && realpath(dirname(real), out[n]))
    n++;
  return n;
}

/* Masks named after the inputs must not land among them (a frame x.png
 * would be replaced by its mask), nor overlays on masks of the same name. */
static int check_out_dirs(const seg_args *a, char **inputs, int n) {
  char out[PATH_MAX], ov[PATH_MAX], in[2][PATH_MAX];
  if (!realpath(a->out, out))
    return 0; /* not made yet; checked again once it is */
  int has_ov = a->overlay && realpath(a->overlay, ov);
  if (has_ov && !strcmp(out, ov)) {
    fprintf(stderr,
            "hullcast-seg: --overlay and --out are the same folder "
            "(%s): overlays would replace the masks\n",
            a->out);
    return -1;
  }
  for (int i = 0; i < n; i++) {
    const char *hit = NULL;
    for (int k = input_folders(inputs[i], in); k-- > 0 && !hit;)
      hit = !strcmp(in[k], out)            ? a->out
            : has_ov && !strcmp(in[k], ov) ? a->overlay
                                           : NULL;
    if (hit) {
      fprintf(stderr,
              "hullcast-seg: %s holds the input %s: its masks or overlays "
              "would replace or mix with the frames; write them to another "
              "folder\n",
              hit, inputs[i]);
      return -1;
    }
  }
  return 0;
}

static int die(const char *what) {
  fprintf(stderr, "hullcast-seg: error: %s%s%s\n", what, *what ? ": " : "",
          hc_last_error());
  return 1;
}

/* The median needs all the frames at once, up to hold of the n asked
 * for: refuse before the machine runs out of memory (half of it, leaving
 * room for the pipeline and the OS). */
static hc_status check_plate_memory(const hc_image *first, int n, int hold) {
  double need = (double)hold * (double)first->stride * first->height;
  long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  double have = pages > 0 && page > 0 ? (double)pages * (double)page : 0;
  if (have > 0 && need > have / 2)
    return hc_fail(
        HC_E_NOMEM,
        "--plate-from-frames %d would hold up to %d frames of %dx%d "
        "in memory (%.1f GB); this machine has %.1f GB: use fewer frames",
        n, hold, first->width, first->height, need / 1e9, have / 1e9);
  return HC_OK;
}

/* Reads the next frame of the plate's into *img (its path into *path);
 * a frame that cannot be read is named and skipped (it fails again,
 * counted, when the frames are segmented). The first one read checks
 * that hold frames of its size fit in memory. */
static hc_status plate_frame(hc_frames *fr, hc_image *img, char **path,
                             int first, int n, int hold, int *done) {
  char name[1024];
  hc_status s = hc_frames_next(fr, img, name, sizeof name, done);
  if (s == HC_OK && !*done && first)
    s = check_plate_memory(img, n, hold);
  if (s == HC_OK && !*done && !(*path = strdup(hc_frames_current(fr))))
    s = hc_fail(HC_E_NOMEM, "plate frames");
  if (s != HC_OK) {
    if (s != HC_E_NOMEM)
      hc_warn("%s; not used for the plate", hc_last_error());
    hc_image_release(img);
  }
  return s;
}

/* Keeps the frames of the size most of them have (on a tie, the size
 * that got there first), naming the others; returns how many are kept,
 * in order. Sizes are tallied over the few distinct ones (up to 65535
 * frames: no pairwise comparison). */
static int keep_common_size(hc_image *imgs, char **paths, int got) {
  enum { KINDS = 16 };
  int w[KINDS], h[KINDS], count[KINDS], kinds = 0, best = 0;
  for (int i = 0; i < got; i++) {
    int k = 0;
    while (k < kinds && (w[k] != imgs[i].width || h[k] != imgs[i].height))
      k++;
    if (k == kinds && kinds == KINDS)
      continue; /* a 17th size: never the most common that matters */
    if (k == kinds) {
      w[k] = imgs[i].width, h[k] = imgs[i].height, count[k] = 0;
      kinds++;
    }
    if (++count[k] > count[best])
      best = k;
  }
  int kept = 0;
  for (int i = 0; i < got; i++) {
    if (imgs[i].width == w[best] && imgs[i].height == h[best]) {
      imgs[kept] = imgs[i];
      paths[kept++] = paths[i];
      continue;
    }
    hc_warn("%s: frame is %dx%d, most plate frames are %dx%d; not used for "
            "the plate",
            paths[i], imgs[i].width, imgs[i].height, w[best], h[best]);
    hc_image_release(&imgs[i]);
    free(paths[i]);
  }
  return kept;
}

/* Median plate (and spread) of the first n frames of the inputs that can
 * be read, of the size most of them have. */
static hc_status median_plate(char **inputs, int ninputs, int n,
                              const seg_args *a, hc_image *plate,
                              hc_image *spread) {
  hc_frames *fr;
  HC_TRY(hc_frames_open(&fr, inputs, ninputs));
  hc_image *imgs = calloc((size_t)n, sizeof *imgs);
  char **paths = calloc((size_t)n, sizeof *paths);
  int got = 0, done = 0, bad = 0;
  /* no more frames than the inputs hold (known unless there is a video) */
  int hold = hc_frames_count(fr) >= 0 && hc_frames_count(fr) < n
                 ? hc_frames_count(fr)
                 : n;
  hc_status s = imgs && paths ? HC_OK : hc_fail(HC_E_NOMEM, "plate frames");
  while (s == HC_OK && got < n && !done) {
    hc_status f =
        plate_frame(fr, &imgs[got], &paths[got], got == 0, n, hold, &done);
    if (f == HC_E_NOMEM)
      s = f;
    else if (f != HC_OK)
      bad++;
    else if (!done)
      got++;
  }
  int kept = got ? keep_common_size(imgs, paths, got) : 0;
  if (s == HC_OK && kept < n)
    hc_warn("only %d frames for --plate-from-frames %d (%d left out)", kept, n,
            bad + got - kept);
  if (s == HC_OK)
    s = hc_plate_median(imgs, kept, plate);
  if (s == HC_OK && a->spread_k > 0)
    s = hc_plate_spread(imgs, kept, plate, &a->cfg.bgsub, a->spread_k,
                        a->spread_q, spread);
  for (int i = 0; i < kept; i++) {
    hc_image_release(&imgs[i]);
    free(paths[i]);
  }
  free(imgs);
  free(paths);
  hc_frames_close(fr);
  return s;
}

typedef struct {
  seg_args *a;
  hc_cl *cl;
  hc_pipeline *pl;
  hc_image plate, spread;
  hc_nameset names; /* outputs written, by base name */
  long ok, failed;
  double ms_total, ms_first; /* the first frame also compiles kernels */
  int fatal;                 /* the pipeline could not be made: stop */
} seg_run;

/* The pipeline, made for the first frame that can be read; its failure
 * (a seed outside the image, no memory) would repeat on every frame. */
static hc_status ensure_pipeline(seg_run *r, const hc_image *frame) {
  if (r->pl)
    return HC_OK;
  /* A given plate fixes the size; frames that differ fail one by one. */
  const hc_image *size = r->plate.data ? &r->plate : frame;
  HC_TRY(hc_pipeline_new(&r->pl, r->cl, size->width, size->height, &r->a->cfg));
  hc_pipeline_set_profile(r->pl, r->a->times);
  hc_pipeline_set_debug(r->pl, r->a->overlay != NULL);
  hc_status s = HC_OK;
  int sx, sy; /* a seed outside the image fails every frame alike */
  if (r->a->cfg.ground.enabled)
    s = hc_ground_seed_xy(&r->a->cfg.ground, size->width, size->height, &sx,
                          &sy);
  if (s == HC_OK && r->plate.data)
    s = hc_pipeline_set_plate(r->pl, &r->plate);
  if (s == HC_OK && r->spread.data)
    s = hc_pipeline_set_spread(r->pl, &r->spread);
  if (s != HC_OK) {
    hc_pipeline_release(r->pl);
    r->pl = NULL;
  }
  return s;
}

static hc_status write_outputs(seg_run *r, const char *name,
                               const hc_image *frame, const hc_image *mask) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.png", r->a->out, name);
  HC_TRY(hc_imwrite(path, mask));
  if (!r->a->overlay)
    return HC_OK;
  HC_TRY(hc_pipeline_fetch_debug(r->pl));
  hc_planes *p = hc_pipeline_planes(r->pl);
  hc_image ov;
  /* the label, not the mask: removed shadow is 50 there even without
   * --shadow-label, for the overlay's grey */
  HC_TRY(hc_overlay(frame, &p->label,
                    r->a->cfg.ground.enabled ? &p->ground : NULL,
                    hc_pipeline_green_removed(r->pl), &ov));
  snprintf(path, sizeof path, "%s/%s.png", r->a->overlay, name);
  hc_status s = hc_imwrite(path, &ov);
  hc_image_release(&ov);
  return s;
}

/* A second input of the same base name as one already written fails
 * instead of overwriting the first one's mask (a name is taken when its
 * mask is written, so a failed frame leaves it free). */
static hc_status name_free(const seg_run *r, const char *name) {
  if (hc_nameset_has(&r->names, name))
    return hc_fail(HC_E_INVAL,
                   "%s/%s.png was already written for an earlier input of "
                   "the same name; rename one, or segment them in separate "
                   "runs",
                   r->a->out, name);
  return HC_OK;
}

static void json_frame(const char *name, long fg, long sh, double ms) {
  printf("{\"frame\":");
  hc_json_str(stdout, name);
  printf(",\"foreground\":%ld,\"shadow\":%ld,\"ms\":%.3f}\n", fg, sh, ms);
}

static void json_failed(const char *name, const char *path) {
  printf("{\"frame\":");
  hc_json_str(stdout, name);
  printf(",\"path\":");
  hc_json_str(stdout, path);
  printf(",\"error\":");
  hc_json_str(stdout, hc_last_error());
  printf("}\n");
}

/* With --estimate-plate each frame is its own plate: a frame of another
 * size only needs a pipeline of its own size. */
static void drop_other_size(seg_run *r, const char *name,
                            const hc_image *frame) {
  if (!r->pl || !r->a->estimate)
    return;
  const hc_planes *pp = hc_pipeline_planes(r->pl);
  if (frame->width == pp->width && frame->height == pp->height)
    return;
  hc_info("%s: %dx%d frames from here (a pipeline for the new size)", name,
          frame->width, frame->height);
  hc_pipeline_release(r->pl);
  r->pl = NULL;
}

static hc_status segment_one(seg_run *r, const char *name,
                             const hc_image *frame) {
  drop_other_size(r, name, frame);
  hc_status made = ensure_pipeline(r, frame);
  if (made != HC_OK) {
    r->fatal = made == HC_E_INVAL ? 2 : 1;
    return made;
  }
  HC_TRY(name_free(r, name));
  const hc_planes *pp = hc_pipeline_planes(r->pl);
  if (frame->width != pp->width || frame->height != pp->height)
    return hc_fail(HC_E_SIZE, "frame is %dx%d, the %s is %dx%d", frame->width,
                   frame->height, r->plate.data ? "plate" : "first frame",
                   pp->width, pp->height);
  uint64_t t0 = hc_now_ns();
  if (r->a->estimate)
    HC_TRY(hc_pipeline_estimate_plate(r->pl, frame));
  hc_image mask;
  HC_TRY(hc_image_new(&mask, frame->width, frame->height, 1));
  hc_status s = hc_pipeline_run(r->pl, frame, &mask);
  double ms = (double)(hc_now_ns() - t0) / 1e6;
  if (s == HC_OK)
    s = write_outputs(r, name, frame, &mask);
  if (s == HC_OK && hc_nameset_add(&r->names, name) < 0)
    s = hc_fail(HC_E_NOMEM, "output names");
  if (s == HC_OK && r->a->json) {
    long fg = 0, sh = 0;
    for (int y = 0; y < mask.height; y++)
      for (int x = 0; x < mask.width; x++) {
        uint8_t v = *hc_image_px(&mask, x, y);
        fg += v == HC_FG;
        sh += v == HC_SHADOW;
      }
    json_frame(name, fg, sh, ms);
  }
  hc_image_release(&mask);
  if (s == HC_OK && r->ok == 0)
    r->ms_first = ms;
  else if (s == HC_OK)
    r->ms_total += ms;
  return s;
}

static void progress(const seg_run *r, long i, int total, const char *name) {
  if (r->a->quiet)
    return;
  static uint64_t last;
  uint64_t now = hc_now_ns();
  if (now - last < 500000000ull && i != total)
    return;
  last = now;
  if (total > 0)
    fprintf(stderr, "hullcast-seg: %ld/%d %s\n", i, total, name);
  else
    fprintf(stderr, "hullcast-seg: %ld frames, at %s\n", i, name);
}

static void print_times(const seg_run *r) {
  const hc_stage_time *t;
  int n = hc_pipeline_times(r->pl, &t);
  fprintf(stderr, "stage times (ms per call, wall, %s):\n",
          hc_pipeline_uses_cl(r->pl) ? "OpenCL" : "C reference");
  for (int i = 0; i < n; i++)
    if (t[i].calls)
      fprintf(stderr, "  %-12s %8.3f\n", t[i].stage, t[i].ms / t[i].calls);
}

static int run_all(seg_run *r, char **inputs, int ninputs) {
  hc_frames *fr;
  if (hc_frames_open(&fr, inputs, ninputs) != HC_OK)
    return die("");
  int total = hc_frames_count(fr);
  /* The next two frames decode on a thread of their own meanwhile. */
  hc_prefetch *pf;
  if (hc_prefetch_start(&pf, fr, 2) != HC_OK) {
    hc_frames_close(fr);
    return die("");
  }
  char name[1024], path[4096];
  hc_image frame;
  long i = 0;
  for (int done = 0;;) {
    hc_status s = hc_prefetch_next(pf, &frame, name, sizeof name, path,
                                   sizeof path, &done);
    if (s == HC_OK && done)
      break;
    i++;
    if (s == HC_OK)
      s = segment_one(r, name, &frame);
    hc_image_release(&frame);
    if (s == HC_OK)
      r->ok++;
    else {
      r->failed++;
      const char *msg = hc_last_error();
      int named = !strncmp(msg, path, strlen(path)); /* reader's own */
      int stop = r->fatal || s == HC_E_NOMEM || s == HC_E_BUILD;
      fprintf(stderr, "hullcast-seg: error: %s%s%s (%s)\n", named ? "" : path,
              named ? "" : ": ", msg, stop ? "stopped" : "frame skipped");
      if (r->a->json)
        json_failed(name, path);
      if (stop)
        break;
    }
    progress(r, i, total, name);
  }
  hc_prefetch_stop(pf); /* before the source it reads */
  hc_frames_close(fr);
  return r->fatal;
}

/* Mean over the frames after the first, which also compiles the device's
 * kernels (PoCL builds them for a work size on first use). */
static double ms_per_frame(const seg_run *r) {
  return r->ok > 1 ? r->ms_total / (double)(r->ok - 1) : r->ms_first;
}

/* The OpenCL runtime unless --cpu. A selector that matches nothing is a
 * bad value (2), also with --cpu-fallback, which stands in only where no
 * platform or device exists; without it that stops the run (1). */
static int open_cl(seg_run *r, const seg_args *a) {
  if (a->cpu)
    return 0;
  hc_cl_options o = {a->platform, a->device};
  hc_status s = hc_cl_new(&r->cl, &o);
  if (s == HC_OK)
    return 0;
  if (s == HC_E_NOMATCH)
    return bad("%s", hc_last_error());
  if (s == HC_E_NODEV && a->cpu_fallback) {
    hc_warn("%s; --cpu-fallback: using the C reference path", hc_last_error());
    return 0;
  }
  if (s == HC_E_NODEV) {
    fprintf(stderr,
            "hullcast-seg: error: %s; --cpu-fallback runs the C reference "
            "path instead\n",
            hc_last_error());
    return 1;
  }
  return die("OpenCL");
}

static void summary(const seg_run *r) {
  const seg_args *a = r->a;
  if (!a->quiet)
    fprintf(stderr,
            "hullcast-seg: %ld frames written, %ld failed, %.2f ms/frame%s "
            "(%s)\n",
            r->ok, r->failed, ms_per_frame(r),
            r->ok > 1 ? " after the first" : "",
            r->cl && r->pl && hc_pipeline_uses_cl(r->pl) ? hc_cl_describe(r->cl)
                                                         : "C reference");
  if (a->json)
    printf("{\"summary\":{\"frames\":%ld,\"failed\":%ld,"
           "\"ms_per_frame\":%.3f,\"first_frame_ms\":%.3f}}\n",
           r->ok, r->failed, ms_per_frame(r), r->ms_first);
}

static int tool_main(int argc, char **argv) {
  hc_log_set_program("hullcast-seg");
  signal(SIGXFSZ, SIG_IGN); /* a write past ulimit -f fails, named */
  hc_heap_retain();         /* per-frame buffers keep their pages */
  seg_run r = {0};
  seg_args a = {0};
  a.spread_k = 2.0f;
  a.spread_q = 0.75f;
  hc_seg_config_defaults(&a.cfg);
  r.a = &a;
  int rc = parse_args(argc, argv, &a);
  if (rc)
    return rc;
  if (hc_seg_config_validate(&a.cfg) != HC_OK)
    return die("bad parameter") + 1; /* 2: a usage error */
  char **inputs = argv + optind;
  int ninputs = argc - optind;
  /* checked before making the folders where they exist, and after */
  if (check_out_dirs(&a, inputs, ninputs))
    return 1;
  rc = open_cl(&r, &a); /* before any folder is made */
  if (!rc && (make_dir(a.out) || (a.overlay && make_dir(a.overlay)) ||
              check_out_dirs(&a, inputs, ninputs)))
    rc = 1;
  if (rc) {
    hc_cl_release(r.cl);
    return rc;
  }
  if (a.plate && hc_imread(a.plate, &r.plate, 4) != HC_OK)
    rc = die("plate");
  if (!rc && a.plate_frames &&
      median_plate(inputs, ninputs, a.plate_frames, &a, &r.plate, &r.spread) !=
          HC_OK)
    rc = die("plate from frames");
  int ran = !rc;
  if (ran)
    rc = run_all(&r, inputs, ninputs); /* 1 or 2 when it had to stop */
  if (ran && r.pl && a.times)
    print_times(&r);
  if (ran && (r.ok || r.failed))
    summary(&r);
  hc_nameset_free(&r.names);
  hc_pipeline_release(r.pl);
  hc_image_release(&r.plate);
  hc_image_release(&r.spread);
  hc_cl_release(r.cl);
  if (rc)
    return rc;
  return r.failed ? 1 : (r.ok ? 0 : 1);
}

/* What the tool printed must have reached stdout (a full disk, a closed
 * pipe): lost output is exit status 1. */
int main(int argc, char **argv) {
  return hc_stdout_status(tool_main(argc, argv));
}

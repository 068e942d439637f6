/* Replay sources: files:DIR (images sorted by name), video:FILE and
 * synth:DIR (a hullcast-synth take: DIR/cam%02d/%06d.png frames, or with
 * opt.masks the gt%06d.png ground-truth masks, and DIR/cam%02d/plate.png).
 * Paced at opt.fps against the monotonic clock (0: as fast as possible),
 * optionally looping. */
#define _GNU_SOURCE
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "../core/log.h"
#include "../shim/opencv_shim.h"
#include "frames.h"
#include "source.h"
#include "trigger.h"

typedef struct {
  hc_source_options opt;
  char **paths; /* what hc_frames_open gets */
  int npaths;
  hc_frames *fr;
  char plate[4200];
  uint64_t due; /* monotonic time the next frame is due (0: first) */
  hc_image rgba;
  long delivered;
} replay;

static uint64_t mono_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}
static uint64_t real_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

#define PACE_SLICE_NS 100000000ull

/* Sleeps to the frame's due time in slices of 100 ms, looking at the stop
 * flag between them: a signal may land on another thread and not end the
 * sleep, and a slow --fps must not keep SIGTERM waiting for a period. */
static void pace(replay *r) {
  if (!(r->opt.fps > 0))
    return;
  uint64_t period = (uint64_t)(1e9 / r->opt.fps), now = mono_ns();
  if (!r->due || r->due + 4 * period < now)
    r->due = now; /* first frame, or far behind: do not burst to catch up */
  while (now < r->due && !(r->opt.stop && *r->opt.stop)) {
    uint64_t until =
        r->due - now > PACE_SLICE_NS ? now + PACE_SLICE_NS : r->due;
    struct timespec at = {(time_t)(until / 1000000000ull),
                          (long)(until % 1000000000ull)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL);
    now = mono_ns();
  }
  r->due += period;
}

/* Mask replays: the first channel of the frame read as RGBA (a grey PNG
 * reads back with R = G = B = its value). */
static hc_status to_mask(const hc_image *rgba, hc_image *img) {
  if (!img->data || img->width != rgba->width || img->height != rgba->height ||
      img->channels != 1) {
    hc_image_release(img);
    HC_TRY(hc_image_new(img, rgba->width, rgba->height, 1));
  }
  for (int y = 0; y < rgba->height; y++) {
    const uint8_t *s = hc_image_row(rgba, y);
    uint8_t *d = hc_image_row(img, y);
    for (int x = 0; x < rgba->width; x++)
      d[x] = s[4 * x];
  }
  return HC_OK;
}

static hc_status replay_next(hc_source *s, hc_image *img, uint64_t *ts_ns,
                             int *eof) {
  replay *r = s->impl;
  char name[1024];
  *eof = 0;
  for (int reopened = 0;;) {
    int done = 0;
    hc_image *dst = r->opt.masks ? &r->rgba : img;
    hc_image_release(dst); /* hc_frames_next allocates */
    HC_TRY(hc_frames_next(r->fr, dst, name, sizeof name, &done));
    if (!done)
      break;
    if (!r->opt.loop || reopened || !r->delivered) {
      *eof = 1;
      return HC_OK;
    }
    hc_frames_close(r->fr);
    r->fr = NULL;
    HC_TRY(hc_frames_open(&r->fr, r->paths, r->npaths));
    reopened = 1;
  }
  if (r->opt.masks)
    HC_TRY(to_mask(&r->rgba, img));
  pace(r);
  r->delivered++;
  *ts_ns = real_ns();
  return HC_OK;
}

static hc_status replay_plate(hc_source *s, hc_image *plate, int *have) {
  replay *r = s->impl;
  *have = 0;
  struct stat st;
  if (!r->plate[0] || stat(r->plate, &st) != 0)
    return HC_OK;
  HC_TRY(hc_imread(r->plate, plate, 4));
  *have = 1;
  return HC_OK;
}

static void replay_close(hc_source *s) {
  replay *r = s->impl;
  if (r) {
    hc_frames_close(r->fr);
    for (int i = 0; i < r->npaths; i++)
      free(r->paths[i]);
    free(r->paths);
    hc_image_release(&r->rgba);
    free(r);
  }
  free(s);
}

static const hc_source_ops replay_ops = {replay_next, replay_plate,
                                         replay_close};

static hc_status add_path(replay *r, const char *p) {
  char **n = realloc(r->paths, (size_t)(r->npaths + 1) * sizeof *n);
  if (!n)
    return hc_fail(HC_E_NOMEM, "replay list");
  r->paths = n;
  if (!(r->paths[r->npaths] = strdup(p)))
    return hc_fail(HC_E_NOMEM, "replay list");
  r->npaths++;
  return HC_OK;
}

/* Frames numbered above `after` in camdir (names as fmt's "%06d.png" or
 * "gt%06d.png"): a gap that would end the replay early. */
static int frames_after(const char *camdir, int masks, int after) {
  DIR *d = opendir(camdir);
  if (!d)
    return 0;
  int n = 0;
  for (struct dirent *e; (e = readdir(d));) {
    const char *name = e->d_name;
    if (masks && strncmp(name, "gt", 2) != 0)
      continue;
    name += masks ? 2 : 0;
    char *end;
    long k = strtol(name, &end, 10);
    n += end == name + 6 && !strcmp(end, ".png") && k > after;
  }
  closedir(d);
  return n;
}

/* The camera's frames (or ground-truth masks) of a synth take, in order. */
static hc_status synth_list(replay *r, const char *dir) {
  char camdir[4096], p[4200];
  snprintf(camdir, sizeof camdir, "%s/cam%02d", dir, r->opt.camera);
  struct stat st;
  if (stat(camdir, &st) != 0 || !S_ISDIR(st.st_mode))
    return hc_fail(HC_E_IO, "synth take %s has no folder cam%02d", dir,
                   r->opt.camera);
  snprintf(r->plate, sizeof r->plate, "%s/plate.png", camdir);
  for (int i = 0;; i++) {
    snprintf(p, sizeof p, r->opt.masks ? "%s/gt%06d.png" : "%s/%06d.png",
             camdir, i);
    if (stat(p, &st) == 0) {
      HC_TRY(add_path(r, p));
      continue;
    }
    int later = frames_after(camdir, r->opt.masks, i);
    if (later) /* the frames must stay in step with the other cameras' */
      hc_warn("%s: %s%06d.png missing: the replay ends there, before %d "
              "later frames",
              camdir, r->opt.masks ? "gt" : "", i, later);
    break;
  }
  if (!r->npaths)
    return hc_fail(HC_E_EMPTY, "%s: no %s", camdir,
                   r->opt.masks ? "gt000000.png" : "000000.png");
  return HC_OK;
}

static hc_status replay_setup(replay *r, const char *kind, const char *arg) {
  struct stat st;
  if (!strcmp(kind, "synth"))
    HC_TRY(synth_list(r, arg));
  else if (!strcmp(kind, "files") || !strcmp(kind, "video")) {
    if (stat(arg, &st) != 0)
      return hc_fail(HC_E_IO, "%s: no such file or directory", arg);
    if (!strcmp(kind, "video") &&
        (S_ISDIR(st.st_mode) || !hc_is_video_path(arg)))
      return hc_fail(HC_E_FORMAT, "video:%s is not a video file", arg);
    HC_TRY(add_path(r, arg));
  } else
    return hc_fail(HC_E_INVAL, "unknown replay kind '%s'", kind);
  return hc_frames_open(&r->fr, r->paths, r->npaths);
}

hc_status hc_source_open_replay(hc_source **out, const char *kind,
                                const char *arg, const hc_source_options *opt) {
  *out = NULL;
  if (!(opt->fps == 0 || hc_frame_rate_ok(opt->fps)) || opt->camera < 0 ||
      opt->camera > 99)
    return hc_fail(HC_E_INVAL, "replay: fps %g or camera %d out of range",
                   opt->fps, opt->camera);
  hc_source *s = calloc(1, sizeof *s);
  replay *r = calloc(1, sizeof *r);
  if (!s || !r) {
    free(s);
    free(r);
    return hc_fail(HC_E_NOMEM, "replay source");
  }
  r->opt = *opt;
  s->impl = r;
  s->ops = &replay_ops;
  snprintf(s->spec, sizeof s->spec, "%s:%s", kind, arg);
  hc_status st = replay_setup(r, kind, arg);
  if (st != HC_OK) {
    replay_close(s);
    return st;
  }
  *out = s;
  return HC_OK;
}

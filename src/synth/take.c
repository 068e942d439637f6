#include "take.h"

#include "../core/fsutil.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/log.h"
#include "../core/png.h"
#include "../geom/rig.h"
#include "noise.h"
#include "truth.h"

hc_status hc_take_alloc_frames(hc_take *t) {
  t->nframes = t->o.frames;
  t->nsamples = t->o.blur;
  size_t n = (size_t)t->nframes * (size_t)(t->nsamples + 1) * (size_t)t->nprims;
  t->prims = calloc(n ? n : 1, sizeof *t->prims);
  t->light = calloc((size_t)t->nframes, sizeof *t->light);
  t->sun_scale = calloc((size_t)t->nframes, sizeof *t->sun_scale);
  if (!t->prims || !t->light || !t->sun_scale)
    return hc_fail(HC_E_NOMEM, "take: no memory for %d frames", t->nframes);
  return HC_OK;
}

void hc_take_free(hc_take *t) {
  if (!t)
    return;
  hc_renderer_free(t->cur);
  hc_noise_tab_free(&t->room.floor_h);
  hc_noise_tab_free(&t->room.floor_s);
  for (int w = 0; w < 4; w++) {
    hc_noise_tab_free(&t->room.wall_n[w]);
    hc_noise_tab_free(&t->room.wall_s[w]);
  }
  free(t->views);
  free(t->prims);
  free(t->light);
  free(t->sun_scale);
  hc_rt_release(&t->rt);
  free(t);
}

static int same_intrinsics(const hc_pinhole *a, const hc_pinhole *b) {
  return a->width == b->width && a->height == b->height && a->fx == b->fx &&
         a->fy == b->fy && a->cx == b->cx && a->cy == b->cy && a->k1 == b->k1 &&
         a->k2 == b->k2 && a->p1 == b->p1 && a->p2 == b->p2;
}

/* A frame's occupancy grid too large for --voxel would otherwise fail
 * only when its truth file is written. */
static hc_status check_grids(const hc_take *t) {
  char why[HC_NOTE_LEN]; /* hc_fail must not read its own buffer */
  for (int f = 0; f < t->nframes && t->o.take == HC_TAKE_STUDIO; f++) {
    int dim[3];
    double origin[3];
    if (hc_occ_dims(hc_take_prims(t, f), t->nprims, t->o.voxel, dim, origin) !=
        HC_OK) {
      snprintf(why, sizeof why, "%s", hc_last_error());
      return hc_fail(HC_E_INVAL, "--voxel %g: frame %d: %s", t->o.voxel, f,
                     why);
    }
  }
  return HC_OK;
}

hc_status hc_take_new(hc_take **out, const hc_synth_opts *o) {
  *out = NULL;
  if (o->frames < 1 || o->cameras < 1 || o->width < 1 || o->height < 1 ||
      o->blur < 1 || o->blur > HC_MAX_BLUR || o->threads < 1)
    return hc_fail(HC_E_INVAL,
                   "take: need frames, cameras, size, blur and threads >= 1");
  hc_take *t = calloc(1, sizeof *t);
  if (!t)
    return hc_fail(HC_E_NOMEM, "take: no memory");
  t->o = *o;
  t->cur_cam = -1;
  hc_status s = hc_rt_init(&t->rt);
  if (s == HC_OK)
    s = o->take == HC_TAKE_STUDIO ? hc_studio_setup(t) : hc_outdoor_setup(t);
  if (s == HC_OK)
    s = check_grids(t);
  if (s != HC_OK) {
    hc_take_free(t);
    return s;
  }
  *out = t;
  return HC_OK;
}

const hc_prim *hc_take_prims(const hc_take *t, int f) {
  return t->prims + ((size_t)f * (t->nsamples + 1) + t->nsamples) * t->nprims;
}

void hc_take_frame(const hc_take *t, int f, hc_frame *fr) {
  memset(fr, 0, sizeof *fr);
  fr->nsamples = t->nsamples;
  if (f < 0) { /* the empty plate */
    fr->nsamples = 1;
    fr->light = t->plate_light;
    return;
  }
  fr->nprims = t->nprims;
  for (int s = 0; s < t->nsamples; s++)
    fr->prims[s] = t->prims + ((size_t)f * (t->nsamples + 1) + s) * t->nprims;
  fr->gt = hc_take_prims(t, f);
  if (t->nsamples == 1)
    fr->prims[0] = fr->gt; /* no blur: the frame is its instant */
  fr->light = t->light[f];
}

/* Camera cam's renderer (its cache) in t->cur, built when another one is. */
static hc_status use_camera(hc_take *t, int cam) {
  if (t->cur_cam == cam)
    return HC_OK;
  hc_renderer_free(t->cur);
  t->cur = NULL;
  t->cur_cam = -1;
  HC_TRY(hc_renderer_new(&t->cur, &t->rt, &t->world, &t->views[cam],
                         &t->plate_light, t->o.threads));
  t->cur_cam = cam;
  return HC_OK;
}

/* Before anything is written: camera 0's cache (needed first anyway; it
 * checks the rays of every camera with the same intrinsics, which all
 * studio cameras share) and the rays of any camera with other ones. */
static hc_status check_cameras(hc_take *t) {
  char why[HC_NOTE_LEN]; /* hc_fail must not read its own buffer */
  for (int c = 0; c < t->ncam; c++) {
    int seen = 0;
    for (int k = 0; k < c && !seen; k++)
      seen = t->views[k].model == HC_CAM_PINHOLE &&
             t->views[c].model == HC_CAM_PINHOLE &&
             same_intrinsics(&t->views[k].pin, &t->views[c].pin);
    hc_status s = c == 0 ? use_camera(t, 0)
                         : (seen ? HC_OK : hc_synth_view_check(&t->views[c]));
    if (s != HC_OK) {
      snprintf(why, sizeof why, "%s", hc_last_error());
      return hc_fail(s, "camera %d: %s", c, why);
    }
  }
  return HC_OK;
}

hc_status hc_take_render(hc_take *t, int cam, int f, hc_image *rgb,
                         hc_image *gt) {
  if (cam < 0 || cam >= t->ncam || f < -1 || f >= t->nframes)
    return hc_fail(HC_E_INVAL, "take: no camera %d / frame %d", cam, f);
  HC_TRY(use_camera(t, cam));
  hc_frame fr;
  hc_take_frame(t, f, &fr);
  uint64_t key =
      hc_hash2(hc_hash2(t->o.seed, 1000 + (uint64_t)cam), (uint64_t)(f + 1));
  return hc_render(t->cur, &fr, &t->sensor, key, rgb, f < 0 ? NULL : gt);
}

/* ---- an earlier take in the output folder --------------------------- */

/* name is prefix, exactly `digits` decimal digits, then suffix. */
static int layout_name(const char *name, const char *prefix, int digits,
                       const char *suffix) {
  size_t n = strlen(prefix);
  if (strncmp(name, prefix, n) != 0)
    return 0;
  for (int i = 0; i < digits; i++)
    if (!isdigit((unsigned char)name[n + i]))
      return 0;
  return strcmp(name + n + digits, suffix) == 0;
}

static int camera_file(const char *name) {
  return !strcmp(name, "plate.png") || layout_name(name, "", 6, ".png") ||
         layout_name(name, "gt", 6, ".png");
}

static int truth_file(const char *name) {
  return layout_name(name, "", 6, ".json") ||
         layout_name(name, "", 6, ".ply") || layout_name(name, "", 6, ".occ");
}

static int exists(const char *path) {
  struct stat st;
  return lstat(path, &st) == 0;
}

/* 1 when out holds rig.yml, truth or a cam%02d entry. */
static int holds_take(const char *out) {
  char p[4200];
  snprintf(p, sizeof p, "%s/rig.yml", out);
  int found = exists(p);
  snprintf(p, sizeof p, "%s/truth", out);
  found |= exists(p);
  for (int c = 0; c < 100 && !found; c++) {
    snprintf(p, sizeof p, "%s/cam%02d", out, c);
    found = exists(p);
  }
  return found;
}

/* Removes dir's entries that `mine` names (never a folder), until a pass
 * finds none: readdir need not list what follows a removal. */
static hc_status remove_files(const char *dir, int (*mine)(const char *)) {
  DIR *d = opendir(dir);
  if (!d)
    return errno == ENOENT || errno == ENOTDIR
               ? HC_OK
               : hc_fail(HC_E_IO, "%s: cannot list: %s", dir, strerror(errno));
  hc_status s = HC_OK;
  for (int removed = 1; removed && s == HC_OK;) {
    removed = 0;
    rewinddir(d);
    for (struct dirent *e; s == HC_OK && (e = readdir(d));) {
      char p[4600];
      struct stat st;
      snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
      if (!mine(e->d_name) || lstat(p, &st) != 0 || S_ISDIR(st.st_mode))
        continue;
      if (unlink(p) == 0)
        removed = 1;
      else if (errno != ENOENT)
        s = hc_fail(HC_E_IO, "%s: cannot remove: %s", p, strerror(errno));
    }
  }
  closedir(d);
  return s;
}

/* out/sub's take files, then the folder unless something else is left
 * (a link is never followed: check_clearable refused it). */
static hc_status clear_folder(const char *out, const char *sub,
                              int (*mine)(const char *)) {
  char dir[4200];
  struct stat st;
  snprintf(dir, sizeof dir, "%s/%s", out, sub);
  if (lstat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
    return HC_OK;
  HC_TRY(remove_files(dir, mine));
  if (rmdir(dir) != 0)
    hc_warn("%s: kept: %s", dir,
            errno == ENOTEMPTY || errno == EEXIST
                ? "it holds files that are not part of a take"
                : strerror(errno));
  return HC_OK;
}

/* What --overwrite may clear: a take this tool wrote (its rig.yml is
 * there; a mask dump of hullcast-fuse has the same cam%02d names), whose
 * truth/ and cam%02d entries are real folders, not links to elsewhere. */
static hc_status check_clearable(const char *out) {
  char p[4200];
  struct stat st;
  snprintf(p, sizeof p, "%s/rig.yml", out);
  if (lstat(p, &st) != 0 || !S_ISREG(st.st_mode))
    return hc_fail(HC_E_INVAL,
                   "%s holds cam%%02d/ or truth/ but no rig.yml: not a take "
                   "this tool wrote, so --overwrite leaves it; choose "
                   "another --out",
                   out);
  for (int c = -1; c < 100; c++) {
    if (c < 0)
      snprintf(p, sizeof p, "%s/truth", out);
    else
      snprintf(p, sizeof p, "%s/cam%02d", out, c);
    if (lstat(p, &st) == 0 && !S_ISDIR(st.st_mode))
      return hc_fail(HC_E_INVAL,
                     "%s is not a folder (a link or a file): --overwrite "
                     "does not follow or remove it; remove it yourself",
                     p);
  }
  return HC_OK;
}

/* --overwrite: the earlier take's files (layout in take.h), nothing else. */
static hc_status clear_take(const char *out) {
  char p[4200];
  struct stat st;
  snprintf(p, sizeof p, "%s/rig.yml", out);
  if (lstat(p, &st) == 0 && !S_ISDIR(st.st_mode) && unlink(p) != 0)
    return hc_fail(HC_E_IO, "%s: cannot remove: %s", p, strerror(errno));
  HC_TRY(clear_folder(out, "truth", truth_file));
  for (int c = 0; c < 100; c++) {
    char sub[16];
    snprintf(sub, sizeof sub, "cam%02d", c);
    HC_TRY(clear_folder(out, sub, camera_file));
  }
  return HC_OK;
}

static hc_status write_rig(const hc_take *t) {
  char path[4200];
  hc_rig_camera *rc = calloc((size_t)t->ncam, sizeof *rc);
  if (!rc)
    return hc_fail(HC_E_NOMEM, "rig: no memory");
  for (int c = 0; c < t->ncam; c++) {
    if (t->views[c].model == HC_CAM_PINHOLE)
      hc_rig_from_pinhole(&rc[c], c, &t->views[c].pin);
    else
      hc_rig_from_equirect(&rc[c], c, &t->views[c].eq);
  }
  snprintf(path, sizeof path, "%s/rig.yml", t->o.out);
  hc_status s = hc_rig_write(path, rc, t->ncam);
  free(rc);
  return s;
}

/* ---- PNG writer: encodes while the next image renders ---------------- */

#define PNG_QUEUE 3 /* images waiting; each holds one frame and its mask */

typedef struct png_job {
  char path[2][4200];
  hc_image im[2]; /* the plate or a frame, then its mask */
  int n;
} png_job;

typedef struct png_writer {
  pthread_t th;
  pthread_mutex_t mu;
  pthread_cond_t cv;
  png_job q[PNG_QUEUE];
  int head, count, done, threaded;
  int level;         /* plates and frames: HC_PNG_HUFFMAN, 0..12 */
  hc_error_note err; /* the first failed write, with its message */
} png_writer;

/* Writes and releases j's images (skipping the writes after an error);
 * the caller holds w->mu only around the error note. Masks are runs: the
 * runs-only coder writes a 1080p one in 0.3 ms against deflate level 1's
 * 6 ms (about 20 KB against 7 KB). */
static void png_run(png_writer *w, png_job *j, int failed) {
  for (int k = 0; k < j->n; k++) {
    int level = k ? HC_PNG_RLE : w->level;
    hc_status s = failed ? HC_OK : hc_png_write(j->path[k], &j->im[k], level);
    if (s != HC_OK) {
      failed = 1;
      if (w->threaded)
        pthread_mutex_lock(&w->mu);
      hc_note_keep(&w->err, s); /* the first failure wins */
      if (w->threaded)
        pthread_mutex_unlock(&w->mu);
    }
    hc_image_release(&j->im[k]);
  }
}

static void *png_main(void *arg) {
  png_writer *w = arg;
  pthread_mutex_lock(&w->mu);
  for (;;) {
    while (w->count == 0 && !w->done)
      pthread_cond_wait(&w->cv, &w->mu);
    if (w->count == 0)
      break;
    png_job *j = &w->q[w->head];
    int failed = w->err.code != HC_OK;
    pthread_mutex_unlock(&w->mu);
    png_run(w, j, failed);
    pthread_mutex_lock(&w->mu);
    w->head = (w->head + 1) % PNG_QUEUE;
    w->count--;
    pthread_cond_broadcast(&w->cv);
  }
  pthread_mutex_unlock(&w->mu);
  return NULL;
}

static void png_start(png_writer *w, int level) {
  memset(w, 0, sizeof *w);
  w->level = level;
  pthread_mutex_init(&w->mu, NULL);
  pthread_cond_init(&w->cv, NULL);
  w->threaded = pthread_create(&w->th, NULL, png_main, w) == 0;
}

/* Queues j (its images now belong to the writer); waits while full. */
static hc_status png_push(png_writer *w, const png_job *j) {
  if (!w->threaded) {
    png_job c = *j;
    png_run(w, &c, w->err.code != HC_OK);
  } else {
    pthread_mutex_lock(&w->mu);
    while (w->count == PNG_QUEUE)
      pthread_cond_wait(&w->cv, &w->mu);
    w->q[(w->head + w->count) % PNG_QUEUE] = *j;
    w->count++;
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
  }
  pthread_mutex_lock(&w->mu);
  hc_error_note e = w->err;
  pthread_mutex_unlock(&w->mu);
  return hc_note_raise(&e);
}

/* Waits for the queue; the writer's first error stays in w->err. */
static void png_finish(png_writer *w) {
  if (w->threaded) {
    pthread_mutex_lock(&w->mu);
    w->done = 1;
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
    pthread_join(w->th, NULL);
  }
  pthread_mutex_destroy(&w->mu);
  pthread_cond_destroy(&w->cv);
}

static hc_status write_camera(hc_take *t, int c, png_writer *pw,
                              hc_progress_fn progress, void *ctx, int *done,
                              int total) {
  char path[4200], note[64];
  snprintf(path, sizeof path, "%s/cam%02d", t->o.out, c);
  if (!t->o.render_only) /* it writes rig.yml and truth/ only */
    HC_TRY(hc_make_dirs(path));
  for (int f = -1; f < t->nframes; f++) {
    png_job j;
    memset(&j, 0, sizeof j);
    HC_TRY(hc_take_render(t, c, f, &j.im[0], &j.im[1]));
    j.n = f < 0 ? 1 : 2;
    if (f < 0)
      snprintf(j.path[0], sizeof j.path[0], "%s/cam%02d/plate.png", t->o.out,
               c);
    else
      snprintf(j.path[0], sizeof j.path[0], "%s/cam%02d/%06d.png", t->o.out, c,
               f);
    snprintf(j.path[1], sizeof j.path[1], "%s/cam%02d/gt%06d.png", t->o.out, c,
             f);
    if (t->o.render_only) {
      for (int k = 0; k < j.n; k++)
        hc_image_release(&j.im[k]);
    } else {
      HC_TRY(png_push(pw, &j));
    }
    snprintf(note, sizeof note, "cam%02d %s", c, f < 0 ? "plate" : "frame");
    if (progress)
      progress(ctx, ++*done, total, note);
  }
  return HC_OK;
}

hc_status hc_take_write(hc_take *t, hc_progress_fn progress, void *ctx) {
  char path[4200];
  int earlier = holds_take(t->o.out);
  if (earlier && !t->o.overwrite)
    return hc_fail(HC_E_INVAL,
                   "%s already holds a take (rig.yml, cam%%02d/ or truth/): "
                   "give --overwrite to replace it, or another --out",
                   t->o.out);
  HC_TRY(check_cameras(t)); /* before anything is removed or written */
  if (earlier)
    HC_TRY(check_clearable(t->o.out));
  if (earlier)
    HC_TRY(clear_take(t->o.out));
  snprintf(path, sizeof path, "%s/truth", t->o.out);
  HC_TRY(hc_make_dirs(path));
  HC_TRY(write_rig(t));
  for (int f = 0; f < t->nframes; f++)
    HC_TRY(t->o.take == HC_TAKE_STUDIO ? hc_studio_truth(t, f, path)
                                       : hc_outdoor_truth(t, f, path));
  int done = 0, total = t->ncam * (t->nframes + 1);
  png_writer pw;
  png_start(&pw, t->o.png_level);
  hc_status s = HC_OK;
  for (int c = 0; c < t->ncam && s == HC_OK; c++)
    s = write_camera(t, c, &pw, progress, ctx, &done, total);
  png_finish(&pw); /* everything queued is written */
  return s != HC_OK ? s : hc_note_raise(&pw.err);
}

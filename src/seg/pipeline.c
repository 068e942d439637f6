#include "pipeline.h"

#include <stdlib.h>
#include <string.h>

#include "../core/log.h"
#include "../core/parallel.h"
#include "../core/timing.h"
#include "bgsub.h"
#include "cleanplate.h"
#include "edge.h"
#include "green.h"
#include "ground.h"
#include "morph.h"
#include "plate_cache.h"
#include "shadow.h"

/* The one list: the studio stages in order. */
/* The edge stage comes before components, so that the blobs it may split
 * or leave small still go through the area rules and keep-largest. */
static const hc_stage *const studio_stages[] = {
    &hc_stage_bgsub, &hc_stage_green, &hc_stage_shadow,
    &hc_stage_morph, &hc_stage_edge,  &hc_stage_components,
};
#define NSTAGES ((int)(sizeof studio_stages / sizeof studio_stages[0]))
/* Profile slots after the stages': the frame upload, the label's last
 * download, the label -> the caller's mask pass, and the plate side's
 * work (once per plate, or per frame with --estimate-plate). */
enum {
  SLOT_UPLOAD = NSTAGES,
  SLOT_DOWNLOAD,
  SLOT_MASK,
  SLOT_CLEANPLATE,
  SLOT_GROUND,
  NSLOTS
};

struct hc_pipeline {
  hc_seg_config cfg;
  hc_planes planes;
  int use_cl;
  int has_plate;
  int plate_colour; /* a given plate with colour: grey frames are refused */
  int profile;
  int debug;
  hc_image green_removed; /* debug: 255 where the green filter removed */
  hc_stage_time times[NSLOTS];
  int fail_next_cl; /* tests: 1 + index of a stage whose next CL run fails */
  /* Frames in flight (hc_pipeline_set_lanes): lanes 1.. are pipelines of
   * their own over lane planes; a lane has a parent and its own runtime. */
  int nlanes;
  hc_pipeline *lane[HC_PIPELINE_MAX_LANES];
  hc_pipeline *parent;
  hc_cl *own_cl;
  int lanes_stale; /* the plate side changed since the lanes borrowed it */
};

int hc_pipeline_stages(const hc_stage *const **stages) {
  *stages = studio_stages;
  return NSTAGES;
}

static void name_slots(hc_pipeline *pl) {
  for (int i = 0; i < NSTAGES; i++)
    pl->times[i].stage = studio_stages[i]->name;
  pl->times[SLOT_UPLOAD].stage = "upload";
  pl->times[SLOT_DOWNLOAD].stage = "download";
  pl->times[SLOT_MASK].stage = "mask";
  pl->times[SLOT_CLEANPLATE].stage = "cleanplate";
  pl->times[SLOT_GROUND].stage = "ground";
  pl->nlanes = 1;
}

hc_status hc_pipeline_new(hc_pipeline **out, hc_cl *cl, int width, int height,
                          const hc_seg_config *cfg) {
  *out = NULL;
  HC_TRY(hc_seg_config_validate(cfg));
  HC_TRY(hc_green_check(&cfg->green));
  HC_TRY(hc_shadow_validate(&cfg->shadow));
  HC_TRY(hc_cleanplate_check(&cfg->cleanplate));
  hc_pipeline *pl = calloc(1, sizeof *pl);
  if (!pl)
    return hc_fail(HC_E_NOMEM, "cannot allocate pipeline");
  pl->cfg = *cfg;
  hc_status s = hc_planes_new(&pl->planes, cl, width, height);
  if (s != HC_OK) {
    free(pl);
    return s;
  }
  pl->use_cl = cl != NULL;
  name_slots(pl);
  *out = pl;
  return HC_OK;
}

static void release_lanes(hc_pipeline *pl, int keep) {
  for (; pl->nlanes > keep; pl->nlanes--) {
    hc_pipeline_release(pl->lane[pl->nlanes - 1]);
    pl->lane[pl->nlanes - 1] = NULL;
  }
}

void hc_pipeline_release(hc_pipeline *pl) {
  if (!pl)
    return;
  release_lanes(pl, 1);
  hc_planes_release(&pl->planes);
  hc_cl_release(pl->own_cl); /* after the planes: they use its queue */
  hc_image_release(&pl->green_removed);
  free(pl);
}

hc_planes *hc_pipeline_planes(hc_pipeline *pl) { return &pl->planes; }
int hc_pipeline_uses_cl(const hc_pipeline *pl) {
  int on = pl->use_cl;
  for (int i = 1; i < pl->nlanes; i++)
    on &= pl->lane[i]->use_cl;
  return on;
}
void hc_pipeline_set_profile(hc_pipeline *pl, int on) { pl->profile = on; }

int hc_pipeline_times(const hc_pipeline *pl, const hc_stage_time **times) {
  *times = pl->times;
  return NSLOTS;
}

/* Debug capture around the green stage: before it, remember the label in
 * green_removed; after it, keep 255 only where a foreground pixel went. */
static hc_status capture_green(hc_image *dst, const hc_image *label,
                               int after) {
  if (!dst->data)
    HC_TRY(hc_image_new(dst, label->width, label->height, 1));
  for (int y = 0; y < label->height; y++) {
    const uint8_t *l = hc_image_row(label, y);
    uint8_t *d = hc_image_row(dst, y);
    for (int x = 0; x < label->width; x++)
      d[x] = after ? (d[x] == HC_FG && l[x] != HC_FG ? 255 : 0) : l[x];
  }
  return HC_OK;
}

void hc_pipeline_set_debug(hc_pipeline *pl, int on) { pl->debug = on; }

hc_status hc_pipeline_fail_next_cl(hc_pipeline *pl, const char *stage) {
  for (int i = 0; i < NSTAGES; i++)
    if (!strcmp(studio_stages[i]->name, stage)) {
      pl->fail_next_cl = i + 1;
      return HC_OK;
    }
  return hc_fail(HC_E_INVAL, "no stage named '%s'", stage);
}

/* The stage's OpenCL path, or the failure a test asked for. */
static hc_status stage_cl(hc_pipeline *pl, int i) {
  if (pl->fail_next_cl == i + 1) {
    pl->fail_next_cl = 0;
    return hc_fail(HC_E_CL, "%s: injected OpenCL failure",
                   studio_stages[i]->name);
  }
  return studio_stages[i]->process_cl(&pl->planes, &pl->cfg);
}

const hc_image *hc_pipeline_green_removed(const hc_pipeline *pl) {
  return pl->debug && pl->green_removed.data ? &pl->green_removed : NULL;
}

/* Lets the caller's frame go; the first error of s and the unbinding. */
static hc_status unbind_keeping(hc_planes *p, hc_status s) {
  hc_status unbound = hc_planes_unbind_frame(p);
  return s == HC_OK ? unbound : s;
}

/* darktable's rule: an OpenCL failure falls back to the C path, for good. */
static void fall_back(hc_pipeline *pl, const char *what) {
  hc_warn("OpenCL %s failed (%s); continuing on the C reference path", what,
          hc_last_error());
  pl->use_cl = 0;
  /* Kernels queued before the failure must not run on under the C path
   * (a shared label is the same memory), nor read the plate later. */
  if (pl->planes.cl)
    hc_cl_finish(pl->planes.cl);
}

/* Wall time of one slot when profiling (queued kernels finished). */
static void add_time(hc_pipeline *pl, int slot, uint64_t t0) {
  if (!pl->profile)
    return;
  if (pl->use_cl)
    hc_cl_finish(pl->planes.cl);
  pl->times[slot].ms += (double)(hc_now_ns() - t0) / 1e6;
  pl->times[slot].calls++;
}

/* Ground region from the current plate, on the device when possible; the
 * host copy is kept too so that a fallback can go on without it. */
static hc_status ground_region(hc_pipeline *pl) {
  hc_planes *p = &pl->planes;
  if (!pl->cfg.ground.enabled) {
    memset(p->ground.data, 255, p->ground.stride * (size_t)p->height);
    return p->cl ? hc_planes_set_ground(p, &p->ground) : HC_OK;
  }
  if (pl->use_cl) {
    hc_status s = hc_ground_cl(p, &pl->cfg.ground);
    if (s == HC_OK)
      s = hc_planes_fetch_ground(p);
    if (s == HC_OK || s == HC_E_INVAL)
      return s;
    fall_back(pl, "ground region");
  }
  return hc_ground_ref(p, &pl->cfg.ground);
}

static hc_status compute_ground(hc_pipeline *pl) {
  uint64_t t0 = hc_now_ns();
  HC_TRY(ground_region(pl));
  add_time(pl, SLOT_GROUND, t0);
  return HC_OK;
}

/* The plate side changes from here on, whatever the outcome: lanes must
 * not keep the plate cache they borrowed (it may be dropped before a
 * failure), and a plate half written (a failed estimate keys into the
 * device plate) is no plate. */
static void plate_changing(hc_pipeline *pl) {
  pl->lanes_stale = 1;
  pl->has_plate = 0;
}

hc_status hc_pipeline_set_plate(hc_pipeline *pl, const hc_image *plate) {
  hc_status s = hc_planes_check_plate(&pl->planes, plate);
  if (s != HC_OK)
    return s; /* refused before anything changed: the old plate stays */
  plate_changing(pl);
  HC_TRY(hc_planes_set_plate(&pl->planes, plate));
  HC_TRY(compute_ground(pl));
  pl->plate_colour = !hc_image_is_grey(plate);
  pl->has_plate = 1;
  return HC_OK;
}

hc_status hc_pipeline_set_spread(hc_pipeline *pl, const hc_image *spread) {
  hc_planes *p = &pl->planes;
  pl->lanes_stale = 1;
  return spread ? hc_planes_set_spread(p, spread) : hc_planes_clear_spread(p);
}

hc_status hc_pipeline_estimate_plate(hc_pipeline *pl, const hc_image *frame) {
  hc_planes *p = &pl->planes;
  uint64_t t0 = hc_now_ns();
  HC_TRY(pl->use_cl ? hc_planes_bind_frame(p, frame)
                    : hc_planes_set_frame_host(p, frame));
  plate_changing(pl);
  hc_status s = HC_E_CL;
  if (pl->use_cl) {
    s = hc_cleanplate_cl(p, &pl->cfg.cleanplate);
    if (s == HC_OK)
      s = hc_planes_fetch_plate(p);
    s = unbind_keeping(p, s); /* the frame is theirs */
    if (s == HC_E_EMPTY || s == HC_E_INVAL)
      return s;
    if (s != HC_OK)
      fall_back(pl, "clean plate");
  }
  if (s != HC_OK) {
    HC_TRY(hc_planes_set_frame_host(p, frame));
    HC_TRY(hc_cleanplate_ref(p, &pl->cfg.cleanplate));
    if (p->cl)
      HC_TRY(hc_planes_set_plate(p, &p->plate));
  }
  add_time(pl, SLOT_CLEANPLATE, t0);
  HC_TRY(compute_ground(pl));
  pl->plate_colour = 0; /* the frame's own colours */
  pl->has_plate = 1;
  return HC_OK;
}

/* Runs every enabled stage; the label lives on the device while device
 * stages run and moves to the host for CPU-only ones. */
static hc_status run_stages(hc_pipeline *pl) {
  hc_planes *p = &pl->planes;
  /* Without bgsub the label starts as a full host mask (see run). */
  int on_host = !pl->use_cl || !pl->cfg.bgsub.enabled;
  for (int i = 0; i < NSTAGES; i++) {
    const hc_stage *st = studio_stages[i];
    if (!st->enabled(&pl->cfg))
      continue;
    int watch = pl->debug && st == &hc_stage_green;
    if (watch) {
      if (!on_host)
        HC_TRY(hc_planes_fetch_label(p));
      HC_TRY(capture_green(&pl->green_removed, &p->label, 0));
    }
    uint64_t t0 = hc_now_ns();
    if (pl->use_cl && st->process_cl) {
      if (on_host)
        HC_TRY(hc_planes_push_label(p));
      on_host = 0;
      HC_TRY(stage_cl(pl, i));
    } else {
      if (!on_host)
        HC_TRY(hc_planes_fetch_label(p));
      on_host = 1;
      HC_TRY(st->process(p, &pl->cfg));
    }
    add_time(pl, i, t0);
    if (watch) {
      if (!on_host)
        HC_TRY(hc_planes_fetch_label(p));
      HC_TRY(capture_green(&pl->green_removed, &p->label, 1));
    }
  }
  if (!on_host) {
    uint64_t t0 = hc_now_ns();
    HC_TRY(hc_planes_fetch_label(p));
    add_time(pl, SLOT_DOWNLOAD, t0);
  }
  return HC_OK;
}

/* One row of the label as the caller's mask, shadow (50) as background.
 * Blocks of a fixed 32 bytes with restrict pointers: compilers turn the
 * block into vector compares at -O2 (a plain loop over the row stays
 * scalar there, and at 1080p it took about 1 ms). */
static void row_without_shadow(const uint8_t *restrict src,
                               uint8_t *restrict dst, int w) {
  int x = 0;
  for (; x + 32 <= w; x += 32)
    for (int k = 0; k < 32; k++)
      dst[x + k] = src[x + k] == HC_SHADOW ? HC_BG : src[x + k];
  for (; x < w; x++)
    dst[x] = src[x] == HC_SHADOW ? HC_BG : src[x];
}

static void label_to_mask(const hc_image *label, hc_image *mask,
                          int keep_shadow) {
  for (int y = 0; y < label->height; y++) {
    const uint8_t *src = hc_image_row(label, y);
    uint8_t *dst = hc_image_row(mask, y);
    if (keep_shadow)
      memcpy(dst, src, (size_t)label->width);
    else
      row_without_shadow(src, dst, label->width);
  }
}

hc_status hc_pipeline_run(hc_pipeline *pl, const hc_image *frame,
                          hc_image *mask) {
  hc_planes *p = &pl->planes;
  if (!pl->has_plate)
    return hc_fail(HC_E_INVAL, "no plate set before the first frame");
  if (mask->width != p->width || mask->height != p->height ||
      mask->channels != 1)
    return hc_fail(HC_E_SIZE, "output mask must be %dx%d, 1 channel", p->width,
                   p->height);
  /* Every pixel of a grey frame differs from a colour plate, so no pixel
   * stands out of the difference distribution: the actor would vanish
   * (and without bgsub the green filters find no screen: all foreground).
   * A black or saturated frame has no colour either: as useless here.
   * (A frame of the wrong shape is refused for that below.) */
  if (pl->plate_colour && frame->width == p->width &&
      frame->height == p->height && frame->channels >= 3 &&
      hc_image_is_grey(frame))
    return hc_fail(HC_E_FORMAT,
                   "the frame is grey (R = G = B everywhere: a grey image, "
                   "or a black or saturated frame) but the plate is in "
                   "colour: give both in colour, or both grey");
  uint64_t t0 = hc_now_ns();
  /* The device reads the caller's frame in place where it can (the frame is
   * only ours during this call: unbound before returning). */
  HC_TRY(pl->use_cl ? hc_planes_bind_frame(p, frame)
                    : hc_planes_set_frame_host(p, frame));
  add_time(pl, SLOT_UPLOAD, t0);
  if (!pl->cfg.bgsub.enabled) /* stages below refine a full mask */
    hc_planes_fill_label(p, HC_FG);
  hc_status s = run_stages(pl);
  if (p->cl)
    s = unbind_keeping(p, s);
  if (s != HC_OK && s != HC_E_INVAL && pl->use_cl) {
    fall_back(pl, "stage");
    HC_TRY(hc_planes_set_frame_host(p, frame));
    if (!pl->cfg.bgsub.enabled)
      hc_planes_fill_label(p, HC_FG);
    s = run_stages(pl);
  }
  if (s != HC_OK)
    return s;
  t0 = hc_now_ns();
  label_to_mask(&p->label, mask, pl->cfg.shadow_label);
  add_time(pl, SLOT_MASK, t0);
  return HC_OK;
}

hc_status hc_pipeline_fetch_debug(hc_pipeline *pl) {
  if (!pl->use_cl)
    return HC_OK;
  HC_TRY(hc_planes_fetch_ground(&pl->planes));
  return hc_planes_fetch_plate(&pl->planes);
}

/* ---- frames in flight --------------------------------------------------- */

/* A lane: the parent's config, lane planes over the parent's plate side,
 * and a sibling runtime (own queue and kernels) when the parent has one. */
static hc_status new_lane(hc_pipeline **out, hc_pipeline *parent) {
  *out = NULL;
  hc_pipeline *pl = calloc(1, sizeof *pl);
  if (!pl)
    return hc_fail(HC_E_NOMEM, "cannot allocate pipeline lane");
  pl->cfg = parent->cfg;
  pl->parent = parent;
  name_slots(pl);
  hc_status s = parent->planes.cl
                    ? hc_cl_new_sibling(&pl->own_cl, parent->planes.cl)
                    : HC_OK;
  if (s == HC_OK)
    s = hc_planes_new_lane(&pl->planes, &parent->planes, pl->own_cl);
  if (s != HC_OK) {
    hc_cl_release(pl->own_cl);
    free(pl);
    return s;
  }
  pl->use_cl = pl->own_cl != NULL;
  *out = pl;
  return HC_OK;
}

hc_status hc_pipeline_set_lanes(hc_pipeline *pl, int lanes) {
  if (pl->parent)
    return hc_fail(HC_E_INVAL, "a pipeline lane has no lanes of its own");
  if (lanes < 1 || lanes > HC_PIPELINE_MAX_LANES)
    return hc_fail(HC_E_INVAL, "frames in flight must be 1..%d, not %d",
                   HC_PIPELINE_MAX_LANES, lanes);
  int before = pl->nlanes;
  release_lanes(pl, lanes);
  while (pl->nlanes < lanes) {
    hc_status s = new_lane(&pl->lane[pl->nlanes], pl);
    if (s != HC_OK) {
      release_lanes(pl, before); /* as it was */
      return s;
    }
    pl->nlanes++;
    pl->lanes_stale = 1;
  }
  return HC_OK;
}

int hc_pipeline_lanes(const hc_pipeline *pl) { return pl->nlanes; }

size_t hc_pipeline_buffer_bytes(const hc_pipeline *pl) {
  size_t n = hc_planes_host_bytes(&pl->planes);
  n += pl->planes.cl ? hc_cl_bytes_allocated(pl->planes.cl) : 0;
  for (int i = 1; i < pl->nlanes; i++)
    n += hc_pipeline_buffer_bytes(pl->lane[i]);
  return n;
}

/* Before lanes run beside the parent, once per change of the plate side
 * (plate, spread, new lanes): the parent's queue has finished what it
 * wrote (queues do not order each other), AGF's plate cache exists (lanes
 * only read it), and every lane sees the current plate. Every call: lanes
 * follow a parent that went on on the C path. */
static void lanes_ready(hc_pipeline *pl) {
  hc_planes *p = &pl->planes;
  if (!pl->lanes_stale) {
    for (int i = 1; i < pl->nlanes; i++)
      pl->lane[i]->use_cl &= pl->use_cl;
    return;
  }
  pl->lanes_stale = 0;
  int device = pl->use_cl;
  if (device && hc_green_prepare(p, &pl->cfg.green) != HC_OK) {
    /* Lanes then run without it; the parent makes a new one of its own,
     * which the lanes (holding NULL) never see half built. */
    hc_warn("frames in flight: plate cache: %s", hc_last_error());
    hc_plate_cache_drop(p);
  }
  if (device && hc_cl_finish(p->cl) != HC_OK) {
    hc_warn("frames in flight: %s; lanes use the C path", hc_last_error());
    device = 0;
  }
  for (int i = 1; i < pl->nlanes; i++) {
    hc_pipeline *l = pl->lane[i];
    hc_planes_borrow(&l->planes);
    l->has_plate = pl->has_plate;
    l->plate_colour = pl->plate_colour;
    l->use_cl = l->use_cl && device; /* device planes may be stale */
  }
}

typedef struct lane_job {
  hc_pipeline *pl;
  const hc_image *frames;
  hc_image *masks;
  hc_status *status;
  int first, step, n;
  int failed; /* index of the lane's first failed frame, or n */
  hc_error_note note;
} lane_job;

static void *lane_run(void *arg) {
  lane_job *j = arg;
  j->failed = j->n;
  for (int i = j->first; i < j->n; i += j->step) {
    hc_status s = hc_pipeline_run(j->pl, &j->frames[i], &j->masks[i]);
    if (j->status)
      j->status[i] = s;
    if (s != HC_OK && j->failed == j->n)
      j->failed = i;
    hc_note_keep(&j->note, s);
  }
  return NULL;
}

hc_status hc_pipeline_run_many(hc_pipeline *pl, const hc_image *frames,
                               hc_image *masks, int n, hc_status *status) {
  if (n < 0)
    return hc_fail(HC_E_INVAL, "run_many: %d frames", n);
  if (n > 0 && (!frames || !masks))
    return hc_fail(HC_E_INVAL, "run_many: %d frames but no %s array", n,
                   frames ? "mask" : "frame");
  if (pl->nlanes > 1)
    lanes_ready(pl);
  lane_job jobs[HC_PIPELINE_MAX_LANES];
  for (int k = 0; k < pl->nlanes; k++)
    jobs[k] = (lane_job){k ? pl->lane[k] : pl, frames, masks, status, k,
                         pl->nlanes,           n,      n,     {0}};
  hc_parallel(lane_run, jobs, sizeof jobs[0], pl->nlanes);
  /* The error of the earliest failed frame, whichever lane it was in. */
  int earliest = -1;
  for (int k = 0; k < pl->nlanes; k++)
    if (jobs[k].failed < n &&
        (earliest < 0 || jobs[k].failed < jobs[earliest].failed))
      earliest = k;
  return earliest < 0 ? HC_OK : hc_note_raise(&jobs[earliest].note);
}

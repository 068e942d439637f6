#include "planes.h"

#include "morph.h"
#include "plate_cache.h"

#include <string.h>

static size_t plane_bytes(const hc_planes *p, int bpp) {
  return hc_planes_bytes(p, bpp);
}

/* The device frame plane that copied frames go to, allocated (and its
 * padding zeroed) on first use; a bound frame is let go first, so that no
 * copy can ever write into the caller's pixels. */
static hc_status own_frame_plane(hc_planes *p) {
  HC_TRY(hc_planes_unbind_frame(p));
  if (p->frame_d)
    return HC_OK;
  HC_TRY(hc_cl_buffer(p->cl, plane_bytes(p, 4), &p->frame_d));
  return hc_cl_fill(p->cl, p->frame_d, 0, plane_bytes(p, 4));
}

/* The label goes to the host for the CPU-only stages every frame: where
 * the device works on host memory the device plane is the host plane. */
static hc_status new_label_plane(hc_planes *p) {
  if ((size_t)p->pitch == p->label.stride &&
      hc_cl_can_wrap_host(p->cl, p->label.data)) {
    hc_status s = hc_cl_wrap_host(p->cl, p->label.data, plane_bytes(p, 1), 1,
                                  &p->label_d);
    p->label_shared = s == HC_OK;
    if (s == HC_OK)
      return HC_OK;
  }
  return hc_cl_buffer(p->cl, plane_bytes(p, 1), &p->label_d);
}

/* The per-frame planes of a pipeline or a lane: the host label, and with
 * a device the label plane (zeroed), a scratch of scratch_bpp bytes per
 * pixel (at least HC_PLANES_SCRATCH_MIN), aux, and the own frame plane
 * where frames cannot be read in place. The host frame plane is only
 * needed by the C path: without a device it is made here, with one on
 * first use (host_frame). */
static hc_status frame_planes(hc_planes *p, int scratch_bpp) {
  hc_cl *cl = p->cl;
  hc_status s = cl ? HC_OK : hc_image_new(&p->frame, p->width, p->height, 4);
  if (s == HC_OK)
    s = hc_image_new(&p->label, p->width, p->height, 1);
  if (s != HC_OK || !cl)
    return s;
  p->scratch_bytes = plane_bytes(p, scratch_bpp);
  if (p->scratch_bytes < HC_PLANES_SCRATCH_MIN)
    p->scratch_bytes = HC_PLANES_SCRATCH_MIN;
  /* morph's rows are at least 256 px: more than bpp for narrow frames */
  size_t morph = hc_morph_scratch_bytes(p->width, p->height);
  if (p->scratch_bytes < morph)
    p->scratch_bytes = morph;
  s = new_label_plane(p);
  if (s == HC_OK)
    s = hc_cl_buffer(cl, p->scratch_bytes, &p->scratch_d);
  if (s == HC_OK)
    s = hc_cl_buffer(cl, HC_PLANES_AUX_BYTES, &p->aux_d);
  if (s == HC_OK)
    s = hc_cl_buffer(cl, hc_planes_flag_bytes(p), &p->flags_d);
  if (s == HC_OK && !hc_cl_host_unified(cl))
    s = own_frame_plane(p);
  /* A shared label is the host plane, zeroed by hc_image_new: no fill is
   * queued on it, since a pending device write would land on whatever
   * the host writes there first (a frame without bgsub starts full). */
  if (s == HC_OK && !p->label_shared)
    s = hc_cl_fill(cl, p->label_d, 0, plane_bytes(p, 1));
  return s;
}

/* The plate-side planes: plate, ground region, spread (lane planes borrow
 * them), zeroed on the device, where padding must hold defined values. */
static hc_status plate_planes(hc_planes *p) {
  hc_cl *cl = p->cl;
  hc_status s = hc_image_new(&p->plate, p->width, p->height, 4);
  if (s == HC_OK)
    s = hc_image_new(&p->ground, p->width, p->height, 1);
  if (s == HC_OK)
    s = hc_image_new(&p->spread, p->width, p->height, 1);
  if (s != HC_OK || !cl)
    return s;
  s = hc_cl_buffer(cl, plane_bytes(p, 4), &p->plate_d);
  if (s == HC_OK)
    s = hc_cl_buffer(cl, plane_bytes(p, 1), &p->ground_d);
  if (s == HC_OK)
    s = hc_cl_buffer(cl, plane_bytes(p, 1), &p->spread_d);
  if (s == HC_OK)
    s = hc_cl_fill(cl, p->plate_d, 0, plane_bytes(p, 4));
  if (s == HC_OK)
    s = hc_cl_fill(cl, p->ground_d, 0, plane_bytes(p, 1));
  if (s == HC_OK)
    s = hc_cl_fill(cl, p->spread_d, 0, plane_bytes(p, 1));
  return s;
}

hc_status hc_planes_new(hc_planes *p, hc_cl *cl, int width, int height) {
  memset(p, 0, sizeof *p);
  p->width = width;
  p->height = height;
  p->pitch = (int)hc_cl_round_up((size_t)(width > 0 ? width : 1), HC_PPW);
  p->cl = cl;
  /* Scratch: 4 bytes per pixel, the most any stage needs (the clean-plate
   * pyramid 2.7, bgsub's bins 0.5; green and shadow work without). */
  hc_status s = plate_planes(p);
  if (s == HC_OK)
    s = frame_planes(p, 4);
  if (s != HC_OK)
    hc_planes_release(p);
  return s;
}

/* Scratch bytes per pixel that the per-frame stages need: the edge
 * stage's label copy and list (1.5), bgsub's bins (0.5), morph's three bit
 * planes (0.4); the clean plate's pyramid and the ground region, which
 * need more, run on the lender only. */
#define LANE_SCRATCH_BPP 2

hc_status hc_planes_new_lane(hc_planes *p, const hc_planes *lender, hc_cl *cl) {
  memset(p, 0, sizeof *p);
  if (!cl != !lender->cl || (cl && cl == lender->cl))
    return hc_fail(HC_E_INVAL, "lane planes need a runtime of their own "
                               "(hc_cl_new_sibling) exactly when their "
                               "lender has one");
  p->width = lender->width;
  p->height = lender->height;
  p->pitch = lender->pitch;
  p->cl = cl;
  p->lender = lender;
  hc_planes_borrow(p);
  hc_status s = frame_planes(p, LANE_SCRATCH_BPP);
  if (s != HC_OK)
    hc_planes_release(p);
  return s;
}

void hc_planes_borrow(hc_planes *p) {
  const hc_planes *l = p->lender;
  if (!l)
    return;
  p->plate = l->plate;
  p->ground = l->ground;
  p->spread = l->spread;
  p->plate_d = l->plate_d;
  p->ground_d = l->ground_d;
  p->spread_d = l->spread_d;
  p->spread_any = l->spread_any;
  p->plate_cache = l->plate_cache;
}

/* Forgets what lane planes borrowed, so that releasing them frees only
 * their own planes. */
static void unborrow(hc_planes *p) {
  if (!p->lender)
    return;
  memset(&p->plate, 0, sizeof p->plate);
  memset(&p->ground, 0, sizeof p->ground);
  memset(&p->spread, 0, sizeof p->spread);
  p->plate_d = p->ground_d = p->spread_d = NULL;
  p->spread_any = 0;
  p->plate_cache = NULL;
}

void hc_planes_release(hc_planes *p) {
  /* Uploads are asynchronous and a shared label is host memory: the host
   * planes must outlive the device's work and buffers. */
  unborrow(p);
  hc_plate_cache_drop(p);
  if (p->cl) {
    hc_cl_finish(p->cl);
    hc_planes_unbind_frame(p);
    hc_cl_buffer_release(p->cl, &p->frame_d, plane_bytes(p, 4));
    hc_cl_buffer_release(p->cl, &p->plate_d, plane_bytes(p, 4));
    /* A shared label is host memory, not counted as device bytes. */
    hc_cl_buffer_release(p->cl, &p->label_d,
                         p->label_shared ? 0 : plane_bytes(p, 1));
    hc_cl_buffer_release(p->cl, &p->ground_d, plane_bytes(p, 1));
    hc_cl_buffer_release(p->cl, &p->spread_d, plane_bytes(p, 1));
    hc_cl_buffer_release(p->cl, &p->scratch_d, p->scratch_bytes);
    hc_cl_buffer_release(p->cl, &p->aux_d, HC_PLANES_AUX_BYTES);
    hc_cl_buffer_release(p->cl, &p->flags_d, hc_planes_flag_bytes(p));
  }
  hc_image_release(&p->frame);
  hc_image_release(&p->plate);
  hc_image_release(&p->label);
  hc_image_release(&p->ground);
  hc_image_release(&p->spread);
  memset(p, 0, sizeof *p);
}

/* Host image -> device plane through a rectangular write (row padding). */
static hc_status upload(hc_planes *p, cl_mem dst, const hc_image *im) {
  size_t bpp = (size_t)im->channels;
  size_t origin[3] = {0, 0, 0};
  size_t region[3] = {(size_t)im->width * bpp, (size_t)im->height, 1};
  cl_int err = clEnqueueWriteBufferRect(
      hc_cl_queue(p->cl), dst, CL_FALSE, origin, origin, region,
      (size_t)p->pitch * bpp, 0, im->stride, 0, im->data, 0, NULL, NULL);
  return hc_cl_check(err, "upload plane");
}

static hc_status download(hc_planes *p, cl_mem src, hc_image *im) {
  size_t bpp = (size_t)im->channels;
  size_t origin[3] = {0, 0, 0};
  size_t region[3] = {(size_t)im->width * bpp, (size_t)im->height, 1};
  cl_int err = clEnqueueReadBufferRect(
      hc_cl_queue(p->cl), src, CL_TRUE, origin, origin, region,
      (size_t)p->pitch * bpp, 0, im->stride, 0, im->data, 0, NULL, NULL);
  return hc_cl_check(err, "download plane");
}

static hc_status check_shape(const hc_planes *p, const hc_image *img,
                             const char *what) {
  if (img->width != p->width || img->height != p->height)
    return hc_fail(HC_E_SIZE, "%s is %dx%d, the plate and pipeline are %dx%d",
                   what, img->width, img->height, p->width, p->height);
  return HC_OK;
}

/* RGB or RGBA into an RGBA host plane. */
static hc_status to_rgba(hc_image *dst, const hc_image *src) {
  if (src->channels != 3 && src->channels != 4)
    return hc_fail(HC_E_FORMAT, "colour image expected, got %d channel(s)",
                   src->channels);
  for (int y = 0; y < src->height; y++) {
    const uint8_t *s = hc_image_row(src, y);
    uint8_t *d = hc_image_row(dst, y);
    for (int x = 0; x < src->width; x++, s += src->channels, d += 4) {
      d[0] = s[0];
      d[1] = s[1];
      d[2] = s[2];
      d[3] = 255;
    }
  }
  return HC_OK;
}

size_t hc_planes_host_bytes(const hc_planes *p) {
  const hc_image *im[5] = {&p->frame, &p->label, &p->plate, &p->ground,
                           &p->spread};
  size_t n = 0;
  for (int i = 0; i < (p->lender ? 2 : 5); i++) /* the lender counts its own */
    n += im[i]->data ? im[i]->stride * (size_t)im[i]->height : 0;
  return n;
}

hc_status hc_planes_need_host_frame(const hc_planes *p, const char *stage) {
  return p->frame.data
             ? HC_OK
             : hc_fail(HC_E_INVAL, "%s: no host frame for the C path", stage);
}

/* The host frame plane, allocated on first use (hc_planes_new). */
static hc_status host_frame(hc_planes *p) {
  return p->frame.data ? HC_OK
                       : hc_image_new(&p->frame, p->width, p->height, 4);
}

static hc_status set_colour(hc_planes *p, hc_image *host, cl_mem dev,
                            const hc_image *img, const char *what) {
  HC_TRY(check_shape(p, img, what));
  HC_TRY(to_rgba(host, img));
  return p->cl ? upload(p, dev, host) : HC_OK;
}

hc_status hc_planes_set_frame(hc_planes *p, const hc_image *img) {
  if (p->cl)
    HC_TRY(own_frame_plane(p));
  HC_TRY(host_frame(p));
  return set_colour(p, &p->frame, p->frame_d, img, "frame");
}

hc_status hc_planes_upload_frame(hc_planes *p, const hc_image *img) {
  if (!p->cl || img->channels != 4)
    return hc_planes_set_frame(p, img);
  HC_TRY(check_shape(p, img, "frame"));
  HC_TRY(own_frame_plane(p));
  HC_TRY(upload(p, p->frame_d, img));
  return hc_cl_finish(p->cl); /* the caller may free img on return */
}

hc_status hc_planes_bind_frame(hc_planes *p, const hc_image *img) {
  HC_TRY(hc_planes_unbind_frame(p));
  size_t bytes = hc_planes_bytes(p, 4);
  /* The view replaces the whole padded plane, so the frame's rows must be
   * the pitch (no padding to keep zero) and its memory at least the plane. */
  if (!p->cl || img->channels != 4 || img->width != p->width ||
      img->height != p->height || img->stride != (size_t)p->pitch * 4 ||
      !hc_cl_can_wrap_host(p->cl, img->data))
    return hc_planes_upload_frame(p, img);
  cl_mem view;
  HC_TRY(hc_cl_wrap_host(p->cl, img->data, bytes, 0, &view));
  p->frame_own = p->frame_d;
  p->frame_d = p->frame_view = view;
  return HC_OK;
}

hc_status hc_planes_unbind_frame(hc_planes *p) {
  if (!p->frame_view)
    return HC_OK;
  /* Kernels may still read the caller's pixels until the queue drains. */
  hc_status s = hc_cl_finish(p->cl);
  hc_cl_buffer_release(p->cl, &p->frame_view, 0); /* the caller's memory */
  p->frame_d = p->frame_own;
  p->frame_own = NULL;
  return s;
}

hc_status hc_planes_set_frame_host(hc_planes *p, const hc_image *img) {
  HC_TRY(check_shape(p, img, "frame"));
  HC_TRY(host_frame(p));
  return to_rgba(&p->frame, img);
}

hc_status hc_planes_check_owner(const hc_planes *p, const char *what) {
  return p->lender ? hc_fail(HC_E_INVAL,
                             "%s: lane planes share their lender's; set it "
                             "there",
                             what)
                   : HC_OK;
}

hc_status hc_planes_check_plate(const hc_planes *p, const hc_image *img) {
  HC_TRY(hc_planes_check_owner(p, "plate"));
  return check_shape(p, img, "plate");
}

hc_status hc_planes_set_plate(hc_planes *p, const hc_image *img) {
  HC_TRY(hc_planes_check_plate(p, img)); /* a refused plate keeps the cache */
  hc_plate_cache_drop(p);
  return set_colour(p, &p->plate, p->plate_d, img, "plate");
}

static hc_status set_mask(hc_planes *p, hc_image *host, cl_mem dev,
                          const hc_image *mask, const char *what) {
  HC_TRY(check_shape(p, mask, what));
  if (mask->channels != 1)
    return hc_fail(HC_E_FORMAT, "%s must have 1 channel", what);
  for (int y = 0; y < mask->height; y++)
    memcpy(hc_image_row(host, y), hc_image_row(mask, y), (size_t)mask->width);
  return p->cl && dev ? upload(p, dev, host) : HC_OK;
}

hc_status hc_planes_set_ground(hc_planes *p, const hc_image *mask) {
  HC_TRY(hc_planes_check_owner(p, "ground mask"));
  return set_mask(p, &p->ground, p->ground_d, mask, "ground mask");
}

hc_status hc_planes_clear_spread(hc_planes *p) {
  HC_TRY(hc_planes_check_owner(p, "spread plane"));
  if (p->cl) /* an earlier upload may still read the host plane */
    HC_TRY(hc_cl_finish(p->cl));
  memset(p->spread.data, 0, p->spread.stride * (size_t)p->height);
  p->spread_any = 0;
  return p->cl ? hc_cl_fill(p->cl, p->spread_d, 0, hc_planes_bytes(p, 1))
               : HC_OK;
}

static int any_nonzero(const hc_image *im) {
  for (int y = 0; y < im->height; y++) {
    const uint8_t *row = im->data + (size_t)y * im->stride;
    for (int x = 0; x < im->width; x++)
      if (row[x])
        return 1;
  }
  return 0;
}

hc_status hc_planes_set_spread(hc_planes *p, const hc_image *spread) {
  HC_TRY(hc_planes_check_owner(p, "spread plane"));
  hc_status s = set_mask(p, &p->spread, p->spread_d, spread, "spread plane");
  p->spread_any = any_nonzero(&p->spread); /* what the plane now holds */
  return s;
}

/* A shared label needs no copy, only the order: a blocking map waits for
 * the kernels that wrote it (and is where a device that keeps its own copy
 * brings it to the host); a write map and its unmap hand the host's bytes
 * to the device. */
static hc_status sync_shared_label(hc_planes *p, int to_host) {
  size_t bytes = plane_bytes(p, 1);
  cl_int err;
  cl_map_flags flags = to_host ? CL_MAP_READ : CL_MAP_WRITE_INVALIDATE_REGION;
  void *m = clEnqueueMapBuffer(hc_cl_queue(p->cl), p->label_d, CL_TRUE, flags,
                               0, bytes, 0, NULL, NULL, &err);
  HC_TRY(hc_cl_check(err, "map label"));
  /* USE_HOST_PTR maps return the host pointer itself; copy if not. */
  if (m != p->label.data && to_host)
    memcpy(p->label.data, m, bytes);
  else if (m != p->label.data)
    memcpy(m, p->label.data, bytes);
  return hc_cl_check(
      clEnqueueUnmapMemObject(hc_cl_queue(p->cl), p->label_d, m, 0, NULL, NULL),
      "unmap label");
}

hc_status hc_planes_set_label(hc_planes *p, const hc_image *mask) {
  p->flags_valid = 0;
  if (!p->label_shared)
    return set_mask(p, &p->label, p->label_d, mask, "label mask");
  HC_TRY(hc_cl_finish(p->cl)); /* no kernel may still use the plane */
  HC_TRY(set_mask(p, &p->label, NULL, mask, "label mask"));
  return sync_shared_label(p, 0);
}

hc_status hc_planes_fetch_label(hc_planes *p) {
  if (p->cl && p->label_shared)
    return sync_shared_label(p, 1);
  return p->cl ? download(p, p->label_d, &p->label) : HC_OK;
}

hc_status hc_planes_fetch_ground(hc_planes *p) {
  HC_TRY(hc_planes_check_owner(p, "ground mask"));
  return p->cl ? download(p, p->ground_d, &p->ground) : HC_OK;
}

hc_status hc_planes_fetch_plate(hc_planes *p) {
  HC_TRY(hc_planes_check_owner(p, "plate"));
  return p->cl ? download(p, p->plate_d, &p->plate) : HC_OK;
}

void hc_planes_fill_label(hc_planes *p, uint8_t v) {
  memset(p->label.data, v, p->label.stride * (size_t)p->height);
  p->flags_valid = 0;
}

hc_status hc_planes_push_label(hc_planes *p) {
  p->flags_valid = 0;
  if (p->cl && p->label_shared)
    return sync_shared_label(p, 0);
  return p->cl ? upload(p, p->label_d, &p->label) : HC_OK;
}

/* The images a segmentation pipeline works on, on the host (reference path)
 * or on the device (OpenCL path). Device planes pad rows to `pitch` pixels,
 * a multiple of HC_PPW, so every work-item owns HC_PPW whole pixels;
 * kernels must never read padding as image content (clamp x to width - 1). */
#ifndef HC_SEG_PLANES_H
#define HC_SEG_PLANES_H

#include "../cl/runtime.h"
#include "../core/image.h"

typedef struct hc_planes {
  int width, height;
  int pitch; /* device row length in pixels */
  hc_cl *cl; /* NULL: host planes only */
  /* Host planes, used by the reference path. frame/plate are RGBA; with a
   * device, frame is allocated on first use (NULL data until then). */
  hc_image frame, plate;
  hc_image label;  /* 0 background, 50 shadow, 255 foreground */
  hc_image ground; /* 255 ground region, 0 elsewhere */
  /* Per-pixel bgsub threshold in difference bins learned with the plate
   * (0: none), for backgrounds that move (leaves, water). */
  hc_image spread;
  /* 1 once a spread with a nonzero byte was set: bgsub reads the plane
   * only then (a plate without one is the usual case, and its byte per
   * pixel is a tenth of what bgsub_label reads). */
  int spread_any;
  /* Device planes (cl != NULL): same meaning, pitch-padded. */
  cl_mem frame_d, plate_d, label_d, ground_d, spread_d;
  cl_mem scratch_d; /* 4 bytes per padded pixel (at least
                     * HC_PLANES_SCRATCH_MIN), free for any stage */
  size_t scratch_bytes;
  cl_mem aux_d; /* HC_PLANES_AUX_BYTES for small results (histograms) */
  /* Block flags: one byte per block of HC_PPW pixels of a row, at
   * x / HC_PPW * height + y (a block's rows are contiguous, so a kernel
   * that owns rows y0 .. y0 + n of a block loads their flags at once): 1
   * where the block may hold a foreground label, else 0. bgsub_cl writes
   * them with the label and sets flags_valid; green and shadow, which only
   * turn foreground into something else, read them to skip empty blocks.
   * Whatever else writes the label clears flags_valid. */
  cl_mem flags_d;
  int flags_valid;
  /* While a caller's frame is bound (hc_planes_bind_frame), frame_d is
   * frame_view, a device view of its pixels, and frame_own keeps the
   * plane's own buffer. On a host-unified device that buffer is only
   * allocated when a frame has to be copied (NULL until then). */
  cl_mem frame_view, frame_own;
  /* 1: label_d is a view of the host label (host-unified device, rows of
   * exactly the pitch), so fetching and pushing it copies nothing. */
  int label_shared;
  struct hc_plate_cache *plate_cache; /* plate-derived values (plate_cache.h) */
  /* Lane planes (hc_planes_new_lane): the plate, spread and ground planes
   * and the plate cache above are the lender's, read-only; NULL for planes
   * that own them. */
  const struct hc_planes *lender;
} hc_planes;

#define HC_PLANES_AUX_BYTES 65536
#define HC_PLANES_SCRATCH_MIN (256 * 1024)

/* Allocates host planes, and device planes too when cl is given. */
hc_status hc_planes_new(hc_planes *p, hc_cl *cl, int width, int height);
void hc_planes_release(hc_planes *p);
/* Planes for a second frame in flight beside `lender`'s: their own frame,
 * label, scratch (only what per-frame stages need) and aux, on cl (a
 * sibling of the lender's runtime, or NULL when the lender has no device),
 * and the lender's plate, spread, ground region and plate cache, which
 * they never write: setting those on lane planes fails. The lender must
 * outlive them; hc_planes_borrow picks up its current planes. */
hc_status hc_planes_new_lane(hc_planes *p, const hc_planes *lender, hc_cl *cl);
/* HC_E_INVAL naming `what` on lane planes: for everything that writes the
 * plate-side planes or the plate cache. */
hc_status hc_planes_check_owner(const hc_planes *p, const char *what);
/* Copies the lender's plate-side planes into lane planes again (after the
 * lender's plate changed); call while neither works. */
void hc_planes_borrow(hc_planes *p);

/* Copies an RGB or RGBA image into the frame / plate plane(s); sizes must
 * match. Host planes are filled always, device planes when present. */
hc_status hc_planes_set_frame(hc_planes *p, const hc_image *img);
hc_status hc_planes_set_plate(hc_planes *p, const hc_image *img);
/* Whether hc_planes_set_plate would take img (owner, size, channels),
 * changing nothing. */
hc_status hc_planes_check_plate(const hc_planes *p, const hc_image *img);
/* The per-frame fast path: an RGBA frame goes straight from the caller's
 * image to the device, leaving the host frame plane stale or unallocated
 * (one 8 MB copy less per 1080p frame); other input falls back to
 * hc_planes_set_frame. */
hc_status hc_planes_upload_frame(hc_planes *p, const hc_image *img);
/* Per-frame zero-copy path: on a host-unified device, an RGBA frame whose
 * rows are exactly the device pitch and whose pixels meet the device's
 * alignment becomes frame_d itself (a read-only buffer over its memory, no
 * copy, never written); otherwise as hc_planes_upload_frame. Until
 * hc_planes_unbind_frame, img must stay valid and unchanged. */
hc_status hc_planes_bind_frame(hc_planes *p, const hc_image *img);
/* Waits for the device, drops the view and restores the frame plane; a
 * no-op when nothing is bound. */
hc_status hc_planes_unbind_frame(hc_planes *p);
/* HC_OK when the host frame plane exists, else HC_E_INVAL naming `stage`:
 * with a device it is allocated only once a C path needs a frame. */
hc_status hc_planes_need_host_frame(const hc_planes *p, const char *stage);
/* The host frame plane only, for a fallback to the C path. */
hc_status hc_planes_set_frame_host(hc_planes *p, const hc_image *img);
hc_status hc_planes_set_ground(hc_planes *p, const hc_image *mask);
hc_status hc_planes_set_label(hc_planes *p, const hc_image *mask);
hc_status hc_planes_set_spread(hc_planes *p, const hc_image *spread);
/* No spread: both planes zero, and bgsub stops reading it. */
hc_status hc_planes_clear_spread(hc_planes *p);

/* Device -> host copies of the 1-channel planes (a shared label is only
 * synchronised, no bytes move). */
hc_status hc_planes_fetch_label(hc_planes *p);
hc_status hc_planes_fetch_ground(hc_planes *p);
hc_status hc_planes_fetch_plate(hc_planes *p);
/* Host -> device copies, for mixing CPU-only stages into a device pipeline. */
hc_status hc_planes_push_label(hc_planes *p);
/* Every host label pixel set to v (the start of a frame without bgsub);
 * the block flags no longer describe it. A shared label has no device
 * command pending between frames (none is queued at its creation), so
 * the host may write it here. */
void hc_planes_fill_label(hc_planes *p, uint8_t v);

/* Bytes of the host planes allocated now (the host frame plane only once
 * a C path needed it). */
size_t hc_planes_host_bytes(const hc_planes *p);

/* Bytes of the block flags. */
static inline size_t hc_planes_flag_bytes(const hc_planes *p) {
  return (size_t)(p->pitch / HC_PPW) * (size_t)p->height;
}

/* Device bytes of one padded plane with `bpp` bytes per pixel. */
static inline size_t hc_planes_bytes(const hc_planes *p, int bpp) {
  return (size_t)p->pitch * (size_t)p->height * (size_t)bpp;
}

#endif

/* Helpers shared by the live capture sources (V4L2, libcamera, libgpiod):
 * packed camera pixel layouts to RGBA, and camera clocks to CLOCK_REALTIME. */
#ifndef HC_CAPTURE_HWUTIL_H
#define HC_CAPTURE_HWUTIL_H

#include <stddef.h>
#include <stdint.h>

#include "../core/image.h"

/* Byte order in memory (not DRM/V4L2 naming, which disagree). */
typedef enum hc_pixlayout {
  HC_PIX_RGB24,  /* R G B */
  HC_PIX_BGR24,  /* B G R */
  HC_PIX_RGBX32, /* R G B x */
  HC_PIX_BGRX32, /* B G R x */
  HC_PIX_YUYV,   /* Y0 U Y1 V per pixel pair, BT.601 limited range */
  HC_PIX_COUNT
} hc_pixlayout;

const char *hc_pix_name(hc_pixlayout l);

/* Bytes that one row of `width` pixels occupies at least (YUYV rows hold
 * whole pairs). */
size_t hc_pix_row_bytes(hc_pixlayout l, int width);

/* Bytes a frame needs: every row but the last at `stride`, then one row. */
size_t hc_pix_frame_bytes(hc_pixlayout l, int width, int height, size_t stride);

/* Makes *img a width x height image of `channels`, reusing its buffer when
 * it already has that shape. */
hc_status hc_image_ensure(hc_image *img, int width, int height, int channels);

/* Converts a packed frame of len bytes, rows `stride` apart, into the RGBA
 * image dst (already of the frame's size); A is 255. */
hc_status hc_pix_to_rgba(hc_pixlayout l, const uint8_t *src, size_t stride,
                         size_t len, hc_image *dst);

/* One YUYV sample to RGB: BT.601 limited range in 8-bit fixed point,
 * R = 1.164 (Y-16) + 1.596 (V-128), G = 1.164 (Y-16) - 0.391 (U-128)
 * - 0.813 (V-128), B = 1.164 (Y-16) + 2.018 (U-128), scaled by 256. */
void hc_yuv_to_rgb(int y, int u, int v, uint8_t rgb[3]);

uint64_t hc_clock_ns(int clock_id);

/* Longest wait of a live source (V4L2, libcamera) for one frame, 3000 ms
 * unless set: covers a slow auto-exposure start and triggers down to 1 Hz,
 * and a dead camera fails instead of hanging. ms <= 0 restores the
 * default. */
void hc_capture_set_frame_timeout_ms(int ms);
int hc_capture_frame_timeout_ms(void);

/* A CLOCK_MONOTONIC time in ns as CLOCK_REALTIME ns, through the offset
 * between the two clocks now (drivers stamp frames and edges monotonic). */
uint64_t hc_mono_to_realtime_ns(uint64_t mono_ns);

#endif

/* C interface to the small OpenCV shim (image and video I/O, the MOG2 peer
 * used by benchmarks). Colour images come back as RGBA, masks as 1 channel. */
#ifndef HC_SHIM_OPENCV_H
#define HC_SHIM_OPENCV_H

#ifdef __cplusplus
extern "C" {
#endif

#include "../core/image.h"

/* channels: 1 (grey), 3 (RGB) or 4 (RGBA). Errors name the file. Only
 * regular files are read (a FIFO or directory fails at once, HC_E_FORMAT),
 * and a JPEG that ends before its end marker fails as truncated (OpenCV
 * would hand back its missing rows grey). Both hold for hc_imread_mask. */
hc_status hc_imread(const char *path, hc_image *out, int channels);
/* A mask as stored, 1 channel: 8-bit grey, or 8-bit colour whose channels
 * are equal (grey saved as RGB or palette; alpha, if any, opaque).
 * Colour, 16-bit or float images fail with HC_E_FORMAT naming the file,
 * its sample depth and channels, where hc_imread would convert them
 * (red on black to grey 76, i.e. background; 16-bit 255 to 1). */
hc_status hc_imread_mask(const char *path, hc_image *out);
/* Format from the extension: .png (core/png.h: level 1, grey images
 * (masks) with the runs-only coder HC_PNG_RLE), .jpg/.jpeg (quality 90),
 * .bmp, .ppm. */
hc_status hc_imwrite(const char *path, const hc_image *im);
/* JPEG/PNG encode into a malloc'd buffer (for colour packets). */
hc_status hc_imencode(const char *ext, const hc_image *im, int quality,
                      unsigned char **buf, size_t *len);
/* Bilinear resize of an RGB/RGBA image (or nearest for masks). */
hc_status hc_resize(const hc_image *src, hc_image *dst, int width, int height);

/* True for names that look like video files (.mp4 .avi .mkv .mov .webm). */
int hc_is_video_path(const char *path);

typedef struct hc_video hc_video;
/* An OpenCV exception while opening fails as a file that does not open
 * (HC_E_FORMAT, the file named). */
hc_status hc_video_open(hc_video **out, const char *path);
/* Next frame as RGBA into *out (allocated by the call); *eof set at end.
 * An AVI/MP4/MOV video that ends short of the frame count its index
 * announces, or any video that gives no frame at all, fails once
 * (HC_E_FORMAT, counts named), and the call after that ends it. An
 * OpenCV exception fails the call (HC_E_FORMAT, file and frame named):
 * one from the backend's read ends the video after it, one converting a
 * frame fails that frame and the next call reads on. */
hc_status hc_video_read(hc_video *v, hc_image *out, int *eof);
void hc_video_close(hc_video *v);

/* OpenCV's MOG2 background subtractor, the peer a user would pick. */
typedef struct hc_mog2 hc_mog2;
hc_status hc_mog2_new(hc_mog2 **out, int history, double var_threshold,
                      int detect_shadows);
/* Applies to an RGBA frame; writes 0/127/255 into a 1-channel mask. */
hc_status hc_mog2_apply(hc_mog2 *m, const hc_image *rgba, hc_image *mask);
void hc_mog2_release(hc_mog2 *m);
/* Number of threads OpenCV uses (for fair benchmark comparisons). */
void hc_cv_set_threads(int n);

/* ---- rig FileStorage (hull) ---- */
#include "../geom/rig.h"
/* Reads the rig YAML written by hc_rig_write (src/geom/rig.h) with
 * cv::FileStorage into a malloc'd array (*cams, *n; free() it). Unknown
 * models, missing fields and matrices of the wrong shape fail with
 * HC_E_FORMAT naming the file, the camera id and the field. Geometry (K,
 * R) is checked by hc_rig_load (src/geom/rig_read.h). */
hc_status hc_rig_read_raw(const char *path, hc_rig_camera **cams, int *n);
/* One JSON/YAML file's "camera_angle_x" and per frame "file_path" and
 * 4x4 "transform_matrix" (NeRF transforms_*.json): *paths is n strings of
 * 256 bytes, *mats n x 16 doubles, both malloc'd. */
hc_status hc_nerf_read_raw(const char *path, double *angle_x, int *n,
                           char **paths, double **mats);

#ifdef __cplusplus
}
#endif

#endif

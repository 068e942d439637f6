// The OpenCV shim: everything hullcast needs from OpenCV, behind a C API.
#include "opencv_shim.h"
extern "C" {
#include "../core/png.h"
}

#include <cstring>
#include <strings.h>
#include <sys/stat.h>
#include <new>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>
#include <opencv2/videoio.hpp>

namespace {

hc_status from_mat(const cv::Mat &m, hc_image *out, int channels) {
  cv::Mat conv;
  int src_ch = m.channels();
  if (channels == 1)
    conv = src_ch == 1 ? m : (cv::cvtColor(m, conv, src_ch == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY), conv);
  else if (channels == 3)
    cv::cvtColor(m, conv, src_ch == 1 ? cv::COLOR_GRAY2RGB : (src_ch == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB));
  else
    cv::cvtColor(m, conv, src_ch == 1 ? cv::COLOR_GRAY2RGBA : (src_ch == 4 ? cv::COLOR_BGRA2RGBA : cv::COLOR_BGR2RGBA));
  hc_status s = hc_image_new(out, conv.cols, conv.rows, channels);
  if (s != HC_OK)
    return s;
  for (int y = 0; y < conv.rows; y++)
    std::memcpy(hc_image_row(out, y), conv.ptr(y), (size_t)conv.cols * channels);
  return HC_OK;
}

cv::Mat to_mat_bgr(const hc_image *im) {
  cv::Mat view(im->height, im->width, CV_8UC(im->channels), im->data, im->stride);
  cv::Mat out;
  if (im->channels == 1)
    out = view.clone();
  else
    cv::cvtColor(view, out, im->channels == 4 ? cv::COLOR_RGBA2BGR : cv::COLOR_RGB2BGR);
  return out;
}

bool ends_with(const std::string &s, const char *suf) {
  size_t n = std::strlen(suf);
  if (s.size() < n)
    return false;
  for (size_t i = 0; i < n; i++)
    if (std::tolower((unsigned char)s[s.size() - n + i]) != suf[i])
      return false;
  return true;
}

/* What one walk over a JPEG's marker segments finds: whether it ends
 * before its EOI marker (ITU T.81 B.1.1; libjpeg only warns of that,
 * "Premature end of JPEG file", and fills the missing rows with grey, an
 * image that would pass for a frame), and the size its first SOF segment
 * declares (0 x 0 when none). Segments go by their lengths, the
 * entropy-coded data after each SOS to the next marker (FF 00 is a
 * stuffed byte, FF D0-D7 a restart). */
struct jpeg_scan {
  bool cut;
  long w, h;
};

jpeg_scan scan_jpeg(const std::vector<unsigned char> &b) {
  jpeg_scan r{true, 0, 0};
  size_t n = b.size(), i = 2;
  for (;;) {
    while (i < n && b[i] != 0xFF) /* bytes before a marker: skipped */
      i++;
    while (i < n && b[i] == 0xFF) /* fill bytes */
      i++;
    if (i >= n)
      return r;
    unsigned m = b[i++];
    if (m == 0xD9) { /* EOI */
      r.cut = false;
      return r;
    }
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) /* no length */
      continue;
    if (i + 2 > n)
      return r;
    bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof && r.w == 0 && r.h == 0 && i + 7 <= n) { /* length, P, Y, X */
      r.h = (long)b[i + 3] << 8 | b[i + 4];
      r.w = (long)b[i + 5] << 8 | b[i + 6];
    }
    i += (size_t)b[i] << 8 | b[i + 1];
    if (i > n)
      return r;
    if (m != 0xDA)
      continue;
    while (i + 1 < n && !(b[i] == 0xFF && b[i + 1] != 0 && b[i + 1] != 0xFF &&
                          (b[i + 1] < 0xD0 || b[i + 1] > 0xD7)))
      i++;
    if (i + 1 >= n)
      return r;
  }
}

/* The size a PNG's IHDR declares; false when b is no PNG or is cut. */
bool png_size(const std::vector<unsigned char> &b, long *w, long *h) {
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() < 24 || std::memcmp(b.data(), sig, 8) != 0 || std::memcmp(&b[12], "IHDR", 4) != 0)
    return false;
  *w = (long)b[16] << 24 | (long)b[17] << 16 | (long)b[18] << 8 | b[19];
  *h = (long)b[20] << 24 | (long)b[21] << 16 | (long)b[22] << 8 | b[23];
  return true;
}

/* The bytes of path into *b; HC_E_IO naming it when it cannot be read. */
hc_status read_bytes(const char *path, std::vector<unsigned char> *b) {
  FILE *f = std::fopen(path, "rb");
  if (!f)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, std::strerror(errno));
  unsigned char chunk[65536];
  for (size_t k; (k = std::fread(chunk, 1, sizeof chunk, f)) > 0;)
    b->insert(b->end(), chunk, chunk + k);
  bool err = std::ferror(f);
  std::fclose(f);
  return err ? hc_fail(HC_E_IO, "%s: read error", path) : HC_OK;
}

/* The file as stored; HC_E_IO or HC_E_FORMAT naming it when unreadable.
 * Only regular files: a FIFO would block the read until a writer came,
 * and a directory is no image. The file is read once: a JPEG's bytes are
 * checked for their end marker, then the same bytes decoded. */
hc_status read_unchanged(const char *path, cv::Mat *m) {
  struct stat st;
  if (stat(path, &st) == 0 && !S_ISREG(st.st_mode))
    return hc_fail(HC_E_FORMAT, "%s: %s, not an image file", path,
                   S_ISDIR(st.st_mode)    ? "a directory"
                   : S_ISFIFO(st.st_mode) ? "a FIFO"
                                          : "a special file");
  std::vector<unsigned char> b;
  HC_TRY(read_bytes(path, &b));
  /* OpenCV allocates the size a header declares (up to a gigapixel)
   * before it finds the data missing: too large a size is refused first. */
  bool jpeg = b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8;
  jpeg_scan js{false, 0, 0};
  if (jpeg)
    js = scan_jpeg(b);
  else
    png_size(b, &js.w, &js.h);
  if (js.w > HC_IMAGE_MAX_SIDE || js.h > HC_IMAGE_MAX_SIDE)
    return hc_fail(HC_E_FORMAT, "%s: %ld x %ld pixels, more than %d a side", path, js.w, js.h,
                   HC_IMAGE_MAX_SIDE);
  if (!b.empty())
    *m = cv::imdecode(b, cv::IMREAD_UNCHANGED);
  if (m->empty())
    return hc_fail(HC_E_FORMAT, "%s: not a readable image (unknown format or truncated)", path);
  if (js.cut) {
    m->release();
    return hc_fail(HC_E_FORMAT, "%s: the JPEG data ends before its end marker (truncated)",
                   path);
  }
  return HC_OK;
}

/* from_mat's failure (the image size) with the file named. */
hc_status from_mat_named(const cv::Mat &m, hc_image *out, int channels, const char *path) {
  hc_status s = from_mat(m, out, channels);
  if (s != HC_OK) {
    std::string why = hc_last_error();
    return hc_fail(s, "%s: %s", path, why.c_str());
  }
  return HC_OK;
}

const char *depth_name(int depth) {
  switch (depth) {
  case CV_8U:
    return "8-bit";
  case CV_8S:
    return "8-bit signed";
  case CV_16U:
    return "16-bit";
  case CV_16S:
    return "16-bit signed";
  case CV_32S:
    return "32-bit integer";
  case CV_32F:
    return "32-bit float";
  default:
    return "64-bit float";
  }
}

/* Colour channels all equal and alpha (channel 3) opaque. */
bool grey_in_colour(const cv::Mat &m) {
  int ch = m.channels();
  for (int y = 0; y < m.rows; y++) {
    const uint8_t *p = m.ptr<uint8_t>(y);
    for (int x = 0; x < m.cols; x++, p += ch)
      if (p[1] != p[0] || p[2] != p[0] || (ch == 4 && p[3] != 255))
        return false;
  }
  return true;
}

} // namespace

extern "C" hc_status hc_imread(const char *path, hc_image *out, int channels) {
  std::memset(out, 0, sizeof *out);
  if (channels != 1 && channels != 3 && channels != 4)
    return hc_fail(HC_E_INVAL, "%s: bad channel request %d", path, channels);
  try {
    cv::Mat m;
    HC_TRY(read_unchanged(path, &m));
    if (m.depth() != CV_8U) {
      cv::Mat m8;
      m.convertTo(m8, CV_8U, m.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
      m = m8;
    }
    return from_mat_named(m, out, channels, path);
  } catch (const std::exception &e) {
    return hc_fail(HC_E_FORMAT, "%s: %s", path, e.what());
  }
}

extern "C" hc_status hc_imread_mask(const char *path, hc_image *out) {
  std::memset(out, 0, sizeof *out);
  try {
    cv::Mat m;
    HC_TRY(read_unchanged(path, &m));
    int ch = m.channels();
    bool ok = m.depth() == CV_8U && (ch == 1 || ((ch == 3 || ch == 4) && grey_in_colour(m)));
    const char *detail = m.depth() != CV_8U || ch == 1 ? ""
                         : ch == 4                     ? " (differing, or alpha not opaque)"
                                                       : " (differing)";
    if (!ok)
      return hc_fail(HC_E_FORMAT,
                     "%s: not a mask: %s, %d channel%s%s; masks are 8-bit grey or "
                     "8-bit colour with equal channels",
                     path, depth_name(m.depth()), ch, ch == 1 ? "" : "s", detail);
    if (ch > 1) {
      cv::Mat grey;
      cv::extractChannel(m, grey, 0);
      m = grey;
    }
    return from_mat_named(m, out, 1, path);
  } catch (const std::exception &e) {
    return hc_fail(HC_E_FORMAT, "%s: %s", path, e.what());
  }
}

extern "C" hc_status hc_imwrite(const char *path, const hc_image *im) {
  try {
    std::vector<int> params;
    std::string p(path);
    if (ends_with(p, ".jpg") || ends_with(p, ".jpeg"))
      params = {cv::IMWRITE_JPEG_QUALITY, 90};
    else if (ends_with(p, ".png")) /* our writer: about twice libpng's speed; */
      return hc_png_write(path, im, /* grey images here are masks: runs */
                          im->channels == 1 ? HC_PNG_RLE : HC_PNG_LEVEL_FAST);
    else if (!ends_with(p, ".bmp") && !ends_with(p, ".ppm") && !ends_with(p, ".pgm"))
      return hc_fail(HC_E_FORMAT, "%s: unknown image extension (use .png or .jpg)", path);
    if (!cv::imwrite(p, to_mat_bgr(im), params))
      return hc_fail(HC_E_IO, "%s: cannot write", path);
    return HC_OK;
  } catch (const std::exception &e) {
    return hc_fail(HC_E_IO, "%s: %s", path, e.what());
  }
}

extern "C" hc_status hc_imencode(const char *ext, const hc_image *im, int quality,
                                 unsigned char **buf, size_t *len) {
  try {
    std::vector<uchar> out;
    std::vector<int> params;
    if (std::strcmp(ext, ".jpg") == 0)
      params = {cv::IMWRITE_JPEG_QUALITY, quality};
    if (!cv::imencode(ext, to_mat_bgr(im), out, params))
      return hc_fail(HC_E_FORMAT, "cannot encode %s", ext);
    *buf = static_cast<unsigned char *>(std::malloc(out.size() ? out.size() : 1));
    if (!*buf)
      return hc_fail(HC_E_NOMEM, "encode buffer");
    std::memcpy(*buf, out.data(), out.size());
    *len = out.size();
    return HC_OK;
  } catch (const std::exception &e) {
    return hc_fail(HC_E_FORMAT, "encode %s: %s", ext, e.what());
  }
}

extern "C" hc_status hc_resize(const hc_image *src, hc_image *dst, int width, int height) {
  HC_TRY(hc_image_new(dst, width, height, src->channels));
  cv::Mat s(src->height, src->width, CV_8UC(src->channels), src->data, src->stride);
  cv::Mat d(height, width, CV_8UC(src->channels), dst->data, dst->stride);
  cv::resize(s, d, d.size(), 0, 0, src->channels == 1 ? cv::INTER_NEAREST : cv::INTER_LINEAR);
  return HC_OK;
}

extern "C" int hc_is_video_path(const char *path) {
  std::string p(path);
  for (const char *e : {".mp4", ".avi", ".mkv", ".mov", ".webm", ".m4v"})
    if (ends_with(p, e))
      return 1;
  return 0;
}

struct hc_video {
  cv::VideoCapture cap;
  std::string path;
  long announced = 0; /* frame count from the container, <= 0 unknown */
  long read = 0;
  bool ended = false;
};

static bool has_frame_index(const char *path) {
  const char *dot = std::strrchr(path, '.');
  if (!dot)
    return false;
  for (const char *ext : {".avi", ".mp4", ".mov", ".m4v"})
    if (!strcasecmp(dot, ext))
      return true;
  return false;
}

extern "C" hc_status hc_video_open(hc_video **out, const char *path) {
  *out = nullptr;
  hc_video *v = new (std::nothrow) hc_video;
  if (!v)
    return hc_fail(HC_E_NOMEM, "video");
  /* A backend that throws (cv::Exception, std::bad_alloc) must not end
   * the program: the file fails, named, as one that does not open. */
  try {
    v->path = path;
    if (!v->cap.open(path)) {
      delete v;
      return hc_fail(HC_E_FORMAT, "%s: cannot open as video", path);
    }
    /* AVI and MP4/MOV carry the count in their index; others (MKV, WebM)
     * only an estimate from the duration, which may exceed the frames. */
    if (has_frame_index(path))
      v->announced = (long)v->cap.get(cv::CAP_PROP_FRAME_COUNT);
  } catch (const std::exception &e) {
    delete v;
    return hc_fail(HC_E_FORMAT, "%s: cannot open as video: %s", path, e.what());
  } catch (...) {
    delete v;
    return hc_fail(HC_E_FORMAT, "%s: cannot open as video: unknown exception", path);
  }
  *out = v;
  return HC_OK;
}

/* The end of a video that stops short of the frames its header announces,
 * or that gives no frame at all, is reported once (a truncated, damaged or
 * empty file), then it ends. An exception while reading (a backend's) is
 * reported as the file's failure and ends it too, since the backend may not
 * move on; one while converting a frame that was read fails that frame
 * only, and the next one reads. */
extern "C" hc_status hc_video_read(hc_video *v, hc_image *out, int *eof) {
  cv::Mat m;
  *eof = 0;
  std::memset(out, 0, sizeof *out);
  bool got = false;
  if (!v->ended) {
    try {
      got = v->cap.read(m) && !m.empty();
    } catch (const std::exception &e) {
      v->ended = true;
      return hc_fail(HC_E_FORMAT, "%s: frame %ld: %s", v->path.c_str(), v->read + 1, e.what());
    } catch (...) {
      v->ended = true;
      return hc_fail(HC_E_FORMAT, "%s: frame %ld: unknown exception", v->path.c_str(),
                     v->read + 1);
    }
  }
  if (!got) {
    bool first = !v->ended;
    v->ended = true;
    if (first && v->announced > 0 && v->read < v->announced)
      return hc_fail(HC_E_FORMAT,
                     "%s: the video ends after %ld of the %ld frames its "
                     "header announces (truncated or damaged)",
                     v->path.c_str(), v->read, v->announced);
    if (first && v->read == 0) /* nothing at all: not a silent end */
      return hc_fail(HC_E_FORMAT, "%s: no frame could be read (an empty or damaged video)",
                     v->path.c_str());
    *eof = 1;
    return HC_OK;
  }
  v->read++;
  try {
    /* 16-bit frames (an image sequence of 16-bit files) as hc_imread
     * reads them: scaled to 8 bits; other depths are refused, named */
    if (m.depth() == CV_16U) {
      cv::Mat m8;
      m.convertTo(m8, CV_8U, 1.0 / 257.0);
      m = m8;
    } else if (m.depth() != CV_8U) {
      return hc_fail(HC_E_FORMAT, "%s: frame %ld: %s samples (want 8 or 16 bits)",
                     v->path.c_str(), v->read, depth_name(m.depth()));
    }
    return from_mat(m, out, 4);
  } catch (const std::exception &e) {
    hc_image_release(out);
    return hc_fail(HC_E_FORMAT, "%s: frame %ld: %s", v->path.c_str(), v->read, e.what());
  } catch (...) {
    hc_image_release(out);
    return hc_fail(HC_E_FORMAT, "%s: frame %ld: unknown exception", v->path.c_str(), v->read);
  }
}

extern "C" void hc_video_close(hc_video *v) { delete v; }

struct hc_mog2 {
  cv::Ptr<cv::BackgroundSubtractorMOG2> sub;
  cv::Mat bgr;
};

extern "C" hc_status hc_mog2_new(hc_mog2 **out, int history, double var_threshold,
                                 int detect_shadows) {
  hc_mog2 *m = new (std::nothrow) hc_mog2;
  if (!m)
    return hc_fail(HC_E_NOMEM, "mog2");
  m->sub = cv::createBackgroundSubtractorMOG2(history, var_threshold, detect_shadows != 0);
  *out = m;
  return HC_OK;
}

extern "C" hc_status hc_mog2_apply(hc_mog2 *m, const hc_image *rgba, hc_image *mask) {
  cv::Mat view(rgba->height, rgba->width, CV_8UC4, rgba->data, rgba->stride);
  cv::cvtColor(view, m->bgr, cv::COLOR_RGBA2BGR);
  cv::Mat dst(mask->height, mask->width, CV_8UC1, mask->data, mask->stride);
  m->sub->apply(m->bgr, dst);
  return HC_OK;
}

extern "C" void hc_mog2_release(hc_mog2 *m) { delete m; }

extern "C" void hc_cv_set_threads(int n) { cv::setNumThreads(n); }

/* ---- rig FileStorage (hull) ---- */
namespace {

struct rig_error {
  std::string msg;
};

/* A matrix field of a camera node, exactly rows x cols. */
void rig_mat(const cv::FileNode &cam, int id, const char *name, int rows, int cols, double *out) {
  cv::FileNode f = cam[name];
  if (f.empty())
    throw rig_error{"camera " + std::to_string(id) + ": field '" + name + "' missing"};
  /* The size fields first: OpenCV allocates rows x cols before it reads
   * the data, so a corrupt "cols" asked it for gigabytes. */
  cv::FileNode fr = f["rows"], fc = f["cols"];
  bool sized = f.isMap() && fr.isInt() && fc.isInt() &&
               (((int)fr == rows && (int)fc == cols) || ((int)fr == cols && (int)fc == rows));
  cv::Mat m;
  try {
    if (sized)
      f >> m;
  } catch (const cv::Exception &) {
    m.release();
  }
  if (m.empty() || m.rows * m.cols != rows * cols || (m.rows != rows && m.cols != rows))
    throw rig_error{"camera " + std::to_string(id) + ": field '" + name + "' must be a " +
                    std::to_string(rows) + "x" + std::to_string(cols) + " matrix"};
  cv::Mat d;
  m.convertTo(d, CV_64F);
  d = d.reshape(1, 1);
  for (int i = 0; i < rows * cols; i++)
    out[i] = d.at<double>(0, i);
}

int rig_int(const cv::FileNode &cam, int id, const char *name) {
  cv::FileNode f = cam[name];
  if (f.empty() || !f.isInt())
    throw rig_error{"camera " + std::to_string(id) + ": integer field '" + name + "' missing"};
  return (int)f;
}

void rig_camera(const cv::FileNode &cam, int index, hc_rig_camera *rc) {
  std::memset(rc, 0, sizeof *rc);
  cv::FileNode idn = cam["id"];
  if (idn.empty() || !idn.isInt())
    throw rig_error{"camera #" + std::to_string(index) + ": integer field 'id' missing"};
  rc->id = (int)idn;
  cv::FileNode mn = cam["model"];
  std::string model = mn.isString() ? (std::string)mn : std::string();
  if (model == "pinhole")
    rc->model = HC_CAM_PINHOLE;
  else if (model == "equirectangular")
    rc->model = HC_CAM_EQUIRECT;
  else
    throw rig_error{"camera " + std::to_string(rc->id) + ": field 'model' " +
                    (model.empty() ? std::string("missing") : "'" + model + "' unknown") +
                    " (pinhole or equirectangular)"};
  rc->width = rig_int(cam, rc->id, "image_width");
  rc->height = rig_int(cam, rc->id, "image_height");
  rig_mat(cam, rc->id, "K", 3, 3, rc->K);
  rig_mat(cam, rc->id, "distortion", 1, 5, rc->dist);
  rig_mat(cam, rc->id, "R", 3, 3, rc->R);
  rig_mat(cam, rc->id, "t", 3, 1, rc->t);
  if (rc->model == HC_CAM_EQUIRECT) {
    cv::FileNode h = cam["height"];
    if (h.empty() || !h.isReal())
      throw rig_error{"camera " + std::to_string(rc->id) + ": field 'height' missing"};
    rc->height_m = (double)h;
  }
}

} // namespace

extern "C" hc_status hc_rig_read_raw(const char *path, hc_rig_camera **cams, int *n) {
  *cams = nullptr;
  *n = 0;
  FILE *probe = std::fopen(path, "rb");
  if (!probe)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, std::strerror(errno));
  std::fclose(probe);
  hc_rig_camera *out = nullptr;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened())
      return hc_fail(HC_E_FORMAT, "%s: not an OpenCV FileStorage file", path);
    cv::FileNode seq = fs["cameras"];
    if (seq.empty() || !seq.isSeq() || seq.size() == 0)
      return hc_fail(HC_E_FORMAT, "%s: field 'cameras' missing or empty", path);
    int count = (int)seq.size();
    out = static_cast<hc_rig_camera *>(std::calloc((size_t)count, sizeof *out));
    if (!out)
      return hc_fail(HC_E_NOMEM, "%s: %d cameras", path, count);
    for (int i = 0; i < count; i++)
      rig_camera(seq[i], i, &out[i]);
    cv::FileNode cc = fs["camera_count"];
    if (!cc.empty() && (!cc.isInt() || (int)cc != count))
      throw rig_error{"field 'camera_count' disagrees with the " + std::to_string(count) +
                      " cameras listed"};
    *cams = out;
    *n = count;
    return HC_OK;
  } catch (const rig_error &e) {
    std::free(out);
    return hc_fail(HC_E_FORMAT, "%s: %s", path, e.msg.c_str());
  } catch (const std::exception &e) {
    std::free(out);
    return hc_fail(HC_E_FORMAT, "%s: %s", path, e.what());
  }
}

extern "C" hc_status hc_nerf_read_raw(const char *path, double *angle_x, int *n,
                                      char **paths, double **mats) {
  *n = 0;
  *paths = nullptr;
  *mats = nullptr;
  FILE *probe = std::fopen(path, "rb");
  if (!probe)
    return hc_fail(HC_E_IO, "%s: cannot open: %s", path, std::strerror(errno));
  std::fclose(probe);
  /* Out here so that the handler frees them: FileNode reads of a frame
   * may throw after they are allocated. */
  char *p = nullptr;
  double *m = nullptr;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened())
      return hc_fail(HC_E_FORMAT, "%s: not a JSON file", path);
    cv::FileNode a = fs["camera_angle_x"];
    /* A whole number of radians ("camera_angle_x": 1) is a number too. */
    if (a.empty() || !(a.isReal() || a.isInt()))
      return hc_fail(HC_E_FORMAT, "%s: field 'camera_angle_x' missing", path);
    *angle_x = (double)a;
    cv::FileNode fr = fs["frames"];
    if (fr.empty() || !fr.isSeq() || fr.size() == 0)
      return hc_fail(HC_E_FORMAT, "%s: field 'frames' missing or empty", path);
    int count = (int)fr.size();
    p = static_cast<char *>(std::calloc((size_t)count, 256));
    m = static_cast<double *>(std::calloc((size_t)count * 16, sizeof(double)));
    if (!p || !m) {
      std::free(p);
      std::free(m);
      return hc_fail(HC_E_NOMEM, "%s: %d frames", path, count);
    }
    for (int i = 0; i < count; i++) {
      cv::FileNode f = fr[i];
      cv::FileNode fp = f["file_path"], tm = f["transform_matrix"];
      bool ok = fp.isString() && tm.isSeq() && tm.size() == 4;
      for (int r = 0; ok && r < 4; r++) {
        cv::FileNode row = tm[r];
        ok = row.isSeq() && row.size() == 4;
        for (int c = 0; ok && c < 4; c++) {
          ok = row[c].isReal() || row[c].isInt();
          if (ok)
            m[16 * i + 4 * r + c] = (double)row[c];
        }
      }
      if (!ok) {
        std::free(p);
        std::free(m);
        return hc_fail(HC_E_FORMAT, "%s: frame %d: 'file_path' or 4x4 'transform_matrix' missing",
                       path, i);
      }
      std::string s = (std::string)fp;
      std::snprintf(p + 256 * i, 256, "%s", s.c_str());
    }
    *n = count;
    *paths = p;
    *mats = m;
    return HC_OK;
  } catch (const std::exception &e) {
    std::free(p);
    std::free(m);
    return hc_fail(HC_E_FORMAT, "%s: %s", path, e.what());
  }
}

// The libcamera shim: one camera, one packed-RGB stream, completed requests
// handed to a C callback. libcamera allows one CameraManager per process,
// so every open camera shares one, counted.
#include "libcamera_shim.h"

#include <sys/mman.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <vector>

#include <libcamera/libcamera.h>

using namespace libcamera;

namespace {

std::mutex g_manager_mutex;
std::unique_ptr<CameraManager> g_manager;
int g_manager_users;

hc_status manager_acquire(CameraManager **out) {
  std::lock_guard<std::mutex> lock(g_manager_mutex);
  if (!g_manager) {
    auto m = std::make_unique<CameraManager>();
    int r = m->start();
    if (r < 0)
      return hc_fail(HC_E_IO, "libcamera: camera manager: %s", std::strerror(-r));
    g_manager = std::move(m);
  }
  g_manager_users++;
  *out = g_manager.get();
  return HC_OK;
}

void manager_release() {
  std::lock_guard<std::mutex> lock(g_manager_mutex);
  if (--g_manager_users == 0) {
    g_manager->stop();
    g_manager.reset();
  }
}

struct format_choice {
  PixelFormat format;
  hc_lc_layout layout;
  size_t bytes_per_px;
};

// Preference: 24-bit RGB (less to copy), then 32-bit with padding.
const format_choice k_formats[] = {
    {formats::RGB888, HC_LC_BGR24, 3},
    {formats::XRGB8888, HC_LC_BGRX32, 4},
    {formats::BGR888, HC_LC_RGB24, 3},
    {formats::XBGR8888, HC_LC_RGBX32, 4},
};

const format_choice *find_format(const PixelFormat &f) {
  for (const auto &c : k_formats)
    if (c.format == f)
      return &c;
  return nullptr;
}

bool all_digits(const char *s) {
  if (!*s)
    return false;
  for (; *s; s++)
    if (!std::isdigit((unsigned char)*s))
      return false;
  return true;
}

struct mapping {
  void *addr = MAP_FAILED;
  size_t length = 0;
  const uint8_t *data = nullptr; // plane 0 inside the mapping
};

} // namespace

struct hc_lc {
  CameraManager *manager = nullptr;
  std::shared_ptr<Camera> camera;
  std::unique_ptr<CameraConfiguration> config;
  Stream *stream = nullptr;
  std::unique_ptr<FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<Request>> requests;
  std::vector<mapping> maps;
  hc_lc_complete_fn fn = nullptr;
  void *ctx = nullptr;
  bool acquired = false, started = false, connected = false;
  std::string id;

  void on_complete(Request *r);
  hc_status find_camera(const char *spec);
  hc_status configure(const hc_lc_config *cfg, hc_lc_info *info);
  hc_status allocate();
  void teardown();
};

hc_status hc_lc::find_camera(const char *spec) {
  std::vector<std::shared_ptr<Camera>> all = manager->cameras();
  if (all_digits(spec)) {
    unsigned long i = std::strtoul(spec, nullptr, 10);
    if (i < all.size())
      camera = all[i];
  } else {
    camera = manager->get(spec);
  }
  if (!camera) {
    std::string list;
    for (const auto &c : all)
      list += " " + c->id();
    return hc_fail(HC_E_IO, "libcamera:%s: no such camera (%zu found:%s)", spec,
                   all.size(), list.empty() ? " none" : list.c_str());
  }
  id = camera->id();
  if (camera->acquire() < 0)
    return hc_fail(HC_E_IO, "libcamera:%s: camera in use by another process", spec);
  acquired = true;
  return HC_OK;
}

// Tries the packed RGB formats in turn; validate() may adjust the size and
// the buffer count, and either is accepted.
hc_status hc_lc::configure(const hc_lc_config *cfg, hc_lc_info *info) {
  StreamRole role = cfg->still ? StreamRole::StillCapture : StreamRole::Viewfinder;
  config = camera->generateConfiguration({role});
  if (!config || config->empty())
    return hc_fail(HC_E_UNSUPPORTED, "libcamera:%s: no configuration for the role", id.c_str());
  StreamConfiguration &sc = config->at(0);
  const format_choice *chosen = nullptr;
  for (const auto &f : k_formats) {
    sc.pixelFormat = f.format;
    if (cfg->width > 0 && cfg->height > 0)
      sc.size = Size(cfg->width, cfg->height);
    if (cfg->buffers > 0)
      sc.bufferCount = cfg->buffers;
    if (config->validate() != CameraConfiguration::Invalid && (chosen = find_format(sc.pixelFormat)))
      break;
  }
  if (!chosen)
    return hc_fail(HC_E_UNSUPPORTED, "libcamera:%s: no packed RGB format (stream offers %s)",
                   id.c_str(), sc.toString().c_str());
  int r = camera->configure(config.get());
  if (r < 0)
    return hc_fail(HC_E_IO, "libcamera:%s: configure %s: %s", id.c_str(),
                   sc.toString().c_str(), std::strerror(-r));
  stream = sc.stream();
  info->width = (int)sc.size.width;
  info->height = (int)sc.size.height;
  info->stride = sc.stride ? sc.stride : sc.size.width * chosen->bytes_per_px;
  info->layout = chosen->layout;
  std::snprintf(info->camera_id, sizeof info->camera_id, "%s", id.c_str());
  return HC_OK;
}

// Maps every plane that shares plane 0's dmabuf, in one mapping per buffer.
static hc_status map_buffer(const FrameBuffer &b, mapping *m, const std::string &id) {
  const auto &planes = b.planes();
  if (planes.empty())
    return hc_fail(HC_E_IO, "libcamera:%s: buffer without planes", id.c_str());
  int fd = planes[0].fd.get();
  size_t end = 0;
  for (const auto &p : planes)
    if (p.fd.get() == fd)
      end = std::max(end, (size_t)p.offset + p.length);
  m->addr = mmap(nullptr, end, PROT_READ, MAP_SHARED, fd, 0);
  if (m->addr == MAP_FAILED)
    return hc_fail(HC_E_IO, "libcamera:%s: mmap of a frame buffer: %s", id.c_str(),
                   std::strerror(errno));
  m->length = end;
  m->data = static_cast<const uint8_t *>(m->addr) + planes[0].offset;
  return HC_OK;
}

hc_status hc_lc::allocate() {
  allocator = std::make_unique<FrameBufferAllocator>(camera);
  int r = allocator->allocate(stream);
  if (r < 0)
    return hc_fail(HC_E_IO, "libcamera:%s: buffer allocation: %s", id.c_str(), std::strerror(-r));
  const auto &buffers = allocator->buffers(stream);
  maps.resize(buffers.size());
  for (size_t i = 0; i < buffers.size(); i++) {
    HC_TRY(map_buffer(*buffers[i], &maps[i], id));
    std::unique_ptr<Request> req = camera->createRequest(i);
    if (!req)
      return hc_fail(HC_E_IO, "libcamera:%s: cannot create a request", id.c_str());
    if ((r = req->addBuffer(stream, buffers[i].get())) < 0)
      return hc_fail(HC_E_IO, "libcamera:%s: request buffer: %s", id.c_str(), std::strerror(-r));
    requests.push_back(std::move(req));
  }
  return HC_OK;
}

// On libcamera's thread: describe the request and hand it to C.
void hc_lc::on_complete(Request *r) {
  hc_lc_frame f = {};
  f.cookie = r->cookie();
  f.status = HC_LC_FRAME_CANCELLED;
  FrameBuffer *b = r->findBuffer(stream);
  if (r->status() == Request::RequestComplete && b && f.cookie < maps.size()) {
    const FrameMetadata &md = b->metadata();
    f.status = md.status == FrameMetadata::FrameSuccess ? HC_LC_FRAME_OK : HC_LC_FRAME_ERROR;
    f.data = maps[f.cookie].data;
    f.bytes = md.planes().empty() ? 0 : md.planes()[0].bytesused;
    f.ts_ns = md.timestamp;
    f.sequence = md.sequence;
  }
  if (fn)
    fn(ctx, &f);
}

void hc_lc::teardown() {
  if (started)
    camera->stop(); // completes pending requests as cancelled, then returns
  if (connected)
    camera->requestCompleted.disconnect(this);
  started = connected = false;
  for (auto &m : maps)
    if (m.addr != MAP_FAILED)
      munmap(m.addr, m.length);
  maps.clear();
  requests.clear();
  allocator.reset();
  config.reset();
  if (acquired)
    camera->release();
  camera.reset();
  if (manager)
    manager_release();
  manager = nullptr;
}

extern "C" hc_status hc_lc_open(hc_lc **out, const char *id, const hc_lc_config *cfg,
                                hc_lc_info *info) {
  *out = nullptr;
  if (!id || !*id || !cfg || cfg->width < 0 || cfg->height < 0 || cfg->buffers < 0)
    return hc_fail(HC_E_INVAL, "libcamera: bad camera id or configuration");
  hc_lc *c = new (std::nothrow) hc_lc;
  if (!c)
    return hc_fail(HC_E_NOMEM, "libcamera");
  hc_status s;
  try {
    s = manager_acquire(&c->manager);
    if (s == HC_OK)
      s = c->find_camera(id);
    if (s == HC_OK)
      s = c->configure(cfg, info);
    if (s == HC_OK)
      s = c->allocate();
    info->buffers = (int)c->requests.size();
  } catch (const std::bad_alloc &) {
    s = hc_fail(HC_E_NOMEM, "libcamera:%s", id);
  }
  if (s != HC_OK) {
    c->teardown();
    delete c;
    return s;
  }
  *out = c;
  return HC_OK;
}

extern "C" hc_status hc_lc_start(hc_lc *c, hc_lc_complete_fn fn, void *ctx) {
  c->fn = fn;
  c->ctx = ctx;
  c->camera->requestCompleted.connect(c, &hc_lc::on_complete);
  c->connected = true;
  int r = c->camera->start();
  if (r < 0)
    return hc_fail(HC_E_IO, "libcamera:%s: start: %s", c->id.c_str(), std::strerror(-r));
  c->started = true;
  for (auto &req : c->requests)
    if ((r = c->camera->queueRequest(req.get())) < 0)
      return hc_fail(HC_E_IO, "libcamera:%s: queue request: %s", c->id.c_str(),
                     std::strerror(-r));
  return HC_OK;
}

extern "C" hc_status hc_lc_requeue(hc_lc *c, uint64_t cookie) {
  if (cookie >= c->requests.size())
    return hc_fail(HC_E_INVAL, "libcamera:%s: no request %llu", c->id.c_str(),
                   (unsigned long long)cookie);
  if (!c->started)
    return HC_OK; // stopping: the request stays with us
  Request *req = c->requests[cookie].get();
  req->reuse(Request::ReuseBuffers);
  int r = c->camera->queueRequest(req);
  if (r < 0)
    return hc_fail(HC_E_IO, "libcamera:%s: queue request: %s", c->id.c_str(), std::strerror(-r));
  return HC_OK;
}

extern "C" void hc_lc_close(hc_lc *c) {
  if (!c)
    return;
  c->teardown();
  delete c;
}

#define _GNU_SOURCE
#include "fuse_opts.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/log.h"
#include "conf.h"

typedef enum {
  F_BIND,
  F_CAMERAS,
  F_MIN,
  F_TIMEOUT,
  F_DUMP,
  F_RECORD,
  F_REPLAY,
  F_FAST,
  F_REPORT,
  F_DURATION,
  F_KEYS,
  F_ALLOWED,
  F_LOG,
  F_CONTROL,
  F_REQ_JPEG,
  F_RIG,
  F_OUT,
  F_GRID,
  F_VOXEL,
  F_BBOX,
  F_OBJ,
  F_CARVE,
  F_PREVIEW,
  F_COUNT
} opt_id;

static const struct {
  const char *name;
  int has_arg;
} opts[F_COUNT] = {
    [F_BIND] = {"bind", 1},
    [F_CAMERAS] = {"cameras", 1},
    [F_MIN] = {"min-cameras", 1},
    [F_TIMEOUT] = {"sync-timeout", 1},
    [F_DUMP] = {"dump-masks", 1},
    [F_RECORD] = {"record", 1},
    [F_REPLAY] = {"replay", 1},
    [F_FAST] = {"as-fast-as-possible", 0},
    [F_REPORT] = {"report", 1},
    [F_DURATION] = {"duration", 1},
    [F_KEYS] = {"curve-keys", 1},
    [F_ALLOWED] = {"curve-allowed", 1},
    [F_LOG] = {"log-level", 1},
    [F_CONTROL] = {"control", 1},
    [F_REQ_JPEG] = {"request-jpeg-every", 1},
    [F_RIG] = {"rig", 1},
    [F_OUT] = {"out", 1},
    [F_GRID] = {"grid", 1},
    [F_VOXEL] = {"voxel", 1},
    [F_BBOX] = {"bbox", 1},
    [F_OBJ] = {"obj", 0},
    [F_CARVE] = {"carve", 0},
    [F_PREVIEW] = {"preview", 1},
};

void hc_fuse_options_defaults(hc_fuse_options *o) {
  memset(o, 0, sizeof *o);
  hc_hull_opts_default(&o->hull);
}

void hc_fuse_options_release(hc_fuse_options *o) {
  for (int i = 0; i < o->nowned; i++)
    free(o->owned[i]);
  free(o->owned);
  o->owned = NULL;
  o->nowned = 0;
}

const char *const *hc_fuse_option_names(void) {
  static const char *names[F_COUNT + 1];
  for (int i = 0; i < F_COUNT; i++)
    names[i] = opts[i].name;
  return names;
}

static int find(const char *name) {
  for (int i = 0; i < F_COUNT; i++)
    if (!strcmp(opts[i].name, name))
      return i;
  return -1;
}

int hc_fuse_option_has_arg(const char *name) {
  int i = find(name);
  return i < 0 ? -1 : opts[i].has_arg;
}

/* A number in lo..hi, else HC_E_INVAL naming the option. */
static hc_status number(const char *name, const char *s, double lo, double hi,
                        double *out) {
  char *end;
  double v = strtod(s, &end);
  if (end == s || *end || !(v >= lo && v <= hi))
    return hc_fail(HC_E_INVAL, "--%s: '%s' is not a number in %g..%g", name, s,
                   lo, hi);
  *out = v;
  return HC_OK;
}

static hc_status integer(const char *name, const char *s, double lo, double hi,
                         int *out) {
  double v;
  HC_TRY(number(name, s, lo, hi, &v));
  if (v != (double)(int)v)
    return hc_fail(HC_E_INVAL, "--%s: '%s' is not an integer", name, s);
  *out = (int)v;
  return HC_OK;
}

static hc_status bbox(const char *s, hc_hull_opts *o) {
  double b[6];
  char tail;
  if (sscanf(s, "%lf,%lf,%lf,%lf,%lf,%lf%c", &b[0], &b[1], &b[2], &b[3], &b[4],
             &b[5], &tail) != 6)
    return hc_fail(HC_E_INVAL, "--bbox x0,y0,z0,x1,y1,z1, got '%s'", s);
  for (int i = 0; i < 3; i++) {
    if (!isfinite(b[i]) || !isfinite(b[i + 3]))
      return hc_fail(HC_E_INVAL, "--bbox: '%s' is not finite", s);
    if (!(b[i] < b[i + 3]))
      return hc_fail(HC_E_INVAL, "--bbox: lower corner not below upper");
    o->lo[i] = b[i];
    o->hi[i] = b[i + 3];
  }
  o->have_box = 1;
  return HC_OK;
}

static hc_status log_level(const char *v) {
  int l = hc_log_parse_level(v);
  if (l < 0)
    return hc_fail(HC_E_INVAL, "--log-level: unknown level '%s'", v);
  hc_log_set_level((hc_log_level)l);
  return HC_OK;
}

/* Options with a value. */
static hc_status set_value(hc_fuse_options *o, int id, const char *v) {
  hc_fuse_config *c = &o->fuse;
  const char *n = opts[id].name;
  switch ((opt_id)id) {
  case F_BIND:
    c->bind = v;
    return HC_OK;
  case F_CAMERAS:
    return integer(n, v, 1, 256, &c->cameras);
  case F_MIN:
    return integer(n, v, 1, 256, &c->min_cameras);
  case F_TIMEOUT:
    return number(n, v, 0.001, 60000, &c->sync_timeout_ms);
  case F_DUMP:
    c->dump_masks = v;
    return HC_OK;
  case F_RECORD:
    c->record = v;
    return HC_OK;
  case F_REPLAY:
    c->replay = v;
    return HC_OK;
  case F_REPORT:
    c->report = v;
    return HC_OK;
  case F_DURATION:
    return number(n, v, 0.001, 1e7, &c->duration_s);
  case F_KEYS:
    c->server_keys = v;
    return HC_OK;
  case F_ALLOWED:
    c->allowed_keys = v;
    return HC_OK;
  case F_LOG:
    return log_level(v);
  case F_CONTROL:
    o->control = v;
    return HC_OK;
  case F_REQ_JPEG:
    return integer(n, v, 1, 1000000, &c->request_jpeg_every);
  case F_RIG:
    o->rig = v;
    return HC_OK;
  case F_OUT:
    o->out = v;
    return HC_OK;
  case F_GRID:
    return integer(n, v, 8, 2048, &o->hull.cells);
  case F_VOXEL:
    return number(n, v, 1e-9, 1e9, &o->hull.voxel);
  case F_BBOX:
    return bbox(v, &o->hull);
  case F_PREVIEW:
    o->preview = v;
    return HC_OK;
  default:
    return hc_fail(HC_E_INVAL, "--%s takes no value", n);
  }
}

hc_status hc_fuse_option(hc_fuse_options *o, const char *name,
                         const char *value) {
  int id = find(name);
  if (id < 0)
    return hc_fail(HC_E_UNSUPPORTED, "unknown option '%s'", name);
  if (opts[id].has_arg) {
    if (!value || !*value)
      return hc_fail(HC_E_INVAL, "--%s needs a value", name);
    return set_value(o, id, value);
  }
  int b = hc_conf_bool(value);
  if (b < 0)
    return hc_fail(HC_E_INVAL, "--%s: '%s' is not yes or no", name, value);
  if (id == F_FAST)
    o->fuse.as_fast_as_possible = b;
  else if (id == F_OBJ)
    o->obj = b;
  else
    o->carve = b;
  return HC_OK;
}

/* Config values are copied and kept in o until hc_fuse_options_release. */
static hc_status conf_cb(void *user, const char *key, const char *value) {
  hc_fuse_options *o = user;
  if (!value)
    return hc_fuse_option(o, key, NULL);
  char **grown = realloc(o->owned, (size_t)(o->nowned + 1) * sizeof *grown);
  if (!grown)
    return hc_fail(HC_E_NOMEM, "config");
  o->owned = grown;
  if (!(o->owned[o->nowned] = strdup(value)))
    return hc_fail(HC_E_NOMEM, "config");
  return hc_fuse_option(o, key, o->owned[o->nowned++]);
}

hc_status hc_fuse_read_config(hc_fuse_options *o, const char *path) {
  return hc_conf_read(path, conf_cb, o);
}

/* Nodes of the grid hc_grid_setup (src/hull/grid.c) lays over lo..hi at
 * this voxel: one cell more than the box each side plus one padding node
 * per axis; *axis gets the most cells on one axis. */
static double grid_nodes(const double lo[3], const double hi[3], double voxel,
                         double *axis) {
  double total = 1;
  *axis = 0;
  for (int d = 0; d < 3; d++) {
    double c = ceil((hi[d] - lo[d]) / voxel - 1e-9);
    *axis = fmax(*axis, c);
    total *= c + 3;
  }
  return total;
}

static int grid_fits(const hc_hull_opts *o, double voxel) {
  double axis, n = grid_nodes(o->lo, o->hi, voxel, &axis);
  return n <= HC_FUSE_GRID_MAX_NODES && axis <= HC_FUSE_GRID_MAX_AXIS;
}

hc_status hc_fuse_check_grid(const hc_hull_opts *o) {
  if (!o->have_box)
    return HC_OK; /* the box comes from the first frame's silhouettes */
  double longest = 0;
  for (int d = 0; d < 3; d++)
    longest = fmax(longest, o->hi[d] - o->lo[d]);
  double voxel = o->voxel > 0 ? o->voxel : longest / o->cells;
  if (grid_fits(o, voxel))
    return HC_OK;
  double axis, n = grid_nodes(o->lo, o->hi, voxel, &axis);
  int best = 4096; /* hc_grid_setup's most cells on the longest side */
  while (best > 2 && !grid_fits(o, longest / best))
    best--;
  return hc_fail(HC_E_INVAL,
                 "--%s %g over this --bbox is a grid of %.3g nodes, %.0f "
                 "cells on one axis (at most %.3g and %d): --grid %d or "
                 "--voxel %.4g fits",
                 o->voxel > 0 ? "voxel" : "grid",
                 o->voxel > 0 ? o->voxel : (double)o->cells, n, axis,
                 HC_FUSE_GRID_MAX_NODES, HC_FUSE_GRID_MAX_AXIS, best,
                 longest / best * 1.0001);
}

hc_status hc_fuse_options_check(const hc_fuse_options *o) {
  const hc_fuse_config *c = &o->fuse;
  if (!c->cameras)
    return hc_fail(HC_E_INVAL, "--cameras N is required");
  if (c->min_cameras > c->cameras)
    return hc_fail(HC_E_INVAL, "--min-cameras %d is more than --cameras %d",
                   c->min_cameras, c->cameras);
  if (!c->bind == !c->replay)
    return hc_fail(HC_E_INVAL, "give --bind ENDPOINT or --replay FILE");
  if (!o->rig != !o->out)
    return hc_fail(HC_E_INVAL, "--rig and --out go together");
  if (o->preview && !o->rig)
    return hc_fail(HC_E_INVAL, "--preview needs --rig and --out");
  if (o->preview && o->obj) /* found at the end of the session otherwise */
    return hc_fail(HC_E_INVAL, "--preview needs PLY meshes, not --obj");
  HC_TRY(hc_fuse_check_grid(&o->hull));
  if (c->request_jpeg_every && !o->control)
    return hc_fail(HC_E_INVAL, "--request-jpeg-every needs --control");
  if (o->control && c->replay)
    return hc_fail(HC_E_INVAL, "--control is for live runs (--bind), not "
                               "--replay");
  if (!!c->server_keys != !!c->allowed_keys)
    return hc_fail(HC_E_INVAL, "CURVE needs both --curve-keys and "
                               "--curve-allowed");
  return HC_OK;
}

/* The folder path would be created in exists and may be written. */
static hc_status parent_writable(const char *opt, const char *path) {
  char dir[4096];
  snprintf(dir, sizeof dir, "%s", path);
  size_t n = strlen(dir);
  while (n > 1 && dir[n - 1] == '/')
    dir[--n] = '\0';
  char *slash = strrchr(dir, '/');
  if (!slash)
    snprintf(dir, sizeof dir, ".");
  else
    slash[slash == dir] = '\0'; /* "/x": the root */
  struct stat st;
  if (stat(dir, &st) != 0)
    return hc_fail(HC_E_IO, "--%s %s: folder %s: %s", opt, path, dir,
                   strerror(errno));
  if (!S_ISDIR(st.st_mode))
    return hc_fail(HC_E_INVAL, "--%s %s: %s is not a folder", opt, path, dir);
  if (access(dir, W_OK | X_OK) != 0)
    return hc_fail(HC_E_IO, "--%s %s: cannot write in %s: %s", opt, path, dir,
                   strerror(errno));
  return HC_OK;
}

static hc_status check_path(const char *opt, const char *path, int folder) {
  struct stat st;
  if (stat(path, &st) != 0)
    return errno == ENOENT
               ? parent_writable(opt, path)
               : hc_fail(HC_E_IO, "--%s %s: %s", opt, path, strerror(errno));
  if (folder && !S_ISDIR(st.st_mode))
    return hc_fail(HC_E_INVAL, "--%s %s: exists and is not a folder", opt,
                   path);
  if (!folder && S_ISDIR(st.st_mode))
    return hc_fail(HC_E_INVAL, "--%s %s: is a folder", opt, path);
  if (access(path, folder ? W_OK | X_OK : W_OK) != 0)
    return hc_fail(HC_E_IO, "--%s %s: cannot write: %s", opt, path,
                   strerror(errno));
  return HC_OK;
}

/* An output folder, made now as the session would make it first thing,
 * so that a report or preview inside a fresh --out can be checked. */
static hc_status out_folder(const char *opt, const char *path) {
  HC_TRY(check_path(opt, path, 1));
  if (mkdir(path, 0777) != 0 && errno != EEXIST)
    return hc_fail(HC_E_IO, "--%s %s: cannot create: %s", opt, path,
                   strerror(errno));
  return HC_OK;
}

/* Found now rather than after a day's session, when the report is due. */
hc_status hc_fuse_check_paths(const hc_fuse_options *o) {
  const hc_fuse_config *c = &o->fuse;
  if (o->out)
    HC_TRY(out_folder("out", o->out));
  if (c->dump_masks)
    HC_TRY(out_folder("dump-masks", c->dump_masks));
  if (c->record)
    HC_TRY(check_path("record", c->record, 0));
  if (c->report && strcmp(c->report, "-"))
    HC_TRY(check_path("report", c->report, 0));
  if (o->preview)
    HC_TRY(check_path("preview", o->preview, 0));
  return HC_OK;
}

void hc_fuse_usage(FILE *to) {
  fprintf(
      to,
      "usage: hullcast-fuse --bind tcp://HOST:PORT --cameras N [--min-cameras "
      "M]\n"
      "         [--sync-timeout MS] [--dump-masks DIR] [--record FILE]\n"
      "         [--report FILE.json] [--curve-keys F --curve-allowed F]\n"
      "         [--control tcp://HOST:PORT [--request-jpeg-every N]]\n"
      "       hullcast-fuse --replay FILE [--as-fast-as-possible] --cameras N "
      "...\n"
      "       hullcast-fuse --rig R --masks PATTERN --out DIR   (offline "
      "hull)\n"
      "  with --rig R.yml --out DIR (network or replay): a visual hull per\n"
      "  handed-off frame, DIR/frame_%%06d.ply and a JSON line per frame\n"
      "  (frame_%%06d_rK.ply once the rig's numbering started again);\n"
      "  --grid N (cells on the longest side, 8..2048, default 128; a grid\n"
      "  holds at most 2e9 nodes: a cube-like box fits 1256) | --voxel SIZE,\n"
      "  --bbox x0,y0,z0,x1,y1,z1, --obj, --carve (voxel carving instead),\n"
      "  --preview FILE.png (the last mesh, rendered from an orbit view)\n\n"
      "  --config FILE          key = value lines, the long option names;\n"
      "                         the command line overrides it\n"
      "  --min-cameras M        hand off frames with at least M cameras "
      "(default N)\n"
      "  --sync-timeout MS      wait per frame (default 1.5 estimated "
      "periods);\n"
      "                         at most 16 frames wait at once\n"
      "  --dump-masks DIR       DIR/camCC/SEQUENCE.png per handed-off frame\n"
      "  --record FILE          append every valid packet to a take file\n"
      "  --replay FILE          feed a take back (recorded pace)\n"
      "  --as-fast-as-possible  replay without pacing\n"
      "  --report FILE.json     counts at the end ('-': stdout)\n"
      "  --duration S           stop after S seconds\n"
      "  --curve-keys F         CURVE: this host's key pair file\n"
      "  --curve-allowed F      CURVE: allowed node public keys, one a line\n"
      "  --control tcp://HOST:PORT  control channel to the nodes (PUB; nodes\n"
      "                         run with --jpeg request --control ...)\n"
      "  --request-jpeg-every N ask every camera for the colour frame of the\n"
      "                         Nth, 2Nth, ... handed-off frame\n"
      "  --log-level L          error | warn | info | debug\n"
      "On SIGINT/SIGTERM and at the end of a replay the report is written;\n"
      "exit status 0, 1 when an output was lost (a mesh not written,\n"
      "masks not dumped, packets not recorded, the preview or report not\n"
      "written, stdout lost; frames without a hull are only counted), 2 for\n"
      "bad options or an output path that cannot be written.\n");
}

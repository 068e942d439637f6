/* hullcast-calib FORMAT INPUT --out RIG.yml (--image-size WxH | --images DIR)
 * Converts a data set's calibration into rig YAML (src/geom/calib.h). */
#include <dirent.h>
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/geom/calib.h"
#include "../src/core/log.h"
#include "../src/geom/rig_read.h"
#include "../src/shim/opencv_shim.h"

static void usage(FILE *f) {
  fprintf(f, "usage: hullcast-calib tsinghua|middlebury|nerf|pmatrix INPUT "
             "--out RIG.yml (--image-size WxH | --images DIR)\n");
}

static int fail(const char *what) {
  fprintf(stderr, "hullcast-calib: error: %s: %s\n", what, hc_last_error());
  return 1;
}

/* 1 when the last component of path has an extension: NeRF's
 * "./train/r_0" has a '.' but none. */
static int has_extension(const char *path) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  const char *dot = strrchr(base, '.');
  return dot && dot != base;
}

/* Size of the named image, or of the first image found in dir. */
static hc_status image_size(const char *dir, const char *name, int *w, int *h) {
  char path[4096];
  if (name && *name) {
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (!has_extension(name))
      strncat(path, ".png", sizeof path - strlen(path) - 1);
  } else {
    DIR *d = opendir(dir);
    if (!d)
      return hc_fail(HC_E_IO, "%s: cannot open directory", dir);
    struct dirent *e;
    path[0] = 0;
    while ((e = readdir(d)))
      if (strstr(e->d_name, ".png") || strstr(e->d_name, ".jpg")) {
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        break;
      }
    closedir(d);
    if (!path[0])
      return hc_fail(HC_E_EMPTY, "%s: no .png or .jpg image", dir);
  }
  hc_image im;
  HC_TRY(hc_imread(path, &im, 1));
  *w = im.width;
  *h = im.height;
  hc_image_release(&im);
  return HC_OK;
}

/* One side of --image-size: 1..65536 (as a rig allows), digits only. */
static int size_part(const char *s, char **end) {
  if (*s < '0' || *s > '9')
    return 0;
  errno = 0;
  long v = strtol(s, end, 10);
  return errno || v < 1 || v > 65536 ? 0 : (int)v;
}

/* "WxH" and nothing else; 0 when malformed or out of range. */
static int parse_size(const char *s, int *w, int *h) {
  char *end;
  *w = size_part(s, &end);
  if (!*w || *end != 'x')
    return 0;
  *h = size_part(end + 1, &end);
  return *h && !*end;
}

/* Every consumer refuses a rig with an id twice (hc_rig_load): so must
 * the writer. */
static int check_ids(const hc_rig_camera *cams, int n) {
  for (int i = 0; i < n; i++)
    for (int j = 0; j < i; j++)
      if (cams[i].id == cams[j].id) {
        fprintf(stderr,
                "hullcast-calib: error: camera id %d used twice (cameras "
                "#%d and #%d of the input)\n",
                cams[i].id, j, i);
        return 0;
      }
  return 1;
}

int main(int argc, char **argv) {
  hc_log_set_program("hullcast-calib");
  const char *out = NULL, *images = NULL;
  int W = 0, H = 0;
  static const struct option opts[] = {{"out", 1, 0, 'o'},
                                       {"image-size", 1, 0, 's'},
                                       {"images", 1, 0, 'i'},
                                       {"help", 0, 0, 'h'},
                                       {0, 0, 0, 0}};
  int c;
  while ((c = getopt_long(argc, argv, "o:s:i:h", opts, NULL)) != -1) {
    if (c == 'o')
      out = optarg;
    else if (c == 'i')
      images = optarg;
    else if (c == 's') {
      if (!parse_size(optarg, &W, &H)) {
        fprintf(stderr,
                "hullcast-calib: error: --image-size WxH (1..65536 each), "
                "got '%s'\n",
                optarg);
        return 2;
      }
    } else {
      usage(c == 'h' ? stdout : stderr);
      return c == 'h' ? 0 : 2;
    }
  }
  if (optind + 2 != argc || !out || (!W && !images)) {
    if (optind + 2 == argc && out)
      fprintf(stderr, "hullcast-calib: error: need --image-size WxH or "
                      "--images DIR (the image size is not in the file)\n");
    usage(stderr);
    return 2;
  }
  int f = hc_calib_parse_format(argv[optind]);
  if (f < 0) {
    fprintf(stderr, "hullcast-calib: error: unknown format '%s'\n",
            argv[optind]);
    return 2;
  }
  hc_rig_camera *cams;
  char *names;
  int n;
  if (hc_calib_read((hc_calib_format)f, argv[optind + 1], &cams, &n, &names))
    return fail("reading");
  int rc = check_ids(cams, n) ? 0 : 1;
  for (int i = 0; i < n && !rc; i++) {
    int w = W, h = H;
    if (!w && image_size(images, names + 256 * i, &w, &h) != HC_OK)
      rc = fail("image size");
    hc_calib_set_size((hc_calib_format)f, &cams[i], w, h);
    if (!rc && hc_rig_validate(&cams[i]) != HC_OK)
      rc = fail("converted camera");
  }
  if (!rc && hc_rig_write(out, cams, n) != HC_OK)
    rc = fail("writing");
  if (!rc)
    fprintf(stderr, "hullcast-calib: %d cameras -> %s\n", n, out);
  free(cams);
  free(names);
  return rc;
}

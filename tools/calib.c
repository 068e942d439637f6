/* hullcast-calib FORMAT INPUT --out RIG.yml (--image-size WxH | --images DIR)
 * Converts a data set's calibration into rig YAML (src/geom/calib.h). */
#include <dirent.h>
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

/* Size of the named image, or of the first image found in dir. */
static hc_status image_size(const char *dir, const char *name, int *w, int *h) {
  char path[4096];
  if (name && *name) {
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (!strchr(name, '.'))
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
      if (sscanf(optarg, "%dx%d", &W, &H) != 2 || W < 1 || H < 1) {
        fprintf(stderr, "hullcast-calib: error: --image-size WxH\n");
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
  int rc = 0;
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

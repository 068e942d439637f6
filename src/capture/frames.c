#include "frames.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "../shim/opencv_shim.h"

typedef struct {
  char *path;
  int is_video;
} entry;

struct hc_frames {
  entry *items;
  int n, cap, next;
  hc_video *video; /* open video of items[next - 1] */
  int video_frame;
  char current[4096];
};

static int is_image_name(const char *name) {
  const char *dot = strrchr(name, '.');
  if (!dot)
    return 0;
  return !strcasecmp(dot, ".png") || !strcasecmp(dot, ".jpg") ||
         !strcasecmp(dot, ".jpeg") || !strcasecmp(dot, ".bmp");
}

static hc_status push(hc_frames *f, const char *path, int is_video) {
  if (f->n == f->cap) {
    int cap = f->cap ? f->cap * 2 : 64;
    entry *items = realloc(f->items, (size_t)cap * sizeof *items);
    if (!items)
      return hc_fail(HC_E_NOMEM, "frame list");
    f->items = items;
    f->cap = cap;
  }
  f->items[f->n].path = strdup(path);
  if (!f->items[f->n].path)
    return hc_fail(HC_E_NOMEM, "frame list");
  f->items[f->n++].is_video = is_video;
  return HC_OK;
}

static int cmp_names(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

static hc_status add_dir(hc_frames *f, const char *dir) {
  DIR *d = opendir(dir);
  if (!d)
    return hc_fail(HC_E_IO, "%s: cannot open directory", dir);
  char **names = NULL;
  int n = 0, cap = 0;
  hc_status s = HC_OK;
  for (struct dirent *e; s == HC_OK && (e = readdir(d));) {
    if (e->d_name[0] == '.' || !is_image_name(e->d_name))
      continue;
    if (n == cap) {
      cap = cap ? cap * 2 : 256;
      char **nn = realloc(names, (size_t)cap * sizeof *nn);
      if (!nn) {
        s = hc_fail(HC_E_NOMEM, "directory listing");
        break;
      }
      names = nn;
    }
    names[n] = malloc(strlen(dir) + strlen(e->d_name) + 2);
    if (!names[n]) {
      s = hc_fail(HC_E_NOMEM, "directory listing");
      break;
    }
    sprintf(names[n++], "%s/%s", dir, e->d_name);
  }
  closedir(d);
  if (s == HC_OK)
    qsort(names, (size_t)n, sizeof *names, cmp_names);
  for (int i = 0; i < n; i++) {
    if (s == HC_OK)
      s = push(f, names[i], 0);
    free(names[i]);
  }
  free(names);
  if (s == HC_OK && n == 0)
    return hc_fail(HC_E_EMPTY, "%s: no .png/.jpg/.bmp images in directory",
                   dir);
  return s;
}

hc_status hc_frames_open(hc_frames **out, char *const *paths, int npaths) {
  *out = NULL;
  if (npaths <= 0)
    return hc_fail(HC_E_EMPTY, "no input given");
  hc_frames *f = calloc(1, sizeof *f);
  if (!f)
    return hc_fail(HC_E_NOMEM, "frame source");
  hc_status s = HC_OK;
  for (int i = 0; i < npaths && s == HC_OK; i++) {
    struct stat st;
    if (stat(paths[i], &st) != 0) /* not only ENOENT: a link loop, EACCES */
      s = hc_fail(HC_E_IO, "%s: %s", paths[i], strerror(errno));
    else if (S_ISDIR(st.st_mode))
      s = add_dir(f, paths[i]);
    else if (hc_is_video_path(paths[i]))
      s = push(f, paths[i], 1);
    else if (is_image_name(paths[i]))
      s = push(f, paths[i], 0);
    else
      s = hc_fail(HC_E_FORMAT,
                  "%s: unknown input type (expected an image, a directory "
                  "or a video file)",
                  paths[i]);
  }
  if (s != HC_OK) {
    hc_frames_close(f);
    return s;
  }
  *out = f;
  return HC_OK;
}

void hc_frames_close(hc_frames *f) {
  if (!f)
    return;
  if (f->video)
    hc_video_close(f->video);
  for (int i = 0; i < f->n; i++)
    free(f->items[i].path);
  free(f->items);
  free(f);
}

int hc_frames_count(const hc_frames *f) {
  for (int i = 0; i < f->n; i++)
    if (f->items[i].is_video)
      return -1;
  return f->n;
}

const char *hc_frames_current(const hc_frames *f) { return f->current; }

static void stem(const char *path, char *out, size_t len) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  snprintf(out, len, "%s", base);
  char *dot = strrchr(out, '.');
  if (dot && dot != out)
    *dot = '\0';
}

hc_status hc_frames_next(hc_frames *f, hc_image *img, char *name,
                         size_t name_len, int *done) {
  *done = 0;
  for (;;) {
    if (f->video) {
      int eof = 0;
      char s[1024]; /* named before reading: a failure says which frame */
      stem(f->items[f->next - 1].path, s, sizeof s);
      snprintf(name, name_len, "%s_%06d", s, f->video_frame);
      HC_TRY(hc_video_read(f->video, img, &eof));
      if (!eof) {
        f->video_frame++;
        return HC_OK;
      }
      hc_video_close(f->video);
      f->video = NULL;
    }
    if (f->next >= f->n) {
      *done = 1;
      return HC_OK;
    }
    entry *e = &f->items[f->next++];
    snprintf(f->current, sizeof f->current, "%s", e->path);
    if (e->is_video) {
      stem(e->path, name, name_len);
      HC_TRY(hc_video_open(&f->video, e->path));
      f->video_frame = 0;
      continue;
    }
    stem(e->path, name, name_len);
    hc_status s = hc_imread(e->path, img, 4);
    /* A file gone or unreadable since the listing is one bad frame (the
     * next may read), as a corrupt one is, not a failing source. */
    return s == HC_E_IO ? HC_E_FORMAT : s;
  }
}

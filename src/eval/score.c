#include "score.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "../core/log.h"
#include "../shim/opencv_shim.h"

/* ---- per-frame measures ---- */

hc_gt_class hc_score_gt_class(uint8_t v) {
  if (v == HC_GT_OUTSIDE_ROI || v == HC_GT_UNKNOWN)
    return HC_GT_CLASS_IGNORE;
  if (v == HC_SHADOW)
    return HC_GT_CLASS_SHADOW;
  return v >= 128 ? HC_GT_CLASS_FG : HC_GT_CLASS_BG;
}

/* Eq. 12: sum of S_v over the 8-neighbourhood of (x, y). S_v = 1 where the
 * ground truth at v is foreground (want_fg, for a false positive) or
 * background, shadow included (for a false negative). Neighbours outside
 * the image or ignored (85/170) carry no evidence either way: 0. CDnet
 * draws a 170 ring around each object, so the edge pixels it excuses are
 * never errors and the errors just beyond it weigh about 1. */
static int eq12_votes(const hc_image *gt, int x, int y, int want_fg) {
  int n = 0;
  for (int dy = -1; dy <= 1; dy++)
    for (int dx = -1; dx <= 1; dx++) {
      int u = x + dx, v = y + dy;
      if ((dx == 0 && dy == 0) || u < 0 || v < 0 || u >= gt->width ||
          v >= gt->height)
        continue;
      hc_gt_class c = hc_score_gt_class(*hc_image_px(gt, u, v));
      if (c != HC_GT_CLASS_IGNORE)
        n += want_fg ? c == HC_GT_CLASS_FG : c != HC_GT_CLASS_FG;
    }
  return n;
}

static void score_pixel(const hc_image *gt, int x, int y, int pred_fg,
                        hc_score *s) {
  hc_gt_class c = hc_score_gt_class(*hc_image_px(gt, x, y));
  if (c == HC_GT_CLASS_IGNORE) {
    s->ignored++;
    return;
  }
  if (c == HC_GT_CLASS_SHADOW) {
    s->shadow++;
    s->shadow_fg += (uint64_t)pred_fg;
  }
  if (c == HC_GT_CLASS_FG) {
    if (pred_fg) {
      s->tp++;
    } else {
      s->fn++;
      s->wfn += 1.0 / (1.0 + eq12_votes(gt, x, y, 0));
    }
  } else if (pred_fg) {
    s->fp++;
    s->wfp += 1.0 / (1.0 + eq12_votes(gt, x, y, 1));
  } else {
    s->tn++;
  }
}

hc_status hc_score_frame(const hc_image *pred, const hc_image *gt,
                         hc_score *out) {
  memset(out, 0, sizeof *out);
  if (!pred || !gt || !pred->data || !gt->data)
    return hc_fail(HC_E_INVAL, "score: missing image");
  if (pred->channels != 1 || gt->channels != 1)
    return hc_fail(HC_E_INVAL, "score: masks must have 1 channel (got %d, %d)",
                   pred->channels, gt->channels);
  if (pred->width != gt->width || pred->height != gt->height)
    return hc_fail(HC_E_SIZE, "score: prediction %dx%d, ground truth %dx%d",
                   pred->width, pred->height, gt->width, gt->height);
  for (int y = 0; y < gt->height; y++) {
    const uint8_t *p = hc_image_row(pred, y);
    for (int x = 0; x < gt->width; x++)
      score_pixel(gt, x, y, hc_score_pred_fg(p[x]), out);
  }
  return HC_OK;
}

void hc_score_add(hc_score *a, const hc_score *b) {
  a->tp += b->tp;
  a->fp += b->fp;
  a->fn += b->fn;
  a->tn += b->tn;
  a->ignored += b->ignored;
  a->shadow += b->shadow;
  a->shadow_fg += b->shadow_fg;
  a->wfp += b->wfp;
  a->wfn += b->wfn;
}

/* 0/0 for a quality ratio: perfect when nothing was wrong, else failed. */
static double quality(uint64_t num, uint64_t den, int clean) {
  return den ? (double)num / (double)den : (clean ? 1.0 : 0.0);
}
static double rate(uint64_t num, uint64_t den) {
  return den ? (double)num / (double)den : 0.0;
}

void hc_metrics_from(const hc_score *c, hc_metrics *m) {
  int clean = c->fp + c->fn == 0;
  m->precision = quality(c->tp, c->tp + c->fp, clean);
  m->recall = quality(c->tp, c->tp + c->fn, clean);
  /* 2TP / (2TP + FP + FN) = 2PR / (P + R), and defined when P + R = 0. */
  m->f = quality(2 * c->tp, 2 * c->tp + c->fp + c->fn, clean);
  m->iou = quality(c->tp, c->tp + c->fp + c->fn, clean);
  m->pwc = 100.0 * rate(c->fp + c->fn, c->tp + c->fp + c->fn + c->tn);
  m->fpr_s = rate(c->shadow_fg, c->shadow);
}

/* ---- summary over frames ---- */

void hc_summary_init(hc_summary *s) { memset(s, 0, sizeof *s); }

void hc_summary_add(hc_summary *s, const hc_score *c) {
  hc_metrics m;
  hc_metrics_from(c, &m);
  if (s->scored == 0) {
    s->iou_min = s->iou_max = m.iou;
    s->f_min = s->f_max = m.f;
  }
  s->iou_min = m.iou < s->iou_min ? m.iou : s->iou_min;
  s->iou_max = m.iou > s->iou_max ? m.iou : s->iou_max;
  s->f_min = m.f < s->f_min ? m.f : s->f_min;
  s->f_max = m.f > s->f_max ? m.f : s->f_max;
  s->iou_sum += m.iou;
  s->f_sum += m.f;
  hc_score_add(&s->total, c);
  s->scored++;
}

void hc_summary_finish(hc_summary *s) {
  hc_metrics_from(&s->total, &s->overall);
  double n = s->scored > 0 ? (double)s->scored : 1.0;
  s->iou_mean = s->iou_sum / n;
  s->f_mean = s->f_sum / n;
  s->wfp_mean = s->total.wfp / n;
  s->wfn_mean = s->total.wfn / n;
  s->werr_mean = (s->total.wfp + s->total.wfn) / n;
}

void hc_summary_count(hc_summary *s, hc_eval_outcome o, const hc_score *c) {
  switch (o) {
  case HC_EVAL_SCORED:
    hc_summary_add(s, c);
    break;
  case HC_EVAL_MISSING:
    s->missing++;
    break;
  case HC_EVAL_SIZE:
    s->size_mismatch++;
    break;
  case HC_EVAL_UNREADABLE:
    s->unreadable++;
    break;
  case HC_EVAL_EMPTY:
    s->empty++;
    break;
  }
}

/* ---- file-name patterns ---- */

hc_status hc_map_parse(const char *arg, char pred[HC_EVAL_PATTERN_MAX],
                       char gt[HC_EVAL_PATTERN_MAX]) {
  const char *colon = arg ? strchr(arg, ':') : NULL;
  if (!colon || strchr(colon + 1, ':'))
    return hc_fail(HC_E_INVAL,
                   "--map '%s': expected PRED_PATTERN:GT_PATTERN with "
                   "exactly one ':'",
                   arg ? arg : "");
  size_t lp = (size_t)(colon - arg), lg = strlen(colon + 1);
  if (lp >= HC_EVAL_PATTERN_MAX || lg >= HC_EVAL_PATTERN_MAX)
    return hc_fail(HC_E_INVAL, "--map: pattern too long");
  memcpy(pred, arg, lp);
  pred[lp] = 0;
  memcpy(gt, colon + 1, lg + 1);
  HC_TRY(hc_pattern_check(pred));
  return hc_pattern_check(gt);
}

/* Non-negative decimal of at most 10 digits at *s. */
static int parse_count(const char **s, long long *v) {
  const char *p = *s;
  long long x = 0;
  int k = 0;
  while (*p >= '0' && *p <= '9' && k < 11) {
    x = x * 10 + (*p++ - '0');
    k++;
  }
  if (k == 0 || k > 10)
    return 0;
  *s = p;
  *v = x;
  return 1;
}

hc_status hc_range_parse(const char *arg, int *first, int *last) {
  const char *p = arg ? arg : "";
  long long a, b;
  if (!parse_count(&p, &a) || *p++ != '-' || !parse_count(&p, &b) || *p)
    return hc_fail(HC_E_INVAL, "--range '%s': expected FIRST-LAST", arg);
  if (a > b || b > HC_EVAL_FRAME_MAX)
    return hc_fail(HC_E_INVAL, "--range '%s': need FIRST <= LAST <= %d", arg,
                   HC_EVAL_FRAME_MAX);
  if (b - a + 1 > HC_EVAL_MAX_FRAMES)
    return hc_fail(HC_E_INVAL, "--range '%s': more than %d frames", arg,
                   HC_EVAL_MAX_FRAMES);
  *first = (int)a;
  *last = (int)b;
  return HC_OK;
}

hc_status hc_offset_parse(const char *arg, int *offset) {
  char *end;
  errno = 0;
  long v = arg && *arg ? strtol(arg, &end, 10) : 0;
  if (!arg || !*arg || *end || errno || v < -HC_EVAL_FRAME_MAX ||
      v > HC_EVAL_FRAME_MAX)
    return hc_fail(HC_E_INVAL, "--offset '%s': expected an integer in +-%d",
                   arg ? arg : "", HC_EVAL_FRAME_MAX);
  *offset = (int)v;
  return HC_OK;
}

/* ---- pairing ---- */

static char *join_path(const char *dir, const char *name) {
  size_t a = strlen(dir), b = strlen(name);
  size_t slash = a > 0 && dir[a - 1] != '/';
  char *p = malloc(a + slash + b + 1);
  if (!p)
    return NULL;
  memcpy(p, dir, a);
  if (slash)
    p[a] = '/';
  memcpy(p + a + slash, name, b + 1);
  return p;
}

static void pair_free(hc_eval_pair *p) {
  free(p->name);
  free(p->pred);
  free(p->gt);
}

void hc_eval_pairs_release(hc_eval_pairs *p) {
  if (!p)
    return;
  for (size_t i = 0; i < p->n; i++)
    pair_free(&p->v[i]);
  free(p->v);
  memset(p, 0, sizeof *p);
}

/* Appends into storage sized by the caller. */
static hc_status pairs_push(hc_eval_pairs *out, const char *pdir,
                            const char *pname, const char *gdir,
                            const char *gname, int has_frame, int frame) {
  hc_eval_pair *q = &out->v[out->n];
  q->has_frame = has_frame;
  q->frame = has_frame ? frame : 0;
  q->name = strdup(pname);
  q->pred = join_path(pdir, pname);
  q->gt = join_path(gdir, gname);
  if (!q->name || !q->pred || !q->gt) {
    pair_free(q);
    return hc_fail(HC_E_NOMEM, "out of memory pairing %s", pname);
  }
  out->n++;
  return HC_OK;
}

typedef struct stem_ent {
  const char *name;
  size_t len; /* of the stem */
} stem_ent;

static size_t stem_len(const char *name) {
  const char *dot = strrchr(name, '.');
  return dot && dot != name ? (size_t)(dot - name) : strlen(name);
}

static int stem_cmp(const stem_ent *a, const stem_ent *b) {
  size_t m = a->len < b->len ? a->len : b->len;
  int r = memcmp(a->name, b->name, m);
  return r ? r : (a->len > b->len) - (a->len < b->len);
}

static int stem_sort_cmp(const void *x, const void *y) {
  const stem_ent *a = x, *b = y;
  int r = stem_cmp(a, b);
  return r ? r : strcmp(a->name, b->name);
}

/* Sorted stems of names; two names of one stem are ambiguous. */
static hc_status stems_sorted(const char *dir, const char *const *names,
                              size_t n, stem_ent **out) {
  stem_ent *e = malloc((n ? n : 1) * sizeof *e);
  if (!e)
    return hc_fail(HC_E_NOMEM, "out of memory listing %s", dir);
  for (size_t i = 0; i < n; i++) {
    e[i].name = names[i];
    e[i].len = stem_len(names[i]);
  }
  qsort(e, n, sizeof *e, stem_sort_cmp);
  for (size_t i = 1; i < n; i++)
    if (stem_cmp(&e[i - 1], &e[i]) == 0) {
      hc_status s = hc_fail(HC_E_INVAL, "%s: '%s' and '%s' have the same stem",
                            dir, e[i - 1].name, e[i].name);
      free(e);
      return s;
    }
  *out = e;
  return HC_OK;
}

static hc_status merge_stems(const char *pred_dir, const stem_ent *a, size_t na,
                             const char *gt_dir, const stem_ent *b, size_t nb,
                             hc_eval_pairs *out) {
  size_t i = 0, j = 0;
  while (i < na && j < nb) {
    int r = stem_cmp(&a[i], &b[j]);
    if (r == 0)
      HC_TRY(pairs_push(out, pred_dir, a[i++].name, gt_dir, b[j++].name, 0, 0));
    else if (r < 0)
      i++, out->unmatched_pred++;
    else
      j++, out->unmatched_gt++;
  }
  out->unmatched_pred += na - i;
  out->unmatched_gt += nb - j;
  return HC_OK;
}

hc_status hc_pair_by_stem(const char *pred_dir, const char *const *pred_names,
                          size_t np, const char *gt_dir,
                          const char *const *gt_names, size_t ng,
                          hc_eval_pairs *out) {
  memset(out, 0, sizeof *out);
  stem_ent *a = NULL, *b = NULL;
  HC_TRY(stems_sorted(pred_dir, pred_names, np, &a));
  hc_status s = stems_sorted(gt_dir, gt_names, ng, &b);
  size_t cap = np < ng ? np : ng;
  if (s == HC_OK && !(out->v = calloc(cap ? cap : 1, sizeof *out->v)))
    s = hc_fail(HC_E_NOMEM, "out of memory pairing files");
  if (s == HC_OK)
    s = merge_stems(pred_dir, a, np, gt_dir, b, ng, out);
  free(a);
  free(b);
  if (s != HC_OK)
    hc_eval_pairs_release(out);
  return s;
}

hc_status hc_pair_by_pattern(const char *pred_dir, const char *pred_pattern,
                             const char *gt_dir, const char *gt_pattern,
                             int offset, const int *frames, size_t nframes,
                             hc_eval_pairs *out) {
  memset(out, 0, sizeof *out);
  HC_TRY(hc_pattern_check(pred_pattern));
  HC_TRY(hc_pattern_check(gt_pattern));
  if (!(out->v = calloc(nframes ? nframes : 1, sizeof *out->v)))
    return hc_fail(HC_E_NOMEM, "out of memory for %zu frames", nframes);
  hc_status s = HC_OK;
  char pn[HC_PATTERN_NAME_MAX], gn[HC_PATTERN_NAME_MAX];
  for (size_t i = 0; i < nframes && s == HC_OK; i++) {
    long long g = (long long)frames[i] + offset;
    if (g < INT_MIN || g > INT_MAX)
      s = hc_fail(HC_E_INVAL, "frame %d + offset %d overflows", frames[i],
                  offset);
    if (s == HC_OK)
      s = hc_pattern_format(pred_pattern, frames[i], pn, sizeof pn);
    if (s == HC_OK)
      s = hc_pattern_format(gt_pattern, (int)g, gn, sizeof gn);
    if (s == HC_OK)
      s = pairs_push(out, pred_dir, pn, gt_dir, gn, 1, frames[i]);
  }
  if (s != HC_OK)
    hc_eval_pairs_release(out);
  return s;
}

static int int_cmp(const void *x, const void *y) {
  int a = *(const int *)x, b = *(const int *)y;
  return (a > b) - (a < b);
}

hc_status hc_pattern_scan(const char *pattern, const char *const *names,
                          size_t n, int **frames, size_t *nframes) {
  *frames = NULL;
  *nframes = 0;
  HC_TRY(hc_pattern_check(pattern));
  int *f = malloc((n ? n : 1) * sizeof *f);
  if (!f)
    return hc_fail(HC_E_NOMEM, "out of memory scanning names");
  size_t k = 0;
  for (size_t i = 0; i < n; i++)
    k += (size_t)hc_pattern_match(pattern, names[i], &f[k]);
  qsort(f, k, sizeof *f, int_cmp);
  *frames = f;
  *nframes = k;
  return HC_OK;
}

/* ---- directories ---- */

static int is_image_name(const char *name) {
  static const char *const ext[] = {"png", "jpg", "jpeg", "bmp",  "ppm", "pgm",
                                    "pbm", "pnm", "tif",  "tiff", "webp"};
  const char *dot = strrchr(name, '.');
  if (!dot || dot == name)
    return 0;
  for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++)
    if (strcasecmp(dot + 1, ext[i]) == 0)
      return 1;
  return 0;
}

static int name_cmp(const void *x, const void *y) {
  return strcmp(*(char *const *)x, *(char *const *)y);
}

void hc_names_release(char **names, size_t n) {
  for (size_t i = 0; names && i < n; i++)
    free(names[i]);
  free(names);
}

/* What a directory listing keeps (never hidden names). */
typedef enum list_kind { LIST_IMAGES, LIST_FILES, LIST_DIRS } list_kind;

static int keep_entry(const char *dir, const char *name, list_kind kind) {
  if (name[0] == '.' || (kind == LIST_IMAGES && !is_image_name(name)))
    return 0;
  char *path = join_path(dir, name);
  struct stat st;
  int ok = path && stat(path, &st) == 0 &&
           (kind == LIST_DIRS ? S_ISDIR(st.st_mode) : S_ISREG(st.st_mode));
  free(path);
  return ok;
}

static hc_status names_push(char ***v, size_t *n, size_t *cap,
                            const char *name) {
  if (*n == *cap) {
    size_t c = *cap ? 2 * *cap : 64;
    char **nv = realloc(*v, c * sizeof *nv);
    if (!nv)
      return hc_fail(HC_E_NOMEM, "out of memory listing files");
    *v = nv;
    *cap = c;
  }
  if (!((*v)[*n] = strdup(name)))
    return hc_fail(HC_E_NOMEM, "out of memory listing files");
  (*n)++;
  return HC_OK;
}

static hc_status list_dir(const char *dir, list_kind kind, char ***names,
                          size_t *n) {
  *names = NULL;
  *n = 0;
  DIR *d = opendir(dir);
  if (!d)
    return hc_fail(HC_E_IO, "%s: cannot open directory: %s", dir,
                   strerror(errno));
  size_t cap = 0;
  hc_status s = HC_OK;
  struct dirent *e;
  while (s == HC_OK && (e = readdir(d)))
    if (keep_entry(dir, e->d_name, kind))
      s = names_push(names, n, &cap, e->d_name);
  closedir(d);
  if (s != HC_OK) {
    hc_names_release(*names, *n);
    *names = NULL;
    *n = 0;
    return s;
  }
  if (*n) /* qsort wants a valid pointer even for no elements */
    qsort(*names, *n, sizeof **names, name_cmp);
  return HC_OK;
}

hc_status hc_list_images(const char *dir, char ***names, size_t *n) {
  return list_dir(dir, LIST_IMAGES, names, n);
}

static hc_status build_by_stem(const hc_eval_spec *sp, hc_eval_pairs *out) {
  char **a = NULL, **b = NULL;
  size_t na = 0, nb = 0;
  HC_TRY(hc_list_images(sp->pred_dir, &a, &na));
  hc_status s = hc_list_images(sp->gt_dir, &b, &nb);
  if (s == HC_OK)
    s = hc_pair_by_stem(sp->pred_dir, (const char *const *)a, na, sp->gt_dir,
                        (const char *const *)b, nb, out);
  hc_names_release(a, na);
  hc_names_release(b, nb);
  return s;
}

/* Literal text of pattern[0, len) with "%%" as '%'. */
static void unescape_prefix(const char *pat, size_t len, char *out) {
  size_t k = 0;
  for (size_t i = 0; i < len; i++) {
    out[k++] = pat[i];
    if (pat[i] == '%' && i + 1 < len && pat[i + 1] == '%')
      i++;
  }
  out[k] = 0;
}

/* Keeps the frames whose whole path (pattern under dir) is a regular
 * file: for patterns with directories after the %d component. */
static void keep_existing(const char *dir, const char *pattern, int *f,
                          size_t *n) {
  size_t k = 0;
  for (size_t i = 0; i < *n; i++) {
    char name[HC_PATTERN_NAME_MAX];
    char *path = NULL;
    if (hc_pattern_format(pattern, f[i], name, sizeof name) == HC_OK)
      path = join_path(dir, name);
    struct stat st;
    if (path && stat(path, &st) == 0 && S_ISREG(st.st_mode))
      f[k++] = f[i];
    free(path);
  }
  *n = k;
}

/* Frame numbers of the files under dir that pattern names, ascending:
 * lists the literal directories before the component with the %d and
 * matches that component (any regular file: the pattern is the filter). */
static hc_status scan_pattern(const char *dir, const char *pattern,
                              int **frames, size_t *n) {
  size_t s = 0, e = 0, cut = 0;
  HC_TRY(hc_pattern_span(pattern, &s, &e));
  for (size_t i = 0; i < s; i++)
    cut = pattern[i] == '/' ? i + 1 : cut;
  const char *after = strchr(pattern + e, '/');
  size_t clen = after ? (size_t)(after - pattern) - cut : strlen(pattern + cut);
  char sub[HC_EVAL_PATTERN_MAX], comp[HC_EVAL_PATTERN_MAX];
  unescape_prefix(pattern, cut, sub);
  memcpy(comp, pattern + cut, clen);
  comp[clen] = 0;
  char *where = join_path(dir, sub), **names = NULL;
  size_t nn = 0;
  hc_status st =
      where ? list_dir(where, after ? LIST_DIRS : LIST_FILES, &names, &nn)
            : hc_fail(HC_E_NOMEM, "out of memory scanning %s", dir);
  free(where);
  if (st == HC_OK)
    st = hc_pattern_scan(comp, (const char *const *)names, nn, frames, n);
  hc_names_release(names, nn);
  if (st == HC_OK && after)
    keep_existing(dir, pattern, *frames, n);
  return st;
}

/* Drops scanned frames outside 0..HC_EVAL_FRAME_MAX (a stray name must
 * not stop the run, nor pass for "paired by name"), warning for each. */
static size_t drop_out_of_range(const char *pattern, int *f, size_t *n) {
  size_t k = 0;
  for (size_t i = 0; i < *n; i++) {
    if (f[i] >= 0 && f[i] <= HC_EVAL_FRAME_MAX) {
      f[k++] = f[i];
      continue;
    }
    char name[HC_PATTERN_NAME_MAX];
    if (hc_pattern_format(pattern, f[i], name, sizeof name) != HC_OK)
      snprintf(name, sizeof name, "frame %d", f[i]);
    hc_warn("%s: frame number %d outside 0..%d: skipped", name, f[i],
            HC_EVAL_FRAME_MAX);
  }
  size_t dropped = *n - k;
  *n = k;
  return dropped;
}

/* Frames of the range, or those whose names match in pred_dir. */
static hc_status spec_frames(const hc_eval_spec *sp, int **frames, size_t *n,
                             size_t *dropped) {
  *dropped = 0;
  if (sp->has_range) {
    if (sp->first > sp->last || sp->first < 0 || sp->last > HC_EVAL_FRAME_MAX ||
        (long long)sp->last - sp->first + 1 > HC_EVAL_MAX_FRAMES)
      return hc_fail(HC_E_INVAL, "bad frame range %d-%d", sp->first, sp->last);
    *n = (size_t)(sp->last - sp->first + 1);
    if (!(*frames = malloc(*n * sizeof **frames)))
      return hc_fail(HC_E_NOMEM, "out of memory for %zu frames", *n);
    for (size_t i = 0; i < *n; i++)
      (*frames)[i] = sp->first + (int)i;
    return HC_OK;
  }
  HC_TRY(scan_pattern(sp->pred_dir, sp->pred_pattern, frames, n));
  *dropped = drop_out_of_range(sp->pred_pattern, *frames, n);
  return HC_OK;
}

/* Ground-truth frames in gt_dir that no prediction frame + offset names
 * (both lists ascending). */
static hc_status count_unmatched_gt(const hc_eval_spec *sp, const int *pf,
                                    size_t np, size_t *unmatched) {
  int *gf = NULL;
  size_t ng = 0, i = 0;
  HC_TRY(scan_pattern(sp->gt_dir, sp->gt_pattern, &gf, &ng));
  *unmatched = 0;
  for (size_t j = 0; j < ng; j++) {
    while (i < np && (long long)pf[i] + sp->offset < gf[j])
      i++;
    *unmatched += !(i < np && (long long)pf[i] + sp->offset == gf[j]);
  }
  free(gf);
  return HC_OK;
}

hc_status hc_eval_pairs_build(const hc_eval_spec *sp, hc_eval_pairs *out) {
  memset(out, 0, sizeof *out);
  if (!sp || !sp->pred_dir || !sp->gt_dir)
    return hc_fail(HC_E_INVAL, "eval: missing directory");
  if (!sp->pred_pattern != !sp->gt_pattern)
    return hc_fail(HC_E_INVAL, "eval: need both patterns or none");
  if (!sp->pred_pattern)
    return build_by_stem(sp, out);
  int *frames = NULL;
  size_t n = 0, dropped = 0, unmatched = 0;
  HC_TRY(spec_frames(sp, &frames, &n, &dropped));
  hc_status s =
      sp->has_range ? HC_OK : count_unmatched_gt(sp, frames, n, &unmatched);
  if (s == HC_OK)
    s = hc_pair_by_pattern(sp->pred_dir, sp->pred_pattern, sp->gt_dir,
                           sp->gt_pattern, sp->offset, frames, n, out);
  free(frames);
  if (s == HC_OK) {
    out->out_of_range = dropped;
    out->unmatched_gt = unmatched;
  }
  return s;
}

/* ---- scoring one pair ---- */

static int file_missing(const char *path) {
  struct stat st;
  return stat(path, &st) != 0 && (errno == ENOENT || errno == ENOTDIR);
}

static hc_status missing_fail(const hc_eval_pair *p, int mp, int mg) {
  if (mp && mg)
    return hc_fail(HC_E_IO, "missing %s and %s", p->pred, p->gt);
  return hc_fail(HC_E_IO, "missing %s", mp ? p->pred : p->gt);
}

hc_status hc_eval_score_pair(const hc_eval_pair *p, hc_score *out,
                             hc_eval_outcome *outcome) {
  memset(out, 0, sizeof *out);
  int mp = file_missing(p->pred), mg = file_missing(p->gt);
  *outcome = HC_EVAL_MISSING;
  if (mp || mg)
    return missing_fail(p, mp, mg);
  hc_image a, b;
  *outcome = HC_EVAL_UNREADABLE;
  HC_TRY(hc_imread_mask(p->pred, &a));
  hc_status s = hc_imread_mask(p->gt, &b);
  if (s != HC_OK) {
    hc_image_release(&a);
    return s;
  }
  if (a.width != b.width || a.height != b.height) {
    *outcome = HC_EVAL_SIZE;
    s = hc_fail(HC_E_SIZE, "size mismatch: %s is %dx%d, %s is %dx%d", p->pred,
                a.width, a.height, p->gt, b.width, b.height);
  } else {
    s = hc_score_frame(&a, &b, out);
    *outcome = s == HC_OK ? HC_EVAL_SCORED : HC_EVAL_UNREADABLE;
    /* CDnet's unscored frames are all 85: a perfect 0/0 would inflate
     * the per-frame means */
    if (s == HC_OK && out->tp + out->fp + out->fn + out->tn == 0)
      *outcome = HC_EVAL_EMPTY;
  }
  hc_image_release(&a);
  hc_image_release(&b);
  return s;
}

#include "morph.h"

#include "../core/runs.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ---- morphology ------------------------------------------------------- */

/* Opening = erosion then dilation; closing = dilation then erosion. */
typedef struct {
  int radius, dilate;
} morph_op;

/* With `merge`, the opening's dilation and the closing's become one
 * dilation by the sum of the radii: a square of radius a dilated by one of
 * radius b is the square of radius a + b, and with pixels outside the
 * image ignored the two steps still reach exactly the pixels of the image
 * within a + b (the step between two pixels of a rectangle stays in it).
 * The C reference keeps the four steps, so its test checks the merge. */
static int morph_ops(const hc_morph_params *m, morph_op ops[4], int merge) {
  int n = 0;
  if (m->open_radius > 0) {
    ops[n++] = (morph_op){m->open_radius, 0};
    ops[n++] = (morph_op){m->open_radius, 1};
  }
  if (m->close_radius > 0) {
    if (merge && n > 0)
      ops[n - 1].radius += m->close_radius;
    else
      ops[n++] = (morph_op){m->close_radius, 1};
    ops[n++] = (morph_op){m->close_radius, 0};
  }
  return n;
}

static hc_status check_morph(const hc_planes *p, const hc_morph_params *m) {
  if (m->open_radius < 0 || m->open_radius > HC_MORPH_MAX_RADIUS ||
      m->close_radius < 0 || m->close_radius > HC_MORPH_MAX_RADIUS)
    return hc_fail(HC_E_INVAL, "morphology radii %d / %d outside 0..%d",
                   m->open_radius, m->close_radius, HC_MORPH_MAX_RADIUS);
  if (p->width <= 0 || p->height <= 0)
    return hc_fail(HC_E_INVAL, "morphology on an empty %dx%d image", p->width,
                   p->height);
  return HC_OK;
}

/* Min (erosion) or max (dilation) over 2r + 1 pixels along x or y of a
 * 0/255 plane; pixels outside the image are ignored. A square is the
 * product of two segments, so two such passes are exactly the square. */
static void pass_ref(const uint8_t *src, uint8_t *dst, int w, int h, int r,
                     int along_y, int dilate) {
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t acc = dilate ? 0 : 255;
      for (int k = -r; k <= r; k++) {
        int xx = along_y ? x : x + k, yy = along_y ? y + k : y;
        if (xx < 0 || xx >= w || yy < 0 || yy >= h)
          continue;
        uint8_t v = src[(size_t)yy * w + xx];
        acc = dilate ? (v > acc ? v : acc) : (v < acc ? v : acc);
      }
      dst[(size_t)y * w + x] = acc;
    }
}

hc_status hc_morph_ref(hc_planes *p, const hc_morph_params *m) {
  HC_TRY(check_morph(p, m));
  morph_op ops[4];
  int nops = morph_ops(m, ops, 0), w = p->width, h = p->height;
  if (nops == 0)
    return HC_OK;
  size_t n = (size_t)w * (size_t)h;
  uint8_t *a = malloc(2 * n);
  if (!a)
    return hc_fail(HC_E_NOMEM, "morphology planes for %dx%d", w, h);
  uint8_t *b = a + n;
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      a[(size_t)y * w + x] = *hc_image_px(&p->label, x, y) == HC_FG ? 255 : 0;
  for (int i = 0; i < nops; i++) {
    pass_ref(a, b, w, h, ops[i].radius, 0, ops[i].dilate);
    pass_ref(b, a, w, h, ops[i].radius, 1, ops[i].dilate);
  }
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *l = hc_image_px(&p->label, x, y);
      *l = a[(size_t)y * w + x] ? HC_FG : (*l == HC_SHADOW ? HC_SHADOW : HC_BG);
    }
  free(a);
  return HC_OK;
}

/* Bit planes for the OpenCL path (layout in kernels/morph.cl): rows of
 * ceil(width / 64) 64-bit words, padded to a multiple of HC_MORPH_VW words,
 * the operations' vector width; two planes in scratch, for ping-pong. */

static int morph_stride(const hc_planes *p) {
  return hc_morph_stride(p->width);
}

/* One operation, vertical and horizontal together, from bit plane src to
 * bit plane dst (word offsets), or into the label when dst < 0, where only
 * the words that differ from the packed label (plane 0) are written. */
static hc_status morph_run_op(hc_planes *p, const morph_op *op, int src,
                              int dst) {
  hc_cl *cl = p->cl;
  int stride = morph_stride(p);
  size_t gx = (size_t)(stride / HC_MORPH_VW), gy = (size_t)p->height;
  if (dst >= 0) {
    cl_kernel k = hc_cl_kernel(cl, "morph_op");
    if (!k)
      return HC_E_CL;
    HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->scratch_d, sizeof(int), &src,
                      sizeof(int), &dst, sizeof(int), &p->width, sizeof(int),
                      &p->height, sizeof(int), &stride, sizeof(int),
                      &op->radius, sizeof(int), &op->dilate, (size_t)0));
    return hc_cl_run2d(cl, k, gx, gy, "morph");
  }
  cl_kernel k = hc_cl_kernel(cl, "morph_last");
  if (!k)
    return HC_E_CL;
  HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->label_d, sizeof(cl_mem),
                    &p->scratch_d, sizeof(int), &src, sizeof(int), &p->width,
                    sizeof(int), &p->height, sizeof(int), &p->pitch,
                    sizeof(int), &stride, sizeof(int), &op->radius, sizeof(int),
                    &op->dilate, (size_t)0));
  return hc_cl_run2d(cl, k, gx, gy, "morph");
}

/* The label's foreground into bit plane 0. */
static hc_status morph_pack(hc_planes *p) {
  cl_kernel k = hc_cl_kernel(p->cl, "morph_pack");
  if (!k)
    return HC_E_CL;
  int dst = 0, stride = morph_stride(p);
  HC_TRY(hc_cl_args(k, sizeof(cl_mem), &p->label_d, sizeof(cl_mem),
                    &p->scratch_d, sizeof(int), &dst, sizeof(int), &p->width,
                    sizeof(int), &p->pitch, sizeof(int), &stride, (size_t)0));
  return hc_cl_run2d(p->cl, k, (size_t)stride, (size_t)p->height, "morph");
}

/* The horizontal step shifts bits in from the neighbouring words only;
 * a merged dilation has up to twice the largest radius. */
_Static_assert(2 * HC_MORPH_MAX_RADIUS < 64, "radius must stay below 64 bits");

/* Packs the label once into plane 0, runs every operation on bits in
 * planes 1 and 2 (plane 0 stays the label as it was) and unpacks in the
 * last one, writing only the 64-pixel words that changed: one pass over
 * the byte label and a few of its words instead of eight passes. */
hc_status hc_morph_cl(hc_planes *p, const hc_morph_params *m) {
  HC_TRY(check_morph(p, m));
  morph_op ops[4];
  int nops = morph_ops(m, ops, 1);
  if (nops == 0)
    return HC_OK;
  p->flags_valid = 0; /* dilation adds foreground the flags do not show */
  size_t pw = (size_t)morph_stride(p) * (size_t)p->height;
  if (3 * pw * sizeof(cl_ulong) > p->scratch_bytes || pw > INT32_MAX / 3)
    return hc_fail(HC_E_INVAL, "morphology bit planes for %dx%d exceed scratch",
                   p->width, p->height);
  HC_TRY(morph_pack(p));
  int plane[2] = {(int)pw, (int)(2 * pw)}, src = 0;
  for (int i = 0; i < nops; i++) {
    int dst = i == nops - 1 ? -1 : plane[i & 1];
    HC_TRY(morph_run_op(p, &ops[i], src, dst));
    src = dst;
  }
  return HC_OK;
}

/* ---- connected components --------------------------------------------- */

/* One pass over the pixels: the foreground's maximal horizontal runs. The
 * later steps need the runs of other classes, and those are the gaps
 * between the runs that survived the step before (the rest after removal:
 * the gaps between the kept foreground runs; the foreground after filling:
 * the gaps between the unfilled runs of the rest), so they come from the
 * run lists, not from the pixels again. Each class is labelled by
 * union-find over its runs. */
typedef struct {
  int y, x0, x1;
} comp_run;

typedef struct {
  comp_run *run;
  int *parent; /* union-find over runs; a root is its component's first run */
  int *area;   /* per root: pixels */
  uint8_t *border, *mark; /* per root: touches the border; to be painted */
  int n, cap;
  int *row_start; /* height + 1 entries */
} comp_set;

static void comp_free(comp_set *s) {
  free(s->run);
  free(s->parent);
  free(s->area);
  free(s->border);
  free(s->mark);
  free(s->row_start);
  memset(s, 0, sizeof *s);
}

static int comp_push(comp_set *s, int y, int x0, int x1) {
  if (s->n == s->cap) {
    int cap = s->cap ? 2 * s->cap : 4096;
    comp_run *r = realloc(s->run, (size_t)cap * sizeof *r);
    if (!r)
      return 0;
    s->run = r;
    s->cap = cap;
  }
  s->run[s->n++] = (comp_run){y, x0, x1};
  return 1;
}

/* The foreground runs, from the pixels. */
static hc_status comp_runs(const hc_image *lab, comp_set *s) {
  int w = lab->width, h = lab->height;
  s->n = 0;
  for (int y = 0; y < h; y++) {
    const uint8_t *row = hc_image_row(lab, y);
    s->row_start[y] = s->n;
    for (int x = hc_run_start(row, 0, w, HC_FG); x < w;) {
      int x1 = hc_run_end(row, x, w, HC_FG);
      if (!comp_push(s, y, x, x1))
        return hc_fail(HC_E_NOMEM, "component runs of a %dx%d mask", w, h);
      x = hc_run_start(row, x1, w, HC_FG);
    }
  }
  s->row_start[h] = s->n;
  return HC_OK;
}

static int comp_find(int *parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

/* The runs of the pixels outside src's unmarked components: per row, the
 * gaps between them. */
static hc_status comp_complement(comp_set *src, comp_set *dst, int w, int h) {
  dst->n = 0;
  for (int y = 0; y < h; y++) {
    dst->row_start[y] = dst->n;
    int x = 0;
    for (int i = src->row_start[y]; i < src->row_start[y + 1]; i++) {
      const comp_run *r = &src->run[i];
      if (src->mark[comp_find(src->parent, i)])
        continue;
      if (r->x0 > x && !comp_push(dst, y, x, r->x0))
        return hc_fail(HC_E_NOMEM, "component runs of a %dx%d mask", w, h);
      x = r->x1;
    }
    if (x < w && !comp_push(dst, y, x, w))
      return hc_fail(HC_E_NOMEM, "component runs of a %dx%d mask", w, h);
  }
  dst->row_start[h] = dst->n;
  return HC_OK;
}

static void comp_union(int *parent, int a, int b) {
  a = comp_find(parent, a);
  b = comp_find(parent, b);
  if (a < b)
    parent[b] = a;
  else if (b < a)
    parent[a] = b;
}

/* Joins runs of consecutive rows that touch: overlapping columns for
 * 4-connectivity, or overlapping after widening by one for 8. Runs of a row
 * are disjoint and sorted, so one merge-like walk per row pair suffices. */
static void comp_link(comp_set *s, int h, int eight) {
  for (int i = 0; i < s->n; i++)
    s->parent[i] = i;
  for (int y = 1; y < h; y++) {
    int i = s->row_start[y - 1], ie = s->row_start[y];
    int j = s->row_start[y], je = s->row_start[y + 1];
    while (i < ie && j < je) {
      const comp_run *a = &s->run[i], *b = &s->run[j];
      if (a->x0 < b->x1 + eight && b->x0 < a->x1 + eight)
        comp_union(s->parent, i, j);
      if (a->x1 < b->x1)
        i++;
      else
        j++;
    }
  }
}

/* Labels the runs in s and sums area and border contact per root. */
static hc_status comp_label(comp_set *s, int w, int h, int eight) {
  size_t n = (size_t)(s->n ? s->n : 1);
  free(s->parent);
  free(s->area);
  free(s->border);
  free(s->mark);
  s->parent = malloc(n * sizeof *s->parent);
  s->area = calloc(n, sizeof *s->area);
  s->border = calloc(n, 1);
  s->mark = calloc(n, 1);
  if (!s->parent || !s->area || !s->border || !s->mark)
    return hc_fail(HC_E_NOMEM, "component tables of a %dx%d mask", w, h);
  comp_link(s, h, eight);
  for (int i = 0; i < s->n; i++) {
    const comp_run *r = &s->run[i];
    int root = comp_find(s->parent, i);
    s->area[root] += r->x1 - r->x0;
    s->border[root] |= r->y == 0 || r->y == h - 1 || r->x0 == 0 || r->x1 == w;
  }
  return HC_OK;
}

/* Writes v over every run whose root is marked. */
static void comp_paint(hc_image *lab, comp_set *s, uint8_t v) {
  for (int i = 0; i < s->n; i++)
    if (s->mark[comp_find(s->parent, i)]) {
      const comp_run *r = &s->run[i];
      memset(hc_image_row(lab, r->y) + r->x0, v, (size_t)(r->x1 - r->x0));
    }
}

/* Marks (and paints over) the 8-connected foreground below min_area. */
static void remove_small(hc_image *lab, comp_set *s, int min_area) {
  for (int i = 0; i < s->n; i++)
    s->mark[i] = s->parent[i] == i && s->area[i] < min_area;
  comp_paint(lab, s, HC_BG);
}

static void fill_holes(hc_image *lab, comp_set *s, int hole_area) {
  for (int i = 0; i < s->n; i++)
    s->mark[i] = s->parent[i] == i && !s->border[i] && s->area[i] < hole_area;
  comp_paint(lab, s, HC_FG);
}

typedef struct {
  int area, root;
} comp_size;

/* Larger area first, then earlier in raster order (smaller root). */
static int by_area(const void *a, const void *b) {
  const comp_size *x = a, *y = b;
  if (x->area != y->area)
    return x->area > y->area ? -1 : 1;
  return (x->root > y->root) - (x->root < y->root);
}

/* Components already marked (removed) are no candidates. */
static hc_status keep_largest(hc_image *lab, comp_set *s, int keep) {
  int nroots = 0;
  comp_size *roots = malloc((size_t)(s->n ? s->n : 1) * sizeof *roots);
  if (!roots)
    return hc_fail(HC_E_NOMEM, "component list of %d runs", s->n);
  for (int i = 0; i < s->n; i++)
    if (s->parent[i] == i && !s->mark[i]) {
      roots[nroots++] = (comp_size){s->area[i], i};
      s->mark[i] = 1;
    }
  qsort(roots, (size_t)nroots, sizeof *roots, by_area);
  for (int k = 0; k < nroots && k < keep; k++)
    s->mark[roots[k].root] = 0;
  free(roots);
  comp_paint(lab, s, HC_BG);
  return HC_OK;
}

/* fg: the foreground runs (marks: removed); rest: the other pixels' runs
 * after removal (marks: filled). Without filling, keep_largest works on the
 * first labelling, whose removed components are still marked. */
static hc_status comp_steps(hc_image *lab, comp_set *fg, comp_set *rest,
                            const hc_morph_params *m) {
  int w = lab->width, h = lab->height;
  HC_TRY(comp_runs(lab, fg));
  HC_TRY(comp_label(fg, w, h, 1));
  /* An area test "< 1" never holds: those steps are no-ops. */
  if (m->min_area > 1)
    remove_small(lab, fg, m->min_area);
  if (m->hole_area > 1) {
    HC_TRY(comp_complement(fg, rest, w, h));
    HC_TRY(comp_label(rest, w, h, 0));
    fill_holes(lab, rest, m->hole_area);
    if (m->keep_largest > 0) {
      HC_TRY(comp_complement(rest, fg, w, h));
      HC_TRY(comp_label(fg, w, h, 1));
    }
  }
  if (m->keep_largest > 0)
    HC_TRY(keep_largest(lab, fg, m->keep_largest));
  return HC_OK;
}

hc_status hc_components_ref(hc_planes *p, const hc_morph_params *m) {
  if (m->min_area < 0 || m->hole_area < 0 || m->keep_largest < 0)
    return hc_fail(HC_E_INVAL, "component areas %d / %d / %d must be >= 0",
                   m->min_area, m->hole_area, m->keep_largest);
  if (p->width <= 0 || p->height <= 0)
    return hc_fail(HC_E_INVAL, "components of an empty %dx%d image", p->width,
                   p->height);
  if (m->min_area <= 1 && m->hole_area <= 1 && m->keep_largest <= 0)
    return HC_OK;
  comp_set fg = {0}, rest = {0};
  size_t rows = ((size_t)p->height + 1) * sizeof *fg.row_start;
  fg.row_start = malloc(rows);
  rest.row_start = malloc(rows);
  hc_status st = fg.row_start && rest.row_start
                     ? comp_steps(&p->label, &fg, &rest, m)
                     : hc_fail(HC_E_NOMEM, "component row tables");
  comp_free(&fg);
  comp_free(&rest);
  return st;
}

/* ---- stages ----------------------------------------------------------- */

static int morph_enabled(const hc_seg_config *c) { return c->morph.enabled; }
static hc_status morph_process(hc_planes *p, const hc_seg_config *c) {
  return hc_morph_ref(p, &c->morph);
}
static hc_status morph_process_cl(hc_planes *p, const hc_seg_config *c) {
  return hc_morph_cl(p, &c->morph);
}
static hc_status components_process(hc_planes *p, const hc_seg_config *c) {
  return hc_components_ref(p, &c->morph);
}

const hc_stage hc_stage_morph = {"morph", morph_enabled, morph_process,
                                 morph_process_cl};
const hc_stage hc_stage_components = {"components", morph_enabled,
                                      components_process, NULL};

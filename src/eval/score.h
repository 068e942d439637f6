/* Quality measures for foreground masks against ground truth, and the
 * file pairing behind hullcast-eval.
 *
 * Measures: TP/FP/FN/TN counts, precision, recall, F-measure, IoU, PWC,
 * FPR-S (CDnet), and the weighted false positives and negatives of the
 * studio paper, eq. 12: a wrong pixel u weighs w(u) = 1 / (1 + sum of S_v
 * over its 8-neighbourhood), S_v = 1 for a false positive when v is
 * foreground in the ground truth, for a false negative when v is
 * background there; neighbours outside the image count 0.
 *
 * Codes. Ground truth (CDnet): 85 (outside ROI) and 170 (unknown) are
 * ignored: neither counted nor, as neighbours in eq. 12, S_v = 1; 50
 * (shadow) is background (and feeds FPR-S); any other value is foreground
 * when >= 128. Prediction: foreground when >= 128 (255 foreground; our 50
 * shadow label, MOG2's 127 shadow and 0 are background).
 *
 * Ratios whose denominator is 0 (e.g. empty truth and empty prediction):
 * a quality ratio (precision, recall, F, IoU) is 1 when the frame has no
 * error (FP + FN = 0) and 0 otherwise; an error ratio (PWC, FPR-S) is 0. */
#ifndef HC_EVAL_SCORE_H
#define HC_EVAL_SCORE_H

#include <stddef.h>
#include <stdint.h>

#include "../core/image.h"
#include "../core/pattern.h"

/* Ground-truth codes that CDnet scoring ignores. */
enum { HC_GT_OUTSIDE_ROI = 85, HC_GT_UNKNOWN = 170 };

typedef enum hc_gt_class {
  HC_GT_CLASS_BG,
  HC_GT_CLASS_SHADOW, /* background that may be called foreground (FPR-S) */
  HC_GT_CLASS_FG,
  HC_GT_CLASS_IGNORE
} hc_gt_class;

hc_gt_class hc_score_gt_class(uint8_t v);
static inline int hc_score_pred_fg(uint8_t v) { return v >= 128; }

/* Counts of one frame, or summed over frames. */
typedef struct hc_score {
  uint64_t tp, fp, fn, tn;
  uint64_t ignored;   /* ground truth 85 or 170 */
  uint64_t shadow;    /* ground truth 50 */
  uint64_t shadow_fg; /* ... of those, predicted foreground (also in fp) */
  double wfp, wfn;    /* eq. 12 weighted sums */
} hc_score;

typedef struct hc_metrics {
  double precision, recall, f, iou;
  double pwc;   /* percentage of wrong classifications */
  double fpr_s; /* share of shadow pixels called foreground */
} hc_metrics;

/* Scores a 1-channel prediction against a 1-channel ground truth of the
 * same size (HC_E_SIZE otherwise). */
hc_status hc_score_frame(const hc_image *pred, const hc_image *gt,
                         hc_score *out);
/* Adds b into a (counts and weighted sums). */
void hc_score_add(hc_score *a, const hc_score *b);
void hc_metrics_from(const hc_score *c, hc_metrics *m);

/* Summary over frames: totals, metrics from the summed counts, and the
 * spread of the per-frame IoU and F. Frames that could not be scored are
 * only counted. */
typedef struct hc_summary {
  int scored, missing, size_mismatch, unreadable, empty;
  hc_score total;
  hc_metrics overall; /* from total, set by hc_summary_finish */
  double iou_sum, iou_min, iou_max, f_sum, f_min, f_max;
  /* Set by hc_summary_finish (0 when nothing was scored). */
  double iou_mean, f_mean, wfp_mean, wfn_mean, werr_mean;
} hc_summary;

void hc_summary_init(hc_summary *s);
void hc_summary_add(hc_summary *s, const hc_score *c);
void hc_summary_finish(hc_summary *s);

#define HC_EVAL_PATTERN_MAX HC_PATTERN_MAX
/* Splits "PRED_PATTERN:GT_PATTERN" (exactly one ':') and checks both. */
hc_status hc_map_parse(const char *arg, char pred[HC_EVAL_PATTERN_MAX],
                       char gt[HC_EVAL_PATTERN_MAX]);
/* Frame numbers are limited so that frame + offset fits an int. */
#define HC_EVAL_FRAME_MAX 1000000000
#define HC_EVAL_MAX_FRAMES 1000000 /* frames in one --range */
/* Parses "FIRST-LAST", 0 <= FIRST <= LAST <= HC_EVAL_FRAME_MAX. */
hc_status hc_range_parse(const char *arg, int *first, int *last);
/* Parses an offset, |K| <= HC_EVAL_FRAME_MAX. */
hc_status hc_offset_parse(const char *arg, int *offset);

/* One prediction / ground-truth pair. */
typedef struct hc_eval_pair {
  char *name; /* prediction file name (label) */
  int frame;  /* prediction frame number (when has_frame) */
  char *pred; /* paths */
  char *gt;
  int has_frame; /* 0 when paired by name (any frame number is valid) */
} hc_eval_pair;

typedef struct hc_eval_pairs {
  hc_eval_pair *v;
  size_t n;
  /* Files without a partner: by name both ways; by pattern without a
   * range, the ground truths no scanned prediction pairs with (a
   * prediction without truth is a pair, scored as missing). */
  size_t unmatched_pred, unmatched_gt;
  /* Scanned prediction names whose frame number lies outside
   * 0..HC_EVAL_FRAME_MAX: skipped (with a warning each). */
  size_t out_of_range;
} hc_eval_pairs;

void hc_eval_pairs_release(hc_eval_pairs *p);

/* Pairs files of identical stem (name without its last extension), sorted
 * by stem. Two files of one stem in the same directory are ambiguous
 * (HC_E_INVAL). Names are file names inside the directories. */
hc_status hc_pair_by_stem(const char *pred_dir, const char *const *pred_names,
                          size_t np, const char *gt_dir,
                          const char *const *gt_names, size_t ng,
                          hc_eval_pairs *out);
/* Pairs prediction frame n (pred_pattern) with ground-truth frame n +
 * offset (gt_pattern) for each of the given frames, in that order. */
hc_status hc_pair_by_pattern(const char *pred_dir, const char *pred_pattern,
                             const char *gt_dir, const char *gt_pattern,
                             int offset, const int *frames, size_t nframes,
                             hc_eval_pairs *out);
/* Frame numbers of the names that match pattern, ascending (malloc'd);
 * any int, negative ones included. */
hc_status hc_pattern_scan(const char *pattern, const char *const *names,
                          size_t n, int **frames, size_t *nframes);

/* Image files of a directory (known image extensions, no hidden files),
 * sorted; release with hc_names_release. */
hc_status hc_list_images(const char *dir, char ***names, size_t *n);
void hc_names_release(char **names, size_t n);

typedef struct hc_eval_spec {
  const char *pred_dir, *gt_dir;
  const char *pred_pattern, *gt_pattern; /* both NULL: pair by stem */
  int has_range, first, last;            /* else scan pred_dir */
  int offset;
} hc_eval_spec;

/* Pairs for a spec (by stem, or by pattern over the range or the frames
 * found in pred_dir). A pattern may hold directories: the literal ones
 * before the component with the %d are listed ("sub/in%d.png" scans
 * pred_dir/sub), the ones after it ("cam%d/m.png") are looked up per
 * frame. An empty result is not an error. */
hc_status hc_eval_pairs_build(const hc_eval_spec *spec, hc_eval_pairs *out);

typedef enum hc_eval_outcome {
  HC_EVAL_SCORED,
  HC_EVAL_MISSING,    /* a file of the pair does not exist */
  HC_EVAL_SIZE,       /* the two images differ in size */
  HC_EVAL_UNREADABLE, /* a file exists but is not a readable image */
  HC_EVAL_EMPTY,      /* read, but every ground-truth pixel is ignored (85,
                       * 170): nothing to score, kept out of the means */
} hc_eval_outcome;

/* Reads and scores one pair. A failure (not HC_OK) says which in
 * *outcome, with hc_last_error() naming the file(s). */
hc_status hc_eval_score_pair(const hc_eval_pair *p, hc_score *out,
                             hc_eval_outcome *outcome);
/* Counts a scored frame or a failure in the summary. */
void hc_summary_count(hc_summary *s, hc_eval_outcome o, const hc_score *c);

#endif

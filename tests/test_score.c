/* Quality measures (studio paper eq. 12, CDnet rules) and the pairing
 * logic of hullcast-eval: hand-worked masks, generated masks with fixed
 * seeds, and a temporary directory of generated PNGs. */
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../src/eval/score.h"
#include "../src/shim/opencv_shim.h"

/* Mask from rows of characters: '#' 255, '.' 0, 's' 50 (shadow),
 * 'o' 85 (outside ROI), 'u' 170 (unknown), 'm' 127 (MOG2 shadow). */
static void mask_from(hc_image *m, const char *const *rows, int h) {
  int w = (int)strlen(rows[0]);
  assert_int_equal(hc_image_new(m, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      const char *codes = ".#soum";
      static const uint8_t val[] = {0, 255, 50, 85, 170, 127};
      const char *c = strchr(codes, rows[y][x]);
      assert_non_null(c);
      *hc_image_px(m, x, y) = val[c - codes];
    }
}

static void score_rows(const char *const *pred, const char *const *gt, int h,
                       hc_score *s) {
  hc_image p, g;
  mask_from(&p, pred, h);
  mask_from(&g, gt, h);
  assert_int_equal(hc_score_frame(&p, &g, s), HC_OK);
  hc_image_release(&p);
  hc_image_release(&g);
}

static void assert_counts(const hc_score *s, uint64_t tp, uint64_t fp,
                          uint64_t fn, uint64_t tn) {
  assert_int_equal(s->tp, tp);
  assert_int_equal(s->fp, fp);
  assert_int_equal(s->fn, fn);
  assert_int_equal(s->tn, tn);
}

/* Eq. 12 for false positives: (3,1) touches the three true-foreground
 * pixels (2..4, 2): w = 1 / (1 + 3) = 1/4. (8,8) sits in a corner, its 3
 * in-image neighbours background, outside ones count 0: w = 1. */
static void test_eq12_false_positives(void **state) {
  (void)state;
  const char *gt[] = {".........", ".........", "..###....",
                      ".........", ".........", ".........",
                      ".........", ".........", "........."};
  const char *pr[] = {".........", "...#.....", "..###....",
                      ".........", ".........", ".........",
                      ".........", ".........", "........#"};
  hc_score s;
  score_rows(pr, gt, 9, &s);
  assert_counts(&s, 3, 2, 0, 76);
  assert_float_equal(s.wfp, 1.25, 1e-12);
  assert_float_equal(s.wfn, 0.0, 1e-12);
}

/* The mirror image for false negatives ("vice versa"): S_v = 1 where v is
 * background in the truth. (3,1) misses, next to the background run
 * (2..4, 2): 1/4; (8,8) misses amid foreground: 1. */
static void test_eq12_false_negatives(void **state) {
  (void)state;
  const char *gt[] = {"#########", "#########", "##...####",
                      "#########", "#########", "#########",
                      "#########", "#########", "#########"};
  const char *pr[] = {"#########", "###.#####", "##...####",
                      "#########", "#########", "#########",
                      "#########", "#########", "########."};
  hc_score s;
  score_rows(pr, gt, 9, &s);
  assert_counts(&s, 76, 0, 2, 3);
  assert_float_equal(s.wfn, 1.25, 1e-12);
  assert_float_equal(s.wfp, 0.0, 1e-12);
}

/* Ignored truth (170) is no evidence: the FP at (3,1) sees foreground at
 * (2,2) and (3,2) only: 1/3. A shadow (50) neighbour is background for a
 * FN: the FN (1,1) has shadow at (0,0), background at (0,1) and (0,2),
 * an ignored 85 at (2,0) and foreground elsewhere: 3 votes, w = 1/4. */
static void test_eq12_ignored_and_shadow_neighbours(void **state) {
  (void)state;
  const char *gt1[] = {".....", ".....", "..##u", "....."};
  const char *pr1[] = {".....", "...#.", "..##.", "....."};
  hc_score s;
  score_rows(pr1, gt1, 4, &s);
  assert_int_equal(s.ignored, 1);
  assert_counts(&s, 2, 1, 0, 16);
  assert_float_equal(s.wfp, 1.0 / 3.0, 1e-12);

  const char *gt2[] = {"s#o", ".##", ".##"};
  const char *pr2[] = {".#.", "#.#", "###"};
  score_rows(pr2, gt2, 3, &s);
  /* (0,1) and (0,2) are background predicted foreground: FPs. */
  assert_counts(&s, 4, 2, 1, 1);
  assert_int_equal(s.shadow, 1);
  assert_float_equal(s.wfn, 0.25, 1e-12);
  /* FP (0,1): truth fg at (1,0),(1,1),(1,2) -> 1/4; FP (0,2): fg at
   * (1,1),(1,2) -> 1/3. */
  assert_float_equal(s.wfp, 0.25 + 1.0 / 3.0, 1e-12);
}

/* A 37x23 checkerboard predicted inverted: every pixel wrong, and each
 * wrong pixel's opposite-class neighbours are its 4-neighbours in the
 * image. Interior 35*21 = 735 pixels: 1/5 each = 147; border non-corner
 * 2*35 + 2*21 = 112 pixels: 3 votes, 1/4 each = 28; 4 corners: 2 votes,
 * 1/3 each. Total 176 + 1/3. */
static void test_eq12_checkerboard_odd_size(void **state) {
  (void)state;
  int w = 37, h = 23;
  hc_image g, p;
  assert_int_equal(hc_image_new(&g, w, h, 1), HC_OK);
  assert_int_equal(hc_image_new(&p, w, h, 1), HC_OK);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      *hc_image_px(&g, x, y) = (x + y) % 2 ? HC_FG : HC_BG;
      *hc_image_px(&p, x, y) = (x + y) % 2 ? HC_BG : HC_FG;
    }
  hc_score s;
  assert_int_equal(hc_score_frame(&p, &g, &s), HC_OK);
  /* (x + y) even: 426 of 851 pixels are background (FP), 425 FN. */
  assert_counts(&s, 0, 426, 425, 0);
  assert_float_equal(s.wfp + s.wfn, 176.0 + 1.0 / 3.0, 1e-9);
  hc_metrics m;
  hc_metrics_from(&s, &m);
  assert_float_equal(m.iou, 0.0, 0.0);
  assert_float_equal(m.pwc, 100.0, 1e-12);
  hc_image_release(&g);
  hc_image_release(&p);
}

/* 1x1: no neighbours, so a single wrong pixel weighs 1. */
static void test_eq12_one_pixel(void **state) {
  (void)state;
  const char *bg[] = {"."}, *fg[] = {"#"};
  hc_score s;
  score_rows(fg, bg, 1, &s);
  assert_counts(&s, 0, 1, 0, 0);
  assert_float_equal(s.wfp, 1.0, 0.0);
  score_rows(bg, fg, 1, &s);
  assert_counts(&s, 0, 0, 1, 0);
  assert_float_equal(s.wfn, 1.0, 0.0);
}

/* Generated truth with every CDnet code, seed fixed; the prediction is the
 * truth's foreground: no errors whatever the layout. */
static void test_perfect_prediction(void **state) {
  (void)state;
  static const uint8_t codes[] = {0, 50, 85, 170, 255, 255};
  uint32_t seed = 4242;
  hc_image g, p;
  assert_int_equal(hc_image_new(&g, 37, 23, 1), HC_OK);
  assert_int_equal(hc_image_new(&p, 37, 23, 1), HC_OK);
  for (int y = 0; y < 23; y++)
    for (int x = 0; x < 37; x++) {
      uint8_t v = codes[tu_randi(&seed, 0, 5)];
      *hc_image_px(&g, x, y) = v;
      *hc_image_px(&p, x, y) =
          v == 255 ? 255 : (uint8_t)tu_randi(&seed, 0, 127);
    }
  hc_score s;
  assert_int_equal(hc_score_frame(&p, &g, &s), HC_OK);
  hc_metrics m;
  hc_metrics_from(&s, &m);
  assert_int_equal(s.fp + s.fn, 0);
  assert_int_equal(s.tp, tu_count(&g, 255));
  assert_int_equal(s.ignored, tu_count(&g, 85) + tu_count(&g, 170));
  assert_int_equal(s.shadow, tu_count(&g, 50));
  assert_int_equal(s.tp + s.tn + s.ignored, 37 * 23);
  assert_float_equal(m.iou, 1.0, 0.0);
  assert_float_equal(m.f, 1.0, 0.0);
  assert_float_equal(m.pwc, 0.0, 0.0);
  assert_float_equal(m.fpr_s, 0.0, 0.0);
  assert_float_equal(s.wfp + s.wfn, 0.0, 0.0);
  hc_image_release(&g);
  hc_image_release(&p);
}

static const char *hand_gt[] = {"###.", "##..", "....", "...."};
static const char *hand_pr[] = {"##..", "#...", "....", "...#"};

/* TP (0,0) (1,0) (0,1) = 3; FN (2,0) (1,1) = 2; FP (3,3) = 1; TN 10.
 * P = 3/4, R = 3/5, F = 2PR/(P+R) = 0.9/1.35 = 2/3, IoU = 3/6,
 * PWC = 100 * 3/16 = 18.75. Eq. 12: FP corner, 3 background neighbours:
 * 1; FN (2,0): background (3,0) (2,1) (3,1): 1/4; FN (1,1): background
 * (2,1) (0,2) (1,2) (2,2): 1/5. */
static void test_hand_counted_metrics(void **state) {
  (void)state;
  hc_score s;
  score_rows(hand_pr, hand_gt, 4, &s);
  assert_counts(&s, 3, 1, 2, 10);
  hc_metrics m;
  hc_metrics_from(&s, &m);
  assert_float_equal(m.precision, 0.75, 1e-12);
  assert_float_equal(m.recall, 0.6, 1e-12);
  assert_float_equal(m.f, 2.0 / 3.0, 1e-12);
  assert_float_equal(m.iou, 0.5, 1e-12);
  assert_float_equal(m.pwc, 18.75, 1e-12);
  assert_float_equal(s.wfp, 1.0, 1e-12);
  assert_float_equal(s.wfn, 0.45, 1e-12);
}

/* Truth 255 85 170 50 50 0 against prediction 255 255 0 255 0 0: the two
 * ignored pixels count nowhere; shadow called foreground is a FP (TP 1,
 * FP 1, TN 2), FPR-S = 1/2, PWC = 100 * 1/4. The FP's neighbours are 170
 * (ignored) and 50 (background): weight 1. */
static void test_cdnet_codes(void **state) {
  (void)state;
  const char *gt[] = {"#ouss."}, *pr[] = {"##.#.."};
  hc_score s;
  score_rows(pr, gt, 1, &s);
  assert_counts(&s, 1, 1, 0, 2);
  assert_int_equal(s.ignored, 2);
  assert_int_equal(s.shadow, 2);
  assert_int_equal(s.shadow_fg, 1);
  hc_metrics m;
  hc_metrics_from(&s, &m);
  assert_float_equal(m.fpr_s, 0.5, 1e-12);
  assert_float_equal(m.pwc, 25.0, 1e-12);
  assert_float_equal(m.precision, 0.5, 1e-12);
  assert_float_equal(m.recall, 1.0, 1e-12);
  assert_float_equal(s.wfp, 1.0, 1e-12);
  /* Prediction: >= 128 is foreground (our 50 and MOG2's 127 are not). */
  assert_false(hc_score_pred_fg(50));
  assert_false(hc_score_pred_fg(127));
  assert_true(hc_score_pred_fg(128));
  assert_true(hc_score_pred_fg(255));
  assert_int_equal(hc_score_gt_class(85), HC_GT_CLASS_IGNORE);
  assert_int_equal(hc_score_gt_class(170), HC_GT_CLASS_IGNORE);
  assert_int_equal(hc_score_gt_class(50), HC_GT_CLASS_SHADOW);
  assert_int_equal(hc_score_gt_class(200), HC_GT_CLASS_FG);
  assert_int_equal(hc_score_gt_class(100), HC_GT_CLASS_BG);
}

/* 0/0: quality ratios 1 without errors, else 0; error ratios 0. */
static void test_empty_cases(void **state) {
  (void)state;
  hc_score s;
  hc_metrics m;
  const char *empty[] = {"...", "..."}, *one[] = {"...", ".#."};
  score_rows(empty, empty, 2, &s);
  hc_metrics_from(&s, &m);
  assert_float_equal(m.precision + m.recall + m.f + m.iou, 4.0, 0.0);
  assert_float_equal(m.pwc + m.fpr_s, 0.0, 0.0);
  score_rows(one, empty, 2, &s); /* a FP on empty truth */
  hc_metrics_from(&s, &m);
  assert_float_equal(m.precision + m.recall + m.f + m.iou, 0.0, 0.0);
  score_rows(empty, one, 2, &s); /* an empty prediction missing one */
  hc_metrics_from(&s, &m);
  assert_float_equal(m.precision + m.recall + m.f + m.iou, 0.0, 0.0);
  const char *ign[] = {"ou", "uo"}, *any[] = {"#.", ".."}; /* nothing */
  score_rows(any, ign, 2, &s);
  hc_metrics_from(&s, &m);
  assert_int_equal(s.ignored, 4);
  assert_float_equal(m.iou, 1.0, 0.0);
  assert_float_equal(m.pwc, 0.0, 0.0);
}

/* Frame A perfect on the hand truth (TP 5, TN 11), frame B the hand case
 * (TP 3, FP 1, FN 2, TN 10). Summed: TP 8, FP 1, FN 2, TN 21: IoU 8/11,
 * P 8/9, R 8/10, PWC 300/32 = 9.375. Per frame IoU 1 and 1/2: mean 0.75;
 * F 1 and 2/3. Weighted per frame: FP (0+1)/2, FN (0+0.45)/2. */
static void test_summary(void **state) {
  (void)state;
  hc_score a, b;
  score_rows(hand_gt, hand_gt, 4, &a);
  score_rows(hand_pr, hand_gt, 4, &b);
  hc_summary s;
  hc_summary_init(&s);
  hc_summary_count(&s, HC_EVAL_SCORED, &a);
  hc_summary_count(&s, HC_EVAL_MISSING, NULL);
  hc_summary_count(&s, HC_EVAL_SCORED, &b);
  hc_summary_count(&s, HC_EVAL_SIZE, NULL);
  hc_summary_finish(&s);
  assert_int_equal(s.scored, 2);
  assert_int_equal(s.missing, 1);
  assert_int_equal(s.size_mismatch, 1);
  assert_int_equal(s.unreadable, 0);
  assert_counts(&s.total, 8, 1, 2, 21);
  assert_float_equal(s.overall.iou, 8.0 / 11.0, 1e-12);
  assert_float_equal(s.overall.precision, 8.0 / 9.0, 1e-12);
  assert_float_equal(s.overall.recall, 0.8, 1e-12);
  assert_float_equal(s.overall.pwc, 9.375, 1e-12);
  assert_float_equal(s.iou_mean, 0.75, 1e-12);
  assert_float_equal(s.iou_min, 0.5, 1e-12);
  assert_float_equal(s.iou_max, 1.0, 1e-12);
  assert_float_equal(s.f_mean, 5.0 / 6.0, 1e-12);
  assert_float_equal(s.f_min, 2.0 / 3.0, 1e-12);
  assert_float_equal(s.wfp_mean, 0.5, 1e-12);
  assert_float_equal(s.wfn_mean, 0.225, 1e-12);
  assert_float_equal(s.werr_mean, 0.725, 1e-12);
}

/* A ground truth all 85 (CDnet's unscored frames) beside a hand case: the
 * pair reads fine but has nothing to score, so the summary's means are
 * those of the hand case alone (IoU 1/2, F 2/3, wFP 1 per frame), not
 * pulled up by a perfect 0/0 frame. */
static void test_all_ignored_frame_not_scored(void **state) {
  (void)state;
  const char *tmp = getenv("TMPDIR");
  char root[256], pp[300], pg[300], hp[300], hg[300];
  snprintf(root, sizeof root, "%s/hc_empty_XXXXXX", tmp ? tmp : "/tmp");
  assert_non_null(mkdtemp(root));
  hc_image a, b, out85;
  mask_from(&a, hand_pr, 4);
  mask_from(&b, hand_gt, 4);
  assert_int_equal(hc_image_new(&out85, 4, 4, 1), HC_OK);
  memset(out85.data, 85, out85.stride * 4);
  snprintf(pp, sizeof pp, "%s/p1.png", root);
  snprintf(pg, sizeof pg, "%s/g1.png", root);
  snprintf(hp, sizeof hp, "%s/p2.png", root);
  snprintf(hg, sizeof hg, "%s/g2.png", root);
  assert_int_equal(hc_imwrite(pp, &a), HC_OK);
  assert_int_equal(hc_imwrite(pg, &out85), HC_OK);
  assert_int_equal(hc_imwrite(hp, &a), HC_OK);
  assert_int_equal(hc_imwrite(hg, &b), HC_OK);
  hc_eval_pair pairs[2] = {{"p1", 1, pp, pg, 1}, {"p2", 2, hp, hg, 1}};
  hc_summary s;
  hc_summary_init(&s);
  hc_eval_outcome o[2];
  for (int i = 0; i < 2; i++) {
    hc_score c;
    assert_int_equal(hc_eval_score_pair(&pairs[i], &c, &o[i]), HC_OK);
    hc_summary_count(&s, o[i], &c);
  }
  hc_summary_finish(&s);
  assert_int_equal(o[0], HC_EVAL_EMPTY);
  assert_int_equal(o[1], HC_EVAL_SCORED);
  assert_int_equal(s.scored, 1);
  assert_int_equal(s.empty, 1);
  assert_float_equal(s.iou_mean, 0.5, 1e-12);
  assert_float_equal(s.f_mean, 2.0 / 3.0, 1e-12);
  assert_float_equal(s.wfp_mean, 1.0, 1e-12);
  unlink(pp), unlink(pg), unlink(hp), unlink(hg);
  rmdir(root);
  hc_image_release(&a);
  hc_image_release(&b);
  hc_image_release(&out85);
}

static void test_bad_frames_rejected(void **state) {
  (void)state;
  hc_image a, b, c;
  hc_score s;
  assert_int_equal(hc_image_new(&a, 8, 6, 1), HC_OK);
  assert_int_equal(hc_image_new(&b, 9, 6, 1), HC_OK);
  assert_int_equal(hc_image_new(&c, 8, 6, 3), HC_OK);
  assert_int_equal(hc_score_frame(&a, &b, &s), HC_E_SIZE);
  assert_non_null(strstr(hc_last_error(), "8x6"));
  assert_non_null(strstr(hc_last_error(), "9x6"));
  assert_int_equal(hc_score_frame(&a, &c, &s), HC_E_INVAL);
  assert_int_equal(hc_score_frame(NULL, &a, &s), HC_E_INVAL);
  hc_image_release(&a);
  hc_image_release(&b);
  hc_image_release(&c);
}

static void assert_format(const char *pat, int n, const char *want) {
  char buf[300];
  assert_int_equal(hc_pattern_format(pat, n, buf, sizeof buf), HC_OK);
  assert_string_equal(buf, want);
}

static void test_pattern_expansion(void **state) {
  (void)state;
  assert_format("in%06d.png", 470, "in000470.png");
  assert_format("gt%06d.png", 1100, "gt001100.png");
  assert_format("lkB_%05d.png", 1, "lkB_00001.png");
  assert_format("lkB_000%d_segmented.png", 12, "lkB_00012_segmented.png");
  assert_format("100%%_%d.png", 7, "100%_7.png");
  assert_format("f%-3d.png", 7, "f7  .png");
  char small[6];
  assert_int_equal(hc_pattern_format("in%06d.png", 1, small, sizeof small),
                   HC_E_INVAL);
}

static void test_pattern_rejected(void **state) {
  (void)state;
  const char *bad[] = {"in.png",    "",        "a%d_%d.png", "%s.png",
                       "%06ld.png", "a%d%",    "%x.png",     "%n%d",
                       "%100d.png", "%%d.png", "%*d.png",    "a%.123d"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    assert_int_equal(hc_pattern_check(bad[i]), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "a%.123d"));
  assert_int_equal(hc_pattern_check(NULL), HC_E_INVAL);
  char buf[32];
  assert_int_equal(hc_pattern_format("%s", 1, buf, sizeof buf), HC_E_INVAL);
  assert_int_equal(hc_pattern_check("%%%d%%"), HC_OK);
  /* printf writes no digit for 0 at precision 0: frame 0 of "in%.d.png"
   * would be "in.png", which matches no frame back. */
  const char *zero[] = {"in%.d.png", "in%0.0d.png", "in%5.00d"};
  for (size_t i = 0; i < sizeof zero / sizeof zero[0]; i++) {
    assert_int_equal(hc_pattern_check(zero[i]), HC_E_INVAL);
    assert_non_null(strstr(hc_last_error(), "precision 0"));
  }
  assert_int_equal(hc_pattern_format("in%.1d.png", 0, buf, sizeof buf), HC_OK);
  assert_string_equal(buf, "in0.png");
}

static void test_pattern_match(void **state) {
  (void)state;
  int n = -5;
  assert_true(hc_pattern_match("in%06d.png", "in000470.png", &n));
  assert_int_equal(n, 470);
  assert_false(hc_pattern_match("in%06d.png", "in470.png", &n));
  assert_false(hc_pattern_match("in%06d.png", "in0000470.png", &n));
  assert_false(hc_pattern_match("in%06d.png", "in000470.jpg", &n));
  assert_false(hc_pattern_match("in%06d.png", "in00047x.png", &n));
  assert_false(hc_pattern_match("in%06d.png", "in.png", &n));
  assert_true(hc_pattern_match("lkB_000%d_segmented.png",
                               "lkB_00010_segmented.png", &n));
  assert_int_equal(n, 10);
  assert_true(hc_pattern_match("lkB_000%d_segmented.png",
                               "lkB_0000_segmented.png", &n));
  assert_int_equal(n, 0);
  assert_true(hc_pattern_match("%d", "-12", &n));
  assert_int_equal(n, -12);
  /* The widest pattern allowed (99) matches back too. */
  char wide[128];
  assert_int_equal(hc_pattern_format("f%099d", 470, wide, sizeof wide), HC_OK);
  assert_true(hc_pattern_match("f%099d", wide, &n));
  assert_int_equal(n, 470);
  /* The longest pattern with the longest conversion (sign and 99 digits):
   * its 349-character names match back too (the check's own expansion
   * had room for 319). */
  char lng[HC_PATTERN_MAX], name[HC_PATTERN_NAME_MAX];
  memset(lng, 'a', 249);
  strcpy(lng + 249, "%+.99d");
  assert_int_equal(strlen(lng), HC_PATTERN_MAX - 1);
  assert_int_equal(hc_pattern_format(lng, -470, name, sizeof name), HC_OK);
  assert_int_equal(strlen(name), 349);
  assert_true(hc_pattern_match(lng, name, &n));
  assert_int_equal(n, -470);
  assert_false(hc_pattern_match("%d%d", "12", &n));
}

static void test_map_range_offset_parse(void **state) {
  (void)state;
  char a[HC_EVAL_PATTERN_MAX], b[HC_EVAL_PATTERN_MAX];
  assert_int_equal(hc_map_parse("in%06d.png:gt%06d.png", a, b), HC_OK);
  assert_string_equal(a, "in%06d.png");
  assert_string_equal(b, "gt%06d.png");
  assert_int_equal(hc_map_parse("in%06d.png", a, b), HC_E_INVAL);
  assert_int_equal(hc_map_parse("a%d:b%d:c%d", a, b), HC_E_INVAL);
  assert_int_equal(hc_map_parse("in%06d.png:gt.png", a, b), HC_E_INVAL);
  assert_int_equal(hc_map_parse(":gt%d.png", a, b), HC_E_INVAL);
  int f = 0, l = 0, k = 0;
  assert_int_equal(hc_range_parse("470-1100", &f, &l), HC_OK);
  assert_int_equal(f, 470);
  assert_int_equal(l, 1100);
  assert_int_equal(hc_range_parse("0-0", &f, &l), HC_OK);
  const char *bad[] = {"5-3",  "abc",       "1-", "-5",
                       "1-2x", "0-2000000", "",   "12345678901-12345678902"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    assert_int_equal(hc_range_parse(bad[i], &f, &l), HC_E_INVAL);
  assert_int_equal(hc_offset_parse("-1", &k), HC_OK);
  assert_int_equal(k, -1);
  assert_int_equal(hc_offset_parse("+3", &k), HC_OK);
  assert_int_equal(k, 3);
  assert_int_equal(hc_offset_parse("x", &k), HC_E_INVAL);
  assert_int_equal(hc_offset_parse("", &k), HC_E_INVAL);
  assert_int_equal(hc_offset_parse("2x", &k), HC_E_INVAL);
  assert_int_equal(hc_offset_parse("99999999999", &k), HC_E_INVAL);
}

/* The Tsinghua layout: image n (two digits) belongs to mask n - 1 (no
 * padding): offset -1. */
static void test_pair_by_pattern_offset(void **state) {
  (void)state;
  const int frames[] = {1, 10, 20};
  hc_eval_pairs p;
  assert_int_equal(hc_pair_by_pattern("img", "lkB_000%02d.png", "seg/",
                                      "lkB_000%d_segmented.png", -1, frames, 3,
                                      &p),
                   HC_OK);
  assert_int_equal(p.n, 3);
  assert_string_equal(p.v[0].pred, "img/lkB_00001.png");
  assert_string_equal(p.v[0].gt, "seg/lkB_0000_segmented.png");
  assert_string_equal(p.v[1].pred, "img/lkB_00010.png");
  assert_string_equal(p.v[1].gt, "seg/lkB_0009_segmented.png");
  assert_string_equal(p.v[2].gt, "seg/lkB_00019_segmented.png");
  assert_string_equal(p.v[2].name, "lkB_00020.png");
  assert_int_equal(p.v[2].frame, 20);
  hc_eval_pairs_release(&p);
  assert_int_equal(hc_pair_by_pattern("a", "in%06d.png", "b", "gt%06d.png", 0,
                                      frames, 1, &p),
                   HC_OK);
  assert_string_equal(p.v[0].gt, "b/gt000001.png");
  hc_eval_pairs_release(&p);
  const int minus[] = {-1}; /* a frame number, not "paired by name" */
  assert_int_equal(
      hc_pair_by_pattern("a", "in%d.png", "b", "gt%d.png", 0, minus, 1, &p),
      HC_OK);
  assert_true(p.v[0].has_frame);
  assert_int_equal(p.v[0].frame, -1);
  hc_eval_pairs_release(&p);
  assert_int_equal(
      hc_pair_by_pattern("a", "in.png", "b", "gt%d.png", 0, frames, 1, &p),
      HC_E_INVAL);
}

static void test_pattern_scan(void **state) {
  (void)state;
  const char *names[] = {"in000471.png", "readme.txt",   "in000470.png",
                         "in12.png",     "gt000470.png", "in000009.png"};
  int *f = NULL;
  size_t n = 0;
  assert_int_equal(hc_pattern_scan("in%06d.png", names, 6, &f, &n), HC_OK);
  assert_int_equal(n, 3);
  assert_int_equal(f[0], 9);
  assert_int_equal(f[1], 470);
  assert_int_equal(f[2], 471);
  free(f);
}

/* Same stem, extensions free; sorted by stem ("a" before "a-b" although
 * "a-b.png" < "a.png" as names). */
static void test_pair_by_stem(void **state) {
  (void)state;
  const char *pred[] = {"b.png", "a.png", "c.png", "x.jpg", "a-b.png"};
  const char *gt[] = {"a-b.bmp", "a.png", "b.jpg", "d.png"};
  hc_eval_pairs p;
  assert_int_equal(hc_pair_by_stem("p", pred, 5, "g/", gt, 4, &p), HC_OK);
  assert_int_equal(p.n, 3);
  assert_string_equal(p.v[0].pred, "p/a.png");
  assert_string_equal(p.v[0].gt, "g/a.png");
  assert_string_equal(p.v[1].gt, "g/a-b.bmp");
  assert_string_equal(p.v[2].pred, "p/b.png");
  assert_string_equal(p.v[2].gt, "g/b.jpg");
  assert_int_equal(p.v[2].has_frame, 0);
  assert_int_equal(p.unmatched_pred, 2);
  assert_int_equal(p.unmatched_gt, 1);
  hc_eval_pairs_release(&p);
  const char *dup[] = {"a.png", "a.jpg"};
  assert_int_equal(hc_pair_by_stem("p", dup, 2, "g", gt, 4, &p), HC_E_INVAL);
  assert_non_null(strstr(hc_last_error(), "same stem"));
  assert_int_equal(hc_pair_by_stem("p", gt, 4, "g", dup, 2, &p), HC_E_INVAL);
  assert_int_equal(hc_pair_by_stem("p", NULL, 0, "g", gt, 4, &p), HC_OK);
  assert_int_equal(p.n, 0);
  assert_int_equal(p.unmatched_gt, 4);
  hc_eval_pairs_release(&p);
}

/* ---- a temporary directory of generated PNGs ---- */

typedef struct tmp_tree {
  char root[256], pred[300], gt[300];
} tmp_tree;

static void write_mask(const char *dir, const char *name, int w, int h,
                       int fg_x0) {
  hc_image m;
  char path[600];
  assert_int_equal(hc_image_new(&m, w, h, 1), HC_OK);
  tu_rect(&m, fg_x0, 1, w, h - 1, 255, 0, 0);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  assert_int_equal(hc_imwrite(path, &m), HC_OK);
  hc_image_release(&m);
}

static void write_text(const char *dir, const char *name) {
  char path[600];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  tu_write_text(path, "not an image\n");
}

static void remove_files(const char *dir, const char *const *names, int n) {
  char path[600];
  for (int i = 0; i < n; i++) {
    snprintf(path, sizeof path, "%s/%s", dir, names[i]);
    unlink(path);
  }
  rmdir(dir);
}

static const char *pred_files[] = {"in000001.png",  "in000002.png",
                                   "in000003.png",  "in000005.png",
                                   ".in000006.png", "notes.txt"};
static const char *gt_files[] = {"gt000001.png", "gt000002.png", "gt000003.png",
                                 "gt000004.png", "gt000005.png"};

/* Frames 1, 2 fine (prediction shifted by one column in 2); 3 of another
 * size; 4 without prediction; 5 a text file named .png. */
static void make_tree(tmp_tree *t) {
  const char *tmp = getenv("TMPDIR");
  snprintf(t->root, sizeof t->root, "%s/hc_score_XXXXXX", tmp ? tmp : "/tmp");
  assert_non_null(mkdtemp(t->root));
  snprintf(t->pred, sizeof t->pred, "%s/pred", t->root);
  snprintf(t->gt, sizeof t->gt, "%s/gt", t->root);
  assert_int_equal(mkdir(t->pred, 0700), 0);
  assert_int_equal(mkdir(t->gt, 0700), 0);
  write_mask(t->pred, "in000001.png", 8, 6, 4);
  write_mask(t->pred, "in000002.png", 8, 6, 3);
  write_mask(t->pred, "in000003.png", 9, 6, 4);
  write_text(t->pred, "in000005.png");
  write_mask(t->pred, ".in000006.png", 8, 6, 4);
  write_text(t->pred, "notes.txt");
  for (int i = 0; i < 5; i++)
    write_mask(t->gt, gt_files[i], 8, 6, 4);
}

static void drop_tree(tmp_tree *t) {
  remove_files(t->pred, pred_files, 6);
  remove_files(t->gt, gt_files, 5);
  rmdir(t->root);
}

static void score_all(const hc_eval_pairs *p, hc_summary *s,
                      hc_eval_outcome *out) {
  hc_summary_init(s);
  for (size_t i = 0; i < p->n; i++) {
    hc_score c;
    hc_status st = hc_eval_score_pair(&p->v[i], &c, &out[i]);
    assert_int_equal(st == HC_OK,
                     out[i] == HC_EVAL_SCORED || out[i] == HC_EVAL_EMPTY);
    if (out[i] == HC_EVAL_SIZE)
      assert_non_null(strstr(hc_last_error(), p->v[i].gt));
    if (out[i] == HC_EVAL_MISSING)
      assert_non_null(strstr(hc_last_error(), p->v[i].pred));
    hc_summary_count(s, out[i], &c);
  }
  hc_summary_finish(s);
}

static void test_tree_range(void **state) {
  (void)state;
  tmp_tree t;
  make_tree(&t);
  hc_eval_spec sp = {t.pred, t.gt, "in%06d.png", "gt%06d.png", 1, 1, 5, 0};
  hc_eval_pairs p;
  assert_int_equal(hc_eval_pairs_build(&sp, &p), HC_OK);
  assert_int_equal(p.n, 5);
  hc_eval_outcome out[5];
  hc_summary s;
  score_all(&p, &s, out);
  assert_int_equal(out[0], HC_EVAL_SCORED);
  assert_int_equal(out[1], HC_EVAL_SCORED);
  assert_int_equal(out[2], HC_EVAL_SIZE);
  assert_int_equal(out[3], HC_EVAL_MISSING);
  assert_int_equal(out[4], HC_EVAL_UNREADABLE);
  assert_int_equal(s.scored, 2);
  /* Truth columns 4..7 of rows 1..4: 16 px; frame 2 adds column 3: 4 FP. */
  assert_counts(&s.total, 32, 4, 0, 60);
  assert_float_equal(s.iou_min, 0.8, 1e-12);
  hc_eval_pairs_release(&p);
  /* Offset +1: prediction 1 against truth 2, ..., 4 against 5. */
  sp.last = 4;
  sp.offset = 1;
  assert_int_equal(hc_eval_pairs_build(&sp, &p), HC_OK);
  score_all(&p, &s, out);
  assert_int_equal(s.scored, 2); /* 1-2, 2-3 */
  assert_int_equal(s.size_mismatch, 1);
  assert_int_equal(s.missing, 1);
  hc_eval_pairs_release(&p);
  drop_tree(&t);
}

static void test_tree_scan_and_stem(void **state) {
  (void)state;
  tmp_tree t;
  make_tree(&t);
  char **names;
  size_t n;
  assert_int_equal(hc_list_images(t.pred, &names, &n), HC_OK);
  assert_int_equal(n, 4); /* no hidden file, no .txt */
  assert_string_equal(names[0], "in000001.png");
  assert_string_equal(names[3], "in000005.png");
  hc_names_release(names, n);
  hc_eval_spec sp = {t.pred, t.gt, "in%06d.png", "gt%06d.png", 0, 0, 0, 0};
  hc_eval_pairs p;
  assert_int_equal(hc_eval_pairs_build(&sp, &p), HC_OK);
  assert_int_equal(p.n, 4);
  assert_int_equal(p.v[3].frame, 5);
  assert_int_equal(p.unmatched_gt, 1); /* gt000004.png */
  hc_eval_pairs_release(&p);
  sp.offset = -1; /* 0 1 2 4 against truth 1..5: 3 and 5 left */
  assert_int_equal(hc_eval_pairs_build(&sp, &p), HC_OK);
  assert_int_equal(p.unmatched_gt, 2);
  hc_eval_pairs_release(&p);
  /* By stem: in* and gt* never meet. */
  hc_eval_spec st = {t.pred, t.gt, NULL, NULL, 0, 0, 0, 0};
  assert_int_equal(hc_eval_pairs_build(&st, &p), HC_OK);
  assert_int_equal(p.n, 0);
  assert_int_equal(p.unmatched_pred, 4);
  assert_int_equal(p.unmatched_gt, 5);
  hc_eval_pairs_release(&p);
  hc_eval_spec same = {t.gt, t.gt, NULL, NULL, 0, 0, 0, 0};
  assert_int_equal(hc_eval_pairs_build(&same, &p), HC_OK);
  assert_int_equal(p.n, 5);
  hc_eval_pairs_release(&p);
  drop_tree(&t);
  hc_eval_spec gone = {t.pred, t.gt, NULL, NULL, 0, 0, 0, 0};
  assert_int_equal(hc_eval_pairs_build(&gone, &p), HC_E_IO);
  assert_non_null(strstr(hc_last_error(), t.pred));
}

/* Empty folders list as nothing (no sort of a NULL array) and pair up to
 * no pairs in every mode. */
static void test_empty_folders(void **state) {
  (void)state;
  char root[] = "/tmp/hc_score_empty_XXXXXX", a[64], b[64];
  assert_non_null(mkdtemp(root));
  snprintf(a, sizeof a, "%s/p", root);
  snprintf(b, sizeof b, "%s/g", root);
  assert_int_equal(mkdir(a, 0700), 0);
  assert_int_equal(mkdir(b, 0700), 0);
  char **names = NULL;
  size_t n = 1;
  assert_int_equal(hc_list_images(a, &names, &n), HC_OK);
  assert_int_equal(n, 0);
  hc_names_release(names, n);
  hc_eval_spec stem = {a, b, NULL, NULL, 0, 0, 0, 0};
  hc_eval_spec scan = {a, b, "in%d.png", "gt%d.png", 0, 0, 0, 0};
  hc_eval_pairs p;
  assert_int_equal(hc_eval_pairs_build(&stem, &p), HC_OK);
  assert_int_equal(p.n, 0);
  hc_eval_pairs_release(&p);
  assert_int_equal(hc_eval_pairs_build(&scan, &p), HC_OK);
  assert_int_equal(p.n, 0);
  hc_eval_pairs_release(&p);
  rmdir(a);
  rmdir(b);
  rmdir(root);
}

/* Scanning: names whose numbers are out of range (2147483647 would
 * overflow with the offset, -1 is no frame) are skipped and counted, not
 * fatal; a pattern's directories are scanned as well, before the %d
 * component (listed) and after it (looked up). */
static void test_scan_strays_and_dirs(void **state) {
  (void)state;
  char root[] = "/tmp/hc_score_scan_XXXXXX", d[5][96];
  const char *sub[] = {"p", "g", "p/sub", "p/cam7", "g/cam8"};
  assert_non_null(mkdtemp(root));
  for (int i = 0; i < 5; i++) {
    snprintf(d[i], sizeof d[i], "%s/%s", root, sub[i]);
    assert_int_equal(mkdir(d[i], 0700), 0);
  }
  write_mask(d[0], "in000001.png", 8, 6, 4);
  write_mask(d[0], "in2147483647.png", 8, 6, 4);
  write_mask(d[0], "in-00001.png", 8, 6, 4);
  write_mask(d[1], "gt000002.png", 8, 6, 4);
  write_mask(d[2], "in000004.png", 8, 6, 4);
  write_mask(d[3], "m.png", 8, 6, 4);
  write_mask(d[4], "m.png", 8, 6, 4);
  hc_eval_spec sp = {d[0], d[1], "in%06d.png", "gt%06d.png", 0, 0, 0, 1};
  hc_eval_pairs p;
  assert_int_equal(hc_eval_pairs_build(&sp, &p), HC_OK);
  assert_int_equal(p.n, 1);
  assert_int_equal(p.out_of_range, 2);
  assert_true(p.v[0].has_frame);
  assert_int_equal(p.v[0].frame, 1);
  assert_int_equal(p.unmatched_gt, 0);
  hc_eval_pairs_release(&p);
  sp.pred_pattern = "sub/in%06d.png";
  sp.offset = -2;
  assert_int_equal(hc_eval_pairs_build(&sp, &p), HC_OK);
  assert_int_equal(p.n, 1);
  assert_string_equal(p.v[0].name, "sub/in000004.png");
  assert_int_equal(p.unmatched_gt, 0);
  hc_eval_pairs_release(&p);
  hc_eval_spec cam = {root, d[1], "p/cam%d/m.png", "cam%d/m.png", 0, 0, 0, 1};
  assert_int_equal(hc_eval_pairs_build(&cam, &p), HC_OK);
  assert_int_equal(p.n, 1);
  assert_int_equal(p.v[0].frame, 7);
  assert_int_equal(p.unmatched_gt, 0); /* cam8: the pair of cam7 */
  hc_eval_pairs_release(&p);
  cam.offset = 0;
  assert_int_equal(hc_eval_pairs_build(&cam, &p), HC_OK);
  assert_int_equal(p.unmatched_gt, 1);
  hc_eval_pairs_release(&p);
  tu_rm_rf(root);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_eq12_false_positives),
      cmocka_unit_test(test_eq12_false_negatives),
      cmocka_unit_test(test_eq12_ignored_and_shadow_neighbours),
      cmocka_unit_test(test_eq12_checkerboard_odd_size),
      cmocka_unit_test(test_eq12_one_pixel),
      cmocka_unit_test(test_perfect_prediction),
      cmocka_unit_test(test_hand_counted_metrics),
      cmocka_unit_test(test_cdnet_codes),
      cmocka_unit_test(test_empty_cases),
      cmocka_unit_test(test_summary),
      cmocka_unit_test(test_all_ignored_frame_not_scored),
      cmocka_unit_test(test_bad_frames_rejected),
      cmocka_unit_test(test_pattern_expansion),
      cmocka_unit_test(test_pattern_rejected),
      cmocka_unit_test(test_pattern_match),
      cmocka_unit_test(test_map_range_offset_parse),
      cmocka_unit_test(test_pair_by_pattern_offset),
      cmocka_unit_test(test_pattern_scan),
      cmocka_unit_test(test_pair_by_stem),
      cmocka_unit_test(test_tree_range),
      cmocka_unit_test(test_tree_scan_and_stem),
      cmocka_unit_test(test_empty_folders),
      cmocka_unit_test(test_scan_strays_and_dirs),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}

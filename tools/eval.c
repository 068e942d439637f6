/* hullcast-eval: scores predicted masks against ground truth (measures and
 * pairing in src/eval/score.h). Prints a table for people or JSON. */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "../src/core/json.h"
#include "../src/core/log.h"
#include "../src/eval/score.h"

enum { EXIT_OK = 0, EXIT_NOTHING = 1, EXIT_USAGE = 2 };

static const char usage_text[] =
    "usage: hullcast-eval [--json] [--per-frame] [--map PRED:GT]\n"
    "                     [--range FIRST-LAST] [--offset K] PRED_DIR GT_DIR\n"
    "\n"
    "Scores predicted masks (foreground: value >= 128) against ground truth\n"
    "(CDnet codes: 85 and 170 ignored, 50 shadow counted as background,\n"
    "other values foreground when >= 128).\n"
    "\n"
    "  --map PRED:GT     pair by printf-style patterns with one %d each,\n"
    "                    e.g. 'in%06d.png:gt%06d.png'; frames from --range,\n"
    "                    else every PRED_DIR name matching PRED (frame\n"
    "                    numbers 0..1000000000; others are skipped) and\n"
    "                    GT_DIR names matching GT count as without partner\n"
    "                    when no prediction pairs with them; patterns may\n"
    "                    hold folders ('sub/in%d.png', 'cam%d/m.png')\n"
    "  --range A-B       frames A..B (with --map); missing files are counted\n"
    "  --offset K        prediction frame n pairs with ground truth n+K\n"
    "  --per-frame       table row per frame (JSON always lists frames)\n"
    "  --json            one JSON object {\"frames\": [...], \"summary\": "
    "{...}}\n"
    "  --help            this text\n"
    "Without --map, files with the same stem in both directories pair up.\n"
    "\n"
    "Measures: TP FP FN TN, precision, recall, F, IoU = TP/(TP+FP+FN),\n"
    "PWC = 100 (FP+FN)/all, FPR-S = shadow called foreground / shadow, and\n"
    "the weighted FP/FN of the studio paper (eq. 12). A 0/0 quality ratio is\n"
    "1 for a frame without errors, else 0; a 0/0 error ratio is 0.\n"
    "\n"
    "Examples:\n"
    "  hullcast-eval --map 'in%06d.png:gt%06d.png' --range 470-1100 out gt\n"
    "  hullcast-eval --map 'lkB_000%02d.png:lkB_000%d_segmented.png' \\\n"
    "                --offset -1 out lkB_segmented\n"
    "\n"
    "Exit status: 0 scored, 1 no frame could be scored, 2 bad usage.\n";

typedef struct opts {
  int json, per_frame;
  char pred_pat[HC_EVAL_PATTERN_MAX], gt_pat[HC_EVAL_PATTERN_MAX];
  int has_map, has_offset;
  hc_eval_spec spec;
} opts;

static int usage_error(const char *msg) {
  fprintf(stderr, "hullcast-eval: %s\n(try --help)\n", msg);
  return EXIT_USAGE;
}

static const struct option longs[] = {{"json", no_argument, NULL, 'j'},
                                      {"per-frame", no_argument, NULL, 'p'},
                                      {"map", required_argument, NULL, 'm'},
                                      {"range", required_argument, NULL, 'r'},
                                      {"offset", required_argument, NULL, 'o'},
                                      {"help", no_argument, NULL, 'h'},
                                      {NULL, 0, NULL, 0}};

/* getopt's ':' and '?' (with a leading ':' it prints nothing itself):
 * for a long option, optopt is the value of a known one, 0 otherwise
 * (short options are all unknown). */
static int option_error(int c, const char *arg) {
  char msg[320];
  int known = optopt && !strncmp(arg, "--", 2);
  snprintf(msg, sizeof msg, "unknown option '%.256s'", arg);
  for (const struct option *l = longs; known && l->name; l++)
    if (l->val == optopt)
      snprintf(msg, sizeof msg, "--%s %s", l->name,
               c == ':' ? "needs an argument" : "takes no argument");
  return usage_error(msg);
}

/* Applies one option; returns -1 to go on, else the exit status. */
static int apply_option(int c, opts *o, const char *arg) {
  hc_status s = HC_OK;
  switch (c) {
  case 'j':
    o->json = 1;
    break;
  case 'p':
    o->per_frame = 1;
    break;
  case 'h':
    fputs(usage_text, stdout);
    return EXIT_OK;
  case 'm':
    s = hc_map_parse(optarg, o->pred_pat, o->gt_pat);
    o->has_map = 1;
    break;
  case 'r':
    s = hc_range_parse(optarg, &o->spec.first, &o->spec.last);
    o->spec.has_range = 1;
    break;
  case 'o':
    s = hc_offset_parse(optarg, &o->spec.offset);
    o->has_offset = 1;
    break;
  default:
    return option_error(c, arg);
  }
  return s == HC_OK ? -1 : usage_error(hc_last_error());
}

/* Parses argv into o; returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, opts *o) {
  memset(o, 0, sizeof *o);
  int c, rc;
  while ((c = getopt_long(argc, argv, ":", longs, NULL)) != -1)
    if ((rc = apply_option(c, o, argv[optind - 1])) >= 0)
      return rc;
  if (argc - optind != 2)
    return usage_error("need PRED_DIR and GT_DIR");
  if ((o->spec.has_range || o->has_offset) && !o->has_map)
    return usage_error("--range and --offset need --map");
  o->spec.pred_dir = argv[optind];
  o->spec.gt_dir = argv[optind + 1];
  o->spec.pred_pattern = o->has_map ? o->pred_pat : NULL;
  o->spec.gt_pattern = o->has_map ? o->gt_pat : NULL;
  return -1;
}

/* JSON string with the escapes RFC 8259 requires. */
static const char *outcome_name(hc_eval_outcome o) {
  switch (o) {
  case HC_EVAL_SCORED:
    return "ok";
  case HC_EVAL_MISSING:
    return "missing";
  case HC_EVAL_SIZE:
    return "size_mismatch";
  case HC_EVAL_UNREADABLE:
    return "unreadable";
  case HC_EVAL_EMPTY:
    return "nothing_to_score";
  }
  return "unknown";
}

typedef unsigned long long ull;

/* Metrics are null where nothing was scored. */
static void json_counts(const hc_score *c, const hc_metrics *m) {
  printf("\"tp\": %llu, \"fp\": %llu, \"fn\": %llu, \"tn\": %llu, "
         "\"ignored\": %llu, \"shadow\": %llu, \"shadow_fg\": %llu, ",
         (ull)c->tp, (ull)c->fp, (ull)c->fn, (ull)c->tn, (ull)c->ignored,
         (ull)c->shadow, (ull)c->shadow_fg);
  if (!m) {
    printf("\"precision\": null, \"recall\": null, \"f\": null, "
           "\"iou\": null, \"pwc\": null, \"fpr_s\": null, ");
  } else {
    printf("\"precision\": %.9g, \"recall\": %.9g, \"f\": %.9g, "
           "\"iou\": %.9g, \"pwc\": %.9g, \"fpr_s\": %.9g, ",
           m->precision, m->recall, m->f, m->iou, m->pwc, m->fpr_s);
  }
  printf("\"wfp\": %.9g, \"wfn\": %.9g", c->wfp, c->wfn);
}

static void json_frame(const hc_eval_pair *p, hc_eval_outcome o,
                       const hc_score *c, int first) {
  printf("%s\n  {\"name\": ", first ? "" : ",");
  hc_json_str(stdout, p->name);
  if (p->has_frame)
    printf(", \"frame\": %d", p->frame);
  else
    printf(", \"frame\": null");
  printf(", \"pred\": ");
  hc_json_str(stdout, p->pred);
  printf(", \"gt\": ");
  hc_json_str(stdout, p->gt);
  printf(", \"status\": \"%s\", ", outcome_name(o));
  if (o == HC_EVAL_SCORED) {
    hc_metrics m;
    hc_metrics_from(c, &m);
    json_counts(c, &m);
  } else if (o == HC_EVAL_EMPTY) {
    json_counts(c, NULL);
  } else {
    printf("\"error\": ");
    hc_json_str(stdout, hc_last_error());
  }
  putchar('}');
}

static void json_summary(const hc_summary *s, const hc_eval_pairs *pairs) {
  printf("\n],\n\"summary\": {\"pairs\": %zu, \"frames_scored\": %d, "
         "\"missing\": %d, \"size_mismatch\": %d, \"unreadable\": %d, "
         "\"nothing_to_score\": %d, \"unmatched_pred\": %zu, "
         "\"unmatched_gt\": %zu, \"out_of_range\": %zu, ",
         pairs->n, s->scored, s->missing, s->size_mismatch, s->unreadable,
         s->empty, pairs->unmatched_pred, pairs->unmatched_gt,
         pairs->out_of_range);
  json_counts(&s->total, s->scored ? &s->overall : NULL);
  if (!s->scored) {
    printf(", \"iou_mean\": null, \"iou_min\": null, \"iou_max\": null, "
           "\"f_mean\": null, \"f_min\": null, \"f_max\": null, "
           "\"wfp_mean\": null, \"wfn_mean\": null, \"werr_mean\": null}}\n");
    return;
  }
  printf(", \"iou_mean\": %.9g, \"iou_min\": %.9g, \"iou_max\": %.9g, "
         "\"f_mean\": %.9g, \"f_min\": %.9g, \"f_max\": %.9g, "
         "\"wfp_mean\": %.9g, \"wfn_mean\": %.9g, \"werr_mean\": %.9g}}\n",
         s->iou_mean, s->iou_min, s->iou_max, s->f_mean, s->f_min, s->f_max,
         s->wfp_mean, s->wfn_mean, s->werr_mean);
}

static void table_header(void) {
  printf("%-28s %9s %9s %9s %10s %7s %7s %7s %7s %7s %10s %10s\n", "frame",
         "TP", "FP", "FN", "TN", "prec", "recall", "F", "IoU", "PWC", "wFP",
         "wFN");
}

static void table_row(const char *name, const hc_score *c) {
  hc_metrics m;
  hc_metrics_from(c, &m);
  printf("%-28s %9llu %9llu %9llu %10llu %7.4f %7.4f %7.4f %7.4f %7.3f "
         "%10.2f %10.2f\n",
         name, (ull)c->tp, (ull)c->fp, (ull)c->fn, (ull)c->tn, m.precision,
         m.recall, m.f, m.iou, m.pwc, c->wfp, c->wfn);
}

static void table_summary(const hc_summary *s, const hc_eval_pairs *pairs) {
  const hc_score *t = &s->total;
  const hc_metrics *m = &s->overall;
  if (!pairs->n)
    printf("nothing scored: no pairs");
  else
    printf("frames scored %d; missing %d, size mismatch %d, unreadable %d",
           s->scored, s->missing, s->size_mismatch, s->unreadable);
  if (s->empty)
    printf(", nothing to score (all 85/170) %d", s->empty);
  if (pairs->unmatched_pred || pairs->unmatched_gt)
    printf("; without partner: %zu predictions, %zu ground truths",
           pairs->unmatched_pred, pairs->unmatched_gt);
  if (pairs->out_of_range)
    printf("; %zu names skipped (frame number outside 0..%d)",
           pairs->out_of_range, HC_EVAL_FRAME_MAX);
  putchar('\n');
  if (!s->scored)
    return;
  printf("pixels        TP %llu  FP %llu  FN %llu  TN %llu  ignored %llu"
         "  shadow %llu (called foreground %llu)\n",
         (ull)t->tp, (ull)t->fp, (ull)t->fn, (ull)t->tn, (ull)t->ignored,
         (ull)t->shadow, (ull)t->shadow_fg);
  printf("summed counts precision %.4f  recall %.4f  F %.4f  IoU %.4f"
         "  PWC %.3f  FPR-S %.4f\n",
         m->precision, m->recall, m->f, m->iou, m->pwc, m->fpr_s);
  printf("per frame     IoU mean %.4f min %.4f max %.4f;"
         "  F mean %.4f min %.4f max %.4f\n",
         s->iou_mean, s->iou_min, s->iou_max, s->f_mean, s->f_min, s->f_max);
  printf("eq. 12        weighted FP %.2f  FN %.2f  FP+FN %.2f;"
         "  per frame FP %.2f  FN %.2f  FP+FN %.2f\n",
         t->wfp, t->wfn, t->wfp + t->wfn, s->wfp_mean, s->wfn_mean,
         s->werr_mean);
}

static void run(const opts *o, const hc_eval_pairs *pairs, hc_summary *sum) {
  if (o->json)
    printf("{\"frames\": [");
  else if (o->per_frame)
    table_header();
  for (size_t i = 0; i < pairs->n; i++) {
    const hc_eval_pair *p = &pairs->v[i];
    hc_score c;
    hc_eval_outcome out;
    if (hc_eval_score_pair(p, &c, &out) != HC_OK)
      hc_warn("skipped: %s", hc_last_error());
    hc_summary_count(sum, out, &c);
    if (o->json)
      json_frame(p, out, &c, i == 0);
    else if (o->per_frame && out == HC_EVAL_SCORED)
      table_row(p->name, &c);
    else if (o->per_frame && out == HC_EVAL_EMPTY)
      printf("%-28s nothing to score: every ground-truth pixel is 85 or 170\n",
             p->name);
  }
  hc_summary_finish(sum);
  if (o->json)
    json_summary(sum, pairs);
  else
    table_summary(sum, pairs);
}

static int tool_main(int argc, char **argv) {
  hc_log_set_program("hullcast-eval");
  opts o;
  int rc = parse_args(argc, argv, &o);
  if (rc >= 0)
    return rc;
  hc_eval_pairs pairs;
  if (hc_eval_pairs_build(&o.spec, &pairs) != HC_OK) {
    hc_error("%s", hc_last_error());
    return EXIT_NOTHING;
  }
  hc_summary sum;
  hc_summary_init(&sum);
  run(&o, &pairs, &sum);
  size_t npairs = pairs.n;
  hc_eval_pairs_release(&pairs);
  if (npairs == 0) {
    hc_error("nothing scored: no prediction and ground truth pair up in %s "
             "and %s",
             o.spec.pred_dir, o.spec.gt_dir);
    return EXIT_NOTHING;
  }
  if (sum.scored == 0) {
    hc_error("no frame could be scored");
    return EXIT_NOTHING;
  }
  return EXIT_OK;
}

/* What the tool printed must have reached stdout (a full disk, a closed
 * pipe): lost output is exit status 1. */
int main(int argc, char **argv) {
  return hc_stdout_status(tool_main(argc, argv));
}

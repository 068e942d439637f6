#include "options.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

typedef enum { K_FLOAT, K_INT, K_GREEN, K_SHADOW, K_SIDE, K_SET0, K_SET1 } kind;

typedef struct {
  hc_seg_option pub;
  kind k;
  size_t offset; /* into hc_seg_config */
} row;

#define F(n, f, h)                                                             \
  { {n, 1, h}, K_FLOAT, offsetof(hc_seg_config, f) }
#define I(n, f, h)                                                             \
  { {n, 1, h}, K_INT, offsetof(hc_seg_config, f) }
#define S0(n, f, h)                                                            \
  { {n, 0, h}, K_SET0, offsetof(hc_seg_config, f) }
#define S1(n, f, h)                                                            \
  { {n, 0, h}, K_SET1, offsetof(hc_seg_config, f) }
static const row rows[] = {
    {{"green", 1, "green filter: agf, bgf or none"}, K_GREEN, 0},
    {{"shadow", 1, "shadow model: rgb, hsv, c1c2c3, nrgb or none"},
     K_SHADOW,
     0},
    S1("shadow-label", shadow_label, "keep removed shadow as 50 in the mask"),
    S0("no-bgsub", bgsub.enabled, "switch background subtraction off"),
    S0("no-ground", ground.enabled, "switch the ground region off"),
    S0("no-morph", morph.enabled,
       "switch morphological clean-up and components off"),
    S0("shadow-anywhere", shadow.inside_ground,
       "look for shadow outside the ground region too"),
    F("bg-weight", bgsub.brightness_weight, "bgsub brightness-term weight"),
    F("bg-k", bgsub.k, "bgsub outlier rule: median + k * 1.4826 * MAD"),
    F("bg-min", bgsub.min_threshold, "bgsub floor on the threshold"),
    F("bg-dark", bgsub.dark_weight, "bgsub: angle weight m/(m+this); 0 off"),
    F("tau1", green.tau1, "BGF eq. 1: G - R > tau1"),
    F("tau2", green.tau2, "BGF eq. 1: G - B > tau2"),
    F("alpha1", green.alpha1, "AGF eq. 3 bound on G/R"),
    F("alpha2", green.alpha2, "AGF eq. 3 bound on G/B"),
    F("agf-t", green.t, "AGF eq. 4 tolerance t"),
    I("seed-x", ground.seed_x, "ground seed x (-1: bottom-centre)"),
    I("seed-y", ground.seed_y, "ground seed y (-1: bottom-centre)"),
    F("ground-step-hue", ground.step_hue, "ground growing: hue step (deg)"),
    F("ground-step-sat", ground.step_sat, "ground growing: saturation step"),
    F("ground-step-val", ground.step_val, "ground growing: value step"),
    F("ground-seed-hue", ground.seed_hue, "ground: hue distance to seed"),
    F("ground-seed-sat", ground.seed_sat, "ground: saturation distance"),
    F("ground-seed-val", ground.seed_val, "ground: value distance"),
    F("sat-for-hue", ground.sat_for_hue, "ground: min saturation for hue"),
    F("shadow-dark", shadow.dark, "pixels darker than this are never shadow"),
    F("tau-C", shadow.tau_C, "rgb eq. 7 threshold"),
    F("ratio-lo", shadow.ratio_lo, "lowest shadow factor c^k"),
    F("ratio-hi", shadow.ratio_hi, "rgb: mean c^k must stay below this"),
    F("beta1", shadow.beta1, "hsv eq. 8 lower V ratio"),
    F("beta2", shadow.beta2, "hsv eq. 8 upper V ratio"),
    F("tau-S", shadow.tau_S, "hsv eq. 8 saturation threshold"),
    F("tau-H", shadow.tau_H, "hsv eq. 8 hue threshold (deg)"),
    F("tau-cand", shadow.tau_cand, "eq. 9 candidate bound"),
    F("tau-c1c2c3", shadow.tau_c1c2c3, "eq. 10 threshold (rad)"),
    F("tau-r", shadow.tau_r, "nrgb eq. 11 threshold on r"),
    F("tau-b", shadow.tau_b, "nrgb eq. 11 threshold on b"),
    I("shadow-reach", shadow.reach,
      "shadow only within N px of the blob edge (0: off)"),
    I("shadow-reach-top", shadow.reach_top,
      "edge band reach at the top row, growing to --shadow-reach at the "
      "bottom (-1: constant)"),
    I("shadow-gap", shadow.gap,
      "edge band: background runs this long end a blob"),
    {{"shadow-side", 1, "shadow side: down (default), up, left, right"},
     K_SIDE,
     0},
    I("open", morph.open_radius, "opening radius (0: off)"),
    I("close", morph.close_radius, "closing radius (0: off)"),
    I("hole-area", morph.hole_area, "fill holes smaller than this"),
    I("min-area", morph.min_area, "remove blobs smaller than this"),
    I("keep-largest", morph.keep_largest, "keep N largest blobs (0: all)"),
    F("edge-alpha", edge.alpha,
      "outline pixels: foreground when alpha > this (0: off)"),
    I("edge-window", edge.window, "edge: solid-foreground square radius"),
    F("edge-contrast", edge.contrast, "edge: least |F - B| to decide on"),
    F("key-ratio", cleanplate.key_ratio, "clean plate: G > ratio*max(R,B)"),
    F("key-min-g", cleanplate.key_min_g, "clean plate: minimum G of screen"),
    I("key-grow", cleanplate.grow, "clean plate: grow actor area by px"),
};
#define NROWS ((int)(sizeof rows / sizeof rows[0]))

static hc_seg_option table[NROWS];

int hc_seg_options(const hc_seg_option **opts) {
  for (int i = 0; i < NROWS; i++)
    table[i] = rows[i].pub;
  *opts = table;
  return NROWS;
}

int hc_seg_option_find(const char *name) {
  for (int i = 0; i < NROWS; i++)
    if (!strcmp(rows[i].pub.name, name))
      return i;
  return -1;
}

static int mode(const char *s, const char *const *names, int n) {
  for (int i = 0; i < n; i++)
    if (!strcmp(s, names[i]))
      return i;
  return -1;
}

static hc_status number(const row *r, const char *s, void *dst) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || end == s || *end)
    return hc_fail(HC_E_INVAL, "--%s: bad number '%s'", r->pub.name, s);
  if (r->k == K_INT) {
    if (!(v >= INT_MIN && v <= INT_MAX) || v != floor(v))
      return hc_fail(HC_E_INVAL,
                     "--%s: '%s' is not a whole number in the int range",
                     r->pub.name, s);
    *(int *)dst = (int)v;
  } else {
    *(float *)dst = (float)v;
  }
  return HC_OK;
}

hc_status hc_seg_option_apply(hc_seg_config *cfg, int i, const char *value) {
  static const char *const green[] = {"none", "bgf", "agf"};
  static const char *const shadow[] = {"none", "rgb", "hsv", "c1c2c3", "nrgb"};
  static const char *const side[] = {"down", "up", "left", "right"};
  if (i < 0 || i >= NROWS)
    return hc_fail(HC_E_INVAL, "not a segmentation option");
  const row *r = &rows[i];
  void *dst = (char *)cfg + r->offset;
  if (r->pub.has_arg && !value)
    return hc_fail(HC_E_INVAL, "--%s needs a value", r->pub.name);
  int m;
  switch (r->k) {
  case K_GREEN:
    if ((m = mode(value, green, 3)) < 0)
      return hc_fail(HC_E_INVAL, "unknown green mode '%s' (agf, bgf, none)",
                     value);
    cfg->green.mode = (hc_green_mode)m;
    return HC_OK;
  case K_SHADOW:
    if ((m = mode(value, shadow, 5)) < 0)
      return hc_fail(HC_E_INVAL,
                     "unknown shadow model '%s' (rgb, hsv, c1c2c3, nrgb, none)",
                     value);
    cfg->shadow.model = (hc_shadow_model)m;
    return HC_OK;
  case K_SIDE:
    if ((m = mode(value, side, 4)) < 0)
      return hc_fail(HC_E_INVAL,
                     "unknown shadow side '%s' (down, up, left, right)", value);
    cfg->shadow.side = (hc_shadow_side)m;
    return HC_OK;
  case K_SET0:
  case K_SET1:
    *(int *)dst = r->k == K_SET1;
    return HC_OK;
  default:
    return number(r, value, dst);
  }
}

void hc_seg_options_usage(FILE *to) {
  hc_seg_config d;
  hc_seg_config_defaults(&d);
  for (int i = 0; i < NROWS; i++) {
    const row *r = &rows[i];
    const void *p = (const char *)&d + r->offset;
    if (r->k == K_FLOAT)
      fprintf(to, "  --%-18s %-44s (default %g)\n", r->pub.name, r->pub.help,
              (double)*(const float *)p);
    else if (r->k == K_INT)
      fprintf(to, "  --%-18s %-44s (default %d)\n", r->pub.name, r->pub.help,
              *(const int *)p);
    else
      fprintf(to, "  --%-18s %s\n", r->pub.name, r->pub.help);
  }
}

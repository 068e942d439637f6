#include "config.h"

#include "../../kernels/shared.h"
#include "cleanplate.h"
#include "edge.h"
#include "green.h"
#include "ground.h"
#include "shadow.h"

void hc_seg_config_defaults(hc_seg_config *cfg) {
  *cfg = (hc_seg_config){
      .bgsub = {.enabled = 1,
                .brightness_weight = 0.5f,
                .k = 4.0f,
                .min_threshold = 0.06f,
                .dark_weight = 40.0f},
      .green = {.mode = HC_GREEN_AGF,
                .tau1 = 20,
                .tau2 = 20,
                .alpha1 = 1.1f,
                .alpha2 = 1.1f,
                .t = 0.25f},
      .ground = {.enabled = 1,
                 .seed_x = -1,
                 .seed_y = -1,
                 .step_hue = 6,
                 .step_sat = 0.06f,
                 .step_val = 10,
                 .seed_hue = 30,
                 .seed_sat = 0.35f,
                 .seed_val = 110,
                 .sat_for_hue = 0.12f},
      .shadow = {.model = HC_SHADOW_RGB,
                 .inside_ground = 1,
                 .dark = 25,
                 .tau_C = 0.08f,
                 .ratio_lo = 0.25f,
                 .ratio_hi = 1.0f,
                 .beta1 = 0.3f,
                 .beta2 = 0.95f,
                 .tau_S = 0.15f,
                 .tau_H = 20,
                 .tau_cand = 0.9f,
                 .tau_c1c2c3 = 0.06f,
                 .tau_r = 0.03f,
                 .tau_b = 0.03f,
                 .reach = 0,
                 .reach_top = -1,
                 .gap = 8,
                 .side = HC_SHADOW_SIDE_DOWN},
      .morph = {.enabled = 1,
                .open_radius = 1,
                .close_radius = 1,
                .hole_area = 400,
                .min_area = 200,
                .keep_largest = 0},
      .edge = {.alpha = 0, .window = 3, .contrast = 40},
      .cleanplate = {.key_ratio = 1.12f, .key_min_g = 30, .grow = 4},
      .shadow_label = 0,
  };
}

#define CHECK(cond, ...)                                                       \
  do {                                                                         \
    if (!(cond))                                                               \
      return hc_fail(HC_E_INVAL, __VA_ARGS__);                                 \
  } while (0)

hc_status hc_seg_config_validate(const hc_seg_config *c) {
  CHECK(c->bgsub.brightness_weight >= 0 && c->bgsub.brightness_weight <= 10,
        "bgsub brightness weight %g outside 0..10", c->bgsub.brightness_weight);
  CHECK(c->bgsub.k > 0 && c->bgsub.k <= 100, "bgsub k %g outside (0, 100]",
        c->bgsub.k);
  CHECK(c->bgsub.dark_weight >= 0 && c->bgsub.dark_weight <= 1000,
        "bgsub dark weight %g outside 0..1000", c->bgsub.dark_weight);
  CHECK(c->bgsub.min_threshold >= 0 && c->bgsub.min_threshold < 2,
        "bgsub min threshold %g outside [0, 2)", c->bgsub.min_threshold);
  HC_TRY(hc_green_check(&c->green));
  HC_TRY(hc_ground_check(&c->ground));
  HC_TRY(hc_shadow_validate(&c->shadow));
  CHECK(c->morph.open_radius >= 0 && c->morph.open_radius <= 15 &&
            c->morph.close_radius >= 0 && c->morph.close_radius <= 15,
        "morphology radius outside 0..15");
  CHECK(c->morph.hole_area >= 0 && c->morph.min_area >= 0 &&
            c->morph.keep_largest >= 0,
        "morphology areas must be >= 0");
  HC_TRY(hc_edge_check(&c->edge));
  HC_TRY(hc_cleanplate_check(&c->cleanplate));
  return HC_OK;
}

/* Parameters of every segmentation stage, with documented defaults.
 * Colour values are on the 0..255 scale of the 8-bit inputs. */
#ifndef HC_SEG_CONFIG_H
#define HC_SEG_CONFIG_H

/* Background subtraction in the spherical colour representation.
 * d = sin(angle(F, B)) * m / (m + dark_weight) + w_b * | |F| - |B| | /
 * (|B| + 16) per pixel, m = min(|F|, |B|) (dark colours have no reliable
 * direction); the
 * threshold is median(d) + k * 1.4826 * MAD(d) from a histogram, never
 * below min_threshold. */
typedef struct hc_bgsub_params {
  int enabled;             /* 1 */
  float brightness_weight; /* w_b, 0.5 */
  float k;                 /* MAD multiplier, 4 */
  float min_threshold;     /* floor on the threshold, 0.06 */
  float dark_weight; /* angle counts m / (m + this), m = darker norm; 40 */
} hc_bgsub_params;

typedef enum { HC_GREEN_NONE, HC_GREEN_BGF, HC_GREEN_AGF } hc_green_mode;

/* Green filtering: removes green background pixels left in the mask. */
typedef struct hc_green_params {
  hc_green_mode mode; /* agf */
  float tau1, tau2;   /* eq. 1: G-R > tau1 and G-B > tau2; 20, 20 */
  float alpha1;       /* eq. 3 bound on G/R factors; 1.1 */
  float alpha2;       /* eq. 3 bound on G/B factors; 1.1 */
  float t;            /* eq. 4 tolerance; 0.25 */
} hc_green_params;

/* Ground region: seeded region growing in HSV on the plate, once per camera.
 * A pixel joins when it is HSV-close to a neighbour already in the region
 * (step tolerances) and to the seed's 5x5 mean colour (seed tolerances). Hue
 * counts only where both saturations exceed sat_for_hue. */
typedef struct hc_ground_params {
  int enabled;        /* 1 */
  int seed_x, seed_y; /* -1: bottom-centre (x = w/2, y = h - 1 - h/20) */
  float step_hue;     /* degrees, 6 */
  float step_sat;     /* 0..1, 0.06 */
  float step_val;     /* 0..255, 10 */
  float seed_hue;     /* degrees, 30 */
  float seed_sat;     /* 0..1, 0.35 */
  float seed_val;     /* 0..255, 110 */
  float sat_for_hue;  /* 0.12 */
} hc_ground_params;

typedef enum {
  HC_SHADOW_NONE,
  HC_SHADOW_RGB,    /* eq. 7, 5x5 shadow factors */
  HC_SHADOW_HSV,    /* eq. 8 */
  HC_SHADOW_C1C2C3, /* eqs. 9-10, 5x5 */
  HC_SHADOW_NRGB    /* eqs. 9 and 11 */
} hc_shadow_model;

/* The image side on which the objects' cast shadows lie (away from the
 * sun). */
typedef enum {
  HC_SHADOW_SIDE_DOWN,
  HC_SHADOW_SIDE_UP,
  HC_SHADOW_SIDE_LEFT,
  HC_SHADOW_SIDE_RIGHT
} hc_shadow_side;

/* Cast-shadow removal: foreground pixels inside the ground region whose
 * colour fits the model become HC_SHADOW. Pixels darker than `dark`
 * (max channel of the frame) are never called shadow. */
typedef struct hc_shadow_params {
  hc_shadow_model model; /* rgb */
  int inside_ground;     /* 1: only inside the ground region */
  float dark;            /* 25 */
  float tau_C;           /* eq. 7, 0.08 */
  float ratio_lo;        /* rgb, eq. 9: shadow factor c^k lower bound, 0.25 */
  float ratio_hi;        /* rgb: upper bound of the mean c^k, 1 (paper) */
  float beta1, beta2;    /* eq. 8 V ratio bounds, 0.3, 0.95 */
  float tau_S;           /* eq. 8 saturation rise, 0.15 */
  float tau_H;           /* eq. 8 hue difference (degrees), 20 */
  float tau_cand;        /* eq. 9 candidate bound on c^k, 0.9 */
  float tau_c1c2c3;      /* eq. 10 (radians), 0.06 */
  float tau_r, tau_b;    /* eq. 11, 0.03, 0.03 */
  /* Edge band: a shadow pixel stays shadow only when it lies at most
   * `reach` pixels (counting itself) from the blob's edge on the shadow
   * side, the edge being the end of a run of at least `gap` background
   * pixels (shorter runs are holes in the blob); 0 switches the test off.
   * Cast shadows are a band along the blob's shadow side; dark car parts
   * (windows, paint) lie deeper inside the blob. */
  int reach; /* 0 (off) */
  /* The band's reach at the top row, growing linearly to `reach` at the
   * bottom row: seen from above a ground plane, objects and their shadows
   * grow towards the image bottom. -1: `reach` on every row. */
  int reach_top;       /* -1 */
  int gap;             /* 8 */
  hc_shadow_side side; /* down */
} hc_shadow_params;

/* Morphological clean-up (OpenCL + reference) and component filtering
 * (CPU: connected components do not map onto per-pixel kernels). */
typedef struct hc_morph_params {
  int enabled;      /* 1 */
  int open_radius;  /* square structuring element radius, 1 */
  int close_radius; /* 1 */
  int hole_area;    /* background holes smaller than this become fg, 400 */
  int min_area;     /* fg components smaller than this are removed, 200 */
  int keep_largest; /* keep only the N largest components; 0 keeps all */
} hc_morph_params;

/* Edge refinement (edge.h): outline pixels decided again by their alpha
 * against the plate and the solid foreground nearby. */
typedef struct hc_edge_params {
  float alpha;    /* foreground when a > alpha; 0 switches it off (0) */
  int window;     /* solid-foreground square radius, 1..8 (3) */
  float contrast; /* least |F - B| to decide on, 0..255 (40) */
} hc_edge_params;

/* Estimated clean plate: key the screen colour, fill the keyed-out area
 * from the surrounding screen pixels (push-pull pyramid). */
typedef struct hc_cleanplate_params {
  float key_ratio; /* screen when G > key_ratio * max(R, B); 1.12 */
  float key_min_g; /* and G >= key_min_g; 30 */
  int grow;        /* dilate the non-screen area by this many px; 4 */
} hc_cleanplate_params;

typedef struct hc_seg_config {
  hc_bgsub_params bgsub;
  hc_green_params green;
  hc_ground_params ground;
  hc_shadow_params shadow;
  hc_morph_params morph;
  hc_edge_params edge;
  hc_cleanplate_params cleanplate;
  int shadow_label; /* keep HC_SHADOW (50) in the output mask */
} hc_seg_config;

/* The documented defaults above. */
void hc_seg_config_defaults(hc_seg_config *cfg);
/* Rejects absurd values with a message naming the parameter. */
#include "../core/status.h"
hc_status hc_seg_config_validate(const hc_seg_config *cfg);

#endif

/* The articulated figure: 16 capsules and ellipsoids (pelvis, torso, neck,
 * head, arms, hands, legs, feet) posed from a walk phase and an arm-raise
 * angle, dressed in one of a few outfits (incl. the hard cases: a dark
 * outfit and a greenish shirt in front of green screens). */
#ifndef HC_SYNTH_FIGURE_H
#define HC_SYNTH_FIGURE_H

#include "prim.h"

typedef enum {
  HC_PART_PELVIS,
  HC_PART_TORSO,
  HC_PART_NECK,
  HC_PART_HEAD,
  HC_PART_UARM_L,
  HC_PART_LARM_L,
  HC_PART_HAND_L,
  HC_PART_UARM_R,
  HC_PART_LARM_R,
  HC_PART_HAND_R,
  HC_PART_ULEG_L,
  HC_PART_LLEG_L,
  HC_PART_FOOT_L,
  HC_PART_ULEG_R,
  HC_PART_LLEG_R,
  HC_PART_FOOT_R,
  HC_PART_COUNT
} hc_part;

typedef enum {
  HC_OUTFIT_DEFAULT,  /* red shirt, blue trousers */
  HC_OUTFIT_DARK,     /* near-black: weak contrast to shadows */
  HC_OUTFIT_GREENISH, /* greenish shirt: near the screen's hue */
  HC_OUTFIT_BRIGHT,   /* white shirt, beige trousers: shows the spill */
  HC_OUTFIT_COUNT
} hc_outfit;

typedef enum { HC_MOTION_WALK, HC_MOTION_ARMS, HC_MOTION_COUNT } hc_motion;

typedef struct hc_figure_pose {
  float root[3];    /* ground point under the pelvis */
  float heading;    /* facing azimuth, radians from +x towards +y */
  float height;     /* standing height in metres (top of the head) */
  float walk_phase; /* radians; the gait cycle */
  float walk;       /* 0: standing, 1: full gait amplitude */
  float arm_raise;  /* sideways arm elevation, radians (0: arms down) */
} hc_figure_pose;

/* Writes HC_PART_COUNT primitives for the pose, lifted so that the lowest
 * point stands 2 mm above the floor. */
void hc_figure_build(const hc_figure_pose *pose, hc_outfit outfit, int owner,
                     hc_prim out[HC_PART_COUNT]);

/* Studio motions over time t (seconds): a walk on a circle of 0.7 m around
 * the centre, or arms raised and lowered every 3 s while standing. */
void hc_figure_studio_pose(hc_motion m, double t, float height,
                           hc_figure_pose *pose);

const char *hc_outfit_name(int outfit);
const char *hc_motion_name(int motion);
/* Name -> value, -1 when unknown. */
int hc_outfit_parse(const char *name);
int hc_motion_parse(const char *name);

#endif

/* Sizes and codes that host code and kernels must agree on, defined once:
 * the host includes this file, and scripts/embed_kernels.sh puts it first
 * in the kernel source. Plain macros, valid C and OpenCL C. */
#ifndef HC_KERNELS_SHARED_H
#define HC_KERNELS_SHARED_H

/* Mask codes (CDnet convention, DESIGN.md "Formats"). */
#define HC_LABEL_BG 0
#define HC_LABEL_SHADOW 50
#define HC_LABEL_FG 255

/* Pixels per work-item along a row; device planes pad rows to a multiple. */
#define HC_PPW 8

/* bgsub: difference bins (bin = floor(d * 512), d in [0, 2)); the robust
 * statistics use every step-th row, step from hc_bgsub_row_step. */
#define HC_BGSUB_BINS 1024
/* bgsub_label: pixels per work-item (two blocks of HC_PPW). */
#define HC_BGSUB_COLS 16

/* green_agf and green_plate_pass: a work-item owns HC_GREEN_COLS pixels of
 * HC_GREEN_ROWS rows. */
#define HC_GREEN_ROWS 16
#define HC_GREEN_COLS 16

/* Shadow decisions: 8-pixel blocks per work-item of a per-pixel model;
 * 8 pixels of HC_SHADOW_ROWS rows per work-item of a windowed one. */
#define HC_SHADOW_BLOCKS 8
#define HC_SHADOW_ROWS 8

/* Morphology: 64-bit words per work-item of an operation. */
#define HC_MORPH_VW 4

/* Clean plate: the largest grow radius (the kernels' span arrays). */
#define HC_CLEANPLATE_MAX_GROW 64

/* Edge refinement: the largest solid-foreground window radius. */
#define HC_EDGE_MAX_WINDOW 8

#endif

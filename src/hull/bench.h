/* The hull benchmark (issue 5): 20 cameras of tsinghua-lkB (1024x768
 * masks, rig from CalibParamsB.txt), grids 128/256/384: frames per second
 * from masks to mesh, split into box and cones, casting and meshing, with
 * voxel carving at the same resolution in the same run. */
#ifndef HC_HULL_BENCH_H
#define HC_HULL_BENCH_H

#include <stdio.h>

/* data_dir holds tsinghua-lkB/. Prints a Markdown table to out; returns
 * nonzero only on failure (message in hc_last_error()). */
int hc_bench_hull(const char *data_dir, FILE *out);

#endif

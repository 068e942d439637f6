/* hullcast-fuse offline mode: one frame from mask files, no network.
 *   hullcast-fuse --rig RIG.yml --masks 'DIR/name_%d.png' --out DIR
 *       [--grid N | --voxel SIZE] [--bbox x0,y0,z0,x1,y1,z1] [--obj]
 *       [--carve] [--threads T] [--tol PX]
 * The pattern takes each rig camera's id. Writes DIR/frame_000000.ply (or
 * .obj) and prints one JSON line: cameras used, build and cast times,
 * triangles. */
#ifndef HC_FUSE_OFFLINE_H
#define HC_FUSE_OFFLINE_H

int hc_fuse_offline_main(int argc, char **argv);

#endif

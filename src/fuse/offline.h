/* hullcast-fuse offline mode: one frame from mask files, no network.
 *   hullcast-fuse --rig RIG.yml --masks 'DIR/name_%d.png' --out DIR
 *       [--grid N | --voxel SIZE] [--bbox x0,y0,z0,x1,y1,z1] [--obj]
 *       [--carve] [--threads T] [--tol PX] [--colour 'DIR/img_%d.png']
 *       [--preview FILE.png [--preview-camera ID | --preview-orbit DEG]
 *        [--preview-size WxH]]
 * The patterns take each rig camera's id. Writes DIR/frame_000000.ply (or
 * .obj; with --colour, vertex colours from the most head-on camera that
 * sees the vertex, src/hull/colour.h) and prints one JSON line: cameras
 * used, build and cast times, triangles. --preview renders the mesh
 * (src/hull/preview.h) from a rig camera (default the first, at its image
 * size) or from an orbit camera at azimuth DEG, 20 degrees up, around the
 * hull's centre (800x600; azimuth 0 on the first camera's side). The
 * mesh is written first: a --colour or --preview that fails keeps it
 * (uncoloured) and ends in exit status 1. */
#ifndef HC_FUSE_OFFLINE_H
#define HC_FUSE_OFFLINE_H

int hc_fuse_offline_main(int argc, char **argv);

#endif

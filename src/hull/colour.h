/* Vertex colour (issue 5, the seed's texturing step): every vertex takes
 * the colour of the camera that sees it most head-on - the largest dot of
 * the vertex normal (area-weighted mean of its triangles' normals) and the
 * unit direction to the camera centre - among the cameras where it lies
 * in front (dot > 0), projects inside the image, and is visible: an
 * Embree occlusion ray (rtcOccluded1) from the vertex to the centre meets
 * no other part of the mesh. Cameras are tried in order of the dot until
 * one sees the vertex; a vertex no camera sees gets mid grey. The colour
 * is sampled bilinearly at the projected (distorted) pixel. */
#ifndef HC_HULL_COLOUR_H
#define HC_HULL_COLOUR_H

#include "../core/image.h"
#include "mesh.h"
#include "view.h"

enum { HC_COLOUR_NONE = 128 }; /* grey of vertices no camera sees */

typedef struct hc_colour_stats {
  int coloured, unseen;
  long rays; /* occlusion rays cast */
} hc_colour_stats;

/* images[i] (RGB or RGBA, v[i]'s size; data NULL: no image) belongs to
 * v[i] (geometry only: v[i].mask is not used). Sets m->rgb. threads >= 1
 * share the vertices. */
hc_status hc_mesh_colour(hc_mesh *m, const hc_view *v, const hc_image *images,
                         int n, int threads, hc_colour_stats *st);

#endif

/* mesh_polygon.h — triangulation and generated normals for mesh files, in
 * bounded time (mesh_polygon.c). */
#ifndef RTRT_MESH_POLYGON_H
#define RTRT_MESH_POLYGON_H

#include <stddef.h>
#include <stdint.h>

/* Writes the n - 2 triangles of polygon c[0..n) (vertex indices into pos,
 * 3 floats a vertex, already checked) to out, in the polygon's winding;
 * returns the count of indices written. */
size_t mesh_triangulate(const float *pos, const unsigned *c, unsigned n, uint32_t *out);
/* Smooth normals for triangles given corner by corner (cpos: 9 floats a
 * triangle; cnrm the same size): a corner's normal is the mean of the face
 * normals at its position that lie within 80 degrees of its own face's.
 * 0, or -1 when out of memory. */
int mesh_smooth_normals(const float *cpos, size_t nt, float *cnrm);
/* The same normals found by sorting the corners alone (the path
 * mesh_smooth_normals keeps for -0 and NaN coordinates), for the tests that
 * hold the two to the same bits. */
int mesh_smooth_normals_sorted(const float *cpos, size_t nt, float *cnrm);

#endif

// Linear triangulation and the checks every new map point must pass.
#pragma once

#include "common/types.h"

namespace darkslam::geometry {

// Linear (DLT) triangulation of one point from two views with 3x4 projection matrices P = K [R|t]
// mapping world to pixels (Hartley & Zisserman, Multiple View Geometry, 2nd ed., 12.2).
// Returns false when the solution is at infinity or not finite.
bool triangulate_dlt(const Mat34& P1, const Mat34& P2, const Vec2& px1, const Vec2& px2, Vec3& p_w);

// Parallax angle in radians between the rays from two camera centres to a point.
double parallax_rad(const Vec3& p_w, const Vec3& centre1_w, const Vec3& centre2_w);

}  // namespace darkslam::geometry

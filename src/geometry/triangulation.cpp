#include "geometry/triangulation.h"

#include <Eigen/SVD>
#include <cmath>

namespace darkslam::geometry {

bool triangulate_dlt(const Mat34& P1, const Mat34& P2, const Vec2& px1, const Vec2& px2, Vec3& p_w) {
  Mat44 A;
  A.row(0) = px1.x() * P1.row(2) - P1.row(0);
  A.row(1) = px1.y() * P1.row(2) - P1.row(1);
  A.row(2) = px2.x() * P2.row(2) - P2.row(0);
  A.row(3) = px2.y() * P2.row(2) - P2.row(1);
  Eigen::JacobiSVD<Mat44> svd(A, Eigen::ComputeFullV);
  const Vec4 x = svd.matrixV().col(3);
  if (std::fabs(x(3)) < 1e-12) return false;
  p_w = x.head<3>() / x(3);
  return p_w.allFinite();
}

double parallax_rad(const Vec3& p_w, const Vec3& centre1_w, const Vec3& centre2_w) {
  const Vec3 r1 = p_w - centre1_w, r2 = p_w - centre2_w;
  const double c = r1.dot(r2) / (r1.norm() * r2.norm());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

}  // namespace darkslam::geometry

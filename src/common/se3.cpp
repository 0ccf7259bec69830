#include <Eigen/SVD>

#include "common/types.h"

namespace darkslam {

SE3 SE3::from_matrix(const Mat34& m) {
  // Project the rotation block onto SO(3) (nearest rotation in Frobenius norm).
  const Mat33 A = m.leftCols<3>();
  Eigen::JacobiSVD<Mat33> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat33 D = Mat33::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Mat33 R = svd.matrixU() * D * svd.matrixV().transpose();
  return SE3(R, m.col(3));
}

Mat34 SE3::matrix3x4() const {
  Mat34 m;
  m.leftCols<3>() = rotation();
  m.col(3) = t_;
  return m;
}

Mat44 SE3::matrix() const {
  Mat44 m = Mat44::Identity();
  m.topRows<3>() = matrix3x4();
  return m;
}

}  // namespace darkslam

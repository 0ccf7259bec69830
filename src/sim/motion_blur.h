// Motion blur from a longer exposure: the sensor integrates the scene while the camera moves,
// so a frame is the average of the images seen at the sub-exposure times. Both sources below
// resample the one source frame we have; they are exact for what they model and say what they
// neglect.
//   poses: ground-truth camera rotations over the exposure (interpolated), warped with the
//          intrinsics; exact for rotation, neglects the parallax of translation.
//   flow:  dense optical flow to the neighbouring frames (DIS), scaled to the sub-exposure
//          offsets; for sequences without ground truth or intrinsics.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "common/types.h"
#include "geometry/camera.h"
#include "io/trajectory.h"

namespace darkslam::sim {

enum class BlurSource { Auto, Poses, Flow };
BlurSource parse_blur_source(const std::string& name);  // "auto", "poses", "flow"
std::string to_string(BlurSource source);

// Pose at t_ns interpolated between the bracketing poses (slerp, linear translation); the end
// pose outside the trajectory's span. nullopt for an empty trajectory.
std::optional<SE3> interpolate_pose(const io::Trajectory& trajectory, int64_t t_ns);

// Sub-exposure times: n times evenly spread over [t - T/2, t + T/2] (centres of n equal parts).
std::vector<int64_t> sub_exposure_times(int64_t t_ns, double exposure_time_s, int n);

// Samples needed so that consecutive sub-images are at most `step_px` apart, given the largest
// image displacement over the whole exposure; within [1, 64].
int blur_samples_for(double max_displacement_px, double step_px = 0.5);

class RotationBlur {
 public:
  explicit RotationBlur(const geometry::PinholeCamera& camera);
  // `linear`: CV_32FC1 linear intensities. `R_c_s`: rotation of each sub-exposure camera s
  // in the frame's camera c. Average of the warped images.
  cv::Mat apply(const cv::Mat& linear, const std::vector<Mat33>& R_c_s) const;
  // Largest pixel displacement a rotation causes (image corners and centre).
  double max_displacement_px(const Mat33& R_c_s) const;

 private:
  geometry::PinholeCamera camera_;
  cv::Mat bearings_;  // CV_32FC3: unit bearing of every pixel in the camera frame
};

// `flow_next`/`flow_prev`: CV_32FC2 flow from this frame to the next/previous one (either may
// be empty: the other one, negated, stands in for it, assuming constant velocity).
// `offsets`: sub-exposure offsets as fractions of the interval to the next frame (> 0) or to
// the previous one (< 0).
cv::Mat blur_by_flow(const cv::Mat& linear, const cv::Mat& flow_next, const cv::Mat& flow_prev,
                     const std::vector<double>& offsets);

// Dense optical flow from `from` to `to` (8-bit gray), DIS medium preset.
cv::Mat dense_flow(const cv::Mat& from, const cv::Mat& to);

}  // namespace darkslam::sim

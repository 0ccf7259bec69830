// The Python module `darkslam` (pybind11) over the public C++ API (include/darkslam/darkslam.h):
// NumPy arrays in and out, summaries and evaluations as dicts. See README, "Python".
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <cstring>
#include <string>

#include "darkslam/darkslam.h"

namespace py = pybind11;

namespace {

using ImageArray = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>;

// HxW (gray) or HxWx3 (BGR) uint8 -> an owned cv::Mat.
cv::Mat to_mat(const ImageArray& a) {
  if (a.ndim() == 2) return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC1,
                                    const_cast<uint8_t*>(a.data())).clone();
  if (a.ndim() == 3 && a.shape(2) == 3) return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)),
                                                       CV_8UC3, const_cast<uint8_t*>(a.data())).clone();
  std::string shape;
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) shape += ", ";
    shape += std::to_string(a.shape(i));
  }
  throw py::value_error(fmt::format("expected an image of shape (H, W) or (H, W, 3) (8-bit gray or BGR), got ({})", shape));
}

py::array_t<uint8_t> to_array(const cv::Mat& m) {
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  std::vector<py::ssize_t> shape = {c.rows, c.cols};
  if (c.channels() > 1) shape.push_back(c.channels());
  py::array_t<uint8_t> out(shape);
  std::memcpy(out.mutable_data(), c.data, c.total() * c.elemSize());
  return out;
}

py::array_t<double> to_array(const Eigen::Matrix4d& T) {
  py::array_t<double> out({4, 4});
  auto v = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v(r, c) = T(r, c);
  return out;
}

// (t_ns as int64 [N], T_w_c as float64 [N, 4, 4])
py::tuple to_arrays(const std::vector<darkslam::StampedPose>& poses) {
  const auto n = static_cast<py::ssize_t>(poses.size());
  py::array_t<int64_t> t(n);
  py::array_t<double> T({n, py::ssize_t{4}, py::ssize_t{4}});
  auto tv = t.mutable_unchecked<1>();
  auto Tv = T.mutable_unchecked<3>();
  for (py::ssize_t i = 0; i < n; ++i) {
    tv(i) = poses[i].t_ns;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) Tv(i, r, c) = poses[i].T_w_c(r, c);
  }
  return py::make_tuple(t, T);
}

py::object json_loads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// System::track with the array copied in first and the GIL released while it runs.
darkslam::TrackResult track_released(darkslam::System& s, const ImageArray& image, int64_t t_ns) {
  const cv::Mat mat = to_mat(image);
  py::gil_scoped_release release;
  return s.track(mat, t_ns);
}

py::object pose_or_none(const darkslam::TrackResult& r) {
  return r.T_w_c ? py::object(to_array(*r.T_w_c)) : py::object(py::none());
}

}  // namespace

PYBIND11_MODULE(darkslam, m) {
  m.doc() = "DarkSLAM: monocular visual SLAM that keeps working in low light";
  m.attr("__version__") = darkslam::version();

  py::class_<darkslam::Camera>(m, "Camera", "Pinhole intrinsics with radial-tangential distortion (OpenCV order)")
      .def(py::init([](double fx, double fy, double cx, double cy, double k1, double k2, double p1, double p2,
                       double k3, int width, int height, double fps) {
             return darkslam::Camera{fx, fy, cx, cy, k1, k2, p1, p2, k3, width, height, fps};
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("k1") = 0.0, py::arg("k2") = 0.0,
           py::arg("p1") = 0.0, py::arg("p2") = 0.0, py::arg("k3") = 0.0, py::arg("width") = 0, py::arg("height") = 0,
           py::arg("fps") = 0.0)
      .def_readwrite("fx", &darkslam::Camera::fx)
      .def_readwrite("fy", &darkslam::Camera::fy)
      .def_readwrite("cx", &darkslam::Camera::cx)
      .def_readwrite("cy", &darkslam::Camera::cy)
      .def_readwrite("width", &darkslam::Camera::width)
      .def_readwrite("height", &darkslam::Camera::height)
      .def_readwrite("fps", &darkslam::Camera::fps);

  // System(settings_path | Camera, ...): the keyword options of darkslam::Options.
  auto make_system = [](const auto& source, const std::string& enhancer, const std::string& models,
                        const std::string& vocabulary, uint64_t seed, bool mapping_thread, bool loop_closing,
                        bool pace_to_mapping, const std::string& load_map, bool localize_only) {
    darkslam::Options o;
    o.enhancer = enhancer;
    o.models = models;
    o.vocabulary = vocabulary;
    o.seed = seed;
    o.mapping_thread = mapping_thread;
    o.loop_closing = loop_closing;
    o.pace_to_mapping = pace_to_mapping;
    o.load_map = load_map;
    o.localize_only = localize_only;
    return std::make_unique<darkslam::System>(source, o);
  };
  py::class_<darkslam::System>(m, "System")
      .def(py::init([make_system](const std::string& settings, const std::string& enhancer, const std::string& models,
                                  const std::string& vocabulary, uint64_t seed, bool mapping_thread, bool loop_closing,
                                  bool pace_to_mapping, const std::string& load_map, bool localize_only) {
             return make_system(settings, enhancer, models, vocabulary, seed, mapping_thread, loop_closing,
                                pace_to_mapping, load_map, localize_only);
           }),
           py::arg("settings"), py::arg("enhancer") = "auto", py::arg("models") = "", py::arg("vocabulary") = "",
           py::arg("seed") = 0, py::arg("mapping_thread") = true, py::arg("loop_closing") = true,
           py::arg("pace_to_mapping") = true, py::arg("load_map") = "", py::arg("localize_only") = false,
           "A SLAM run: settings is an ORB-SLAM2 settings YAML with the camera's intrinsics")
      .def(py::init([make_system](const darkslam::Camera& camera, const std::string& enhancer, const std::string& models,
                                  const std::string& vocabulary, uint64_t seed, bool mapping_thread, bool loop_closing,
                                  bool pace_to_mapping, const std::string& load_map, bool localize_only) {
             return make_system(camera, enhancer, models, vocabulary, seed, mapping_thread, loop_closing,
                                pace_to_mapping, load_map, localize_only);
           }),
           py::arg("camera"), py::arg("enhancer") = "auto", py::arg("models") = "", py::arg("vocabulary") = "",
           py::arg("seed") = 0, py::arg("mapping_thread") = true, py::arg("loop_closing") = true,
           py::arg("pace_to_mapping") = true, py::arg("load_map") = "", py::arg("localize_only") = false,
           "A SLAM run with the intrinsics given (darkslam.Camera) and every other setting at its default")
      .def(
          "track",
          [](darkslam::System& s, const ImageArray& image, int64_t t_ns) {
            const darkslam::TrackResult r = track_released(s, image, t_ns);
            return py::make_tuple(darkslam::to_string(r.state), pose_or_none(r));
          },
          py::arg("image"), py::arg("t_ns"),
          "Tracks one uint8 frame (HxW gray or HxWx3 BGR) stamped t_ns: returns (state, T_w_c or None), "
          "state one of NOT_INITIALIZED, OK, LOST, ROTATION_ONLY and T_w_c a 4x4 camera-to-world array")
      .def(
          "track_details",
          [](darkslam::System& s, const ImageArray& image, int64_t t_ns) {
            const darkslam::TrackResult r = track_released(s, image, t_ns);
            py::dict d;
            d["state"] = darkslam::to_string(r.state);
            d["T_w_c"] = pose_or_none(r);
            d["map_id"] = r.map_id;
            d["keypoints"] = r.keypoints;
            d["inliers"] = r.inliers;
            d["enhance_ms"] = r.enhance_ms;
            d["extract_ms"] = r.extract_ms;
            d["track_ms"] = r.track_ms;
            return d;
          },
          py::arg("image"), py::arg("t_ns"), "track() with the map, keypoints, inliers and stage timings, as a dict")
      .def("finish", &darkslam::System::finish, py::call_guard<py::gil_scoped_release>(),
           "Lets mapping finish, then the final bundle adjustment; no track() after it")
      .def("trajectory", [](const darkslam::System& s) { return to_arrays(s.trajectory()); },
           "(t_ns int64[N], T_w_c float64[N,4,4]) of the tracked frames (final poses after finish())")
      .def("keyframes", [](const darkslam::System& s) { return to_arrays(s.keyframes()); },
           "(t_ns int64[N], T_w_c float64[N,4,4]) of the keyframes")
      .def(
          "map_points",
          [](const darkslam::System& s) {
            const auto points = s.map_points();
            py::array_t<double> out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
            auto v = out.mutable_unchecked<2>();
            for (size_t i = 0; i < points.size(); ++i)
              for (int k = 0; k < 3; ++k) v(static_cast<py::ssize_t>(i), k) = points[i].p_w[k];
            return out;
          },
          "float64[N,3]: the current map's points in its frame")
      .def_property_readonly("n_maps", &darkslam::System::n_maps)
      .def("save_map", &darkslam::System::save_map, py::arg("file"), "Writes the current map; returns its bytes")
      .def(
          "write_outputs",
          [](const darkslam::System& s, const std::string& out_dir) { return json_loads(s.write_outputs(out_dir)); },
          py::arg("out_dir"),
          "After finish(): writes darkslam run's output files into out_dir; returns summary.json as a dict");

  m.def(
      "enhance",
      [](const ImageArray& image, const std::string& spec, const std::string& models) {
        const cv::Mat mat = to_mat(image);
        return to_array(darkslam::enhance_image(mat, spec, models));
      },
      py::arg("image"), py::arg("spec"), py::arg("models") = "",
      "Enhances a uint8 image with the method spec (see `darkslam enhance --list`); returns the uint8 gray result");
  m.def(
      "evaluate",
      [](const std::string& gt, const std::string& est, const std::string& dataset, const std::string& states) {
        return json_loads(darkslam::evaluate(gt, est, dataset, states));
      },
      py::arg("gt_path"), py::arg("est_path"), py::arg("dataset") = "", py::arg("states") = "",
      "darkslam eval on two trajectory files: the fields of `darkslam eval --json`, as a dict");

  py::class_<darkslam::Dataset>(m, "Dataset")
      .def(py::init<const std::string&, double>(), py::arg("spec"), py::arg("fps") = 0.0,
           "A sequence as darkslam run reads it (tum:PATH, euroc:PATH, kitti:PATH, folder:PATH, video:FILE, "
           "camera:N, gst:PIPELINE or PATH); iterate for (t_ns, image)")
      .def("__len__", &darkslam::Dataset::size)
      .def_property_readonly("settings_file", &darkslam::Dataset::settings_file)
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](darkslam::Dataset& d) {
        std::optional<darkslam::Dataset::Frame> f;
        {
          py::gil_scoped_release release;
          f = d.next();
        }
        if (!f) throw py::stop_iteration();
        return py::make_tuple(f->t_ns, to_array(f->image));
      });
}

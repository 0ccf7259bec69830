#include "io/dataset_writer.h"

#include <fmt/format.h>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {

DatasetWriter::DatasetWriter(const Dataset& source, const fs::path& out_dir)
    : source_(source),
      out_dir_(out_dir),
      output_kind_(source.is_stream() ? DatasetKind::Tum : source.kind()) {
  std::error_code ec;
  if (fs::exists(out_dir, ec) && fs::exists(source.root(), ec) && fs::equivalent(out_dir, source.root(), ec)) {
    fail("output folder {} is the input dataset itself; choose another --out", out_dir.string());
  }
  ensure_directory(out_dir_);
}

void DatasetWriter::write(const Frame& frame, const cv::Mat& image) {
  fs::path rel;
  if (source_.is_stream()) {
    rel = fs::path("rgb") / fmt::format("{:06d}.png", frame.index);
    written_.emplace_back(frame.t_ns, rel.string());
  } else {
    rel = fs::relative(frame.path, source_.root());
  }
  write_image_atomic(out_dir_ / rel, image);
}

void DatasetWriter::finish() {
  if (source_.is_stream()) {
    std::string list = fmt::format("# color images\n# from {} {}\n# timestamp filename\n", to_string(source_.kind()),
                                   source_.root().string());
    for (const auto& [t_ns, rel] : written_) list += fmt::format("{} {}\n", format_seconds(t_ns), rel);
    write_text_atomic(out_dir_ / "rgb.txt", list);
    return;
  }
  bool has_poses = false;
  for (const auto& rel : source_.metadata_files()) {
    copy_file_atomic(source_.root() / rel, out_dir_ / rel);
    has_poses = has_poses || rel == "poses.txt";
  }
  // KITTI poses found outside the sequence folder (poses/SS.txt) travel as PATH/poses.txt.
  if (source_.kind() == DatasetKind::Kitti && !has_poses && source_.ground_truth()) {
    write_trajectory(out_dir_ / "poses.txt", *source_.ground_truth(), TrajectoryFormat::Kitti);
  }
}

}  // namespace darkslam::io

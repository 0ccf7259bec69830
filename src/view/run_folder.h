// A finished run's folder (`darkslam run --out DIR`) as the viewer's state (`darkslam view`):
// trajectory.txt, keyframes.txt, states.txt and summary.json (required), diagnostics.txt (the
// light plot) and the map saved with --save-map (points and graph edges) when present. With
// ground truth, the trajectory is aligned as `darkslam eval --gt GT --est DIR/trajectory.txt
// --states DIR/states.txt --frames DIR/states.txt` aligns it (eval::evaluate_files with its
// defaults: Sim(3), nearest association; ground truth outside the run's frames left out, as
// `darkslam bench` scores) and each pose carries its translation error; the ground truth is
// drawn in the run's world.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace darkslam::view {

struct RunFolderOptions {
  std::filesystem::path dir;
  std::string gt;                   // ground-truth trajectory (empty: none)
  std::filesystem::path map;        // saved map (empty: summary.json's saved_map.file if it exists)
};

// The page's state (state_json.h). Error naming the folder or file and what is wrong: a missing
// or unreadable folder, a missing output file, a malformed line (file:line), a map file that is
// not one.
nlohmann::json load_run_folder(const RunFolderOptions& options);

}  // namespace darkslam::view

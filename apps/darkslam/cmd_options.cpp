// darkslam options: every settings key the SLAM system reads, from the one table that loading,
// validation and the start-up echo use (slam/options.h).
#include <cstdio>
#include <memory>
#include <string>

#include "command.h"
#include "io/settings.h"
#include "slam/options.h"

namespace darkslam::app {
namespace {

struct OptionsArgs {
  std::string config;
  bool markdown = false;
};

int run_options(const OptionsArgs& a) {
  const io::Settings settings = a.config.empty() ? io::Settings{} : io::Settings::load(a.config);
  const slam::SlamOptions values = slam::SlamOptions::from(settings);
  const auto& table = slam::SlamOptions::option_table();
  if (a.markdown) {
    std::fputs(io::markdown_options(table, values).c_str(), stdout);
    return 0;
  }
  for (const auto& row : table) {
    const bool set = settings.has(row.key);
    std::printf("%-48s %-12s%s  %s; %s\n", row.key.c_str(), row.show(values).c_str(), set ? " (set)" : "",
                row.accepts.c_str(), row.doc.c_str());
  }
  return 0;
}

RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<OptionsArgs>();
  sub.add_option("--config", a->config,
                 "Settings YAML: show the values this file gives (marked 'set'); without it, the defaults")
      ->check(CLI::ExistingFile);
  sub.add_flag("--markdown", a->markdown, "Print the table as Markdown (README's settings table is this output)");
  return [a] { return run_options(*a); };
}

Registration reg{"options",
                 "Every settings key of darkslam run (DarkSLAM.*, ORBextractor.*, Camera.fps): default, accepted values, "
                 "meaning",
                 setup};

}  // namespace
}  // namespace darkslam::app

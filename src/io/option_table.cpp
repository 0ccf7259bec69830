#include "io/option_table.h"

#include <cmath>

namespace darkslam::io {

std::string Interval::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && !has_hi) return fmt::format("{} {}", lo_open ? ">" : ">=", lo);
  if (!has_lo && has_hi) return fmt::format("{} {}", hi_open ? "<" : "<=", hi);
  if (!has_lo && !has_hi) return "(any)";
  return fmt::format("in {}{}, {}{}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
}

}  // namespace darkslam::io

// The results of `darkslam eval` for people (a table) and for scripts (JSON).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "eval/evaluate.h"

namespace darkslam::eval {

// {"matched": n, "scale": s, "ate": {"rmse","mean","median","std","min","max"},
//  "aoe_deg": {...}, "rpe": {"delta", "unit", "pairs", "trans_m": {...}, "rot_deg": {...}},
//  "cr": x, "cr_t": x, "c_ate_rmse": x or null, ...} (see README, "darkslam eval").
nlohmann::ordered_json to_json(const EvalResult& result, const EvalOptions& options);
std::string format_table(const EvalResult& result, const EvalOptions& options);

}  // namespace darkslam::eval

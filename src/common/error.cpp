#include "common/error.h"

namespace darkslam {

ParseError::ParseError(const std::filesystem::path& file, size_t line, const std::string& what)
    : Error(fmt::format("{}:{}: {}", file.string(), line, what)), file_(file), line_(line) {}

}  // namespace darkslam

#include "run/output_folder.hpp"

#include <unistd.h>

#include <string>
#include <system_error>

namespace klimt::run {

namespace fs = std::filesystem;

OutputFolder::OutputFolder(const fs::path& final_path) : final_(final_path) {
  const fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  if (!fs::exists(parent)) {
    // Remember the first folder made, so that a failed run takes it away again.
    for (fs::path p = parent; !p.empty() && !fs::exists(p); p = p.parent_path()) made_parent_ = p;
    fs::create_directories(parent);
  }
  tmp_ = parent / ("." + final_.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(tmp_);
  fs::create_directories(tmp_);
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
  if (!made_parent_.empty()) fs::remove_all(made_parent_, ec);
}

void OutputFolder::commit() {
  const fs::path old = final_.string() + ".old-" + std::to_string(::getpid());
  std::error_code ec;
  if (fs::exists(final_)) fs::rename(final_, old);
  fs::rename(tmp_, final_);
  fs::remove_all(old, ec);
  committed_ = true;
}

}  // namespace klimt::run

#include "run/output_folder.hpp"

#include <unistd.h>

#include <string>

#include "klimt/error.hpp"
#include <system_error>

namespace klimt::run {

namespace fs = std::filesystem;

OutputFolder::OutputFolder(const fs::path& final_path) : final_(final_path) {
  const fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  // A folder that cannot be made (read-only, a file in the way, a full disk) is klimt's error,
  // named, before the run has written anything.
  try {
    if (!fs::exists(parent)) {
      // Remember the first folder made, so that a failed run takes it away again.
      for (fs::path p = parent; !p.empty() && !fs::exists(p); p = p.parent_path()) made_parent_ = p;
      fs::create_directories(parent);
    }
    tmp_ = parent / ("." + final_.filename().string() + ".tmp-" + std::to_string(::getpid()));
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    if (!tmp_.empty()) fs::remove_all(tmp_, ec);
    if (!made_parent_.empty()) fs::remove_all(made_parent_, ec);
    throw Error(final_.string() + ": cannot make the output folder (" + e.code().message() + ")");
  }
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
  if (fs::exists(final_)) {
    fs::rename(final_, old, ec);
    if (ec) throw Error(final_.string() + ": cannot replace the output folder (" + ec.message() + ")");
  }
  fs::rename(tmp_, final_, ec);
  if (ec) {
    std::error_code ignored;
    if (fs::exists(old)) fs::rename(old, final_, ignored);  // the previous run's folder back
    throw Error(final_.string() + ": cannot move the output into place (" + ec.message() + ")");
  }
  fs::remove_all(old, ec);
  committed_ = true;
}

}  // namespace klimt::run

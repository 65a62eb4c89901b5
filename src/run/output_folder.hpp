// A run's output folder, written as a temporary folder beside it and moved into place by
// commit(), so that a failed run leaves nothing half-written.
#pragma once

#include <filesystem>

namespace klimt::run {

class OutputFolder {
 public:
  /// Makes the temporary folder (and the final folder's missing parents).
  explicit OutputFolder(const std::filesystem::path& final_path);
  /// Without commit(): removes everything it made.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  /// The temporary folder, where the run writes.
  const std::filesystem::path& path() const { return tmp_; }
  /// Replaces the final folder with the temporary one.
  void commit();

 private:
  std::filesystem::path final_, tmp_, made_parent_;
  bool committed_ = false;
};

}  // namespace klimt::run

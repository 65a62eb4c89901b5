#include "klimt/error.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iostream>
#include <mutex>

namespace klimt {
namespace {

std::mutex& handler_mutex() {
  static std::mutex m;
  return m;
}

WarningHandler& handler() {
  static WarningHandler h;
  return h;
}

}  // namespace

WarningHandler set_warning_handler(WarningHandler new_handler) {
  std::lock_guard<std::mutex> lock(handler_mutex());
  WarningHandler old = std::move(handler());
  handler() = std::move(new_handler);
  return old;
}

void warn(const std::string& message) {
  WarningHandler h;
  {
    std::lock_guard<std::mutex> lock(handler_mutex());
    h = handler();
  }
  if (h) {
    h(message);
  } else {
    std::cerr << "warning: " << message << '\n';
  }
}

namespace {

// Levenshtein distance, case-insensitive (two rows).
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) == std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::vector<std::string> nearest_names(const std::string& name, const std::vector<std::string>& candidates, std::size_t max) {
  std::vector<std::pair<std::size_t, const std::string*>> scored;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    // A name as far away as its own length shares nothing with the one asked for.
    if (d < std::max(name.size(), c.size())) scored.emplace_back(d, &c);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (const auto& [d, c] : scored) {
    (void)d;
    if (out.size() == max) break;
    if (std::find(out.begin(), out.end(), *c) == out.end()) out.push_back(*c);
  }
  return out;
}

std::string unknown_name(const std::string& kind, const std::string& name, const std::vector<std::string>& candidates) {
  std::string msg = "no " + kind + " named '" + name + "'";
  if (candidates.empty()) return msg + " (there are none)";
  std::vector<std::string> near = nearest_names(name, candidates);
  std::string label = " (nearest: ";
  if (near.empty()) {  // nothing close: name a few, so that the reader sees what kind of names exist
    near.assign(candidates.begin(), candidates.begin() + std::min<std::size_t>(candidates.size(), 5));
    label = candidates.size() > near.size() ? " (for example: " : " (there are: ";
  }
  msg += label;
  for (std::size_t k = 0; k < near.size(); ++k) msg += (k ? ", " : "") + near[k];
  return msg + ")";
}

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  if (value == 0) return "0";  // also turns -0 into 0
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, value);  // shortest round-trip form
  return std::string(buf, res.ptr);
}

}  // namespace klimt

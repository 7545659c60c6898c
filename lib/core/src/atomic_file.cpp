#include "teletune/core/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune {
namespace fs = std::filesystem;

void refuse_overwrite_of_inputs(const std::string& output, const std::vector<std::string>& inputs,
                                const std::string& option_name) {
  std::error_code ec;
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    bool same = false;
    if (fs::exists(output, ec) && fs::exists(in, ec)) same = fs::equivalent(output, in, ec);
    else same = fs::weakly_canonical(output, ec) == fs::weakly_canonical(in, ec);
    if (same)
      throw UsageError(fmt::format("{} {}: refusing to overwrite the input file {}", option_name,
                                   output, in));
  }
}

// ---- temporary outputs ------------------------------------------------------------------------
namespace {
struct TemporaryOutputs {
  std::mutex mutex;
  std::vector<std::string> paths;
};
// Never destroyed: the interrupt watchdog may use it while the main thread runs exit().
TemporaryOutputs& registry() {
  static TemporaryOutputs* r = new TemporaryOutputs;
  return *r;
}
void forget_locked(TemporaryOutputs& r, const std::string& path) noexcept {
  for (auto it = r.paths.end(); it != r.paths.begin();)
    if (*--it == path) {
      r.paths.erase(it);
      return;
    }
}
}  // namespace

void create_temporary_output(const std::string& path, const std::function<void()>& create) {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.paths.push_back(path);
  try {
    if (create) create();
  } catch (...) {
    forget_locked(r, path);
    throw;
  }
}

void publish_temporary_output(const std::string& path, const std::function<void()>& publish) {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  publish();
  forget_locked(r, path);
}

void forget_temporary_output(const std::string& path) noexcept {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  forget_locked(r, path);
}

std::vector<std::string> temporary_outputs() {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.paths;
}

void remove_temporary_outputs(bool keep_locked) noexcept {
  auto& r = registry();
  r.mutex.lock();
  // Newest first: files inside a recorded folder go before the folder.
  while (!r.paths.empty()) {
    try {
      // A folder can gain a file while it is being emptied (a plot library creating its output
      // without the lock): try again a few times.
      for (int attempt = 0; attempt < 3; ++attempt) {
        std::error_code ec;
        fs::remove_all(r.paths.back(), ec);
        if (!ec) break;
      }
    } catch (...) {  // bad_alloc building a path: remove what can be removed
    }
    r.paths.pop_back();
  }
  if (!keep_locked) r.mutex.unlock();
}

// ---- AtomicOutputFile ---------------------------------------------------------------------------
AtomicOutputFile::AtomicOutputFile(std::string path, const std::vector<std::string>& inputs)
    : path_(std::move(path)) {
  if (path_.empty()) throw UsageError("empty output path");
  refuse_overwrite_of_inputs(path_, inputs);
  tmp_ = fmt::format("{}.tmp-{}", path_, static_cast<long>(::getpid()));
  create_temporary_output(tmp_, [this] {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_)
      throw Error(ExitCode::kBadCommandLine,
                  fmt::format("cannot create output file {}: {}", path_, std::strerror(errno)));
  });
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_) {
    out_.close();
    std::remove(tmp_.c_str());
    forget_temporary_output(tmp_);
  }
}

void AtomicOutputFile::commit() {
  out_.flush();
  if (!out_) throw Error(ExitCode::kComputationFailure, fmt::format("write error on {}", path_));
  out_.close();
  // The rename runs with the registry locked: an interrupt removes the temporary file either
  // before it (no output) or after it (the whole output), never half-way.
  publish_temporary_output(tmp_, [this] {
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
      throw Error(ExitCode::kComputationFailure,
                  fmt::format("cannot rename {} to {}: {}", tmp_, path_, std::strerror(errno)));
  });
  committed_ = true;
}

void write_file_atomically(const std::string& path, const std::string& content,
                           const std::vector<std::string>& inputs) {
  AtomicOutputFile f(path, inputs);
  f.stream() << content;
  f.commit();
}

std::string read_text_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError({path}, "cannot read file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError({path}, fmt::format("cannot open file: {}", std::strerror(errno)));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace teletune

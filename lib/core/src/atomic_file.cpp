#include "teletune/core/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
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

AtomicOutputFile::AtomicOutputFile(std::string path, const std::vector<std::string>& inputs)
    : path_(std::move(path)) {
  if (path_.empty()) throw UsageError("empty output path");
  refuse_overwrite_of_inputs(path_, inputs);
  tmp_ = fmt::format("{}.tmp-{}", path_, static_cast<long>(::getpid()));
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_)
    throw Error(ExitCode::kBadCommandLine,
                fmt::format("cannot create output file {}: {}", path_, std::strerror(errno)));
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_) {
    out_.close();
    std::remove(tmp_.c_str());
  }
}

void AtomicOutputFile::commit() {
  out_.flush();
  if (!out_) throw Error(ExitCode::kComputationFailure, fmt::format("write error on {}", path_));
  out_.close();
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw Error(ExitCode::kComputationFailure,
                fmt::format("cannot rename {} to {}: {}", tmp_, path_, std::strerror(errno)));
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

#pragma once
// Output files that appear whole or not at all: data go to "<path>.tmp-<pid>" in the same
// directory, and commit() renames it over <path>. If the object dies uncommitted (error,
// exception, interruption) the temporary file is removed and an existing <path> is untouched.
#include <fstream>
#include <string>
#include <vector>

namespace teletune {

class AtomicOutputFile {
 public:
  /// `inputs`: files this run reads; writing over one of them is refused (UsageError).
  explicit AtomicOutputFile(std::string path, const std::vector<std::string>& inputs = {});
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;
  ~AtomicOutputFile();

  std::ostream& stream() { return out_; }
  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return tmp_; }
  /// Flushes, checks the stream and renames into place. Throws Error on I/O failure.
  void commit();

 private:
  std::string path_;
  std::string tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Throws UsageError if `output` names the same file as one of `inputs`.
void refuse_overwrite_of_inputs(const std::string& output, const std::vector<std::string>& inputs,
                                const std::string& option_name = "-o");

/// Writes `content` atomically to `path`.
void write_file_atomically(const std::string& path, const std::string& content,
                           const std::vector<std::string>& inputs = {});

/// Reads a whole (small) text file; InputError if it cannot be read.
std::string read_text_file(const std::string& path);

}  // namespace teletune

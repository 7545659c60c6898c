#pragma once
// Output files that appear whole or not at all: data go to "<path>.tmp-<pid>" in the same
// directory, and commit() renames it over <path>. If the object dies uncommitted (error,
// exception, interruption) the temporary file is removed and an existing <path> is untouched.
#include <fstream>
#include <functional>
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

// ---- temporary outputs ------------------------------------------------------------------------
// A process-wide registry of the temporary files and folders a run is writing (AtomicOutputFile's
// "<path>.tmp-<pid>", the pipeline's "<report>.partial-<pid>" folder, plot files). The CLI's
// interrupt watchdog (install_interrupt_watchdog in error.hpp) removes them all before it ends a
// process that did not stop by itself. Creation and publication run with the registry locked, so
// the watchdog's clean-up never interleaves with them: an output appears whole or not at all.

/// Records `path` and runs `create` (which makes it) with the registry locked. If `create` throws,
/// `path` is forgotten again (whatever `create` made is the caller's to remove).
void create_temporary_output(const std::string& path, const std::function<void()>& create = {});
/// Runs `publish` (which moves `path` to its final name) with the registry locked, then forgets
/// `path`. If `publish` throws, `path` stays recorded.
void publish_temporary_output(const std::string& path, const std::function<void()>& publish);
/// Forgets `path` (its owner removed it or gave up on it).
void forget_temporary_output(const std::string& path) noexcept;
/// The recorded paths, oldest first (for tests and diagnostics).
std::vector<std::string> temporary_outputs();
/// Removes every recorded file or folder (recursively) and forgets them. With `keep_locked` the
/// registry stays locked afterwards, so that no output is created or published until the process
/// ends: only for a caller that ends the process next (the interrupt watchdog). Never throws.
void remove_temporary_outputs(bool keep_locked = false) noexcept;

/// Throws UsageError if `output` names the same file as one of `inputs`.
void refuse_overwrite_of_inputs(const std::string& output, const std::vector<std::string>& inputs,
                                const std::string& option_name = "-o");

/// Writes `content` atomically to `path`.
void write_file_atomically(const std::string& path, const std::string& content,
                           const std::vector<std::string>& inputs = {});

/// Reads a whole (small) text file; InputError if it cannot be read.
std::string read_text_file(const std::string& path);

}  // namespace teletune

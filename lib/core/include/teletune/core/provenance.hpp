#pragma once
// Provenance for generated files: tool version, git revision, command line, input hashes, time.
#include <string>
#include <vector>

namespace teletune {

/// Hex SHA-256 of a file's bytes (streamed). InputError if unreadable.
std::string sha256_file(const std::string& path);
/// Hex SHA-256 of a byte string.
std::string sha256_bytes(const std::string& bytes);
/// Current UTC time as ISO 8601 "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_timestamp();
/// "teletune <version> (<git revision>)".
std::string version_line();

}  // namespace teletune

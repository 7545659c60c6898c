#include "teletune/core/provenance.hpp"

#include <openssl/evp.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "teletune/core/error.hpp"
#include "teletune/core/version.hpp"

namespace teletune {
namespace {
struct MdCtx {
  EVP_MD_CTX* c = EVP_MD_CTX_new();
  ~MdCtx() { EVP_MD_CTX_free(c); }
};
std::string hex(const unsigned char* d, unsigned n) {
  std::string s;
  for (unsigned i = 0; i < n; ++i) s += fmt::format("{:02x}", d[i]);
  return s;
}
}  // namespace

std::string sha256_bytes(const std::string& bytes) {
  MdCtx ctx;
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  EVP_DigestInit_ex(ctx.c, EVP_sha256(), nullptr);
  EVP_DigestUpdate(ctx.c, bytes.data(), bytes.size());
  EVP_DigestFinal_ex(ctx.c, md, &n);
  return hex(md, n);
}

std::string sha256_file(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError({path}, fmt::format("cannot open file: {}", std::strerror(errno)));
  MdCtx ctx;
  EVP_DigestInit_ex(ctx.c, EVP_sha256(), nullptr);
  std::vector<unsigned char> buf(1 << 16);
  std::size_t got;
  while ((got = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) EVP_DigestUpdate(ctx.c, buf.data(), got);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  EVP_DigestFinal_ex(ctx.c, md, &n);
  return hex(md, n);
}

std::string utc_timestamp() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string version_line() { return fmt::format("teletune {} ({})", kVersion, kGitRevision); }

}  // namespace teletune

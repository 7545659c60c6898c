#include "teletune/core/frd.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>
#include <matio.h>

#include "matio_lazy.hpp"

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"

namespace teletune {
namespace {

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + csv_number(v[i]);
  return s + "]";
}

std::vector<double> parse_list(const std::string& s, const std::string& path) {
  const auto a = s.find('['), b = s.find(']');
  if (a == std::string::npos || b == std::string::npos || b < a)
    throw InputError(InputLocation(path), fmt::format("bad coefficient list '{}'", s));
  std::vector<double> v;
  std::stringstream ss(s.substr(a + 1, b - a - 1));
  std::string item;
  while (std::getline(ss, item, ','))
    if (item.find_first_not_of(" ") != std::string::npos) v.push_back(std::stod(item));
  return v;
}

std::string suffix(const FrdData& c) { return c.joint ? fmt::format("_{}", c.joint) : std::string(); }

struct MatCloser {
  void operator()(mat_t* m) const { detail::matio().Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { detail::matio().VarFree(v); }
};

void put(mat_t* mat, const std::string& path, const std::string& name, const std::vector<double>& v) {
  std::size_t dims[2] = {v.size(), 1};
  std::vector<double> copy = v;
  if (copy.empty()) dims[0] = 0;
  matvar_t* var = detail::matio().VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0);
  if (!var || detail::matio().VarWrite(mat, var, MAT_COMPRESSION_NONE) != 0) {
    if (var) detail::matio().VarFree(var);
    throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot write variable {}", path, name));
  }
  detail::matio().VarFree(var);
}

void put_complex(mat_t* mat, const std::string& path, const std::string& name,
                 const std::vector<std::complex<double>>& z) {
  std::vector<double> re(z.size()), im(z.size());
  for (std::size_t k = 0; k < z.size(); ++k) re[k] = z[k].real(), im[k] = z[k].imag();
  mat_complex_split_t split{re.data(), im.data()};
  std::size_t dims[2] = {z.size(), 1};
  matvar_t* var = detail::matio().VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &split, MAT_F_COMPLEX);
  if (!var || detail::matio().VarWrite(mat, var, MAT_COMPRESSION_NONE) != 0) {
    if (var) detail::matio().VarFree(var);
    throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot write variable {}", path, name));
  }
  detail::matio().VarFree(var);
}

/// Finite bins only (Sxx = 0 gives NaN).
std::vector<std::size_t> finite_bins(const FrdData& c) {
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < c.omega.size(); ++i)
    if (std::isfinite(c.response[i].real()) && std::isfinite(c.response[i].imag())) k.push_back(i);
  return k;
}

double phase_deg(std::complex<double> z) { return std::arg(z) * 180.0 / std::numbers::pi; }

// Every channel has the same extra names and all or none a coherence (one CSV header for all).
void check_channels(const std::vector<FrdData>& channels) {
  for (const auto& c : channels) {
    if (c.response.size() != c.omega.size() || (!c.coherence.empty() && c.coherence.size() != c.omega.size()))
      throw std::invalid_argument("FrdData: response/coherence sizes differ from omega's");
    for (const auto& e : c.extra)
      if (e.response.size() != c.omega.size())
        throw std::invalid_argument("FrdData: extra response '" + e.name + "' size differs from omega's");
    const auto& f = channels.front();
    if (c.coherence.empty() != f.coherence.empty() || c.extra.size() != f.extra.size())
      throw std::invalid_argument("FrdData: channels differ in coherence or extra responses");
    for (std::size_t i = 0; i < c.extra.size(); ++i)
      if (c.extra[i].name != f.extra[i].name) throw std::invalid_argument("FrdData: channels differ in extra names");
  }
}

}  // namespace

bool is_mat_path(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".mat";
}

void write_frd_csv(std::ostream& os, const std::vector<FrdData>& channels) {
  check_channels(channels);
  const bool joints = !channels.empty() && channels.front().joint != 0;
  const bool coh = !channels.empty() && !channels.front().coherence.empty();
  os << "# teletune FRD: omega in rad/s, response = real + j imag (output unit per input unit), phase in "
        "degrees"
     << (coh ? ", magnitude-squared coherence" : "") << "\n";
  for (const auto& c : channels) {
    const std::string jn = joints ? fmt::format(" (joint {})", c.joint) : std::string();
    os << fmt::format("# sample_time{} = {}\n", jn, csv_number(c.sample_time));
    if (&c == &channels.front() && !c.description.empty()) os << "# primary: " << c.description << "\n";
    if (&c == &channels.front())
      for (const auto& e : c.extra) os << fmt::format("# response {}: {}\n", e.name, e.description);
    for (const auto& m : c.models)
      os << fmt::format("# model {}{}: numerator = {}; denominator = {}; sample_time = {}; input_delay_s = {}\n",
                        m.name, jn, list(m.num), list(m.den), csv_number(m.sample_time), csv_number(m.input_delay));
  }
  os << (joints ? "joint," : "") << "omega_rad_s,real,imag,magnitude,phase_deg" << (coh ? ",coherence" : "");
  if (!channels.empty())
    for (const auto& e : channels.front().extra)
      os << fmt::format(",{0}_real,{0}_imag,{0}_magnitude,{0}_phase_deg", e.name);
  os << "\n";
  for (const auto& c : channels)
    for (std::size_t k : finite_bins(c)) {
      std::vector<std::string> row;
      if (joints) row.push_back(std::to_string(c.joint));
      for (double v : {c.omega[k], c.response[k].real(), c.response[k].imag(), std::abs(c.response[k]),
                       phase_deg(c.response[k])})
        row.push_back(csv_number(v));
      if (coh) row.push_back(csv_number(c.coherence[k]));
      for (const auto& e : c.extra)
        for (double v : {e.response[k].real(), e.response[k].imag(), std::abs(e.response[k]), phase_deg(e.response[k])})
          row.push_back(csv_number(v));
      os << csv_row(row) << "\n";
    }
}

void write_frd_mat(const std::string& path, const std::vector<FrdData>& channels) {
  check_channels(channels);
  std::unique_ptr<mat_t, MatCloser> mat(detail::matio().CreateVer(path.c_str(), nullptr, MAT_FT_MAT5));
  if (!mat) throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot create the MAT-file", path));
  for (const auto& c : channels) {
    const std::string s = suffix(c);
    const std::vector<std::size_t> bins = finite_bins(c);
    auto pick = [&](const std::vector<std::complex<double>>& r, auto f) {
      std::vector<std::decay_t<decltype(f(r[0]))>> out;
      for (std::size_t k : bins) out.push_back(f(r[k]));
      return out;
    };
    auto same = [](std::complex<double> z) { return z; };
    auto mag = [](std::complex<double> z) { return std::abs(z); };
    std::vector<double> w, coh;
    for (std::size_t k : bins) {
      w.push_back(c.omega[k]);
      if (!c.coherence.empty()) coh.push_back(c.coherence[k]);
    }
    put(mat.get(), path, "frequency" + s, w);
    put_complex(mat.get(), path, "response" + s, pick(c.response, same));
    if (!c.coherence.empty()) put(mat.get(), path, "coherence" + s, coh);
    put(mat.get(), path, "magnitude" + s, pick(c.response, mag));
    put(mat.get(), path, "phase_deg" + s, pick(c.response, phase_deg));
    put(mat.get(), path, "Ts" + s, {c.sample_time});
    for (const auto& e : c.extra) {
      put_complex(mat.get(), path, e.name + s, pick(e.response, same));
      put(mat.get(), path, e.name + "_magnitude" + s, pick(e.response, mag));
      put(mat.get(), path, e.name + "_phase_deg" + s, pick(e.response, phase_deg));
    }
    for (const auto& m : c.models) {
      // MATLAB and python-control take row vectors of coefficients; N x 1 works for both too,
      // but a row is what tf() documents.
      auto row = [&](const std::string& name, const std::vector<double>& v) {
        std::size_t dims[2] = {1, v.size()};
        std::vector<double> copy = v;
        matvar_t* var = detail::matio().VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0);
        if (!var || detail::matio().VarWrite(mat.get(), var, MAT_COMPRESSION_NONE) != 0) {
          if (var) detail::matio().VarFree(var);
          throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot write variable {}", path, name));
        }
        detail::matio().VarFree(var);
      };
      row(m.name + "_num" + s, m.num);
      row(m.name + "_den" + s, m.den);
      put(mat.get(), path, m.name + "_Ts" + s, {m.sample_time});
      put(mat.get(), path, m.name + "_input_delay" + s, {m.input_delay});
    }
  }
}

void write_frd_file(const std::string& path, const std::vector<FrdData>& channels,
                    const std::vector<std::string>& inputs) {
  AtomicOutputFile f(path, inputs);
  if (is_mat_path(path))
    write_frd_mat(f.temp_path(), channels);  // matio writes the temporary file; commit() renames it
  else
    write_frd_csv(f.stream(), channels);
  f.commit();
}

std::vector<FrdData> read_frd(const std::string& path) {
  std::vector<FrdData> out;
  if (is_mat_path(path)) {
    std::unique_ptr<mat_t, MatCloser> mat(detail::matio().Open(path.c_str(), MAT_ACC_RDONLY));
    if (!mat) throw InputError(InputLocation(path), "cannot open the MAT-file");
    struct Var {
      std::vector<double> re, im;
      bool complex = false;
    };
    std::map<std::string, Var> vars;
    std::vector<std::string> order;  // file order: the extra responses come back in it
    for (;;) {
      std::unique_ptr<matvar_t, VarFree> v(detail::matio().VarReadNext(mat.get()));
      if (!v) break;
      if (v->class_type != MAT_C_DOUBLE || !v->name) continue;
      const std::size_t n = v->rank == 2 ? v->dims[0] * v->dims[1] : 0;
      Var x;
      x.re.resize(n);
      x.complex = v->isComplex != 0;
      if (v->isComplex) {
        const auto* split = static_cast<const mat_complex_split_t*>(v->data);
        x.im.resize(n);
        std::copy_n(static_cast<const double*>(split->Re), n, x.re.begin());
        std::copy_n(static_cast<const double*>(split->Im), n, x.im.begin());
      } else if (n > 0) {
        std::copy_n(static_cast<const double*>(v->data), n, x.re.begin());
      }
      order.push_back(v->name);
      vars[v->name] = std::move(x);
    }
    std::vector<std::string> suffixes;
    for (const auto& name : order)
      if (name.rfind("frequency", 0) == 0) suffixes.push_back(name.substr(9));
    for (const auto& s : suffixes) {
      FrdData c;
      c.joint = s.empty() ? 0 : std::stoi(s.substr(1));
      auto need = [&](const std::string& n) -> const Var& {
        auto it = vars.find(n + s);
        if (it == vars.end()) throw InputError(InputLocation(path), fmt::format("variable {}{} missing", n, s));
        return it->second;
      };
      auto complex_vector = [&](const std::string& n) {
        const Var& z = need(n);
        if (!z.complex || z.re.size() != c.omega.size())
          throw InputError(InputLocation(path), fmt::format("{}{} is not a complex vector like frequency{}", n, s, s));
        std::vector<std::complex<double>> r;
        for (std::size_t k = 0; k < c.omega.size(); ++k) r.emplace_back(z.re[k], z.im[k]);
        return r;
      };
      c.omega = need("frequency").re;
      c.response = complex_vector("response");
      if (vars.count("coherence" + s)) c.coherence = need("coherence").re;
      c.sample_time = need("Ts").re.at(0);
      for (const auto& name : order) {
        const Var& v = vars.at(name);
        if (!v.complex || name == "response" + s || name.size() <= s.size() ||
            name.compare(name.size() - s.size(), s.size(), s) != 0)
          continue;
        const std::string base = name.substr(0, name.size() - s.size());
        if (s.empty() && !suffixes.front().empty()) continue;
        c.extra.push_back({base, "", complex_vector(base)});
      }
      for (const char* m : {"fir", "first_order", "second_order"})
        if (vars.count(std::string(m) + "_num" + s)) {
          FrdModel fm;
          fm.name = m;
          fm.num = need(std::string(m) + "_num").re;
          fm.den = need(std::string(m) + "_den").re;
          fm.sample_time = need(std::string(m) + "_Ts").re.at(0);
          fm.input_delay = need(std::string(m) + "_input_delay").re.at(0);
          c.models.push_back(fm);
        }
      out.push_back(std::move(c));
    }
    return out;
  }
  // CSV: the models and extra names from the comment lines, the bins through the ordinary CSV reader.
  std::ifstream in(path);
  if (!in) throw InputError(InputLocation(path), "cannot open");
  std::map<int, FrdData> by_joint;
  std::vector<FrdResponse> extra;
  std::string line, primary;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
    if (line.rfind("# response ", 0) == 0) {
      const auto colon = line.find(':', 11);
      if (colon == std::string::npos) throw InputError(InputLocation(path), "response line without ':'");
      extra.push_back({line.substr(11, colon - 11), line.substr(std::min(line.size(), colon + 2)), {}});
      continue;
    }
    if (line.rfind("# primary: ", 0) == 0) {
      primary = line.substr(11);
      continue;
    }
    int joint = 0;
    const auto jp = line.find("(joint ");
    if (jp != std::string::npos) joint = std::stoi(line.substr(jp + 7));
    FrdData& c = by_joint[joint];
    c.joint = joint;
    if (line.rfind("# sample_time", 0) == 0) {
      c.sample_time = std::stod(line.substr(line.find('=') + 1));
    } else if (line.rfind("# model ", 0) == 0) {
      FrdModel m;
      m.name = line.substr(8, line.find_first_of(" :", 8) - 8);
      auto field = [&](const std::string& key) {
        const auto p = line.find(key + " = ");
        if (p == std::string::npos) throw InputError(InputLocation(path), fmt::format("model line without {}", key));
        const auto e = line.find(';', p);
        return line.substr(p + key.size() + 3, e == std::string::npos ? std::string::npos : e - p - key.size() - 3);
      };
      m.num = parse_list(field("numerator"), path);
      m.den = parse_list(field("denominator"), path);
      m.sample_time = std::stod(field("sample_time"));
      m.input_delay = std::stod(field("input_delay_s"));
      c.models.push_back(m);
    }
  }
  CsvReader reader(path);
  const bool joints = reader.has_column("joint");
  const bool coh = reader.has_column("coherence");
  std::vector<std::string> cols = {"omega_rad_s", "real", "imag"};
  if (coh) cols.push_back("coherence");
  if (joints) cols.push_back("joint");
  for (const auto& e : extra) {
    cols.push_back(e.name + "_real");
    cols.push_back(e.name + "_imag");
  }
  const CsvTable t = reader.read(cols);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const int j = joints ? static_cast<int>(t.column("joint")[k]) : 0;
    FrdData& c = by_joint[j];
    c.joint = j;
    c.omega.push_back(t.column("omega_rad_s")[k]);
    c.response.emplace_back(t.column("real")[k], t.column("imag")[k]);
    if (coh) c.coherence.push_back(t.column("coherence")[k]);
    if (c.extra.empty()) c.extra = extra;
    c.description = primary;
    for (std::size_t i = 0; i < extra.size(); ++i)
      c.extra[i].response.emplace_back(t.column(extra[i].name + "_real")[k], t.column(extra[i].name + "_imag")[k]);
  }
  for (auto& [j, c] : by_joint)
    if (!c.omega.empty()) out.push_back(std::move(c));
  return out;
}

}  // namespace teletune

#include "teletune/ident/frd.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <matio.h>

#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"

namespace teletune::ident {
namespace {

bool is_mat(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".mat";
}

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
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};

void put(mat_t* mat, const std::string& path, const std::string& name, const std::vector<double>& v) {
  std::size_t dims[2] = {v.size(), 1};
  std::vector<double> copy = v;
  if (copy.empty()) dims[0] = 0;
  matvar_t* var = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0);
  if (!var || Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) != 0) {
    if (var) Mat_VarFree(var);
    throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot write variable {}", path, name));
  }
  Mat_VarFree(var);
}

void put_complex(mat_t* mat, const std::string& path, const std::string& name,
                 const std::vector<std::complex<double>>& z) {
  std::vector<double> re(z.size()), im(z.size());
  for (std::size_t k = 0; k < z.size(); ++k) re[k] = z[k].real(), im[k] = z[k].imag();
  mat_complex_split_t split{re.data(), im.data()};
  std::size_t dims[2] = {z.size(), 1};
  matvar_t* var = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &split, MAT_F_COMPLEX);
  if (!var || Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) != 0) {
    if (var) Mat_VarFree(var);
    throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot write variable {}", path, name));
  }
  Mat_VarFree(var);
}

/// Finite bins only (Sxx = 0 gives NaN).
std::vector<std::size_t> finite_bins(const FrdData& c) {
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < c.omega.size(); ++i)
    if (std::isfinite(c.response[i].real()) && std::isfinite(c.response[i].imag())) k.push_back(i);
  return k;
}

}  // namespace

void write_frd_csv(std::ostream& os, const std::vector<FrdData>& channels) {
  const bool joints = !channels.empty() && channels.front().joint != 0;
  os << "# teletune FRD: omega in rad/s, response = real + j imag (output unit per input unit), phase in "
        "degrees, magnitude-squared coherence\n";
  for (const auto& c : channels) {
    os << fmt::format("# sample_time{} = {}\n", joints ? fmt::format(" (joint {})", c.joint) : std::string(),
                      csv_number(c.sample_time));
    for (const auto& m : c.models)
      os << fmt::format("# model {}{}: numerator = {}; denominator = {}; sample_time = {}; input_delay_s = {}\n",
                        m.name, joints ? fmt::format(" (joint {})", c.joint) : std::string(), list(m.num),
                        list(m.den), csv_number(m.sample_time), csv_number(m.input_delay));
  }
  os << (joints ? "joint," : "") << "omega_rad_s,real,imag,magnitude,phase_deg,coherence\n";
  for (const auto& c : channels)
    for (std::size_t k : finite_bins(c)) {
      std::vector<std::string> row;
      if (joints) row.push_back(std::to_string(c.joint));
      for (double v : {c.omega[k], c.response[k].real(), c.response[k].imag(), std::abs(c.response[k]),
                       std::arg(c.response[k]) * 180.0 / std::numbers::pi, c.coherence[k]})
        row.push_back(csv_number(v));
      os << csv_row(row) << "\n";
    }
}

void write_frd_mat(const std::string& path, const std::vector<FrdData>& channels) {
  std::unique_ptr<mat_t, MatCloser> mat(Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5));
  if (!mat) throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot create the MAT-file", path));
  for (const auto& c : channels) {
    const std::string s = suffix(c);
    std::vector<double> w, coh, mag, ph;
    std::vector<std::complex<double>> z;
    for (std::size_t k : finite_bins(c)) {
      w.push_back(c.omega[k]);
      z.push_back(c.response[k]);
      coh.push_back(c.coherence[k]);
      mag.push_back(std::abs(c.response[k]));
      ph.push_back(std::arg(c.response[k]) * 180.0 / std::numbers::pi);
    }
    put(mat.get(), path, "frequency" + s, w);
    put_complex(mat.get(), path, "response" + s, z);
    put(mat.get(), path, "coherence" + s, coh);
    put(mat.get(), path, "magnitude" + s, mag);
    put(mat.get(), path, "phase_deg" + s, ph);
    put(mat.get(), path, "Ts" + s, {c.sample_time});
    for (const auto& m : c.models) {
      // MATLAB and python-control take row vectors of coefficients; N x 1 works for both too,
      // but a row is what tf() documents.
      auto row = [&](const std::string& name, const std::vector<double>& v) {
        std::size_t dims[2] = {1, v.size()};
        std::vector<double> copy = v;
        matvar_t* var = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0);
        if (!var || Mat_VarWrite(mat.get(), var, MAT_COMPRESSION_NONE) != 0) {
          if (var) Mat_VarFree(var);
          throw Error(ExitCode::kComputationFailure, fmt::format("{}: cannot write variable {}", path, name));
        }
        Mat_VarFree(var);
      };
      row(m.name + "_num" + s, m.num);
      row(m.name + "_den" + s, m.den);
      put(mat.get(), path, m.name + "_Ts" + s, {m.sample_time});
      put(mat.get(), path, m.name + "_input_delay" + s, {m.input_delay});
    }
  }
}

std::vector<FrdData> read_frd(const std::string& path) {
  std::vector<FrdData> out;
  if (is_mat(path)) {
    std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
    if (!mat) throw InputError(InputLocation(path), "cannot open the MAT-file");
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> vars;  // re, im
    for (;;) {
      std::unique_ptr<matvar_t, VarFree> v(Mat_VarReadNext(mat.get()));
      if (!v) break;
      if (v->class_type != MAT_C_DOUBLE || !v->name) continue;
      const std::size_t n = v->rank == 2 ? v->dims[0] * v->dims[1] : 0;
      std::vector<double> re(n), im;
      if (v->isComplex) {
        const auto* split = static_cast<const mat_complex_split_t*>(v->data);
        im.resize(n);
        std::copy_n(static_cast<const double*>(split->Re), n, re.begin());
        std::copy_n(static_cast<const double*>(split->Im), n, im.begin());
      } else if (n > 0) {
        std::copy_n(static_cast<const double*>(v->data), n, re.begin());
      }
      vars[v->name] = {std::move(re), std::move(im)};
    }
    std::vector<std::string> suffixes;
    for (const auto& [name, val] : vars)
      if (name.rfind("frequency", 0) == 0) suffixes.push_back(name.substr(9));
    for (const auto& s : suffixes) {
      FrdData c;
      c.joint = s.empty() ? 0 : std::stoi(s.substr(1));
      auto need = [&](const std::string& n) -> const std::pair<std::vector<double>, std::vector<double>>& {
        auto it = vars.find(n + s);
        if (it == vars.end()) throw InputError(InputLocation(path), fmt::format("variable {}{} missing", n, s));
        return it->second;
      };
      c.omega = need("frequency").first;
      const auto& z = need("response");
      if (z.first.size() != c.omega.size() || z.second.size() != c.omega.size())
        throw InputError(InputLocation(path), fmt::format("response{} is not a complex vector like frequency{}", s, s));
      for (std::size_t k = 0; k < c.omega.size(); ++k) c.response.emplace_back(z.first[k], z.second[k]);
      c.coherence = need("coherence").first;
      c.sample_time = need("Ts").first.at(0);
      for (const char* m : {"fir", "first_order", "second_order"})
        if (vars.count(std::string(m) + "_num" + s)) {
          FrdModel fm;
          fm.name = m;
          fm.num = need(std::string(m) + "_num").first;
          fm.den = need(std::string(m) + "_den").first;
          fm.sample_time = need(std::string(m) + "_Ts").first.at(0);
          fm.input_delay = need(std::string(m) + "_input_delay").first.at(0);
          c.models.push_back(fm);
        }
      out.push_back(std::move(c));
    }
    return out;
  }
  // CSV: the models from the comment lines, the bins through the ordinary CSV reader.
  std::ifstream in(path);
  if (!in) throw InputError(InputLocation(path), "cannot open");
  std::map<int, FrdData> by_joint;
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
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
  std::vector<std::string> cols = {"omega_rad_s", "real", "imag", "coherence"};
  if (joints) cols.push_back("joint");
  const CsvTable t = reader.read(cols);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const int j = joints ? static_cast<int>(t.column("joint")[k]) : 0;
    FrdData& c = by_joint[j];
    c.joint = j;
    c.omega.push_back(t.column("omega_rad_s")[k]);
    c.response.emplace_back(t.column("real")[k], t.column("imag")[k]);
    c.coherence.push_back(t.column("coherence")[k]);
  }
  for (auto& [j, c] : by_joint)
    if (!c.omega.empty()) out.push_back(std::move(c));
  return out;
}

}  // namespace teletune::ident

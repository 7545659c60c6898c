#include "teletune/sim/kdl_arm.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <fmt/format.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntarrayvel.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <kdl/joint.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

#include "teletune/control/joint_smc.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/core/error.hpp"

namespace teletune::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Step of the finite differences of B in coriolis_matrix(): 4th-order central stencil,
// truncation ~h^4 |B^(5)|/30 ~ 1e-13, round-off ~1.5 eps |B| / h ~ 3e-13 |B|.
constexpr double kFdStep = 1e-3;

// ----------------------------------------------------------------------------- validation

// Empty when the rotational inertia (about the COM) can belong to a rigid body.
std::string inertia_problem(const Eigen::Matrix3d& I) {
  if (!I.allFinite()) return "not finite";
  const double scale = std::max(1.0, I.cwiseAbs().maxCoeff());
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) return "not symmetric";
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev(0) > 0.0))
    return fmt::format("not positive definite (principal moments {:.6g}, {:.6g}, {:.6g} kg m^2)", ev(0), ev(1),
                       ev(2));
  if (ev(0) + ev(1) < ev(2) * (1.0 - 1e-9))
    return fmt::format(
        "principal moments {:.6g}, {:.6g}, {:.6g} kg m^2 violate the triangle inequality I1 + I2 >= I3 "
        "(no rigid body has this inertia)",
        ev(0), ev(1), ev(2));
  return {};
}

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

[[noreturn]] void size_error(const char* fn, const char* arg, Eigen::Index got, Eigen::Index want) {
  // Programmer error inside a noexcept method: terminates with this message.
  throw std::invalid_argument(fmt::format("KdlArm::{}: {} has size {}, expected {}", fn, arg, got, want));
}

KDL::Frame to_kdl(const FixedFrame& f) {
  return KDL::Frame(KDL::Rotation::RPY(f.rpy(0), f.rpy(1), f.rpy(2)),
                    KDL::Vector(f.translation(0), f.translation(1), f.translation(2)));
}
bool is_identity(const FixedFrame& f) { return f.translation.isZero(0.0) && f.rpy.isZero(0.0); }

KDL::Joint::JointType joint_type(const ArmLink& l) {
  const bool rev = l.joint == JointType::kRevolute;
  switch (l.axis) {
    case JointAxis::kX:
      return rev ? KDL::Joint::RotX : KDL::Joint::TransX;
    case JointAxis::kY:
      return rev ? KDL::Joint::RotY : KDL::Joint::TransY;
    case JointAxis::kZ:
      break;
  }
  return rev ? KDL::Joint::RotZ : KDL::Joint::TransZ;
}

// Segment i of KDL: joint i at the segment root (= link i's frame at q_i = 0), tip = the next
// joint (link.frame). KDL expresses a segment's inertia in its tip frame: I_tip = L^-1 * I_link.
KDL::Chain make_chain(const ArmModel& m) {
  KDL::Chain c;
  if (!is_identity(m.base)) c.addSegment(KDL::Segment("base", KDL::Joint("base_fixed", KDL::Joint::Fixed), to_kdl(m.base)));
  for (std::size_t i = 0; i < m.links.size(); ++i) {
    const ArmLink& l = m.links[i];
    const std::string name = l.name.empty() ? fmt::format("link{}", i + 1) : l.name;
    const KDL::Frame L = to_kdl(l.frame);
    const Eigen::Matrix3d& I = l.inertia;
    const KDL::RigidBodyInertia I_link(l.mass, KDL::Vector(l.com(0), l.com(1), l.com(2)),
                                       KDL::RotationalInertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)));
    c.addSegment(KDL::Segment(name, KDL::Joint(name + "_joint", joint_type(l)), L, L.Inverse() * I_link));
  }
  return c;
}

Json vec_json(const Eigen::Vector3d& v) { return Json::array({v(0), v(1), v(2)}); }

Eigen::Vector3d read_vec3(const JsonView& v, const std::string& key) {
  const std::vector<double> a = v.numbers(key);
  if (a.size() != 3) v.fail(fmt::format("expected 3 numbers [x, y, z], got {}", a.size()), key);
  return {a[0], a[1], a[2]};
}

FixedFrame read_frame(const JsonView& v) {
  v.expect_object();
  v.only_keys({"translation", "rpy"});
  FixedFrame f;
  f.translation = read_vec3(v, "translation");
  if (v.has("rpy")) f.rpy = read_vec3(v, "rpy");
  return f;
}

}  // namespace

void validate_arm_model(const ArmModel& m) {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument(fmt::format("arm model {}: {}", field, what));
  };
  if (m.links.empty()) fail("links", "expected at least one link");
  if (!finite3(m.gravity)) fail("gravity", "not finite");
  if (!finite3(m.base.translation) || !finite3(m.base.rpy)) fail("base", "not finite");
  for (std::size_t i = 0; i < m.links.size(); ++i) {
    const ArmLink& l = m.links[i];
    const std::string at = fmt::format("links[{}]", i);
    if (!finite3(l.frame.translation) || !finite3(l.frame.rpy)) fail(at + ".frame", "not finite");
    if (!(l.mass > 0.0) || !std::isfinite(l.mass)) fail(at + ".mass", fmt::format("expected > 0 kg, got {}", l.mass));
    if (!finite3(l.com)) fail(at + ".com", "not finite");
    if (const std::string p = inertia_problem(l.inertia); !p.empty()) fail(at + ".inertia", p);
    if (!(l.friction >= 0.0) || !std::isfinite(l.friction))
      fail(at + ".friction", fmt::format("expected >= 0, got {}", l.friction));
  }
}

ArmModel arm_model_from_json(const Json& doc, const std::string& file) {
  JsonView v(doc, file);
  v.expect_object();
  v.only_keys({"format", "version", "name", "description", "source", "gravity", "base", "links"});
  if (v.has("format") && v.string("format") != "teletune-arm") v.fail("expected \"teletune-arm\"", "format");
  if (v.has("version") && v.integer("version") != 1) v.fail("unsupported version (this build reads 1)", "version");
  ArmModel m;
  if (v.has("name")) m.name = v.string("name");
  if (v.has("description")) m.description = v.string("description");
  if (v.has("source")) m.source = v.string("source");
  m.gravity = read_vec3(v, "gravity");
  if (v.has("base")) m.base = read_frame(v.at("base"));
  const JsonView links = v.at("links");
  if (links.size() == 0) links.fail("expected at least one link");
  for (std::size_t i = 0; i < links.size(); ++i) {
    const JsonView l = links.at(i);
    l.expect_object();
    l.only_keys({"name", "joint", "axis", "frame", "mass", "com", "inertia", "friction"});
    ArmLink a;
    if (l.has("name")) a.name = l.string("name");
    const std::string joint = l.string("joint");
    if (joint == "revolute")
      a.joint = JointType::kRevolute;
    else if (joint == "prismatic")
      a.joint = JointType::kPrismatic;
    else
      l.fail("unknown joint type '" + joint + "' (expected revolute or prismatic)", "joint");
    const std::string axis = l.string("axis");
    if (axis == "x")
      a.axis = JointAxis::kX;
    else if (axis == "y")
      a.axis = JointAxis::kY;
    else if (axis == "z")
      a.axis = JointAxis::kZ;
    else
      l.fail("unknown joint axis '" + axis + "' (expected x, y or z of the link frame)", "axis");
    a.frame = read_frame(l.at("frame"));
    a.mass = l.number("mass");
    if (!(a.mass > 0.0)) l.fail(fmt::format("expected a mass > 0 kg, got {}", a.mass), "mass");
    a.com = read_vec3(l, "com");
    const JsonView I = l.at("inertia");
    I.expect_object();
    I.only_keys({"ixx", "iyy", "izz", "ixy", "ixz", "iyz"});
    const double ixy = I.optional_number("ixy").value_or(0.0), ixz = I.optional_number("ixz").value_or(0.0),
                 iyz = I.optional_number("iyz").value_or(0.0);
    a.inertia << I.number("ixx"), ixy, ixz, ixy, I.number("iyy"), iyz, ixz, iyz, I.number("izz");
    if (const std::string p = inertia_problem(a.inertia); !p.empty()) I.fail("rotational inertia about the COM " + p);
    a.friction = l.optional_number("friction").value_or(0.0);
    if (!(a.friction >= 0.0)) l.fail(fmt::format("expected viscous friction >= 0, got {}", a.friction), "friction");
    m.links.push_back(std::move(a));
  }
  return m;
}

ArmModel load_arm_model(const std::string& path) { return arm_model_from_json(parse_json_file(path), path); }

Json arm_model_to_json(const ArmModel& m) {
  Json j;
  j["format"] = "teletune-arm";
  j["version"] = 1;
  if (!m.name.empty()) j["name"] = m.name;
  if (!m.description.empty()) j["description"] = m.description;
  if (!m.source.empty()) j["source"] = m.source;
  j["gravity"] = vec_json(m.gravity);
  if (!is_identity(m.base)) j["base"] = {{"translation", vec_json(m.base.translation)}, {"rpy", vec_json(m.base.rpy)}};
  Json links = Json::array();
  for (const ArmLink& l : m.links) {
    Json a;
    if (!l.name.empty()) a["name"] = l.name;
    a["joint"] = l.joint == JointType::kRevolute ? "revolute" : "prismatic";
    a["axis"] = l.axis == JointAxis::kX ? "x" : (l.axis == JointAxis::kY ? "y" : "z");
    a["frame"] = {{"translation", vec_json(l.frame.translation)}, {"rpy", vec_json(l.frame.rpy)}};
    a["mass"] = l.mass;
    a["com"] = vec_json(l.com);
    const Eigen::Matrix3d& I = l.inertia;
    a["inertia"] = {{"ixx", I(0, 0)}, {"iyy", I(1, 1)}, {"izz", I(2, 2)},
                    {"ixy", I(0, 1)}, {"ixz", I(0, 2)}, {"iyz", I(1, 2)}};
    a["friction"] = l.friction;
    links.push_back(std::move(a));
  }
  j["links"] = std::move(links);
  return j;
}

ArmModel scaled_inertial(const ArmModel& m, double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) throw std::invalid_argument("scaled_inertial: factor must be > 0");
  ArmModel s = m;
  for (ArmLink& l : s.links) {
    l.mass *= factor;
    l.inertia *= factor;
  }
  return s;
}

// ---------------------------------------------------------------------------------- KdlArm

struct KdlArm::Impl {
  explicit Impl(const ArmModel& m)
      : model(m),
        n(static_cast<int>(m.links.size())),
        chain(make_chain(m)),
        first_link(is_identity(m.base) ? 0 : 1),
        grav(m.gravity(0), m.gravity(1), m.gravity(2)),
        dyn(chain, grav),
        rne(chain, grav),
        fk(chain),
        jac(chain),
        jacdot(chain),
        jq(n),
        jqd(n),
        jqdd(n),
        jzero(n),
        jout(n),
        jqv(n),
        jB(n),
        fext(chain.getNrOfSegments(), KDL::Wrench::Zero()),
        jJ(n),
        llt(n),
        friction(n),
        dB(n, n * n),
        qfd(n),
        k1v(n),
        k2v(n),
        k3v(n),
        k4v(n),
        k2q(n),
        k3q(n),
        qs(n),
        vs(n),
        tmp(n) {
    for (int i = 0; i < n; ++i) friction(i) = m.links[static_cast<std::size_t>(i)].friction;
  }

  void set_q(const VecIn& q) { jq.data = q; }
  void set_qd(const VecIn& qd) { jqd.data = qd; }
  void mass(const VecIn& q) {
    set_q(q);
    if (dyn.JntToMass(jq, jB) < 0) jB.data.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  void rne_n(const VecIn& q, const VecIn& qd) {  // jout = C qd + g
    set_q(q);
    set_qd(qd);
    if (rne.CartToJnt(jq, jqd, jzero, fext, jout) < 0) jout.data.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  // qdd = B^-1 (tau - C qd - g - F qd)
  void fd(const VecIn& q, const VecIn& qd, const VecIn& tau, VecOut qdd) {
    mass(q);
    rne_n(q, qd);
    qdd = tau - jout.data - friction.cwiseProduct(qd);
    llt.compute(jB.data);
    if (llt.info() != Eigen::Success) {
      qdd.setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    llt.solveInPlace(qdd);
  }
  // Frame of KDL segment s at q (world frame).
  KDL::Frame segment_frame(const VecIn& q, int s) const {
    KDL::Frame F = KDL::Frame::Identity();
    int j = 0;
    for (int i = 0; i <= s; ++i) {
      const KDL::Segment& seg = chain.getSegment(static_cast<unsigned>(i));
      const double qj = seg.getJoint().getType() != KDL::Joint::Fixed ? q(j++) : 0.0;
      F = F * seg.pose(qj);
    }
    return F;
  }
  void check(const char* fn, const char* arg, Eigen::Index got) const {
    if (got != n) size_error(fn, arg, got, n);
  }
  void check_mat(const char* fn, const char* arg, Eigen::Index rows, Eigen::Index cols, Eigen::Index want_rows) const {
    if (rows != want_rows) size_error(fn, arg, rows, want_rows);
    if (cols != n) size_error(fn, arg, cols, n);
  }

  ArmModel model;
  int n;
  KDL::Chain chain;
  int first_link;  // KDL segment of link 0 (1 when a fixed base segment precedes it)
  KDL::Vector grav;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainJntToJacDotSolver jacdot;
  KDL::JntArray jq, jqd, jqdd, jzero, jout;
  KDL::JntArrayVel jqv;
  KDL::JntSpaceInertiaMatrix jB;
  KDL::Wrenches fext;
  KDL::Jacobian jJ;
  KDL::Frame frame;
  KDL::Twist twist;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd friction;
  Eigen::MatrixXd dB;  // [dB/dq_0 ... dB/dq_{n-1}]
  Eigen::VectorXd qfd, k1v, k2v, k3v, k4v, k2q, k3q, qs, vs, tmp;
};

KdlArm::KdlArm(const ArmModel& model) {
  validate_arm_model(model);
  impl_ = std::make_unique<Impl>(model);
}
KdlArm::KdlArm(const KdlArm& other) : impl_(std::make_unique<Impl>(other.impl_->model)) {}
KdlArm& KdlArm::operator=(const KdlArm& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(other.impl_->model);
  return *this;
}
KdlArm::KdlArm(KdlArm&&) noexcept = default;
KdlArm& KdlArm::operator=(KdlArm&&) noexcept = default;
KdlArm::~KdlArm() = default;

int KdlArm::joints() const noexcept { return impl_->n; }
const ArmModel& KdlArm::model() const noexcept { return impl_->model; }

void KdlArm::inertia(VecIn q, MatOut B) const noexcept {
  Impl& w = *impl_;
  w.check("inertia", "q", q.size());
  w.check_mat("inertia", "B", B.rows(), B.cols(), w.n);
  w.mass(q);
  B = w.jB.data;
}

void KdlArm::coriolis_qd(VecIn q, VecIn qd, VecOut c) const noexcept {
  Impl& w = *impl_;
  w.check("coriolis_qd", "q", q.size());
  w.check("coriolis_qd", "qd", qd.size());
  w.check("coriolis_qd", "c", c.size());
  w.set_q(q);
  w.set_qd(qd);
  if (w.dyn.JntToCoriolis(w.jq, w.jqd, w.jout) < 0) w.jout.data.setConstant(std::numeric_limits<double>::quiet_NaN());
  c = w.jout.data;
}

void KdlArm::coriolis_matrix(VecIn q, VecIn qd, MatOut C) const noexcept {
  Impl& w = *impl_;
  w.check("coriolis_matrix", "q", q.size());
  w.check("coriolis_matrix", "qd", qd.size());
  w.check_mat("coriolis_matrix", "C", C.rows(), C.cols(), w.n);
  const int n = w.n;
  const double h = kFdStep;
  // dB/dq_k = (B(q - 2h e_k) - 8 B(q - h e_k) + 8 B(q + h e_k) - B(q + 2h e_k)) / (12 h)
  static constexpr double offs[4] = {-2.0, -1.0, 1.0, 2.0};
  static constexpr double wts[4] = {1.0, -8.0, 8.0, -1.0};
  for (int k = 0; k < n; ++k) {
    auto D = w.dB.middleCols(k * n, n);
    D.setZero();
    for (int s = 0; s < 4; ++s) {
      w.qfd = q;
      w.qfd(k) += offs[s] * h;
      w.mass(w.qfd);
      D += (wts[s] / (12.0 * h)) * w.jB.data;
    }
  }
  // C_ij = 1/2 sum_k (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i) qd_k  (Christoffel symbols)
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double s = 0.0;
      for (int k = 0; k < n; ++k)
        s += (w.dB(i, k * n + j) + w.dB(i, j * n + k) - w.dB(j, i * n + k)) * qd(k);
      C(i, j) = 0.5 * s;
    }
}

void KdlArm::gravity(VecIn q, VecOut g) const noexcept {
  Impl& w = *impl_;
  w.check("gravity", "q", q.size());
  w.check("gravity", "g", g.size());
  w.set_q(q);
  if (w.dyn.JntToGravity(w.jq, w.jout) < 0) w.jout.data.setConstant(std::numeric_limits<double>::quiet_NaN());
  g = w.jout.data;
}

void KdlArm::nonlinear_terms(VecIn q, VecIn qd, VecOut n) const noexcept {
  Impl& w = *impl_;
  w.check("nonlinear_terms", "q", q.size());
  w.check("nonlinear_terms", "qd", qd.size());
  w.check("nonlinear_terms", "n", n.size());
  w.rne_n(q, qd);
  n = w.jout.data;
}

void KdlArm::friction_torque(VecIn qd, VecOut f) const noexcept {
  Impl& w = *impl_;
  w.check("friction_torque", "qd", qd.size());
  w.check("friction_torque", "f", f.size());
  f = w.friction.cwiseProduct(qd);
}

void KdlArm::inverse_dynamics(VecIn q, VecIn qd, VecIn qdd, VecOut tau) const noexcept {
  Impl& w = *impl_;
  w.check("inverse_dynamics", "q", q.size());
  w.check("inverse_dynamics", "qd", qd.size());
  w.check("inverse_dynamics", "qdd", qdd.size());
  w.check("inverse_dynamics", "tau", tau.size());
  w.set_q(q);
  w.set_qd(qd);
  w.jqdd.data = qdd;
  if (w.rne.CartToJnt(w.jq, w.jqd, w.jqdd, w.fext, w.jout) < 0)
    w.jout.data.setConstant(std::numeric_limits<double>::quiet_NaN());
  tau = w.jout.data + w.friction.cwiseProduct(qd);
}

void KdlArm::forward_dynamics(VecIn q, VecIn qd, VecIn tau, VecOut qdd) const noexcept {
  Impl& w = *impl_;
  w.check("forward_dynamics", "q", q.size());
  w.check("forward_dynamics", "qd", qd.size());
  w.check("forward_dynamics", "tau", tau.size());
  w.check("forward_dynamics", "qdd", qdd.size());
  w.fd(q, qd, tau, qdd);
}

void KdlArm::rk4_step(VecOut q, VecOut qd, VecIn tau, double h) const noexcept {
  Impl& w = *impl_;
  w.check("rk4_step", "q", q.size());
  w.check("rk4_step", "qd", qd.size());
  w.check("rk4_step", "tau", tau.size());
  // k1 = (qd, f(q, qd)), k2 = (k2q, f(q + h/2 k1q, k2q)), k2q = qd + h/2 k1v, ...
  w.fd(q, qd, tau, w.k1v);
  w.qs = q + 0.5 * h * qd;
  w.k2q = qd + 0.5 * h * w.k1v;
  w.fd(w.qs, w.k2q, tau, w.k2v);
  w.qs = q + 0.5 * h * w.k2q;
  w.k3q = qd + 0.5 * h * w.k2v;
  w.fd(w.qs, w.k3q, tau, w.k3v);
  w.qs = q + h * w.k3q;
  w.vs = qd + h * w.k3v;  // k4q
  w.fd(w.qs, w.vs, tau, w.k4v);
  q += (h / 6.0) * (qd + 2.0 * w.k2q + 2.0 * w.k3q + w.vs);
  qd += (h / 6.0) * (w.k1v + 2.0 * w.k2v + 2.0 * w.k3v + w.k4v);
}

void KdlArm::tool_position(VecIn q, Eigen::Vector3d& x) const noexcept {
  Eigen::Matrix3d R;
  tool_pose(q, x, R);
}

void KdlArm::tool_pose(VecIn q, Eigen::Vector3d& x, Eigen::Matrix3d& R) const noexcept {
  Impl& w = *impl_;
  w.check("tool_pose", "q", q.size());
  w.set_q(q);
  if (w.fk.JntToCart(w.jq, w.frame) < 0) {
    x.setConstant(std::numeric_limits<double>::quiet_NaN());
    R.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  for (int i = 0; i < 3; ++i) {
    x(i) = w.frame.p(i);
    for (int j = 0; j < 3; ++j) R(i, j) = w.frame.M(i, j);
  }
}

void KdlArm::jacobian(VecIn q, MatOut J) const noexcept {
  Impl& w = *impl_;
  w.check("jacobian", "q", q.size());
  w.check_mat("jacobian", "J", J.rows(), J.cols(), 6);
  w.set_q(q);
  if (w.jac.JntToJac(w.jq, w.jJ) < 0) w.jJ.data.setConstant(std::numeric_limits<double>::quiet_NaN());
  J = w.jJ.data;
}

void KdlArm::jacobian_dot_qd(VecIn q, VecIn qd, Eigen::Ref<Eigen::Matrix<double, 6, 1>> Jdqd) const noexcept {
  Impl& w = *impl_;
  w.check("jacobian_dot_qd", "q", q.size());
  w.check("jacobian_dot_qd", "qd", qd.size());
  w.jqv.q.data = q;
  w.jqv.qdot.data = qd;
  if (w.jacdot.JntToJacDot(w.jqv, w.twist) < 0) {
    Jdqd.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  for (int i = 0; i < 3; ++i) {
    Jdqd(i) = w.twist.vel(i);
    Jdqd(3 + i) = w.twist.rot(i);
  }
}

void KdlArm::link_com(VecIn q, int i, Eigen::Vector3d& c) const noexcept {
  Impl& w = *impl_;
  w.check("link_com", "q", q.size());
  if (i < 0 || i >= w.n) size_error("link_com", "link index", i, w.n);
  const int s = w.first_link + i;
  const KDL::Frame F = w.segment_frame(q, s);
  const KDL::Vector p = F * w.chain.getSegment(static_cast<unsigned>(s)).getInertia().getCOG();
  c = Eigen::Vector3d(p(0), p(1), p(2));
}

double KdlArm::kinetic_energy(VecIn q, VecIn qd) const noexcept {
  Impl& w = *impl_;
  w.check("kinetic_energy", "q", q.size());
  w.check("kinetic_energy", "qd", qd.size());
  w.mass(q);
  w.tmp.noalias() = w.jB.data * qd;
  return 0.5 * qd.dot(w.tmp);
}

double KdlArm::potential_energy(VecIn q) const noexcept {
  Impl& w = *impl_;
  w.check("potential_energy", "q", q.size());
  KDL::Frame F = KDL::Frame::Identity();
  double U = 0.0;
  int j = 0;
  for (unsigned i = 0; i < w.chain.getNrOfSegments(); ++i) {
    const KDL::Segment& seg = w.chain.getSegment(i);
    const double qj = seg.getJoint().getType() != KDL::Joint::Fixed ? q(j++) : 0.0;
    F = F * seg.pose(qj);
    const KDL::RigidBodyInertia& I = seg.getInertia();
    U -= I.getMass() * KDL::dot(w.grav, F * I.getCOG());
  }
  return U;
}

double KdlArm::energy(VecIn q, VecIn qd) const noexcept { return kinetic_energy(q, qd) + potential_energy(q); }

// ---------------------------------------------------------------------- closed-loop simulation

JointReference sine_reference(const Eigen::VectorXd& center, const Eigen::VectorXd& amplitude, double frequency) {
  if (center.size() != amplitude.size())
    throw std::invalid_argument("sine_reference: center and amplitude differ in size");
  if (!std::isfinite(frequency) || !(frequency >= 0.0))
    throw std::invalid_argument("sine_reference: frequency must be finite and >= 0");
  const double w = 2.0 * kPi * frequency;
  return [center, amplitude, w](double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) {
    const double s = std::sin(w * t), c = std::cos(w * t);
    q = center + s * amplitude;
    qd = (w * c) * amplitude;
    qdd = (-w * w * s) * amplitude;
  };
}

JointReference quintic_reference(const Eigen::VectorXd& from, const Eigen::VectorXd& to, double duration) {
  if (from.size() != to.size()) throw std::invalid_argument("quintic_reference: from and to differ in size");
  if (!(duration > 0.0) || !std::isfinite(duration))
    throw std::invalid_argument("quintic_reference: duration must be finite and > 0");
  return [from, to, duration](double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) {
    const double s = std::clamp(t / duration, 0.0, 1.0);
    const double p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    const double dp = t >= duration ? 0.0 : 30.0 * s * s * (1.0 - s) * (1.0 - s) / duration;
    const double ddp = t >= duration ? 0.0 : 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (duration * duration);
    q = from + p * (to - from);
    qd = dp * (to - from);
    qdd = ddp * (to - from);
  };
}

const char* to_string(ArmControllerKind k) {
  switch (k) {
    case ArmControllerKind::kComputedTorque:
      return "computed_torque";
    case ArmControllerKind::kJointSmc:
      return "joint_smc";
    case ArmControllerKind::kJointImpedance:
      return "joint_impedance";
  }
  return "?";
}
bool arm_controller_from_string(const std::string& s, ArmControllerKind& k) {
  if (s == "computed_torque") {
    k = ArmControllerKind::kComputedTorque;
    return true;
  }
  if (s == "joint_smc") {
    k = ArmControllerKind::kJointSmc;
    return true;
  }
  if (s == "joint_impedance") {
    k = ArmControllerKind::kJointImpedance;
    return true;
  }
  return false;
}

void validate(const ArmSimOptions& o) {
  auto bad = [](const char* f, const char* what) {
    throw std::invalid_argument(std::string("ArmSimOptions.") + f + " " + what);
  };
  if (!(o.duration > 0.0) || !std::isfinite(o.duration)) bad("duration", "must be finite and > 0");
  if (!(o.T > 0.0) || !std::isfinite(o.T)) bad("T", "must be finite and > 0");
  if (o.substeps < 1) bad("substeps", "must be >= 1");
  if (!(o.kp >= 0.0) || !std::isfinite(o.kp)) bad("kp", "must be finite and >= 0");
  if (!(o.kd >= 0.0) || !std::isfinite(o.kd)) bad("kd", "must be finite and >= 0");
  if (!(o.torque_limit > 0.0)) bad("torque_limit", "must be > 0");
  if (!(o.smc_k1 >= 0.0) || !std::isfinite(o.smc_k1)) bad("smc_k1", "must be finite and >= 0");
  if (!(o.smc_k2 >= 0.0) || !std::isfinite(o.smc_k2)) bad("smc_k2", "must be finite and >= 0");
  if (!(o.model_nonlinear_scale >= 0.0) || !std::isfinite(o.model_nonlinear_scale))
    bad("model_nonlinear_scale", "must be finite and >= 0");
  if (o.duration / o.T > 1e8) bad("duration", "gives more than 1e8 samples");
}

namespace {

template <int N>
ArmSimResult simulate_n(const KdlArm& plant, const KdlArm& model_arm, const JointReference& ref,
                        const ArmSimOptions& o) {
  using V = Eigen::Matrix<double, N, 1>;
  const KdlRobotModel<N, 3> kdl_model(model_arm);
  const NonlinearScaledModel<N, 3> model(kdl_model, o.model_nonlinear_scale);  // n_hat = s n, B exact
  Eigen::VectorXd qr(N), qdr(N), qddr(N);
  auto reference = [&](double t) {
    ref(t, qr, qdr, qddr);
    if (qr.size() != N || qdr.size() != N || qddr.size() != N)
      throw std::invalid_argument(fmt::format("simulate_arm: the reference gave vectors of size {}, expected {}",
                                              qr.size(), N));
  };
  reference(0.0);
  if (o.q0.size() != 0 && o.q0.size() != N) throw std::invalid_argument("simulate_arm: q0 has the wrong size");
  if (o.qd0.size() != 0 && o.qd0.size() != N) throw std::invalid_argument("simulate_arm: qd0 has the wrong size");
  Eigen::VectorXd q = o.q0.size() ? o.q0 : qr, qd = o.qd0.size() ? o.qd0 : qdr;
  Eigen::VectorXd tau(N), fric(N);

  // Joint SMC and joint impedance: JointSmc gives v^eq and Sigma; its first-order term K s(Sigma)
  // is off (K = 0) for the impedance alone and for super-twisting, whose term is added per joint.
  std::optional<control::JointSmc<N>> smc;
  std::vector<control::SuperTwisting> sta;
  if (o.controller == ArmControllerKind::kJointSmc || o.controller == ArmControllerKind::kJointImpedance) {
    const bool first_order = o.controller == ArmControllerKind::kJointSmc && o.smc_law == ArmSlidingLaw::kFirstOrder;
    control::JointSmcConfig<N> c;
    c.Bbar = V::Constant(o.smc_Bbar);
    c.Cbar = V::Constant(o.smc_Cbar);
    c.gbar = V::Constant(o.smc_gbar);
    c.K = V::Constant(first_order ? o.smc_K : 0.0);
    c.phi = o.smc_phi;
    c.switching = o.smc_switching;
    c.T = o.T;
    c.k = 1.0;
    c.integral_sliding = o.smc_integral_sliding;
    smc.emplace(c);
    if (o.controller == ArmControllerKind::kJointSmc && o.smc_law == ArmSlidingLaw::kSuperTwisting)
      for (int i = 0; i < N; ++i) sta.emplace_back(control::SuperTwistingConfig{o.smc_k1, o.smc_k2}, o.T, fmt::format("sta{}", i + 1));
  }

  ArmSimResult res;
  Trace& tr = res.trace;
  auto add = [&](const std::string& name) { return tr.add(name); };
  auto add_n = [&](const char* base) {  // columns base1..baseN, returns the first's index
    const std::size_t first = tr.names.size();
    for (int i = 0; i < N; ++i) add(fmt::format("{}{}", base, i + 1));
    return first;
  };
  const std::size_t ct = add("t");
  const std::size_t cq = add_n("q"), cr = add_n("q_ref"), ce = add_n("e"), cv = add_n("qd"), cu = add_n("tau");
  const std::size_t cx = add("x"), cy = add("y"), cz = add("z"), cE = add("E");
  const std::size_t cs = smc ? add_n("sigma") : 0;
  const long steps = std::lround(o.duration / o.T);
  for (auto& c : tr.columns) c.reserve(static_cast<std::size_t>(steps + 1));

  const double h = o.T / o.substeps;
  double sum_e2 = 0.0;
  long count = 0;
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * o.T;
    reference(t);
    const V qv = q, qdv = qd, zero = V::Zero();
    V v, tv;
    if (smc) {
      control::JointSmcInput<N> in;
      in.q = qv;
      in.qd = qdv;
      in.q_ref = qr;
      in.qd_ref = qdr;
      in.qdd_ref = qddr;
      smc->step(in, v);
      for (int i = 0; i < static_cast<int>(sta.size()); ++i) v(i) += sta[static_cast<std::size_t>(i)].step(smc->Sigma()(i));
    } else {
      v = qddr + o.kd * (qdr - qd) + o.kp * (qr - q);
    }
    control::inverse_dynamics(model, qv, qdv, v, zero, tv);  // (3.1)-(3.3)
    tau = tv;
    if (o.compensate_friction) {
      model_arm.friction_torque(qd, fric);
      tau += fric;
    }
    bool clipped = false;
    for (int i = 0; i < N; ++i) {
      if (std::fabs(tau(i)) > o.torque_limit) {
        tau(i) = std::copysign(o.torque_limit, tau(i));
        clipped = true;
      }
      res.max_torque = std::max(res.max_torque, std::fabs(tau(i)));
    }
    if (clipped) ++res.saturated_steps;

    Eigen::Vector3d x;
    plant.tool_position(q, x);
    tr.columns[ct].push_back(t);
    for (int i = 0; i < N; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const double e = qr(i) - q(i);
      tr.columns[cq + ui].push_back(q(i));
      tr.columns[cr + ui].push_back(qr(i));
      tr.columns[ce + ui].push_back(e);
      tr.columns[cv + ui].push_back(qd(i));
      tr.columns[cu + ui].push_back(tau(i));
      if (smc) tr.columns[cs + ui].push_back(smc->sigma()(i));
      sum_e2 += e * e;
      res.max_error = std::max(res.max_error, std::fabs(e));
      ++count;
    }
    tr.columns[cx].push_back(x(0));
    tr.columns[cy].push_back(x(1));
    tr.columns[cz].push_back(x(2));
    tr.columns[cE].push_back(plant.energy(q, qd));
    if (k == steps) break;
    for (int s = 0; s < o.substeps; ++s) plant.rk4_step(q, qd, tau, h);
    if (!q.allFinite() || !qd.allFinite()) {
      res.diverged = true;
      break;
    }
  }
  res.rms_error = count > 0 ? std::sqrt(sum_e2 / static_cast<double>(count)) : 0.0;
  if (res.diverged) res.max_error = std::numeric_limits<double>::infinity();
  return res;
}

}  // namespace

ArmSimResult simulate_arm(const KdlArm& plant, const KdlArm& model, const JointReference& ref,
                          const ArmSimOptions& opt) {
  validate(opt);
  if (plant.joints() != model.joints())
    throw std::invalid_argument(fmt::format("simulate_arm: the plant has {} joints, the controller's model {}",
                                            plant.joints(), model.joints()));
  if (!ref) throw std::invalid_argument("simulate_arm: no reference");
  switch (plant.joints()) {
    case 1:
      return simulate_n<1>(plant, model, ref, opt);
    case 2:
      return simulate_n<2>(plant, model, ref, opt);
    case 3:
      return simulate_n<3>(plant, model, ref, opt);
    case 4:
      return simulate_n<4>(plant, model, ref, opt);
    case 5:
      return simulate_n<5>(plant, model, ref, opt);
    case 6:
      return simulate_n<6>(plant, model, ref, opt);
    case 7:
      return simulate_n<7>(plant, model, ref, opt);
    default:
      break;
  }
  throw std::invalid_argument(fmt::format("simulate_arm: {} joints (this build simulates 1 to 7)", plant.joints()));
}

}  // namespace teletune::sim

#pragma once
// Generic N-DOF serial arm read from a JSON model, whose rigid-body dynamics come from
// orocos-kdl (KDL::ChainDynParam, ChainIdSolver_RNE, ChainFkSolverPos_recursive,
// ChainJntToJacSolver, ChainJntToJacDotSolver), for the chapter-5 controllers (model (5.1)):
//   B(q) qdd + C(q, qd) qd + F qd + g(q) = tau,   x = T(q) (tool position),  xd = J qd
// F = diag(friction) is viscous joint friction. KDL stays out of this header (pimpl).
//
// Arm model file (full description in docs/arm-model.md; units SI; unknown keys are errors):
// {
//   "format": "teletune-arm", "version": 1,          (optional, checked when present)
//   "name": "...", "description": "...", "source": "...",                 (optional strings)
//   "gravity": [gx, gy, gz],                          required [m/s^2], world frame
//   "base": {"translation": [x, y, z], "rpy": [r, p, y]},   optional: pose of link 1's frame
//                                                      (joint 1) in the world frame [m], [rad]
//   "links": [                                         from base to tip, at least one
//     {"name": "link1",                                optional
//      "joint": "revolute" | "prismatic",              required
//      "axis": "x" | "y" | "z",                        required, axis of the link frame
//      "frame": {"translation": [x, y, z], "rpy": [r, p, y]},  required ("rpy" optional):
//                                                      link frame -> next joint's frame (for
//                                                      the last link: the tool point) [m], [rad]
//      "mass": m,                                      required, > 0 [kg]
//      "com": [x, y, z],                               required, centre of mass in the link frame [m]
//      "inertia": {"ixx": .., "iyy": .., "izz": .., "ixy": 0, "ixz": 0, "iyz": 0},
//                                                      about the COM, link-frame axes [kg m^2];
//                                                      ixx, iyy, izz required; the matrix
//                                                      [[ixx ixy ixz] [ixy iyy iyz] [ixz iyz izz]]
//                                                      (URDF convention) must be positive
//                                                      definite and its principal moments
//                                                      satisfy the triangle inequality
//      "friction": 0}                                  optional viscous friction >= 0
//                                                      [N m s/rad | N s/m]
//   ]
// }
// Kinematic convention (URDF-like): link i's frame is fixed to link i with its origin on joint
// i; at q_i = 0 it is the frame reached from the world through base, frame_1, ..., frame_{i-1},
// and joint i rotates it about (revolute) or translates it along (prismatic) its own `axis`.
// So `base` is URDF's first joint origin and links[i].frame is joint i+1's origin.
//
// Coriolis terms: KDL gives C(q, qd) qd (recursive Newton-Euler with qdd = 0 and no gravity),
// used by forward dynamics and nonlinear_terms(). coriolis_matrix() builds the matrix from
// Christoffel symbols, C_ij = 1/2 sum_k (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i) qd_k, with
// dB/dq_k by 4th-order central differences of KDL's B (step 1e-3 rad or m, 4 N mass-matrix
// evaluations; error ~1e-11 relative): the choice for which Bdot - 2C is skew-symmetric, as
// the momentum observer (6.3) needs.
//
// Real-time use: every method below is noexcept and allocation-free when its vector/matrix
// arguments are Eigen objects of the right size (Ref binds them without copying; an
// expression such as `q + dq` would be evaluated into a heap temporary); a size mismatch is a
// programmer error and terminates. The methods are const but use a per-object workspace: one
// KdlArm per thread (copies get their own; a moved-from KdlArm may only be assigned or destroyed).
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "teletune/control/robot_model.hpp"
#include "teletune/control/switching.hpp"
#include "teletune/core/json.hpp"
#include "teletune/sim/trace.hpp"

namespace teletune::sim {

enum class JointType { kRevolute, kPrismatic };
enum class JointAxis { kX, kY, kZ };

/// A fixed transform: translation, then roll-pitch-yaw about the fixed x, y, z axes
/// (R = Rz(yaw) Ry(pitch) Rx(roll), as URDF and KDL::Rotation::RPY).
struct FixedFrame {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();          ///< [rad]
};

struct ArmLink {
  std::string name;
  JointType joint = JointType::kRevolute;
  JointAxis axis = JointAxis::kZ;
  FixedFrame frame;                                 ///< link frame -> next joint (last: tool point)
  double mass = 1.0;                                ///< [kg], > 0
  Eigen::Vector3d com = Eigen::Vector3d::Zero();    ///< centre of mass in the link frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity() * 1e-3;  ///< about the COM [kg m^2], SPD
  double friction = 0.0;                            ///< viscous [N m s/rad] or [N s/m], >= 0
};

struct ArmModel {
  std::string name, description, source;
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  ///< world frame [m/s^2]
  FixedFrame base;                                             ///< world -> link 1 frame
  std::vector<ArmLink> links;                                  ///< base to tip
};

/// Throws std::invalid_argument naming the field ("links[2].mass: ...") unless the model is
/// usable: at least one link, finite numbers, mass > 0, friction >= 0, inertia symmetric
/// positive definite with principal moments satisfying the triangle inequality.
void validate_arm_model(const ArmModel& m);
/// Parses an arm model document; InputError (exit 3) naming file and JSON path.
ArmModel arm_model_from_json(const Json& doc, const std::string& file);
/// Reads and parses an arm model file.
ArmModel load_arm_model(const std::string& path);
/// The document of a model (round-trips through arm_model_from_json).
Json arm_model_to_json(const ArmModel& m);
/// The model with every mass and rotational inertia multiplied by `factor` (> 0), centres of
/// mass and kinematics unchanged: B, C and g scale by `factor` (a mis-estimated model; 0.8 is
/// the "n underestimated by 20 %" of thesis 5.5). Friction is kept.
ArmModel scaled_inertial(const ArmModel& m, double factor);

/// The arm's dynamics and kinematics, evaluated by KDL. Sizes: joints() = n; vectors n x 1,
/// B and C n x n, the Jacobian 6 x n (rows: linear velocity of the tool point, then angular
/// velocity, both in world axes; KDL's convention).
class KdlArm {
 public:
  using VecIn = Eigen::Ref<const Eigen::VectorXd>;
  using VecOut = Eigen::Ref<Eigen::VectorXd>;
  using MatOut = Eigen::Ref<Eigen::MatrixXd>;

  /// std::invalid_argument when validate_arm_model() rejects the model.
  explicit KdlArm(const ArmModel& model);
  KdlArm(const KdlArm& other);
  KdlArm& operator=(const KdlArm& other);
  KdlArm(KdlArm&&) noexcept;
  KdlArm& operator=(KdlArm&&) noexcept;
  ~KdlArm();

  int joints() const noexcept;
  const ArmModel& model() const noexcept;

  /// B(q) (KDL composite rigid body).
  void inertia(VecIn q, MatOut B) const noexcept;
  /// C(q, qd) qd (KDL recursive Newton-Euler, qdd = 0, no gravity).
  void coriolis_qd(VecIn q, VecIn qd, VecOut c) const noexcept;
  /// C(q, qd) from Christoffel symbols of finite-difference dB/dq (see the top of this file).
  void coriolis_matrix(VecIn q, VecIn qd, MatOut C) const noexcept;
  /// g(q) (KDL recursive Newton-Euler, qd = qdd = 0).
  void gravity(VecIn q, VecOut g) const noexcept;
  /// C(q, qd) qd + g(q) in one recursive Newton-Euler pass (friction not included).
  void nonlinear_terms(VecIn q, VecIn qd, VecOut n) const noexcept;
  /// F qd, the viscous friction torque.
  void friction_torque(VecIn qd, VecOut f) const noexcept;
  /// tau = B qdd + C qd + g + F qd.
  void inverse_dynamics(VecIn q, VecIn qd, VecIn qdd, VecOut tau) const noexcept;
  /// qdd = B^-1 (tau - C qd - g - F qd) (Cholesky of B).
  void forward_dynamics(VecIn q, VecIn qd, VecIn tau, VecOut qdd) const noexcept;
  /// One classical RK4 step of length h [s] with tau held (zero-order hold).
  void rk4_step(VecOut q, VecOut qd, VecIn tau, double h) const noexcept;
  /// Tool point position (origin of the last link's `frame`) in the world frame [m].
  void tool_position(VecIn q, Eigen::Vector3d& x) const noexcept;
  /// Tool point position and orientation (rotation matrix, world from tool) in the world frame.
  void tool_pose(VecIn q, Eigen::Vector3d& x, Eigen::Matrix3d& R) const noexcept;
  /// Geometric Jacobian of the tool point, 6 x n.
  void jacobian(VecIn q, MatOut J) const noexcept;
  /// Jdot(q, qd) qd, 6 x 1 (same rows as jacobian()).
  void jacobian_dot_qd(VecIn q, VecIn qd, Eigen::Ref<Eigen::Matrix<double, 6, 1>> Jdqd) const noexcept;
  /// Centre of mass of link i in the world frame [m].
  void link_com(VecIn q, int i, Eigen::Vector3d& c) const noexcept;
  /// 1/2 qd' B qd [J].
  double kinetic_energy(VecIn q, VecIn qd) const noexcept;
  /// -sum_i m_i gravity . c_i, zero with every centre of mass at the world origin [J].
  double potential_energy(VecIn q) const noexcept;
  /// kinetic + potential [J].
  double energy(VecIn q, VecIn qd) const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A KdlArm as the control::RobotModel<N, NT> of lib/control. Task x = T(q): the first NT
/// coordinates (x; x, y; x, y, z) of the tool position, with the matching Jacobian rows.
/// coriolis() is the Christoffel matrix (4 N mass-matrix evaluations), nonlinear_terms() the
/// cheaper single recursive Newton-Euler pass. Every override is noexcept and allocation-free
/// (fixed-size arguments bind to the KdlArm's Ref parameters; the 6 x N Jacobian workspace is
/// a member). One instance per thread.
template <int N, int NT>
class KdlRobotModel final : public control::RobotModel<N, NT> {
 public:
  static_assert(NT >= 1 && NT <= 3, "KdlRobotModel: the task is the tool position (NT = 1, 2 or 3)");
  using Base = control::RobotModel<N, NT>;
  using typename Base::Jacobian;
  using typename Base::JointMatrix;
  using typename Base::JointVector;
  using typename Base::TaskVector;

  /// std::invalid_argument when the chain does not have N joints (or the model is invalid).
  explicit KdlRobotModel(const ArmModel& model) : KdlRobotModel(KdlArm(model)) {}
  explicit KdlRobotModel(KdlArm arm) : arm_(std::move(arm)) {
    if (arm_.joints() != N)
      throw std::invalid_argument("KdlRobotModel<" + std::to_string(N) + ">: the arm model has " +
                                  std::to_string(arm_.joints()) + " joints");
  }
  const KdlArm& arm() const noexcept { return arm_; }

  void inertia(const JointVector& q, JointMatrix& B) const noexcept override { arm_.inertia(q, B); }
  void coriolis(const JointVector& q, const JointVector& qd, JointMatrix& C) const noexcept override {
    arm_.coriolis_matrix(q, qd, C);
  }
  void gravity(const JointVector& q, JointVector& g) const noexcept override { arm_.gravity(q, g); }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    Eigen::Vector3d p;
    arm_.tool_position(q, p);
    x = p.template head<NT>();
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {
    arm_.jacobian(q, J6_);
    J = J6_.template topRows<NT>();
  }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& Jdqd) const noexcept override {
    Eigen::Matrix<double, 6, 1> a;
    arm_.jacobian_dot_qd(q, qd, a);
    Jdqd = a.template head<NT>();
  }
  void nonlinear_terms(const JointVector& q, const JointVector& qd, JointVector& n) const noexcept override {
    arm_.nonlinear_terms(q, qd, n);
  }

 private:
  KdlArm arm_;
  mutable Eigen::Matrix<double, 6, N> J6_;
};

/// A robot model whose nonlinear terms n = C qd + g are those of `base` times `scale`, its inertia
/// B and kinematics exactly `base`'s: thesis 5.5's mis-estimated feedback linearisation
/// n_hat = 0.8 n (C and g underestimated by 20 %, B exact). coriolis() and gravity() are scaled
/// too, so n_hat = C_hat qd + g_hat. Holds a reference to `base` (which must outlive it).
template <int N, int NT>
class NonlinearScaledModel final : public control::RobotModel<N, NT> {
 public:
  using Base = control::RobotModel<N, NT>;
  using typename Base::Jacobian;
  using typename Base::JointMatrix;
  using typename Base::JointVector;
  using typename Base::TaskVector;

  /// std::invalid_argument unless scale is finite and >= 0.
  NonlinearScaledModel(const Base& base, double scale) : base_(base), scale_(scale) {
    if (!std::isfinite(scale) || !(scale >= 0.0))
      throw std::invalid_argument("NonlinearScaledModel: scale must be finite and >= 0");
  }
  double scale() const noexcept { return scale_; }

  void inertia(const JointVector& q, JointMatrix& B) const noexcept override { base_.inertia(q, B); }
  void coriolis(const JointVector& q, const JointVector& qd, JointMatrix& C) const noexcept override {
    base_.coriolis(q, qd, C);
    C *= scale_;
  }
  void gravity(const JointVector& q, JointVector& g) const noexcept override {
    base_.gravity(q, g);
    g *= scale_;
  }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override { base_.forward_kinematics(q, x); }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override { base_.jacobian(q, J); }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& Jdqd) const noexcept override {
    base_.jacobian_dot_qd(q, qd, Jdqd);
  }
  void nonlinear_terms(const JointVector& q, const JointVector& qd, JointVector& n) const noexcept override {
    base_.nonlinear_terms(q, qd, n);
    n *= scale_;
  }

 private:
  const Base& base_;
  double scale_;
};

// ------------------------------------------------------------------ closed-loop simulation

/// Joint reference at time t [s]: position [rad | m], velocity, acceleration (sized n).
using JointReference = std::function<void(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd)>;
/// q_ref(t) = center + amplitude .* sin(2 pi frequency t), frequency [Hz].
JointReference sine_reference(const Eigen::VectorXd& center, const Eigen::VectorXd& amplitude, double frequency);
/// Quintic (minimum-jerk) rest-to-rest move from `from` to `to` over [0, duration], then held.
JointReference quintic_reference(const Eigen::VectorXd& from, const Eigen::VectorXd& to, double duration);

enum class ArmControllerKind {
  kComputedTorque,  ///< v = qdd_ref + kd (qd_ref - qd) + kp (q_ref - q), then inverse dynamics (3.1)
  kJointSmc,        ///< control::JointSmc<N> (5.4)-(5.7) with k = 1, then inverse dynamics (3.1)
  /// The joint impedance (5.4) alone: v = v^eq of (5.7), no sliding term (thesis 5.5's "no SMC").
  kJointImpedance,
};
/// The sliding term of the joint SMC: first order K s(Sigma) (sign, saturation or sigmoid), or
/// the super-twisting algorithm (3.59) on each joint's Sigma (control::SuperTwisting).
enum class ArmSlidingLaw { kFirstOrder, kSuperTwisting };
const char* to_string(ArmControllerKind k);
bool arm_controller_from_string(const std::string& s, ArmControllerKind& k);

struct ArmSimOptions {
  ArmControllerKind controller = ArmControllerKind::kComputedTorque;
  double duration = 5.0;  ///< [s]
  double T = 0.004;       ///< controller sample time, zero-order hold [s]
  int substeps = 10;      ///< RK4 steps per sample
  // computed torque
  double kp = 400.0;  ///< [1/s^2] (with kd = 40: critically damped at 20 rad/s)
  double kd = 40.0;   ///< [1/s]
  // joint SMC (broadcast to every joint; thesis 5.5 uses Bbar = I, Cbar = 10 I, gbar = 25 I)
  double smc_Bbar = 1.0;   ///< desired joint inertia [kg m^2]
  double smc_Cbar = 10.0;  ///< desired joint damping [N m s/rad]
  double smc_gbar = 25.0;  ///< desired joint stiffness [N m/rad]
  double smc_K = 20.0;     ///< sliding gain [rad/s^2] (rejects a 20 % model error on the 7-DOF example)
  double smc_phi = 0.05;   ///< boundary layer [N m s]
  control::Switching smc_switching = control::Switching::kSaturation;
  ArmSlidingLaw smc_law = ArmSlidingLaw::kFirstOrder;
  double smc_k1 = 20.0;  ///< super-twisting proportional gain [(N m s)^{1/2} / s^2 per unit Bbar]
  double smc_k2 = 50.0;  ///< super-twisting integral gain [rad/s^3]
  bool smc_integral_sliding = true;  ///< ISMC: Sigma = sigma - sigma(t0) (theorem 3.3)
  /// The controller's model's n = C qd + g is the model arm's times this factor, its inertia exact
  /// (NonlinearScaledModel; 0.8 = thesis 5.5's n_hat = 0.8 n).
  double model_nonlinear_scale = 1.0;
  bool compensate_friction = true;  ///< add the model's F qd to the torque
  double torque_limit = std::numeric_limits<double>::infinity();  ///< |tau_i| clip [N m]
  Eigen::VectorXd q0, qd0;  ///< initial state; empty: the reference at t = 0
};
/// Throws std::invalid_argument naming the field.
void validate(const ArmSimOptions& o);

struct ArmSimResult {
  /// Sampled at every controller step k T: t, q<i>, q_ref<i>, e<i> = q_ref - q, qd<i>, tau<i>,
  /// x, y, z (tool position), E (plant energy), and sigma<i> for the joint SMC and the joint
  /// impedance (i from 1).
  Trace trace;
  double rms_error = 0.0;   ///< RMS of q_ref - q over samples and joints [rad | m]
  double max_error = 0.0;   ///< max |q_ref - q| [rad | m]
  double max_torque = 0.0;  ///< max |tau_i| commanded [N m | N]
  long saturated_steps = 0; ///< samples where a torque was clipped
  bool diverged = false;    ///< state became non-finite (the run stops there)
};

/// Closed loop: the controller (on `model`, the arm the controller knows, as a
/// KdlRobotModel<N, 3> wrapped in NonlinearScaledModel with opt.model_nonlinear_scale) runs every T on the sampled state of `plant` (the real arm), its torque
/// held over the sample while the plant is integrated by RK4 with T/substeps steps. Joint
/// counts 1..7; std::invalid_argument for other sizes, mismatched plant/model, bad options.
ArmSimResult simulate_arm(const KdlArm& plant, const KdlArm& model, const JointReference& ref,
                          const ArmSimOptions& opt = {});

}  // namespace teletune::sim

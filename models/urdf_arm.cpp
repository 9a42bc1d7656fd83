// settle/models: a serial arm from a URDF file (urdf_arm.hpp).
#include "models/urdf_arm.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <fmt/core.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

namespace settle::models {
namespace {

[[noreturn]] void bad(const std::string& path, const std::string& what) {
  throw std::invalid_argument(fmt::format("{}: {}", path, what));
}

// urdfdom reports why it refused a file through console_bridge, on stderr by default: the
// first error is kept for the one-line message instead.
class KeepFirstError final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first.empty()) first = text;
  }
  std::string first;
};

urdf::ModelInterfaceSharedPtr parse(const std::string& path) {
  // A device or a FIFO would be read forever: a regular file of at most 16 MiB only.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    bad(path, "cannot read the URDF file (not a regular file)");
  if (const auto bytes = std::filesystem::file_size(path, ec); !ec && bytes > (16u << 20))
    bad(path, "cannot read the URDF file (larger than 16 MiB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path, fmt::format("cannot read the URDF file ({})", std::strerror(errno)));
  std::ostringstream ss;
  ss << in.rdbuf();
  static std::mutex m;  // console_bridge's handler is process-wide
  const std::lock_guard<std::mutex> lock(m);
  KeepFirstError keep;
  console_bridge::useOutputHandler(&keep);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(ss.str());
  } catch (const std::exception& e) {
    keep.first = e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    std::string why = keep.first;
    for (char& c : why)
      if (static_cast<unsigned char>(c) < 0x20) c = ' ';
    bad(path, "not a valid URDF" + (why.empty() ? std::string() : " (" + why + ")"));
  }
  return model;
}

KDL::Frame frame(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}

const char* type_name(int t) {
  switch (t) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

// The chain from base to tip, checked, with the true plant's changes when spec.truth is set.
KDL::Chain build(const UrdfSpec& spec, UrdfJoints* out) {
  const std::string& path = spec.path;
  const auto model = parse(path);
  // urdfdom links a link to its children by shared_ptr: a file whose joints close a loop makes
  // a cycle that would never be freed. The links are unhooked when this returns or throws.
  struct Unhook {
    const urdf::ModelInterfaceSharedPtr& m;
    ~Unhook() {
      for (auto& [name, l] : m->links_)
        if (l) l->child_links.clear();
    }
  } unhook{model};
  // A URDF is a tree: a link that is the child of two joints closes a loop (urdfdom keeps one
  // of them and would silently simulate an open chain).
  std::map<std::string, std::string> parent_of;  // child link -> the joint above it
  for (const auto& [name, j] : model->joints_) {
    if (!j) continue;
    const auto [it, fresh] = parent_of.emplace(j->child_link_name, name);
    if (!fresh)
      bad(path, fmt::format("joint \"{}\" closes a loop: link \"{}\" is already the child of joint \"{}\" (a URDF is a tree; "
                            "closed chains are not supported)", std::max(name, it->second), j->child_link_name, std::min(name, it->second)));
  }
  auto links = [&] {
    std::vector<std::string> names;
    for (const auto& [name, l] : model->links_) names.push_back(name);
    std::string t;
    for (std::size_t i = 0; i < names.size() && i < 12; ++i) t += fmt::format("{}\"{}\"", i ? ", " : "", names[i]);
    return t + (names.size() > 12 ? fmt::format(" and {} more", names.size() - 12) : "");
  };
  if (!model->getLink(spec.base)) bad(path, fmt::format("no link \"{}\" (plant.base_link); its links are {}", spec.base, links()));
  auto tip = model->getLink(spec.tip);
  if (!tip) bad(path, fmt::format("no link \"{}\" (plant.tip_link); its links are {}", spec.tip, links()));
  // From the tip up to the base, then reversed; a link met twice on the way is a loop.
  std::vector<urdf::JointConstSharedPtr> joints;
  std::set<std::string> visited;
  for (urdf::LinkConstSharedPtr l = tip; l->name != spec.base;) {
    if (!visited.insert(l->name).second)
      bad(path, fmt::format("joint \"{}\" closes a loop: it leads back to link \"{}\" (a URDF is a tree; closed chains are not "
                            "supported)", joints.front()->name, l->name));
    const auto j = l->parent_joint;
    if (!j) bad(path, fmt::format("link \"{}\" is not below link \"{}\": no chain between them", spec.tip, spec.base));
    joints.insert(joints.begin(), j);
    l = model->getLink(j->parent_link_name);
    if (!l) bad(path, fmt::format("joint \"{}\": no parent link \"{}\"", j->name, j->parent_link_name));
  }
  UrdfJoints info;
  std::vector<double> effort, damping, friction, lower, upper;
  KDL::Chain chain;
  int k = -1;  // the movable joint whose links these are (-1: fixed to the base)
  for (const auto& j : joints) {
    const KDL::Frame F = frame(j->parent_to_joint_origin_transform);
    const KDL::Vector axis = F.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint kj(j->name, KDL::Joint::Fixed);
    switch (j->type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: kj = KDL::Joint(j->name, F.p, axis, KDL::Joint::RotAxis); break;
      case urdf::Joint::PRISMATIC: kj = KDL::Joint(j->name, F.p, axis, KDL::Joint::TransAxis); break;
      case urdf::Joint::FIXED: break;
      default:
        bad(path, fmt::format("joint \"{}\": type \"{}\" is not supported (revolute, continuous, prismatic, fixed)", j->name,
                              type_name(j->type)));
    }
    if (j->mimic)
      bad(path, fmt::format("joint \"{}\": <mimic> is not supported (each movable joint is a degree of freedom)", j->name));
    if (j->type != urdf::Joint::FIXED) {
      ++k;
      const double n = std::sqrt(j->axis.x * j->axis.x + j->axis.y * j->axis.y + j->axis.z * j->axis.z);
      if (!(std::abs(n - 1.0) < 1e-6)) bad(path, fmt::format("joint \"{}\": <axis> is not a unit vector (|axis| = {})", j->name, n));
      if (!j->limits || !(j->limits->effort > 0.0) || !std::isfinite(j->limits->effort))
        bad(path, fmt::format("joint \"{}\": no <limit effort> > 0 (it is the actuator limit τ_max)", j->name));
      info.names.push_back(j->name);
      effort.push_back(j->limits->effort);
      damping.push_back(j->dynamics ? j->dynamics->damping : 0.0);
      friction.push_back(j->dynamics ? j->dynamics->friction : 0.0);
      if (damping.back() < 0 || friction.back() < 0 || !std::isfinite(damping.back()) || !std::isfinite(friction.back()))
        bad(path, fmt::format("joint \"{}\": <dynamics> damping and friction must be >= 0", j->name));
      const bool bounded = j->type != urdf::Joint::CONTINUOUS;
      lower.push_back(bounded ? j->limits->lower : -std::numeric_limits<double>::infinity());
      upper.push_back(bounded ? j->limits->upper : std::numeric_limits<double>::infinity());
      if (bounded && !(lower.back() < upper.back()))
        bad(path, fmt::format("joint \"{}\": <limit lower> must be below upper (a continuous joint has none)", j->name));
    }
    const auto link = model->getLink(j->child_link_name);
    KDL::RigidBodyInertia I = KDL::RigidBodyInertia::Zero();
    if (const auto& in = link->inertial) {
      if (!(in->mass > 0.0) || !std::isfinite(in->mass))
        bad(path, fmt::format("link \"{}\": <mass> must be > 0 (got {})", link->name, in->mass));
      Eigen::Matrix3d Ic;
      Ic << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
      const double scale = std::max(1.0, Ic.cwiseAbs().maxCoeff());
      if (!Ic.allFinite() || Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(Ic).eigenvalues().minCoeff() < -1e-12 * scale)
        bad(path, fmt::format("link \"{}\": <inertia> is not positive semi-definite (a point mass has zero inertia)", link->name));
      double m = in->mass, si = 1.0;
      if (spec.truth && k >= 0) {
        m *= spec.truth->mass_scale[k];
        si = spec.truth->inertia_scale[k];
      }
      const KDL::Frame Fi = frame(in->origin);
      // URDF gives the inertia about the COM in the <inertial> frame; KDL about the COM in
      // the link frame.
      const KDL::RigidBodyInertia rotated =
          KDL::Frame(Fi.M) * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(),
                                                   KDL::RotationalInertia(si * in->ixx, si * in->iyy, si * in->izz, si * in->ixy,
                                                                          si * in->ixz, si * in->iyz));
      I = KDL::RigidBodyInertia(m, Fi.p, rotated.getRotationalInertia());
    }
    if (spec.truth && link->name == spec.tip && spec.truth->payload_mass > 0.0) {
      const auto& c = spec.truth->payload_com;
      const auto& p = spec.truth->payload_inertia;
      I = I + KDL::RigidBodyInertia(spec.truth->payload_mass, KDL::Vector(c[0], c[1], c[2]),
                                    KDL::RotationalInertia(p[0], p[1], p[2], p[3], p[4], p[5]));
    }
    chain.addSegment(KDL::Segment(link->name, kj, F, I));
  }
  info.joints = static_cast<int>(info.names.size());
  if (info.joints == 0) bad(path, fmt::format("no movable joint between link \"{}\" and link \"{}\"", spec.base, spec.tip));
  if (info.joints > kMaxJoints) bad(path, fmt::format("{} movable joints; settle handles at most {}", info.joints, kMaxJoints));
  auto vec = [](const std::vector<double>& v) { return VecN(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()))); };
  info.effort = vec(effort);
  info.damping = vec(damping);
  info.friction = vec(friction);
  info.lower = vec(lower);
  info.upper = vec(upper);
  if (out) *out = std::move(info);
  return chain;
}

}  // namespace

UrdfJoints read_urdf_joints(const std::string& path, const std::string& base, const std::string& tip) {
  UrdfSpec spec;
  spec.path = path;
  spec.base = base;
  spec.tip = tip;
  UrdfJoints j;
  build(spec, &j);
  return j;
}

struct UrdfArm::Impl {
  KDL::Chain chain;
  UrdfJoints info;
  int n = 0;
  VecN armature;
  KDL::Vector grav;
  std::unique_ptr<KDL::ChainDynParam> dyn;
  std::unique_ptr<KDL::ChainIdSolver_RNE> rne;
  mutable KDL::JntArray q, qd, zero, out;
  mutable KDL::Wrenches no_wrench;
  mutable KDL::JntSpaceInertiaMatrix H;
  void start() {
    n = static_cast<int>(chain.getNrOfJoints());
    dyn = std::make_unique<KDL::ChainDynParam>(chain, grav);
    rne = std::make_unique<KDL::ChainIdSolver_RNE>(chain, grav);
    no_wrench.assign(chain.getNrOfSegments(), KDL::Wrench::Zero());
    q.resize(static_cast<unsigned>(n));
    qd.resize(static_cast<unsigned>(n));
    zero.resize(static_cast<unsigned>(n));
    KDL::SetToZero(zero);
    out.resize(static_cast<unsigned>(n));
    H.resize(static_cast<unsigned>(n));
  }
  void set_q(const VecN& x) const {
    for (int i = 0; i < n; ++i) q(static_cast<unsigned>(i)) = x[i];
  }
};

UrdfArm::UrdfArm(const UrdfSpec& spec) : impl_(std::make_unique<Impl>()) {
  UrdfJoints& info = impl_->info;
  impl_->chain = build(spec, &info);
  impl_->grav = KDL::Vector(spec.gravity[0], spec.gravity[1], spec.gravity[2]);
  impl_->armature = spec.armature.size() ? spec.armature : VecN::Zero(info.joints);
  if (impl_->armature.size() != info.joints)
    bad(spec.path, fmt::format("{} armature values for {} movable joints", impl_->armature.size(), info.joints));
  impl_->start();
  // A moving link without mass and no armature leaves M singular: refused here, not as a
  // failed factorisation in the middle of a run.
  MatN M;
  mass(VecN::Zero(impl_->n), M);
  if (M.llt().info() != Eigen::Success)
    bad(spec.path, "M(q) is not positive definite at q = 0 (a moving link without mass and no armature?)");
}

UrdfArm::UrdfArm(const UrdfArm& o) : impl_(std::make_unique<Impl>()) {
  impl_->chain = o.impl_->chain;
  impl_->info = o.impl_->info;
  impl_->grav = o.impl_->grav;
  impl_->armature = o.impl_->armature;
  impl_->start();
}

UrdfArm::~UrdfArm() = default;

int UrdfArm::joints() const { return impl_->n; }

const UrdfJoints& UrdfArm::joint_info() const { return impl_->info; }

void UrdfArm::mass(const VecN& q, MatN& M) const {
  impl_->set_q(q);
  impl_->dyn->JntToMass(impl_->q, impl_->H);
  M = impl_->H.data;
  M.diagonal() += impl_->armature;
}

void UrdfArm::coriolis(const VecN&, const VecN&, MatN&) const {
  throw std::logic_error("UrdfArm gives C(q, q') q' only (coriolis_qd)");
}

void UrdfArm::coriolis_qd(const VecN& q, const VecN& qd, VecN& c) const {
  impl_->set_q(q);
  for (int i = 0; i < impl_->n; ++i) impl_->qd(static_cast<unsigned>(i)) = qd[i];
  impl_->dyn->JntToCoriolis(impl_->q, impl_->qd, impl_->out);
  c = impl_->out.data;
}

void UrdfArm::gravity(const VecN& q, VecN& G) const {
  impl_->set_q(q);
  impl_->dyn->JntToGravity(impl_->q, impl_->out);
  G = impl_->out.data;
}

void UrdfArm::bias(const VecN& q, const VecN& qd, VecN& h) const {
  impl_->set_q(q);
  for (int i = 0; i < impl_->n; ++i) impl_->qd(static_cast<unsigned>(i)) = qd[i];
  if (impl_->rne->CartToJnt(impl_->q, impl_->qd, impl_->zero, impl_->no_wrench, impl_->out) < 0)
    throw std::runtime_error("KDL's recursive Newton-Euler solver failed");
  h = impl_->out.data;
}

double UrdfArm::potential(const VecN& q) const {
  // P = -sum m_i g . c_i over the segments, c_i the COM in the base frame (G = dP/dq).
  KDL::Frame F = KDL::Frame::Identity();
  double P = 0.0;
  unsigned j = 0;
  for (unsigned s = 0; s < impl_->chain.getNrOfSegments(); ++s) {
    const KDL::Segment& seg = impl_->chain.getSegment(s);
    const bool moves = seg.getJoint().getType() != KDL::Joint::Fixed;
    F = F * seg.pose(moves ? q[static_cast<Eigen::Index>(j)] : 0.0);
    if (moves) ++j;
    const KDL::RigidBodyInertia& I = seg.getInertia();
    P -= I.getMass() * KDL::dot(impl_->grav, F * I.getCOG());
  }
  return P;
}

std::unique_ptr<RobotModel> UrdfArm::clone() const { return std::make_unique<UrdfArm>(*this); }

}  // namespace settle::models

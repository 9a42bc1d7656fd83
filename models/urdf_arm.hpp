// settle/models: any serial arm from a URDF file (issue 15). urdfdom parses the file; the
// chain from a base link to a tip link is built here as an Orocos KDL chain, and KDL's
// ChainDynParam gives M(q), C(q, q')q' and G(q). The scenario adds what URDF has no element
// for: rotor inertia (armature, on M's diagonal) and, for the true plant only, per-link mass
// and inertia scale factors and a tip payload (MODEL.md §1's 20 % uncertainty, generalised).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "models/arm.hpp"

namespace settle::models {

// What a URDF chain says per joint, for the scenario's defaults.
struct UrdfJoints {
  int joints = 0;
  std::vector<std::string> names;     // the movable joints from base to tip
  VecN effort, damping, friction;     // <limit effort>, <dynamics damping friction>
  VecN lower, upper;                  // position limits (-inf, inf for continuous joints)
};

// The true plant's changes to the URDF as written (the nominal model).
struct UrdfTruth {
  VecN mass_scale, inertia_scale;     // per movable joint: the links it moves up to the next joint
  double payload_mass = 0.0;          // a rigid payload fixed in the tip link's frame
  std::array<double, 3> payload_com{};             // its centre of mass [m], tip frame
  std::array<double, 6> payload_inertia{};         // ixx iyy izz ixy ixz iyz about its COM [kg m^2]
};

struct UrdfSpec {
  std::string path, base, tip;
  std::array<double, 3> gravity{0.0, 0.0, -9.81};  // in the base link's frame [m/s^2]
  VecN armature;                                   // rotor inertia per joint [kg m^2 or kg]
  const UrdfTruth* truth = nullptr;                // nullptr: the URDF as written
};

// Reads the chain's joints (types, limits, dynamics) and checks the file: a missing or
// malformed URDF, an unknown base or tip link, a tip that is not below the base, a joint type
// other than revolute, continuous, prismatic or fixed, a link mass that is not positive, an
// inertia that is not positive semi-definite, a movable joint without an effort limit > 0.
// Throws std::invalid_argument naming the file and the element.
UrdfJoints read_urdf_joints(const std::string& path, const std::string& base, const std::string& tip);

// The arm of a URDF chain. Each instance owns its KDL solver (not thread-safe: one per loop;
// clone() makes another).
class UrdfArm final : public RobotModel {
 public:
  explicit UrdfArm(const UrdfSpec& spec);  // throws std::invalid_argument, as read_urdf_joints
  ~UrdfArm() override;
  UrdfArm(const UrdfArm&);
  int joints() const override;
  void mass(const VecN& q, MatN& M) const override;
  // C is not formed (KDL gives C(q, q') q'); coriolis_qd() is.
  void coriolis(const VecN& q, const VecN& qd, MatN& C) const override;
  void coriolis_qd(const VecN& q, const VecN& qd, VecN& c) const override;
  void gravity(const VecN& q, VecN& G) const override;
  void bias(const VecN& q, const VecN& qd, VecN& h) const override;  // one RNE pass with q'' = 0
  double potential(const VecN& q) const override;
  std::unique_ptr<RobotModel> clone() const override;
  // What the file says of the chain's joints (as read_urdf_joints, without reading it again).
  const UrdfJoints& joint_info() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace settle::models

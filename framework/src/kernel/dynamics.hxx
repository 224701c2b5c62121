#pragma once
// Framework-internal: the multibody kernel's definition (dynamics.hpp declares it), so that
// dynamics*.cpp instantiate it for the engine's scalars, and the tests' reference kernel and the
// benchmark for others (Eigen's AutoDiffScalar, Ceres' Jet) without adding them to the library.
#include <cmath>

#include "spinvar/kernel/dynamics.hpp"

// Every call inside a kernel inlined, Eigen's functors and expression constructors too: GCC left
// the hyper-dual products and sums, and lean vectors' constructions, out of line, each a call
// with its operands copied. Inlining moves no rounding (no fast-math, no FMA contraction).
// Optimised builds without sanitizers only: under ASan or TSan (at -O1) the flattened kernel
// took over 18 minutes to compile. SPINVAR_NO_FLATTEN turns it off for a source whose speed
// does not matter (the tests' reference kernel).
#if defined(__GNUC__) && defined(__OPTIMIZE__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__SANITIZE_THREAD__) && !defined(SPINVAR_NO_FLATTEN)
#define SPINVAR_FLATTEN __attribute__((flatten))
#else
#define SPINVAR_FLATTEN
#endif

namespace spinvar {
namespace kernel_detail {

// a x b in the order Eigen's cross computes it, forced inline: left to the compiler, Eigen's
// cross of lean vectors stayed out of line and took a tenth of a tangent pass.
template <class A, class B>
SPINVAR_LEAN_INLINE auto cross(const Vec3<A>& a, const Vec3<B>& b) {
  using S = typename Eigen::ScalarBinaryOpTraits<A, B>::ReturnType;
  return Vec3<S>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

// Whether `body`'s frame keeps the turning frame's axes (Topology::world_axes).
inline bool world_axes(const Topology& t, int body) {
  const auto b = static_cast<std::size_t>(body);
  return body != kGround && b < t.world_axes.size() && t.world_axes[b] != 0;
}

// Rodrigues with K^2 = u u^T - I for a unit axis: fewer operations on autodiff scalars.
template <class S, class P>
SPINVAR_FLATTEN Mat3<S> rotation(const Vec3<P>& u, const S& angle) {
  using std::cos;
  using std::sin;
  const S s = sin(angle);
  const S c1 = S(1) - cos(angle);
  Mat3<S> r = (c1 * u) * u.transpose();
  for (int i = 0; i < 3; ++i) r(i, i) += S(1) - c1;
  const Vec3<S> su = s * u;
  r(0, 1) -= su(2);
  r(1, 0) += su(2);
  r(0, 2) += su(1);
  r(2, 0) -= su(1);
  r(1, 2) -= su(0);
  r(2, 1) += su(0);
  return r;
}

// Positions in X (and, when `motion`, velocities and accelerations in S) of every body frame,
// world axes.
template <class X, class S, class P>
SPINVAR_FLATTEN void kinematics(const Mechanism<P>& m, const Topology& t, double speed,
                                std::span<const X> q, std::span<const S> qd, std::span<const S> qdd,
                                bool motion, KinematicScratch<S, X>& k) {
  const std::size_t nb = m.bodies.size();
  k.resize(nb);
  const Vec3<S> zero = Vec3<S>::Zero();
  for (std::size_t i = 0; i < nb; ++i) {
    const Body<P>& b = m.bodies[i];
    const bool ground = b.parent == kGround;
    const auto p = static_cast<std::size_t>(b.parent);
    const Mat3<X> Rp = ground ? Mat3<X>::Identity() : k.R[p];
    const Vec3<X> rp = ground ? Vec3<X>(Vec3<X>::Zero()) : k.r[p];
    const int ci = t.body_coordinate[i];
    // The driven joint sits at angle 0: gravity along its axis makes the state autonomous.
    const X qi = ci >= 0 ? q[static_cast<std::size_t>(ci)] : X(0);
    // Where a frame has the turning frame's axes its rotation is the identity, and a product
    // with it is skipped: the same value to the bit (x * 1 + y * 0 is x), but for a zero's sign.
    const bool parent_world = ground || world_axes(t, b.parent);
    Vec3<X> d =
        parent_world ? Vec3<X>(b.joint_point.template cast<X>()) : Vec3<X>(Rp * b.joint_point);
    const Vec3<X> axis =
        parent_world ? Vec3<X>(b.joint_axis.template cast<X>()) : Vec3<X>(Rp * b.joint_axis);
    if (b.joint == JointType::prismatic) d += axis * qi;
    if (b.joint != JointType::revolute || ci < 0)
      k.R[i] = Rp;
    else if (parent_world)
      k.R[i] = rotation(b.joint_axis, qi);
    else
      k.R[i] = Rp * rotation(b.joint_axis, qi);
    k.r[i] = rp + d;
    k.c[i] = world_axes(t, static_cast<int>(i)) ? Vec3<X>(k.r[i] + b.com.template cast<X>())
                                                : Vec3<X>(k.r[i] + k.R[i] * b.com);
    if (!motion) continue;

    const Vec3<S> wp = ground ? zero : k.w[p];
    const Vec3<S> vp = ground ? zero : k.v[p];
    const Vec3<S> alp = ground ? zero : k.alpha[p];
    const Vec3<S> ap = ground ? zero : k.a[p];
    S rate = b.driven ? S(speed) : S(0);
    S accel = S(0);
    if (ci >= 0) {
      rate = qd[static_cast<std::size_t>(ci)];
      accel = qdd[static_cast<std::size_t>(ci)];
    }
    k.w[i] = wp;
    k.alpha[i] = alp;
    k.v[i] = vp + cross(wp, d);
    k.a[i] = ap + cross(alp, d) + cross(wp, cross(wp, d));
    if (b.joint == JointType::revolute) {
      k.w[i] += axis * rate;
      k.alpha[i] += axis * accel + cross(wp, Vec3<S>(axis * rate));
    } else if (b.joint == JointType::prismatic) {
      k.v[i] += axis * rate;
      k.a[i] += axis * accel + S(2) * cross(wp, Vec3<S>(axis * rate));
    }
  }
}

template <class S, class X, class P>
SPINVAR_LEAN_INLINE Vec3<X> point_world(const Topology& t, const KinematicScratch<S, X>& k,
                                        int body, const Vec3<P>& local) {
  if (body == kGround) return local.template cast<X>();
  const auto b = static_cast<std::size_t>(body);
  if (world_axes(t, body)) return k.r[b] + local.template cast<X>();
  return k.r[b] + k.R[b] * local;
}

template <class S, class X>
SPINVAR_LEAN_INLINE Vec3<S> point_velocity(const KinematicScratch<S, X>& k, int body,
                                           const Vec3<X>& world) {
  if (body == kGround) return Vec3<S>::Zero();
  const auto b = static_cast<std::size_t>(body);
  return k.v[b] + cross(k.w[b], Vec3<X>(world - k.r[b]));
}

template <class S, class X>
SPINVAR_LEAN_INLINE void apply_point_force(KinematicScratch<S, X>& k, int body, const Vec3<X>& x,
                                           const Vec3<S>& f) {
  if (body == kGround) return;
  const auto b = static_cast<std::size_t>(body);
  k.F[b] += f;
  k.N[b] += cross(Vec3<X>(x - k.c[b]), f);
}

}  // namespace kernel_detail

template <class S, class P, class X>
SPINVAR_FLATTEN void dynamics_residual(const Mechanism<P>& m, const Topology& t, double speed,
                                       std::span<const std::type_identity_t<X>> q,
                                       std::span<const S> qd, std::span<const S> qdd,
                                       std::span<const S> lambda, std::span<S> out,
                                       KinematicScratch<S, X>& k) {
  using std::sqrt;
  kernel_detail::kinematics<X, S, P>(m, t, speed, q, qd, qdd, true, k);
  const std::size_t nb = m.bodies.size();
  for (std::size_t i = 0; i < nb; ++i) {
    const Body<P>& b = m.bodies[i];
    const Vec3<X> e = k.c[i] - k.r[i];
    const Vec3<S> ac = k.a[i] + kernel_detail::cross(k.alpha[i], e) +
                       kernel_detail::cross(k.w[i], kernel_detail::cross(k.w[i], e));
    k.F[i] = b.mass * (m.gravity - ac);
    // Euler's equations in body axes, where the inertia tensor is constant.
    if (kernel_detail::world_axes(t, static_cast<int>(i))) {
      const Vec3<S>& wb = k.w[i];
      k.N[i] = -(b.inertia * k.alpha[i]) - kernel_detail::cross(wb, Vec3<S>(b.inertia * wb));
      continue;
    }
    const Vec3<S> wb = k.R[i].transpose() * k.w[i];
    const Vec3<S> ab = k.R[i].transpose() * k.alpha[i];
    k.N[i] =
        k.R[i] * Vec3<S>(-(b.inertia * ab) - kernel_detail::cross(wb, Vec3<S>(b.inertia * wb)));
  }
  for (const SpringDamper<P>& f : m.forces) {
    const Vec3<X> xa = kernel_detail::point_world(t, k, f.body_a, f.point_a);
    const Vec3<X> xb = kernel_detail::point_world(t, k, f.body_b, f.point_b);
    const Vec3<X> d = xb - xa;
    const X len = sqrt(d.dot(d));
    const Vec3<X> u = d / len;
    const S rate = u.dot(kernel_detail::point_velocity(k, f.body_b, xb) -
                         kernel_detail::point_velocity(k, f.body_a, xa));
    const S tension = f.stiffness * (len - f.free_length) + f.damping * rate;
    kernel_detail::apply_point_force(k, f.body_a, xa, Vec3<S>(u * tension));
    kernel_detail::apply_point_force(k, f.body_b, xb, Vec3<S>(-u * tension));
  }
  // -Phi_q^T lambda: a distance multiplier acts as a tension pulling the two points together.
  std::size_t row = 0;
  for (const CutJoint<P>& c : m.cut_joints) {
    if (lambda.empty()) break;
    const Vec3<X> xa = kernel_detail::point_world(t, k, c.body_a, c.point_a);
    const Vec3<X> xb = kernel_detail::point_world(t, k, c.body_b, c.point_b);
    const Vec3<X> d = xb - xa;
    const Vec3<X> u = d / sqrt(d.dot(d));
    const S& tension = lambda[row];
    kernel_detail::apply_point_force(k, c.body_a, xa, Vec3<S>(u * tension));
    kernel_detail::apply_point_force(k, c.body_b, xb, Vec3<S>(-u * tension));
    row += static_cast<std::size_t>(constraint_count(c.type));
  }
  // Accumulate wrenches from the leaves inward: F becomes the subtree's force, N its moment
  // about the body frame origin.
  for (std::size_t i = nb; i-- > 0;)
    k.N[i] += kernel_detail::cross(Vec3<X>(k.c[i] - k.r[i]), k.F[i]);
  for (std::size_t i = nb; i-- > 0;) {
    const int p = m.bodies[i].parent;
    if (p == kGround) continue;
    const auto pp = static_cast<std::size_t>(p);
    k.F[pp] += k.F[i];
    k.N[pp] += k.N[i] + kernel_detail::cross(Vec3<X>(k.r[i] - k.r[pp]), k.F[i]);
  }
  for (std::size_t c = 0; c < t.coordinates(); ++c) {
    const auto i = static_cast<std::size_t>(t.coordinate_body[c]);
    const Body<P>& b = m.bodies[i];
    const int p = b.parent;
    const Vec3<X> axis = p == kGround || kernel_detail::world_axes(t, p)
                             ? Vec3<X>(b.joint_axis.template cast<X>())
                             : Vec3<X>(k.R[static_cast<std::size_t>(p)] * b.joint_axis);
    out[c] = b.joint == JointType::revolute ? axis.dot(k.N[i]) : axis.dot(k.F[i]);
  }
  // Joint spring-dampers act on their coordinate directly.
  for (const JointSpring<P>& f : m.joint_springs) {
    const auto c = static_cast<std::size_t>(t.body_coordinate[static_cast<std::size_t>(f.body)]);
    out[c] -= f.stiffness * (q[c] - f.free_position) + f.damping * qd[c];
  }
}

template <class S, class P>
SPINVAR_FLATTEN void constraint_residual(const Mechanism<P>& m, const Topology& t,
                                         std::span<const S> q, std::span<S> out,
                                         KinematicScratch<S>& k, bool reuse) {
  using std::sqrt;
  if (!reuse) kernel_detail::kinematics(m, t, 0.0, q, q, q, false, k);
  std::size_t row = 0;
  for (const CutJoint<P>& c : m.cut_joints) {
    const Vec3<S> d = kernel_detail::point_world(t, k, c.body_b, c.point_b) -
                      kernel_detail::point_world(t, k, c.body_a, c.point_a);
    out[row] = sqrt(d.dot(d)) - c.length;
    row += static_cast<std::size_t>(constraint_count(c.type));
  }
}

// The explicit instantiations for one (coordinate, parameter) pair, and for a motion pass's
// scalar over Plain positions (dynamics*.cpp, by the groups of dynamics.hpp).
#define SPINVAR_DYNAMICS_INSTANTIATE(S, P)                                                        \
  template void dynamics_residual<S, P>(                                                          \
      const Mechanism<P>&, const Topology&, double, std::span<const S>, std::span<const S>,       \
      std::span<const S>, std::span<const S>, std::span<S>, KinematicScratch<S>&);                \
  template void constraint_residual<S, P>(const Mechanism<P>&, const Topology&,                   \
                                          std::span<const S>, std::span<S>, KinematicScratch<S>&, \
                                          bool);
#define SPINVAR_MOTION_INSTANTIATE(S)                                            \
  template void dynamics_residual<S, double, Plain>(                             \
      const Mechanism<double>&, const Topology&, double, std::span<const Plain>, \
      std::span<const S>, std::span<const S>, std::span<const S>, std::span<S>,  \
      KinematicScratch<S, Plain>&);

}  // namespace spinvar

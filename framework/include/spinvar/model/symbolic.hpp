#pragma once
// The scalar a plugin describes its mechanism in: a symbolic value recorded on a tape while the
// plugin builds its model, then replayed by the framework for whatever scalar its derivative
// engine uses (double, forward autodiff of any width, nested autodiff). A plugin never sees the
// derivative types, so its binary interface does not change when they do.
//
// A Value is either a constant (folded on the spot) or a node of the tape: a declared parameter
// or an operation on earlier nodes. There are no comparisons: the structure of a mechanism must
// not depend on parameter values (structural choices are the plugin's integer options).
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace spinvar {

enum class Op : std::uint8_t { parameter, add, sub, mul, div, neg, sqrt, sin, cos, exp, log };

// One node. Operand a (or b) is a node index, or -1 for the constant k. A parameter node holds
// the parameter's index in a.
struct TapeNode {
  Op op = Op::parameter;
  int a = -1, b = -1;
  double k = 0.0;
};

class Tape {
 public:
  int push(const TapeNode& n) {
    nodes_.push_back(n);
    return static_cast<int>(nodes_.size()) - 1;
  }
  const std::vector<TapeNode>& nodes() const { return nodes_; }

 private:
  std::vector<TapeNode> nodes_;
};

// The tape values are recorded on: set by the framework around a plugin's build (one per
// thread). Using a non-constant Value while none is set throws std::logic_error.
Tape& recording_tape();
class TapeRecording {
 public:
  explicit TapeRecording(Tape& t);
  ~TapeRecording();
  TapeRecording(const TapeRecording&) = delete;
  TapeRecording& operator=(const TapeRecording&) = delete;

 private:
  Tape* previous_;
};

class Value {
 public:
  Value() = default;
  Value(double c) : node_(-1), constant_(c) {}  // NOLINT: constants convert implicitly
  static Value node(int index) {
    Value v;
    v.node_ = index;
    return v;
  }
  bool is_constant() const { return node_ < 0; }
  int index() const { return node_; }
  double constant() const { return constant_; }

  Value& operator+=(const Value& o) { return *this = *this + o; }
  Value& operator-=(const Value& o) { return *this = *this - o; }
  Value& operator*=(const Value& o) { return *this = *this * o; }
  Value& operator/=(const Value& o) { return *this = *this / o; }

  friend Value operator+(const Value& x, const Value& y) { return binary(Op::add, x, y); }
  friend Value operator-(const Value& x, const Value& y) { return binary(Op::sub, x, y); }
  friend Value operator*(const Value& x, const Value& y) { return binary(Op::mul, x, y); }
  friend Value operator/(const Value& x, const Value& y) { return binary(Op::div, x, y); }
  friend Value operator-(const Value& x) { return unary(Op::neg, x); }
  friend Value operator+(const Value& x) { return x; }

  static Value binary(Op op, const Value& x, const Value& y);
  static Value unary(Op op, const Value& x);

 private:
  int node_ = -1;
  double constant_ = 0.0;
};

inline Value sqrt(const Value& x) { return Value::unary(Op::sqrt, x); }
inline Value sin(const Value& x) { return Value::unary(Op::sin, x); }
inline Value cos(const Value& x) { return Value::unary(Op::cos, x); }
inline Value exp(const Value& x) { return Value::unary(Op::exp, x); }
inline Value log(const Value& x) { return Value::unary(Op::log, x); }
// What Eigen asks of a real scalar.
inline const Value& conj(const Value& x) { return x; }
inline const Value& real(const Value& x) { return x; }
inline Value imag(const Value&) { return Value(0.0); }
inline Value abs2(const Value& x) { return x * x; }

// Replays a tape: out[i] is node i for the parameter values p. `lift` turns a double constant
// into an S (for autodiff scalars: with a zero derivative vector of the right length).
template <class S, class Lift>
void replay(const Tape& tape, std::span<const S> p, std::vector<S>& out, const Lift& lift) {
  using std::cos;
  using std::exp;
  using std::log;
  using std::sin;
  using std::sqrt;
  const auto& nodes = tape.nodes();
  out.resize(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const TapeNode& n = nodes[i];
    if (n.op == Op::parameter) {
      out[i] = p[static_cast<std::size_t>(n.a)];
      continue;
    }
    const auto arg = [&](int j) -> S {
      return j >= 0 ? out[static_cast<std::size_t>(j)] : lift(n.k);
    };
    switch (n.op) {
      case Op::add:
        out[i] = arg(n.a) + arg(n.b);
        break;
      case Op::sub:
        out[i] = arg(n.a) - arg(n.b);
        break;
      case Op::mul:
        out[i] = arg(n.a) * arg(n.b);
        break;
      case Op::div:
        out[i] = arg(n.a) / arg(n.b);
        break;
      case Op::neg:
        out[i] = -arg(n.a);
        break;
      case Op::sqrt:
        out[i] = sqrt(arg(n.a));
        break;
      case Op::sin:
        out[i] = sin(arg(n.a));
        break;
      case Op::cos:
        out[i] = cos(arg(n.a));
        break;
      case Op::exp:
        out[i] = exp(arg(n.a));
        break;
      case Op::log:
        out[i] = log(arg(n.a));
        break;
      case Op::parameter:
        break;
    }
  }
}

}  // namespace spinvar

namespace Eigen {
template <>
struct NumTraits<spinvar::Value> : NumTraits<double> {
  using Real = spinvar::Value;
  using NonInteger = spinvar::Value;
  using Nested = spinvar::Value;
  using Literal = spinvar::Value;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 2,
    MulCost = 2
  };
};
}  // namespace Eigen

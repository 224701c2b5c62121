#include "spinvar/model/symbolic.hpp"

#include <cmath>
#include <stdexcept>

namespace spinvar {
namespace {

thread_local Tape* current = nullptr;

double fold(Op op, double x, double y) {
  switch (op) {
    case Op::add:
      return x + y;
    case Op::sub:
      return x - y;
    case Op::mul:
      return x * y;
    case Op::div:
      return x / y;
    case Op::neg:
      return -x;
    case Op::sqrt:
      return std::sqrt(x);
    case Op::sin:
      return std::sin(x);
    case Op::cos:
      return std::cos(x);
    case Op::exp:
      return std::exp(x);
    case Op::log:
      return std::log(x);
    case Op::parameter:
      break;
  }
  return x;
}

}  // namespace

Tape& recording_tape() {
  if (!current)
    throw std::logic_error(
        "a parameter-dependent spinvar::Value was used outside the plugin's build phase");
  return *current;
}

TapeRecording::TapeRecording(Tape& t) : previous_(current) { current = &t; }
TapeRecording::~TapeRecording() { current = previous_; }

Value Value::binary(Op op, const Value& x, const Value& y) {
  if (x.is_constant() && y.is_constant()) return Value(fold(op, x.constant_, y.constant_));
  // Identities that keep the tape short (the common 0 * p and 1 * p of matrix expressions).
  if (op == Op::mul) {
    if ((x.is_constant() && x.constant_ == 0.0) || (y.is_constant() && y.constant_ == 0.0))
      return Value(0.0);
    if (x.is_constant() && x.constant_ == 1.0) return y;
    if (y.is_constant() && y.constant_ == 1.0) return x;
  }
  if (op == Op::add) {
    if (x.is_constant() && x.constant_ == 0.0) return y;
    if (y.is_constant() && y.constant_ == 0.0) return x;
  }
  if (op == Op::sub && y.is_constant() && y.constant_ == 0.0) return x;
  if (op == Op::div && y.is_constant() && y.constant_ == 1.0) return x;
  TapeNode n;
  n.op = op;
  n.a = x.node_;
  n.b = y.node_;
  n.k = x.is_constant() ? x.constant_ : y.constant_;
  return node(recording_tape().push(n));
}

Value Value::unary(Op op, const Value& x) {
  if (x.is_constant()) return Value(fold(op, x.constant_, 0.0));
  TapeNode n;
  n.op = op;
  n.a = x.node_;
  return node(recording_tape().push(n));
}

}  // namespace spinvar

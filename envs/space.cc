#include "envs/space.h"

#include <cmath>
#include <sstream>
#include <utility>

#include "core/errors.h"

namespace mnemo::envs {

const char* ToString(DType dtype) {
  switch (dtype) {
    case DType::kFloat32:
      return "float32";
    case DType::kFloat64:
      return "float64";
    case DType::kInt64:
      return "int64";
  }
  return "?";
}

Space Space::Box(Eigen::VectorXd low, Eigen::VectorXd high, DType dtype) {
  if (low.size() != high.size())
    ThrowInvalid("Box.high", "size " + std::to_string(high.size()) + " differs from low's " +
                                 std::to_string(low.size()));
  for (Eigen::Index i = 0; i < low.size(); ++i)
    if (std::isnan(low(i)) || std::isnan(high(i)) || low(i) > high(i))
      ThrowInvalid(
          "Box.low[" + std::to_string(i) + "]",
          "need low <= high (got " + FormatNumber(low(i)) + " > " + FormatNumber(high(i)) + ")");
  if (dtype == DType::kFloat32) {  // bounds as numpy stores them in a float32 Box
    low = low.cast<float>().cast<double>();
    high = high.cast<float>().cast<double>();
  }
  Space s;
  s.kind_ = Kind::kBox;
  s.dtype_ = dtype;
  s.low_ = std::move(low);
  s.high_ = std::move(high);
  return s;
}

Space Space::Box(int dim, double low, double high, DType dtype) {
  return Box(Eigen::VectorXd::Constant(dim, low), Eigen::VectorXd::Constant(dim, high), dtype);
}

Space Space::Discrete(int n) {
  if (n <= 0) ThrowInvalid("Discrete.n", "must be positive (got " + std::to_string(n) + ")");
  Space s;
  s.kind_ = Kind::kDiscrete;
  s.dtype_ = DType::kInt64;
  s.n_ = n;
  s.low_ = Eigen::VectorXd::Zero(1);
  s.high_ = Eigen::VectorXd::Constant(1, n - 1);
  return s;
}

bool Space::Contains(const Eigen::VectorXd& x) const {
  if (x.size() != low_.size()) return false;
  if (is_discrete()) return x(0) == std::floor(x(0)) && x(0) >= 0 && x(0) < n_;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!(x(i) >= low_(i) && x(i) <= high_(i))) return false;
  return true;
}

namespace {

// A bound as Python prints a float: "-1.0", "0.25", "inf", "-inf".
std::string PythonFloat(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << x;
  std::string text = out.str();
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

}  // namespace

std::string Space::ToString() const {
  std::ostringstream out;
  if (is_discrete()) {
    out << "Discrete(" << n_ << ")";
    return out.str();
  }
  const bool uniform =
      low_.size() > 0 && (low_.array() == low_(0)).all() && (high_.array() == high_(0)).all();
  out << "Box(";
  if (uniform) {
    out << PythonFloat(low_(0)) << ", " << PythonFloat(high_(0));
  } else {
    const auto list = [](const Eigen::VectorXd& v) {
      std::string text = "[";
      for (Eigen::Index i = 0; i < v.size(); ++i) text += (i ? " " : "") + PythonFloat(v(i));
      return text + "]";
    };
    out << list(low_) << ", " << list(high_);
  }
  out << ", (" << low_.size() << ",), " << envs::ToString(dtype_) << ")";
  return out.str();
}

}  // namespace mnemo::envs

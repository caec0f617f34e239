#include "envs/wrappers/running_mean_std.h"

#include <charconv>
#include <cmath>
#include <istream>
#include <ostream>
#include <system_error>

#include "core/errors.h"

namespace mnemo::envs {

namespace {

int CheckedDim(int dim) {
  if (dim < 0) ThrowInvalid("RunningMeanStd.dim", "must be >= 0 (got " + std::to_string(dim) + ")");
  return dim;
}

}  // namespace

RunningMeanStd::RunningMeanStd(int dim, double initial_count)
    : mean_(Eigen::VectorXd::Zero(CheckedDim(dim))),
      var_(Eigen::VectorXd::Ones(dim)),
      count_(initial_count) {
  if (!(initial_count > 0.0) || !std::isfinite(initial_count))
    ThrowInvalid("RunningMeanStd.initial_count",
                 "must be finite and > 0 (got " + FormatNumber(initial_count) + ")");
}

void RunningMeanStd::Update(const Eigen::VectorXd& x) {
  // np.var of a single sample is exactly 0.
  UpdateFromMoments(x, Eigen::VectorXd::Zero(x.size()), 1.0);
}

void RunningMeanStd::UpdateBatch(const Eigen::MatrixXd& batch) {
  if (batch.rows() == 0) return;
  if (batch.cols() != dim())
    ThrowInvalid("RunningMeanStd batch", "expected " + std::to_string(dim()) + " columns (got " +
                                             std::to_string(batch.cols()) + ")");
  const double n = static_cast<double>(batch.rows());
  // np.mean / np.var along axis 0: rows summed in order, then divided by n (two passes).
  Eigen::VectorXd batch_mean = Eigen::VectorXd::Zero(dim());
  for (Eigen::Index r = 0; r < batch.rows(); ++r)
    for (int j = 0; j < dim(); ++j) batch_mean(j) += batch(r, j);
  for (int j = 0; j < dim(); ++j) batch_mean(j) /= n;
  Eigen::VectorXd batch_var = Eigen::VectorXd::Zero(dim());
  for (Eigen::Index r = 0; r < batch.rows(); ++r)
    for (int j = 0; j < dim(); ++j) {
      const double d = batch(r, j) - batch_mean(j);
      batch_var(j) += d * d;
    }
  for (int j = 0; j < dim(); ++j) batch_var(j) /= n;
  UpdateFromMoments(batch_mean, batch_var, n);
}

void RunningMeanStd::UpdateFromMoments(const Eigen::VectorXd& batch_mean,
                                       const Eigen::VectorXd& batch_var,
                                       double batch_count) {
  if (batch_mean.size() != dim() || batch_var.size() != dim())
    ThrowInvalid("RunningMeanStd update", "expected " + std::to_string(dim()) +
                                              " entries (got mean " +
                                              std::to_string(batch_mean.size()) + ", var " +
                                              std::to_string(batch_var.size()) + ")");
  const double tot_count = count_ + batch_count;  // n' = count + batch_count
  for (int j = 0; j < dim(); ++j) {
    // The operations in Gymnasium's order, so that results agree with numpy bit for bit.
    const double delta = batch_mean(j) - mean_(j);                       // δ
    const double new_mean = mean_(j) + delta * batch_count / tot_count;  // mean'
    const double m_a = var_(j) * count_;                                 // M2 of the old
    const double m_b = batch_var(j) * batch_count;                       // M2 of the batch
    const double m2 = m_a + m_b + delta * delta * count_ * batch_count / tot_count;  // merged M2
    mean_(j) = new_mean;
    var_(j) = m2 / tot_count;  // var' = M2 / n'
  }
  count_ = tot_count;
}

void RunningMeanStd::Save(std::ostream& out) const {
  out << "running_mean_std " << dim() << "\n";
  out << "count " << stats_io::FormatHex(count_) << "\n";
  out << "mean";
  for (int j = 0; j < dim(); ++j) out << " " << stats_io::FormatHex(mean_(j));
  out << "\nvar";
  for (int j = 0; j < dim(); ++j) out << " " << stats_io::FormatHex(var_(j));
  out << "\nend\n";
}

void RunningMeanStd::Load(std::istream& in, const std::string& name) {
  using namespace stats_io;
  ExpectKeyword(in, name, "running_mean_std");
  const std::string dim_token = NextToken(in, name, "the dimension");
  int file_dim = -1;
  const auto [ptr, ec] =
      std::from_chars(dim_token.data(), dim_token.data() + dim_token.size(), file_dim);
  if (ec != std::errc() || ptr != dim_token.data() + dim_token.size() || file_dim < 0)
    ThrowInvalid(name, "dimension \"" + dim_token + "\" is not a non-negative integer");
  if (file_dim != dim())
    ThrowInvalid(name, "dimension " + std::to_string(file_dim) +
                           " in the file, but the statistics have " + std::to_string(dim()) +
                           " entries");
  ExpectKeyword(in, name, "count");
  const double count = ReadFinite(in, name, "count");
  if (!(count > 0.0)) ThrowInvalid(name, "count must be > 0 (got " + FormatNumber(count) + ")");
  Eigen::VectorXd mean(dim()), var(dim());
  ExpectKeyword(in, name, "mean");
  for (int j = 0; j < dim(); ++j) mean(j) = ReadFinite(in, name, "mean[" + std::to_string(j) + "]");
  ExpectKeyword(in, name, "var");
  for (int j = 0; j < dim(); ++j) {
    var(j) = ReadFinite(in, name, "var[" + std::to_string(j) + "]");
    if (var(j) < 0.0)
      ThrowInvalid(
          name, "var[" + std::to_string(j) + "] must be >= 0 (got " + FormatNumber(var(j)) + ")");
  }
  ExpectKeyword(in, name, "end");
  // Only now that everything parsed: the statistics change all at once or not at all.
  mean_ = std::move(mean);
  var_ = std::move(var);
  count_ = count;
}

bool RunningMeanStd::operator==(const RunningMeanStd& other) const {
  return count_ == other.count_ && mean_.size() == other.mean_.size() && mean_ == other.mean_ &&
         var_ == other.var_;
}

namespace stats_io {

std::string FormatHex(double x) {
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, x, std::chars_format::hex);
  if (ec != std::errc()) ThrowInvalid("FormatHex", "to_chars failed");
  std::string digits(buffer, ptr);  // "1.8p+1" / "-1.8p+1" / "inf"
  if (!std::isfinite(x)) return digits;
  if (digits[0] == '-') return "-0x" + digits.substr(1);
  return "0x" + digits;
}

std::string NextToken(std::istream& in, const std::string& name, const std::string& what) {
  std::string token;
  if (!(in >> token)) ThrowInvalid(name, "unexpected end of input (expected " + what + ")");
  return token;
}

void ExpectKeyword(std::istream& in, const std::string& name, const std::string& keyword) {
  const std::string token = NextToken(in, name, "\"" + keyword + "\"");
  if (token != keyword) ThrowInvalid(name, "expected \"" + keyword + "\", got \"" + token + "\"");
}

void ExpectHeader(std::istream& in, const std::string& name, const std::string& keyword) {
  ExpectKeyword(in, name, keyword);
  const std::string version = NextToken(in, name, "the format version");
  if (version != "1")
    ThrowInvalid(name, "format version \"" + version + "\" is not supported (expected 1)");
}

double ReadFinite(std::istream& in, const std::string& name, const std::string& what) {
  const std::string token = NextToken(in, name, what);
  const char* first = token.data();
  const char* last = token.data() + token.size();
  bool negative = false;
  if (first != last && *first == '-') {
    negative = true;
    ++first;
  }
  // Hexadecimal "0x1.8p+1" (std::from_chars takes the digits without the prefix) or decimal.
  std::chars_format format = std::chars_format::general;
  if (last - first > 2 && first[0] == '0' && (first[1] == 'x' || first[1] == 'X')) {
    format = std::chars_format::hex;
    first += 2;
  }
  double value = 0.0;
  const auto [ptr, ec] = (first != last && *first != '-')
                             ? std::from_chars(first, last, value, format)
                             : std::from_chars_result{first, std::errc::invalid_argument};
  if (ec == std::errc::result_out_of_range)
    ThrowInvalid(name, what + ": \"" + token + "\" is out of the range of a double");
  if (ec != std::errc() || ptr != last)
    ThrowInvalid(name, what + ": \"" + token + "\" is not a number");
  if (negative) value = -value;
  if (!std::isfinite(value)) ThrowInvalid(name, what + " must be finite (got " + token + ")");
  return value;
}

}  // namespace stats_io

}  // namespace mnemo::envs

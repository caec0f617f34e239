#include "theory/poly_mod_p.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

using Poly = std::vector<std::int64_t>;  // over F_p, ascending, no trailing zeros (0 = {})

std::int64_t Mod(std::int64_t a, std::int64_t p) {
  const std::int64_t r = a % p;
  return r < 0 ? r + p : r;
}

std::int64_t PowMod(std::int64_t base, std::int64_t e, std::int64_t p) {
  std::int64_t result = 1;
  base = Mod(base, p);
  while (e > 0) {
    if (e & 1) result = result * base % p;
    base = base * base % p;
    e >>= 1;
  }
  return result;
}

std::int64_t Inverse(std::int64_t a, std::int64_t p) {
  return PowMod(a, p - 2, p);  // Fermat: a^{p−2} = a^{−1} in F_p
}

void Trim(Poly& a) {
  while (!a.empty() && a.back() == 0) a.pop_back();
}

int Degree(const Poly& a) {
  return static_cast<int>(a.size()) - 1;  // deg 0 = −1
}

Poly Reduce(const IntPoly& f, std::int64_t p) {
  Poly a(f.size());
  for (std::size_t k = 0; k < f.size(); ++k) a[k] = Mod(f[k], p);
  Trim(a);
  return a;
}

Poly Sub(Poly a, const Poly& b, std::int64_t p) {
  if (a.size() < b.size()) a.resize(b.size(), 0);
  for (std::size_t k = 0; k < b.size(); ++k) a[k] = Mod(a[k] - b[k], p);
  Trim(a);
  return a;
}

Poly Mul(const Poly& a, const Poly& b, std::int64_t p) {
  if (a.empty() || b.empty()) return {};
  Poly c(a.size() + b.size() - 1, 0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] = (c[i + j] + a[i] * b[j]) % p;
  Trim(c);
  return c;
}

// Quotient and remainder of a by b ≠ 0.
std::pair<Poly, Poly> DivMod(Poly a, const Poly& b, std::int64_t p) {
  MNEMO_CHECK(!b.empty()) << "division by the zero polynomial";
  const int db = Degree(b);
  const std::int64_t inv_lead = Inverse(b.back(), p);
  Poly q(std::max(0, Degree(a) - db + 1), 0);
  while (Degree(a) >= db) {
    const int shift = Degree(a) - db;
    const std::int64_t factor = a.back() * inv_lead % p;  // leading term of the quotient
    q[shift] = factor;
    for (int k = 0; k <= db; ++k) a[shift + k] = Mod(a[shift + k] - factor * b[k], p);
    Trim(a);
  }
  Trim(q);
  return {q, a};
}

Poly Rem(const Poly& a, const Poly& b, std::int64_t p) {
  return DivMod(a, b, p).second;
}

Poly Monic(Poly a, std::int64_t p) {
  if (a.empty()) return a;
  const std::int64_t inv = Inverse(a.back(), p);
  for (auto& c : a) c = c * inv % p;
  return a;
}

Poly Gcd(Poly a, Poly b, std::int64_t p) {
  while (!b.empty()) {
    Poly r = Rem(a, b, p);
    a = std::move(b);
    b = std::move(r);
  }
  return Monic(a, p);
}

Poly Derivative(const Poly& a, std::int64_t p) {
  Poly d;
  for (std::size_t k = 1; k < a.size(); ++k)
    d.push_back(static_cast<std::int64_t>(k) % p * a[k] % p);
  Trim(d);
  return d;
}

// base^e mod m (square and multiply).
Poly PowModPoly(Poly base, std::int64_t e, const Poly& m, std::int64_t p) {
  Poly result = {1};
  base = Rem(base, m, p);
  while (e > 0) {
    if (e & 1) result = Rem(Mul(result, base, p), m, p);
    base = Rem(Mul(base, base, p), m, p);
    e >>= 1;
  }
  return result;
}

bool IsOddPrime(std::int64_t n) {
  if (n < 3 || n % 2 == 0) return false;
  for (std::int64_t d = 3; d * d <= n; d += 2)
    if (n % d == 0) return false;
  return true;
}

}  // namespace

std::vector<int> FactorDegreePattern(const IntPoly& f, std::int64_t p) {
  MNEMO_CHECK(IsOddPrime(p) && p < (std::int64_t(1) << 31)) << "p = " << p;
  MNEMO_CHECK(f.size() >= 2 && f.back() != 0) << "deg f >= 1 with a non-zero leading coefficient";
  if (Mod(f.back(), p) == 0) return {};  // p | lc(f)
  Poly g = Monic(Reduce(f, p), p);
  if (Degree(Gcd(g, Derivative(g, p), p)) > 0) return {};  // f mod p has a repeated factor
  // Distinct-degree factorisation: gcd(g, x^{p^k} − x) is the product of the irreducible factors
  // of degree k of what remains of g.
  std::vector<int> pattern;
  const Poly x = {0, 1};
  Poly h = x;  // x^{p^k} mod g
  for (int k = 1; 2 * k <= Degree(g); ++k) {
    h = PowModPoly(h, p, g, p);
    const Poly d = Gcd(g, Sub(h, x, p), p);
    const int dd = Degree(d);
    if (dd > 0) {
      MNEMO_CHECK(dd % k == 0) << "distinct-degree factor of degree " << dd << " for k = " << k;
      for (int i = 0; i < dd / k; ++i) pattern.push_back(k);
      g = DivMod(g, d, p).first;
      h = Rem(h, g, p);
    }
  }
  if (Degree(g) > 0) pattern.push_back(Degree(g));  // what remains is irreducible
  std::sort(pattern.rbegin(), pattern.rend());
  return pattern;
}

std::string GaloisSymmetricEvidence::Describe() const {
  const auto pattern = [](const std::vector<int>& v) {
    return fmt::format("({})", fmt::join(v, ","));
  };
  std::vector<std::string> parts;
  if (irreducible_prime) parts.push_back(fmt::format("({}) mod {}", degree, irreducible_prime));
  if (long_cycle_prime) parts.push_back(fmt::format("({},1) mod {}", degree - 1, long_cycle_prime));
  if (transposition_prime)
    parts.push_back(fmt::format("{} mod {}", pattern(transposition_pattern), transposition_prime));
  return fmt::format("{} ({} primes tried)", fmt::join(parts, ", "), primes_tried);
}

GaloisSymmetricEvidence ProveGaloisGroupSymmetric(const IntPoly& f, std::int64_t max_prime) {
  GaloisSymmetricEvidence e;
  e.degree = static_cast<int>(f.size()) - 1;
  const int n = e.degree;
  for (std::int64_t p = 3; p <= max_prime && !e.proved; p += 2) {
    if (!IsOddPrime(p)) continue;
    ++e.primes_tried;
    const std::vector<int> pat = FactorDegreePattern(f, p);
    if (pat.empty()) continue;  // Dedekind does not apply at p
    if (!e.irreducible_prime && pat == std::vector<int>{n}) e.irreducible_prime = p;
    if (!e.long_cycle_prime && pat == std::vector<int>{n - 1, 1}) e.long_cycle_prime = p;
    const int twos = static_cast<int>(std::count(pat.begin(), pat.end(), 2));
    const bool others_odd =
        std::all_of(pat.begin(), pat.end(), [](int k) { return k == 2 || k % 2 == 1; });
    if (!e.transposition_prime && twos == 1 && others_odd) {
      e.transposition_prime = p;
      e.transposition_pattern = pat;
    }
    e.proved = e.irreducible_prime && e.long_cycle_prime && e.transposition_prime;
  }
  return e;
}

}  // namespace mnemo::theory

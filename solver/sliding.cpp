// settle/solver: the Filippov weights of a sliding set (solver/sliding.hpp).
#include "solver/sliding.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

namespace settle::solver {

const char* to_string(SlideSolve r) {
  switch (r) {
    case SlideSolve::Solved: return "solved";
    case SlideSolve::Singular: return "singular";
    case SlideSolve::NoConvergence: return "no convergence";
    case SlideSolve::NonFinite: return "non-finite";
  }
  return "?";
}

void sliding_weights(int k, const SlideVec& lambda, WeightVec& w) {
  const int nv = 1 << k;
  w.resize(nv);
  for (int v = 0; v < nv; ++v) {
    double p = 1.0;
    for (int a = 0; a < k; ++a) p *= 0.5 * (1.0 + vertex_side(v, a) * lambda[a]);
    w[v] = p;
  }
}

bool SlideResult::attractive() const {
  if (status != SlideSolve::Solved) return false;
  // A side that does not move g (a continuous field across the surface) gives dR/dlambda at
  // round-off of the rates, or of a difference quotient of them: not a sliding surface.
  const double margin = 1e-8 * rate_scale;
  for (int a = 0; a < lambda.size(); ++a) {
    if (!(std::abs(lambda[a]) < 1.0)) return false;
    if (!(jacobian(a, a) < -margin)) return false;
  }
  return true;
}

SlideResult solve_sliding(int k, const double* rates, const double* target) {
  SlideResult out;
  const int nv = 1 << k;
  out.lambda.setZero(k);
  out.jacobian.setZero(k, k);
  out.weights.setZero(nv);
  double scale = 0.0, tscale = 0.0;
  for (int i = 0; i < nv * k; ++i) {
    if (!std::isfinite(rates[i])) return out;
    scale = std::max(scale, std::abs(rates[i]));
  }
  for (int a = 0; a < k; ++a) {
    if (!std::isfinite(target[a])) return out;
    tscale = std::max(tscale, std::abs(target[a]));
  }
  out.rate_scale = scale;
  const double tol = 1e-13 * std::max(scale, tscale) + 1e-300;
  SlideVec F(k);
  constexpr int kMaxIterations = 60;
  double last_res = INFINITY;
  for (int it = 0; it <= kMaxIterations; ++it) {
    out.iterations = it;
    // R(lambda) and its Jacobian: dw_v / dlambda_i = side_i(v) / 2 * prod_{l != i} (1 +
    // side_l(v) lambda_l) / 2 (products taken directly: a factor may be 0 at lambda = +-1).
    sliding_weights(k, out.lambda, out.weights);
    F.setZero();
    out.jacobian.setZero();
    for (int v = 0; v < nv; ++v) {
      const double* r = rates + static_cast<std::ptrdiff_t>(v) * k;
      for (int a = 0; a < k; ++a) F[a] += out.weights[v] * r[a];
      for (int i = 0; i < k; ++i) {
        double d = 0.5 * vertex_side(v, i);
        for (int l = 0; l < k; ++l)
          if (l != i) d *= 0.5 * (1.0 + vertex_side(v, l) * out.lambda[l]);
        for (int a = 0; a < k; ++a) out.jacobian(a, i) += d * r[a];
      }
    }
    for (int a = 0; a < k; ++a) F[a] -= target[a];
    if (!F.allFinite() || !out.jacobian.allFinite()) {
      out.status = SlideSolve::NonFinite;
      return out;
    }
    if (F.cwiseAbs().maxCoeff() <= tol) {
      out.status = SlideSolve::Solved;
      return out;
    }
    if (it == kMaxIterations) break;
    // The minimum-norm least-squares step: where two surfaces act alike (a rank-deficient
    // Jacobian) the weights are not unique but the field may be, and the smallest step
    // reaches it; where they contradict each other the residual stops falling.
    const double res = F.cwiseAbs().maxCoeff();
    Eigen::CompleteOrthogonalDecomposition<SlideMat> cod(out.jacobian);
    cod.setThreshold(1e-12);
    const bool deficient = cod.rank() < k;
    if (deficient && it > 0 && !(res < 0.5 * last_res)) {
      out.status = SlideSolve::Singular;
      return out;
    }
    last_res = res;
    const SlideVec step = cod.solve(-F);
    out.lambda += step;
    if (!out.lambda.allFinite()) {
      out.status = SlideSolve::NonFinite;
      return out;
    }
    // Far outside the box the weights mean nothing and the set cannot hold there: stop once
    // the residual there has been checked (the affine case lands exactly in one step, so
    // only a multilinear wander is cut short, and says so).
    if (out.lambda.cwiseAbs().maxCoeff() > 1e6 && it > 0) break;
  }
  out.status = SlideSolve::NoConvergence;
  return out;
}

}  // namespace settle::solver

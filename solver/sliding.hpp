// settle/solver: the Filippov weights of a sliding set (SOLVER.md item 4, docs/sliding.md).
//
// k roots slide. Vertex v (0 <= v < 2^k) is the mode with sliding root a at side
// vertex_side(v, a) = +1 when bit a of v is clear, -1 when it is set. Its field f_v is the
// system's right-hand side in that mode, and r_v[a] the rate of g_a under it. The sliding
// field is F = sum_v w_v(lambda) f_v with the product weights
//
//     w_v(lambda) = prod_a (1 + vertex_side(v, a) lambda_a) / 2,      lambda in (-1, 1)^k,
//
// (each root's sign chattering independently with the duty cycle (1 + lambda_a) / 2), and
// lambda solves the k equations
//
//     R_a(lambda) = sum_v w_v(lambda) r_v[a] = target_a          (target = -kappa g)
//
// R is multilinear in lambda; where the vertex rates are affine in the signs (the usual
// case: no piecewise function changes branch between the vertices in a way that couples two
// signs) it is affine and one Newton step is exact. The solve is Newton's method on R with
// minimum-norm least-squares steps (Eigen's complete orthogonal decomposition), so a
// rank-deficient set whose field is still determined (two switches acting alike) is solved
// too; it either converges to a residual at round-off of the rates or says why not. Nothing
// allocates.
#pragma once

#include <Eigen/Core>

namespace settle::solver {

constexpr int kMaxSliding = 6;  // at most 2^6 = 64 vertex modes

using SlideVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSliding, 1>;
using SlideMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSliding, kMaxSliding>;
using WeightVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, (1 << kMaxSliding), 1>;

inline int vertex_side(int v, int a) { return (v >> a) & 1 ? -1 : 1; }

enum class SlideSolve {
  Solved,
  Singular,       // dR/dlambda has lost rank and no weights reach the target: the surfaces
                  // contradict each other (no joint sliding), or a switch does not act on its
                  // own surface (equal rates on its two sides)
  NoConvergence,  // Newton did not reach the round-off residual (a strongly multilinear R)
  NonFinite,      // a rate or a target is not finite
};
const char* to_string(SlideSolve r);

struct SlideResult {
  SlideSolve status = SlideSolve::NonFinite;
  SlideVec lambda;    // k
  SlideMat jacobian;  // dR_a / dlambda_i at lambda (k x k)
  WeightVec weights;  // 2^k
  int iterations = 0;
  // Whether every root is held: lambda strictly inside (-1, 1) and dR_a/dlambda_a < 0
  // (the + side pushes g_a down and the - side up), by more than round-off of the rates.
  bool attractive() const;
  double rate_scale = 0.0;  // max |r_v[a]|, the round-off reference
};

// rates: 2^k rows of k entries (row v = r_v), row-major; target: k entries.
SlideResult solve_sliding(int k, const double* rates, const double* target);

// The product weights at lambda (2^k entries).
void sliding_weights(int k, const SlideVec& lambda, WeightVec& w);

}  // namespace settle::solver

#pragma once
// Designs of experiments beside plain Monte Carlo: scrambled Sobol points (quasi Monte Carlo)
// and Latin hypercube samples, as points of the unit cube, and their map onto the toleranced
// variables. Everything is seeded and computed in index order, so results do not depend on the
// thread count.
#include <Eigen/Dense>
#include <cstdint>
#include <span>
#include <vector>

#include "spinvar/model/uncertainty.hpp"
#include "spinvar/uncertainty/sampling_pipeline.hpp"

namespace spinvar {

// The standard normal quantile Phi^-1(u) for u in (0, 1), to double precision.
double normal_quantile(double u);

// The largest dimension sobol_points supports (the Joe-Kuo direction numbers in Boost.Random).
std::size_t sobol_max_dimension();

// The first n points of the d-dimensional Sobol sequence (Gray-code order, starting at the
// origin, so that the first 2^m points form a (t, m, d)-net), each coordinate scrambled by a
// hash-based nested uniform (Owen) scramble seeded by (seed, coordinate). Row-major n x d, every
// value in (0, 1). Different seeds give independent randomisations of the same net; each point
// is uniform on the cube, so estimates are unbiased. Throws std::invalid_argument if d is 0 or
// above sobol_max_dimension().
std::vector<double> sobol_points(std::size_t n, std::size_t d, std::uint64_t seed);

// Point i of that sequence alone (row i of sobol_points(n, d, seed) for any n > i), into u
// (d values), in O(32 d) operations: the sampling methods draw their points one at a time.
void sobol_point(std::size_t i, std::uint64_t seed, std::span<double> u);

// n Latin hypercube points in d dimensions: each coordinate takes one value in each of the n
// strata [k/n, (k+1)/n), in a random order per coordinate and at a random place in the stratum.
// Row-major n x d, every value in (0, 1). The order of the strata is a seeded hash permutation
// of 0..n-1 (Kensler 2013, "Correlated multi-jittered sampling", with cycle-walking), so each
// point is computed on its own, without storing the design; n < 2^32.
std::vector<double> latin_hypercube_points(std::size_t n, std::size_t d, std::uint64_t seed);

// Point i of that design alone (row i of latin_hypercube_points(n, d, seed)), into u (d values).
void latin_hypercube_point(std::size_t i, std::size_t n, std::uint64_t seed, std::span<double> u);

// Point i of the Halton sequence in u.size() dimensions (the first 25 primes as bases, cycled),
// shifted modulo 1 by a seeded rotation per coordinate (Cranley-Patterson): the optimiser's
// quasi-random starts. Values in [0, 1).
void halton_point(std::uint64_t i, std::uint64_t seed, std::span<double> u);

// Maps u (one value in (0, 1) per tolerance of c) onto a copy of the nominal parameters:
// standard normals by normal_quantile, correlated through L (L L^T = correlation(c)), then each
// variable's marginal as draw_sample does (normal with sigma = T/3, uniform on +-T through the
// Gaussian copula).
void map_unit_sample(std::span<const double> nominal, const ToleranceCase& c,
                     const Eigen::MatrixXd& correlation_factor, std::span<const double> u,
                     std::vector<double>& values);

// Statistics of x pooled over consecutive replicates of the lengths `sizes` (which sum to
// x.size()), with the standard errors of the mean and of the standard deviation taken from the
// spread of the replicates' own estimates (sd / sqrt(replicates)), as for randomised quasi Monte
// Carlo, where the s / sqrt(n) of plain Monte Carlo does not hold. NaN entries are failures.
MonteCarloPoint replicated_summary(std::span<const double> x, std::span<const double> damping,
                                   std::span<const std::size_t> sizes);

}  // namespace spinvar

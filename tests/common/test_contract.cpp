// The two contract channels (common/contract.hpp) and the checks at the stages' entries: a
// caller's bad input throws naming what was expected; a broken invariant aborts in debug builds.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <csignal>
#include <stdexcept>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/design/optimise.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/report/report.hpp"
#include "spinvar/run/accuracy_run.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "spinvar/uncertainty/collocation.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/support.hpp"

using namespace spinvar;
using Catch::Matchers::Contains;

namespace {

int check_positive(int x) {
  SPINVAR_THROW_UNLESS(x > 0, "a positive number");
  return x;
}

}  // namespace

TEST_CASE(
    "contract: a caller's bad input throws naming the function, the expectation and the "
    "condition",
    "[contract]") {
  CHECK(check_positive(3) == 3);
  CHECK_THROWS_AS(check_positive(-1), std::invalid_argument);
  CHECK_THROWS_WITH(check_positive(-1),
                    "check_positive: expected a positive number (failed: x > 0)");
}

TEST_CASE("contract: an options field against its rule", "[contract]") {
  CHECK_NOTHROW(detail::check_option(true, "Opts", "n", 0.0, "must be > 0"));
  CHECK_THROWS_WITH(detail::check_option(false, "Opts", "n", 0.25, "must be > 1"),
                    "Opts.n = 0.25: must be > 1");
  CHECK_THROWS_WITH(detail::check_option(false, "Opts", "name", "'x'", "must be known"),
                    "Opts.name = 'x': must be known");
}

TEST_CASE("contract: an invariant is evaluated in debug builds only, and aborts there",
          "[contract]") {
  int evaluated = 0;
  SPINVAR_DEMAND(++evaluated == 1);
#ifdef NDEBUG
  CHECK(evaluated == 0);
#else
  CHECK(evaluated == 1);
  // A broken invariant ends the process with SIGABRT (in a child, so that the test goes on).
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    std::freopen("/dev/null", "w", stderr);
    SPINVAR_DEMAND(evaluated == 2);
    _exit(0);
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGABRT);
#endif
}

TEST_CASE("contract: the analysis stages refuse inputs of the wrong size", "[contract]") {
  const Model& model = test::pendulum_model();
  Workspace ws;
  const std::vector<double> p = model.parameters().nominal();
  const Eigen::VectorXd rest =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.coordinates()));
  // One parameter short, and a guess of the wrong size.
  const std::vector<double> short_p(p.begin(), p.end() - 1);
  CHECK_THROWS_WITH(solve_equilibrium(model, ws, short_p, 1.0, rest),
                    Contains("one value per model parameter"));
  CHECK_THROWS_WITH(solve_equilibrium(model, ws, p, 1.0, Eigen::VectorXd::Zero(1)),
                    Contains("one value per coordinate"));
  // A design variable past the model's parameters.
  const Equilibrium eq = solve_equilibrium(model, ws, p, 1.0, rest);
  REQUIRE(eq.status == Status::ok);
  const Linearisation lin = linearise(eq);
  const ModalResult modal = modal_analysis(lin);
  const std::vector<std::size_t> vars{0, p.size()};
  CHECK_THROWS_WITH(sensitivities(model, ws, p, 1.0, eq, lin, modal, vars),
                    Contains("design variables that index the model's parameters"));
  // In range, the same call gives every column.
  const std::vector<std::size_t> good{0, p.size() - 1};
  CHECK(sensitivities(model, ws, p, 1.0, eq, lin, modal, good).dlambda.cols() == 2);
}

TEST_CASE("contract: every options struct names the field and the rule it breaks", "[contract]") {
  // Each default is valid; one field broken at a time is reported by name with its rule.
  CHECK_NOTHROW(RunOptions{}.validate());
  CHECK_NOTHROW(AccuracyRunOptions{}.validate());
  CHECK_NOTHROW(DesignRunOptions{}.validate());
  CHECK_NOTHROW(ReportOptions{}.validate());
  CHECK_NOTHROW(SamplingOptions{}.validate());
  CHECK_NOTHROW(CollocationOptions{}.validate());
  CHECK_NOTHROW(ReferenceOptions{}.validate());
  CHECK_NOTHROW(MonteCarloOptions{}.validate());

  RunOptions run;
  run.threads = -1;
  CHECK_THROWS_WITH(run.validate(), Contains("RunOptions.threads = -1: must be >= 0"));
  run.threads = 0;
  run.equilibrium.armijo = 1.5;
  CHECK_THROWS_WITH(run.validate(), Contains("EquilibriumOptions.armijo = 1.5: must be in [0, 1)"));
  // The path's step control.
  EquilibriumOptions path;
  path.min_speed_step = 0.0;
  CHECK_THROWS_WITH(path.validate(),
                    Contains("EquilibriumOptions.min_speed_step = 0: must be > 0"));
  path.min_speed_step = 0.01;
  path.mac_margin = 1.0;
  CHECK_THROWS_WITH(path.validate(),
                    Contains("EquilibriumOptions.mac_margin = 1: must be in [0, 1)"));
  path.mac_margin = 0.2;
  path.max_coordinate_move = -0.1;
  CHECK_THROWS_WITH(path.validate(), Contains("EquilibriumOptions.max_coordinate_move"));
  path.max_coordinate_move = 0.1;
  path.look_ahead = -0.01;
  CHECK_THROWS_WITH(path.validate(),
                    Contains("EquilibriumOptions.look_ahead = -0.01: must be >= 0"));
  path.look_ahead = 0.0;
  CHECK_NOTHROW(path.validate());
  AccuracyRunOptions acc;
  acc.threads = -2;
  CHECK_THROWS_WITH(acc.validate(), Contains("AccuracyRunOptions.threads = -2"));
  DesignRunOptions design;
  design.threads = -3;
  CHECK_THROWS_WITH(design.validate(), Contains("DesignRunOptions.threads = -3"));
  ReportOptions report;
  report.gnuplot.clear();
  CHECK_THROWS_WITH(report.validate(), Contains("ReportOptions.gnuplot"));
  report.plots = false;  // no plots: no program needed
  CHECK_NOTHROW(report.validate());
  SamplingOptions sampling;
  sampling.samples = 1;
  CHECK_THROWS_WITH(sampling.validate(), Contains("SamplingOptions.samples = 1: must be from 2"));
  CollocationOptions collocation;
  collocation.level = 0;
  CHECK_THROWS_WITH(collocation.validate(),
                    Contains("CollocationOptions.level = 0: must be from 1"));
  ReferenceOptions reference;
  reference.tolerance = 0.0;
  CHECK_THROWS_WITH(reference.validate(),
                    Contains("ReferenceOptions.tolerance = 0: must be in (0, 1)"));
  reference.tolerance = 1e-7;
  reference.max_intervals = 0;
  CHECK_THROWS_WITH(reference.validate(), Contains("ReferenceOptions.max_intervals = 0"));
}

// spinvar run: runs a study of any kind: sweep, accuracy or design.
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli/command.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/kernel/assembly.hpp"
#include "spinvar/report/accuracy_report.hpp"
#include "spinvar/report/design_report.hpp"
#include "spinvar/run/accuracy_run.hpp"
#include "spinvar/run/checkpoint.hpp"
#include "spinvar/run/design_run.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "spinvar/study/design_study.hpp"
#include "spinvar/study/study.hpp"
#include "spinvar/study/study_header.hpp"

namespace spinvar::cli {

int run(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar run STUDY.json [--out DIR] [--threads N]: run a study (schema in "
      "studies/README.md)");
  opts.add_options()("help,h", "show this help")("study", po::value<std::string>()->required(),
                                                 "study file")(
      "out", po::value<std::string>()->default_value("out"), "output folder")(
      "threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")(
      "no-plots", "skip the PNG plots")("quiet,q", "no progress lines on stderr")(
      "resume", "continue from the checkpoint DIR/.<study>.checkpoint of an interrupted run")(
      "max-memory", po::value<double>(),
      "refuse a run estimated above this many MiB "
      "(default: half the physical memory)");
  std::ostringstream kinds;
  kinds << "\nstudy kinds (the study's \"kind\"; without one, a sweep):\n";
  for (const StudyKind& k : study_kinds())
    kinds << "  " << std::left << std::setw(10) << k.name << k.summary << "\n";
  const std::optional<po::variables_map> parsed = parse_command(args, opts, "study", kinds.str());
  if (!parsed) return 0;  // --help
  const po::variables_map& vm = *parsed;
  const int threads = vm["threads"].as<int>();
  if (threads < 0) throw InputError("", "--threads", "expected a non-negative integer");
  const PluginRegistry reg;
  std::shared_ptr<const Model> model;
  const ParametersOf parameters_of = [&](const std::string& name, const OptionValues& options) {
    model = std::make_shared<const Model>(assembled_model(reg.load(name), options));
    return model->parameters();
  };
  const std::string file = vm["study"].as<std::string>();
  const StudyDocument document = read_study_document(file);  // parsed once, for every kind
  if (document.kind == "accuracy") {
    const AccuracyStudy study = load_accuracy_study(document, parameters_of);
    AccuracyRunOptions ao;
    ao.threads = threads;
    ao.progress = progress_lines(vm);
    const AccuracyResult result = run_accuracy_study(*model, study, ao);
    return finish_run(
        vm,
        [&](const ReportOptions& rep) {
          return write_accuracy_report(result, vm["out"].as<std::string>(), rep);
        },
        [&] { print_accuracy_summary(result, std::cout); });
  }
  if (document.kind != "sweep") {
    const DesignStudy study = load_design_study(document, parameters_of);
    DesignRunOptions ro;
    ro.threads = threads;
    ro.progress = progress_lines(vm);
    ro.stop = &g_stop;
    DesignStudyResult result;
    try {
      const StopSignals signals;
      result = run_design_study(*model, study, ro);
    } catch (const std::invalid_argument& e) {
      throw InputError(file, "", e.what());
    } catch (const Interrupted& e) {
      // An optimisation has no state to resume from short of its whole history: it runs again.
      return interrupted(e.what(),
                         "no results written (a design study starts again from the "
                         "beginning when run again)");
    }
    return finish_run(
        vm,
        [&](const ReportOptions& rep) {
          return write_design_report(result, vm["out"].as<std::string>(), rep);
        },
        [&] { print_design_summary(result, std::cout); });
  }
  const Study study = load_study(document, parameters_of);
  RunOptions ro;
  ro.threads = threads;
  ro.progress = progress_lines(vm);
  if (vm.count("max-memory")) {
    const double mib = vm["max-memory"].as<double>();
    if (!(mib > 0 && mib < 1e12))
      throw InputError("", "--max-memory", "expected a positive number of MiB");
    ro.memory_limit = static_cast<std::size_t>(mib * 1024 * 1024);
  }
  const std::filesystem::path out = vm["out"].as<std::string>();
  Checkpoint checkpoint = Checkpoint::open(checkpoint_path(out, study.name), study, model->plugin(),
                                           vm.count("resume"));
  if (ro.progress && checkpoint.resumed())
    ro.progress("resuming from " + checkpoint.file().string() + " (" +
                counted(checkpoint.finished_count(), "method run") + " finished)");
  else if (ro.progress && vm.count("resume"))
    ro.progress("no checkpoint " + checkpoint.file().string() + ": starting from the beginning");
  ro.checkpoint = &checkpoint;
  ro.stop = &g_stop;
  StudyResult result;
  try {
    const StopSignals signals;
    result = run_study(*model, study, ro);
  } catch (const Interrupted& e) {
    return interrupted(e.what(), "no results written; continue with 'spinvar run " + file +
                                     " --out " + out.string() + " --resume'");
  }
  return finish_run(
      vm,
      [&](const ReportOptions& rep) {
        auto files = write_report(result, out, rep);
        checkpoint.remove();  // the results it led to are written
        return files;
      },
      [&] { print_summary(result, std::cout); });
}

}  // namespace spinvar::cli

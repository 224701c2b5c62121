#pragma once
// Interrupting and resuming a sweep study. The checkpoint DIR/.<study>.checkpoint holds every
// finished (case, method) run and the folded blocks of the sampling run in progress, with every
// number stored bit for bit, so that a resumed run gives exactly the numbers of an uninterrupted
// one. It is written atomically (staging.hpp), at most every two seconds while the study runs
// and at once when it is stopped, and names the study file's content and the build it came
// from; a checkpoint of another study or build is refused.
//
//   Checkpoint ck = Checkpoint::open(checkpoint_path(dir, study.name), study, plugin, resume);
//   ... run_study with RunOptions::checkpoint = &ck ...
//   ck.remove();  // once the results are written
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "spinvar/common/errors.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"

namespace spinvar {

class ModelPlugin;
struct Study;

// DIR/.<study>.checkpoint
std::filesystem::path checkpoint_path(const std::filesystem::path& dir, const std::string& study);

// A hash (hex) of the files whose code makes the numbers: the framework library and the
// plugin's library. A rebuild of either changes it.
std::string build_id(const ModelPlugin& plugin);

// A hash (hex) of the study file's bytes and of the parameter values it resolved to (a model
// file it names can change them).
std::string study_hash(const Study& study);

// Time a run has taken: wall clock, and CPU time of the process over the same span.
struct RunTime {
  double wall = 0.0, cpu = 0.0;
};

class Checkpoint {
 public:
  // A finished run: its output as the method returned it, and its own time.
  struct Finished {
    MethodOutput output;
    RunTime time;
  };
  // The sampling run in progress: the blocks folded so far and the time spent on them.
  struct Partial {
    std::size_t case_index = 0, method = 0;
    SampleReduction state;
    RunTime time;
  };

  Checkpoint(std::filesystem::path file, std::string study_hash, std::string build);

  // The checkpoint of `study` at `file`: read back when `resume` is set and the file exists (an
  // InputError naming the file and the field when it is from another study file or another
  // build, or damaged), an empty one otherwise. `resumed()` tells which.
  static Checkpoint open(const std::filesystem::path& file, const Study& study,
                         const ModelPlugin& plugin, bool resume);

  const Finished* finished(std::size_t case_index, std::size_t method) const;
  const Partial* partial(std::size_t case_index, std::size_t method) const;
  std::size_t finished_count() const { return finished_.size(); }
  bool resumed() const { return resumed_; }
  const std::filesystem::path& file() const { return file_; }

  // Records a finished run (and drops the partial state of that run).
  void finish(std::size_t case_index, std::size_t method, const MethodOutput& out, RunTime time);
  // Records the state of the sampling run in progress.
  void set_partial(std::size_t case_index, std::size_t method, const SampleReduction& state,
                   RunTime time);

  // Writes the file atomically (creating its folder); throws std::runtime_error naming it.
  void write() const;
  // Removes the file (once the results it led to are written).
  void remove() const;

 private:
  std::filesystem::path file_;
  std::string study_hash_, build_;
  std::map<std::pair<std::size_t, std::size_t>, Finished> finished_;
  std::optional<Partial> partial_;
  bool resumed_ = false;
};

}  // namespace spinvar

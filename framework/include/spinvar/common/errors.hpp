#pragma once
// Bad user or plugin input: thrown with what was expected and what came.
#include <stdexcept>
#include <string>

namespace spinvar {

class InputError : public std::runtime_error {
 public:
  // what() reads "<file>: <json_path>: <message>"; either part may be empty.
  InputError(const std::string& file, const std::string& json_path, const std::string& message)
      : std::runtime_error(compose(file, json_path, message)), file_(file), path_(json_path) {}
  const std::string& file() const { return file_; }
  const std::string& json_path() const { return path_; }

 private:
  static std::string compose(const std::string& f, const std::string& p, const std::string& m) {
    std::string s;
    if (!f.empty()) s += f + ": ";
    if (!p.empty()) s += p + ": ";
    return s + m;
  }
  std::string file_, path_;
};

// A run stopped on request (SIGINT or SIGTERM): thrown by run_study when RunOptions::stop is set
// (the finished work is in its checkpoint), by optimise_design and run_design_study when
// DesignRunOptions::stop is, and by monte_carlo when MonteCarloOptions::stop is.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace spinvar

#pragma once
// A fresh directory per use, removed afterwards even when the test fails.
#include <boost/json.hpp>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace spinvar::test {

class Scratch {
 public:
  explicit Scratch(const std::string& prefix = "spinvar_test_") {
    std::random_device rd;
    for (int attempt = 0;; ++attempt) {
      dir_ = std::filesystem::temp_directory_path() /
             (prefix + std::to_string(rd()) + "_" + std::to_string(attempt));
      if (std::filesystem::create_directory(dir_)) break;
    }
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::filesystem::path write_json(const std::string& name, const boost::json::value& v) const {
    return write(name, boost::json::serialize(v));
  }

 private:
  std::filesystem::path dir_;
};

}  // namespace spinvar::test

#pragma once
// What every study file has, whatever its kind: the parsed document and the shared header
// fields (schema: studies/README.md).
#include <boost/json.hpp>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/model/model.hpp"

namespace spinvar {

// A study file parsed once: what the reader of its kind starts from.
struct StudyDocument {
  std::filesystem::path file;  // as given
  boost::json::object source;  // the study as read
  std::string kind;            // "sweep" (no "kind"), "optimise", "allocate" or "accuracy"
};

// A value of a study's "kind" and what such a study does, for the reader's messages and help.
struct StudyKind {
  std::string_view name, summary;
};
// Every kind, the default ("sweep", a study without "kind") first.
const std::vector<StudyKind>& study_kinds();

// Parses a study file and reads its "kind". Throws InputError for a file that is not a JSON
// object or an unknown kind.
StudyDocument read_study_document(const std::filesystem::path& file);

// The kind of a study file: read_study_document(file).kind.
std::string study_kind(const std::filesystem::path& file);

// The fields every study kind shares, read by one reader.
struct StudyHeader {
  std::filesystem::path file;      // the study file as given
  std::string name;                // "study"
  std::string description;         // optional "description"
  std::string plugin;              // "plugin"
  std::filesystem::path model;     // "model" resolved against the study's folder; empty if absent
  OptionValues options;            // the model file's "options" (structural, fix the parameters)
  std::vector<double> parameters;  // plugin nominal, then the model file, then "set"
  boost::json::object source;      // the study as read
};

}  // namespace spinvar

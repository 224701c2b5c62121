#include "spinvar/study/study_header.hpp"

#include <algorithm>

#include "io/json_reader.hpp"

namespace spinvar {

const std::vector<StudyKind>& study_kinds() {
  static const std::vector<StudyKind> kinds = {
      {"sweep", "the frequencies' mean and spread over a range of speeds, by each method"},
      {"optimise", "nominal values that minimise an objective within constraints"},
      {"allocate", "relative tolerances at the lowest cost within constraints"},
      {"accuracy", "each method's error against its run time at a few speeds"}};
  return kinds;
}

StudyDocument read_study_document(const std::filesystem::path& file) {
  std::vector<std::string> kinds;
  for (const StudyKind& k : study_kinds()) kinds.emplace_back(k.name);
  const detail::Reader r(file.string());
  StudyDocument d;
  d.file = file;
  d.source = detail::parse_object_file(file);
  d.kind = "sweep";
  if (const boost::json::value* k = d.source.if_contains("kind")) {
    d.kind = r.string(*k, "kind");
    if (std::find(kinds.begin(), kinds.end(), d.kind) == kinds.end())
      r.fail("kind", "expected one of " + detail::join_list(kinds) + ", got " +
                         detail::in_quotes(d.kind) + detail::suggestion(d.kind, kinds));
  }
  return d;
}

std::string study_kind(const std::filesystem::path& file) { return read_study_document(file).kind; }

}  // namespace spinvar

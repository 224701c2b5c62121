#include "spinvar/study/study_header.hpp"

#include <algorithm>

#include "io/json_reader.hpp"

namespace spinvar {

StudyDocument read_study_document(const std::filesystem::path& file) {
  static const std::vector<std::string> kinds = {"sweep", "optimise", "allocate", "accuracy"};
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

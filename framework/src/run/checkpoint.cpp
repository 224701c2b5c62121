#include "spinvar/run/checkpoint.hpp"

#include <dlfcn.h>

#include <bit>
#include <boost/json.hpp>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include "spinvar/common/errors.hpp"
#include "spinvar/io/staging.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/study/study.hpp"

namespace spinvar {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;

// 5: rows carry their quantity; 6: a run carries the parts it timed on its own
constexpr std::string_view kFormat = "spinvar checkpoint 6";

// FNV-1a, 64 bits.
struct Hash {
  std::uint64_t h = 0xcbf29ce484222325ull;
  void add(std::string_view s) {
    for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The checksum of a checkpoint's content (the document without its "checksum" field, as
// serialised): a damaged byte inside a hex number or a name still parses, and must not pass for
// the run's. FNV-1a changes with any one byte.
std::string content_hash(const json::object& o) {
  Hash h;
  h.add(json::serialize(o));
  return h.hex();
}

// The file of the shared object holding `address`, or "" when there is none.
std::string object_file(const void* address) {
  Dl_info info{};
  if (address == nullptr || ::dladdr(address, &info) == 0 || info.dli_fname == nullptr) return "";
  return info.dli_fname;
}

// Numbers are stored as the hex digits of their bits: exact, NaN and infinities included.
std::string to_hex(std::uint64_t x) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(x));
  return buf;
}
std::string to_hex(double x) { return to_hex(std::bit_cast<std::uint64_t>(x)); }

// Reading a checkpoint: every failure an InputError naming the file and the field.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw InputError(file_, path, what);
  }
  const json::value& at(const json::object& o, std::string_view key,
                        const std::string& path) const {
    const json::value* v = o.if_contains(key);
    if (!v) fail(path, "missing field '" + std::string(key) + "' (a damaged checkpoint)");
    return *v;
  }
  const json::object& object(const json::value& v, const std::string& path) const {
    if (!v.is_object()) fail(path, "expected an object");
    return v.get_object();
  }
  const json::array& array(const json::value& v, const std::string& path,
                           std::size_t size = 0) const {
    if (!v.is_array()) fail(path, "expected an array");
    if (size != 0 && v.get_array().size() != size)
      fail(path, "expected " + std::to_string(size) + " entries, got " +
                     std::to_string(v.get_array().size()));
    return v.get_array();
  }
  std::string string(const json::value& v, const std::string& path) const {
    if (!v.is_string()) fail(path, "expected a string");
    return std::string(v.get_string());
  }
  std::uint64_t bits(const json::value& v, const std::string& path) const {
    const std::string s = string(v, path);
    if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
      fail(path, "expected 16 hex digits, got '" + s + "'");
    return std::stoull(s, nullptr, 16);
  }
  double number(const json::value& v, const std::string& path) const {
    return std::bit_cast<double>(bits(v, path));
  }
  std::size_t index(const json::value& v, const std::string& path) const {
    if (!v.is_int64() || v.get_int64() < 0) fail(path, "expected a non-negative integer");
    return static_cast<std::size_t>(v.get_int64());
  }
  std::int64_t integer(const json::value& v, const std::string& path) const {
    if (!v.is_int64()) fail(path, "expected an integer");
    return v.get_int64();
  }
  Status status(const json::value& v, const std::string& path) const {
    const std::string s = string(v, path);
    for (int i = 0; i <= static_cast<int>(Status::failed); ++i)
      if (to_string(static_cast<Status>(i)) == s) return static_cast<Status>(i);
    fail(path, "expected a status, got '" + s + "'");
  }

 private:
  std::string file_;
};

json::array moments_json(const std::vector<Moments>& v) {
  // One string per entry: n, failures, mean, m2, m3, m4, zeta, overdamped, untracked.
  json::array a;
  a.reserve(v.size());
  for (const Moments& m : v)
    a.emplace_back(to_hex(static_cast<std::uint64_t>(m.n)) +
                   to_hex(static_cast<std::uint64_t>(m.failures)) + to_hex(m.mean) + to_hex(m.m2) +
                   to_hex(m.m3) + to_hex(m.m4) + to_hex(m.zeta) +
                   to_hex(static_cast<std::uint64_t>(m.overdamped)) +
                   to_hex(static_cast<std::uint64_t>(m.untracked)));
  return a;
}

std::vector<Moments> moments_from(const Reader& r, const json::value& v, const std::string& path) {
  std::vector<Moments> out;
  const json::array& a = r.array(v, path);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    const std::string s = r.string(a[i], p);
    if (s.size() != 9 * 16) r.fail(p, "expected 144 hex digits");
    auto field = [&](int k) { return r.bits(json::value(s.substr(16 * k, 16)), p); };
    Moments m;
    m.n = static_cast<std::int64_t>(field(0));
    m.failures = static_cast<std::int64_t>(field(1));
    m.mean = std::bit_cast<double>(field(2));
    m.m2 = std::bit_cast<double>(field(3));
    m.m3 = std::bit_cast<double>(field(4));
    m.m4 = std::bit_cast<double>(field(5));
    m.zeta = std::bit_cast<double>(field(6));
    m.overdamped = static_cast<std::int64_t>(field(7));
    m.untracked = static_cast<std::int64_t>(field(8));
    out.push_back(m);
  }
  return out;
}

json::object output_json(const MethodOutput& out) {
  json::array rows, contributions;
  for (const MomentRow& m : out.rows)
    rows.push_back(json::array{m.case_name,
                               to_hex(m.speed),
                               m.mode,
                               to_string(m.quantity),
                               m.method,
                               to_hex(m.mean),
                               to_hex(m.std),
                               to_hex(m.mean_se),
                               to_hex(m.std_se),
                               to_hex(m.damping_ratio),
                               m.evaluations,
                               to_hex(m.seconds),
                               to_string(m.status),
                               to_hex(m.overdamped_fraction),
                               to_hex(m.failed_fraction),
                               to_hex(m.tracking_failed_fraction),
                               to_hex(m.nonlinearity),
                               to_hex(m.bifurcation_margin),
                               to_hex(m.damping_margin),
                               to_hex(m.residual),
                               to_hex(m.stiffness_condition)});
  for (const ContributionRow& c : out.contributions)
    contributions.push_back(json::array{c.case_name, to_hex(c.speed), c.mode, c.parameter,
                                        to_hex(c.sensitivity), to_hex(c.std_part),
                                        to_hex(c.share)});
  json::array parts;
  for (const MethodPart& p : out.parts) parts.push_back(json::array{p.name, to_hex(p.seconds)});
  return {{"evaluations", out.evaluations},
          {"rows", rows},
          {"contributions", contributions},
          {"parts", parts}};
}

MethodOutput output_from(const Reader& r, const json::object& o, const std::string& path) {
  MethodOutput out;
  out.evaluations =
      static_cast<long>(r.integer(r.at(o, "evaluations", path), path + ".evaluations"));
  const json::array& rows = r.array(r.at(o, "rows", path), path + ".rows");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string p = path + ".rows[" + std::to_string(i) + "]";
    const json::array& a = r.array(rows[i], p, 21);
    auto q = [&](std::size_t k) { return p + "[" + std::to_string(k) + "]"; };
    const std::optional<Quantity> quantity = quantity_named(r.string(a[3], q(3)));
    if (!quantity) r.fail(q(3), "expected a quantity name (a damaged checkpoint)");
    out.rows.push_back({r.string(a[0], q(0)),
                        r.number(a[1], q(1)),
                        static_cast<int>(r.integer(a[2], q(2))),
                        *quantity,
                        r.string(a[4], q(4)),
                        r.number(a[5], q(5)),
                        r.number(a[6], q(6)),
                        r.number(a[7], q(7)),
                        r.number(a[8], q(8)),
                        r.number(a[9], q(9)),
                        static_cast<long>(r.integer(a[10], q(10))),
                        r.number(a[11], q(11)),
                        r.status(a[12], q(12)),
                        r.number(a[13], q(13)),
                        r.number(a[14], q(14)),
                        r.number(a[15], q(15)),
                        r.number(a[16], q(16)),
                        r.number(a[17], q(17)),
                        r.number(a[18], q(18)),
                        r.number(a[19], q(19)),
                        r.number(a[20], q(20))});
  }
  const json::array& cs = r.array(r.at(o, "contributions", path), path + ".contributions");
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const std::string p = path + ".contributions[" + std::to_string(i) + "]";
    const json::array& a = r.array(cs[i], p, 7);
    auto q = [&](std::size_t k) { return p + "[" + std::to_string(k) + "]"; };
    out.contributions.push_back({r.string(a[0], q(0)), r.number(a[1], q(1)),
                                 static_cast<int>(r.integer(a[2], q(2))), r.string(a[3], q(3)),
                                 r.number(a[4], q(4)), r.number(a[5], q(5)), r.number(a[6], q(6))});
  }
  const json::array& ps = r.array(r.at(o, "parts", path), path + ".parts");
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const std::string p = path + ".parts[" + std::to_string(i) + "]";
    const json::array& a = r.array(ps[i], p, 2);
    out.parts.push_back({r.string(a[0], p + "[0]"), r.number(a[1], p + "[1]")});
  }
  return out;
}

}  // namespace

fs::path checkpoint_path(const fs::path& dir, const std::string& study) {
  return dir / ("." + study + ".checkpoint");
}

std::string build_id(const ModelPlugin& plugin) {
  // The framework's library (megabytes) is hashed once per process, each plugin's once per file:
  // a checkpoint is opened and written many times in a run.
  static const Hash library = [] {
    const std::string f = object_file(reinterpret_cast<const void*>(&checkpoint_path));
    Hash h;
    h.add(f.empty() ? std::string() : file_bytes(f));
    return h;
  }();
  // The plugin's code: the library holding its virtual table (the Itanium C++ ABI keeps the
  // table's address first in the object).
  const void* vtable = *reinterpret_cast<const void* const*>(&plugin);
  const std::string f = object_file(vtable);
  static std::mutex mutex;
  static std::map<std::string, std::string> ids;
  const std::lock_guard<std::mutex> lock(mutex);
  if (const auto it = ids.find(f); it != ids.end()) return it->second;
  Hash h = library;
  h.add("|plugin|");
  h.add(f.empty() ? std::string() : file_bytes(f));
  return ids.emplace(f, h.hex()).first->second;
}

std::string study_hash(const Study& study) {
  Hash h;
  h.add(file_bytes(study.file));
  h.add("|parameters|");
  for (double p : study.parameters) h.add(to_hex(p));
  return h.hex();
}

Checkpoint::Checkpoint(fs::path file, std::string study_hash, std::string build)
    : file_(std::move(file)), study_hash_(std::move(study_hash)), build_(std::move(build)) {}

Checkpoint Checkpoint::open(const fs::path& file, const Study& study, const ModelPlugin& plugin,
                            bool resume) {
  Checkpoint ck(file, study_hash(study), build_id(plugin));
  std::error_code ec;
  if (!resume || !fs::exists(file, ec)) return ck;
  const Reader r(file.string());
  json::value doc;
  try {
    doc = json::parse(file_bytes(file));
  } catch (const std::exception& e) {
    r.fail("", std::string("not a checkpoint, or a damaged one (") + e.what() +
                   "); run without --resume to start again");
  }
  const json::object& o = r.object(doc, "");
  if (r.string(r.at(o, "format", ""), "format") != kFormat)
    r.fail("format", "expected '" + std::string(kFormat) + "'");
  const std::string sh = r.string(r.at(o, "study_hash", ""), "study_hash");
  if (sh != ck.study_hash_)
    r.fail("study_hash", "the checkpoint is of another study file (or model file): expected " +
                             ck.study_hash_ + " (" + study.file.string() + "), got " + sh +
                             "; run without --resume to start again");
  const std::string b = r.string(r.at(o, "build", ""), "build");
  if (b != ck.build_)
    r.fail("build", "the checkpoint is from another build of spinvar or of plugin '" +
                        study.plugin + "': expected " + ck.build_ + ", got " + b +
                        "; run without --resume to start again");
  json::object content;
  for (const auto& kv : o)
    if (kv.key() != "checksum") content.emplace(kv.key(), kv.value());
  if (r.string(r.at(o, "checksum", ""), "checksum") != content_hash(content))
    r.fail("checksum",
           "the checkpoint is damaged (its content does not match its checksum); run without "
           "--resume to start again");
  const json::array& done = r.array(r.at(o, "finished", ""), "finished");
  for (std::size_t i = 0; i < done.size(); ++i) {
    const std::string p = "finished[" + std::to_string(i) + "]";
    const json::object& e = r.object(done[i], p);
    const std::size_t c = r.index(r.at(e, "case", p), p + ".case");
    const std::size_t k = r.index(r.at(e, "method", p), p + ".method");
    if (c >= study.cases.size() || k >= study.methods.size())
      r.fail(p, "case or method out of range");
    ck.finished_[{c, k}] = {output_from(r, e, p),
                            {r.number(r.at(e, "seconds", p), p + ".seconds"),
                             r.number(r.at(e, "cpu_seconds", p), p + ".cpu_seconds")}};
  }
  if (const json::value* v = o.if_contains("partial"); v && !v->is_null()) {
    const json::object& e = r.object(*v, "partial");
    Partial part;
    part.case_index = r.index(r.at(e, "case", "partial"), "partial.case");
    part.method = r.index(r.at(e, "method", "partial"), "partial.method");
    if (part.case_index >= study.cases.size() || part.method >= study.methods.size())
      r.fail("partial", "case or method out of range");
    part.time = {r.number(r.at(e, "seconds", "partial"), "partial.seconds"),
                 r.number(r.at(e, "cpu_seconds", "partial"), "partial.cpu_seconds")};
    SampleReduction& s = part.state;
    const json::value& rep = r.at(e, "replicated", "partial");
    if (!rep.is_bool()) r.fail("partial.replicated", "expected true or false");
    s.replicated = rep.get_bool();
    s.blocks = r.bits(r.at(e, "blocks", "partial"), "partial.blocks");
    s.samples = r.bits(r.at(e, "samples", "partial"), "partial.samples");
    s.pooled = moments_from(r, r.at(e, "pooled", "partial"), "partial.pooled");
    if (s.replicated) {
      s.replicate = moments_from(r, r.at(e, "replicate", "partial"), "partial.replicate");
      s.means = moments_from(r, r.at(e, "means", "partial"), "partial.means");
      s.stds = moments_from(r, r.at(e, "stds", "partial"), "partial.stds");
      if (s.replicate.size() != s.pooled.size() || s.means.size() != s.pooled.size() ||
          s.stds.size() != s.pooled.size())
        r.fail("partial", "the replicate moments do not match the pooled ones");
    }
    const std::size_t points = study.speeds.size() * study.modes.size() * study.quantities.size();
    if (s.pooled.size() != points)
      r.fail("partial.pooled", "expected " + std::to_string(points) + " entries, got " +
                                   std::to_string(s.pooled.size()));
    ck.partial_ = std::move(part);
  }
  ck.resumed_ = true;
  return ck;
}

const Checkpoint::Finished* Checkpoint::finished(std::size_t c, std::size_t k) const {
  const auto it = finished_.find({c, k});
  return it == finished_.end() ? nullptr : &it->second;
}

const Checkpoint::Partial* Checkpoint::partial(std::size_t c, std::size_t k) const {
  return partial_ && partial_->case_index == c && partial_->method == k ? &*partial_ : nullptr;
}

void Checkpoint::finish(std::size_t c, std::size_t k, const MethodOutput& out, RunTime time) {
  finished_[{c, k}] = {out, time};
  if (partial(c, k)) partial_.reset();
}

void Checkpoint::set_partial(std::size_t c, std::size_t k, const SampleReduction& state,
                             RunTime time) {
  if (!partial_) partial_.emplace();
  partial_->case_index = c;
  partial_->method = k;
  partial_->state = state;
  partial_->time = time;
}

void Checkpoint::write() const {
  json::array done;
  for (const auto& [key, f] : finished_) {
    json::object e = output_json(f.output);
    e["case"] = key.first;
    e["method"] = key.second;
    e["seconds"] = to_hex(f.time.wall);
    e["cpu_seconds"] = to_hex(f.time.cpu);
    done.push_back(std::move(e));
  }
  json::object o{{"format", kFormat},
                 {"study_hash", study_hash_},
                 {"build", build_},
                 {"finished", std::move(done)},
                 {"partial", nullptr}};
  if (partial_) {
    const SampleReduction& s = partial_->state;
    json::object p{{"case", partial_->case_index},
                   {"method", partial_->method},
                   {"seconds", to_hex(partial_->time.wall)},
                   {"cpu_seconds", to_hex(partial_->time.cpu)},
                   {"replicated", s.replicated},
                   {"blocks", to_hex(static_cast<std::uint64_t>(s.blocks))},
                   {"samples", to_hex(static_cast<std::uint64_t>(s.samples))},
                   {"pooled", moments_json(s.pooled)}};
    if (s.replicated) {
      p["replicate"] = moments_json(s.replicate);
      p["means"] = moments_json(s.means);
      p["stds"] = moments_json(s.stds);
    }
    o["partial"] = std::move(p);
  }
  o["checksum"] = content_hash(o);
  std::error_code ec;
  if (!file_.parent_path().empty()) fs::create_directories(file_.parent_path(), ec);
  write_file_atomically(file_, json::serialize(o) + "\n");
}

void Checkpoint::remove() const {
  std::error_code ec;
  fs::remove(file_, ec);
}

}  // namespace spinvar

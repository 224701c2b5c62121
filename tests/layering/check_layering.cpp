// The layering check (ctest `layering`): reads every #include of a framework tree against its
// framework/layers.txt and fails, naming file and line, when a stage includes a stage above it,
// a kit header includes a header outside the kit, a public header includes an internal one, an
// include names no file of the tree, a file lies outside every stage, or rooms include each
// other in a cycle. A room is one name of one stage: x.hpp, x.cpp, an internal x.hpp and the
// template definitions x.hxx that the sources instantiating x include.
//   spinvar_layering <framework dir>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Edge {
  std::string to;    // room
  std::string site;  // file:line
};

struct Checker {
  fs::path root;
  std::map<std::string, int> rank;  // stage -> position, lowest first
  std::set<std::string> kit;
  std::map<std::string, std::vector<Edge>> graph;
  std::vector<std::string> errors;

  void read_layers() {
    std::ifstream in(root / "layers.txt");
    if (!in) throw std::runtime_error((root / "layers.txt").string() + ": cannot be read");
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream words(line);
      std::string stage, mark;
      if (!(words >> stage) || stage[0] == '#') continue;
      rank.emplace(stage, static_cast<int>(rank.size()));
      if (words >> mark && mark == "kit") kit.insert(stage);
    }
    if (rank.empty()) throw std::runtime_error((root / "layers.txt").string() + ": no stages");
  }

  // "spinvar/<stage>/<name>.hpp" (public) or "<stage>/<name>.hpp" (internal, framework/src).
  void check_file(const fs::path& file, const std::string& stage, bool is_public) {
    const std::string room = stage + "/" + file.stem().string();
    graph[room];
    std::ifstream in(file);
    const std::regex include_re(R"re(^\s*#\s*include\s*"([^"]+)")re");
    std::string line;
    int number = 0;
    const std::string name = fs::relative(file, root.parent_path()).string();
    while (std::getline(in, line)) {
      ++number;
      std::smatch m;
      if (!std::regex_search(line, m, include_re)) continue;
      const std::string site = name + ":" + std::to_string(number);
      const fs::path target = m[1].str();
      std::vector<std::string> parts;
      for (const auto& p : target) parts.push_back(p.string());
      bool target_public = false;
      fs::path on_disk;
      if (parts.size() == 3 && parts[0] == "spinvar") {
        target_public = true;
        on_disk = root / "include" / target;
        parts.erase(parts.begin());
      } else if (parts.size() == 2) {
        on_disk = root / "src" / target;
      } else {
        errors.push_back(site + ": includes \"" + target.string() +
                         "\", which is neither spinvar/<stage>/<name>.hpp nor <stage>/<name>.hpp");
        continue;
      }
      const std::string to_stage = parts[0];
      if (!rank.count(to_stage) || !fs::exists(on_disk)) {
        errors.push_back(site + ": includes \"" + target.string() + "\", which is no file of the " +
                         "framework's stages");
        continue;
      }
      if (rank.at(to_stage) > rank.at(stage))
        errors.push_back(site + ": " + stage + " includes " + to_stage + " (\"" + target.string() +
                         "\"), a stage above it (listed after it in layers.txt)");
      if (is_public && !target_public)
        errors.push_back(site + ": the public header includes the internal header \"" +
                         target.string() + "\", which is not installed");
      if (is_public && kit.count(stage) && !kit.count(to_stage))
        errors.push_back(site + ": the kit header includes \"" + target.string() + "\" from " +
                         to_stage + ", a stage outside the installed kit");
      const std::string to_room = to_stage + "/" + on_disk.stem().string();
      if (to_room != room) graph[room].push_back({to_room, site});
    }
  }

  void walk(const fs::path& dir, bool is_public) {
    if (!fs::exists(dir)) return;
    std::vector<fs::path> files;  // sorted, so that the report reads the same everywhere
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      if (f.extension() != ".hpp" && f.extension() != ".hxx" && f.extension() != ".cpp") continue;
      const fs::path rel = fs::relative(f, dir);
      const std::string stage = rel.begin()->string();
      const std::string name = fs::relative(f, root.parent_path()).string();
      if (std::distance(rel.begin(), rel.end()) != 2 || !rank.count(stage)) {
        errors.push_back(name + ": not in a stage folder named in layers.txt");
        continue;
      }
      check_file(f, stage, is_public);
    }
  }

  // Depth-first search; a back edge closes a cycle, reported with the include of each step.
  void find_cycles() {
    std::map<std::string, int> state;  // 0 new, 1 on the path, 2 done
    std::vector<const Edge*> path;
    std::vector<std::string> rooms;
    std::set<std::string> reported;
    std::function<void(const std::string&)> visit = [&](const std::string& room) {
      state[room] = 1;
      rooms.push_back(room);
      for (const Edge& e : graph[room]) {
        if (state[e.to] == 1) {
          const auto start = std::find(rooms.begin(), rooms.end(), e.to) - rooms.begin();
          std::string text = "include cycle:";
          std::string key;
          for (std::size_t i = static_cast<std::size_t>(start); i < rooms.size(); ++i) {
            const Edge* step = i + 1 < rooms.size() ? path[i] : &e;
            text += "\n  " + rooms[i] + " -> " + step->to + " at " + step->site;
            key += rooms[i] + " ";
          }
          if (reported.insert(key).second) errors.push_back(text);
        } else if (state[e.to] == 0) {
          path.push_back(&e);
          visit(e.to);
          path.pop_back();
        }
      }
      rooms.pop_back();
      state[room] = 2;
    };
    for (const auto& [room, edges] : graph)
      if (state[room] == 0) visit(room);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: spinvar_layering <framework dir>\n";
    return 2;
  }
  try {
    Checker c;
    c.root = fs::canonical(argv[1]);
    c.read_layers();
    c.walk(c.root / "include" / "spinvar", true);
    c.walk(c.root / "src", false);
    c.find_cycles();
    std::size_t rooms = c.graph.size(), edges = 0;
    for (const auto& [room, e] : c.graph) edges += e.size();
    for (const std::string& e : c.errors) std::cout << e << "\n";
    std::cout << rooms << " rooms in " << c.rank.size() << " stages, " << edges << " includes: "
              << (c.errors.empty() ? "layering holds"
                                   : std::to_string(c.errors.size()) + " violations")
              << "\n";
    return c.errors.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "spinvar_layering: " << e.what() << "\n";
    return 2;
  }
}

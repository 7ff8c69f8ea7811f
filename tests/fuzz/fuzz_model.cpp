// libFuzzer target: the model file reader on arbitrary bytes (docs/RELIABILITY.md "Fuzzing").
// Every input is either refused with an InputError or read into a model whose numbers are all finite
// and whose graph is consistent; such a model must survive a write/read round trip unchanged.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>

#include "furnigraph/error.h"
#include "furnigraph/model.h"

namespace {

bool finite(const fg::Features& f) {
  return std::isfinite(f.height) && std::isfinite(f.height_std) && std::isfinite(f.area);
}

void check(const fg::FurnitureModelFile& m) {
  const fg::FurnitureGraph& g = m.graph;
  std::set<int> ids;
  int mains = 0;
  for (const fg::Node& n : g.nodes) {
    if (!ids.insert(n.id).second) std::abort();
    mains += n.main;
    if (!finite(n.features) || !finite(n.uncertainty) || !n.center.allFinite() || !n.eigenvectors.allFinite())
      std::abort();
  }
  if (mains != 1 || !g.front.allFinite()) std::abort();
  for (const auto& e : g.edges)
    if (!ids.count(e.a) || !ids.count(e.b)) std::abort();
  for (const auto& o : g.opposite)
    if (!ids.count(o.first) || !ids.count(o.second)) std::abort();
  for (const auto& s : g.subgraphs) {
    if (s.weights.size() != s.nodes.size()) std::abort();
    for (float w : s.weights)
      if (!(w >= 0) || !std::isfinite(w)) std::abort();
  }
}

/// The deepest nesting of arrays and objects in `text`, strings skipped: the fuzz property that the
/// reader refuses anything deeper than kMaxModelNesting before it parses (a JSON writer or a
/// comparison would recurse on it).
int nestingDepth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (in_string) {
      if (text[i] == '\\')
        ++i;
      else if (text[i] == '"')
        in_string = false;
    } else if (text[i] == '"') {
      in_string = true;
    } else if (text[i] == '[' || text[i] == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (text[i] == ']' || text[i] == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fg::FurnitureModelFile m;
  try {
    m = fg::parseModel(text, "fuzz.fgm.json");
  } catch (const fg::InputError&) {
    return 0;  // refused: what bad input must get
  }
  if (nestingDepth(text) > fg::kMaxModelNesting) std::abort();  // read although nested too deep
  if (m.graph.nodes.size() > fg::kMaxModelNodes || m.graph.subgraphs.size() > fg::kMaxModelSubgraphs) std::abort();
  check(m);
  // What was read is written and read back to the same document.
  const std::string once = fg::modelToJson(m);
  try {
    const std::string twice = fg::modelToJson(fg::parseModel(once, "round-trip"));
    if (twice != once) std::abort();
  } catch (const fg::InputError&) {
    std::abort();  // the writer wrote what the reader refuses
  }
  return 0;
}

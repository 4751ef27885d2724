#include "io/msh_file.h"

#include <map>
#include <set>
#include <vector>

#include "io/input_error.h"
#include "io/number.h"
#include "io/text_file.h"

namespace blastfield::io {

namespace {

// Nodes per element of the types a hexahedral mesh's file holds (gmsh's numbering).
int nodes_of_type(long type) {
  static const std::map<long, int> n = {{1, 2},  {2, 3},  {3, 4},  {4, 4},  {5, 8},
                                        {6, 6},  {7, 5},  {8, 3},  {9, 6},  {10, 9},
                                        {11, 10}, {12, 27}, {15, 1}, {16, 8}, {17, 20}};
  const auto it = n.find(type);
  return it == n.end() ? -1 : it->second;
}

// Walks the file's lines with the place of each in the messages.
class Reader {
 public:
  Reader(const std::string& filename, const std::string& parameter)
      : file_(filename), parameter_(parameter),
        lines_(read_text_lines(filename, parameter, "the mesh file")) {}

  bool done() const { return next_ >= lines_.size(); }
  std::size_t line_number() const { return next_; }  // of the line last read (1-based)

  // The next line's words (blank lines skipped); at the end of the file: a truncated file.
  std::vector<std::string> words(const std::string& expected) {
    while (next_ < lines_.size()) {
      auto w = words_of_line(lines_[next_++]);
      if (!w.empty()) return w;
    }
    fail("the file ends where " + expected + " should follow: it is truncated",
         "Write the mesh again from gmsh (File > Export, format msh2 or msh4 ASCII).");
    return {};
  }
  std::string tag(const std::string& expected) {
    const auto w = words(expected);
    return w[0];
  }
  void expect_tag(const std::string& tag_text) {
    const auto w = words(tag_text);
    if (w.size() != 1 || w[0] != tag_text)
      fail("'" + tag_text + "' expected here, found '" + join(w) + "'",
           "The counts before it do not match the lines that follow.");
  }
  long whole(const std::string& word, const std::string& what, long min = 0) {
    long v = 0;
    const std::string why = parse_whole(word, v);
    if (!why.empty()) fail(what + " '" + word + "' is " + why, "Fix that line of the mesh.");
    if (v < min)
      fail(what + " '" + word + "' must be at least " + std::to_string(min), "");
    return v;
  }
  double real(const std::string& word, const std::string& what) {
    double v = 0;
    const std::string why = parse_real(word, v);
    if (!why.empty()) fail(what + " '" + word + "' is " + why, "Fix that line of the mesh.");
    return v;
  }
  void need(const std::vector<std::string>& w, std::size_t n, const std::string& what) {
    if (w.size() < n)
      fail(what + " needs at least " + std::to_string(n) + " numbers, this line has " +
               std::to_string(w.size()),
           "The file may be truncated or written in another format.");
  }
  [[noreturn]] void fail(const std::string& what, const std::string& hint) const {
    throw InputError(parameter_, file_ + ", line " + std::to_string(next_), what, hint);
  }
  // Skips a section deal.II does not need, to its end tag.
  void skip_to(const std::string& end_tag) {
    while (next_ < lines_.size())
      if (trim_copy(lines_[next_++]) == end_tag) return;
    fail("the section has no '" + end_tag + "': the file is truncated", "");
  }

 private:
  static std::vector<std::string> words_of_line(const std::string& l) {
    std::vector<std::string> w;
    std::size_t i = 0;
    while (i < l.size()) {
      while (i < l.size() && (l[i] == ' ' || l[i] == '\t')) ++i;
      const std::size_t b = i;
      while (i < l.size() && l[i] != ' ' && l[i] != '\t') ++i;
      if (i > b) w.push_back(l.substr(b, i - b));
    }
    return w;
  }
  static std::string trim_copy(const std::string& s) {
    const auto w = words_of_line(s);
    return w.size() == 1 ? w[0] : join(w);
  }
  static std::string join(const std::vector<std::string>& w) {
    std::string s;
    for (const auto& x : w) s += (s.empty() ? "" : " ") + x;
    return s.size() > 60 ? s.substr(0, 60) + "..." : s;
  }
  std::string file_, parameter_;
  std::vector<std::string> lines_;
  std::size_t next_ = 0;
};

void read_nodes_v2(Reader& r, std::set<long>& ids) {
  const long n = r.whole(r.words("the number of nodes")[0], "the number of nodes", 1);
  for (long i = 0; i < n; ++i) {
    const auto w = r.words("node " + std::to_string(i + 1) + " of " + std::to_string(n));
    r.need(w, 4, "a node line 'id x y z'");
    const long id = r.whole(w[0], "the node id", 1);
    for (int k = 1; k <= 3; ++k) r.real(w[k], "a node coordinate");
    if (!ids.insert(id).second) r.fail("node id " + w[0] + " appears twice", "");
  }
  r.expect_tag("$EndNodes");
}

void read_elements_v2(Reader& r, const std::set<long>& nodes, MshSummary& s) {
  const long n = r.whole(r.words("the number of elements")[0], "the number of elements", 1);
  for (long i = 0; i < n; ++i) {
    const auto w = r.words("element " + std::to_string(i + 1) + " of " + std::to_string(n));
    r.need(w, 3, "an element line 'id type ntags tags... nodes...'");
    r.whole(w[0], "the element id", 1);
    const long type = r.whole(w[1], "the element type", 1);
    const long ntags = r.whole(w[2], "the number of tags");
    const int nn = nodes_of_type(type);
    if (nn < 0)
      r.fail("element type " + w[1] + " is not one deal.II reads",
             "Mesh with hexahedra (type 5) and quadrilateral faces (type 3).");
    if (long(w.size()) != 3 + ntags + nn)
      r.fail("an element of type " + w[1] + " with " + w[2] + " tags has " +
                 std::to_string(3 + ntags + nn) + " numbers; this line has " +
                 std::to_string(w.size()),
             "The file may be truncated or damaged.");
    for (long k = 3; k < 3 + ntags; ++k) r.whole(w[k], "a tag");
    for (long k = 3 + ntags; k < long(w.size()); ++k)
      if (!nodes.count(r.whole(w[k], "a node id", 1)))
        r.fail("node " + w[k] + " of this element is not in $Nodes", "");
    ++s.n_elements;
    if (type == 5) ++s.n_hexahedra;
  }
  r.expect_tag("$EndElements");
}

void read_nodes_v4(Reader& r, std::set<long>& ids) {
  auto w = r.words("the node blocks' header");
  r.need(w, 4, "the header 'numEntityBlocks numNodes minNodeTag maxNodeTag'");
  const long blocks = r.whole(w[0], "the number of node blocks");
  const long n = r.whole(w[1], "the number of nodes", 1);
  long seen = 0;
  for (long b = 0; b < blocks; ++b) {
    w = r.words("a node block's header");
    r.need(w, 4, "a node block's header 'entityDim entityTag parametric numNodesInBlock'");
    const long parametric = r.whole(w[2], "the parametric flag");
    const long in_block = r.whole(w[3], "the number of nodes in the block");
    for (long i = 0; i < in_block; ++i) {
      const auto t = r.words("a node tag");
      const long id = r.whole(t[0], "the node tag", 1);
      if (!ids.insert(id).second) r.fail("node tag " + t[0] + " appears twice", "");
    }
    for (long i = 0; i < in_block; ++i) {
      const auto c = r.words("node coordinates");
      r.need(c, 3, "a node's coordinates 'x y z'");
      for (std::size_t k = 0; k < c.size(); ++k) r.real(c[k], "a node coordinate");
      if (parametric == 0 && c.size() != 3) r.fail("a node's line must be 'x y z'", "");
    }
    seen += in_block;
  }
  if (seen != n)
    r.fail("the header says " + std::to_string(n) + " nodes, the blocks hold " +
               std::to_string(seen),
           "The file is damaged; write it again from gmsh.");
  r.expect_tag("$EndNodes");
}

void read_elements_v4(Reader& r, const std::set<long>& nodes, MshSummary& s) {
  auto w = r.words("the element blocks' header");
  r.need(w, 4, "the header 'numEntityBlocks numElements minElementTag maxElementTag'");
  const long blocks = r.whole(w[0], "the number of element blocks");
  const long n = r.whole(w[1], "the number of elements", 1);
  long seen = 0;
  for (long b = 0; b < blocks; ++b) {
    w = r.words("an element block's header");
    r.need(w, 4, "an element block's header 'entityDim entityTag elementType numElementsInBlock'");
    const long type = r.whole(w[2], "the element type", 1);
    const long in_block = r.whole(w[3], "the number of elements in the block");
    const int nn = nodes_of_type(type);
    if (nn < 0)
      r.fail("element type " + w[2] + " is not one deal.II reads",
             "Mesh with hexahedra (type 5) and quadrilateral faces (type 3).");
    for (long i = 0; i < in_block; ++i) {
      const auto e = r.words("an element line");
      if (long(e.size()) != 1 + nn)
        r.fail("an element of type " + w[2] + " has " + std::to_string(1 + nn) +
                   " numbers (tag and nodes); this line has " + std::to_string(e.size()),
               "The file may be truncated or damaged.");
      r.whole(e[0], "the element tag", 1);
      for (std::size_t k = 1; k < e.size(); ++k)
        if (!nodes.count(r.whole(e[k], "a node tag", 1)))
          r.fail("node " + e[k] + " of this element is not in $Nodes", "");
      if (type == 5) ++s.n_hexahedra;
    }
    seen += in_block;
  }
  if (seen != n)
    r.fail("the header says " + std::to_string(n) + " elements, the blocks hold " +
               std::to_string(seen),
           "The file is damaged; write it again from gmsh.");
  s.n_elements = n;
  r.expect_tag("$EndElements");
}

}  // namespace

MshSummary check_msh_file(const std::string& filename, const std::string& parameter) {
  Reader r(filename, parameter);
  MshSummary s;
  if (r.done())
    throw InputError(parameter, filename, "the mesh file is empty",
                     "Give a gmsh .msh file (ASCII format 2.2 or 4.1).");
  if (r.tag("$MeshFormat") != "$MeshFormat")
    r.fail("a gmsh .msh file starts with $MeshFormat",
           "Give a gmsh .msh file (ASCII format 2.2 or 4.1).");
  const auto f = r.words("the format line 'version file-type data-size'");
  r.need(f, 3, "the format line 'version file-type data-size'");
  const double version = r.real(f[0], "the format version");
  if (f[1] != "0")
    r.fail("this is a binary .msh file; deal.II reads ASCII ones",
           "Export as ASCII from gmsh (-format msh2 or msh41, without -bin).");
  if (!(version >= 2 && version < 3) && version != 4.1)
    r.fail("format version " + f[0] + " is not one deal.II reads (2.2 or 4.1)",
           "Export with gmsh -format msh2 or msh41.");
  s.version_major = int(version);
  r.expect_tag("$EndMeshFormat");
  std::set<long> nodes;
  bool have_nodes = false, have_elements = false;
  while (!r.done()) {
    std::string tag;
    try {
      tag = r.tag("a section");
    } catch (const InputError&) {
      break;  // only blank lines remain
    }
    if (tag == "$Nodes") {
      if (have_nodes) r.fail("a second $Nodes section", "");
      s.version_major == 2 ? read_nodes_v2(r, nodes) : read_nodes_v4(r, nodes);
      have_nodes = true;
    } else if (tag == "$Elements") {
      if (!have_nodes) r.fail("$Elements before $Nodes", "");
      s.version_major == 2 ? read_elements_v2(r, nodes, s) : read_elements_v4(r, nodes, s);
      have_elements = true;
    } else if (tag.size() > 1 && tag[0] == '$') {
      r.skip_to("$End" + tag.substr(1));
    } else {
      r.fail("a section tag such as $Nodes expected, found '" + tag + "'",
             "Lines outside a section are not allowed in a .msh file.");
    }
  }
  if (!have_nodes || !have_elements)
    throw InputError(parameter, filename,
                     std::string("the mesh file has no ") + (have_nodes ? "$Elements" : "$Nodes") +
                         " section",
                     "The file is truncated or not a mesh; write it again from gmsh.");
  s.n_nodes = long(nodes.size());
  if (s.n_hexahedra == 0)
    throw InputError(parameter, filename, "the mesh has no hexahedra; the far field needs them",
                     "Mesh with hexahedra only (e.g. Recombine + subdivision algorithm).");
  return s;
}

}  // namespace blastfield::io

// The input path's rules, form by form: what a number is (io/number.h), that the registry and
// deal.II's patterns agree on every value the registry stores, and that the data files a run
// reads (stations, time tables, gmsh meshes) refuse truncated, binary, empty and malformed
// content with the file and the line.
#include <gtest/gtest.h>

#include <cfloat>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <deal.II/base/patterns.h>

#include "io/input_error.h"
#include "io/msh_file.h"
#include "io/number.h"
#include "io/parameters.h"
#include "io/stations.h"
#include "io/time_function.h"

using namespace blastfield::io;

namespace {

// The forms of a number that a user may type, accepted and not.
struct Accepted {
  const char* text;
  double value;
};
const std::vector<Accepted> accepted = {
    {"0", 0},          {"-0", 0},       {"+5", 5},           {".5", 0.5},   {"5.", 5},
    {"1e-3", 1e-3},    {"1E+3", 1000},  {" 2.5\t", 2.5},     {"0e400", 0},  {"-7.25e-2", -0.0725},
    {"2.2250738585072014e-308", DBL_MIN}, {"1.7976931348623157e308", DBL_MAX}};

struct Refused {
  const char* text;
  const char* reason;  // a phrase the message must hold
};
const std::vector<Refused> refused = {
    {"0x1p-3", "hexadecimal"},  {"0X10", "hexadecimal"},   {"-0x1", "hexadecimal"},
    {"1e-320", "too small"},    {"-4.9e-324", "too small"}, {"1e-400", "too small"},
    {"1e400", "too large"},     {"-1e400", "too large"},    {"nan", "nan"},
    {"-NaN", "nan"},            {"inf", "infinite"},        {"-Infinity", "infinite"},
    {"-", "sign alone"},        {"+", "sign alone"},        {"10m", "followed by 'm'"},
    {"5 s", "blanks"},          {"1 000", "blanks"},        {"1,000", "comma"},
    {"2,5", "comma"},           {"", "empty"},              {"  ", "empty"},
    {".", "digits"},            {"e5", "digits"},           {"1e", "exponent"},
    {"1e+", "exponent"},        {"1.2.3", "followed by '.3'"}, {"++1", "digits"},
    {"abc", "digits"},          {"\x01", "digits"}};

std::string write(const std::string& name, const std::string& text) {
  const std::string path = std::string(BLASTFIELD_BINARY_DIR) + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// The message of the InputError that f throws; a failure if it throws nothing or anything else.
template <typename F>
std::string input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "accepted";
  return "";
}

}  // namespace

TEST(NumberForms, AcceptedFormsHaveTheirValue) {
  for (const auto& a : accepted) {
    double v = -1;
    EXPECT_EQ(parse_real(a.text, v), "") << a.text;
    EXPECT_EQ(v, a.value) << a.text;
  }
}

TEST(NumberForms, RefusedFormsSayWhy) {
  for (const auto& r : refused) {
    double v = 12345;
    const std::string why = parse_real(r.text, v);
    EXPECT_NE(why.find(r.reason), std::string::npos) << "'" << r.text << "': " << why;
    EXPECT_EQ(v, 12345) << r.text;
  }
}

TEST(NumberForms, WholeNumbers) {
  long v = 0;
  EXPECT_EQ(parse_whole("12", v), "");
  EXPECT_EQ(v, 12);
  EXPECT_EQ(parse_whole("-3", v), "");
  EXPECT_EQ(v, -3);
  EXPECT_NE(parse_whole("12.0", v).find("not a whole number"), std::string::npos);
  EXPECT_NE(parse_whole("1e3", v).find("not a whole number"), std::string::npos);
  EXPECT_NE(parse_whole("9223372036854775808", v).find("too large"), std::string::npos);
  EXPECT_NE(parse_whole("0x10", v).find("hexadecimal"), std::string::npos);
  EXPECT_NE(parse_whole("1,000", v).find("comma"), std::string::npos);
}

// Every value the registry stores is one deal.II's pattern accepts, and reads back as the number
// parser's value; every value it refuses is an InputError naming the parameter and the reason.
TEST(Registry, AgreesWithDealIIPatterns) {
  ParameterRegistry prm;
  prm.declare_double("A/Real", 1, -1e300, 1e300, "m", "");
  prm.declare_int("A/Whole", 1, -1000000000L, 4000000000000L, "");  // wider than deal.II's int
  prm.declare_vector("A/Vector", "0,0,0", 3, -1e300, 1e300, "m", "");
  const dealii::Patterns::Double real_pattern(-1e300, 1e300);
  const dealii::Patterns::Integer whole_pattern(-1000000000, INT32_MAX);
  std::vector<std::string> forms;
  for (const auto& a : accepted) forms.push_back(a.text);
  for (const auto& r : refused) forms.push_back(r.text);
  for (const char* f : {"2147483647", "2147483648", "-2147483649", "3000000000", "12", "-12"})
    forms.push_back(f);
  int stored = 0;
  for (const auto& f : forms) {
    for (const std::string path : {"A/Real", "A/Whole"}) {
      try {
        prm.set(path, f);
        ++stored;
        const auto& pattern = path == "A/Real" ? static_cast<const dealii::Patterns::PatternBase&>(real_pattern)
                                               : whole_pattern;
        EXPECT_TRUE(pattern.match(trim(f))) << path << " stored '" << f << "'";
        double v = 0;
        EXPECT_EQ(parse_real(f, v), "");
        EXPECT_EQ(path == "A/Real" ? prm.get_double(path) : double(prm.get_int(path)), v) << f;
      } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("parameter '" + path + "'"), std::string::npos) << m;
        EXPECT_NE(m.find("allowed is"), std::string::npos) << m;
      }
    }
    const std::string vec = f + ", 1, 2";
    try {
      prm.set("A/Vector", vec);
      EXPECT_TRUE(dealii::Patterns::List(dealii::Patterns::Double(-1e300, 1e300), 3, 3).match(vec));
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("A/Vector"), std::string::npos);
    }
  }
  EXPECT_GT(stored, 20);
  // The whole-number range is deal.II's int: 3e9 is refused with the range, not by deal.II.
  const std::string m = input_error([&] { prm.set("A/Whole", "3000000000"); });
  EXPECT_NE(m.find("[-1e+09, 2.14748e+09]"), std::string::npos) << m;
}

TEST(Registry, MessagesNameTheFormAndTheParameter) {
  ParameterRegistry prm;
  prm.declare_double("End time", 1e-3, 0, 1e6, "s", "");
  prm.declare_vector("Blocks/Domain min", "0,0,0", 3, -1e9, 1e9, "m", "");
  auto m = input_error([&] { prm.set_assignment("End time=0x1p-3"); });
  EXPECT_NE(m.find("parameter 'End time' = '0x1p-3'"), std::string::npos) << m;
  EXPECT_NE(m.find("hexadecimal"), std::string::npos) << m;
  EXPECT_NE(m.find("allowed is a number in [0, 1e+06] s"), std::string::npos) << m;
  m = input_error([&] { prm.set_assignment("End time=1e-320"); });
  EXPECT_NE(m.find("too small"), std::string::npos) << m;
  m = input_error([&] { prm.parse_text("set End time = 1,5\n", "scene.prm"); });
  EXPECT_NE(m.find("scene.prm, line 1"), std::string::npos) << m;
  EXPECT_NE(m.find("comma"), std::string::npos) << m;
  m = input_error([&] { prm.set_assignment("Blocks/Domain min=0, 1e400, 0"); });
  EXPECT_NE(m.find("number 2 ('1e400') is too large"), std::string::npos) << m;
  m = input_error([&] { prm.set_assignment("Blocks/Domain min=0, 1"); });
  EXPECT_NE(m.find("2 numbers given"), std::string::npos) << m;
  // A binary byte in a value is shown escaped, not written raw to the terminal.
  m = input_error([&] { prm.set_assignment("End time=1\x1b[31m"); });
  EXPECT_NE(m.find("\\x1b"), std::string::npos) << m;
}

TEST(Registry, SceneFilesThatAreNotText) {
  ParameterRegistry prm;
  prm.declare_double("End time", 1e-3, 0, 1e6, "s", "");
  auto m = input_error([&] { prm.parse_file("/dev/zero"); });
  EXPECT_NE(m.find("not a device or pipe"), std::string::npos) << m;
  m = input_error([&] { prm.parse_file(BLASTFIELD_BINARY_DIR); });
  EXPECT_NE(m.find("not a folder"), std::string::npos) << m;
  const std::string binary = write("binary.prm", std::string("set End time = 1\n\0\0\x7f", 20));
  m = input_error([&] { prm.parse_file(binary); });
  EXPECT_NE(m.find("line 2"), std::string::npos) << m;
  EXPECT_NE(m.find("binary"), std::string::npos) << m;
}

TEST(DataFiles, StationsFile) {
  const std::string P = "Output/Stations file";
  EXPECT_EQ(read_stations(write("good.stations", "# name x y z\na 1 2 3\nb -1.5 .5 1e-3\n"), P).size(), 2u);
  struct Case {
    std::string text, expect;
  };
  for (const Case& c : std::vector<Case>{
           {"", "at least one receiver"},
           {"# only a comment\n\n", "at least one receiver"},
           {"a 1 2 3\nb 1 2", "line 2"},                        // truncated
           {"a 1 2 3\nb 1 2 3m\n", "followed by 'm'"},
           {"a 1 2 0x10\n", "hexadecimal"},
           {"a 1 2 1e400\n", "too large"},
           {"a 1,5 2 3\n", "comma"},
           {"a 1 2 3 house x\n", "6 words"},
           {"a 1 2 nan\n", "nan"},
           {std::string("a 1 2 3\n\x7f\x45\x4c\x46\0\0", 14), "binary"},
           {"a 1 2 3\na 4 5 6\n", "appears twice"}}) {
    const std::string m = input_error([&] { read_stations(write("case.stations", c.text), P); });
    EXPECT_NE(m.find(c.expect), std::string::npos) << "'" << c.text << "': " << m;
    EXPECT_NE(m.find("parameter '" + P + "'"), std::string::npos) << m;
  }
  EXPECT_NE(input_error([&] { read_stations("/dev/zero", P); }).find("device"), std::string::npos);
}

TEST(DataFiles, TimeTable) {
  const std::string P = "Charge/Table file";
  EXPECT_EQ(read_time_table(write("good.table", "# t p\n0 0\n1e-4 1\n2e-4 0.5\n"), P).size(), 3u);
  struct Case {
    std::string text, expect;
  };
  for (const Case& c : std::vector<Case>{
           {"", "at least two rows"},
           {"0 0\n", "at least two rows"},
           {"0 0\n1e-4", "line 2"},  // truncated
           {"time pressure\n0 0\n1 1\n", "a header line must start with #"},
           {"0 0\n1e-4 1 2\n", "3 words"},
           {"0 0\n1e-4 1e400\n", "too large"},
           {"0 0\n0x1p-3 1\n", "hexadecimal"},
           {"0 0\n1e-4 2,5\n", "comma"},
           {"0 0\n0 1\n", "increase strictly"},
           {std::string("0 0\n\0\x01\x02", 7), "binary"}}) {
    const std::string m = input_error([&] { read_time_table(write("case.table", c.text), P); });
    EXPECT_NE(m.find(c.expect), std::string::npos) << "'" << c.text << "': " << m;
  }
}

TEST(DataFiles, GmshMesh) {
  const std::string P = "Far field/Mesh file";
  const std::string good_path =
      std::string(BLASTFIELD_SOURCE_DIR) + "/inputs/verification/fem_gmsh.msh";
  const auto s = check_msh_file(good_path, P);
  EXPECT_EQ(s.n_nodes, 525);
  EXPECT_EQ(s.n_hexahedra, 320);
  std::ifstream in(good_path);
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string good = buf.str();
  std::vector<std::string> lines;
  {
    std::istringstream ls(good);
    for (std::string l; std::getline(ls, l);) lines.push_back(l);
  }
  // Cut after every 37th line: each truncation names the file and is an InputError.
  for (std::size_t cut = 0; cut < lines.size(); cut += 37) {
    std::string t;
    for (std::size_t i = 0; i < cut; ++i) t += lines[i] + "\n";
    const std::string m = input_error([&] { check_msh_file(write("cut.msh", t), P); });
    EXPECT_NE(m.find("cut.msh"), std::string::npos) << cut << ": " << m;
  }
  int n_bad = 0;  // each case its own file: the cases are written before they are read
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return write("bad_" + std::to_string(n_bad++) + ".msh", t.replace(at, from.size(), to));
  };
  struct Case {
    std::string path, expect;
  };
  for (const Case& c : std::vector<Case>{
           {write("empty.msh", ""), "empty"},
           {replaced("2.2 0 8", "2.2 1 8"), "binary"},
           {replaced("2.2 0 8", "3.0 0 8"), "version 3.0"},
           {replaced("\n2 1 0 -20\n", "\n2 1 O -20\n"), "line 14"},
           {replaced("\n2 1 0 -20\n", "\n2 1 0x0 -20\n"), "hexadecimal"},
           {replaced("$EndNodes", "$EndNode"), "$EndNodes"},
           {replaced("\n1 3 2 1 1 1 6 7 2\n", "\n1 3 2 1 1 1 6 7 9999\n"), "node 9999"},
           {replaced("\n1 3 2 1 1 1 6 7 2\n", "\n1 3 2 1 1 1 6 7\n"), "this line has 8"},
           {replaced("\n1 3 2 1 1 1 6 7 2\n", "\n1 99 2 1 1 1 6 7 2\n"), "type 99"},
           {replaced("$MeshFormat", "MeshFormat"), "starts with $MeshFormat"},
           {write("text.msh", "hello\n"), "starts with $MeshFormat"},
           {write("binary.msh", std::string("$MeshFormat\n\0\0\0", 15)), "binary"}})
  {
    const std::string m = input_error([&] { check_msh_file(c.path, P); });
    EXPECT_NE(m.find(c.expect), std::string::npos) << c.path << ": " << m;
  }
}

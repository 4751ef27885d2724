// A seeded mutation fuzzer of the input path: the parameter registry (.prm syntax, --set, every
// parameter's rule) and each part's reading and checking of its parameters, stations file and
// time tables (coupling::read_scene_input), without building a mesh.
//
//   fuzz_input N SEED_DIR [--seed S] [--rejected DIR K] [--reasons]
//
// Seeds are every .prm under SEED_DIR. Each input is a seed mutated 1-4 times: a value replaced by
// one of the forms a parser gets wrong (hexadecimal, subnormal, overflow, nan, a sign alone, a
// comma, a unit, a binary byte, a device, ...), a line inserted for a random parameter, a line
// deleted, duplicated or cut, bytes flipped, or a --set given. Each outcome must be acceptance
// or an io::InputError with a message in the user's terms; anything else (another exception, a
// signal, 10 s on one input) is a failure: the input is written to fuzz_failure.prm and the
// program exits 1. --rejected writes K rejected inputs (of distinct messages) to DIR, so that a
// test can run them through the real command line. Deterministic for a given --seed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <dirent.h>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "coupling/scene.h"
#include "coupling/scene_input.h"
#include "io/input_error.h"
#include "io/parameters.h"

namespace {

using namespace blastfield;

// The input under test, for the signal handler (async-signal-safe: written with write(2)).
std::string g_current;
const char* g_kind = "";

void write_failure(const char* what) {
  const int fd = ::open("fuzz_failure.prm", O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ssize_t ignored = ::write(fd, g_current.data(), g_current.size());
    (void)ignored;
    ::close(fd);
  }
  const char* m1 = "fuzz_input: FAILURE (";
  ssize_t ignored = ::write(2, m1, std::strlen(m1));
  ignored = ::write(2, what, std::strlen(what));
  ignored = ::write(2, ") on an input written to fuzz_failure.prm; its mutations: ", 58);
  ignored = ::write(2, g_kind, std::strlen(g_kind));
  ignored = ::write(2, "\n", 1);
  (void)ignored;
}

void on_signal(int sig) {
  write_failure(sig == SIGALRM ? "hang: more than 10 s on one input" : strsignal(sig));
  _exit(1);
}

// The forms of a value that a number parser or a file reader can get wrong.
const std::vector<std::string> nasty = {
    "0x1p-3", "0X10", "1e-320", "-4.9e-324", "1e-400", "1e400", "-1e400", "1.7976931348623159e308",
    "nan", "NaN", "-nan", "inf", "-inf", "Infinity", "-", "+", "", " ", ".", "-.", "1e", "1e+",
    "e5", "1..2", "1.2.3", "1,000", "2,5", "1 000", "10m", "5 s", "1e3x", "++1", "+-1", "0", "-0",
    "-1", "1", "+7", ".5", "5.", "1e308", "-1e308", "2.2250738585072014e-308", "2147483647",
    "2147483648", "-2147483649", "9223372036854775808", "99999999999999999999999", "1e18",
    "1,2", "1,2,3", "1,2,3,4", ",,", "1,,2", "0,0,0", "-1e9,0,1e9", "1e400,0,0", "nan,0,0",
    "true", "false", "TRUE", "yes", "1.0", "3.0", "box", "sphere", "coupled", "fem", "dem",
    "gmsh", "table", "duvall", "none", "/dev/zero", "/dev/null", "/", ".", "..", "/etc/passwd",
    "no_such_file.txt", "../default.stations", "../../inputs/default.stations",
    std::string("\x00\x01", 2), "\xff\xfe\xfd", "\x1b[31m", "\t", "a\\", "#", "=", "==",
    std::string(5000, '9'), std::string(300, 'x'), "1e-3 # comment", "0.1\r"};

class Fuzzer {
 public:
  Fuzzer(std::vector<std::pair<std::string, std::string>> seeds, unsigned long seed)
      : seeds_(std::move(seeds)), rng_(seed) {
    coupling::declare_scene_parameters(prm_);
    paths_ = prm_.declared();
  }

  // A seed as it is: "" if accepted (every scene shipped must be), else the message.
  std::string run_plain(const std::pair<std::string, std::string>& s) {
    prm_.reset();
    try {
      prm_.parse_text(s.second, s.first);
      coupling::read_scene_input(prm_, "");
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }

  // One input: returns "" if accepted, else the rejection's message.
  std::string run_one(std::string& text, std::string& source, std::vector<std::string>& sets) {
    const auto& s = seeds_[pick(seeds_.size())];
    source = s.first;
    text = s.second;
    sets.clear();
    kinds_.clear();
    const int n = 1 + int(pick(4));
    for (int i = 0; i < n; ++i) mutate(text, sets);
    g_current = text;
    for (const auto& a : sets) g_current += "# --set " + a + "\n";
    g_kind = kinds_.c_str();
    prm_.reset();
    alarm(10);
    std::string message;
    try {
      prm_.parse_text(text, source);
      for (const auto& a : sets) prm_.set_assignment(a);
      coupling::read_scene_input(prm_, "");
    } catch (const io::InputError& e) {
      message = e.what();
      if (message.find("parameter '") == std::string::npos || message.size() < 30) {
        alarm(0);
        write_failure(("an InputError without the parameter's name: " + message).c_str());
        std::exit(1);
      }
    } catch (const std::exception& e) {
      alarm(0);
      write_failure((std::string("not an InputError: ") + e.what()).c_str());
      std::exit(1);
    }
    alarm(0);
    return message;
  }

 private:
  std::size_t pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }

  std::string value() {
    switch (pick(5)) {
      case 0: {  // a random number of random magnitude and form
        std::ostringstream o;
        const double m = std::uniform_real_distribution<double>(-1, 1)(rng_);
        o << m * std::pow(10.0, double(int(pick(40)) - 20));
        return o.str();
      }
      case 1:  // a value of another line (right kind for some other parameter)
        return values_.empty() ? "1" : values_[pick(values_.size())];
      default:
        return nasty[pick(nasty.size())];
    }
  }

  static std::vector<std::string> lines_of(const std::string& t) {
    std::vector<std::string> lines;
    std::istringstream in(t);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
  }
  static std::string join(const std::vector<std::string>& lines) {
    std::string t;
    for (const auto& l : lines) t += l + "\n";
    return t;
  }

  void mutate(std::string& text, std::vector<std::string>& sets) {
    auto lines = lines_of(text);
    for (const auto& l : lines) {
      const auto eq = l.find('=');
      if (l.find("set ") != std::string::npos && eq != std::string::npos && values_.size() < 4000)
        values_.push_back(io::trim(l.substr(eq + 1)));
    }
    std::vector<std::size_t> set_lines;
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (lines[i].find('=') != std::string::npos) set_lines.push_back(i);
    const std::size_t op = pick(10);
    if (op <= 2 && !set_lines.empty()) {  // a value replaced
      auto& l = lines[set_lines[pick(set_lines.size())]];
      l = l.substr(0, l.find('=') + 1) + " " + value();
      kinds_ += "value ";
    } else if (op <= 4) {  // a line for any parameter, at the top level (full path via --set)
      const std::string& p = paths_[pick(paths_.size())];
      sets.push_back(p + "=" + value());
      kinds_ += "--set ";
    } else if (op == 5 && !lines.empty()) {  // a line deleted
      lines.erase(lines.begin() + long(pick(lines.size())));
      kinds_ += "delete ";
    } else if (op == 6 && !lines.empty()) {  // a line duplicated or moved
      const std::size_t a = pick(lines.size()), b = pick(lines.size());
      lines.insert(lines.begin() + long(b), lines[a]);
      kinds_ += "duplicate ";
    } else if (op == 7) {  // structure: an extra end, subsection or include, or a cut file
      const std::vector<std::string> extra = {"end", "subsection Rock", "subsection Nowhere",
                                              "include no_such.prm", "include /dev/zero",
                                              "set", "set = 1", "set Rock/Density = 1", "\\",
                                              "subsection", "include"};
      if (pick(3) == 0 && !lines.empty()) {
        lines.resize(pick(lines.size()));
        kinds_ += "truncate ";
      } else {
        lines.insert(lines.begin() + long(pick(lines.size() + 1)), extra[pick(extra.size())]);
        kinds_ += "structure ";
      }
    } else {  // bytes flipped, inserted or removed
      text = join(lines);
      if (text.empty()) text = " ";
      const std::size_t n = 1 + pick(4);
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t at = pick(text.size());
        switch (pick(3)) {
          case 0: text[at] = char(pick(256)); break;
          case 1: text.insert(at, 1, char(pick(256))); break;
          default: text.erase(at, 1);
        }
        if (text.empty()) text = " ";
      }
      kinds_ += "bytes ";
      return;
    }
    text = join(lines);
  }

  std::vector<std::pair<std::string, std::string>> seeds_;
  std::mt19937_64 rng_;
  io::ParameterRegistry prm_;
  std::vector<std::string> paths_, values_;
  std::string kinds_;
};

void find_seeds(const std::string& dir, std::vector<std::pair<std::string, std::string>>& out) {
  DIR* d = opendir(dir.c_str());
  if (!d) return;
  std::vector<std::string> names;
  while (dirent* e = readdir(d)) names.push_back(e->d_name);
  closedir(d);
  std::sort(names.begin(), names.end());  // the same order everywhere: deterministic runs
  for (const auto& n : names) {
    if (n == "." || n == "..") continue;
    const std::string path = dir + "/" + n;
    if (n.size() > 4 && n.substr(n.size() - 4) == ".prm") {
      std::ifstream in(path);
      std::stringstream s;
      s << in.rdbuf();
      out.emplace_back(path, s.str());
    } else if (n.find('.') == std::string::npos) {
      find_seeds(path, out);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: fuzz_input N SEED_DIR [--seed S] [--rejected DIR K]\n";
    return 2;
  }
  const long n = std::atol(argv[1]);
  std::vector<std::pair<std::string, std::string>> seeds;
  find_seeds(argv[2], seeds);
  unsigned long seed = 1;
  std::string rejected_dir;
  long rejected_max = 0;
  bool print_reasons = false;  // --reasons: every distinct rejection's gist with its count
  for (int a = 3; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--seed" && a + 1 < argc) seed = std::stoul(argv[++a]);
    if (arg == "--reasons") print_reasons = true;
    if (arg == "--rejected" && a + 2 < argc) rejected_dir = argv[++a], rejected_max = std::atol(argv[++a]);
  }
  if (seeds.empty()) {
    std::cerr << "fuzz_input: no .prm seeds under " << argv[2] << "\n";
    return 2;
  }
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGALRM}) std::signal(sig, on_signal);

  // Every shipped scene must be accepted as it is; a fragment that other scenes include (a
  // common part, not a scene) may not be, and is then no seed.
  {
    Fuzzer plain(seeds, seed);
    std::vector<std::pair<std::string, std::string>> kept;
    for (const auto& s : seeds) {
      const std::string m = plain.run_plain(s);
      const std::string base = s.first.substr(s.first.find_last_of('/') + 1);
      bool included = false;
      for (const auto& other : seeds)
        included = included || other.second.find("include " + base) != std::string::npos;
      if (m.empty()) {
        kept.push_back(s);
      } else if (!included) {
        std::cerr << "fuzz_input: the scene " << s.first << " itself is refused: " << m << "\n";
        return 1;
      }
    }
    seeds = std::move(kept);
  }
  Fuzzer fuzzer(seeds, seed);
  long accepted = 0, rejected = 0, written = 0;
  std::map<std::string, long> reasons;  // the message's gist: what follows the value
  std::set<std::string> kinds_written;
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i) {
    std::string text, source;
    std::vector<std::string> sets;
    const std::string message = fuzzer.run_one(text, source, sets);
    if (message.empty()) {
      ++accepted;
      continue;
    }
    ++rejected;
    const auto colon = message.find("': ");
    const std::string gist = message.substr(colon == std::string::npos ? 0 : colon + 3, 40);
    const bool fresh = ++reasons[gist] == 1;
    if (fresh && written < rejected_max) {
      // Written beside its seed's folder name, so relative paths in it resolve the same way.
      const std::string base = rejected_dir + "/rejected_" + std::to_string(written);
      std::ofstream(base + ".prm") << text;
      std::ofstream meta(base + ".txt");
      meta << source << "\n";
      for (const auto& s : sets) meta << s << "\n";
      ++written;
    }
  }
  if (print_reasons)
    for (const auto& [gist, count] : reasons) std::cerr << count << "\t" << gist << "\n";
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "{\"inputs\": " << n << ", \"accepted\": " << accepted << ", \"rejected\": "
            << rejected << ", \"distinct_rejections\": " << reasons.size()
            << ", \"crashes\": 0, \"hangs\": 0, \"seeds\": " << seeds.size()
            << ", \"inputs_per_second\": " << (wall > 0 ? double(n) / wall : 0) << "}\n";
  return 0;
}

// The blastfield command line (called by ./blastfield): run, check, params.
// Every error a user can cause ends here as one message and exit code 2; an unstable run
// exits with 3 after writing what it has; a bug exits with 1.
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cstdlib>
#include <mpi.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/mpi.h>

#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "coupling/scene.h"
#include "io/input_error.h"
#include "io/parameters.h"

namespace {

int usage() {
  std::cerr << "usage: blastfield run FILE.prm [--output DIR] [--set \"Section/Key=value\"]...\n"
               "       blastfield check FILE.prm [--set ...]\n"
               "       blastfield params\n";
  return 2;
}

int run(int argc, char** argv, int rank) {
  using namespace blastfield;
  if (argc < 2) return usage();
  const std::string command = argv[1];
  io::ParameterRegistry prm;
  coupling::declare_scene_parameters(prm);
  if (command == "params") {
    if (rank == 0) {
      std::cout << "blastfield parameters: name = default [unit], the allowed values, and what "
                   "it means.\nSections nest with '/', as in --set \"Rock/Density=2600\".\n";
      prm.write_documentation(std::cout);
    }
    return 0;
  }
  if (command != "run" && command != "check") return usage();
  std::string file, output;
  std::vector<std::string> sets;
  for (int a = 2; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--set" || arg == "--output") {
      if (a + 1 >= argc)
        throw io::InputError(arg, "", "needs a value", arg == "--set" ? "--set \"Rock/Density=2600\"" : "--output DIR");
      (arg == "--set" ? sets.emplace_back(argv[++a]) : output = argv[++a]);
    } else if (arg.rfind("--set=", 0) == 0) {
      sets.push_back(arg.substr(6));
    } else if (arg.rfind("--output=", 0) == 0) {
      output = arg.substr(9);
    } else if (arg.rfind("--", 0) == 0) {
      throw io::InputError("command line", arg, "allowed options are --set, --output and --np",
                           "See ./blastfield help.");
    } else if (file.empty()) {
      file = arg;
    } else {
      throw io::InputError("command line", arg, "only one scene file may be given", "");
    }
  }
  if (file.empty())
    throw io::InputError("scene file", "", "a .prm scene file is required",
                         "For example ./blastfield " + command + " inputs/default.prm");
  prm.parse_file(file);
  for (const auto& s : sets) prm.set_assignment(s);

  coupling::Scene scene(prm, MPI_COMM_WORLD, output);
  if (command == "check") {
    scene.describe(std::cout);
    if (rank == 0) std::cout << "check: the scene is valid\n";
    return 0;
  }
  return scene.run();
}

}  // namespace

int main(int argc, char** argv) {
  // Subnormal numbers (below 2.2e-308) arise ahead of every wave front in an explicit scheme and
  // cost x86 cores a hundred cycles per operation: flush them to zero (results differ only
  // below 1e-308). BLASTFIELD_KEEP_SUBNORMALS=1 keeps them, for comparison.
  if (!std::getenv("BLASTFIELD_KEEP_SUBNORMALS")) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  // deal.II's MPI set-up also initialises p4est and PETSc for the far field (and keeps p4est
  // quiet); it finalises MPI when main returns.
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int code = 0;
  try {
    code = run(argc, argv, rank);
  } catch (const blastfield::io::InputError& e) {
    if (rank == 0) std::cerr << "error: " << e.what() << std::endl;
    code = 2;
  } catch (const dealii::ExceptionBase& e) {
    if (rank == 0)
      std::cerr << "blastfield: internal error (please report it with the scene file):\n"
                << e.what() << std::endl;
    code = 1;
  } catch (const std::exception& e) {
    if (rank == 0)
      std::cerr << "blastfield: internal error (please report it with the scene file): "
                << e.what() << std::endl;
    code = 1;
  }
  return code;
}

// Far-field throughput figures for ./blastfield bench (issue 4 "Speed"): DoF-steps per second per
// core of the whole explicit step (operator plus updates, dashpots included) for p = 1 and p = 2
// on boxes of >= 1e6 DoFs, and, measured in the same run on the same meshes, a plain deal.II
// matrix-free elasticity operator application (FE_Q(p) with QGauss(p + 1), FEEvaluation, vmult
// only) as the baseline, with the ratio. Medians of 5 timed repeats. Collective over comm.
#pragma once

#include <mpi.h>

#include "io/json.h"

namespace blastfield {

// Call after MPI (and preferably deal.II's MPI_InitFinalize, which also quiets p4est) is set up.
// Takes ~30-40 s on one core of this machine.
io::Json fem_bench_figures(MPI_Comm comm);

}  // namespace blastfield

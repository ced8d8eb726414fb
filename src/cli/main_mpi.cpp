// jamode-mpi: the jamode command line with --protocol ensembles spread over
// MPI ranks (parallel/mpi_ensemble.hpp). Rank 0 runs the command as jamode
// does, owning every file and all output; the other ranks compute the tasks
// it hands out, print nothing, and end with its exit code. With one rank this
// is the jamode binary exactly (threads only, no messages).
#include <iostream>
#include <memory>
#include <sstream>

#include "jamode/cli/cli.hpp"
#include "jamode/parallel/mpi_ensemble.hpp"

int main(int argc, char** argv) {
  std::unique_ptr<jamode::MpiEnsemble> world;
  try {
    world = std::make_unique<jamode::MpiEnsemble>(&argc, &argv);
  } catch (const std::exception& e) {
    std::cerr << "jamode-mpi: error: " << e.what() << "\n";
    return 1;
  }
  jamode::MpiEnsemble& mpi = *world;
  if (mpi.size() == 1) return jamode::run_cli(argc, argv, std::cout, std::cerr);
  if (mpi.is_writer()) {
    const int code = jamode::run_cli(argc, argv, std::cout, std::cerr, &mpi);
    mpi.announce_exit(code);
    return code;
  }
  // A worker's own messages would repeat rank 0's (the same command line is
  // parsed and checked on every rank): they are kept only to explain, should
  // it ever happen, why this rank could not take tasks.
  std::ostringstream out, err;
  jamode::run_cli(argc, argv, out, err, &mpi);
  return mpi.await_exit(err.str());
}

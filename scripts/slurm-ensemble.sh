#!/usr/bin/env bash
# A SLURM batch script for one jamode ensemble over MPI ranks (README.md,
# "Ensembles over MPI"). Submit with
#     sbatch scripts/slurm-ensemble.sh
# and edit the #SBATCH lines and the command below to suit. Rank 0 writes
# the one output file, so it must be on a file system the job's first node
# can write; the other ranks read and write no files. Resubmitting the same
# script resumes: the packings already in the file are skipped. The log gets
# one line per packing from rank 0, and at the end how many each rank made.
# JAMODE_MPI_BINARY names the executable if it is not ./build/jamode-mpi.
#SBATCH --job-name=jamode-ensemble
#SBATCH --ntasks=64            # MPI ranks; every rank computes
#SBATCH --cpus-per-task=1      # threads per rank: passed on as --jobs
#SBATCH --time=12:00:00
#SBATCH --output=jamode-ensemble-%j.log
set -euo pipefail

jamode_mpi=${JAMODE_MPI_BINARY:-./build/jamode-mpi}

# srun starts the ranks under SLURM's own MPI support (PMIx); on a cluster
# where that is not set up, use: mpirun -n "$SLURM_NTASKS" "$jamode_mpi" ...
srun "$jamode_mpi" --protocol shear --N 64 --mu 0.1 --count 1000 --seed 1 \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "shear-N64-mu0.1.h5"

#!/usr/bin/env bash
# A Slurm batch job for a large ensemble with sabat-mpi, the MPI build of sabat
# (docs/mpi.md): one MPI rank per node, the node's cores as OpenMP threads.
#   sbatch scripts/slurm-ensemble.sh ENSEMBLE.toml [MEMBERS]
# Build first (once, on a login node):
#   cmake -S . -B build-mpi -DSABAT_MPI=ON && cmake --build build-mpi -j
# Adjust the #SBATCH lines (partition, account, time) to your cluster.
#SBATCH --job-name=sabat-ensemble
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=02:00:00
#SBATCH --output=sabat-ensemble-%j.log
set -euo pipefail

file="${1:?usage: sbatch scripts/slurm-ensemble.sh ENSEMBLE.toml [MEMBERS]}"
members=()
if [ -n "${2:-}" ]; then members=(--members "$2"); fi
cd "${SLURM_SUBMIT_DIR:-.}"
out="$(basename "${file%.toml}")-${SLURM_JOB_ID:-local}"

# Threads within a rank: all the cores Slurm gave the task, kept on them.
export OMP_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
export OMP_PROC_BIND=close OMP_PLACES=cores

# srun starts the ranks (PMI/PMIx); `mpirun -np "$SLURM_NTASKS"` works too.
# Every rank reads the ensemble file and the soundings: keep them on a
# shared file system. Rank 0 writes the output.
srun --cpu-bind=cores ./build-mpi/sabat-mpi ensemble "$file" "${members[@]}" \
  --threads "$OMP_NUM_THREADS" -o "$out.h5" --summary-json "$out.json"

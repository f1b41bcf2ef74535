#!/usr/bin/env bash
# Side-by-side benchmark: Debian's LAMMPS (mpirun -np 2) against dstmd (2 OpenMP threads) on
# the same data file: N = 16384, phi = 0.81, the paper's contact parameters, skin 0.2,
# rate 1e-5, dt 0.05, 20000 steps. Runs alternate (LAMMPS, dstmd) PAIRS times; prints each
# run in ns per particle-step (loop time only, setup excluded, for both) and the median
# ratio. Needs only what scripts/setup.sh installs.
#
#   bash bench/lammps_side_by_side.sh [PAIRS=3] [STEPS=20000] [N=16384]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
PAIRS=${1:-3}
STEPS=${2:-20000}
N=${3:-16384}
RATE=1e-5
DSTMD=$PWD/build/dstmd
[ -x "$DSTMD" ] || { echo "build/dstmd not found: run scripts/setup.sh first" >&2; exit 1; }
command -v lmp > /dev/null || { echo "lmp not found: run scripts/setup.sh first" >&2; exit 1; }
MPIRUN=(mpirun -np 2)
if [ "$(id -u)" -eq 0 ]; then MPIRUN+=(--allow-run-as-root); fi

WORK=$(mktemp -d "${TMPDIR:-/tmp}/dstmd-side-by-side.XXXXXX")
echo "work directory: $WORK"
cd "$WORK"

# 1. One packing, written as a LAMMPS data file with the affine profile vx = rate * y.
cat > prep.toml <<TOML
[system]
n = $N
phi = 0.81
seed = 11
[shear]
rate = $RATE
[run]
steps = 0
[output.data]
file = "start.data"
TOML
"$DSTMD" run prep.toml > prep.log

# 2. The same run for both codes.
cat > run.in <<LMP
units lj
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
read_data start.data
pair_style gran/hooke/history 1.0 0.5 1.0 1.0 1.0 1
pair_coeff * *
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
timestep 0.05
fix 1 all nve/sphere disc
fix 2 all enforce2d
fix 3 all deform 1 xy erate $RATE remap v
thermo $STEPS
run $STEPS
LMP
cat > run.toml <<TOML
[system]
lammps_data = "start.data"
[contact]
kn = 1.0
kt = 0.5
gamma_n = 1.0
gamma_t = 1.0
mu = 1.0
dampflag = 1
[integrate]
dt = 0.05
inertia = "disc"
[shear]
rate = $RATE
[neighbour]
skin = 0.2
[run]
steps = $STEPS
threads = 2
TOML

lammps_ns=()
dstmd_ns=()
for k in $(seq 1 "$PAIRS"); do
  OMP_NUM_THREADS=1 "${MPIRUN[@]}" lmp -in run.in -log none -screen lmp.$k.log > /dev/null
  loop=$(awk '/^Loop time of/ {print $4}' lmp.$k.log)
  lammps_ns+=("$(awk -v t="$loop" -v n="$N" -v s="$STEPS" 'BEGIN {printf "%.2f", t / (n * s) * 1e9}')")
  "$DSTMD" run run.toml > dstmd.$k.log
  dstmd_ns+=("$(dstmd_ns_of dstmd.$k.log)")
  echo "pair $k: LAMMPS ${lammps_ns[-1]} ns/particle-step, dstmd ${dstmd_ns[-1]} ns/particle-step"
done

ratios=()
for k in $(seq 0 $((PAIRS - 1))); do
  ratios+=("$(awk -v a="${lammps_ns[$k]}" -v b="${dstmd_ns[$k]}" 'BEGIN {printf "%.2f", a / b}')")
done
echo
echo "N = $N, phi = 0.81, rate $RATE, dt 0.05, skin 0.2, $STEPS steps, $PAIRS pairs"
echo "LAMMPS (mpirun -np 2): median $(median "${lammps_ns[@]}") ns per particle-step"
echo "dstmd (2 threads):     median $(median "${dstmd_ns[@]}") ns per particle-step"
echo "speed-up (per pair):   ${ratios[*]}; median $(median "${ratios[@]}")x"

# Shared by the benchmark scripts (sourced).
# The median of the numbers given as arguments.
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
# The ns per particle-step of a dstmd run log (its "done: ... (X ns per particle-step)" line).
dstmd_ns_of() { sed -n 's/^done: .*(\([0-9.]*\) ns per particle-step).*/\1/p' "$1"; }

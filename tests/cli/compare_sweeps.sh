# Sourced by the kill -9 tests: compare_sweeps REF OTHER checks that OTHER holds the same
# files as REF, each bitwise equal, the manifests and the lock aside (sweep.json,
# ensemble.json and lock say how a run went: times, hosts, pids); prints what differs and
# returns 1 if anything does. Leaves the file count in $compared_files.
compare_sweeps() {
  local ref=$1 other=$2 status=0 f
  (cd "$ref" && find . -type f ! -name sweep.json ! -name ensemble.json ! -name lock | sort) > ref.files
  (cd "$other" && find . -type f ! -name sweep.json ! -name ensemble.json ! -name lock | sort) > other.files
  if ! diff ref.files other.files > /dev/null; then
    echo "FAIL: the file lists differ:" >&2
    diff ref.files other.files >&2 || true
    status=1
  fi
  while read -r f; do
    cmp -s "$ref/$f" "$other/$f" || { echo "FAIL: $f differs from the uninterrupted run's" >&2; status=1; }
  done < ref.files
  compared_files=$(wc -l < ref.files)
  return "$status"
}

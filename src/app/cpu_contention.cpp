// The contention measurement and the thread adapter (cpu_contention.hpp).
//
// Decisions:
// - Only the /proc/stat lines of this process's CPUs count: load on CPUs it may not run on
//   does not slow it (a launcher's binding).
// - Steal time is not busy: it slows a vCPU, but no process here competes for it.
// - Own time is subtracted, spinning included, so dstmd never counts itself as "other".
#include <fmt/format.h>
#include <omp.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <dstmd/app/cpu_contention.hpp>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

namespace dstmd {
namespace {

double seconds_of(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

/// The CPUs of this process's affinity mask (CPU 0 alone if it cannot be read).
std::vector<int> affinity_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof set, &set) == 0)
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) cpus.push_back(c);
  if (cpus.empty()) cpus.push_back(0);
  return cpus;
}

std::string read_proc_stat() {
  std::ifstream in("/proc/stat");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// DSTMD_ADAPT_THREADS=0 (or off, false, no) and an explicit OMP_WAIT_POLICY turn it off.
bool allowed_by_environment() {
  if (const char* v = std::getenv("DSTMD_ADAPT_THREADS")) {
    std::string s(v);
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (s == "0" || s == "off" || s == "false" || s == "no") return false;
  }
  const char* wait = std::getenv("OMP_WAIT_POLICY");
  return wait == nullptr || *wait == '\0';
}

/// Whole CPUs left after rounding others' load up past `threshold`, in [1, requested].
int threads_for(int requested, int cpus, double other, double threshold) {
  const double spare = static_cast<double>(cpus) - std::ceil(other - threshold);
  return static_cast<int>(std::clamp(spare, 1.0, static_cast<double>(requested)));
}

std::string threads_word(int n) { return fmt::format("{} thread{}", n, n == 1 ? "" : "s"); }

}  // namespace

double other_load(const CpuSample& before, const CpuSample& after) {
  const double wall = after.wall - before.wall;
  if (!(wall > 0)) return 0;
  const double other = ((after.busy - before.busy) - (after.own - before.own)) / wall;
  return std::isnan(other) ? other : std::max(0.0, other);
}

double proc_stat_busy_seconds(const std::string& proc_stat, const std::vector<int>& cpus,
                              double ticks_per_second) {
  std::istringstream in(proc_stat);
  std::string line;
  double ticks = 0;
  bool found = false;
  while (std::getline(in, line)) {
    // "cpuN user nice system idle iowait irq softirq steal guest guest_nice"; the first
    // line, "cpu", is the sum over all CPUs of the machine, not only ours.
    if (line.size() < 4 || line.compare(0, 3, "cpu") != 0 ||
        !std::isdigit(static_cast<unsigned char>(line[3])))
      continue;
    std::istringstream fields(line.substr(3));
    int cpu = -1;
    double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0;
    fields >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq;
    if (!fields || std::find(cpus.begin(), cpus.end(), cpu) == cpus.end()) continue;
    ticks += user + nice + system + irq + softirq;
    found = true;
  }
  return found ? ticks / ticks_per_second : std::numeric_limits<double>::quiet_NaN();
}

CpuProbe system_cpu_probe() {
  const std::vector<int> cpus = affinity_cpus();
  const double hz = static_cast<double>(sysconf(_SC_CLK_TCK));
  CpuProbe probe;
  probe.now = [] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  probe.sample = [cpus, hz, now = probe.now] {
    CpuSample s;
    s.wall = now();
    s.busy = proc_stat_busy_seconds(read_proc_stat(), cpus, hz > 0 ? hz : 100.0);
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    s.own = seconds_of(u.ru_utime) + seconds_of(u.ru_stime);
    return s;
  };
  probe.wait = [](double seconds) {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  };
  probe.cpus = static_cast<int>(cpus.size());
  return probe;
}

int choose_threads(int requested, int cpus, double other, int current, const ThreadPolicy& policy) {
  requested = std::max(1, requested);
  current = std::clamp(current, 1, requested);
  if (std::isnan(other)) return current;
  // Shrink only past the higher threshold and grow only below the lower one: between them
  // the count in use stays.
  const int shrink = threads_for(requested, cpus, other, policy.shrink_above);
  const int grow = threads_for(requested, cpus, other, policy.grow_below);
  if (current > shrink) return shrink;
  if (current < grow) return grow;
  return current;
}

ThreadAdapter::ThreadAdapter()
    : ThreadAdapter(omp_get_max_threads(), allowed_by_environment(), system_cpu_probe()) {}

ThreadAdapter::ThreadAdapter(int requested, bool enabled, CpuProbe probe,
                             ThreadAdapterOptions options)
    : requested_(std::max(1, requested)),
      current_(requested_),
      enabled_(enabled && requested_ > 1),
      probe_(std::move(probe)),
      options_(options),
      pieces_(options.piece, 8) {}

ThreadAdapter::~ThreadAdapter() {
  // An embedding program's next run starts from the count it asked for.
  if (current_ != requested_) omp_set_num_threads(requested_);
}

std::optional<std::string> ThreadAdapter::start() {
  if (!enabled_) return std::nullopt;
  last_ = probe_.sample();
  probe_.wait(options_.start_sample);
  return decide(probe_.sample());
}

std::optional<std::string> ThreadAdapter::poll() {
  if (!enabled_) return std::nullopt;
  if (!last_) {
    last_ = probe_.sample();  // no start(): this is the first sample
    return std::nullopt;
  }
  if (probe_.now() - last_->wall < options_.interval) return std::nullopt;
  return decide(probe_.sample());
}

std::int64_t ThreadAdapter::next_stop(std::int64_t step) {
  if (!enabled_) return std::numeric_limits<std::int64_t>::max();
  return pieces_.next_stop(step, probe_.now());
}

std::optional<std::string> ThreadAdapter::decide(const CpuSample& now) {
  const double other = other_load(*last_, now);
  last_ = now;
  if (std::isnan(other)) {
    // No /proc/stat (another system, a sandbox): stay with what was asked for.
    enabled_ = false;
    if (current_ != requested_) omp_set_num_threads(requested_);
    current_ = requested_;
    return std::nullopt;
  }
  last_other_ = other;
  const int to = choose_threads(requested_, probe_.cpus, other, current_, options_.policy);
  if (to == current_) return std::nullopt;
  const std::string line = message(other, current_, to);
  omp_set_num_threads(to);
  current_ = to;
  return line;
}

std::string ThreadAdapter::message(double other, int from, int to) const {
  const std::string busy =
      fmt::format("other processes keep {:.1f} of the {} CPUs busy", other, probe_.cpus);
  if (to > from)
    return fmt::format("threads: {}: {}", busy,
                       to == requested_ ? "back to " + threads_word(to)
                                        : fmt::format("running on {} instead of {}",
                                                      threads_word(to), requested_));
  return fmt::format(
      "threads: {}: running on {} instead of {} (OpenMP threads that share a core spin at "
      "barriers: several times slower, up to ~100x); set run.threads = {} or "
      "OMP_WAIT_POLICY=passive to choose yourself",
      busy, threads_word(to), requested_, to);
}

}  // namespace dstmd

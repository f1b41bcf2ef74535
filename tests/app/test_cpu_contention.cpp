// CPU contention (app/cpu_contention.hpp): the thread-count policy on known cases, the load
// measurement on synthetic /proc/stat samples, the adapter on a scripted machine, and one
// measurement of a real busy child process.
#include <gtest/gtest.h>
#include <omp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <dstmd/app/cpu_contention.hpp>
#include <limits>
#include <string>
#include <thread>

#include "support/test_support.hpp"

namespace dstmd {
namespace {

using test::ThreadCount;

TEST(ThreadPolicy, AQuietMachineKeepsTheRequestedCount) {
  EXPECT_EQ(choose_threads(2, 2, 0.0, 2), 2);
  EXPECT_EQ(choose_threads(2, 2, 0.1, 2), 2);  // daemons, ticks of noise
  EXPECT_EQ(choose_threads(4, 4, 0.3, 4), 4);
  EXPECT_EQ(choose_threads(2, 8, 0.0, 2), 2);  // never more than requested
  EXPECT_EQ(choose_threads(1, 2, 0.0, 1), 1);
}

TEST(ThreadPolicy, OneBusyCpuOfTwoLeavesOneThread) {
  EXPECT_EQ(choose_threads(2, 2, 1.0, 2), 1);
  // Beside two spinning threads a busy process gets 2/3 of a CPU: that is measured.
  EXPECT_EQ(choose_threads(2, 2, 2.0 / 3.0, 2), 1);
  EXPECT_EQ(choose_threads(2, 2, 2.0, 2), 1);  // at least one thread
  EXPECT_EQ(choose_threads(4, 4, 1.0, 4), 3);
  EXPECT_EQ(choose_threads(4, 4, 2.0, 4), 2);
}

TEST(ThreadPolicy, MoreThreadsThanCpusComeDownToTheCpus) {
  EXPECT_EQ(choose_threads(4, 2, 0.0, 4), 2);
}

TEST(ThreadPolicy, NoiseAroundTheThresholdDoesNotFlipTheCount) {
  // Between grow_below (0.2) and shrink_above (0.4) the count in use stays.
  for (const double other : {0.25, 0.3, 0.35, 0.4}) {
    EXPECT_EQ(choose_threads(2, 2, other, 2), 2) << other;
    EXPECT_EQ(choose_threads(2, 2, other, 1), 1) << other;
  }
  EXPECT_EQ(choose_threads(2, 2, 0.45, 2), 1);
  EXPECT_EQ(choose_threads(4, 4, 1.3, 3), 3);
  EXPECT_EQ(choose_threads(4, 4, 1.3, 2), 2);
}

TEST(ThreadPolicy, BackToTheRequestedCountWhenTheLoadGoesAway) {
  EXPECT_EQ(choose_threads(2, 2, 0.1, 1), 2);
  EXPECT_EQ(choose_threads(2, 2, 0.0, 1), 2);
  EXPECT_EQ(choose_threads(4, 4, 0.0, 2), 4);
  EXPECT_EQ(choose_threads(4, 4, 1.1, 2), 3);  // part of the load went away
}

TEST(CpuLoad, OtherLoadIsBusyTimeLessOwnTimeOverWallTime) {
  EXPECT_DOUBLE_EQ(other_load({10, 100, 5}, {12, 104, 6}), 1.5);  // (4 - 1) / 2
  EXPECT_DOUBLE_EQ(other_load({0, 0, 0}, {1, 1, 1}), 0.0);        // all of it ours
  EXPECT_DOUBLE_EQ(other_load({0, 0, 0}, {1, 0.9, 1}), 0.0);      // tick rounding: not < 0
  EXPECT_DOUBLE_EQ(other_load({3, 0, 0}, {3, 5, 0}), 0.0);        // no interval
}

std::string proc_stat(long busy0, long idle0, long busy1, long idle1) {
  // user nice system idle iowait irq softirq steal guest guest_nice; cpu2 is not ours.
  return "cpu  999 0 0 999 0 0 0 0 0 0\n" + std::string("cpu0 ") + std::to_string(busy0 - 3) +
         " 1 1 " + std::to_string(idle0) + " 7 0 1 50 0 0\n" + "cpu1 999999 0 0 0 0 0 0 0 0 0\n" +
         "cpu2 " + std::to_string(busy1 - 3) + " 0 2 " + std::to_string(idle1) + " 0 1 0 9 0 0\n" +
         "intr 1 2 3\nctxt 42\n";
}

TEST(CpuLoad, ProcStatBusyCountsTheGivenCpusWithoutIdleIowaitOrSteal) {
  const std::string text = proc_stat(300, 1000, 500, 2000);
  EXPECT_DOUBLE_EQ(proc_stat_busy_seconds(text, {0, 2}, 100.0), 8.0);  // (300 + 500) / 100
  EXPECT_DOUBLE_EQ(proc_stat_busy_seconds(text, {0}, 100.0), 3.0);
  EXPECT_TRUE(std::isnan(proc_stat_busy_seconds(text, {5}, 100.0)));
  EXPECT_TRUE(std::isnan(proc_stat_busy_seconds("", {0}, 100.0)));
}

TEST(CpuLoad, TwoProcStatSamplesGiveTheOtherProcessesLoad) {
  // Over 2 s: CPUs 0 and 2 ran 150 + 250 ticks busy, 1.0 CPU-second of them ours.
  const CpuSample before{50.0, proc_stat_busy_seconds(proc_stat(300, 1000, 500, 2000), {0, 2}, 100),
                         7.0};
  const CpuSample after{52.0, proc_stat_busy_seconds(proc_stat(450, 1050, 750, 2000), {0, 2}, 100),
                        8.0};
  EXPECT_NEAR(other_load(before, after), 1.5, 1e-12);  // (4.0 - 1.0) / 2
}

/// A scripted machine: others keep `other` CPUs busy, this process `mine`.
struct FakeMachine {
  double t = 100, busy = 0, own = 0;
  double other = 0, mine = 0;
  int samples = 0;
  bool readable = true;

  void advance(double s) {
    t += s;
    busy += (other + mine) * s;
    own += mine * s;
  }
  CpuProbe probe(int cpus) {
    CpuProbe p;
    p.now = [this] { return t; };
    p.sample = [this] {
      ++samples;
      return CpuSample{t, readable ? busy : std::numeric_limits<double>::quiet_NaN(), own};
    };
    p.wait = [this](double s) { advance(s); };
    p.cpus = cpus;
    return p;
  }
};

TEST(ThreadAdapter, StartsOnOneThreadBesideABusyProcessAndSaysWhy) {
  const ThreadCount saved(2);
  FakeMachine m;
  m.other = 1.0;
  ThreadAdapter a(2, true, m.probe(2));
  const std::optional<std::string> line = a.start();
  ASSERT_TRUE(line);
  EXPECT_EQ(a.threads(), 1);
  EXPECT_EQ(omp_get_max_threads(), 1);
  EXPECT_NEAR(*a.last_other(), 1.0, 1e-12);
  EXPECT_NE(line->find("other processes keep 1.0 of the 2 CPUs busy"), std::string::npos) << *line;
  EXPECT_NE(line->find("running on 1 thread instead of 2"), std::string::npos) << *line;
  EXPECT_NE(line->find("spin at barriers"), std::string::npos) << *line;
  EXPECT_NE(line->find("run.threads = 1 or OMP_WAIT_POLICY=passive"), std::string::npos) << *line;
}

TEST(ThreadAdapter, AQuietStartChangesNothing) {
  const ThreadCount saved(2);
  FakeMachine m;
  m.other = 0.05;
  ThreadAdapter a(2, true, m.probe(2));
  EXPECT_FALSE(a.start());
  EXPECT_EQ(a.threads(), 2);
  EXPECT_EQ(omp_get_max_threads(), 2);
}

TEST(ThreadAdapter, PollMeasuresOncePerIntervalAndFollowsTheLoadBothWays) {
  const ThreadCount saved(2);
  FakeMachine m;
  ThreadAdapterOptions o;
  o.interval = 10;
  ThreadAdapter a(2, true, m.probe(2), o);
  m.mine = 0.05;  // asleep in start()
  EXPECT_FALSE(a.start());
  const int after_start = m.samples;

  // Another process starts: the two spinning threads leave it 2/3 of a CPU.
  m.other = 2.0 / 3.0;
  m.mine = 4.0 / 3.0;
  m.advance(9);
  EXPECT_FALSE(a.poll());
  EXPECT_EQ(m.samples, after_start);  // not yet due: nothing read
  m.advance(1.5);
  const std::optional<std::string> down = a.poll();
  ASSERT_TRUE(down);
  EXPECT_EQ(a.threads(), 1);
  EXPECT_EQ(omp_get_max_threads(), 1);

  // On one thread the other process has its CPU: no flip back.
  m.other = 1.0;
  m.mine = 1.0;
  m.advance(10.5);
  EXPECT_FALSE(a.poll());
  EXPECT_NEAR(*a.last_other(), 1.0, 1e-9);  // measured, and kept
  EXPECT_EQ(a.threads(), 1);

  // It ends: back to 2.
  m.other = 0.02;
  m.advance(10.5);
  const std::optional<std::string> up = a.poll();
  ASSERT_TRUE(up);
  EXPECT_NE(up->find("back to 2 threads"), std::string::npos) << *up;
  EXPECT_EQ(a.threads(), 2);
  EXPECT_EQ(omp_get_max_threads(), 2);
}

TEST(ThreadAdapter, TheDestructorRestoresTheRequestedCount) {
  const ThreadCount saved(2);
  FakeMachine m;
  m.other = 1.0;
  {
    ThreadAdapter a(2, true, m.probe(2));
    ASSERT_TRUE(a.start());
    EXPECT_EQ(omp_get_max_threads(), 1);
  }
  EXPECT_EQ(omp_get_max_threads(), 2);
}

TEST(ThreadAdapter, OffItReadsNothingAndNeverSplitsTheLoop) {
  const ThreadCount saved(2);
  FakeMachine m;
  m.other = 1.0;
  for (const auto& [requested, enabled] : {std::pair{1, true}, std::pair{2, false}}) {
    ThreadAdapter a(requested, enabled, m.probe(2));
    EXPECT_FALSE(a.enabled());
    EXPECT_FALSE(a.start());
    m.advance(20);
    EXPECT_FALSE(a.poll());
    EXPECT_EQ(a.next_stop(5), std::numeric_limits<std::int64_t>::max());
    EXPECT_EQ(omp_get_max_threads(), 2);
  }
  EXPECT_EQ(m.samples, 0);
}

TEST(ThreadAdapter, WithoutProcStatItStaysWithTheRequest) {
  const ThreadCount saved(2);
  FakeMachine m;
  m.other = 1.0;
  m.readable = false;
  ThreadAdapter a(2, true, m.probe(2));
  EXPECT_FALSE(a.start());
  EXPECT_FALSE(a.enabled());
  EXPECT_EQ(a.threads(), 2);
  EXPECT_EQ(omp_get_max_threads(), 2);
}

/// Sets an environment variable for the scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_, old_->c_str(), 1);
    else
      unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(ThreadAdapter, TheEnvironmentTurnsItOff) {
  const ThreadCount saved(2);
  {
    const ScopedEnv off("DSTMD_ADAPT_THREADS", "0");
    EXPECT_FALSE(ThreadAdapter().enabled());
  }
  {
    const ScopedEnv chosen("OMP_WAIT_POLICY", "passive");
    EXPECT_FALSE(ThreadAdapter().enabled());
  }
  {
    const ScopedEnv on("DSTMD_ADAPT_THREADS", "1");
    const ScopedEnv unset_wait("OMP_WAIT_POLICY", "");
    EXPECT_TRUE(ThreadAdapter().enabled());
    EXPECT_EQ(ThreadAdapter().requested(), 2);
  }
  const ThreadCount one(1);
  EXPECT_FALSE(ThreadAdapter().enabled());
}

TEST(ThreadAdapter, PiecesLastAboutAQuarterSecondAndGrowAtMostFourfold) {
  FakeMachine m;
  ThreadAdapter a(2, true, m.probe(2));
  const double steps_per_second = 1000;
  std::int64_t step = 0, last_piece = 0;
  for (int k = 0; k < 10; ++k) {
    const std::int64_t stop = a.next_stop(step);
    const std::int64_t piece = stop - step;
    if (k > 0) {
      EXPECT_LE(piece, 4 * last_piece);
    }
    last_piece = piece;
    m.advance(static_cast<double>(piece) / steps_per_second);
    step = stop;
  }
  EXPECT_EQ(last_piece, 250);
}

TEST(CpuLoadOnThisMachine, ABusyChildProcessIsMeasuredAsOtherLoad) {
  CpuProbe probe = system_cpu_probe();
  if (probe.cpus < 2) {
    GTEST_SKIP() << "needs 2 CPUs, this process may use " << probe.cpus;
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    volatile unsigned long spin = 0;
    for (;;) spin = spin + 1;  // killed by the parent
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const CpuSample before = probe.sample();
  probe.wait(1.0);
  const CpuSample after = probe.sample();
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  ASSERT_FALSE(std::isnan(after.busy)) << "/proc/stat not readable";
  // At least the child's CPU (all of one if nothing else runs; 2/3 beside two others).
  EXPECT_GT(other_load(before, after), 0.5);
}

}  // namespace
}  // namespace dstmd

#include <dstmd/engine/stream_schedule.hpp>

#include <algorithm>
#include <stdexcept>

namespace dstmd {

namespace {
// Deferred particles closer than this are joined into one run (each run is one call of the
// vectorised particle pass): the deferred phase of a step at N = 16384 on 2 threads took
// 9.9 us with ~90 runs of ~3 particles, 3.3 us with 2-3 runs of ~115 (omp_get_wtime).
constexpr std::size_t kDeferralGap = 64;
}  // namespace

std::size_t StreamSchedule::deferred_particles() const {
  std::size_t count = 0;
  for (const ParticleRun& r : deferred) count += r.end - r.begin;
  return count;
}

std::vector<std::size_t> even_split(std::size_t chunks, int threads) {
  const auto t_count = static_cast<std::size_t>(threads);
  std::vector<std::size_t> split(t_count + 1);
  for (std::size_t t = 0; t <= t_count; ++t) split[t] = chunks * t / t_count;
  return split;
}

StreamSchedule make_stream_schedule(const VerletList& list, std::size_t n, int threads,
                                    std::size_t chunk, std::size_t batch,
                                    const std::vector<std::size_t>& split) {
  if (threads < 1 || chunk == 0 || batch == 0) throw std::invalid_argument("stream schedule");
  if (list.owner_start.size() != n + 1 || list.incident_start.size() != n + 1)
    throw std::invalid_argument("stream schedule: list not grouped by owner");
  StreamSchedule s;
  s.threads = threads;
  s.particles = n;
  s.chunk = chunk;
  const std::size_t chunks = (n + chunk - 1) / chunk;
  const std::size_t npairs = list.size();
  const auto t_count = static_cast<std::size_t>(threads);

  // Contiguous blocks of chunks.
  if (split.empty()) {
    s.chunk_begin = even_split(chunks, threads);
  } else {
    if (split.size() != t_count + 1 || split.front() != 0 || split.back() != chunks ||
        !std::is_sorted(split.begin(), split.end()))
      throw std::invalid_argument("stream schedule: split is not a partition of the chunks");
    s.chunk_begin = split;
  }

  s.pair_begin.resize(chunks + 1);
  for (std::size_t k = 0; k < chunks; ++k) {
    const std::size_t first = list.owner_start[k * chunk];
    s.pair_begin[k] = std::min((first + batch - 1) / batch * batch, npairs);
  }
  s.pair_begin[chunks] = npairs;

  // A particle is deferred if one of its pairs lies before its thread's first kernel pair.
  // (Over the threads: the schedule is remade at every list build and near-list prune.)
  std::vector<char> deferred(n, 0);
  std::vector<std::size_t> first_pair_of_chunk(chunks);
  for (std::size_t t = 0; t < t_count; ++t)
    for (std::size_t k = s.chunk_begin[t]; k < s.chunk_begin[t + 1]; ++k)
      first_pair_of_chunk[k] = s.pair_begin[s.chunk_begin[t]];
  const std::uint32_t* start = list.incident_start.data();
  const std::uint32_t* incident = list.incident.data();
  const std::int64_t chunk_count = static_cast<std::int64_t>(chunks);
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunk_count; ++k) {
    const std::size_t first_pair = first_pair_of_chunk[static_cast<std::size_t>(k)];
    const std::size_t end = std::min((static_cast<std::size_t>(k) + 1) * chunk, n);
    for (std::size_t a = static_cast<std::size_t>(k) * chunk; a < end; ++a)
      for (std::uint32_t e = start[a]; e < start[a + 1]; ++e)
        if ((incident[e] >> 1) < first_pair) {
          deferred[a] = 1;
          break;
        }
  }

  // Close short gaps between deferred particles: deferring more is always correct, and
  // every run costs a call of the vectorised particle pass.
  for (std::size_t t = 0; t < t_count; ++t) {
    const std::size_t begin = std::min(s.chunk_begin[t] * chunk, n);
    const std::size_t end = std::min(s.chunk_begin[t + 1] * chunk, n);
    std::size_t last = end;  // the last deferred particle seen
    for (std::size_t a = begin; a < end; ++a) {
      if (!deferred[a]) continue;
      if (last != end && a - last <= kDeferralGap)
        std::fill(deferred.begin() + static_cast<std::ptrdiff_t>(last),
                  deferred.begin() + static_cast<std::ptrdiff_t>(a), 1);
      last = a;
    }
  }

  // Maximal runs of each kind, chunk by chunk (deferred runs listed per thread).
  s.run_begin.assign(chunks + 1, 0);
  s.deferred_begin.assign(t_count + 1, 0);
  for (std::size_t t = 0; t < t_count; ++t) {
    for (std::size_t k = s.chunk_begin[t]; k < s.chunk_begin[t + 1]; ++k) {
      s.run_begin[k] = s.runs.size();
      const std::size_t end = std::min((k + 1) * chunk, n);
      for (std::size_t a = k * chunk; a < end;) {
        std::size_t b = a;
        while (b < end && deferred[b] == deferred[a]) ++b;
        (deferred[a] ? s.deferred : s.runs).push_back(ParticleRun{a, b});
        a = b;
      }
    }
    s.deferred_begin[t + 1] = s.deferred.size();
  }
  s.run_begin[chunks] = s.runs.size();

  // After the barrier every kernel call is done, so any thread may integrate any deferred
  // particle. Left with their owners, the deferred runs fall mostly to the threads after a
  // boundary, and the others wait for them at the end of the step: they are shared out
  // evenly instead, in order, cut at multiples of 8 particles (the vector width).
  std::vector<ParticleRun> all;
  all.swap(s.deferred);
  std::size_t total = 0;
  for (const ParticleRun& r : all) total += r.end - r.begin;
  std::vector<std::size_t> quota(t_count + 1);
  for (std::size_t t = 0; t <= t_count; ++t) quota[t] = (total * t / t_count + 7) / 8 * 8;
  quota[t_count] = total;
  std::size_t done = 0, t = 0;
  s.deferred_begin.assign(t_count + 1, 0);
  for (const ParticleRun& r : all) {
    for (std::size_t a = r.begin; a < r.end;) {
      while (t < t_count && done >= quota[t + 1]) s.deferred_begin[++t] = s.deferred.size();
      const std::size_t take = std::min(r.end - a, quota[t + 1] - done);
      s.deferred.push_back(ParticleRun{a, a + take});
      a += take;
      done += take;
    }
  }
  while (t < t_count) s.deferred_begin[++t] = s.deferred.size();
  s.reduction_order = reduction_order(list.incident_start.data(), n);
  return s;
}

std::vector<std::uint32_t> reduction_order(const std::uint32_t* incident_start, std::size_t n) {
  // A stable counting sort of each whole block by incident count (counts of 15 and more
  // share the last bucket); the particles after the last whole block keep index order.
  constexpr std::uint32_t kBuckets = 16;
  std::vector<std::uint32_t> order(n);
  const std::int64_t blocks = static_cast<std::int64_t>(n / kReductionBlock);
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < blocks; ++b) {
    const std::size_t first = static_cast<std::size_t>(b) * kReductionBlock;
    auto bucket = [&](std::size_t a) {
      return std::min(incident_start[a + 1] - incident_start[a], kBuckets - 1);
    };
    std::uint32_t slot[kBuckets + 1] = {};
    for (std::size_t a = first; a < first + kReductionBlock; ++a) ++slot[bucket(a) + 1];
    for (std::uint32_t k = 0; k < kBuckets; ++k) slot[k + 1] += slot[k];
    for (std::size_t a = first; a < first + kReductionBlock; ++a)
      order[first + slot[bucket(a)]++] = static_cast<std::uint32_t>(a);
  }
  for (std::size_t a = static_cast<std::size_t>(blocks) * kReductionBlock; a < n; ++a)
    order[a] = static_cast<std::uint32_t>(a);
  return order;
}

}  // namespace dstmd

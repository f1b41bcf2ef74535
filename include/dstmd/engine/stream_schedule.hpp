// Which thread does what, and when, in a streamed step (ARCHITECTURE.md, "Streamed run").
//
// In a list grouped by owner (the endpoint of smaller index, verlet_list.hpp), every pair of
// particle a lies in the group of a particle <= a. A thread that walks its particle chunks
// in order, running the contact kernel over each chunk's owned pairs and then reducing and
// integrating the chunk's particles, therefore finds every particle's forces complete when
// it gets there, and no later kernel call reads that particle again: kernel, reduction and
// both half kicks of a step share one pass over memory.
//
// With several threads, thread t owns the particle chunks [chunk_begin[t], chunk_begin[t+1])
// and computes the pairs [pair_begin[first chunk], pair_begin[end chunk]). A particle with a
// pair computed by an earlier thread (a partner of smaller index across the thread boundary,
// or a pair in the few that batch rounding hands to the previous thread) is *deferred*: it
// is integrated only after a barrier, when all kernels are done, by whichever thread the
// even share-out of all deferred particles gives it to. Deferring more is
// always correct; short gaps between deferred particles are closed, so that they form a
// few long runs. Nothing else crosses threads. Every particle gets the same operations in the same
// order either way, so the result is bitwise the same for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <dstmd/kernels/particle/pair_force_reduction.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

namespace dstmd {

struct ParticleRun {
  std::size_t begin, end;  ///< particles [begin, end)
};

struct StreamSchedule {
  int threads = 0;
  std::size_t particles = 0;
  std::size_t chunk = 0;  ///< particles per chunk
  /// Thread t owns chunks [chunk_begin[t], chunk_begin[t + 1]) (threads + 1 entries).
  std::vector<std::size_t> chunk_begin;
  /// The kernel call of chunk k covers pairs [pair_begin[k], pair_begin[k + 1]): the chunk's
  /// owned pairs with both ends rounded up to a multiple of `batch` (chunks + 1 entries).
  std::vector<std::size_t> pair_begin;
  /// Runs of chunk k integrated right after its kernel call:
  /// runs[run_begin[k] .. run_begin[k + 1]) (chunks + 1 entries).
  std::vector<ParticleRun> runs;
  std::vector<std::size_t> run_begin;
  /// Runs of thread t integrated after the barrier:
  /// deferred[deferred_begin[t] .. deferred_begin[t + 1]) (threads + 1 entries). All
  /// threads' deferred particles, shared out evenly in order (not by owner).
  std::vector<ParticleRun> deferred;
  std::vector<std::size_t> deferred_begin;
  /// The order in which the reduction sums the particles of each whole block of
  /// kReductionBlock (PairRecordView::order): reduction_order() of the list.
  std::vector<std::uint32_t> reduction_order;

  std::size_t chunks() const { return pair_begin.empty() ? 0 : pair_begin.size() - 1; }
  std::size_t deferred_particles() const;
};

/// The schedule of `list` (grouped by owner, incident lists built) for n particles over
/// `threads` threads, chunks of `chunk` particles and kernel batches of `batch` pairs
/// (a multiple of every vector width). `split` gives the threads' chunks (the chunk_begin
/// of the result: threads + 1 non-decreasing entries from 0 to the chunk count); empty
/// splits the chunks as evenly as OpenMP's static schedule would. Any split gives the same
/// results (stream_balance.hpp chooses one by the threads' measured speed).
StreamSchedule make_stream_schedule(const VerletList& list, std::size_t n, int threads,
                                    std::size_t chunk, std::size_t batch,
                                    const std::vector<std::size_t>& split = {});

/// For each whole block of kReductionBlock particles, its particle indices ordered by
/// incident count (stable); the particles after the last whole block in index order.
/// Summing a block in this order gives every particle the same sums as index order, but
/// the reduction's inner loop then runs the same number of times for many particles in a
/// row, and its exit is predicted.
std::vector<std::uint32_t> reduction_order(const std::uint32_t* incident_start, std::size_t n);

/// The even split of `chunks` over `threads` (threads + 1 entries).
std::vector<std::size_t> even_split(std::size_t chunks, int threads);

}  // namespace dstmd

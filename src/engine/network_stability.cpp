#include <dstmd/engine/network_stability.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <dstmd/engine/simulation.hpp>

namespace dstmd {
namespace {

/// Fixed chunks summed in parallel, parts added in chunk order: the same for any thread
/// count.
constexpr std::size_t kSumChunk = 4096;

template <class Term>
double fixed_chunk_sum(std::size_t n, Term&& term) {
  const std::int64_t chunks = static_cast<std::int64_t>((n + kSumChunk - 1) / kSumChunk);
  std::vector<double> parts(static_cast<std::size_t>(chunks), 0.0);
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::size_t begin = static_cast<std::size_t>(k) * kSumChunk;
    const std::size_t end = std::min(begin + kSumChunk, n);
    double s = 0.0;
    for (std::size_t c = begin; c < end; ++c) s += term(c);
    parts[static_cast<std::size_t>(k)] = s;
  }
  double total = 0.0;
  for (double part : parts) total += part;
  return total;
}

/// A start vector that depends on the particle ids only (not on their storage order).
double start_component(std::int64_t id, int dof) {
  std::uint64_t z = static_cast<std::uint64_t>(id) * 3u + static_cast<std::uint64_t>(dof) +
                    0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
}

/// The touching pairs as the linearised problem needs them.
struct Contact {
  std::int32_t a, b;
  double nx, ny;     // unit normal from b's image to a
  double ra, rb;     // radii
  double kn, kt;     // stiffnesses
  double gn, gt;     // damping coefficients (force per velocity)
};

struct Network {
  std::vector<Contact> contacts;
  // Per particle: the contacts incident on it, (contact << 1) | side, side 1 for b.
  std::vector<std::uint32_t> start, incident;
  // M^-1/2 per degree of freedom: 1/sqrt(m) for x and y, 1/sqrt(I) for theta.
  std::vector<double> inv_sqrt_mass, inv_sqrt_inertia;
};

Network touching_network(const Particles& p, const VerletList& list, const ShiftTable& shifts,
                         const ContactLaw& law, InertiaShape shape) {
  Network net;
  const std::size_t n = p.size();
  const bool tangential = law.mu > 0.0;  // mu = 0: the Coulomb cap removes the tangential force
  for (std::size_t c = 0; c < list.size(); ++c) {
    const std::int32_t i = list.i[c], j = list.j[c];
    const std::uint8_t k = list.shift[c];
    const double dx = p.x[i] - (p.x[j] + shifts.x[k]);
    const double dy = p.y[i] - (p.y[j] + shifts.y[k]);
    const double rsq = dx * dx + dy * dy;
    const double radsum = p.radius[i] + p.radius[j];
    if (!(rsq < radsum * radsum) || rsq == 0.0) continue;
    const double r = std::sqrt(rsq);
    const double meff = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
    const double weight = law.mass_weighted_damping ? meff : 1.0;
    Contact e;
    e.a = i;
    e.b = j;
    e.nx = dx / r;
    e.ny = dy / r;
    e.ra = p.radius[i];
    e.rb = p.radius[j];
    e.kn = law.kn;
    e.kt = tangential ? law.kt : 0.0;
    e.gn = law.gamma_n * weight;
    e.gt = tangential ? law.effective_gamma_t() * weight : 0.0;
    net.contacts.push_back(e);
  }
  net.start.assign(n + 1, 0);
  for (const Contact& e : net.contacts) {
    ++net.start[static_cast<std::size_t>(e.a) + 1];
    ++net.start[static_cast<std::size_t>(e.b) + 1];
  }
  for (std::size_t a = 0; a < n; ++a) net.start[a + 1] += net.start[a];
  net.incident.resize(net.start[n]);
  std::vector<std::uint32_t> fill(net.start.begin(), net.start.end() - 1);
  for (std::size_t c = 0; c < net.contacts.size(); ++c) {
    const std::uint32_t entry = static_cast<std::uint32_t>(c) << 1;
    net.incident[fill[static_cast<std::size_t>(net.contacts[c].a)]++] = entry;
    net.incident[fill[static_cast<std::size_t>(net.contacts[c].b)]++] = entry | 1u;
  }
  const double factor = inertia_factor(shape);
  net.inv_sqrt_mass.resize(n);
  net.inv_sqrt_inertia.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    net.inv_sqrt_mass[a] = 1.0 / std::sqrt(p.mass[a]);
    net.inv_sqrt_inertia[a] = 1.0 / std::sqrt(factor * p.mass[a] * p.radius[a] * p.radius[a]);
  }
  return net;
}

/// v, Bv and the per-contact elongations of q = M^-1/2 v, 3 values per particle.
struct Iterate {
  std::vector<double> v, av, sn, st;
};

/// The operator B = M^-1/2 (alpha K + beta C) M^-1/2: alpha = 1, beta = 0 is the
/// stiffness; alpha = dt^2, beta = 2 dt the velocity-Verlet criterion of every mode at once
/// (w^2 dt^2 + 2 g dt < 4). `drag`: fix viscous on the translations.
struct Operator {
  double alpha = 1.0, beta = 0.0, drag = 0.0;
};

/// sn, st from v (pair pass), then av = B v (gather pass).
void apply_operator(const Network& net, const Operator& op, Iterate& it) {
  const std::int64_t nc = static_cast<std::int64_t>(net.contacts.size());
  const std::int64_t n = static_cast<std::int64_t>(net.inv_sqrt_mass.size());
  const double* v = it.v.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < nc; ++c) {
    const Contact& e = net.contacts[static_cast<std::size_t>(c)];
    const std::size_t a = static_cast<std::size_t>(e.a), b = static_cast<std::size_t>(e.b);
    const double ma = net.inv_sqrt_mass[a], mb = net.inv_sqrt_mass[b];
    const double dx = v[3 * a] * ma - v[3 * b] * mb;
    const double dy = v[3 * a + 1] * ma - v[3 * b + 1] * mb;
    const double spin = e.ra * v[3 * a + 2] * net.inv_sqrt_inertia[a] +
                        e.rb * v[3 * b + 2] * net.inv_sqrt_inertia[b];
    it.sn[static_cast<std::size_t>(c)] = e.nx * dx + e.ny * dy;
    it.st[static_cast<std::size_t>(c)] = -e.ny * dx + e.nx * dy - spin;
  }
  const double drag = op.beta * op.drag;
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < n; ++a) {
    double fx = 0.0, fy = 0.0, tq = 0.0;
    for (std::uint32_t k = net.start[static_cast<std::size_t>(a)];
         k < net.start[static_cast<std::size_t>(a) + 1]; ++k) {
      const std::uint32_t entry = net.incident[k];
      const std::size_t c = entry >> 1;
      const Contact& e = net.contacts[c];
      const double fn = (op.alpha * e.kn + op.beta * e.gn) * it.sn[c];
      const double ft = (op.alpha * e.kt + op.beta * e.gt) * it.st[c];
      // Generalised force B^T f: +-(n fn + t ft) on the translations, -R ft on the spin.
      const double sign = (entry & 1u) ? -1.0 : 1.0;
      fx += sign * (e.nx * fn - e.ny * ft);
      fy += sign * (e.ny * fn + e.nx * ft);
      tq -= ((entry & 1u) ? e.rb : e.ra) * ft;
    }
    const std::size_t s = static_cast<std::size_t>(a);
    const double im = net.inv_sqrt_mass[s];
    it.av[3 * s] = fx * im + drag * im * im * v[3 * s];
    it.av[3 * s + 1] = fy * im + drag * im * im * v[3 * s + 1];
    it.av[3 * s + 2] = tq * net.inv_sqrt_inertia[s];
  }
}

double dot(const std::vector<double>& x, const std::vector<double>& y) {
  return fixed_chunk_sum(x.size(), [&](std::size_t k) { return x[k] * y[k]; });
}

struct PowerResult {
  double lambda = 0.0;
  int iterations = 0;
  bool converged = false;
};

/// Power iteration from it.v (|v| = 1) on `op`: on return it.v is the last iterate, its
/// Rayleigh quotient lambda, and it.sn, it.st its elongations. Rayleigh quotients of the
/// iterates of a positive semi-definite matrix rise monotonically to the top eigenvalue.
PowerResult power_iterate(const Network& net, const Operator& op, Iterate& it,
                          const NetworkStabilityOptions& options) {
  PowerResult r;
  std::vector<double> history;
  const int window = NetworkStabilityOptions::kConvergenceWindow;
  for (int k = 0; k < options.max_iterations; ++k) {
    apply_operator(net, op, it);
    history.push_back(dot(it.v, it.av));
    r.iterations = k + 1;
    const std::size_t h = history.size();
    if (static_cast<int>(h) > window && static_cast<int>(h) >= options.min_iterations &&
        history[h - 1] - history[h - 1 - static_cast<std::size_t>(window)] <=
            options.tolerance * history[h - 1]) {
      r.converged = true;
      break;
    }
    if (k + 1 == options.max_iterations) break;
    const double norm = std::sqrt(dot(it.av, it.av));
    if (!(norm > 0.0)) break;  // the start vector lies in the null space
    for (std::size_t d = 0; d < it.v.size(); ++d) it.v[d] = it.av[d] / norm;
  }
  r.lambda = history.back();
  return r;
}

/// w^2 and g of the last iterate (|v| = 1): its Rayleigh quotients of M^-1 K and M^-1 C.
OscillatorMode mode_of(const Network& net, const Particles& p, double viscous_damping,
                       const Iterate& it) {
  OscillatorMode m;
  const std::size_t nc = net.contacts.size();
  m.omega_squared = fixed_chunk_sum(nc, [&](std::size_t c) {
    const Contact& e = net.contacts[c];
    return e.kn * it.sn[c] * it.sn[c] + e.kt * it.st[c] * it.st[c];
  });
  m.damping_rate = fixed_chunk_sum(nc, [&](std::size_t c) {
    const Contact& e = net.contacts[c];
    return e.gn * it.sn[c] * it.sn[c] + e.gt * it.st[c] * it.st[c];
  });
  if (viscous_damping > 0.0) {
    m.damping_rate += viscous_damping * fixed_chunk_sum(p.size(), [&](std::size_t a) {
      const double vx = it.v[3 * a], vy = it.v[3 * a + 1];
      return (vx * vx + vy * vy) / p.mass[a];
    });
  }
  return m;
}

/// Row sums of the per-contact |A_c|: above every eigenvalue of A (Gershgorin, with the
/// triangle inequality over contacts).
double gershgorin_bound(const Network& net) {
  std::vector<double> rows(3 * net.inv_sqrt_mass.size(), 0.0);
  for (const Contact& e : net.contacts) {
    const std::size_t a = static_cast<std::size_t>(e.a), b = static_cast<std::size_t>(e.b);
    const double ma = net.inv_sqrt_mass[a], mb = net.inv_sqrt_mass[b];
    const double ia = net.inv_sqrt_inertia[a], ib = net.inv_sqrt_inertia[b];
    const double bn[6] = {e.nx * ma, e.ny * ma, 0.0, e.nx * mb, e.ny * mb, 0.0};
    const double bt[6] = {e.ny * ma, e.nx * ma, e.ra * ia, e.ny * mb, e.nx * mb, e.rb * ib};
    double sn = 0.0, st = 0.0;
    for (int q = 0; q < 6; ++q) {
      sn += std::fabs(bn[q]);
      st += std::fabs(bt[q]);
    }
    const std::size_t dof[6] = {3 * a, 3 * a + 1, 3 * a + 2, 3 * b, 3 * b + 1, 3 * b + 2};
    for (int q = 0; q < 6; ++q)
      rows[dof[q]] += e.kn * std::fabs(bn[q]) * sn + e.kt * std::fabs(bt[q]) * st;
  }
  double bound = 0.0;
  for (double r : rows) bound = std::max(bound, r);
  return bound;
}

}  // namespace

OscillatorMode NetworkStability::safe(const OscillatorMode& m) {
  OscillatorMode s;
  s.omega_squared = kEstimateSafety * m.omega_squared;
  s.damping_rate = kEstimateSafety * m.damping_rate;
  return s;
}

double NetworkStability::dt_limit() const {
  if (contacts == 0) return std::numeric_limits<double>::infinity();
  return std::fmin(safe(stiffest).dt_limit(), safe(limiting).dt_limit());
}

NetworkStability network_stability(const Particles& p, const VerletList& list,
                                   const ShiftTable& shifts, const ContactLaw& law,
                                   InertiaShape shape, double viscous_damping,
                                   const NetworkStabilityOptions& options) {
  NetworkStability result;
  const Network net = touching_network(p, list, shifts, law, shape);
  result.contacts = net.contacts.size();
  if (net.contacts.empty()) {
    result.converged = true;
    return result;
  }
  result.omega_squared_bound = gershgorin_bound(net);

  const std::size_t n = p.size(), nc = net.contacts.size();
  Iterate it;
  it.v.resize(3 * n);
  it.av.resize(3 * n);
  it.sn.resize(nc);
  it.st.resize(nc);
  for (std::size_t a = 0; a < n; ++a)
    for (int d = 0; d < 3; ++d)
      it.v[3 * a + static_cast<std::size_t>(d)] = start_component(p.id[a], d);
  const double norm = std::sqrt(dot(it.v, it.v));
  for (double& x : it.v) x /= norm;
  const std::vector<double> start = it.v;

  // The stiffest mode: top eigenvector of M^-1 K.
  Operator stiffness;
  stiffness.drag = viscous_damping;
  const PowerResult top = power_iterate(net, stiffness, it, options);
  result.stiffest = mode_of(net, p, viscous_damping, it);
  result.iterations = top.iterations;
  result.converged = top.converged;

  // The limiting mode: with damping not proportional to stiffness (the paper's law has
  // gamma_t / kt = 2 gamma_n / kn) a less stiff but more damped mode can set the limit.
  // Fixed point of dt -> the limit of the top mode of dt^2 K + 2 dt C, warm-started.
  result.limiting = result.stiffest;
  double dt = result.stiffest.dt_limit();
  for (int round = 0; round < options.max_rounds && std::isfinite(dt); ++round) {
    Operator criterion;
    criterion.alpha = dt * dt;
    criterion.beta = 2.0 * dt;
    criterion.drag = viscous_damping;
    // Warm start, with the start vector mixed in again: the last mode can be orthogonal
    // to the one that limits (the normal and tangential modes of one contact are).
    for (std::size_t d = 0; d < it.v.size(); ++d) it.v[d] += start[d];
    const double warm = std::sqrt(dot(it.v, it.v));
    for (double& x : it.v) x /= warm;
    const PowerResult r = power_iterate(net, criterion, it, options);
    result.iterations += r.iterations;
    result.converged = result.converged && r.converged;
    const OscillatorMode m = mode_of(net, p, viscous_damping, it);
    if (m.dt_limit() < result.limiting.dt_limit()) result.limiting = m;
    const double next = m.dt_limit();
    if (std::fabs(next - dt) <= 1e-4 * dt) break;
    dt = next;
  }
  return result;
}

NetworkStability network_stability(const Simulation& sim, const NetworkStabilityOptions& options) {
  const LeesEdwardsBox& box = sim.box();
  const double offset = sim.neighbour_search().list_offset(box, sim.step_count());
  const ShiftTable shifts =
      ShiftTable::make(box.lx(), box.ly(), offset, box.boundary_velocity());
  return network_stability(sim.particles(), sim.verlet_list(), shifts, sim.settings().law,
                           sim.settings().inertia, sim.settings().viscous_damping, options);
}

}  // namespace dstmd

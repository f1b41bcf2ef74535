// The flow curve of a sweep or an ensemble (flow_curve_analysis.hpp).
#include <dstmd/app/flow_curve_analysis.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <dstmd/analysis/time_series.hpp>
#include <dstmd/app/ensemble.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>

#include "sweep_members.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

/// Per-record quantities, then the two made from the means (ratio, Bagnold ratio).
const std::vector<std::string> kRecordQuantities = {
    "sigma_xy",   "sigma_n_xy", "sigma_t_sym", "couple_stress",        "sigma_k_xy",
    "pressure",   "pressure_n", "pressure_t",  "pressure_k",           "z",
    "z_no_rattlers", "granular_temperature"};
const std::vector<std::string> kPointQuantities = {"tangential_over_normal",
                                                   "sigma_xy_over_rate2"};

/// The per-record series of kRecordQuantities from one stage's observables.
std::vector<std::vector<double>> record_series(const std::string& path) {
  const auto c = read_csv_columns(path);
  const auto& nxy = csv_column(c, "sigma_n_xy", path);
  const auto& txy = csv_column(c, "sigma_t_xy", path);
  const auto& tyx = csv_column(c, "sigma_t_yx", path);
  const auto& kxy = csv_column(c, "sigma_k_xy", path);
  const std::size_t n = nxy.size();
  std::vector<std::vector<double>> s(kRecordQuantities.size(), std::vector<double>(n));
  for (std::size_t r = 0; r < n; ++r) {
    const double tsym = 0.5 * (txy[r] + tyx[r]);
    s[0][r] = nxy[r] + tsym + kxy[r];
    s[1][r] = nxy[r];
    s[2][r] = tsym;
    s[3][r] = txy[r] - tyx[r];
    s[4][r] = kxy[r];
  }
  const std::vector<std::string> direct = {"pressure", "pressure_n", "pressure_t", "pressure_k",
                                           "z", "z_no_rattlers", "granular_temperature"};
  for (std::size_t k = 0; k < direct.size(); ++k) s[5 + k] = csv_column(c, direct[k], path);
  return s;
}

/// One stage of one member: the means after the transient.
struct StageMeans {
  double rate = 0;
  std::size_t samples = 0, discarded = 0;
  bool settled = true;
  double tau_int = 0;
  std::vector<Estimate> values;
};

std::optional<StageMeans> stage_means(const std::string& path, double rate,
                                      std::vector<std::string>& notes) {
  const std::vector<std::vector<double>> series = record_series(path);
  const std::vector<double>& stress = series[0];
  const TransientCut cut = transient_cut(stress);
  const std::size_t keep = stress.size() - cut.discarded;
  if (keep < 2 * BlockLengthRule{}.min_blocks) {
    notes.push_back(fmt::format("{}: {} records after the transient, too few for errors", path, keep));
    return std::nullopt;
  }
  StageMeans m;
  m.rate = rate;
  m.samples = keep;
  m.discarded = cut.discarded;
  m.settled = cut.settled;
  for (std::size_t q = 0; q < series.size(); ++q) {
    const std::vector<double> kept(series[q].begin() + static_cast<std::ptrdiff_t>(cut.discarded),
                                   series[q].end());
    const StationaryMean sm = stationary_mean(kept);
    // The larger of the two errors: blocks shorter than 10 tau_int understate theirs.
    m.values.push_back(Estimate{sm.mean, std::fmax(sm.error, sm.blocks.error)});
    if (q == 0) m.tau_int = sm.tau.tau;
  }
  return m;
}

/// The finished stages' means of one member.
std::vector<StageMeans> member_stages(const SweepMember& m, std::vector<std::string>& notes) {
  const auto observables = [](const RunProfile& p) -> std::optional<std::string> {
    if (!p.observables) return std::nullopt;
    return p.observables->file;
  };
  std::vector<StageMeans> out;
  for (const StageFile& s :
       finished_stage_files(m, observables, "the sweep writes no observables", true, notes))
    if (auto means = stage_means(s.path, s.rate, notes)) out.push_back(std::move(*means));
  return out;
}

/// The point of one rate from its replicas' stage means.
FlowPoint combine(const std::vector<StageMeans>& replicas) {
  FlowPoint p;
  p.rate = replicas.front().rate;
  p.replicas = replicas.size();
  p.samples = replicas.front().samples;
  for (const auto& r : replicas) {
    p.samples = std::min(p.samples, r.samples);
    p.discarded = std::max(p.discarded, r.discarded);
    p.settled = p.settled && r.settled;
    p.tau_int = std::max(p.tau_int, r.tau_int);
  }
  for (std::size_t q = 0; q < kRecordQuantities.size(); ++q) {
    if (replicas.size() == 1) {
      p.values.push_back(replicas.front().values[q]);
      continue;
    }
    std::vector<double> means, errors;
    for (const auto& r : replicas) {
      means.push_back(r.values[q].value);
      errors.push_back(r.values[q].error);
    }
    const bool own_errors =
        std::all_of(errors.begin(), errors.end(), [](double e) { return e > 0; });
    const ReplicaMean c = own_errors ? combine_replicas(means, errors) : combine_replicas(means);
    p.values.push_back(c.mean);
    if (q == 0) p.replica_consistency = c.consistency;
  }
  // From the means: the ratio of the tangential to the normal part and sigma / rate^2
  // (first-order errors; the ratio's ignores the covariance of its two parts).
  const Estimate n = p.values[1], t = p.values[2], s = p.values[0];
  const double ratio = t.value / n.value;
  p.values.push_back(Estimate{ratio, std::fabs(ratio) * std::hypot(t.error / t.value, n.error / n.value)});
  const double r2 = p.rate * p.rate;
  p.values.push_back(Estimate{s.value / r2, s.error / r2});
  return p;
}

void fit_branches(FlowCurve& c) {
  std::vector<double> rate, stress, error;
  for (const auto& p : c.points) {
    rate.push_back(p.rate);
    stress.push_back(p.values[0].value);
    error.push_back(p.values[0].error);
  }
  const bool positive = std::all_of(stress.begin(), stress.end(), [](double s) { return s > 0; }) &&
                        std::all_of(error.begin(), error.end(), [](double e) { return e > 0; });
  if (rate.size() < 2 || !positive) {
    c.notes.push_back("fewer than 2 rates with a positive stress and error: nothing fitted");
    return;
  }
  c.jump = locate_stress_jump(rate, stress, error);
  c.discontinuous = c.jump->stress_ratio.value / ((c.jump->rate_above / c.jump->rate_below) *
                                                  (c.jump->rate_above / c.jump->rate_below)) >
                    kJumpFactor;
  const auto slice = [&](std::size_t a, std::size_t b, std::vector<double>& x,
                         std::vector<double>& y, std::vector<double>& e) {
    x.assign(rate.begin() + a, rate.begin() + b);
    y.assign(stress.begin() + a, stress.begin() + b);
    e.assign(error.begin() + a, error.begin() + b);
  };
  std::vector<double> x, y, e;
  const std::size_t split = c.discontinuous ? c.jump->above : rate.size();
  slice(0, split, x, y, e);
  if (x.size() >= 3)
    c.bagnold = fit_power_law(x, y, e);
  else
    c.notes.push_back(fmt::format("{} rate(s) below the jump: no power law fitted", x.size()));
  if (!c.discontinuous) return;
  slice(split, rate.size(), x, y, e);
  if (x.size() >= 4)
    c.herschel_bulkley = fit_herschel_bulkley(x, y, e);
  else
    c.notes.push_back(fmt::format("{} rate(s) above the jump: no Herschel-Bulkley fit (needs 4)",
                                  x.size()));
}

}  // namespace

const std::vector<std::string>& flow_curve_quantities() {
  static const std::vector<std::string> all = [] {
    std::vector<std::string> q = kRecordQuantities;
    q.insert(q.end(), kPointQuantities.begin(), kPointQuantities.end());
    return q;
  }();
  return all;
}

std::vector<FlowCurve> analyze_flow_curves(const std::string& dir) {
  std::map<std::string, FlowCurve> curves;
  std::map<std::string, std::map<double, std::vector<StageMeans>>> by_rate;
  for (const SweepMember& m : sweep_members(dir)) {
    FlowCurve& c = curves[m.label];
    c.label = m.label;
    c.members.push_back(m.directory);
    for (auto& s : member_stages(m, c.notes)) by_rate[m.label][s.rate].push_back(std::move(s));
  }
  std::vector<FlowCurve> out;
  for (auto& [label, c] : curves) {
    for (const auto& [rate, replicas] : by_rate[label]) c.points.push_back(combine(replicas));
    fit_branches(c);
    out.push_back(std::move(c));
  }
  return out;
}

void write_flow_curve_csv(const std::string& path, const std::vector<FlowCurve>& curves) {
  std::ofstream f(path);
  f << "# dstmd analyze: flow curve (README \"Analysis\"); means over the stationary part of\n"
       "# each stage, errors 1 sigma; replicas: members differing in system.seed only\n";
  f << "curve,rate,replicas,records,discarded,tau_int,settled";
  for (const auto& q : flow_curve_quantities()) f << "," << q << "," << q << "_error";
  f << "\n";
  for (std::size_t k = 0; k < curves.size(); ++k)
    for (const auto& p : curves[k].points) {
      f << fmt::format("{},{:.17g},{},{},{},{:.6g},{}", k, p.rate, p.replicas, p.samples,
                       p.discarded, p.tau_int, p.settled ? 1 : 0);
      for (const auto& v : p.values) f << fmt::format(",{:.17g},{:.17g}", v.value, v.error);
      f << "\n";
    }
  f.flush();
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

void write_flow_curve_report(std::ostream& out, const std::string& dir,
                             const std::vector<FlowCurve>& curves) {
  out << "# Flow curve of " << dir << "\n\n"
      << "Means over the stationary part of each finished stage (transient: twice the MSER-5 "
         "cut of sigma_xy), 1-sigma errors (the larger of the integrated-autocorrelation and "
         "the 10 tau_int block error); members differing only in `system.seed` are combined "
         "as replicas (weighted, raised by the Birge ratio when they disagree). "
         "sigma_xy = sigma_n_xy + (sigma_t_xy + sigma_t_yx) / 2 + sigma_k_xy (SPEC.md "
         "section 4).\n\n";
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const FlowCurve& c = curves[k];
    out << "## Curve " << k << (c.label.empty() ? "" : " (" + c.label + ")") << "\n\n"
        << c.members.size() << " member(s).\n\n"
        << "| rate | replicas | records | sigma_xy | sigma_n_xy | (sigma_t_xy+sigma_t_yx)/2 | "
           "t / n | pressure | z | z (no rattlers) | T_G | sigma_xy / rate^2 |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : c.points) {
      const auto& v = p.values;
      out << fmt::format("| {:.4g} | {} | {}{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                         p.rate, p.replicas, p.samples, p.settled ? "" : " (not settled)",
                         plus_minus(v[0]), plus_minus(v[1]), plus_minus(v[2]), plus_minus(v[12]), plus_minus(v[5]), plus_minus(v[9]), plus_minus(v[10]),
                         plus_minus(v[11]), plus_minus(v[13]));
    }
    out << "\n";
    if (c.jump) {
      out << fmt::format(
          "Largest rise of sigma_xy / rate^2 between adjacent rates: {:.4g} -> {:.4g} (gd_c ~ "
          "{:.3g}), stress ratio {}: {}.\n\n",
          c.jump->rate_below, c.jump->rate_above, c.jump->critical_rate,
          plus_minus(c.jump->stress_ratio),
          c.discontinuous ? fmt::format("sigma / rate^2 rises more than {:g}x: a discontinuous "
                                        "thickening", kJumpFactor)
                          : fmt::format("no rise of sigma / rate^2 beyond {:g}x: no "
                                        "discontinuous thickening between these rates",
                                        kJumpFactor));
    }
    if (c.bagnold)
      out << fmt::format("Power law sigma_xy = a rate^n {}: n = {}, a = {} (chi^2/dof {:.3g}; "
                         "Bagnold: n = 2).\n\n",
                         c.discontinuous ? "below the jump" : "over all rates",
                         plus_minus(c.bagnold->exponent), plus_minus(c.bagnold->amplitude),
                         c.bagnold->chi_square.per_dof());
    if (c.herschel_bulkley)
      out << fmt::format("Herschel-Bulkley above the jump: sigma_y = {}, k = {}, n = {} "
                         "(chi^2/dof {:.3g}).\n\n",
                         plus_minus(c.herschel_bulkley->yield_stress),
                         plus_minus(c.herschel_bulkley->consistency), plus_minus(c.herschel_bulkley->exponent),
                         c.herschel_bulkley->chi_square.per_dof());
    for (const auto& n : c.notes) out << "- " << n << "\n";
    if (!c.notes.empty()) out << "\n";
  }
}

}  // namespace dstmd

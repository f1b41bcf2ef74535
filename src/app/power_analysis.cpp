#include <dstmd/app/power_analysis.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include <dstmd/analysis/fluctuation_relation.hpp>
#include <dstmd/analysis/joint_probability.hpp>
#include <dstmd/analysis/time_series.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>

#include "sweep_members.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

/// One stage of one member, or nothing (with a note) when it cannot be analysed.
std::optional<PowerPoint> stage_power(const std::string& path, double rate,
                                      std::vector<std::string>& notes) {
  const auto c = read_csv_columns(path);
  const auto& strip = csv_column(c, "strip", path);
  const auto& pn = csv_column(c, "power_n_lsq", path);
  const auto& pt = csv_column(c, "power_t_lsq", path);
  const auto& couple = csv_column(c, "couple_stress", path);
  const auto& gd = csv_column(c, "shear_rate_lsq", path);
  const std::size_t strips =
      static_cast<std::size_t>(*std::max_element(strip.begin(), strip.end())) + 1;
  const std::size_t snapshots = strip.size() / strips;
  if (snapshots * strips != strip.size() || snapshots < 8) {
    notes.push_back(fmt::format("{}: {} rows are not enough whole snapshots of {} strips", path,
                                strip.size(), strips));
    return std::nullopt;
  }
  // The transient: the flow curve's rule on the per-snapshot mean power.
  std::vector<double> mean_p(snapshots, 0.0);
  for (std::size_t s = 0; s < snapshots; ++s)
    for (std::size_t k = 0; k < strips; ++k) mean_p[s] += (pn[s * strips + k] + pt[s * strips + k]) / strips;
  const std::size_t first = transient_cut(mean_p).discarded;
  std::vector<double> p, ds, rate_k;
  for (std::size_t i = first * strips; i < strip.size(); ++i) {
    p.push_back(pn[i] + pt[i]);
    ds.push_back(couple[i]);
    rate_k.push_back(gd[i]);
  }
  PowerPoint out;
  out.rate = rate;
  out.replicas = 1;
  out.snapshots = snapshots - first;
  out.strips = strips;
  try {
    const FluctuationRelationBootstrap fr = bootstrap_fluctuation_relation(p, strips);
    out.inverse_beta = fr.inverse_beta;
    out.linearity_per_dof = fr.fit.linearity.per_dof();
    out.bins = fr.fit.bins.size();
    const NegativePowerProbabilities np = negative_power_probabilities(ds, rate_k, strips);
    out.negative_power = np.negative_power;
    out.couple_negative_rate_positive = np.couple_negative_rate_positive;
    out.rate_negative_couple_positive = np.rate_negative_couple_positive;
  } catch (const std::invalid_argument& e) {
    notes.push_back(fmt::format("{}: {}", path, e.what()));
    return std::nullopt;
  }
  return out;
}

/// Weighted mean of the replicas' estimates (a single one as it is).
Estimate combined(const std::vector<Estimate>& e) {
  if (e.size() == 1) return e.front();
  std::vector<double> m, s;
  for (const auto& x : e) {
    m.push_back(x.value);
    s.push_back(x.error);
  }
  const bool own = std::all_of(s.begin(), s.end(), [](double v) { return v > 0 && std::isfinite(v); });
  return (own ? combine_replicas(m, s) : combine_replicas(m)).mean;
}

PowerPoint combine(const std::vector<PowerPoint>& r) {
  PowerPoint p = r.front();
  p.replicas = r.size();
  std::vector<Estimate> ib, np, cn, rn;
  for (const auto& x : r) {
    p.snapshots = std::min(p.snapshots, x.snapshots);
    p.bins = std::min(p.bins, x.bins);
    p.linearity_per_dof = std::max(p.linearity_per_dof, x.linearity_per_dof);
    ib.push_back(x.inverse_beta);
    np.push_back(x.negative_power);
    cn.push_back(x.couple_negative_rate_positive);
    rn.push_back(x.rate_negative_couple_positive);
  }
  p.inverse_beta = combined(ib);
  p.negative_power = combined(np);
  p.couple_negative_rate_positive = combined(cn);
  p.rate_negative_couple_positive = combined(rn);
  return p;
}

}  // namespace

std::vector<PowerCurve> analyze_local_power(const std::string& dir) {
  std::map<std::string, PowerCurve> curves;
  std::map<std::string, std::map<double, std::vector<PowerPoint>>> by_rate;
  for (const SweepMember& m : sweep_members(dir)) {
    PowerCurve& c = curves[m.label];
    c.label = m.label;
    const auto strips = [](const RunProfile& p) -> std::optional<std::string> {
      if (!p.strips) return std::nullopt;
      return p.strips->file;
    };
    for (const StageFile& s : finished_stage_files(
             m, strips, "the sweep writes no strip profiles ([output.strips])", false, c.notes))
      if (auto pt = stage_power(s.path, s.rate, c.notes)) by_rate[m.label][s.rate].push_back(*pt);
  }
  std::vector<PowerCurve> out;
  for (auto& [label, c] : curves) {
    for (const auto& [rate, replicas] : by_rate[label]) c.points.push_back(combine(replicas));
    out.push_back(std::move(c));
  }
  return out;
}

void write_power_csv(const std::string& path, const std::vector<PowerCurve>& curves) {
  std::ofstream f(path);
  f << "# dstmd analyze: local power per rate (SPEC.md section 5; gd by least squares)\n"
       "curve,rate,replicas,snapshots,strips,inverse_beta,inverse_beta_error,linearity_per_dof,"
       "bins,p_t_negative,p_t_negative_error,couple_negative_rate_positive,"
       "couple_negative_rate_positive_error,rate_negative_couple_positive,"
       "rate_negative_couple_positive_error\n";
  for (std::size_t k = 0; k < curves.size(); ++k)
    for (const auto& p : curves[k].points)
      f << fmt::format("{},{:.17g},{},{},{},{:.17g},{:.17g},{:.6g},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                       k, p.rate, p.replicas, p.snapshots, p.strips, p.inverse_beta.value,
                       p.inverse_beta.error, p.linearity_per_dof, p.bins, p.negative_power.value,
                       p.negative_power.error, p.couple_negative_rate_positive.value,
                       p.couple_negative_rate_positive.error, p.rate_negative_couple_positive.value,
                       p.rate_negative_couple_positive.error);
  f.flush();
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

void write_power_report(std::ostream& out, const std::vector<PowerCurve>& curves) {
  out << "# Local power\n\nPer rate, from the strip profiles (gd by least squares): the "
         "fluctuation relation ln P(p)/P(-p) = beta p, 1/beta = T_e / tau_e with its block-"
         "bootstrap error over snapshots and the chi^2/dof of the line; the probabilities of "
         "negative tangential power with block errors.\n\n";
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const PowerCurve& c = curves[k];
    out << "## Curve " << k << (c.label.empty() ? "" : " (" + c.label + ")") << "\n\n"
        << "| rate | replicas | snapshots | 1/beta | chi^2/dof | bins | P(p_t < 0) | "
           "P(ds < 0, gd > 0) | P(gd < 0, ds > 0) |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : c.points)
      out << fmt::format("| {:.4g} | {} | {} | {} | {:.3g} | {} | {} | {} | {} |\n", p.rate,
                         p.replicas, p.snapshots, plus_minus(p.inverse_beta), p.linearity_per_dof,
                         p.bins, plus_minus(p.negative_power), plus_minus(p.couple_negative_rate_positive),
                         plus_minus(p.rate_negative_couple_positive));
    out << "\n";
    for (const auto& n : c.notes) out << "- " << n << "\n";
    if (!c.notes.empty()) out << "\n";
  }
}

}  // namespace dstmd

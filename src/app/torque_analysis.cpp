#include <dstmd/app/torque_analysis.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include <dstmd/analysis/autocorrelation.hpp>
#include <dstmd/analysis/time_series.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>

#include "sweep_members.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

std::optional<TorquePoint> stage_torque(const std::string& path, double rate, double gamma_per_strain,
                                        std::vector<std::string>& notes) {
  const auto c = read_csv_columns(path);
  const auto& torque = csv_column(c, "torque_mean", path);
  const auto& strain = csv_column(c, "strain", path);
  const auto& nxy = csv_column(c, "sigma_n_xy", path);
  if (torque.size() < 40) {
    notes.push_back(fmt::format("{}: {} records, too few for the torque autocorrelation", path, torque.size()));
    return std::nullopt;
  }
  const std::size_t first = transient_cut(nxy).discarded;
  const std::vector<double> t(torque.begin() + static_cast<std::ptrdiff_t>(first), torque.end());
  const double spacing = (strain[1] - strain[0]) * gamma_per_strain;
  if (!(spacing > 0)) {
    notes.push_back(path + ": records not spaced in strain");
    return std::nullopt;
  }
  const std::size_t max_lag =
      std::min<std::size_t>(static_cast<std::size_t>(kMaxLagGamma / spacing), t.size() / 4);
  if (max_lag < 3) {
    notes.push_back(fmt::format("{}: records {:.3g} gamma apart: too few lags below {:g}", path,
                                spacing, kMaxLagGamma));
    return std::nullopt;
  }
  AutocorrelationOptions o;
  o.subtract_mean = false;  // SPEC.md: <T T> / <T^2>
  const std::vector<double> corr = autocorrelation(t, max_lag, o);
  std::vector<double> x, y;
  for (std::size_t k = 1; k < corr.size(); ++k) {
    x.push_back(static_cast<double>(k) * spacing);
    y.push_back(corr[k]);
  }
  TorquePoint p;
  p.rate = rate;
  p.replicas = 1;
  p.spacing_gamma = spacing;
  try {
    const DampedCosineFit f = fit_damped_cosine(x, y);
    p.relaxation = f.relaxation;
    p.fit_per_dof = f.chi_square.per_dof();
    p.converged = f.converged;
  } catch (const std::invalid_argument& e) {
    notes.push_back(fmt::format("{}: {}", path, e.what()));
    return std::nullopt;
  }
  p.lag.assign(1, 0.0);
  p.lag.insert(p.lag.end(), x.begin(), x.end());
  p.correlation = corr;
  return p;
}

TorquePoint combine(const std::vector<TorquePoint>& r) {
  TorquePoint p = r.front();
  p.replicas = r.size();
  if (r.size() == 1) return p;
  std::vector<double> m, e;
  for (const auto& x : r) {
    p.converged = p.converged && x.converged;
    p.fit_per_dof = std::max(p.fit_per_dof, x.fit_per_dof);
    m.push_back(x.relaxation.value);
    e.push_back(x.relaxation.error);
  }
  const bool own = std::all_of(e.begin(), e.end(), [](double v) { return v > 0 && std::isfinite(v); });
  p.relaxation = (own ? combine_replicas(m, e) : combine_replicas(m)).mean;
  return p;
}

}  // namespace

std::vector<TorqueCurve> analyze_torque(const std::string& dir) {
  std::map<std::string, TorqueCurve> curves;
  std::map<std::string, std::map<double, std::vector<TorquePoint>>> by_rate;
  for (const SweepMember& m : sweep_members(dir)) {
    TorqueCurve& c = curves[m.label];
    c.label = m.label;
    const auto observables = [](const RunProfile& p) -> std::optional<std::string> {
      if (!p.observables) return std::nullopt;
      return p.observables->file;
    };
    for (const StageFile& s :
         finished_stage_files(m, observables, "the sweep writes no observables", false, c.notes)) {
      if (!(s.gamma_per_strain > 0)) {
        c.notes.push_back(m.directory + ": the manifest does not record the box (gamma unknown)");
        break;
      }
      if (auto p = stage_torque(s.path, s.rate, s.gamma_per_strain, c.notes))
        by_rate[m.label][s.rate].push_back(std::move(*p));
    }
  }
  std::vector<TorqueCurve> out;
  for (auto& [label, c] : curves) {
    for (const auto& [rate, replicas] : by_rate[label]) {
      TorquePoint p = combine(replicas);
      p.resolved = p.converged && p.relaxation.value > p.spacing_gamma &&
                   std::isfinite(p.relaxation.error) && p.relaxation.error > 0 &&
                   p.relaxation.error < 0.5 * p.relaxation.value;
      c.points.push_back(std::move(p));
    }
    std::vector<double> x, y, e;
    for (const auto& p : c.points)
      if (p.resolved) {
        x.push_back(p.rate);
        y.push_back(p.relaxation.value);
        e.push_back(p.relaxation.error);
      }
    if (x.size() >= 3)
      c.relaxation_law = fit_power_law(x, y, e);
    else
      c.notes.push_back(fmt::format("{} rate(s) with a resolved gamma_rel (converged, above the "
                                    "record spacing, to better than 50 %): no power law",
                                    x.size()));
    out.push_back(std::move(c));
  }
  return out;
}

void write_torque_csv(const std::string& path, const std::vector<TorqueCurve>& curves) {
  std::ofstream f(path);
  f << "# dstmd analyze: mean-torque autocorrelation fit exp(-dgamma/gamma_rel) cos(pi dgamma)\n"
       "curve,rate,replicas,spacing_gamma,gamma_rel,gamma_rel_error,fit_chi2_per_dof,converged,"
       "resolved\n";
  for (std::size_t k = 0; k < curves.size(); ++k)
    for (const auto& p : curves[k].points)
      f << fmt::format("{},{:.17g},{},{:.6g},{:.17g},{:.17g},{:.6g},{},{}\n", k, p.rate,
                       p.replicas, p.spacing_gamma, p.relaxation.value, p.relaxation.error,
                       p.fit_per_dof, p.converged ? 1 : 0, p.resolved ? 1 : 0);
  f.flush();
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

void write_torque_report(std::ostream& out, const std::vector<TorqueCurve>& curves) {
  out << "# Mean torque\n\nPer rate: C(dgamma) = <T T> / <T^2> of the mean torque over lags "
         "up to " << kMaxLagGamma << " gamma, fitted by exp(-dgamma/gamma_rel) cos(pi dgamma) "
         "(errors from the residuals); gamma_rel against rate as a power law (the paper: "
         "1.59 below gd_c).\n\n";
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const TorqueCurve& c = curves[k];
    out << "## Curve " << k << (c.label.empty() ? "" : " (" + c.label + ")") << "\n\n"
        << "| rate | replicas | record spacing (gamma) | gamma_rel | chi^2/dof | resolved |\n"
        << "|---|---|---|---|---|---|\n";
    for (const auto& p : c.points)
      out << fmt::format("| {:.4g} | {} | {:.3g} | {:.4g} ± {:.2g} | {:.3g} | {} |\n", p.rate,
                         p.replicas, p.spacing_gamma, p.relaxation.value, p.relaxation.error,
                         p.fit_per_dof,
                         p.resolved ? "yes" : "no: decorrelated within a record, or not fitted");
    out << "\n";
    if (c.relaxation_law)
      out << fmt::format("gamma_rel = a rate^n: n = {:.3g} ± {:.2g} (chi^2/dof {:.3g}).\n\n",
                         c.relaxation_law->exponent.value, c.relaxation_law->exponent.error,
                         c.relaxation_law->chi_square.per_dof());
    for (const auto& n : c.notes) out << "- " << n << "\n";
    if (!c.notes.empty()) out << "\n";
  }
}

}  // namespace dstmd

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <vector>

#include "xmrsim/app/cli.h"
#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/common/format.h"
#include "xmrsim/io/hdf5_dataset.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/pipeline.h"

namespace xmr::app {
namespace cmp = xmr::compensator;
using nlohmann::json;
using namespace xmr::io;
using namespace xmr::sim;

json ReportJson(const Simulation& sim, const RunReport& r) {
  const auto& s = sim.scenario;
  json j{{"scenario", s.name},
         {"sensor", s.sensor == sensor::BridgeKind::kAmr ? "amr" : "tmr"},
         {"seed", s.seed},
         {"unit", "deg"},
         {"hme_before", r.before.hme},
         {"hme_after", r.after.hme},
         {"gain", r.gain},
         {"status", r.status},
         {"working_range",
          {{"min_amplitude_ratio", r.min_amplitude_ratio},
           {"threshold", s.min_amplitude_ratio},
           {"min_field_mT", r.min_field_T * 1e3},
           {"field_threshold_mT", s.min_field_T * 1e3},
           {"amplitude_over_calibrated",
            {{"min", r.amplitude_over_calibrated_min}, {"max", r.amplitude_over_calibrated_max}}},
           {"in_range", r.in_range}}},
         {"model", r.model_chosen},
         {"mean_reversal_before", r.before.mean_reversal},
         {"mean_reversal_after", r.after.mean_reversal},
         {"period_length_m", s.period_length_m()},
         {"calibration_samples", sim.calibration.x_deg.size()},
         {"validation_samples", sim.validation.x_deg.size()},
         {"suitability",
          {{"relative_spread", r.suitability.relative_spread},
           {"suitable", r.suitability.suitable},
           {"verdict", r.suitability.verdict}}}};
  j["gain_interval"] = GainIntervalJson(r.gain_interval);
  j["gain_interval"]["method"] = "bootstrap over the rated passes (the movement's share only)";
  j["repeats"] = {{"seeds", json::array()}, {"gains", json::array()}};  // run --repeats K
  if (r.family_limit.valid)
    j["model_family_limit"] = {
        {"gain", r.family_limit.gain},
        {"hme_after", r.family_limit.after.hme},
        {"length", r.family_limit.length},
        {"domains", r.family_limit.domains},
        {"family", "plain Lagging-domain model, the chosen N, fitted on the rated samples"}};
  else
    j["model_family_limit"] = nullptr;
  // Every key always present (null where it does not apply): a report's reader never tests
  // for a key (docs/json.md lists them).
  j["schema_version"] = kReportSchemaVersion;
  for (const char* k : {"hme_before_um", "hme_after_um", "refinement", "verification",
                        "model_selection", "schedule"})
    j[k] = nullptr;
  if (r.before.hme_um > 0) {
    j["hme_before_um"] = r.before.hme_um;
    j["hme_after_um"] = r.after.hme_um;
  }
  StoredParams sp;
  sp.params = r.calibration.params;
  sp.length = r.calibration.length;
  sp.unit = "deg";
  sp.model_input = r.calibration.input;
  sp.mode = r.mode;
  sp.source = s.name;
  j["params"] = json::parse(ParamsToJson(sp, &r.calibration));
  if (r.refined) {
    j["refinement"] = {
        {"domains", r.refined_domains},
        {"length", r.refined_length},
        {"initial_objective", r.initial_objective},
        {"refined_objective", r.refined_objective},
        {"chose", r.refinement_choice},
        {"paper_hme_after", r.paper_after.hme},
        {"paper_gain", cmp::Gain(r.before.hme, r.paper_after.hme)},
        {"rated_on", "second half of the validation run (the first half chose N and L)"}};
    j["params"]["phi"] = r.final_params.phi;
    j["params"]["w"] = r.final_params.w;
    j["params"]["domains"] = r.final_params.num_domains();
  }
  if (r.verified)
    j["verification"] = {
        {"hme_before", r.verification_hme_before},
        {"hme_after", r.verification_hme_after},
        {"gain", cmp::Gain(r.verification_hme_before, r.verification_hme_after)},
        {"vetoed", r.vetoed},
        {"on",
         "first half of the validation run, held out; a model that makes it worse is "
         "replaced by the identity"}};
  if (sim.scenario.model == "position") {
    j["model_selection"] = {
        {"hme_plain", r.selection_hme_plain},
        {"hme_position", r.selection_hme_position},
        {"chose", r.model_chosen},
        {"rated_on", "second half of the validation run (the first half chose the model)"},
        {"chosen_by",
         "the mean HME of the first half's two quarters (hme_plain, hme_position, lengths)"}};
    json lengths = json::array();
    for (const auto& c : r.length_candidates) {
      json l = {{"length", c.length}, {"hme_plain", c.hme_plain}};
      if (std::isfinite(c.hme_position)) l["hme_position"] = c.hme_position;
      lengths.push_back(l);
    }
    j["model_selection"]["lengths"] = lengths;
    j["model_selection"]["length"] = r.calibration.length;
    j["model_selection"]["length_from"] =
        r.length_chosen_held_out
            ? "a near tie of the sweep's residual, chosen on the first half of the validation run"
            : "the sweep's least residual";
    if (r.model_chosen == "position") {
      j["params"]["w"] = r.final_params.w;
      j["params"]["modulation"] = r.final_params.modulation;
    }
  }
  if (r.schedule.enabled) {
    const sim::ScheduleReport& sr = r.schedule;
    json sets = json::array();
    for (size_t k = 0; k < sr.values.size(); ++k)
      sets.push_back(
          {{"distance_mm", sr.distances_m[k] * 1e3},
           {"value", sr.values[k]},
           {"length_deg", sr.lengths_deg[k]},
           {"self_check_gain",
            std::isfinite(sr.self_check_gains[k]) ? json(sr.self_check_gains[k]) : json(nullptr)},
           {"compensable", static_cast<bool>(sr.compensable[k])},
           {"phi", sr.params.sets[k].phi},
           {"w", sr.params.sets[k].w}});
    j["schedule"] = {{"variable", sr.variable},
                     {"variable_unit", sr.variable_unit},
                     {"interpolation", compensator::ToString(sr.params.interpolation)},
                     {"nominal_distance_mm", sr.nominal_distance_m * 1e3},
                     {"sets", sets},
                     {"hme_after_scheduled_deg", sr.after_scheduled.hme},
                     {"hme_after_nominal_deg", sr.after_nominal.hme},
                     {"gain_scheduled", sr.gain_scheduled},
                     {"gain_nominal", sr.gain_nominal},
                     {"gain_in_situ", r.gain},
                     {"outside_range_share", sr.outside_share}};
  }
  j["resolved_scenario"] = ScenarioToYaml(s);
  return j;
}

int RunScenario(const RunCommand& c, std::ostream& json_out) {
  std::ostream& out = c.json ? NullStream() : json_out;  // --json: the report alone
  namespace fs = std::filesystem;
  const Scenario sc = ScenarioOf(c.scenario, c.sets);
  const std::string where = c.scenario.empty() ? "scenario amr_default (built in)" : c.scenario;
  // Refused before the output folder exists.
  WithContext(where, [&] { CheckWork(sc, c.max_samples, c.max_grain_steps); });
  CheckThreads(c.threads, "run");
  if (c.repeats < 0 || c.repeats == 1 || c.repeats > kMaxRunRepeats)
    throw std::invalid_argument("--repeats " + std::to_string(c.repeats) + "; expected 0 or 2 to " +
                                std::to_string(kMaxRunRepeats) + " runs with other seeds");
  if (!std::isnan(c.expect_gain) && !(std::isfinite(c.expect_gain) && c.expect_gain <= 100))
    throw std::invalid_argument("--expect-gain " + FormatDouble(c.expect_gain) +
                                "; expected a gain in percent, at most 100");
  if (!std::isnan(c.expect_hme_after) &&
      !(c.expect_hme_after >= 0 && std::isfinite(c.expect_hme_after)))
    throw std::invalid_argument("--expect-hme-after " + FormatDouble(c.expect_hme_after) +
                                "; expected an HME >= 0 [deg]");
  if (!c.expect_status.empty() && c.expect_status != "ok" && c.expect_status != "not_compensated" &&
      c.expect_status != "field_too_weak")
    throw std::invalid_argument("--expect-status " + Echo(c.expect_status) +
                                "; expected ok, not_compensated or field_too_weak");
  std::string h5, report;
  std::optional<OutputFolder> folder;  // removed again if this run made it and fails
  const std::vector<std::string> plots = {"error_vs_position." + c.plot_format,
                                          "calibration." + c.plot_format};
  if (!c.output_dir.empty()) {
    folder.emplace(c.output_dir);
    h5 = (fs::path(c.output_dir) / "dataset.h5").string();
    report = (fs::path(c.output_dir) / "report.json").string();
    CheckOutputPath(h5, c.force);
    CheckOutputPath(report, c.force);
    for (const auto& p : plots) CheckOutputPath((fs::path(c.output_dir) / p).string(), c.force);
  }
  SimulateOptions so;
  so.encoder.threads = c.threads;
  so.max_samples = c.max_samples;
  so.max_grain_steps = c.max_grain_steps;
  so.progress = TerminalProgress("simulate", c.progress);
  Simulation sim;
  RunReport r;
  WithContext(where, [&] {
    sim = Simulate(sc, so);
    EndProgress(so.progress);
    r = CalibrateAndCompensate(&sim);
  });
  // Repeats: the same scenario with seeds seed + 1 .. seed + K (other noise, other random
  // moves), for where another equally valid run's gain lies.
  std::vector<double> repeat_gains;
  std::vector<uint64_t> repeat_seeds;
  for (int k = 1; k <= c.repeats; ++k) {
    Scenario other = sc;
    other.seed = sc.seed + static_cast<uint64_t>(k);
    SimulateOptions ro = so;
    ro.progress = TerminalProgress("repeat " + std::to_string(k) + "/" + std::to_string(c.repeats),
                                   c.progress);
    WithContext(where + " (repeat with seed " + std::to_string(other.seed) + ")", [&] {
      Simulation rs = Simulate(other, ro);
      EndProgress(ro.progress);
      repeat_gains.push_back(CalibrateAndCompensate(&rs).gain);
    });
    repeat_seeds.push_back(other.seed);
  }
  const cmp::GainInterval interval =
      c.repeats > 0 ? cmp::PredictionInterval(repeat_gains) : r.gain_interval;
  const auto report_json = [&] {
    json j = ReportJson(sim, r);
    if (c.repeats > 0) {
      j["gain_interval"] = GainIntervalJson(interval);
      j["gain_interval"]["method"] = "prediction interval from repeats with other seeds";
      j["repeats"] = {{"seeds", repeat_seeds}, {"gains", repeat_gains}};
    }
    return j;
  };
  out << "xmrsim run: scenario " << sc.name << " ("
      << (sc.sensor == sensor::BridgeKind::kAmr ? "AMR" : "TMR") << ", distance "
      << sc.head.distance_m * 1e3 << " mm, seed " << sc.seed << ")\n"
      << r.calibration.BriefReport();
  out << r.refinement;
  PrintHme(out, "before", r.before, "deg");
  if (r.refined) PrintHme(out, "paper ", r.paper_after, "deg");
  PrintHme(out, "after ", r.after, "deg");
  if (!r.in_range && r.min_amplitude_ratio < sc.min_amplitude_ratio)
    std::cerr << "xmrsim: warning: outside the working range: the readings' vector length fell "
                 "to "
              << r.min_amplitude_ratio << " of a saturated film's (limit " << sc.min_amplitude_ratio
              << ", key electronics.min_amplitude_ratio): the field is too weak\n";
  else if (!r.in_range)
    std::cerr << "xmrsim: warning: outside the working range: the field channel read "
              << r.min_field_T * 1e3 << " mT (limit " << sc.min_field_T * 1e3
              << " mT, key electronics.min_field_mT): the field is too weak\n";
  if (r.status != "ok")
    out << "status: " << r.status << " ("
        << (r.in_range ? r.calibration.verdict : "the field is too weak for the film") << ")\n";
  out << "gain = " << std::setprecision(4) << 100.0 * r.gain << " %";
  if (interval.valid)
    out << " (" << std::setprecision(3) << 100 * interval.level << "% "
        << (c.repeats > 0 ? "prediction interval from " + std::to_string(c.repeats) +
                                " repeats with other seeds: "
                          : "bootstrap over the rated passes: ")
        << std::setprecision(4) << 100.0 * interval.lo << " to " << 100.0 * interval.hi << " %)";
  out << "\n";
  if (r.family_limit.valid)
    out << "model-family limit: " << 100.0 * r.family_limit.gain
        << " % (the same family fitted on the rated samples themselves; what the gain falls "
           "short of it is the calibration's, what it falls short of 100 % the model's)\n";
  out << "suitability: " << r.suitability.verdict << "\n";
  out << "working range: lowest vector length " << std::setprecision(3) << r.min_amplitude_ratio
      << " of a saturated film's (limit " << sc.min_amplitude_ratio << ")";
  if (r.field_monitored)
    out << ", lowest field " << r.min_field_T * 1e3 << " mT (limit " << sc.min_field_T * 1e3
        << " mT)";
  out << (r.in_range ? ": inside" : ": outside") << "\n";
  out << "  vector length against its calibrated median: " << r.amplitude_over_calibrated_min
      << " to " << r.amplitude_over_calibrated_max
      << " (reported only; an IC that sets its gain at calibration checks this, e.g. 60-120%)\n"
      << std::setprecision(6);
  if (r.schedule.enabled) {
    const sim::ScheduleReport& sr = r.schedule;
    out << "schedule over " << sr.variable << " [" << sr.variable_unit << "], " << sr.values.size()
        << " sets at " << sc.schedule.from_m * 1e3 << ".." << sc.schedule.to_m * 1e3
        << " mm: HME after " << sr.after_scheduled.hme << " deg, gain " << 100.0 * sr.gain_scheduled
        << " %; the nominal model (" << sr.nominal_distance_m * 1e3 << " mm): HME after "
        << sr.after_nominal.hme << " deg, gain " << 100.0 * sr.gain_nominal << " %\n";
    if (sr.outside_share > 0)
      out << "schedule: " << std::setprecision(3) << 100.0 * sr.outside_share
          << " % of the rated samples lay outside the calibrated range (end sets used)\n";
  }
  if (!report.empty()) {
    WriteSimulationHdf5(h5, sim, c.force);
    WriteAtomically(report, c.force,
                    [&](std::ostream& os) { os << report_json().dump(2) << "\n"; });
    folder->Keep();
    Plot("plot_run.py", {h5, report}, c.output_dir, plots, c.force, c.plot_format);
    out << "wrote " << h5 << ", " << report << " and plots in " << c.output_dir << "\n";
  }
  if (c.json) json_out << report_json().dump(2) << "\n";
  // The gate, after every output is written: one line per failed expectation on stderr.
  const auto pct = [](double v) { return FormatDouble(std::round(v * 1e4) / 1e2) + " %"; };
  const std::string range =
      interval.valid ? " (interval " + pct(interval.lo) + " to " + pct(interval.hi) + ")" : "";
  std::vector<std::string> failed;
  if (!std::isnan(c.expect_gain) && !(100.0 * r.gain >= c.expect_gain))
    failed.push_back("gain " + pct(r.gain) + range + " is below --expect-gain " +
                     FormatDouble(c.expect_gain) + " %");
  if (!std::isnan(c.expect_hme_after) && !(r.after.hme <= c.expect_hme_after))
    failed.push_back("HME after " + FormatDouble(r.after.hme) +
                     " deg is above --expect-hme-after " + FormatDouble(c.expect_hme_after) +
                     " deg");
  if (!c.expect_status.empty() && r.status != c.expect_status)
    failed.push_back("status " + r.status + " is not --expect-status " + c.expect_status);
  for (const auto& f : failed) std::cerr << "xmrsim: expectation failed: " << f << "\n";
  return failed.empty() ? 0 : kExitExpectationFailed;
}

// The command line: `xmrsim run` and its options (main.cc dispatches).
Command AddRunCommand(CLI::App& app) {
  auto run = std::make_shared<RunCommand>();
  auto* r = app.add_subcommand(
      "run",
      "simulate, calibrate, compensate and rate a scenario (default: the built-in amr_default)");
  r->add_option("scenario", run->scenario, "scenario YAML (default: the built-in amr_default)");
  AddScenarioSets(r, &run->sets);
  r->add_option("-o,--output-dir", run->output_dir,
                "folder for dataset.h5, report.json and plots (default: print only)");
  r->add_flag("--force", run->force, "replace existing output files");
  r->add_flag("--json", run->json, "print the report (JSON, as report.json) instead of text");
  r->add_option("--plot-format", run->plot_format, "png, svg or pdf")
      ->check(CLI::IsMember({"png", "svg", "pdf"}))
      ->capture_default_str();
  r->add_option("-j,--threads", run->threads,
                "threads across the film's grains (the same dataset for any count)")
      ->capture_default_str();
  AddWorkLimits(r, &run->max_samples, &run->max_grain_steps);
  r->add_option("--repeats", run->repeats,
                "also run K other seeds (seed+1..seed+K) for the gain's 95% prediction interval "
                "(0: a bootstrap over the rated passes)")
      ->capture_default_str();
  r->add_option("--expect-gain", run->expect_gain,
                "gate: exit 4 when the gain [%] is below this (the message names the interval)");
  r->add_option("--expect-hme-after", run->expect_hme_after,
                "gate: exit 4 when the HME after compensation [deg] is above this");
  r->add_option("--expect-status", run->expect_status,
                "gate: exit 4 unless the status is this (ok, not_compensated, field_too_weak)");
  return {r, [run](const GlobalFlags& flags, std::ostream& text) {
            run->progress = !flags.quiet;
            return RunScenario(*run, run->json ? std::cout : text);
          }};
}

}  // namespace xmr::app

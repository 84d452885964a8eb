#pragma once
/// @file
/// Text renderings of run reports (boptgmm/application/report_runs.h): an
/// aligned table for people, CSV for spreadsheets, JSON for exact comparison
/// of runs, and an SVG learning-curve plot. Every function is pure (returns
/// the text; the caller writes it) and locale-independent.

#include <string>
#include <vector>

#include "boptgmm/application/report_runs.h"

namespace boptgmm {

/// `bopt-gmm runs` as an aligned table: one header line, then one line per
/// run (name, kind, status, progress, trials, incumbent success).
std::string RenderRunListingTable(const std::vector<RunListing>& runs);

/// `bopt-gmm runs` as CSV: a header row, then one row per run. Fields are
/// quoted as RFC 4180 says (a field holding a comma, a double quote, CR or LF
/// is enclosed in double quotes, inner quotes doubled); rows end with "\n".
/// Absent values are empty fields; numbers read back exactly.
std::string RenderRunListingCsv(const std::vector<RunListing>& runs);

/// `bopt-gmm runs` as one JSON document {"runs": [...]}.
std::string RenderRunListingJson(const std::vector<RunListing>& runs);

/// Reports as an aligned table, one line per run (status, base and incumbent
/// success with 95 % intervals, episodes to 80 %, training episodes, trials,
/// wall time), followed by each run's learning curve.
std::string RenderReportTable(const std::vector<RunReport>& reports);

/// Reports as CSV, one row per run (RFC 4180 quoting as above); numbers are
/// written in full precision.
std::string RenderReportCsv(const std::vector<RunReport>& reports);

/// Reports as one JSON document: {"format": "bopt-gmm-report", "version": 1,
/// "runs": [{"name", "kind", "task", "update", "seed", ..., "configuration",
/// "summary": {"status", "base_success", "base_interval", "incumbent_success",
/// "incumbent_interval", "episodes_to_80", "training_episodes", ...},
/// "curve": [...], "trials": [...], "evaluations": [...]}]}. Numbers are
/// written so that they read back bit-identically; absent values are null.
/// See docs/usage.md ("Reports") for every key.
std::string RenderReportJson(const std::vector<RunReport>& reports);

/// Geometry and labels of the learning-curve plot (pixels).
struct LearningCurvePlotOptions {
  double width = 860.0;
  double height = 500.0;
  /// Space between the image border and the plotting area; the legend sits
  /// in the right margin.
  double margin_left = 70.0;
  double margin_right = 200.0;
  double margin_top = 50.0;
  double margin_bottom = 60.0;
  /// Empty: "Deep-evaluated success vs. training episodes".
  std::string title;

  /// True when the plotting area is at least 10 × 10 pixels.
  bool IsValid(std::string* error) const;
};

/// The axes a plot of `reports` uses, exposed so that tests and callers can
/// locate a point: x from 0 to x_max training episodes, y from 0 to 1.
struct LearningCurveAxes {
  /// A round number ≥ every run's budget, training episodes and evaluation.
  double x_max = 1.0;
  /// Distance between x ticks (training episodes).
  double x_step = 1.0;
  /// The plotting area in pixels (top-left origin, y grows downwards).
  double left = 0.0;
  double top = 0.0;
  double plot_width = 0.0;
  double plot_height = 0.0;
  /// Pixel column of `training_episodes`.
  double X(double training_episodes) const;
  /// Pixel row of `success` in [0, 1].
  double Y(double success) const;
};

/// The axes of the learning-curve plot of `reports`.
/// @throws InvalidArgument when the options are invalid.
LearningCurveAxes LearningCurveAxesFor(const std::vector<RunReport>& reports,
                                       const LearningCurvePlotOptions& options = {});

/// An SVG 1.1 document (with an XML declaration) plotting deep-evaluated
/// success (0–100 %) against training episodes for every run: one colour per
/// run, a circle marker at each complete evaluation, a step line (the
/// incumbent holds until replaced, drawn up to the run's stored training
/// episodes), its Wilson 95 % interval as a light band, the base policy as a
/// dashed horizontal line, ticked and labelled axes, a legend of run names
/// (XML-escaped) and a title. Coordinates are written with two decimals.
/// @throws InvalidArgument when the options are invalid.
std::string RenderLearningCurveSvg(const std::vector<RunReport>& reports,
                                   const LearningCurvePlotOptions& options = {});

}  // namespace boptgmm

// The SVG learning-curve plot, written by hand: the document is small and
// regular, and a plotting library would be a dependency for one picture.

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "boptgmm/adapters/report/report_formats.h"
#include "boptgmm/domain/errors.h"
#include "report_text.h"

namespace boptgmm {
namespace {

using report_text::Fixed;

// Tableau's ten-colour palette: distinct on screen and in greyscale print.
constexpr const char* kPalette[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f",
                                    "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};
constexpr int kPaletteSize = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));

const char* Colour(std::size_t run) { return kPalette[run % kPaletteSize]; }

std::string EscapeXml(std::string_view text) {
  std::string escaped;
  for (const char c : text) {
    switch (c) {
      case '&': escaped += "&amp;"; break;
      case '<': escaped += "&lt;"; break;
      case '>': escaped += "&gt;"; break;
      case '"': escaped += "&quot;"; break;
      case '\'': escaped += "&apos;"; break;
      default:
        // Control characters other than tab and newline are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          escaped += ' ';
        } else {
          escaped += c;
        }
    }
  }
  return escaped;
}

std::string Px(double value) { return Fixed(value, 2); }

// The step that gives at most ten ticks over [0, extent]: 1, 2 or 5 × 10^k,
// never below one episode.
double TickStep(double extent) {
  double magnitude = 1.0;
  while (true) {
    for (const double factor : {1.0, 2.0, 5.0}) {
      const double step = factor * magnitude;
      if (extent / step <= 10.0) return step;
    }
    magnitude *= 10.0;
  }
}

// Where the run's x axis ends: the training episodes stored, or the last
// evaluation if a history were ever inconsistent.
double RunEnd(const RunReport& report) {
  double end = report.training_episodes;
  for (const CurvePoint& p : report.curve) end = std::max(end, double(p.training_episodes));
  return end;
}

// "x1,y1 x2,y2 ..." for a points attribute.
class PointList {
 public:
  void Add(double x, double y) {
    if (!text_.empty()) text_ += ' ';
    text_ += Px(x) + "," + Px(y);
  }
  const std::string& str() const { return text_; }

 private:
  std::string text_;
};

class SvgWriter {
 public:
  void Line(const std::string& text) { svg_ += text + "\n"; }
  const std::string& str() const { return svg_; }

 private:
  std::string svg_;
};

void DrawAxes(const LearningCurveAxes& axes, SvgWriter& svg) {
  const double bottom = axes.top + axes.plot_height;
  const double right = axes.left + axes.plot_width;
  svg.Line("<g id=\"axes\" font-family=\"sans-serif\" font-size=\"12\" fill=\"#333\">");
  // Horizontal grid and y ticks every 10 %, labelled every 20 %.
  for (int percent = 0; percent <= 100; percent += 10) {
    const double y = axes.Y(percent / 100.0);
    // The 80 % line is the target episodes_to_80 measures: dotted and darker.
    const std::string style = percent == 80 ? "stroke=\"#999\" stroke-dasharray=\"2 3\""
                                            : "stroke=\"#e5e5e5\"";
    svg.Line("<line x1=\"" + Px(axes.left) + "\" y1=\"" + Px(y) + "\" x2=\"" + Px(right) +
             "\" y2=\"" + Px(y) + "\" " + style + " stroke-width=\"1\"/>");
    svg.Line("<line x1=\"" + Px(axes.left - 5) + "\" y1=\"" + Px(y) + "\" x2=\"" +
             Px(axes.left) + "\" y2=\"" + Px(y) + "\" stroke=\"#333\" stroke-width=\"1\"/>");
    if (percent % 20 == 0) {
      svg.Line("<text x=\"" + Px(axes.left - 8) + "\" y=\"" + Px(y + 4) +
               "\" text-anchor=\"end\">" + std::to_string(percent) + " %</text>");
    }
  }
  // X ticks at every step.
  const int ticks = static_cast<int>(std::lround(axes.x_max / axes.x_step));
  for (int i = 0; i <= ticks; ++i) {
    const double episodes = i * axes.x_step;
    const double x = axes.X(episodes);
    svg.Line("<line x1=\"" + Px(x) + "\" y1=\"" + Px(bottom) + "\" x2=\"" + Px(x) + "\" y2=\"" +
             Px(bottom + 5) + "\" stroke=\"#333\" stroke-width=\"1\"/>");
    svg.Line("<text x=\"" + Px(x) + "\" y=\"" + Px(bottom + 19) + "\" text-anchor=\"middle\">" +
             report_text::Exact(episodes) + "</text>");
  }
  // The frame's left and bottom edges.
  svg.Line("<polyline points=\"" + Px(axes.left) + "," + Px(axes.top) + " " + Px(axes.left) +
           "," + Px(bottom) + " " + Px(right) + "," + Px(bottom) +
           "\" fill=\"none\" stroke=\"#333\" stroke-width=\"1\"/>");
  svg.Line("<text x=\"" + Px(axes.left + axes.plot_width / 2) + "\" y=\"" + Px(bottom + 42) +
           "\" text-anchor=\"middle\" font-size=\"13\">training episodes</text>");
  const double label_y = axes.top + axes.plot_height / 2;
  svg.Line("<text x=\"" + Px(axes.left - 50) + "\" y=\"" + Px(label_y) +
           "\" text-anchor=\"middle\" font-size=\"13\" transform=\"rotate(-90 " +
           Px(axes.left - 50) + " " + Px(label_y) +
           ")\">deep-evaluated success (95 % interval)</text>");
  svg.Line("</g>");
}

void DrawRun(const RunReport& report, std::size_t index, const LearningCurveAxes& axes,
             SvgWriter& svg) {
  const std::string colour = Colour(index);
  const std::string name = EscapeXml(report.name);
  svg.Line("<g class=\"run\" id=\"run-" + std::to_string(index) + "\">");
  svg.Line("<title>" + name + "</title>");
  const std::vector<CurvePoint>& curve = report.curve;
  if (!curve.empty()) {
    const double end = RunEnd(report);
    // Segment j holds from evaluation j to the next one (the last to the end).
    const auto segment_end = [&](std::size_t j) {
      return j + 1 < curve.size() ? double(curve[j + 1].training_episodes) : end;
    };

    // The interval band: upper edges forwards, lower edges backwards.
    PointList band;
    for (std::size_t j = 0; j < curve.size(); ++j) {
      band.Add(axes.X(curve[j].training_episodes), axes.Y(curve[j].success.interval.high));
      band.Add(axes.X(segment_end(j)), axes.Y(curve[j].success.interval.high));
    }
    for (std::size_t j = curve.size(); j-- > 0;) {
      band.Add(axes.X(segment_end(j)), axes.Y(curve[j].success.interval.low));
      band.Add(axes.X(curve[j].training_episodes), axes.Y(curve[j].success.interval.low));
    }
    svg.Line("<polygon class=\"interval\" points=\"" + band.str() + "\" fill=\"" + colour +
             "\" fill-opacity=\"0.15\" stroke=\"none\"/>");

    // The base policy across the whole plot, dashed.
    if (report.base) {
      const double y = axes.Y(report.base->rate);
      svg.Line("<line class=\"base\" x1=\"" + Px(axes.X(0)) + "\" y1=\"" + Px(y) + "\" x2=\"" +
               Px(axes.X(axes.x_max)) + "\" y2=\"" + Px(y) + "\" stroke=\"" + colour +
               "\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>");
    }

    // The incumbent's success as a step line.
    PointList steps;
    for (std::size_t j = 0; j < curve.size(); ++j) {
      const double y = axes.Y(curve[j].success.rate);
      steps.Add(axes.X(curve[j].training_episodes), y);
      steps.Add(axes.X(segment_end(j)), y);
    }
    svg.Line("<polyline class=\"incumbent\" points=\"" + steps.str() +
             "\" fill=\"none\" stroke=\"" + colour + "\" stroke-width=\"2\"/>");

    // A marker per evaluation, with its numbers as a tooltip.
    for (const CurvePoint& p : curve) {
      const std::string what =
          (p.evaluation == 0 ? std::string("base policy")
                             : "evaluation " + std::to_string(p.evaluation) + " (after trial " +
                                   std::to_string(p.trial) + ")") +
          " at " + std::to_string(p.training_episodes) + " training episodes: " +
          std::to_string(p.success.successes) + "/" + std::to_string(p.success.episodes) +
          " = " + report_text::PercentWithInterval(p.success);
      svg.Line("<circle cx=\"" + Px(axes.X(p.training_episodes)) + "\" cy=\"" +
               Px(axes.Y(p.success.rate)) + "\" r=\"3.5\" fill=\"" + colour +
               "\" stroke=\"#fff\" stroke-width=\"1\"><title>" + name + ": " + EscapeXml(what) +
               "</title></circle>");
    }
  }
  svg.Line("</g>");
}

void DrawLegend(const std::vector<RunReport>& reports, const LearningCurveAxes& axes,
                SvgWriter& svg) {
  const double x = axes.left + axes.plot_width + 20;
  double y = axes.top + 6;
  svg.Line("<g id=\"legend\" font-family=\"sans-serif\" font-size=\"12\" fill=\"#333\">");
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const RunReport& r = reports[i];
    svg.Line("<line x1=\"" + Px(x) + "\" y1=\"" + Px(y) + "\" x2=\"" + Px(x + 24) + "\" y2=\"" +
             Px(y) + "\" stroke=\"" + Colour(i) + "\" stroke-width=\"2\"/>");
    svg.Line("<circle cx=\"" + Px(x + 12) + "\" cy=\"" + Px(y) + "\" r=\"3.5\" fill=\"" +
             Colour(i) + "\"/>");
    std::string label = EscapeXml(r.name);
    if (r.curve.empty()) label += " (not evaluated yet)";
    svg.Line("<text x=\"" + Px(x + 32) + "\" y=\"" + Px(y + 4) + "\">" + label + "</text>");
    y += 20;
  }
  // What the line styles mean.
  y += 8;
  svg.Line("<line x1=\"" + Px(x) + "\" y1=\"" + Px(y) + "\" x2=\"" + Px(x + 24) + "\" y2=\"" +
           Px(y) + "\" stroke=\"#666\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>");
  svg.Line("<text x=\"" + Px(x + 32) + "\" y=\"" + Px(y + 4) + "\">base policy</text>");
  y += 20;
  svg.Line("<rect x=\"" + Px(x) + "\" y=\"" + Px(y - 6) + "\" width=\"24\" height=\"12\" " +
           "fill=\"#666\" fill-opacity=\"0.15\"/>");
  svg.Line("<text x=\"" + Px(x + 32) + "\" y=\"" + Px(y + 4) + "\">95 % interval</text>");
  svg.Line("</g>");
}

}  // namespace

bool LearningCurvePlotOptions::IsValid(std::string* error) const {
  const double plot_width = width - margin_left - margin_right;
  const double plot_height = height - margin_top - margin_bottom;
  const bool finite = std::isfinite(width) && std::isfinite(height) &&
                      std::isfinite(margin_left) && std::isfinite(margin_right) &&
                      std::isfinite(margin_top) && std::isfinite(margin_bottom);
  const bool margins = margin_left >= 0 && margin_right >= 0 && margin_top >= 0 &&
                       margin_bottom >= 0;
  if (finite && margins && plot_width >= 10.0 && plot_height >= 10.0) return true;
  if (error) {
    *error = "learning-curve plot: the plotting area is " + Fixed(plot_width, 1) + " x " +
             Fixed(plot_height, 1) + " px (width " + Fixed(width, 1) + ", height " +
             Fixed(height, 1) + " minus non-negative margins); it must be at least 10 x 10";
  }
  return false;
}

double LearningCurveAxes::X(double training_episodes) const {
  return left + plot_width * (training_episodes / x_max);
}

double LearningCurveAxes::Y(double success) const {
  return top + plot_height * (1.0 - success);
}

LearningCurveAxes LearningCurveAxesFor(const std::vector<RunReport>& reports,
                                       const LearningCurvePlotOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument(error);
  double extent = 1.0;
  for (const RunReport& r : reports) {
    extent = std::max(extent, RunEnd(r));
    if (r.training_budget) extent = std::max(extent, double(*r.training_budget));
  }
  LearningCurveAxes axes;
  axes.x_step = TickStep(extent);
  axes.x_max = std::ceil(extent / axes.x_step) * axes.x_step;
  axes.left = options.margin_left;
  axes.top = options.margin_top;
  axes.plot_width = options.width - options.margin_left - options.margin_right;
  axes.plot_height = options.height - options.margin_top - options.margin_bottom;
  return axes;
}

std::string RenderLearningCurveSvg(const std::vector<RunReport>& reports,
                                   const LearningCurvePlotOptions& options) {
  const LearningCurveAxes axes = LearningCurveAxesFor(reports, options);
  const std::string title = options.title.empty()
                                ? "Deep-evaluated success vs. training episodes"
                                : options.title;
  SvgWriter svg;
  svg.Line("<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
  svg.Line("<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
           Px(options.width) + "\" height=\"" + Px(options.height) + "\" viewBox=\"0 0 " +
           Px(options.width) + " " + Px(options.height) + "\">");
  svg.Line("<title>" + EscapeXml(title) + "</title>");
  svg.Line("<rect x=\"0\" y=\"0\" width=\"" + Px(options.width) + "\" height=\"" +
           Px(options.height) + "\" fill=\"#fff\"/>");
  svg.Line("<text x=\"" + Px(options.width / 2) + "\" y=\"" + Px(options.margin_top / 2 + 6) +
           "\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"16\" "
           "font-weight=\"bold\" fill=\"#222\">" +
           EscapeXml(title) + "</text>");
  DrawAxes(axes, svg);
  for (std::size_t i = 0; i < reports.size(); ++i) DrawRun(reports[i], i, axes, svg);
  DrawLegend(reports, axes, svg);
  svg.Line("</svg>");
  return svg.str();
}

}  // namespace boptgmm

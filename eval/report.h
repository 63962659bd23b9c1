// `procamsim report DIR --out report.html`: one self-contained HTML file (no
// network, no script) from a run, regress --out, render or sweep directory:
// the paper-vs-procamsim rows of every reproduction scenario found, metric
// tables, plots as inline SVG (sweep trade-off curves, calibration error vs
// number of points, latency survival, click rate vs fingertip height, error vs
// distance) and sample frames (depth colourized, colour) as inline PNG.
#pragma once

#include <string>
#include <vector>

namespace procamsim {

// One published figure a shipped scenario reproduces (the README's
// paper-vs-procamsim table, the rows with a metric to show beside it).
struct PaperFigure {
  std::string scenario, claim, paper, metric, source;
};
const std::vector<PaperFigure>& PaperFigures();

// What the report found, for the CLI's summary line.
struct ReportSummary {
  int scenarios = 0, sweeps = 0, plots = 0, frames = 0, paper_rows = 0;
};

// Builds the report of `dir`; throws InputError if it holds nothing to report.
std::string BuildReport(const std::string& dir, ReportSummary* summary);

}  // namespace procamsim

// PNG plots through gnuplot (Debian gnuplot-nox, pngcairo terminal). The
// gnuplot script is kept beside the PNG so a user can restyle the figure.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace myodem {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  bool points = true;  // points + line; false: a plain line (references)
};

struct PlotSpecPng {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
};

// Writes <png stem>.gp and runs gnuplot on it. Throws Error if gnuplot is
// missing or fails (the data behind the plot is written by the caller first).
void write_png_plot(const std::filesystem::path& png, const PlotSpecPng& plot);

}  // namespace myodem

// gnuplot driver.
#include "plot.h"

#include <cstdlib>
#include <fstream>

#include "expression.h"
#include "myodem/error.h"

namespace myodem {

namespace fs = std::filesystem;

namespace {
std::string quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

void write_png_plot(const fs::path& png, const PlotSpecPng& plot) {
  fs::path script = png;
  script.replace_extension(".gp");
  {
    std::ofstream gp(script);
    gp << "# made by myodem; run `gnuplot " << script.filename().string() << "` to redraw\n";
    gp << "set terminal pngcairo size 1000,700 enhanced font 'Sans,12'\n";
    gp << "set output " << quote(png.filename().string()) << "\n";
    gp << "set title " << quote(plot.title) << " noenhanced\n";
    gp << "set xlabel " << quote(plot.x_label) << " noenhanced\n";
    gp << "set ylabel " << quote(plot.y_label) << " noenhanced\n";
    // the legend under the graph, in a bottom margin of its own (about two
    // entries a row), where it hides no point; a margin above and below the
    // data, so that no point sits on the frame
    std::size_t longest = 0;
    for (const auto& series : plot.series) longest = std::max(longest, series.label.size());
    const std::size_t rows = longest > 40 ? plot.series.size() : (plot.series.size() + 1) / 2;
    gp << "set key at screen 0.5, screen 0.015 center bottom horizontal box noenhanced width 1\n";
    gp << "set bmargin " << 4.5 + 1.25 * static_cast<double>(rows) << "\n";
    gp << "set grid\nset datafile missing 'nan'\n";
    gp << "set offsets graph 0, graph 0, graph 0.06, graph 0.06\n";
    gp << "set xzeroaxis lt -1 lw 1\n";
    for (std::size_t s = 0; s < plot.series.size(); ++s) {
      gp << "$series" << s << " << EOD\n";
      const auto& series = plot.series[s];
      for (std::size_t k = 0; k < series.x.size(); ++k)
        gp << format_number(series.x[k]) << ' ' << format_number(series.y[k]) << '\n';
      gp << "EOD\n";
    }
    gp << "plot ";
    for (std::size_t s = 0; s < plot.series.size(); ++s) {
      const auto& series = plot.series[s];
      gp << (s ? ", \\\n     " : "") << "$series" << s << " using 1:2 with "
         << (series.points ? "linespoints pt 7 ps 0.6 lw 1.5" : "lines dt 2 lw 2 lc rgb 'black'") << " title "
         << quote(series.label);
    }
    gp << "\n";
    if (!gp) throw Error(script.string() + ": cannot write");
  }
  const std::string command = "cd " + quote(script.parent_path().empty() ? "." : script.parent_path().string()) +
                              " && gnuplot " + quote(script.filename().string()) + " 2>&1";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    throw Error("gnuplot not found (Debian package gnuplot-nox): the table is written, " + png.string() +
                " is not; the script " + script.string() + " draws it");
  const int status = std::system(command.c_str());
  if (status != 0 || !fs::exists(png))
    throw Error("gnuplot failed on " + script.string() + " (exit status " + std::to_string(status) + ")");
}

}  // namespace myodem

// Internal (not installed): the report's plots, drawn by abical itself as
// inline SVG. No other program is run and nothing from an input is ever
// interpreted: every string that reaches the SVG (titles, axis titles,
// category and legend labels) goes through EscapeXml and renders literally
// ("x_p" stays "x_p"); every number written is finite (non-finite data are not
// drawn, ranges are clamped), so the output never says "nan" or "inf".
#ifndef ABICAL_UTIL_SVG_PLOT_H_
#define ABICAL_UTIL_SVG_PLOT_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace abical::svg {

// XML-escapes `s` for text content and (double- or single-quoted) attribute
// values: & < > " ' become entities; tab, LF and CR are kept; other control
// characters (C0, DEL, C1), U+FFFE/U+FFFF and bytes that are not valid UTF-8
// become U+FFFD. The result is valid UTF-8 holding only XML 1.0 characters.
// At most `max_chars` characters are kept ("…" marks a cut).
std::string EscapeXml(std::string_view s, size_t max_chars = std::string::npos);

// Tick positions at 1, 2 or 5 x 10^k covering [lo, hi] in about `target`
// intervals; [lo_axis, hi_axis] is the axis range (multiples of step).
// Non-finite or reversed input gives the ticks of [0, 1].
struct Ticks {
  double lo_axis = 0.0, hi_axis = 1.0, step = 0.2;
  std::vector<double> at;
};
Ticks NiceTicks(double lo, double hi, int target = 6);

// A tick label for `v` on an axis with tick spacing `step`: fixed notation
// ("0.25", "−3") for moderate magnitudes, else "1.5×10⁻⁵". Always finite text.
std::string TickLabel(double v, double step);

enum class Mark { kBar, kPoint };

struct Series {
  std::string name;   // legend text
  std::string color;  // "#rgb" or "#rrggbb"; anything else draws black
  Mark mark = Mark::kBar;
  std::vector<double> y;  // one value per category; a non-finite value is not drawn
  // Optional, points only: a vertical bar y +- err[k] at each point (a 1 sigma
  // band); empty for none, a non-finite or negative entry draws no bar.
  std::vector<double> err;
};

// A dashed horizontal reference line (e.g. an outlier threshold).
struct RefLine {
  double y = 0.0;
  std::string label;  // legend text
  std::string color = "#888888";
};

// Values per category (x = 1..n, one tick label each): bars from zero, grouped
// side by side per category, or points; legend outside on the right.
struct CategoryPlot {
  std::string title, x_title, y_title;
  std::vector<std::string> categories;
  std::vector<Series> series;
  std::vector<RefLine> lines;
  int width = 1000, height = 330;
};

// One self-contained <svg> element (no XML declaration, no script, no
// external reference). Empty data, or no finite value, draws the frame
// with "no data". Titles and labels longer than their room are cut ("…").
std::string RenderCategoryPlot(const CategoryPlot& plot);

// A log-log plot of x-y series (e.g. an Allan deviation against tau): points
// with optional bars [lo, hi] and/or a polyline through them. Decade ticks
// on both axes (labels 10^k); only positive finite values are drawn.
struct XySeries {
  std::string name;    // legend text
  std::string color;   // "#rgb" or "#rrggbb"
  bool points = true;  // dots at (x, y); false: a line through them
  std::vector<double> x, y;
  std::vector<double> lo, hi;  // optional bars from lo to hi (empty: none)
};
struct LogLogPlot {
  std::string title, x_title, y_title;
  std::vector<XySeries> series;
  int width = 1000, height = 420;
};
std::string RenderLogLogPlot(const LogLogPlot& plot);

}  // namespace abical::svg

#endif  // ABICAL_UTIL_SVG_PLOT_H_

#include "util/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace abical::svg {
namespace {

constexpr char32_t kReplacement = 0xFFFD;

// The next code point of `s` at `i` (advanced past it); a byte that does not
// start a valid, shortest-form UTF-8 sequence of a scalar value decodes to
// U+FFFD and advances by one.
char32_t NextCodePoint(std::string_view s, size_t* i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(*i);
  if (c < 0x80) {
    ++*i;
    return c;
  }
  int len = 0;
  char32_t cp = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    len = 2, cp = c & 0x1F;
  } else if (c >= 0xE0 && c <= 0xEF) {
    len = 3, cp = c & 0x0F;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4, cp = c & 0x07;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    ++*i;
    return kReplacement;
  }
  if (*i + len > s.size()) {
    ++*i;
    return kReplacement;
  }
  for (int k = 1; k < len; ++k) {
    const unsigned char b = byte(*i + k);
    if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) {
      ++*i;
      return kReplacement;
    }
    cp = (cp << 6) | (b & 0x3F);
  }
  *i += len;
  return cp;
}

void AppendUtf8(char32_t cp, std::string* o) {
  if (cp < 0x80) {
    *o += static_cast<char>(cp);
  } else if (cp < 0x800) {
    *o += static_cast<char>(0xC0 | (cp >> 6));
    *o += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    *o += static_cast<char>(0xE0 | (cp >> 12));
    *o += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    *o += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    *o += static_cast<char>(0xF0 | (cp >> 18));
    *o += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    *o += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    *o += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

bool Allowed(char32_t cp) {
  if (cp == '\t' || cp == '\n' || cp == '\r') return true;
  if (cp < 0x20 || (cp >= 0x7F && cp <= 0x9F)) return false;
  return cp != 0xFFFE && cp != 0xFFFF;
}

// A finite coordinate with two decimals (clamped far outside any drawing).
std::string C(double v) {
  if (!std::isfinite(v)) v = 0.0;
  v = std::max(-1e5, std::min(1e5, v));
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f", v);
  return b;
}

std::string Color(const std::string& c) {
  const bool hex =
      (c.size() == 4 || c.size() == 7) && c[0] == '#' &&
      std::all_of(c.begin() + 1, c.end(), [](char ch) {
        return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f') || (ch >= 'A' && ch <= 'F');
      });
  return hex ? c : "#000000";
}

// Values on the y axis: finite, within +-1e300 (so that spans stay finite),
// and anything below 1e-250 in magnitude is zero (so that steps stay normal).
double Tame(double v) {
  v = std::max(-1e300, std::min(1e300, v));
  return std::abs(v) < 1e-250 ? 0.0 : v;
}

std::string Superscript(int e) {
  static const char* const kDigits[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string s = e < 0 ? "⁻" : "";
  const std::string d = std::to_string(std::abs(e));
  for (char c : d) s += kDigits[c - '0'];
  return s;
}

std::string Minus(std::string s) {
  if (!s.empty() && s[0] == '-') s.replace(0, 1, "−");
  return s;
}

struct Text {
  double x, y;
  const char* anchor;  // start, middle, end
  const char* cls;
  std::string escaped;
  std::string extra;  // further attributes, generated here only
};

void Put(const Text& t, std::string* o) {
  *o += "<text x=\"" + C(t.x) + "\" y=\"" + C(t.y) + "\" text-anchor=\"" + t.anchor +
        "\" class=\"" + t.cls + "\"" + t.extra + ">" + t.escaped + "</text>\n";
}

}  // namespace

std::string EscapeXml(std::string_view s, size_t max_chars) {
  std::string o;
  o.reserve(s.size());
  size_t i = 0, n = 0;
  while (i < s.size()) {
    if (n == max_chars) {
      o += "…";
      break;
    }
    char32_t cp = NextCodePoint(s, &i);
    if (!Allowed(cp)) cp = kReplacement;
    ++n;
    switch (cp) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&#39;";
        break;
      default:
        AppendUtf8(cp, &o);
    }
  }
  return o;
}

Ticks NiceTicks(double lo, double hi, int target) {
  Ticks t;
  if (!std::isfinite(lo) || !std::isfinite(hi)) return t;
  if (lo > hi) std::swap(lo, hi);
  lo = Tame(lo);
  hi = Tame(hi);
  target = std::max(2, std::min(20, target));
  const double mag_max = std::max(std::abs(lo), std::abs(hi));
  if (hi - lo <= 1e-9 * mag_max || hi - lo < 1e-250) {  // all equal, to a few ulps
    const double c = 0.5 * (lo + hi);
    const double half = std::abs(c) > 1e-250 ? 0.1 * std::abs(c) : 1.0;
    lo = c - half;
    hi = c + half;
  }
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
  const double lo_axis = std::floor(lo / step) * step, hi_axis = std::ceil(hi / step) * step;
  const double count = std::round((hi_axis - lo_axis) / step);
  if (!std::isfinite(step) || step <= 0 || !std::isfinite(lo_axis) || !std::isfinite(hi_axis) ||
      !(hi_axis > lo_axis) || !(count >= 1 && count <= 100)) {
    t.lo_axis = lo;
    t.hi_axis = hi;
    t.step = hi - lo;
    t.at = {lo, hi};
    return t;
  }
  t.lo_axis = lo_axis;
  t.hi_axis = hi_axis;
  t.step = step;
  for (int i = 0; i <= static_cast<int>(count); ++i) {
    double v = lo_axis + i * step;
    if (std::abs(v) < 1e-9 * step) v = 0.0;
    t.at.push_back(v);
  }
  return t;
}

std::string TickLabel(double v, double step) {
  if (!std::isfinite(v) || !std::isfinite(step) || step <= 0) return "";
  if (std::abs(v) < 1e-6 * step) return "0";
  const int step_exp = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  char b[64];
  if (step >= 1e-3 && step < 1e5) {
    const int decimals = std::max(0, std::min(10, -step_exp));
    std::snprintf(b, sizeof(b), "%.*f", decimals, v);
    return Minus(b);
  }
  int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  for (int attempt = 0; attempt < 2; ++attempt) {
    const int digits = std::max(0, std::min(6, e - step_exp));
    std::snprintf(b, sizeof(b), "%.*f", digits, v / std::pow(10.0, e));
    const std::string m = b;
    if (m.find("10") == (m[0] == '-' ? 1u : 0u) && attempt == 0) {  // 9.99 rounded to 10.0
      ++e;
      continue;
    }
    break;
  }
  return Minus(b) + "×10" + Superscript(e);
}

namespace {

// The plot's geometry: the drawing area [x0, x1] x [y0, y1] and, once the y
// range is known, the axis range [ylo, yhi].
struct Frame {
  int W = 0, H = 0;
  size_t n = 0;  // categories
  bool rotated = false;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, pw = 0, ph = 0, slot = 0;
  double ylo = 0, yhi = 1;
  double py(double v) const {
    const double f = (Tame(v) - ylo) / (yhi - ylo);
    return y1 - std::max(-0.01, std::min(1.01, std::isfinite(f) ? f : 0.0)) * ph;
  }
  double px(double x) const { return x0 + (x - 0.5) * slot; }  // x = 1..n
};

Frame MakeFrame(const CategoryPlot& p) {
  Frame f;
  f.W = std::max(300, std::min(4000, p.width));
  f.H = std::max(200, std::min(4000, p.height));
  f.n = p.categories.size();
  for (const auto& s : p.series) f.n = std::max(f.n, s.y.size());
  f.rotated = f.n > 24;
  f.x0 = 80;
  f.x1 = f.W - 180;
  f.y0 = 34;
  f.y1 = f.H - (f.rotated ? 95 : 48);
  f.pw = f.x1 - f.x0;
  f.ph = f.y1 - f.y0;
  return f;
}

// The <svg> element's opening, the background and the three titles.
void OpenSvg(const CategoryPlot& p, const Frame& f, std::string* o) {
  const std::string w = std::to_string(f.W), h = std::to_string(f.H);
  *o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + w + "\" height=\"" + h +
        "\" viewBox=\"0 0 " + w + " " + h +
        "\" font-family=\"sans-serif\" font-size=\"11\" fill=\"#222222\" role=\"img\">\n";
  *o += "<rect x=\"0\" y=\"0\" width=\"" + w + "\" height=\"" + h + "\" fill=\"#ffffff\"/>\n";
  Put({f.W / 2.0, 20, "middle", "title", EscapeXml(p.title, static_cast<size_t>(f.W / 8.0)),
       " font-size=\"13\""},
      o);
  // Titles cut to what fits (about 6.5 px a character at 11 px).
  Put({(f.x0 + f.x1) / 2, f.H - 10.0, "middle", "axis-title",
       EscapeXml(p.x_title, static_cast<size_t>(f.pw / 6.5)), ""},
      o);
  Put({0, 0, "middle", "axis-title", EscapeXml(p.y_title, static_cast<size_t>(f.ph / 6.5)),
       " transform=\"translate(" + C(18) + " " + C((f.y0 + f.y1) / 2) + ") rotate(-90)\""},
      o);
}

// The y range: every finite value, zero under bars, the reference lines.
// False when no series has a finite value.
bool YRange(const CategoryPlot& p, size_t n, double* lo, double* hi) {
  bool any = false;
  auto take = [&](double v) {
    if (!std::isfinite(v)) return;
    v = Tame(v);
    *lo = any ? std::min(*lo, v) : v;
    *hi = any ? std::max(*hi, v) : v;
    any = true;
  };
  bool any_data = false;
  for (const auto& s : p.series) {
    for (size_t k = 0; k < s.y.size() && k < n; ++k) {
      if (std::isfinite(s.y[k])) any_data = true;
      take(s.y[k]);
      if (k < s.err.size() && std::isfinite(s.err[k]) && s.err[k] >= 0.0) {
        take(s.y[k] - s.err[k]);
        take(s.y[k] + s.err[k]);
      }
    }
  }
  if (!any_data) return false;
  for (const auto& s : p.series)
    if (s.mark == Mark::kBar) take(0.0);
  for (const auto& l : p.lines) take(l.y);
  return true;
}

// Grid, zero line, y ticks, and the category ticks and labels (every k-th
// when they would not fit).
void AxesSvg(const CategoryPlot& p, const Frame& f, const Ticks& ticks, std::string* o) {
  std::string grid, tickmarks;
  for (double t : ticks.at) {
    const double y = f.py(t);
    grid += "M" + C(f.x0) + "," + C(y) + "H" + C(f.x1);
    tickmarks += "M" + C(f.x0 - 5) + "," + C(y) + "H" + C(f.x0);
    Put({f.x0 - 8, y + 4, "end", "tick", TickLabel(t, ticks.step), ""}, o);
  }
  *o +=
      "<path d=\"" + grid + "\" stroke=\"#dddddd\" stroke-width=\"1\" stroke-dasharray=\"2,3\"/>\n";
  if (f.ylo < 0 && f.yhi > 0) {
    *o += "<path d=\"M" + C(f.x0) + "," + C(f.py(0)) + "H" + C(f.x1) +
          "\" stroke=\"#000000\" stroke-width=\"1\"/>\n";
  }
  const size_t max_labels = static_cast<size_t>(std::max(1.0, f.rotated ? f.pw / 13 : f.pw / 24));
  const size_t every = (f.n + max_labels - 1) / max_labels;
  const size_t label_chars = f.rotated ? 14 : static_cast<size_t>(std::max(2.0, f.slot / 6.5));
  for (size_t k = 0; k < f.n; ++k) {
    const double x = f.px(static_cast<double>(k + 1));
    tickmarks += "M" + C(x) + "," + C(f.y1) + "V" + C(f.y1 + 4);
    if (k % every != 0) continue;
    const std::string label =
        k < p.categories.size() ? EscapeXml(p.categories[k], label_chars) : std::to_string(k + 1);
    if (f.rotated) {
      Put({0, 0, "end", "cat", label,
           " transform=\"translate(" + C(x + 3) + " " + C(f.y1 + 10) + ") rotate(-50)\""},
          o);
    } else {
      Put({x, f.y1 + 16, "middle", "cat", label, ""}, o);
    }
  }
  *o += "<path d=\"" + tickmarks + "\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
}

// The +-err bars of a point series, with caps as wide as the dot.
void ErrorBarsSvg(const Series& s, const Frame& f, double dot_r, std::string* o) {
  std::string d;
  for (size_t k = 0; k < s.y.size() && k < s.err.size() && k < f.n; ++k) {
    if (!std::isfinite(s.y[k]) || !std::isfinite(s.err[k]) || s.err[k] < 0.0) continue;
    const double x = f.px(static_cast<double>(k + 1));
    const double lo = f.py(s.y[k] - s.err[k]), hi = f.py(s.y[k] + s.err[k]);
    d += "M" + C(x) + "," + C(lo) + "V" + C(hi) + "M" + C(x - dot_r) + "," + C(lo) + "H" +
         C(x + dot_r) + "M" + C(x - dot_r) + "," + C(hi) + "H" + C(x + dot_r);
  }
  if (!d.empty())
    *o += "<path d=\"" + d + "\" stroke=\"" + Color(s.color) +
          "\" stroke-width=\"1\" fill=\"none\"/>\n";
}

// Bars side by side (x - 0.2, x, x + 0.2 for three), then points on top, then
// the reference lines.
void MarksSvg(const CategoryPlot& p, const Frame& f, std::string* o) {
  int bar_series = 0;
  for (const auto& s : p.series) bar_series += s.mark == Mark::kBar;
  const double spacing = bar_series > 0 ? std::min(0.2, 0.8 / bar_series) : 0.0;
  const double bar_w = std::max(1.0, std::min(6.0, f.slot * spacing * 0.7));
  const double dot_r = std::max(1.5, std::min(3.5, f.slot * 0.15));
  int bar_index = 0;
  for (const auto& s : p.series) {
    std::string d;
    const double offset =
        s.mark == Mark::kBar ? (bar_index++ - 0.5 * (bar_series - 1)) * spacing : 0.0;
    for (size_t k = 0; k < s.y.size() && k < f.n; ++k) {
      if (!std::isfinite(s.y[k])) continue;
      const double x = f.px(static_cast<double>(k + 1) + offset), y = f.py(s.y[k]);
      if (s.mark == Mark::kBar) {
        const double base = f.py(0.0);
        d += "M" + C(x - bar_w / 2) + "," + C(std::min(y, base)) + "H" + C(x + bar_w / 2) + "V" +
             C(std::max(y, base)) + "H" + C(x - bar_w / 2) + "Z";
      } else {
        d += "M" + C(x - dot_r) + "," + C(y) + "a" + C(dot_r) + "," + C(dot_r) + " 0 1,0 " +
             C(2 * dot_r) + ",0a" + C(dot_r) + "," + C(dot_r) + " 0 1,0 " + C(-2 * dot_r) + ",0Z";
      }
    }
    if (!d.empty())
      *o += "<path d=\"" + d + "\" fill=\"" + Color(s.color) + "\" stroke=\"none\"/>\n";
    if (s.mark == Mark::kPoint) ErrorBarsSvg(s, f, dot_r, o);
  }
  for (const auto& l : p.lines) {
    if (!std::isfinite(l.y)) continue;
    *o += "<path d=\"M" + C(f.x0) + "," + C(f.py(l.y)) + "H" + C(f.x1) + "\" stroke=\"" +
          Color(l.color) + "\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\" fill=\"none\"/>\n";
  }
}

// Legend, outside on the right, as many entries as fit.
void LegendSvg(const CategoryPlot& p, const Frame& f, std::string* o) {
  const double x1 = f.x1;
  double ly = f.y0 + 10;
  auto room = [&]() { return ly <= f.y1; };
  for (const auto& s : p.series) {
    if (!room()) break;
    const std::string c = Color(s.color);
    if (s.mark == Mark::kBar) {
      *o += "<path d=\"M" + C(x1 + 14) + "," + C(ly - 4) + "H" + C(x1 + 32) + "V" + C(ly + 2) +
            "H" + C(x1 + 14) + "Z\" fill=\"" + c + "\"/>\n";
    } else {
      *o += "<path d=\"M" + C(x1 + 19.5) + "," + C(ly - 1) +
            "a3,3 0 1,0 6,0a3,3 0 1,0 -6,0Z\" fill=\"" + c + "\"/>\n";
    }
    Put({x1 + 38, ly + 3, "start", "legend", EscapeXml(s.name, 22), ""}, o);
    ly += 18;
  }
  for (const auto& l : p.lines) {
    if (!room()) break;
    *o += "<path d=\"M" + C(x1 + 14) + "," + C(ly - 1) + "H" + C(x1 + 32) + "\" stroke=\"" +
          Color(l.color) + "\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\"/>\n";
    Put({x1 + 38, ly + 3, "start", "legend", EscapeXml(l.label, 22), ""}, o);
    ly += 18;
  }
}

}  // namespace

std::string RenderCategoryPlot(const CategoryPlot& p) {
  Frame f = MakeFrame(p);
  std::string o;
  OpenSvg(p, f, &o);
  const std::string frame = "<path d=\"M" + C(f.x0) + "," + C(f.y0) + "H" + C(f.x1) + "V" +
                            C(f.y1) + "H" + C(f.x0) +
                            "Z\" fill=\"none\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
  double lo = 0, hi = 0;
  if (!YRange(p, f.n, &lo, &hi)) {
    o += frame;
    Put({(f.x0 + f.x1) / 2, (f.y0 + f.y1) / 2, "middle", "nodata", "no data",
         " font-size=\"14\" fill=\"#888888\""},
        &o);
    return o + "</svg>";
  }
  const double pad = 0.05 * (hi - lo);
  const Ticks ticks = NiceTicks(lo - pad, hi + pad, static_cast<int>(f.ph / 40));
  f.ylo = ticks.lo_axis;
  f.yhi = ticks.hi_axis;
  f.slot = f.pw / static_cast<double>(f.n);
  AxesSvg(p, f, ticks, &o);
  MarksSvg(p, f, &o);
  o += frame;
  LegendSvg(p, f, &o);
  return o + "</svg>";
}

}  // namespace abical::svg

namespace abical::svg {
namespace {

struct LogFrame {
  double x0 = 80, x1 = 820, y0 = 34, y1 = 372;
  double lx0 = 0, lx1 = 1, ly0 = 0, ly1 = 1;  // decades shown
  double px(double v) const {
    const double f = (std::log10(v) - lx0) / (lx1 - lx0);
    return x0 + std::max(-0.01, std::min(1.01, std::isfinite(f) ? f : 0.0)) * (x1 - x0);
  }
  double py(double v) const {
    const double f = (std::log10(v) - ly0) / (ly1 - ly0);
    return y1 - std::max(-0.01, std::min(1.01, std::isfinite(f) ? f : 0.0)) * (y1 - y0);
  }
};

bool Drawable(double v) { return std::isfinite(v) && v > 1e-300 && v < 1e300; }

// The decades covering every drawable value (x and y separately).
bool LogRange(const LogLogPlot& p, LogFrame* f) {
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  bool any = false;
  for (const auto& s : p.series) {
    for (size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
      if (!Drawable(s.x[k]) || !Drawable(s.y[k])) continue;
      double lo = s.y[k], hi = s.y[k];
      if (k < s.lo.size() && Drawable(s.lo[k])) lo = std::min(lo, s.lo[k]);
      if (k < s.hi.size() && Drawable(s.hi[k])) hi = std::max(hi, s.hi[k]);
      xlo = any ? std::min(xlo, s.x[k]) : s.x[k];
      xhi = any ? std::max(xhi, s.x[k]) : s.x[k];
      ylo = any ? std::min(ylo, lo) : lo;
      yhi = any ? std::max(yhi, hi) : hi;
      any = true;
    }
  }
  if (!any) return false;
  f->lx0 = std::floor(std::log10(xlo));
  f->lx1 = std::max(f->lx0 + 1, std::ceil(std::log10(xhi)));
  f->ly0 = std::floor(std::log10(ylo));
  f->ly1 = std::max(f->ly0 + 1, std::ceil(std::log10(yhi)));
  return true;
}

std::string DecadeLabel(int e) { return "10" + Superscript(e); }

void LogAxesSvg(const LogFrame& f, std::string* o) {
  std::string grid, ticks;
  for (int e = static_cast<int>(f.lx0); e <= static_cast<int>(f.lx1); ++e) {
    const double x = f.px(std::pow(10.0, e));
    grid += "M" + C(x) + "," + C(f.y0) + "V" + C(f.y1);
    ticks += "M" + C(x) + "," + C(f.y1) + "V" + C(f.y1 + 5);
    Put({x, f.y1 + 18, "middle", "tick", DecadeLabel(e), ""}, o);
  }
  for (int e = static_cast<int>(f.ly0); e <= static_cast<int>(f.ly1); ++e) {
    const double y = f.py(std::pow(10.0, e));
    grid += "M" + C(f.x0) + "," + C(y) + "H" + C(f.x1);
    ticks += "M" + C(f.x0 - 5) + "," + C(y) + "H" + C(f.x0);
    Put({f.x0 - 8, y + 4, "end", "tick", DecadeLabel(e), ""}, o);
  }
  *o +=
      "<path d=\"" + grid + "\" stroke=\"#dddddd\" stroke-width=\"1\" stroke-dasharray=\"2,3\"/>\n";
  *o += "<path d=\"" + ticks + "\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
}

void LogSeriesSvg(const XySeries& s, const LogFrame& f, std::string* o) {
  std::string d, bars;
  bool pen = false;
  for (size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
    if (!Drawable(s.x[k]) || !Drawable(s.y[k])) {
      pen = false;
      continue;
    }
    const double x = f.px(s.x[k]), y = f.py(s.y[k]);
    if (s.points) {
      d += "M" + C(x - 3) + "," + C(y) + "a3,3 0 1,0 6,0a3,3 0 1,0 -6,0Z";
      if (k < s.lo.size() && k < s.hi.size() && Drawable(s.lo[k]) && Drawable(s.hi[k]))
        bars += "M" + C(x) + "," + C(f.py(s.lo[k])) + "V" + C(f.py(s.hi[k])) + "M" + C(x - 3) +
                "," + C(f.py(s.lo[k])) + "H" + C(x + 3) + "M" + C(x - 3) + "," + C(f.py(s.hi[k])) +
                "H" + C(x + 3);
    } else {
      d += (pen ? "L" : "M") + C(x) + "," + C(y);
      pen = true;
    }
  }
  const std::string c = Color(s.color);
  if (!d.empty()) {
    *o += s.points ? "<path d=\"" + d + "\" fill=\"" + c + "\" stroke=\"none\"/>\n"
                   : "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + c +
                         "\" stroke-width=\"1.5\" stroke-dasharray=\"6,3\"/>\n";
  }
  if (!bars.empty())
    *o += "<path d=\"" + bars + "\" stroke=\"" + c + "\" stroke-width=\"1\" fill=\"none\"/>\n";
}

}  // namespace

std::string RenderLogLogPlot(const LogLogPlot& p) {
  CategoryPlot shell;  // the same opening and titles as the category plots
  shell.title = p.title;
  shell.x_title = p.x_title;
  shell.y_title = p.y_title;
  shell.width = p.width;
  shell.height = p.height;
  const Frame cf = MakeFrame(shell);
  LogFrame f;
  f.x0 = cf.x0, f.x1 = cf.x1, f.y0 = cf.y0, f.y1 = cf.y1;
  std::string o;
  OpenSvg(shell, cf, &o);
  const std::string frame = "<path d=\"M" + C(f.x0) + "," + C(f.y0) + "H" + C(f.x1) + "V" +
                            C(f.y1) + "H" + C(f.x0) +
                            "Z\" fill=\"none\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
  if (!LogRange(p, &f)) {
    o += frame;
    Put({(f.x0 + f.x1) / 2, (f.y0 + f.y1) / 2, "middle", "nodata", "no data",
         " font-size=\"14\" fill=\"#888888\""},
        &o);
    return o + "</svg>";
  }
  LogAxesSvg(f, &o);
  for (const auto& s : p.series) LogSeriesSvg(s, f, &o);
  o += frame;
  double ly = f.y0 + 10;
  for (const auto& s : p.series) {
    if (ly > f.y1) break;
    const std::string c = Color(s.color);
    if (s.points) {
      o += "<path d=\"M" + C(f.x1 + 19.5) + "," + C(ly - 1) +
           "a3,3 0 1,0 6,0a3,3 0 1,0 -6,0Z\" fill=\"" + c + "\"/>\n";
    } else {
      o += "<path d=\"M" + C(f.x1 + 14) + "," + C(ly - 1) + "H" + C(f.x1 + 32) + "\" stroke=\"" +
           c + "\" stroke-width=\"1.5\" stroke-dasharray=\"6,3\"/>\n";
    }
    Put({f.x1 + 38, ly + 3, "start", "legend", EscapeXml(s.name, 22), ""}, &o);
    ly += 18;
  }
  return o + "</svg>";
}

}  // namespace abical::svg

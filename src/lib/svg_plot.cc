#include "svg_plot.h"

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
  const bool hex = (c.size() == 4 || c.size() == 7) && c[0] == '#' &&
                   std::all_of(c.begin() + 1, c.end(), [](char ch) {
                     return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f') ||
                            (ch >= 'A' && ch <= 'F');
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
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: AppendUtf8(cp, &o);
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

std::string RenderCategoryPlot(const CategoryPlot& p) {
  const int W = std::max(300, std::min(4000, p.width));
  const int H = std::max(200, std::min(4000, p.height));
  size_t n = p.categories.size();
  for (const auto& s : p.series) n = std::max(n, s.y.size());
  const bool rotated = n > 24;
  const double x0 = 80, x1 = W - 180, y0 = 34, y1 = H - (rotated ? 95 : 48);
  const double pw = x1 - x0, ph = y1 - y0;

  std::string o;
  o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(W) + "\" height=\"" +
       std::to_string(H) + "\" viewBox=\"0 0 " + std::to_string(W) + " " + std::to_string(H) +
       "\" font-family=\"sans-serif\" font-size=\"11\" fill=\"#222222\" role=\"img\">\n";
  o += "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(W) + "\" height=\"" + std::to_string(H) +
       "\" fill=\"#ffffff\"/>\n";
  Put({W / 2.0, 20, "middle", "title", EscapeXml(p.title, static_cast<size_t>(W / 8.0)),
       " font-size=\"13\""},
      &o);
  // Titles cut to what fits (about 6.5 px a character at 11 px).
  Put({(x0 + x1) / 2, H - 10.0, "middle", "axis-title",
       EscapeXml(p.x_title, static_cast<size_t>(pw / 6.5)), ""},
      &o);
  Put({0, 0, "middle", "axis-title", EscapeXml(p.y_title, static_cast<size_t>(ph / 6.5)),
       " transform=\"translate(" + C(18) + " " + C((y0 + y1) / 2) + ") rotate(-90)\""},
      &o);

  // The y range: every finite value, zero under bars, the reference lines.
  bool any = false;
  double lo = 0, hi = 0;
  auto take = [&](double v) {
    if (!std::isfinite(v)) return;
    v = Tame(v);
    lo = any ? std::min(lo, v) : v;
    hi = any ? std::max(hi, v) : v;
    any = true;
  };
  bool any_data = false;
  for (const auto& s : p.series) {
    for (size_t k = 0; k < s.y.size() && k < n; ++k) {
      if (std::isfinite(s.y[k])) any_data = true;
      take(s.y[k]);
    }
  }
  const std::string frame = "<path d=\"M" + C(x0) + "," + C(y0) + "H" + C(x1) + "V" + C(y1) + "H" +
                            C(x0) + "Z\" fill=\"none\" stroke=\"#444444\" stroke-width=\"1\"/>\n";
  if (!any_data) {
    o += frame;
    Put({(x0 + x1) / 2, (y0 + y1) / 2, "middle", "nodata", "no data", " font-size=\"14\" fill=\"#888888\""}, &o);
    o += "</svg>";
    return o;
  }
  for (const auto& s : p.series)
    if (s.mark == Mark::kBar) take(0.0);
  for (const auto& l : p.lines) take(l.y);
  const double pad = 0.05 * (hi - lo);
  const Ticks ticks = NiceTicks(lo - pad, hi + pad, static_cast<int>(ph / 40));
  const double ylo = ticks.lo_axis, yhi = ticks.hi_axis;
  auto py = [&](double v) {
    const double f = (Tame(v) - ylo) / (yhi - ylo);
    return y1 - std::max(-0.01, std::min(1.01, std::isfinite(f) ? f : 0.0)) * ph;
  };
  const double slot = pw / static_cast<double>(n);
  auto px = [&](double x) { return x0 + (x - 0.5) * slot; };  // x = 1..n

  // Grid, zero line and y ticks.
  std::string grid, tickmarks;
  for (double t : ticks.at) {
    const double y = py(t);
    grid += "M" + C(x0) + "," + C(y) + "H" + C(x1);
    tickmarks += "M" + C(x0 - 5) + "," + C(y) + "H" + C(x0);
    Put({x0 - 8, y + 4, "end", "tick", TickLabel(t, ticks.step), ""}, &o);
  }
  o += "<path d=\"" + grid + "\" stroke=\"#dddddd\" stroke-width=\"1\" stroke-dasharray=\"2,3\"/>\n";
  if (ylo < 0 && yhi > 0) {
    o += "<path d=\"M" + C(x0) + "," + C(py(0)) + "H" + C(x1) +
         "\" stroke=\"#000000\" stroke-width=\"1\"/>\n";
  }

  // Category ticks and labels (every k-th when they would not fit).
  const size_t max_labels =
      static_cast<size_t>(std::max(1.0, rotated ? pw / 13 : pw / 24));
  const size_t every = (n + max_labels - 1) / max_labels;
  const size_t label_chars = rotated ? 14 : static_cast<size_t>(std::max(2.0, slot / 6.5));
  for (size_t k = 0; k < n; ++k) {
    const double x = px(static_cast<double>(k + 1));
    tickmarks += "M" + C(x) + "," + C(y1) + "V" + C(y1 + 4);
    if (k % every != 0) continue;
    const std::string label = k < p.categories.size() ? EscapeXml(p.categories[k], label_chars)
                                                      : std::to_string(k + 1);
    if (rotated) {
      Put({0, 0, "end", "cat", label,
           " transform=\"translate(" + C(x + 3) + " " + C(y1 + 10) + ") rotate(-50)\""},
          &o);
    } else {
      Put({x, y1 + 16, "middle", "cat", label, ""}, &o);
    }
  }
  o += "<path d=\"" + tickmarks + "\" stroke=\"#444444\" stroke-width=\"1\"/>\n";

  // Bars side by side (x - 0.2, x, x + 0.2 for three), then points on top.
  int bar_series = 0;
  for (const auto& s : p.series) bar_series += s.mark == Mark::kBar;
  const double spacing = bar_series > 0 ? std::min(0.2, 0.8 / bar_series) : 0.0;
  const double bar_w = std::max(1.0, std::min(6.0, slot * spacing * 0.7));
  const double dot_r = std::max(1.5, std::min(3.5, slot * 0.15));
  int bar_index = 0;
  for (const auto& s : p.series) {
    std::string d;
    const double offset =
        s.mark == Mark::kBar ? (bar_index++ - 0.5 * (bar_series - 1)) * spacing : 0.0;
    for (size_t k = 0; k < s.y.size() && k < n; ++k) {
      if (!std::isfinite(s.y[k])) continue;
      const double x = px(static_cast<double>(k + 1) + offset), y = py(s.y[k]);
      if (s.mark == Mark::kBar) {
        const double base = py(0.0);
        d += "M" + C(x - bar_w / 2) + "," + C(std::min(y, base)) + "H" + C(x + bar_w / 2) + "V" +
             C(std::max(y, base)) + "H" + C(x - bar_w / 2) + "Z";
      } else {
        d += "M" + C(x - dot_r) + "," + C(y) + "a" + C(dot_r) + "," + C(dot_r) + " 0 1,0 " +
             C(2 * dot_r) + ",0a" + C(dot_r) + "," + C(dot_r) + " 0 1,0 " + C(-2 * dot_r) + ",0Z";
      }
    }
    if (!d.empty()) o += "<path d=\"" + d + "\" fill=\"" + Color(s.color) + "\" stroke=\"none\"/>\n";
  }
  for (const auto& l : p.lines) {
    if (!std::isfinite(l.y)) continue;
    o += "<path d=\"M" + C(x0) + "," + C(py(l.y)) + "H" + C(x1) + "\" stroke=\"" + Color(l.color) +
         "\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\" fill=\"none\"/>\n";
  }
  o += frame;

  // Legend, outside on the right, as many entries as fit.
  double ly = y0 + 10;
  auto room = [&]() { return ly <= y1; };
  for (const auto& s : p.series) {
    if (!room()) break;
    const std::string c = Color(s.color);
    if (s.mark == Mark::kBar) {
      o += "<path d=\"M" + C(x1 + 14) + "," + C(ly - 4) + "H" + C(x1 + 32) + "V" + C(ly + 2) + "H" +
           C(x1 + 14) + "Z\" fill=\"" + c + "\"/>\n";
    } else {
      o += "<path d=\"M" + C(x1 + 19.5) + "," + C(ly - 1) + "a3,3 0 1,0 6,0a3,3 0 1,0 -6,0Z\" fill=\"" +
           c + "\"/>\n";
    }
    Put({x1 + 38, ly + 3, "start", "legend", EscapeXml(s.name, 22), ""}, &o);
    ly += 18;
  }
  for (const auto& l : p.lines) {
    if (!room()) break;
    o += "<path d=\"M" + C(x1 + 14) + "," + C(ly - 1) + "H" + C(x1 + 32) + "\" stroke=\"" +
         Color(l.color) + "\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\"/>\n";
    Put({x1 + 38, ly + 3, "start", "legend", EscapeXml(l.label, 22), ""}, &o);
    ly += 18;
  }
  o += "</svg>";
  return o;
}

}  // namespace abical::svg

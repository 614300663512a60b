// Printing an HTML page to a PDF with headless Chromium (report --pdf), in a
// private folder: the page is copied there under a fixed name with a
// Content-Security-Policy that forbids script and every load, Chromium runs
// with its own profile (script off) there and prints into it, abical moves the
// finished PDF into place with the rules of every output (io_util.h), and the
// folder is removed on every path: success, failure, timeout or a signal.
#ifndef ABICAL_PDF_PRINT_H_
#define ABICAL_PDF_PRINT_H_

#include <string>
#include <vector>

#include "abical/status.h"

namespace abical {

struct PdfPrintOptions {
  // Chromium (or a program that takes its flags); empty: FindChromium().
  std::string chromium;
  // Chromium is killed (with every process it started) after this long.
  double timeout_s = 120.0;
};

// The first of chromium, chromium-browser, google-chrome on PATH, or "".
std::string FindChromium();

// "file://" + the absolute `path`, every byte other than A-Z a-z 0-9 - . _ ~ /
// percent-encoded (so '#', '?' or '%' in a name stay part of the path).
std::string FileUrl(const std::string& path);

// The page as printed: `html` with a Content-Security-Policy meta element
// (no script, no frames, no loads but data: images and inline styles) first
// in its head.
std::string LockedDownHtml(const std::string& html);

// Prints `html` to `pdf_path`: refuses an output over any of `inputs` or one
// that is not a regular file (a link, a FIFO), like every other output. The
// notes say how Chromium ran (without its sandbox as root, or where the
// kernel does not allow one).
Status PrintHtmlToPdf(const std::string& html, const std::string& pdf_path,
                      const std::vector<std::string>& inputs, const PdfPrintOptions& options,
                      std::vector<std::string>* notes);

}  // namespace abical

#endif  // ABICAL_PDF_PRINT_H_

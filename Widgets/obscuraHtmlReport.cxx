// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraHtmlReport.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <fstream>
#include <iomanip>
#include <sstream>

namespace obscura
{
std::string
HtmlEscape(const std::string & s)
{
  std::string out;
  for (char c : s)
    switch (c)
    {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  return out;
}

std::string
PathRelativeTo(const std::string & reportPath, const std::string & file)
{
  const std::size_t slash = reportPath.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : reportPath.substr(0, slash + 1);
  return !dir.empty() && file.rfind(dir, 0) == 0 ? file.substr(dir.size()) : file;
}

void
WriteRunTables(std::ostream & h, const SceneReport & report, const std::string & path)
{
  h << "<h2>What was "
       "computed</h2>\n<table><tr><th>stage</th><th>computed</th><th>why</th><th>device</th><th>seconds</th></tr>\n";
  double total = 0.0;
  for (const auto & st : report.stages)
  {
    total += st.seconds;
    h << "<tr" << (st.run ? "" : " class=\"skip\"") << "><td>" << HtmlEscape(st.name) << "</td><td>"
      << (st.run ? "yes" : "no") << "</td><td>" << HtmlEscape(st.reason) << "</td><td>"
      << HtmlEscape(st.run ? st.device : "") << "</td><td>" << std::fixed << std::setprecision(3) << st.seconds
      << "</td></tr>\n";
  }
  h << "<tr><th colspan=\"4\">total</th><th>" << std::fixed << std::setprecision(3) << total << "</th></tr></table>\n";
  h.unsetf(std::ios::floatfield);
  h << "<h2>Results</h2>\n<table>\n";
  for (const auto & [k, v] : report.results)
    h << "<tr><td>" << HtmlEscape(k) << "</td><td>" << HtmlEscape(v) << "</td></tr>\n";
  h << "</table>\n<h2>Files</h2>\n<ul>\n";
  for (const std::string & f : report.writtenFiles)
    h << "<li><a href=\"" << HtmlEscape(PathRelativeTo(path, f)) << "\">" << HtmlEscape(PathRelativeTo(path, f))
      << "</a></li>\n";
  h << "</ul>\n";
}

void
WriteHtmlFile(const std::string & path, const std::string & html)
{
  WriteFileAtomically(path, [&](const std::string & tmp) {
    std::ofstream out(tmp);
    out << html;
    return bool(out.flush());
  });
}

void
WriteHtmlReport(const Scene & scene, const SceneReport & report, const std::string & path)
{
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Obscura: " << HtmlEscape(scene.name)
    << "</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left}.skip{color:#888}img{max-width:100%}</style>"
       "</head><body>\n";
  h << "<h1>Obscura scene: " << HtmlEscape(scene.name) << "</h1>\n<p>Volume: <code>" << HtmlEscape(scene.volume)
    << "</code>";
  if (!scene.mask.empty())
    h << "; mask <code>" << HtmlEscape(scene.mask) << "</code> ("
      << HtmlEscape(scene.segments.empty() ? "all" : scene.segments) << ")";
  h << "; transfer function <code>" << HtmlEscape(scene.transferFunction) << "</code></p>\n";
  if (!scene.outputs.image.empty())
    h << "<h2>Render</h2>\n<img src=\"" << HtmlEscape(PathRelativeTo(path, scene.outputs.image))
      << "\" alt=\"render\">\n";
  WriteRunTables(h, report, path);
  h << "</body></html>\n";
  WriteHtmlFile(path, h.str());
}
} // namespace obscura

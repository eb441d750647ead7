// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSessionReport.h"
#include "obscuraHtmlReport.h"
#include "obscuraInputs.h"
#include "obscuraPlot.h"
#include "obscuraSliceImage.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace obscura
{
namespace
{
std::string
Rgb(const glm::dvec3 & c)
{
  std::ostringstream s;
  s << "rgb(" << int(std::lround(255 * c.r)) << "," << int(std::lround(255 * c.g)) << "," << int(std::lround(255 * c.b))
    << ")";
  return s.str();
}

/** One measure on the viewpoint sphere as inline SVG: two orthographic discs (the hemispheres facing the patient's
 * anterior and posterior, superior up), each viewpoint a dot coloured by the measure, the chosen view ringed. */
std::string
SphereSvg(const SessionReport::ViewpointTable & t, std::size_t measure, const ColorMap & map)
{
  const std::vector<double> & v = t.values[measure];
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  const double       span = *hi - *lo;
  constexpr double   r = 80.0, cy = 95.0;
  std::ostringstream svg;
  svg << std::setprecision(5)
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"380\" height=\"200\" viewBox=\"0 0 380 200\">";
  const char * label[2] = { "anterior", "posterior" };
  for (int side = 0; side < 2; ++side)
  {
    const double cx = 95.0 + side * 190.0;
    svg << "<circle cx=\"" << cx << "\" cy=\"" << cy << "\" r=\"" << r << "\" fill=\"#f4f4f4\" stroke=\"#999\"/>"
        << "<text x=\"" << cx << "\" y=\"195\" font-size=\"12\" text-anchor=\"middle\">" << label[side] << "</text>";
    for (std::size_t i = 0; i < t.directions.size(); ++i)
    {
      const glm::dvec3 & d = t.directions[i];
      // LPS: anterior is -y, left +x. Facing the patient (anterior disc) their right (-x) is on the left; from
      // behind (posterior disc) it is on the right.
      const double facing = side == 0 ? -d.y : d.y;
      if (facing < 0.0)
        continue;
      const double x = cx + r * (side == 0 ? d.x : -d.x), y = cy - r * d.z;
      const double value = span > 0.0 ? (v[i] - *lo) / span : 0.5;
      svg << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"6\" fill=\"" << Rgb(map.At(value)) << "\"";
      if (int(i) == (t.names[measure].find("(focus)") != std::string::npos ? t.focusChosen : t.chosen))
        svg << " stroke=\"#d00\" stroke-width=\"3\"";
      svg << "><title>viewpoint " << i << ": " << t.names[measure] << " = " << v[i] << "</title></circle>";
    }
  }
  svg << "</svg>";
  return svg.str();
}

std::string
ColorBar(const std::string & gradient, double lo, double hi)
{
  std::ostringstream h;
  h << std::setprecision(4) << "<div class=\"bar\"><span>" << lo
    << "</span><span class=\"ramp\" style=\"background:" << gradient << "\"></span><span>" << hi << "</span></div>";
  return h.str();
}

/** The page's head, style, and the study's summary: volume, atlas, transfer function, notes, time. */
void
WriteSummary(std::ostream & h, const Session & s, const SessionReport & report)
{
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Obscura: " << HtmlEscape(s.name)
    << "</title>\n<style>"
       "body{font-family:sans-serif;margin:2em;max-width:84em;color:#222}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left}.skip{color:#888}"
       ".grid{display:flex;flex-wrap:wrap;gap:1.2em}.fig{width:24em}.fig.wide{width:40em}.fig.sphere{width:25em}.fig "
       "img{width:100%;border:1px solid #ddd}"
       ".cap{font-size:.85em;color:#555}.bar{display:flex;align-items:center;gap:.5em;font-size:.8em}"
       ".ramp{display:inline-block;height:.9em;width:14em;border:1px solid #999}"
       ".cov{display:flex;gap:.6em;align-items:center;margin-top:.3em}.cov "
       "img{width:7em;flex:none}</style></head><body>\n";
  h << "<h1>" << HtmlEscape(s.name) << "</h1>\n<p>Volume <code>" << HtmlEscape(s.volume) << "</code>";
  for (const auto & [k, v] : report.run.results)
    if (k == "dimensions")
      h << " (" << HtmlEscape(v) << " voxels)";
  if (!s.mask.empty())
    h << "; atlas <code>" << HtmlEscape(s.mask) << "</code>, regions "
      << HtmlEscape(s.segments.empty() ? "all" : s.segments);
  // "auto" names the rule, not the function: the preset it chose, as the notes below explain.
  std::string chosen;
  for (const auto & [k, v] : report.run.results)
    if (k == "transferFunctionChosen")
      chosen = v;
  if (chosen.empty())
    h << "; transfer function <code>" << HtmlEscape(s.transferFunction) << "</code>";
  else
    h << "; transfer function " << HtmlEscape(chosen) << " (chosen from the data)";
  h << ". Illumination and view selection after M. Ruiz (2011).</p>\n";
  // What was chosen for the user from the study's data, and what this study cannot have: each with its reason.
  if (!report.notes.empty() || !s.leftOut.empty())
  {
    h << "<ul class=\"notes\">\n";
    for (const std::string & n : report.notes)
      h << "<li>" << HtmlEscape(n) << "</li>\n";
    for (const Session::LeftOut & l : s.leftOut)
      h << "<li>Left out: " << HtmlEscape(l.name) << ": " << HtmlEscape(l.reason) << "</li>\n";
    h << "</ul>\n";
  }
  double total = 0.0;
  for (const auto & st : report.run.stages)
    total += st.seconds;
  h << "<p>Computed in " << std::fixed << std::setprecision(1) << total
    << " s; only what the renders and outputs below need "
       "(see <a href=\"#computed\">what was computed</a>).</p>\n";
  h.unsetf(std::ios::floatfield);
}

/** The figures of \a kinds under \a title, if there are any. */
void
WriteFigures(std::ostream & h, const SessionReport & report, const std::string & path, const std::string & title,
             std::initializer_list<const char *> kinds, const std::string & intro)
{
  bool any = false;
  for (const auto & f : report.figures)
    any |= std::find_if(kinds.begin(), kinds.end(), [&](const char * k) { return f.kind == k; }) != kinds.end();
  if (!any)
    return;
  h << "<h2>" << title << "</h2>\n<p class=\"cap\">" << intro << "</p>\n<div class=\"grid\">\n";
  for (const auto & f : report.figures)
  {
    if (std::find_if(kinds.begin(), kinds.end(), [&](const char * k) { return f.kind == k; }) == kinds.end())
      continue;
    h << "<div class=\"fig" << (f.kind == "render" ? "" : " wide") << "\"><img src=\""
      << HtmlEscape(PathRelativeTo(path, f.file)) << "\" alt=\"" << HtmlEscape(f.title) << "\"><div><b>"
      << HtmlEscape(f.title) << "</b></div><div class=\"cap\">" << HtmlEscape(f.caption) << "</div>";
    if (!f.coverageMap.empty())
      h << "<div class=\"cov\"><img src=\"" << HtmlEscape(PathRelativeTo(path, f.coverageMap))
        << "\" alt=\"coverage map of " << HtmlEscape(f.title) << "\"><span class=\"cap\">Coverage map: focus "
        << "<span style=\"color:#0a0\">covered</span> or <span style=\"color:#d00\">hidden</span>, context "
        << "kept (light grey) or thin (dark grey), fog blue.</span></div>";
    if (!f.measures.empty())
      h << "<div class=\"cap\">" << HtmlEscape(f.measures) << "</div>";
    if (f.kind == "slices")
      h << ColorBar(f.colorBar, f.minimum, f.maximum);
    h << "</div>\n";
  }
  h << "</div>\n";
}

/** Each turntable: its frames stepped through by a slider (works without a plug-in, and headless); the GIF beside
 * it is the same turn for slides. */
void
WriteTurntables(std::ostream & h, const SessionReport & report, const std::string & path)
{
  if (!report.turntables.empty())
  {
    h << "<h2>Turntables</h2>\n<p class=\"cap\">The object turned about its vertical axis from the renders' view; "
         "drag the slider to step through the frames. The animated GIF plays in a browser and a slide deck.</p>\n"
         "<div class=\"grid\">\n";
    for (const auto & f : report.turntables)
    {
      std::string frames;
      for (const std::string & frame : f.frames)
        frames += (frames.empty() ? "" : " ") + PathRelativeTo(path, frame);
      const std::string id = "turntable-" + f.title;
      h << "<div class=\"fig\"><img id=\"" << HtmlEscape(id) << "\" src=\""
        << HtmlEscape(PathRelativeTo(path, f.frames.front())) << "\" alt=\"turntable of " << HtmlEscape(f.title)
        << "\"><input type=\"range\" min=\"0\" max=\"" << f.frames.size() - 1
        << "\" value=\"0\" step=\"1\" style=\"width:100%\" aria-label=\"frame\" data-frames=\"" << HtmlEscape(frames)
        << "\" oninput=\"document.getElementById('" << HtmlEscape(id)
        << "').src=this.dataset.frames.split(' ')[this.value]\"><div><b>" << HtmlEscape(f.title) << "</b>, "
        << f.frames.size() << " frames, " << FormatNumber(360.0 / f.frames.size())
        << " degrees apart</div><div class=\"cap\"><a href=\"" << HtmlEscape(PathRelativeTo(path, f.animation))
        << "\">animated GIF</a></div></div>\n";
    }
    h << "</div>\n";
  }
}

/** The viewpoint measures on the sphere, one figure per measure. */
void
WriteViewpointSpheres(std::ostream & h, const SessionReport::ViewpointTable & t)
{
  if (!t.values.empty())
  {
    const ColorMap map = ColorMap::Load("viridis");
    h << "<h2>Viewpoint spheres</h2>\n<p class=\"cap\">" << t.directions.size()
      << " viewpoints coloured by viewpoint entropy (VE, best largest), viewpoint mutual information (VMI, best "
         "smallest) and "
         "informativeness (INF, best largest); the ring marks the view the renders use.</p>\n<div class=\"grid\">\n";
    for (std::size_t m = 0; m < t.names.size(); ++m)
    {
      const auto [lo, hi] = std::minmax_element(t.values[m].begin(), t.values[m].end());
      h << "<div class=\"fig sphere\">" << SphereSvg(t, m, map) << "<div><b>" << t.names[m]
        << "</b> (bits), best viewpoint " << t.best[m] << "</div>" << ColorBar(map.CssGradient(), *lo, *hi)
        << "</div>\n";
    }
    h << "</div>\n";
  }
}

/** The transfer-function design's plots, written beside the page. */
void
WriteDesign(std::ostream & h, const SessionReport::Design & d, const std::string & path)
{
  if (!d.iteration.empty())
  {
    // Figs. 8.4 and 8.3: the objective per iteration, and the target, initial and final visibility distributions.
    const std::string   dir = path.substr(0, path.find_last_of('/') + 1);
    std::vector<double> bins(d.target.size());
    for (std::size_t b = 0; b < bins.size(); ++b)
      bins[b] = double(b);
    std::vector<double> divergence;
    for (double v : d.divergence)
      divergence.push_back(std::max(v, 1e-12));
    WriteLinePlot(dir + "design-objective.svg",
                  "Transfer-function design: divergence per iteration",
                  "iteration",
                  "D(p||q) (bits)",
                  { { "divergence", d.iteration, divergence } },
                  false,
                  true);
    WriteLinePlot(
      dir + "design-distributions.svg",
      "Visibility distributions over the bins",
      "bin",
      "probability",
      { { "target q", bins, d.target, true }, { "initial p", bins, d.initial }, { "final p", bins, d.final } });
    h << "<h2>Transfer-function design</h2>\n<p class=\"cap\">Opacity optimised so that the visibility distribution "
         "over "
         "the bins approaches the target (thesis ch. 8); the results table gives the divergence reached and the focus "
         "segments' share of visibility.</p>\n<div class=\"grid\"><div class=\"fig wide\"><img "
         "src=\"design-objective.svg\" "
         "alt=\"objective\"></div><div class=\"fig wide\"><img src=\"design-distributions.svg\" "
         "alt=\"distributions\"></div></div>\n";
  }
}

/** The result tables, each with a link to its file. */
void
WriteTables(std::ostream & h, const SessionReport & report, const std::string & path)
{
  for (const auto & t : report.tables)
  {
    h << "<h2>" << HtmlEscape(t.title) << "</h2>\n<table><tr>";
    for (const auto & c : t.header)
      h << "<th>" << HtmlEscape(c) << "</th>";
    h << "</tr>\n";
    for (const auto & row : t.rows)
    {
      h << "<tr>";
      for (const auto & c : row)
        h << "<td>" << HtmlEscape(c) << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n<p class=\"cap\"><a href=\"" << HtmlEscape(PathRelativeTo(path, t.file)) << "\">"
      << HtmlEscape(PathRelativeTo(path, t.file)) << "</a></p>\n";
  }
}
} // namespace

void
WriteSessionReport(const Session & s, const SessionReport & report, const std::string & path)
{
  std::ostringstream h;
  WriteSummary(h, s, report);
  const auto & t = report.viewpoints;
  WriteFigures(h,
               report,
               path,
               "Renders",
               { "render" },
               (t.chosen >= 0
                  ? "Every effect from the best view (viewpoint " + std::to_string(t.chosen) + ", minimum VMI)"
                  : std::string("Every effect from the session's camera")) +
                 (t.focusChosen >= 0
                    ? "; the focus renders from the focus' best view (viewpoint " + std::to_string(t.focusChosen) +
                        ", minimum VMI over the focus segments' voxels, where they are most representative)."
                    : std::string(".")) +
                 " Renders are framed on the visible object, background excluded.");
  WriteTurntables(h, report, path);
  WriteViewpointSpheres(h, t);
  WriteDesign(h, report.design, path);
  WriteTables(h, report, path);
  WriteFigures(h,
               report,
               path,
               "Computed volumes",
               { "slices", "rgbSlices" },
               "Mid-slices: axial, coronal, sagittal (superior up).");
  h << "<div id=\"computed\"></div>\n";
  WriteRunTables(h, report.run, path);
  h << "</body></html>\n";
  WriteHtmlFile(path, h.str());
}


void
WriteSessionReportJson(const Session & s, const SessionReport & report, const std::string & path)
{
  using json = nlohmann::json;
  json j;
  j["name"] = s.name;
  j["volume"] = s.volume;
  j["mask"] = s.mask;
  j["segments"] = s.segments;
  j["transferFunction"] = s.transferFunction;
  j["notes"] = report.notes;
  j["stages"] = report.run.StagesJson();
  j["results"] = json::object();
  for (const auto & [k, v] : report.run.results)
    j["results"][k] = v;
  j["files"] = report.run.writtenFiles;
  j["figures"] = json::array();
  for (const auto & f : report.figures)
    j["figures"].push_back({ { "title", f.title },
                             { "file", f.file },
                             { "kind", f.kind },
                             { "caption", f.caption },
                             { "minimum", f.minimum },
                             { "maximum", f.maximum },
                             { "coverageMap", f.coverageMap },
                             { "measures", f.measures } });
  if (!report.viewpoints.values.empty())
  {
    json v;
    v["chosen"] = report.viewpoints.chosen;
    if (report.viewpoints.focusChosen >= 0)
      v["focusChosen"] = report.viewpoints.focusChosen;
    for (std::size_t m = 0; m < report.viewpoints.names.size(); ++m)
    {
      v[report.viewpoints.names[m]] = report.viewpoints.values[m];
      v["best" + report.viewpoints.names[m]] = report.viewpoints.best[m];
    }
    j["viewpoints"] = v;
  }
  WriteHtmlFile(path, j.dump(2) + "\n");
}
} // namespace obscura

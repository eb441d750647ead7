// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief ObscuraAccuracyReport: gathers the error-against-run-time tables of every benchmark program into one
 * report (`./obscura bench --accuracy`): accuracy.json, accuracy.html and one error-versus-time plot per table.
 *
 * Reads the benchmarks' combined JSON on stdin. A table is any array whose rows are objects holding a run time
 * ("seconds", or milliseconds: "ms" or the first key ending in "_ms") and at least one error figure (a key containing
 * "error" or "difference", e.g. mean_abs_error, p99_abs_error, mean_abs_difference); its other scalar keys
 * name the setting (viewpoints, directions, estimator, ...), and the path of keys leading to it (program, table,
 * dataset) names the approximation. So each benchmark keeps its own layout and every table it adds is gathered. */
#include "obscuraHtmlReport.h"
#include "obscuraPlot.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>

using json = nlohmann::json;

namespace
{
struct Table
{
  std::string              name;
  std::vector<std::string> settingKeys, errorKeys;
  std::vector<json>        rows;
};

bool
IsErrorKey(const std::string & k)
{
  return k.find("error") != std::string::npos || k.find("difference") != std::string::npos ||
         k.find("divergence") != std::string::npos;
}

/** The row's run time in seconds and the key it came from; "" when it has none. */
std::string
TimeKey(const json & r)
{
  if (r.contains("seconds") && r["seconds"].is_number())
    return "seconds";
  if (r.contains("ms") && r["ms"].is_number())
    return "ms";
  for (const auto & [k, v] : r.items())
    if (k.size() > 3 && k.compare(k.size() - 3, 3, "_ms") == 0 && v.is_number())
      return k;
  return "";
}
double
SecondsOf(const json & r)
{
  const std::string k = TimeKey(r);
  return k == "seconds" ? r[k].get<double>() : r[k].get<double>() / 1000.0;
}

bool
IsRow(const json & r)
{
  if (!r.is_object() || TimeKey(r).empty())
    return false;
  for (const auto & [k, v] : r.items())
    if (IsErrorKey(k) && v.is_number())
      return true;
  return false;
}

/** The label of an object inside a path: its "dataset"/"name"/"estimator" when it has one, with its radius. */
std::string
LabelOf(const json & j)
{
  std::string label;
  for (const char * k : { "dataset", "name", "approximation", "estimator", "method" })
    if (j.is_object() && j.contains(k) && j[k].is_string())
    {
      label = j[k].get<std::string>();
      break;
    }
  for (const char * k : { "radius_voxels", "radius" })
    if (!label.empty() && j.contains(k) && j[k].is_number())
    {
      label += " " + std::string(k) + " " + j[k].dump();
      break;
    }
  return label;
}

void
Collect(const json & j, const std::string & path, std::vector<Table> & tables)
{
  if (j.is_array())
  {
    if (!j.empty() && std::all_of(j.begin(), j.end(), IsRow))
    {
      Table t{ path, {}, {}, {} };
      for (const json & r : j)
      {
        t.rows.push_back(r);
        for (const auto & [k, v] : r.items())
        {
          auto & keys = IsErrorKey(k) && v.is_number() ? t.errorKeys : t.settingKeys;
          if (k != TimeKey(r) && v.is_primitive() && std::find(keys.begin(), keys.end(), k) == keys.end())
            keys.push_back(k);
        }
      }
      tables.push_back(t);
      return;
    }
    for (std::size_t i = 0; i < j.size(); ++i)
    {
      const std::string label = LabelOf(j[i]);
      Collect(j[i], path + " / " + (label.empty() ? std::to_string(i) : label), tables);
    }
  }
  else if (j.is_object())
    for (const auto & [k, v] : j.items())
      Collect(v, path.empty() ? k : path + " / " + k, tables);
}

std::string
Cell(const json & v)
{
  if (v.is_string())
    return v.get<std::string>();
  std::ostringstream s;
  if (v.is_number_float())
    s << std::setprecision(4) << v.get<double>();
  else
    s << v.dump();
  return s.str();
}

/** The table's name in plain words for its chart's title: what the program measures, then where. */
std::string
PlainTitle(const std::string & name)
{
  static const std::vector<std::pair<std::string, std::string>> programs{
    { "ObscuraBenchVisibilityChannel", "VOMI ambient occlusion" },
    { "ObscuraBenchSeparable", "Volumetric AO" },
    { "ObscuraBenchObscurances", "Obscurances" },
    { "ObscuraBenchTransferFunction", "Transfer-function design" },
    { "ObscuraBenchExplodedView", "Exploded-view entropy rate" }
  };
  std::vector<std::string> parts;
  std::stringstream        in(name);
  for (std::string part; std::getline(in, part, '/');)
  {
    part = part.substr(part.find_first_not_of(' '), part.find_last_not_of(' ') - part.find_first_not_of(' ') + 1);
    if (parts.empty())
    {
      for (const auto & [program, words] : programs)
        if (part == program)
          part = words;
    }
    else if (part == "rows" || part == "datasets" || part == "estimators" || part.find("error_vs_time") == 0)
      continue;
    std::replace(part.begin(), part.end(), '_', ' ');
    parts.push_back(part);
  }
  std::string title;
  for (const std::string & p : parts)
    title += (title.empty() ? "" : ", ") + p;
  return title;
}

/** The error axis' label: the figure's name in words and its unit. */
std::string
ErrorLabel(const std::string & table, const std::string & key)
{
  std::string words = key;
  std::string unit;
  for (const auto & [suffix, u] :
       std::vector<std::pair<std::string, std::string>>{ { "_deg", "degrees" }, { "_bits", "bits" } })
    if (words.size() > suffix.size() && words.compare(words.size() - suffix.size(), suffix.size(), suffix) == 0)
    {
      words.erase(words.size() - suffix.size());
      unit = u;
    }
  if (unit.empty())
    unit = key.find("divergence") != std::string::npos                                       ? "bits"
           : key.find("rel") != std::string::npos                                            ? "fraction"
           : table.find("truncation") != std::string::npos                                   ? "intensity"
           : table.find("Obscurances") != std::string::npos                                  ? "obscurance, 0 to 1"
           : table.find("AO") != std::string::npos || table.find("ao_") != std::string::npos ? "AO, 0 to 1"
                                                                                             : "the result's unit";
  std::replace(words.begin(), words.end(), '_', ' ');
  return words + " (" + unit + ")";
}

/** A setting whose values are ordered, so its rows form a series: a count, a spacing, a threshold, a radius. */
bool
IsOrderedKey(const std::string & k)
{
  for (const char * word :
       { "viewpoints", "directions", "spacing", "distance", "threshold", "radius", "dmax", "sigma", "bins", "value" })
    if (k.find(word) != std::string::npos)
      return true;
  return false;
}

/** Obscura's defaults, for tables whose rows do not say `"default": true`: the table (a part of its name) and
 * the values its default row has. */
struct KnownDefault
{
  const char *                               table;
  std::vector<std::pair<const char *, json>> values;
};
const std::vector<KnownDefault> &
KnownDefaults()
{
  static const std::vector<KnownDefault> defaults{
    // Scene::viewpoints and the demo's viewpoint sphere.
    { "ObscuraBenchVisibilityChannel", { { "viewpoints", 42 } } },
    // The demo's obscurance directions.
    { "ObscuraBenchObscurances", { { "directions", 42 } } },
    // VolumetricAmbientOcclusionImageFilter and the module: the CDF reconstruction with the tie mass.
    { "ObscuraBenchSeparable / ao_error_vs_time", { { "estimator", "a_cdf_reconstruction+tie_mass" } } },
    // TransferFunctionDesignJob: 6 viewpoints, threshold 0.001, rays one voxel apart.
    { "ObscuraBenchTransferFunction", { { "threshold", 0.001 }, { "viewpoints", 6 }, { "ray_spacing_voxels", 1 } } },
    // EntropyRateParameters: 32 bins.
    { "ObscuraBenchExplodedView", { { "parameter", "bins_N" }, { "value", 32 } } },
  };
  return defaults;
}

bool
IsDefaultRow(const std::string & table, const json & r)
{
  if (r.contains("default") && r["default"].is_boolean())
    return r["default"].get<bool>();
  for (const KnownDefault & d : KnownDefaults())
    if (table.find(d.table) != std::string::npos)
      return std::all_of(d.values.begin(), d.values.end(), [&](const std::pair<const char *, json> & kv) {
        return r.contains(kv.first) && (r[kv.first].is_number() && kv.second.is_number()
                                          ? std::abs(r[kv.first].get<double>() - kv.second.get<double>()) < 1e-9
                                          : r[kv.first] == kv.second);
      });
  return false;
}

/** A table as a Pareto chart: the rows that share every varying unordered setting (an estimator, a dataset, the
 * swept knob) form a group; a group whose rows vary an ordered setting is a series joined in that setting's
 * order, any other row a lone marker. */
struct Chart
{
  std::vector<std::string>          seriesNames;
  std::vector<obscura::ParetoPoint> points;
  std::string                       errorKey, note;
};

Chart
ChartOf(const Table & t)
{
  Chart c;
  // The first error figure a log axis can show, else the first with the fewest zeros (a sweep's reference rows,
  // not a figure that is 0 wherever the approximation is close), its zeros drawn a decade below its least error.
  // A figure measured against the benchmark's reference first (divergence_reference, not the optimiser's own).
  std::vector<std::string> candidates = t.errorKeys;
  std::stable_partition(candidates.begin(), candidates.end(), [](const std::string & k) {
    return k.find("reference") != std::string::npos;
  });
  std::ptrdiff_t mostPositive = -1;
  for (const std::string & k : candidates)
  {
    const auto positive =
      std::count_if(t.rows.begin(), t.rows.end(), [&](const json & r) { return r.value(k, 0.0) > 0.0; });
    if (positive > mostPositive)
    {
      mostPositive = positive;
      c.errorKey = k;
    }
  }
  double floor = 0.0;
  if (mostPositive < std::ptrdiff_t(t.rows.size()))
  {
    double least = std::numeric_limits<double>::infinity();
    for (const json & r : t.rows)
      if (r.value(c.errorKey, 0.0) > 0.0)
        least = std::min(least, r.value(c.errorKey, 0.0));
    if (!std::isfinite(least))
    {
      c.note = "every " + c.errorKey + " is 0: nothing a log axis can show";
      return c;
    }
    floor = least / 10.0;
    c.note = "an error of 0 is drawn at " + Cell(json(floor)) + ", a decade below the least one";
  }
  auto varies = [&](const std::vector<std::size_t> & rows, const std::string & k) {
    for (std::size_t i : rows)
      if (t.rows[i].value(k, json()) != t.rows[rows.front()].value(k, json()))
        return true;
    return false;
  };
  std::vector<std::size_t> all(t.rows.size());
  std::iota(all.begin(), all.end(), 0);
  std::vector<std::string> unordered, ordered;
  for (const std::string & k : t.settingKeys)
    if (varies(all, k) && k != "default")
    {
      const bool numeric =
        std::all_of(t.rows.begin(), t.rows.end(), [&](const json & r) { return r.contains(k) && r[k].is_number(); });
      // A flag that varies (converged) is how a row came out, not a setting that names a series.
      const bool flag =
        std::any_of(t.rows.begin(), t.rows.end(), [&](const json & r) { return r.value(k, json()).is_boolean(); });
      if (numeric && IsOrderedKey(k))
        ordered.push_back(k);
      else if (!numeric && !flag)
        unordered.push_back(k);
    }
  std::vector<std::pair<std::string, std::vector<std::size_t>>> groups;
  for (std::size_t i = 0; i < t.rows.size(); ++i)
  {
    std::string name;
    for (const std::string & k : unordered)
      name += (name.empty() ? "" : ", ") + (t.rows[i].contains(k) ? Cell(t.rows[i][k]) : "-");
    auto g = std::find_if(groups.begin(), groups.end(), [&](const auto & e) { return e.first == name; });
    if (g == groups.end())
      groups.push_back({ name, { i } });
    else
      g->second.push_back(i);
  }
  for (const auto & [name, rows] : groups)
  {
    // The swept knob a row names ("knob": "threshold"), else a "value", else the first ordered setting that varies.
    std::string  order;
    const json & first = t.rows[rows.front()];
    for (const char * k : { "knob", "parameter" })
      if (first.contains(k) && first[k].is_string() && first.contains(first[k].get<std::string>()))
        order = first[k].get<std::string>();
    if (order.empty() && std::find(ordered.begin(), ordered.end(), "value") != ordered.end() && varies(rows, "value"))
      order = "value";
    for (const std::string & k : ordered)
      if (order.empty() && varies(rows, k))
        order = k;
    const bool               series = rows.size() > 1 && !order.empty() && varies(rows, order);
    std::vector<std::size_t> sorted = rows;
    if (series)
    {
      std::stable_sort(sorted.begin(), sorted.end(), [&](std::size_t a, std::size_t b) {
        return t.rows[a][order].get<double>() < t.rows[b][order].get<double>();
      });
      c.seriesNames.push_back(name.empty() ? "by " + order : name);
    }
    for (std::size_t i : sorted)
    {
      const json &         r = t.rows[i];
      obscura::ParetoPoint p;
      p.label = series ? Cell(r[order]) : name;
      if (p.label.empty()) // nothing varies: the row's first setting names it
        p.label = t.settingKeys.empty() ? std::to_string(i) : Cell(r.value(t.settingKeys.front(), json("")));
      p.seconds = SecondsOf(r);
      p.error = std::max(r.value(c.errorKey, 0.0), floor);
      p.series = series ? int(c.seriesNames.size()) - 1 : -1;
      p.isDefault = IsDefaultRow(t.name, r);
      c.points.push_back(p);
    }
  }
  return c;
}
} // namespace

int
main(int argc, char ** argv)
{
  if (argc != 2)
  {
    std::cerr << "usage: ObscuraAccuracyReport OUTPUT_FOLDER < benchmarks.json" << std::endl;
    return 2;
  }
  const std::string dir = argv[1];
  try
  {
    json all;
    std::cin >> all;
    std::vector<Table> tables;
    Collect(all, "", tables);
    if (tables.empty())
      throw std::runtime_error("stdin: no error-against-time table found");
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Obscura: error against run time</title><style>"
         "body{font-family:sans-serif;margin:2em;max-width:80em}table{border-collapse:collapse;margin-bottom:1em}"
         "td,th{border:1px solid #ccc;padding:.2em .5em}img{width:48em;max-width:100%}figure{margin:0 0 "
         "2em}figcaption,.cap{font-size:.9em;color:#444}"
         "tr.default td{font-weight:bold}</style></head><body>\n"
         "<h1>Error against run time, for every approximation</h1>\n<p>Each table: an approximation at several "
         "settings, "
         "its error against the benchmark's reference and its run time (seconds, this machine), then its Pareto chart: "
         "every setting a labelled dot, the settings of one swept parameter joined in its order, the dashed front "
         "through the settings that no other beats in both time and error, the default ringed (bold in the table)."
         "</p>\n";
    json summary = json::array();
    for (std::size_t t = 0; t < tables.size(); ++t)
    {
      const Table & table = tables[t];
      h << "<h2>" << obscura::HtmlEscape(table.name) << "</h2>\n<table><tr>";
      for (const auto & k : table.settingKeys)
        h << "<th>" << obscura::HtmlEscape(k) << "</th>";
      for (const auto & k : table.errorKeys)
        h << "<th>" << obscura::HtmlEscape(k) << "</th>";
      h << "<th>seconds</th></tr>\n";
      for (const json & r : table.rows)
      {
        h << "<tr" << (IsDefaultRow(table.name, r) ? " class=\"default\"" : "") << ">";
        for (const auto & k : table.settingKeys)
          h << "<td>" << (r.contains(k) ? obscura::HtmlEscape(Cell(r[k])) : "") << "</td>";
        for (const auto & k : table.errorKeys)
          h << "<td>" << (r.contains(k) ? Cell(r[k]) : "") << "</td>";
        h << "<td>" << Cell(json(SecondsOf(r))) << "</td></tr>\n";
      }
      h << "</table>\n";
      const Chart chart = ChartOf(table);
      if (!chart.points.empty())
      {
        const std::string plot = "accuracy-" + std::to_string(t) + ".svg";
        obscura::WriteParetoPlot(dir + "/" + plot,
                                 PlainTitle(table.name),
                                 ErrorLabel(table.name, chart.errorKey),
                                 chart.seriesNames,
                                 chart.points);
        h << "<figure><img src=\"" << plot << "\" alt=\"" << obscura::HtmlEscape(table.name) << "\"><figcaption>"
          << obscura::HtmlEscape(chart.errorKey) << " against run time"
          << (chart.seriesNames.empty() ? "; the settings are unordered, so no line joins them" : "")
          << (chart.note.empty() ? "" : "; " + obscura::HtmlEscape(chart.note)) << ".</figcaption></figure>\n";
      }
      else
        h << "<p class=\"cap\">Not plotted: " << obscura::HtmlEscape(chart.note) << ".</p>\n";
      // What the page shows of each table, for a check of the rows: the chart's error figure and the default rows.
      json defaults = json::array();
      for (std::size_t i = 0; i < table.rows.size(); ++i)
        if (IsDefaultRow(table.name, table.rows[i]))
          defaults.push_back(i);
      summary.push_back({ { "approximation", table.name },
                          { "rows", table.rows },
                          { "error", chart.errorKey },
                          { "default_rows", defaults } });
    }
    h << "</body></html>\n";
    obscura::WriteHtmlFile(dir + "/accuracy.html", h.str());
    obscura::WriteHtmlFile(dir + "/accuracy.json", summary.dump(2) + "\n");
    std::cout << "{\"tables\": " << tables.size() << ", \"report\": \"" << dir << "/accuracy.html\"}" << std::endl;
  }
  catch (const std::exception & e)
  {
    std::cerr << "ObscuraAccuracyReport: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}

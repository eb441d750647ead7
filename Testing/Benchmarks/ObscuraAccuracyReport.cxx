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
#include <iostream>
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
  return k.find("error") != std::string::npos || k.find("difference") != std::string::npos;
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
         "td,th{border:1px solid #ccc;padding:.2em .5em}img{max-width:40em}</style></head><body>\n"
         "<h1>Error against run time, for every approximation</h1>\n<p>Each table: an approximation at several "
         "settings, "
         "its error against the benchmark's reference and its run time (seconds, this machine).</p>\n";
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
      obscura::PlotSeries series{ table.errorKeys.front(), {}, {} };
      bool                plottable = true;
      for (const json & r : table.rows)
      {
        h << "<tr>";
        for (const auto & k : table.settingKeys)
          h << "<td>" << (r.contains(k) ? obscura::HtmlEscape(Cell(r[k])) : "") << "</td>";
        for (const auto & k : table.errorKeys)
          h << "<td>" << (r.contains(k) ? Cell(r[k]) : "") << "</td>";
        const double e = r.value(table.errorKeys.front(), 0.0), s = SecondsOf(r);
        h << "<td>" << Cell(json(s)) << "</td></tr>\n";
        plottable &= e > 0.0 && s > 0.0;
        series.x.push_back(s);
        series.y.push_back(e);
      }
      h << "</table>\n";
      if (plottable && series.x.size() > 1)
      {
        const std::string plot = "accuracy-" + std::to_string(t) + ".svg";
        obscura::WriteLinePlot(
          dir + "/" + plot, table.name, "seconds", table.errorKeys.front(), { series }, true, true);
        h << "<img src=\"" << plot << "\" alt=\"" << obscura::HtmlEscape(table.name) << "\">\n";
      }
      summary.push_back({ { "approximation", table.name }, { "rows", table.rows } });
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

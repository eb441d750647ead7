// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSessionReport_h
#define obscuraSessionReport_h
#include "obscuraSession.h"
#include <string>

namespace obscura
{
/** \brief The page a clinician-researcher opens after `./obscura demo`: every render of the session with what it
 * shows, the mid-slices of every computed volume with colour bars, the viewpoint spheres coloured by VE, VMI and
 * INF (the chosen view ringed), what was computed and why, with times, and every scalar result. Self-contained
 * HTML (images linked relative to the report, spheres inline SVG), written atomically. */
void
WriteSessionReport(const Session & session, const SessionReport & report, const std::string & path);

/** report.json: the stages, results, files and figures of the page, every number of it. */
void
WriteSessionReportJson(const Session & session, const SessionReport & report, const std::string & path);
} // namespace obscura
#endif

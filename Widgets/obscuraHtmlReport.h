// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraHtmlReport_h
#define obscuraHtmlReport_h
#include "obscuraScene.h"
#include <ostream>
#include <string>

namespace obscura
{
/** \brief Writes a self-contained HTML page for a scene run: the rendered image, what was computed and what was
 * left out (with the reason and each stage's time), the scalar results and the files written. Images are linked
 * by their path relative to the report, so the folder can be moved as a whole. Written atomically. */
void
WriteHtmlReport(const Scene & scene, const SceneReport & report, const std::string & path);

/** Text made safe for HTML (&, <, >, "). */
std::string
HtmlEscape(const std::string & text);
/** `file` relative to the folder of `reportPath` when inside it, else unchanged (links survive moving the folder). */
std::string
PathRelativeTo(const std::string & reportPath, const std::string & file);
/** The tables every report ends with: the stages (computed or not, why, seconds), the results and the files. */
void
WriteRunTables(std::ostream & html, const SceneReport & report, const std::string & reportPath);
/** Writes a page atomically. */
void
WriteHtmlFile(const std::string & path, const std::string & html);
} // namespace obscura
#endif

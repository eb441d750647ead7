#ifndef obscuraHtmlReport_h
#define obscuraHtmlReport_h
#include "obscuraScene.h"
#include <string>

namespace obscura
{
/** \brief Writes a self-contained HTML page for a scene run: the rendered image, what was computed and what was
 * left out (with the reason and each stage's time), the scalar results and the files written. Images are linked
 * by their path relative to the report, so the folder can be moved as a whole. Written atomically. */
void WriteHtmlReport(const Scene & scene, const SceneReport & report, const std::string & path);
} // namespace obscura
#endif

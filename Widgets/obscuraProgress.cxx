// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraProgress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace obscura
{
namespace
{
/** Names and comments may hold file paths; the host parses the lines as XML. */
std::string
EscapeXml(const std::string & text)
{
  std::string out;
  out.reserve(text.size());
  for (const char c : text)
  {
    switch (c)
    {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '\n':
      case '\r':
        out += ' '; // one line per event
        break;
      default:
        out += c;
    }
  }
  return out;
}
} // namespace

ProgressReporter::ProgressReporter(std::ostream & hostStream, std::ostream * terminalBar)
  : m_Host(&hostStream)
  , m_Bar(terminalBar)
{}

void
ProgressReporter::SetStreams(std::ostream * hostStream, std::ostream * terminalBar)
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  m_Host = hostStream;
  m_Bar = terminalBar;
}

void
ProgressReporter::SetMinimumInterval(double seconds)
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  m_MinimumInterval =
    std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::max(seconds, 0.0)));
}

void
ProgressReporter::Start(const std::string & name, const std::string & comment)
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  this->EndLocked();
  m_Running = true;
  m_Name = name;
  m_Percent = 0;
  m_HostPercent = 0;
  m_StartTime = Clock::now();
  if (m_Host)
  {
    *m_Host << "<filter-start><filter-name>" << EscapeXml(name) << "</filter-name><filter-comment>"
            << EscapeXml(comment) << "</filter-comment></filter-start>" << std::endl;
  }
  this->DrawBar(0);
}

void
ProgressReporter::Update(double fraction)
{
  // NaN compares false everywhere and so never advances the bar.
  const int                         percent = static_cast<int>(std::floor(std::clamp(fraction, 0.0, 1.0) * 100.0));
  const std::lock_guard<std::mutex> lock(m_Mutex);
  if (!m_Running || !(percent > m_Percent))
  {
    return;
  }
  m_Percent = percent;
  this->DrawBar(percent);
  const Clock::time_point now = Clock::now();
  if (m_Host && (m_HostPercent == 0 || now - m_LastLine >= m_MinimumInterval))
  {
    m_HostPercent = percent;
    m_LastLine = now;
    char value[8];
    std::snprintf(value, sizeof(value), "%.2f", percent / 100.0);
    *m_Host << "<filter-progress>" << value << "</filter-progress>" << std::endl;
  }
}

void
ProgressReporter::End()
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  this->EndLocked();
}

void
ProgressReporter::Finish()
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  this->EndLocked();
  if (m_Bar && m_BarShown)
  {
    *m_Bar << "\r\033[K" << std::flush; // back to the line's start, and clear it
  }
  m_BarShown = false;
}

void
ProgressReporter::Abort()
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  if (m_Running && m_Bar)
  {
    *m_Bar << std::endl; // the bar stays, showing where the run stopped, above the error
  }
  m_BarShown = false;
  m_Running = false;
}

ProgressReporter::StageTimeList
ProgressReporter::StageTimes() const
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  return m_StageTimes;
}

void
ProgressReporter::EndLocked()
{
  if (!m_Running)
  {
    return;
  }
  if (m_Percent < 100)
  {
    m_Percent = 100;
    this->DrawBar(100);
  }
  if (m_Host && m_HostPercent < 100)
  {
    *m_Host << "<filter-progress>1.00</filter-progress>" << std::endl;
  }
  m_HostPercent = 100;
  const double seconds = std::chrono::duration<double>(Clock::now() - m_StartTime).count();
  m_StageTimes.emplace_back(m_Name, seconds);
  if (m_Host)
  {
    char time[32];
    std::snprintf(time, sizeof(time), "%.6f", seconds);
    *m_Host << "<filter-end><filter-name>" << EscapeXml(m_Name) << "</filter-name><filter-time>" << time
            << "</filter-time></filter-end>" << std::endl;
  }
  m_Running = false;
}

void
ProgressReporter::DrawBar(int percent)
{
  if (!m_Bar)
  {
    return;
  }
  constexpr int width = 40;
  const int     filled = percent * width / 100;
  // One line for the whole run: each stage redraws it, and "\033[K" clears what a longer stage name left.
  *m_Bar << '\r' << m_Name << " [" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << percent
         << '%' << "\033[K" << std::flush;
  m_BarShown = true;
}

void
ProgressCommand::SetReporter(ProgressReporter * reporter, double a, double b)
{
  m_Reporter = reporter;
  m_A = a;
  m_B = b;
}

void
ProgressCommand::Execute(itk::Object * caller, const itk::EventObject & event)
{
  this->Execute(const_cast<const itk::Object *>(caller), event);
}

void
ProgressCommand::Execute(const itk::Object * caller, const itk::EventObject & event)
{
  const auto * filter = dynamic_cast<const itk::ProcessObject *>(caller);
  if (m_Reporter && filter && itk::ProgressEvent().CheckEvent(&event))
  {
    m_Reporter->Update(m_A + (m_B - m_A) * filter->GetProgress());
  }
}

unsigned long
ObserveProgress(itk::ProcessObject * filter, ProgressReporter & reporter, double a, double b)
{
  auto command = ProgressCommand::New();
  command->SetReporter(&reporter, a, b);
  return filter->AddObserver(itk::ProgressEvent(), command);
}
} // namespace obscura

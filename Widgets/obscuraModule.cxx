#include "obscuraModule.h"

#include "obscuraError.h"

#include "itkMacro.h"
#include "itkMultiThreaderBase.h"

#include <cstring>
#include <iostream>
#include <new>
#include <unistd.h>

namespace obscura
{
namespace
{
/** A host shows stderr as one message per line: messages (ITK's span several) are folded onto one. */
std::string
OneLine(const std::string & message)
{
  std::string line;
  bool space = false;
  for (const char c : message)
  {
    const bool blank = c == '\n' || c == '\r' || c == '\t' || c == ' ';
    if (blank)
    {
      space = !line.empty();
      continue;
    }
    if (space)
    {
      line += ' ';
      space = false;
    }
    line += c;
  }
  return line.empty() ? "unknown error" : line;
}
/** Where the Execution-Model progress lines go: stdout, which a host always reads through a pipe. On a terminal
 * they would only be noise beside the progress bar, so they are dropped there. */
std::ostream &
HostProgressStream()
{
  static std::ostream discard(nullptr);
  return ::isatty(STDOUT_FILENO) ? discard : std::cout;
}
} // namespace

Module::Module(std::string name, const char * descriptionXml)
  : m_Name(std::move(name))
  , m_Description(descriptionXml)
  , m_App("Obscura command-line module (an Execution-Model description is printed by --xml)", m_Name)
  , m_Progress(HostProgressStream(), ::isatty(STDERR_FILENO) ? &std::cerr : nullptr)
{
  const std::string group = "Execution Model";
  // Handled in Run() before parsing; declared so that --help lists it and the parser accepts it.
  m_App.add_flag("--xml", "Print the module's XML description and exit")->group(group);
  m_App.add_flag("--echo", "Print the parsed arguments and exit without running")->group(group);
  m_App.add_option("--returnparameterfile", m_ReturnParameterFile, "File to write the simple results to")
    ->group(group);
  m_App.add_option("--processinformationaddress", m_ProcessInformationAddress, "Accepted for Slicer; ignored")
    ->group(group);
  m_App.add_option("--threads", m_Threads, "ITK threads (0: ITK's default, or ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS)")
    ->check(CLI::NonNegativeNumber)
    ->group(group);
}

void
Module::RegisterOutput(const std::string & path)
{
  m_Outputs->Add(path);
}

int
Module::Fail(int code, const std::string & message)
{
  m_Progress.Abort();
  std::cout.flush();
  std::cerr << m_Name << ": error: " << OneLine(message) << std::endl;
  m_Outputs.reset();
  m_Outputs.emplace();
  return code;
}

int
Module::Run(int argc, const char * const * argv, const std::function<void(Module &)> & body)
{
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--xml") == 0)
    {
      std::cout << m_Description << std::flush;
      return ExitSuccess;
    }
  }
  try
  {
    m_App.parse(argc, argv);
  }
  catch (const CLI::Success & e) // --help: CLI11 prints it
  {
    return m_App.exit(e);
  }
  catch (const CLI::ParseError & e)
  {
    return this->Fail(ExitUsage, e.what());
  }
  if (m_App.count("--echo") > 0)
  {
    std::cout << m_App.config_to_str(true, false) << std::flush;
    return ExitSuccess;
  }
  if (m_Threads > 0)
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(m_Threads);
  }
  try
  {
    body(*this);
    m_Progress.End();
    // The thread count the run used (--threads, else ITK's own default and environment), for the record.
    m_Results.Set("threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads());
    if (!m_ReturnParameterFile.empty())
    {
      m_Results.Write(m_ReturnParameterFile);
    }
    m_Outputs->Commit();
    return ExitSuccess;
  }
  catch (const CLI::ParseError & e)
  {
    return this->Fail(ExitUsage, e.what());
  }
  catch (const itk::ExceptionObject & e)
  {
    // The description alone: what() adds ITK's source file and line, which mean nothing to a user, and the
    // "ITK ERROR: " of ITK's macros would only repeat "error: ".
    std::string description = e.GetDescription();
    const std::string prefix = "ITK ERROR: ";
    if (description.rfind(prefix, 0) == 0)
    {
      description.erase(0, prefix.size());
    }
    return this->Fail(ExitFailure, description);
  }
  catch (const std::bad_alloc &)
  {
    return this->Fail(ExitFailure, "out of memory");
  }
  catch (const std::exception & e)
  {
    return this->Fail(ExitFailure, e.what());
  }
  catch (...)
  {
    return this->Fail(ExitFailure, "unknown error");
  }
}
} // namespace obscura

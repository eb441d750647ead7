#ifndef obscuraModule_h
#define obscuraModule_h
#include "obscuraProgress.h"
#include "obscuraReturnParameters.h"
#include "obscuraVolumeIO.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
#include <string>

namespace obscura
{
/** \class Module
 * \brief The host contract of an Obscura command-line module: what every Widgets/CLI/<Module>.cxx main() shares
 * so that 3D Slicer (or any Execution-Model host) can discover, run and read it.
 *
 * A module declares its own options on App() (CLI11), matching its XML description, and hands its work to Run():
 * \code
 * int main(int argc, char ** argv)
 * {
 *   obscura::Module module("ObscuraVolumeInfo", kModuleDescription);
 *   std::string input;
 *   module.App().add_option("inputVolume", input, "Volume file or DICOM directory")->required();
 *   return module.Run(argc, argv, [&](obscura::Module & m) {
 *     m.Progress().Start("Reading", input);
 *     ...
 *     m.Results().Set("mean", mean);
 *   });
 * }
 * \endcode
 * Run() gives every module the same behaviour:
 * - `--xml` prints the embedded description and exits 0 before anything else is parsed or checked (a host
 *   calls `Module --xml` with no other argument); `--help` prints the options; `--echo` prints the parsed
 *   arguments and exits 0 without running (a cheap check of a command line).
 * - `--returnparameterfile PATH`: Results() is written there, atomically, after a successful run only.
 * - `--processinformationaddress ADDR`: passed by Slicer for in-process modules; accepted and ignored.
 * - `--threads N`: ITK's global default thread count (0 keeps ITK's default, which ITK 5.2 takes from the
 *   environment variables listed in ITK_NUMBER_OF_THREADS_ENV_LIST, by default NSLOTS and
 *   ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS, else the number of cores).
 * - Failure: exactly one line `<Name>: error: <message>` on stderr, the outputs registered with
 *   RegisterOutput() that this run created or replaced are removed, and the exit code says why:
 *   ExitUsage for a command line that does not parse (CLI::ParseError, also when the body throws one),
 *   ExitFailure for bad input or a runtime error (obscura::Error, itk::ExceptionObject, std::exception). */
class Module
{
public:
  enum ExitCode : int
  {
    ExitSuccess = 0,
    ExitFailure = 1,
    ExitUsage = 2
  };

  /** \param name the executable's name, which is the module's id for the host.
   * \param descriptionXml the Execution-Model description (kModuleDescription from "<Name>Description.h"). */
  Module(std::string name, const char * descriptionXml);

  /** Where the module adds its own options and positionals, before Run(). */
  CLI::App &
  App()
  {
    return m_App;
  }
  ProgressReporter &
  Progress()
  {
    return m_Progress;
  }
  ReturnParameters &
  Results()
  {
    return m_Results;
  }
  const std::string &
  Name() const
  {
    return m_Name;
  }

  /** Declares \p path an output of this run (call it before writing it): if the run fails, the file is removed
   * again when this run created or replaced it (obscura::OutputGuard). An output left alone is kept. */
  void
  RegisterOutput(const std::string & path);

  /** Parses the command line, runs \p body and maps its outcome to an exit code (see the class comment).
   * Returns the code for main() to return; never throws. */
  int
  Run(int argc, const char * const * argv, const std::function<void(Module &)> & body);

private:
  int
  Fail(int code, const std::string & message);

  std::string m_Name;
  const char * m_Description;
  CLI::App m_App;
  ProgressReporter m_Progress;
  ReturnParameters m_Results;
  std::optional<OutputGuard> m_Outputs{ std::in_place }; // reset() removes what a failed run produced
  std::string m_ReturnParameterFile;
  std::string m_ProcessInformationAddress;
  unsigned int m_Threads = 0;
};
} // namespace obscura
#endif

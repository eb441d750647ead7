// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraModule_h
#define obscuraModule_h
#include "obscuraEnumNames.h"
#include "obscuraFilterDevice.h"
#include "obscuraProgress.h"
#include "obscuraResults.h"
#include "obscuraReturnParameters.h"
#include "obscuraVolumeIO.h"

#include <CLI/CLI.hpp>

#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace obscura
{
/** \class Module
 * \brief The host contract of an Obscura command-line module: what every Widgets/CLI/<Module>.cxx main() shares
 * so that 3D Slicer (or any Execution-Model host) can discover, run and read it.
 *
 * The module's XML description is its one parameter source: the command line is built from it at run time. A
 * main only binds its variables to the parameters by name, and hands its work to Run():
 * \code
 * int main(int argc, char ** argv)
 * {
 *   obscura::Module module("ObscuraVolumeInfo", kModuleDescription);
 *   std::string input;
 *   module.Bind("inputVolume", input);
 *   return module.Run(argc, argv, [&](obscura::Module & m) {
 *     m.Progress().Start("Reading", input);
 *     ...
 *     m.Results().Set("mean", mean);
 *   });
 * }
 * \endcode
 * Bind() takes from the parameter's XML element: the name (a positional by `index`, else `--longflag` and/or
 * `-flag`), the help (`description`), the help group (the enclosing `<parameters>`' `label`), the default
 * (written into the variable at once), `constraints` (minimum and maximum, inclusive), enumeration `element`s, a
 * `<string-enumeration>` as an enum with obscura::EnumNames (its elements must be the enum's names, in their
 * order: the text is parsed once, with the command line, and the body sees the enum), a boolean as a switch, and a
 * vector (`integer-vector`, `double-vector`, `point`, ...) as one comma-separated value with as many components as a
 * non-empty default has. An indexed parameter is required. What the Execution Model cannot say (a half-open range, the
 * length of a vector without a default, an optional positional) the main adds to the CLI::Option that Bind() returns.
 * The bindings are checked: Run() fails before parsing, with a programming error, when a main binds a name the
 * description does not declare, binds one twice or to a variable of another kind, binds positionals out of index order,
 * or leaves a parameter of the description unbound.
 *
 * Run() gives every module the same behaviour:
 * - `--xml` prints the embedded description and exits 0 before anything else is parsed or checked (a host
 *   calls `Module --xml` with no other argument); `--help` prints the options; `--echo` prints the parsed
 *   arguments and exits 0 without running (a cheap check of a command line).
 * - `--returnparameterfile PATH`: Results() is written there, atomically, after a successful run only.
 * - `--processinformationaddress ADDR`: passed by Slicer for in-process modules; accepted and ignored.
 * - Who reads it: a host when stdout is not a terminal or `--returnparameterfile` is given, and then stdout
 *   carries the Execution-Model progress lines (ProgressReporter, at most one per 0.1 s within a stage); else a
 *   person, and a one-line bar is drawn on stderr (when it is a terminal) instead. Either way a successful run
 *   ends by printing its results on stdout: Results() as `name: value` lines, or what SetSummary() gave.
 * - `--threads N`: ITK's global default thread count (0 keeps ITK's default, which ITK 5.2 takes from the
 *   environment variables listed in ITK_NUMBER_OF_THREADS_ENV_LIST, by default NSLOTS and
 *   ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS, else the number of cores).
 * - Failure: exactly one line `<Name>: error: <message>` on stderr, the outputs registered with
 *   RegisterOutput() that this run created or replaced are removed, and the exit code says why:
 *   ExitUsage for a command line that does not parse (CLI::ParseError, also when the body throws one; a
 *   `<string-enumeration>` given another text: "command line: --flag must be a, b or c, not 'x'"),
 *   ExitFailure for bad input or a runtime error (obscura::Error, itk::ExceptionObject, std::exception), and for
 *   bindings that do not match the description (a programming error, reported whatever the arguments but --xml). */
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

  /** Extra command-line names of a bound parameter. */
  enum class Alias
  {
    None,
    /** An indexed parameter may also be given as `--<name>`, for people typing it (a host passes it by index). */
    LongFlagByName
  };

  /** Binds \p variable to the description's parameter \p name (see the class comment): the parameter's default is
   * written into \p variable now, the command-line value when Run() parses. T is std::string for a text, file or
   * image parameter, an enum with obscura::EnumNames (or std::string) for a string-enumeration, an integral type for an
   * integer, a floating-point type for a float or double, bool for a boolean, and a std::vector of those for a vector.
   * Returns the option, for what the description cannot express; never throws (Run() reports a wrong binding). */
  template <typename T>
  CLI::Option *
  Bind(const std::string & name, T & variable, Alias alias = Alias::None);

  /** The command-line parser, for an option outside the description (a test's); a module binds its parameters
   * with Bind(). */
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

  /** Resolves the module's `--device` (its XML's "device" parameter) for this run: an explicit `cuda` without a
   * GPU throws (the run fails with that one line). The return parameter computeDevice records the choice, with
   * auto's one-line fallback notice ("CPU (device auto: no CUDA device ...)"). */
  obscura::DeviceChoice
  Device(ComputeDevice device);

  /** Replaces what a successful run prints on stdout (by default Results().Summary()), e.g. with a table. */
  void
  SetSummary(std::string text)
  {
    m_Summary = std::move(text);
  }

  /** What the fraction a logic passes to its obscura::StageProgress means. */
  enum class ProgressFractions
  {
    /** The completed fraction of the named stage: a stage starts when the name changes, and the fraction is its
     * progress. */
    WithinStage,
    /** The whole run's fraction, passed once as each stage starts: each call starts the named stage, and the
     * fraction, which is not the stage's own, is not shown. */
    OfTheRun
  };

  /** The progress callback to hand a logic: its stages and their progress become Progress()'s. */
  obscura::StageProgress
  StageProgress(ProgressFractions fractions = ProgressFractions::WithinStage);

  /** Parses the command line, runs \p body and maps its outcome to an exit code (see the class comment).
   * Returns the code for main() to return; never throws. */
  int
  Run(int argc, const char * const * argv, const std::function<void(Module &)> & body);

private:
  /** What a bound variable holds, as far as the description's parameter types go. */
  enum class ValueKind
  {
    Text,
    Integer,
    Real,
    Flag,
    IntegerList,
    RealList,
    TextList,
    Choice, // an enum with EnumNames
    Other
  };
  template <typename T>
  struct IsVector : std::false_type
  {};
  template <typename T, typename A>
  struct IsVector<std::vector<T, A>> : std::true_type
  {};
  template <typename T>
  static constexpr ValueKind
  ScalarKind()
  {
    if constexpr (std::is_same_v<T, bool>)
      return ValueKind::Flag;
    else if constexpr (std::is_integral_v<T>)
      return ValueKind::Integer;
    else if constexpr (std::is_floating_point_v<T>)
      return ValueKind::Real;
    else if constexpr (std::is_same_v<T, std::string>)
      return ValueKind::Text;
    else if constexpr (std::is_enum_v<T>)
      return ValueKind::Choice;
    else
      return ValueKind::Other;
  }
  template <typename T>
  static constexpr ValueKind
  KindOf()
  {
    if constexpr (IsVector<T>::value)
    {
      constexpr ValueKind element = ScalarKind<typename T::value_type>();
      return element == ValueKind::Integer ? ValueKind::IntegerList
             : element == ValueKind::Real  ? ValueKind::RealList
             : element == ValueKind::Text  ? ValueKind::TextList
                                           : ValueKind::Other;
    }
    else
      return ScalarKind<T>();
  }

  /** One parameter of the description. */
  struct Parameter
  {
    std::string tag; // the element's name: integer, string-enumeration, image, ...
    std::string name;
    std::string flag;             // without the dash
    std::string longflag;         // without the dashes
    int         index = -1;       // -1: not positional
    bool        returned = false; // a simple parameter on the output channel: a return parameter, not an option
    std::string group;
    std::string description;
    bool        hasDefault = false;
    std::string defaultText;
    std::vector<std::string> elements;
    bool                     constrained = false;
    double                   minimum = 0.0;
    double                   maximum = 0.0;
    CLI::Option *            option = nullptr; // set once bound
    std::function<void()>    parsed;           // a string-enumeration's check (and parse) once the line is parsed
  };

  /** The parameter \p name when a variable of \p kind may be bound to it; else records the problem and returns
   * nullptr. */
  Parameter *
  Declared(const std::string & name, ValueKind kind);
  /** The parameter's names on the command line ("inputVolume", "-f,--long"). */
  std::string
  OptionNames(const Parameter & parameter, Alias alias);
  /** What the description says beyond the names, help and variable: help group, required, the count of a
   * vector, its delimiter, range and enumeration. */
  void
  Configure(Parameter & parameter, CLI::Option * option, ValueKind kind);
  /** How a message names the parameter: its long flag, else its flag, else its name. */
  static std::string
  Label(const Parameter & parameter);
  /** A string-enumeration bound to text: the text must be one of the elements. */
  void
  CheckElements(Parameter & parameter, const std::string & text);
  /** A string-enumeration bound to an enum: the elements must be its names; returns the text the line parses. */
  template <typename E>
  std::string &
  BindChoice(Parameter & parameter, E & variable);
  /** Records a programming error, which Run() reports. */
  void
  Problem(const std::string & message);
  template <typename T>
  static bool
  ParseDefault(const std::string & text, T & variable);
  /** An option outside the module's parser, for a refused binding, so that Bind() always returns one. */
  template <typename T>
  CLI::Option *
  Unbound(T & variable);

  /** Points the progress at a host (stdout) or at a person (the bar on stderr); see the class comment. */
  void
  ChooseReader();
  int
  Fail(int code, const std::string & message);
  /** The bindings against the description: a module that does not match it is broken, whatever the arguments. */
  std::vector<std::string>
  BindingProblems() const;
  /** Parses the command line and converts the bound values; an exit code when the run ends here (--help, --echo, a
   * usage error), else nothing. */
  std::optional<int>
  ParseCommandLine(int argc, const char * const * argv);
  /** Runs the module's body: its results and outputs on success, one line and nothing written on any error. */
  int
  RunBody(const std::function<void(Module &)> & body);

  std::string                m_Name;
  const char *               m_Description;
  std::vector<Parameter>     m_Parameters;
  std::vector<std::string>   m_Problems;     // programming errors: the description and the bindings disagree
  std::vector<int>           m_BoundIndices; // the indices of the positionals, in the order they were bound
  std::deque<std::string>    m_ChoiceTexts;  // the command-line texts of the enum-bound parameters
  CLI::App                   m_App;
  CLI::App                   m_Unbound;
  ProgressReporter           m_Progress;
  ReturnParameters           m_Results;
  obscura::DeviceChoice      m_Device;                   ///< the run's choice (Device()), for the stages' fallbacks
  std::optional<OutputGuard> m_Outputs{ std::in_place }; // reset() removes what a failed run produced
  std::string                m_Summary;
  std::string                m_ReturnParameterFile;
  std::string                m_ProcessInformationAddress;
  unsigned int               m_Threads = 0;
};

template <typename T>
bool
Module::ParseDefault(const std::string & text, T & variable)
{
  if constexpr (IsVector<T>::value)
  {
    // Each component as the command line reads it: a default parses exactly as the same text typed.
    T           values;
    std::string rest = text;
    while (!rest.empty())
    {
      const std::size_t      comma = rest.find(',');
      typename T::value_type value{};
      if (!CLI::detail::lexical_cast(CLI::detail::trim_copy(rest.substr(0, comma)), value))
        return false;
      values.push_back(value);
      rest = comma == std::string::npos ? std::string() : rest.substr(comma + 1);
    }
    variable = values;
    return true;
  }
  else if constexpr (std::is_same_v<T, std::string>)
  {
    variable = text;
    return true;
  }
  else
    return CLI::detail::lexical_cast(text, variable);
}

template <typename T>
CLI::Option *
Module::Unbound(T & variable)
{
  const std::string name = "--unbound" + std::to_string(m_Unbound.get_options().size());
  if constexpr (KindOf<T>() == ValueKind::Flag)
    return m_Unbound.add_flag(name, variable);
  else
    return m_Unbound.add_option(name, variable);
}

template <typename E>
std::string &
Module::BindChoice(Parameter & p, E & variable)
{
  if (p.elements != NamesOf<E>())
  {
    this->Problem("the <element>s of " + p.name + " are not " + ListOfNames<E>() + ", the names main() accepts");
  }
  std::string & text = m_ChoiceTexts.emplace_back(p.defaultText);
  p.parsed = [&variable, &text, label = Label(p)] { variable = ParseEnum<E>(text, "command line", label); };
  if (p.hasDefault)
  {
    try
    {
      p.parsed();
    }
    catch (const Error &)
    {
      this->Problem("the default \"" + p.defaultText + "\" of " + p.name + " is none of " + ListOfNames<E>());
    }
  }
  return text;
}

template <typename T>
CLI::Option *
Module::Bind(const std::string & name, T & variable, Alias alias)
{
  constexpr ValueKind kind = KindOf<T>();
  Parameter *         parameter = this->Declared(name, kind);
  if (!parameter)
  {
    return this->Unbound(variable);
  }
  if constexpr (kind != ValueKind::Choice)
  {
    if (parameter->hasDefault && !ParseDefault(parameter->defaultText, variable))
    {
      this->Problem("the default \"" + parameter->defaultText + "\" of " + name + " is no value of its <" +
                    parameter->tag + ">");
    }
  }
  try
  {
    CLI::Option * option = nullptr;
    if constexpr (kind == ValueKind::Flag)
      option = m_App.add_flag(OptionNames(*parameter, alias), variable, parameter->description);
    else if constexpr (kind == ValueKind::Choice)
      option =
        m_App.add_option(OptionNames(*parameter, alias), BindChoice(*parameter, variable), parameter->description);
    else
      option = m_App.add_option(OptionNames(*parameter, alias), variable, parameter->description);
    if constexpr (kind == ValueKind::Text)
      this->CheckElements(*parameter, variable);
    this->Configure(*parameter, option, kind);
    return option;
  }
  catch (const CLI::Error & e)
  {
    this->Problem(name + " cannot be an option (" + std::string(e.what()) + ")");
    return this->Unbound(variable);
  }
}
} // namespace obscura
#endif

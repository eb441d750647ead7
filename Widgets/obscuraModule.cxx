// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraModule.h"

#include "obscuraError.h"

#include "itkMacro.h"
#include "itkMultiThreaderBase.h"

#include <pugixml.hpp>

#include <algorithm>
#include <cstring>
#include <iostream>
#include <memory>
#include <new>
#include <set>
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
  bool        space = false;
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

/** The Execution-Model parameter types and what a variable bound to each holds. */
bool
TakesText(const std::string & tag)
{
  static const std::set<std::string> tags{ "string",   "string-enumeration", "file",  "directory",   "image",
                                           "geometry", "transform",          "table", "measurement", "pointfile" };
  return tags.count(tag) > 0;
}
bool
IsFileKind(const std::string & tag)
{
  return TakesText(tag) && tag != "string" && tag != "string-enumeration";
}
bool
TakesInteger(const std::string & tag)
{
  return tag == "integer" || tag == "integer-enumeration";
}
bool
TakesReal(const std::string & tag)
{
  return tag == "float" || tag == "double" || tag == "float-enumeration" || tag == "double-enumeration";
}
bool
TakesIntegerList(const std::string & tag)
{
  return tag == "integer-vector";
}
bool
TakesRealList(const std::string & tag)
{
  return tag == "float-vector" || tag == "double-vector" || tag == "point" || tag == "region";
}
bool
IsSupported(const std::string & tag)
{
  return TakesText(tag) || TakesInteger(tag) || TakesReal(tag) || TakesIntegerList(tag) || TakesRealList(tag) ||
         tag == "boolean" || tag == "string-vector";
}

std::string
Trimmed(const std::string & text)
{
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos)
  {
    return std::string();
  }
  const std::size_t last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::string
Joined(const std::vector<std::string> & parts, const std::string & separator)
{
  std::string text;
  for (const std::string & part : parts)
  {
    text += (text.empty() ? "" : separator) + part;
  }
  return text;
}
} // namespace

Module::Module(std::string name, const char * descriptionXml)
  : m_Name(std::move(name))
  , m_Description(descriptionXml)
  , m_App("Obscura command-line module (an Execution-Model description is printed by --xml)", m_Name)
  , m_Progress(std::cout) // Run() chooses the streams once the command line is parsed
{
  pugi::xml_document           document;
  const pugi::xml_parse_result parsed = document.load_string(descriptionXml);
  if (!parsed)
  {
    this->Problem(m_Name + ".xml does not parse (" + std::string(parsed.description()) + " at offset " +
                  std::to_string(parsed.offset) + ")");
  }
  for (const pugi::xml_node group : document.child("executable").children("parameters"))
  {
    const std::string label = Trimmed(group.child_value("label"));
    for (const pugi::xml_node element : group.children())
    {
      Parameter p;
      p.tag = element.name();
      if (element.type() != pugi::node_element || p.tag == "label" || p.tag == "description")
      {
        continue;
      }
      p.name = Trimmed(element.child_value("name"));
      p.flag = Trimmed(element.child_value("flag"));
      p.longflag = Trimmed(element.child_value("longflag"));
      p.flag.erase(0, p.flag.find_first_not_of('-'));
      p.longflag.erase(0, p.longflag.find_first_not_of('-'));
      const std::string index = Trimmed(element.child_value("index"));
      if (!index.empty() && !CLI::detail::lexical_cast(index, p.index))
      {
        this->Problem("the index \"" + index + "\" of " + p.name + " is not a number");
      }
      p.returned = Trimmed(element.child_value("channel")) == "output" && !IsFileKind(p.tag);
      p.group = label.empty() ? "Options" : label;
      const std::string description = Trimmed(element.child_value("description"));
      p.description = description.empty() ? description : OneLine(description);
      p.hasDefault = bool(element.child("default"));
      p.defaultText = Trimmed(element.child_value("default"));
      for (const pugi::xml_node e : element.children("element"))
      {
        p.elements.push_back(Trimmed(e.child_value()));
      }
      if (const pugi::xml_node constraints = element.child("constraints"))
      {
        // The schema has both bounds (and a step, which a command line does not need).
        p.constrained = CLI::detail::lexical_cast(Trimmed(constraints.child_value("minimum")), p.minimum) &&
                        CLI::detail::lexical_cast(Trimmed(constraints.child_value("maximum")), p.maximum);
        if (!p.constrained)
        {
          this->Problem("the constraints of " + p.name + " lack a minimum or a maximum");
        }
      }
      if (!p.returned && !IsSupported(p.tag))
      {
        this->Problem(p.name + ": a <" + p.tag + "> parameter is not supported on the command line");
      }
      m_Parameters.push_back(std::move(p));
    }
  }

  const std::string group = "Execution Model";
  // Handled in Run() before parsing; declared so that --help lists it and the parser accepts it.
  m_App.add_flag("--xml", "Print the module's XML description and exit")->group(group);
  m_App.add_flag("--echo", "Print the parsed arguments and exit without running")->group(group);
  m_App.add_option("--returnparameterfile", m_ReturnParameterFile, "File to write the simple results to")->group(group);
  m_App.add_option("--processinformationaddress", m_ProcessInformationAddress, "Accepted for Slicer; ignored")
    ->group(group);
  m_App.add_option("--threads", m_Threads, "ITK threads (0: ITK's default, or ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS)")
    ->check(CLI::NonNegativeNumber)
    ->group(group);
}

obscura::DeviceChoice
Module::Device(ComputeDevice device)
{
  const obscura::DeviceChoice choice = obscura::ResolveComputeDevice(device);
  // The notice is this return parameter's line (stderr keeps only the progress bar and an error); Run() adds the
  // stages that fell back to the CPU.
  m_Results.Set("computeDevice", obscura::DeviceSummary(choice));
  m_Device = choice;
  return choice;
}

void
Module::RegisterOutput(const std::string & path)
{
  m_Outputs->Add(path);
}

obscura::StageProgress
Module::StageProgress(ProgressFractions fractions)
{
  if (fractions == ProgressFractions::OfTheRun)
  {
    return [this](const std::string & stage, double) { m_Progress.Start(stage); };
  }
  auto running = std::make_shared<std::optional<std::string>>();
  return [this, running](const std::string & stage, double fraction) {
    if (*running != stage)
    {
      m_Progress.Start(stage);
      *running = stage;
    }
    m_Progress.Update(fraction);
  };
}

void
Module::Problem(const std::string & message)
{
  m_Problems.push_back(message);
}

Module::Parameter *
Module::Declared(const std::string & name, ValueKind kind)
{
  const auto found =
    std::find_if(m_Parameters.begin(), m_Parameters.end(), [&](const Parameter & p) { return p.name == name; });
  if (found == m_Parameters.end())
  {
    this->Problem("main() binds " + name + ", which " + m_Name + ".xml does not declare");
    return nullptr;
  }
  Parameter & p = *found;
  if (p.returned)
  {
    this->Problem("main() binds " + name + ", a return parameter of " + m_Name + ".xml (set it with Results())");
    return nullptr;
  }
  if (p.option)
  {
    this->Problem("main() binds " + name + " twice");
    return nullptr;
  }
  const std::string & tag = p.tag;
  const bool fits = (kind == ValueKind::Text && TakesText(tag)) || (kind == ValueKind::Integer && TakesInteger(tag)) ||
                    (kind == ValueKind::Real && TakesReal(tag)) || (kind == ValueKind::Flag && tag == "boolean") ||
                    (kind == ValueKind::IntegerList && TakesIntegerList(tag)) ||
                    (kind == ValueKind::RealList && TakesRealList(tag)) ||
                    (kind == ValueKind::TextList && tag == "string-vector") ||
                    (kind == ValueKind::Choice && tag == "string-enumeration");
  if (!fits)
  {
    this->Problem("main() binds the <" + tag + "> " + name + " to a variable of another type");
    return nullptr;
  }
  if (p.index >= 0)
  {
    m_BoundIndices.push_back(p.index);
  }
  return &p;
}

std::string
Module::OptionNames(const Parameter & p, Alias alias)
{
  std::vector<std::string> names;
  if (p.index >= 0)
  {
    names.push_back(p.name);
  }
  if (!p.flag.empty())
  {
    names.push_back("-" + p.flag);
  }
  if (!p.longflag.empty())
  {
    names.push_back("--" + p.longflag);
  }
  if (alias == Alias::LongFlagByName)
  {
    if (p.index >= 0 && p.longflag.empty())
    {
      names.push_back("--" + p.name);
    }
    else
    {
      this->Problem("main() gives " + p.name +
                    " a long flag by name, which only an indexed parameter without one takes");
    }
  }
  if (names.empty())
  {
    this->Problem(p.name + " has neither an index nor a flag");
  }
  return Joined(names, ",");
}

std::string
Module::Label(const Parameter & p)
{
  return !p.longflag.empty() ? "--" + p.longflag : !p.flag.empty() ? "-" + p.flag : p.name;
}

void
Module::CheckElements(Parameter & p, const std::string & text)
{
  if (p.elements.empty() || p.tag != "string-enumeration")
  {
    return;
  }
  if (p.hasDefault && std::find(p.elements.begin(), p.elements.end(), p.defaultText) == p.elements.end())
  {
    this->Problem("the default \"" + p.defaultText + "\" of " + p.name + " is none of its <element>s");
  }
  p.parsed = [&text, elements = p.elements, label = Label(p)] {
    if (std::find(elements.begin(), elements.end(), text) == elements.end())
    {
      throw NotOneOf("command line", label, elements, text);
    }
  };
}

void
Module::Configure(Parameter & p, CLI::Option * option, ValueKind kind)
{
  p.option = option;
  option->group(p.group);
  if (p.index >= 0)
  {
    option->required(); // a host passes every indexed parameter
  }
  const bool list = kind == ValueKind::IntegerList || kind == ValueKind::RealList || kind == ValueKind::TextList;
  if (list)
  {
    option->delimiter(',');
    if (!p.defaultText.empty())
    {
      option->expected(static_cast<int>(std::count(p.defaultText.begin(), p.defaultText.end(), ',')) + 1);
    }
  }
  const bool integer = kind == ValueKind::Integer || kind == ValueKind::IntegerList;
  const bool real = kind == ValueKind::Real || kind == ValueKind::RealList;
  if (p.constrained && integer)
  {
    option->check(CLI::Range(static_cast<long long>(p.minimum), static_cast<long long>(p.maximum)));
  }
  else if (p.constrained && real)
  {
    option->check(CLI::Range(p.minimum, p.maximum));
  }
  else if (p.constrained)
  {
    this->Problem(p.name + ": constraints on a <" + p.tag + ">");
  }
  if (p.elements.empty() || !(integer || real)) // a string-enumeration's text is checked once parsed (parsed)
  {
    return;
  }
  std::vector<long long> integers;
  std::vector<double>    reals;
  for (const std::string & e : p.elements)
  {
    long long i = 0;
    double    r = 0.0;
    if (integer ? !CLI::detail::lexical_cast(e, i) : !CLI::detail::lexical_cast(e, r))
    {
      this->Problem("the element \"" + e + "\" of " + p.name + " is no value of its <" + p.tag + ">");
    }
    integers.push_back(i);
    reals.push_back(r);
  }
  if (integer)
  {
    option->check(CLI::IsMember(integers));
  }
  else
  {
    option->check(CLI::IsMember(reals));
  }
}

void
Module::ChooseReader()
{
  // A host reads stdout through a pipe, or asks for a return parameter file; a person sees a terminal.
  const bool host = !::isatty(STDOUT_FILENO) || !m_ReturnParameterFile.empty();
  m_Progress.SetStreams(host ? &std::cout : nullptr, !host && ::isatty(STDERR_FILENO) ? &std::cerr : nullptr);
  m_Progress.SetMinimumInterval(host ? 0.1 : 0.0);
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

std::vector<std::string>
Module::BindingProblems() const
{
  std::vector<std::string> problems = m_Problems;
  for (const Parameter & p : m_Parameters)
  {
    if (!p.returned && !p.option)
    {
      problems.push_back("main() leaves " + p.name + " of " + m_Name + ".xml unbound");
    }
  }
  if (!std::is_sorted(m_BoundIndices.begin(), m_BoundIndices.end()))
  {
    problems.push_back("main() binds the positional parameters out of index order");
  }
  return problems;
}

std::optional<int>
Module::ParseCommandLine(int argc, const char * const * argv)
{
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
  try
  {
    for (const Parameter & p : m_Parameters)
    {
      if (p.parsed)
      {
        p.parsed();
      }
    }
  }
  catch (const Error & e)
  {
    return this->Fail(ExitUsage, e.what());
  }
  if (m_App.count("--echo") > 0)
  {
    std::cout << m_App.config_to_str(true, false) << std::flush;
    return ExitSuccess;
  }
  return std::nullopt;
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
  const std::vector<std::string> problems = this->BindingProblems();
  if (!problems.empty())
  {
    return this->Fail(ExitFailure, "programming error: " + Joined(problems, "; "));
  }
  if (const std::optional<int> exit = this->ParseCommandLine(argc, argv))
  {
    return *exit;
  }
  if (m_Threads > 0)
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(m_Threads);
  }
  this->ChooseReader();
  return this->RunBody(body);
}

int
Module::RunBody(const std::function<void(Module &)> & body)
{
  try
  {
    body(*this);
    m_Progress.Finish();
    if (m_Device.fallbacks && !m_Device.fallbacks->Notices().empty())
      m_Results.Set("computeDevice", obscura::DeviceSummary(m_Device));
    // The thread count the run used (--threads, else ITK's own default and environment), for the record.
    m_Results.Set("threads", itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads());
    if (!m_ReturnParameterFile.empty())
    {
      m_Results.Write(m_ReturnParameterFile);
    }
    m_Outputs->Commit();
    std::cout << (m_Summary.empty() ? m_Results.Summary() : m_Summary) << std::flush;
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
    std::string       description = e.GetDescription();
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

// SPDX-License-Identifier: BSD-3-Clause
// The module host contract: return parameter formatting and atomic write, Execution-Model progress lines, the
// command line built from the module's description and the checks of a main's bindings, and the mapping of a run's
// outcome to exit codes, stderr and the removal of its outputs.
#include "obscuraModule.h"

#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"

#include "itkMultiThreaderBase.h"
#include "itkPoint.h"
#include "itkShiftScaleImageFilter.h"
#include "itkSize.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

namespace
{
namespace fs = std::filesystem;

/** A fresh, empty scratch directory for one test. */
fs::path
Scratch(const std::string & name)
{
  return obscura_test::ScratchDir("Module", name);
}

std::string
ReadText(const fs::path & path)
{
  std::ifstream     in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string>
Lines(const std::string & text)
{
  std::vector<std::string> lines;
  std::istringstream       in(text);
  for (std::string line; std::getline(in, line);)
  {
    lines.push_back(line);
  }
  return lines;
}

/** Runs a module named "TestModule" on \p args, capturing what it writes. */
struct RunResult
{
  int         code;
  std::string out;
  std::string err;
};
RunResult
RunModule(obscura::Module & module, std::vector<const char *> args, const std::function<void(obscura::Module &)> & body)
{
  args.insert(args.begin(), "TestModule");
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = module.Run(static_cast<int>(args.size()), args.data(), body);
  RunResult result{ code, testing::internal::GetCapturedStdout(), testing::internal::GetCapturedStderr() };
  return result;
}

constexpr const char * kDescription = "<?xml version=\"1.0\"?>\n<executable><title>Test</title></executable>\n";

// --- ReturnParameters -------------------------------------------------------------------------------------------

TEST(ReturnParameters, FormatsEachKindAsAHostParsesIt)
{
  obscura::ReturnParameters results;
  results.Set("text", std::string("a b"));
  results.Set("literal", "c");
  results.Set("view", std::string_view("d"));
  results.Set("flag", true);
  results.Set("count", -3);
  results.Set("big", 18446744073709551615ull);
  results.Set("tenth", 0.1);
  results.Set("single", 0.1f); // the float's exact value, not 0.1
  results.Set("sizes", itk::Size<3>{ { 16, 8, 4 } });
  itk::Point<double, 3> origin;
  origin[0] = -1.5;
  origin[1] = 0.0;
  origin[2] = 0.1e-300;
  results.Set("origin", origin);
  results.Set("none", std::vector<int>{});
  EXPECT_EQ(results.Format(),
            "text = a b\n"
            "literal = c\n"
            "view = d\n"
            "flag = true\n"
            "count = -3\n"
            "big = 18446744073709551615\n"
            "tenth = 0.10000000000000001\n"
            "single = 0.10000000149011612\n"
            "sizes = 16,8,4\n"
            "origin = -1.5,0,1.0000000000000001e-301\n"
            "none = \n");
}

TEST(ReturnParameters, SummaryIsOneNameColonValueLineEach)
{
  obscura::ReturnParameters results;
  EXPECT_EQ(results.Summary(), "");
  results.Set("mean", 11.5);
  results.Set("dimensions", std::vector<int>{ 4, 3, 2 });
  results.Set("mean", 0.1); // replaced in place, every digit kept
  EXPECT_EQ(results.Summary(), "mean: 0.10000000000000001\ndimensions: 4,3,2\n");
}

TEST(ReturnParameters, DoublesRoundTrip)
{
  for (const double value : { 1.0 / 3.0, -2.718281828459045, 6.02214076e23, 5e-324 })
  {
    EXPECT_EQ(std::strtod(obscura::ReturnParameters::ToText(value).c_str(), nullptr), value);
  }
}

TEST(ReturnParameters, SettingAgainReplacesInPlace)
{
  obscura::ReturnParameters results;
  results.Set("a", 1);
  results.Set("b", 2);
  results.Set("a", 3);
  EXPECT_EQ(results.Format(), "a = 3\nb = 2\n");
}

TEST(ReturnParameters, RefusesWhatWouldCorruptTheFile)
{
  obscura::ReturnParameters results;
  EXPECT_ONE_LINE_ERROR(results.Set("two words", 1));
  EXPECT_ONE_LINE_ERROR(results.Set("a=b", 1));
  EXPECT_ONE_LINE_ERROR(results.Set("1st", 1));
  EXPECT_ONE_LINE_ERROR(results.Set("", 1));
  EXPECT_ONE_LINE_ERROR(results.Set("note", "line\nbreak"));
  EXPECT_EQ(results.Format(), "");
}

TEST(ReturnParameters, WriteReplacesTheFileAtomically)
{
  const fs::path dir = Scratch("Write");
  const fs::path path = dir / "results.txt";
  std::ofstream(path) << "stale content that is longer than the new one\n";
  obscura::ReturnParameters results;
  results.Set("mean", 0.5);
  results.Write(path.string());
  EXPECT_EQ(ReadText(path), "mean = 0.5\n");
  // Nothing but the file itself is left in the directory (the temporary was renamed).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  EXPECT_NE(fs::status(path).permissions() & fs::perms::others_read, fs::perms::none);
}

TEST(ReturnParameters, WriteFailureNamesTheFile)
{
  const std::string         path = (Scratch("WriteFailure") / "missing" / "results.txt").string();
  obscura::ReturnParameters results;
  results.Set("mean", 0.5);
  try
  {
    results.Write(path);
    FAIL() << "no error for a file in a missing directory";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
  }
}

// --- ProgressReporter -------------------------------------------------------------------------------------------

TEST(ProgressReporter, WritesExecutionModelLines)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.Start("Reading", "a<b>&c.nrrd");
  progress.Update(0.005); // below the first 1% step: nothing
  progress.Update(0.42);
  progress.End();
  const auto lines = Lines(out.str());
  ASSERT_EQ(lines.size(), 4u) << out.str();
  EXPECT_EQ(lines[0],
            "<filter-start><filter-name>Reading</filter-name><filter-comment>a&lt;b&gt;&amp;c.nrrd"
            "</filter-comment></filter-start>");
  EXPECT_EQ(lines[1], "<filter-progress>0.42</filter-progress>");
  EXPECT_EQ(lines[2], "<filter-progress>1.00</filter-progress>");
  EXPECT_TRUE(std::regex_match(
    lines[3],
    std::regex("<filter-end><filter-name>Reading</filter-name><filter-time>[0-9]+\\.[0-9]{6}</filter-time>"
               "</filter-end>")))
    << lines[3];
}

TEST(ProgressReporter, ClampsAndNeverGoesBack)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.Update(0.5); // no stage running: ignored
  progress.Start("Stage");
  for (const double f : { -1.0, 0.3, 0.2, 0.3, std::numeric_limits<double>::quiet_NaN(), 7.0, 0.9 })
  {
    progress.Update(f);
  }
  progress.End();
  progress.End(); // a second End has nothing to end
  const auto lines = Lines(out.str());
  ASSERT_EQ(lines.size(), 4u) << out.str();
  EXPECT_EQ(lines[1], "<filter-progress>0.30</filter-progress>");
  EXPECT_EQ(lines[2], "<filter-progress>1.00</filter-progress>");
}

TEST(ProgressReporter, IsRateLimitedAndThreadSafe)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.Start("Loop");
  constexpr int            steps = 100000;
  std::vector<std::thread> workers;
  for (int t = 0; t < 4; ++t)
  {
    workers.emplace_back([&progress, t] {
      for (int i = t; i < steps; i += 4)
      {
        progress.Update(static_cast<double>(i + 1) / steps);
      }
    });
  }
  for (auto & worker : workers)
  {
    worker.join();
  }
  progress.End();
  const auto lines = Lines(out.str());
  ASSERT_GE(lines.size(), 3u);
  EXPECT_LE(lines.size(), 102u); // start, at most 100 steps, end
  double           previous = 0.0;
  const std::regex value("<filter-progress>([01]\\.[0-9]{2})</filter-progress>");
  for (std::size_t i = 1; i + 1 < lines.size(); ++i)
  {
    std::smatch match;
    ASSERT_TRUE(std::regex_match(lines[i], match, value)) << lines[i];
    const double v = std::stod(match[1]);
    EXPECT_GT(v, previous);
    EXPECT_LE(v, 1.0);
    previous = v;
  }
  EXPECT_EQ(previous, 1.0);
}

TEST(ProgressReporter, RecordsStageTimesInOrder)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.Start("First");
  progress.Start("Second"); // ends First
  progress.End();
  const auto times = progress.StageTimes();
  ASSERT_EQ(times.size(), 2u);
  EXPECT_EQ(times[0].first, "First");
  EXPECT_EQ(times[1].first, "Second");
  EXPECT_GE(times[0].second, 0.0);
  EXPECT_GE(times[1].second, 0.0);
  EXPECT_NE(out.str().find("<filter-end><filter-name>First</filter-name>"), std::string::npos);
}

TEST(ProgressReporter, AbortEndsNothing)
{
  std::ostringstream        out;
  std::ostringstream        bar;
  obscura::ProgressReporter progress(out, &bar);
  progress.Start("Failing");
  progress.Update(0.5);
  progress.Abort();
  progress.Update(0.9); // after Abort nothing runs
  EXPECT_EQ(out.str().find("<filter-end>"), std::string::npos);
  EXPECT_EQ(Lines(out.str()).size(), 2u);
  EXPECT_TRUE(progress.StageTimes().empty());
  EXPECT_EQ(bar.str().back(), '\n') << "the bar's line stays open";
  EXPECT_NE(bar.str().find("Failing [####################....................] 50%"), std::string::npos) << bar.str();
}

TEST(ProgressReporter, ForwardsItkProgressIntoASubRange)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.Start("Filter");
  auto filter = itk::ShiftScaleImageFilter<obscura::VolumeType, obscura::VolumeType>::New();
  obscura::ObserveProgress(filter, progress, 0.5, 0.9);
  filter->UpdateProgress(0.5f);
  EXPECT_EQ(Lines(out.str()).back(), "<filter-progress>0.70</filter-progress>");
  filter->UpdateProgress(1.0f);
  EXPECT_EQ(Lines(out.str()).back(), "<filter-progress>0.90</filter-progress>");
}

// --- Module -----------------------------------------------------------------------------------------------------

TEST(ProgressReporter, MinimumIntervalKeepsEachStagesFirstAndLastLine)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.SetMinimumInterval(3600.0); // no second line within a stage in this test's lifetime
  for (const char * stage : { "One", "Two" })
  {
    progress.Start(stage);
    progress.Update(0.1);
    progress.Update(0.5);
    progress.Update(0.9);
  }
  progress.End();
  const std::vector<std::string> lines = Lines(out.str());
  ASSERT_EQ(lines.size(), 8u) << out.str();
  for (const std::size_t stage : { 0u, 4u })
  {
    EXPECT_EQ(lines[stage + 1], "<filter-progress>0.10</filter-progress>");
    EXPECT_EQ(lines[stage + 2], "<filter-progress>1.00</filter-progress>");
  }
  EXPECT_EQ(progress.StageTimes().size(), 2u);
}

TEST(ProgressReporter, NegativeIntervalIsNone)
{
  std::ostringstream        out;
  obscura::ProgressReporter progress(out);
  progress.SetMinimumInterval(-1.0);
  progress.Start("Work");
  progress.Update(0.1);
  progress.Update(0.2);
  EXPECT_EQ(Lines(out.str()).size(), 3u) << out.str();
}

TEST(ProgressReporter, TheBarIsOneLineErasedByFinish)
{
  std::ostringstream        bar;
  obscura::ProgressReporter progress(std::cout);
  progress.SetStreams(nullptr, &bar); // a person: no Execution-Model lines at all
  progress.Start("Reading");
  progress.Update(0.5);
  progress.Start("Statistics");
  progress.Finish();
  const std::string text = bar.str();
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  EXPECT_EQ(text.rfind("\rReading [" + std::string(40, '.') + "] 0%\033[K", 0), 0u) << text;
  EXPECT_NE(text.find("\rReading [####################....................] 50%\033[K"), std::string::npos);
  EXPECT_NE(text.find("\rStatistics [########################################] 100%\033[K"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 4), "\r\033[K") << "Finish() clears the line";
  EXPECT_EQ(progress.StageTimes().size(), 2u);
  const std::size_t length = text.size();
  progress.Finish(); // nothing drawn since: nothing to erase
  EXPECT_EQ(bar.str().size(), length);
}

TEST(ProgressReporter, NoStreamsStillRecordsTheStages)
{
  obscura::ProgressReporter progress(std::cout);
  progress.SetStreams(nullptr, nullptr);
  testing::internal::CaptureStdout();
  progress.Start("Work");
  progress.Update(0.5);
  progress.Finish();
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  ASSERT_EQ(progress.StageTimes().size(), 1u);
  EXPECT_EQ(progress.StageTimes()[0].first, "Work");
}

TEST(Module, XmlPrintsTheDescriptionBeforeAnyValidation)
{
  obscura::Module module("TestModule", kDescription);
  std::string     input;
  module.App().add_option("input", input)->required();
  bool            ran = false;
  const RunResult r = RunModule(module, { "--unknown", "--xml" }, [&](obscura::Module &) { ran = true; });
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, kDescription);
  EXPECT_EQ(r.err, "");
  EXPECT_FALSE(ran);
}

TEST(Module, EchoPrintsTheArgumentsWithoutRunning)
{
  obscura::Module module("TestModule", kDescription);
  std::string     input;
  module.App().add_option("input", input)->required();
  bool            ran = false;
  const RunResult r = RunModule(module, { "in.nrrd", "--echo" }, [&](obscura::Module &) { ran = true; });
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("in.nrrd"), std::string::npos) << r.out;
  EXPECT_FALSE(ran);
}

TEST(Module, UsageErrorsExitTwoWithOneLine)
{
  for (const std::vector<const char *> & args :
       std::vector<std::vector<const char *>>{ { "--bogus" }, {}, { "in", "--threads", "-1" }, { "in", "--threads" } })
  {
    obscura::Module module("TestModule", kDescription);
    std::string     input;
    module.App().add_option("input", input)->required();
    bool            ran = false;
    const RunResult r = RunModule(module, args, [&](obscura::Module &) { ran = true; });
    EXPECT_EQ(r.code, obscura::Module::ExitUsage);
    EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("TestModule: error: ", 0), 0u) << r.err;
    EXPECT_FALSE(ran);
  }
}

TEST(Module, EachErrorKindIsOneLineAndExitsOne)
{
  const std::vector<std::pair<std::function<void()>, std::string>> cases{
    { [] { throw obscura::Error("in.nrrd", "not a volume"); }, "in.nrrd: not a volume" },
    { [] { itkGenericExceptionMacro(<< "first line\nsecond line"); }, "first line second line" },
    { [] { throw std::runtime_error("plain"); }, "plain" },
    { [] { throw 42; }, "unknown error" },
  };
  for (const auto & [thrower, message] : cases)
  {
    obscura::Module module("TestModule", kDescription);
    const RunResult r = RunModule(module, {}, [&](obscura::Module &) { thrower(); });
    EXPECT_EQ(r.code, obscura::Module::ExitFailure);
    EXPECT_EQ(r.err, "TestModule: error: " + message + "\n");
  }
}

TEST(Module, ParseErrorFromTheBodyIsAUsageError)
{
  obscura::Module module("TestModule", kDescription);
  const RunResult r =
    RunModule(module, {}, [](obscura::Module &) { throw CLI::ValidationError("--size", "must be odd"); });
  EXPECT_EQ(r.code, obscura::Module::ExitUsage);
  EXPECT_EQ(Lines(r.err).size(), 1u);
}

TEST(Module, FailureRemovesTheOutputsThisRunCreated)
{
  const fs::path dir = Scratch("Cleanup");
  const fs::path created = dir / "created.nrrd";
  const fs::path untouched = dir / "untouched.nrrd";
  const fs::path returned = dir / "results.txt";
  std::ofstream(untouched) << "from an earlier run";
  obscura::Module   module("TestModule", kDescription);
  const std::string rp = returned.string();
  const RunResult   r = RunModule(module, { "--returnparameterfile", rp.c_str() }, [&](obscura::Module & m) {
    m.RegisterOutput(created.string());
    m.RegisterOutput(untouched.string());
    std::ofstream(created) << "partial";
    m.Results().Set("value", 1);
    throw obscura::Error("in.nrrd", "failed half way");
  });
  EXPECT_EQ(r.code, obscura::Module::ExitFailure);
  EXPECT_FALSE(fs::exists(created));
  EXPECT_EQ(ReadText(untouched), "from an earlier run");
  EXPECT_FALSE(fs::exists(returned)) << "return parameters written by a failed run";
}

TEST(Module, SuccessKeepsOutputsAndWritesTheReturnParameters)
{
  const fs::path    dir = Scratch("Success");
  const fs::path    output = dir / "out.nrrd";
  const std::string rp = (dir / "results.txt").string();
  obscura::Module   module("TestModule", kDescription);
  const RunResult   r = RunModule(
    module, { "--returnparameterfile", rp.c_str(), "--processinformationaddress", "0x1" }, [&](obscura::Module & m) {
      m.RegisterOutput(output.string());
      m.Progress().Start("Work");
      std::ofstream(output) << "data";
      m.Results().Set("answer", 42);
    });
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_TRUE(fs::exists(output));
  // The module's own results, then the thread count every run reports.
  EXPECT_EQ(ReadText(rp),
            "answer = 42\nthreads = " + std::to_string(itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads()) +
              "\n");
  // Run() ends the stage the body left running.
  EXPECT_NE(r.out.find("<filter-end><filter-name>Work</filter-name>"), std::string::npos) << r.out;
  ASSERT_EQ(module.Progress().StageTimes().size(), 1u);
}

TEST(Module, ASuccessfulRunPrintsItsResultsAfterTheProgress)
{
  obscura::Module module("TestModule", kDescription);
  const RunResult r = RunModule(module, {}, [&](obscura::Module & m) {
    m.Progress().Start("Work");
    m.Results().Set("answer", 42);
    m.Results().Set("size", std::vector<int>{ 4, 3, 2 });
  });
  EXPECT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_GE(lines.size(), 3u) << r.out;
  EXPECT_EQ(std::vector<std::string>(lines.end() - 3, lines.end()),
            (std::vector<std::string>{ "answer: 42",
                                       "size: 4,3,2",
                                       "threads: " +
                                         std::to_string(itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads()) }));
  EXPECT_EQ(lines[0].rfind("<filter-start><filter-name>Work</filter-name>", 0), 0u) << r.out;
}

TEST(Module, SetSummaryReplacesTheResultLines)
{
  obscura::Module module("TestModule", kDescription);
  const RunResult r = RunModule(module, {}, [&](obscura::Module & m) {
    m.Results().Set("answer", 42);
    m.SetSummary("Answer      42\n");
  });
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "Answer      42\n");
}

TEST(Module, AFailedRunPrintsNoResults)
{
  obscura::Module module("TestModule", kDescription);
  const RunResult r = RunModule(module, {}, [&](obscura::Module & m) {
    m.Results().Set("answer", 42);
    throw obscura::Error("input.nrrd", "unreadable");
  });
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out.find("answer"), std::string::npos) << r.out;
}

TEST(Module, ThreadsSetsItkGlobalDefault)
{
  const auto        previous = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  obscura::Module   module("TestModule", kDescription);
  itk::ThreadIdType seen = 0;
  const RunResult   r = RunModule(module, { "--threads", "3" }, [&](obscura::Module &) {
    seen = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  });
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(previous);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(seen, 3u);
}

// --- Module: the command line from the description ----------------------------------------------------------

/** A description with one parameter of each kind a module binds. */
constexpr const char * kParameters = R"xml(<?xml version="1.0"?>
<executable>
  <title>Test</title>
  <parameters>
    <label>Input/Output</label>
    <image>
      <name>inputVolume</name>
      <description><![CDATA[The volume.]]></description>
      <channel>input</channel>
      <index>0</index>
    </image>
    <image>
      <name>outputVolume</name>
      <channel>output</channel>
      <index>1</index>
    </image>
  </parameters>
  <parameters>
    <label>Settings</label>
    <integer>
      <name>radius</name>
      <longflag>radius</longflag>
      <description><![CDATA[Radius in voxels.]]></description>
      <default>10</default>
      <constraints>
        <minimum>0</minimum>
        <maximum>200</maximum>
        <step>1</step>
      </constraints>
    </integer>
    <double>
      <name>weight</name>
      <flag>w</flag>
      <longflag>--weight</longflag>
      <default>0.15</default>
    </double>
    <string-enumeration>
      <name>method</name>
      <longflag>method</longflag>
      <default>cdf</default>
      <element>cdf</element>
      <element>exact</element>
    </string-enumeration>
    <integer-enumeration>
      <name>viewpoints</name>
      <longflag>viewpoints</longflag>
      <default>42</default>
      <element>12</element>
      <element>42</element>
    </integer-enumeration>
    <boolean>
      <name>stipple</name>
      <longflag>stipple</longflag>
      <default>false</default>
    </boolean>
    <integer-vector>
      <name>size</name>
      <longflag>size</longflag>
      <default>512,256</default>
    </integer-vector>
    <point>
      <name>seed</name>
      <longflag>seed</longflag>
      <default></default>
    </point>
    <string>
      <name>label</name>
      <longflag>label</longflag>
      <default></default>
    </string>
  </parameters>
</executable>
)xml";

/** The variables a main binds to kParameters, bound in the description's order; the method as text, or to an enum
 * (TMethod with EnumNames). */
template <class TMethod = std::string>
struct BoundAs
{
  std::string         input, output, label = "before";
  TMethod             method{};
  unsigned int        radius = 0;
  double              weight = 0.0;
  int                 viewpoints = 0;
  bool                stipple = true;
  std::vector<int>    size;
  std::vector<double> seed{ 1.0 };

  explicit BoundAs(obscura::Module & module)
  {
    module.Bind("inputVolume", input);
    module.Bind("outputVolume", output);
    module.Bind("radius", radius);
    module.Bind("weight", weight);
    module.Bind("method", method);
    module.Bind("viewpoints", viewpoints);
    module.Bind("stipple", stipple);
    module.Bind("size", size);
    module.Bind("seed", seed)->expected(3);
    module.Bind("label", label);
  }
};
using Bound = BoundAs<>;

TEST(ModuleBind, WritesTheDescriptionsDefaults)
{
  obscura::Module module("TestModule", kParameters);
  const Bound     b(module);
  EXPECT_EQ(b.radius, 10u);
  EXPECT_EQ(b.weight, 0.15);
  EXPECT_EQ(b.method, "cdf");
  EXPECT_EQ(b.viewpoints, 42);
  EXPECT_FALSE(b.stipple);
  EXPECT_EQ(b.size, (std::vector<int>{ 512, 256 }));
  EXPECT_TRUE(b.seed.empty());
  EXPECT_EQ(b.label, "");
  EXPECT_TRUE(b.input.empty());
}

TEST(ModuleBind, ParsesTheCommandLineTheDescriptionDeclares)
{
  obscura::Module module("TestModule", kParameters);
  const Bound     b(module);
  bool            ran = false;
  const RunResult r = RunModule(module,
                                { "in.nrrd",
                                  "out.nrrd",
                                  "--radius",
                                  "3",
                                  "-w",
                                  "0.5",
                                  "--method",
                                  "exact",
                                  "--viewpoints",
                                  "12",
                                  "--stipple",
                                  "--size",
                                  "8,4",
                                  "--seed",
                                  "1,2,3",
                                  "--label",
                                  "a b" },
                                [&](obscura::Module &) { ran = true; });
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(ran);
  EXPECT_EQ(b.input, "in.nrrd");
  EXPECT_EQ(b.output, "out.nrrd");
  EXPECT_EQ(b.radius, 3u);
  EXPECT_EQ(b.weight, 0.5);
  EXPECT_EQ(b.method, "exact");
  EXPECT_EQ(b.viewpoints, 12);
  EXPECT_TRUE(b.stipple);
  EXPECT_EQ(b.size, (std::vector<int>{ 8, 4 }));
  EXPECT_EQ(b.seed, (std::vector<double>{ 1.0, 2.0, 3.0 }));
  EXPECT_EQ(b.label, "a b");
}

TEST(ModuleBind, RefusesWhatTheDescriptionRulesOut)
{
  for (const std::vector<const char *> & extra : std::vector<std::vector<const char *>>{
         { "--radius", "201" },
         { "--radius", "-1" },
         { "--method", "other" },
         { "--viewpoints", "13" },
         { "--size", "8" },
         { "--size", "8,4,2" },
         { "--seed", "1,2" },
         { "--weight", "heavy" },
       })
  {
    obscura::Module           module("TestModule", kParameters);
    const Bound               b(module);
    std::vector<const char *> args{ "in.nrrd", "out.nrrd" };
    args.insert(args.end(), extra.begin(), extra.end());
    bool            ran = false;
    const RunResult r = RunModule(module, args, [&](obscura::Module &) { ran = true; });
    EXPECT_EQ(r.code, obscura::Module::ExitUsage) << extra[0] << " " << extra[1];
    EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("TestModule: error: ", 0), 0u) << r.err;
    EXPECT_FALSE(ran);
  }
}

/** What kParameters' method names, as a main binds it: an enum with EnumNames. */
enum class TestMethod
{
  Cdf,
  Exact
};
/** An enum whose names are not kParameters' elements. */
enum class OtherMethod
{
  Cdf,
  Gaussian
};
} // namespace
namespace obscura
{
template <>
struct EnumNames<TestMethod>
{
  static constexpr EnumName<TestMethod> entries[] = { { TestMethod::Cdf, "cdf" }, { TestMethod::Exact, "exact" } };
};
template <>
struct EnumNames<OtherMethod>
{
  static constexpr EnumName<OtherMethod> entries[] = { { OtherMethod::Cdf, "cdf" },
                                                       { OtherMethod::Gaussian, "gaussian" } };
};
} // namespace obscura
namespace
{

TEST(ModuleBind, AStringEnumerationBindsToItsEnum)
{
  {
    obscura::Module           module("TestModule", kParameters);
    const BoundAs<TestMethod> b(module);
    EXPECT_EQ(b.method, TestMethod::Cdf); // the default, parsed at once
    const RunResult r = RunModule(module, { "in.nrrd", "out.nrrd", "--method", "exact" }, [](obscura::Module &) {});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(b.method, TestMethod::Exact);
  }
  // Another text: a usage error naming the parameter and every name, also for --echo (it parses before echoing).
  for (const std::vector<const char *> & extra :
       std::vector<std::vector<const char *>>{ { "--method", "gaussian" }, { "--method", "Exact", "--echo" } })
  {
    obscura::Module           module("TestModule", kParameters);
    const BoundAs<TestMethod> b(module);
    std::vector<const char *> args{ "in.nrrd", "out.nrrd" };
    args.insert(args.end(), extra.begin(), extra.end());
    bool            ran = false;
    const RunResult r = RunModule(module, args, [&](obscura::Module &) { ran = true; });
    EXPECT_EQ(r.code, obscura::Module::ExitUsage);
    EXPECT_EQ(r.err,
              std::string("TestModule: error: command line: --method must be cdf or exact, not '") + extra[1] + "'\n");
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(ran);
  }
}

TEST(ModuleBind, AStringEnumerationBoundToTextGivesTheSameError)
{
  obscura::Module module("TestModule", kParameters);
  const Bound     b(module);
  const RunResult r = RunModule(module, { "in.nrrd", "out.nrrd", "--method", "gaussian" }, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitUsage);
  EXPECT_EQ(r.err, "TestModule: error: command line: --method must be cdf or exact, not 'gaussian'\n");
}

TEST(ModuleBind, ElementsThatAreNotTheEnumsNamesAreAProgrammingError)
{
  obscura::Module            module("TestModule", kParameters);
  const BoundAs<OtherMethod> b(module);
  const RunResult            r = RunModule(module, { "in.nrrd", "out.nrrd" }, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitFailure);
  EXPECT_NE(r.err.find("programming error: the <element>s of method are not cdf or gaussian"), std::string::npos)
    << r.err;
}

TEST(ModuleBind, IndexedParametersAreRequired)
{
  obscura::Module module("TestModule", kParameters);
  const Bound     b(module);
  const RunResult r = RunModule(module, { "in.nrrd" }, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitUsage);
  EXPECT_NE(r.err.find("outputVolume"), std::string::npos) << r.err;
}

TEST(ModuleBind, HelpShowsTheDescriptionsGroupsAndTexts)
{
  obscura::Module module("TestModule", kParameters);
  const Bound     b(module);
  const RunResult r = RunModule(module, { "--help" }, [](obscura::Module &) {});
  EXPECT_EQ(r.code, 0);
  for (const char * text : { "Settings:", "--radius", "Radius in voxels.", "-w,--weight", "The volume.", "--xml" })
  {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << " in\n" << r.out;
  }
}

TEST(ModuleBind, AnIndexedParameterMayAlsoTakeItsNameAsALongFlag)
{
  obscura::Module     aliased("TestModule", kParameters);
  std::string         input, output, method, label;
  unsigned int        radius = 0;
  double              weight = 0.0;
  int                 viewpoints = 0;
  bool                stipple = false;
  std::vector<int>    size;
  std::vector<double> seed;
  aliased.Bind("inputVolume", input);
  aliased.Bind("outputVolume", output, obscura::Module::Alias::LongFlagByName)->required(false);
  aliased.Bind("radius", radius);
  aliased.Bind("weight", weight);
  aliased.Bind("method", method);
  aliased.Bind("viewpoints", viewpoints);
  aliased.Bind("stipple", stipple);
  aliased.Bind("size", size);
  aliased.Bind("seed", seed);
  aliased.Bind("label", label);
  const RunResult r = RunModule(aliased, { "in.nrrd", "--outputVolume", "out.nrrd" }, [](obscura::Module &) {});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(output, "out.nrrd");
}

/** Runs \p bind's bindings of kParameters and expects a programming error naming \p needle. */
void
ExpectProgrammingError(const std::function<void(obscura::Module &, Bound &)> & bind, const std::string & needle)
{
  obscura::Module module("TestModule", kParameters);
  Bound           b(module);
  bind(module, b);
  bool            ran = false;
  const RunResult r = RunModule(module, { "in.nrrd", "out.nrrd" }, [&](obscura::Module &) { ran = true; });
  EXPECT_EQ(r.code, obscura::Module::ExitFailure) << needle;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("TestModule: error: programming error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_FALSE(ran);
  // --xml still answers: a host can read the description of a broken module.
  EXPECT_EQ(RunModule(module, { "--xml" }, [](obscura::Module &) {}).code, 0);
}

TEST(ModuleBind, AnUndeclaredNameIsAProgrammingError)
{
  int other = 0;
  ExpectProgrammingError([&](obscura::Module & m, Bound &) { m.Bind("other", other)->check(CLI::PositiveNumber); },
                         "binds other, which TestModule.xml does not declare");
}

TEST(ModuleBind, BindingTwiceIsAProgrammingError)
{
  unsigned int again = 0;
  ExpectProgrammingError([&](obscura::Module & m, Bound &) { m.Bind("radius", again); }, "binds radius twice");
}

TEST(ModuleBind, AnUnboundParameterIsAProgrammingError)
{
  obscura::Module module("TestModule", kParameters);
  std::string     input, output;
  module.Bind("inputVolume", input);
  module.Bind("outputVolume", output);
  const RunResult r = RunModule(module, { "--help" }, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitFailure);
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  for (const char * name : { "radius", "weight", "method", "viewpoints", "stipple", "size", "seed", "label" })
  {
    EXPECT_NE(r.err.find("leaves " + std::string(name) + " of TestModule.xml unbound"), std::string::npos) << r.err;
  }
}

TEST(ModuleBind, AVariableOfAnotherTypeIsAProgrammingError)
{
  obscura::Module module("TestModule", kParameters);
  std::string     input, output, radius;
  module.Bind("inputVolume", input);
  module.Bind("outputVolume", output);
  module.Bind("radius", radius);
  const RunResult r = RunModule(module, {}, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitFailure);
  EXPECT_NE(r.err.find("binds the <integer> radius to a variable of another type"), std::string::npos) << r.err;
}

TEST(ModuleBind, PositionalsOutOfIndexOrderAreAProgrammingError)
{
  obscura::Module module("TestModule", kParameters);
  std::string     input, output;
  module.Bind("outputVolume", output);
  module.Bind("inputVolume", input);
  const RunResult r = RunModule(module, {}, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitFailure);
  EXPECT_NE(r.err.find("out of index order"), std::string::npos) << r.err;
}

TEST(ModuleBind, ADescriptionThatDoesNotParseIsAProgrammingError)
{
  obscura::Module module("TestModule", "<executable><parameters>");
  const RunResult r = RunModule(module, {}, [](obscura::Module &) {});
  EXPECT_EQ(r.code, obscura::Module::ExitFailure);
  EXPECT_NE(r.err.find("TestModule.xml does not parse"), std::string::npos) << r.err;
}

// --- Module: StageProgress --------------------------------------------------------------------------------------

std::vector<std::string>
StageNames(const obscura::ProgressReporter & progress)
{
  std::vector<std::string> names;
  for (const auto & [name, seconds] : progress.StageTimes())
  {
    names.push_back(name);
  }
  return names;
}

TEST(ModuleStageProgress, WithinStageStartsAStageWhenTheNameChanges)
{
  obscura::Module module("TestModule", kDescription);
  const RunResult r = RunModule(module, {}, [](obscura::Module & m) {
    m.Progress().SetMinimumInterval(0.0); // every step: these calls come microseconds apart
    const obscura::StageProgress progress = m.StageProgress();
    progress("read", 0.0);
    progress("compute", 0.25);
    progress("compute", 0.5);
    progress("write", 0.0);
  });
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(StageNames(module.Progress()), (std::vector<std::string>{ "read", "compute", "write" }));
  EXPECT_NE(r.out.find("<filter-progress>0.50</filter-progress>"), std::string::npos) << r.out;
}

TEST(ModuleStageProgress, OfTheRunStartsAStageEachCallAndShowsNoFraction)
{
  obscura::Module module("TestModule", kDescription);
  const RunResult r = RunModule(module, {}, [](obscura::Module & m) {
    const obscura::StageProgress progress = m.StageProgress(obscura::Module::ProgressFractions::OfTheRun);
    progress("read", 0.0);
    progress("compute", 0.5);
    progress("write", 0.9);
  });
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(StageNames(module.Progress()), (std::vector<std::string>{ "read", "compute", "write" }));
  EXPECT_EQ(r.out.find("<filter-progress>0.50</filter-progress>"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("<filter-progress>0.90</filter-progress>"), std::string::npos) << r.out;
}
} // namespace

// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraReturnParameters_h
#define obscuraReturnParameters_h
#include <iterator>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace obscura
{
/** \class ReturnParameters
 * \brief The simple results of a command-line module run (numbers, strings, vectors), written as the
 * Execution-Model return parameter file a host such as 3D Slicer reads back into its output parameters.
 *
 * The file holds one `name = value` line per parameter, in the order they were first set. Values are written so
 * a host parses them back exactly: integers in decimal, floating point with 17 significant digits (%.17g, which
 * round-trips every double), booleans as `true`/`false`, vectors (any container, itk::Size, itk::Vector,
 * itk::Point...) as comma-separated lists without spaces. Setting a name again replaces its value in place. */
class ReturnParameters
{
public:
  /** Sets \p name (letters, digits, '_') to \p value, formatted as described above. Throws obscura::Error for a
   * name that is not an identifier or a value holding a line break (it would corrupt the file). */
  template <typename T>
  void
  Set(const std::string & name, const T & value)
  {
    this->SetText(name, ToText(value));
  }

  /** The file's contents: every `name = value` line, each ending in '\n'. */
  std::string
  Format() const;
  /** The same values as a person reads them on a terminal: one `name: value` line each. */
  std::string
  Summary() const;

  /** Writes Format() to \p path atomically: a temporary file in the same directory, then a rename, so a reader
   * never sees a partial file. Throws obscura::Error naming the file when it cannot be written. */
  void
  Write(const std::string & path) const;

  /** One value as it is written to the file. */
  static std::string
  ToText(const std::string & value)
  {
    return value;
  }
  static std::string
  ToText(const char * value)
  {
    return value;
  }
  static std::string
  ToText(std::string_view value)
  {
    return std::string(value);
  }
  static std::string
  ToText(bool value)
  {
    return value ? "true" : "false";
  }
  static std::string
  ToText(double value);
  static std::string
  ToText(long long value);
  static std::string
  ToText(unsigned long long value);

  template <typename T>
  static std::enable_if_t<std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, std::string>
  ToText(T value)
  {
    if constexpr (std::is_floating_point_v<T>)
    {
      return ToText(static_cast<double>(value));
    }
    else if constexpr (std::is_signed_v<T>)
    {
      return ToText(static_cast<long long>(value));
    }
    else
    {
      return ToText(static_cast<unsigned long long>(value));
    }
  }

  /** Containers: the elements' texts joined by ','. */
  template <typename C, typename = decltype(std::begin(std::declval<const C &>()))>
  static std::string
  ToText(const C & values)
  {
    std::string  text;
    const char * separator = "";
    for (const auto & v : values)
    {
      text += separator + ToText(v);
      separator = ",";
    }
    return text;
  }

private:
  void
  SetText(const std::string & name, const std::string & value);
  /** One `name<separator>value` line per parameter. */
  std::string
  Lines(const char * separator) const;

  std::vector<std::pair<std::string, std::string>> m_Lines;
};
} // namespace obscura
#endif

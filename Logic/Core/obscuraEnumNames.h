// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEnumNames_h
#define obscuraEnumNames_h
/** \file
 * \brief The names of an option's values, defined once beside its enum and used wherever text enters or leaves:
 * JSON scenes and sessions, command lines (and the `<element>`s of a `<string-enumeration>`), VTK properties, reports.
 *
 * An enum opts in with a specialisation of EnumNames in namespace obscura:
 * \code
 * template <>
 * struct EnumNames<RenderSettings::Blend>
 * {
 *   static constexpr EnumName<RenderSettings::Blend> entries[] = { { RenderSettings::Blend::Composite, "composite" },
 *                                                                  { RenderSettings::Blend::Mip, "mip" } };
 * };
 * \endcode
 * ParseEnum() is then the one place a text becomes that enum, NameOf() the one place it becomes text again. */
#include "obscuraError.h"

#include <cstddef>
#include <string>
#include <vector>

namespace obscura
{
/** One value of an enum and the name it has in files and on command lines. */
template <class E>
struct EnumName
{
  E            value;
  const char * name;
};

/** Specialised for every enum that is an option (see the file comment); `entries` lists every value once. */
template <class E>
struct EnumNames;

/** Every name of `E`, in the order of its entries. */
template <class E>
std::vector<std::string>
NamesOf()
{
  std::vector<std::string> names;
  for (const EnumName<E> & e : EnumNames<E>::entries)
    names.emplace_back(e.name);
  return names;
}

/** "a, b or c": names for a message. */
inline std::string
ListOfNames(const std::vector<std::string> & names)
{
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return text;
}

/** "a, b or c": the names of `E` for a message. */
template <class E>
std::string
ListOfNames()
{
  return ListOfNames(NamesOf<E>());
}

/** The error of a text that is none of `names`: "<subject>: <option> must be a, b or c, not '<text>'". */
inline Error
NotOneOf(const std::string & subject, const std::string & option, const std::vector<std::string> & names,
         const std::string & text)
{
  return Error(subject, option + " must be " + ListOfNames(names) + ", not '" + text + "'");
}

/** The value named `text`; throws obscura::Error "<subject>: <option> must be a, b or c, not '<text>'" otherwise. */
template <class E>
E
ParseEnum(const std::string & text, const std::string & subject, const std::string & option)
{
  for (const EnumName<E> & e : EnumNames<E>::entries)
    if (text == e.name)
      return e.value;
  throw NotOneOf(subject, option, NamesOf<E>(), text);
}

/** The name of `value` (every value has one: EnumNames lists them all). */
template <class E>
const char *
NameOf(E value)
{
  for (const EnumName<E> & e : EnumNames<E>::entries)
    if (e.value == value)
      return e.name;
  return "?";
}
} // namespace obscura
#endif

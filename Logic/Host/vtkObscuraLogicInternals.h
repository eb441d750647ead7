// SPDX-License-Identifier: BSD-3-Clause
#ifndef vtkObscuraLogicInternals_h
#define vtkObscuraLogicInternals_h
/** \file
 * \brief What vtkObscuraLogic's two source files share (not installed): its inputs and results (Internals) and the
 * helpers that turn its int properties into options and its results into tables.
 * \sa vtkObscuraLogic */
#include "vtkObscuraLogic.h"
#include "obscuraClassification.h"
#include "obscuraEnumNames.h"
#include "obscuraError.h"
#include "obscuraImageTypes.h"
#include "obscuraInputs.h"
#include "obscuraTransferFunction.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannelLogic.h"
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkPlane.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTransform.h>
#include <vtkVolumeProperty.h>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <vector>

struct vtkObscuraLogic::Internals
{
  obscura::VolumeType::Pointer     volume;
  obscura::LabelMapType::Pointer   labels;
  std::vector<unsigned short>      selection;
  obscura::TransferFunction        transferFunction; ///< MR-Brain, set by the constructor
  std::string                      transferFunctionName = "MR-Brain";
  obscura::Classification          classes;
  bool                             classesValid = false;
  std::map<unsigned short, double> segmentImportance;
  std::optional<double>            contextImportance;
  std::string                      lastError;

  // The results, owned here; the methods hand out borrowed pointers (as a vtkAlgorithm's outputs).
  mutable vtkSmartPointer<vtkVolumeProperty> volumeProperty;
  vtkSmartPointer<vtkImageData>      ambientOcclusion, focusContextOpacity, volumetricAO, aoGradient, spatialImportance;
  vtkSmartPointer<vtkImageData>      saliencyOpacity, importanceOpacity;
  vtkSmartPointer<vtkTable>          viewpointMeasures;
  vtkSmartPointer<vtkPolyData>       viewpointSphere;
  vtkSmartPointer<vtkImageData>      obscurance, colorBleeding, saliency;
  vtkSmartPointer<vtkVolumeProperty> designedProperty;
  vtkSmartPointer<vtkImageData>      augmentedVolume;
  vtkSmartPointer<vtkTable>          designHistory;
  vtkSmartPointer<vtkTable>          slabs, entropyRates;
  std::vector<vtkSmartPointer<vtkPlane>>     planes;
  std::vector<vtkSmartPointer<vtkTransform>> transforms;
  vtkSmartPointer<vtkPolyData>               planesPolyData;

  void
  RequireVolume(const char * what) const
  {
    if (!this->volume)
      throw obscura::Error("vtkObscuraLogic", std::string("set a volume before ") + what);
  }
  const obscura::Classification &
  Classification()
  {
    this->RequireVolume("classifying");
    if (!this->classesValid)
    {
      this->classes =
        obscura::ClassifyVolume(this->transferFunction, this->volume, this->transferFunctionName, "volume");
      this->classesValid = true;
    }
    return this->classes;
  }
};

namespace obscura::host
{
/** The value of `E` an int property holds; obscura::Error naming the property for an int that is none. */
template <class E>
E
OptionOf(int value, const char * property)
{
  for (const obscura::EnumName<E> & e : obscura::EnumNames<E>::entries)
    if (static_cast<int>(e.value) == value)
      return e.value;
  throw obscura::Error(property, std::to_string(value) + " is none of " + obscura::ListOfNames<E>());
}

/** obscura::Error naming \a option unless \a count is a viewpoint sphere's size. */
inline void
RequireSphere(int count, const char * option)
{
  if (!obscura::ViewpointSphere::IsValidCount(count))
    throw obscura::Error(option, std::to_string(count) + " is not one of 12, 42, 162, 642, 2562");
}

/** The visibility channel on the sphere of \a viewpoints directions. */
inline obscura::VisibilityChannelSettings
ChannelSettings(int viewpoints, double raySpacing, double sampleDistance)
{
  RequireSphere(viewpoints, "Viewpoints");
  const obscura::ViewpointSphere     sphere(viewpoints);
  obscura::VisibilityChannelSettings s;
  for (int v = 0; v < sphere.Size(); ++v)
    s.directions.push_back(sphere.Direction(v));
  s.raySpacing = raySpacing;
  s.sampleDistance = sampleDistance;
  return s;
}

/** A table of double columns with these names. */
inline vtkSmartPointer<vtkTable>
NewTable(std::initializer_list<const char *> names)
{
  auto table = vtkSmartPointer<vtkTable>::New();
  for (const char * name : names)
  {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    table->AddColumn(a);
  }
  return table;
}

/** Item \a index of a list of results; nullptr outside it. */
template <class T>
T *
ItemAt(const std::vector<vtkSmartPointer<T>> & items, int index)
{
  return index >= 0 && index < static_cast<int>(items.size()) ? items[index].GetPointer() : nullptr;
}

/** Appends one row of numbers, column by column. */
inline void
AppendRow(vtkTable * table, std::initializer_list<double> row)
{
  int c = 0;
  for (double v : row)
    vtkDoubleArray::SafeDownCast(table->GetColumn(c++))->InsertNextValue(v);
}
} // namespace obscura::host
#endif

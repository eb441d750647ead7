// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSceneRun_h
#define obscuraSceneRun_h
#include "obscuraScene.h"
#include "obscuraClassification.h"
#include "obscuraFilterDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"
#include <cstdint>
#include <memory>
#include <vector>

namespace obscura
{
/** What a scene run reads and derives, stage by stage (RunScene). */
struct SceneData
{
  VolumeType::Pointer               volume;
  Classification                    classification;
  LabelMapType::Pointer             labels;
  LabelTable                        table;
  std::vector<unsigned short>       selection;
  std::vector<std::uint8_t>         slots;   ///< the slot map, one byte per voxel
  std::vector<Classification>       perSlot; ///< with a slot map: each slot's classification of the plain volume
  std::shared_ptr<const Background> background;
  VolumeType::Pointer               ambient, gradientMagnitude, opacityModulation, importance, saliency;
  GradientImageType::Pointer        gradient;
};

class SceneRun;

/** \brief The stages of a scene (SceneStageGraph), their bodies the members of `run` when given. */
StageGraph<SceneArtefact>
DeclareSceneStages(const Scene & scene, bool transferFunctionUsesGradient, SceneRun * run);

/** \class SceneRun
 * \brief One scene run: its graph (DeclareSceneStages), the runner that reports it, and what the stages derive;
 * each stage's body is one member function.
 * \sa RunScene */
class SceneRun
{
public:
  /** `shade`: the scene's shading resolved against the transfer function's flag. */
  SceneRun(const Scene & scene, const TransferFunction & tf, bool shade, const DeviceChoice & device,
           SceneCache * cache, SceneReport & report, const StageProgress & progress);

  /** Runs the graph's planned stages in order. */
  void
  Run()
  {
    m_Graph.Run(m_Run);
  }
  StageRunner &
  Stages()
  {
    return m_Run;
  }
  const glm::dvec3 &
  ViewDirection() const
  {
    return m_ViewDirection;
  }

  void
  ReadVolume();
  void
  Classify();
  void
  ReadMask();
  void
  ReadSlotMap();
  void
  DetectBackground();
  void
  ReadAmbient();
  void
  ReadOpacityModulation();
  void
  ReadImportance();
  void
  ReadSaliency();
  void
  Gradient();
  void
  GradientMagnitude();
  void
  BestView();
  void
  Visibility();
  void
  Render();
  void
  WriteSphere();

private:
  /** The caller's volume read from `path`, or null. */
  VolumeType::Pointer
  Cached(const std::string & path) const;
  /** The volume at `path` (the cache's when it holds it), which must lie on the scene volume's grid. */
  VolumeType::Pointer
  ReadOnGrid(const std::string & path) const;

  const Scene &             m_Scene;
  const TransferFunction &  m_TransferFunction;
  const bool                m_Shade;
  const DeviceChoice        m_Device;
  SceneCache * const        m_Cache;
  StageGraph<SceneArtefact> m_Graph;
  StageRunner               m_Run;
  SceneData                 m_Data;
  DeviceKeep                m_KeptVolume; // m_Data.volume on the device for every stage
  glm::dvec3                m_ViewDirection{ 0.0 };
};

/** The render stage: every effect of the scene on the renderer, then the image, its measures and the turntable.
 * `shade`: the scene's shading resolved against the transfer function's flag. */
void
RenderSceneImage(const Scene & s, const SceneData & d, const TransferFunction & tf, bool shade,
                 const glm::dvec3 & viewDirection, const DeviceChoice & device, StageRunner & run);
} // namespace obscura
#endif

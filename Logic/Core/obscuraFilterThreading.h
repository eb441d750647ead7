// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFilterThreading_h
#define obscuraFilterThreading_h
/** \file
 * \brief How Obscura's ITK filters and the engines they call run their parallel loops: on the filter's
 * multi-threader with the filter's number of work units, reporting progress to the filter and stopped by its
 * AbortGenerateData, as ITK's own filters are.
 *
 * ITK 5.2's threaders do half of this when given the filter (MultiThreaderBase::ParallelizeArray's last argument):
 * they report 0 to 1 over the loop as its work units complete, and as they report they throw itk::ProcessAborted
 * when the filter's AbortGenerateData is set (the pool threader checks on the calling thread once its own work unit
 * is done; the other work units are already queued and finish, so a loop stops at its end). They do not take the
 * filter's number of work units (ProcessObject::SetNumberOfWorkUnits only stores it; ImageSource copies it to the
 * threader before its own loop), and a filter made of several loops would report 0 to 1 once per loop. Here every
 * loop sets the threader's work units from the filter it is given, checks the abort once more after the loop (so a
 * filter never starts its next loop), and a filter of several loops gives each one a ProgressShare of its progress. */
#include "itkMultiThreaderBase.h"
#include "itkProcessObject.h"
#include <string>
#include <utility>

namespace obscura
{
/** \class ProgressShare
 * \brief The share [start, end] of a filter's progress, as a process object to hand a parallel loop or an engine.
 *
 * Its progress p in [0, 1] is reported to the filter as start + p (end - start); when the filter's
 * AbortGenerateData is on after that report (an observer of the filter's progress aborted it), the share's is set
 * too, so that ITK's threader stops the loop (ITK's own ProgressTransformer maps progress but not the abort). It
 * lends the filter's multi-threader and number of work units, so an engine given a share runs on the filter's
 * threads. Shares nest: a share of a share is a share of the filter. */
class ProgressShare : public itk::ProcessObject
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ProgressShare);

  using Self = ProgressShare;
  using Superclass = itk::ProcessObject;
  using Pointer = itk::SmartPointer<Self>;
  using ConstPointer = itk::SmartPointer<const Self>;

  itkTypeMacro(ProgressShare, ProcessObject);

  /** The share [start, end] of \p filter's progress; nullptr when \p filter is nullptr (nothing to report to). */
  static Pointer
  New(itk::ProcessObject * filter, float start, float end)
  {
    if (!filter)
      return nullptr;
    Pointer share = new Self;
    share->UnRegister();
    share->m_Filter = filter;
    share->m_Start = start;
    share->m_End = end;
    share->SetMultiThreader(filter->GetMultiThreader());
    share->SetNumberOfWorkUnits(filter->GetNumberOfWorkUnits());
    share->AddObserver(itk::ProgressEvent(),
                       [self = share.GetPointer()](const itk::EventObject &) { self->Forward(); });
    return share;
  }

  /** A process object that only lends \p threader, with its number of work units, to loops and engines: for callers
   * outside a filter (benchmarks) that choose the threads; it reports to nobody. */
  static Pointer
  ForThreader(itk::MultiThreaderBase * threader)
  {
    Pointer lender = new Self;
    lender->UnRegister();
    lender->SetMultiThreader(threader);
    lender->SetNumberOfWorkUnits(threader->GetNumberOfWorkUnits());
    return lender;
  }

  /** The filter whose progress this is a share of (through any enclosing shares). */
  itk::ProcessObject *
  GetFilter() const
  {
    const auto * outer = dynamic_cast<const Self *>(m_Filter);
    return outer ? outer->GetFilter() : m_Filter;
  }

protected:
  ProgressShare() = default;
  ~ProgressShare() override = default;
  void
  PrintSelf(std::ostream & os, itk::Indent indent) const override
  {
    Superclass::PrintSelf(os, indent);
    os << indent << "Share: [" << m_Start << ", " << m_End << "] of "
       << (m_Filter ? m_Filter->GetNameOfClass() : "none") << std::endl;
  }

private:
  void
  Forward()
  {
    m_Filter->UpdateProgress(m_Start + this->GetProgress() * (m_End - m_Start));
    this->SetAbortGenerateData(m_Filter->GetAbortGenerateData());
  }

  itk::ProcessObject * m_Filter{ nullptr };
  float                m_Start{ 0.0f };
  float                m_End{ 1.0f };
};

/** The multi-threader a loop for \p filter runs on: the filter's, set to the filter's number of work units; for no
 * filter, a new one with ITK's global defaults. \p workUnits > 0 sets that many work units instead (ITK clamps
 * it). */
inline itk::MultiThreaderBase::Pointer
FilterThreader(const itk::ProcessObject * filter, itk::ThreadIdType workUnits = 0)
{
  itk::MultiThreaderBase::Pointer threader =
    filter ? itk::MultiThreaderBase::Pointer(filter->GetMultiThreader()) : itk::MultiThreaderBase::New();
  if (workUnits > 0)
    threader->SetNumberOfWorkUnits(workUnits);
  else if (filter)
    threader->SetNumberOfWorkUnits(filter->GetNumberOfWorkUnits());
  return threader;
}

/** Throws itk::ProcessAborted, as ITK's progress reporters do, when \p filter (or the filter it is a share of) has
 * AbortGenerateData on. */
inline void
CheckAbort(const itk::ProcessObject * filter)
{
  if (const auto * share = dynamic_cast<const ProgressShare *>(filter))
    filter = share->GetFilter();
  if (filter && filter->GetAbortGenerateData())
  {
    itk::ProcessAborted e(__FILE__, __LINE__);
    e.SetDescription(std::string("Object ") + filter->GetNameOfClass() + ": AbortGenerateDataOn");
    throw e;
  }
}

/** fn(i) for i in [first, last) in parallel for \p filter (see FilterThreader): its progress runs from 0 to 1 over
 * the loop (give a ProgressShare for a part of a filter), and the loop stops with itk::ProcessAborted when its
 * AbortGenerateData is set: between work units by ITK's threader, after the loop here (a loop of one index, or a
 * threader told not to report progress, has no check of its own). With no filter, threads only. The partition into
 * work units is the threader's (or \p workUnits of equal ranges, see FilterThreader): callers keep every index's
 * result independent of it. */
template <class F>
void
ParallelizeArray(itk::ProcessObject * filter, itk::SizeValueType first, itk::SizeValueType last, F && fn,
                 itk::ThreadIdType workUnits = 0)
{
  try
  {
    FilterThreader(filter, workUnits)->ParallelizeArray(first, last, std::forward<F>(fn), filter);
  }
  catch (const itk::ProcessAborted &)
  {
    CheckAbort(filter); // the same exception, named after the filter rather than a share of it
    throw;
  }
  if (filter)
  {
    CheckAbort(filter);
    if (filter->GetProgress() < 1.0f)
      filter->UpdateProgress(1.0f); // the loop is done, also when it had one index (the threader reports none then)
  }
}
} // namespace obscura
#endif

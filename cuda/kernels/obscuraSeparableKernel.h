// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparableKernel_h
#define obscuraSeparableKernel_h
/** \file
 * \brief The separable filters' passes, the one source of the CPU and the GPU: the clamped Gaussian
 * (ClampedGaussianImageFilter, SpatialImportanceImageFilter; obscuraGaussianKernel.h), the van Herk / Gil-Werman box
 * minimum and maximum (BoxMinimumMaximumImageFilter; obscuraBoxMinMaxKernel.h) and the shifted box moments
 * (BoxMeanVarianceImageFilter; obscuraBoxMomentsKernel.h), on what they share (obscuraSeparableLines.h).
 *
 * The filters run these kernels on their threads (obscura::ThreaderExecutor, kLanes neighbouring threads at once
 * where a kernel offers Lanes) and on a GPU (one thread at a time); every executor gives the same bits. */
#include "obscuraBoxMinMaxKernel.h"
#include "obscuraBoxMomentsKernel.h"
#include "obscuraGaussianKernel.h"
#endif

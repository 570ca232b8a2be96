// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkLightDiffusionPieces
 * @brief   One rank's share of a distributed vtkLightDiffusion run: its local box as an image,
 *          the input arrays over that box, and every seed.
 *
 * A distributed rank solves on its local box: the points it owns and the ghost layers around
 * them (ld::Partition). The pipeline gives it its own piece only, so the arrays that the medium
 * and the initial fluence are built from are exchanged with the points' owners, and the seeds,
 * which the pipeline may have split among the ranks, are concatenated (or taken once, when every
 * rank holds the same ones). Each step is a collective that every rank reaches, a rank that owns
 * no point included: it works on a one-point stand-in with zero values, so that no rank waits
 * for it. Errors are reported on the filter that uses this class.
 */
#ifndef vtkLightDiffusionPieces_h
#define vtkLightDiffusionPieces_h

#include "vtkSmartPointer.h"

class vtkDataArray;
class vtkImageData;
class vtkLightDiffusionHalo;
class vtkMultiProcessController;
class vtkObject;
class vtkPointSet;
class vtkPolyData;

class vtkLightDiffusionPieces
{
public:
  /**
   * Gathers every rank's extent of `input` and computes the partition of `whole` (the whole
   * extent) into `halo`. Returns false, after reporting on `filter`, when the pieces overlap or
   * leave holes; sets `replicated` when every rank holds the whole grid (nothing to distribute).
   */
  static bool Split(vtkObject* filter, vtkMultiProcessController* controller,
    vtkLightDiffusionHalo* halo, vtkImageData* input, const int whole[6], int ghostLayers,
    bool& replicated);

  /**
   * After Split (tiled): builds the local image over this rank's local box, fills it with the
   * input arrays `arrays[i]` for the indices `used[i]` (exchanged with their owners), and
   * gathers every rank's `seeds`. Returns false on every rank, after reporting on `filter`, when
   * a used array is missing or not a single-component point array on some rank.
   */
  bool Gather(vtkObject* filter, vtkMultiProcessController* controller, vtkLightDiffusionHalo* halo,
    vtkImageData* input, const int whole[6], vtkDataArray* const arrays[4], const bool used[4],
    vtkPointSet* seeds);

  vtkImageData* GetImage() const;
  /// The exchanged input array `index` over the local box (null when unused).
  vtkDataArray* GetArray(int index) const { return this->Arrays[index]; }
  /// Every rank's seeds, the same on all ranks.
  vtkPointSet* GetSeeds() const;
  /// This rank owns no point (its image is the one-point stand-in).
  bool IsIdle() const { return this->Idle; }

private:
  bool ExchangeArray(vtkObject* filter, vtkLightDiffusionHalo* halo, vtkImageData* input,
    vtkDataArray* array, int index);
  void GatherSeeds(vtkMultiProcessController* controller, int ranks, vtkPointSet* seeds);

  vtkSmartPointer<vtkImageData> Image;
  vtkDataArray* Arrays[4] = { nullptr, nullptr, nullptr, nullptr }; // held by Image
  vtkSmartPointer<vtkPolyData> Seeds;
  bool Idle = false;
};

#endif

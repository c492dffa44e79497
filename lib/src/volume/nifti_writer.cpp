// VolumeData::writeNifti: the voxels as a NIfTI-1 float32 file through the nifti2 library, with
// the volume's voxel size as pixdim and its placement (fileFrame) as the sform.
#include <nifti2_io.h>

#include <cstring>
#include <filesystem>
#include <memory>

#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo {

namespace {

struct NiftiFree {
  void operator()(nifti_image* p) const { nifti_image_free(p); }
};

// The placement a written file carries: the file's own where it is affine, else the voxel size.
Affine3 placementOf(const VolumeData& v) {
  try {
    return v.fileFrame();
  } catch (const Error&) {
    return Affine3::scaling(v.voxelSize());
  }
}

}  // namespace

void VolumeData::writeNifti(const std::string& path) const {
  const std::string name = std::filesystem::path(path).filename().string();
  const bool gz = name.size() > 7 && name.ends_with(".nii.gz");
  if (!gz && !name.ends_with(".nii"))
    throw Error(FileLoc{path}, "a NIfTI file name ends with .nii or .nii.gz");
  const std::array<std::int64_t, 3> n = dims();
  const std::vector<float> voxels = dense();
  const Vec3d s = voxelSize();
  const Affine3 frame = placementOf(*this);
  writeFileViaTemporary(path, [&](const std::string& tmp) {
    const std::int64_t shape[8] = {3, n[0], n[1], n[2], 1, 1, 1, 1};
    const std::unique_ptr<nifti_image, NiftiFree> nim(
        nifti_make_new_nim(shape, NIFTI_TYPE_FLOAT32, 1));
    if (!nim) throw Error(FileLoc{path}, "nifti2: cannot make the image");
    std::memcpy(nim->data, voxels.data(), voxels.size() * sizeof(float));
    nim->pixdim[1] = nim->dx = s.x;
    nim->pixdim[2] = nim->dy = s.y;
    nim->pixdim[3] = nim->dz = s.z;
    nim->qform_code = NIFTI_XFORM_UNKNOWN;
    nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        nim->sto_xyz.m[r][c] = frame.linear(r, c);
      nim->sto_xyz.m[r][3] = frame.offset()[r];
    }
    nim->sto_xyz.m[3][0] = nim->sto_xyz.m[3][1] = nim->sto_xyz.m[3][2] = 0;
    nim->sto_xyz.m[3][3] = 1;
    nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
    if (nifti_set_filenames(nim.get(), tmp.c_str(), 0, 1) != 0)
      throw Error(FileLoc{path}, "nifti2: cannot name the file");
    nifti_set_debug_level(0);
    nifti_image_write(nim.get());
    std::error_code ec;
    if (std::filesystem::file_size(tmp, ec) < 348 || ec)
      throw Error(FileLoc{path}, "nifti2: writing the file failed");
  });
}

}  // namespace pbvo

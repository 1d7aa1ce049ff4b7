#!/usr/bin/python3
"""make_dicom.py OUT_DIR [NX NY NZ] — test data for rtrt's DICOM reader (test_medical's
"dicom" case), made with pydicom from a known volume:

  OUT_DIR/series/      one CT slice a file, in shuffled order under shuffled
                       names, Instance Numbers running against the position,
                       Rescale Slope 2 / Intercept -1024, an oblique and
                       flipped orientation (rows along (0.6, 0.8, 0), columns
                       along (0, 0, -1): the slice normal is (-0.8, 0.6, 0))
  OUT_DIR/multi.dcm    the same volume as one multi-frame file
  OUT_DIR/expected.raw the stored int16 voxels in the order rtrt must give
                       them (x fastest, slices by position along the normal)
  OUT_DIR/same.nrrd    the same stored voxels as a NRRD in LPS space with the
                       equivalent space directions and origin (no rescale)
  OUT_DIR/bad/         malformed inputs: a truncated slice, two slices at
                       one position, mismatched slice sizes

Every number in the geometry is exact in binary (spacings 0.5 and 0.25,
slice step (-1, 0.75, 0)), so the matrix rtrt derives from the DICOM tags
and the one it reads from the NRRD are the same doubles, and the renders of
the two can be compared byte for byte. With NX NY NZ (the README's load
figure) only the series is written, at that size."""
import os
import random
import sys

import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

NX, NY, NZ = 14, 12, 9
ROW = (0.6, 0.8, 0.0)      # direction of increasing column index (x)
COL = (0.0, 0.0, -1.0)     # direction of increasing row index (y)
DX, DY = 0.5, 0.25         # column spacing (x), row spacing (y)
STEP = (-1.0, 0.75, 0.0)   # slice k sits at ORIGIN + k * STEP (= 1.25 mm along the normal)
ORIGIN = (10.5, -20.25, 30.0)
SLOPE, INTERCEPT = 2, -1024
CT = "1.2.840.10008.5.1.4.1.1.2"


def volume():
    z, y, x = np.mgrid[0:NZ, 0:NY, 0:NX].astype(np.float64)
    blob = 900 * np.exp(-(((x - 6.2) / 3.5) ** 2 + ((y - 5.1) / 3.0) ** 2 + ((z - 3.7) / 2.5) ** 2))
    return (np.round(blob) + (x + 2 * y + 3 * z) % 7 - 3).astype(np.int16)  # a little texture, some negatives


def dataset(path, pixels, k, frames=1, rows=NY, cols=NX):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CT
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = FileDataset(path, {}, file_meta=meta, preamble=b"\0" * 128)
    ds.is_little_endian = True
    ds.is_implicit_VR = False
    ds.SOPClassUID = CT
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.PatientName = "rtrt^test"
    ds.StudyInstanceUID = "1.2.3.4"
    ds.SeriesInstanceUID = "1.2.3.4.5"
    ds.InstanceNumber = NZ - k  # against the position: sorting must not use it
    ds.ImagePositionPatient = [repr(ORIGIN[i] + k * STEP[i]) for i in range(3)]
    ds.ImageOrientationPatient = [repr(v) for v in ROW + COL]
    ds.PixelSpacing = [repr(DY), repr(DX)]  # row spacing, column spacing
    ds.SliceThickness = "1.25"
    ds.RescaleSlope = str(SLOPE)
    ds.RescaleIntercept = str(INTERCEPT)
    ds.Rows, ds.Columns = rows, cols
    if frames > 1:
        ds.NumberOfFrames = frames
        ds.SpacingBetweenSlices = "1.25"
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1
    ds.PixelData = np.ascontiguousarray(pixels, dtype="<i2").tobytes()
    return ds


def main(out):
    vol = volume()
    os.makedirs(os.path.join(out, "series"), exist_ok=True)
    os.makedirs(os.path.join(out, "bad"), exist_ok=True)
    rng = random.Random(14)
    order = list(range(NZ))
    rng.shuffle(order)
    for n, k in enumerate(order):  # file n holds slice k: names say nothing about the order
        p = os.path.join(out, "series", "IM%04d" % (rng.randrange(10000) * 16 + n))
        dataset(p, vol[k], k).save_as(p, write_like_original=False)
    with open(os.path.join(out, "series", "README.txt"), "w") as f:
        f.write("not a DICOM file: the reader passes over it\n")
    p = os.path.join(out, "multi.dcm")
    dataset(p, vol, 0, frames=NZ).save_as(p, write_like_original=False)
    vol.astype("<i2").tofile(os.path.join(out, "expected.raw"))
    # the equivalent NRRD: columns of the voxel-to-world matrix, LPS
    d0 = tuple(r * DX for r in ROW)
    d1 = tuple(c * DY for c in COL)
    vec = lambda v: "(" + ",".join(repr(float(x)) for x in v) + ")"
    hdr = ("NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: %d %d %d\n"
           "space directions: %s %s %s\nspace origin: %s\nendian: little\nencoding: raw\n\n"
           % (NX, NY, NZ, vec(d0), vec(d1), vec(STEP), vec(ORIGIN)))
    with open(os.path.join(out, "same.nrrd"), "wb") as f:
        f.write(hdr.encode() + vol.astype("<i2").tobytes())
    # malformed: a truncated slice; two slices at one place; a slice of another size
    for name in ("trunc", "dup", "size"):
        os.makedirs(os.path.join(out, "bad", name), exist_ok=True)
        for k in range(3):
            p = os.path.join(out, "bad", name, "s%d.dcm" % k)
            kk = 0 if (name == "dup" and k == 2) else k
            if name == "size" and k == 1:
                dataset(p, vol[kk][:, :NX - 2], kk, cols=NX - 2).save_as(p, write_like_original=False)
            else:
                dataset(p, vol[kk], kk).save_as(p, write_like_original=False)
    t = os.path.join(out, "bad", "trunc", "s1.dcm")
    data = open(t, "rb").read()
    open(t, "wb").write(data[: len(data) - 100])
    with open(os.path.join(out, "bad", "junk.dcm"), "wb") as f:
        f.write(b"\0" * 128 + b"DICM" + b"\xff" * 40)


if __name__ == "__main__":
    if len(sys.argv) == 5:
        NX, NY, NZ = (int(a) for a in sys.argv[2:5])
        vol = volume()
        os.makedirs(os.path.join(sys.argv[1], "series"), exist_ok=True)
        for k in range(NZ):
            p = os.path.join(sys.argv[1], "series", "IM%05d" % ((k * 7919) % 100003))
            dataset(p, vol[k], k, rows=NY, cols=NX).save_as(p, write_like_original=False)
    else:
        main(sys.argv[1])

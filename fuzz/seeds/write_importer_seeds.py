#!/usr/bin/python3
"""Writes the importer targets' seed files, fuzz/seeds/KIND/ (the SEEDS word of each
import_* line in fuzz/CMakeLists.txt): small volumes of each format in the variants
its importer reads, written by the formats' own tools and Python libraries (numpy,
h5py, nibabel, pydicom; ncgen, oiiotool, gdcmconv). The files are committed, so a
fuzz run needs none of these; run this again only to change the seeds (the TIFF files
and the latest-format HDF5 file carry the time they were written, so their bytes change):
    /usr/bin/python3 fuzz/seeds/write_importer_seeds.py
"""
import gzip
import os
import shutil
import subprocess
import sys
import tempfile
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
NX, NY, NZ = 5, 4, 3  # small: the fuzzer mutates every byte, and an input stays fast


def values(dtype, n=NX * NY * NZ, seed=1):
    rng = np.random.default_rng(seed)
    if np.dtype(dtype).kind == "f":
        return (rng.random(n) * 100 - 20).astype(dtype)
    info = np.iinfo(dtype)
    return rng.integers(max(info.min, -1000), min(info.max, 1000), n, endpoint=True).astype(dtype)


def out(kind, name, data):
    os.makedirs(os.path.join(HERE, kind), exist_ok=True)
    with open(os.path.join(HERE, kind, name), "wb") as f:
        f.write(data)


def nrrd():
    v = values(">u2")
    out("nrrd", "u16_big_raw.nrrd",
        b"NRRD0004\ntype: uint16\ndimension: 3\nsizes: 5 4 3\nspacings: 0.5 0.75 2\nencoding: raw\nendian: big\n\n"
        + v.tobytes())
    v = values("<f4", seed=2)
    out("nrrd", "f32_gzip_space.nrrd",
        b"NRRD0005\n# a comment\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 5 4 3\n"
        b"space directions: (0.5,0,0) (0,0.5,0) (0,0,1.5)\nspace origin: (-10,20.5,3)\nkinds: space space space\n"
        b"encoding: gzip\nendian: little\nkey:=value\n\n" + gzip.compress(v.tobytes(), mtime=0))
    v = values("i1", seed=3)
    out("nrrd", "i8_text.nrrd",
        b"NRRD0004\ntype: signed char\ndimension: 3\nsizes: 5 4 3\nencoding: text\n\n"
        + " ".join(str(int(x)) for x in v).encode() + b"\n")
    v = values("<i2", n=2 * NX * NY * NZ, seed=4)
    out("nrrd", "i16x2_4d_skip.nrrd",
        b"NRRD0005\ntype: short\ndimension: 4\nsizes: 2 5 4 3\nkinds: vector domain domain domain\n"
        b"spacings: nan 1 1 2\nbyte skip: 4\nencoding: raw\nendian: little\n\n" + b"skip" + v.tobytes())
    v = values("<f8", seed=5)
    out("nrrd", "f64_line_skip_zlib.nrrd",
        b"NRRD0004\ntype: double\ndimension: 3\nsizes: 5 4 3\nline skip: 1\nencoding: gz\nendian: little\n\n"
        + b"a line before the data\n" + gzip.compress(v.tobytes(), mtime=0))


def metaimage():
    v = values("<i2", n=2 * NX * NY * NZ, seed=6)
    out("metaimage", "i16x2_local.mha",
        b"ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementType = MET_SHORT\nElementNumberOfChannels = 2\n"
        b"ElementSpacing = 1 1 3\nBinaryDataByteOrderMSB = False\nElementDataFile = LOCAL\n" + v.tobytes())
    v = values("<f4", seed=7)
    data = zlib.compress(v.tobytes())
    out("metaimage", "f32_compressed.mha",
        b"ObjectType = Image\nNDims = 3\nBinaryData = True\nCompressedData = True\nCompressedDataSize = "
        + str(len(data)).encode() + b"\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = -3 4.5 10\n"
        b"ElementSpacing = 0.5 0.5 1.25\nDimSize = 5 4 3\nAnatomicalOrientation = RAI\nElementType = MET_FLOAT\n"
        b"ElementDataFile = LOCAL\n" + data)
    v = values(">u2", seed=8)
    out("metaimage", "u16_msb_headersize.mha",
        b"ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementType = MET_USHORT\nHeaderSize = 6\n"
        b"ElementByteOrderMSB = True\nElementDataFile = LOCAL\n" + b"header" + v.tobytes())
    v = values("u1", n=NX * NY * 2, seed=9)
    out("metaimage", "u8_2d_slices.mha",
        b"ObjectType = Image\nNDims = 3\nDimSize = 5 4 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n"
        + v.tobytes())


def nifti():
    import nibabel as nib
    with tempfile.TemporaryDirectory() as tmp:
        def save(img, name):
            p = os.path.join(tmp, name)
            nib.save(img, p)
            with open(p, "rb") as f:
                data = f.read()
            out("nifti", name, data)
        v = values("<f4", seed=10).reshape((NZ, NY, NX)).transpose()
        img = nib.Nifti1Image(v, np.diag([1.5, 1.5, 2.5, 1]))
        save(img, "f32_n1.nii")
        v = values("<i2", seed=11).reshape((NZ, NY, NX)).transpose()
        img = nib.Nifti1Image(v, np.array([[0, -1, 0, 10], [1, 0, 0, -4], [0, 0, 2, 7], [0, 0, 0, 1]], float))
        img.header.set_slope_inter(0.5, -3)
        img.header.set_qform(img.affine, code=1)
        save(img, "i16_scaled_qform.nii")
        v = values("u1", seed=12).reshape((NZ, NY, NX)).transpose()
        save(nib.Nifti2Image(v, np.eye(4)), "u8_n2.nii")
        v = values("<f8", seed=13).reshape((NZ, NY, NX)).transpose()
        save(nib.Nifti1Image(v, np.eye(4)), "f64_gzip.nii.gz")
        big = values(">u2", seed=14).reshape((NZ, NY, NX)).transpose()
        save(nib.Nifti1Image(big, np.eye(4), header=nib.Nifti1Header(endianness=">")), "u16_big_endian.nii")


def netcdf():
    cdl = """netcdf vol {
dimensions:
  z = 3 ; y = 4 ; x = 5 ;%s
variables:
  %s v(%sz, y, x) ;
    v:units = "K" ;%s
  double x(x) ;
  double y(y) ;
  float z(z) ;
// global attributes:
  :title = "seed" ;
data:
  v = %s ;
  x = 0, 0.5, 1, 1.5, 2 ;
  y = 10, 11, 12, 13 ;
  z = 0, 2, 4 ;
}
"""
    with tempfile.TemporaryDirectory() as tmp:
        def gen(kind, name, nctype, vals, time=False, extra=""):
            text = cdl % ("\n  t = UNLIMITED ;" if time else "", nctype, "t, " if time else "", extra,
                          ", ".join(str(x) for x in vals))
            src = os.path.join(tmp, "v.cdl")
            dst = os.path.join(tmp, name)
            with open(src, "w") as f:
                f.write(text)
            subprocess.run(["ncgen", "-k", kind, "-o", dst, src], check=True)
            with open(dst, "rb") as f:
                out("netcdf", name, f.read())
        gen("classic", "i16_classic.nc", "short", values("i2", seed=15),
            extra='\n    v:scale_factor = 0.5 ;\n    v:add_offset = 10. ;')
        gen("64-bit offset", "f32_64bit_time.nc", "float", values("f4", seed=16), time=True)
        gen("cdf5", "u16_cdf5.nc", "ushort", values("u2", seed=17))
        gen("netCDF-4", "f64_nc4.nc", "double", values("f8", seed=18),
            extra='\n    v:_ChunkSizes = 2, 4, 5 ;\n    v:_DeflateLevel = 4 ;\n    v:_FillValue = -1. ;')
        gen("netCDF-4 classic model", "u8_nc4classic.nc", "byte", values("i1", seed=19))


def hdf5():
    import h5py
    with tempfile.TemporaryDirectory() as tmp:
        def save(name, fill, libver="earliest"):
            p = os.path.join(tmp, name)
            with h5py.File(p, "w", libver=libver) as f:
                fill(f)
            with open(p, "rb") as f:
                out("hdf5", name, f.read())
        shape = (NZ, NY, NX)
        save("i32_contiguous.h5", lambda f: f.create_dataset("vol", data=values(">i4", seed=20).reshape(shape)))

        def chunked(f):
            d = f.create_dataset("g/vol", data=values("<f4", seed=21).reshape(shape), chunks=(2, 2, 5),
                                 compression="gzip", shuffle=True)
            d.attrs["element_size_um"] = np.array([2.0, 0.5, 0.5])
            d.attrs["units"] = "mm"
        save("f32_chunked_deflate.h5", chunked)

        def two(f):
            f.create_dataset("a", data=values("u2", seed=22).reshape(shape), chunks=(1, 4, 5), fletcher32=True)
            f.create_dataset("b", data=np.arange(6, dtype="u1").reshape(2, 3))
        save("u16_fletcher_two_datasets.h5", two)
        save("i64_latest_format.h5", lambda f: f.create_dataset("v", data=values("<i8", seed=29).reshape(shape),
                                                                chunks=(3, 4, 1), compression="gzip"), "latest")
        save("u8x3_compact.h5", lambda f: f.create_dataset("rgb", data=values("u1", n=3 * NX * NY * 2, seed=23)
                                                           .reshape(2, NY, NX, 3)))


def dicom():
    import pydicom
    from pydicom.dataset import FileDataset, FileMetaDataset
    from pydicom.uid import ExplicitVRLittleEndian, ImplicitVRLittleEndian, generate_uid
    with tempfile.TemporaryDirectory() as tmp:
        def dataset(frames, bits, signed, syntax, seed):
            meta = FileMetaDataset()
            meta.MediaStorageSOPClassUID = "1.2.840.10008.5.1.4.1.1.2"
            meta.MediaStorageSOPInstanceUID = "1.2.3.4.5.6.%d" % seed
            meta.TransferSyntaxUID = syntax
            ds = FileDataset(None, {}, file_meta=meta, preamble=b"\0" * 128)
            ds.SOPClassUID = meta.MediaStorageSOPClassUID
            ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
            ds.Modality = "CT"
            ds.StudyInstanceUID = "1.2.3.4.5.7"
            ds.SeriesInstanceUID = "1.2.3.4.5.8"
            ds.SeriesNumber = 1
            ds.InstanceNumber = 1
            ds.Rows, ds.Columns = NY, NX
            ds.SamplesPerPixel = 1
            ds.PhotometricInterpretation = "MONOCHROME2"
            ds.BitsAllocated = bits
            ds.BitsStored = bits if bits == 8 else 12
            ds.HighBit = ds.BitsStored - 1
            ds.PixelRepresentation = 1 if signed else 0
            ds.PixelSpacing = [0.5, 0.75]
            ds.SliceThickness = 2
            ds.ImagePositionPatient = [-10, 5, 30]
            ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
            ds.RescaleSlope = 1
            ds.RescaleIntercept = -1024 if signed else 0
            dtype = ("<i2" if signed else "<u2") if bits == 16 else "u1"
            v = values(dtype, n=NX * NY * frames, seed=seed)
            if bits == 16:
                v = v & 0x7FF if not signed else np.clip(v, -2048, 2047).astype(dtype)
            if frames > 1:
                ds.NumberOfFrames = frames
                ds.SliceThickness = 2
            ds.PixelData = v.tobytes()
            ds.is_little_endian = True
            ds.is_implicit_VR = syntax == ImplicitVRLittleEndian
            return ds

        def save(ds, name):
            p = os.path.join(tmp, name)
            ds.save_as(p, write_like_original=False)
            with open(p, "rb") as f:
                out("dicom", name, f.read())
            return p
        save(dataset(1, 16, True, ExplicitVRLittleEndian, 24), "i16_explicit.dcm")
        save(dataset(1, 16, False, ImplicitVRLittleEndian, 25), "u16_implicit.dcm")
        save(dataset(3, 8, False, ExplicitVRLittleEndian, 26), "u8_multiframe.dcm")
        plain = save(dataset(1, 16, True, ExplicitVRLittleEndian, 27), "plain.dcm")
        os.remove(os.path.join(HERE, "dicom", "plain.dcm"))
        # (gdcmconv --j2k crashes on an image this small)
        for flag, name in (("--rle", "i16_rle.dcm"), ("--jpegls", "i16_jpegls.dcm"), ("--jpeg", "i16_jpeg.dcm")):
            dst = os.path.join(tmp, name)
            subprocess.run(["gdcmconv", flag, plain, dst], check=True)
            with open(dst, "rb") as f:
                out("dicom", name, f.read())


def imagestack():
    with tempfile.TemporaryDirectory() as tmp:
        def oiio(name, *args):
            dst = os.path.join(tmp, name)
            subprocess.run(["oiiotool", *args, "-o", dst], check=True)
            with open(dst, "rb") as f:
                out("imagestack", name, f.read())
        pages = []
        for z in range(NZ):
            p = os.path.join(tmp, "p%d.tif" % z)
            subprocess.run(["oiiotool", "--pattern", "noise:min=0:max=1", "%dx%d" % (NX, NY), "1", "-d", "uint16",
                            "-o", p], check=True)
            pages.append(p)
        oiio("u16_pages.tif", *pages, "--siappendall", "-d", "uint16")
        oiio("u8_rgb_lzw.tif", "--pattern", "checker:width=2:height=2", "%dx%d" % (NX, NY), "3", "-d", "uint8",
             "--compression", "lzw")
        oiio("f32_tiled.tif", "--pattern", "fill:top=0:bottom=1", "%dx%d" % (NX, NY), "1", "-d", "float",
             "--tile", "16", "16")
        oiio("f16_half.tif", "--pattern", "fill:top=0:bottom=1", "%dx%d" % (NX, NY), "2", "-d", "half")
        oiio("i16_zip_planar.tif", "--pattern", "noise", "%dx%d" % (NX, NY), "2", "-d", "int16",
             "--compression", "zip", "--planarconfig", "separate")


def raw():
    # The raw target's fixed description: 16 bytes to skip, then 9 x 7 x 5 big-endian int16.
    v = values(">i2", n=9 * 7 * 5, seed=28)
    out("raw", "i16_big.raw", b"sixteen bytes..." + v.tobytes())
    out("raw", "short.raw", b"sixteen bytes..." + v.tobytes()[:100])


def main():
    for kind in ("nrrd", "metaimage", "nifti", "netcdf", "hdf5", "dicom", "imagestack", "raw"):
        shutil.rmtree(os.path.join(HERE, kind), ignore_errors=True)
        globals()[kind]()
        files = os.listdir(os.path.join(HERE, kind))
        print(kind, len(files), sum(os.path.getsize(os.path.join(HERE, kind, f)) for f in files), "bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())

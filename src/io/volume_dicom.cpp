// volume_dicom.cpp — the GDCM shim: a DICOM series (a directory of slices,
// or one multi-frame file) into one sorted block of voxels with its
// voxel-to-world matrix (LPS) and rescale. Kept to GDCM and the C interface
// of dicom_shim.h; volume_dicom.c turns the result into an rtrt volume.
#include "dicom_shim.h"

#include <gdcmAttribute.h>
#include <gdcmDirectory.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmPixelFormat.h>
#include <gdcmTrace.h>

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct slice {
    std::string file;
    double pos[3];      // Image Position (Patient)
    double dist;        // along the slice normal
    std::vector<char> pixels;
};

int fail(dicom_series *out, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(out->error, sizeof out->error, fmt, ap);
    va_end(ap);
    std::free(out->voxels);
    out->voxels = nullptr;
    return code;
}

int voxel_type(const gdcm::PixelFormat &pf, int *t)
{
    if (pf.GetSamplesPerPixel() != 1) return -1;
    switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8: *t = DICOM_U8; return 0;
    case gdcm::PixelFormat::INT8: *t = DICOM_I8; return 0;
    case gdcm::PixelFormat::UINT16: *t = DICOM_U16; return 0;
    case gdcm::PixelFormat::INT16: *t = DICOM_I16; return 0;
    case gdcm::PixelFormat::UINT32: *t = DICOM_U32; return 0;
    case gdcm::PixelFormat::INT32: *t = DICOM_I32; return 0;
    case gdcm::PixelFormat::FLOAT32: *t = DICOM_F32; return 0;
    case gdcm::PixelFormat::FLOAT64: *t = DICOM_F64; return 0;
    default: return -1;
    }
}

size_t type_size(int t) { return t <= DICOM_I8 ? 1 : t <= DICOM_I16 ? 2 : t == DICOM_F64 ? 8 : 4; }

const char *base_name(const std::string &f)
{
    size_t k = f.find_last_of('/');
    return f.c_str() + (k == std::string::npos ? 0 : k + 1);
}

} // namespace

extern "C" __attribute__((visibility("default"))) int dicom_read_series(const char *path, dicom_series *out)
{
    std::memset(out, 0, sizeof *out);
    try {
        // GDCM prints to stderr; its warnings go to a string instead, where
        // a file cut short shows ("Incomplete Pixel Data": Read() succeeds)
        static std::ostringstream gdcm_log;
        gdcm::Trace::SetError(false);
        gdcm::Trace::SetDebug(false);
        gdcm::Trace::SetWarning(true);
        gdcm::Trace::SetWarningStream(gdcm_log);
        gdcm::Trace::SetErrorStream(gdcm_log);
        struct stat sb;
        if (stat(path, &sb) != 0) return fail(out, DICOM_ERR_IO, "cannot open: %s", std::strerror(errno));
        bool dir = S_ISDIR(sb.st_mode);
        if (!dir && !S_ISREG(sb.st_mode)) return fail(out, DICOM_ERR_IO, "not a regular file or a directory");
        std::vector<std::string> files;
        if (dir) {
            gdcm::Directory d;
            d.Load(path, false);
            for (const std::string &f : d.GetFilenames()) files.push_back(f);
            std::sort(files.begin(), files.end()); // messages name the same file whatever the directory order
        } else {
            files.push_back(path);
        }
        std::vector<slice> slices;
        int type = -1;
        unsigned cols = 0, rows = 0, frames = 1;
        double rc[6] = {0}, sp[3] = {1, 1, 1}, slope = 1, inter = 0;
        std::string first;
        for (const std::string &f : files) {
            gdcm::ImageReader r;
            r.SetFileName(f.c_str());
            gdcm_log.str("");
            bool read = r.Read();
            if (read && gdcm_log.str().find("Incomplete Pixel Data") != std::string::npos)
                return fail(out, DICOM_ERR_PARSE, "%s: truncated: the file ends inside its pixel data", base_name(f));
            if (!read) {
                if (dir) continue; // a DICOMDIR, a README: not a slice
                return fail(out, DICOM_ERR_PARSE, "not a DICOM image (GDCM cannot read it)");
            }
            const gdcm::Image &im = r.GetImage();
            const unsigned *dm = im.GetDimensions();
            int t;
            if (voxel_type(im.GetPixelFormat(), &t))
                return fail(out, DICOM_ERR_UNSUPPORTED, "%s: pixel format %s with %u samples per pixel is not supported (one grey sample is)",
                            base_name(f), im.GetPixelFormat().GetScalarTypeAsString(),
                            (unsigned)im.GetPixelFormat().GetSamplesPerPixel());
            unsigned nf = im.GetNumberOfDimensions() > 2 ? dm[2] : 1;
            const double *o = im.GetOrigin(), *dc = im.GetDirectionCosines(), *s = im.GetSpacing();
            if (slices.empty()) {
                type = t;
                cols = dm[0];
                rows = dm[1];
                frames = nf;
                std::memcpy(rc, dc, sizeof rc);
                sp[0] = s[0], sp[1] = s[1], sp[2] = s[2];
                slope = im.GetSlope();
                inter = im.GetIntercept();
                first = f;
            } else {
                if (dm[0] != cols || dm[1] != rows || t != type)
                    return fail(out, DICOM_ERR_PARSE, "%s: %ux%u slice does not match %s (%ux%u, same pixel format)", base_name(f),
                                dm[0], dm[1], base_name(first), cols, rows);
                if (nf != 1 || frames != 1)
                    return fail(out, DICOM_ERR_UNSUPPORTED, "%s: a multi-frame file among other files; open it alone", base_name(f));
                for (int k = 0; k < 6; k++)
                    if (std::fabs(dc[k] - rc[k]) > 1e-4)
                        return fail(out, DICOM_ERR_PARSE, "%s: Image Orientation (Patient) differs from %s's", base_name(f), base_name(first));
                if (im.GetSlope() != slope || im.GetIntercept() != inter)
                    return fail(out, DICOM_ERR_UNSUPPORTED, "%s: Rescale Slope/Intercept differ from %s's (one scale per series)",
                                base_name(f), base_name(first));
            }
            // GDCM reads a file cut short in its pixel data without a word:
            // the element itself must hold every pixel (uncompressed data)
            const gdcm::DataSet &dset = r.GetFile().GetDataSet();
            const gdcm::Tag pixel_tag(0x7fe0, 0x0010);
            size_t need = (size_t)dm[0] * dm[1] * nf * type_size(t);
            if (dset.FindDataElement(pixel_tag)) {
                const gdcm::ByteValue *bv = dset.GetDataElement(pixel_tag).GetByteValue();
                if (bv && bv->GetLength() < need)
                    return fail(out, DICOM_ERR_PARSE, "%s: truncated: the pixel data holds %u bytes, %ux%ux%u pixels need %zu", base_name(f),
                                (unsigned)bv->GetLength(), dm[0], dm[1], nf, need);
            }
            if (nf > 1) {
                // a multi-frame file's slice step: Spacing Between Slices, else Slice Thickness
                gdcm::Attribute<0x0018, 0x0088> between;
                gdcm::Attribute<0x0018, 0x0050> thick;
                double step = 0;
                if (dset.FindDataElement(between.GetTag())) {
                    between.SetFromDataElement(dset.GetDataElement(between.GetTag()));
                    step = between.GetValue();
                }
                if (!(step > 0) && dset.FindDataElement(thick.GetTag())) {
                    thick.SetFromDataElement(dset.GetDataElement(thick.GetTag()));
                    step = thick.GetValue();
                }
                if (step > 0 && std::isfinite(step)) sp[2] = step;
            }
            slice sl;
            sl.file = f;
            sl.pos[0] = o[0], sl.pos[1] = o[1], sl.pos[2] = o[2];
            sl.pixels.resize(im.GetBufferLength());
            if (!im.GetBuffer(sl.pixels.data())) return fail(out, DICOM_ERR_PARSE, "%s: cannot decode the pixel data", base_name(f));
            size_t want = (size_t)cols * rows * nf * type_size(type);
            if (sl.pixels.size() < want)
                return fail(out, DICOM_ERR_PARSE, "%s: pixel data holds %zu bytes, %ux%ux%u pixels need %zu", base_name(f),
                            sl.pixels.size(), cols, rows, nf, want);
            sl.pixels.resize(want);
            slices.push_back(std::move(sl));
        }
        if (slices.empty()) return fail(out, DICOM_ERR_PARSE, "no DICOM images in the directory");
        if (!(std::isfinite(slope) && slope != 0 && std::isfinite(inter)))
            return fail(out, DICOM_ERR_PARSE, "Rescale Slope %g / Intercept %g are not a value scale", slope, inter);
        // the slice normal: row direction x column direction
        double n[3] = {rc[1] * rc[5] - rc[2] * rc[4], rc[2] * rc[3] - rc[0] * rc[5], rc[0] * rc[4] - rc[1] * rc[3]};
        double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(nl > 0.5)) return fail(out, DICOM_ERR_PARSE, "Image Orientation (Patient) is not two directions");
        for (double &c : n) c /= nl;
        double slice_vec[3];
        unsigned nz;
        if (slices.size() == 1) {
            nz = frames;
            for (int k = 0; k < 3; k++) slice_vec[k] = n[k] * (sp[2] > 0 ? sp[2] : 1.0);
        } else {
            for (slice &s : slices) s.dist = s.pos[0] * n[0] + s.pos[1] * n[1] + s.pos[2] * n[2];
            std::stable_sort(slices.begin(), slices.end(), [](const slice &a, const slice &b) { return a.dist < b.dist; });
            nz = (unsigned)slices.size();
            double step = (slices.back().dist - slices.front().dist) / (nz - 1);
            for (size_t k = 1; k < slices.size(); k++) {
                double gap = slices[k].dist - slices[k - 1].dist;
                if (!(gap > 1e-6 * (std::fabs(step) + 1)))
                    return fail(out, DICOM_ERR_PARSE, "%s and %s lie at the same position along the slice normal",
                                base_name(slices[k - 1].file), base_name(slices[k].file));
                if (std::fabs(gap - step) > 1e-3 * std::fabs(step) + 1e-4)
                    return fail(out, DICOM_ERR_UNSUPPORTED, "slices are not evenly spaced (%g mm between %s and %s, %g on average)", gap,
                                base_name(slices[k - 1].file), base_name(slices[k].file), step);
            }
            for (int k = 0; k < 3; k++) slice_vec[k] = (slices.back().pos[k] - slices.front().pos[k]) / (nz - 1);
        }
        if (cols < 2 || rows < 2 || nz < 2)
            return fail(out, DICOM_ERR_PARSE, "%ux%ux%u voxels: a volume needs at least 2 along each axis (one slice is an image)", cols,
                        rows, nz);
        double *m = out->matrix;
        for (int i = 0; i < 3; i++) {
            m[4 * i + 0] = rc[i] * sp[0];     // columns run along the row direction
            m[4 * i + 1] = rc[3 + i] * sp[1]; // rows along the column direction
            m[4 * i + 2] = slice_vec[i];
            m[4 * i + 3] = slices.front().pos[i];
        }
        m[12] = m[13] = m[14] = 0;
        m[15] = 1;
        size_t slice_bytes = (size_t)cols * rows * type_size(type), total = slice_bytes * nz;
        out->voxels = std::malloc(total);
        if (!out->voxels) return fail(out, DICOM_ERR_MEMORY, "out of memory for %zu bytes of voxels", total);
        char *dst = static_cast<char *>(out->voxels);
        for (const slice &s : slices) {
            std::memcpy(dst, s.pixels.data(), s.pixels.size());
            dst += s.pixels.size();
        }
        out->dims[0] = (int)cols;
        out->dims[1] = (int)rows;
        out->dims[2] = (int)nz;
        out->type = type;
        out->slope = slope;
        out->intercept = inter;
        out->files = (int)slices.size();
        return DICOM_OK;
    } catch (const std::bad_alloc &) {
        return fail(out, DICOM_ERR_MEMORY, "out of memory");
    } catch (const std::exception &e) {
        return fail(out, DICOM_ERR_PARSE, "GDCM: %s", e.what());
    } catch (...) {
        return fail(out, DICOM_ERR_PARSE, "GDCM failed");
    }
}

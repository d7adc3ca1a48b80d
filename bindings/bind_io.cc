// PNG images of the dataset folder.
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/io/png_io.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

void BindIo(py::module_& m) {
  m.def(
      "write_png16",
      [](const std::string& path, const py::object& image, int compression) {
        auto a = RequireArray<uint16_t>(image, "image", {-1, -1});
        py::gil_scoped_release release;
        WritePng16(path, a.data(), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), compression);
      },
      "path"_a, "image"_a, "compression"_a = 1, "Writes an (H, W) uint16 image as a 16-bit PNG.");
  m.def(
      "write_png8",
      [](const std::string& path, const py::object& image, int compression) {
        auto a = RequireArray<uint8_t>(image, "image", {-1, -1});
        py::gil_scoped_release release;
        WritePng8(path, a.data(), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), compression);
      },
      "path"_a, "image"_a, "compression"_a = 1, "Writes an (H, W) uint8 image as an 8-bit PNG.");
  m.def(
      "read_png16",
      [](const std::string& path, int width, int height) {
        Image<uint16_t> im;
        {
          py::gil_scoped_release release;
          im = ReadPng16(path, width, height);
        }
        return ArrayFromVector(std::move(im.pixels), {im.height, im.width});
      },
      "path"_a, "width"_a = 0, "height"_a = 0,
      "Reads a 16-bit single-channel PNG into a new (H, W) uint16 array. width, height: the size "
      "required (0: any); the header is checked before decoding (ValueError naming the file).");
  m.def(
      "read_png8",
      [](const std::string& path, int width, int height) {
        Image<uint8_t> im;
        {
          py::gil_scoped_release release;
          im = ReadPng8(path, width, height);
        }
        return ArrayFromVector(std::move(im.pixels), {im.height, im.width});
      },
      "path"_a, "width"_a = 0, "height"_a = 0,
      "Reads an 8-bit single-channel PNG into a new (H, W) uint8 array. width, height: the size "
      "required (0: any); the header is checked before decoding (ValueError naming the file).");
}

}  // namespace voxmocap::bindings

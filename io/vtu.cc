#include "io/vtu.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace blastfield::io {

namespace {
void put(std::ofstream& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g ", std::isfinite(v) ? v : 0.0);
  out << buf;
}
}  // namespace

std::string write_hex_cells(const std::string& directory, const std::string& stem,
                            const HexCells& cells, int rank, int n_ranks) {
  const std::string piece = stem + "." + std::to_string(rank) + ".vtu";
  std::ofstream out(directory + "/" + piece);
  if (!out) throw std::runtime_error("cannot write " + directory + "/" + piece);
  const std::size_t nc = cells.n_cells();
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\""
      << cells.points.size() << "\" NumberOfCells=\"" << nc << "\">\n<Points>\n"
      << "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& p : cells.points) put(out, p[0]), put(out, p[1]), put(out, p[2]);
  out << "\n</DataArray>\n</Points>\n<Cells>\n"
         "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  const bool polyhedra = !cells.polyhedron_points.empty();
  for (std::size_t i = 0; i < cells.points.size(); ++i) out << i << ' ';
  out << "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  std::size_t end = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    end += polyhedra ? std::size_t(cells.polyhedron_points[c]) : 8;
    out << end << ' ';
  }
  out << "\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t c = 0; c < nc; ++c) out << (polyhedra ? "42 " : "12 ");
  if (polyhedra) {
    // The faces with the points numbered over the piece, and where each cell's faces end.
    out << "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"faces\" format=\"ascii\">\n";
    std::size_t first = 0, stream = 0;
    std::vector<std::size_t> face_end;
    for (std::size_t c = 0; c < nc; ++c) {
      const auto& f = cells.polyhedron_faces[c];
      for (std::size_t k = 0; k < f.size();) {
        if (k == 0) {
          out << f[k++] << ' ';
          continue;
        }
        const long m = f[k++];
        out << m << ' ';
        for (long v = 0; v < m; ++v) out << first + std::size_t(f[k++]) << ' ';
      }
      stream += f.size();
      face_end.push_back(stream);
      first += std::size_t(cells.polyhedron_points[c]);
    }
    out << "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"faceoffsets\" format=\"ascii\">\n";
    for (std::size_t e : face_end) out << e << ' ';
  }
  out << "\n</DataArray>\n</Cells>\n<CellData>\n";
  for (const auto& f : cells.fields) {
    out << "<DataArray type=\"Float64\" Name=\"" << f.name << "\" NumberOfComponents=\""
        << f.components << "\" format=\"ascii\">\n";
    for (double v : f.values) put(out, v);
    out << "\n</DataArray>\n";
  }
  out << "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";

  const std::string master = stem + ".pvtu";
  if (rank == 0) {
    std::ofstream p(directory + "/" + master);
    p << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n<PUnstructuredGrid GhostLevel=\"0\">\n<PPoints>\n"
         "<PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n</PPoints>\n<PCellData>\n";
    for (const auto& f : cells.fields)
      p << "<PDataArray type=\"Float64\" Name=\"" << f.name << "\" NumberOfComponents=\""
        << f.components << "\"/>\n";
    p << "</PCellData>\n";
    for (int r = 0; r < n_ranks; ++r)
      p << "<Piece Source=\"" << stem << "." << r << ".vtu\"/>\n";
    p << "</PUnstructuredGrid>\n</VTKFile>\n";
  }
  return master;
}

void write_pvd(const std::string& filename,
               const std::vector<std::pair<double, std::string>>& entries) {
  std::ofstream out(filename);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n<Collection>\n";
  for (const auto& [t, f] : entries) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", t);
    out << "<DataSet timestep=\"" << buf << "\" group=\"\" part=\"0\" file=\"" << f << "\"/>\n";
  }
  out << "</Collection>\n</VTKFile>\n";
}

}  // namespace blastfield::io

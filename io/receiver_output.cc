#include "io/receiver_output.h"

#include <hdf5.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace blastfield::io {

namespace {

void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2 * M_PI / double(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const auto u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

void check(herr_t status, const char* what) {
  if (status < 0) throw std::runtime_error(std::string("HDF5 failed to write ") + what);
}

void write_doubles(hid_t file, const char* name, const std::vector<double>& data,
                   const std::vector<hsize_t>& dims) {
  hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  hid_t set = H5Dcreate2(file, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (!data.empty())
    check(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), name);
  H5Dclose(set);
  H5Sclose(space);
}

void write_string_attribute(hid_t obj, const char* name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = value.c_str();
  check(H5Awrite(attr, type, &p), name);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void write_strings(hid_t file, const char* name, const std::vector<std::string>& strings) {
  const hsize_t n = strings.size();
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t set = H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<const char*> ptrs;
  for (const auto& s : strings) ptrs.push_back(s.c_str());
  if (n) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), name);
  H5Dclose(set);
  H5Sclose(space);
  H5Tclose(type);
}

}  // namespace

double dominant_frequency(const std::vector<double>& signal, double dt) {
  if (signal.size() < 4 || !(dt > 0)) return 0;
  std::size_t n = 1;
  while (n < 4 * signal.size()) n <<= 1;
  std::vector<std::complex<double>> a(n, 0.0);
  const std::size_t m = signal.size();
  for (std::size_t i = 0; i < m; ++i) {
    const double w = 0.5 * (1 - std::cos(2 * M_PI * double(i) / double(m - 1)));
    a[i] = w * signal[i];
  }
  fft(a);
  std::size_t best = 1;
  for (std::size_t k = 1; k < n / 2; ++k)
    if (std::abs(a[k]) > std::abs(a[best])) best = k;
  return double(best) / (double(n) * dt);
}

ReceiverPeaks receiver_peaks(const std::vector<std::array<double, 3>>& v, double dt) {
  ReceiverPeaks p{{0, 0, 0}, 0, 0};
  for (const auto& s : v) {
    for (int c = 0; c < 3; ++c) p.ppv_component[c] = std::max(p.ppv_component[c], std::fabs(s[c]));
    p.ppv_vector = std::max(p.ppv_vector, std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]));
  }
  int c = 0;
  for (int k = 1; k < 3; ++k)
    if (p.ppv_component[k] > p.ppv_component[c]) c = k;
  std::vector<double> comp(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) comp[i] = v[i][c];
  p.dominant_frequency_hz = p.ppv_vector > 0 ? dominant_frequency(comp, dt) : 0;
  return p;
}

void write_receivers_h5(const std::string& filename, const ReceiverHistory& h,
                        const std::string& parameters_json, const std::string& scene) {
  hid_t file = H5Fcreate(filename.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot create " + filename);
  const hsize_t n = h.names.size(), t = h.time.size();
  write_doubles(file, "/time", h.time, {t});

  std::vector<double> pos, vel, ppv;
  for (const auto& p : h.positions) pos.insert(pos.end(), p.begin(), p.end());
  for (std::size_t r = 0; r < n; ++r) {
    for (const auto& s : h.velocity[r]) vel.insert(vel.end(), s.begin(), s.end());
    ppv.push_back(receiver_peaks(h.velocity[r], t > 1 ? h.time[1] - h.time[0] : 0).ppv_vector);
  }
  write_doubles(file, "/positions", pos, {n, 3});
  write_doubles(file, "/velocity", vel, {n, t, 3});
  write_doubles(file, "/ppv", ppv, {n});

  write_strings(file, "/names", h.names);
  std::vector<std::string> structures = h.structures;
  structures.resize(n);
  write_strings(file, "/structures", structures);

  hid_t root = H5Gopen2(file, "/", H5P_DEFAULT);
  write_string_attribute(root, "parameters", parameters_json);
  write_string_attribute(root, "scene", scene);
  write_string_attribute(root, "units", "time s, positions m, velocity m/s, ppv m/s");
  H5Gclose(root);
  H5Fclose(file);
}

void write_receivers_csv(const std::string& filename, const ReceiverHistory& h) {
  std::ofstream out(filename);
  out << "name,x_m,y_m,z_m,distance_to_charge_m,ppv_x_m_s,ppv_y_m_s,ppv_z_m_s,ppv_vector_m_s,"
         "dominant_frequency_hz\n";
  const double dt = h.time.size() > 1 ? h.time[1] - h.time[0] : 0;
  for (std::size_t r = 0; r < h.names.size(); ++r) {
    const auto p = receiver_peaks(h.velocity[r], dt);
    const double d = r < h.distance_to_charge.size() ? h.distance_to_charge[r] : -1;
    out << h.names[r] << "," << csv_number(h.positions[r][0]) << ","
        << csv_number(h.positions[r][1]) << "," << csv_number(h.positions[r][2]) << ","
        << (d >= 0 ? csv_number(d) : "") << "," << csv_number(p.ppv_component[0]) << ","
        << csv_number(p.ppv_component[1]) << "," << csv_number(p.ppv_component[2]) << ","
        << csv_number(p.ppv_vector) << "," << csv_number(p.dominant_frequency_hz) << "\n";
  }
}

}  // namespace blastfield::io

// Receiver histories and what is derived from them (PPV per component and vector sum, dominant
// frequency), written to receivers.h5 and receivers.csv as DESIGN.md's output contract defines.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace blastfield::io {

struct ReceiverHistory {
  std::vector<std::string> names;
  std::vector<std::string> structures;                // what stands there ("" if not given)
  std::vector<std::array<double, 3>> positions;       // m
  std::vector<double> distance_to_charge;             // m; negative: no charge in the scene
  std::vector<double> time;                           // s, T samples
  std::vector<std::vector<std::array<double, 3>>> velocity;  // [receiver][sample], m/s
};

struct ReceiverPeaks {
  std::array<double, 3> ppv_component;  // max |v_i| over time, m/s
  double ppv_vector;                    // max |v| over time, m/s
  double dominant_frequency_hz;         // FFT peak of the component with the largest PPV
};

ReceiverPeaks receiver_peaks(const std::vector<std::array<double, 3>>& velocity, double dt);

// Frequency of the largest amplitude in the spectrum (Hann window, zero padding, DC excluded).
double dominant_frequency(const std::vector<double>& signal, double dt);

void write_receivers_h5(const std::string& filename, const ReceiverHistory& h,
                        const std::string& parameters_json, const std::string& scene);
void write_receivers_csv(const std::string& filename, const ReceiverHistory& h);

}  // namespace blastfield::io

#pragma once
// The seed paper's measured samples (Domajnko & Krizaj, Sensors 18(7):2281, 2018: Table A1, 24
// AMR experiments; Table A2, 19 TMR), shipped as tools/data/paper_table_a{1_amr,2_tmr}.csv, and
// the relation they show between the hysteresis and the compensation's gain: least squares of
// the relative improvement on log10(HME before), with the residuals' standard deviation. The
// gain grows with the hysteresis (AMR: 0.53 at 0.1 deg, 0.75 at 1 deg; TMR: 0.37 and 0.53).

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace xmr::testing {

struct PaperSample {
  double hme_before_deg, hme_after_deg, gain;
};

// Reads tools/data/paper_table_a1_amr.csv ("amr") or paper_table_a2_tmr.csv ("tmr").
inline std::vector<PaperSample> PaperSamples(const std::string& source_dir,
                                             const std::string& sensor) {
  const std::string path =
      source_dir + "/tools/data/paper_table_" + (sensor == "amr" ? "a1_amr" : "a2_tmr") + ".csv";
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  std::vector<PaperSample> out;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    if (f.size() < 8)
      throw std::runtime_error(path + ": a row of " + std::to_string(f.size()) +
                               " columns; expected 8");
    out.push_back({std::stod(f[3]), std::stod(f[4]), std::stod(f[7])});
  }
  return out;
}

struct PaperGainRelation {
  double intercept, slope;  // gain = intercept + slope log10(HME / deg)
  double sd;                // the residuals' standard deviation (n - 2 degrees of freedom)
  double At(double hme_deg) const { return intercept + slope * std::log10(hme_deg); }
};

inline PaperGainRelation PaperGainVersusHme(const std::string& source_dir,
                                            const std::string& sensor) {
  const std::vector<PaperSample> s = PaperSamples(source_dir, sensor);
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const PaperSample& p : s) {
    const double x = std::log10(p.hme_before_deg);
    n += 1, sx += x, sy += p.gain, sxx += x * x, sxy += x * p.gain;
  }
  PaperGainRelation r{};
  r.slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  r.intercept = (sy - r.slope * sx) / n;
  double ss = 0;
  for (const PaperSample& p : s) {
    const double e = p.gain - r.At(p.hme_before_deg);
    ss += e * e;
  }
  r.sd = std::sqrt(ss / (n - 2));
  return r;
}

}  // namespace xmr::testing

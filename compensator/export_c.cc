#include "xmrsim/compensator/export_c.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace xmr::compensator {
namespace {

// A float literal C accepts: 9 significant digits (round trip of a float), a '.' or exponent, 'f'.
std::string CFloat(double v) {
  std::ostringstream o;
  o.precision(9);
  o << static_cast<float>(v);
  std::string t = o.str();
  if (t.find_first_of(".eE") == std::string::npos) t += ".0";
  return t + "f";
}

// Text for a C comment: printable ASCII only (anything else becomes '?') and no "*/", so that
// a file name or unit can neither end the comment nor start a line of code.
std::string CommentText(const std::string& t) {
  std::string out;
  for (size_t i = 0; i < t.size() && out.size() < 200; ++i) {
    const unsigned char ch = static_cast<unsigned char>(t[i]);
    if (ch == '*' && i + 1 < t.size() && t[i + 1] == '/') {
      out += "*?";
      ++i;
    } else if (ch == '/' && i + 1 < t.size() && t[i + 1] == '*') {
      out += "/?";
      ++i;
    } else {
      out += ch >= 0x20 && ch < 0x7f ? static_cast<char>(ch) : '?';
    }
  }
  return out;
}

[[noreturn]] void Refuse(const ExportCOptions& o, const std::string& what) {
  throw std::invalid_argument(o.params_file + ": " + what + " (export-c --format " +
                              ToString(o.format) + ")");
}

// Every value the format stores must come out as written: finite and in range, lags that stay
// positive and strictly ascending after rounding, weights that do not wrap.
void CheckRepresentable(const LaggingDomainParams& p, const ExportCOptions& o) {
  std::string why;
  if (!p.IsValid(&why)) Refuse(o, why);
  const int n = p.num_domains();
  if (n > kCoreMaxDomains)
    Refuse(o, "N = " + std::to_string(n) + " domains; the firmware core holds at most " +
                  std::to_string(kCoreMaxDomains) + " (XMR_LD_MAX_DOMAINS)");
  auto num = [](double v) {
    std::ostringstream m;
    m.precision(9);
    m << v;
    return m.str();
  };
  if (o.format == CFormat::kFloat) {
    const double fmax = std::numeric_limits<float>::max(), fmin = std::numeric_limits<float>::min();
    if (!(p.period <= fmax)) Refuse(o, "period " + num(p.period) + " exceeds the float range");
    for (int i = 0; i < n; ++i) {
      if (!(p.phi[i] >= fmin && p.phi[i] <= fmax))
        Refuse(o, "phi[" + std::to_string(i) + "] = " + num(p.phi[i]) +
                      " is outside the normal float range");
      if (i > 0 && !(static_cast<float>(p.phi[i]) > static_cast<float>(p.phi[i - 1])))
        Refuse(o, "phi[" + std::to_string(i - 1) + "] and phi[" + std::to_string(i) +
                      "] are equal in float; expected lags that differ in float");
      if (p.w[i] != 0 && !(std::abs(p.w[i]) >= fmin))
        Refuse(o, "w[" + std::to_string(i) + "] = " + num(p.w[i]) +
                      " is below the normal float range; expected 0 or |w| >= 1.2e-38");
    }
    return;
  }
  const int bits = o.format == CFormat::kQ32 ? 32 : 16;
  const double full = std::ldexp(1.0, bits);
  // In the target types after rounding: a lag below half the period (the core's int32 lag and
  // its binary-angle arithmetic), a Q31 weight within int32 (2^31 would wrap to -1).
  const long long max_phi = (1LL << (bits - 1)) - 1, max_w = (1LL << 31) - 1;
  long long prev = 0;
  for (int i = 0; i < n; ++i) {
    const long long q = std::llround(p.phi[i] / p.period * full);
    if (q < 1)
      Refuse(o, "phi[" + std::to_string(i) + "] = " + num(p.phi[i]) + " rounds to 0 (one step is " +
                    num(p.period / full) + " " + o.unit + ")");
    if (q > max_phi)
      Refuse(o, "phi[" + std::to_string(i) + "] = " + num(p.phi[i]) + " rounds to " +
                    std::to_string(q) + " binary-angle steps, beyond the largest lag " +
                    std::to_string(max_phi) + " (half the period less one step, " +
                    num(max_phi * p.period / full) + " " + o.unit + ")");
    if (bits == 32 && std::abs(std::llround(p.w[i] * 2147483648.0)) > max_w)
      Refuse(o, "w[" + std::to_string(i) + "] = " + num(p.w[i]) +
                    " does not fit Q31 after rounding (w 2^31 = " +
                    std::to_string(std::llround(p.w[i] * 2147483648.0)) +
                    "); expected |w| <= 1 - 2^-31 (use --format float)");
    if (i > 0 && q <= prev)
      Refuse(o, "phi[" + std::to_string(i - 1) + "] and phi[" + std::to_string(i) +
                    "] round to the same binary angle; expected lags at least " +
                    num(p.period / full) + " " + o.unit + " apart");
    prev = q;
    // Q15 weights live in int32 too and may reach 2: the sum |w| < 1.9 of the header bounds them.
  }
}

bool IsCIdentifier(const std::string& s);
std::string MacroOf(const std::string& name);

}  // namespace

// Every identifier compensator/lagging_domain_core.h defines (a test keeps the list complete).
const char* const kCoreIdentifiers[] = {"XMR_LAGGING_DOMAIN_CORE_H_",
                                        "XMR_LD_MAX_DOMAINS",
                                        "XMR_LD_MAX_SETS",
                                        "xmr_ld_angle_to_q16",
                                        "xmr_ld_angle_to_q32",
                                        "xmr_ld_deg_to_q16",
                                        "xmr_ld_deg_to_q32",
                                        "xmr_ld_f32",
                                        "xmr_ld_f32_compensate",
                                        "xmr_ld_f32_init",
                                        "xmr_ld_f32_reset",
                                        "xmr_ld_f32_reset_moving",
                                        "xmr_ld_f32_set_modulation",
                                        "xmr_ld_f32_update",
                                        "xmr_ld_q16",
                                        "xmr_ld_q16_compensate",
                                        "xmr_ld_q16_init",
                                        "xmr_ld_q16_reset",
                                        "xmr_ld_q16_reset_moving",
                                        "xmr_ld_q16_to_angle",
                                        "xmr_ld_q16_to_deg",
                                        "xmr_ld_q32",
                                        "xmr_ld_q32_compensate",
                                        "xmr_ld_q32_init",
                                        "xmr_ld_q32_reset",
                                        "xmr_ld_q32_reset_moving",
                                        "xmr_ld_q32_set_modulation",
                                        "xmr_ld_q32_to_angle",
                                        "xmr_ld_q32_to_deg",
                                        "xmr_ld_sched_f32",
                                        "xmr_ld_sched_f32_compensate",
                                        "xmr_ld_sched_f32_init",
                                        "xmr_ld_sched_f32_reset",
                                        "xmr_ld_sched_f32_set",
                                        "xmr_ld_sched_q32",
                                        "xmr_ld_sched_q32_compensate",
                                        "xmr_ld_sched_q32_init",
                                        "xmr_ld_sched_q32_reset",
                                        "xmr_ld_sched_q32_set"};

std::vector<std::string> GeneratedIdentifiers(const std::string& name) {
  const std::string m = MacroOf(name);
  return {name + "_phi",     name + "_w",      name + "_w_q31",  name + "_w_q15", name + "_mod",
          name + "_mod_q27", name + "_s",      m + "_H_",        m + "_N",        m + "_K",
          m + "_PERIOD",     m + "_MOD_CELLS", m + "_S_PER_UNIT"};
}

namespace {

// What every header needs: a period for binary angles, and a name that is a C identifier.
void CheckPeriodAndName(bool fixed, double period, const ExportCOptions& o) {
  if (fixed && !(period > 0))
    throw std::invalid_argument(o.params_file +
                                ": fixed point needs a period (binary angles); this model has "
                                "period 0");
  if (!IsCIdentifier(o.name) || o.name.size() > 64)
    throw std::invalid_argument("--name " + CommentText(o.name) +
                                "; expected a C identifier of at most 64 characters");
  // A name whose generated identifiers include one of the core's would not compile beside it.
  for (const std::string& id : GeneratedIdentifiers(o.name))
    for (const char* core : kCoreIdentifiers)
      if (id == core)
        throw std::invalid_argument("--name " + o.name + ": the header would define " + id +
                                    ", a name of the firmware core " +
                                    "(compensator/lagging_domain_core.h); expected another name");
}

std::string MacroOf(const std::string& name) {
  std::string macro = name;
  for (auto& ch : macro) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return macro;
}

bool IsCIdentifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char ch : s)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_')) return false;
  return true;
}

}  // namespace

CFormat ParseCFormat(const std::string& s) {
  if (s == "float") return CFormat::kFloat;
  if (s == "q32") return CFormat::kQ32;
  if (s == "q16") return CFormat::kQ16;
  throw std::invalid_argument("--format " + s + "; expected float, q32 or q16");
}

const char* ToString(CFormat f) {
  switch (f) {
    case CFormat::kFloat:
      return "float";
    case CFormat::kQ32:
      return "q32";
    case CFormat::kQ16:
      return "q16";
  }
  return "?";
}

std::string ExportCHeader(const LaggingDomainParams& p, const ExportCOptions& o) {
  const bool fixed = o.format != CFormat::kFloat;
  const size_t cells = p.modulation.size();
  if (cells > 0 && o.format == CFormat::kQ16)
    throw std::invalid_argument(o.params_file +
                                ": a position model (modulation table) runs in float or q32; "
                                "q16 has no room for it");
  CheckPeriodAndName(fixed, p.period, o);
  CheckRepresentable(p, o);
  const std::string macro = MacroOf(o.name);
  const int n = p.num_domains();
  const std::string fmt = ToString(o.format);
  std::ostringstream h;
  h.precision(9);
  const std::string unit = CommentText(o.unit);
  h << "/* Generated by " << CommentText(o.generator) << " export-c --format " << fmt << " from "
    << CommentText(o.params_file) << ".\n"
    << " * Calibration: " << (o.source.empty() ? "unknown" : CommentText(o.source)) << ", N = " << n
    << ", L = " << o.length << " " << unit << ", period " << p.period << " " << unit
    << ", model input " << ToString(o.model_input) << ", mode " << ToString(o.mode) << ".\n"
    << " * Use with compensator/lagging_domain_core.h: xmr_ld_" << (fixed ? fmt : "f32")
    << "_init(&m, " << macro << "_N, ...). */\n"
    << "#ifndef " << macro << "_H_\n#define " << macro << "_H_\n#include <stdint.h>\n"
    << "#define " << macro << "_N " << n << "\n";
  auto list = [&](const char* type, const std::string& suffix, auto value) {
    h << "static const " << type << " " << o.name << suffix << "[" << n << "] = {";
    for (int i = 0; i < n; ++i) h << (i ? ", " : "") << value(i);
    h << "};\n";
  };
  if (!fixed) {
    h << "#define " << macro << "_PERIOD " << CFloat(p.period) << " /* [" << unit << "] */\n";
    list("float", "_phi", [&](int i) { return CFloat(p.phi[i]); });
    list("float", "_w", [&](int i) { return CFloat(p.w[i]); });
    if (cells > 0) {
      h << "/* position model: xmr_ld_f32_set_modulation(&m, " << o.name << "_mod, " << macro
        << "_MOD_CELLS) */\n#define " << macro << "_MOD_CELLS " << cells << "\n"
        << "static const float " << o.name << "_mod[" << cells << "] = {";
      for (size_t j = 0; j < cells; ++j) h << (j ? ", " : "") << CFloat(p.modulation[j]);
      h << "};\n";
    }
  } else {
    const int bits = o.format == CFormat::kQ32 ? 32 : 16;
    const double full = std::ldexp(1.0, bits), wscale = std::ldexp(1.0, bits - 1);
    double wsum = 0;
    for (double w : p.w) wsum += std::abs(w);
    if (wsum >= 1.9) {
      std::ostringstream m;
      m << o.params_file << ": sum |w| = " << wsum << "; fixed point needs < 1.9";
      throw std::invalid_argument(m.str());
    }
    h << "/* lags in 2^-" << bits << " of the period, weights Q" << bits - 1 << " */\n";
    list("int32_t", "_phi",
         [&](int i) { return std::to_string(std::llround(p.phi[i] / p.period * full)); });
    list("int32_t", bits == 32 ? "_w_q31" : "_w_q15",
         [&](int i) { return std::to_string(std::llround(p.w[i] * wscale)); });
    if (cells > 0) {  // g < 16 (LaggingDomainParams::IsValid), so g 2^27 fits an int32
      h << "/* position model: xmr_ld_q32_set_modulation(&m, " << o.name << "_mod_q27, " << macro
        << "_MOD_CELLS) */\n#define " << macro << "_MOD_CELLS " << cells << "\n"
        << "static const int32_t " << o.name << "_mod_q27[" << cells << "] = {";
      for (size_t j = 0; j < cells; ++j)
        h << (j ? ", " : "")
          << std::min<long long>(std::llround(std::ldexp(p.modulation[j], 27)), 2147483647LL);
      h << "};\n";
    }
  }
  h << "#endif\n";
  return h.str();
}

std::string ExportCScheduleHeader(const ScheduledParams& p, const ExportCOptions& o, int resampled,
                                  double resample_error) {
  std::string why;
  if (!p.IsValid(&why)) throw std::invalid_argument(o.params_file + ": " + why);
  if (p.interpolation != ScheduleInterpolation::kLinear)
    throw std::invalid_argument(o.params_file +
                                ": the firmware core interpolates linearly; resample a geometric "
                                "schedule first (ScheduledParams::Resampled)");
  if (o.format == CFormat::kQ16)
    throw std::invalid_argument(o.params_file +
                                ": a scheduled model runs in float or q32; q16 has no scheduled "
                                "core (export-c --format q16)");
  CheckPeriodAndName(o.format == CFormat::kQ32, p.period(), o);
  const int k = p.num_sets(), n = p.num_domains();
  for (int j = 0; j < k; ++j) {
    ExportCOptions oj = o;
    oj.params_file = o.params_file + ": set " + std::to_string(j);
    CheckRepresentable(p.sets[j], oj);
  }
  const bool q32 = o.format == CFormat::kQ32;
  std::vector<std::string> s(k);
  for (int j = 0; j < k; ++j) {
    if (q32) {
      const double v = std::round(p.values[j] * 1e6);
      if (!(std::abs(v) < 2147483647.0))
        throw std::invalid_argument(o.params_file + ": schedule value " + std::to_string(j) +
                                    " does not fit int32 in 1e-6 of its unit");
      if (j > 0 && !(v > std::round(p.values[j - 1] * 1e6)))
        throw std::invalid_argument(o.params_file + ": schedule values " + std::to_string(j - 1) +
                                    " and " + std::to_string(j) +
                                    " round to the same int32 (1e-6 of their unit)");
      s[j] = std::to_string(static_cast<long long>(v));
    } else {
      if (!(std::abs(p.values[j]) <= std::numeric_limits<float>::max()))
        throw std::invalid_argument(o.params_file + ": schedule value " + std::to_string(j) +
                                    " = " + CFloat(p.values[j]).substr(0, 12) +
                                    " exceeds the float range (3.4e38); expected a value a "
                                    "float holds");
      if (j > 0 && !(static_cast<float>(p.values[j]) > static_cast<float>(p.values[j - 1])))
        throw std::invalid_argument(o.params_file + ": schedule values " + std::to_string(j - 1) +
                                    " and " + std::to_string(j) + " are equal in float");
      s[j] = CFloat(p.values[j]);
    }
  }
  if (q32) {
    for (int j = 0; j < k; ++j) {
      double wsum = 0;
      for (double w : p.sets[j].w) wsum += std::abs(w);
      if (wsum >= 1.9)
        throw std::invalid_argument(o.params_file + ": set " + std::to_string(j) +
                                    ": sum |w| >= 1.9; fixed point needs less");
    }
  }
  const std::string macro = MacroOf(o.name);
  const std::string unit = CommentText(o.unit), var = CommentText(p.variable),
                    var_unit = CommentText(p.variable_unit);
  std::ostringstream h;
  h.precision(9);
  h << "/* Generated by " << CommentText(o.generator) << " export-c --format " << ToString(o.format)
    << " from " << CommentText(o.params_file) << ".\n"
    << " * A scheduled model over " << var << " [" << var_unit << "]: " << k << " sets of N = " << n
    << ", period " << p.period() << " " << unit << ", linear interpolation between sets";
  if (resampled > 1)
    h << " (resampled, " << resampled << " per calibrated interval, from a geometric schedule; "
      << "sum |w_i| within " << resample_error << " of it)";
  h << ".\n * Use with compensator/lagging_domain_core.h: xmr_ld_sched_" << (q32 ? "q32" : "f32")
    << "_init(&m, " << macro << "_N, " << macro << "_K, " << o.name << "_s, " << o.name << "_phi, "
    << o.name << (q32 ? "_w_q31" : "_w") << (q32 ? ")" : ", " + macro + "_PERIOD)")
    << "; then xmr_ld_sched_" << (q32 ? "q32" : "f32") << "_compensate(&m, y, s). */\n"
    << "#ifndef " << macro << "_H_\n#define " << macro << "_H_\n#include <stdint.h>\n"
    << "#define " << macro << "_N " << n << "\n#define " << macro << "_K " << k << "\n";
  auto table = [&](const char* type, const std::string& suffix, auto value) {
    h << "static const " << type << " " << o.name << suffix << "[" << k * n << "] = {";
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < n; ++i) h << (j || i ? ", " : "") << value(p.sets[j], i);
    h << "};\n";
  };
  if (!q32) {
    h << "#define " << macro << "_PERIOD " << CFloat(p.period()) << " /* [" << unit << "] */\n"
      << "static const float " << o.name << "_s[" << k << "] = {";
    for (int j = 0; j < k; ++j) h << (j ? ", " : "") << s[j];
    h << "}; /* [" << var_unit << "] */\n";
    table("float", "_phi", [](const LaggingDomainParams& q, int i) { return CFloat(q.phi[i]); });
    table("float", "_w", [](const LaggingDomainParams& q, int i) { return CFloat(q.w[i]); });
  } else {
    h << "#define " << macro << "_S_PER_UNIT 1000000 /* s in 1e-6 " << var_unit << " */\n"
      << "static const int32_t " << o.name << "_s[" << k << "] = {";
    for (int j = 0; j < k; ++j) h << (j ? ", " : "") << s[j];
    h << "};\n/* lags in 2^-32 of the period, weights Q31 */\n";
    table("int32_t", "_phi", [](const LaggingDomainParams& q, int i) {
      return std::to_string(std::llround(q.phi[i] / q.period * 4294967296.0));
    });
    table("int32_t", "_w_q31", [](const LaggingDomainParams& q, int i) {
      return std::to_string(std::llround(q.w[i] * 2147483648.0));
    });
  }
  h << "#endif\n";
  return h.str();
}

}  // namespace xmr::compensator

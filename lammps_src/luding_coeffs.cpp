/* ----------------------------------------------------------------------
   mesocontact: parsing and validation of the gran/luding coefficient words
   (luding_coeffs.h), shared by pair_coeff and fix wall/gran/luding
------------------------------------------------------------------------- */

#include "luding_coeffs.h"

#include "error.h"
#include "utils.h"

#include <cmath>
#include <cstdlib>

using namespace LAMMPS_NS;

namespace {
const double MY_PI = 3.14159265358979323846;

double parse_number(Error *error, const std::string &command, const char *name, const char *str)
{
  const std::string word = utils::lowercase(str);
  for (const char *infinite : {"inf", "+inf", "-inf", "infinity", "+infinity", "-infinity", "nan"})
    if (word == infinite) error->all(FLERR, "{}: {} must be finite, got '{}'", command, name, str);
  if (!utils::is_double(str))
    error->all(FLERR, "{}: {} must be a number, got '{}'", command, name, str);
  const double value = std::strtod(str, nullptr);
  if (!std::isfinite(value))
    error->all(FLERR, "{}: {} must be finite, got '{}'", command, name, str);
  return value;
}
}    // namespace

namespace LAMMPS_NS {
namespace Luding {

  const char *const COEFF_USAGE =
      "k1 kp kc phi_f [damping gamma_n] [unloading linear|sqrt] "
      "[adhesion none|reversible fa kca|jumpin fa kca] [tangential kt mu gamma_t] "
      "[rolling kr mu_r gamma_r] [twisting ko mu_o gamma_o]";

  const char *unloading_name(int mode) { return mode == SQRT ? "sqrt" : "linear"; }

  const char *adhesion_name(int mode)
  {
    return mode == REVERSIBLE ? "reversible" : (mode == JUMPIN ? "jumpin" : "none");
  }

  Coeffs parse_coeffs(Error *error, const std::string &command, const char *before, int narg,
                      char **arg)
  {
    if (narg < 4)
      error->all(FLERR, "{}: expected the four numbers k1 kp kc phi_f {}, got {}; usage: {}",
                 command, before, narg, COEFF_USAGE);

    Coeffs c = Coeffs();
    c.k1 = parse_number(error, command, "k1", arg[0]);
    c.kp = parse_number(error, command, "kp", arg[1]);
    c.kc = parse_number(error, command, "kc", arg[2]);
    c.phi_f = parse_number(error, command, "phi_f", arg[3]);
    c.unloading = LINEAR;
    c.adhesion = NONE;
    c.tangential = c.rolling = c.twisting = 0;

    bool seen_damping = false, seen_unloading = false, seen_adhesion = false,
         seen_tangential = false, seen_rolling = false, seen_twisting = false;
    int iarg = 4;
    while (iarg < narg) {
      const std::string key = arg[iarg];
      auto need = [&](int n, const char *what) {
        if (iarg + n >= narg)
          error->all(FLERR, "{}: keyword '{}' needs {}; usage: {}", command, key, what,
                     COEFF_USAGE);
      };
      auto once = [&](bool &seen) {
        if (seen) error->all(FLERR, "{}: keyword '{}' given twice", command, key);
        seen = true;
      };
      if (key == "damping") {
        once(seen_damping);
        need(1, "one number, gamma_n");
        c.gamma_n = parse_number(error, command, "damping gamma_n", arg[iarg + 1]);
        iarg += 2;
      } else if (key == "unloading") {
        once(seen_unloading);
        need(1, "a rule, linear or sqrt");
        const std::string rule = arg[iarg + 1];
        if (rule == "linear")
          c.unloading = LINEAR;
        else if (rule == "sqrt")
          c.unloading = SQRT;
        else
          error->all(FLERR, "{}: unknown unloading rule '{}' (use linear or sqrt)", command,
                     rule);
        iarg += 2;
      } else if (key == "adhesion") {
        once(seen_adhesion);
        need(1, "a mode, none, reversible fa kca, or jumpin fa kca");
        const std::string mode = arg[iarg + 1];
        if (mode == "none") {
          c.adhesion = NONE;
          iarg += 2;
        } else if (mode == "reversible" || mode == "jumpin") {
          c.adhesion = (mode == "reversible") ? REVERSIBLE : JUMPIN;
          if (iarg + 3 >= narg)
            error->all(FLERR, "{}: adhesion {} needs two numbers, fa and kca", command, mode);
          c.fa = parse_number(error, command, "adhesion fa", arg[iarg + 2]);
          c.kca = parse_number(error, command, "adhesion kca", arg[iarg + 3]);
          iarg += 4;
        } else {
          error->all(FLERR,
                     "{}: unknown adhesion mode '{}' (use none, reversible fa kca, or jumpin fa "
                     "kca)",
                     command, mode);
        }
      } else if (key == "tangential") {
        once(seen_tangential);
        need(3, "three numbers, kt mu gamma_t");
        c.tangential = 1;
        c.kt = parse_number(error, command, "tangential kt", arg[iarg + 1]);
        c.mu = parse_number(error, command, "tangential mu", arg[iarg + 2]);
        c.gamma_t = parse_number(error, command, "tangential gamma_t", arg[iarg + 3]);
        iarg += 4;
      } else if (key == "rolling") {
        once(seen_rolling);
        need(3, "three numbers, kr mu_r gamma_r");
        c.rolling = 1;
        c.kr = parse_number(error, command, "rolling kr", arg[iarg + 1]);
        c.mu_r = parse_number(error, command, "rolling mu_r", arg[iarg + 2]);
        c.gamma_r = parse_number(error, command, "rolling gamma_r", arg[iarg + 3]);
        iarg += 4;
      } else if (key == "twisting") {
        once(seen_twisting);
        need(3, "three numbers, ko mu_o gamma_o");
        c.twisting = 1;
        c.ko = parse_number(error, command, "twisting ko", arg[iarg + 1]);
        c.mu_o = parse_number(error, command, "twisting mu_o", arg[iarg + 2]);
        c.gamma_o = parse_number(error, command, "twisting gamma_o", arg[iarg + 3]);
        iarg += 4;
      } else {
        error->all(FLERR, "{}: unknown keyword '{}'; usage: {}", command, key, COEFF_USAGE);
      }
    }

    validate_coeffs(error, command, c);
    return c;
  }

  void validate_coeffs(Error *error, const std::string &command, const Coeffs &c)
  {
    // the rules of docs/model.md sec. 2, stated with the offending value
    if (!(c.k1 > 0.0)) error->all(FLERR, "{}: k1 ({}) must be > 0", command, c.k1);
    if (!(c.kp >= c.k1)) error->all(FLERR, "{}: kp ({}) must be >= k1 ({})", command, c.kp, c.k1);
    if (!(c.kc >= 0.0)) error->all(FLERR, "{}: kc ({}) must be >= 0", command, c.kc);
    if (!(c.phi_f > 0.0 && c.phi_f <= 1.0))
      error->all(FLERR, "{}: phi_f ({}) must be in (0, 1]", command, c.phi_f);
    if (!(c.gamma_n >= 0.0))
      error->all(FLERR, "{}: damping gamma_n ({}) must be >= 0", command, c.gamma_n);
    if (c.adhesion != NONE) {
      if (!(c.fa >= 0.0)) error->all(FLERR, "{}: adhesion fa ({}) must be >= 0", command, c.fa);
      if (!(c.kca > 0.0))
        error->all(FLERR, "{}: adhesion kca ({}) must be > 0", command, c.kca);
    }
    if (c.tangential) {
      if (!(c.kt > 0.0)) error->all(FLERR, "{}: tangential kt ({}) must be > 0", command, c.kt);
      if (!(c.mu >= 0.0))
        error->all(FLERR, "{}: tangential mu ({}) must be >= 0", command, c.mu);
      if (!(c.gamma_t >= 0.0))
        error->all(FLERR, "{}: tangential gamma_t ({}) must be >= 0", command, c.gamma_t);
    }
    // rolling and twisting act at a contact held by the tangential spring
    const struct {
      int on;
      const char *name, *k, *mu, *gamma;
      double kv, muv, gammav;
    } resistances[] = {{c.rolling, "rolling", "kr", "mu_r", "gamma_r", c.kr, c.mu_r, c.gamma_r},
                       {c.twisting, "twisting", "ko", "mu_o", "gamma_o", c.ko, c.mu_o, c.gamma_o}};
    for (const auto &r : resistances) {
      if (!r.on) continue;
      if (!c.tangential)
        error->all(FLERR, "{}: {} resistance needs tangential friction: add 'tangential kt mu "
                   "gamma_t'", command, r.name);
      if (!(r.kv > 0.0)) error->all(FLERR, "{}: {} {} ({}) must be > 0", command, r.name, r.k, r.kv);
      if (!(r.muv >= 0.0))
        error->all(FLERR, "{}: {} {} ({}) must be >= 0", command, r.name, r.mu, r.muv);
      if (!(r.gammav >= 0.0))
        error->all(FLERR, "{}: {} {} ({}) must be >= 0", command, r.name, r.gamma, r.gammav);
    }
  }

  std::string coeff_words(const Coeffs &c)
  {
    std::string s = fmt::format("{:.17g} {:.17g} {:.17g} {:.17g}", c.k1, c.kp, c.kc, c.phi_f);
    if (c.gamma_n > 0.0) s += fmt::format(" damping {:.17g}", c.gamma_n);
    if (c.unloading == SQRT) s += " unloading sqrt";
    if (c.adhesion != NONE)
      s += fmt::format(" adhesion {} {:.17g} {:.17g}", adhesion_name(c.adhesion), c.fa, c.kca);
    if (c.tangential)
      s += fmt::format(" tangential {:.17g} {:.17g} {:.17g}", c.kt, c.mu, c.gamma_t);
    if (c.rolling) s += fmt::format(" rolling {:.17g} {:.17g} {:.17g}", c.kr, c.mu_r, c.gamma_r);
    if (c.twisting)
      s += fmt::format(" twisting {:.17g} {:.17g} {:.17g}", c.ko, c.mu_o, c.gamma_o);
    return s;
  }

  double shortest_contact_time(const Coeffs &c, double mr)
  {
    double k = (c.kp > c.kc) ? c.kp : c.kc;
    if (c.adhesion != NONE && c.kca > k) k = c.kca;
    double t = MY_PI * std::sqrt(mr / k);
    if (c.gamma_n > 0.0) t = std::fmin(t, MY_PI * mr / c.gamma_n);
    if (c.tangential) t = std::fmin(t, MY_PI * std::sqrt(mr / (3.5 * c.kt)));
    if (c.tangential && c.gamma_t > 0.0) t = std::fmin(t, MY_PI * (mr / 3.5) / c.gamma_t);
    // the rolling and twisting springs turn the grains against each other:
    // torque a'^2 k per unit angle on the relative inertia, whose mass
    // I_eff / a'^2 is at least 0.4 mr (solid spheres; equal for a plane wall)
    const double m_rot = 0.4 * mr;
    if (c.rolling) t = std::fmin(t, MY_PI * std::sqrt(m_rot / c.kr));
    if (c.rolling && c.gamma_r > 0.0) t = std::fmin(t, MY_PI * m_rot / c.gamma_r);
    if (c.twisting) t = std::fmin(t, MY_PI * std::sqrt(m_rot / c.ko));
    if (c.twisting && c.gamma_o > 0.0) t = std::fmin(t, MY_PI * m_rot / c.gamma_o);
    return t;
  }

}    // namespace Luding
}    // namespace LAMMPS_NS

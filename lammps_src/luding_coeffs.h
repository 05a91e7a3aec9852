/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the words a user types for one gran/luding contact law

     k1 kp kc phi_f [damping gamma_n] [unloading linear|sqrt]
     [adhesion none|reversible fa kca|jumpin fa kca] [tangential kt mu gamma_t]
     [rolling kr mu_r gamma_r] [twisting ko mu_o gamma_o]

   read by pair_coeff (after "I J") and by fix wall/gran/luding (before the
   wall style), with one parser and one set of rules (docs/model.md sec. 2),
   so a wall and a grain pair given the same words get the same law.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_COEFFS_H
#define LMP_LUDING_COEFFS_H

#include "luding_contact.h"

#include <cmath>
#include <string>

namespace LAMMPS_NS {
class Error;
namespace Luding {

  // the usage line shown with parse errors
  extern const char *const COEFF_USAGE;

  // Parse and validate the coefficient words arg[0..narg-1] (starting at
  // k1).  Errors go through error->all() and begin with `command` (e.g.
  // "pair_coeff gran/luding"); `before` names what precedes the words in the
  // command (e.g. "after the two atom types"), for the message about a
  // missing number.  Returns coefficients with derive() not yet applied.
  Coeffs parse_coeffs(Error *error, const std::string &command, const char *before, int narg,
                      char **arg);

  // the rules of docs/model.md sec. 2 (error->all naming the value and rule)
  void validate_coeffs(Error *error, const std::string &command, const Coeffs &c);

  // the same words back, exactly enough to reproduce the numbers (%.17g)
  std::string coeff_words(const Coeffs &c);

  const char *unloading_name(int mode);
  const char *adhesion_name(int mode);

  // the coefficients a user types, their mixing rule for unset I J pairs
  // (docs/model.md sec. 2.2) and their place in Coeffs; restart files and extract()
  // go through this list, in this order
  enum Mixing { HARMONIC, ARITHMETIC, GEOMETRIC };
  struct Field {
    const char *name;
    double Coeffs::*member;
    Mixing mixing;
  };
  inline const Field FIELDS[] = {
      {"k1", &Coeffs::k1, HARMONIC},       {"kp", &Coeffs::kp, HARMONIC},
      {"kc", &Coeffs::kc, HARMONIC},       {"phi_f", &Coeffs::phi_f, ARITHMETIC},
      {"gamma_n", &Coeffs::gamma_n, HARMONIC}, {"fa", &Coeffs::fa, GEOMETRIC},
      {"kca", &Coeffs::kca, HARMONIC},     {"kt", &Coeffs::kt, HARMONIC},
      {"mu", &Coeffs::mu, ARITHMETIC},     {"gamma_t", &Coeffs::gamma_t, HARMONIC},
      {"kr", &Coeffs::kr, HARMONIC},       {"mu_r", &Coeffs::mu_r, ARITHMETIC},
      {"gamma_r", &Coeffs::gamma_r, HARMONIC}, {"ko", &Coeffs::ko, HARMONIC},
      {"mu_o", &Coeffs::mu_o, ARITHMETIC}, {"gamma_o", &Coeffs::gamma_o, HARMONIC},
  };
  const int NFIELDS = sizeof(FIELDS) / sizeof(FIELDS[0]);

  inline double mix(Mixing rule, double a, double b)
  {
    switch (rule) {
      case HARMONIC:
        return (a + b > 0.0) ? 2.0 * a * b / (a + b) : 0.0;
      case ARITHMETIC:
        return 0.5 * (a + b);
      default:
        return sqrt(a * b);
    }
  }

  // The shortest time scale of a contact with these coefficients and reduced
  // mass mr (docs/model.md sec. 14): the half period pi sqrt(mr / k) of the
  // stiffest spring the contact can run on (kp, the tensile branch kc, the
  // adhesive ramp kca), the damping time pi mr / gamma_n, and with friction
  // the tangential spring and its damping with the effective tangential mass
  // mr / 3.5 of a solid sphere, and with rolling or twisting resistance
  // their springs and damping on the rotational mass 0.4 mr.
  double shortest_contact_time(const Coeffs &c, double mr);

  // a time step above this fraction of the shortest contact time is warned
  // about; the warning recommends the second fraction
  constexpr double UNSAFE_DT_FRACTION = 1.0 / 20.0;
  constexpr double RECOMMENDED_DT_FRACTION = 1.0 / 50.0;

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif

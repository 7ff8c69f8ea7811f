// One description per algorithm parameter (name, unit, default, range, help). The CLI's flags,
// the GUI's parameter panel and the model file's `parameters` block are generated from it.
#pragma once

#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace fg {

struct ParamSpec {
  enum class Kind { Real, Integer, Bool, Choice };
  std::string name;  ///< kebab-case, as the CLI flag (--name) and the JSON key
  std::string unit;  ///< "m", "deg", "" ...
  std::string help;
  Kind kind = Kind::Real;
  double min_value = 0.0;  ///< the documented bounds (see inRange)
  double max_value = 0.0;
  double default_value = 0.0;
  std::vector<std::string> choices;  ///< Kind::Choice: the names of the enum values 0..n-1
  std::function<double(const void*)> get;
  std::function<void(void*, double)> set;
  /// `v` as the member would hold it (a float member rounds it to a float).
  std::function<double(double)> hold;
  /// Whether `v` lies within [min_value, max_value] as the member holds them all (NaN never does).
  bool inRange(double v) const {
    if (!hold) return v >= min_value && v <= max_value;
    const double h = hold(v);
    return h >= hold(min_value) && h <= hold(max_value);
  }
};

/// Builds the table of a Params struct P. Example:
///   ParamTable<LevelParams> t;
///   t.real("voxel", &LevelParams::voxel, "m", 0.005, 0.5, "leaf of the downsampled copy");
template <class P>
class ParamTable {
 public:
  template <class T>
  ParamTable& real(std::string name, T P::*member, std::string unit, double lo, double hi, std::string help) {
    static_assert(std::is_floating_point_v<T>);
    return add(std::move(name), member, std::move(unit), lo, hi, std::move(help), ParamSpec::Kind::Real, {});
  }
  template <class T>
  ParamTable& integer(std::string name, T P::*member, std::string unit, double lo, double hi, std::string help) {
    static_assert(std::is_integral_v<T>);
    return add(std::move(name), member, std::move(unit), lo, hi, std::move(help), ParamSpec::Kind::Integer, {});
  }
  ParamTable& boolean(std::string name, bool P::*member, std::string help) {
    return add(std::move(name), member, "", 0, 1, std::move(help), ParamSpec::Kind::Bool, {});
  }
  template <class E>
  ParamTable& choice(std::string name, E P::*member, std::vector<std::string> names, std::string help) {
    static_assert(std::is_enum_v<E>);
    const double hi = static_cast<double>(names.size()) - 1.0;
    return add(std::move(name), member, "", 0, hi, std::move(help), ParamSpec::Kind::Choice, std::move(names));
  }
  std::vector<ParamSpec> specs() const { return specs_; }

 private:
  template <class T>
  ParamTable& add(std::string name, T P::*member, std::string unit, double lo, double hi, std::string help,
                  ParamSpec::Kind kind, std::vector<std::string> choices) {
    ParamSpec s;
    s.name = std::move(name);
    s.unit = std::move(unit);
    s.help = std::move(help);
    s.kind = kind;
    s.min_value = lo;
    s.max_value = hi;
    // A float member rounds a value (0.2 becomes 0.2000000030): inRange compares it so rounded with
    // its bounds rounded the same way, so a documented bound is in range once it is in the member.
    if constexpr (std::is_floating_point_v<T>) s.hold = [](double v) { return static_cast<double>(static_cast<T>(v)); };
    s.choices = std::move(choices);
    s.get = [member](const void* p) { return static_cast<double>(static_cast<const P*>(p)->*member); };
    s.set = [member](void* p, double v) { static_cast<P*>(p)->*member = static_cast<T>(v); };
    s.default_value = s.get(&defaults_);
    specs_.push_back(std::move(s));
    return *this;
  }
  P defaults_{};
  std::vector<ParamSpec> specs_;
};

/// Checks every value of `params` against its spec's range; throws InputError naming the parameter.
void validateParams(const std::vector<ParamSpec>& specs, const void* params);

/// The parameters as the text of a JSON object, {"name": value, ...}: reals as numbers, integers as
/// integers, booleans as true/false, choices by name (the model file's `parameters` blocks).
std::string paramsJsonText(const std::vector<ParamSpec>& specs, const void* params);

}  // namespace fg

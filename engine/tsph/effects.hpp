#pragma once
// The effects a scene may ask for: one list of named flags. The scene keeps them as booleans
// (Scene::effects); the run turns them into compile-time flags once (engine/src/run.cpp), so
// a step without an effect carries none of its work.
//
// Adding an effect: a flag and a keyword here, the `if constexpr (Effects::name)` where it acts,
// and its parameters' keys in the parser (docs/architecture.md).
namespace tsph {

namespace effect {
enum : unsigned {
  none = 0,
  moving_particles = 1u << 0,  // Updated Lagrangian: positions advance, weights are recomputed
  jaumann = 1u << 1,           // objective (Jaumann) stress rate
  damping = 1u << 2,           // mass-proportional viscous damping, ρ c v in the momentum equation
  all = (1u << 3) - 1,
};
}  // namespace effect

/// The effects of a scene, as the parser sets them.
struct Effects {
  bool moving_particles = false;
  bool jaumann = false;
  bool damping = false;
  double damping_per_s = 0;  // c of the damping force −ρ c v ([damping] coefficient_per_s)

  unsigned flags() const;
};

/// The scene keyword of each effect, in the order of the flags.
struct EffectKeyword {
  using Member = bool Effects::*;
  const char* name;
  Member on;
  unsigned flag;
};
inline constexpr EffectKeyword EFFECT_KEYWORDS[] = {
    {"moving-particles", &Effects::moving_particles, effect::moving_particles},
    {"jaumann", &Effects::jaumann, effect::jaumann},
    {"damping", &Effects::damping, effect::damping},
};

inline unsigned Effects::flags() const {
  unsigned f = 0;
  for (const auto& k : EFFECT_KEYWORDS)
    if (this->*k.on) f |= k.flag;
  return f;
}

/// The compile-time form: EffectSet<effect::moving_particles | effect::jaumann>.
template <unsigned Flags>
struct EffectSet {
  static constexpr unsigned flags = Flags;
  static constexpr bool moving_particles = (Flags & effect::moving_particles) != 0;
  static constexpr bool jaumann = (Flags & effect::jaumann) != 0;
  static constexpr bool damping = (Flags & effect::damping) != 0;
};

}  // namespace tsph
